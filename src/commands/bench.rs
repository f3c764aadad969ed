//! `crackdamp bench`: reproducible timings of the large-N path (issue 6), with wall and
//! CPU time, peak memory (VmHWM) and the machine, on seeded populations.
//!
//! * `scale`: steady-state W at λ of one population (dense exact or large-N, chosen
//!   automatically or forced), with W_uncoupled (Eq. 44) and W/W_uncoupled.
//! * `compare`: the large-N method against the dense exact solver on the same population,
//!   over lists of `eps` and steps.
//! * `uncoupled`: Eq. (44) summed over 10⁷ cracks generated on the fly, or streamed from
//!   a crack CSV.
//! * `population`: generating N non-intersecting cracks and computing I (Eq. 42).
//! * `study`: the realisation spread of W/W_uncoupled at λ for several N (Section 5.1).
//! * `lambda2`: λ2 (complete-contact shakedown LP) with the sparse model, optionally
//!   against the dense LP.

use super::{CliError, CmdResult, EXIT_SOLVER, MaterialArgs, print_json, read_cracks, stress};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate, interaction_coefficient};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, run_cycles};
use crackdamp::solver::largen::{LargeOptions, LargeResult, Method, choose_method, run_large};
use crackdamp::system::{Coupling, FrictionSystem};
use crackdamp::uncoupled;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(clap::Subcommand, Debug)]
pub enum Which {
    /// Steady-state W of one population at λ (time, peak memory, method, W, W_uncoupled).
    Scale(ScaleArgs),
    /// Large-N against the dense exact solver on one population (lists of eps and steps).
    Compare(CompareArgs),
    /// Eq. (44) over many cracks, generated on the fly or streamed from a CSV.
    Uncoupled(UncoupledArgs),
    /// Generate N non-intersecting cracks and compute I (Eq. 42).
    Population(PopulationArgs),
    /// Realisation spread of W/W_uncoupled for several N (Section 5.1, Fig. 5 type).
    Study(StudyArgs),
    /// λ2 (complete-contact shakedown LP) with the sparse model, optionally against the dense LP.
    Lambda2(Lambda2Args),
}

#[derive(clap::Args, Debug)]
pub struct Lambda2Args {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 10_000)]
    pub n: usize,
    /// Sparse-operator accuracy eps.
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Also solve the dense LP (O(N²) memory; N up to about 10³) and report the error.
    #[arg(long)]
    pub dense: bool,
    /// Stop when the certified bracket of λ2 is narrower than this (relative); 0 = iterate
    /// the working-set LP to convergence.
    #[arg(long, default_value_t = 0.0)]
    pub gap: f64,
    /// Maximum LP solves of the working-set iteration.
    #[arg(long, default_value_t = 60)]
    pub max_iter: usize,
    #[command(flatten)]
    pub load: Load,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Method selection on the CLI.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// `choose_method(N, MemAvailable)`.
    Auto,
    /// The sparse operator and the incremental Gauss–Seidel method.
    LargeN,
    /// The dense stiffness and the exact event-driven solver.
    DenseExact,
}

/// The loading and population options shared by the subcommands.
#[derive(clap::Args, Debug, Clone)]
pub struct Load {
    /// Friction coefficient f ≥ 0.
    #[arg(long, default_value_t = 0.6, allow_hyphen_values = true)]
    pub friction: f64,
    /// Mean stress S0 (times p0).
    #[arg(long, default_value = "-1,0,-1", allow_hyphen_values = true)]
    pub s0: String,
    /// Cyclic stress S1 (times p0 λ g).
    #[arg(long, default_value = "0,1,0", allow_hyphen_values = true)]
    pub s1: String,
    /// Load factor λ ≥ 0.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    pub lambda: f64,
    /// Stress scale p0 > 0.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub p0: f64,
    /// Mean semi-length ā of generated populations (default 0.1/√N in the unit square,
    /// I ≈ 0.27–0.31); sizes uniform on [ā/2, 3ā/2].
    #[arg(long, allow_hyphen_values = true)]
    pub mean_a: Option<f64>,
    /// Seed of the generated population.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub material: MaterialArgs,
}

/// Large-N settings on the CLI (defaults of `LargeOptions`).
#[derive(clap::Args, Debug, Clone)]
pub struct LargeArgs {
    /// Sparse-operator accuracy eps (per-coefficient relative error bound).
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Steps per half cycle.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Steps per far-field (FMM) block.
    #[arg(long)]
    pub far_every: Option<usize>,
    /// Steady-state tolerance relative to (force scale)/k.
    #[arg(long, allow_hyphen_values = true)]
    pub ss_tol: Option<f64>,
}

impl LargeArgs {
    fn options(&self) -> Result<LargeOptions, CliError> {
        let mut o = LargeOptions::default();
        if let Some(e) = self.eps {
            o.eps = e;
        }
        if let Some(s) = self.steps {
            o.steps = s;
        }
        if let Some(m) = self.far_every {
            o.far_every = m;
        }
        if let Some(t) = self.ss_tol {
            o.ss_tol = t;
            o.far_tol = o.far_tol.min(t);
            o.tol = o.tol.min(o.far_tol);
        }
        o.validate()?;
        Ok(o)
    }
}

#[derive(clap::Args, Debug)]
pub struct ScaleArgs {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 10_000)]
    pub n: usize,
    /// Use this crack CSV instead of generating a population.
    #[arg(long, conflicts_with = "n")]
    pub cracks: Option<PathBuf>,
    /// Method.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    #[command(flatten)]
    pub load: Load,
    #[command(flatten)]
    pub large: LargeArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// eps values to run (comma-separated; default steps).
    #[arg(long, default_value = "0.3,0.1,0.03,0.01", allow_hyphen_values = true)]
    pub eps_list: String,
    /// Steps per half cycle to run (comma-separated; default eps).
    #[arg(long, default_value = "4,8,16,32,64")]
    pub steps_list: String,
    #[command(flatten)]
    pub load: Load,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct UncoupledArgs {
    /// Number of cracks generated on the fly (sizes uniform on [ā/2, 3ā/2], φ uniform).
    #[arg(long, default_value_t = 10_000_000)]
    pub n: usize,
    /// Stream (a, φ) from this crack CSV instead (line by line).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the generated cracks to this CSV (x = y = 0; for testing --csv), then exit.
    #[arg(long)]
    pub write_csv: Option<PathBuf>,
    #[command(flatten)]
    pub load: Load,
    /// Repetitions of the sum (the median time is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct PopulationArgs {
    /// Number of cracks.
    #[arg(long, default_value_t = 1_000_000)]
    pub n: usize,
    /// Mean semi-length (default 0.1/√N).
    #[arg(long, allow_hyphen_values = true)]
    pub mean_a: Option<f64>,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Population sizes (comma-separated).
    #[arg(long, default_value = "100,1000,10000")]
    pub n_list: String,
    /// Realisations per size (seeds 1..=R).
    #[arg(long, default_value_t = 20)]
    pub realisations: usize,
    /// Method.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    #[command(flatten)]
    pub load: Load,
    #[command(flatten)]
    pub large: LargeArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

// ---------------------------------------------------------------------------------------
// Machine and process measurements
// ---------------------------------------------------------------------------------------

fn proc_field(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Peak resident set size (VmHWM), bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    proc_field("/proc/self/status", "VmHWM:").map(|kb| kb * 1024)
}

/// Available memory (MemAvailable), bytes.
pub fn available_bytes() -> Option<u64> {
    proc_field("/proc/meminfo", "MemAvailable:").map(|kb| kb * 1024)
}

/// User + system CPU time of this process, seconds (from /proc/self/stat, 100 ticks/s).
pub fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &text[text.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

/// Print a benchmark's result (one JSON object with `--json`, pretty JSON otherwise).
fn emit(out: &Value, json: bool) -> CmdResult {
    if json {
        print_json(out);
    } else {
        println!("{}", serde_json::to_string_pretty(out).expect("JSON"));
    }
    Ok(ExitCode::SUCCESS)
}

fn machine() -> Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    json!({
        "cpu": cpu,
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "rayon_threads": rayon::current_num_threads(),
        "load_average": load,
        "mem_available_bytes": available_bytes(),
    })
}

/// A timer of wall and CPU time.
struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    fn start() -> Self {
        Clock {
            wall: Instant::now(),
            cpu: cpu_seconds().unwrap_or(0.0),
        }
    }
    fn read(&self) -> (f64, f64) {
        (
            self.wall.elapsed().as_secs_f64(),
            cpu_seconds().unwrap_or(0.0) - self.cpu,
        )
    }
}

fn parse_list<T: std::str::FromStr>(s: &str, name: &str) -> Result<Vec<T>, CliError> {
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<T>()
                .map_err(|_| CliError::input(format!("invalid {name}: `{p}` in `{s}`")))
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Running one population
// ---------------------------------------------------------------------------------------

struct Loads {
    mat: Material,
    f: f64,
    s0: Stress,
    s1: Stress,
    lambda: f64,
    p0: f64,
}

fn loads(l: &Load) -> Result<Loads, CliError> {
    let mat = l.material.material()?;
    let s0 = stress(&l.s0, "--s0")?;
    let s1 = stress(&l.s1, "--s1")?;
    super::check_scalar("--friction", l.friction, false)?;
    super::check_scalar("--lambda", l.lambda, false)?;
    super::check_scalar("--p0", l.p0, true)?;
    if l.friction < 0.0 || l.lambda < 0.0 {
        return Err(CliError::input("--friction and --lambda must be ≥ 0"));
    }
    Ok(Loads {
        mat,
        f: l.friction,
        s0,
        s1,
        lambda: l.lambda,
        p0: l.p0,
    })
}

fn population(n: usize, mean_a: Option<f64>, seed: u64) -> Result<(CrackSet, f64), CliError> {
    if n == 0 {
        return Err(CliError::input("--n must be ≥ 1"));
    }
    let spec = PopulationSpec {
        n,
        mean_a: mean_a.unwrap_or(0.1 / (n as f64).sqrt()),
        ..Default::default()
    };
    let p = generate(&spec, seed)?;
    Ok((p.set, p.interaction))
}

/// The outcome of one steady-state run by either method.
struct Run {
    cycle: CycleResult,
    details: Value,
}

fn run_one(set: &CrackSet, ld: &Loads, method: Method, opts: &LargeOptions) -> Result<Run, CliError> {
    match method {
        Method::DenseExact => {
            let sys = FrictionSystem::from_cracks(set, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.p0, Coupling::Full)?;
            let prog = LoadProgram::proportional(&sys, ld.lambda);
            let r = run_cycles(&sys, &prog, None, &CycleOptions::default(), &mut NoTrace);
            Ok(Run {
                details: json!({"events": r.events, "unverified_events": r.unverified_events}),
                cycle: r,
            })
        }
        Method::LargeN => {
            let case = crackdamp::loading::LoadCase::new(ld.f, ld.s0, ld.s1).with_p0(ld.p0);
            let r: LargeResult = run_large(set, &ld.mat, &case, ld.lambda, opts);
            Ok(Run {
                details: json!({
                    "options": r.options,
                    "fmm_order": r.fmm_order,
                    "fmm_levels": r.fmm_levels,
                    "near_pairs_per_crack": r.near_pairs_per_crack,
                    "steps": r.steps,
                    "sweeps": r.sweeps,
                    "node_solves": r.node_solves,
                    "fmm_evaluations": r.fmm_evaluations,
                    "far_iterations_extra": r.far_iterations_extra,
                    "far_unconverged_blocks": r.far_unconverged_blocks,
                    "max_far_discrepancy": r.max_far_discrepancy,
                    "memory_bytes_estimate": r.memory_bytes,
                    "build_seconds": r.build_seconds,
                    "solve_seconds": r.solve_seconds,
                }),
                cycle: r.cycle,
            })
        }
    }
}

fn pick(method: MethodArg, n: usize) -> (Method, String) {
    match method {
        MethodArg::LargeN => (Method::LargeN, "forced by --method large-n".into()),
        MethodArg::DenseExact => (Method::DenseExact, "forced by --method dense-exact".into()),
        MethodArg::Auto => {
            let c = choose_method(n, available_bytes().unwrap_or(u64::MAX));
            (c.method, c.reason)
        }
    }
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::DenseExact => "dense-exact",
        Method::LargeN => "large-n",
    }
}

fn w_uncoupled(set: &CrackSet, ld: &Loads) -> Result<f64, CliError> {
    let pairs: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.a, c.phi)).collect();
    Ok(uncoupled::dissipation_sum(&pairs, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.lambda, ld.p0)?.w_total)
}

// ---------------------------------------------------------------------------------------
// Subcommands
// ---------------------------------------------------------------------------------------

pub fn run(a: &Args) -> CmdResult {
    match &a.which {
        Which::Scale(s) => scale(s),
        Which::Compare(c) => compare(c),
        Which::Uncoupled(u) => uncoupled_bench(u),
        Which::Population(p) => population_bench(p),
        Which::Study(s) => study(s),
        Which::Lambda2(l) => lambda2_bench(l),
    }
}

fn lambda2_bench(a: &Lambda2Args) -> CmdResult {
    use crackdamp::shakedown_sparse::{Lambda2Options, Lambda2Status, lambda2_dense, lambda2_sparse};
    let ld = loads(&a.load)?;
    let (set, interaction) = population(a.n, a.load.mean_a, a.load.seed)?;
    let mut opts = Lambda2Options::default();
    if let Some(e) = a.eps {
        opts.eps = e;
    }
    opts.gap = a.gap;
    opts.max_iter = a.max_iter;
    let clock = Clock::start();
    let r = lambda2_sparse(&set, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.p0, &opts)?;
    let (w, c) = clock.read();
    let unc = uncoupled::dissipation(&set, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.lambda, ld.p0)?;
    let mut out = json!({
        "n": set.len(), "interaction": interaction, "eps": opts.eps,
        "status": r.status, "lambda2": r.lambda2, "lambda_certified": r.lambda_certified, "lambda_upper": r.lambda_upper, "dual_residual": r.dual_residual,
        "gap": r.gap(),
        "lambda_uncoupled": unc.lambda_uncoupled,
        "working_set": r.working_set.len(), "critical": r.critical.len(),
        "lps": r.lambda_history.len(), "lp_iterations": r.lp_iterations, "lambda_history": r.lambda_history, "bracket_history": r.bracket_history,
        "far_change": r.far_change, "note": r.note,
        "lp_seconds": r.lp_seconds, "wall_seconds": w, "cpu_seconds": c,
    });
    if a.dense {
        let sys = FrictionSystem::from_cracks(&set, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.p0, Coupling::Full)?;
        let clock = Clock::start();
        let rd = lambda2_dense(&sys)?;
        let (dw, dc) = clock.read();
        out["lambda2_dense"] = json!(rd.lambda2);
        out["dense_status"] = json!(rd.status);
        out["dense_wall_seconds"] = json!(dw);
        out["dense_cpu_seconds"] = json!(dc);
        out["rel_error"] = json!(match (r.lambda2, rd.lambda2) {
            (Some(x), Some(y)) => Some(x / y - 1.0),
            _ => None,
        });
    }
    out["peak_rss_bytes"] = json!(peak_rss_bytes());
    out["machine"] = machine();
    emit(&out, a.json)?;
    if matches!(r.status, Lambda2Status::MaxIterations | Lambda2Status::LpFailed) {
        eprintln!(
            "crackdamp: the large-N lambda2 iteration did not converge ({:?})",
            r.status
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

fn scale(a: &ScaleArgs) -> CmdResult {
    let ld = loads(&a.load)?;
    let opts = a.large.options()?;
    let clock = Clock::start();
    let (set, interaction) = match &a.cracks {
        Some(p) => {
            let s = read_cracks(p)?;
            let i = interaction_coefficient(&s);
            (s, i)
        }
        None => population(a.n, a.load.mean_a, a.load.seed)?,
    };
    let (gen_wall, gen_cpu) = clock.read();
    let n = set.len();
    let (method, reason) = pick(a.method, n);
    eprintln!(
        "crackdamp bench scale: N = {n}, I = {interaction:.4}, method {} ({reason})",
        method_name(method)
    );
    let clock = Clock::start();
    let run = run_one(&set, &ld, method, &opts)?;
    let (wall, cpu) = clock.read();
    let wu = w_uncoupled(&set, &ld)?;
    let w = run.cycle.w;
    let w_star = w.map(|w| ld.mat.w_star(w, ld.p0, set.mean_a()));
    let out = json!({
        "n": n,
        "mean_a": set.mean_a(),
        "interaction": interaction,
        "lambda": ld.lambda,
        "friction": ld.f,
        "method": method_name(method),
        "method_reason": reason,
        "status": run.cycle.status,
        "converged": run.cycle.converged,
        "failure": run.cycle.failure,
        "W": w,
        "W_star": w_star,
        "W_uncoupled": wu,
        "W_over_W_uncoupled": w.map(|w| w / wu),
        "W_per_cycle": run.cycle.w_per_cycle,
        "cycles": run.cycle.cycles,
        "beta": run.cycle.beta,
        "details": run.details,
        "generate_wall_seconds": gen_wall,
        "generate_cpu_seconds": gen_cpu,
        "solve_wall_seconds": wall,
        "solve_cpu_seconds": cpu,
        "peak_rss_bytes": peak_rss_bytes(),
        "machine": machine(),
    });
    if a.json {
        print_json(&out);
    } else {
        println!(
            "N = {n}, I = {interaction:.4}, method: {} ({reason})",
            method_name(method)
        );
        println!(
            "status: {:?}, cycles = {}, beta = {}",
            run.cycle.status, run.cycle.cycles, run.cycle.beta
        );
        match w {
            Some(w) => println!(
                "W = {w:.9e}, W_uncoupled = {wu:.9e}, W/W_uncoupled = {:.6}",
                w / wu
            ),
            None => println!("W = (none), W_uncoupled = {wu:.9e}"),
        }
        println!("time: solve {wall:.2} s wall / {cpu:.2} s CPU (generate {gen_wall:.2} s)");
        if let Some(b) = peak_rss_bytes() {
            println!("peak RSS: {:.1} MB", b as f64 / 1e6);
        }
        println!("machine: {}", out["machine"]);
    }
    if !run.cycle.converged {
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

fn compare(a: &CompareArgs) -> CmdResult {
    let ld = loads(&a.load)?;
    let eps_list: Vec<f64> = parse_list(&a.eps_list, "--eps-list")?;
    let steps_list: Vec<usize> = parse_list(&a.steps_list, "--steps-list")?;
    let (set, interaction) = population(a.n, a.load.mean_a, a.load.seed)?;
    let n = set.len();
    eprintln!("crackdamp bench compare: N = {n}, I = {interaction:.4}; dense exact first");
    let clock = Clock::start();
    let exact = run_one(&set, &ld, Method::DenseExact, &LargeOptions::default())?;
    let (ew, ec) = clock.read();
    let we = exact.cycle.w.ok_or_else(|| CliError {
        code: EXIT_SOLVER,
        message: format!(
            "the dense exact solver did not converge: {:?}",
            exact.cycle.failure
        ),
    })?;
    eprintln!("dense exact: W = {we:.12e} ({ew:.1} s wall, {ec:.1} s CPU)");
    let mut rows = Vec::new();
    let mut one = |label: &str, o: LargeOptions| -> Result<(), CliError> {
        let clock = Clock::start();
        let r = run_one(&set, &ld, Method::LargeN, &o)?;
        let (w, c) = clock.read();
        let wl = r.cycle.w;
        let rel = wl.map(|x| x / we - 1.0);
        eprintln!(
            "{label}: eps {} steps {}: W = {wl:?}, rel error {rel:?} ({w:.2} s, {c:.2} s CPU)",
            o.eps, o.steps
        );
        rows.push(
            json!({"sweep": label, "eps": o.eps, "steps": o.steps, "W": wl, "rel_error": rel,
            "converged": r.cycle.converged, "wall_seconds": w, "cpu_seconds": c, "details": r.details}),
        );
        Ok(())
    };
    for &e in &eps_list {
        one(
            "eps",
            LargeOptions {
                eps: e,
                ..Default::default()
            },
        )?;
    }
    for &s in &steps_list {
        one(
            "steps",
            LargeOptions {
                steps: s,
                ..Default::default()
            },
        )?;
    }
    let out = json!({
        "n": n, "interaction": interaction, "lambda": ld.lambda,
        "W_dense_exact": we, "dense_exact_wall_seconds": ew, "dense_exact_cpu_seconds": ec,
        "dense_exact_cycles": exact.cycle.cycles, "dense_exact_details": exact.details,
        "runs": rows, "peak_rss_bytes": peak_rss_bytes(), "machine": machine(),
    });
    emit(&out, a.json)
}

fn uncoupled_bench(a: &UncoupledArgs) -> CmdResult {
    let ld = loads(&a.load)?;
    let mut out = json!({"lambda": ld.lambda, "machine": machine()});
    if let Some(path) = &a.csv {
        let clock = Clock::start();
        let stream = uncoupled::csv_stream(path)?;
        let r = uncoupled::dissipation_streaming(stream, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.lambda, ld.p0)?;
        let (w, c) = clock.read();
        out["source"] = json!(path.display().to_string());
        out["n"] = json!(r.n);
        out["W_uncoupled"] = json!(r.w_total);
        out["W_star"] = json!(r.w_star);
        out["slipping"] = json!(r.slipping);
        out["stream_wall_seconds"] = json!(w);
        out["stream_cpu_seconds"] = json!(c);
    } else {
        let mean_a = a.load.mean_a.unwrap_or(0.1 / (a.n as f64).sqrt());
        let clock = Clock::start();
        let pairs = uncoupled::random_sizes_angles(a.n, mean_a, 0.5, a.load.seed)?;
        let (gw, gc) = clock.read();
        if let Some(p) = &a.write_csv {
            use std::io::Write;
            let io = |e: std::io::Error| CliError::input(format!("{}: {e}", p.display()));
            let mut f = std::io::BufWriter::new(std::fs::File::create(p).map_err(io)?);
            writeln!(f, "x,y,a,phi").map_err(io)?;
            for (a, phi) in &pairs {
                writeln!(f, "0,0,{a},{phi}").map_err(io)?;
            }
            f.flush().map_err(io)?;
            eprintln!("wrote {} cracks to {}", pairs.len(), p.display());
            return Ok(ExitCode::SUCCESS);
        }
        let mut times = Vec::new();
        let mut r = None;
        for _ in 0..a.repeat.max(1) {
            let clock = Clock::start();
            r = Some(uncoupled::dissipation_sum(
                &pairs, &ld.mat, ld.f, &ld.s0, &ld.s1, ld.lambda, ld.p0,
            )?);
            times.push(clock.read());
        }
        let r = r.expect("at least one repetition");
        times.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (mw, mc) = times[times.len() / 2];
        out["source"] = json!("generated on the fly (a uniform on [ā/2, 3ā/2], φ uniform)");
        out["n"] = json!(r.n);
        out["mean_a"] = json!(r.mean_a);
        out["W_uncoupled"] = json!(r.w_total);
        out["W_star"] = json!(r.w_star);
        out["slipping"] = json!(r.slipping);
        out["generate_wall_seconds"] = json!(gw);
        out["generate_cpu_seconds"] = json!(gc);
        out["sum_wall_seconds_median"] = json!(mw);
        out["sum_cpu_seconds_median"] = json!(mc);
        out["sum_wall_seconds_all"] = json!(times.iter().map(|t| t.0).collect::<Vec<_>>());
        out["input_bytes"] = json!(pairs.len() * 16);
    }
    out["peak_rss_bytes"] = json!(peak_rss_bytes());
    emit(&out, a.json)
}

fn population_bench(a: &PopulationArgs) -> CmdResult {
    let clock = Clock::start();
    let spec = PopulationSpec {
        n: a.n,
        mean_a: a.mean_a.unwrap_or(0.1 / (a.n.max(1) as f64).sqrt()),
        ..Default::default()
    };
    let p = generate(&spec, a.seed)?;
    let (gw, gc) = clock.read();
    let clock = Clock::start();
    let i = interaction_coefficient(&p.set);
    let (iw, ic) = clock.read();
    let out = json!({
        "n": p.set.len(), "mean_a": p.set.mean_a(), "interaction": i, "attempts": p.attempts,
        "generate_wall_seconds": gw, "generate_cpu_seconds": gc,
        "interaction_wall_seconds": iw, "interaction_cpu_seconds": ic,
        "peak_rss_bytes": peak_rss_bytes(), "machine": machine(),
    });
    emit(&out, a.json)
}

fn study(a: &StudyArgs) -> CmdResult {
    let ld = loads(&a.load)?;
    let opts = a.large.options()?;
    let ns: Vec<usize> = parse_list(&a.n_list, "--n-list")?;
    if a.realisations == 0 {
        return Err(CliError::input("--realisations must be ≥ 1"));
    }
    let mut rows = Vec::new();
    let total = Clock::start();
    for &n in &ns {
        let (method, reason) = pick(a.method, n);
        let clock = Clock::start();
        let mut ratios = Vec::new();
        let mut per = Vec::new();
        for seed in 1..=a.realisations as u64 {
            let (set, interaction) = population(n, a.load.mean_a, seed)?;
            let run = run_one(&set, &ld, method, &opts)?;
            let wu = w_uncoupled(&set, &ld)?;
            let ratio = run.cycle.w.map(|w| w / wu);
            if let Some(r) = ratio
                && run.cycle.converged
            {
                ratios.push(r);
            }
            per.push(json!({"seed": seed, "interaction": interaction, "W": run.cycle.w,
                "W_uncoupled": wu, "ratio": ratio, "converged": run.cycle.converged}));
        }
        let (w, c) = clock.read();
        let m = ratios.len() as f64;
        let mean = ratios.iter().sum::<f64>() / m;
        let sd = (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0)).sqrt();
        let (lo, hi) = ratios
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &r| (l.min(r), h.max(r)));
        eprintln!(
            "N = {n} ({}): W/W_unc mean {mean:.6}, sd {sd:.2e}, range [{lo:.6}, {hi:.6}] over {} realisations ({w:.1} s, {c:.1} s CPU)",
            method_name(method),
            ratios.len()
        );
        rows.push(
            json!({"n": n, "method": method_name(method), "method_reason": reason,
            "realisations": a.realisations, "converged": ratios.len(),
            "ratio_mean": mean, "ratio_sd": sd, "ratio_min": lo, "ratio_max": hi,
            "wall_seconds": w, "cpu_seconds": c, "runs": per}),
        );
    }
    let (tw, tc) = total.read();
    let out = json!({"lambda": ld.lambda, "sizes": rows, "wall_seconds": tw, "cpu_seconds": tc,
        "peak_rss_bytes": peak_rss_bytes(), "machine": machine()});
    if a.json {
        print_json(&out);
    } else {
        for r in out["sizes"].as_array().expect("array") {
            println!(
                "N = {:>6}: W/W_uncoupled = {:.6} ± {:.2e} (sd), range [{:.6}, {:.6}], {} runs, {:.1} s",
                r["n"],
                r["ratio_mean"].as_f64().unwrap_or(f64::NAN),
                r["ratio_sd"].as_f64().unwrap_or(f64::NAN),
                r["ratio_min"].as_f64().unwrap_or(f64::NAN),
                r["ratio_max"].as_f64().unwrap_or(f64::NAN),
                r["converged"],
                r["wall_seconds"].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
