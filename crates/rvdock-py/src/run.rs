//! `rvdock.run`: one closed-loop run, its summary and its time series as NumPy arrays.
//!
//! The columns of `RunResult.trajectory` and `RunResult.target` are those of `trajectory.csv`
//! and `target.csv` (`docs/outputs.md`), in the same order, at full precision (the CSV files
//! round to 10 significant digits). Status columns are arrays of strings, `id`,
//! `qp_iterations` and `drifting_neighbours` integer arrays, every other column float64.

use std::path::PathBuf;
use std::sync::OnceLock;

use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyNotImplementedError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rvdock::sim::{
    RunResult, ServicerSample, TargetSample, TARGET_CSV_HEADER, TRAJECTORY_CSV_HEADER,
};

use crate::convert::{array, json_to_py, str_array};
use crate::guard;
use crate::scenario::PyScenario;

/// The column names of `trajectory.csv`.
pub fn trajectory_columns() -> Vec<&'static str> {
    TRAJECTORY_CSV_HEADER.split(',').collect()
}

/// The column names of `target.csv`.
pub fn target_columns() -> Vec<&'static str> {
    TARGET_CSV_HEADER.split(',').collect()
}

/// One column being filled.
enum Column {
    Float(Vec<f64>),
    Int(Vec<i64>),
    Str(Vec<&'static str>),
}

impl Column {
    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self {
            Column::Float(v) => Ok(array(py, &v)),
            Column::Int(v) => Ok(PyArray1::from_vec(py, v).into_any()),
            Column::Str(v) => str_array(py, v),
        }
    }
}

/// One cell of a row.
enum Cell {
    F(f64),
    I(i64),
    S(&'static str),
}

fn servicer_cell(name: &str, r: &ServicerSample) -> Option<Cell> {
    use Cell::{F, I, S};
    Some(match name {
        "t_s" => F(r.t_s),
        "id" => I(r.id as i64),
        "x_m" => F(r.position_m.x),
        "y_m" => F(r.position_m.y),
        "z_m" => F(r.position_m.z),
        "vx_mps" => F(r.velocity_mps.x),
        "vy_mps" => F(r.velocity_mps.y),
        "vz_mps" => F(r.velocity_mps.z),
        "phi_x_rad" => F(r.rotation_vector_rad.x),
        "phi_y_rad" => F(r.rotation_vector_rad.y),
        "phi_z_rad" => F(r.rotation_vector_rad.z),
        "wx_radps" => F(r.angular_velocity_radps.x),
        "wy_radps" => F(r.angular_velocity_radps.y),
        "wz_radps" => F(r.angular_velocity_radps.z),
        "fx_cmd_n" => F(r.force_cmd_n.x),
        "fy_cmd_n" => F(r.force_cmd_n.y),
        "fz_cmd_n" => F(r.force_cmd_n.z),
        "fx_n" => F(r.force_n.x),
        "fy_n" => F(r.force_n.y),
        "fz_n" => F(r.force_n.z),
        "tx_cmd_nm" => F(r.torque_cmd_nm.x),
        "ty_cmd_nm" => F(r.torque_cmd_nm.y),
        "tz_cmd_nm" => F(r.torque_cmd_nm.z),
        "tx_nm" => F(r.torque_nm.x),
        "ty_nm" => F(r.torque_nm.y),
        "tz_nm" => F(r.torque_nm.z),
        "xd_m" => F(r.ref_position_m.x),
        "yd_m" => F(r.ref_position_m.y),
        "zd_m" => F(r.ref_position_m.z),
        "vxd_mps" => F(r.ref_velocity_mps.x),
        "vyd_mps" => F(r.ref_velocity_mps.y),
        "vzd_mps" => F(r.ref_velocity_mps.z),
        "pos_err_m" => F(r.pos_err_m),
        "vel_err_mps" => F(r.vel_err_mps),
        "att_err_rad" => F(r.att_err_rad),
        "angvel_err_radps" => F(r.angvel_err_radps),
        "holding_radius_m" => F(r.holding_radius_m),
        "mpc_status" => S(r.mpc_status.as_str()),
        "max_slack" => F(r.max_slack),
        "qp_iterations" => I(i64::from(r.qp_iterations)),
        "solve_us" => F(r.solve_us),
        "nav_status" => S(r.nav_status.as_str()),
        "fault" => S(r.fault.as_str()),
        "drifting_neighbours" => I(r.drifting_neighbours as i64),
        "max_neighbour_age_s" => F(r.max_neighbour_age_s),
        _ => return None,
    })
}

fn target_cell(name: &str, r: &TargetSample) -> Option<f64> {
    let q = r.quaternion.quaternion();
    let o = r.r_oi.quaternion();
    Some(match name {
        "t_s" => r.t_s,
        "phi_x_rad" => r.rotation_vector_rad.x,
        "phi_y_rad" => r.rotation_vector_rad.y,
        "phi_z_rad" => r.rotation_vector_rad.z,
        "qw" => q.w,
        "qx" => q.i,
        "qy" => q.j,
        "qz" => q.k,
        "wx_radps" => r.angular_velocity_radps.x,
        "wy_radps" => r.angular_velocity_radps.y,
        "wz_radps" => r.angular_velocity_radps.z,
        "r_oi_qw" => o.w,
        "r_oi_qx" => o.i,
        "r_oi_qy" => o.j,
        "r_oi_qz" => o.k,
        "eci_x_m" => r.position_eci_m.x,
        "eci_y_m" => r.position_eci_m.y,
        "eci_z_m" => r.position_eci_m.z,
        "eci_vx_mps" => r.velocity_eci_mps.x,
        "eci_vy_mps" => r.velocity_eci_mps.y,
        "eci_vz_mps" => r.velocity_eci_mps.z,
        _ => return None,
    })
}

fn unknown_column(file: &str, name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "{file}: rvdock-py does not know the column {name:?}; the package and the rvdock library it was built with disagree"
    ))
}

/// `name → column` of the servicer samples, in `trajectory.csv` order.
fn trajectory_dict<'py>(py: Python<'py>, run: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in trajectory_columns() {
        let first = run
            .samples
            .first()
            .map(|r| servicer_cell(name, r).ok_or_else(|| unknown_column("trajectory.csv", name)))
            .transpose()?;
        let n = run.samples.len();
        let mut col = match first {
            Some(Cell::I(_)) => Column::Int(Vec::with_capacity(n)),
            Some(Cell::S(_)) => Column::Str(Vec::with_capacity(n)),
            _ => Column::Float(Vec::with_capacity(n)),
        };
        for r in &run.samples {
            match (&mut col, servicer_cell(name, r)) {
                (Column::Float(v), Some(Cell::F(x))) => v.push(x),
                (Column::Int(v), Some(Cell::I(x))) => v.push(x),
                (Column::Str(v), Some(Cell::S(x))) => v.push(x),
                _ => return Err(unknown_column("trajectory.csv", name)),
            }
        }
        d.set_item(name, col.into_py(py)?)?;
    }
    Ok(d)
}

/// `name → column` of the target samples, in `target.csv` order.
fn target_dict<'py>(py: Python<'py>, run: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in target_columns() {
        let v = run
            .target
            .iter()
            .map(|r| target_cell(name, r).ok_or_else(|| unknown_column("target.csv", name)))
            .collect::<PyResult<Vec<f64>>>()?;
        d.set_item(name, array(py, &v))?;
    }
    Ok(d)
}

/// The result of `rvdock.run`.
#[pyclass(name = "RunResult", module = "rvdock", frozen)]
pub struct PyRunResult {
    run: RunResult,
    summary_json: String,
    out: Option<PathBuf>,
    trajectory: OnceLock<Py<PyDict>>,
    target: OnceLock<Py<PyDict>>,
}

#[pymethods]
impl PyRunResult {
    /// `summary.json` as a dict (`docs/outputs.md`, § summary.json).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary_json)
    }

    /// `summary.json` as JSON text, exactly as `rvdock run` writes it.
    fn summary_json(&self) -> String {
        self.summary_json.clone()
    }

    /// The servicer samples: a dict of NumPy arrays, one per column of `trajectory.csv`
    /// (one row per MPC step per servicer, ordered by time then id).
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if let Some(d) = self.trajectory.get() {
            return Ok(d.bind(py).clone());
        }
        let d = trajectory_dict(py, &self.run)?;
        Ok(self.trajectory.get_or_init(|| d.unbind()).bind(py).clone())
    }

    /// The target samples: a dict of NumPy arrays, one per column of `target.csv`.
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if let Some(d) = self.target.get() {
            return Ok(d.bind(py).clone());
        }
        let d = target_dict(py, &self.run)?;
        Ok(self.target.get_or_init(|| d.unbind()).bind(py).clone())
    }

    /// The directory the run was written to (`out=`), or `None`.
    #[getter]
    fn out(&self) -> Option<PathBuf> {
        self.out.clone()
    }

    /// `table` (`"trajectory"` or `"target"`) as a pandas DataFrame. Needs pandas.
    #[pyo3(signature = (table = "trajectory"))]
    fn to_pandas<'py>(&self, py: Python<'py>, table: &str) -> PyResult<Bound<'py, PyAny>> {
        let d = match table {
            "trajectory" => self.trajectory(py)?,
            "target" => self.target(py)?,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "table: expected \"trajectory\" or \"target\", got {table:?}"
                )))
            }
        };
        let pd = py
            .import("pandas")
            .map_err(|_| PyImportError::new_err("to_pandas needs pandas: pip install pandas"))?;
        pd.call_method1("DataFrame", (d,))
    }

    /// Draw the run's figure set into `dir`.
    ///
    /// Not available in this build: the figures are drawn by the `rvdock-plot` library, which
    /// this package does not link yet. Write the run with `rvdock.run(sc, out=dir)` and draw it
    /// with `rvdock plot DIR` (the CLI).
    fn plot(&self, dir: PathBuf) -> PyResult<()> {
        Err(PyNotImplementedError::new_err(format!(
            "RunResult.plot({}): the figures are drawn by the rvdock-plot library, which this build of the package does not include yet; write the run with rvdock.run(scenario, out=DIR) and draw it with the CLI: rvdock plot DIR",
            dir.display()
        )))
    }

    fn __repr__(&self) -> String {
        let s = &self.run.summary;
        format!(
            "RunResult({:?}: docked_all={}, {} servicer samples)",
            s.scenario,
            s.docked_all,
            self.run.samples.len()
        )
    }
}

/// Simulate `scenario` (the closed loop of `rvdock run`) and return its result.
///
/// With `out`, also write `summary.json`, `trajectory.csv`, `target.csv` and `scenario.toml`
/// there, as `rvdock run --out DIR --no-figures` does (a non-empty directory is refused unless
/// `force=True`, which removes only rvdock's own files first). The GIL is released while the
/// simulation runs.
#[pyfunction]
#[pyo3(signature = (scenario, out = None, *, force = false))]
pub fn run(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    out: Option<PathBuf>,
    force: bool,
) -> PyResult<PyRunResult> {
    let sc = scenario.inner.clone();
    drop(scenario);
    if let Some(dir) = &out {
        let kept = guard("run", || rvdock::sim::prepare_output_dir(dir, force))?
            .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
        for p in kept {
            let warnings = py.import("warnings")?;
            warnings.call_method1(
                "warn",
                (format!(
                    "{} is not an rvdock output and was left in the output directory",
                    p.display()
                ),),
            )?;
        }
    }
    let result = py.detach(|| {
        guard("run", || {
            let run = rvdock::sim::run(&sc).map_err(|e| e.to_string())?;
            if let Some(dir) = &out {
                rvdock::sim::write_run(dir, &sc, &run).map_err(|e| e.to_string())?;
            }
            let json = serde_json::to_string_pretty(&run.summary).map_err(|e| e.to_string())?;
            Ok::<_, String>((run, json))
        })
    })?;
    let (run, summary_json) = result.map_err(PyValueError::new_err)?;
    Ok(PyRunResult {
        run,
        summary_json,
        out,
        trajectory: OnceLock::new(),
        target: OnceLock::new(),
    })
}
