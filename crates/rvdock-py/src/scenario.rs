//! `rvdock.Scenario`: a validated scenario, read and changed field by field.
//!
//! A field is named by its TOML path, as in the scenario file and in rvdock's validation
//! errors: `controller.horizon`, `sim.duration_s`, `servicers[0].docking_port_m` (0-based),
//! `faults.navigation[0].start_s`. Reading gives the value of the file form with every default
//! written out. Setting rebuilds the file's TOML text with the new value and loads it exactly as
//! `rvdock run FILE` would ([`Scenario::from_toml_str`]): the same parser, the same validation
//! and the same error text, raised as `ValueError`. A rejected value leaves the scenario as it
//! was.

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyIndexError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rvdock::scenario::{Scenario, ScenarioError};

use crate::convert::{py_to_toml, toml_to_py};
use crate::guard;

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// `a.b[2].c` → `[Key(a), Key(b), Index(2), Key(c)]`.
fn parse_path(path: &str) -> PyResult<Vec<Seg>> {
    let bad = |why: &str| {
        PyKeyError::new_err(format!(
            "{path:?}: {why}; a field is named like \"controller.horizon\" or \"servicers[0].docking_port_m\""
        ))
    };
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err(bad("empty field name"));
        }
        out.push(Seg::Key(key.to_owned()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("unclosed ["))?;
            let idx: usize = rest[1..close]
                .trim()
                .parse()
                .map_err(|_| bad("an index must be a whole number ≥ 0"))?;
            out.push(Seg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("expected . or [ after ]"));
            }
        }
    }
    Ok(out)
}

fn path_text(segs: &[Seg]) -> String {
    let mut s = String::new();
    for g in segs {
        match g {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Why a path does not lead to a value.
fn missing(segs: &[Seg], at: usize, here: &toml::Value) -> PyErr {
    let where_ = path_text(&segs[..=at]);
    match (here, &segs[at]) {
        (toml::Value::Table(t), Seg::Key(_)) => {
            let keys: Vec<&str> = t.keys().map(String::as_str).collect();
            PyKeyError::new_err(format!(
                "{where_}: no such field here (present: {}); an optional field left at its default is absent, read it with .get()",
                keys.join(", ")
            ))
        }
        (toml::Value::Array(a), Seg::Index(_)) => {
            PyIndexError::new_err(format!("{where_}: out of range (length {})", a.len()))
        }
        (toml::Value::Array(_), Seg::Key(_)) => PyKeyError::new_err(format!(
            "{where_}: {} is an array; index it, e.g. [0]",
            path_text(&segs[..at])
        )),
        _ => PyKeyError::new_err(format!(
            "{where_}: {} is a single value, not a table or an array",
            path_text(&segs[..at])
        )),
    }
}

fn lookup<'a>(root: &'a toml::Value, segs: &[Seg]) -> PyResult<&'a toml::Value> {
    let mut here = root;
    for (i, g) in segs.iter().enumerate() {
        let next = match (here, g) {
            (toml::Value::Table(t), Seg::Key(k)) => t.get(k),
            (toml::Value::Array(a), Seg::Index(j)) => a.get(*j),
            _ => None,
        };
        here = next.ok_or_else(|| missing(segs, i, here))?;
    }
    Ok(here)
}

/// The slot that `segs` names, creating missing tables on the way; an index may be one past
/// the end (appending).
fn slot_parent<'a>(
    root: &'a mut toml::Value,
    segs: &[Seg],
) -> PyResult<(&'a mut toml::Value, Seg)> {
    let (last, init) = segs.split_last().expect("a parsed path has a segment");
    let mut here = root;
    for (i, g) in init.iter().enumerate() {
        let snapshot = here.clone();
        let next_is_index = matches!(segs[i + 1], Seg::Index(_));
        here = match (here, g) {
            (toml::Value::Table(t), Seg::Key(k)) => t.entry(k.clone()).or_insert_with(|| {
                if next_is_index {
                    toml::Value::Array(Vec::new())
                } else {
                    toml::Value::Table(toml::map::Map::new())
                }
            }),
            (toml::Value::Array(a), Seg::Index(j)) if *j < a.len() => &mut a[*j],
            _ => return Err(missing(segs, i, &snapshot)),
        };
    }
    Ok((here, last.clone()))
}

fn scenario_error(e: ScenarioError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A validated rvdock scenario.
///
/// Build one with `Scenario.paper()`, `Scenario.from_toml(path_or_text)` or
/// `Scenario.from_dict(d)`. Read and set fields by their TOML path:
///
/// ```python
/// sc = rvdock.Scenario.paper()
/// sc["controller.horizon"]            # 11
/// sc["controller.horizon"] = 12       # validated now; ValueError with the CLI's message
/// sc["servicers[0].docking_port_m"]   # [0.0, -1.2, 0.0]
/// del sc["controller.kv"]             # back to its default
/// ```
#[pyclass(name = "Scenario", module = "rvdock")]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

impl PyScenario {
    fn file_value(&self) -> PyResult<toml::Value> {
        toml::Value::try_from(&self.inner.file).map_err(|e| {
            PyValueError::new_err(format!(
                "{}: the scenario cannot be written as TOML: {e}",
                self.inner.source.display()
            ))
        })
    }

    /// Validate `v` as a whole scenario file named `source`, as the CLI loads a file.
    fn load(v: &toml::Value, source: &Path) -> PyResult<Scenario> {
        let text = toml::to_string(v).map_err(|e| {
            PyValueError::new_err(format!(
                "{}: cannot be written as TOML: {e}",
                source.display()
            ))
        })?;
        guard("Scenario", || Scenario::from_toml_str(&text, source))?.map_err(scenario_error)
    }
}

#[pymethods]
impl PyScenario {
    /// The paper scenario (`scenarios/paper.toml`, embedded in the package).
    #[staticmethod]
    fn paper() -> Self {
        Self {
            inner: Scenario::paper(),
        }
    }

    /// A scenario from a TOML file or TOML text.
    ///
    /// `path_or_text` is a path (`str` or `os.PathLike`) or the TOML text itself; a `str`
    /// holding a newline or an `=` is taken as text (pass a `pathlib.Path` for a file whose
    /// name holds an `=`). Raises `ValueError` with the CLI's
    /// message (file, field, value, reason) when the scenario is invalid, `OSError` when the
    /// file cannot be read.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path_or_text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let as_text = if path_or_text.is_instance_of::<PyString>() {
            let s: String = path_or_text.extract()?;
            if s.contains('\n') || s.contains('=') {
                Some(s)
            } else {
                None
            }
        } else {
            None
        };
        let inner = match as_text {
            Some(text) => guard("Scenario.from_toml", || {
                Scenario::from_toml_str(&text, Path::new("<string>"))
            })?,
            None => {
                let fspath = py
                    .import("os")?
                    .call_method1("fspath", (path_or_text,))
                    .map_err(|_| {
                        PyTypeError::new_err(
                            "path_or_text: expected a path (str or os.PathLike) or TOML text",
                        )
                    })?;
                let path = PathBuf::from(fspath.extract::<String>().map_err(|_| {
                    PyTypeError::new_err("path_or_text: a bytes path is not supported")
                })?);
                let r = py.detach(|| guard("Scenario.from_toml", || Scenario::from_file(&path)))?;
                if let Err(ScenarioError::Io { file, source }) = &r {
                    return Err(pyo3::exceptions::PyOSError::new_err(format!(
                        "{}: cannot read the scenario: {source}",
                        file.display()
                    )));
                }
                r
            }
        };
        Ok(Self {
            inner: inner.map_err(scenario_error)?,
        })
    }

    /// A scenario from a dict of the file's tables (as `to_dict()` gives); `source` names it
    /// in error messages.
    #[staticmethod]
    #[pyo3(signature = (d, source = "<dict>"))]
    fn from_dict(d: &Bound<'_, PyDict>, source: &str) -> PyResult<Self> {
        let v = py_to_toml(d.as_any(), "scenario", None)?;
        Ok(Self {
            inner: Self::load(&v, Path::new(source))?,
        })
    }

    /// The scenario as TOML text, every default written out (what `rvdock run` writes as
    /// `scenario.toml`).
    fn to_toml(&self) -> PyResult<String> {
        self.inner.try_to_toml().map_err(scenario_error)
    }

    /// The scenario as a dict of the file's tables, every default written out.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        toml_to_py(py, &self.file_value()?)
    }

    /// A copy that can be changed without changing this one.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// The value of the field at `path` (a TOML path such as `"controller.horizon"`).
    /// `KeyError` (`IndexError`) when there is no such field (index).
    fn __getitem__<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let segs = parse_path(path)?;
        let v = self.file_value()?;
        toml_to_py(py, lookup(&v, &segs)?)
    }

    /// The value at `path`, or `default` when the field is absent (an optional field left at
    /// its default, e.g. `controller.kv` or `servicers[0].mass_kg`).
    #[pyo3(signature = (path, default = None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        path: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        match self.__getitem__(py, path) {
            Ok(v) => Ok(v),
            Err(e)
                if e.is_instance_of::<PyKeyError>(py) || e.is_instance_of::<PyIndexError>(py) =>
            {
                Ok(default.unwrap_or_else(|| py.None().into_bound(py)))
            }
            Err(e) => Err(e),
        }
    }

    /// Set the field at `path` to `value` and validate the whole scenario, as the CLI
    /// validates a file. `ValueError` with the CLI's message when it is rejected; the scenario
    /// is then unchanged.
    fn __setitem__(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let segs = parse_path(path)?;
        let mut root = self.file_value()?;
        let like = lookup(&root, &segs).ok().cloned();
        let new = py_to_toml(value, path, like.as_ref())?;
        {
            let (parent, last) = slot_parent(&mut root, &segs)?;
            match (parent, last) {
                (toml::Value::Table(t), Seg::Key(k)) => {
                    t.insert(k, new);
                }
                (toml::Value::Array(a), Seg::Index(j)) if j < a.len() => a[j] = new,
                (toml::Value::Array(a), Seg::Index(j)) if j == a.len() => a.push(new),
                (toml::Value::Array(a), Seg::Index(_)) => {
                    return Err(PyIndexError::new_err(format!(
                        "{path}: out of range (length {}; the next index appends)",
                        a.len()
                    )))
                }
                _ => {
                    return Err(PyKeyError::new_err(format!(
                        "{path}: the parent is not a table or an array"
                    )))
                }
            }
        }
        self.inner = Self::load(&root, &self.inner.source)?;
        Ok(())
    }

    /// Remove the field at `path`: an optional field returns to its default (a required one
    /// is a `ValueError`, as a file without it would be).
    fn __delitem__(&mut self, path: &str) -> PyResult<()> {
        let segs = parse_path(path)?;
        let mut root = self.file_value()?;
        lookup(&root, &segs)?;
        {
            let (parent, last) = slot_parent(&mut root, &segs)?;
            match (parent, last) {
                (toml::Value::Table(t), Seg::Key(k)) => {
                    t.remove(&k);
                }
                (toml::Value::Array(a), Seg::Index(j)) => {
                    a.remove(j);
                }
                _ => unreachable!("lookup found the field"),
            }
        }
        self.inner = Self::load(&root, &self.inner.source)?;
        Ok(())
    }

    fn __contains__(&self, path: &str) -> PyResult<bool> {
        let segs = parse_path(path)?;
        Ok(lookup(&self.file_value()?, &segs).is_ok())
    }

    /// The scenario name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Where the scenario came from, as error messages name it.
    #[getter]
    fn source(&self) -> String {
        self.inner.source.display().to_string()
    }

    /// The servicers' 1-based ids, in file order.
    #[getter]
    fn servicer_ids(&self) -> Vec<usize> {
        self.inner.servicers.iter().map(|s| s.id).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}: {} servicers, {} obstacles, {} s, from {})",
            self.inner.name,
            self.inner.servicers.len(),
            self.inner.obstacles.len(),
            self.inner.sim.duration_s,
            self.inner.source.display()
        )
    }
}
