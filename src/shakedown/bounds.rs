//! All bounds of a system in one result ([`ShakedownBounds`]), for the dense and the
//! large-N model.

use super::*;

/// Timings and counters.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ShakedownStats {
    /// Method.
    pub method: Option<LpMethod>,
    /// Wall time of λ2 (including setup), seconds.
    pub lambda2_seconds: f64,
    /// Wall time of λ1, seconds.
    pub lambda1_seconds: f64,
    /// LPs solved in total.
    pub lp_solves: usize,
    /// Simplex pivots in total.
    pub simplex_pivots: usize,
    /// Long-step flips in total.
    pub simplex_flips: usize,
    /// Interior-point iterations in total.
    pub ipm_iterations: usize,
}

/// All bounds, of the dense or the large-N model: the one result type of [`bounds`] and
/// [`shakedown_bounds`]. Serialises to JSON with (at least) the keys `method`, `lambda1`,
/// `lambda1_node`, `lambda2`, `lambda_uncoupled`, `safe_slip_at_lambda2`, `status`.
#[derive(Debug, Clone, Serialize)]
pub struct ShakedownBounds {
    /// The stiffness model that computed the bounds (`"dense"` or `"large-n"`).
    pub method: BoundsModel,
    /// Why that model (one sentence).
    pub method_reason: String,
    /// Accuracy of the sparse operator (large-N model only).
    pub eps: Option<f64>,
    /// λ1 (extremal-constraint criterion; see the module docs for what it does not prove).
    pub lambda1: Option<f64>,
    /// Node attaining λ1 (0-based).
    pub lambda1_node: Option<usize>,
    /// Status of λ1.
    pub lambda1_status: ShakedownStatus,
    /// λ2.
    pub lambda2: Option<f64>,
    /// Status of λ2.
    pub lambda2_status: ShakedownStatus,
    /// Nodes with both limits tight at λ2.
    pub lambda2_critical_nodes: Vec<usize>,
    /// The maximising safe slip at λ2 (length N, empty without λ2).
    pub safe_slip_at_lambda2: Vec<f64>,
    /// Uncoupled (crack-by-crack Melan) bound.
    pub lambda_uncoupled: Option<f64>,
    /// Its node.
    pub lambda_uncoupled_node: Option<usize>,
    /// Its status.
    pub lambda_uncoupled_status: ShakedownStatus,
    /// Most severe of the three statuses.
    pub status: ShakedownStatus,
    /// The separating node of the bound that made `status` separation-limited
    /// (λ2 first, then λ1, then uncoupled).
    pub separation_node: Option<usize>,
    /// Human-readable notes (fallbacks, exclusions, reasons).
    pub notes: Vec<String>,
    /// Large-N model: a certified lower bound of its λ2 (the largest λ at which
    /// `safe_slip_at_lambda2` is admissible, evaluated directly). `None` for the dense
    /// model, whose λ2 is a certified vertex.
    pub lambda2_certified_lower: Option<f64>,
    /// Large-N model: a certified upper bound of its λ2 (weak duality).
    pub lambda2_certified_upper: Option<f64>,
    /// Large-N model: the relative width of that bracket.
    pub lambda2_gap: Option<f64>,
    /// Full λ2 result.
    pub lambda2_detail: Lambda2Bound,
    /// The large-N iteration record (`None` for the dense model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub large_n_detail: Option<large_n::Lambda2Result>,
    /// The large-N λ1 record: node LPs, brackets, timings (`None` for the dense model or
    /// without λ1; then absent from the JSON, so the dense output is unchanged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub large_n_lambda1_detail: Option<large_n::Lambda1Result>,
    /// Full λ1 result (`None` if not computed).
    pub lambda1_detail: Option<Lambda1Bound>,
    /// Timings and counters.
    pub stats: ShakedownStats,
}

/// All three bounds of a system with the dense model (λ1, λ2 by the LP method of
/// `opts`, the uncoupled bound). [`bounds`] chooses the model and checks the memory first.
pub fn shakedown_bounds(sys: &FrictionSystem, opts: &ShakedownOptions) -> ShakedownBounds {
    let t0 = Instant::now();
    let unc = lambda_uncoupled(sys);
    let ctx = Ctx::new(sys);
    let l2 = ctx.lambda2(opts.method, opts.max_pivots);
    let t2 = t0.elapsed().as_secs_f64();
    let mut stats = ShakedownStats {
        method: Some(opts.method),
        lambda2_seconds: t2,
        lp_solves: 1,
        simplex_pivots: l2.certificate.pivots,
        simplex_flips: l2.certificate.flips,
        ipm_iterations: l2.certificate.ipm_iterations,
        ..Default::default()
    };
    let mut notes = Vec::new();
    if let Some(r) = &l2.reason {
        notes.push(format!("lambda2: {r}"));
    }
    if l2.certificate.fallback {
        notes.push("lambda2: crash basis unavailable, artificial-box start used".into());
    }
    let l1 = if opts.lambda1 {
        let t1 = Instant::now();
        let l1 = ctx.lambda1_search(opts, &l2, &mut stats);
        stats.lambda1_seconds = t1.elapsed().as_secs_f64();
        if let Some(r) = &l1.reason {
            notes.push(format!("lambda1: {r}"));
        }
        let frictionless = sys.n() - l1.frictional_nodes;
        if frictionless > 0 {
            notes.push(format!(
                "lambda1: {frictionless} frictionless node(s) excluded (they cannot dissipate)"
            ));
        }
        if !l1.failed_nodes.is_empty() {
            notes.push(format!(
                "lambda1: LP failed at nodes {:?} (not excluded by a bound)",
                l1.failed_nodes
            ));
        }
        Some(l1)
    } else {
        None
    };
    let (status, separation_node) = overall(l1.as_ref(), &l2, &unc);
    ShakedownBounds {
        method: BoundsModel::Dense,
        method_reason: "dense model".into(),
        eps: None,
        lambda2_certified_lower: None,
        lambda2_certified_upper: None,
        lambda2_gap: None,
        large_n_detail: None,
        large_n_lambda1_detail: None,
        lambda1: l1.as_ref().and_then(|l| l.lambda1),
        lambda1_node: l1.as_ref().and_then(|l| l.node),
        lambda1_status: l1.as_ref().map_or(ShakedownStatus::NotComputed, |l| l.status),
        lambda2: l2.lambda2,
        lambda2_status: l2.status,
        lambda2_critical_nodes: l2.critical_nodes.clone(),
        safe_slip_at_lambda2: l2.safe_slip.clone(),
        lambda_uncoupled: unc.lambda,
        lambda_uncoupled_node: unc.node,
        lambda_uncoupled_status: unc.status,
        status,
        separation_node,
        notes,
        lambda2_detail: l2,
        lambda1_detail: l1,
        stats,
    }
}

/// Peak memory of the dense bounds for `n` cracks, bytes: the raw and symmetric `Ks`
/// (`2 · (2N)²` doubles while the system is built), the LP rows and blocks of the model
/// (`5 N²`), `G`, `Gᵀ`, the Cholesky factor of `A` and the interior point's normal matrix
/// (`5 N²`): `DENSE_BYTES_PER_N2 · N²` plus 16 MB (measured 480 MB at N = 2000).
pub fn dense_bytes(n: usize) -> u64 {
    let n = n as u64;
    DENSE_BYTES_PER_N2
        .saturating_mul(n)
        .saturating_mul(n)
        .saturating_add(16 << 20)
}

/// Bytes per `N²` of [`dense_bytes`].
pub const DENSE_BYTES_PER_N2: u64 = 144;

/// Refuse the dense model for `n` cracks before anything is allocated when its memory
/// ([`dense_bytes`]) exceeds the memory available (where the operating system says), by
/// [`crate::numerics::check_dense_with`]; the error names the size and the field `model`.
pub fn check_dense_memory(n: usize) -> Result<(), InputError> {
    crate::numerics::check_dense_with(
        "model",
        &format!("the dense model for N = {n} cracks ({DENSE_BYTES_PER_N2} N² bytes)"),
        dense_bytes(n),
        crate::solver::auto::available_bytes(),
    )
}

/// The model [`bounds`] uses for `n` cracks: `choice`, or for [`ModelChoice::Auto`] the
/// library policy [`crate::solver::auto::choose_bounds_model`].
pub fn choose_model(n: usize, choice: ModelChoice) -> BoundsChoice {
    match choice {
        ModelChoice::Auto => crate::solver::auto::choose_bounds_model(n),
        ModelChoice::Dense => BoundsChoice {
            model: BoundsModel::Dense,
            reason: "dense model requested".into(),
        },
        ModelChoice::LargeN => BoundsChoice {
            model: BoundsModel::LargeN,
            reason: "large-N model requested".into(),
        },
    }
}

/// The shakedown bounds of a crack set or a system, by the model `opts.model` (for
/// [`ModelChoice::Auto`] the library policy), in the one result type: λ1, λ2 and the
/// uncoupled bound with the dense model ([`shakedown_bounds`]), λ2 with its certified
/// bracket and the uncoupled bound with the large-N model ([`large_n`]). The dense model's
/// memory is checked before anything is allocated ([`check_dense_memory`]).
///
/// Errors (naming the field): an invalid load case or options, `model = large-n` for a
/// system or with `coupling = none`, the dense model beyond the available memory.
pub fn bounds(problem: BoundsProblem<'_>, opts: &BoundsOptions) -> Result<ShakedownBounds, InputError> {
    match problem {
        BoundsProblem::System(sys) => {
            if opts.model == ModelChoice::LargeN {
                return Err(InputError::invalid(
                    "model",
                    "the large-N model is built from the cracks; a discrete system has the dense model only",
                ));
            }
            check_dense_memory(sys.n())?;
            let mut b = shakedown_bounds(sys, &opts.dense);
            b.method_reason = "a discrete system: dense model".into();
            Ok(b)
        }
        BoundsProblem::Cracks {
            set,
            material,
            case,
            coupling,
        } => {
            case.validate()?;
            let choice = choose_model(set.len(), opts.model);
            match choice.model {
                BoundsModel::Dense => {
                    check_dense_memory(set.len())?;
                    let sys = FrictionSystem::from_load_case(set, material, case, coupling)?;
                    let mut b = shakedown_bounds(&sys, &opts.dense);
                    b.method_reason = choice.reason;
                    Ok(b)
                }
                BoundsModel::LargeN => {
                    if coupling != Coupling::Full {
                        return Err(InputError::invalid(
                            "coupling",
                            "the large-N model needs full coupling; without interaction the bounds are the \
                             crack-by-crack Melan bound (lambda_uncoupled)",
                        ));
                    }
                    large_n_bounds(set, material, case, opts, choice.reason)
                }
            }
        }
    }
}

/// The uncoupled bound of a crack set from its Eq. (40) forces (the same numbers as
/// [`lambda_uncoupled`] of its system).
fn crack_set_uncoupled(set: &CrackSet, case: &LoadCase) -> UncoupledBound {
    let (s0, s1) = (case.mean_stress(), case.amplitude_stress());
    uncoupled_of(set.cracks().iter().map(|c| {
        let (_, p0) = crate::loading::crack_forces(c, &s0);
        let (q1, p1) = crate::loading::crack_forces(c, &s1);
        (NodeLoad { p0, p1, q1 }, case.friction)
    }))
}

/// The bounds with the large-N model: λ2 and λ1 of the sparse operator with their
/// certified brackets ([`large_n::lambda2_large_n`], [`large_n::lambda1_large_n`]; λ1
/// only with `opts.dense.lambda1`), the uncoupled bound.
fn large_n_bounds(
    set: &CrackSet,
    material: &Material,
    case: &LoadCase,
    all: &BoundsOptions,
    reason: String,
) -> Result<ShakedownBounds, InputError> {
    let opts = &all.large_n;
    all.large_n_lambda1.validate()?;
    let unc = crack_set_uncoupled(set, case);
    let r = large_n::lambda2_large_n(set, material, case, opts)?;
    let l2 = r.bound();
    let r1 = if all.dense.lambda1 {
        Some(large_n::lambda1_large_n(
            set,
            material,
            case,
            opts,
            &all.large_n_lambda1,
            &r,
        )?)
    } else {
        None
    };
    let l1 = r1.as_ref().map(|x| x.bound());
    let mut notes = vec![format!(
        "large-N model ({reason}): sparse operator with eps = {}",
        opts.eps
    )];
    if let Some(x) = &r1 {
        notes.push(format!(
            "lambda1 of the sparse model: {} of {} node LPs excluded by their a-priori bound, {} solved; \
             certified bracket [{}, {}] (a weak-duality lower end, a witness safe state with the node at both \
             slip limits at the upper end), lambda1 is the upper end when the bracket is narrower than gap = {}",
            x.pruned_a_priori,
            x.frictional_nodes,
            x.nodes.len(),
            x.lambda_lower.map_or("none".into(), |v| v.to_string()),
            x.lambda_upper.map_or("none".into(), |v| v.to_string()),
            all.large_n_lambda1.gap
        ));
        if !x.note.is_empty() {
            notes.push(format!("lambda1: {}", x.note));
        }
    }
    notes.extend([
        "lambda2 is the LP optimum of the sparse model (the bracket's lower end when stopped on gap); \
         lambda2_certified_lower is the largest lambda at which the returned safe slip is admissible for that \
         model (direct evaluation), lambda2_certified_upper a weak-duality bound from the LP multipliers made \
         exactly stationary: lambda2 of the sparse model lies between them"
            .to_string(),
    ]);
    if set.len() > large_n::DIRECT_MAX {
        notes.push(format!(
            "N > {}: the bracket is evaluated with the FMM (not direct sums), so it holds to the FMM's accuracy \
             (about 1e-5 relative), not to round-off",
            large_n::DIRECT_MAX
        ));
    }
    if r.status == large_n::Lambda2Status::Bracketed {
        notes.push(format!(
            "stopped when the certified bracket was narrower than gap = {}: lambda2 is its lower end (a safe \
             state exists there)",
            opts.gap
        ));
    }
    if !r.note.is_empty() {
        notes.push(format!("lambda2: {}", r.note));
    }
    if let Some(j) = r.separation_node {
        notes.push(format!(
            "crack {j} reaches P = 0 at lambda2: the value is the complete-contact number"
        ));
    }
    let stats = ShakedownStats {
        method: None,
        lambda2_seconds: r.total_seconds,
        lambda1_seconds: r1.as_ref().map_or(0.0, |x| x.total_seconds),
        lp_solves: r.lambda_history.len() + r1.as_ref().map_or(0, |x| x.nodes.iter().map(|n| n.lps).sum()),
        simplex_pivots: 0,
        simplex_flips: 0,
        ipm_iterations: r.lp_iterations as usize + r1.as_ref().map_or(0, |x| x.lp_iterations as usize),
    };
    let (status, separation_node) = overall(l1.as_ref(), &l2, &unc);
    Ok(ShakedownBounds {
        method: BoundsModel::LargeN,
        method_reason: reason,
        eps: Some(opts.eps),
        lambda1: l1.as_ref().and_then(|l| l.lambda1),
        lambda1_node: l1.as_ref().and_then(|l| l.node),
        lambda1_status: l1.as_ref().map_or(ShakedownStatus::NotComputed, |l| l.status),
        lambda2: l2.lambda2,
        lambda2_status: l2.status,
        lambda2_critical_nodes: l2.critical_nodes.clone(),
        safe_slip_at_lambda2: l2.safe_slip.clone(),
        lambda_uncoupled: unc.lambda,
        lambda_uncoupled_node: unc.node,
        lambda_uncoupled_status: unc.status,
        status,
        separation_node,
        notes,
        lambda2_certified_lower: r.lambda_certified,
        lambda2_certified_upper: r.lambda_upper,
        lambda2_gap: r.gap(),
        lambda2_detail: l2,
        lambda1_detail: l1,
        large_n_detail: Some(r),
        large_n_lambda1_detail: r1,
        stats,
    })
}

/// The overall status of the three bounds (the most severe) and the separation node they
/// name (λ2's first, then λ1's, then the uncoupled bound's).
fn overall(
    l1: Option<&Lambda1Bound>,
    l2: &Lambda2Bound,
    unc: &UncoupledBound,
) -> (ShakedownStatus, Option<usize>) {
    let l1_status = l1.map_or(ShakedownStatus::NotComputed, |l| l.status);
    let status = [l1_status, l2.status, unc.status]
        .into_iter()
        .max_by_key(|s| s.severity())
        .unwrap_or(ShakedownStatus::Ok);
    let separation_node = l2
        .separation_node
        .or(l1.and_then(|l| l.separation_node))
        .or(unc.separation_node);
    (status, separation_node)
}
