//! `stiffness`, `elastic`, `uncoupled` and `shakedown`: the CLI's commands of the same
//! names, each one library call between argument parsing and result conversion.

use crate::convert::{json_to_py, matrix_to_py, slice_to_py};
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from, stress_from};
use crate::cycle::ModesArg;
use crate::errors::{OrPy, check_positive, error, input_error, invalid};
use crate::model::{no_compare, selection_from};
use crate::record::Record;
use crate::system::{PySystem, coupling_from};
use crackdamp::elastic::{MatrixKind, OpenCracksError};
use crackdamp::ensemble::{initial_slips, run_ensemble, summarise};
use crackdamp::error::InputError;
use crackdamp::galerkin::{
    CrackModel, ElasticReport, ElasticSettings, Faces, choose_layout, mode_stiffness_for,
    nodes::node_stiffness,
};
use crackdamp::galerkin::{GalerkinSystem, ModelComparison, ModelSelection};
use crackdamp::geometry::CrackSet;
use crackdamp::influence::{stiffness_raw_checked, symmetric_part};
use crackdamp::loading::LoadCase;
use crackdamp::material::Material;
use crackdamp::shakedown::{
    BoundsOptions, BoundsProblem, ModelChoice, ShakedownBounds, bounds, check_dense_memory,
    check_verify_size, choose_model, verify_lambdas,
};
use crackdamp::solver::auto::BoundsModel;
use crackdamp::solver::cycle::CycleOptions;
use crackdamp::system::{Coupling, FrictionSystem};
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
    material = None, mu = None, nu = None, plane = None,
    model = "first-order", modes = ModesArg::auto(), mode_tol = 1e-6, compare_models = false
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
    model: &str,
    modes: ModesArg,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<Record> {
    let sel = selection_from(model, modes.0.bind(py), mode_tol, compare_models)?;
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
        opts.large_n.validate().map_err(bounds_error)?;
        Ok(opts)
    };
    // The higher-order model's bounds, when it runs (as the result or as the compared model).
    let mut galerkin: Option<(ShakedownBounds, GalerkinSystem)> = None;
    // The first-order bounds when they are the compared model's.
    let mut compared_first_order: Option<ShakedownBounds> = None;
    let b: (_, Option<FrictionSystem>) = if let Some(system) = system {
        if cracks.is_some() {
            return Err(error("cracks cannot be used with system: give one of them"));
        }
        if sel.needs_galerkin() {
            return Err(error(
                "model galerkin and compare_models need a crack set (a bare system has no cracks to carry modes)",
            ));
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
        let b = py
            .detach(|| bounds(BoundsProblem::System(&sys), &opts))
            .map_err(bounds_error)?;
        (b, Some(sys))
    } else {
        let cracks = cracks.ok_or_else(|| error("cracks is required (or system)"))?;
        let set = cracks_from(cracks)?;
        let material = material_from(material.as_deref(), mu, nu, plane)?;
        let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
        let coupling = coupling_from(coupling.unwrap_or("full"))?;
        if sel.needs_galerkin() {
            let gb = galerkin_bounds(py, &set, &case, &material, coupling, &sel, choice, &options)?;
            galerkin = Some(gb);
        }
        if let CrackModel::Galerkin(_) = sel.model {
            if sel.compare_models {
                let opts = options(choose_model(set.len(), choice).model)?;
                let problem = BoundsProblem::Cracks {
                    set: &set,
                    material: &material,
                    case: &case,
                    coupling,
                };
                let fo = py.detach(|| bounds(problem, &opts)).map_err(bounds_error)?;
                compared_first_order = Some(fo);
            }
            let (b, gs) = galerkin.as_ref().expect("computed above");
            return finish_galerkin(py, b.clone(), gs, compared_first_order, verify, seed);
        }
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
            check_dense_memory(set.len()).map_err(bounds_error)?;
            let sys = FrictionSystem::from_load_case(&set, &material, &case, coupling).py()?;
            let mut b = py
                .detach(|| bounds(BoundsProblem::System(&sys), &opts))
                .map_err(bounds_error)?;
            b.method_reason = model.reason;
            (b, Some(sys))
        } else {
            let problem = BoundsProblem::Cracks {
                set: &set,
                material: &material,
                case: &case,
                coupling,
            };
            (py.detach(|| bounds(problem, &opts)).map_err(bounds_error)?, None)
        }
    };
    let (b, sys) = b;
    let compared = galerkin.map(|(g, gs)| (g, gs.layout.all_modes().to_vec()));
    finish_first_order(py, b, sys, compared, verify, seed)
}

/// A bounds error naming the keyword: the bounds' field `model` (dense or large-N
/// stiffness) is set by `method` here, `model` being the crack model (as the CLI's
/// `--method`).
fn bounds_error(e: InputError) -> PyErr {
    match e {
        InputError::Invalid { name, message } if name == "model" => input_error(InputError::Invalid {
            name: "method".into(),
            message,
        }),
        e => input_error(e),
    }
}

/// The higher-order model's bounds: the dense bounds of its node system, the stiffness
/// model chosen by the library policy on the NODE count (the large-N model does not carry
/// modes: refused), as the CLI's.
#[allow(clippy::too_many_arguments)]
fn galerkin_bounds(
    py: Python<'_>,
    set: &CrackSet,
    case: &LoadCase,
    material: &Material,
    coupling: Coupling,
    sel: &ModelSelection,
    choice: ModelChoice,
    options: &dyn Fn(BoundsModel) -> PyResult<BoundsOptions>,
) -> PyResult<(ShakedownBounds, GalerkinSystem)> {
    if choice == ModelChoice::LargeN {
        return Err(error(
            "method large-n cannot be used with model galerkin or compare_models: the sparse operator does not \
             carry modes; use method dense or auto",
        ));
    }
    let opts = sel.galerkin_options();
    let gs = py
        .detach(|| GalerkinSystem::from_load_case(set, material, case, &opts, coupling))
        .map_err(bounds_error)?;
    let model = choose_model(gs.n_nodes(), choice);
    if model.model == BoundsModel::LargeN {
        return Err(error(format!(
            "method auto chose the sparse operator for {} nodes ({}), which does not carry the modes of model \
             galerkin; use method dense or fewer modes (modes)",
            gs.n_nodes(),
            model.reason
        )));
    }
    let bopts = options(BoundsModel::Dense)?;
    let mut b = py
        .detach(|| bounds(BoundsProblem::System(&gs.system), &bopts))
        .map_err(bounds_error)?;
    b.method_reason = format!(
        "{} (the higher-order model's {} nodes)",
        model.reason,
        gs.n_nodes()
    );
    Ok((b, gs))
}

/// The `verify` runs of `sys` at the library's check values of λ.
fn verify_runs(
    py: Python<'_>,
    b: &ShakedownBounds,
    sys: Option<&FrictionSystem>,
    verify: usize,
    seed: u64,
) -> PyResult<serde_json::Value> {
    let mut checks = Vec::new();
    if let Some(sys) = sys.filter(|_| verify > 0) {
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
    Ok(serde_json::to_value(&checks).expect("serialisable"))
}

/// The result of first-order bounds `b` (with `compared`: the higher-order bounds and modes).
fn finish_first_order(
    py: Python<'_>,
    b: ShakedownBounds,
    sys: Option<FrictionSystem>,
    compared: Option<(ShakedownBounds, Vec<usize>)>,
    verify: usize,
    seed: u64,
) -> PyResult<Record> {
    let mut out = serde_json::to_value(&b).expect("serialisable");
    out["verify"] = verify_runs(py, &b, sys.as_ref(), verify, seed)?;
    if let Some((g, modes)) = &compared {
        out["compare_models"] =
            serde_json::to_value(ModelComparison::shakedown(&b, g, modes)).expect("serialisable");
    }
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    Ok(Record::new("ShakedownResult", d))
}

/// The result of the higher-order bounds `b` on `gs` (with `first_order`: the compared
/// first-order bounds), with the CLI's `model`, `modes`, `nodes`, `node_crack`.
fn finish_galerkin(
    py: Python<'_>,
    b: ShakedownBounds,
    gs: &GalerkinSystem,
    first_order: Option<ShakedownBounds>,
    verify: usize,
    seed: u64,
) -> PyResult<Record> {
    let mut out = serde_json::to_value(&b).expect("serialisable");
    out["verify"] = verify_runs(py, &b, Some(&gs.system), verify, seed)?;
    out["model"] = serde_json::json!("galerkin");
    out["modes"] = serde_json::json!(gs.layout.all_modes());
    out["nodes"] = serde_json::json!(gs.n_nodes());
    out["node_crack"] = serde_json::json!(gs.node_crack);
    if let Some(fo) = &first_order {
        out["compare_models"] =
            serde_json::to_value(ModelComparison::shakedown(fo, &b, gs.layout.all_modes()))
                .expect("serialisable");
    }
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    Ok(Record::new("ShakedownResult", d))
}
