//! `Result`: a read-only record whose fields are attributes (`r.W_star`) and items
//! (`r["W_star"]`), for the results that have no class of their own.

use pyo3::exceptions::{PyAttributeError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A result with its fields as attributes; `to_dict()` gives them as a dict.
#[pyclass(name = "Result", module = "crackdamp", frozen)]
pub struct Record {
    kind: String,
    fields: Py<PyDict>,
}

impl Record {
    /// A record named `kind` (its repr) holding `fields`.
    pub fn new(kind: &str, fields: Bound<'_, PyDict>) -> Self {
        Record {
            kind: kind.to_string(),
            fields: fields.unbind(),
        }
    }
}

#[pymethods]
impl Record {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.fields
            .bind(py)
            .get_item(name)?
            .ok_or_else(|| PyAttributeError::new_err(format!("{} has no field `{name}`", self.kind)))
    }

    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.fields
            .bind(py)
            .get_item(name)?
            .ok_or_else(|| PyKeyError::new_err(name.to_string()))
    }

    fn __contains__(&self, py: Python<'_>, name: &str) -> PyResult<bool> {
        self.fields.bind(py).contains(name)
    }

    fn __dir__<'py>(&self, py: Python<'py>) -> Bound<'py, PyList> {
        self.fields.bind(py).keys()
    }

    /// The field names.
    fn keys<'py>(&self, py: Python<'py>) -> Bound<'py, PyList> {
        self.fields.bind(py).keys()
    }

    /// The fields as a new dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.fields.bind(py).copy()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let keys: Vec<String> = self
            .fields
            .bind(py)
            .keys()
            .iter()
            .map(|k| k.to_string())
            .collect();
        Ok(format!("{}({})", self.kind, keys.join(", ")))
    }
}
