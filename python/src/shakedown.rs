//! `shakedown`: the CLI's `crackdamp shakedown` — λ1, λ2 and the uncoupled bound of a crack
//! set or a bare system on either crack model, the comparison of the two models, and the
//! optional empirical check (`verify`). Each step is a library call; the order of the
//! steps and their messages are the CLI's (src/commands/shakedown.rs).

use crate::convert::json_to_py;
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from};
use crate::errors::{error, input_error, invalid};
use crate::model::{ModesArg, selection_from};
use crate::record::Record;
use crate::system::{PySystem, coupling_from};
use crackdamp::error::InputError;
use crackdamp::models::{CrackBoundsProblem, CrackModelBounds, StiffnessSettings, crack_model_bounds};
use crackdamp::shakedown::{BoundsProblem, ModelChoice, bounds, verify_checks};
use crackdamp::solver::auto::BoundsModel;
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
    let settings = StiffnessSettings { choice, eps, gap };
    let r = if let Some(system) = system {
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
        let opts = settings.options(BoundsModel::Dense).map_err(bounds_error)?;
        let sys = system.sys.clone();
        CrackModelBounds {
            bounds: py
                .detach(|| bounds(BoundsProblem::System(&sys), &opts))
                .map_err(bounds_error)?,
            system: Some(sys),
            galerkin: None,
            compared: None,
            comparison: None,
        }
    } else {
        let cracks = cracks.ok_or_else(|| error("cracks is required (or system)"))?;
        let set = cracks_from(cracks)?;
        let material = material_from(material.as_deref(), mu, nu, plane)?;
        let case = case_from(case.as_deref(), friction, s0, s1, p0)?;
        let coupling = coupling_from(coupling.unwrap_or("full"))?;
        let p = CrackBoundsProblem {
            set: &set,
            material: &material,
            case: &case,
            coupling,
        };
        py.detach(|| crack_model_bounds(&p, &settings, &sel, verify > 0))
            .map_err(bounds_error)?
    };
    let mut out = serde_json::to_value(&r.bounds).expect("serialisable");
    let checks = match r.system.as_ref().filter(|_| verify > 0) {
        Some(sys) => py
            .detach(|| verify_checks(&r.bounds, sys, verify, seed))
            .map_err(bounds_error)?,
        None => Vec::new(),
    };
    out["verify"] = serde_json::to_value(&checks).expect("serialisable");
    if let Some(serde_json::Value::Object(g)) = r
        .galerkin
        .as_ref()
        .map(|g| serde_json::to_value(g).expect("serialisable"))
    {
        out.as_object_mut().expect("an object").extend(g);
    }
    if let Some(c) = &r.comparison {
        out["compare_models"] = serde_json::to_value(c).expect("serialisable");
    }
    let d = json_to_py(py, &out)?.cast_into::<PyDict>()?;
    Ok(Record::new("ShakedownResult", d))
}
