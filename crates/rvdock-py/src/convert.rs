//! Conversions between Python objects and rvdock's types, each naming the argument it checks.
//!
//! - array-likes (lists, tuples, NumPy arrays of any numeric dtype) to `Vector3` and
//!   `Rotation3`, with the shape and, where asked, finiteness checked;
//! - `Vec<f64>` and friends to NumPy arrays;
//! - TOML values to and from Python values (the scenario's field access).

use nalgebra::{Matrix3, Rotation3, Vector3};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Largest deviation of `RᵀR` from `I` accepted for an attitude matrix.
pub const ORTHONORMAL_TOL: f64 = 1e-6;

/// The name of `obj`'s type, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".to_owned())
}

/// `obj` as a float64 array of any shape, or a `TypeError` naming `name` and `expected`.
fn as_f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    expected: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let type_error = || {
        PyTypeError::new_err(format!(
            "{name}: expected {expected}, got {}",
            type_name(obj)
        ))
    };
    if obj.is_none() || obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Err(type_error());
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        return Ok(a);
    }
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, np.getattr("float64")?))
        .map_err(|_| type_error())?;
    arr.extract::<PyReadonlyArrayDyn<'py, f64>>()
        .map_err(|_| type_error())
}

/// A 3-vector from an array-like of three numbers. With `finite`, NaN and infinities are a
/// `ValueError`.
pub fn vec3(obj: &Bound<'_, PyAny>, name: &str, finite: bool) -> PyResult<Vector3<f64>> {
    let expected = "an array of 3 numbers";
    let a = as_f64_array(obj, name, expected)?;
    if a.shape() != [3] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected {expected} (shape (3,)), got shape {:?}",
            a.shape()
        )));
    }
    let v = a.as_array();
    let out = Vector3::new(v[[0]], v[[1]], v[[2]]);
    if finite {
        require_finite3(name, &out)?;
    }
    Ok(out)
}

/// A rotation matrix from a 3×3 array-like: orthonormal within [`ORTHONORMAL_TOL`] with
/// determinant +1. A matrix holding a NaN or an infinity is returned as it is when `finite` is
/// false (the navigation guard of the agent rejects it), a `ValueError` otherwise.
pub fn rotation(obj: &Bound<'_, PyAny>, name: &str, finite: bool) -> PyResult<Rotation3<f64>> {
    let expected = "a 3x3 rotation matrix";
    let a = as_f64_array(obj, name, expected)?;
    if a.shape() != [3, 3] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected {expected} (shape (3, 3)), got shape {:?}",
            a.shape()
        )));
    }
    let v = a.as_array();
    let m = Matrix3::from_fn(|i, k| v[[i, k]]);
    if m.iter().all(|x| x.is_finite()) {
        let dev = (m.transpose() * m - Matrix3::identity()).amax();
        if dev > ORTHONORMAL_TOL || m.determinant() <= 0.0 {
            return Err(PyValueError::new_err(format!(
                "{name}: not a rotation matrix (max |RᵀR − I| = {dev:.3e}, det = {:.6}); \
                 expected an orthonormal matrix with determinant +1",
                m.determinant()
            )));
        }
    } else if finite {
        return Err(PyValueError::new_err(format!(
            "{name}: every entry must be finite"
        )));
    }
    Ok(Rotation3::from_matrix_unchecked(m))
}

/// A finite float.
pub fn finite(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: must be finite, got {v}"
        )))
    }
}

/// A finite float > 0.
pub fn positive(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: must be a finite number > 0, got {v}"
        )))
    }
}

fn require_finite3(name: &str, v: &Vector3<f64>) -> PyResult<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: every component must be finite, got [{}, {}, {}]",
            v.x, v.y, v.z
        )))
    }
}

/// A NumPy float64 array of `v`.
pub fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

/// A NumPy float64 array of a 3-vector.
pub fn array3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyAny> {
    array(py, v.as_slice())
}

/// A NumPy (3, 3) float64 array of a rotation matrix.
pub fn matrix3<'py>(py: Python<'py>, r: &Rotation3<f64>) -> PyResult<Bound<'py, PyAny>> {
    let m = r.matrix();
    let rows: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |k| m[(i, k)]))
        .collect();
    Ok(PyArray1::from_vec(py, rows).reshape([3, 3])?.into_any())
}

/// A NumPy array of strings (dtype `<U…`).
pub fn str_array<'py>(py: Python<'py>, v: Vec<&str>) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("array", (PyList::new(py, v)?,))
}

/// A JSON text (as rvdock writes `summary.json`) as Python objects, through Python's `json`.
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A TOML value as a Python value: tables as `dict`, arrays as `list`.
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value as a TOML value for the field `path`. Where the field now holds a float
/// (`like`), an integer becomes a float (`horizon = 12` stays an integer, `duration_s = 30`
/// becomes `30.0`), also inside arrays. NumPy arrays and scalars are taken through `tolist()`.
/// `None` is not a value (deleting a field restores its default).
pub fn py_to_toml(
    obj: &Bound<'_, PyAny>,
    path: &str,
    like: Option<&toml::Value>,
) -> PyResult<toml::Value> {
    let want_float = matches!(like, Some(toml::Value::Float(_)));
    if obj.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{path}: None is not a scenario value (delete the field to restore its default)"
        )));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj.extract().map_err(|_| {
            PyValueError::new_err(format!("{path}: integer out of the 64-bit range"))
        })?;
        return Ok(if want_float {
            toml::Value::Float(i as f64)
        } else {
            toml::Value::Integer(i)
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyDict>() {
        let d = obj.cast::<PyDict>()?;
        let like_t = like.and_then(toml::Value::as_table);
        let mut t = toml::map::Map::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{path}: table keys must be strings")))?;
            if x.is_none() {
                continue;
            }
            let sub = format!("{path}.{k}");
            let v = py_to_toml(&x, &sub, like_t.and_then(|lt| lt.get(&k)))?;
            t.insert(k, v);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let like_a = like.and_then(toml::Value::as_array);
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, x)| {
                let x = x?;
                let sub = format!("{path}[{i}]");
                let l = like_a.and_then(|a| a.get(i).or_else(|| a.first()));
                py_to_toml(&x, &sub, l)
            })
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.hasattr("tolist")? {
            return py_to_toml(&plain, path, like);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{path}: expected a number, a bool, a string, a list or a dict, got {}",
        type_name(obj)
    )))
}
