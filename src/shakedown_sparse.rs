//! λ2 for large populations (issue 6, item 5): the complete-contact shakedown LP with the
//! sparse operator of [`crate::sparse`].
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
//! has three rows per node and the row `λ ≥ 0`. Above this λ no initial condition can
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
//! With [`Lambda2Options::gap`] > 0 the bracket is updated after every LP and the iteration
//! stops ([`Lambda2Status::Bracketed`]) once `upper − lower ≤ gap · upper`; `lambda2` is then
//! the lower end. Both ends are certified up to the floating-point rounding of the direct
//! sums (the dual's residual is reported) — above [`DIRECT_MAX`] cracks the evaluations are
//! the FMM's and the ends hold only to its accuracy (relative 7e-6 at eps 0.1, measured at
//! N = 10⁴), a note says so; they bound λ2 of the *sparse model*, whose
//! distance to the dense model is the operator error controlled by `eps` (measured below).
//!
//! # Cost and limits (measured, `crackdamp bench lambda2`, 2-core machine)
//! To convergence (`gap = 0`): N = 1000: 28 LPs, |W| = 90, 18 s CPU, λ2 within 4.5e-6 of the
//! dense LP, bracket [0.60072553, 0.60072556] (4.4e-8 wide). N = 3000: without growth on stall the iterates cycled with
//! period three (amplitude 1.4e-6 relative) until `max_iter` (reported as `MaxIterations`);
//! with it, 48 LPs, |W| = 261, 800 s CPU. Each LP is a fresh interior-point solve whose KKT
//! factorisation is dominated by the |W| dense far rows, so convergence is out of reach at
//! N = 10⁴. The bracket is not: the upper end is sharp after a few LPs (the multipliers
//! settle long before the lagged primal), and the lower end follows once the far-field lag
//! is small. With `gap = 1e-4`: N = 10⁴ (seed 1, I ≈ 0.3), 3 LPs, bracket
//! [0.585710, 0.585734] (4.1e-5), 44 s wall, 46 s CPU, 107 MB peak (seeds 2 and 3: 7 LPs,
//! 106 s and 115 s wall, widths 7.2e-5 and 1.8e-5; N = 3000: 28 LPs, 157 s); direct evaluation at
//! N = 10⁴ costs 1.2 s, an FMM one 26 ms (relative difference 7e-6).

use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::influence::pair_far_field;
use crate::loading::{Stress, nodal_forces};
use crate::material::Material;
use crate::sparse::{SparseOptions, SparseStiffness};
use crate::system::FrictionSystem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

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
    /// Sparse-operator accuracy. Default [`crate::sparse::DEFAULT_EPS`]; valid as there.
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
            eps: crate::sparse::DEFAULT_EPS,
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

impl Lambda2Result {
    /// Relative width `(upper − lower) / upper` of the certified bracket, when both ends exist.
    pub fn gap(&self) -> Option<f64> {
        self.lambda_upper
            .zip(self.lambda_certified)
            .map(|(u, l)| (u - l) / u)
    }
}

/// Exact far coefficients `(i, A39_ji, D39_ji)` of one node.
type FarRow = Vec<(usize, f64, f64)>;

/// The LP data of one system.
struct LpData<'a> {
    n: usize,
    k: f64,
    f: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    /// Per node j: `(i, A_ji, D_ji)` of the near (or all) coefficients, diagonal included.
    rows: Vec<Vec<(usize, f64, f64)>>,
    /// The cracks, for the exact Eq. (39) far rows of the working set (`None`: dense).
    cracks: Option<&'a CrackSet>,
}

/// `(coefficient of Q, coefficient of P)` of constraint type `t`: 0 `fP − Q`, 1
/// `fP + Q`, 2 `P`, each at its more restrictive extreme `g = −sgn(c_Q Q1 + c_P P1)` (row
/// `3 j + t`; for λ ≥ 0 the pair of `g = ±1` rows collapses exactly to it).
fn coefficients(f: f64, t: usize) -> (f64, f64) {
    match t {
        0 => (-1.0, f),
        1 => (1.0, f),
        _ => (0.0, 1.0),
    }
}

/// One LP solution.
struct LpSolution {
    lambda: f64,
    /// `[v; 0]` (length 2N), physical units.
    x: Vec<f64>,
    /// Multipliers and slacks of the 3N node rows.
    z: Vec<f64>,
    s: Vec<f64>,
    iterations: u32,
    seconds: f64,
}

enum LpOutcome {
    Solved(LpSolution),
    Infeasible,
    Failed(String),
}

impl LpData<'_> {
    fn fscale(&self) -> f64 {
        self.f0
            .iter()
            .chain(&self.f1)
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE)
    }

    /// Exact far coefficients `(i, A39_ji, D39_ji)` of node `j` (all pairs not in its row).
    fn far_row(&self, j: usize) -> FarRow {
        let set = self.cracks.expect("far rows need the cracks");
        let c = set.cracks();
        let mut near: Vec<usize> = self.rows[j].iter().map(|e| e.0).collect();
        near.sort_unstable();
        (0..self.n)
            .filter(|i| near.binary_search(i).is_err())
            .map(|i| {
                let p = pair_far_field(&c[i], &c[j], self.k);
                (i, p.a, p.d)
            })
            .collect()
    }

    /// Solve the LP with exact rows for `work` (with their far rows `far_rows`) and the
    /// far forces `far` (`[Q; P]`) as data for the other nodes. Variables (scaled):
    /// `ṽ = v k / fs` (N), λ, then `F̃_Q, F̃_P` (force / fs) per working node.
    fn solve(&self, work: &[usize], far_rows: &[FarRow], far: &[f64], qv: &[f64]) -> LpOutcome {
        let n = self.n;
        let fs = self.fscale();
        let nw = work.len();
        let nv = n + 1 + 2 * nw;
        let meq = 2 * nw;
        // Node rows, then λ ≥ 0 (the collapsed rows assume it), then λ ≤ LAMBDA_CAP.
        let m = meq + 3 * n + 2;
        let mut pos = vec![usize::MAX; n];
        for (w, &j) in work.iter().enumerate() {
            pos[j] = w;
        }
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv];
        // Equalities: F̃_Q,w − Σ_i (A39_ji / k) ṽ_i = 0 and likewise for P.
        for (w, fr) in far_rows.iter().enumerate() {
            for &(i, a, d) in fr {
                if a != 0.0 {
                    cols[i].push((2 * w, -a / self.k));
                }
                if d != 0.0 {
                    cols[i].push((2 * w + 1, -d / self.k));
                }
            }
            cols[n + 1 + 2 * w].push((2 * w, 1.0));
            cols[n + 2 + 2 * w].push((2 * w + 1, 1.0));
        }
        let mut b = vec![0.0; m];
        for j in 0..n {
            for t in 0..3 {
                let r = meq + 3 * j + t;
                let (cq, cp) = coefficients(self.f[j], t);
                for &(i, a, d) in &self.rows[j] {
                    let val = (cq * a + cp * d) / self.k;
                    if val != 0.0 {
                        cols[i].push((r, -val));
                    }
                }
                // Worst extreme: the λ term is −λ |c_Q Q1 + c_P P1|.
                let gc = -(cq * self.f1[j] + cp * self.f1[n + j]).abs() / fs;
                if gc != 0.0 {
                    cols[n].push((r, -gc));
                }
                let mut h = cq * self.f0[j] + cp * self.f0[n + j];
                if pos[j] == usize::MAX {
                    h += cq * far[j] + cp * far[n + j];
                } else {
                    let w = pos[j];
                    if cq != 0.0 {
                        cols[n + 1 + 2 * w].push((r, -cq));
                    }
                    cols[n + 2 + 2 * w].push((r, -cp));
                }
                b[r] = h / fs;
            }
        }
        cols[n].push((m - 2, -1.0)); // λ ≥ 0
        cols[n].push((m - 1, 1.0)); // λ ≤ LAMBDA_CAP
        b[m - 1] = LAMBDA_CAP;
        let mut colptr = vec![0usize];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for c in cols.iter_mut() {
            c.sort_by_key(|e| e.0);
            for &(r, v) in c.iter() {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
        let p = CscMatrix::<f64>::zeros((nv, nv));
        let mut q = vec![0.0; nv];
        q[..n].copy_from_slice(qv);
        q[n] = -1.0;
        let settings = match DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .max_iter(200)
            .build()
        {
            Ok(s) => s,
            Err(e) => return LpOutcome::Failed(format!("clarabel settings: {e:?}")),
        };
        let cones = if meq > 0 {
            vec![ZeroConeT(meq), NonnegativeConeT(3 * n + 2)]
        } else {
            vec![NonnegativeConeT(3 * n + 2)]
        };
        let t = Instant::now();
        let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
            Ok(s) => s,
            Err(e) => return LpOutcome::Failed(format!("clarabel: {e:?}")),
        };
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return LpOutcome::Infeasible;
            }
            other => return LpOutcome::Failed(format!("clarabel: {other:?}")),
        }
        let mut x = vec![0.0; 2 * n];
        for (xi, si) in x.iter_mut().zip(&sol.x[..n]) {
            *xi = si * fs / self.k;
        }
        LpOutcome::Solved(LpSolution {
            lambda: sol.x[n],
            x,
            z: sol.z[meq..meq + 3 * n].to_vec(),
            s: sol.s[meq..meq + 3 * n].to_vec(),
            iterations: sol.iterations,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// The self-stiffness `k_jj` of node `j` (its own slip moves its `Q` by `k_jj v_j`).
    fn diag(&self, j: usize) -> f64 {
        self.rows[j].iter().find(|e| e.0 == j).map_or(self.k, |e| e.1)
    }

    /// Row `(j, t)` as `(h, g)`: its value `h − λ g` at the worst extreme, with
    /// `h = c_Q (Q0 + kv_Q) + c_P (P0 + kv_P)` and `g = |c_Q Q1 + c_P P1|`; `kv` the forces
    /// of the slips (`None`: no slip).
    fn row(&self, j: usize, t: usize, kv: Option<&[f64]>) -> (f64, f64) {
        let n = self.n;
        let (cq, cp) = coefficients(self.f[j], t);
        let (kq, kp) = kv.map_or((0.0, 0.0), |k| (k[j], k[n + j]));
        (
            cq * (self.f0[j] + kq) + cp * (self.f0[n + j] + kp),
            (cq * self.f1[j] + cp * self.f1[n + j]).abs(),
        )
    }

    /// `u = Σ_t y_jt (c_Q,t, c_P,t)` per node `j` of `nodes` (zero elsewhere), `[u_Q; u_P]`
    /// for multipliers `y` of the 3N node rows: `(Kᵀ u)_v` is their stationarity residual.
    fn dual_forces(&self, y: &[f64], nodes: impl Iterator<Item = usize>) -> Vec<f64> {
        let n = self.n;
        let mut u = vec![0.0; 2 * n];
        for j in nodes {
            for t in 0..3 {
                let (cq, cp) = coefficients(self.f[j], t);
                u[j] += cq * y[3 * j + t];
                u[n + j] += cp * y[3 * j + t];
            }
        }
        u
    }

    /// True slacks (relative to the force scale) of every row at `λ`, `x = [v; 0]`, with
    /// the full forces `kv = K x`.
    fn slacks(&self, lambda: f64, kv: &[f64]) -> Vec<f64> {
        let fs = self.fscale();
        (0..3 * self.n)
            .map(|r| {
                let (h, g) = self.row(r / 3, r % 3, Some(kv));
                (h - lambda * g) / fs
            })
            .collect()
    }
}

/// Largest λ ≥ 0 at which the slips `v` are admissible given the full forces
/// `kv = K v` (`[Q; P]` contributions, length 2N): `None` if `v` is not admissible even
/// at λ = 0 (to 1e-9 of the force scale), `Some(∞)` if no constraint limits λ.
fn admissible_lambda(d: &LpData, kv: &[f64]) -> Option<f64> {
    let n = d.n;
    let mut hi = f64::INFINITY;
    let tol = 1e-9 * d.fscale();
    for j in 0..n {
        for t in 0..3 {
            let (h, gc) = d.row(j, t, Some(kv)); // gc: worst of g = ±1
            if h < -tol {
                return None;
            }
            if gc > 0.0 {
                hi = hi.min(h.max(0.0) / gc);
            }
        }
    }
    Some(hi)
}

/// The operator evaluations of the iteration and its certificates: `K x` exactly (the
/// model's direct sums) and approximately (FMM; used only between exact evaluations), and
/// the same for `Kᵀ` (the dual certificate's stationarity is `(Kᵀ u)_v = 0`).
struct Ops<'a> {
    apply: &'a dyn Fn(&[f64]) -> Vec<f64>,
    approx: &'a dyn Fn(&[f64]) -> Vec<f64>,
    apply_t: &'a dyn Fn(&[f64]) -> Vec<f64>,
    approx_t: &'a dyn Fn(&[f64]) -> Vec<f64>,
}

/// Jacobi sweeps per outer round of [`dual_upper_bound`] at most.
const DUAL_INNER_MAX: usize = 400;

/// Outer (exact-residual) rounds of [`dual_upper_bound`] at most.
const DUAL_OUTER_MAX: usize = 8;

/// Relative stationarity residual `‖(Kᵀ u)_v‖∞ / (k ‖u‖∞)` at which the dual is accepted as
/// exactly feasible (a few hundred ulps of the sums).
pub const DUAL_RESIDUAL_TOL: f64 = 1e-12;

/// A weak-duality upper bound of the model's λ2.
#[derive(Debug, Clone, Copy)]
struct DualBound {
    upper: f64,
    residual: f64,
}

/// Upper bound of λ2 by weak duality (Eq. of the module doc, *Certified bracket*): from
/// multipliers `z ≥ 0` of the 3N node rows (any source), the nearest `y ≥ 0` with exact
/// stationarity `(Kᵀ u(y))_v = 0` is built, `u_Q,j = Σ_t c_Q,t y_jt`, `u_P,j = Σ_t c_P,t y_jt`;
/// then every admissible `(v, λ ≥ 0)` satisfies `0 ≤ Σ_r y_r (h_r − λ g_r) + (Kᵀ u)_v · v`,
/// so `λ2 ≤ Σ y h / Σ y g`. The correction `Δ_j` adds to the forward row (`Δ > 0`) or the
/// backward row (`Δ < 0`) of node `j`, so `u_Q += Δ`, `u_P += f |Δ|`; it solves
/// `(Kᵀ u(Δ))_v = 0` by defect correction: the residual with `ops.apply_t` (the model's operator,
/// direct sums), then Jacobi sweeps on the diagonal `k_jj` with `ops.approx_t` (the FMM; may be
/// `exact`). `None` when the sweeps do not reach [`DUAL_RESIDUAL_TOL`] or `Σ y g ≤ 0`.
fn dual_upper_bound(d: &LpData, z: &[f64], ops: &Ops) -> Option<DualBound> {
    let (exact, approx) = (ops.apply_t, ops.approx_t);
    let n = d.n;
    let diag: Vec<f64> = (0..n).map(|j| d.diag(j)).collect();
    let y_of = |delta: &[f64]| -> Vec<f64> {
        let mut y: Vec<f64> = z.iter().map(|v| v.max(0.0)).collect();
        for (j, &dj) in delta.iter().enumerate() {
            y[3 * j] += (-dj).max(0.0);
            y[3 * j + 1] += dj.max(0.0);
        }
        y
    };
    let u_of = |y: &[f64]| d.dual_forces(y, 0..n);
    let norm = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut delta = vec![0.0; n];
    let mut residual = f64::INFINITY;
    for round in 0..=DUAL_OUTER_MAX {
        let u = u_of(&y_of(&delta));
        let scale = (d.k * norm(&u)).max(f64::MIN_POSITIVE);
        let rho = exact(&u);
        residual = norm(&rho[..n]) / scale;
        if residual <= DUAL_RESIDUAL_TOL || round == DUAL_OUTER_MAX {
            break;
        }
        // Target of the approximate operator: its value now minus the exact defect.
        let base = approx(&u);
        let target: Vec<f64> = (0..n).map(|j| base[j] - rho[j]).collect();
        let goal = 1e-3 * norm(&rho[..n]);
        let mut trial = delta.clone();
        for _ in 0..DUAL_INNER_MAX {
            let r = approx(&u_of(&y_of(&trial)));
            let mut worst = 0.0f64;
            for j in 0..n {
                let e = r[j] - target[j];
                worst = worst.max(e.abs());
                trial[j] -= e / diag[j];
            }
            if !worst.is_finite() {
                return None;
            }
            if worst <= goal {
                break;
            }
        }
        delta = trial;
    }
    if residual > DUAL_RESIDUAL_TOL {
        return None;
    }
    let y = y_of(&delta);
    let (mut yh, mut yg) = (0.0, 0.0);
    for j in 0..n {
        for t in 0..3 {
            let (h, g) = d.row(j, t, None);
            yh += y[3 * j + t] * h;
            yg += y[3 * j + t] * g;
        }
    }
    (yg > 0.0 && yh.is_finite()).then(|| DualBound {
        upper: yh / yg,
        residual,
    })
}

/// The largest admissible λ on the segment `v_θ = θ v + (1 − θ) v_c`, `θ ∈ [0, 1]`, given
/// `kv = K v`, `kc = K v_c` (`K v_θ` is the same combination, no further operator
/// evaluation): `(λ, θ)`. The admissible set of `(v, λ)` is convex, so `λ_adm(v_θ)` is
/// concave in θ (−∞ where inadmissible, an interval containing θ = 0 when `v_c` is
/// admissible); golden-section search to 1e-12 in θ. A slip `v` whose rows are violated
/// by the far-field lag is thereby pulled towards an admissible `v_c` just enough:
/// the loss in λ is about (violation / margin of `v_c`) × λ.
fn admissible_on_segment(d: &LpData, kv: &[f64], kc: &[f64]) -> Option<(f64, f64)> {
    let at = |theta: f64| -> f64 {
        let kt: Vec<f64> = kv
            .iter()
            .zip(kc)
            .map(|(a, c)| theta * a + (1.0 - theta) * c)
            .collect();
        admissible_lambda(d, &kt).unwrap_or(f64::NEG_INFINITY)
    };
    let (f0, f1) = (at(0.0), at(1.0));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut y1, mut y2) = (at(x1), at(x2));
    while hi - lo > 1e-12 {
        // With −∞ on both probes the feasible interval lies left of x1.
        if y1 >= y2 {
            hi = x2;
            x2 = x1;
            y2 = y1;
            x1 = hi - g * (hi - lo);
            y1 = at(x1);
        } else {
            lo = x1;
            x1 = x2;
            y1 = y2;
            x2 = lo + g * (hi - lo);
            y2 = at(x2);
        }
    }
    [(f0, 0.0), (f1, 1.0), (y1, x1), (y2, x2)]
        .into_iter()
        .filter(|e| e.0 > f64::NEG_INFINITY)
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// Jacobi sweeps of [`repair_slip`] at most.
const REPAIR_SWEEPS: usize = 30;

/// Repair of an LP slip whose rows are violated by the far-field lag: Jacobi sweeps, each
/// moving every violated node's own slip (which shifts its `Q` by `k_jj δ` and leaves its
/// `P`, `D_jj = 0`) back inside its friction band at `lambda` (lowered, per sweep, to where
/// no band is empty), with the exact operator `apply` between sweeps; the segment search
/// of [`Lower`] then finds the admissible λ. Returns `(v, K [v; 0])`.
fn repair_slip(d: &LpData, v: &[f64], kv: &[f64], lambda: f64, ops: &Ops) -> (Vec<f64>, Vec<f64>) {
    let (apply, approx) = (ops.apply, ops.approx);
    let n = d.n;
    let tau_max = 1e-9 * d.fscale();
    let mut x = vec![0.0; 2 * n];
    x[..n].copy_from_slice(v);
    let mut kv = kv.to_vec();
    // Between sweeps `K x ≈ K x_ref + approx(x − x_ref)` with `x_ref` the last exact
    // evaluation (the FMM error then scales with the small correction only); one exact
    // evaluation when the sweeps stop and, if that moved the forces, a second round.
    let mut x_ref = x.clone();
    let mut kv_ref = kv.clone();
    let mut exact_rounds = 0;
    for _ in 0..REPAIR_SWEEPS {
        // Repair at the largest λ ≤ `lambda` at which every band is non-empty and every
        // node closed with the current forces (a critical node's band has zero width at
        // the LP optimum, so the lag alone can empty it at `lambda`).
        let mut lambda = lambda;
        for j in 0..n {
            let h = |t: usize| d.row(j, t, Some(&kv));
            let ((h0, g0), (h1, g1), (h2, g2)) = (h(0), h(1), h(2));
            if g0 + g1 > 0.0 {
                lambda = lambda.min((h0 + h1).max(0.0) / (g0 + g1));
            }
            if g2 > 0.0 {
                lambda = lambda.min(h2.max(0.0) / g2);
            }
        }
        let mut moved = false;
        for (j, xj) in x.iter_mut().enumerate().take(n) {
            let k = d.diag(j);
            let s: [f64; 2] = std::array::from_fn(|t| {
                let (h, g) = d.row(j, t, Some(&kv));
                h - lambda * g
            });
            let width = s[0] + s[1];
            if (s[0] >= 0.0 && s[1] >= 0.0) || width < 0.0 || k <= 0.0 {
                continue;
            }
            // Row 0 is fP − Q (falls by k δ), row 1 fP + Q (rises by k δ).
            let tau = (0.5 * width).min(tau_max);
            let delta = if s[0] < tau {
                (s[0] - tau) / k
            } else {
                (tau - s[1]) / k
            };
            *xj += delta;
            moved = true;
        }
        if !moved {
            if x == x_ref || exact_rounds == 2 {
                break;
            }
            kv = apply(&x);
            exact_rounds += 1;
            x_ref.clone_from(&x);
            kv_ref.clone_from(&kv);
            continue;
        }
        let dx: Vec<f64> = x.iter().zip(&x_ref).map(|(a, b)| a - b).collect();
        kv = approx(&dx).iter().zip(&kv_ref).map(|(a, b)| a + b).collect();
    }
    if x != x_ref {
        kv = apply(&x);
    }
    x.truncate(n);
    (x, kv)
}

/// The best certified lower bound of λ2 so far: `λ_adm(v)` of the best slip found on the
/// segments from the previous best (initially `v = 0`) and from `v = 0` to each LP's slip.
struct Lower {
    lambda: Option<f64>,
    v: Vec<f64>,
    kv: Vec<f64>,
}

impl Lower {
    fn new(n: usize) -> Lower {
        Lower {
            lambda: None,
            v: vec![0.0; n],
            kv: vec![0.0; 2 * n],
        }
    }

    /// Offer the slip `v` with `kv = K [v; 0]` from an LP at `lambda`: first repaired
    /// ([`repair_slip`]), then the segments are searched.
    fn offer(&mut self, d: &LpData, (v, kv): (&[f64], &[f64]), lambda: f64, ops: &Ops) {
        let (vr, kvr) = repair_slip(d, v, kv, lambda, ops);
        self.update(d, &vr, &kvr);
    }

    /// Offer the slip `v` with `kv = K [v; 0]`.
    fn update(&mut self, d: &LpData, v: &[f64], kv: &[f64]) {
        let zero = vec![0.0; kv.len()];
        let mut best: Option<(f64, f64, bool)> = None;
        // Until a first slip is accepted the best one is v = 0: one segment suffices.
        for from_best in [true, false].into_iter().filter(|&b| !b || self.lambda.is_some()) {
            let kc = if from_best { &self.kv } else { &zero };
            if let Some((l, theta)) = admissible_on_segment(d, kv, kc)
                && best.is_none_or(|b| l > b.0)
            {
                best = Some((l, theta, from_best));
            }
        }
        let Some((l, theta, from_best)) = best else { return };
        if self.lambda.is_some_and(|b| l <= b) {
            return;
        }
        let mix = |a: &[f64], c: &[f64], keep: bool| -> Vec<f64> {
            a.iter()
                .zip(c)
                .map(|(x, y)| theta * x + if keep { (1.0 - theta) * y } else { 0.0 })
                .collect()
        };
        self.v = mix(v, &self.v, from_best);
        self.kv = mix(kv, &self.kv, from_best);
        self.lambda = Some(l);
    }
}

/// The node with the smallest normal force `min_g P_j(g)` if it is at most 1e-9 of the
/// force scale (the bound is then separation-limited).
fn separation_node(d: &LpData, lambda: f64, kv: &[f64]) -> Option<usize> {
    let n = d.n;
    let tol = 1e-9 * d.fscale();
    (0..n)
        .map(|j| (j, d.f0[n + j] + kv[n + j] - lambda * d.f1[n + j].abs()))
        .filter(|&(_, p)| p <= tol)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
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
fn run(d: &LpData, op: Option<&SparseStiffness>, ops: &Ops, opts: &Lambda2Options) -> Lambda2Result {
    let apply = ops.apply;
    let t0 = Instant::now();
    let n = d.n;
    let mut res = empty_result(Lambda2Status::MaxIterations, n, String::new());
    let mut work: Vec<usize> = Vec::new();
    let mut far_rows: Vec<FarRow> = Vec::new();
    let mut far = vec![0.0; 2 * n];
    let mut qv = vec![0.0; n];
    // The last LP, with `K x` of its slip when that slip (and, with `gap > 0`, its
    // multipliers) already entered the bracket.
    let mut last: Option<(LpSolution, Option<Vec<f64>>)> = None;
    let mut lower = Lower::new(n);
    for _ in 0..opts.max_iter {
        let sol = match d.solve(&work, &far_rows, &far, &qv) {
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
            last = Some((sol, None));
            break;
        }
        let Some(op) = op else {
            res.status = Lambda2Status::Converged;
            last = Some((sol, None));
            break;
        };
        // True slacks with the far forces at the new v.
        let far_new = op.far_lagged(&sol.x);
        res.far_change = far_new
            .iter()
            .zip(&far)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / d.fscale();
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
        lower.offer(d, (&sol.x[..n], &kv), sol.lambda, ops);
        if opts.gap > 0.0
            && let Some(b) = dual_upper_bound(d, &sol.z, ops)
            && res.lambda_upper.is_none_or(|u| b.upper < u)
        {
            res.lambda_upper = Some(b.upper);
            res.dual_residual = Some(b.residual);
        }
        res.bracket_history.push([lower.lambda, res.lambda_upper]);
        if let (Some(lo), Some(up)) = (lower.lambda, res.lambda_upper)
            && up - lo <= opts.gap * up
        {
            res.status = Lambda2Status::Bracketed;
            last = Some((sol, Some(kv)));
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
        last = Some((sol, Some(kv)));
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
    if let Some((sol, offered)) = last
        && !matches!(res.status, Lambda2Status::Infeasible | Lambda2Status::LpFailed)
    {
        if res.status != Lambda2Status::Unbounded {
            res.lambda2 = Some(sol.lambda);
        }
        let offered_last = offered.is_some();
        let kv = offered.unwrap_or_else(|| {
            let kv = apply(&sol.x);
            lower.offer(d, (&sol.x[..n], &kv), sol.lambda, ops);
            kv
        });
        res.lambda_certified = lower.lambda;
        if res.status != Lambda2Status::Unbounded
            && !(offered_last && opts.gap > 0.0)
            && let Some(b) = dual_upper_bound(d, &sol.z, ops)
            && res.lambda_upper.is_none_or(|u| b.upper < u)
        {
            res.lambda_upper = Some(b.upper);
            res.dual_residual = Some(b.residual);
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
/// working-set LP. Errors: invalid options or loads.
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
    crate::loading::check_friction_and_scale(f, p0)?;
    let valid = (1e-14..=1e-3).contains(&opts.tol)
        && opts.max_iter != 0
        && opts.bind_tol > 0.0
        && opts.bind_tol <= 0.1
        && (0.0..1.0).contains(&opts.gap);
    if !valid {
        return Err(InputError::invalid(
            "lambda2 options",
            format!(
                "need 1e-14 ≤ tol ≤ 1e-3, max_iter ≥ 1, 0 < bind_tol ≤ 0.1 and 0 ≤ gap < 1, got {}, {}, {} and {}",
                opts.tol, opts.max_iter, opts.bind_tol, opts.gap
            ),
        ));
    }
    let op = SparseStiffness::new(
        set,
        mat,
        &SparseOptions {
            eps: opts.eps,
            leaf_target: opts.leaf_target,
        },
    )?;
    let n = set.len();
    let rows = (0..n)
        .map(|j| {
            let (cols, blocks) = op.near_row(j);
            let mut r: Vec<(usize, f64, f64)> = vec![(j, op.k(), 0.0)];
            r.extend(cols.iter().zip(blocks).map(|(&i, b)| (i as usize, b[0], b[2])));
            r
        })
        .collect();
    let d = LpData {
        n,
        k: op.k(),
        f: vec![f; n],
        f0: nodal_forces(set, &s0.scaled(p0)).as_slice().to_vec(),
        f1: nodal_forces(set, &s1.scaled(p0)).as_slice().to_vec(),
        rows,
        cracks: Some(set),
    };
    // Slacks and the certificate with the model's exact far field (direct O(N²) sums,
    // O(N) memory) up to DIRECT_MAX cracks, with the FMM beyond.
    let apply = |x: &[f64]| {
        if n <= DIRECT_MAX {
            op.apply_direct(x)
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
    let apply = |x: &[f64]| {
        let xv = nalgebra::DVector::from_column_slice(x);
        (ks * xv).as_slice().to_vec()
    };
    // A system may carry a non-symmetric stiffness: the dual certificate uses Kᵀ.
    let apply_t = |x: &[f64]| {
        let xv = nalgebra::DVector::from_column_slice(x);
        ks.tr_mul(&xv).as_slice().to_vec()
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
    use crate::loading::Stress;
    use crate::population::{PopulationSpec, generate};
    use crate::shakedown::{LpMethod, lambda2_bound};
    use rand::{Rng, SeedableRng};

    fn system(n: usize, seed: u64) -> FrictionSystem {
        let spec = PopulationSpec {
            n,
            mean_a: 0.1 / (n as f64).sqrt(),
            ..Default::default()
        };
        let set = generate(&spec, seed).unwrap().set;
        crate::test_support::standard_system(&set, &Stress::new(0.0, 1.0, 0.0))
    }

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
        let apply = |x: &[f64]| {
            let xv = nalgebra::DVector::from_column_slice(x);
            (ks * xv).as_slice().to_vec()
        };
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
