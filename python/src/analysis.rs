//! `stiffness`, `elastic` and `uncoupled`: the CLI's commands of the same names, each one
//! library call between argument parsing and result conversion.

use crate::convert::{json_to_py, matrix_to_py, slice_to_py};
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from, stress_from};
use crate::errors::{OrPy, check_positive, error, input_error, invalid};
use crate::model::{ModesArg, no_compare, selection_from};
use crate::record::Record;
use crackdamp::elastic::{MatrixKind, OpenCracksError};
use crackdamp::galerkin::{CrackModel, Faces, choose_layout, mode_stiffness_for, nodes::node_stiffness};
use crackdamp::influence::{stiffness_raw_checked, symmetric_part};
use crackdamp::models::{ElasticReport, ElasticSettings};
use crackdamp::system::Coupling;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The raw stiffness K and its symmetric part Ks (Eqs. 24–39) of a crack set, as two
/// `(2N, 2N)` arrays (rows forces `[Q; P]`, columns unknowns `[v; w]`). With
/// `model="galerkin"`: the mode stiffness and the node stiffness of the higher-order
/// model, two `(2T, 2T)` arrays (`T = Σ M_j`; mode amplitudes, and node jumps, in crack
/// order), as `crackdamp stiffness --model galerkin --json`.
#[pyfunction]
#[pyo3(signature = (
    cracks, material = None, *, mu = None, nu = None, plane = None,
    model = "first-order", modes = ModesArg::auto(), mode_tol = 1e-6, compare_models = false
))]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn stiffness<'py>(
    py: Python<'py>,
    cracks: &Bound<'py, PyAny>,
    material: Option<PyRef<'py, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
    model: &str,
    modes: ModesArg,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
    let sel = selection_from(model, modes.0.bind(py), mode_tol, compare_models)?;
    no_compare(&sel, "stiffness")?;
    if let CrackModel::Galerkin(opts) = sel.model {
        let (k_mode, k_node) = py
            .detach(|| {
                let layout = choose_layout(&set, &mat, opts.modes, Coupling::Full)?;
                let k_mode = mode_stiffness_for(&set, &mat, &layout, opts.projection, Coupling::Full)?;
                let k_node = node_stiffness(&layout, &k_mode);
                Ok::<_, crackdamp::error::InputError>((k_mode, k_node))
            })
            .py()?;
        return Ok((matrix_to_py(py, &k_mode), matrix_to_py(py, &k_node)));
    }
    let n = set.len();
    crackdamp::numerics::check_dense(
        &format!("the raw and symmetric 2N×2N stiffness (N = {n})"),
        crackdamp::numerics::dense_matrix_bytes(2 * n, 2 * n, 2),
    )
    .py()?;
    let (raw, sym) = py
        .detach(|| {
            stiffness_raw_checked(&set, &mat, None).map(|raw| {
                let sym = symmetric_part(&raw);
                (raw, sym)
            })
        })
        .py()?;
    Ok((matrix_to_py(py, &raw), matrix_to_py(py, &sym)))
}

/// The response to a remote `stress` (sxx, sxy, syy) of open (traction-free) or closed
/// (frictionless contact, `faces="closed"`) cracks, as `crackdamp elastic --json`:
/// `model`, `faces`, per crack `v`, `w`, `sif` (`KI_plus`, `KII_plus`, `KI_minus`,
/// `KII_minus`) and `sif_kind`; `modes` on the higher-order model; `shear_traction`,
/// `normal_traction` on the first-order model with open faces; with `area`, the cracks'
/// `compliance`; with `compare_models=True`, `compare` (both models' jumps and compliance).
#[pyfunction]
#[pyo3(signature = (
    cracks, stress, *, matrix = "symmetric", faces = "open", area = None, material = None, mu = None,
    nu = None, plane = None, model = "first-order", modes = ModesArg::auto(), mode_tol = 1e-6,
    compare_models = false
))]
#[allow(clippy::too_many_arguments)]
pub fn elastic(
    py: Python<'_>,
    cracks: &Bound<'_, PyAny>,
    stress: &Bound<'_, PyAny>,
    matrix: &str,
    faces: &str,
    area: Option<f64>,
    material: Option<PyRef<'_, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
    model: &str,
    modes: ModesArg,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<Record> {
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
    let s = stress_from(stress, "stress")?;
    let kind = match matrix {
        "raw" => MatrixKind::Raw,
        "symmetric" => MatrixKind::Symmetric,
        _ => {
            return Err(invalid(
                "matrix",
                format!("expected \"raw\" or \"symmetric\", got \"{matrix}\""),
            ));
        }
    };
    let faces: Faces = match faces {
        "open" => Faces::Open,
        "closed" => Faces::Closed,
        _ => {
            return Err(invalid(
                "faces",
                format!("expected \"open\" or \"closed\", got \"{faces}\""),
            ));
        }
    };
    let area = area.map(|x| check_positive("area", x)).transpose()?;
    let settings = ElasticSettings {
        selection: selection_from(model, modes.0.bind(py), mode_tol, compare_models)?,
        faces,
        matrix: kind,
        area,
    };
    let r = py
        .detach(|| ElasticReport::solve(&set, &mat, &s, &settings, None))
        .map_err(|e| match e {
            OpenCracksError::Input(e) => input_error(e),
            e => error(e.to_string()),
        })?;
    crate::model::warn_capped(py, &r.modes_capped)?;
    let out = serde_json::to_value(&r).expect("serialisable");
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    if let Some(c) = r.compliance {
        d.set_item("compliance", crate::convert::rows_to_py(py, 3, 3, |i, j| c[i][j]))?;
    }
    Ok(Record::new("ElasticResult", d))
}

/// The uncoupled dissipation (Appendix A, Eq. 44) summed over the cracks: `W`, `W_star`,
/// `per_crack`, `branches`, `lambda_uncoupled`, `lambda_zero_dissipation`, `notes`.
#[pyfunction]
#[pyo3(signature = (
    cracks, *, friction = None, s0 = None, s1 = None, lambda_ = None, p0 = None, case = None,
    material = None, mu = None, nu = None, plane = None,
    model = "first-order", modes = ModesArg::auto(), mode_tol = 1e-6, compare_models = false
))]
#[allow(clippy::too_many_arguments)]
pub fn uncoupled(
    py: Python<'_>,
    cracks: &Bound<'_, PyAny>,
    friction: Option<f64>,
    s0: Option<&Bound<'_, PyAny>>,
    s1: Option<&Bound<'_, PyAny>>,
    lambda_: Option<f64>,
    p0: Option<f64>,
    case: Option<PyRef<'_, PyLoadCase>>,
    material: Option<PyRef<'_, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
    model: &str,
    modes: ModesArg,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<Record> {
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
    let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
    let sel = selection_from(model, modes.0.bind(py), mode_tol, compare_models)?;
    no_compare(&sel, "uncoupled")?;
    // Each crack alone under a uniform remote stress slips as a whole with any number of
    // modes, so the higher-order model's uncoupled W_j is Eq. (44) for every M (as the CLI).
    let galerkin_modes = match sel.model {
        CrackModel::Galerkin(o) => Some(
            choose_layout(&set, &mat, o.modes, Coupling::None)
                .py()?
                .all_modes()
                .to_vec(),
        ),
        CrackModel::FirstOrder => None,
    };
    let lambda = lambda_.ok_or_else(|| error("lambda_ is required"))?;
    let r = py
        .detach(|| crackdamp::uncoupled::dissipation(&set, &mat, &case, lambda))
        .py()?;
    let d = PyDict::new(py);
    d.set_item("W", r.w_total)?;
    d.set_item("W_star", r.w_star)?;
    d.set_item("per_crack", slice_to_py(py, &r.per_crack))?;
    let branches: Vec<&str> = r.branches.iter().map(|b| b.name()).collect();
    d.set_item("branches", branches)?;
    d.set_item("lambda_uncoupled", r.lambda_uncoupled)?;
    d.set_item("lambda_zero_dissipation", r.lambda_zero_dissipation)?;
    d.set_item("notes", r.notes.clone())?;
    if let Some(m) = galerkin_modes {
        d.set_item("model", "galerkin")?;
        d.set_item("modes", m)?;
    }
    Ok(Record::new("UncoupledResult", d))
}
