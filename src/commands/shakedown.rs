//! `crackdamp shakedown`: λ1, λ2 and the uncoupled bound, with an optional empirical check.
//!
//! Two models: the dense stiffness (default up to [`DENSE_MAX_N`] cracks: λ1, λ2 and the
//! uncoupled bound, vertex-exact) and, for larger crack sets, the sparse operator of issue
//! 6 ([`crackdamp::shakedown_sparse`]: λ2 and its certified bracket, the uncoupled
//! bound; λ1 is not computed there).

use super::{
    CliError, CmdResult, EXIT_SOLVER, MaterialArgs, SystemArgs, check_scalar, friction_and_loads, print_json,
    read_cracks,
};
use crackdamp::ensemble::{initial_slips, run_ensemble, summarise};
use crackdamp::geometry::CrackSet;
use crackdamp::shakedown::{
    NodeBound, ShakedownOptions, ShakedownStatus, melan_node_bound, shakedown_bounds,
};
use crackdamp::shakedown_sparse::{Lambda2Options, Lambda2Status, lambda2_sparse};
use crackdamp::solver::cycle::CycleOptions;
use crackdamp::system::{Coupling, FrictionSystem};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: SystemArgs,
    /// Crack interaction: full or none.
    #[arg(long, default_value_t = Coupling::Full)]
    pub coupling: Coupling,
    /// Empirical check: run the evolution from K random admissible initial slips at λ just
    /// below and above λ1, between λ1 and λ2, and just above λ2; report the fraction that
    /// ends in cyclic slip (W above 1e-12 (force scale)²/k).
    #[arg(long, default_value_t = 0)]
    pub verify: usize,
    /// Seed for --verify.
    #[arg(long, default_value_t = super::cycle::DEFAULT_SEED)]
    pub seed: u64,
    /// Stiffness model: dense (λ1, λ2, exact) up to 2000 cracks with `auto`, the sparse
    /// operator (λ2 with its certified bracket; no λ1) above.
    #[arg(long, value_enum, default_value_t = Method::Auto)]
    pub method: Method,
    /// Accuracy of the sparse operator (large-n only; default 0.1, valid 1e-6 ≤ eps ≤ 0.5).
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Large-n only: stop once the certified bracket of λ2 (a safe slip below, weak duality
    /// above) is narrower than this, relative (default 1e-4; 0 = iterate the working-set LP
    /// to convergence; valid 0 ≤ gap < 1).
    #[arg(long, allow_hyphen_values = true)]
    pub gap: Option<f64>,
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Largest crack count for which `--method auto` uses the dense model (the dense simplex
/// costs O(N²) per pivot with O(N) pivots, and λ1 one LP per candidate node).
pub const DENSE_MAX_N: usize = 2000;

/// Default `--gap` of the large-n λ2: the certified bracket is narrower than this (relative).
pub const DEFAULT_GAP: f64 = 1e-4;

/// Stiffness model of the bounds.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Dense up to [`DENSE_MAX_N`] cracks (and for `--system`), large-n above.
    Auto,
    /// The dense symmetric stiffness: λ1, λ2 and the uncoupled bound.
    Dense,
    /// The sparse operator (exact near pairs, Eq. 39 far field, accuracy `--eps`): λ2.
    LargeN,
}

fn system(a: &Args, set: Option<CrackSet>) -> Result<FrictionSystem, CliError> {
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    if let Some(p) = &a.input.system {
        if a.input.friction.is_some() || a.input.s0.is_some() || a.input.s1.is_some() {
            return Err(CliError::input(
                "--friction/--s0/--s1 cannot be used with --system (the JSON holds them)",
            ));
        }
        return Ok(FrictionSystem::read_json(p)?);
    }
    let set = match set {
        Some(s) => s,
        None => read_cracks(a.input.cracks.as_ref().expect("clap requires cracks or --system"))?,
    };
    let mat = a.material.material()?;
    let (f, s0, s1) = friction_and_loads(a.input.friction, a.input.s0.as_deref(), a.input.s1.as_deref())?;
    Ok(FrictionSystem::from_cracks(
        &set, &mat, f, &s0, &s1, p0, a.coupling,
    )?)
}

/// The λ values of the empirical check.
pub fn verify_lambdas(l1: Option<f64>, l2: Option<f64>) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(l1) = l1 {
        out.extend([0.99 * l1, 1.01 * l1]);
        if let Some(l2) = l2
            && l2 > 1.01 * l1
        {
            out.extend([0.25, 0.5, 0.75].iter().map(|t| l1 + t * (l2 - l1)));
        }
    }
    if let Some(l2) = l2 {
        out.extend([0.99 * l2, 1.01 * l2]);
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-15 * b.abs());
    out
}

pub fn run(a: &Args) -> CmdResult {
    let cracks = || read_cracks(a.input.cracks.as_ref().expect("clap requires cracks or --system"));
    let mut set = None;
    match (a.method, &a.input.system) {
        (Method::LargeN, Some(_)) => {
            return Err(CliError::input(
                "--method large-n needs a crack CSV (the sparse operator is built from the cracks), not --system",
            ));
        }
        (Method::LargeN, None) => return run_large(a, cracks()?, "--method large-n".into()),
        (Method::Auto, None) => {
            let s = cracks()?;
            if s.len() > DENSE_MAX_N {
                let why = format!("auto: N = {} > {DENSE_MAX_N}", s.len());
                return run_large(a, s, why);
            }
            set = Some(s);
        }
        _ => {}
    }
    if a.eps.is_some() || a.gap.is_some() {
        return Err(CliError::input(
            "--eps and --gap belong to the sparse operator's lambda2; they apply only with --method large-n (or auto \
             above 2000 cracks)",
        ));
    }
    let sys = system(a, set)?;
    let bounds = shakedown_bounds(&sys, &ShakedownOptions::default());
    let mut out = serde_json::to_value(&bounds).expect("serialisable");
    let mut verify = Vec::new();
    if a.verify > 0 {
        let starts = initial_slips(&sys, a.verify, a.seed)?;
        let opts = CycleOptions::default();
        for lambda in verify_lambdas(bounds.lambda1, bounds.lambda2) {
            let runs = run_ensemble(&sys, lambda, &starts, &opts);
            verify.push(summarise(lambda, &runs));
        }
    }
    out["verify"] = serde_json::to_value(&verify).expect("serialisable");
    if a.json {
        print_json(&out);
    } else {
        let show = |x: Option<f64>| x.map_or("none (unbounded)".to_string(), |v| format!("{v:.10}"));
        println!(
            "lambda1          = {}  (node {:?})",
            show(bounds.lambda1),
            bounds.lambda1_node
        );
        println!("lambda2          = {}", show(bounds.lambda2));
        println!("lambda_uncoupled = {}", show(bounds.lambda_uncoupled));
        println!("status           = {:?}", bounds.status);
        println!(
            "(λ1 is the extremal-constraint criterion of Ahn, Bertocchi & Barber (2008), a criterion, not a theorem)"
        );
        for n in &bounds.notes {
            println!("note: {n}");
        }
        for v in &verify {
            println!(
                "verify λ = {:.6}: cyclic fraction {:.3} ({} of {} runs converged)",
                v.lambda, v.fraction_cyclic, v.converged, v.runs
            );
        }
    }
    if bounds.status == ShakedownStatus::SolverFailed {
        eprintln!("crackdamp: an LP of the shakedown bounds failed its certificate (see `notes`)");
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    if verify.iter().any(|v| v.not_converged > 0) {
        eprintln!("crackdamp: some verification runs did not reach a guaranteed steady state");
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

/// Map the sparse λ2 status to the shakedown status (and whether `lambda2` is a number).
fn large_status(r: &crackdamp::shakedown_sparse::Lambda2Result) -> ShakedownStatus {
    match r.status {
        Lambda2Status::Converged | Lambda2Status::Bracketed if r.separation_node.is_some() => {
            ShakedownStatus::SeparationLimited
        }
        Lambda2Status::Converged | Lambda2Status::Bracketed => ShakedownStatus::Ok,
        Lambda2Status::Unbounded => ShakedownStatus::Unbounded,
        Lambda2Status::Infeasible => ShakedownStatus::NoSafeState,
        Lambda2Status::MaxIterations | Lambda2Status::LpFailed => ShakedownStatus::SolverFailed,
    }
}

/// λ2 with the sparse operator and the uncoupled bound (no λ1, no --verify).
fn run_large(a: &Args, set: CrackSet, why: String) -> CmdResult {
    if a.verify > 0 {
        return Err(CliError::input(format!(
            "--verify runs the dense evolution and is available with the dense model only (N ≤ {DENSE_MAX_N} \
             or --method dense); this run uses the sparse operator ({why})"
        )));
    }
    if a.coupling != Coupling::Full {
        return Err(CliError::input(
            "--coupling none with the sparse model: without interaction the bounds are the crack-by-crack Melan \
             bound, lambda_uncoupled of `crackdamp uncoupled`",
        ));
    }
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    let mat = a.material.material()?;
    let (f, s0, s1) = friction_and_loads(a.input.friction, a.input.s0.as_deref(), a.input.s1.as_deref())?;
    let mut opts = Lambda2Options::default();
    if let Some(e) = a.eps {
        opts.eps = check_scalar("--eps", e, true)?;
    }
    opts.gap = DEFAULT_GAP;
    if let Some(g) = a.gap {
        if !(0.0..1.0).contains(&g) {
            return Err(CliError::input(format!(
                "invalid --gap: need 0 ≤ gap < 1, got {g}"
            )));
        }
        opts.gap = g;
    }
    let case = crackdamp::loading::LoadCase {
        friction: f,
        s0,
        s1,
        p0,
    };
    let unc = crackdamp::uncoupled::dissipation(&set, &mat, &case, 1.0)?;
    let unc_status = match unc.lambda_uncoupled_crack {
        None => ShakedownStatus::Unbounded,
        Some(j) => {
            let l = crackdamp::uncoupled::crack_loads(&set, &case);
            match melan_node_bound(l[j].p0, l[j].q1, l[j].p1, f)? {
                NodeBound::NoSafeState => ShakedownStatus::NoSafeState,
                NodeBound::Bounded { separation: true, .. } => ShakedownStatus::SeparationLimited,
                NodeBound::Bounded { .. } => ShakedownStatus::Ok,
                NodeBound::Unbounded => ShakedownStatus::Unbounded,
            }
        }
    };
    let r = lambda2_sparse(&set, &mat, f, &s0, &s1, p0, &opts)?;
    let status = large_status(&r);
    let lambda2 = match status {
        ShakedownStatus::SolverFailed | ShakedownStatus::Unbounded => None,
        _ => r.lambda2,
    };
    let mut notes = vec![
        format!(
            "method large-n ({why}): sparse operator with eps = {}; lambda1 is not computed (it needs one dense LP per node)",
            opts.eps
        ),
        "lambda2 is the LP optimum of the sparse model (the bracket's lower end when stopped on --gap); lambda2_certified_lower is the largest lambda at which \
         the returned safe slip is admissible for that model (direct evaluation), lambda2_certified_upper a \
         weak-duality bound from the LP multipliers made exactly stationary: lambda2 of the sparse model lies \
         between them"
            .to_string(),
    ];
    if set.len() > crackdamp::shakedown_sparse::DIRECT_MAX {
        notes.push(format!(
            "N > {}: the bracket is evaluated with the FMM (not direct sums), so it holds to the FMM's accuracy \
             (about 1e-5 relative), not to round-off",
            crackdamp::shakedown_sparse::DIRECT_MAX
        ));
    }
    if r.status == Lambda2Status::Bracketed {
        notes.push(format!(
            "stopped when the certified bracket was narrower than --gap {}: lambda2 is its lower end (a safe \
             state exists there)",
            opts.gap
        ));
    }
    if !r.note.is_empty() {
        notes.push(r.note.clone());
    }
    if let Some(j) = r.separation_node {
        notes.push(format!(
            "crack {j} reaches P = 0 at lambda2: the value is the complete-contact number"
        ));
    }
    let out = serde_json::json!({
        "method": "large-n",
        "eps": opts.eps,
        "lambda1": null,
        "lambda1_node": null,
        "lambda1_status": ShakedownStatus::NotComputed,
        "lambda2": lambda2,
        "lambda2_certified_lower": r.lambda_certified,
        "lambda2_certified_upper": r.lambda_upper,
        "lambda2_gap": r.gap(),
        "lambda2_status": status,
        "lambda2_critical_nodes": r.critical,
        "safe_slip_at_lambda2": if lambda2.is_some() { r.v.clone() } else { Vec::new() },
        "lambda_uncoupled": unc.lambda_uncoupled,
        "lambda_uncoupled_node": unc.lambda_uncoupled_crack,
        "lambda_uncoupled_status": unc_status,
        "status": status.worse(unc_status),
        "separation_node": r.separation_node,
        "notes": notes,
        "verify": [],
        "lambda2_detail": r,
    });
    if a.json {
        print_json(&out);
    } else {
        let show = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:.10}"));
        println!(
            "lambda2          = {}  (sparse model, eps = {})",
            show(lambda2),
            opts.eps
        );
        println!(
            "lambda2 in       [{}, {}]  (certified for the sparse model)",
            show(r.lambda_certified),
            show(r.lambda_upper)
        );
        println!("lambda_uncoupled = {}", show(unc.lambda_uncoupled));
        println!("status           = {status:?}");
        for n in &notes {
            println!("note: {n}");
        }
    }
    if status == ShakedownStatus::SolverFailed {
        eprintln!(
            "crackdamp: the large-N lambda2 iteration did not converge ({:?}); see notes",
            r.status
        );
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}
