//! `stiffness`, `elastic`, `uncoupled` and `shakedown`: the CLI's commands of the same
//! names, each one library call between argument parsing and result conversion.

use crate::convert::{json_to_py, matrix_to_py, slice_to_py};
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from, stress_from};
use crate::errors::{OrPy, check_positive, error, input_error, invalid};
use crate::record::Record;
use crate::system::{PySystem, coupling_from};
use crackdamp::elastic::{MatrixKind, OpenCracks, OpenCracksError};
use crackdamp::ensemble::{initial_slips, run_ensemble, summarise};
use crackdamp::influence::{stiffness_raw_checked, symmetric_part};
use crackdamp::shakedown::{
    BoundsOptions, BoundsProblem, ModelChoice, bounds, check_dense_memory, check_verify_size, choose_model,
    verify_lambdas,
};
use crackdamp::solver::auto::BoundsModel;
use crackdamp::solver::cycle::CycleOptions;
use crackdamp::system::FrictionSystem;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The raw stiffness K and its symmetric part Ks (Eqs. 24–39) of a crack set, as two
/// `(2N, 2N)` arrays (rows forces `[Q; P]`, columns unknowns `[v; w]`).
#[pyfunction]
#[pyo3(signature = (cracks, material = None, *, mu = None, nu = None, plane = None))]
#[allow(clippy::type_complexity)]
pub fn stiffness<'py>(
    py: Python<'py>,
    cracks: &Bound<'py, PyAny>,
    material: Option<PyRef<'py, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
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

/// The open-crack response `K x = −F^w` to a remote `stress` (sxx, sxy, syy): per crack
/// `v`, `w`, `shear_traction`, `normal_traction`; with `area`, the cracks' compliance.
#[pyfunction]
#[pyo3(signature = (cracks, stress, *, matrix = "symmetric", area = None, material = None, mu = None, nu = None, plane = None))]
#[allow(clippy::too_many_arguments)]
pub fn elastic(
    py: Python<'_>,
    cracks: &Bound<'_, PyAny>,
    stress: &Bound<'_, PyAny>,
    matrix: &str,
    area: Option<f64>,
    material: Option<PyRef<'_, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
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
    let area = area.map(|x| check_positive("area", x)).transpose()?;
    let (r, compliance) = py.detach(|| {
        let solver = OpenCracks::try_new(&set, &mat, kind, None).map_err(|e| match e {
            OpenCracksError::Input(e) => input_error(e),
            e => error(e.to_string()),
        })?;
        let r = solver.try_solve(&s).map_err(input_error)?;
        Ok::<_, PyErr>((r, area.map(|a| solver.compliance(a))))
    })?;
    let out = serde_json::to_value(&r).expect("serialisable");
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    if let Some(c) = compliance {
        d.set_item("compliance", crate::convert::rows_to_py(py, 3, 3, |i, j| c[i][j]))?;
        d.set_item(
            "compliance_order",
            "rows eps_xx, eps_yy, 2 eps_xy; columns S_xx, S_yy, S_xy",
        )?;
    }
    Ok(Record::new("ElasticResult", d))
}

/// The uncoupled dissipation (Appendix A, Eq. 44) summed over the cracks: `W`, `W_star`,
/// `per_crack`, `branches`, `lambda_uncoupled`, `lambda_zero_dissipation`, `notes`.
#[pyfunction]
#[pyo3(signature = (
    cracks, *, friction = None, s0 = None, s1 = None, lambda_ = None, p0 = None, case = None,
    material = None, mu = None, nu = None, plane = None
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
) -> PyResult<Record> {
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
    let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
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
    Ok(Record::new("UncoupledResult", d))
}

/// Shakedown bounds λ1 ≤ λ2 (§4.2) of a crack set or a bare `system`: the fields of the
/// CLI's `crackdamp shakedown --json` (`lambda1`, `lambda2`, `lambda_uncoupled`, `status`,
/// ...). A bound the solver could not certify is reported in `status`
/// ("solver_failed"), not raised. With `verify = K`, each of the library's check values of
/// λ ([`verify_lambdas`]) also runs K cycles from random admissible slips (seeded by
/// `seed`) and reports the fraction that keeps dissipating, in `verify`.
#[pyfunction]
#[pyo3(signature = (
    cracks = None, *, system = None, friction = None, s0 = None, s1 = None, p0 = None, case = None,
    coupling = None, verify = 0, seed = 20110101, method = "auto", eps = None, gap = None,
    material = None, mu = None, nu = None, plane = None
))]
#[allow(clippy::too_many_arguments)]
pub fn shakedown(
    py: Python<'_>,
    cracks: Option<&Bound<'_, PyAny>>,
    system: Option<PyRef<'_, PySystem>>,
    friction: Option<f64>,
    s0: Option<&Bound<'_, PyAny>>,
    s1: Option<&Bound<'_, PyAny>>,
    p0: Option<f64>,
    case: Option<PyRef<'_, PyLoadCase>>,
    coupling: Option<&str>,
    verify: usize,
    seed: u64,
    method: &str,
    eps: Option<f64>,
    gap: Option<f64>,
    material: Option<PyRef<'_, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
) -> PyResult<Record> {
    let choice = match method {
        "auto" => ModelChoice::Auto,
        "dense" => ModelChoice::Dense,
        "large-n" => ModelChoice::LargeN,
        _ => {
            return Err(invalid(
                "method",
                format!("expected \"auto\", \"dense\" or \"large-n\", got \"{method}\""),
            ));
        }
    };
    let options = |model: BoundsModel| -> PyResult<BoundsOptions> {
        let mut opts = BoundsOptions {
            model: choice,
            ..Default::default()
        };
        if model == BoundsModel::Dense {
            if eps.is_some() || gap.is_some() {
                return Err(error(
                    "eps and gap belong to the sparse operator's lambda2; they apply only with method large-n \
                     (or auto above 2000 cracks)",
                ));
            }
            return Ok(opts);
        }
        if let Some(e) = eps {
            opts.large_n.eps = check_positive("eps", e)?;
        }
        if let Some(g) = gap {
            opts.large_n.gap = g;
        }
        opts.large_n.validate().py()?;
        Ok(opts)
    };
    let b: (_, Option<FrictionSystem>) = if let Some(system) = system {
        if cracks.is_some() {
            return Err(error("cracks cannot be used with system: give one of them"));
        }
        for (given, name) in [
            (friction.is_some() || case.is_some(), "friction"),
            (s0.is_some(), "s0"),
            (s1.is_some(), "s1"),
            (p0.is_some(), "p0"),
            (coupling.is_some(), "coupling"),
            (
                material.is_some() || mu.is_some() || nu.is_some() || plane.is_some(),
                "material",
            ),
        ] {
            if given {
                return Err(error(format!(
                    "{name} cannot be used with system: the system holds its stiffness, friction and loads"
                )));
            }
        }
        let opts = options(BoundsModel::Dense)?;
        let sys = system.sys.clone();
        let b = py.detach(|| bounds(BoundsProblem::System(&sys), &opts)).py()?;
        (b, Some(sys))
    } else {
        let cracks = cracks.ok_or_else(|| error("cracks is required (or system)"))?;
        let set = cracks_from(cracks)?;
        let material = material_from(material.as_deref(), mu, nu, plane)?;
        let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
        let coupling = coupling_from(coupling.unwrap_or("full"))?;
        let model = choose_model(set.len(), choice);
        let opts = options(model.model)?;
        if verify > 0 {
            if model.model == BoundsModel::LargeN {
                return Err(error(format!(
                    "verify runs the dense evolution and is available with the dense model only (N ≤ 2000 or \
                     method dense); this run uses the sparse operator ({})",
                    model.reason
                )));
            }
            check_dense_memory(set.len()).py()?;
            let sys = FrictionSystem::from_load_case(&set, &material, &case, coupling).py()?;
            let mut b = py.detach(|| bounds(BoundsProblem::System(&sys), &opts)).py()?;
            b.method_reason = model.reason;
            (b, Some(sys))
        } else {
            let problem = BoundsProblem::Cracks {
                set: &set,
                material: &material,
                case: &case,
                coupling,
            };
            (py.detach(|| bounds(problem, &opts)).py()?, None)
        }
    };
    let (b, sys) = b;
    let mut checks = Vec::new();
    if let Some(sys) = sys.as_ref().filter(|_| verify > 0) {
        check_verify_size(verify, sys.n()).py()?;
        let starts = initial_slips(sys, verify, seed).py()?;
        let opts = CycleOptions::default();
        checks = py.detach(|| {
            verify_lambdas(b.lambda1, b.lambda2)
                .into_iter()
                .map(|lambda| summarise(lambda, &run_ensemble(sys, lambda, &starts, &opts)))
                .collect::<Vec<_>>()
        });
    }
    let mut out = serde_json::to_value(&b).expect("serialisable");
    out["verify"] = serde_json::to_value(&checks).expect("serialisable");
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    Ok(Record::new("ShakedownResult", d))
}
