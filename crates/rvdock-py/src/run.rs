//! `rvdock.run`: one closed-loop run, its summary and its time series as NumPy arrays.
//!
//! The columns of `RunResult.trajectory` and `RunResult.target` are those of `trajectory.csv`
//! and `target.csv` (`docs/outputs.md`), in the same order, at full precision (the CSV files
//! round to 10 significant digits): the cells of the run-file rows ([`rvdock::runfile`]), so
//! the columns are spelled in one place. Status columns are arrays of strings, `id`,
//! `qp_iterations` and `drifting_neighbours` integer arrays, every other column float64 (an
//! empty cell, such as a navigation column without a filter, is NaN).

use std::path::PathBuf;
use std::sync::OnceLock;

use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyNotImplementedError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rvdock::runfile::{column_names, row_cells, Cell, Row, TargetRow, TrajectoryRow};
use rvdock::sim::RunResult;

use crate::convert::{array, json_to_py, str_array};
use crate::guard;
use crate::scenario::PyScenario;

/// The column names of `trajectory.csv`.
pub fn trajectory_columns() -> Vec<&'static str> {
    column_names::<TrajectoryRow>().to_vec()
}

/// The column names of `target.csv`.
pub fn target_columns() -> Vec<&'static str> {
    column_names::<TargetRow>().to_vec()
}

/// One column being filled.
enum Column {
    Float(Vec<f64>),
    Int(Vec<i64>),
    Str(Vec<String>),
}

impl Column {
    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self {
            Column::Float(v) => Ok(array(py, &v)),
            Column::Int(v) => Ok(PyArray1::from_vec(py, v).into_any()),
            Column::Str(v) => str_array(py, v.iter().map(String::as_str).collect()),
        }
    }
}

fn bad_row(file: &str, reason: String) -> PyErr {
    PyRuntimeError::new_err(format!("{file}: {reason}"))
}

/// `name → column` of `rows` (the rows of `file`), in column order: the cells of each row at
/// full precision ([`row_cells`]); an empty cell (an absent optional number) is NaN.
fn columns_dict<'py, T: Row>(
    py: Python<'py>,
    file: &str,
    rows: impl ExactSizeIterator<Item = T>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = rows.len();
    let names = column_names::<T>();
    let mut cols: Vec<Option<Column>> = names.iter().map(|_| None).collect();
    for row in rows {
        let cells = row_cells(&row).map_err(|e| bad_row(file, e))?;
        if cells.len() != names.len() {
            return Err(bad_row(
                file,
                format!("{} cells for {} columns", cells.len(), names.len()),
            ));
        }
        for (col, (name, cell)) in cols.iter_mut().zip(cells) {
            let col = col.get_or_insert_with(|| match cell {
                Cell::Int(_) => Column::Int(Vec::with_capacity(n)),
                Cell::Text(_) => Column::Str(Vec::with_capacity(n)),
                Cell::Float(_) | Cell::Empty => Column::Float(Vec::with_capacity(n)),
            });
            match (col, cell) {
                (Column::Float(v), Cell::Float(x)) => v.push(x),
                (Column::Float(v), Cell::Empty) => v.push(f64::NAN),
                (Column::Int(v), Cell::Int(x)) => v.push(x),
                (Column::Str(v), Cell::Text(x)) => v.push(x),
                _ => return Err(bad_row(file, format!("column {name:?} changes type"))),
            }
        }
    }
    let d = PyDict::new(py);
    for (name, col) in names.iter().zip(cols) {
        let col = col.unwrap_or(Column::Float(Vec::new()));
        d.set_item(*name, col.into_py(py)?)?;
    }
    Ok(d)
}

/// `name → column` of the servicer samples, in `trajectory.csv` order.
fn trajectory_dict<'py>(py: Python<'py>, run: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    columns_dict(
        py,
        "trajectory.csv",
        run.samples.iter().map(TrajectoryRow::from),
    )
}

/// `name → column` of the target samples, in `target.csv` order.
fn target_dict<'py>(py: Python<'py>, run: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    columns_dict(py, "target.csv", run.target.iter().map(TargetRow::from))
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
