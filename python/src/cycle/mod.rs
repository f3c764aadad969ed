//! `cycle`: the steady-cycle dissipation of a crack set or a bare system (the CLI's
//! `crackdamp cycle`), with the method chosen by the library's policy
//! ([`resolve_cycle_method`]), the GIL released while it runs and Ctrl-C honoured
//! between load segments of the dense methods.

mod interrupt;
mod result;

pub use result::PyCycleResult;

use crate::convert::{Matrix, Vector, fixed_rows, vec_from};
use crate::cracks::{PyLoadCase, PyMaterial, case_from, cracks_from, material_from};
use crate::errors::{OrPy, error, input_error, invalid};
use crate::model::{ModesArg, selection_from};
use crate::system::{PySystem, coupling_from};
use crackdamp::galerkin::{
    CrackLevelCycle, CrackModel, GalerkinOptions, GalerkinSystem, ModeChoice, choose_layout,
};
use crackdamp::galerkin::{GalerkinLargeCase, GalerkinLargeError};
use crackdamp::geometry::CrackSet;
use crackdamp::large_n::{LargeOptions, LargeSettings, run_large_case};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::models::{ModelComparison, ModelSelection};
use crackdamp::solver::auto::{CycleInput, CycleMethod, available_bytes, resolve_cycle_method};
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, Method, Scales, StressPath};
use crackdamp::solver::init::{SlipSampler, read_initial_slips};
use crackdamp::solver::{NoTrace, TraceRow};
use crackdamp::system::{Coupling, FrictionSystem};
use interrupt::run_dense_interruptible;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use rand::SeedableRng;
use std::path::PathBuf;

/// Default seed of `init="random"` and of `shakedown(verify=)` (the CLI's; also the
/// population default, which is the literal default of `generate` and `shakedown`).
pub const DEFAULT_SEED: u64 = 20110101;
const _: () = assert!(DEFAULT_SEED == crackdamp::population::DEFAULT_SEED);

/// The options of one `cycle` call after parsing (what the CLI's `Args` holds).
struct CycleArgs {
    lambda: f64,
    init: Init,
    seed: Option<u64>,
    max_cycles: usize,
    tol: Option<f64>,
    steps: Option<usize>,
    eps: Option<f64>,
    trace: bool,
}

/// `init`: zero slips, hit-and-run samples, or given slips (array or CSV file).
enum Init {
    Zero,
    Random,
    Given(Vec<f64>),
    File(PathBuf),
}

fn init_from(v: Option<&Bound<'_, PyAny>>) -> PyResult<Init> {
    let Some(v) = v else { return Ok(Init::Zero) };
    if let Ok(s) = v.extract::<String>() {
        return Ok(match s.as_str() {
            "zero" => Init::Zero,
            "random" => Init::Random,
            _ => Init::File(PathBuf::from(s)),
        });
    }
    if let Ok(a) = v.extract::<Vector<'_>>() {
        return Ok(Init::Given(vec_from(&a)));
    }
    if let Ok(p) = v.extract::<PathBuf>() {
        return Ok(Init::File(p));
    }
    Err(invalid(
        "init",
        "expected \"zero\", \"random\", a CSV path with column v0, or N initial slips",
    ))
}

/// Reject options that do not apply to the method that will run (the library's rule,
/// [`crackdamp::solver::auto::check_cycle_options`]).
fn check_applicable(a: &CycleArgs, method: CycleMethod, reason: Option<&str>) -> PyResult<()> {
    let given = crackdamp::solver::auto::GivenCycleOptions {
        steps: a.steps.is_some(),
        eps: a.eps.is_some(),
        seed: a.seed.is_some(),
        init_random: matches!(a.init, Init::Random),
    };
    crackdamp::solver::auto::check_cycle_options(method, reason, given).py()
}

/// A crack-set problem: set, material, load case and the stress path if any.
struct CrackInput {
    set: CrackSet,
    mat: Material,
    case: LoadCase,
    path: Option<StressPath>,
}

/// A stress path from an `(M, 3)` array of vertices or a CSV `sxx,sxy,syy`, about its
/// first vertex, times `p0`.
fn path_from(v: &Bound<'_, PyAny>, p0: f64) -> PyResult<StressPath> {
    let rows: Vec<Vec<f64>> = if let Ok(p) = v.extract::<PathBuf>()
        && !v.hasattr("shape")?
    {
        let text = std::fs::read_to_string(&p).map_err(|e| error(format!("{}: {e}", p.display())))?;
        crackdamp::geometry::parse_numeric_csv(&text, &p, &["sxx", "sxy", "syy"])
            .py()?
            .into_iter()
            .map(|(_, r)| r)
            .collect()
    } else {
        let m: Matrix<'_> = v
            .extract()
            .map_err(|_| invalid("path", "expected an (M, 3) array or a CSV path"))?;
        fixed_rows(&m, 3, "path")?
    };
    if rows.len() < 2 {
        return Err(invalid("path", "a load path needs at least two vertices"));
    }
    Ok(StressPath::about_first_vertex(
        rows.into_iter().map(|r| Stress::new(r[0], r[1], r[2])).collect(),
        p0,
    ))
}

/// The v0 of a dense run.
fn initial_slips(a: &CycleArgs, sys: &FrictionSystem) -> PyResult<Option<Vec<f64>>> {
    match &a.init {
        Init::Zero => Ok(None),
        Init::Random => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed.unwrap_or(DEFAULT_SEED));
            let mut s = SlipSampler::new(sys, None, None, &mut rng).py()?;
            Ok(Some(s.sample(&mut rng)))
        }
        Init::Given(v) => Ok(Some(v.clone())),
        Init::File(p) => Ok(Some(read_initial_slips(p, sys.n()).py()?)),
    }
}

/// A finished run as a result, or the error it reports.
fn finish(
    res: CycleResult,
    raised: Option<PyErr>,
    parts: (usize, Option<f64>, String, Option<String>),
    trace: Option<Vec<TraceRow>>,
) -> PyResult<PyCycleResult> {
    if let Some(e) = raised {
        return Err(e);
    }
    if let Some(msg) = res.input_error() {
        return Err(error(msg.to_string()));
    }
    let (n, w_star_factor, method, method_reason) = parts;
    Ok(PyCycleResult {
        res,
        n,
        w_star_factor,
        method,
        method_reason,
        trace,
        large_n: None,
        crack_level: None,
        compare_models: None,
    })
}

/// A dense run of `sys` along `program`; on the higher-order model's node system `gs`
/// (whose `system` is `sys`) also its crack-level report.
#[allow(clippy::too_many_arguments)]
fn run_dense(
    py: Python<'_>,
    a: &CycleArgs,
    sys: FrictionSystem,
    program: LoadProgram,
    method: CycleMethod,
    w_star_factor: Option<f64>,
    reason: Option<String>,
    galerkin: Option<(&GalerkinSystem, ModeChoice)>,
    want_trace: bool,
) -> PyResult<PyCycleResult> {
    Scales::new(&sys, &program).py()?;
    let opts = CycleOptions {
        max_cycles: a.max_cycles,
        tol: a.tol.unwrap_or(1e-9),
        method: match method {
            CycleMethod::Incremental => Method::Incremental(a.steps.unwrap_or(1000)),
            _ => Method::Exact,
        },
        ..Default::default()
    };
    opts.validate().py()?;
    let v0 = initial_slips(a, &sys)?;
    let n = sys.n();
    let (res, raised, rows, crack_level) = py.detach(|| {
        let mut rows: Vec<TraceRow> = Vec::new();
        let (res, raised) = if want_trace {
            run_dense_interruptible(&sys, &program, v0.as_deref(), &opts, &mut rows)
        } else {
            run_dense_interruptible(&sys, &program, v0.as_deref(), &opts, &mut NoTrace)
        };
        let crack_level = match (&raised, galerkin) {
            (None, Some((gs, modes))) => Some(CrackLevelCycle::new(gs, &program, &res, &opts.exact, modes)),
            _ => None,
        };
        (res, raised, want_trace.then_some(rows), crack_level)
    });
    let label = match opts.method {
        Method::Exact => "exact".to_string(),
        Method::Incremental(s) => format!("incremental ({s} steps per segment)"),
    };
    let mut out = finish(res, raised, (n, w_star_factor, label, reason), rows)?;
    if let Some(rep) = crack_level {
        let rep = rep.map_err(|f| {
            PyRuntimeError::new_err(format!(
                "the replay of the steady cycle for partial slip failed: {f:?}"
            ))
        })?;
        crate::model::warn_capped(py, &rep.modes_capped)?;
        out.crack_level = Some(rep);
    }
    Ok(out)
}

/// One dense run of `model` on the crack-set problem `ci` (the trace only if `want_trace`).
fn run_model(
    py: Python<'_>,
    a: &CycleArgs,
    ci: &CrackInput,
    coupling: Coupling,
    model: CrackModel,
    method: (CycleMethod, Option<String>),
    want_trace: bool,
) -> PyResult<PyCycleResult> {
    let factor = ci.mat.w_star(1.0, ci.case.p0, ci.set.mean_a());
    let (method, reason) = method;
    match model {
        CrackModel::FirstOrder => {
            let sys = py
                .detach(|| FrictionSystem::from_load_case(&ci.set, &ci.mat, &ci.case, coupling))
                .py()?;
            let program = match &ci.path {
                Some(path) => LoadProgram::stress_path(&ci.set, path, a.lambda).py()?,
                None => LoadProgram::proportional(&sys, a.lambda),
            };
            run_dense(
                py,
                a,
                sys,
                program,
                method,
                Some(factor),
                reason,
                None,
                want_trace,
            )
        }
        CrackModel::Galerkin(o) => {
            let gs = py
                .detach(|| GalerkinSystem::from_load_case(&ci.set, &ci.mat, &ci.case, &o, coupling))
                .py()?;
            let program = match &ci.path {
                Some(path) => gs.stress_path(&ci.set, path, a.lambda).py()?,
                None => LoadProgram::proportional(&gs.system, a.lambda),
            };
            let sys = gs.system.clone();
            let g = Some((&gs, o.modes));
            run_dense(py, a, sys, program, method, Some(factor), reason, g, want_trace)
        }
    }
}

/// The dense run of `sel.model` and, with `compare_models`, the other model's run and
/// the comparison ([`ModelComparison::cycle`]).
fn run_selection(
    py: Python<'_>,
    a: &CycleArgs,
    ci: &CrackInput,
    coupling: Coupling,
    sel: &ModelSelection,
    method: (CycleMethod, Option<String>),
) -> PyResult<PyCycleResult> {
    let compared = match sel.compared() {
        Some(other) => Some(run_model(py, a, ci, coupling, other, method.clone(), false)?),
        None => None,
    };
    let mut main = run_model(py, a, ci, coupling, sel.model, method, a.trace)?;
    if let Some(other) = &compared {
        let cmp = ModelComparison::cycle_of_runs(
            &sel.model,
            (&main.res, main.crack_level.as_ref()),
            (&other.res, other.crack_level.as_ref()),
            main.w_star_factor,
        );
        main.compare_models = Some(cmp);
    }
    Ok(main)
}

fn run_large_n(
    py: Python<'_>,
    a: &CycleArgs,
    ci: CrackInput,
    reason: Option<String>,
) -> PyResult<PyCycleResult> {
    let opts = LargeOptions::with_settings(&LargeSettings {
        max_cycles: a.max_cycles,
        steps: a.steps,
        eps: a.eps,
        ss_tol: a.tol,
    })
    .py()?;
    let v0 = match &a.init {
        Init::Zero => None,
        Init::Given(v) => Some(v.clone()),
        Init::File(p) => Some(read_initial_slips(p, ci.set.len()).py()?),
        Init::Random => unreachable!("resolve_cycle_method refuses large-n with init random"),
    };
    let lambda = a.lambda;
    let res = py
        .detach(|| {
            run_large_case(
                &ci.set,
                &ci.mat,
                &ci.case,
                ci.path.as_ref(),
                lambda,
                v0.as_deref(),
                &opts,
            )
        })
        .py()?;
    let label = opts.label();
    let factor = ci.mat.w_star(1.0, ci.case.p0, ci.set.mean_a());
    let mut out = finish(res.cycle, None, (ci.set.len(), Some(factor), label, reason), None)?;
    out.large_n = Some(serde_json::to_value(res.options).expect("serialisable"));
    Ok(out)
}

/// The higher-order model by the large-N method (the library's [`GalerkinLargeCase::run`],
/// as the CLI's `cycle --model galerkin` above the dense solver's size).
fn run_large_galerkin(
    py: Python<'_>,
    a: &CycleArgs,
    ci: &CrackInput,
    galerkin: &GalerkinOptions,
    reason: Option<String>,
) -> PyResult<PyCycleResult> {
    if a.eps.is_some() {
        return Err(invalid(
            "eps",
            "sets the first-order sparse operator; the higher-order model's node operators have their own accuracy",
        ));
    }
    let opts = LargeOptions::with_settings(&LargeSettings {
        max_cycles: a.max_cycles,
        steps: a.steps,
        eps: None,
        ss_tol: a.tol,
    })
    .py()?;
    let case = GalerkinLargeCase {
        set: &ci.set,
        mat: &ci.mat,
        case: &ci.case,
        path: ci.path.as_ref(),
        lambda: a.lambda,
        galerkin,
        opts: &opts,
    };
    let v0 = match &a.init {
        Init::Zero => None,
        Init::Given(v) => Some(v.clone()),
        Init::File(p) => Some(read_initial_slips(p, case.nodes().py()?).py()?),
        Init::Random => unreachable!("resolve_cycle_method refuses large-n with init random"),
    };
    let done = py
        .detach(|| case.run(v0.as_deref(), available_bytes().unwrap_or(u64::MAX)))
        .map_err(|e| match e {
            GalerkinLargeError::Input(e) => input_error(e),
            GalerkinLargeError::Replay(f) => PyRuntimeError::new_err(format!(
                "the replay of the steady cycle for partial slip failed: {f:?}"
            )),
        })?;
    let reason = Some(match reason {
        Some(r) => format!("{r}; {}", done.operator_reason),
        None => done.operator_reason.clone(),
    });
    let large = done.run.large;
    let mut out = finish(
        large.cycle,
        None,
        (done.nodes, Some(done.w_star_factor), done.label, reason),
        None,
    )?;
    out.large_n = Some(serde_json::to_value(large.options).expect("serialisable"));
    crate::model::warn_capped(py, &done.run.crack_level.modes_capped)?;
    out.crack_level = Some(done.run.crack_level);
    Ok(out)
}

/// The available memory for the method choice: read only for `auto` (an explicit method
/// is resolved without it).
fn memory(requested: CycleMethod) -> Option<u64> {
    (requested == CycleMethod::Auto).then(available_bytes).flatten()
}

/// Steady-cycle dissipation (the CLI's `crackdamp cycle`): W, W*, β and per-crack values
/// of the steady cycle of the load `S0 + λ S1 g(t)` (or of a closed stress `path`).
#[pyfunction]
#[pyo3(signature = (
    cracks = None, *, system = None, friction = None, s0 = None, s1 = None, p0 = None, case = None,
    path = None, lambda_ = 1.0, init = None, seed = None, max_cycles = 200, tol = None,
    method = "auto", steps = None, eps = None, coupling = None, trace = false,
    material = None, mu = None, nu = None, plane = None,
    model = "first-order", modes = ModesArg::auto(), mode_tol = 1e-6, compare_models = false
))]
#[allow(clippy::too_many_arguments)]
pub fn cycle(
    py: Python<'_>,
    cracks: Option<&Bound<'_, PyAny>>,
    system: Option<PyRef<'_, PySystem>>,
    friction: Option<f64>,
    s0: Option<&Bound<'_, PyAny>>,
    s1: Option<&Bound<'_, PyAny>>,
    p0: Option<f64>,
    case: Option<PyRef<'_, PyLoadCase>>,
    path: Option<&Bound<'_, PyAny>>,
    lambda_: f64,
    init: Option<&Bound<'_, PyAny>>,
    seed: Option<u64>,
    max_cycles: usize,
    tol: Option<f64>,
    method: &str,
    steps: Option<usize>,
    eps: Option<f64>,
    coupling: Option<&str>,
    trace: bool,
    material: Option<PyRef<'_, PyMaterial>>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
    model: &str,
    modes: ModesArg,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<PyCycleResult> {
    crackdamp::solver::cycle::check_lambda(lambda_).py()?;
    let sel = selection_from(model, modes.0.bind(py), mode_tol, compare_models)?;
    let a = CycleArgs {
        lambda: lambda_,
        init: init_from(init)?,
        seed,
        max_cycles,
        tol,
        steps,
        eps,
        trace,
    };
    let requested: CycleMethod = method.parse().py()?;
    if let Some(system) = system {
        if cracks.is_some() {
            return Err(error("cracks cannot be used with system: give one of them"));
        }
        if sel.needs_galerkin() {
            return Err(error(
                "model galerkin and compare_models need a crack set (a bare system has no cracks to carry modes)",
            ));
        }
        let not_with_system = [
            (
                material.is_some() || mu.is_some() || nu.is_some() || plane.is_some(),
                "material",
                "a bare system's stiffness already holds the material",
            ),
            (
                coupling.is_some(),
                "coupling",
                "a bare system's stiffness is used as given",
            ),
            (p0.is_some(), "p0", "the system holds the loads in its own units"),
            (
                friction.is_some() || case.is_some(),
                "friction",
                "the system holds the friction coefficients",
            ),
            (s0.is_some(), "s0", "the system holds the mean load"),
            (s1.is_some(), "s1", "the system holds the load amplitude"),
            (path.is_some(), "path", "the system holds its loads as forces"),
        ];
        if let Some((_, name, why)) = not_with_system.iter().find(|(given, _, _)| *given) {
            return Err(error(format!("{name} cannot be used with system: {why}")));
        }
        let input = CycleInput {
            n: system.sys.n(),
            bare_system: true,
            uncoupled: false,
            random_init: matches!(a.init, Init::Random),
            trace,
            higher_order: false,
            compare_models: false,
        };
        let choice = resolve_cycle_method(requested, &input, memory(requested)).py()?;
        check_applicable(&a, choice.method, choice.reason.as_deref())?;
        let sys = system.sys.clone();
        let program = LoadProgram::proportional(&sys, a.lambda);
        return run_dense(
            py,
            &a,
            sys,
            program,
            choice.method,
            None,
            choice.reason,
            None,
            trace,
        );
    }
    let cracks = cracks.ok_or_else(|| error("cracks is required (or system)"))?;
    let set = cracks_from(cracks)?;
    let mat = material_from(material.as_deref(), mu, nu, plane)?;
    let coupling = coupling_from(coupling.unwrap_or("full"))?;
    let ci = match path {
        Some(pv) => {
            for (given, name) in [
                (s0.is_some(), "s0"),
                (s1.is_some(), "s1"),
                (case.is_some(), "case"),
            ] {
                if given {
                    return Err(error(format!(
                        "{name} cannot be used with path: the path gives the stresses"
                    )));
                }
            }
            let p0 = p0.unwrap_or(1.0);
            crate::errors::check_positive("p0", p0)?;
            let path = path_from(pv, p0)?;
            path.validate(a.lambda).py()?;
            let f = friction.ok_or_else(|| error("friction is required with a crack set"))?;
            let case = LoadCase::new(f, path.centre, Stress::default()).with_p0(p0);
            case.validate().py()?;
            CrackInput {
                set,
                mat,
                case,
                path: Some(path),
            }
        }
        None => CrackInput {
            set,
            mat,
            case: case_from(case.as_deref(), friction, s0, s1, p0)?,
            path: None,
        },
    };
    // The method policy sees the node count of the higher-order model.
    let n = if sel.needs_galerkin() {
        let layout = choose_layout(&ci.set, &ci.mat, sel.galerkin_options().modes, coupling).py()?;
        layout.total().max(ci.set.len())
    } else {
        ci.set.len()
    };
    let input = CycleInput {
        n,
        bare_system: false,
        uncoupled: coupling == Coupling::None,
        random_init: matches!(a.init, Init::Random),
        trace,
        higher_order: sel.needs_galerkin(),
        compare_models: sel.compare_models,
    };
    let choice = resolve_cycle_method(requested, &input, memory(requested)).py()?;
    check_applicable(&a, choice.method, choice.reason.as_deref())?;
    if choice.method == CycleMethod::LargeN {
        if sel.needs_galerkin() {
            return run_large_galerkin(py, &a, &ci, &sel.galerkin_options(), choice.reason);
        }
        return run_large_n(py, &a, ci, choice.reason);
    }
    run_selection(py, &a, &ci, coupling, &sel, (choice.method, choice.reason))
}
