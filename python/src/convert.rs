//! Every conversion between the library's matrices and vectors and NumPy arrays, in one
//! place: a change of the library's linear-algebra types changes this file only.
//!
//! NumPy arrays are C-ordered (row-major) float64; the library's dense matrices are
//! column-major. Copies are O(size) and happen once per call, outside the solvers.

use crate::errors::invalid;
use crackdamp::dense::{Col, Mat};
use crackdamp::solver::TraceRow;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A 1-D float64 array-like (NumPy array, list, tuple) as a `Vec<f64>`.
pub type Vector<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
/// A 2-D float64 array-like as rows.
pub type Matrix<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// The values of a 1-D array-like.
pub fn vec_from(a: &Vector<'_>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// A 1-D array-like as a library vector.
pub fn dvector_from(a: &Vector<'_>) -> Col<f64> {
    let v = a.as_array();
    Col::from_fn(v.len(), |i| v[i])
}

/// A 2-D array-like as a library matrix (row `i`, column `j` of the array is entry `(i, j)`).
pub fn dmatrix_from(a: &Matrix<'_>) -> Mat<f64> {
    let v = a.as_array();
    let (r, c) = v.dim();
    Mat::from_fn(r, c, |i, j| v[[i, j]])
}

/// A library matrix as a C-ordered `(rows, cols)` NumPy array.
pub fn matrix_to_py<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    let arr = numpy::ndarray::Array2::from_shape_fn((r, c), |(i, j)| m[(i, j)]);
    PyArray2::from_owned_array(py, arr)
}

/// A library vector as a NumPy array.
pub fn dvector_to_py<'py>(py: Python<'py>, v: &Col<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, v.iter().copied())
}

/// A slice as a NumPy array.
pub fn slice_to_py<'py, T: numpy::Element + Copy>(py: Python<'py>, v: &[T]) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_slice(py, v)
}

/// Rows of equal length `width` (`(rows.len(), width)` array) from a row accessor.
pub fn rows_to_py<'py>(
    py: Python<'py>,
    rows: usize,
    width: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    let arr = numpy::ndarray::Array2::from_shape_fn((rows, width), |(i, j)| at(i, j));
    PyArray2::from_owned_array(py, arr)
}

/// An `(M, k)` array-like as rows of `k` numbers, refusing any other width (naming `name`).
pub fn fixed_rows(a: &Matrix<'_>, k: usize, name: &str) -> PyResult<Vec<Vec<f64>>> {
    let v = a.as_array();
    let (r, c) = v.dim();
    if c != k {
        return Err(invalid(name, format!("must have shape (M, {k}), got ({r}, {c})")));
    }
    Ok(v.rows().into_iter().map(|row| row.to_vec()).collect())
}

/// The trace of a run as arrays: `g`, `dissipation` (E,), `v`, `w`, `Q`, `P` (E, N) and
/// `state` (E, N) one-letter node states.
pub fn trace_to_py<'py>(py: Python<'py>, rows: &[TraceRow], n: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let e = rows.len();
    d.set_item("g", PyArray1::from_iter(py, rows.iter().map(|r| r.g)))?;
    d.set_item(
        "dissipation",
        PyArray1::from_iter(py, rows.iter().map(|r| r.dissipation)),
    )?;
    d.set_item("v", rows_to_py(py, e, n, |i, j| rows[i].x[j]))?;
    d.set_item("w", rows_to_py(py, e, n, |i, j| rows[i].x[n + j]))?;
    d.set_item("Q", rows_to_py(py, e, n, |i, j| rows[i].forces[j]))?;
    d.set_item("P", rows_to_py(py, e, n, |i, j| rows[i].forces[n + j]))?;
    let states: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.states.iter().map(|s| s.code().to_string()).collect())
        .collect();
    let np = py.import("numpy")?;
    d.set_item("state", np.call_method1("array", (states,))?)?;
    Ok(d)
}

/// A JSON value (the library's serialised results) as plain Python objects: objects →
/// `dict`, arrays of numbers → float64 NumPy arrays, other arrays → `list`.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (_, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_f64()) => {
            PyArray1::from_iter(py, a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN))).into_any()
        }
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value (dict, list, str, numbers, bool, None, NumPy arrays via `tolist`) as JSON.
pub fn py_to_json(v: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString, PyTuple};
    use serde_json::Value;
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(Value::from(v.extract::<i64>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut o = serde_json::Map::new();
        for (k, x) in d.iter() {
            o.insert(k.str()?.extract::<String>()?, py_to_json(&x)?);
        }
        return Ok(Value::Object(o));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for x in v.try_iter()? {
            out.push(py_to_json(&x?)?);
        }
        return Ok(Value::Array(out));
    }
    if v.hasattr("tolist")? {
        return py_to_json(&v.call_method0("tolist")?);
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "cannot convert {} to a configuration value",
        v.get_type().name()?
    )))
}
