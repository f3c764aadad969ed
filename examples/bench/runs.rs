//! The benchmarks: each runs one measurement and prints one JSON object (`--json`) or
//! its text summary.

use crate::args::{
    Args, CompareArgs, Lambda2Args, Load, MethodArg, PopulationArgs, ScaleArgs, StudyArgs, UncoupledArgs,
    Which,
};
use crate::machine::{CasePeak, Clock, machine, process_peak_rss_bytes};
use crate::{BenchError, BenchResult, EXIT_SOLVER, emit, print_json};
use crackdamp::geometry::CrackSet;
use crackdamp::large_n::{LargeOptions, LargeResult, Method, choose_method, run_large};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate, interaction_coefficient};
use crackdamp::solver::NoTrace;
use crackdamp::solver::auto;
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use crackdamp::uncoupled;
use serde_json::{Value, json};
use std::process::ExitCode;

fn parse_list<T: std::str::FromStr>(s: &str, name: &str) -> Result<Vec<T>, BenchError> {
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<T>()
                .map_err(|_| BenchError::input(format!("invalid {name}: `{p}` in `{s}`")))
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Running one population
// ---------------------------------------------------------------------------------------

/// The material, the load case and the load factor of a benchmark. The material is
/// [`Material::default`] (μ = 1, ν = 0.25, plane strain): the timings do not depend on it
/// and W* does not depend on the units, so the benchmarks take no material options.
pub struct Loads {
    /// The material.
    pub mat: Material,
    /// The load case.
    pub case: LoadCase,
    /// The load factor λ.
    pub lambda: f64,
}

/// The benchmark's [`Loads`] from its options, validated.
pub fn loads(l: &Load) -> Result<Loads, BenchError> {
    let mat = Material::default();
    let s0 = Stress::parse(&l.s0, "s0")?;
    let s1 = Stress::parse(&l.s1, "s1")?;
    if !(l.lambda.is_finite() && l.lambda >= 0.0) {
        return Err(BenchError::input(format!(
            "invalid --lambda: must be finite and ≥ 0, got {}",
            l.lambda
        )));
    }
    let case = LoadCase::new(l.friction, s0, s1).with_p0(l.p0);
    case.validate()?;
    Ok(Loads {
        mat,
        case,
        lambda: l.lambda,
    })
}

fn population(n: usize, mean_a: Option<f64>, seed: u64) -> Result<(CrackSet, f64), BenchError> {
    if n == 0 {
        return Err(BenchError::input("--n must be ≥ 1"));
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

fn run_one(set: &CrackSet, ld: &Loads, method: Method, opts: &LargeOptions) -> Result<Run, BenchError> {
    match method {
        Method::DenseExact => {
            let sys = FrictionSystem::from_load_case(set, &ld.mat, &ld.case, Coupling::Full)?;
            let prog = LoadProgram::proportional(&sys, ld.lambda);
            let r = run_cycles(&sys, &prog, None, &CycleOptions::default(), &mut NoTrace);
            Ok(Run {
                details: json!({"events": r.events, "unverified_events": r.unverified_events}),
                cycle: r,
            })
        }
        Method::LargeN => {
            let r: LargeResult = run_large(set, &ld.mat, &ld.case, ld.lambda, opts);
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
            let c = choose_method(n, auto::available_bytes().unwrap_or(u64::MAX));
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

fn w_uncoupled(set: &CrackSet, ld: &Loads) -> Result<f64, BenchError> {
    let pairs: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.a, c.phi)).collect();
    Ok(uncoupled_sum(&pairs, ld)?.w_total)
}

/// Eq. (44) summed over `(a, φ)` pairs.
fn uncoupled_sum(pairs: &[(f64, f64)], ld: &Loads) -> Result<uncoupled::UncoupledSum, BenchError> {
    Ok(uncoupled::dissipation_sum(pairs, &ld.mat, &ld.case, ld.lambda)?)
}

// ---------------------------------------------------------------------------------------
// Subcommands
// ---------------------------------------------------------------------------------------

/// Run the chosen benchmark.
pub fn run(a: &Args) -> BenchResult {
    match &a.which {
        Which::Scale(s) => scale(s),
        Which::Compare(c) => compare(c),
        Which::Uncoupled(u) => uncoupled_bench(u),
        Which::Population(p) => population_bench(p),
        Which::Study(s) => study(s),
        Which::Lambda2(l) => lambda2_bench(l),
        Which::Input(i) => crate::input::input_bench(i),
    }
}

fn lambda2_bench(a: &Lambda2Args) -> BenchResult {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_dense, lambda2_sparse};
    let ld = loads(&a.load)?;
    let (set, interaction) = population(a.n, a.load.mean_a, a.load.seed)?;
    let mut opts = Lambda2Options::default();
    if let Some(e) = a.eps {
        opts.eps = e;
    }
    opts.gap = a.gap;
    opts.max_iter = a.max_iter;
    let peak = CasePeak::start();
    let clock = Clock::start();
    let r = lambda2_sparse(
        &set,
        &ld.mat,
        ld.case.friction,
        &ld.case.s0,
        &ld.case.s1,
        ld.case.p0,
        &opts,
    )?;
    let (w, c) = clock.read();
    let unc = uncoupled::dissipation(&set, &ld.mat, &ld.case, ld.lambda)?;
    let mut out = json!({
        "n": set.len(), "interaction": interaction, "eps": opts.eps,
        "status": r.status, "lambda2": r.lambda2, "lambda_certified": r.lambda_certified, "lambda_upper": r.lambda_upper, "dual_residual": r.dual_residual,
        "gap": r.gap(),
        "lambda_uncoupled": unc.lambda_uncoupled,
        "working_set": r.working_set.len(), "critical": r.critical.len(),
        "lps": r.lambda_history.len(), "lp_iterations": r.lp_iterations, "lambda_history": r.lambda_history, "bracket_history": r.bracket_history,
        "far_change": r.far_change, "note": r.note,
        "lp_seconds": r.lp_seconds, "wall_seconds": w, "cpu_seconds": c,
        "memory": peak.json(),
    });
    if a.dense {
        let peak = CasePeak::start();
        let sys = FrictionSystem::from_load_case(&set, &ld.mat, &ld.case, Coupling::Full)?;
        let clock = Clock::start();
        let rd = lambda2_dense(&sys)?;
        let (dw, dc) = clock.read();
        out["dense_memory"] = peak.json();
        out["lambda2_dense"] = json!(rd.lambda2);
        out["dense_status"] = json!(rd.status);
        out["dense_wall_seconds"] = json!(dw);
        out["dense_cpu_seconds"] = json!(dc);
        out["rel_error"] = json!(match (r.lambda2, rd.lambda2) {
            (Some(x), Some(y)) => Some(x / y - 1.0),
            _ => None,
        });
    }
    out["peak_rss_bytes"] = json!(process_peak_rss_bytes());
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

fn scale(a: &ScaleArgs) -> BenchResult {
    let ld = loads(&a.solve.load)?;
    let opts = a.solve.large.options()?;
    let gen_peak = CasePeak::start();
    let clock = Clock::start();
    let (set, interaction) = match &a.cracks {
        Some(p) => {
            let s = CrackSet::read_csv(p)?;
            let i = interaction_coefficient(&s);
            (s, i)
        }
        None => population(a.n, a.solve.load.mean_a, a.solve.load.seed)?,
    };
    let (gen_wall, gen_cpu) = clock.read();
    let gen_memory = gen_peak.json();
    let n = set.len();
    let (method, reason) = pick(a.solve.method, n);
    eprintln!(
        "crackdamp bench scale: N = {n}, I = {interaction:.4}, method {} ({reason})",
        method_name(method)
    );
    let solve_peak = CasePeak::start();
    let clock = Clock::start();
    let run = run_one(&set, &ld, method, &opts)?;
    let (wall, cpu) = clock.read();
    let solve_memory = solve_peak.json();
    let wu = w_uncoupled(&set, &ld)?;
    let w = run.cycle.w;
    let w_star = w.map(|w| ld.mat.w_star(w, ld.case.p0, set.mean_a()));
    let out = json!({
        "n": n,
        "mean_a": set.mean_a(),
        "interaction": interaction,
        "lambda": ld.lambda,
        "friction": ld.case.friction,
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
        "generate_memory": gen_memory,
        "solve_memory": solve_memory,
        "peak_rss_bytes": process_peak_rss_bytes(),
        "machine": machine(),
    });
    if a.solve.json {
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
        let mb = |v: &Value| {
            v.as_f64()
                .map_or("unknown".into(), |b| format!("{:.1} MB", b / 1e6))
        };
        println!(
            "peak RSS: solve {} ({} at its start; scope: {}), generate {}, process {}",
            mb(&out["solve_memory"]["peak_rss_bytes"]),
            mb(&out["solve_memory"]["rss_at_start_bytes"]),
            out["solve_memory"]["peak_scope"].as_str().unwrap_or("unknown"),
            mb(&out["generate_memory"]["peak_rss_bytes"]),
            mb(&out["peak_rss_bytes"]),
        );
        println!("machine: {}", out["machine"]);
    }
    if !run.cycle.converged {
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

fn compare(a: &CompareArgs) -> BenchResult {
    let ld = loads(&a.load)?;
    let eps_list: Vec<f64> = parse_list(&a.eps_list, "--eps-list")?;
    let steps_list: Vec<usize> = parse_list(&a.steps_list, "--steps-list")?;
    let (set, interaction) = population(a.n, a.load.mean_a, a.load.seed)?;
    let n = set.len();
    eprintln!("crackdamp bench compare: N = {n}, I = {interaction:.4}; dense exact first");
    let peak = CasePeak::start();
    let clock = Clock::start();
    let exact = run_one(&set, &ld, Method::DenseExact, &LargeOptions::default())?;
    let (ew, ec) = clock.read();
    let exact_memory = peak.json();
    let we = exact.cycle.w.ok_or_else(|| BenchError {
        code: EXIT_SOLVER,
        message: format!(
            "the dense exact solver did not converge: {:?}",
            exact.cycle.failure
        ),
    })?;
    eprintln!("dense exact: W = {we:.12e} ({ew:.1} s wall, {ec:.1} s CPU)");
    let mut rows = Vec::new();
    let mut one = |label: &str, o: LargeOptions| -> Result<(), BenchError> {
        let peak = CasePeak::start();
        let clock = Clock::start();
        let r = run_one(&set, &ld, Method::LargeN, &o)?;
        let (w, c) = clock.read();
        let memory = peak.json();
        let wl = r.cycle.w;
        let rel = wl.map(|x| x / we - 1.0);
        eprintln!(
            "{label}: eps {} steps {}: W = {wl:?}, rel error {rel:?} ({w:.2} s, {c:.2} s CPU)",
            o.eps, o.steps
        );
        rows.push(
            json!({"sweep": label, "eps": o.eps, "steps": o.steps, "W": wl, "rel_error": rel,
            "converged": r.cycle.converged, "wall_seconds": w, "cpu_seconds": c, "memory": memory,
            "details": r.details}),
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
        "dense_exact_memory": exact_memory,
        "runs": rows, "peak_rss_bytes": process_peak_rss_bytes(), "machine": machine(),
    });
    emit(&out, a.json)
}

fn uncoupled_bench(a: &UncoupledArgs) -> BenchResult {
    if a.repeat == 0 {
        return Err(BenchError::input("invalid --repeat: must be ≥ 1, got 0"));
    }
    let ld = loads(&a.load)?;
    let ld_ref = &ld;
    let mut out = json!({"lambda": ld.lambda, "machine": machine()});
    if let Some(path) = &a.csv {
        let peak = CasePeak::start();
        let clock = Clock::start();
        let stream = uncoupled::csv_stream(path)?;
        let r = uncoupled::dissipation_streaming(stream, &ld.mat, &ld.case, ld.lambda)?;
        let (w, c) = clock.read();
        out["source"] = json!(path.display().to_string());
        out["n"] = json!(r.n);
        out["W_uncoupled"] = json!(r.w_total);
        out["W_star"] = json!(r.w_star);
        out["slipping"] = json!(r.slipping);
        out["stream_wall_seconds"] = json!(w);
        out["stream_cpu_seconds"] = json!(c);
        out["stream_memory"] = peak.json();
    } else {
        let mean_a = a.load.mean_a.unwrap_or(0.1 / (a.n as f64).sqrt());
        let clock = Clock::start();
        let pairs = uncoupled::random_sizes_angles(a.n, mean_a, 0.5, a.load.seed)?;
        let (gw, gc) = clock.read();
        if let Some(p) = &a.write_csv {
            use std::io::Write;
            let io = |e: std::io::Error| BenchError::output(p, &e);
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
        for _ in 0..a.repeat {
            let clock = Clock::start();
            r = Some(uncoupled_sum(&pairs, ld_ref)?);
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
    out["peak_rss_bytes"] = json!(process_peak_rss_bytes());
    emit(&out, a.json)
}

fn population_bench(a: &PopulationArgs) -> BenchResult {
    let gen_peak = CasePeak::start();
    let clock = Clock::start();
    let spec = PopulationSpec {
        n: a.n,
        mean_a: a.mean_a.unwrap_or(0.1 / (a.n.max(1) as f64).sqrt()),
        ..Default::default()
    };
    let p = generate(&spec, a.seed)?;
    let (gw, gc) = clock.read();
    let gen_memory = gen_peak.json();
    let i_peak = CasePeak::start();
    let clock = Clock::start();
    let i = interaction_coefficient(&p.set);
    let (iw, ic) = clock.read();
    let i_memory = i_peak.json();
    let out = json!({
        "n": p.set.len(), "mean_a": p.set.mean_a(), "interaction": i, "attempts": p.attempts,
        "generate_wall_seconds": gw, "generate_cpu_seconds": gc,
        "interaction_wall_seconds": iw, "interaction_cpu_seconds": ic,
        "generate_memory": gen_memory, "interaction_memory": i_memory,
        "peak_rss_bytes": process_peak_rss_bytes(), "machine": machine(),
    });
    emit(&out, a.json)
}

fn study(a: &StudyArgs) -> BenchResult {
    let ld = loads(&a.solve.load)?;
    let opts = a.solve.large.options()?;
    let ns: Vec<usize> = parse_list(&a.n_list, "--n-list")?;
    if a.realisations == 0 {
        return Err(BenchError::input("--realisations must be ≥ 1"));
    }
    let mut rows = Vec::new();
    let total = Clock::start();
    for &n in &ns {
        let (method, reason) = pick(a.solve.method, n);
        let peak = CasePeak::start();
        let clock = Clock::start();
        let mut ratios = Vec::new();
        let mut per = Vec::new();
        for seed in 1..=a.realisations as u64 {
            let (set, interaction) = population(n, a.solve.load.mean_a, seed)?;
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
            "wall_seconds": w, "cpu_seconds": c, "memory": peak.json(), "runs": per}),
        );
    }
    let (tw, tc) = total.read();
    let out = json!({"lambda": ld.lambda, "sizes": rows, "wall_seconds": tw, "cpu_seconds": tc,
        "peak_rss_bytes": process_peak_rss_bytes(), "machine": machine()});
    if a.solve.json {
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
