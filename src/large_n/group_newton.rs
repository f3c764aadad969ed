//! The step of one node group solved by an active-set (semismooth) Newton iteration on
//! the group's equations, instead of point over-relaxation (module doc of
//! [`super::groups`]).
//!
//! Inside a group the environment of node `j` is fixed except for the group's own nodes.
//! At the current iterate every node is solved by [`super::node_step`] against its
//! environment; that solve puts the node in one of three regimes at the step end:
//!
//! - *fixed*: closed and stuck (`w = 0`, `v` the node's stuck slip), or closed after
//!   an open part of the step (its end slip then taken as fixed for this iteration);
//! - *slipping*: closed, `Δv ≠ 0` and on the cone at the end: `Q_j ± f P_j = 0`
//!   (`+` for forward slip, Eq. 18–19), `w_j = 0`;
//! - *open*: `Q_j = 0`, `P_j = 0` (Eq. 16).
//!
//! The fixed nodes are set, then the linear equations of the other nodes (their rows of
//! the group stiffness, `r` unknowns) are solved exactly by a dense LU (`O(r³)`), and the
//! regimes are found again. The iteration stops when no node's [`super::node_step`]
//! solution differs from the iterate by more than the tolerance (the same test as the
//! point sweep, so the converged step is the same fixed point), or gives up after
//! [`NEWTON_MAX_ITER`] iterations (or a singular system) and leaves the iterate to the
//! point sweep. With the regimes right this takes one solve; a step usually changes
//! the regimes of a few nodes, so a group converges in two or three iterations where
//! point over-relaxation on a crack of `M` modes (condition number `M`) needs hundreds
//! of sweeps. Cost per iteration: `O(group nonzeros + r³)`.

use super::dense_lu::DenseLu;
use super::groups::NodeGroups;
use super::node_step::{NodeEnv, NodeLaw, node_step};

/// Groups with at least this many nodes are solved by the Newton iteration (smaller ones,
/// where point over-relaxation converges in a few sweeps, by the point sweep).
pub const NEWTON_MIN_NODES: usize = 8;

/// Newton iterations before the iteration gives the iterate to the point sweep.
pub const NEWTON_MAX_ITER: usize = 30;

/// The fixed data of one group's step problem (all global arrays, length 2N or N).
pub(super) struct GroupStep<'a> {
    /// The group structure.
    pub groups: &'a NodeGroups,
    /// The group solved.
    pub group: usize,
    /// Diagonal stiffness `k_j`.
    pub k: &'a [f64],
    /// Friction per node.
    pub friction: &'a [f64],
    /// External forces at the step end (2N).
    pub f: &'a [f64],
    /// Far field at the step end (2N).
    pub far: &'a [f64],
    /// Environment at the step start (2N).
    pub env: &'a [f64],
    /// Slips at the step start (N).
    pub v_start: &'a [f64],
    /// Move tolerance in force units (`tol × force scale`); a node has converged when its
    /// move times `k_j` is below it.
    pub force_tol: f64,
}

/// The iterate: state, near forces (`k x + near couplings`) and the accumulated change
/// of the group's nodes since the group was last passed to its neighbours.
pub(super) struct GroupState<'a> {
    /// `x = [v; w]` (2N).
    pub x: &'a mut [f64],
    /// Near forces (2N), kept consistent with `x` inside the group.
    pub near: &'a mut [f64],
    /// Accumulated moves (2N).
    pub acc: &'a mut [f64],
}

/// What [`newton_group`] did.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct NewtonOutcome {
    /// True if every node's solution equals the iterate to the tolerance.
    pub converged: bool,
    /// Node solves ([`node_step`] calls).
    pub node_solves: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Regime {
    Fixed,
    /// Slipping with `Q + s f P = 0`.
    Slip(f64),
    Open,
}

/// The factorised Newton matrix of a group for one set of regimes, kept for the next
/// visit of the group (the matrix depends only on the regimes: a group revisited in the
/// same step or the next with unchanged regimes pays `O(r²)` instead of `O(r³)`).
#[derive(Debug, Clone, Default)]
pub(super) struct GroupFactor {
    regime: Vec<Regime>,
    lu: DenseLu,
}

/// Solve the group's step (module doc). `local` is scratch of length N filled with
/// `u32::MAX`, restored on return.
pub(super) fn newton_group(
    p: &GroupStep,
    s: &mut GroupState,
    local: &mut [u32],
    factor: &mut GroupFactor,
) -> NewtonOutcome {
    let nodes = p.groups.nodes(p.group);
    let n = p.k.len();
    let m = nodes.len();
    for (l, &j) in nodes.iter().enumerate() {
        local[j as usize] = l as u32;
    }
    let mut out = NewtonOutcome::default();
    let mut regime = vec![Regime::Fixed; m];
    let mut target = vec![(0.0, 0.0); m];
    for _ in 0..NEWTON_MAX_ITER {
        // Solve every node against the current iterate; converged if none moves.
        let mut moved = false;
        for (l, &jj) in nodes.iter().enumerate() {
            let j = jj as usize;
            let k = p.k[j];
            let qb = p.f[j] + p.far[j] + s.near[j] - k * s.x[j];
            let pb = p.f[n + j] + p.far[n + j] + s.near[n + j] - k * s.x[n + j];
            let law = NodeLaw {
                k,
                friction: p.friction[j],
            };
            let env = NodeEnv {
                q: [p.env[j], qb],
                p: [p.env[n + j], pb],
            };
            let st = node_step(law, p.v_start[j], env);
            target[l] = (st.v, st.w);
            moved |= (st.v - s.x[j]).abs().max((st.w - s.x[n + j]).abs()) * k > p.force_tol;
            regime[l] = if st.w > 0.0 {
                Regime::Open
            } else if st.v - p.v_start[j] != 0.0 {
                let (q, pp) = (qb + k * st.v, pb.max(0.0));
                let fp = p.friction[j] * pp;
                let (fwd, bwd) = ((q + fp).abs(), (q - fp).abs());
                let on_cone = fwd.min(bwd) <= 1e-12 * (q.abs() + fp) + f64::MIN_POSITIVE;
                if !on_cone {
                    Regime::Fixed
                } else if fwd <= bwd {
                    Regime::Slip(1.0)
                } else {
                    Regime::Slip(-1.0)
                }
            } else {
                Regime::Fixed
            };
        }
        out.node_solves += m as u64;
        if !moved {
            // Take the last (sub-tolerance) moves, as the point sweep does.
            for (l, &j) in nodes.iter().enumerate() {
                set_node(p, s, j as usize, target[l]);
            }
            out.converged = true;
            break;
        }
        // Fixed values first (closed: w = 0; stuck: v from node_step).
        for (l, &jj) in nodes.iter().enumerate() {
            let j = jj as usize;
            match regime[l] {
                Regime::Fixed => set_node(p, s, j, target[l]),
                Regime::Slip(_) => set_node(p, s, j, (s.x[j], 0.0)),
                Regime::Open => {}
            }
        }
        if !linear_solve(p, s, local, &regime, factor) {
            break;
        }
    }
    for &j in nodes {
        local[j as usize] = u32::MAX;
    }
    out
}

/// Set node `j` to `(v, w)`, updating the near forces inside the group and `acc`.
fn set_node(p: &GroupStep, s: &mut GroupState, j: usize, (v, w): (f64, f64)) {
    let n = p.k.len();
    let (dv, dw) = (v - s.x[j], w - s.x[n + j]);
    if dv == 0.0 && dw == 0.0 {
        return;
    }
    move_node(p, s, j, dv, dw);
}

fn move_node(p: &GroupStep, s: &mut GroupState, j: usize, dv: f64, dw: f64) {
    let n = p.k.len();
    let k = p.k[j];
    s.x[j] += dv;
    s.x[n + j] += dw;
    s.near[j] += k * dv;
    s.near[n + j] += k * dw;
    s.acc[j] += dv;
    s.acc[n + j] += dw;
    let (cols, blocks) = p.groups.inner_row(j);
    for (&i, b) in cols.iter().zip(blocks) {
        let i = i as usize;
        s.near[i] += b[0] * dv + b[2] * dw;
        s.near[n + i] += b[1] * dv + b[3] * dw;
    }
}

/// One Newton solve of the slipping and open nodes' equations with the fixed nodes held
/// (module doc), the factorisation reused from `factor` when the regimes are the same.
/// False if the system is singular or the solution not finite.
fn linear_solve(
    p: &GroupStep,
    s: &mut GroupState,
    local: &[u32],
    regime: &[Regime],
    factor: &mut GroupFactor,
) -> bool {
    let nodes = p.groups.nodes(p.group);
    let n = p.k.len();
    // Unknown columns: v of slipping and open nodes, w of open nodes. Equation rows share
    // the numbering: node l's slip row at col_v[l] (Q + s f P), open rows Q at col_v[l],
    // P at col_w[l].
    const NONE: usize = usize::MAX;
    let mut col_v = vec![NONE; nodes.len()];
    let mut col_w = vec![NONE; nodes.len()];
    let mut r = 0;
    for (l, reg) in regime.iter().enumerate() {
        match reg {
            Regime::Fixed => {}
            Regime::Slip(_) => {
                col_v[l] = r;
                r += 1;
            }
            Regime::Open => {
                col_v[l] = r;
                col_w[l] = r + 1;
                r += 2;
            }
        }
    }
    if r == 0 {
        return true;
    }
    // Coefficients of Q_j and P_j in the equation rows of node l.
    let rows_of = |l: usize, dq: f64, dp: f64| -> [(usize, f64); 2] {
        match regime[l] {
            Regime::Fixed => [(NONE, 0.0), (NONE, 0.0)],
            Regime::Slip(sg) => [
                (col_v[l], dq + sg * p.friction[nodes[l] as usize] * dp),
                (NONE, 0.0),
            ],
            Regime::Open => [(col_v[l], dq), (col_w[l], dp)],
        }
    };
    let mut rhs = vec![0.0; r];
    for (l, &jj) in nodes.iter().enumerate() {
        let j = jj as usize;
        let q = p.f[j] + p.far[j] + s.near[j];
        let pp = p.f[n + j] + p.far[n + j] + s.near[n + j];
        for (row, c) in rows_of(l, q, pp) {
            if row != NONE {
                rhs[row] = -c;
            }
        }
    }
    if factor.regime != regime {
        let mut a = vec![0.0; r * r];
        for (l, &jj) in nodes.iter().enumerate() {
            let j = jj as usize;
            let k = p.k[j];
            // Column of unknown v_j / w_j: own diagonal and its effect on the group.
            for (col, is_w) in [(col_v[l], false), (col_w[l], true)] {
                if col == NONE {
                    continue;
                }
                let (dq, dp) = if is_w { (0.0, k) } else { (k, 0.0) };
                for (row, c) in rows_of(l, dq, dp) {
                    if row != NONE {
                        a[row * r + col] += c;
                    }
                }
                let (cols, blocks) = p.groups.inner_row(j);
                for (&i, b) in cols.iter().zip(blocks) {
                    let li = local[i as usize] as usize;
                    let (dq, dp) = if is_w { (b[2], b[3]) } else { (b[0], b[1]) };
                    for (row, c) in rows_of(li, dq, dp) {
                        if row != NONE {
                            a[row * r + col] += c;
                        }
                    }
                }
            }
        }
        factor.regime.clear();
        factor.regime.extend_from_slice(regime);
        if !factor.lu.factor(a, r) {
            factor.regime.clear();
            return false;
        }
    }
    if !factor.lu.solve(&mut rhs) || rhs.iter().any(|d| !d.is_finite()) {
        return false;
    }
    for (l, &jj) in nodes.iter().enumerate() {
        let dv = if col_v[l] != NONE { rhs[col_v[l]] } else { 0.0 };
        let dw = if col_w[l] != NONE { rhs[col_w[l]] } else { 0.0 };
        if dv != 0.0 || dw != 0.0 {
            move_node(p, s, jj as usize, dv, dw);
        }
    }
    true
}
