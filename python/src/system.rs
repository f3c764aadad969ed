//! `System`: a bare discrete frictional system (stiffness, friction, mean load,
//! amplitude), e.g. assembled by a finite-element code, or built from a crack set.

use crate::convert::{Matrix, Vector, dmatrix_from, dvector_from, dvector_to_py, matrix_to_py, slice_to_py};
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from};
use crate::errors::{OrPy, invalid};
use crackdamp::system::{Coupling, FrictionSystem};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::path::PathBuf;

/// `"full"` / `"none"` as a [`Coupling`].
pub fn coupling_from(s: &str) -> PyResult<Coupling> {
    match s {
        "full" => Ok(Coupling::Full),
        "none" => Ok(Coupling::None),
        _ => Err(invalid(
            "coupling",
            format!("expected \"full\" or \"none\", got \"{s}\""),
        )),
    }
}

/// The discrete system `[Q; P] = F0 + λ g F1 + Ks [v; w]` with N nodes: a symmetric
/// positive definite `(2N, 2N)` stiffness (rows forces `[Q; P]`, columns unknowns
/// `[v; w]`), friction per node (a number or N numbers), mean load and amplitude (2N).
#[pyclass(name = "System", module = "crackdamp", frozen)]
#[derive(Clone)]
pub struct PySystem {
    /// The library's system.
    pub sys: FrictionSystem,
}

#[pymethods]
impl PySystem {
    #[new]
    fn py_new(
        stiffness: Matrix<'_>,
        friction: &Bound<'_, PyAny>,
        mean_load: Vector<'_>,
        amplitude: Vector<'_>,
    ) -> PyResult<Self> {
        let k = dmatrix_from(&stiffness);
        let n = k.nrows() / 2;
        let friction: Vec<f64> = match friction.extract::<f64>() {
            Ok(f) => vec![f; n],
            Err(_) => friction
                .extract::<Vec<f64>>()
                .map_err(|_| invalid("friction", "expected a number or N numbers"))?,
        };
        let sys =
            FrictionSystem::new(k, friction, dvector_from(&mean_load), dvector_from(&amplitude)).py()?;
        Ok(PySystem { sys })
    }

    /// Read a system JSON `{"stiffness","friction","mean_load","amplitude"}` (the CLI's
    /// `--system` file).
    #[staticmethod]
    fn from_json(path: PathBuf) -> PyResult<Self> {
        Ok(PySystem {
            sys: FrictionSystem::read_json(&path).py()?,
        })
    }

    /// The system of a crack set under a load case (Eqs. 24–40), with `coupling` "full"
    /// (Ks) or "none" (diagonal only).
    #[staticmethod]
    #[pyo3(signature = (
        cracks, *, friction = None, s0 = None, s1 = None, p0 = None, case = None, coupling = "full",
        material = None, mu = None, nu = None, plane = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn from_cracks(
        py: Python<'_>,
        cracks: &Bound<'_, PyAny>,
        friction: Option<f64>,
        s0: Option<&Bound<'_, PyAny>>,
        s1: Option<&Bound<'_, PyAny>>,
        p0: Option<f64>,
        case: Option<PyRef<'_, PyLoadCase>>,
        coupling: &str,
        material: Option<PyRef<'_, PyMaterial>>,
        mu: Option<f64>,
        nu: Option<f64>,
        plane: Option<&str>,
    ) -> PyResult<Self> {
        let set = cracks_from(cracks)?;
        let mat = material_from(material.as_deref(), mu, nu, plane)?;
        let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
        let coupling = coupling_from(coupling)?;
        let sys = py
            .detach(|| FrictionSystem::from_load_case(&set, &mat, &case, coupling))
            .py()?;
        Ok(PySystem { sys })
    }

    /// Write the system JSON that `from_json` (and `crackdamp cycle --system`) reads.
    fn to_json(&self, path: PathBuf) -> PyResult<()> {
        let text = serde_json::to_string(&self.sys.to_json()).expect("JSON values always serialise");
        std::fs::write(&path, text)
            .map_err(|e| crate::errors::error(format!("cannot write {}: {e}", path.display())))
    }

    /// Number of nodes N.
    #[getter]
    fn n(&self) -> usize {
        self.sys.n()
    }
    /// The `(2N, 2N)` stiffness Ks.
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_py(py, &self.sys.stiffness)
    }
    /// Friction coefficient per node (N).
    #[getter]
    fn friction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        slice_to_py(py, &self.sys.friction)
    }
    /// Mean load F0 (2N).
    #[getter]
    fn mean_load<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvector_to_py(py, &self.sys.mean_load)
    }
    /// Load amplitude F1 (2N).
    #[getter]
    fn amplitude<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvector_to_py(py, &self.sys.amplitude)
    }

    fn __repr__(&self) -> String {
        format!("System(n={})", self.sys.n())
    }
}
