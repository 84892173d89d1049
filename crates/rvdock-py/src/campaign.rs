//! `rvdock.mc`: a Monte Carlo campaign, its summary and its per-run table.
//!
//! The table is `runs.csv` (`docs/outputs.md`, § runs.csv), read column by column from the
//! rows rvdock writes (with the csv crate, so a quoted error text stays one cell): `status`
//! and `error` are string arrays, every column of `true`/`false` (`docked_all`,
//! `captured_all`, `s{i}_docked`, …) a bool array, `seed` uint64, the counts int64, every other column float64 with NaN where
//! the CSV cell is empty (a convergence never reached, no second servicer). The text itself
//! is `McResult.runs_csv()`, byte for byte what `rvdock mc` writes.

use std::path::PathBuf;
use std::time::Instant;

use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rvdock::mc::{self as rvmc, RunRecord};

use crate::convert::{array, json_to_py, str_array};
use crate::guard;
use crate::scenario::PyScenario;

/// The type of a `runs.csv` column, by its name.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Str,
    Bool,
    U64,
    Int,
    Float,
}

fn kind(name: &str) -> Kind {
    match name {
        "status" | "error" => Kind::Str,
        "seed" => Kind::U64,
        "run" | "redraws" | "mpc_solves" | "mpc_failures" | "soft_slack_events"
        | "saturated_steps" => Kind::Int,
        n if n.starts_with("viol_") => Kind::Int,
        _ => Kind::Float,
    }
}

/// `runs.csv` (header and rows) as a dict of NumPy arrays.
fn runs_dict<'py>(py: Python<'py>, header: &str, rows: &[String]) -> PyResult<Bound<'py, PyDict>> {
    let text = std::iter::once(header)
        .chain(rows.iter().map(String::as_str))
        .collect::<Vec<_>>()
        .join("\n");
    let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("runs.csv: {e}")))?
        .iter()
        .map(str::to_owned)
        .collect();
    let cells: Vec<csv::StringRecord> = reader
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("runs.csv: {e}")))?;
    let d = PyDict::new(py);
    for (c, name) in names.iter().enumerate() {
        let col = cells.iter().map(|r| r.get(c).unwrap_or(""));
        // A column of `true`/`false` (docked, captured) is boolean, whatever its name.
        let boolean = !cells.is_empty()
            && cells
                .iter()
                .all(|r| matches!(r.get(c), Some("true") | Some("false")));
        let kind = if boolean { Kind::Bool } else { kind(name) };
        let bad = |v: &str| {
            pyo3::exceptions::PyRuntimeError::new_err(format!(
                "runs.csv: column {name}: cannot read {v:?}"
            ))
        };
        let arr = match kind {
            Kind::Str => str_array(py, col.collect())?,
            Kind::Bool => {
                let v = col
                    .map(|s| match s {
                        "true" => Ok(true),
                        "false" => Ok(false),
                        _ => Err(bad(s)),
                    })
                    .collect::<PyResult<Vec<bool>>>()?;
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::U64 => {
                let v = col
                    .map(|s| s.parse::<u64>().map_err(|_| bad(s)))
                    .collect::<PyResult<Vec<u64>>>()?;
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::Int => {
                let v = col
                    .map(|s| s.parse::<i64>().map_err(|_| bad(s)))
                    .collect::<PyResult<Vec<i64>>>()?;
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::Float => {
                let v = col
                    .map(|s| {
                        if s.is_empty() {
                            Ok(f64::NAN)
                        } else {
                            s.parse::<f64>().map_err(|_| bad(s))
                        }
                    })
                    .collect::<PyResult<Vec<f64>>>()?;
                array(py, &v)
            }
        };
        d.set_item(name, arr)?;
    }
    Ok(d)
}

/// The result of `rvdock.mc`.
#[pyclass(name = "McResult", module = "rvdock", frozen)]
pub struct PyMcResult {
    summary_json: String,
    header: String,
    rows: Vec<String>,
    wall_s: f64,
    jobs: usize,
    out: Option<PathBuf>,
}

#[pymethods]
impl PyMcResult {
    /// `mc_summary.json` as a dict: success rate and its Wilson interval, collision and
    /// violation counts, quantiles, the worst run and every failed run.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary_json)
    }

    /// The per-run table: a dict of NumPy arrays, one per column of `runs.csv`, one entry per
    /// run in run order.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        runs_dict(py, &self.header, &self.rows)
    }

    /// `runs.csv` as text, byte for byte what `rvdock mc` writes.
    fn runs_csv(&self) -> String {
        let mut s = self.header.clone();
        s.push('\n');
        for r in &self.rows {
            s.push_str(r);
            s.push('\n');
        }
        s
    }

    /// The campaign's wall-clock time (s).
    #[getter]
    fn wall_s(&self) -> f64 {
        self.wall_s
    }

    /// Worker threads used.
    #[getter]
    fn jobs(&self) -> usize {
        self.jobs
    }

    /// The directory the campaign was written to (`out=`), or `None`.
    #[getter]
    fn out(&self) -> Option<PathBuf> {
        self.out.clone()
    }

    /// The per-run table as a pandas DataFrame. Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py
            .import("pandas")
            .map_err(|_| PyImportError::new_err("to_pandas needs pandas: pip install pandas"))?;
        pd.call_method1("DataFrame", (self.runs(py)?,))
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "McResult({} runs in {:.1} s on {} threads)",
            self.rows.len(),
            self.wall_s,
            self.jobs
        )
    }
}

/// Run a Monte Carlo campaign of `runs` runs over `scenario`'s `[dispersion]` with campaign
/// seed `seed`, on `jobs` threads (`None`: one per core), as `rvdock mc SCENARIO --runs N
/// --seed S` does. Run `k` has the seed `run_seed(seed, k)`: the rows are the same for any
/// `jobs`.
///
/// With `out`, also write `runs.csv`, `mc_summary.json`, `campaign.json` and `scenario.toml`
/// there (no figures). The GIL is released while the campaign runs.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, jobs = None, *, out = None))]
pub fn mc(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    runs: usize,
    seed: u64,
    jobs: Option<usize>,
    out: Option<PathBuf>,
) -> PyResult<PyMcResult> {
    if runs == 0 {
        return Err(PyValueError::new_err("runs: must be at least 1"));
    }
    let jobs = match jobs {
        Some(0) => {
            return Err(PyValueError::new_err(
                "jobs: must be at least 1 (or None: one per core)",
            ))
        }
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let sc = scenario.inner.clone();
    drop(scenario);
    let out_dir = out.clone();
    let done = py.detach(move || {
        guard("mc", || {
            let t0 = Instant::now();
            let records = rvmc::run_campaign(&sc, seed, 0..runs, jobs, &|_: &RunRecord| {})
                .map_err(|e| format!("jobs: cannot start {jobs} worker threads: {e}"))?;
            let wall_s = t0.elapsed().as_secs_f64();
            let mut meta = rvmc::campaign_meta(&sc, seed, runs, None, 0..runs);
            meta.jobs = jobs;
            meta.wall_s = wall_s;
            let summary = match &out_dir {
                Some(dir) => rvmc::write_campaign(dir, &sc.to_toml(), &meta, &records)
                    .map_err(|e| format!("out: {e}"))?,
                None => rvmc::summarize(&sc.name, seed, runs, sc.servicers.len(), &records),
            };
            let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
            let header = RunRecord::csv_header(sc.servicers.len(), sc.obstacles.len());
            let rows = records.iter().map(RunRecord::csv_row).collect();
            Ok::<_, String>((json, header, rows, wall_s))
        })
    })?;
    let (summary_json, header, rows, wall_s) = done.map_err(PyValueError::new_err)?;
    Ok(PyMcResult {
        summary_json,
        header,
        rows,
        wall_s,
        jobs,
        out,
    })
}
