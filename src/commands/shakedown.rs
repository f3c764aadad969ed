//! `crackdamp shakedown`: λ1, λ2 and the uncoupled bound, with an optional empirical check.
//!
//! Parses the options, calls [`crackdamp::shakedown::bounds`] (which chooses the dense or
//! the large-N model and returns one result type) and prints the result.

use super::{
    CliError, CmdResult, EXIT_SOLVER, MaterialArgs, SystemArgs, check_scalar, friction_and_loads, print_json,
    read_cracks,
};
use super::{CouplingArg, ModelArgs};
use crackdamp::error::InputError;
use crackdamp::loading::LoadCase;
use crackdamp::models::{CrackBoundsProblem, CrackModelBounds, StiffnessSettings, crack_model_bounds};
use crackdamp::shakedown::{
    BoundsProblem, ModelChoice, ShakedownBounds, ShakedownStatus, bounds, verify_checks,
};
use crackdamp::solver::auto::BoundsModel;
use crackdamp::system::FrictionSystem;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: SystemArgs,
    /// Crack interaction: full or none.
    #[arg(long, value_enum, default_value_t = CouplingArg::Full)]
    pub coupling: CouplingArg,
    /// Empirical check: run the evolution from K random admissible initial slips at λ just
    /// below and above λ1, between λ1 and λ2, and just above λ2; report the fraction that
    /// ends in cyclic slip (W above 1e-12 (force scale)²/k).
    #[arg(long, default_value_t = 0)]
    pub verify: usize,
    /// Seed for --verify.
    #[arg(long, default_value_t = super::cycle::DEFAULT_SEED)]
    pub seed: u64,
    /// Stiffness model: dense (λ1, λ2, exact) up to 2000 cracks with `auto`, the sparse
    /// operator (λ1, λ2 with their certified brackets) above.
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
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Stiffness model of the bounds (the CLI form of [`ModelChoice`]).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Dense up to 2000 cracks (and for `--system`), large-n above.
    Auto,
    /// The dense symmetric stiffness: λ1, λ2 and the uncoupled bound.
    Dense,
    /// The sparse operator (exact near pairs, Eq. 39 far field, accuracy `--eps`): λ2.
    LargeN,
}

impl From<Method> for ModelChoice {
    fn from(m: Method) -> Self {
        match m {
            Method::Auto => ModelChoice::Auto,
            Method::Dense => ModelChoice::Dense,
            Method::LargeN => ModelChoice::LargeN,
        }
    }
}

/// A library error with its field named as the option the user typed
/// ([`super::flag_for`]: `max_iter` → `--max-iter`). The bounds' field `model` (dense or
/// large-N stiffness, [`BoundsOptions::model`]) is set by `--method` here; `--model` is
/// the crack model.
fn cli_error(e: InputError) -> CliError {
    let e = match e {
        InputError::Invalid { name, message } if name == "model" => InputError::Invalid {
            name: "method".into(),
            message,
        },
        e => e,
    };
    let mut c = CliError::from(e);
    c.message = c.message.replace(
        "(`method = large-n` of the cycle, `model = large-n` of the shakedown bounds)",
        "(`--method large-n`)",
    );
    c
}

fn load_case(a: &Args) -> Result<LoadCase, CliError> {
    let p0 = check_scalar("--p0", a.input.p0, true)?;
    let (f, s0, s1) = friction_and_loads(a.input.friction, a.input.s0.as_deref(), a.input.s1.as_deref())?;
    Ok(LoadCase::new(f, s0, s1).with_p0(p0))
}

/// The stiffness-model settings of `--method`, `--eps`, `--gap`.
fn settings(a: &Args) -> StiffnessSettings {
    StiffnessSettings {
        choice: a.method.into(),
        eps: a.eps,
        gap: a.gap,
    }
}

pub fn run(a: &Args) -> CmdResult {
    let sel = a.model.selection()?;
    if a.input.system.is_some() && sel.needs_galerkin() {
        return Err(CliError::input(
            "--model galerkin and --compare-models need a crack CSV (a bare --system has no cracks to carry modes)",
        ));
    }
    let r = if let Some(p) = &a.input.system {
        if a.input.friction.is_some() || a.input.s0.is_some() || a.input.s1.is_some() {
            return Err(CliError::input(
                "--friction/--s0/--s1 cannot be used with --system (the JSON holds them)",
            ));
        }
        if a.method == Method::LargeN {
            return Err(CliError::input(
                "--method large-n needs a crack CSV (the sparse operator is built from the cracks), not --system",
            ));
        }
        let sys = FrictionSystem::read_json(p)?;
        let opts = settings(a).options(BoundsModel::Dense).map_err(cli_error)?;
        CrackModelBounds {
            bounds: bounds(BoundsProblem::System(&sys), &opts).map_err(cli_error)?,
            system: Some(sys),
            galerkin: None,
            compared: None,
            comparison: None,
        }
    } else {
        let set = read_cracks(a.input.cracks.as_ref().expect("clap requires cracks or --system"))?;
        let case = load_case(a)?;
        let material = a.material.material()?;
        let problem = CrackBoundsProblem {
            set: &set,
            material: &material,
            case: &case,
            coupling: a.coupling.into(),
        };
        crack_model_bounds(&problem, &settings(a), &sel, a.verify > 0).map_err(cli_error)?
    };
    let b = &r.bounds;
    let compare = r
        .comparison
        .as_ref()
        .map(|c| serde_json::to_value(c).expect("serialisable"));
    let mut verify = Vec::new();
    if let Some(sys) = r.system.as_ref().filter(|_| a.verify > 0) {
        verify = verify_checks(b, sys, a.verify, a.seed).map_err(cli_error)?;
    }
    if a.json {
        let mut out = serde_json::to_value(b).expect("serialisable");
        out["verify"] = serde_json::to_value(&verify).expect("serialisable");
        if let Some(serde_json::Value::Object(e)) = r
            .galerkin
            .as_ref()
            .map(|g| serde_json::to_value(g).expect("serialisable"))
        {
            for (k, v) in e {
                out[k] = v;
            }
        }
        if let Some(c) = &compare {
            out["compare_models"] = c.clone();
        }
        print_json(&out);
    } else {
        print!("{}", text(b));
        if let Some(g) = &r.galerkin {
            println!(
                "model            = galerkin ({} nodes; modes per crack {})",
                g.nodes,
                serde_json::json!(g.modes)
            );
        }
        if let Some(c) = &compare {
            print!("{}", super::cycle::compare_text(c, &["lambda1", "lambda2"]));
        }
        for v in &verify {
            println!(
                "verify λ = {:.6}: cyclic fraction {:.3} ({} of {} runs converged)",
                v.lambda, v.fraction_cyclic, v.converged, v.runs
            );
        }
    }
    if b.status == ShakedownStatus::SolverFailed {
        eprintln!("crackdamp: {}", failure_message(b));
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    if let Some(c) = r
        .compared
        .as_ref()
        .filter(|c| c.status == ShakedownStatus::SolverFailed)
    {
        eprintln!("crackdamp: the compared model: {}", failure_message(c));
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    if verify.iter().any(|v| v.not_converged > 0) {
        eprintln!("crackdamp: some verification runs did not reach a guaranteed steady state");
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

/// A bound as plain text: its number, or why there is none.
fn value(x: Option<f64>, status: ShakedownStatus) -> String {
    match x {
        Some(0.0) => "0".into(),
        Some(v) if (1e-4..1e6).contains(&v.abs()) => format!("{v:.10}"),
        Some(v) => format!("{v:.6e}"),
        None => match status {
            ShakedownStatus::Unbounded => "none (unbounded: a safe state exists for every lambda)".into(),
            ShakedownStatus::NoSafeState => "none (no safe state even at lambda = 0)".into(),
            ShakedownStatus::SolverFailed => "none (not certified; see the notes)".into(),
            _ => "not computed".into(),
        },
    }
}

/// `  (node 7)` or nothing.
fn node(j: Option<usize>, word: &str) -> String {
    j.map_or(String::new(), |j| format!("  ({word} {j})"))
}

/// The text form of the bounds (no Rust debug formatting).
fn text(b: &ShakedownBounds) -> String {
    let mut s = String::new();
    let word = if b.method == BoundsModel::LargeN {
        "crack"
    } else {
        "node"
    };
    let model = match b.method {
        BoundsModel::Dense => "dense".to_string(),
        BoundsModel::LargeN => format!("large-n, eps = {}", b.eps.unwrap_or_default()),
    };
    s += &format!("model            = {model}  ({})\n", b.method_reason);
    s += &format!(
        "lambda1          = {}{}\n",
        value(b.lambda1, b.lambda1_status),
        node(b.lambda1_node, word)
    );
    if let Some(d) = &b.large_n_lambda1_detail
        && let (Some(lo), Some(up)) = (d.lambda_lower, d.lambda_upper)
    {
        s += &format!(
            "lambda1 in       [{}, {}]  (certified for the sparse model; {} of {} cracks excluded by a bound, \
             {} node LPs)\n",
            value(Some(lo), ShakedownStatus::Ok),
            value(Some(up), ShakedownStatus::Ok),
            d.pruned_a_priori,
            d.frictional_nodes,
            d.nodes.len()
        );
    }
    s += &format!("lambda2          = {}\n", value(b.lambda2, b.lambda2_status));
    if let (Some(lo), Some(up)) = (b.lambda2_certified_lower, b.lambda2_certified_upper) {
        s += &format!(
            "lambda2 in       [{}, {}]  (certified for the sparse model)\n",
            value(Some(lo), ShakedownStatus::Ok),
            value(Some(up), ShakedownStatus::Ok)
        );
    }
    s += &format!(
        "lambda_uncoupled = {}{}\n",
        value(b.lambda_uncoupled, b.lambda_uncoupled_status),
        node(b.lambda_uncoupled_node, word)
    );
    s += &format!("status           = {}", b.status);
    if let Some(j) = b
        .separation_node
        .filter(|_| b.status == ShakedownStatus::SeparationLimited)
    {
        s += &format!("  ({word} {j} reaches P = 0 at the bound)");
    }
    s += "\n";
    if b.lambda1_status != ShakedownStatus::NotComputed || b.lambda1.is_some() {
        s += "(λ1 is the extremal-constraint criterion of Ahn, Bertocchi & Barber (2008), a criterion, not a \
              theorem)\n";
    }
    for n in &b.notes {
        s += &format!("note: {n}\n");
    }
    s
}

/// Which bound could not be certified, and why.
fn failure_message(b: &ShakedownBounds) -> String {
    let mut parts = Vec::new();
    for (name, status, reason) in [
        ("lambda2", b.lambda2_status, b.lambda2_detail.reason.as_deref()),
        (
            "lambda1",
            b.lambda1_status,
            b.lambda1_detail.as_ref().and_then(|d| d.reason.as_deref()),
        ),
    ] {
        if status == ShakedownStatus::SolverFailed {
            parts.push(format!(
                "{name}: {}",
                reason.unwrap_or("the solver did not certify it")
            ));
        }
    }
    format!(
        "a shakedown bound is not certified (exit 3): {}",
        parts.join("; ")
    )
}
