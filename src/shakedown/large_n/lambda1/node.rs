//! One node LP of the large-N λ1: the working-set LP of λ2 with the node's reversed width
//! row added and objective `min λ`, and its certified bracket (weak duality below, a
//! repaired witness above).

use super::super::*;

/// The node LP's solution: the LP of [`LpData::solve`] plus the width row's multiplier.
pub(crate) struct NodeSolution {
    pub(crate) sol: LpSolution,
    /// Multiplier of the reversed width row `−(row_j0 + row_j1) ≥ 0`.
    pub(crate) omega: f64,
}

/// Outcome of one node LP.
pub(crate) enum NodeOutcome {
    Solved(NodeSolution),
    /// The LP with the lagged far forces is infeasible; the solver's certificate (its
    /// multipliers of the 3N node rows, node j's rows effective) for [`node_dual_lower`].
    Infeasible(Vec<f64>),
    Failed(String),
}

/// Solve the node-`j` LP: the rows of [`LpData::assemble`] (exact rows for `work` with
/// their far rows, lagged far forces `far` for the others; all three rows per node) with
/// the reversed width row of node `j` (both of its friction rows tight, module doc of
/// [`crate::shakedown`]), objective `min λ + qvᵀ ṽ`. Variables as in [`LpData::assemble`].
pub(crate) fn solve_node(
    d: &LpData,
    j: usize,
    work: &[usize],
    far_rows: &[FarRow],
    far: &[f64],
    qv: &[f64],
) -> NodeOutcome {
    let n = d.n;
    let fs = d.fscale();
    let shape = LpShape {
        leave_implied: false,
        width_node: Some(j),
    };
    let lp = d.assemble((work, far_rows, far), shape);
    let (meq, wrow) = (lp.meq, lp.width_row.expect("the node LP has a width row"));
    let mut q = vec![0.0; lp.a.n];
    q[..n].copy_from_slice(qv);
    q[n] = 1.0;
    let t = Instant::now();
    let solver = match clarabel_lp(&lp.a, &q, &lp.b, (meq, 3 * n + 3), LP_TOL) {
        Ok(s) => s,
        Err(e) => return NodeOutcome::Failed(e),
    };
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            let mut y = sol.z[meq..meq + 3 * n].to_vec();
            y[3 * j] -= sol.z[wrow];
            y[3 * j + 1] -= sol.z[wrow];
            return NodeOutcome::Infeasible(y);
        }
        other => return NodeOutcome::Failed(format!("clarabel: {other:?}")),
    }
    let mut x = vec![0.0; 2 * n];
    for (xi, si) in x.iter_mut().zip(&sol.x[..n]) {
        *xi = si * fs / d.k;
    }
    NodeOutcome::Solved(NodeSolution {
        sol: LpSolution {
            lambda: sol.x[n],
            x,
            z: sol.z[meq..meq + 3 * n].to_vec(),
            s: sol.s[meq..meq + 3 * n].to_vec(),
            iterations: sol.iterations,
            seconds: t.elapsed().as_secs_f64(),
        },
        omega: sol.z[wrow],
    })
}

/// The effective multipliers of the 3N node rows of a node-`j` solution: the rows' own,
/// with the width row's `ω` subtracted from node j's rows 0 and 1 (it is minus their sum).
pub(crate) fn effective_multipliers(ns: &NodeSolution, j: usize) -> Vec<f64> {
    let mut y = ns.sol.z.clone();
    y[3 * j] -= ns.omega;
    y[3 * j + 1] -= ns.omega;
    y
}

/// A weak-duality lower bound of the node-`j` LP.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NodeDual {
    /// `λ1^(j) ≥ lower` (`+∞`: the node LP is infeasible).
    pub(crate) lower: f64,
    /// Relative stationarity residual, as [`DualBound::residual`].
    pub(crate) residual: f64,
}

/// Lower bound of `λ1^(j)` by weak duality, the node-LP analogue of
/// [`dual_upper_bound`]: multipliers `y` of the 3N node rows, `y_r ≥ 0` except node j's
/// rows 0 and 1 (equalities in the node LP: any sign), are corrected to exact stationarity
/// `(Kᵀ u(y))_v = 0` by the same `Δ` rule (added to a forward or backward row, which keeps
/// every sign condition), and then every feasible `(v, λ ≥ 0)` of the node LP satisfies
/// `0 ≤ Σ_r y_r (h_r(v) − λ g_r) = H − λ G` with `H = Σ y h⁰`, `G = Σ y g` (node j's rows
/// are zero, the others non-negative). Hence `λ ≥ H/G` if `G < 0`, the LP is infeasible
/// if `G ≥ 0 > H`, and only `λ ≥ 0` is known otherwise. `None` when the correction does not
/// reach [`DUAL_RESIDUAL_TOL`].
pub(crate) fn node_dual_lower(d: &LpData, z: &[f64], j: usize, ops: &Ops) -> Option<NodeDual> {
    let (yh, yg, residual) = stationary_dual_sums(d, z, Some(j), ops)?;
    if !(yh.is_finite() && yg.is_finite()) {
        return None;
    }
    let lower = if yg < 0.0 {
        (yh / yg).max(0.0)
    } else if yh < 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    Some(NodeDual { lower, residual })
}

/// Tolerance (relative to the force scale) of the witness check: the same as the
/// admissibility test of the λ2 bracket ([`admissible_lambda`]).
pub(crate) const WITNESS_TOL: f64 = 1e-9;

/// A certified witness of `λ1 ≤ λ1^(node) ≤ λ`: the slip `v` (input order), admissible at
/// `λ` with both friction rows of `node` tight there, evaluated with the model's operator.
pub(crate) struct Witness {
    pub(crate) lambda: f64,
    pub(crate) node: usize,
    pub(crate) v: Vec<f64>,
    pub(crate) kv: Vec<f64>,
}

/// The witness from an LP slip `v` (`kv = K [v; 0]`, exact): the slip is repaired
/// ([`repair_slip`] at the largest λ at which every band is non-empty, so that the node
/// whose band closes first is put on it and every violated node back inside its band),
/// then checked by [`witness_at`].
pub(crate) fn node_witness(d: &LpData, v: &[f64], kv: &[f64], ops: &Ops) -> Option<Witness> {
    let (vr, kvr) = repair_slip(d, v, kv, f64::INFINITY, ops);
    witness_at(d, vr, kvr)
}

/// The witness check of a slip `v` with its exact forces `kv`: at
/// `λ_w = min_i (h_i0 + h_i1)/(g_i0 + g_i1)` the band of the minimising node i has zero
/// width (both its rows tight, none wider), and the slip is a witness of `λ1 ≤ λ_w` if
/// every row is non-negative at `λ_w` to [`WITNESS_TOL`] of the force scale.
pub(crate) fn witness_at(d: &LpData, v: Vec<f64>, kv: Vec<f64>) -> Option<Witness> {
    let close = |i: usize| -> Option<f64> {
        let (h0, g0) = d.row(i, 0, Some(&kv));
        let (h1, g1) = d.row(i, 1, Some(&kv));
        let l = (h0 + h1) / (g0 + g1);
        (d.f[i] > 0.0 && g0 + g1 > 0.0 && l.is_finite() && l >= 0.0).then_some(l)
    };
    let (node, lambda) = (0..d.n)
        .filter_map(|i| close(i).map(|l| (i, l)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
    let tol = WITNESS_TOL * d.fscale();
    let ok = (0..d.n).into_par_iter().with_min_len(1024).all(|i| {
        (0..3).all(|t| {
            let (h, g) = d.row(i, t, Some(&kv));
            h - lambda * g >= -tol
        })
    });
    ok.then_some(Witness { lambda, node, v, kv })
}
