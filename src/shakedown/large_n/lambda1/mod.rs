//! λ1 of the large-N model: the extremal-constraint criterion of [`crate::shakedown`]
//! (`λ1 = min_j λ1^(j)`, `λ1^(j) = min λ` over the safe states in which node j is at both
//! slip limits) for the sparse operator, with a certified bracket.
//!
//! # The node LP
//! With the rows of [`super`] (value `h_r(v) − λ g_r ≥ 0`, three per node), node j at both
//! limits means its rows 0 (`fP − Q`) and 1 (`fP + Q`) are zero, i.e. its *width*
//! `row_j0 + row_j1 = 2 (f P_j(v) − λ β_j)` (`2 β_j = g_j0 + g_j1 = 2 max(|Q1|, f|P1|)`)
//! vanishes; since both rows are non-negative in `S(λ)`, the single reversed row
//! `−(row_j0 + row_j1) ≥ 0` is equivalent. So `λ1^(j) = min λ` subject to the LP of λ2
//! plus that row, and it is solved by the same working set of exact rows with lagged far
//! forces ([`node_bracket`]).
//!
//! # Certified bracket of a node
//! * **lower** (weak duality, [`node_dual_lower`]): for multipliers `y` of the 3N rows with
//!   `y_r ≥ 0` except node j's rows 0 and 1 (zero in the node LP: any sign), made exactly
//!   stationary (`(Kᵀ u(y))_v = 0`, the correction of the λ2 bracket), every feasible
//!   `(v, λ ≥ 0)` gives `0 ≤ Σ y_r (h_r(v) − λ g_r) = H − λ G`, so `λ1^(j) ≥ H/G` when
//!   `G < 0`; `G ≥ 0 > H` proves the node LP infeasible. Any `y` is valid; the LP's make
//!   it sharp.
//! * **upper** (a witness, [`node_witness`]): the LP's slip repaired by the sweeps of the
//!   λ2 bracket ([`repair_slip`]) at the largest λ at which every band is non-empty,
//!   evaluated with the model's operator; at `λ_w = min_i (h_i0 + h_i1)/(g_i0 + g_i1)` the
//!   minimising node's band has zero width, and if every row is non-negative there to
//!   [`WITNESS_TOL`] of the force scale (the tolerance of the λ2 bracket's admissibility
//!   test), `λ1 ≤ λ1^(i) ≤ λ_w` (usually `i = j`; a witness of another node bounds λ1 as
//!   well). The λ2 slip is checked the same way before any node LP.
//!
//! # Pruning (which nodes need their LP)
//! Let `U` be the best witness so far (before any, the upper end of the certified λ2
//! bracket: `λ1 ≤ λ2` because the λ2 vertex has a node with both rows tight, module doc of
//! [`crate::shakedown`]). A node with a certified `λ1^(j) > U` cannot be the minimiser,
//! so only nodes whose lower bound is at most `U` are solved. The a-priori lower bound is
//! LP-free:
//!
//! *Claim.* Let `v_ref` be any slip, `kv_ref = K v_ref`, `λ_e ≥ 0`, `S_i` the larger of
//! node i's rows 0, 1 at `(v_ref, λ_e)` (clipped at 0), `M = diag(k_ii) − N` with
//! `N_il = |A_il| + f |D_il|` (`l ≠ i`, all pairs of the model). If `M` is strictly
//! diagonally dominant (`ρ = max_i Σ_l N_il / k_ii < 1`), then every `v ∈ S(λ)`, `λ ≥ λ_e`,
//! satisfies `|v − v_ref| ≤ R` with `R` any iterate of `R ← (S + N R)/diag` started from
//! `R_0 = max_i(S_i/k_ii)/(1 − ρ)`, and every node j with `λ1^(j) ≥ λ_e` has
//!
//! ```text
//! λ1^(j) ≥ ( h_j0 + h_j1 − 2 f Σ_l |D_jl| R_l ) / (g_j0 + g_j1)      (h at v_ref).
//! ```
//!
//! *Proof.* For `v ∈ S(λ)`, `z = v − v_ref`: row `s` of node i reads
//! `s (A z)_i − f (D z)_i ≤ slack_s(v_ref, λ) ≤ slack_s(v_ref, λ_e)` (the λ terms only
//! shrink the slack for `λ ≥ λ_e`), so `k_ii |z_i| ≤ S_i + Σ_{l≠i} N_il |z_l|` (`D_ii = 0`).
//! `|z|_∞ ≤ R_0` follows from the row sums (`k_ii |z|_∞ ≤ S_i + ρ k_ii |z|_∞` at the
//! largest entry), and if `|z| ≤ R` then `|z| ≤ (S + N R)/diag`, so every iterate (and
//! any mixture of iterates with the far part taken from an earlier one) is a bound. At
//! the node optimum `row_j0 + row_j1 = 0` gives `λ (g_j0 + g_j1) = 2 f P_j(v)`, and
//! `2 f P_j(v) = h_j0 + h_j1 + 2 f (D z)_j ≥ h_j0 + h_j1 − 2 f Σ |D_jl| R_l`, with
//! `v ∈ S(λ1^(j)) ⊂ S(λ_e)`. ∎
//!
//! The bound is applied first with `λ_e = 0`, then with `λ_e` = the smallest bound over
//! all nodes (valid for every node), which shrinks the slacks. `N` includes the far pairs
//! (Eq. 39): their absolute sums are taken directly (O(N²) time, O(N) memory,
//! [`far_abs_sums`]); the far part is frozen at an earlier radius during the sweeps over
//! the near part (valid by the claim), then re-evaluated once. Nodes are visited in order
//! of increasing bound; the search stops at the first whose bound exceeds the best
//! witness (the rest are larger), or once a node LP has been solved, a witness exists and
//! more nodes remain at or below its level than [`Lambda1Options::max_node_lps`] allows (the result is then `solver_failed` with its
//! bracket: it cannot be certified, and solving some of them would only narrow it).
//!
//! # Result
//! `λ1 ∈ [lower, upper]` with `upper` the best witness and `lower` the least of the
//! solved nodes' lower ends and the bounds of the nodes neither solved nor excluded. The
//! status is `ok` (or `separation_limited`, a node at `P = 0` in the witness) when every
//! node is solved or excluded and `upper − lower ≤ gap · upper`; `λ1` is then `upper`
//! (the witnessed value, with its slip). Never a number without its certificate:
//! otherwise `λ1` is `None` and the certified bracket is in the result and its note, with
//! status `solver_failed` when a node LP that matters failed (as the dense path), and
//! `not_computed` when only the search's own limits stopped it (more candidate nodes than
//! [`Lambda1Options::max_node_lps`], or a bracket not closed in
//! [`Lambda1Options::max_iter`] passes) — the run is well posed, so it is no solver
//! failure.
//!
//! # Cost
//! A-priori bounds: one direct pass over all pairs for the unit far sums, then per
//! enclosure round two more (the absolute Eq. 39 coefficients without trigonometry,
//! O(N²) flops, O(N) memory), O(N · near pairs) Jacobi sweeps, and the local dual bound,
//! O(patch · near row) per node (a patch of two near rings, about 10² nodes at
//! eps = 0.1); [`ENCLOSURE_ROUNDS`] rounds. Each node-LP pass: one interior-point solve
//! of the working-set LP (as λ2's: a sparse LDLᵀ per iteration, seconds at N = 10⁴), one
//! direct evaluation of `K v`, the dual correction and the repair sweeps (the λ2
//! bracket's costs). The number of node LPs is what decides: measured 1 at N = 300, 500
//! and 10⁴ and 4 at N = 2001 (every other node excluded a priori). The enclosure needs
//! `ρ < 1`, and `ρ` grows slowly with N (0.59 at N = 500, 0.81 at N = 10⁴): without it
//! nothing is excluded and the result is `not_computed` with its bracket. Measurements:
//! `docs/performance.md`.

use super::*;
use crate::shakedown::Lambda1Bound;

mod enclosure;
mod iterate;
mod local;
mod node;

use enclosure::*;
use iterate::*;
use local::*;
use node::*;

/// Settings of [`lambda1_large_n`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lambda1Options {
    /// Relative width `(upper − lower)/upper` of the certified λ1 bracket at which a node
    /// stops and the result is `ok`. Default 1e-4 (as the large-N λ2); valid `0 < gap < 1`.
    pub gap: f64,
    /// Most node LPs solved; nodes neither solved nor excluded by a bound then make the
    /// result `solver_failed`. Default 8; valid ≥ 1.
    pub max_node_lps: usize,
    /// Most LP passes per node. Default 12; valid ≥ 1.
    pub max_iter: usize,
    /// As [`Lambda2Options::bind_tol`]. Default 1e-7; valid `0 < bind_tol ≤ 0.1`.
    pub bind_tol: f64,
}

impl Default for Lambda1Options {
    fn default() -> Self {
        Lambda1Options {
            gap: 1e-4,
            max_node_lps: 8,
            max_iter: 12,
            bind_tol: 1e-7,
        }
    }
}

impl Lambda1Options {
    /// Check every field against its documented range; errors name the field.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(self.gap > 0.0 && self.gap < 1.0) {
            return Err(InputError::invalid(
                "gap",
                format!("must satisfy 0 < gap < 1, got {}", self.gap),
            ));
        }
        if self.max_node_lps == 0 {
            return Err(InputError::invalid("max_node_lps", "must be ≥ 1, got 0"));
        }
        if self.max_iter == 0 {
            return Err(InputError::invalid("max_iter", "must be ≥ 1, got 0"));
        }
        if !(self.bind_tol > 0.0 && self.bind_tol <= 0.1) {
            return Err(InputError::invalid(
                "bind_tol",
                format!("must satisfy 0 < bind_tol ≤ 0.1, got {}", self.bind_tol),
            ));
        }
        Ok(())
    }
}

/// One solved node LP of [`lambda1_large_n`].
#[derive(Debug, Clone, Serialize)]
pub struct NodeRecord {
    /// The node (0-based).
    pub node: usize,
    /// Its a-priori lower bound.
    pub a_priori: f64,
    /// Certified `λ1^(j) ≥ lower` (`None` = ∞: the node cannot reach both limits).
    pub lower: Option<f64>,
    /// Certified `λ1 ≤ upper` (a witness from this node's LPs), if one was found.
    pub upper: Option<f64>,
    /// The node at both limits in that witness (usually this node; any node's witness
    /// bounds λ1).
    pub witness_node: Option<usize>,
    /// LP passes.
    pub lps: usize,
    /// Final working-set size.
    pub working_set: usize,
    /// LP failure message, if any.
    pub failure: Option<String>,
}

/// Result of [`lambda1_large_n`].
#[derive(Debug, Clone, Serialize)]
pub struct Lambda1Result {
    /// Status (module doc, *Result*).
    pub status: ShakedownStatus,
    /// λ1 of the model: the upper end of the certified bracket when the status is `ok` or
    /// `separation_limited`, `None` otherwise.
    pub lambda1: Option<f64>,
    /// The minimising node (0-based) with `lambda1`.
    pub node: Option<usize>,
    /// Certified lower bound of λ1 (`None`: none).
    pub lambda_lower: Option<f64>,
    /// Certified upper bound of λ1 (the best witness; `None`: none).
    pub lambda_upper: Option<f64>,
    /// The witness slip (input order) at `lambda_upper` (empty without one).
    pub slip: Vec<f64>,
    /// A node at `P = 0` in the witness (to 1e-9 of the force scale), if any.
    pub separation_node: Option<usize>,
    /// Frictional nodes.
    pub frictional_nodes: usize,
    /// Nodes excluded by the a-priori bound.
    pub pruned_a_priori: usize,
    /// Nodes neither solved nor excluded (they make the result `solver_failed`).
    pub unresolved: usize,
    /// The solved node LPs in the order solved.
    pub nodes: Vec<NodeRecord>,
    /// `ρ` of the enclosure (`None`: not diagonally dominant, no a-priori pruning).
    pub enclosure_rho: Option<f64>,
    /// Interior-point iterations in all LPs.
    pub lp_iterations: u32,
    /// Seconds in the LP solver.
    pub lp_seconds: f64,
    /// Seconds for the enclosure (a-priori bounds).
    pub enclosure_seconds: f64,
    /// Seconds in all.
    pub total_seconds: f64,
    /// Why there is no value, or notes.
    pub note: String,
}

impl Lambda1Result {
    /// This result as the dense model's λ1 type ([`Lambda1Bound`]), the bracket in its
    /// certificate's `ipm_bracket`.
    pub fn bound(&self) -> Lambda1Bound {
        Lambda1Bound {
            lambda1: self.lambda1,
            node: self.node,
            status: self.status,
            separation_node: self.separation_node,
            slip: if self.lambda1.is_some() {
                self.slip.clone()
            } else {
                Vec::new()
            },
            reason: (!self.note.is_empty()).then(|| self.note.clone()),
            frictional_nodes: self.frictional_nodes,
            pruned_a_priori: self.pruned_a_priori,
            pruned_dual: 0,
            lps_solved: self.nodes.len(),
            infeasible: self.nodes.iter().filter(|r| r.lower.is_none()).count(),
            failed_nodes: Vec::new(),
            certificate: LpCertificate {
                ipm_iterations: self.lp_iterations as usize,
                ipm_bracket: self.lambda_lower.zip(self.lambda_upper).map(|(l, u)| [l, u]),
                ..Default::default()
            },
        }
    }
}

/// Rounds of enclosure and local bounds (each at the least bound of the previous round).
const ENCLOSURE_ROUNDS: usize = 3;

/// Jacobi sweeps of [`centred`].
const CENTRE_SWEEPS: usize = 10;

/// The slip `v` moved towards the centre of every node's friction band at `lambda`
/// (Jacobi sweeps `v_i += (s_i0 − s_i1)/(2 k_ii)` with the approximate operator, then
/// one exact evaluation): a centre for the enclosure, whose radius is set by the larger
/// slack of each node. Any slip is a valid centre; this one makes the radius about half
/// the band. Returns `(v, K [v; 0])`, the forces exact.
fn centred(d: &LpData, v: &[f64], lambda: f64, ops: &Ops) -> (Vec<f64>, Vec<f64>) {
    let n = d.n;
    let mut x: Vec<f64> = v.iter().copied().chain(std::iter::repeat_n(0.0, n)).collect();
    let mut kv = (ops.approx)(&x);
    for _ in 0..CENTRE_SWEEPS {
        for i in 0..n {
            let (h0, g0) = d.row(i, 0, Some(&kv));
            let (h1, g1) = d.row(i, 1, Some(&kv));
            x[i] += ((h0 - lambda * g0) - (h1 - lambda * g1)) / (2.0 * d.diag(i));
        }
        kv = (ops.approx)(&x);
    }
    let kv = (ops.apply)(&x);
    x.truncate(n);
    (x, kv)
}

/// An empty result (status `solver_failed`) with `frictional` frictional nodes.
fn empty(frictional: usize) -> Lambda1Result {
    Lambda1Result {
        status: ShakedownStatus::SolverFailed,
        lambda1: None,
        node: None,
        lambda_lower: None,
        lambda_upper: None,
        slip: Vec::new(),
        separation_node: None,
        frictional_nodes: frictional,
        pruned_a_priori: 0,
        unresolved: 0,
        nodes: Vec::new(),
        enclosure_rho: None,
        lp_iterations: 0,
        lp_seconds: 0.0,
        enclosure_seconds: 0.0,
        total_seconds: 0.0,
        note: String::new(),
    }
}

/// Why λ2's result leaves no λ1 (setting `out.status`), if it does: no safe state, or λ2
/// failed.
fn l2_blocks(l2: &Lambda2Result, out: &mut Lambda1Result) -> Option<String> {
    match l2.bound_status() {
        ShakedownStatus::NoSafeState => {
            out.status = ShakedownStatus::NoSafeState;
            Some("no safe state at lambda = 0".into())
        }
        ShakedownStatus::SolverFailed => Some("lambda2 failed, so lambda1 has no start: not computed".into()),
        _ => None,
    }
}

/// λ1 (module doc) of a crack set under `case`, for the sparse model of accuracy
/// `opts.eps` (the model of [`lambda2_large_n`]), given that model's λ2 result `l2` (its
/// certified slip is the enclosure's centre, its working set the node LPs' start, its
/// upper end the first pruning level). Errors (naming the field): invalid options or loads,
/// or `l2` of another set.
pub fn lambda1_large_n(
    set: &CrackSet,
    mat: &Material,
    case: &LoadCase,
    opts: &Lambda2Options,
    l1: &Lambda1Options,
    l2: &Lambda2Result,
) -> Result<Lambda1Result, InputError> {
    case.validate()?;
    opts.validate()?;
    l1.validate()?;
    let t0 = Instant::now();
    let n = set.len();
    check_l2(l2, n, "set")?;
    let mut out = empty(if case.friction > 0.0 { n } else { 0 });
    let finish = |mut out: Lambda1Result| {
        out.total_seconds = t0.elapsed().as_secs_f64();
        Ok(out)
    };
    if case.friction == 0.0 {
        out.status = ShakedownStatus::NotComputed;
        out.note = "every node is frictionless (f = 0): no node dissipates, so lambda1 is not defined".into();
        return finish(out);
    }
    if let Some(why) = l2_blocks(l2, &mut out) {
        out.note = why;
        return finish(out);
    }
    let (op, d) = sparse_model(set, mat, case, opts)?;
    let apply = |x: &[f64]| {
        if n <= DIRECT_MAX {
            op.apply_direct(x)
        } else {
            op.apply(x)
        }
    };
    let approx = |x: &[f64]| op.apply(x);
    let ops = Ops {
        apply: &apply,
        approx: &approx,
        apply_t: &apply,
        approx_t: &approx,
    };
    search(&d, &op, &ops, l1, l2, &mut out);
    finish(out)
}

/// `l2` must be the λ2 result of the `n` cracks of this set or system (`what`).
fn check_l2(l2: &Lambda2Result, n: usize, what: &str) -> Result<(), InputError> {
    if l2.v.len() != n {
        return Err(InputError::invalid(
            "l2",
            format!("λ2 result of {} cracks for a {what} of {n}", l2.v.len()),
        ));
    }
    Ok(())
}

/// λ1 (module doc) of a discrete system with its dense stiffness, by the same search and
/// bracket with every coefficient exact (no far field): the reference for
/// [`lambda1_large_n`], as [`lambda2_dense`] is for λ2 (O(N²) memory and time per
/// operator application, for N up to about 10³). `l2` is [`lambda2_dense`] of `sys`.
/// Errors (naming the field): invalid options, a stiffness the sparse operator does not
/// accept ([`SparseStiffness::from_dense`]), or `l2` of another system.
pub fn lambda1_dense(
    sys: &FrictionSystem,
    l1: &Lambda1Options,
    l2: &Lambda2Result,
) -> Result<Lambda1Result, InputError> {
    l1.validate()?;
    let t0 = Instant::now();
    let n = sys.n();
    check_l2(l2, n, "system")?;
    let op = SparseStiffness::from_dense(&sys.stiffness)?;
    let d = dense_data(sys);
    let ks = &sys.stiffness;
    let apply = |x: &[f64]| crate::dense::mat_vec(ks.as_ref(), x).as_slice().to_vec();
    let ops = Ops {
        apply: &apply,
        approx: &apply,
        apply_t: &apply,
        approx_t: &apply,
    };
    let mut out = empty(sys.friction.iter().filter(|&&f| f > 0.0).count());
    if out.frictional_nodes == 0 {
        out.status = ShakedownStatus::NotComputed;
        out.note = "every node is frictionless (f = 0): no node dissipates, so lambda1 is not defined".into();
    } else if let Some(why) = l2_blocks(l2, &mut out) {
        out.note = why;
    } else {
        search(&d, &op, &ops, l1, l2, &mut out);
    }
    out.total_seconds = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// The a-priori lower bound of every node LP (module doc, *Pruning*): the enclosure of
/// `S(λ_e)` around the slip `v0` centred in the bands, the bound from it and the local
/// dual bound ([`local_dual_bound`], for nodes at most `threshold`), repeated at `λ_e` =
/// the least bound so far ([`ENCLOSURE_ROUNDS`] rounds). Returns the bounds (0 where no
/// enclosure exists) and the enclosure's `ρ`.
pub(crate) fn node_lower_bounds(
    d: &LpData,
    ops: &Ops,
    v0: &[f64],
    threshold: f64,
) -> (Vec<f64>, Option<f64>) {
    let n = d.n;
    let mut rho = None;
    let (v_ref, kv_ref) = centred(d, v0, 0.0, ops);
    // A-priori bounds: the enclosure of S(0), then of S(λ_L) with λ_L the least bound so
    // far (valid for every node), re-centred there.
    let mut lb = vec![0.0; n];
    let mut centre = (v_ref, kv_ref);
    let mut lam_e = 0.0;
    let unit = far_abs_sums(d, &vec![1.0; n]);
    for round in 0..ENCLOSURE_ROUNDS {
        let Some(e) = enclosure(d, &centre.1, lam_e, &unit) else {
            break;
        };
        rho = Some(e.rho);
        let local: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|j| {
                let b = e.lower[j].max(lb[j]);
                if b > threshold {
                    b
                } else {
                    b.max(local_dual_bound(d, &e, &centre.1, j, lam_e))
                }
            })
            .collect();
        lb = local;
        let lam_l = lb.iter().copied().fold(f64::INFINITY, f64::min);
        if !(lam_l > lam_e && lam_l.is_finite()) || round + 1 == ENCLOSURE_ROUNDS {
            break;
        }
        lam_e = lam_l;
        centre = centred(d, &centre.0, lam_e, ops);
    }
    (lb, rho)
}

/// The search of the module doc on the model `d` (far field of `op`, evaluations `ops`)
/// from the λ2 result `l2`, into `out`.
fn search(
    d: &LpData,
    op: &SparseStiffness,
    ops: &Ops,
    l1: &Lambda1Options,
    l2: &Lambda2Result,
    out: &mut Lambda1Result,
) {
    let n = d.n;
    let te = Instant::now();
    let threshold = l2.lambda_upper.or(l2.lambda2).unwrap_or(f64::INFINITY);
    let (lb, rho) = node_lower_bounds(d, ops, &l2.v, threshold);
    out.enclosure_rho = rho;
    let x_ref: Vec<f64> = l2.v.iter().copied().chain(std::iter::repeat_n(0.0, n)).collect();
    out.enclosure_seconds = te.elapsed().as_secs_f64();
    let lambda_scale = {
        let (mut hmax, mut gmax) = (0.0f64, 0.0f64);
        for i in 0..n {
            for t in 0..3 {
                let (h, g) = d.row(i, t, None);
                hmax = hmax.max(h.abs());
                gmax = gmax.max(g);
            }
        }
        if gmax > 0.0 { hmax / gmax } else { 1.0 }
    };
    let floor = crate::shakedown::ZERO_LAMBDA_REL * lambda_scale;
    let slack = |x: f64| x + 1e-9 * x.abs() + floor;
    let mut cand: Vec<usize> = (0..n).filter(|&j| lb[j] <= slack(threshold)).collect();
    cand.sort_by(|&a, &b| lb[a].total_cmp(&lb[b]).then(a.cmp(&b)));
    out.pruned_a_priori = n - cand.len();
    let start = Start {
        work: l2.working_set.clone(),
        far_rows: l2.working_set.par_iter().map(|&j| far_row_of(d, j)).collect(),
        far: op.far_lagged(&x_ref),
    };
    // The λ2 slip is a first witness when its first closing band is the critical node's.
    let mut best: Option<(usize, Witness)> =
        witness_at(d, l2.v.clone(), (ops.apply)(&x_ref)).map(|w| (w.node, w));
    let mut lower_solved = f64::INFINITY;
    let mut unresolved_lb = f64::INFINITY;
    let mut failed = false;
    for (k, &j) in cand.iter().enumerate() {
        let level = best.as_ref().map_or(threshold, |b| b.1.lambda);
        if lb[j] > slack(level) {
            out.pruned_a_priori += cand.len() - k;
            break;
        }
        // Stop as soon as the nodes left at or below the level outnumber the LPs left:
        // the result cannot be certified, and their LPs would only narrow its bracket.
        let left = cand[k..].iter().take_while(|&&i| lb[i] <= slack(level)).count();
        if out.nodes.len() == l1.max_node_lps
            || (best.is_some() && !out.nodes.is_empty() && left > l1.max_node_lps - out.nodes.len())
        {
            let rest: Vec<usize> = cand[k..]
                .iter()
                .copied()
                .filter(|&i| lb[i] <= slack(level))
                .collect();
            out.unresolved = rest.len();
            out.pruned_a_priori += cand.len() - k - rest.len();
            unresolved_lb = rest.iter().map(|&i| lb[i]).fold(f64::INFINITY, f64::min);
            break;
        }
        let nb = node_bracket(d, op, ops, j, &start, l1, slack(level));
        out.lp_iterations += nb.ipm_iterations;
        out.lp_seconds += nb.lp_seconds;
        let lower = nb.lower.max(lb[j]);
        lower_solved = lower_solved.min(lower);
        failed |= nb.failure.is_some() && !nb.closed(l1.gap) && lower <= slack(level);
        out.nodes.push(NodeRecord {
            node: j,
            a_priori: lb[j],
            lower: (lower < f64::INFINITY).then_some(lower),
            upper: nb.witness.as_ref().map(|w| w.lambda),
            witness_node: nb.witness.as_ref().map(|w| w.node),
            lps: nb.lps,
            working_set: nb.working_set,
            failure: nb.failure.clone(),
        });
        if let Some(w) = nb.witness
            && best.as_ref().is_none_or(|b| w.lambda < b.1.lambda)
        {
            best = Some((w.node, w));
        }
    }
    let lower = lower_solved.min(unresolved_lb);
    out.lambda_lower = lower.is_finite().then_some(lower);
    conclude(out, d, best, lower, l1.gap, failed, threshold);
}

/// The status and value from the best witness and the certified lower end (module doc,
/// *Result*).
fn conclude(
    out: &mut Lambda1Result,
    d: &LpData,
    best: Option<(usize, Witness)>,
    lower: f64,
    gap: f64,
    failed: bool,
    threshold: f64,
) {
    let Some((j, w)) = best else {
        if out.unresolved == 0 && !failed && lower == f64::INFINITY {
            if threshold.is_finite() {
                out.note = "no node LP reached both slip limits for lambda <= lambda2, although the lambda2 \
                            vertex has such a node: not certified"
                    .into();
            } else {
                out.status = ShakedownStatus::Unbounded;
                out.note = "no node can reach both slip limits at any lambda".into();
            }
        } else {
            out.note = format!(
                "no certified witness (a safe state with a node at both slip limits) was found{}: lambda1 is \
                 not certified",
                if out.unresolved > 0 {
                    format!(", and {} nodes were neither solved nor excluded", out.unresolved)
                } else {
                    String::new()
                }
            );
        }
        return;
    };
    out.lambda_upper = Some(w.lambda);
    let lo = lower.min(w.lambda);
    out.lambda_lower = Some(lo);
    let closed = w.lambda - lo <= gap * w.lambda;
    if out.unresolved == 0 && !failed && closed {
        out.lambda1 = Some(w.lambda);
        out.node = Some(j);
        out.separation_node = separation_node(d, w.lambda, &w.kv);
        out.status = if out.separation_node.is_some() {
            ShakedownStatus::SeparationLimited
        } else {
            ShakedownStatus::Ok
        };
    } else {
        // A node LP that failed leaves λ1 uncertified (exit 3, as the dense path); the
        // search's own limits (node LPs, passes) leave it not computed, with its bracket.
        if !failed {
            out.status = ShakedownStatus::NotComputed;
        }
        out.note = format!(
            "lambda1 is not {} to gap = {gap:e}: certified bracket [{lo}, {}] (node {j} at the upper end){}{}",
            if failed { "certified" } else { "computed" },
            w.lambda,
            if out.unresolved > 0 {
                format!(
                    "; {} nodes were neither solved nor excluded by their a-priori bound, more than the \
                     max_node_lps node LPs left",
                    out.unresolved
                )
            } else if !failed {
                "; the node LP did not close its bracket within max_iter passes".to_string()
            } else {
                String::new()
            },
            if failed { "; a node LP failed" } else { "" }
        );
    }
    out.slip = w.v;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shakedown::{LpMethod, node_lambda1};

    use crate::test_support::population_system as system;

    /// The pruning rule (module doc, *Pruning*): every node's a-priori bound (enclosure
    /// and local dual) is at most its node LP's value, solved independently for every
    /// node by the dense simplex on the same matrix (vertex-exact). 1e-9 relative is the
    /// simplex's own vertex tolerance; a wrong bound (a sign, a missing far term) exceeds
    /// the true value by the coupling, 1e-3 and more. Also the bound is not vacuous: it
    /// excludes most nodes at the level of the true λ1.
    #[test]
    fn a_priori_bounds_never_exceed_the_node_lps() {
        for seed in [1, 2] {
            let sys = system(80, seed);
            let l2 = lambda2_dense(&sys).unwrap();
            let d = dense_data(&sys);
            let ks = &sys.stiffness;
            let apply = |x: &[f64]| crate::dense::mat_vec(ks.as_ref(), x).as_slice().to_vec();
            let ops = Ops {
                apply: &apply,
                approx: &apply,
                apply_t: &apply,
                approx_t: &apply,
            };
            let (lb, rho) = node_lower_bounds(&d, &ops, &l2.v, f64::INFINITY);
            assert!(rho.is_some_and(|r| r < 1.0));
            let mut exact = Vec::new();
            for (j, &b) in lb.iter().enumerate() {
                let r = node_lambda1(&sys, j, LpMethod::Simplex).unwrap();
                if let Some(l) = r.lambda1 {
                    assert!(
                        b <= l * (1.0 + 1e-9) + 1e-12,
                        "seed {seed} node {j}: bound {b} > λ1^(j) {l}"
                    );
                    exact.push(l);
                }
            }
            let l1 = exact.iter().copied().fold(f64::INFINITY, f64::min);
            let excluded = lb.iter().filter(|&&b| b > l1 * (1.0 + 1e-9)).count();
            eprintln!("seed {seed}: λ1 {l1}, {excluded} of 80 excluded a priori");
            assert!(excluded >= 40, "seed {seed}: only {excluded} excluded");
        }
    }
}
