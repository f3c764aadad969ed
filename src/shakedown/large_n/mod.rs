//! λ2 for large populations: the complete-contact shakedown LP with the sparse operator
//! of [`crate::large_n`].
//!
//! # The LP
//! Under `F = F0 + λ g F1` (g between ±1) a state with constant slips `v` and `w = 0`
//! is a shaken-down (dissipation-free) state iff at both extremes `g = ±1` every node is
//! closed and inside its friction cone (the forces are affine in g, the cone is convex):
//!
//! ```text
//! λ2 = max λ  s.t.  ∃ v:  f P_j(g) − Q_j(g) ≥ 0,  f P_j(g) + Q_j(g) ≥ 0,  P_j(g) ≥ 0,
//!                        g = ±1,  Q(g) = Q0 + λ g Q1 + A v,  P(g) = P0 + λ g P1 + D v
//! ```
//!
//! (`A`, `D` the v-columns of `Ks`, Section 3.1). For λ ≥ 0 each pair of `g = ±1` rows
//! collapses exactly to the row at its more restrictive extreme (`λ g c ≤ λ |c|`), so the LP
//! has three rows per node and the row `λ ≥ 0`; for `f_j > 0` the third (`P_j ≥ λ|P1_j|`)
//! is the half sum of the other two and is left out of the working-set LP (same feasible
//! set and optimum, multiplier 0; `implied_rows` in `lp.rs`). Above this λ no initial condition can
//! shake down into complete contact, and below it the state `v` does not slip (Melan's
//! static condition, Ahn, Bertocchi & Barber 2008); it is λ2 whenever shaken-down
//! states are in complete contact (true near λ2 for the loading of Section 5, where
//! `P_j > 0` throughout), and a lower bound of λ2 otherwise. For an uncoupled system it
//! is `min_j min(f P0_j/|Q1_j|, P0_j/|P1_j|)`
//! ([`crate::uncoupled::node_lambda_uncoupled`], tested).
//!
//! # Large N: a working set of exact rows
//! `A` and `D` are dense. The *model* is the sparse operator's: exact near coefficients
//! (CSR) and Eq. (39) for every other pair. The LP is solved with
//!
//! * for nodes in a working set `W`: their three rows exactly, the far part through two
//!   auxiliary variables `F_Q,j = Σ_i A39_ji v_i`, `F_P,j = Σ_i D39_ji v_i` (one dense
//!   equality each; dense *rows* are harmless for the sparse factorisation);
//! * for the other nodes: near coefficients only, with their far forces at the previous
//!   iterate's `v` as data (one FMM evaluation, [`SparseStiffness::far_lagged`]).
//!
//! The lagged rows enter the objective too: with `y` their multipliers, the LP maximises
//! `λ + cᵀ v`, `c = M_fᵀ y` (one FMM evaluation, `F` being symmetric), so that at a fixed
//! point the full stationarity `(M_n + M_f)ᵀ y = 0` holds. After each LP the far forces
//! are evaluated at the new `v` and every row's true slack is computed; a node outside
//! `W` joins it when one of its rows is violated by more than `max(bind_tol, 10 δ)` (δ the
//! last change of the far forces, both relative to the force scale) or carries a
//! multiplier above 1e-2 of the largest. When no node joins and λ repeats to
//! `tol`, the LP's optimality conditions hold with exact rows for the nodes that carry the
//! multipliers and a converged far correction for the rest, and `v` is feasible for the
//! model to `bind_tol`. (With the far coupling nearly every node ends on its cone at the
//! optimum, cooperating through the far field with tiny multipliers; the working set
//! holds the few that matter.) [`Lambda2Result::lambda_certified`], the largest λ at which the
//! final `v` is admissible evaluated directly with the model (Eq. 39 summed directly over
//! all pairs up to [`DIRECT_MAX`] cracks, by the FMM beyond), is a certified lower bound
//! whatever happened. The first [`SETTLE_MAX`] iterations only settle the lagged far
//! forces (no node joins while they move by more than `10 bind_tol`). When the change of λ
//! stops contracting with no row violated beyond the lag, the iterates can cycle (LP optima
//! jump between faces); the [`GROW_ON_STALL`] nodes with the largest multipliers outside `W`
//! then join it. Memory O(N + |W| N); the error against the dense LP ([`lambda2_dense`], and
//! the dense simplex of [`crate::shakedown`]) is measured in the tests and benchmarks.
//!
//! # Certified bracket
//! Whatever the iteration did, λ2 of the model is bracketed by two certificates that use
//! only the model's operator (direct Eq. 39 sums up to [`DIRECT_MAX`] cracks):
//!
//! * **lower** ([`Lambda2Result::lambda_certified`], slip [`Lambda2Result::v`]): each LP's
//!   slip is repaired (Jacobi sweeps moving each violated node's own slip back into its
//!   friction band, at the largest λ at which no band is empty; FMM increments between
//!   exact evaluations) and then pulled towards the best slip so far or `v = 0` along the
//!   segment maximising the admissible λ (concave along a segment: the admissible set of
//!   `(v, λ)` is convex; golden section). The result is the largest λ at which that slip
//!   is admissible, evaluated directly.
//! * **upper** ([`Lambda2Result::lambda_upper`]): weak duality. For multipliers `y ≥ 0` of
//!   the 3N rows with `u_Q,j = Σ_t c_Q,t y_jt`, `u_P,j = Σ_t c_P,t y_jt` and exact
//!   stationarity `(Kᵀ u)_v = 0` (the model's `K` is symmetric), every admissible `(v, λ ≥ 0)` gives
//!   `0 ≤ Σ_r y_r (h_r − λ g_r)`, so `λ2 ≤ Σ y h / Σ y g`. The LP's multipliers are made
//!   stationary by adding `Δ_j` to node j's forward (`Δ > 0`) or backward row: defect
//!   correction with the direct residual and FMM Jacobi sweeps, to a relative residual
//!   below [`DUAL_RESIDUAL_TOL`] (reported as [`Lambda2Result::dual_residual`]). Any `y`
//!   gives a valid bound (tested with random multipliers against the dense simplex); the
//!   LP's give a sharp one.
//!
//! With [`Lambda2Options::gap`] > 0 the lower end is updated after every LP and the
//! iteration stops ([`Lambda2Status::Bracketed`]) once `upper − lower ≤ gap · upper`;
//! `lambda2` is then the lower end. The upper end (the dearer certificate) is evaluated
//! after the first LP, then only when the lower end comes within [`CERTIFY_WINDOW`] gaps
//! of it or it was skipped at the previous LP (so a loose upper end is still tightened).
//! The certificates of the first LP, and of any LP whose λ is more than
//! [`CERTIFY_WINDOW`] gaps below the best upper end, are evaluated on the calling thread
//! while the next LP is solved on another (the interior point uses one core); should they
//! close the bracket, that LP is not used. None of this changes a bound, only when it is
//! evaluated. The first [`SEED_LPS`] LPs only seed the far-field lag and are solved to
//! `gap / 10` (`lp_tolerance`); the bracket's ends do not depend on any LP's accuracy.
//! Both ends are certified up to the floating-point rounding of the direct sums (a
//! vectorised all-pairs evaluation of the model, `direct.rs`; the dual's residual is
//! reported) — above [`DIRECT_MAX`] cracks the evaluations are
//! the FMM's and the ends hold only to its accuracy (relative 7e-6 at eps 0.1, measured at
//! N = 10⁴), a note says so; they bound λ2 of the *sparse model*, whose
//! distance to the dense model is the operator error controlled by `eps` (measured below).
//!
//! # Cost
//! Each LP is a fresh interior-point solve (clarabel, 25–35 iterations, each one sparse
//! LDLᵀ factorisation of the KKT system: about 90 % of the time). The factorisation is
//! dominated by the |W| dense far rows (|W| ≈ 0.1 N at convergence), roughly
//! O(|W|² N) per LP, so iterating to convergence is practical to N ≈ 10³; with an empty
//! working set it is the near field's (about 20 coefficients per row at eps = 0.1),
//! already seconds per LP at N = 10⁴. The certified bracket's upper end is sharp after a
//! few LPs; the lower end follows the far-field lag, which contracts slowly (tens of LPs
//! at N = 2000 for `gap = 1e-4`). Direct evaluation of the model is O(N²) time and O(N)
//! memory (about 0.3 s at N = 10⁴ on the shared two-core machine; one per LP for the slacks, one to three
//! for the lower end, two to four for the upper end). At N = 10⁴ (I ≈ 0.3, `gap = 1e-4`)
//! three LPs (80 interior-point iterations) close the bracket and they are about 85 % of
//! the time; the certificates of the first two overlap the next LP, those of the third
//! (about 1 s) do not. Measurements: `docs/performance.md` (shakedown section) and
//! `docs/perf/lam2b.md`.

use crate::dense::ColExt;
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::influence::pair_far_field;
use crate::large_n::{SparseOptions, SparseStiffness};
use crate::loading::{LoadCase, Stress, nodal_forces};
use crate::material::Material;
use crate::shakedown::{Lambda2Bound, LpCertificate, ShakedownStatus};
use crate::system::FrictionSystem;
use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

mod bracket;
mod direct;
mod lambda1;
mod lp;

use bracket::*;
pub use bracket::{CERTIFY_WINDOW, DUAL_RESIDUAL_TOL};
use direct::DirectModel;
pub use lambda1::{Lambda1Options, Lambda1Result, NodeRecord, lambda1_dense, lambda1_large_n};
pub use lp::SEED_LPS;
use lp::*;

/// Largest N for which [`lambda2_sparse`] evaluates slacks and the certificate with
/// direct (O(N²) time) Eq. (39) sums; the FMM is used above.
pub const DIRECT_MAX: usize = 30_000;

/// At most this many initial LPs only settle the lagged far forces (no node joins the
/// working set while they move by more than `10 bind_tol`).
pub const SETTLE_MAX: usize = 3;

/// Nodes (largest multipliers first) that join the working set when the lagged iteration
/// stops contracting without any row violated beyond the lag.
pub const GROW_ON_STALL: usize = 16;

/// λ above which the LP is reported unbounded (no amplitude on any constraint).
pub const LAMBDA_CAP: f64 = 1e6;

/// Settings of [`lambda2_sparse`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lambda2Options {
    /// Sparse-operator accuracy. Default [`crate::large_n::DEFAULT_EPS`]; valid as there.
    pub eps: f64,
    /// FMM leaf size (performance only). Default 32.
    pub leaf_target: usize,
    /// Relative change of λ between iterations below which (with no node joining the
    /// working set) the iteration stops. Default 1e-9; valid `1e-14 ≤ tol ≤ 1e-3`.
    pub tol: f64,
    /// A node joins the working set when one of its rows is violated by more than
    /// `bind_tol ×` force scale (or carries a significant multiplier). Default 1e-7;
    /// valid `0 < bind_tol ≤ 0.1`.
    pub bind_tol: f64,
    /// Maximum LP solves. Default 60; valid ≥ 1.
    pub max_iter: usize,
    /// Stop as soon as the certified bracket `[lambda_certified, lambda_upper]` is
    /// narrower than `gap × lambda_upper` (status [`Lambda2Status::Bracketed`]); the
    /// upper bound is then computed after every LP. 0 (default): iterate to convergence
    /// and bound once at the end. Valid `0 ≤ gap < 1`.
    pub gap: f64,
}

impl Default for Lambda2Options {
    fn default() -> Self {
        Lambda2Options {
            eps: crate::large_n::DEFAULT_EPS,
            leaf_target: 32,
            tol: 1e-9,
            bind_tol: 1e-7,
            max_iter: 60,
            gap: 0.0,
        }
    }
}

/// Outcome of a λ2 computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Lambda2Status {
    /// The LP (with a complete working set) was solved.
    Converged,
    /// No constraint depends on λ (λ2 = ∞, `lambda2` is `None`).
    Unbounded,
    /// No admissible `v` even at λ = 0 (e.g. a crack open at the mean load): λ2 = 0.
    Infeasible,
    /// Stopped with the certified bracket narrower than [`Lambda2Options::gap`]:
    /// `lambda2` is its lower end `lambda_certified` (a safe state exists there).
    Bracketed,
    /// `max_iter` LPs without a complete working set (values of the last).
    MaxIterations,
    /// The LP solver failed (message in `note`).
    LpFailed,
}

/// Result of [`lambda2_sparse`] / [`lambda2_dense`].
#[derive(Debug, Clone, Serialize)]
pub struct Lambda2Result {
    /// Outcome.
    pub status: Lambda2Status,
    /// λ2 of the model (`None` = ∞).
    pub lambda2: Option<f64>,
    /// The largest λ at which `v` is admissible, evaluated directly with the model's
    /// operator: a certified lower bound of the model's λ2 (the best over the LPs).
    pub lambda_certified: Option<f64>,
    /// The residual slips `v` (input order) certifying `lambda_certified`: admissible
    /// there, evaluated directly (module doc, *Certified bracket*).
    pub v: Vec<f64>,
    /// A certified upper bound of the model's λ2 by weak duality from LP multipliers made
    /// exactly stationary (module doc, *Certified bracket*; the smallest over the LPs with
    /// `gap > 0`, from the last LP otherwise); `None` if the correction did not reach
    /// [`DUAL_RESIDUAL_TOL`].
    pub lambda_upper: Option<f64>,
    /// Relative stationarity residual of that dual, `‖(Kᵀ u)_v‖∞ / (k ‖u‖∞)`.
    pub dual_residual: Option<f64>,
    /// Nodes with a binding constraint at the optimum (slack below 1e-8 of the force
    /// scale and multiplier above 1e-3 of the largest).
    pub critical: Vec<usize>,
    /// Nodes whose rows are exact in the last LP (empty for dense).
    pub working_set: Vec<usize>,
    /// λ after each LP.
    pub lambda_history: Vec<f64>,
    /// The certified bracket `[lower, upper]` after each LP of the sparse iteration (the
    /// upper end only with [`Lambda2Options::gap`] > 0; `None`: none yet).
    pub bracket_history: Vec<[Option<f64>; 2]>,
    /// Change of the far forces over the last iteration relative to the force scale.
    pub far_change: f64,
    /// A node at `P = 0` (to 1e-9 of the force scale) at `g = ±1` in the final state: the
    /// value is then the complete-contact number and the node would open just above it.
    pub separation_node: Option<usize>,
    /// Interior-point iterations in all LPs.
    pub lp_iterations: u32,
    /// Seconds in the LP solver.
    pub lp_seconds: f64,
    /// Seconds in all.
    pub total_seconds: f64,
    /// Notes (why unbounded / infeasible, solver messages).
    pub note: String,
}

impl Lambda2Options {
    /// Check every field against its documented range; errors name the field.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(1e-14..=1e-3).contains(&self.tol) {
            return Err(InputError::invalid(
                "tol",
                format!("must satisfy 1e-14 ≤ tol ≤ 1e-3, got {}", self.tol),
            ));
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
        if !(0.0..1.0).contains(&self.gap) {
            return Err(InputError::invalid(
                "gap",
                format!("must satisfy 0 ≤ gap < 1, got {}", self.gap),
            ));
        }
        Ok(())
    }
}

impl Lambda2Result {
    /// The status of the bound in the vocabulary of every bound ([`ShakedownStatus`]):
    /// converged or bracketed → `ok` (`separation_limited` with a crack at `P = 0`),
    /// unbounded → `unbounded`, infeasible → `no_safe_state`, an iteration that did not
    /// converge or an LP failure → `solver_failed`.
    pub fn bound_status(&self) -> ShakedownStatus {
        match self.status {
            Lambda2Status::Converged | Lambda2Status::Bracketed if self.separation_node.is_some() => {
                ShakedownStatus::SeparationLimited
            }
            Lambda2Status::Converged | Lambda2Status::Bracketed => ShakedownStatus::Ok,
            Lambda2Status::Unbounded => ShakedownStatus::Unbounded,
            Lambda2Status::Infeasible => ShakedownStatus::NoSafeState,
            Lambda2Status::MaxIterations | Lambda2Status::LpFailed => ShakedownStatus::SolverFailed,
        }
    }

    /// This result as the λ2 of the dense model's result type ([`Lambda2Bound`]): a number
    /// only for `ok` and `separation_limited` (the complete-contact value), the safe slip
    /// with it.
    pub fn bound(&self) -> Lambda2Bound {
        let status = self.bound_status();
        let has = matches!(status, ShakedownStatus::Ok | ShakedownStatus::SeparationLimited);
        let lambda2 = self.lambda2.filter(|_| has);
        Lambda2Bound {
            lambda2,
            status,
            safe_slip: if lambda2.is_some() {
                self.v.clone()
            } else {
                Vec::new()
            },
            critical_nodes: self.critical.clone(),
            separation_node: self.separation_node,
            reason: (!self.note.is_empty()).then(|| self.note.clone()),
            certificate: LpCertificate {
                ipm_iterations: self.lp_iterations as usize,
                ipm_bracket: self.lambda_certified.zip(self.lambda_upper).map(|(l, u)| [l, u]),
                ..Default::default()
            },
        }
    }

    /// Relative width `(upper − lower) / upper` of the certified bracket, when both ends exist.
    pub fn gap(&self) -> Option<f64> {
        self.lambda_upper
            .zip(self.lambda_certified)
            .map(|(u, l)| (u - l) / u)
    }
}

fn empty_result(status: Lambda2Status, n: usize, note: String) -> Lambda2Result {
    Lambda2Result {
        status,
        lambda2: None,
        lambda_certified: None,
        lambda_upper: None,
        dual_residual: None,
        v: vec![0.0; n],
        critical: Vec::new(),
        working_set: Vec::new(),
        lambda_history: Vec::new(),
        bracket_history: Vec::new(),
        far_change: 0.0,
        separation_node: None,
        lp_iterations: 0,
        lp_seconds: 0.0,
        total_seconds: 0.0,
        note,
    }
}

/// The working-set iteration of the module doc (`op = None`: dense, one LP).
///
/// One algorithm, kept whole (about 170 lines): each pass is one LP, the far-field update,
/// the bracket, and the working-set rule (join, settle, grow on stall, stop).
fn run(d: &LpData, op: Option<&SparseStiffness>, ops: &Ops, opts: &Lambda2Options) -> Lambda2Result {
    let apply = ops.apply;
    let t0 = Instant::now();
    let n = d.n;
    let mut res = empty_result(Lambda2Status::MaxIterations, n, String::new());
    let mut work: Vec<usize> = Vec::new();
    let mut far_rows: Vec<FarRow> = Vec::new();
    let mut far = vec![0.0; 2 * n];
    let mut qv = vec![0.0; n];
    // The last LP, with `K x` of its slip when that slip already entered the lower end,
    // and whether its multipliers entered the upper end.
    let mut last: Option<(LpSolution, Option<Vec<f64>>, bool)> = None;
    let mut lower = Lower::new(n);
    // `K x` of the last LP's slip when its certificates are deferred: they are then
    // evaluated while the next LP is solved (the interior point uses one core).
    let mut deferred: Option<Vec<f64>> = None;
    // Whether the last certified LP's multipliers entered the upper end (a deferred LP's
    // certificates set it when they are evaluated).
    let mut upper_last = true;
    for _ in 0..opts.max_iter {
        let tol = lp_tolerance(opts.gap, res.lambda_history.len());
        let outcome = match (deferred.take(), last.take()) {
            (Some(kv), Some((prev, _, _))) => {
                let (outcome, upper_done) = std::thread::scope(|s| {
                    let lp = s.spawn(|| d.solve(&work, &far_rows, &far, &qv, tol));
                    let up = enter_bracket(
                        d,
                        (&prev, &kv),
                        (opts.gap, !upper_last),
                        &mut lower,
                        &mut res,
                        ops,
                    );
                    (lp.join().unwrap_or_else(|e| std::panic::resume_unwind(e)), up)
                });
                if let Some(b) = res.bracket_history.last_mut() {
                    *b = [lower.lambda, res.lambda_upper];
                }
                upper_last = upper_done;
                last = Some((prev, Some(kv), upper_done));
                if let (Some(lo), Some(up)) = (lower.lambda, res.lambda_upper)
                    && up - lo <= opts.gap * up
                {
                    // Closed by the previous LP: the one solved meanwhile is not used.
                    if let LpOutcome::Solved(s) = &outcome {
                        res.lp_iterations += s.iterations;
                        res.lp_seconds += s.seconds;
                    }
                    res.status = Lambda2Status::Bracketed;
                    break;
                }
                outcome
            }
            (_, prev) => {
                last = prev;
                d.solve(&work, &far_rows, &far, &qv, tol)
            }
        };
        let sol = match outcome {
            LpOutcome::Solved(s) => s,
            LpOutcome::Infeasible => {
                res.status = Lambda2Status::Infeasible;
                res.lambda2 = Some(0.0);
                res.note =
                    "no admissible residual slips even at λ = 0 (a crack is open or outside its friction \
                            cone at the mean load whatever v): complete-contact shakedown is impossible"
                        .into();
                break;
            }
            LpOutcome::Failed(e) => {
                res.status = Lambda2Status::LpFailed;
                res.note = e;
                break;
            }
        };
        res.lp_iterations += sol.iterations;
        res.lp_seconds += sol.seconds;
        res.lambda_history.push(sol.lambda);
        if sol.lambda >= 0.999 * LAMBDA_CAP {
            res.status = Lambda2Status::Unbounded;
            res.note = "no constraint depends on λ (S1 induces no force that matters): λ2 = ∞".into();
            last = Some((sol, None, false));
            break;
        }
        let Some(op) = op else {
            res.status = Lambda2Status::Converged;
            last = Some((sol, None, false));
            break;
        };
        // True slacks with the far forces at the new v.
        let far_new = op.far_lagged(&sol.x);
        res.far_change = lp::far_change(&far_new, &far, d.fscale());
        far = far_new;
        // Dual correction for the lagged rows: q_v = (A_fᵀ z)_v over rows outside W
        // (A_f = −F/k in the scaled variables; F symmetric, so (Fᵀ u)_v = (F u)_Q).
        let u = d.dual_forces(&sol.z, (0..n).filter(|j| work.binary_search(j).is_err()));
        let fu = op.far_lagged(&u);
        for (q, r) in qv.iter_mut().zip(&fu[..n]) {
            *q = -r / d.k;
        }
        let kv = apply(&sol.x);
        let slack = d.slacks(sol.lambda, &kv);
        // With `gap > 0` the certificates are evaluated while the next LP is solved when
        // they are unlikely to close the bracket: for the first LP, and for an LP whose λ
        // is more than CERTIFY_WINDOW gaps below the best upper end (performance only).
        let defer = opts.gap > 0.0
            && res
                .lambda_upper
                .is_none_or(|u| sol.lambda < (1.0 - CERTIFY_WINDOW * opts.gap) * u);
        let upper_done = !defer
            && enter_bracket(
                d,
                (&sol, &kv),
                (opts.gap, opts.gap > 0.0 && !upper_last),
                &mut lower,
                &mut res,
                ops,
            );
        if !defer {
            upper_last = upper_done;
        }
        res.bracket_history.push([lower.lambda, res.lambda_upper]);
        let kv = if defer {
            deferred = Some(kv);
            None
        } else {
            Some(kv)
        };
        if let (Some(lo), Some(up)) = (lower.lambda, res.lambda_upper)
            && up - lo <= opts.gap * up
        {
            res.status = Lambda2Status::Bracketed;
            last = Some((sol, kv, upper_done));
            break;
        }
        // While the lagged far forces still move, only iterate them (joining nodes on
        // the slack of a poor lag would fill the working set with spurious nodes).
        let settling = res.far_change > 10.0 * opts.bind_tol && res.lambda_history.len() < SETTLE_MAX;
        let mut joined: Vec<usize> = if settling {
            Vec::new()
        } else {
            let zmax = sol.z.iter().fold(0.0f64, |m, v| m.max(*v));
            // A lagged row on its cone is violated by about the far change of the last
            // iteration; only violations beyond that indicate a missing exact row.
            let viol = opts.bind_tol.max(10.0 * res.far_change);
            (0..n)
                .filter(|j| work.binary_search(j).is_err())
                .filter(|&j| (0..3).any(|c| slack[3 * j + c] < -viol || sol.z[3 * j + c] > 1e-2 * zmax))
                .collect()
        };
        let h = &res.lambda_history;
        let step =
            |back: usize| (h.len() > back + 1).then(|| (h[h.len() - 1 - back] - h[h.len() - 2 - back]).abs());
        let steady = step(0).is_some_and(|d| d <= opts.tol * sol.lambda.abs());
        // Not contracting: the change of λ did not halve over the last two iterations. The
        // lag alone then need not settle (LP optima jump between faces, and the iterates
        // can cycle), so the rows carrying the largest multipliers outside W become exact.
        let stalled = match (step(0), step(1), step(2)) {
            (Some(a), Some(b), Some(c)) => a > 0.5 * c && b > 0.25 * c.max(a),
            _ => false,
        };
        if !settling && !steady && joined.is_empty() && stalled {
            let mut cand: Vec<(f64, usize)> = (0..n)
                .filter(|j| work.binary_search(j).is_err())
                .map(|j| ((0..3).map(|c| sol.z[3 * j + c]).fold(0.0f64, f64::max), j))
                .filter(|e| e.0 > 0.0)
                .collect();
            cand.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            joined = cand.into_iter().take(GROW_ON_STALL).map(|e| e.1).collect();
            joined.sort_unstable();
        }
        last = Some((sol, kv, upper_done));
        if !settling && joined.is_empty() && steady {
            res.status = Lambda2Status::Converged;
            break;
        }
        let new_rows: Vec<FarRow> = joined.par_iter().map(|&j| d.far_row(j)).collect();
        // Keep `work` sorted with `far_rows` in the same order.
        let mut all: Vec<(usize, FarRow)> = work
            .drain(..)
            .zip(far_rows.drain(..))
            .chain(joined.drain(..).zip(new_rows))
            .collect();
        all.sort_by_key(|e| e.0);
        for (j, r) in all {
            work.push(j);
            far_rows.push(r);
        }
    }
    if let Some((sol, offered, upper_done)) = last
        && !matches!(res.status, Lambda2Status::Infeasible | Lambda2Status::LpFailed)
    {
        if res.status != Lambda2Status::Unbounded {
            res.lambda2 = Some(sol.lambda);
        }
        // A last LP whose certificates were deferred (the loop ended before the next LP)
        // gets them here, and its bracket entry is brought up to date.
        let late = offered.is_none() && opts.gap > 0.0;
        let kv = offered.unwrap_or_else(|| {
            let kv = apply(&sol.x);
            lower.offer(d, (&sol.x[..n], &kv), sol.lambda, ops);
            kv
        });
        res.lambda_certified = lower.lambda;
        if res.status != Lambda2Status::Unbounded
            && !upper_done
            && let Some(b) = dual_upper_bound(d, &sol.z, ops)
            && res.lambda_upper.is_none_or(|u| b.upper < u)
        {
            res.lambda_upper = Some(b.upper);
            res.dual_residual = Some(b.residual);
        }
        if late && let Some(b) = res.bracket_history.last_mut() {
            *b = [lower.lambda, res.lambda_upper];
            // Out of LPs, but these certificates closed the bracket: that is a result.
            if let [Some(lo), Some(up)] = *b
                && up - lo <= opts.gap * up
                && res.status == Lambda2Status::MaxIterations
            {
                res.status = Lambda2Status::Bracketed;
            }
        }
        if res.status == Lambda2Status::Bracketed {
            res.lambda2 = res.lambda_certified;
        }
        res.separation_node = separation_node(d, sol.lambda, &kv);
        let zmax = sol.z.iter().fold(0.0f64, |m, v| m.max(*v));
        res.critical = (0..n)
            .filter(|&j| (0..3).any(|c| sol.s[3 * j + c] < 1e-8 && sol.z[3 * j + c] > 1e-3 * zmax))
            .collect();
        res.v = lower.v;
    }
    res.working_set = work;
    res.total_seconds = t0.elapsed().as_secs_f64();
    res
}

/// λ2 (module doc) of a crack set under `S(t) = p0 (S0 + λ g S1)` with friction `f`,
/// for the sparse model of accuracy `opts.eps` (exact near pairs, Eq. 39 beyond), by the
/// working-set LP. The same as [`lambda2_large_n`] with loose load arguments, kept for
/// callers not yet converted to [`LoadCase`].
#[allow(clippy::too_many_arguments)]
pub fn lambda2_sparse(
    set: &CrackSet,
    mat: &Material,
    f: f64,
    s0: &Stress,
    s1: &Stress,
    p0: f64,
    opts: &Lambda2Options,
) -> Result<Lambda2Result, InputError> {
    let case = LoadCase {
        friction: f,
        s0: *s0,
        s1: *s1,
        p0,
    };
    lambda2_large_n(set, mat, &case, opts)
}

/// λ2 (module doc) of a crack set under the load case `case` (`S(t) = p0 (S0 + λ g S1)`,
/// friction `f`), for the sparse model of accuracy `opts.eps` (exact near pairs, Eq. 39
/// beyond), by the working-set LP. Errors (naming the field): invalid options or loads.
pub fn lambda2_large_n(
    set: &CrackSet,
    mat: &Material,
    case: &LoadCase,
    opts: &Lambda2Options,
) -> Result<Lambda2Result, InputError> {
    case.validate()?;
    opts.validate()?;
    let (op, d) = sparse_model(set, mat, case, opts)?;
    let n = set.len();
    // Slacks and the certificate with the model's exact far field (direct O(N²) sums,
    // O(N) memory) up to DIRECT_MAX cracks, with the FMM beyond.
    let direct = (n <= DIRECT_MAX).then(|| DirectModel::new(set, &op));
    let apply = |x: &[f64]| {
        if let Some(dm) = &direct {
            dm.apply(x)
        } else {
            op.apply(x)
        }
    };
    // The model's operator is symmetric (near blocks of Ks, Eq. 39 pairs; tested), so the
    // transposed products of the dual certificate are the same evaluations.
    let approx = |x: &[f64]| op.apply(x);
    let ops = Ops {
        apply: &apply,
        approx: &approx,
        apply_t: &apply,
        approx_t: &approx,
    };
    Ok(run(&d, Some(&op), &ops, opts))
}

/// The LP data of a discrete system with its dense stiffness (every coefficient exact).
fn dense_data(sys: &FrictionSystem) -> LpData<'static> {
    let n = sys.n();
    let ks = &sys.stiffness;
    let rows = (0..n)
        .map(|j| {
            (0..n)
                .filter_map(|i| {
                    let (a, d) = (ks[(j, i)], ks[(n + j, i)]);
                    (a != 0.0 || d != 0.0).then_some((i, a, d))
                })
                .collect()
        })
        .collect();
    LpData {
        n,
        k: sys.k_scale(),
        f: sys.friction.clone(),
        f0: sys.mean_load.as_slice().to_vec(),
        f1: sys.amplitude.as_slice().to_vec(),
        rows,
        cracks: None,
    }
}

/// λ2 (module doc) of a discrete system with its dense stiffness: one LP with every
/// coefficient (reference for [`lambda2_sparse`]; O(N²) memory, for N up to about 10³),
/// with the certified bracket of its optimum.
pub fn lambda2_dense(sys: &FrictionSystem) -> Result<Lambda2Result, InputError> {
    let d = dense_data(sys);
    let ks = &sys.stiffness;
    let apply = |x: &[f64]| crate::dense::mat_vec(ks.as_ref(), x).as_slice().to_vec();
    // A system may carry a non-symmetric stiffness: the dual certificate uses Kᵀ.
    let apply_t = |x: &[f64]| {
        (0..ks.ncols())
            .map(|j| crate::dense::dot(ks.col_as_slice(j), x))
            .collect::<Vec<f64>>()
    };
    let ops = Ops {
        apply: &apply,
        approx: &apply,
        apply_t: &apply_t,
        approx_t: &apply_t,
    };
    Ok(run(&d, None, &ops, &Lambda2Options::default()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shakedown::{LpMethod, lambda2_bound};
    use rand::{Rng, SeedableRng};

    use crate::test_support::population_system as system;

    /// Weak duality holds for *any* multipliers once made stationary: random `z ≥ 0`
    /// give upper bounds of the vertex-exact λ2 (dense simplex, an independent LP
    /// route), random slips pulled onto the admissible segment give lower bounds, and
    /// the LP's own multipliers and slip close the bracket to round-off. The dual
    /// residual tolerance is a few hundred ulps of the sums (1e-12 relative).
    #[test]
    fn bracket_from_any_multipliers_and_slips_contains_lambda2() {
        let sys = system(60, 7);
        let exact = lambda2_bound(&sys, LpMethod::Simplex).lambda2.unwrap();
        let d = dense_data(&sys);
        let ks = &sys.stiffness;
        let apply = |x: &[f64]| crate::dense::mat_vec(ks.as_ref(), x).as_slice().to_vec();
        let ops = Ops {
            apply: &apply,
            approx: &apply,
            apply_t: &apply,
            approx_t: &apply,
        };
        let n = d.n;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let vscale = d.fscale() / d.k;
        for trial in 0..20 {
            let z: Vec<f64> = (0..3 * n).map(|_| rng.random_range(0.0..1.0)).collect();
            let b = dual_upper_bound(&d, &z, &ops).expect("stationary dual");
            assert!(b.residual <= DUAL_RESIDUAL_TOL);
            assert!(
                b.upper >= exact * (1.0 - 1e-12),
                "trial {trial}: {} < {exact}",
                b.upper
            );
            let mut x = vec![0.0; 2 * n];
            for xi in x.iter_mut().take(n) {
                *xi = rng.random_range(-0.3..0.3) * vscale;
            }
            let kv = apply(&x);
            let mut lower = Lower::new(n);
            lower.offer(&d, (&x[..n], &kv), exact, &ops);
            if let Some(l) = lower.lambda {
                assert!(l <= exact * (1.0 + 1e-9), "trial {trial}: {l} > {exact}");
                // The certifying slip is admissible at that λ (direct check).
                let kl = apply(&[lower.v.clone(), vec![0.0; n]].concat());
                assert!(admissible_lambda(&d, &kl).unwrap() >= l * (1.0 - 1e-12));
            }
        }
        let r = lambda2_dense(&sys).unwrap();
        let (lo, up, l2) = (
            r.lambda_certified.unwrap(),
            r.lambda_upper.unwrap(),
            r.lambda2.unwrap(),
        );
        assert!((l2 / exact - 1.0).abs() < 1e-8, "{l2} vs {exact}");
        assert!(lo <= exact * (1.0 + 1e-9) && up >= exact * (1.0 - 1e-12));
        assert!((up - lo) / up < 1e-8, "[{lo}, {up}]");
    }
}
