//! `crackdamp cycle`: steady-cycle dissipation of a crack set or a bare discrete system.

use super::{
    CliError, CmdResult, EXIT_SOLVER, MaterialArgs, SystemArgs, check_scalar, friction_and_loads, print_json,
    read_cracks, stress,
};
use crackdamp::loading::Stress;
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, Method, PROTOCOL, run_cycles};
use crackdamp::solver::init::{SlipSampler, read_initial_slips};
use crackdamp::solver::largen::{
    LargeOptions, LargeProblem, Method as LargeMethod, choose_method, run_large_problem,
};
use crackdamp::solver::{NoTrace, TraceRow};
use crackdamp::system::{Coupling, FrictionSystem};
use rand::SeedableRng;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Default seed for `--init random`.
pub const DEFAULT_SEED: u64 = 20110101;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Dense exact below N = 500 (and while the dense matrix fits in half the available
    /// memory), large-N otherwise; the output says which was used and why.
    Auto,
    Exact,
    Incremental,
    /// Sparse/FMM operator with implicit Gauss–Seidel steps (approximate; `--eps`, `--steps`).
    LargeN,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: SystemArgs,
    /// A closed load path instead of S0/S1: CSV with columns sxx,sxy,syy (vertices, repeated cyclically, times p0).
    #[arg(long, conflicts_with_all = ["s0", "s1", "system"])]
    pub path: Option<PathBuf>,
    /// Load factor λ ≥ 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub lambda: f64,
    /// Initial slips: `zero`, `random` (hit-and-run over the admissible set, with --seed), or a CSV file with column v0.
    #[arg(long, default_value = "zero")]
    pub init: String,
    /// Seed for --init random.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Maximum number of cycles.
    #[arg(long, default_value_t = 200)]
    pub max_cycles: usize,
    /// Steady-state tolerance relative to (force scale)/k.
    #[arg(long, default_value_t = 1e-9)]
    pub tol: f64,
    /// Algorithm.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    /// Steps per half cycle for --method incremental (default 1000) or large-n (default 16).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Accuracy of the sparse operator for --method large-n (default 0.1; 1e-6 ≤ eps ≤ 0.5).
    #[arg(long)]
    pub eps: Option<f64>,
    /// Crack interaction: full (Ks) or none (diagonal only).
    #[arg(long, default_value_t = Coupling::Full)]
    pub coupling: Coupling,
    /// Write every event (long format: event,g,node,state,v,w,Q,P,dissipation) to this CSV.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn read_path(path: &Path) -> Result<Vec<Stress>, CliError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    let rows = crackdamp::geometry::parse_numeric_csv(&text, path, &["sxx", "sxy", "syy"])?;
    if rows.len() < 2 {
        return Err(CliError::input(format!(
            "{}: a load path needs at least two vertices",
            path.display()
        )));
    }
    Ok(rows
        .into_iter()
        .map(|(_, v)| Stress::new(v[0], v[1], v[2]))
        .collect())
}

/// Everything a run needs, from either input form.
pub struct Problem {
    pub sys: FrictionSystem,
    pub program: LoadProgram,
    pub w_star_factor: Option<f64>,
}

pub fn build(a: &Args) -> Result<Problem, CliError> {
    let lambda = check_scalar("--lambda", a.lambda, false)?;
    if lambda < 0.0 {
        return Err(CliError::input(format!(
            "invalid --lambda: must be ≥ 0, got {lambda}"
        )));
    }
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    if let Some(sys_path) = &a.input.system {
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
        let program = LoadProgram::proportional(&sys, lambda);
        return Ok(Problem {
            sys,
            program,
            w_star_factor: None,
        });
    }
    let path = a.input.cracks.as_ref().expect("clap requires cracks or --system");
    let set = read_cracks(path)?;
    let mat = a.material.material()?;
    let f = a
        .input
        .friction
        .ok_or_else(|| CliError::input("--friction is required with a crack set"))?;
    let f = check_scalar("--friction", f, false)?;
    let (sys, program) = if let Some(pp) = &a.path {
        let verts = read_path(pp)?;
        let sys = FrictionSystem::from_cracks(&set, &mat, f, &verts[0], &Stress::default(), p0, a.coupling)?;
        let program = LoadProgram::stress_path(&set, &verts, p0)?;
        (sys, program)
    } else {
        let s0 = stress(
            a.input
                .s0
                .as_deref()
                .ok_or_else(|| CliError::input("--s0 is required (or --path)"))?,
            "--s0",
        )?;
        let s1 = stress(
            a.input
                .s1
                .as_deref()
                .ok_or_else(|| CliError::input("--s1 is required (or --path)"))?,
            "--s1",
        )?;
        let sys = FrictionSystem::from_cracks(&set, &mat, f, &s0, &s1, p0, a.coupling)?;
        let program = LoadProgram::proportional(&sys, lambda);
        (sys, program)
    };
    let factor = mat.w_star(1.0, p0, set.mean_a());
    Ok(Problem {
        sys,
        program,
        w_star_factor: Some(factor),
    })
}

pub fn options(a: &Args) -> Result<CycleOptions, CliError> {
    let opts = CycleOptions {
        max_cycles: a.max_cycles,
        tol: a.tol,
        method: match a.method {
            MethodArg::Incremental => Method::Incremental(a.steps.unwrap_or(1000)),
            _ => Method::Exact,
        },
        ..Default::default()
    };
    opts.validate()?;
    Ok(opts)
}

pub fn initial_slips(a: &Args, sys: &FrictionSystem) -> Result<Option<Vec<f64>>, CliError> {
    match a.init.as_str() {
        "zero" => Ok(None),
        "random" => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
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

pub fn result_json(
    res: &CycleResult,
    n: usize,
    w_star_factor: Option<f64>,
    method: &str,
) -> serde_json::Value {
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
        "state_at_g1": {"v": &res.state_at_g1[..n.min(res.state_at_g1.len())], "w": &res.state_at_g1[n.min(res.state_at_g1.len())..]},
        "events": res.events,
        "unverified_events": res.unverified_events,
        "failure": res.failure,
        "method": method,
        "protocol": PROTOCOL,
    })
}

/// Resolve `--method auto` for a crack set of `n` cracks.
fn resolve_method(a: &Args, n: usize) -> (MethodArg, Option<String>) {
    match a.method {
        MethodArg::Auto => {
            if a.input.system.is_some()
                || a.path.is_some()
                || a.coupling == Coupling::None
                || a.init == "random"
            {
                return (
                    MethodArg::Exact,
                    Some("dense exact: the input needs the dense system".into()),
                );
            }
            let avail = available_bytes().unwrap_or(u64::MAX);
            let c = choose_method(n, avail);
            let m = if c.method == LargeMethod::LargeN {
                MethodArg::LargeN
            } else {
                MethodArg::Exact
            };
            (m, Some(c.reason))
        }
        m => (m, None),
    }
}

fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn run_large_n(a: &Args, reason: Option<String>) -> CmdResult {
    if a.input.system.is_some()
        || a.path.is_some()
        || a.coupling == Coupling::None
        || a.init == "random"
        || a.trace.is_some()
    {
        return Err(CliError::input(
            "--method large-n supports crack sets with --s0/--s1, full coupling, --init zero or FILE, and no --trace",
        ));
    }
    let lambda = check_scalar("--lambda", a.lambda, false)?;
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    let set = read_cracks(a.input.cracks.as_ref().expect("clap requires cracks or --system"))?;
    let mat = a.material.material()?;
    let (f, s0, s1) = friction_and_loads(a.input.friction, a.input.s0.as_deref(), a.input.s1.as_deref())?;
    let mut opts = LargeOptions {
        max_cycles: a.max_cycles,
        ..Default::default()
    };
    if let Some(st) = a.steps {
        opts.steps = st;
    }
    if let Some(e) = a.eps {
        opts.eps = e;
    }
    opts.validate()?;
    let v0 = match a.init.as_str() {
        "zero" => None,
        file => Some(read_initial_slips(Path::new(file), set.len())?),
    };
    let prob = LargeProblem::new(&set, &mat, f, &s0, &s1, p0, opts.eps, opts.leaf_target)?;
    let res = run_large_problem(&prob, lambda, v0.as_deref(), &opts);
    let method = format!(
        "large-n (eps = {}, {} steps per half cycle)",
        opts.eps, opts.steps
    );
    let mut out = result_json(
        &res.cycle,
        set.len(),
        Some(mat.w_star(1.0, p0, set.mean_a())),
        &method,
    );
    out["method_reason"] = serde_json::json!(reason);
    out["large_n"] = serde_json::to_value(&res).expect("serialisable")["options"].clone();
    if a.json {
        print_json(&out);
    } else {
        println!("status: {:?} ({method})", res.cycle.status);
        if let Some(w) = res.cycle.w {
            println!("W per cycle (last) = {w:.9e}");
        }
        println!("beta = {}, cycles = {}", res.cycle.beta, res.cycle.cycles);
    }
    if !res.cycle.converged {
        eprintln!(
            "crackdamp: the run did not reach a steady state ({:?})",
            res.cycle.status
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run(a: &Args) -> CmdResult {
    let n_hint = match &a.input.cracks {
        Some(p) if a.method == MethodArg::Auto => read_cracks(p)?.len(),
        _ => 0,
    };
    let (method, reason) = resolve_method(a, n_hint);
    if method == MethodArg::LargeN {
        return run_large_n(a, reason);
    }
    let prob = build(a)?;
    let opts = options(a)?;
    let v0 = initial_slips(a, &prob.sys)?;
    let n = prob.sys.n();
    let mut rows: Vec<TraceRow> = Vec::new();
    let res = if a.trace.is_some() {
        run_cycles(&prob.sys, &prob.program, v0.as_deref(), &opts, &mut rows)
    } else {
        run_cycles(&prob.sys, &prob.program, v0.as_deref(), &opts, &mut NoTrace)
    };
    if let Some(t) = &a.trace {
        write_trace(t, &rows, n)?;
    }
    let method = match opts.method {
        Method::Exact => "exact".to_string(),
        Method::Incremental(s) => format!("incremental ({s} steps per segment)"),
    };
    let mut out = result_json(&res, n, prob.w_star_factor, &method);
    if let Some(r) = reason {
        out["method_reason"] = serde_json::json!(r);
    }
    if a.json {
        print_json(&out);
    } else {
        println!("status: {:?}", res.status);
        if let Some(w) = res.w {
            println!("W per cycle (last) = {w:.9e}");
        }
        if let Some(ws) = out["W_star"].as_f64() {
            println!("W* = {ws:.9e}");
        }
        println!(
            "beta = {}, cycles = {}, events = {}",
            res.beta, res.cycles, res.events
        );
        if let Some(f) = &res.failure {
            println!("failure: {f:?}");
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
        eprintln!(
            "crackdamp: {} rate problem(s) were solved but their uniqueness could not be proven (see `unverified_events`)",
            res.unverified_events
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}
