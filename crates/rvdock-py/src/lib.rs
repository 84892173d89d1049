//! # rvdock-py
//!
//! The Python package `rvdock`: rvdock's scenarios, runs, Monte Carlo campaigns and its
//! servicer flight software ([`rvdock::agent::Agent`]) for Python programs, built with PyO3 and
//! maturin (`pip install ./crates/rvdock-py`).
//!
//! | Python | Rust |
//! |---|---|
//! | `rvdock.Scenario` | [`rvdock::scenario::Scenario`], read and changed field by field through its TOML form, validated as the CLI validates a file |
//! | `rvdock.run(scenario, out=None)` | [`rvdock::sim::run`] (and [`rvdock::sim::write_run`]) |
//! | `rvdock.mc(scenario, runs, seed, jobs=None)` | [`rvdock::mc::run_campaign`] (and [`rvdock::mc::write_campaign`]) |
//! | `rvdock.Agent(scenario, id)` | [`rvdock::agent::Agent`] and its embedding API |
//!
//! Every entry point checks its arguments and raises a Python exception naming the bad one
//! (`TypeError` for a wrong type, `ValueError` for a wrong shape or value). Every call into the
//! library runs under [`guard`]: a Rust panic becomes a `RuntimeError`, never an abort and
//! never a `pyo3_runtime.PanicException` in the caller's program. Long runs release the GIL.
//!
//! The Python-facing documentation is in the docstrings and in `python/rvdock/_rvdock.pyi`.
#![warn(missing_docs)]

mod agent;
mod campaign;
mod convert;
mod run;
mod scenario;

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// Run `f`, turning a panic inside rvdock into a Python `RuntimeError` naming `what`.
///
/// A panic is a bug of rvdock, never the caller's fault: the message says so and carries the
/// panic's own text.
pub(crate) fn guard<T>(what: &str, f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".to_owned());
        PyRuntimeError::new_err(format!(
            "{what}: internal error in rvdock ({msg}); this is a bug, please report it"
        ))
    })
}

/// Panic inside [`guard`] (the tests check that Python sees a `RuntimeError`, never a panic).
#[pyfunction]
fn _panic_inside_guard(message: &str) -> PyResult<()> {
    guard("_panic_inside_guard", || panic!("{message}"))
}

/// The native module `rvdock._rvdock`, re-exported by the package `rvdock`.
#[pymodule]
fn _rvdock(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("TRAJECTORY_COLUMNS", run::trajectory_columns())?;
    m.add("TARGET_COLUMNS", run::target_columns())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::PyRunResult>()?;
    m.add_class::<campaign::PyMcResult>()?;
    m.add_class::<agent::PyAgent>()?;
    m.add_class::<agent::PyMeasurements>()?;
    m.add_class::<agent::PyStateMessage>()?;
    m.add_class::<agent::PyCommand>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::mc, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_inside_guard, m)?)?;
    Ok(())
}
