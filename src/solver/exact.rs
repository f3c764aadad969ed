//! Exact event-driven solver (Section 4.1, after Klarbring & Björkman 1988; Bertocchi 2008).
//!
//! Within a *piece* of constant state set (each node open, stick, slip+ or slip−) the
//! system is linear, so `x(t)` and the forces `R(t) = F(t) + Ks x(t)` are affine in the
//! load parameter `t` of the segment. The solver
//!
//! 1. finds the rates `ẋ` of the current piece from the *equality set* `U` (slip and
//!    open nodes; stuck nodes have `ẋ = 0`): for each slip node `Q̇_j + s_j f_j Ṗ_j = 0`
//!    (unknown `v̇_j`, `s_j = ±1` the slip direction), for each open node
//!    `Q̇_j = Ṗ_j = 0` (unknowns `v̇_j, ẇ_j`). The inverse of this |U|×|U| system is
//!    kept up to date by bordering / Schur-complement updates, so each event costs
//!    O(|U|²), not a fresh 2N×2N solve;
//! 2. finds the next event exactly: a stuck node reaching `|Q| = fP`, a slipping node
//!    reaching `P = 0`, an open node reaching `w = 0`;
//! 3. at the event, solves the *rate problem* of the critical nodes as an LCP (Lemke),
//!    with the other slip/open nodes condensed out:
//!    a node on the forward-slip boundary has `z = s v̇ ≥ 0 ⊥ s Q̇ + f Ṗ ≥ 0`; a node at
//!    the apex (`P = w = 0`) has `(ẇ, v̇⁺, v̇⁻) ≥ 0 ⊥ (Ṗ, Q̇ + fṖ, fṖ − Q̇) ≥ 0`.
//!    Uniqueness of the resulting rates is proven by enumerating every complementary
//!    solution (small problems) or by positive definiteness of the symmetric part of
//!    the LCP matrix (a P-matrix); otherwise the event is counted as *unverified*
//!    ([`Exact::unverified_events`]). No solution, or several solutions with different
//!    rates, stops the run with a [`SegmentFailure`] naming the nodes;
//! 4. checks that no other node violates its laws with the new rates (a slipping node
//!    whose slip would reverse, a boundary node moving outwards); such nodes join the
//!    critical set and the rate problem is solved again.
//!
//! Dissipation per piece is exact: `−Σ_j v̇_j (Q_j(t_a) + Q_j(t_b))/2 (t_b − t_a)` for
//! affine `Q`.

use super::{Evolver, NodeState, SegmentFailure, SegmentReport, TraceRow, TraceSink};
use crate::lcp::{LcpStatus, LemkeOptions, lemke};
use crate::system::FrictionSystem;
use nalgebra::{DMatrix, DVector};

/// Settings of the exact solver.
#[derive(Debug, Clone)]
pub struct ExactOptions {
    /// Relative tolerance for "on the boundary" (times the force scale for forces,
    /// times force scale / k for displacements). Default 1e-10; valid 1e-14 ..= 1e-4.
    pub gap_tol: f64,
    /// Cap on events per straight segment. Default 200 N + 1000; must be ≥ 1.
    pub max_events: Option<usize>,
    /// Rate problems (each independent block of them) whose symmetric part is not
    /// positive definite (so not provably a P-matrix; always the case at the apex) are
    /// checked for uniqueness by enumerating every combination of node modes
    /// (stick/slip, or open/stick/slip± at the apex) when there are at most
    /// `2^enumerate_max` combinations; larger ones count as unverified.
    /// Default 12; valid 0 ..= 16.
    pub enumerate_max: usize,
    /// Rebuild the equality-set inverse from scratch after this many updates (it is also
    /// rebuilt whenever the equalities it solves show a residual above 1e-10 of the rate
    /// scale). Default 400; must be ≥ 1.
    pub refresh_every: usize,
}

impl Default for ExactOptions {
    fn default() -> Self {
        ExactOptions {
            gap_tol: 1e-10,
            max_events: None,
            enumerate_max: 12,
            refresh_every: 400,
        }
    }
}

impl ExactOptions {
    /// Check the ranges stated on each field.
    pub fn validate(&self) -> Result<(), crate::error::InputError> {
        if !(1e-14..=1e-4).contains(&self.gap_tol) {
            return Err(crate::error::InputError::invalid(
                "gap_tol",
                format!("must satisfy 1e-14 ≤ gap_tol ≤ 1e-4, got {}", self.gap_tol),
            ));
        }
        if self.enumerate_max > 16 || self.refresh_every == 0 || self.max_events == Some(0) {
            return Err(crate::error::InputError::invalid(
                "exact solver options",
                "need enumerate_max ≤ 16, refresh_every ≥ 1, max_events ≥ 1",
            ));
        }
        Ok(())
    }
}

/// A row combination `c1 e_{i1} + c2 e_{i2}` of the force vector.
#[derive(Debug, Clone, Copy)]
struct Row {
    i1: usize,
    c1: f64,
    i2: usize,
    c2: f64,
}

impl Row {
    fn single(i: usize) -> Self {
        Row {
            i1: i,
            c1: 1.0,
            i2: i,
            c2: 0.0,
        }
    }
    fn dot(&self, v: &DVector<f64>) -> f64 {
        self.c1 * v[self.i1] + self.c2 * v[self.i2]
    }
    fn dot_col(&self, ks: &DMatrix<f64>, col: usize) -> f64 {
        self.c1 * ks[(self.i1, col)] + self.c2 * ks[(self.i2, col)]
    }
}

/// One equality of the equality set: unknown dof `col`, equation `row · Ṙ = 0`.
#[derive(Debug, Clone, Copy)]
struct Pair {
    node: usize,
    col: usize,
    row: Row,
}

/// The equality set with an explicit inverse of `G[r][c] = row_r · Ks[:, col_c]`.
#[derive(Debug, Clone)]
struct EqSet {
    pairs: Vec<Pair>,
    inv: DMatrix<f64>,
    updates: usize,
}

struct Singular;

impl EqSet {
    fn empty() -> Self {
        EqSet {
            pairs: Vec::new(),
            inv: DMatrix::zeros(0, 0),
            updates: 0,
        }
    }

    fn g(&self, ks: &DMatrix<f64>, r: &Pair, c: &Pair) -> f64 {
        r.row.dot_col(ks, c.col)
    }

    fn rebuild(&mut self, ks: &DMatrix<f64>) -> Result<(), Singular> {
        let m = self.pairs.len();
        let g = DMatrix::from_fn(m, m, |r, c| self.g(ks, &self.pairs[r], &self.pairs[c]));
        self.inv = invert(g)?;
        self.updates = 0;
        Ok(())
    }

    /// Bordering update: append `new` pairs. With `G' = [[G, b], [c, d]]` and the Schur
    /// complement `S = d − c G⁻¹ b`:
    /// `G'⁻¹ = [[G⁻¹ + G⁻¹b S⁻¹ cG⁻¹, −G⁻¹b S⁻¹], [−S⁻¹ cG⁻¹, S⁻¹]]`, O(m² k) in place.
    fn add(&mut self, ks: &DMatrix<f64>, new: &[Pair], refresh_every: usize) -> Result<(), Singular> {
        if new.is_empty() {
            return Ok(());
        }
        let m = self.pairs.len();
        let k = new.len();
        if m == 0 || self.updates >= refresh_every {
            self.pairs.extend_from_slice(new);
            return self.rebuild(ks);
        }
        let b = DMatrix::from_fn(m, k, |r, c| self.g(ks, &self.pairs[r], &new[c]));
        let c = DMatrix::from_fn(k, m, |r, cc| self.g(ks, &new[r], &self.pairs[cc]));
        let d = DMatrix::from_fn(k, k, |r, cc| self.g(ks, &new[r], &new[cc]));
        let mut inv_b = DMatrix::zeros(m, k);
        for t in 0..k {
            let col = mat_vec(&self.inv, b.column(t).as_slice());
            inv_b.column_mut(t).copy_from_slice(&col);
        }
        let mut c_inv = DMatrix::zeros(k, m);
        for t in 0..k {
            let row: Vec<f64> = c.row(t).iter().copied().collect();
            let v = vec_mat(&row, &self.inv);
            for (j, x) in v.into_iter().enumerate() {
                c_inv[(t, j)] = x;
            }
        }
        let s_inv = invert(d - &c * &inv_b)?;
        let left = &inv_b * &s_inv; // G⁻¹b S⁻¹, m×k
        let bottom = &s_inv * &c_inv; // S⁻¹ cG⁻¹, k×m
        for t in 0..k {
            self.inv.ger(1.0, &left.column(t), &c_inv.row(t).transpose(), 1.0);
        }
        let inv = std::mem::replace(&mut self.inv, DMatrix::zeros(0, 0));
        let mut inv = inv.resize(m + k, m + k, 0.0);
        inv.view_mut((0, m), (m, k)).copy_from(&(-left));
        inv.view_mut((m, 0), (k, m)).copy_from(&(-bottom));
        inv.view_mut((m, m), (k, k)).copy_from(&s_inv);
        self.inv = inv;
        self.pairs.extend_from_slice(new);
        self.updates += 1;
        Ok(())
    }

    /// Schur-complement downdate: drop every pair of `node`. The dropped slots are swapped
    /// to the end (rows and columns of the inverse together), then the inverse of the kept
    /// block is `P − Q T⁻¹ R` with the blocks of the old inverse, O(m² k) in place.
    fn remove_node(&mut self, ks: &DMatrix<f64>, node: usize, refresh_every: usize) -> Result<(), Singular> {
        let k = self.pairs.iter().filter(|p| p.node == node).count();
        if k == 0 {
            return Ok(());
        }
        let m = self.pairs.len();
        if m == k || self.updates >= refresh_every {
            self.pairs.retain(|p| p.node != node);
            return self.rebuild(ks);
        }
        // Move the dropped slots to positions m-k..m.
        let mut end = m;
        let mut s = 0;
        while s < end {
            if self.pairs[s].node == node {
                end -= 1;
                if s != end {
                    self.pairs.swap(s, end);
                    self.inv.swap_rows(s, end);
                    self.inv.swap_columns(s, end);
                }
            } else {
                s += 1;
            }
        }
        let keep = m - k;
        let q = self.inv.view((0, keep), (keep, k)).clone_owned();
        let r = self.inv.view((keep, 0), (k, keep)).clone_owned();
        let t_inv = invert(self.inv.view((keep, keep), (k, k)).clone_owned())?;
        let qt = &q * &t_inv;
        let inv = std::mem::replace(&mut self.inv, DMatrix::zeros(0, 0));
        let mut inv = inv.resize(keep, keep, 0.0);
        for t in 0..k {
            inv.ger(-1.0, &qt.column(t), &r.row(t).transpose(), 1.0);
        }
        self.inv = inv;
        self.pairs.truncate(keep);
        self.updates += 1;
        Ok(())
    }

    /// `−G⁻¹ (row_r · v)_r`.
    fn solve_neg(&self, rhs: impl Fn(&Row) -> f64) -> DVector<f64> {
        let b: Vec<f64> = self.pairs.iter().map(|p| -rhs(&p.row)).collect();
        DVector::from_vec(mat_vec(&self.inv, &b))
    }
}

/// `A b` for square column-major `A`, as axpys over contiguous columns.
fn mat_vec(a: &DMatrix<f64>, b: &[f64]) -> Vec<f64> {
    let m = a.nrows();
    let mut out = vec![0.0; m];
    if m == 0 {
        return out;
    }
    for (col, &bj) in a.as_slice().chunks_exact(m).zip(b) {
        if bj != 0.0 {
            for (o, x) in out.iter_mut().zip(col) {
                *o += bj * x;
            }
        }
    }
    out
}

/// `cᵀ A` for square column-major `A`, as dot products with contiguous columns.
fn vec_mat(c: &[f64], a: &DMatrix<f64>) -> Vec<f64> {
    let m = a.nrows();
    if m == 0 {
        return Vec::new();
    }
    a.as_slice()
        .chunks_exact(m)
        .map(|col| col.iter().zip(c).map(|(x, y)| x * y).sum())
        .collect()
}

fn invert(m: DMatrix<f64>) -> Result<DMatrix<f64>, Singular> {
    let n = m.nrows();
    if n == 0 {
        return Ok(m);
    }
    let scale = m.amax();
    let lu = m.lu();
    let u = lu.u();
    if u.diagonal()
        .iter()
        .any(|d| d.abs() <= 1e-13 * scale || d.is_nan())
    {
        return Err(Singular);
    }
    lu.try_inverse().ok_or(Singular)
}

/// Critical-node kinds in a rate problem.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// Closed, at the slip boundary in direction `s`: `z = s v̇ ⊥ s Q̇ + f Ṗ`.
    SlipBoundary(f64),
    /// At the apex with friction: `(ẇ, v̇⁺, v̇⁻) ⊥ (Ṗ, Q̇ + fṖ, fṖ − Q̇)`.
    Apex,
    /// At the apex, frictionless (shear stays in the equality set): `ẇ ⊥ Ṗ`.
    ApexNormal,
}

/// One LCP column / row pair: unknown `sign · ẋ[dof]`, complementary `row · Ṙ`.
#[derive(Debug, Clone, Copy)]
struct Comp {
    node: usize,
    dof: usize,
    sign: f64,
    row: Row,
}

/// The exact event-driven solver for one [`FrictionSystem`].
pub struct Exact<'a> {
    sys: &'a FrictionSystem,
    opts: ExactOptions,
    states: Vec<NodeState>,
    eq: EqSet,
    total_dissipation: f64,
    events: usize,
    lcp_solves: usize,
    unverified: usize,
    max_lcp: usize,
    rebuilds: usize,
    k: f64,
}

impl<'a> Exact<'a> {
    /// A solver with default options.
    pub fn new(sys: &'a FrictionSystem) -> Self {
        Self::with_options(sys, ExactOptions::default())
    }

    /// A solver with the given options (see [`ExactOptions::validate`]).
    pub fn with_options(sys: &'a FrictionSystem, opts: ExactOptions) -> Self {
        Exact {
            sys,
            opts,
            states: vec![NodeState::Stick; sys.n()],
            eq: EqSet::empty(),
            total_dissipation: 0.0,
            events: 0,
            lcp_solves: 0,
            unverified: 0,
            max_lcp: 0,
            rebuilds: 0,
            k: sys.k_scale(),
        }
    }

    /// Events processed so far (all segments).
    pub fn events(&self) -> usize {
        self.events
    }

    /// Rate problems solved so far.
    pub fn lcp_solves(&self) -> usize {
        self.lcp_solves
    }

    /// Rate problems whose uniqueness could not be proven (too large to enumerate and
    /// not a P-matrix by the positive-definite test). Zero in all tests shipped.
    pub fn unverified_events(&self) -> usize {
        self.unverified
    }

    /// Times the equality-set inverse had to be rebuilt because of drift.
    pub fn drift_rebuilds(&self) -> usize {
        self.rebuilds
    }

    /// Largest rate problem (complementarity pairs) met.
    pub fn max_lcp_size(&self) -> usize {
        self.max_lcp
    }

    /// Current node states.
    pub fn states(&self) -> &[NodeState] {
        &self.states
    }

    fn n(&self) -> usize {
        self.sys.n()
    }

    /// Equality pairs of node `j` in state `st` (empty for a stuck node).
    fn pairs_of(&self, j: usize, st: NodeState) -> Vec<Pair> {
        let n = self.n();
        let f = self.sys.friction[j];
        match st {
            NodeState::Open => vec![
                Pair {
                    node: j,
                    col: j,
                    row: Row::single(j),
                },
                Pair {
                    node: j,
                    col: n + j,
                    row: Row::single(n + j),
                },
            ],
            NodeState::SlipPos | NodeState::SlipNeg => {
                let s = if st == NodeState::SlipPos { 1.0 } else { -1.0 };
                vec![Pair {
                    node: j,
                    col: j,
                    row: Row {
                        i1: j,
                        c1: 1.0,
                        i2: n + j,
                        c2: s * f,
                    },
                }]
            }
            NodeState::Stick => Vec::new(),
        }
    }

    fn singular(&self, g: f64, nodes: Vec<usize>) -> SegmentFailure {
        SegmentFailure::LcpFailed {
            g,
            message: format!(
                "the equality system of the slipping/open nodes is singular near nodes {nodes:?} (ill-posed rate problem)"
            ),
        }
    }

    /// Rates `ẋ` from the equality set (stuck nodes fixed).
    fn rates(&self, df: &DVector<f64>) -> DVector<f64> {
        let u = self.eq.solve_neg(|r| r.dot(df));
        let mut xdot = DVector::zeros(2 * self.n());
        for (p, val) in self.eq.pairs.iter().zip(u.iter()) {
            xdot[p.col] = *val;
        }
        xdot
    }

    /// `Ṙ = df + Ks ẋ` using the sparsity of `ẋ`.
    fn force_rates(&self, df: &DVector<f64>, xdot: &DVector<f64>) -> DVector<f64> {
        let mut r = df.clone();
        for (c, &xd) in xdot.iter().enumerate() {
            if xd != 0.0 {
                r.axpy(xd, &self.sys.stiffness.column(c), 1.0);
            }
        }
        r
    }

    /// Solve the rate problem for `crit` (plus any node found inconsistent), update the
    /// states and the equality set, and return `(ẋ, Ṙ)`.
    #[allow(clippy::too_many_arguments)]
    fn resolve(
        &mut self,
        mut crit: Vec<usize>,
        df: &DVector<f64>,
        x: &DVector<f64>,
        r: &DVector<f64>,
        tol_f: f64,
        tol_x: f64,
        g: f64,
    ) -> Result<(DVector<f64>, DVector<f64>), SegmentFailure> {
        let n = self.n();
        let ks = &self.sys.stiffness;
        let rate_scale = df.amax().max(f64::MIN_POSITIVE);
        let tol_rate = 1e-9 * rate_scale;
        let tol_vrate = tol_rate / self.k;
        let every = self.opts.refresh_every;
        let mut in_crit = vec![false; n];
        loop {
            crit.sort_unstable();
            crit.dedup();
            for &j in &crit {
                in_crit[j] = true;
                if self.eq.remove_node(ks, j, every).is_err() {
                    return Err(self.singular(g, vec![j]));
                }
            }
            // Classify the critical nodes from the current forces.
            let mut comps: Vec<Comp> = Vec::new();
            let mut kinds: Vec<(usize, Kind, usize)> = Vec::new(); // node, kind, first comp
            let mut extra_eq: Vec<Pair> = Vec::new();
            let mut fixed: Vec<(usize, NodeState)> = Vec::new();
            for &j in &crit {
                let f = self.sys.friction[j];
                let (q, p, w) = (r[j], r[n + j], x[n + j]);
                if w > tol_x {
                    fixed.push((j, NodeState::Open));
                    continue;
                }
                if f == 0.0 {
                    // Frictionless: the shear is always an equality (Q = 0).
                    let shear = self.pairs_of(j, NodeState::SlipPos)[0];
                    extra_eq.push(shear);
                    if p <= tol_f {
                        kinds.push((j, Kind::ApexNormal, comps.len()));
                        comps.push(Comp {
                            node: j,
                            dof: n + j,
                            sign: 1.0,
                            row: Row::single(n + j),
                        });
                    } else {
                        fixed.push((j, NodeState::SlipPos));
                    }
                    continue;
                }
                if p <= tol_f {
                    kinds.push((j, Kind::Apex, comps.len()));
                    comps.push(Comp {
                        node: j,
                        dof: n + j,
                        sign: 1.0,
                        row: Row::single(n + j),
                    });
                    for s in [1.0, -1.0] {
                        comps.push(Comp {
                            node: j,
                            dof: j,
                            sign: s,
                            row: Row {
                                i1: j,
                                c1: s,
                                i2: n + j,
                                c2: f,
                            },
                        });
                    }
                } else if q + f * p <= tol_f || f * p - q <= tol_f {
                    let s = if q + f * p <= f * p - q { 1.0 } else { -1.0 };
                    kinds.push((j, Kind::SlipBoundary(s), comps.len()));
                    comps.push(Comp {
                        node: j,
                        dof: j,
                        sign: s,
                        row: Row {
                            i1: j,
                            c1: s,
                            i2: n + j,
                            c2: f,
                        },
                    });
                } else {
                    fixed.push((j, NodeState::Stick));
                }
            }
            if self.eq.add(ks, &extra_eq, every).is_err() {
                return Err(self.singular(g, crit.clone()));
            }
            // Condensed LCP: ẋ_U = u0 + Σ_e u_e z_e, y = q + M z.
            let z = if comps.is_empty() {
                DVector::zeros(0)
            } else {
                self.solve_rate_lcp(&comps, df, g)?
            };
            // Remove the temporary frictionless shear pairs, then install the new states.
            for p in &extra_eq {
                if self.eq.remove_node(ks, p.node, every).is_err() {
                    return Err(self.singular(g, vec![p.node]));
                }
            }
            let ztol = 1e-9 * rate_scale / self.k;
            for &(j, kind, c0) in &kinds {
                let st = match kind {
                    Kind::SlipBoundary(s) => {
                        if z[c0] > ztol {
                            if s > 0.0 {
                                NodeState::SlipPos
                            } else {
                                NodeState::SlipNeg
                            }
                        } else {
                            NodeState::Stick
                        }
                    }
                    Kind::Apex => {
                        let net = z[c0 + 1] - z[c0 + 2];
                        if z[c0] > ztol {
                            NodeState::Open
                        } else if net > ztol {
                            NodeState::SlipPos
                        } else if net < -ztol {
                            NodeState::SlipNeg
                        } else {
                            NodeState::Stick
                        }
                    }
                    Kind::ApexNormal => {
                        if z[c0] > ztol {
                            NodeState::Open
                        } else {
                            NodeState::SlipPos
                        }
                    }
                };
                fixed.push((j, st));
            }
            let mut new_pairs = Vec::new();
            for &(j, st) in &fixed {
                // Frictionless closed nodes carry their shear equality in the SlipPos pair.
                let st_eff = if self.sys.friction[j] == 0.0 && st == NodeState::Stick {
                    NodeState::SlipPos
                } else {
                    st
                };
                self.states[j] = st_eff;
                new_pairs.extend(self.pairs_of(j, st_eff));
            }
            if self.eq.add(ks, &new_pairs, every).is_err() {
                return Err(self.singular(g, crit.clone()));
            }
            let mut xdot = self.rates(df);
            let mut rdot = self.force_rates(df, &xdot);
            // The inverse is updated, not refactorised: check the equalities it solves and
            // rebuild it from scratch if round-off has drifted (rarely needed).
            let eq_res = self
                .eq
                .pairs
                .iter()
                .map(|p| p.row.dot(&rdot).abs())
                .fold(0.0, f64::max);
            if eq_res > 1e-10 * rate_scale {
                if self.eq.rebuild(ks).is_err() {
                    return Err(self.singular(g, crit.clone()));
                }
                self.rebuilds += 1;
                xdot = self.rates(df);
                rdot = self.force_rates(df, &xdot);
            }
            // Frictionless slip direction is only a label.
            for j in 0..n {
                if self.sys.friction[j] == 0.0 && self.states[j] != NodeState::Open {
                    self.states[j] = if xdot[j] < 0.0 {
                        NodeState::SlipNeg
                    } else {
                        NodeState::SlipPos
                    };
                }
            }
            // Consistency of every node outside the critical set.
            let mut violators = Vec::new();
            for j in 0..n {
                if in_crit[j] {
                    continue;
                }
                let f = self.sys.friction[j];
                let (q, p, w) = (r[j], r[n + j], x[n + j]);
                let (qd, pd, vd, wd) = (rdot[j], rdot[n + j], xdot[j], xdot[n + j]);
                let bad = match self.states[j] {
                    NodeState::Stick => {
                        (q + f * p <= tol_f && qd + f * pd < -tol_rate)
                            || (f * p - q <= tol_f && f * pd - qd < -tol_rate)
                    }
                    NodeState::SlipPos | NodeState::SlipNeg if f == 0.0 => p <= tol_f && pd < -tol_rate,
                    NodeState::SlipPos => vd < -tol_vrate || (p <= tol_f && pd < -tol_rate),
                    NodeState::SlipNeg => vd > tol_vrate || (p <= tol_f && pd < -tol_rate),
                    NodeState::Open => w <= tol_x && wd < -tol_vrate,
                };
                if bad {
                    violators.push(j);
                }
            }
            if violators.is_empty() {
                // Clean round-off: stuck nodes have exactly zero rates.
                for j in 0..n {
                    if self.states[j] == NodeState::Stick {
                        xdot[j] = 0.0;
                        xdot[n + j] = 0.0;
                    }
                }
                return Ok((xdot, rdot));
            }
            crit.extend(violators);
        }
    }

    /// Build and solve the condensed rate LCP for `comps`; prove uniqueness of the
    /// resulting rates where possible.
    fn solve_rate_lcp(
        &mut self,
        comps: &[Comp],
        df: &DVector<f64>,
        g: f64,
    ) -> Result<DVector<f64>, SegmentFailure> {
        let ks = &self.sys.stiffness;
        let m = comps.len();
        let u0 = self.eq.solve_neg(|r| r.dot(df));
        let ue: Vec<DVector<f64>> = comps
            .iter()
            .map(|c| self.eq.solve_neg(|r| c.sign * r.dot_col(ks, c.dof)))
            .collect();
        // lk[l][p] = row_l · Ks[:, col_p] for the equality pairs p.
        let lk: Vec<Vec<f64>> = comps
            .iter()
            .map(|l| self.eq.pairs.iter().map(|p| l.row.dot_col(ks, p.col)).collect())
            .collect();
        let dotv = |a: &[f64], b: &DVector<f64>| a.iter().zip(b.iter()).map(|(x, y)| x * y).sum::<f64>();
        let q = DVector::from_fn(m, |l, _| comps[l].row.dot(df) + dotv(&lk[l], &u0));
        let mm = DMatrix::from_fn(m, m, |l, e| {
            dotv(&lk[l], &ue[e]) + comps[e].sign * comps[l].row.dot_col(ks, comps[e].dof)
        });
        self.lcp_solves += 1;
        self.max_lcp = self.max_lcp.max(m);
        let nodes = || {
            let mut v: Vec<usize> = comps.iter().map(|c| c.node).collect();
            v.dedup();
            v
        };
        let sol = lemke(&mm, &q, &LemkeOptions::default());
        match sol.status {
            LcpStatus::Solved => {}
            LcpStatus::RayTermination => return Err(SegmentFailure::NoRateSolution { g, nodes: nodes() }),
            other => {
                return Err(SegmentFailure::LcpFailed {
                    g,
                    message: format!("Lemke on the rate problem of nodes {:?}: {other:?}", nodes()),
                });
            }
        }
        // Net rate map: z ↦ ẋ on U and on the critical dofs.
        let net = |z: &DVector<f64>| -> Vec<f64> {
            let mut out: Vec<f64> = (0..self.eq.pairs.len())
                .map(|p| (0..m).map(|e| ue[e][p] * z[e]).sum())
                .collect();
            let mut crit_dofs: Vec<(usize, f64)> = Vec::new();
            for (e, c) in comps.iter().enumerate() {
                match crit_dofs.iter_mut().find(|(d, _)| *d == c.dof) {
                    Some((_, v)) => *v += c.sign * z[e],
                    None => crit_dofs.push((c.dof, c.sign * z[e])),
                }
            }
            out.extend(crit_dofs.into_iter().map(|(_, v)| v));
            out
        };
        let rate_tol = 1e-7 * (df.amax() / self.k).max(f64::MIN_POSITIVE);
        let base = net(&sol.z);
        for block in blocks(&mm, comps) {
            let sub: Vec<usize> = block.iter().flat_map(|g| g.clone()).collect();
            // A block whose symmetric part is positive definite is a P-matrix: unique.
            let mb = mm.select_rows(&sub).select_columns(&sub);
            if ((&mb + mb.transpose()) * 0.5).cholesky().is_some() {
                continue;
            }
            match enumerate_modes(&mm, &q, &block, self.opts.enumerate_max) {
                Some(sols) => {
                    for zb in sols {
                        let mut z = sol.z.clone();
                        for (&e, v) in sub.iter().zip(zb.iter()) {
                            z[e] = *v;
                        }
                        let other = net(&z);
                        if base.iter().zip(&other).any(|(a, b)| (a - b).abs() > rate_tol) {
                            let mut nodes: Vec<usize> = sub.iter().map(|&e| comps[e].node).collect();
                            nodes.dedup();
                            return Err(SegmentFailure::AmbiguousRate { g, nodes });
                        }
                    }
                }
                None => self.unverified += 1,
            }
        }
        Ok(sol.z)
    }

    /// Classify each node from `x` and `R`: interior ones get their state, boundary ones
    /// are returned as critical.
    fn classify(&mut self, x: &DVector<f64>, r: &DVector<f64>, tol_f: f64, tol_x: f64) -> Vec<usize> {
        let n = self.n();
        let mut crit = Vec::new();
        for j in 0..n {
            let f = self.sys.friction[j];
            let (q, p, w) = (r[j], r[n + j], x[n + j]);
            if w > tol_x {
                self.states[j] = NodeState::Open;
            } else if p > tol_f && f > 0.0 && q.abs() < f * p - tol_f {
                self.states[j] = NodeState::Stick;
            } else if p > tol_f && f == 0.0 {
                self.states[j] = NodeState::SlipPos;
            } else {
                crit.push(j);
            }
        }
        crit
    }
}

impl Evolver for Exact<'_> {
    fn segment(
        &mut self,
        x: &mut DVector<f64>,
        fa: &DVector<f64>,
        fb: &DVector<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure> {
        let n = self.n();
        let ks = &self.sys.stiffness;
        let df = fb - fa;
        let mut report = SegmentReport::zeros(n);
        report.note_opening(x.as_slice());
        let fscale = fa.amax().max(fb.amax()).max(f64::MIN_POSITIVE);
        let tol_f = self.opts.gap_tol * fscale;
        let tol_x = tol_f / self.k;
        let max_events = self.opts.max_events.unwrap_or(200 * n + 1000);
        let mut r = fa + ks * &*x;
        if df.amax() == 0.0 {
            return Ok(report);
        }
        // Fresh equality set for the segment's classification.
        let crit = self.classify(x, &r, tol_f, tol_x);
        self.eq = EqSet::empty();
        let mut pairs = Vec::new();
        for j in 0..n {
            if !crit.contains(&j) {
                pairs.extend(self.pairs_of(j, self.states[j]));
            }
        }
        self.eq.pairs = pairs;
        if self.eq.rebuild(ks).is_err() {
            return Err(self.singular(ga, Vec::new()));
        }
        let mut crit = crit;
        let mut t = 0.0;
        loop {
            let g_here = ga + t * (gb - ga);
            let (xdot, rdot) = self.resolve(crit, &df, x, &r, tol_f, tol_x, g_here)?;
            // Next event: smallest positive crossing time of a gap function.
            let mut hits: Vec<(f64, usize)> = Vec::new();
            for j in 0..n {
                let f = self.sys.friction[j];
                let gaps: [(f64, f64); 2] = match self.states[j] {
                    NodeState::Stick => [
                        (r[j] + f * r[n + j], rdot[j] + f * rdot[n + j]),
                        (f * r[n + j] - r[j], f * rdot[n + j] - rdot[j]),
                    ],
                    NodeState::SlipPos | NodeState::SlipNeg => [(r[n + j], rdot[n + j]), (1.0, 0.0)],
                    NodeState::Open => [(x[n + j], xdot[n + j]), (1.0, 0.0)],
                };
                for (phi, dphi) in gaps {
                    if dphi < 0.0 {
                        let tc = t + phi.max(0.0) / -dphi;
                        if tc < 1.0 {
                            hits.push((tc, j));
                        }
                    }
                }
            }
            let t_e = hits.iter().map(|h| h.0).fold(1.0, f64::min);
            let dt = t_e - t;
            // Exact dissipation of the piece: −Σ v̇ (Q(t) + Q(t_e))/2 dt.
            let mut d = 0.0;
            for j in 0..n {
                if xdot[j] != 0.0 {
                    let dj = -xdot[j] * (r[j] + 0.5 * rdot[j] * dt) * dt;
                    d += dj;
                    report.node_dissipation[j] += dj;
                    report.slip_variation[j] += (xdot[j] * dt).abs();
                }
                if self.states[j] == NodeState::Open || (xdot[j] * dt).abs() > tol_x {
                    report.active[j] = true;
                }
            }
            report.dissipation += d;
            self.total_dissipation += d;
            x.axpy(dt, &xdot, 1.0);
            r.axpy(dt, &rdot, 1.0);
            report.note_opening(x.as_slice());
            t = t_e;
            trace.record(TraceRow {
                g: ga + t * (gb - ga),
                states: self.states.clone(),
                x: x.iter().copied().collect(),
                forces: r.iter().copied().collect(),
                dissipation: self.total_dissipation,
            });
            if t >= 1.0 {
                break;
            }
            report.events += 1;
            self.events += 1;
            if report.events > max_events {
                return Err(SegmentFailure::EventLimit {
                    g: ga + t * (gb - ga),
                    limit: max_events,
                });
            }
            let window = 1e-12 * (1.0 + t.abs());
            crit = hits.iter().filter(|h| h.0 <= t_e + window).map(|h| h.1).collect();
        }
        Ok(report)
    }
}

/// Split the critical comps into groups (one per node) and the groups into independent
/// blocks (connected components of the nonzero pattern of `M`): the rate problem is a
/// direct sum of the blocks' LCPs, so each block's solutions can be enumerated alone.
fn blocks(mm: &DMatrix<f64>, comps: &[Comp]) -> Vec<Vec<Vec<usize>>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (e, c) in comps.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if comps[g[0]].node == c.node => g.push(e),
            _ => groups.push(vec![e]),
        }
    }
    let ng = groups.len();
    let mut parent: Vec<usize> = (0..ng).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        let mut i = i;
        while p[i] != r {
            let next = p[i];
            p[i] = r;
            i = next;
        }
        r
    }
    for a in 0..ng {
        for b in (a + 1)..ng {
            let linked = groups[a]
                .iter()
                .any(|&l| groups[b].iter().any(|&e| mm[(l, e)] != 0.0 || mm[(e, l)] != 0.0));
            if linked {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
        }
    }
    let mut out: Vec<Vec<Vec<usize>>> = Vec::new();
    let mut root_of: Vec<Option<usize>> = vec![None; ng];
    for (a, grp) in groups.into_iter().enumerate() {
        let r = find(&mut parent, a);
        match root_of[r] {
            Some(k) => out[k].push(grp),
            None => {
                root_of[r] = Some(out.len());
                out.push(vec![grp]);
            }
        }
    }
    out
}

/// All solutions of one block of the rate LCP, by enumerating node modes: a slip-boundary
/// node sticks or slips; a frictionless apex node closes or opens; an apex node opens,
/// sticks, slips forward or slips backward. Each mode fixes which rates are free and which
/// force rates vanish; the square system is solved and the signs checked. Returns `None`
/// when there are more than `2^max_log2` combinations. Solutions are in the block's comp
/// order (concatenated groups).
fn enumerate_modes(
    mm: &DMatrix<f64>,
    q: &DVector<f64>,
    block: &[Vec<usize>],
    max_log2: usize,
) -> Option<Vec<DVector<f64>>> {
    let modes: Vec<usize> = block.iter().map(|g| if g.len() == 3 { 4 } else { 2 }).collect();
    let log2: f64 = modes.iter().map(|&m| (m as f64).log2()).sum();
    if log2 > max_log2 as f64 {
        return None;
    }
    let sub: Vec<usize> = block.iter().flat_map(|g| g.clone()).collect();
    let pos = |e: usize| sub.iter().position(|&s| s == e).expect("in block");
    let m = sub.len();
    let scale = mm.amax().max(q.amax()).max(f64::MIN_POSITIVE);
    let tol = 1e-10 * scale;
    let total: usize = modes.iter().product();
    let mut out = Vec::new();
    for code in 0..total {
        let mut c = code;
        let mut cols: Vec<usize> = Vec::new();
        let mut rows: Vec<usize> = Vec::new();
        let mut choice = Vec::with_capacity(block.len());
        for (g, &nm) in block.iter().zip(&modes) {
            let k = c % nm;
            c /= nm;
            choice.push(k);
            match (g.len(), k) {
                (1, 1) => {
                    cols.push(g[0]);
                    rows.push(g[0]);
                }
                (3, 0) => {
                    // open: ẇ and net v̇ free; Ṗ = 0 and Q̇ + fṖ = 0 (so Q̇ = 0).
                    cols.extend([g[0], g[1]]);
                    rows.extend([g[0], g[1]]);
                }
                (3, 2) => {
                    cols.push(g[1]);
                    rows.push(g[1]);
                }
                (3, 3) => {
                    cols.push(g[2]);
                    rows.push(g[2]);
                }
                _ => {}
            }
        }
        let k = cols.len();
        let mut z = DVector::zeros(m);
        if k > 0 {
            let a = DMatrix::from_fn(k, k, |r, cc| mm[(rows[r], cols[cc])]);
            let b = DVector::from_fn(k, |r, _| -q[rows[r]]);
            let sc = a.amax();
            let lu = a.lu();
            if lu
                .u()
                .diagonal()
                .iter()
                .any(|d| d.abs() <= 1e-12 * sc || d.is_nan())
            {
                continue;
            }
            let Some(sol) = lu.solve(&b) else { continue };
            for (r, &e) in cols.iter().enumerate() {
                z[pos(e)] = sol[r];
            }
        }
        // y = M z + q restricted to the block (other blocks do not couple).
        let y = DVector::from_fn(m, |l, _| {
            q[sub[l]] + (0..m).map(|e| mm[(sub[l], sub[e])] * z[e]).sum::<f64>()
        });
        let ok = block.iter().zip(&choice).all(|(g, &kc)| {
            let p0 = pos(g[0]);
            let (p1, p2) = if g.len() == 3 {
                (pos(g[1]), pos(g[2]))
            } else {
                (p0, p0)
            };
            match (g.len(), kc) {
                (1, 0) => y[p0] >= -tol,
                (1, 1) => z[p0] >= -tol,
                (3, 0) => z[p0] >= -tol,
                (3, 1) => y[p0] >= -tol && y[p1] >= -tol && y[p2] >= -tol,
                (3, 2) => z[p1] >= -tol && y[p0] >= -tol && y[p2] >= -tol,
                (3, 3) => z[p2] >= -tol && y[p0] >= -tol && y[p1] >= -tol,
                _ => false,
            }
        });
        if ok {
            out.push(z);
        }
    }
    Some(out)
}
