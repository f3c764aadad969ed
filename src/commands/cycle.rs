//! `crackdamp cycle`: steady-cycle dissipation of a crack set or a bare discrete system.
//! Parses the options, asks the library for the method ([`resolve_cycle_method`]), runs
//! the one protocol driver through it and prints the result.

use super::{
    CliError, CmdResult, EXIT_SOLVER, MaterialArgs, SystemArgs, check_scalar, print_json, read_cracks, stress,
};
use super::{CouplingArg, ModelArgs};
use crackdamp::error::InputError;
use crackdamp::galerkin::{CrackLevelCycle, CrackModel, GalerkinOptions, GalerkinSystem, choose_layout};
use crackdamp::galerkin::{GalerkinLargeCase, GalerkinLargeError};
use crackdamp::geometry::CrackSet;
use crackdamp::large_n::{LargeOptions, LargeSettings, run_large_case};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::models::ModelComparison;
use crackdamp::solver::auto::{CycleInput, CycleMethod, available_bytes, resolve_cycle_method};
use crackdamp::solver::cycle::{
    CycleOptions, CycleResult, LoadProgram, Method, PROTOCOL, Scales, StressPath, run_cycles,
};
use crackdamp::solver::init::{SlipSampler, read_initial_slips};
use crackdamp::solver::{NoTrace, Operator, TraceRow};
use crackdamp::system::FrictionSystem;
use rand::SeedableRng;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Default seed for `--init random`.
pub const DEFAULT_SEED: u64 = 20110101;

/// `--method`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Dense exact below N = 500 (and while the dense matrix fits in half the available
    /// memory), large-N otherwise; the output says which was used and why.
    Auto,
    /// Dense stiffness, exact event-driven solver.
    Exact,
    /// Dense stiffness, incremental LCP steps (`--steps`).
    Incremental,
    /// Sparse/FMM operator with implicit Gauss–Seidel steps (approximate; `--eps`, `--steps`).
    LargeN,
}

impl From<MethodArg> for CycleMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Auto => CycleMethod::Auto,
            MethodArg::Exact => CycleMethod::Exact,
            MethodArg::Incremental => CycleMethod::Incremental,
            MethodArg::LargeN => CycleMethod::LargeN,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: SystemArgs,
    /// A closed load path instead of S0/S1: CSV with columns sxx,sxy,syy (vertices, repeated
    /// cyclically, times p0), scaled by --lambda about its first vertex, where the run starts.
    #[arg(long, conflicts_with_all = ["s0", "s1", "system"])]
    pub path: Option<PathBuf>,
    /// Load factor λ ≥ 0 (with --path: S̄ + λ (S_k − S̄), S̄ the mean vertex).
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub lambda: f64,
    /// Initial slips: `zero`, `random` (hit-and-run over the admissible set, with --seed), or a CSV file with column v0.
    #[arg(long, default_value = "zero")]
    pub init: String,
    /// Seed for --init random (default 20110101).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Maximum number of cycles.
    #[arg(long, default_value_t = 200, allow_hyphen_values = true)]
    pub max_cycles: usize,
    /// Steady-state tolerance relative to (force scale)/k (default 1e-9; 1e-5 for large-n).
    #[arg(long, allow_hyphen_values = true)]
    pub tol: Option<f64>,
    /// Algorithm.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    /// Steps per segment for --method incremental (default 1000) or large-n (default 16).
    #[arg(long, allow_hyphen_values = true)]
    pub steps: Option<usize>,
    /// Accuracy of the sparse operator for --method large-n (default 0.1; 1e-6 ≤ eps ≤ 0.5).
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Crack interaction: full (Ks) or none (diagonal only).
    #[arg(long, value_enum, default_value_t = CouplingArg::Full)]
    pub coupling: CouplingArg,
    /// Write every event (long format: event,g,node,state,v,w,Q,P,dissipation) to this CSV.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A library error with its field name replaced by the option that sets it.
fn flag_error(e: InputError) -> CliError {
    match e {
        InputError::Invalid { name, message } => {
            let flag = match name.as_str() {
                "ss_tol" => "--tol".to_string(),
                "v0" => "--init".to_string(),
                "stiffness" => "--mu".to_string(),
                "max_cycles" | "tol" | "steps" | "eps" | "p0" | "lambda" | "method" | "path" | "friction"
                | "s0" | "s1" | "seed" | "modes" | "mode_tol" | "coupling" => {
                    format!("--{}", name.replace('_', "-"))
                }
                _ => name,
            };
            CliError::input(format!("invalid {flag}: {message}"))
        }
        other => other.into(),
    }
}

fn read_path(path: &Path, p0: f64) -> Result<StressPath, CliError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    let rows = crackdamp::geometry::parse_numeric_csv(&text, path, &["sxx", "sxy", "syy"])?;
    if rows.len() < 2 {
        return Err(CliError::input(format!(
            "{}: a load path needs at least two vertices",
            path.display()
        )));
    }
    Ok(StressPath::about_first_vertex(
        rows.into_iter()
            .map(|(_, v)| Stress::new(v[0], v[1], v[2]))
            .collect(),
        p0,
    ))
}

/// Reject options that do not apply to the method that will run (the library's rule,
/// [`crackdamp::solver::auto::check_cycle_options`]; the error names both options).
fn check_applicable(a: &Args, method: CycleMethod, reason: Option<&str>) -> Result<(), CliError> {
    let given = crackdamp::solver::auto::GivenCycleOptions {
        steps: a.steps.is_some(),
        eps: a.eps.is_some(),
        seed: a.seed.is_some(),
        init_random: a.init == "random",
    };
    Ok(crackdamp::solver::auto::check_cycle_options(
        method, reason, given,
    )?)
}

/// The crack-set inputs: set, material, load case, and the stress path if any.
struct CrackInput {
    set: CrackSet,
    mat: Material,
    case: LoadCase,
    path: Option<StressPath>,
}

fn crack_input(a: &Args, set: CrackSet) -> Result<CrackInput, CliError> {
    let mat = a.material.material()?;
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    let f = a
        .input
        .friction
        .ok_or_else(|| CliError::input("--friction is required with a crack set"))?;
    let f = check_scalar("--friction", f, false)?;
    let (case, path) = if let Some(pp) = &a.path {
        let path = read_path(pp, p0)?;
        path.validate(a.lambda).map_err(flag_error)?;
        // The dense system's mean load is the path's start, its centre.
        (
            LoadCase::new(f, path.centre, Stress::default()).with_p0(p0),
            Some(path),
        )
    } else {
        let need = |s: &Option<String>, name: &str| {
            s.as_deref()
                .ok_or_else(|| CliError::input(format!("{name} is required (or --path)")))
                .and_then(|s| stress(s, name))
        };
        let case = LoadCase::new(f, need(&a.input.s0, "--s0")?, need(&a.input.s1, "--s1")?).with_p0(p0);
        (case, None)
    };
    case.validate().map_err(flag_error)?;
    Ok(CrackInput { set, mat, case, path })
}

/// Everything a dense run needs, from either input form.
pub struct Problem {
    pub sys: FrictionSystem,
    pub program: LoadProgram,
    pub w_star_factor: Option<f64>,
    /// The higher-order model's node system (its `system` is `sys`).
    pub galerkin: Option<GalerkinSystem>,
}

fn build_dense(
    a: &Args,
    cracks: Option<CrackSet>,
    galerkin: Option<GalerkinOptions>,
) -> Result<Problem, CliError> {
    let Some(set) = cracks else {
        let sys_path = a.input.system.as_ref().expect("clap requires cracks or --system");
        for (set, name) in [
            (a.input.friction.is_some(), "--friction"),
            (a.input.s0.is_some(), "--s0"),
            (a.input.s1.is_some(), "--s1"),
        ] {
            if set {
                return Err(CliError::input(format!(
                    "{name} cannot be used with --system (the system JSON holds the loads)"
                )));
            }
        }
        let sys = FrictionSystem::read_json(sys_path)?;
        let program = LoadProgram::proportional(&sys, a.lambda);
        return Ok(Problem {
            sys,
            program,
            w_star_factor: None,
            galerkin: None,
        });
    };
    let ci = crack_input(a, set)?;
    if let Some(opts) = galerkin {
        let gs = GalerkinSystem::from_load_case(&ci.set, &ci.mat, &ci.case, &opts, a.coupling.into())
            .map_err(flag_error)?;
        let program = match &ci.path {
            Some(path) => gs.stress_path(&ci.set, path, a.lambda).map_err(flag_error)?,
            None => LoadProgram::proportional(&gs.system, a.lambda),
        };
        return Ok(Problem {
            sys: gs.system.clone(),
            program,
            w_star_factor: Some(ci.mat.w_star(1.0, ci.case.p0, ci.set.mean_a())),
            galerkin: Some(gs),
        });
    }
    let sys =
        FrictionSystem::from_load_case(&ci.set, &ci.mat, &ci.case, a.coupling.into()).map_err(flag_error)?;
    let program = match &ci.path {
        Some(path) => LoadProgram::stress_path(&ci.set, path, a.lambda).map_err(flag_error)?,
        None => LoadProgram::proportional(&sys, a.lambda),
    };
    Ok(Problem {
        sys,
        program,
        w_star_factor: Some(ci.mat.w_star(1.0, ci.case.p0, ci.set.mean_a())),
        galerkin: None,
    })
}

fn initial_slips(a: &Args, sys: &FrictionSystem) -> Result<Option<Vec<f64>>, CliError> {
    match a.init.as_str() {
        "zero" => Ok(None),
        "random" => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed.unwrap_or(DEFAULT_SEED));
            let mut s = SlipSampler::new(sys, None, None, &mut rng)?;
            Ok(Some(s.sample(&mut rng)))
        }
        file => Ok(Some(read_initial_slips(Path::new(file), sys.n())?)),
    }
}

fn write_trace(path: &Path, rows: &[TraceRow], n: usize) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::input(format!("{}: {e}", path.display()));
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(out, "event,g,node,state,v,w,Q,P,dissipation").map_err(io)?;
    for (e, r) in rows.iter().enumerate() {
        for j in 0..n {
            writeln!(
                out,
                "{e},{},{j},{},{},{},{},{},{}",
                r.g,
                r.states[j].code(),
                r.x[j],
                r.x[n + j],
                r.forces[j],
                r.forces[n + j],
                r.dissipation
            )
            .map_err(io)?;
        }
    }
    out.flush().map_err(io)
}

/// The JSON object of a run: W, W*, β, statuses, and per crack (0-based) the last cycle's
/// `W_j`, slip total variation, largest opening and activity, with the activity margin.
pub fn result_json(
    res: &CycleResult,
    n: usize,
    w_star_factor: Option<f64>,
    method: &str,
) -> serde_json::Value {
    let split = n.min(res.state_at_g1.len());
    serde_json::json!({
        "status": res.status,
        "W": res.w,
        "W_star": match (res.w, w_star_factor) { (Some(w), Some(c)) => Some(w * c), _ => None },
        "beta": res.beta,
        "cycles": res.cycles,
        "converged": res.converged,
        "initial_ramp_used": res.initial_ramp_used,
        "W_per_cycle": res.w_per_cycle,
        "W_initial": res.w_initial,
        "state_at_g1": {"v": &res.state_at_g1[..split], "w": &res.state_at_g1[split..]},
        "per_crack": {
            "W": res.node_dissipation,
            "slip_variation": res.slip_variation,
            "max_opening": res.max_opening,
            "active": res.active_last_cycle,
        },
        "active_margin": res.active_margin,
        "events": res.events,
        "unverified_events": res.unverified_events,
        "unverified": res.unverified,
        "failure": res.failure,
        "method": method,
        "protocol": PROTOCOL,
    })
}

/// Check the problem's scales before running (an input error, exit 2, names the value).
fn check_scales(op: &dyn Operator, program: &LoadProgram) -> Result<(), CliError> {
    Scales::new(op, program).map(|_| ()).map_err(flag_error)
}

/// One dense run of `model`: the result, its JSON object, the method label and, on the
/// higher-order model, the crack-level report (already written into the JSON). The event
/// trace is written only when `write_trace_file` (the primary model of a comparison).
fn dense_run(
    a: &Args,
    cracks: Option<CrackSet>,
    method: CycleMethod,
    model: CrackModel,
    write_trace_file: bool,
) -> Result<DenseRun, CliError> {
    let galerkin = match model {
        CrackModel::Galerkin(o) => Some(o),
        CrackModel::FirstOrder => None,
    };
    let prob = build_dense(a, cracks, galerkin)?;
    check_scales(&prob.sys, &prob.program)?;
    let opts = CycleOptions {
        max_cycles: a.max_cycles,
        tol: a.tol.unwrap_or(1e-9),
        method: match method {
            CycleMethod::Incremental => Method::Incremental(a.steps.unwrap_or(1000)),
            _ => Method::Exact,
        },
        ..Default::default()
    };
    opts.validate().map_err(flag_error)?;
    let v0 = initial_slips(a, &prob.sys)?;
    let n = prob.sys.n();
    let mut rows: Vec<TraceRow> = Vec::new();
    let tracing = write_trace_file && a.trace.is_some();
    let res = if tracing {
        run_cycles(&prob.sys, &prob.program, v0.as_deref(), &opts, &mut rows)
    } else {
        run_cycles(&prob.sys, &prob.program, v0.as_deref(), &opts, &mut NoTrace)
    };
    if let (Some(t), true) = (&a.trace, tracing) {
        write_trace(t, &rows, n)?;
    }
    let label = match opts.method {
        Method::Exact => "exact".to_string(),
        Method::Incremental(s) => format!("incremental ({s} steps per segment)"),
    };
    let mut out = result_json(&res, n, prob.w_star_factor, &label);
    let mut crack_level = None;
    if let (Some(gs), Some(o)) = (&prob.galerkin, galerkin) {
        let rep =
            CrackLevelCycle::new(gs, &prob.program, &res, &opts.exact, o.modes).map_err(|f| CliError {
                code: EXIT_SOLVER,
                message: format!("the replay of the steady cycle for partial slip failed: {f:?}"),
            })?;
        if !rep.modes_capped.is_empty() {
            eprintln!(
                "note: cracks {:?} reached {} modes, the cap of --modes auto: their truncation error may exceed --mode-tol",
                rep.modes_capped,
                crackdamp::galerkin::MAX_MODES
            );
        }
        rep.write_into(&mut out);
        crack_level = Some(rep);
    }
    Ok(DenseRun {
        res,
        out,
        label,
        crack_level,
        w_star_factor: prob.w_star_factor,
    })
}

/// A finished dense run ([`dense_run`]).
struct DenseRun {
    res: CycleResult,
    out: serde_json::Value,
    label: String,
    /// The higher-order model's crack-level report.
    crack_level: Option<CrackLevelCycle>,
    w_star_factor: Option<f64>,
}

fn run_dense(a: &Args, cracks: Option<CrackSet>, method: CycleMethod, reason: Option<String>) -> CmdResult {
    let selection = a.model.selection()?;
    let compared = match selection.compared() {
        Some(other) => Some(dense_run(a, cracks.clone(), method, other, false)?),
        None => None,
    };
    let mut main = dense_run(a, cracks, method, selection.model, true)?;
    if let Some(r) = reason {
        main.out["method_reason"] = serde_json::json!(r);
    }
    let mut compared_failed = false;
    if let Some(other) = &compared {
        let cmp = ModelComparison::cycle_of_runs(
            &selection.model,
            (&main.res, main.crack_level.as_ref()),
            (&other.res, other.crack_level.as_ref()),
            main.w_star_factor,
        );
        compared_failed = !cmp.compared_guaranteed();
        main.out["compare_models"] = serde_json::to_value(&cmp).expect("serialisable");
    }
    let code = report(a, &main.res, &main.out, &main.label)?;
    match &compared {
        Some(other) if code == ExitCode::SUCCESS && compared_failed => {
            eprintln!(
                "crackdamp: the compared model's run did not reach a guaranteed steady state ({:?})",
                other.res.status
            );
            Ok(ExitCode::from(EXIT_SOLVER))
        }
        _ => Ok(code),
    }
}

fn run_large_n(a: &Args, set: CrackSet, reason: Option<String>) -> CmdResult {
    let ci = crack_input(a, set)?;
    let opts = LargeOptions::with_settings(&LargeSettings {
        max_cycles: a.max_cycles,
        steps: a.steps,
        eps: a.eps,
        ss_tol: a.tol,
    })
    .map_err(flag_error)?;
    let v0 = match a.init.as_str() {
        "zero" => None,
        file => Some(read_initial_slips(Path::new(file), ci.set.len())?),
    };
    let res = run_large_case(
        &ci.set,
        &ci.mat,
        &ci.case,
        ci.path.as_ref(),
        a.lambda,
        v0.as_deref(),
        &opts,
    )
    .map_err(flag_error)?;
    let label = opts.label();
    let factor = ci.mat.w_star(1.0, ci.case.p0, ci.set.mean_a());
    let mut out = result_json(&res.cycle, ci.set.len(), Some(factor), &label);
    out["method_reason"] = serde_json::json!(reason);
    out["large_n"] = serde_json::to_value(res.options).expect("serialisable");
    report(a, &res.cycle, &out, &label)
}

/// The higher-order model by the large-N method ([`GalerkinLargeCase::run`]: the node
/// operator is the library's choice).
fn run_large_galerkin(
    a: &Args,
    set: CrackSet,
    galerkin: GalerkinOptions,
    reason: Option<String>,
) -> CmdResult {
    if a.eps.is_some() {
        return Err(CliError::input(
            "--eps sets the first-order sparse operator; the higher-order model's node operators have their own accuracy",
        ));
    }
    let opts = LargeOptions::with_settings(&LargeSettings {
        max_cycles: a.max_cycles,
        steps: a.steps,
        eps: None,
        ss_tol: a.tol,
    })
    .map_err(flag_error)?;
    let ci = crack_input(a, set)?;
    let case = GalerkinLargeCase {
        set: &ci.set,
        mat: &ci.mat,
        case: &ci.case,
        path: ci.path.as_ref(),
        lambda: a.lambda,
        galerkin: &galerkin,
        opts: &opts,
    };
    let v0 = match a.init.as_str() {
        "zero" => None,
        file => Some(read_initial_slips(
            Path::new(file),
            case.nodes().map_err(flag_error)?,
        )?),
    };
    let done = case
        .run(v0.as_deref(), available_bytes().unwrap_or(u64::MAX))
        .map_err(|e| match e {
            GalerkinLargeError::Input(e) => flag_error(e),
            GalerkinLargeError::Replay(f) => CliError {
                code: EXIT_SOLVER,
                message: format!("the replay of the steady cycle for partial slip failed: {f:?}"),
            },
        })?;
    let reason = Some(match reason {
        Some(r) => format!("{r}; {}", done.operator_reason),
        None => done.operator_reason.clone(),
    });
    let run = &done.run;
    let mut out = result_json(
        &run.large.cycle,
        done.nodes,
        Some(done.w_star_factor),
        &done.label,
    );
    out["method_reason"] = serde_json::json!(reason);
    out["large_n"] = serde_json::to_value(run.large.options).expect("serialisable");
    if !run.crack_level.modes_capped.is_empty() {
        eprintln!(
            "note: cracks {:?} reached {} modes, the cap of --modes auto: their truncation error may exceed --mode-tol",
            run.crack_level.modes_capped,
            crackdamp::galerkin::MAX_MODES
        );
    }
    run.crack_level.write_into(&mut out);
    report(a, &run.large.cycle, &out, &done.label)
}

/// Print the result and choose the exit status: 2 for input the driver refused, 3 for a
/// run without a guaranteed steady state or with unproven rate problems.
fn report(a: &Args, res: &CycleResult, out: &serde_json::Value, label: &str) -> CmdResult {
    if let Some(msg) = res.input_error() {
        return Err(CliError::input(msg.to_string()));
    }
    if a.json {
        print_json(out);
    } else {
        println!("status: {:?} ({label})", res.status);
        if let Some(w) = res.w {
            println!("W per cycle (last) = {w:.9e}");
        }
        if let Some(ws) = out["W_star"].as_f64() {
            println!("W* = {ws:.9e}");
        }
        let beta = out.get("modes").and(out["beta"].as_f64()).unwrap_or(res.beta);
        println!(
            "beta = {}, cycles = {}, events = {}",
            beta, res.cycles, res.events
        );
        if let Some(f) = &res.failure {
            println!("failure: {f:?}");
        }
        if out.get("modes").is_some() {
            print!("{}", galerkin_text(out));
        }
        if let Some(c) = out.get("compare_models") {
            print!("{}", compare_text(c, &["W", "W_star", "beta"]));
        }
    }
    if !res.converged {
        eprintln!(
            "crackdamp: the run did not reach a guaranteed steady state ({:?})",
            res.status
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    if res.unverified_events > 0 {
        let nodes: Vec<String> = res
            .unverified
            .iter()
            .map(|u| format!("g = {} at nodes {:?}", u.g, u.nodes))
            .collect();
        eprintln!(
            "crackdamp: {} rate problem(s) were solved but their uniqueness could not be proven (see `unverified`): {}",
            res.unverified_events,
            nodes.join("; ")
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

/// The higher-order model's lines of the text output.
fn galerkin_text(out: &serde_json::Value) -> String {
    let modes: Vec<u64> = out["modes"]
        .as_array()
        .map(|v| v.iter().filter_map(serde_json::Value::as_u64).collect())
        .unwrap_or_default();
    let (lo, hi) = (
        modes.iter().min().copied().unwrap_or(0),
        modes.iter().max().copied().unwrap_or(0),
    );
    let mut s = format!(
        "model = galerkin, modes per crack {lo}..{hi} ({} nodes), nodes active = {}\n",
        out["nodes"], out["nodes_active_fraction"]
    );
    for (key, what) in [
        ("partial_slip_cracks", "partial slip"),
        ("partial_contact_cracks", "partial contact"),
    ] {
        let list: Vec<String> = out[key]
            .as_array()
            .map(|v| {
                v.iter()
                    .map(|c| {
                        format!(
                            "crack {} ({:.3} of the cycle)",
                            c["crack"],
                            c["fraction"].as_f64().unwrap_or(0.0)
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        if !list.is_empty() {
            s += &format!("{what}: {}\n", list.join(", "));
        }
    }
    s
}

/// The text form of a `compare_models` object for the named values.
pub fn compare_text(c: &serde_json::Value, keys: &[&str]) -> String {
    let show = |v: &serde_json::Value| v.as_f64().map_or_else(|| "-".to_string(), |x| format!("{x:.9e}"));
    let mut s = String::from("compare models: first-order | galerkin | relative difference\n");
    for k in keys {
        s += &format!(
            "  {k:<8} {} | {} | {}\n",
            show(&c["first_order"][*k]),
            show(&c["galerkin"][*k]),
            show(&c["relative_difference"][*k])
        );
    }
    s
}

pub fn run(a: &Args) -> CmdResult {
    check_scalar("--lambda", a.lambda, false)?;
    if a.lambda < 0.0 {
        return Err(CliError::input(format!(
            "invalid --lambda: must be ≥ 0, got {}",
            a.lambda
        )));
    }
    let cracks = match &a.input.cracks {
        Some(p) if a.input.system.is_none() => Some(read_cracks(p)?),
        _ => None,
    };
    let model = a.model.model()?;
    let n = match (&cracks, model) {
        (None, _) if a.model.needs_galerkin() => {
            return Err(CliError::input(
                "--model galerkin and --compare-models need a crack CSV (a bare --system has no cracks to carry modes)",
            ));
        }
        (Some(set), _) if a.model.needs_galerkin() => {
            // The method policy sees the node count of the higher-order model.
            let mat = a.material.material()?;
            let opts = a.model.galerkin_options()?;
            let nodes = choose_layout(set, &mat, opts.modes, a.coupling.into())
                .map_err(flag_error)?
                .total();
            nodes.max(set.len())
        }
        (set, _) => set.as_ref().map_or(0, CrackSet::len),
    };
    let input = CycleInput {
        n,
        bare_system: cracks.is_none(),
        uncoupled: a.coupling == CouplingArg::None,
        random_init: a.init == "random",
        trace: a.trace.is_some(),
        higher_order: a.model.needs_galerkin(),
        compare_models: a.model.compare_models,
    };
    let choice = resolve_cycle_method(a.method.into(), &input, available_bytes()).map_err(flag_error)?;
    check_applicable(a, choice.method, choice.reason.as_deref())?;
    match (choice.method, cracks) {
        (CycleMethod::LargeN, Some(set)) => match model {
            CrackModel::Galerkin(opts) => run_large_galerkin(a, set, opts, choice.reason),
            CrackModel::FirstOrder => run_large_n(a, set, choice.reason),
        },
        (method, cracks) => run_dense(a, cracks, method, choice.reason),
    }
}
