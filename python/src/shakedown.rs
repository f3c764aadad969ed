//! `shakedown`: the CLI's `crackdamp shakedown` — λ1, λ2 and the uncoupled bound of a crack
//! set or a bare system on either crack model, the comparison of the two models, and the
//! optional empirical check (`verify`). Each step is a library call; the order of the
//! steps and their messages are the CLI's (src/commands/shakedown.rs).

use crate::convert::json_to_py;
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from};
use crate::errors::{OrPy, check_positive, error, input_error, invalid};
use crate::model::{ModesArg, selection_from};
use crate::record::Record;
use crate::system::{PySystem, coupling_from};
use crackdamp::ensemble::{initial_slips, run_ensemble, summarise};
use crackdamp::error::InputError;
use crackdamp::galerkin::{CrackModel, GalerkinSystem, ModelComparison, ModelSelection};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::LoadCase;
use crackdamp::material::Material;
use crackdamp::shakedown::{
    BoundsOptions, BoundsProblem, ModelChoice, ShakedownBounds, bounds, check_dense_memory,
    check_verify_size, choose_model, verify_lambdas,
};
use crackdamp::solver::auto::BoundsModel;
use crackdamp::solver::cycle::CycleOptions;
use crackdamp::system::{Coupling, FrictionSystem};
use pyo3::prelude::*;
use pyo3::types::PyDict;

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

/// The stiffness-model settings: `method`, and `eps`, `gap` of the sparse operator.
struct Settings {
    choice: ModelChoice,
    eps: Option<f64>,
    gap: Option<f64>,
}

impl Settings {
    /// The bounds options for stiffness model `model` (`eps` and `gap` refused on the
    /// dense model).
    fn options(&self, model: BoundsModel) -> PyResult<BoundsOptions> {
        let mut opts = BoundsOptions {
            model: self.choice,
            ..Default::default()
        };
        if model == BoundsModel::Dense {
            if self.eps.is_some() || self.gap.is_some() {
                return Err(error(
                    "eps and gap belong to the sparse operator's lambda2; they apply only with method large-n \
                     (or auto above 2000 cracks)",
                ));
            }
            return Ok(opts);
        }
        if let Some(e) = self.eps {
            opts.large_n.eps = check_positive("eps", e)?;
        }
        if let Some(g) = self.gap {
            opts.large_n.gap = g;
        }
        opts.large_n.validate().map_err(bounds_error)?;
        Ok(opts)
    }
}

/// A crack-set problem.
struct Cracks<'a> {
    set: &'a CrackSet,
    material: &'a Material,
    case: &'a LoadCase,
    coupling: Coupling,
}

/// The first-order bounds of a crack set (and its system when `verify` needs it).
fn first_order_bounds(
    py: Python<'_>,
    p: &Cracks<'_>,
    s: &Settings,
    verify: usize,
) -> PyResult<(ShakedownBounds, Option<FrictionSystem>)> {
    let model = choose_model(p.set.len(), s.choice);
    let opts = s.options(model.model)?;
    if verify == 0 {
        let problem = BoundsProblem::Cracks {
            set: p.set,
            material: p.material,
            case: p.case,
            coupling: p.coupling,
        };
        return Ok((py.detach(|| bounds(problem, &opts)).map_err(bounds_error)?, None));
    }
    if model.model == BoundsModel::LargeN {
        return Err(error(format!(
            "verify runs the dense evolution and is available with the dense model only (N ≤ 2000 or method \
             dense); this run uses the sparse operator ({})",
            model.reason
        )));
    }
    // The evolution needs the system: built once for the bounds and the check.
    check_dense_memory(p.set.len()).map_err(bounds_error)?;
    let sys = FrictionSystem::from_load_case(p.set, p.material, p.case, p.coupling).py()?;
    let mut b = py
        .detach(|| bounds(BoundsProblem::System(&sys), &opts))
        .map_err(bounds_error)?;
    b.method_reason = model.reason;
    Ok((b, Some(sys)))
}

/// The higher-order model's bounds: the dense bounds of its node system, the stiffness
/// model chosen by the library policy on the NODE count (the large-N model does not carry
/// modes: refused).
fn galerkin_bounds(
    py: Python<'_>,
    p: &Cracks<'_>,
    s: &Settings,
    sel: &ModelSelection,
) -> PyResult<(ShakedownBounds, GalerkinSystem)> {
    if s.choice == ModelChoice::LargeN {
        return Err(error(
            "method large-n cannot be used with model galerkin or compare_models: the sparse operator does not \
             carry modes; use method dense or auto",
        ));
    }
    let opts = sel.galerkin_options();
    let gs = py
        .detach(|| GalerkinSystem::from_load_case(p.set, p.material, p.case, &opts, p.coupling))
        .map_err(bounds_error)?;
    let model = choose_model(gs.n_nodes(), s.choice);
    if model.model == BoundsModel::LargeN {
        return Err(error(format!(
            "method auto chose the sparse operator for {} nodes ({}), which does not carry the modes of model \
             galerkin; use method dense or fewer modes (modes)",
            gs.n_nodes(),
            model.reason
        )));
    }
    let bopts = s.options(BoundsModel::Dense)?;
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

/// The `verify` runs of `sys` at the library's check values of λ ([`verify_lambdas`]).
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

/// The bounds of the crack-set problem `p` on the model of `sel`, with the comparison:
/// the result's bounds, the system `verify` runs on, the `model`, `modes`, `nodes`,
/// `node_crack` fields of a higher-order result, and the `compare_models` object.
fn crack_bounds(
    py: Python<'_>,
    p: &Cracks<'_>,
    s: &Settings,
    sel: &ModelSelection,
    verify: usize,
) -> PyResult<(ShakedownBounds, Option<FrictionSystem>, serde_json::Value)> {
    let mut fields = serde_json::json!({});
    match sel.model {
        CrackModel::FirstOrder => {
            let compared = match sel.compare_models {
                true => Some(galerkin_bounds(py, p, s, sel)?),
                false => None,
            };
            let (b, sys) = first_order_bounds(py, p, s, verify)?;
            if let Some((g, gs)) = &compared {
                let c = ModelComparison::shakedown(&b, g, gs.layout.all_modes());
                fields["compare_models"] = serde_json::to_value(c).expect("serialisable");
            }
            Ok((b, sys, fields))
        }
        CrackModel::Galerkin(_) => {
            let compared = match sel.compare_models {
                true => Some(first_order_bounds(py, p, s, verify)?.0),
                false => None,
            };
            let (b, gs) = galerkin_bounds(py, p, s, sel)?;
            fields["model"] = serde_json::json!("galerkin");
            fields["modes"] = serde_json::json!(gs.layout.all_modes());
            fields["nodes"] = serde_json::json!(gs.n_nodes());
            fields["node_crack"] = serde_json::json!(gs.node_crack);
            if let Some(fo) = &compared {
                let c = ModelComparison::shakedown(fo, &b, gs.layout.all_modes());
                fields["compare_models"] = serde_json::to_value(c).expect("serialisable");
            }
            Ok((b, Some(gs.system), fields))
        }
    }
}

/// Shakedown bounds λ1 ≤ λ2 (§4.2) of a crack set or a bare `system`: the fields of the
/// CLI's `crackdamp shakedown --json` (`lambda1`, `lambda2`, `lambda_uncoupled`, `status`,
/// ...). A bound the solver could not certify is reported in `status`
/// ("solver_failed"), not raised. With `verify = K`, each of the library's check values of
/// λ ([`verify_lambdas`]) also runs K cycles from random admissible slips (seeded by
/// `seed`) and reports the fraction that keeps dissipating, in `verify`. With
/// `model="galerkin"` the bounds of the higher-order model's node system (and `model`,
/// `modes`, `nodes`, `node_crack`); with `compare_models=True` also `compare_models`
/// (both models' λ1, λ2, their relative difference and statuses).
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
    let settings = Settings { choice, eps, gap };
    let (b, sys, fields) = if let Some(system) = system {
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
        let opts = settings.options(BoundsModel::Dense)?;
        let sys = system.sys.clone();
        let b = py
            .detach(|| bounds(BoundsProblem::System(&sys), &opts))
            .map_err(bounds_error)?;
        (b, Some(sys), serde_json::json!({}))
    } else {
        let cracks = cracks.ok_or_else(|| error("cracks is required (or system)"))?;
        let set = cracks_from(cracks)?;
        let material = material_from(material.as_deref(), mu, nu, plane)?;
        let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
        let coupling = coupling_from(coupling.unwrap_or("full"))?;
        let p = Cracks {
            set: &set,
            material: &material,
            case: &case,
            coupling,
        };
        crack_bounds(py, &p, &settings, &sel, verify)?
    };
    let mut out = serde_json::to_value(&b).expect("serialisable");
    out["verify"] = verify_runs(py, &b, sys.as_ref(), verify, seed)?;
    if let (serde_json::Value::Object(o), serde_json::Value::Object(f)) = (&mut out, fields) {
        o.extend(f);
    }
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    Ok(Record::new("ShakedownResult", d))
}
