//! Shakedown load bounds `λ1 ≤ λ2` of the coupled discrete frictional system and the
//! uncoupled (Melan, crack-by-crack) bound (Section 4.2; Ahn, Bertocchi & Barber 2008).
//!
//! # Setting
//!
//! Complete contact (`w = 0`), periodic load `g(t) ∈ [−1, 1]`:
//!
//! ```text
//! Q(v, g) = Q0 + λ g Q1 + A v,      P(v, g) = P0 + λ g P1 + D v,
//! ```
//!
//! with `Ks = [[A, B], [D, C]]` ([`FrictionSystem::stiffness`], symmetric so `B = Dᵀ`),
//! `[Q0; P0]` = [`FrictionSystem::mean_load`], `[Q1; P1]` = [`FrictionSystem::amplitude`].
//! A constant slip vector `v` is *safe* at load factor `λ` if every node sticks over the
//! whole cycle: `±Q_j(v, g) − f_j P_j(v, g) ≤ 0` and `P_j(v, g) ≥ 0` for all `g ∈ [−1, 1]`.
//! The forces are affine in `g`, so only `g = ±1` matter (4N friction rows). `S(λ)` is the
//! set of safe `v` (the *safe region*; [`admissible_slip_polytope`] returns it as
//! `G v ≤ h`, [`safe_slip`] a central point of it).
//!
//! Paper symbols in the code: `lambda1`, `lambda2` (λ1, λ2), `q0, p0, q1, p1` (Q0, P0,
//! Q1, P1 of one node), `f` (friction coefficient), `k` (self-stiffness `A_jj`), `a`, `d`
//! (the blocks `A`, `D` of `Ks`).
//!
//! # Only 2N rows matter (exact for λ ≥ 0)
//!
//! Row `(s, j)` (`s = ±1`: forward / backward limit) reads
//! `(s A_j − f_j D_j)·v + λ g (s Q1_j − f_j P1_j) ≤ f_j P0_j − s Q0_j`. For `λ ≥ 0` the
//! larger left side is at `g_s = sgn(s Q1_j − f_j P1_j)` — the *more restrictive extreme* —
//! and `max_g λ g c = λ |c|`, so the pair of `g`-rows collapses exactly to
//!
//! ```text
//! (s A_j − f_j D_j)·v + λ c^s_j ≤ h^s_j,   c^±_j = |Q1_j ∓ f_j P1_j|,  h^±_j = f_j P0_j ∓ Q0_j.
//! ```
//!
//! `P_j ≥ 0` is implied when `f_j > 0` (half the sum of the two rows is `−f_j P_j ≤ 0`), so
//! contact rows `−D_j·v + λ|P1_j| ≤ P0_j` are kept only for frictionless nodes. `S(λ)` is
//! decreasing in `λ` (all `c ≥ 0`), hence `{λ ≥ 0 : S(λ) ≠ ∅} = [0, λ2]`.
//!
//! # Uncoupled bound (each node alone, Melan)
//!
//! One node with its own self-stiffness `k` and `D_jj = 0`: with `u = Q0 + k v` free (the
//! slip absorbs any mean shear), the two rows are `u ≤ f P0 − λ|Q1 − f P1|` and
//! `−u ≤ f P0 − λ|Q1 + f P1|`; a `u` exists iff their sum holds, and
//! `|a − b| + |a + b| = 2 max(|a|, |b|)` gives
//!
//! ```text
//! λ_u = f P0 / max(|Q1|, f |P1|) = min(f P0/|Q1|, P0/|P1|),
//! ```
//!
//! independent of `Q0` and `k` ([`melan_node_bound`]). It is *not* `f P0/(|Q1| + f|P1|)`:
//! that is the first-slip (elastic) limit from the state with zero mean shear, before the
//! slip has shifted the mean. The crack case reproduces Appendix A, Eq. (44): no slip for
//! `|P1| < P0, |Q1| < f P0`, i.e. `λ < λ_u`. When `f|P1| ≥ |Q1|` the bound is `P0/|P1|`:
//! the node reaches `P = 0` (it would open just above) and the bound is reported as
//! *separation-limited* — Eq. (44) then gives `W = 0` on the separation branch as well, so
//! it is not a dissipation threshold. `lambda_uncoupled = min_j λ_u,j`
//! ([`lambda_uncoupled`]).
//!
//! # λ2: the largest λ with a safe state
//!
//! `λ2 = max λ` subject to the 2N rows (jointly linear in `(v, λ)`); above `λ2` no safe
//! state exists, so the system cannot shake down from any initial condition. Its dual is
//! `min hᵀy` s.t. `Σ_r y_r [M_r, c_r] = [0, 1]`, `y ≥ 0`. With `t = y⁺ + y⁻`,
//! `u = y⁺ − y⁻` per node this is `A u = Dᵀ F t`, i.e. `u = G t` with `G = A⁻¹ Dᵀ F`.
//! For `D = 0` the dual forces `u = 0` and `λ2 = min_j λ_u,j` (Melan's theorem, Klarbring
//! et al. 2007).
//!
//! # λ1: the extremal-constraint criterion used here
//!
//! Generalising Ahn, Bertocchi & Barber (2008): cyclic slip becomes possible from *some*
//! initial condition once `S(λ)` contains a point where node `j` is at its forward limit
//! at its more restrictive extreme `g⁺_j` **and** at its backward limit at `g⁻_j`. We
//! compute `λ1^(j) = min λ` s.t. `v ∈ S(λ)`, rows `(+, j)` and `(−, j)` tight, `λ ≥ 0`, and
//! `λ1 = min_j λ1^(j)` (node `lambda1_node`, 0-based).
//!
//! *Why one combination of extremes suffices.* Of the four `(g_a, g_b) ∈ {±1}²`, a
//! combination with the less restrictive `g` tight forces the more restrictive row, which
//! exceeds it by `2λ|c|`, to be `≤ 0`: only `λ|c| = 0` is possible. Those combinations
//! therefore describe only the unloaded state `λ = 0` (or a node whose `c = 0`, where both
//! extremes coincide) and are not cyclic slip; the restrictive pair is the compressed rows.
//!
//! *Facts.* Both rows tight ⇔ the node's width `2(f P0_j − λβ_j + f (Dv)_j)` vanishes
//! (`β_j = max(|Q1_j|, f|P1_j|)`). With `D = 0` this fixes `λ = λ_u,j`, feasible only if
//! `λ_u,j ≤ λ2`, so `λ1 = λ2 = min_j λ_u,j` (Melan). In general `λ1 ≤ λ2`: the LP for λ2
//! is optimal at a vertex with N+1 independent tight rows among the 2N, so some node has
//! both rows tight (pigeonhole; frictional nodes only). Frictionless nodes cannot dissipate
//! (`Q ≡ 0`) and are excluded from λ1.
//!
//! *What it does not prove.* The criterion is of necessary type: it locates the first `λ`
//! at which a safe state puts a node on both slip limits. It does **not** prove that every
//! initial condition shakes down for `λ < λ1` (a periodic slip orbit need not pass through
//! a safe state — orbits can be born at finite amplitude), nor that some initial condition
//! fails to shake down for `λ1 < λ < λ2` (the slip of node `j` redistributes forces and may
//! still lead to a safe state). Only `λ > λ2 ⇒ no shakedown` is a theorem here. Check
//! against simulation before relying on λ1.
//!
//! # Separation
//!
//! A bound is *separation-limited* (status [`ShakedownStatus::SeparationLimited`], with the
//! node) when its optimum needs `P_j = 0` at some `g`: for `f_j > 0` that is exactly a node
//! with both rows tight at the *same* extreme (`f|P1| > |Q1|`). A node would open at
//! slightly larger `λ`; the complete-contact number is still returned. No node can reach
//! `P = 0` before `λ2` at the safe slip: `v ∈ S(λ)` implies `P ≥ 0` (see above).
//!
//! # Solvers and accuracy
//!
//! Two independent LP methods ([`LpMethod`]):
//! - [`LpMethod::Simplex`] (default): a dense dual simplex written for this structure,
//!   which returns the optimal *vertex* with its own certificate. The rows
//!   `[±A_j − f_j D_j, c]` are dense (Kachanov coupling decays only as `1/r²`), so a
//!   sparse interior-point KKT system is dense too: clarabel's sparse LDLᵀ took 0.74 s at
//!   N = 200 on the development machine and grows as N³ per iteration (about a minute at
//!   N = 1000). The simplex factors one dense (N+1)² basis (faer's blocked LU with
//!   partial pivoting; the solves are our own) and changes it by product-form updates,
//!   O(N²) each, refactorising every 256 updates. For λ2 with N ≥ 100 (no frictionless
//!   nodes) its start is the basis found by a dense primal–dual interior point of our own
//!   (module `ipm`: normal equations in `z = A v` coordinates formed by faer's GEMM and
//!   Cholesky, single precision while that suffices), run until a certified bracket of
//!   λ2 is 1e-8 wide; the simplex then only certifies that vertex (0–1 pivots on every
//!   random set tried), or the crashes below take over if it is not dual feasible.
//!   Otherwise (λ1's node LPs, small N) it
//!   starts from a *dual-feasible* basis given by the fixed point `t = ±e_s + |G t|`
//!   (one tight row per node with the sign of `u = G t`, both rows at the source `s`,
//!   the node with the smallest uncoupled bound; for λ2 at N ≥ 300 first the
//!   multi-source crash of a reduced LP, see *Cost*); if that fails (`A` not positive
//!   definite, `G` not contracting) it starts from an artificial box instead (exact,
//!   O(N) more pivots). Pricing is Devex; the ratio test is long-step: when the
//!   blocking row belongs to a node with one tight row, the node is moved to its
//!   opposite face (its `u` changes sign) and the step continues while the entering row
//!   stays violated — the analogue of bound flipping, which removed ~80 % of the pivots.
//!   The answer is a basis *vertex*, re-solved with two steps of iterative refinement;
//!   primal feasibility (all rows) and dual feasibility (multipliers) are then checked
//!   directly and reported in [`LpCertificate`] (typically 1e-16 / 0 relative); above
//!   `CERT_TOL = 1e-8` the LP is `SolverFailed`, never a plausible number. A λ2 LP with
//!   no row loaded by λ (zero amplitude) whose `v = 0` is safe is `Unbounded` without an
//!   LP.
//! - [`LpMethod::InteriorPoint`]: clarabel 0.11 (pure Rust, no BLAS, actively maintained,
//!   handles thousands of variables when the KKT system is sparse) at tolerances 1e-10
//!   on gap and feasibility, retried at its defaults if it stalls. Interior-point
//!   solutions are not vertex-exact: they are polished by taking the N+1 rows with the
//!   largest duals as a basis and running the dual simplex from it when that basis is
//!   dual feasible (then the answer is vertex-exact — the usual case in the tests), else
//!   the interior-point value is returned with its residuals (λ good to about 1e-10
//!   relative) — unless clarabel only reached `AlmostSolved`, which is then a failure. Node LPs are given to it with the width row `width_j ≤ 0` instead of two
//!   equalities (it stalled on some infeasible equality forms). Non-`Solved` statuses map
//!   to statuses, never to numbers.
//!
//! Cost. On random crack sets under pure-shear amplitude about 2–7 % of the nodes are
//! critical at λ2 (both rows tight) and as many have no tight row (their slip is a free
//! parameter supporting the critical ones). Which nodes these are depends on the far
//! field: with the coupling truncated below 1e-4 of the diagonal (318 entries per row
//! kept at N = 1000), the optimal pattern of seed 1 still differs in 137 of 1000 nodes,
//! and below 1e-2 only 15 of its 66 critical nodes are found. No cheap model therefore
//! supplies a start near the optimum, and from the fixed-point crashes the dual simplex
//! needs 2.4–3.7 k basis changes at N = 1000 (about 1 ms each, memory-bound: 3.4–6.0 s).
//! The interior point does not need a start: 10–15 iterations of O(N³) dense linear
//! algebra (at N = 1000 about 40 ms in single and 60 ms in double precision), after
//! which its basis is the optimal one.
//!
//! Measured (`lambda2_bound` on the benches/shakedown.rs systems, 2-core machine, wall,
//! best of three): N = 1000, seeds 1, 2, 3, 5, 6, 2024: 0.66–0.79 s (of which
//! `G = A⁻¹ Dᵀ F` 65 ms, the simplex certification 60 ms), every λ2 bit-identical to
//! the single-source simplex, 0–1 pivots; N = 500: 0.11–0.13 s; N = 250: 0.02 s; N = 100:
//! 4 ms. Before the interior-point crash: N = 1000 seed 2024 0.49 s (multi-source crash
//! dual feasible), seeds 1, 2, 3, 5, 6 3.4–6.0 s; N = 500 0.15–0.49 s.
//!
//! The fixed-point crashes (small N, λ1, and the fallback of λ2): for N ≥ 300 (no
//! frictionless nodes) λ2 first tries a
//! *multi-source* crash: λ2 of the weakest 3N/5 nodes alone (the others held at zero
//! slip), solved the same way recursively, gives the critical set, the set without a
//! tight row and the critical multipliers; pinning those in the fixed point gives every
//! other node's row, one-tight nodes with a negative multiplier are moved to their
//! opposite row (at most eight rounds), and if the start is still not dual feasible the
//! single-source crash follows as before (the result is the same exact vertex either
//! way; only the work differs). In the long-step ratio test each flip needs `B⁻ᵀ W_b` of
//! the opposite row; these are solved four at a time for the next breakpoints (one pass
//! over the LU factors, later etas applied when taken, about 70 % taken). The basis is
//! refactorised by faer's blocked LU every 256 updates (64 and 128 were slower: each
//! refactorisation also re-derives `x`, `y` and all slacks).
//! Tried as crashes without gain before the interior point (N = 1000, seeds 1–6; details
//! in the session notes): larger reduced LPs; holding the strong nodes at the edge of
//! their bands instead of at zero slip (the reduced LP then has one critical node: with
//! no free strong slip there are no zero nodes, and `|C| = |Z| + 1` at a vertex);
//! making the crash dual feasible with box rows or by unpinning negative critical nodes;
//! pricing biased to weak nodes; block active-set rounds on the full basis (diverge);
//! the zero set from the smallest `|u|`; strong nodes fixed on their crash face; eight
//! lanes in the batched flip solves; stopping the simplex early with the certified
//! bracket of [`crate::shakedown_sparse`].
//! Interior point (clarabel): 0.6 s at N = 250.
//!
//! λ1 needs one LP per node. Nodes are excluded first by a rigorous a-priori bound
//! (an enclosure of `S(0)`, [`a_priori_bounds`]), then by the weak-duality bound of the
//! node's own fixed-point dual (inflated until exactly dual feasible), and only the
//! remaining candidates are solved (a few at N = 1000), in order of increasing bound on
//! all rayon threads. The pruning is exact: a node is skipped only if its lower bound
//! exceeds the best value found, so the result equals the minimum over all node LPs.

#![allow(clippy::needless_range_loop)] // dense kernels index several arrays by one index

use crate::error::InputError;
use crate::system::FrictionSystem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

mod ipm;

// ---------------------------------------------------------------------------------------
// Public types
// ---------------------------------------------------------------------------------------

/// Which LP method computes the bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum LpMethod {
    /// Dense dual simplex (from an interior-point or fixed-point crash basis): vertex-exact,
    /// fast. Default.
    #[default]
    Simplex,
    /// clarabel's interior-point method, polished to a vertex where possible. Slow for
    /// large N (dense KKT); used as an independent check.
    InteriorPoint,
}

/// Settings of [`shakedown_bounds`].
#[derive(Debug, Clone)]
pub struct ShakedownOptions {
    /// Compute λ1 (one LP per candidate node). Default `true`.
    pub lambda1: bool,
    /// LP method. Default [`LpMethod::Simplex`].
    pub method: LpMethod,
    /// Pivot cap per simplex LP; `0` (default) means `20 (N + 1) + 1000`. Any value ≥ 0.
    pub max_pivots: usize,
}

impl Default for ShakedownOptions {
    fn default() -> Self {
        ShakedownOptions {
            lambda1: true,
            method: LpMethod::Simplex,
            max_pivots: 0,
        }
    }
}

/// Status of a bound (and, for [`ShakedownBounds::status`], the most severe of the three).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShakedownStatus {
    /// A complete-contact bound with no node at `P = 0`.
    Ok,
    /// The bound is reached with a node at `P = 0` (it would open just above); the value is
    /// the complete-contact number.
    SeparationLimited,
    /// No finite bound: a safe state exists for every `λ` (e.g. `F1` loads nothing).
    Unbounded,
    /// No safe state even at `λ = 0` (the mean load alone violates friction or contact).
    NoSafeState,
    /// The LP could not be solved to certified accuracy; no number is given.
    SolverFailed,
    /// Not computed (e.g. λ1 switched off).
    NotComputed,
}

impl ShakedownStatus {
    /// The more severe of `self` and `other` (failed > no safe state > unbounded >
    /// separation > ok / not computed; `self` on a tie), as [`ShakedownBounds::status`].
    pub fn worse(self, other: ShakedownStatus) -> ShakedownStatus {
        if other.severity() > self.severity() {
            other
        } else {
            self
        }
    }

    fn severity(self) -> u8 {
        match self {
            ShakedownStatus::Ok | ShakedownStatus::NotComputed => 0,
            ShakedownStatus::SeparationLimited => 1,
            ShakedownStatus::Unbounded => 2,
            ShakedownStatus::NoSafeState => 3,
            ShakedownStatus::SolverFailed => 4,
        }
    }
}

/// How an LP answer was certified.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LpCertificate {
    /// Method used.
    pub method: Option<LpMethod>,
    /// True if the answer is a basis vertex (both feasibilities re-checked).
    pub exact_vertex: bool,
    /// Largest constraint violation, in units of the force scale (rows normalised).
    pub primal_residual: f64,
    /// Largest negative multiplier relative to the largest multiplier (0 for a
    /// dual-feasible vertex).
    pub dual_residual: f64,
    /// Simplex pivots (basis changes that bring in a violated row).
    pub pivots: usize,
    /// Long-step flips (a node moved to its opposite face inside one ratio test).
    pub flips: usize,
    /// Interior-point iterations (of clarabel, or of the interior-point crash of λ2).
    pub ipm_iterations: usize,
    /// The certified bracket `[lower, upper]` of λ2 from the interior-point crash
    /// (a safe slip at `lower`, weak duality for `upper`), when that crash was used.
    pub ipm_bracket: Option<[f64; 2]>,
    /// True if the artificial-box start was needed (crash basis unavailable).
    pub fallback: bool,
}

/// λ2 and its maximising safe slip.
#[derive(Debug, Clone, Serialize)]
pub struct Lambda2Bound {
    /// λ2, or `None` (see `status` and `reason`).
    pub lambda2: Option<f64>,
    /// Status of this bound.
    pub status: ShakedownStatus,
    /// A maximising safe slip `v` (length N; empty without λ2). In the coupled case the
    /// optimum is generically unique; with `D = 0` it is one vertex of a larger face.
    pub safe_slip: Vec<f64>,
    /// Nodes with both compressed rows tight at the optimum (0-based).
    pub critical_nodes: Vec<usize>,
    /// The node at `P = 0` if separation-limited.
    pub separation_node: Option<usize>,
    /// Why there is no number, if there is none.
    pub reason: Option<String>,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// `λ1^(j)` of one node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeLambda1 {
    /// The node (0-based).
    pub node: usize,
    /// `λ1^(j)`, or `None` if the node cannot reach both limits in any `S(λ)` (or failure).
    pub lambda1: Option<f64>,
    /// Status.
    pub status: ShakedownStatus,
    /// The minimising slip (empty without a value).
    pub slip: Vec<f64>,
    /// Node at `P = 0` at the optimum, if any.
    pub separation_node: Option<usize>,
    /// Reason when there is no value.
    pub reason: Option<String>,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// λ1 over all nodes with search statistics.
#[derive(Debug, Clone, Serialize)]
pub struct Lambda1Bound {
    /// λ1, or `None`.
    pub lambda1: Option<f64>,
    /// The minimising node (0-based).
    pub node: Option<usize>,
    /// Status.
    pub status: ShakedownStatus,
    /// Node at `P = 0` at the minimiser, if any.
    pub separation_node: Option<usize>,
    /// Minimising slip (empty without a value).
    pub slip: Vec<f64>,
    /// Reason when there is no value.
    pub reason: Option<String>,
    /// Frictional nodes considered.
    pub frictional_nodes: usize,
    /// Nodes excluded by the a-priori enclosure bound.
    pub pruned_a_priori: usize,
    /// Nodes excluded by the fixed-point dual bound.
    pub pruned_dual: usize,
    /// Node LPs solved.
    pub lps_solved: usize,
    /// Of those, infeasible (node cannot reach both limits).
    pub infeasible: usize,
    /// Nodes whose LP failed and could not be excluded by a bound.
    pub failed_nodes: Vec<usize>,
    /// Certificate of the minimiser's LP.
    pub certificate: LpCertificate,
}

/// The uncoupled (node-by-node Melan) bound.
#[derive(Debug, Clone, Serialize)]
pub struct UncoupledBound {
    /// `min_j λ_u,j`, or `None`.
    pub lambda: Option<f64>,
    /// The minimising node.
    pub node: Option<usize>,
    /// Status.
    pub status: ShakedownStatus,
    /// The minimising node if it is limited by `P = 0`.
    pub separation_node: Option<usize>,
}

/// The bound of one node alone ([`melan_node_bound`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeBound {
    /// `P0 < 0`: no safe state even at `λ = 0`.
    NoSafeState,
    /// Finite bound; `separation` if it is reached at `P = 0`.
    Bounded {
        /// `λ_u`.
        lambda: f64,
        /// True if limited by separation (`f|P1| ≥ |Q1|`, or `P0 = 0`).
        separation: bool,
    },
    /// No oscillating load on the node: any `λ` is safe.
    Unbounded,
}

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

/// All bounds. Serialises to JSON with (at least) the keys `lambda1`, `lambda1_node`,
/// `lambda2`, `lambda_uncoupled`, `safe_slip_at_lambda2`, `status`.
#[derive(Debug, Clone, Serialize)]
pub struct ShakedownBounds {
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
    /// Full λ2 result.
    pub lambda2_detail: Lambda2Bound,
    /// Full λ1 result (`None` if not computed).
    pub lambda1_detail: Option<Lambda1Bound>,
    /// Timings and counters.
    pub stats: ShakedownStats,
}

/// The safe region `S(λ)` as `G v ≤ h` (rows labelled).
#[derive(Debug, Clone)]
pub struct SlipPolytope {
    /// Row matrix (rows × N).
    pub g: DMatrix<f64>,
    /// Right-hand side.
    pub h: DVector<f64>,
    /// What each row is.
    pub rows: Vec<PolytopeRow>,
}

/// Label of one polytope row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolytopeRow {
    /// Node (0-based).
    pub node: usize,
    /// Load coordinate of the row.
    pub g: f64,
    /// Kind of inequality.
    pub kind: RowKind,
}

/// Kind of a safe-region inequality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    /// `Q − f P ≤ 0` (no backward slip, `v̇ < 0` would need `Q = fP`).
    Forward,
    /// `−Q − f P ≤ 0`.
    Backward,
    /// `P ≥ 0` (kept only for frictionless nodes, implied otherwise).
    Contact,
}

impl SlipPolytope {
    /// Largest violation `max_r (G v − h)_r` (≤ 0 inside).
    pub fn max_violation(&self, v: &[f64]) -> f64 {
        let gv = &self.g * DVector::from_column_slice(v);
        (0..self.h.len())
            .map(|r| gv[r] - self.h[r])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A central point of `S(λ)`: the Chebyshev centre (largest Euclidean ball in slip space).
#[derive(Debug, Clone, Serialize)]
pub struct ChebyshevSlip {
    /// The centre `v` (length N), `None` if `S(λ)` is empty or the LP failed.
    pub slip: Option<Vec<f64>>,
    /// Ball radius in slip units (0 at `λ = λ2`).
    pub radius: f64,
    /// `Ok`, `NoSafeState`, `Unbounded` (region unbounded), `SolverFailed`.
    pub status: ShakedownStatus,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// A-priori (LP-free) bounds from an enclosure of `S(0)` ([`a_priori_bounds`]).
#[derive(Debug, Clone)]
pub struct AprioriBounds {
    /// `|v_i − v_ref,i| ≤ radius_i` for every `v ∈ S(λ)`, `λ ≥ 0`.
    pub radius: Vec<f64>,
    /// Upper bound on λ2 (`+∞` if no node limits it).
    pub lambda2_upper: f64,
    /// Per node a lower bound on `λ1^(j)` (`+∞`: node cannot reach both limits;
    /// frictionless nodes `+∞`, they are excluded from λ1).
    pub lambda1_lower: Vec<f64>,
    /// The row-sum ratio `ρ < 1` of the enclosure's M-matrix.
    pub rho: f64,
}

// ---------------------------------------------------------------------------------------
// Public functions
// ---------------------------------------------------------------------------------------

/// The bound of one node alone (derivation in the module docs):
/// `λ_u = f P0 / max(|Q1|, f|P1|)`; frictionless nodes: `0` if `Q1 ≠ 0`, else
/// `P0/|P1|` (contact only). Independent of `Q0` and of the self-stiffness.
/// Inputs must be finite with `f ≥ 0` (as validated by [`FrictionSystem::new`]).
pub fn melan_node_bound(p0: f64, q1: f64, p1: f64, f: f64) -> Result<NodeBound, InputError> {
    for (name, x) in [("p0", p0), ("q1", q1), ("p1", p1), ("friction", f)] {
        if !x.is_finite() {
            return Err(InputError::invalid(name, format!("must be finite, got {x}")));
        }
    }
    if f < 0.0 {
        return Err(InputError::invalid("friction", format!("must be ≥ 0, got {f}")));
    }
    Ok(node_bound(p0, q1, p1, f))
}

fn node_bound(p0: f64, q1: f64, p1: f64, f: f64) -> NodeBound {
    if p0 < 0.0 {
        return NodeBound::NoSafeState;
    }
    if f > 0.0 {
        let beta = q1.abs().max(f * p1.abs());
        if beta == 0.0 {
            return NodeBound::Unbounded;
        }
        NodeBound::Bounded {
            lambda: f * p0 / beta,
            separation: f * p1.abs() >= q1.abs() || p0 == 0.0,
        }
    } else if q1 != 0.0 {
        NodeBound::Bounded {
            lambda: 0.0,
            separation: p0 == 0.0,
        }
    } else if p1 != 0.0 {
        NodeBound::Bounded {
            lambda: p0 / p1.abs(),
            separation: true,
        }
    } else {
        NodeBound::Unbounded
    }
}

/// `lambda_uncoupled = min_j λ_u,j` ([`melan_node_bound`] with each node's own loads).
pub fn lambda_uncoupled(sys: &FrictionSystem) -> UncoupledBound {
    let n = sys.n();
    let mut best: Option<(f64, usize, bool)> = None;
    for j in 0..n {
        match node_bound(
            sys.mean_load[n + j],
            sys.amplitude[j],
            sys.amplitude[n + j],
            sys.friction[j],
        ) {
            NodeBound::NoSafeState => {
                return UncoupledBound {
                    lambda: None,
                    node: Some(j),
                    status: ShakedownStatus::NoSafeState,
                    separation_node: None,
                };
            }
            NodeBound::Bounded { lambda, separation } => {
                if best.is_none_or(|(b, _, _)| lambda < b) {
                    best = Some((lambda, j, separation));
                }
            }
            NodeBound::Unbounded => {}
        }
    }
    match best {
        Some((l, j, sep)) => UncoupledBound {
            lambda: Some(l),
            node: Some(j),
            status: if sep {
                ShakedownStatus::SeparationLimited
            } else {
                ShakedownStatus::Ok
            },
            separation_node: sep.then_some(j),
        },
        None => UncoupledBound {
            lambda: None,
            node: None,
            status: ShakedownStatus::Unbounded,
            separation_node: None,
        },
    }
}

/// The safe region `S(λ)` at the given load coordinates: for each `g` in `g_values` and
/// each node the forward and backward friction rows, plus `P ≥ 0` rows for frictionless
/// nodes (implied otherwise). With `g_values = [−1, 1]` these are the 4N rows; for
/// `λ ≥ 0` half of them are dominated (module docs).
pub fn admissible_slip_polytope(
    sys: &FrictionSystem,
    lambda: f64,
    g_values: &[f64],
) -> Result<SlipPolytope, InputError> {
    check_lambda(lambda)?;
    if g_values.is_empty() || g_values.iter().any(|g| !g.is_finite()) {
        return Err(InputError::invalid(
            "g_values",
            "must be a non-empty list of finite load coordinates",
        ));
    }
    let n = sys.n();
    let ks = &sys.stiffness;
    let mut rows = Vec::new();
    let mut gmat: Vec<f64> = Vec::new();
    let mut h = Vec::new();
    for &g in g_values {
        for j in 0..n {
            let f = sys.friction[j];
            let (q0, p0) = (sys.mean_load[j], sys.mean_load[n + j]);
            let (q1, p1) = (sys.amplitude[j], sys.amplitude[n + j]);
            let (q, p) = (q0 + lambda * g * q1, p0 + lambda * g * p1);
            for (s, kind) in [(1.0, RowKind::Forward), (-1.0, RowKind::Backward)] {
                gmat.extend((0..n).map(|i| s * ks[(j, i)] - f * ks[(n + j, i)]));
                h.push(-(s * q - f * p));
                rows.push(PolytopeRow { node: j, g, kind });
            }
            if f == 0.0 {
                gmat.extend((0..n).map(|i| -ks[(n + j, i)]));
                h.push(p);
                rows.push(PolytopeRow {
                    node: j,
                    g,
                    kind: RowKind::Contact,
                });
            }
        }
    }
    Ok(SlipPolytope {
        g: DMatrix::from_row_slice(rows.len(), n, &gmat),
        h: DVector::from_vec(h),
        rows,
    })
}

/// A central safe slip at `λ` (the Chebyshev centre of `S(λ)`), `None` if `S(λ)` is
/// empty (or the LP failed / the region is unbounded; see [`chebyshev_slip`]).
pub fn safe_slip(sys: &FrictionSystem, lambda: f64) -> Result<Option<Vec<f64>>, InputError> {
    Ok(chebyshev_slip(sys, lambda, LpMethod::Simplex)?.slip)
}

/// The Chebyshev centre of `S(λ)`: `max r` s.t. `G_r v + ‖G_r‖ r ≤ h_r`, `r ≥ 0`
/// (compressed rows). `radius = 0` at `λ = λ2`.
pub fn chebyshev_slip(
    sys: &FrictionSystem,
    lambda: f64,
    method: LpMethod,
) -> Result<ChebyshevSlip, InputError> {
    check_lambda(lambda)?;
    let model = Model::new(sys);
    let data = LpData::build(&model, Column::Chebyshev(lambda));
    let ops = CouplingOps::new(&model);
    let n = model.n;
    // Source of the crash: the node with the smallest uncoupled radius.
    let mut src: Vec<(f64, usize)> = (0..n)
        .map(|j| {
            let w = model.hp[j] + model.hm[j] - lambda * (model.cp[j] + model.cm[j]);
            (w / (data.raw_e[j] + data.raw_e[n + j]).max(1e-300), j)
        })
        .collect();
    src.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let sources: Vec<usize> = src.iter().take(3).map(|x| x.1).collect();
    let spec = LpSpec::lambda2();
    let res = solve_lp(&model, &data, ops.as_ref(), &spec, &sources, method, 0);
    let mut out = ChebyshevSlip {
        slip: None,
        radius: 0.0,
        status: ShakedownStatus::SolverFailed,
        certificate: res.certificate.clone(),
    };
    match res.status {
        LpStatus::Optimal => {
            out.radius = res.x[n] * model.fs / model.ks;
            out.slip = Some(model.unscale_v(&res.x));
            out.status = ShakedownStatus::Ok;
        }
        LpStatus::Infeasible => out.status = ShakedownStatus::NoSafeState,
        LpStatus::Unbounded => out.status = ShakedownStatus::Unbounded,
        _ => {}
    }
    Ok(out)
}

/// λ2 alone (with its safe slip), by `method`.
pub fn lambda2_bound(sys: &FrictionSystem, method: LpMethod) -> Lambda2Bound {
    let ctx = Ctx::new(sys);
    ctx.lambda2(method, 0)
}

/// `λ1^(j)` of one node (its own LP, no pruning).
pub fn node_lambda1(sys: &FrictionSystem, node: usize, method: LpMethod) -> Result<NodeLambda1, InputError> {
    if node >= sys.n() {
        return Err(InputError::invalid(
            "node",
            format!("must be < N = {}, got {node}", sys.n()),
        ));
    }
    let ctx = Ctx::new(sys);
    Ok(ctx.node_lambda1(node, method, 0))
}

/// All three bounds.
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
    let l1_status = l1.as_ref().map_or(ShakedownStatus::NotComputed, |l| l.status);
    let status = [l1_status, l2.status, unc.status]
        .into_iter()
        .max_by_key(|s| s.severity())
        .unwrap_or(ShakedownStatus::Ok);
    let separation_node = l2
        .separation_node
        .or(l1.as_ref().and_then(|l| l.separation_node))
        .or(unc.separation_node);
    ShakedownBounds {
        lambda1: l1.as_ref().and_then(|l| l.lambda1),
        lambda1_node: l1.as_ref().and_then(|l| l.node),
        lambda1_status: l1_status,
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

/// A-priori bounds from the enclosure `|v − v_ref| ≤ R` of `S(0)` with `v_ref = 0`
/// (`None` if the enclosure's M-matrix `diag(A) − |A − diag A| − F|D|` is not strictly
/// diagonally dominant). Derivation: for `v ∈ S(λ)`, `λ ≥ 0`, `z = v − v_ref`, the two rows
/// of node `i` give `|(A z)_i| ≤ S_i + f_i |(D z)_i|` with `S_i` the larger slack of `v_ref`
/// at `λ = 0`, hence `(diag A − |Ã| − F|D|) |z| ≤ S` and `|z| ≤ R` by Jacobi iteration from
/// above (every iterate is a valid bound). Then, from the node's width
/// `2(f P0_j − λ β_j + f (D v)_j)`: `λ2 ≤ min_j f_j (P0_j + (D v_ref)_j + Σ_l |D_jl| R_l)/β_j`
/// and `λ1^(j) ≥ f_j (P0_j + (D v_ref)_j − Σ_l |D_jl| R_l)/β_j`.
pub fn a_priori_bounds(sys: &FrictionSystem) -> Option<AprioriBounds> {
    let model = Model::new(sys);
    enclosure_bounds(&model, &vec![0.0; model.n])
}

fn check_lambda(lambda: f64) -> Result<(), InputError> {
    if lambda.is_finite() && lambda >= 0.0 {
        Ok(())
    } else {
        Err(InputError::invalid(
            "lambda",
            format!("load factor must satisfy 0 ≤ lambda < inf, got {lambda}"),
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Model: per-node data of the compressed rows
// ---------------------------------------------------------------------------------------

/// Tolerances. Rows are normalised to unit length in scaled units (slip `v̂ = v k/F`,
/// forces / F), so slacks are distances relative to the force scale.
const PRIMAL_TOL: f64 = 1e-9;
/// Relative tolerance on multipliers.
const DUAL_TOL: f64 = 1e-11;
/// Relative pivot tolerance of the ratio test.
const PIVOT_TOL: f64 = 1e-9;
/// Residuals above this are not accepted as an answer.
const CERT_TOL: f64 = 1e-8;
/// Smallest N for which λ2 starts from the multi-source crash (of a reduced LP).
const MULTI_SOURCE_MIN: usize = 300;
/// Smallest N for which λ2 first tries the interior-point crash ([`ipm`]).
const IPM_MIN: usize = 100;
/// Product-form updates between refactorisations of the basis.
const REFACTOR_EVERY: usize = 256;
/// Artificial box `|x_i| ≤ BOX` (scaled units) of the fallback start.
const BOX: f64 = 1e5;
/// Relative tolerance for "tight" rows and `P = 0` when reporting (exact vertices).
const TIGHT_TOL: f64 = 1e-9;
/// The same for interior-point answers that could not be polished.
const TIGHT_TOL_IPM: f64 = 1e-6;

struct Model {
    n: usize,
    ks: f64,
    fs: f64,
    /// `A` (symmetric), `D` and `Dᵀ`, unscaled.
    a: DMatrix<f64>,
    d: DMatrix<f64>,
    dt: DMatrix<f64>,
    f: Vec<f64>,
    q0: Vec<f64>,
    p0: Vec<f64>,
    q1: Vec<f64>,
    p1: Vec<f64>,
    cp: Vec<f64>,
    cm: Vec<f64>,
    hp: Vec<f64>,
    hm: Vec<f64>,
    /// Frictionless nodes (they get a contact row).
    prow: Vec<usize>,
}

impl Model {
    fn new(sys: &FrictionSystem) -> Model {
        let n = sys.n();
        let ks_mat = &sys.stiffness;
        let a = ks_mat.view((0, 0), (n, n)).into_owned();
        let d = ks_mat.view((n, 0), (n, n)).into_owned();
        let dt = d.transpose();
        let f = sys.friction.clone();
        let q0: Vec<f64> = (0..n).map(|j| sys.mean_load[j]).collect();
        let p0: Vec<f64> = (0..n).map(|j| sys.mean_load[n + j]).collect();
        let q1: Vec<f64> = (0..n).map(|j| sys.amplitude[j]).collect();
        let p1: Vec<f64> = (0..n).map(|j| sys.amplitude[n + j]).collect();
        let cp = (0..n).map(|j| (q1[j] - f[j] * p1[j]).abs()).collect();
        let cm = (0..n).map(|j| (q1[j] + f[j] * p1[j]).abs()).collect();
        let hp = (0..n).map(|j| f[j] * p0[j] - q0[j]).collect();
        let hm = (0..n).map(|j| f[j] * p0[j] + q0[j]).collect();
        let prow = (0..n).filter(|&j| f[j] == 0.0).collect();
        Model {
            n,
            ks: sys.k_scale(),
            fs: sys.force_scale(1.0),
            a,
            d,
            dt,
            f,
            q0,
            p0,
            q1,
            p1,
            cp,
            cm,
            hp,
            hm,
            prow,
        }
    }

    /// The model of the nodes `idx` alone: the other nodes keep zero slip and lose their
    /// rows (principal submatrices of `A` and `D`, the same scales).
    fn subset(&self, idx: &[usize]) -> Model {
        let pick = |x: &[f64]| -> Vec<f64> { idx.iter().map(|&i| x[i]).collect() };
        let sub = |m: &DMatrix<f64>| DMatrix::from_fn(idx.len(), idx.len(), |i, l| m[(idx[i], idx[l])]);
        let f = pick(&self.f);
        Model {
            n: idx.len(),
            ks: self.ks,
            fs: self.fs,
            a: sub(&self.a),
            d: sub(&self.d),
            dt: sub(&self.dt),
            prow: (0..idx.len()).filter(|&j| f[j] == 0.0).collect(),
            f,
            q0: pick(&self.q0),
            p0: pick(&self.p0),
            q1: pick(&self.q1),
            p1: pick(&self.p1),
            cp: pick(&self.cp),
            cm: pick(&self.cm),
            hp: pick(&self.hp),
            hm: pick(&self.hm),
        }
    }

    /// Rows: `[(+,0..N), (−,0..N), contact rows of frictionless nodes, λ ≥ 0]`.
    fn rows(&self) -> usize {
        2 * self.n + self.prow.len() + 1
    }

    fn tau_row(&self) -> usize {
        self.rows() - 1
    }

    /// Unscaled row `r`: v-coefficients into `out`, returns `(c_r, h_r)`.
    fn row_unscaled(&self, r: usize, out: &mut [f64]) -> (f64, f64) {
        let n = self.n;
        if r < 2 * n {
            let (j, s) = if r < n { (r, 1.0) } else { (r - n, -1.0) };
            let f = self.f[j];
            for i in 0..n {
                out[i] = s * self.a[(i, j)] - f * self.dt[(i, j)];
            }
            if s > 0.0 {
                (self.cp[j], self.hp[j])
            } else {
                (self.cm[j], self.hm[j])
            }
        } else if r < 2 * n + self.prow.len() {
            let j = self.prow[r - 2 * n];
            for i in 0..n {
                out[i] = -self.dt[(i, j)];
            }
            (self.p1[j].abs(), self.p0[j])
        } else {
            out.iter_mut().for_each(|x| *x = 0.0);
            (0.0, 0.0)
        }
    }

    fn unscale_v(&self, x: &[f64]) -> Vec<f64> {
        x[..self.n].iter().map(|v| v * self.fs / self.ks).collect()
    }

    /// Forces `(Q, P)` at slip `v`, `λ`, `g`.
    fn forces(&self, v: &[f64], lambda: f64, g: f64) -> (Vec<f64>, Vec<f64>) {
        let vv = DVector::from_column_slice(v);
        let av = &self.a * &vv;
        let dv = &self.d * &vv;
        let q = (0..self.n)
            .map(|j| self.q0[j] + lambda * g * self.q1[j] + av[j])
            .collect();
        let p = (0..self.n)
            .map(|j| self.p0[j] + lambda * g * self.p1[j] + dv[j])
            .collect();
        (q, p)
    }

    /// First node with `P ≤ tol·F` at `g = ±1`, if any (the smallest `P` wins).
    fn separation_node(&self, v: &[f64], lambda: f64, tol: f64) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for g in [-1.0, 1.0] {
            let (_, p) = self.forces(v, lambda, g);
            for (j, &pj) in p.iter().enumerate() {
                if pj <= tol * self.fs && best.is_none_or(|(b, _)| pj < b) {
                    best = Some((pj, j));
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// Which column multiplies the scalar variable.
#[derive(Clone, Copy)]
enum Column {
    /// `τ = λ`, column `c` (λ2, λ1).
    Amplitude,
    /// `τ = r` (ball radius) at fixed `λ`: column `‖row‖`, rhs `h − c λ`.
    Chebyshev(f64),
}

/// Dense row-major LP rows `W x ≤ h` over `x = (v̂, τ)`, rows normalised to unit length.
struct LpData {
    w: Vec<f64>,
    h: Vec<f64>,
    /// Scaled τ-coefficients before normalisation (used for crash sources).
    raw_e: Vec<f64>,
    /// The normalisation of each row (its length in scaled units).
    norm: Vec<f64>,
    m: usize,
    nc: usize,
}

impl LpData {
    fn build(model: &Model, col: Column) -> LpData {
        let n = model.n;
        let nc = n + 1;
        let m = model.rows();
        let mut w = vec![0.0; m * nc];
        let mut meta = vec![(0.0, 0.0, 0.0); m];
        w.par_chunks_mut(nc)
            .zip(meta.par_iter_mut())
            .enumerate()
            .for_each(|(r, (row, meta))| {
                let (c, h) = model.row_unscaled(r, &mut row[..n]);
                for x in row[..n].iter_mut() {
                    *x /= model.ks;
                }
                let vnorm = row[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
                let (e, rhs) = if r == model.tau_row() {
                    (-1.0, 0.0)
                } else {
                    match col {
                        Column::Amplitude => (c / model.fs, h / model.fs),
                        Column::Chebyshev(lambda) => (vnorm, (h - c * lambda) / model.fs),
                    }
                };
                row[n] = e;
                let norm = (vnorm * vnorm + e * e).sqrt();
                let norm = if norm > 0.0 { norm } else { 1.0 };
                for x in row.iter_mut() {
                    *x /= norm;
                }
                *meta = (rhs / norm, norm, e);
            });
        LpData {
            w,
            h: meta.iter().map(|m| m.0).collect(),
            raw_e: meta.iter().map(|m| m.2).collect(),
            norm: meta.iter().map(|m| m.1).collect(),
            m,
            nc,
        }
    }
}

impl LpData {
    /// A copy with one more row (normalised), inserted before the last (λ ≥ 0) row's
    /// end: rows keep their indices, the new row is `m`.
    fn with_row(&self, (row, rhs, norm): (Vec<f64>, f64, f64)) -> LpData {
        let mut w = self.w.clone();
        w.extend_from_slice(&row);
        let mut h = self.h.clone();
        h.push(rhs);
        let mut raw_e = self.raw_e.clone();
        raw_e.push(row[self.nc - 1] * norm);
        let mut norms = self.norm.clone();
        norms.push(norm);
        LpData {
            w,
            h,
            raw_e,
            norm: norms,
            m: self.m + 1,
            nc: self.nc,
        }
    }
}

/// The reversed width row of node `j` in scaled, normalised form:
/// `2 f_j D_j·v / k − 2 β_j λ / F ≤ −2 f_j P0_j / F` (both rows tight ⇔ equality).
fn width_row(model: &Model, j: usize) -> (Vec<f64>, f64, f64) {
    let n = model.n;
    let f = model.f[j];
    let mut row: Vec<f64> = (0..n).map(|i| 2.0 * f * model.dt[(i, j)] / model.ks).collect();
    row.push(-(model.cp[j] + model.cm[j]) / model.fs);
    let rhs = -(model.hp[j] + model.hm[j]) / model.fs;
    let norm = dot(&row, &row).sqrt();
    let norm = if norm > 0.0 { norm } else { 1.0 };
    (row.iter().map(|x| x / norm).collect(), rhs / norm, norm)
}

// ---------------------------------------------------------------------------------------
// Dense LU with partial pivoting (row-major), solves with B and Bᵀ, product-form updates
// ---------------------------------------------------------------------------------------

/// Dot product with eight independent accumulators (a plain `zip().sum()` is bound by
/// the latency of one floating-point add chain).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0_f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (acc[0] + acc[4]) + (acc[1] + acc[5]) + (acc[2] + acc[6]) + (acc[3] + acc[7]) + tail
}

struct DenseLu {
    n: usize,
    a: Vec<f64>,
    perm: Vec<usize>,
}

impl DenseLu {
    /// `P B = L U`; `None` if a pivot falls below `1e-13 max|B|` (singular). Blocked
    /// partial-pivoting LU of faer, in place in the row-major array (unit `L` strictly
    /// below the diagonal, `U` on and above it).
    fn factor(mut a: Vec<f64>, n: usize) -> Option<DenseLu> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
        let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if !(scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let par = faer::Par::Seq;
        let mut perm = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let mut buf = MemBuffer::new(lu_in_place_scratch::<usize, f64>(n, n, par, Default::default()));
        let mat = faer::MatMut::from_row_major_slice_mut(&mut a, n, n);
        let _ = lu_in_place(
            mat,
            &mut perm,
            &mut perm_inv,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        if !(0..n).all(|k| a[k * n + k].abs() > 1e-13 * scale) {
            return None;
        }
        Some(DenseLu { n, a, perm })
    }

    /// `B x = b` in place.
    fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        let mut x: Vec<f64> = (0..n).map(|k| b[self.perm[k]]).collect();
        for k in 0..n {
            let s = dot(&a[k * n..k * n + k], &x[..k]);
            x[k] -= s;
        }
        for k in (0..n).rev() {
            let s = dot(&a[k * n + k + 1..(k + 1) * n], &x[k + 1..]);
            x[k] = (x[k] - s) / a[k * n + k];
        }
        b.copy_from_slice(&x);
    }

    /// `Bᵀ z = b` in place (`Bᵀ = Uᵀ Lᵀ P`).
    fn solve_t(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        let mut w = b.to_vec();
        for k in 0..n {
            w[k] /= a[k * n + k];
            let wk = w[k];
            if wk != 0.0 {
                for (wj, &u) in w[k + 1..].iter_mut().zip(&a[k * n + k + 1..(k + 1) * n]) {
                    *wj -= u * wk;
                }
            }
        }
        for k in (0..n).rev() {
            let qk = w[k];
            if qk != 0.0 {
                let (head, _) = w.split_at_mut(k);
                for (wj, &l) in head.iter_mut().zip(&a[k * n..k * n + k]) {
                    *wj -= l * qk;
                }
            }
        }
        for k in 0..n {
            b[self.perm[k]] = w[k];
        }
    }

    /// `Bᵀ z = b` for [`LANES`] right-hand sides at once (`b[i]` holds entry `i` of each):
    /// one pass over the factors instead of one per right-hand side.
    fn solve_t_lanes(&self, b: &mut [[f64; LANES]]) {
        let n = self.n;
        let a = &self.a;
        let mut w = b.to_vec();
        for k in 0..n {
            let piv = a[k * n + k];
            w[k].iter_mut().for_each(|x| *x /= piv);
            let wk = w[k];
            for (wj, &u) in w[k + 1..].iter_mut().zip(&a[k * n + k + 1..(k + 1) * n]) {
                for r in 0..LANES {
                    wj[r] -= u * wk[r];
                }
            }
        }
        for k in (0..n).rev() {
            let qk = w[k];
            for (wj, &l) in w[..k].iter_mut().zip(&a[k * n..k * n + k]) {
                for r in 0..LANES {
                    wj[r] -= l * qk[r];
                }
            }
        }
        for k in 0..n {
            b[self.perm[k]] = w[k];
        }
    }
}

/// Right-hand sides of one batched transposed solve ([`DenseLu::solve_t_lanes`]).
const LANES: usize = 4;

/// `z ← E⁻ᵀ z` for the eta factor `E = I + e_p (α − e_p)ᵀ`.
fn eta_solve_t(p: usize, al: &[f64], b: &mut [f64]) {
    let zp = b[p] / al[p];
    for (i, (bi, a)) in b.iter_mut().zip(al).enumerate() {
        if i != p {
            *bi -= a * zp;
        }
    }
    b[p] = zp;
}

/// The basis matrix `B_k = E_k ⋯ E_1 B_0` with `E = I + e_p (α − e_p)ᵀ` (row `p` of the
/// basis replaced by the row `Σ_i α_i B_i`).
struct Factor {
    lu: DenseLu,
    etas: Vec<(usize, Vec<f64>)>,
}

impl Factor {
    fn new(lp: &Lp, basis: &[usize]) -> Option<Factor> {
        let n = lp.data.nc;
        let mut b = vec![0.0; n * n];
        for (i, &r) in basis.iter().enumerate() {
            lp.row(r, &mut b[i * n..(i + 1) * n]);
        }
        Some(Factor {
            lu: DenseLu::factor(b, n)?,
            etas: Vec::new(),
        })
    }

    /// `B x = b` in place.
    fn solve(&self, b: &mut [f64]) {
        for (p, al) in self.etas.iter().rev() {
            let d = dot(al, b);
            b[*p] -= (d - b[*p]) / al[*p];
        }
        self.lu.solve(b);
    }

    /// `Bᵀ z = b` in place.
    fn solve_t(&self, b: &mut [f64]) {
        self.lu.solve_t(b);
        for (p, al) in &self.etas {
            eta_solve_t(*p, al, b);
        }
    }

    /// `Bᵀ z_k = b_k` for up to [`LANES`] right-hand sides in one pass over `B₀`'s
    /// factors; returns the solutions in order.
    fn solve_t_many(&self, rhs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = self.lu.n;
        let mut b = vec![[0.0; LANES]; n];
        for (r, v) in rhs.iter().enumerate() {
            for i in 0..n {
                b[i][r] = v[i];
            }
        }
        self.lu.solve_t_lanes(&mut b);
        for (p, al) in &self.etas {
            let zp: [f64; LANES] = std::array::from_fn(|r| b[*p][r] / al[*p]);
            for (bi, a) in b.iter_mut().zip(al) {
                for r in 0..LANES {
                    bi[r] -= a * zp[r];
                }
            }
            b[*p] = zp;
        }
        (0..rhs.len()).map(|r| b.iter().map(|l| l[r]).collect()).collect()
    }
}

/// Transposed solves `B⁻ᵀ W_b` of opposite rows for the long-step ratio test, computed
/// [`LANES`] at a time for the rows most likely to be flipped next; each entry records
/// how many eta factors it has seen, the later ones are applied when it is taken.
/// Cleared when the basis is refactorised.
#[derive(Default)]
struct FlipCache {
    entries: Vec<(usize, Vec<f64>, usize)>,
}

impl FlipCache {
    /// `B⁻ᵀ W_b` for the current basis: from the cache, else solved together with up to
    /// `LANES − 1` rows of `more` not yet cached (further candidates, most likely first).
    fn get(&mut self, lp: &Lp, fac: &Factor, b: usize, more: impl Iterator<Item = usize>) -> Vec<f64> {
        if let Some(k) = self.entries.iter().position(|e| e.0 == b) {
            let (_, mut v, seen) = self.entries.swap_remove(k);
            for (p, al) in &fac.etas[seen..] {
                eta_solve_t(*p, al, &mut v);
            }
            return v;
        }
        if self.entries.len() > 4 * LANES {
            self.entries.clear();
        }
        let n = lp.data.nc;
        let mut rows = vec![b];
        for r in more {
            if rows.len() == LANES {
                break;
            }
            if !rows.contains(&r) && self.entries.iter().all(|e| e.0 != r) {
                rows.push(r);
            }
        }
        let rhs: Vec<Vec<f64>> = rows
            .iter()
            .map(|&r| {
                let mut v = vec![0.0; n];
                lp.row(r, &mut v);
                v
            })
            .collect();
        let mut sol = fac.solve_t_many(&rhs).into_iter();
        let first = sol.next().expect("one right-hand side");
        let seen = fac.etas.len();
        self.entries
            .extend(rows[1..].iter().zip(sol).map(|(&r, v)| (r, v, seen)));
        first
    }
}

// ---------------------------------------------------------------------------------------
// Dual simplex on `max goal·τ s.t. W x ≤ h` (x free), equality rows allowed
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LpStatus {
    Optimal,
    Infeasible,
    Unbounded,
    IterationLimit,
    Singular,
    NotDualFeasible,
    Failed,
}

/// What to optimise: `goal = +1` maximises τ, `−1` minimises it; `free` rows are
/// equalities.
struct LpSpec {
    goal: f64,
    free: Vec<usize>,
}

impl LpSpec {
    /// λ2: maximise τ = λ, no equalities.
    fn lambda2() -> LpSpec {
        LpSpec {
            goal: 1.0,
            free: vec![],
        }
    }
}

struct Lp<'a> {
    data: &'a LpData,
    spec: &'a LpSpec,
    boxed: bool,
}

impl Lp<'_> {
    fn rows(&self) -> usize {
        self.data.m + if self.boxed { 2 * self.data.nc } else { 0 }
    }
    fn is_free(&self, r: usize) -> bool {
        self.spec.free.contains(&r)
    }
    /// The other friction row of the same node, if `r` is a node row.
    fn opposite(&self, r: usize) -> Option<usize> {
        let n = self.data.nc - 1;
        if r < n {
            Some(r + n)
        } else if r < 2 * n {
            Some(r - n)
        } else {
            None
        }
    }
    fn is_box(&self, r: usize) -> bool {
        r >= self.data.m
    }
    fn rhs(&self, r: usize) -> f64 {
        if r < self.data.m { self.data.h[r] } else { BOX }
    }
    fn row(&self, r: usize, out: &mut [f64]) {
        let nc = self.data.nc;
        if r < self.data.m {
            out.copy_from_slice(&self.data.w[r * nc..(r + 1) * nc]);
        } else {
            out.iter_mut().for_each(|x| *x = 0.0);
            let k = r - self.data.m;
            out[k / 2] = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        }
    }
    /// `out = W d` for all rows.
    fn products(&self, d: &[f64], out: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (dense, boxes) = out.split_at_mut(m);
        dense.par_chunks_mut(256).enumerate().for_each(|(c, chunk)| {
            for (k, o) in chunk.iter_mut().enumerate() {
                let r = c * 256 + k;
                *o = dot(&self.data.w[r * nc..(r + 1) * nc], d);
            }
        });
        for (k, o) in boxes.iter_mut().enumerate() {
            *o = if k.is_multiple_of(2) { d[k / 2] } else { -d[k / 2] };
        }
    }

    /// `out_a = W a`, `out_b = W b` in one pass over `W`.
    fn products2(&self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (da, ba) = out_a.split_at_mut(m);
        let (db, bb) = out_b.split_at_mut(m);
        da.par_chunks_mut(256)
            .zip(db.par_chunks_mut(256))
            .enumerate()
            .for_each(|(c, (ca, cb))| {
                for (k, (oa, ob)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
                    let r = c * 256 + k;
                    let row = &self.data.w[r * nc..(r + 1) * nc];
                    *oa = dot(row, a);
                    *ob = dot(row, b);
                }
            });
        for (k, (oa, ob)) in ba.iter_mut().zip(bb.iter_mut()).enumerate() {
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            *oa = sign * a[k / 2];
            *ob = sign * b[k / 2];
        }
    }

    /// `s = h − W x` for all rows.
    fn slacks(&self, x: &[f64], s: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (dense, boxes) = s.split_at_mut(m);
        dense.par_chunks_mut(256).enumerate().for_each(|(c, chunk)| {
            for (k, sr) in chunk.iter_mut().enumerate() {
                let r = c * 256 + k;
                let row = &self.data.w[r * nc..(r + 1) * nc];
                *sr = self.data.h[r] - dot(row, x);
            }
        });
        for (k, sr) in boxes.iter_mut().enumerate() {
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            *sr = BOX - sign * x[k / 2];
        }
    }
}

struct LpRun {
    status: LpStatus,
    x: Vec<f64>,
    /// The final basis and its multipliers `y_B` (empty unless `finish` was reached).
    basis: Vec<usize>,
    y: Vec<f64>,
    pivots: usize,
    flips: usize,
    primal_residual: f64,
    dual_residual: f64,
}

impl LpRun {
    fn fail(status: LpStatus, pivots: usize) -> LpRun {
        LpRun {
            status,
            x: vec![],
            basis: vec![],
            y: vec![],
            pivots,
            flips: 0,
            primal_residual: f64::INFINITY,
            dual_residual: f64::INFINITY,
        }
    }
}

/// Primal simplex on the dual `min hᵀy, Wᵀy = g, y ≥ 0` (free rows: `y` unrestricted),
/// i.e. a dual simplex on `max gᵀx, W x ≤ h`: the basis keeps `y_B = B⁻ᵀ g ≥ 0`, a
/// violated row (negative reduced cost = slack) enters, the ratio test on `y` picks the
/// leaving row. Devex pricing (Forrest–Goldfarb reference weights); its pivot-row entries
/// `(W d)_j`, `d = B⁻¹ e_p`, are the same product that updates the slacks.
///
/// A start that is not dual feasible fails (`NotDualFeasible`) unless `repairs > 0`: then
/// up to `repairs` rounds move every one-tight node with a negative multiplier to its
/// opposite row before the first pivot (a node with both rows and a negative multiplier
/// still fails).
fn dual_simplex(lp: &Lp, mut basis: Vec<usize>, max_pivots: usize, mut repairs: usize) -> LpRun {
    let n = lp.data.nc;
    let rows = lp.rows();
    let mut in_basis = vec![false; rows];
    for &r in &basis {
        in_basis[r] = true;
    }
    let Some(mut fac) = Factor::new(lp, &basis) else {
        return LpRun::fail(LpStatus::Singular, 0);
    };
    let mut g = vec![0.0; n];
    g[n - 1] = lp.spec.goal;
    let mut x = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut s = vec![0.0; rows];
    let mut wd = vec![0.0; rows];
    let mut wz = vec![0.0; rows];
    let mut weight = vec![1.0; rows];
    let mut rowbuf = vec![0.0; n];
    let mut pivots = 0;
    let mut flips = 0usize;
    let mut degenerate_run = 0usize;
    let mut fresh = true;
    let mut cache = FlipCache::default();
    // Basis changes since x, y, s were last derived from the factorisation directly.
    let mut since_fresh = 0usize;
    loop {
        if fresh {
            since_fresh = 0;
            for (i, &r) in basis.iter().enumerate() {
                x[i] = lp.rhs(r);
            }
            fac.solve(&mut x);
            y.copy_from_slice(&g);
            fac.solve_t(&mut y);
            lp.slacks(&x, &mut s);
            fresh = false;
        }
        let ymax = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let dtol = DUAL_TOL * ymax.max(f64::MIN_POSITIVE);
        if pivots == 0
            && basis
                .iter()
                .zip(&y)
                .any(|(&r, &yi)| !lp.is_free(r) && yi < -1e3 * dtol)
        {
            if repairs == 0 {
                return LpRun::fail(LpStatus::NotDualFeasible, 0);
            }
            // Sign repair: a one-tight node with a negative multiplier moves to its
            // opposite face (its u has the other sign), then y is re-derived.
            repairs -= 1;
            let neg: Vec<usize> = (0..n)
                .filter(|&i| !lp.is_free(basis[i]) && y[i] < -1e3 * dtol)
                .collect();
            for i in neg {
                let Some(b) = lp.opposite(basis[i]).filter(|&b| !in_basis[b]) else {
                    return LpRun::fail(LpStatus::NotDualFeasible, 0);
                };
                lp.row(b, &mut rowbuf);
                let mut alpha_b = rowbuf.clone();
                fac.solve_t(&mut alpha_b);
                let amax = alpha_b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                if alpha_b[i].abs() <= PIVOT_TOL * amax.max(1.0) {
                    return LpRun::fail(LpStatus::NotDualFeasible, 0);
                }
                in_basis[basis[i]] = false;
                in_basis[b] = true;
                basis[i] = b;
                fac.etas.push((i, alpha_b));
                flips += 1;
            }
            if fac.etas.len() >= REFACTOR_EVERY {
                match Factor::new(lp, &basis) {
                    Some(f) => fac = f,
                    None => return LpRun::fail(LpStatus::Singular, 0),
                }
                cache.entries.clear();
            }
            fresh = true;
            continue;
        }
        // Pricing: a violated free row first, else max s_r²/w_r (Bland: first violated).
        let bland = degenerate_run > 50;
        let mut enter = lp
            .spec
            .free
            .iter()
            .copied()
            .find(|&r| !in_basis[r] && s[r].abs() > PRIMAL_TOL);
        if enter.is_none() {
            let mut best = 0.0;
            for r in 0..rows {
                if in_basis[r] || lp.is_free(r) || -s[r] <= PRIMAL_TOL {
                    continue;
                }
                if bland {
                    enter = Some(r);
                    break;
                }
                let score = s[r] * s[r] / weight[r];
                if score > best {
                    best = score;
                    enter = Some(r);
                }
            }
        }
        let Some(r) = enter else {
            if since_fresh > 0 {
                // Confirm optimality with x, y, s re-derived (no accumulated drift).
                fresh = true;
                continue;
            }
            let mut run = finish(lp, basis, pivots, fac);
            run.flips = flips;
            return run;
        };
        let o = if lp.is_free(r) && s[r] > 0.0 { -1.0 } else { 1.0 };
        lp.row(r, &mut rowbuf);
        let mut alpha: Vec<f64> = rowbuf.iter().map(|v| o * v).collect();
        fac.solve_t(&mut alpha);
        // Oriented violation of the entering row at the current vertex (< 0).
        let mut viol = o * s[r];
        let mut entering_mult = 0.0;
        let mut flipped = false;
        // Primal displacement of the flips so far, Δx = B⁻¹ z in the current basis.
        let mut z = vec![0.0; n];
        // Long-step ratio test: at the breakpoint of a one-node whose opposite row
        // represents with α_b[p] < 0, replacing the row by its opposite keeps the dual
        // path feasible (the node's u crosses zero) and raises the slope by
        // s_b α_p / |α_b[p]|; flip while the entering row stays violated.
        let p = loop {
            let amax = alpha.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let ptol = PIVOT_TOL * amax.max(1.0);
            let mut theta_max = f64::INFINITY;
            for i in 0..n {
                if !lp.is_free(basis[i]) && alpha[i] > ptol {
                    theta_max = theta_max.min((y[i].max(0.0) + dtol) / alpha[i]);
                }
            }
            if !theta_max.is_finite() {
                if since_fresh > 0 && !flipped {
                    break usize::MAX; // re-derive x, y, s and price again
                }
                // Dual ray: o W_r − Σ α_i W_{B_i} = 0 with α ≤ 0 and o s_r < 0 (Farkas).
                return LpRun::fail(LpStatus::Infeasible, pivots);
            }
            let mut p = usize::MAX;
            if bland {
                let tmin = (0..n)
                    .filter(|&i| !lp.is_free(basis[i]) && alpha[i] > ptol)
                    .map(|i| y[i].max(0.0) / alpha[i])
                    .fold(f64::INFINITY, f64::min);
                let mut best_row = usize::MAX;
                for i in 0..n {
                    if !lp.is_free(basis[i])
                        && alpha[i] > ptol
                        && y[i].max(0.0) / alpha[i] <= tmin + dtol / alpha[i]
                        && basis[i] < best_row
                    {
                        best_row = basis[i];
                        p = i;
                    }
                }
            } else {
                let mut best_a = 0.0;
                for i in 0..n {
                    if !lp.is_free(basis[i])
                        && alpha[i] > ptol
                        && y[i].max(0.0) / alpha[i] <= theta_max
                        && alpha[i] > best_a
                    {
                        best_a = alpha[i];
                        p = i;
                    }
                }
            }
            if p == usize::MAX {
                return LpRun::fail(LpStatus::Failed, pivots);
            }
            let a_row = basis[p];
            let Some(b_row) = lp.opposite(a_row).filter(|&b| !in_basis[b] && !lp.is_free(b)) else {
                break p;
            };
            if bland || lp.is_free(a_row) {
                break p;
            }
            // Further candidates: the next breakpoints' opposite rows.
            let mut next: Vec<(f64, usize)> = (0..n)
                .filter(|&i| i != p && !lp.is_free(basis[i]) && alpha[i] > ptol)
                .filter_map(|i| {
                    let b = lp
                        .opposite(basis[i])
                        .filter(|&b| !in_basis[b] && !lp.is_free(b))?;
                    Some((y[i].max(0.0) / alpha[i], b))
                })
                .collect();
            let k = next.len().min(LANES);
            if k > 0 && k < next.len() {
                next.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
            }
            next[..k].sort_by(|a, b| a.0.total_cmp(&b.0));
            let alpha_b = cache.get(lp, &fac, b_row, next[..k].iter().map(|c| c.1));
            // s_b at the current vertex x + B⁻¹ z: W_b B⁻¹ z = α_b · z.
            let sb = s[b_row] - dot(&alpha_b, &z);
            if !(alpha_b[p] < -ptol && sb >= 0.0) {
                break p;
            }
            let after = viol + sb * alpha[p] / (-alpha_b[p]);
            if after >= -PRIMAL_TOL {
                break p;
            }
            // Flip: advance the dual to the breakpoint, replace row a by its opposite.
            let th = y[p].max(0.0) / alpha[p];
            for i in 0..n {
                y[i] -= th * alpha[i];
            }
            y[p] = 0.0;
            entering_mult += th;
            // Primal: Δx += τ B⁻¹ e_p with τ = s_b/α_b[p]; then z ← E z for the new basis.
            z[p] += sb / alpha_b[p];
            let ez = dot(&alpha_b, &z);
            z[p] = ez;
            let ap = alpha[p] / alpha_b[p];
            for i in 0..n {
                if i != p {
                    alpha[i] -= alpha_b[i] * ap;
                }
            }
            alpha[p] = ap;
            in_basis[a_row] = false;
            in_basis[b_row] = true;
            basis[p] = b_row;
            weight[a_row] = 1.0;
            fac.etas.push((p, alpha_b));
            flips += 1;
            flipped = true;
            viol = after;
        };
        if p == usize::MAX {
            fresh = true;
            continue;
        }
        let theta = y[p].max(0.0) / alpha[p];
        if theta <= 1e-14 * (1.0 + ymax) {
            degenerate_run += 1;
        } else {
            degenerate_run = 0;
        }
        // Multipliers: y_B ← y_B − θ α (for the oriented row), entering gets o Θ.
        for i in 0..n {
            y[i] -= theta * alpha[i];
        }
        y[p] = o * (entering_mult + theta);
        // The basis stores W_r itself: its coefficients are o·α.
        for a in alpha.iter_mut() {
            *a *= o;
        }
        let apq = alpha[p];
        // Primal step: τ d (d = B⁻¹ e_p) making row r tight, plus the flips' B⁻¹ z
        // (two independent solves, one pass over W for both products).
        let tau = o * viol / apq;
        let mut d = vec![0.0; n];
        d[p] = 1.0;
        if flipped {
            rayon::join(|| fac.solve(&mut d), || fac.solve(&mut z));
            lp.products2(&d, &z, &mut wd, &mut wz);
            for (xi, (di, zi)) in x.iter_mut().zip(d.iter().zip(&z)) {
                *xi += tau * di + zi;
            }
            for (si, (wi, zi)) in s.iter_mut().zip(wd.iter().zip(&wz)) {
                *si -= tau * wi + zi;
            }
        } else {
            fac.solve(&mut d);
            lp.products(&d, &mut wd);
            for (xi, di) in x.iter_mut().zip(&d) {
                *xi += tau * di;
            }
            for (si, wi) in s.iter_mut().zip(&wd) {
                *si -= tau * wi;
            }
        }
        // Devex reference weights (pivot-row entries W d).
        let wq = weight[r];
        for j in 0..rows {
            if !in_basis[j] {
                let ratio = wd[j] / apq;
                weight[j] = weight[j].max(ratio * ratio * wq);
            }
        }
        let leaving = basis[p];
        weight[leaving] = (wq / (apq * apq)).max(1.0);
        in_basis[leaving] = false;
        basis[p] = r;
        in_basis[r] = true;
        s[r] = 0.0;
        fac.etas.push((p, alpha));
        pivots += 1;
        since_fresh += 1;
        if pivots + flips >= max_pivots {
            return LpRun::fail(LpStatus::IterationLimit, pivots);
        }
        if fac.etas.len() >= REFACTOR_EVERY {
            match Factor::new(lp, &basis) {
                Some(f) => fac = f,
                None => return LpRun::fail(LpStatus::Singular, pivots),
            }
            cache.entries.clear();
            fresh = true;
        }
    }
}

/// Vertex and multipliers of the final basis with two steps of iterative refinement each
/// (a fresh factorisation if many updates have accumulated), then both feasibilities
/// re-checked on all rows: the certificate does not depend on the factorisation.
fn finish(lp: &Lp, basis: Vec<usize>, pivots: usize, fac: Factor) -> LpRun {
    let n = lp.data.nc;
    let fac = if fac.etas.len() > REFACTOR_EVERY / 2 {
        match Factor::new(lp, &basis) {
            Some(f) => f,
            None => return LpRun::fail(LpStatus::Singular, pivots),
        }
    } else {
        fac
    };
    let mut bmat = vec![0.0; n * n];
    for (i, &r) in basis.iter().enumerate() {
        lp.row(r, &mut bmat[i * n..(i + 1) * n]);
    }
    let hb: Vec<f64> = basis.iter().map(|&r| lp.rhs(r)).collect();
    let mut x = hb.clone();
    fac.solve(&mut x);
    for _ in 0..2 {
        let mut res: Vec<f64> = (0..n)
            .map(|i| hb[i] - dot(&bmat[i * n..(i + 1) * n], &x))
            .collect();
        fac.solve(&mut res);
        for (xi, d) in x.iter_mut().zip(&res) {
            *xi += d;
        }
    }
    let mut g = vec![0.0; n];
    g[n - 1] = lp.spec.goal;
    let mut y = g.clone();
    fac.solve_t(&mut y);
    for _ in 0..2 {
        // Bᵀ y = g: residual g − Bᵀ y.
        let mut res = g.clone();
        for i in 0..n {
            let yi = y[i];
            for (rj, b) in res.iter_mut().zip(&bmat[i * n..(i + 1) * n]) {
                *rj -= b * yi;
            }
        }
        fac.solve_t(&mut res);
        for (yi, d) in y.iter_mut().zip(&res) {
            *yi += d;
        }
    }
    let mut s = vec![0.0; lp.rows()];
    lp.slacks(&x, &mut s);
    let mut in_basis = vec![false; lp.rows()];
    for &r in &basis {
        in_basis[r] = true;
    }
    let primal = (0..lp.rows())
        .map(|r| {
            if in_basis[r] || lp.is_free(r) {
                s[r].abs()
            } else {
                (-s[r]).max(0.0)
            }
        })
        .fold(0.0_f64, f64::max);
    let ymax = y
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let dual = basis
        .iter()
        .zip(&y)
        .filter(|(r, _)| !lp.is_free(**r))
        .map(|(_, yi)| (-yi).max(0.0) / ymax)
        .fold(0.0_f64, f64::max);
    let boxed_bind = basis
        .iter()
        .zip(&y)
        .any(|(&r, &yi)| lp.is_box(r) && yi > 1e-8 * ymax);
    let status = if boxed_bind {
        LpStatus::Unbounded
    } else if primal <= CERT_TOL && dual <= CERT_TOL {
        LpStatus::Optimal
    } else {
        LpStatus::Failed
    };
    LpRun {
        status,
        x,
        basis,
        y,
        pivots,
        flips: 0,
        primal_residual: primal,
        dual_residual: dual,
    }
}

// ---------------------------------------------------------------------------------------
// Crash basis: the fixed point t = ±e_s + |G t|, G = A⁻¹ Dᵀ F
// ---------------------------------------------------------------------------------------

struct CouplingOps {
    /// Cholesky factor of `A` (faer).
    llt: faer::linalg::solvers::Llt<f64>,
    /// `G = A⁻¹ Dᵀ F` formed explicitly (one O(N³) solve) when many applications follow.
    g: Option<faer::Mat<f64>>,
    /// The explicit `G` once formed ([`Self::explicit_g`]): λ2's interior point and the
    /// λ1 search share one solve.
    g_formed: std::sync::OnceLock<faer::Mat<f64>>,
}

impl CouplingOps {
    fn new(model: &Model) -> Option<CouplingOps> {
        let a = faer::Mat::<f64>::from_fn(model.n, model.n, |i, j| model.a[(i, j)]);
        Some(CouplingOps {
            llt: a.llt(faer::Side::Lower).ok()?,
            g: None,
            g_formed: std::sync::OnceLock::new(),
        })
    }

    /// `G = A⁻¹ Dᵀ F` explicitly (column-major), formed on first use.
    fn explicit_g(&self, model: &Model) -> &faer::Mat<f64> {
        use faer::linalg::solvers::Solve;
        self.g_formed.get_or_init(|| {
            let mut g = faer::Mat::<f64>::from_fn(model.n, model.n, |i, j| model.dt[(i, j)] * model.f[j]);
            self.llt.solve_in_place(g.as_mut());
            g
        })
    }

    /// Form `G` explicitly: worth it before hundreds of fixed points (the λ1 search).
    fn with_explicit_g(&self, model: &Model) -> CouplingOps {
        CouplingOps {
            llt: self.llt.clone(),
            g: Some(self.explicit_g(model).clone()),
            g_formed: std::sync::OnceLock::new(),
        }
    }

    /// `u = G t = A⁻¹ Dᵀ (F t)`.
    fn g_apply(&self, model: &Model, t: &[f64]) -> Vec<f64> {
        use faer::linalg::solvers::Solve;
        if let Some(g) = &self.g {
            let mut u = vec![0.0; model.n];
            // Row-wise dots of the column-major G would stride; accumulate columns instead.
            for (j, &tj) in t.iter().enumerate() {
                if tj != 0.0 {
                    for (ui, gij) in u.iter_mut().zip(g.col(j).iter()) {
                        *ui += gij * tj;
                    }
                }
            }
            return u;
        }
        let ft = DVector::from_iterator(model.n, t.iter().zip(&model.f).map(|(t, f)| t * f));
        let w = &model.dt * ft;
        let mut col = faer::Col::<f64>::from_fn(model.n, |i| w[i]);
        self.llt.solve_in_place(col.as_mut().as_mat_mut());
        col.iter().copied().collect()
    }

    /// Fixed point `t_s = ts`, `t_i = |(G t)_i|` (i ≠ s), iterated from `t0` (or `ts e_s`)
    /// until the change is below `tol` relative. Returns `(t, u = G t)`.
    fn fixed_point(
        &self,
        model: &Model,
        s: usize,
        ts: f64,
        tol: f64,
        t0: Option<Vec<f64>>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        self.fixed_point_steps(model, s, ts, tol, t0, 2000)
    }

    /// As [`Self::fixed_point`] but returning the iterate after at most `steps`
    /// iterations (converged or not; `None` only on divergence).
    fn fixed_point_steps(
        &self,
        model: &Model,
        s: usize,
        ts: f64,
        tol: f64,
        t0: Option<Vec<f64>>,
        steps: usize,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut pin = vec![None; model.n];
        pin[s] = Some(ts);
        let t0 = t0.unwrap_or_else(|| pin.iter().map(|p| p.unwrap_or(0.0)).collect());
        self.pinned_fixed_point(model, &pin, tol, t0, steps)
    }

    /// Fixed point `t_i = pin_i` where pinned, `t_i = |(G t)_i|` elsewhere, iterated from
    /// `t` for at most `steps` iterations (stopping criteria of [`Self::fixed_point`]).
    fn pinned_fixed_point(
        &self,
        model: &Model,
        pin: &[Option<f64>],
        tol: f64,
        mut t: Vec<f64>,
        steps: usize,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = model.n;
        let mut prev = f64::INFINITY;
        for it in 0..steps.min(2000) {
            if it + 1 == steps {
                let u = self.g_apply(model, &t);
                return Some((t, u));
            }
            let u = self.g_apply(model, &t);
            let (mut diff, mut big) = (0.0_f64, 0.0_f64);
            for i in 0..n {
                let ti = pin[i].unwrap_or(u[i].abs());
                diff = diff.max((ti - t[i]).abs());
                big = big.max(ti.abs());
                t[i] = ti;
            }
            if !big.is_finite() || big > 1e8 {
                return None;
            }
            if diff <= tol * big || (diff <= 1e-11 * big && diff >= 0.9 * prev) {
                let u = self.g_apply(model, &t);
                return Some((t, u));
            }
            prev = diff;
        }
        None
    }
}

/// The type-A basis: row `(sgn u_i, i)` for every node but the source, both rows there.
fn crash_basis(n: usize, s: usize, u: &[f64]) -> Vec<usize> {
    (0..n)
        .map(|i| if i == s || u[i] >= 0.0 { i } else { n + i })
        .chain(std::iter::once(n + s))
        .collect()
}

/// The fixed point of node `s` for λ1 (`t_s = −1`) with its weak-duality bound, checked
/// every few iterations so that nodes whose bound already exceeds `level` stop early.
/// Returns `(bound, t)` (bound `0` if no valid bound could be made).
fn node_dual_bound(model: &Model, ops: &CouplingOps, s: usize, level: f64) -> Option<(f64, Vec<f64>)> {
    let mut t: Option<Vec<f64>> = None;
    // Iterations per stage (checks after 6, 10 and 14 iterations), then to 1e-9.
    for (k, tol) in [(6usize, 1e-4), (4, 1e-6), (4, 1e-8), (usize::MAX, 1e-9)] {
        let (tt, uu) = ops.fixed_point_steps(model, s, -1.0, tol, t.take(), k)?;
        let lb = dual_lower_bound(model, ops, s, &tt, &uu).unwrap_or(0.0);
        if lb > level || k == usize::MAX {
            return Some((lb, tt));
        }
        t = Some(tt);
    }
    None
}

/// Weak-duality lower bound on `λ1^(s)` from the fixed-point dual (`t_s = −1`), made
/// exactly feasible by inflating `t` until `t_i ≥ |(G t)_i|` is verified.
fn dual_lower_bound(model: &Model, ops: &CouplingOps, s: usize, t: &[f64], u: &[f64]) -> Option<f64> {
    let n = model.n;
    let deficit = (0..n)
        .filter(|&i| i != s)
        .map(|i| u[i].abs() - t[i])
        .fold(0.0_f64, f64::max);
    let tmax = t.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut rho = if deficit > 0.0 { 2.0 * deficit } else { 0.0 };
    for _ in 0..8 {
        let tt: Vec<f64> = (0..n).map(|i| if i == s { t[i] } else { t[i] + rho }).collect();
        let uu = if rho > 0.0 {
            ops.g_apply(model, &tt)
        } else {
            u.to_vec()
        };
        if (0..n).all(|i| i == s || tt[i] >= uu[i].abs()) {
            let mut num = 0.0;
            let mut den = 0.0;
            for i in 0..n {
                let beta = 0.5 * (model.cp[i] + model.cm[i]);
                let delta = 0.5 * (model.cp[i] - model.cm[i]);
                num += model.f[i] * model.p0[i] * tt[i] - model.q0[i] * uu[i];
                den += beta * tt[i] + delta * uu[i];
            }
            return (den < 0.0).then(|| (num / den).max(0.0));
        }
        rho = (4.0 * rho).max(1e-15 * tmax.max(1.0));
    }
    None
}

// ---------------------------------------------------------------------------------------
// Interior point (clarabel) with polishing
// ---------------------------------------------------------------------------------------

struct IpmRun {
    status: LpStatus,
    /// clarabel reported `AlmostSolved` (reduced accuracy).
    almost: bool,
    x: Vec<f64>,
    z: Vec<f64>,
    iterations: usize,
    r_prim: f64,
    r_dual: f64,
}

fn run_clarabel(lp: &Lp) -> IpmRun {
    let d = lp.data;
    let (m, nc) = (d.m, d.nc);
    let mut order: Vec<usize> = lp.spec.free.clone();
    order.extend((0..m).filter(|r| !lp.is_free(*r)));
    let mut colptr = Vec::with_capacity(nc + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for c in 0..nc {
        for (k, &r) in order.iter().enumerate() {
            let v = d.w[r * nc + c];
            if v != 0.0 {
                rowval.push(k);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let amat = CscMatrix::new(m, nc, colptr, rowval, nzval);
    let pmat = CscMatrix::<f64>::zeros((nc, nc));
    let mut q = vec![0.0; nc];
    q[nc - 1] = -lp.spec.goal;
    let b_rhs: Vec<f64> = order.iter().map(|&r| d.h[r]).collect();
    let nfree = lp.spec.free.len();
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if nfree > 0 {
        cones.push(ZeroConeT(nfree));
    }
    cones.push(NonnegativeConeT(m - nfree));
    let fail = |status| IpmRun {
        status,
        almost: false,
        x: vec![],
        z: vec![],
        iterations: 0,
        r_prim: f64::INFINITY,
        r_dual: f64::INFINITY,
    };
    // Tight tolerances first; clarabel sometimes stalls (NumericalError /
    // InsufficientProgress) on infeasible problems at those, so retry at its defaults.
    let mut solver = None;
    for tight in [true, false] {
        let mut b = DefaultSettingsBuilder::default();
        b.verbose(false).max_iter(200);
        if tight {
            b.tol_gap_abs(1e-10).tol_gap_rel(1e-10).tol_feas(1e-10);
        }
        let Ok(settings) = b.build() else {
            return fail(LpStatus::Failed);
        };
        let Ok(mut sv) = DefaultSolver::new(&pmat, &q, &amat, &b_rhs, &cones, settings) else {
            return fail(LpStatus::Failed);
        };
        sv.solve();
        let stalled = matches!(
            sv.solution.status,
            SolverStatus::NumericalError | SolverStatus::InsufficientProgress
        );
        solver = Some(sv);
        if !stalled {
            break;
        }
    }
    let Some(solver) = solver else {
        return fail(LpStatus::Failed);
    };
    let sol = &solver.solution;

    let status = match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => LpStatus::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => LpStatus::Infeasible,
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => LpStatus::Unbounded,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => LpStatus::IterationLimit,
        _ => LpStatus::Failed,
    };
    let mut z = vec![0.0; m];
    for (k, &r) in order.iter().enumerate() {
        z[r] = sol.z[k];
    }
    IpmRun {
        status,
        almost: sol.status == SolverStatus::AlmostSolved,
        x: sol.x.clone(),
        z,
        iterations: sol.iterations as usize,
        r_prim: sol.r_prim,
        r_dual: sol.r_dual,
    }
}

// ---------------------------------------------------------------------------------------
// One LP, by either method
// ---------------------------------------------------------------------------------------

struct LpResult {
    status: LpStatus,
    x: Vec<f64>,
    exact: bool,
    certificate: LpCertificate,
}

impl LpResult {
    /// The result of a simplex run, its work added to `cert`.
    fn from_run(run: LpRun, mut cert: LpCertificate) -> LpResult {
        cert.pivots += run.pivots;
        cert.flips += run.flips;
        cert.exact_vertex = run.status == LpStatus::Optimal;
        cert.primal_residual = run.primal_residual;
        cert.dual_residual = run.dual_residual;
        LpResult {
            status: run.status,
            x: run.x,
            exact: cert.exact_vertex,
            certificate: cert,
        }
    }
}

/// The dual simplex from the single-source crash of each of `sources` in turn (the first
/// that is dual feasible); `None` if none is (or `G` does not contract). The pivots of
/// rejected starts are added to `wasted`.
fn single_source_simplex(
    model: &Model,
    lp: &Lp,
    ops: &CouplingOps,
    sources: &[usize],
    max_pivots: usize,
    wasted: &mut usize,
) -> Option<LpRun> {
    for &src in sources {
        let Some((_, u)) = ops.fixed_point(model, src, lp.spec.goal, 1e-14, None) else {
            continue;
        };
        // λ2-type crash needs both multipliers of the source ≥ 0: t_s = 1 ≥ |u_s|.
        if lp.spec.free.is_empty() && u[src].abs() > 1.0 {
            continue;
        }
        let run = dual_simplex(lp, crash_basis(model.n, src, &u), max_pivots, 0);
        match run.status {
            LpStatus::NotDualFeasible | LpStatus::Singular => *wasted += run.pivots,
            _ => return Some(run),
        }
    }
    None
}

/// The pivot cap of an LP with `nc` columns: `max_pivots`, or `20 nc + 1000` for `0`.
fn pivot_cap(nc: usize, max_pivots: usize) -> usize {
    if max_pivots == 0 {
        20 * nc + 1000
    } else {
        max_pivots
    }
}

fn solve_lp(
    model: &Model,
    data: &LpData,
    ops: Option<&CouplingOps>,
    spec: &LpSpec,
    sources: &[usize],
    method: LpMethod,
    max_pivots: usize,
) -> LpResult {
    let maxp = pivot_cap(data.nc, max_pivots);
    let lp = Lp {
        data,
        spec,
        boxed: false,
    };
    let mut cert = LpCertificate {
        method: Some(method),
        ..Default::default()
    };
    let from_run = LpResult::from_run;
    if method == LpMethod::InteriorPoint {
        // clarabel stalls on some infeasible problems with the node's two rows as
        // equalities; the equivalent form keeps them as inequalities and adds the
        // reversed width row `width_j ≤ 0` (both rows tight ⇔ width 0).
        let aug;
        let plain = LpSpec {
            goal: spec.goal,
            free: vec![],
        };
        let ipm = if let Some(&j) = spec.free.first() {
            aug = data.with_row(width_row(model, j % model.n));
            run_clarabel(&Lp {
                data: &aug,
                spec: &plain,
                boxed: false,
            })
        } else {
            run_clarabel(&lp)
        };
        cert.ipm_iterations = ipm.iterations;
        if ipm.status != LpStatus::Optimal {
            return LpResult {
                status: ipm.status,
                x: vec![],
                exact: false,
                certificate: cert,
            };
        }
        // Polish: the N+1 rows with the largest duals (free rows first) as a basis.
        let mut idx: Vec<usize> = (0..data.m).filter(|r| !lp.is_free(*r)).collect();
        idx.sort_by(|&a, &b| ipm.z[b].total_cmp(&ipm.z[a]).then(a.cmp(&b)));
        let mut basis = spec.free.clone();
        basis.extend(idx.into_iter().take(data.nc - spec.free.len()));
        let run = dual_simplex(&lp, basis, 4 * data.nc + 100, 0);
        if run.status == LpStatus::Optimal {
            return from_run(run, cert);
        }
        if ipm.almost {
            // Reduced accuracy and not certified by a vertex: no number.
            return LpResult {
                status: LpStatus::Failed,
                x: vec![],
                exact: false,
                certificate: cert,
            };
        }
        let mut s = vec![0.0; data.m];
        lp.slacks(&ipm.x, &mut s);
        cert.primal_residual = s
            .iter()
            .enumerate()
            .map(|(r, v)| if lp.is_free(r) { v.abs() } else { (-v).max(0.0) })
            .fold(0.0_f64, f64::max);
        cert.dual_residual = ipm.r_dual;
        let _ = ipm.r_prim;
        return LpResult {
            status: LpStatus::Optimal,
            x: ipm.x,
            exact: false,
            certificate: cert,
        };
    }
    if let Some(ops) = ops
        && let Some(run) = single_source_simplex(model, &lp, ops, sources, maxp, &mut cert.pivots)
    {
        return from_run(run, cert);
    }
    // Fallback: artificial box; any basis of box rows matching sgn(goal) is dual feasible.
    cert.fallback = true;
    let lpb = Lp {
        data,
        spec,
        boxed: true,
    };
    let nc = data.nc;
    let basis: Vec<usize> = (0..nc)
        .map(|c| {
            if c == nc - 1 && spec.goal < 0.0 {
                data.m + 2 * c + 1
            } else {
                data.m + 2 * c
            }
        })
        .collect();
    let run = dual_simplex(&lpb, basis, maxp.max(40 * nc + 1000), 0);
    from_run(run, cert)
}

// ---------------------------------------------------------------------------------------
// The bounds
// ---------------------------------------------------------------------------------------

/// Work counters of the λ1 search.
#[derive(Default)]
struct SearchCounts {
    visited: usize,
    pruned_dual: usize,
    lps: usize,
    infeasible: usize,
    pivots: usize,
    flips: usize,
    ipm_iterations: usize,
    /// Failed node LPs with their lower bound.
    failed: Vec<(usize, f64)>,
}

struct Ctx {
    model: Model,
    data: LpData,
    ops: Option<CouplingOps>,
    /// Nodes ordered by their uncoupled bound (crash sources for λ2).
    order: Vec<usize>,
}

impl Ctx {
    fn new(sys: &FrictionSystem) -> Ctx {
        Ctx::from_model(Model::new(sys))
    }

    fn from_model(model: Model) -> Ctx {
        let data = LpData::build(&model, Column::Amplitude);
        let ops = CouplingOps::new(&model);
        let mut keyed: Vec<(f64, usize)> = (0..model.n)
            .map(|j| {
                let l = match node_bound(model.p0[j], model.q1[j], model.p1[j], model.f[j]) {
                    NodeBound::NoSafeState => -1.0,
                    NodeBound::Bounded { lambda, .. } => lambda,
                    NodeBound::Unbounded => f64::INFINITY,
                };
                (l, j)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        Ctx {
            model,
            data,
            ops,
            order: keyed.into_iter().map(|k| k.1).collect(),
        }
    }

    fn lambda2(&self, method: LpMethod, max_pivots: usize) -> Lambda2Bound {
        let spec = LpSpec::lambda2();
        // No row loads λ (zero amplitude) and v = 0 is safe: λ2 = ∞ without an LP (the
        // simplex can cycle on this degenerate unbounded problem).
        let m = self.data.m - 1;
        if (0..m).all(|r| self.data.raw_e[r] == 0.0 && self.data.h[r] >= 0.0) {
            return self.lambda2_result(
                &spec,
                LpResult {
                    status: LpStatus::Unbounded,
                    x: vec![],
                    exact: true,
                    certificate: LpCertificate {
                        method: Some(method),
                        ..Default::default()
                    },
                },
            );
        }
        let (crashed, ipm_iterations, ipm_bracket) = if method == LpMethod::Simplex {
            let (run, its, bracket) = self.ipm_simplex(max_pivots);
            (
                run.or_else(|| self.multi_source_simplex(max_pivots)),
                its,
                bracket,
            )
        } else {
            (None, 0, None)
        };
        let res = match crashed {
            Some(run) => LpResult::from_run(
                run,
                LpCertificate {
                    method: Some(method),
                    ipm_iterations,
                    ipm_bracket,
                    ..Default::default()
                },
            ),
            None => solve_lp(
                &self.model,
                &self.data,
                self.ops.as_ref(),
                &spec,
                &self.sources(),
                method,
                max_pivots,
            ),
        };
        self.lambda2_result(&spec, res)
    }

    /// The [`Lambda2Bound`] of a solved λ2 LP.
    fn lambda2_result(&self, spec: &LpSpec, res: LpResult) -> Lambda2Bound {
        let mut out = Lambda2Bound {
            lambda2: None,
            status: ShakedownStatus::SolverFailed,
            safe_slip: vec![],
            critical_nodes: vec![],
            separation_node: None,
            reason: None,
            certificate: res.certificate.clone(),
        };
        match res.status {
            LpStatus::Optimal => {
                let n = self.model.n;
                let lambda = res.x[n].max(0.0);
                let v = self.model.unscale_v(&res.x);
                let tol = if res.exact { TIGHT_TOL } else { TIGHT_TOL_IPM };
                let lp = Lp {
                    data: &self.data,
                    spec,
                    boxed: false,
                };
                let mut s = vec![0.0; self.data.m];
                lp.slacks(&res.x, &mut s);
                out.critical_nodes = (0..n).filter(|&j| s[j] <= tol && s[n + j] <= tol).collect();
                out.separation_node = self.model.separation_node(&v, lambda, tol);
                out.status = if out.separation_node.is_some() {
                    ShakedownStatus::SeparationLimited
                } else {
                    ShakedownStatus::Ok
                };
                out.lambda2 = Some(lambda);
                out.safe_slip = v;
            }
            LpStatus::Infeasible => {
                out.status = ShakedownStatus::NoSafeState;
                out.reason = Some("no safe slip exists even at lambda = 0".into());
            }
            LpStatus::Unbounded => {
                out.status = ShakedownStatus::Unbounded;
                out.reason = Some(
                    "a safe slip exists for every lambda (the amplitude does not load the friction limits)"
                        .into(),
                );
            }
            other => {
                out.reason = Some(format!("LP solver: {other:?}"));
            }
        }
        out
    }

    /// Single-source crash candidates for λ2: the three weakest nodes.
    fn sources(&self) -> Vec<usize> {
        self.order.iter().take(3).copied().collect()
    }

    /// λ2 by the dual simplex from the interior-point crash ([`ipm`]):
    /// `(run, iterations, bracket)`, the run `None` if the crash is unavailable
    /// (N < [`IPM_MIN`], frictionless nodes, `A` not positive definite), the interior point
    /// did not converge, or its basis is not dual feasible. The iterations (and the
    /// bracket, if reached) are reported either way.
    fn ipm_simplex(&self, max_pivots: usize) -> (Option<LpRun>, usize, Option<[f64; 2]>) {
        let model = &self.model;
        let n = model.n;
        let Some(ops) = self.ops.as_ref() else {
            return (None, 0, None);
        };
        if n < IPM_MIN || !model.prow.is_empty() {
            return (None, 0, None);
        }
        let g = ops.explicit_g(model);
        let gt = g.transpose().to_owned();
        let spec = LpSpec::lambda2();
        let lp = Lp {
            data: &self.data,
            spec: &spec,
            boxed: false,
        };
        let maxp = pivot_cap(n + 1, max_pivots);
        // The simplex accepts the interior point's basis if it is dual feasible (after at
        // most eight sign repairs); it then only certifies the vertex.
        let (out, iterations) = ipm::lambda2_crash(model, g, &gt, |crash| {
            let run = dual_simplex(&lp, crash.basis, maxp, 8);
            (!matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular))
                .then_some((run, [crash.lower, crash.upper]))
        });
        match out {
            Some((run, bracket)) => (Some(run), iterations, Some(bracket)),
            None => (None, iterations, None),
        }
    }

    /// λ2 by the dual simplex from the multi-source crash, with the work of the reduced LP
    /// included in the counts; `None` if the crash is unavailable or not dual feasible.
    ///
    /// The reduced LP is λ2 of the `3N/5` weakest nodes alone (the others held at zero slip;
    /// solved the same way, recursively, down to [`MULTI_SOURCE_MIN`] nodes). Its optimal
    /// basis gives the critical set `C` (both rows), the set `Z` without a tight row and
    /// the multipliers `t_C`; the crash is the fixed point `t_C` pinned, `t_Z = 0`,
    /// `t_i = |(G t)_i|` elsewhere, with row `sgn (G t)_i` for every other node
    /// (`|Z| = |C| − 1`, so these are `N + 1` rows).
    fn multi_source_simplex(&self, max_pivots: usize) -> Option<LpRun> {
        let model = &self.model;
        let n = model.n;
        let ops = self.ops.as_ref()?;
        if n < MULTI_SOURCE_MIN || !model.prow.is_empty() {
            return None;
        }
        let maxp = pivot_cap(n + 1, max_pivots);
        let mut weak: Vec<usize> = self.order[..3 * n / 5].to_vec();
        weak.sort_unstable();
        let sub = Ctx::from_model(model.subset(&weak));
        let spec = LpSpec::lambda2();
        let sub_lp = Lp {
            data: &sub.data,
            spec: &spec,
            boxed: false,
        };
        let mut wasted = 0;
        let red = sub.multi_source_simplex(max_pivots).or_else(|| {
            single_source_simplex(
                &sub.model,
                &sub_lp,
                sub.ops.as_ref()?,
                &sub.sources(),
                maxp,
                &mut wasted,
            )
        })?;
        if red.status != LpStatus::Optimal {
            return None;
        }
        // Multipliers of the unnormalised rows: t = y⁺ + y⁻ of each reduced node.
        let m = weak.len();
        let mut yp = vec![0.0; m];
        let mut ym = vec![0.0; m];
        for (&r, &yr) in red.basis.iter().zip(&red.y) {
            let y = yr / sub.data.norm[r];
            match r {
                r if r < m => yp[r] = y,
                r if r < 2 * m => ym[r - m] = y,
                _ => return None, // λ ≥ 0 tight: nothing to learn
            }
        }
        let in_rows = |k: usize| red.basis.contains(&k);
        let mut pin = vec![None; n];
        let mut both = vec![false; n];
        for (k, &j) in weak.iter().enumerate() {
            match (in_rows(k), in_rows(m + k)) {
                (true, true) => {
                    pin[j] = Some(yp[k] + ym[k]);
                    both[j] = true;
                }
                (false, false) => pin[j] = Some(0.0),
                _ => {}
            }
        }
        let mut t0 = vec![0.0; n];
        for (k, &j) in weak.iter().enumerate() {
            t0[j] = yp[k] + ym[k];
        }
        let (_, u) = ops.pinned_fixed_point(model, &pin, 1e-12, t0, 2000)?;
        let basis: Vec<usize> = (0..n)
            .flat_map(|j| match (both[j], pin[j]) {
                (true, _) => vec![j, n + j],
                (false, Some(_)) => vec![],
                (false, None) => vec![if u[j] >= 0.0 { j } else { n + j }],
            })
            .collect();
        if basis.len() != n + 1 {
            return None;
        }
        let lp = Lp {
            data: &self.data,
            spec: &spec,
            boxed: false,
        };
        let mut run = dual_simplex(&lp, basis, maxp, 8);
        if matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular) {
            return None;
        }
        run.pivots += red.pivots + wasted;
        run.flips += red.flips;
        Some(run)
    }

    fn node_spec(&self, j: usize) -> LpSpec {
        LpSpec {
            goal: -1.0,
            free: vec![j, self.model.n + j],
        }
    }

    fn node_lambda1(&self, j: usize, method: LpMethod, max_pivots: usize) -> NodeLambda1 {
        if self.model.f[j] == 0.0 {
            return self.node_result(
                j,
                LpResult {
                    status: LpStatus::Failed,
                    x: vec![],
                    exact: false,
                    certificate: LpCertificate::default(),
                },
            );
        }
        let spec = self.node_spec(j);
        let res = solve_lp(
            &self.model,
            &self.data,
            self.ops.as_ref(),
            &spec,
            &[j],
            method,
            max_pivots,
        );
        self.node_result(j, res)
    }

    fn node_result(&self, j: usize, res: LpResult) -> NodeLambda1 {
        let mut out = NodeLambda1 {
            node: j,
            lambda1: None,
            status: ShakedownStatus::SolverFailed,
            slip: vec![],
            separation_node: None,
            reason: None,
            certificate: res.certificate.clone(),
        };
        if self.model.f[j] == 0.0 {
            out.status = ShakedownStatus::NotComputed;
            out.reason = Some("frictionless node (cannot dissipate)".into());
            return out;
        }
        match res.status {
            LpStatus::Optimal => {
                let lambda = res.x[self.model.n].max(0.0);
                let v = self.model.unscale_v(&res.x);
                let tol = if res.exact { TIGHT_TOL } else { TIGHT_TOL_IPM };
                out.separation_node = self.model.separation_node(&v, lambda, tol);
                out.status = if out.separation_node.is_some() {
                    ShakedownStatus::SeparationLimited
                } else {
                    ShakedownStatus::Ok
                };
                out.lambda1 = Some(lambda);
                out.slip = v;
            }
            LpStatus::Infeasible => {
                out.status = ShakedownStatus::Ok;
                out.reason = Some("the node cannot reach both slip limits in any S(lambda)".into());
            }
            LpStatus::Unbounded => {
                out.status = ShakedownStatus::Unbounded;
                out.reason = Some("unbounded".into());
            }
            other => out.reason = Some(format!("LP solver: {other:?}")),
        }
        out
    }

    fn lambda1_search(
        &self,
        opts: &ShakedownOptions,
        l2: &Lambda2Bound,
        stats: &mut ShakedownStats,
    ) -> Lambda1Bound {
        let model = &self.model;
        let n = model.n;
        let frictional: Vec<usize> = (0..n).filter(|&j| model.f[j] > 0.0).collect();
        let mut out = Lambda1Bound {
            lambda1: None,
            node: None,
            status: ShakedownStatus::SolverFailed,
            separation_node: None,
            slip: vec![],
            reason: None,
            frictional_nodes: frictional.len(),
            pruned_a_priori: 0,
            pruned_dual: 0,
            lps_solved: 0,
            infeasible: 0,
            failed_nodes: vec![],
            certificate: LpCertificate::default(),
        };
        if l2.status == ShakedownStatus::NoSafeState {
            out.status = ShakedownStatus::NoSafeState;
            out.reason = Some("no safe state at lambda = 0".into());
            return out;
        }
        let threshold = l2.lambda2.unwrap_or(f64::INFINITY);
        let v_ref = if l2.safe_slip.is_empty() {
            vec![0.0; n]
        } else {
            l2.safe_slip.clone()
        };
        let lb0: Vec<f64> = match enclosure_bounds(model, &v_ref) {
            Some(b) => b.lambda1_lower,
            None => vec![0.0; n],
        };
        let slack = |x: f64| x + 1e-9 * x.abs() + 1e-15;
        let mut cand: Vec<usize> = frictional
            .iter()
            .copied()
            .filter(|&j| lb0[j] <= slack(threshold))
            .collect();
        out.pruned_a_priori = frictional.len() - cand.len();
        let rank: Vec<usize> = {
            let mut r = vec![0; n];
            for (k, &j) in self.order.iter().enumerate() {
                r[j] = k;
            }
            r
        };
        cand.sort_by(|&a, &b| lb0[a].total_cmp(&lb0[b]).then(rank[a].cmp(&rank[b])));
        // (value, node, result) of the best node so far.
        let best: Mutex<Option<(f64, usize, NodeLambda1)>> = Mutex::new(None);
        let level =
            |b: &Option<(f64, usize, NodeLambda1)>| b.as_ref().map_or(threshold, |x| x.0.min(threshold));
        let next = AtomicUsize::new(0);
        let counters = Mutex::new(SearchCounts::default());
        let workers = rayon::current_num_threads().clamp(1, cand.len().max(1));
        let method = opts.method;
        let maxp = opts.max_pivots;
        // Many fixed points follow: one O(N³) solve for G makes each application a matvec.
        let explicit = if method == LpMethod::Simplex && cand.len() > 64 {
            self.ops.as_ref().map(|o| o.with_explicit_g(model))
        } else {
            None
        };
        let ops_fp = explicit.as_ref().or(self.ops.as_ref());
        rayon::scope(|sc| {
            for _ in 0..workers {
                sc.spawn(|_| {
                    loop {
                        let k = next.fetch_add(1, Ordering::SeqCst);
                        if k >= cand.len() {
                            break;
                        }
                        let j = cand[k];
                        let lev = level(&best.lock().expect("lock"));
                        if lb0[j] > slack(lev) {
                            break; // candidates are sorted by lb0: the rest are excluded too
                        }
                        counters.lock().expect("lock").visited += 1;
                        let spec = self.node_spec(j);
                        let mut lower = lb0[j];
                        let res = if method == LpMethod::Simplex {
                            let mut crash = None;
                            if let Some(ops) = ops_fp {
                                let lev = slack(level(&best.lock().expect("lock")));
                                if let Some((lb, t)) = node_dual_bound(model, ops, j, lev) {
                                    lower = lower.max(lb);
                                    crash = Some(t);
                                }
                            }
                            let lev = level(&best.lock().expect("lock"));
                            if lower > slack(lev) {
                                counters.lock().expect("lock").pruned_dual += 1;
                                continue;
                            }
                            // The crash needs the converged sign pattern.
                            let crash = crash.and_then(|t| {
                                ops_fp
                                    .and_then(|ops| ops.fixed_point(model, j, -1.0, 1e-14, Some(t)))
                                    .map(|(_, u)| u)
                            });
                            self.solve_node(&spec, j, crash.as_deref(), maxp)
                        } else {
                            solve_lp(model, &self.data, None, &spec, &[j], method, maxp)
                        };
                        {
                            let mut c = counters.lock().expect("lock");
                            c.lps += 1;
                            c.pivots += res.certificate.pivots;
                            c.flips += res.certificate.flips;
                            c.ipm_iterations += res.certificate.ipm_iterations;
                            match res.status {
                                LpStatus::Infeasible => c.infeasible += 1,
                                LpStatus::Optimal => {}
                                _ => c.failed.push((j, lower)),
                            }
                        }
                        if res.status == LpStatus::Optimal {
                            let val = res.x[n].max(0.0);
                            let mut b = best.lock().expect("lock");
                            let better = b.as_ref().is_none_or(|(bv, bj, _)| match val.total_cmp(bv) {
                                std::cmp::Ordering::Less => true,
                                std::cmp::Ordering::Equal => j < *bj,
                                std::cmp::Ordering::Greater => false,
                            });
                            if better {
                                let r = self.node_result(j, res);
                                *b = Some((val, j, r));
                            }
                        }
                    }
                });
            }
        });
        let c = counters.into_inner().expect("lock");
        out.pruned_a_priori += cand.len() - c.visited;
        out.pruned_dual = c.pruned_dual;
        out.lps_solved = c.lps;
        out.infeasible = c.infeasible;
        stats.lp_solves += c.lps;
        stats.simplex_pivots += c.pivots;
        stats.simplex_flips += c.flips;
        stats.ipm_iterations += c.ipm_iterations;
        let failed = c.failed;
        let best = best.into_inner().expect("lock");
        let final_level = best.as_ref().map_or(threshold, |b| b.0);
        // A failed node matters only if its lower bound does not exclude it.
        out.failed_nodes = failed
            .iter()
            .filter(|(_, lb)| *lb <= slack(final_level))
            .map(|x| x.0)
            .collect();
        match best {
            Some((val, j, r)) => {
                out.lambda1 = Some(val);
                out.node = Some(j);
                out.separation_node = r.separation_node;
                out.slip = r.slip;
                out.certificate = r.certificate;
                out.status = if !out.failed_nodes.is_empty() {
                    out.reason = Some("some node LPs failed; lambda1 is not certified".into());
                    out.lambda1 = None;
                    out.node = None;
                    ShakedownStatus::SolverFailed
                } else {
                    r.status
                };
            }
            None => {
                if !out.failed_nodes.is_empty() {
                    out.status = ShakedownStatus::SolverFailed;
                    out.reason = Some("node LPs failed".into());
                } else if threshold.is_finite() {
                    out.status = ShakedownStatus::SolverFailed;
                    out.reason = Some(
                        "no frictional node can reach both slip limits for lambda <= lambda2 (only frictionless nodes are critical?)"
                            .into(),
                    );
                } else {
                    out.status = ShakedownStatus::Unbounded;
                    out.reason = Some("no node can reach both slip limits at any lambda".into());
                }
            }
        }
        out
    }

    /// Simplex on one node LP with its crash (if any), else the box fallback.
    fn solve_node(&self, spec: &LpSpec, j: usize, crash: Option<&[f64]>, max_pivots: usize) -> LpResult {
        if let Some(u) = crash {
            let maxp = if max_pivots == 0 {
                20 * self.data.nc + 1000
            } else {
                max_pivots
            };
            let lp = Lp {
                data: &self.data,
                spec,
                boxed: false,
            };
            let run = dual_simplex(&lp, crash_basis(self.model.n, j, u), maxp, 0);
            if !matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular) {
                let exact = run.status == LpStatus::Optimal;
                return LpResult {
                    status: run.status,
                    certificate: LpCertificate {
                        method: Some(LpMethod::Simplex),
                        exact_vertex: exact,
                        primal_residual: run.primal_residual,
                        dual_residual: run.dual_residual,
                        pivots: run.pivots,
                        flips: run.flips,
                        ..Default::default()
                    },
                    x: run.x,
                    exact,
                };
            }
        }
        solve_lp(
            &self.model,
            &self.data,
            None,
            spec,
            &[],
            LpMethod::Simplex,
            max_pivots,
        )
    }
}

/// Enclosure `|v − v_ref| ≤ R` of `S(0)` and the bounds derived from it
/// ([`a_priori_bounds`]).
fn enclosure_bounds(model: &Model, v_ref: &[f64]) -> Option<AprioriBounds> {
    let n = model.n;
    let vr = DVector::from_column_slice(v_ref);
    let av = &model.a * &vr;
    let dv = &model.d * &vr;
    // Larger slack of v_ref at λ = 0 per node (contact rows of frictionless nodes do not
    // bound |A z| and are not needed).
    let s: Vec<f64> = (0..n)
        .map(|i| {
            let sp = model.hp[i] - (av[i] - model.f[i] * dv[i]);
            let sm = model.hm[i] - (-av[i] - model.f[i] * dv[i]);
            sp.max(sm).max(0.0)
        })
        .collect();
    let nmat = DMatrix::from_fn(n, n, |i, l| {
        let off = if i == l { 0.0 } else { model.a[(i, l)].abs() };
        off + model.f[i] * model.d[(i, l)].abs()
    });
    let diag: Vec<f64> = (0..n).map(|i| model.a[(i, i)]).collect();
    let mut rho = 0.0_f64;
    for i in 0..n {
        rho = rho.max(nmat.row(i).sum() / diag[i]);
    }
    if rho.is_nan() || rho >= 1.0 {
        return None;
    }
    let r0 = (0..n).map(|i| s[i] / diag[i]).fold(0.0_f64, f64::max) / (1.0 - rho);
    let mut r = DVector::from_element(n, r0);
    let sv = DVector::from_vec(s);
    for _ in 0..200 {
        let nr = &nmat * &r;
        let next = DVector::from_fn(n, |i, _| (sv[i] + nr[i]) / diag[i]);
        let change = (&r - &next).amax();
        r = next;
        if change <= 1e-6 * r.amax().max(f64::MIN_POSITIVE) {
            break;
        }
    }
    let dabs_r = DVector::from_fn(n, |j, _| {
        (0..n).map(|l| model.d[(j, l)].abs() * r[l]).sum::<f64>()
    });
    let mut lambda2_upper = f64::INFINITY;
    let mut lambda1_lower = vec![f64::INFINITY; n];
    for j in 0..n {
        let beta = model.q1[j].abs().max(model.f[j] * model.p1[j].abs());
        let f = model.f[j];
        let hi = f * (model.p0[j] + dv[j] + dabs_r[j]);
        let lo = f * (model.p0[j] + dv[j] - dabs_r[j]);
        if beta > 0.0 {
            lambda2_upper = lambda2_upper.min(hi / beta);
        }
        if f == 0.0 && model.p1[j] != 0.0 {
            lambda2_upper = lambda2_upper.min((model.p0[j] + dv[j] + dabs_r[j]) / model.p1[j].abs());
        }
        if f > 0.0 {
            lambda1_lower[j] = if beta > 0.0 {
                (lo / beta).max(0.0)
            } else if lo > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
        }
    }
    Some(AprioriBounds {
        radius: r.iter().copied().collect(),
        lambda2_upper: lambda2_upper.max(0.0),
        lambda1_lower,
        rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The bench's random set of `n` cracks under the standard load case with amplitude `s1`.
    fn random_system(n: usize, seed: u64, s1: &crate::loading::Stress) -> FrictionSystem {
        use crate::test_support::{rejection_set, standard_system};
        standard_system(&rejection_set(n, seed), s1)
    }

    fn shear() -> crate::loading::Stress {
        crate::loading::Stress::new(0.0, 1.0, 0.0)
    }

    /// The λ2 vertex of the single-source simplex (no interior point, no reduced LP).
    fn single_source_lambda2(ctx: &Ctx) -> f64 {
        let spec = LpSpec::lambda2();
        let res = solve_lp(
            &ctx.model,
            &ctx.data,
            ctx.ops.as_ref(),
            &spec,
            &ctx.sources(),
            LpMethod::Simplex,
            0,
        );
        assert_eq!(res.status, LpStatus::Optimal);
        res.x[ctx.model.n]
    }

    /// The interior-point crash converges on random sets above `IPM_MIN`, its certified
    /// bracket contains the λ2 of the single-source simplex (an independent route), and
    /// the dual simplex started from its basis reaches that same vertex in a handful of
    /// basis changes.
    #[test]
    fn ipm_crash_reaches_the_simplex_vertex() {
        let n = 300;
        for seed in [2024u64, 1, 7] {
            let ctx = Ctx::new(&random_system(n, seed, &shear()));
            let exact = single_source_lambda2(&ctx);
            let (run, its, bracket) = ctx.ipm_simplex(0);
            let run = run.unwrap_or_else(|| panic!("seed {seed}: no interior-point crash"));
            assert_eq!(run.status, LpStatus::Optimal, "seed {seed}");
            assert!(
                (1..ipm::IPM_MAX_ITER).contains(&its),
                "seed {seed}: {its} iterations"
            );
            // Both are vertex-exact (residuals ≤ CERT_TOL) and the optimum is generically
            // unique: the two agree to rounding.
            let lambda = run.x[n];
            assert!(
                (lambda - exact).abs() <= 1e-12 * exact,
                "seed {seed}: {lambda} vs {exact}"
            );
            // The bracket is certified independently of both simplex runs (a safe slip,
            // weak duality); 1e-13 relative allows for the rounding of its sums.
            let [lo, hi] = bracket.unwrap();
            assert!(
                lo <= exact * (1.0 + 1e-13) && exact <= hi * (1.0 + 1e-13),
                "seed {seed}: [{lo}, {hi}] vs {exact}"
            );
            assert!(hi - lo <= ipm::TRY_GAP * hi, "seed {seed}: bracket [{lo}, {hi}]");
            // The point of the crash: its basis is (nearly) the optimal one.
            assert!(
                run.pivots + run.flips <= 20,
                "seed {seed}: {} pivots + {} flips",
                run.pivots,
                run.flips
            );
        }
    }

    /// With no amplitude the λ2 LP is unbounded: the interior point declines (no crash,
    /// no number) and the simplex reports `Unbounded`.
    #[test]
    fn ipm_crash_declines_an_unbounded_lp() {
        let sys = random_system(IPM_MIN, 3, &crate::loading::Stress::new(0.0, 0.0, 0.0));
        let ctx = Ctx::new(&sys);
        let (run, _, bracket) = ctx.ipm_simplex(0);
        assert!(run.is_none() && bracket.is_none());
        let b = ctx.lambda2(LpMethod::Simplex, 0);
        assert_eq!(b.status, ShakedownStatus::Unbounded);
        assert!(b.lambda2.is_none());
    }

    /// The multi-source crash (a reduced LP of the weakest nodes) and today's
    /// single-source crash reach the same λ2 vertex on random crack sets above
    /// `MULTI_SOURCE_MIN`; at least one seed must actually take the multi-source path.
    #[test]
    fn multi_source_crash_matches_single_source() {
        let n = 400;
        let mut taken = 0;
        for seed in [2024u64, 1, 3] {
            let ctx = Ctx::new(&random_system(n, seed, &shear()));
            let l1 = single_source_lambda2(&ctx);
            let Some(multi) = ctx.multi_source_simplex(0) else {
                continue;
            };
            taken += 1;
            assert_eq!(multi.status, LpStatus::Optimal, "seed {seed}");
            let l2 = multi.x[n];
            // Both are vertex-exact (residuals ≤ CERT_TOL); the optimum is generically
            // unique, so the two values agree to rounding.
            assert!((l1 - l2).abs() <= 1e-12 * l1.abs(), "seed {seed}: {l1} vs {l2}");
        }
        assert!(taken > 0, "no seed took the multi-source path");
    }

    /// LU solves with B and Bᵀ and product-form updates agree with a direct dense solve.
    #[test]
    fn lu_and_eta_updates_solve_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let n = 37;
        let bm = DMatrix::<f64>::from_fn(n, n, |i, j| {
            rng.random_range(-1.0..1.0) + if i == j { 3.0 } else { 0.0 }
        });
        let rowmajor: Vec<f64> = (0..n * n).map(|k| bm[(k / n, k % n)]).collect();
        let lu = DenseLu::factor(rowmajor, n).unwrap();
        let b: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        lu.solve(&mut x);
        let mut z = b.clone();
        lu.solve_t(&mut z);
        let bv = DVector::from_vec(b.clone());
        let rx = &bm * DVector::from_vec(x) - &bv;
        let rz = bm.transpose() * DVector::from_vec(z) - &bv;
        // Backward-stable LU of a well-conditioned 37×37 matrix: residual ~1e-15.
        assert!(
            rx.amax() < 1e-12 && rz.amax() < 1e-12,
            "{} {}",
            rx.amax(),
            rz.amax()
        );
        // Replace rows 3 and 10 via etas and compare with the explicitly modified matrix.
        let mut fac = Factor { lu, etas: vec![] };
        let mut cur = bm.clone();
        for (p, seed) in [(3usize, 1u64), (10, 2)] {
            let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let newrow: Vec<f64> = (0..n).map(|_| r2.random_range(-1.0..1.0)).collect();
            let mut alpha = newrow.clone();
            fac.solve_t(&mut alpha);
            fac.etas.push((p, alpha));
            for c in 0..n {
                cur[(p, c)] = newrow[c];
            }
        }
        let mut x = b.clone();
        fac.solve(&mut x);
        let mut z = b.clone();
        fac.solve_t(&mut z);
        let rx = &cur * DVector::from_vec(x) - &bv;
        let rz = cur.transpose() * DVector::from_vec(z.clone()) - &bv;
        assert!(
            rx.amax() < 1e-10 && rz.amax() < 1e-10,
            "{} {}",
            rx.amax(),
            rz.amax()
        );
        // The batched transposed solve gives the single solves' results (same operations
        // in the same order per right-hand side), for a partly filled batch too.
        let rhs: Vec<Vec<f64>> = (0..LANES - 1)
            .map(|k| (0..n).map(|i| b[i] * (k + 1) as f64 + i as f64).collect())
            .collect();
        for (v, zk) in rhs.iter().zip(fac.solve_t_many(&rhs)) {
            let mut single = v.clone();
            fac.solve_t(&mut single);
            assert_eq!(single, zk);
        }
    }
}
