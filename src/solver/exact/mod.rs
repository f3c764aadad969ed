//! Exact event-driven solver (Section 4.1, after Klarbring & Björkman 1988; Bertocchi 2008).
//!
//! Within a *piece* of constant state set (each node open, stick, slip+ or slip−) the
//! system is linear, so `x(t)` and the forces `R(t) = F(t) + Ks x(t)` are affine in the
//! load parameter `t` of the segment. The solver
//!
//! 1. finds the rates `ẋ` of the current piece from the *equality set* `U` (slip and
//!    open nodes; stuck nodes have `ẋ = 0`), whose inverse is kept up to date by
//!    bordering / Schur-complement updates (`eqset`), so each event costs O(|U|²), not
//!    a fresh 2N×2N solve;
//! 2. finds the next event exactly: a stuck node reaching `|Q| = fP`, a slipping node
//!    reaching the apex (`P = 0`, tracked as `−sQ = fP` for `f > 1`), an open node
//!    reaching `w = 0`; a piece's length is its gap over its rate, so the load step ∝ 1/f
//!    in which a node at `P ≈ 0` sheds its shear for a huge `f` keeps its finite slip;
//! 3. at the event, solves the *rate problem* of the critical nodes as an LCP (Lemke),
//!    with the other slip/open nodes condensed out, and proves that its rates are unique
//!    (`rate`, `unique`); a rate problem whose uniqueness cannot be decided is counted
//!    ([`Exact::unverified_events`], nodes in [`Exact::unverified_nodes`]); no solution,
//!    or several with different rates, stops the run with a [`SegmentFailure`] naming
//!    the nodes;
//! 4. checks that no other node violates its laws with the new rates; such nodes join the
//!    critical set and the rate problem is solved again.
//!
//! Dissipation per piece is exact: `−Σ_j v̇_j (Q_j(t_a) + Q_j(t_b))/2 (t_b − t_a)` for
//! affine `Q`; the per-node dissipation, slip variation `Σ |v̇_j| Δt` and largest opening
//! (attained at a piece end, `w` being affine on each piece) are exact likewise.
//!
//! Units: every tolerance is relative to the problem's own scales — forces to the
//! segment's force scale `F_s = max(‖F_a‖∞, ‖F_b‖∞)`, displacements to `F_s / k` with
//! `k` the mean diagonal stiffness, rates likewise with `‖ΔF‖∞`; friction rows are
//! divided by `max(1, f)`; Lemke works on a power-of-two scaled copy of its LCP. So any
//! consistent units give the same states, events and statuses as `μ = p0 = 1`.
//!
//! Cost per event: one read of the stored part of the equality-set inverse (`eqset`)
//! for the condensed rate LCP of |C| critical nodes (O(|C| |U|²)); the updates of the set
//! (downdate of the nodes that left it, bordering of those that joined it) are kept as
//! rank-1 terms, O(K |U|) per vector read for K terms, and written into the stored part by
//! one blocked product every few events (`lowrank`, O(K |U|²) per K terms); the force
//! rates `Ṙ = ΔF + Ks ẋ` (O(N |U|), a read of the |U| columns of `Ks` touched by `ẋ`), and
//! an O(|U|³) rebuild every `max(refresh_every, |U|)` updates and at each segment start
//! (`eqset`), plus, only for a rate problem that neither the symmetric-part test nor mode
//! enumeration settles, one O((2N)³) Cholesky for the small-friction uniqueness test
//! (`unique`). The axpys that update one vector from several columns run four columns per
//! pass over the vector (`simd::axpy_terms`, the bits of one axpy per column).

mod eqset;
mod lowrank;
mod rate;
mod simd;
mod unique;

use super::{Evolver, NodeState, SegmentFailure, SegmentReport, TraceRow, TraceSink};
use crate::dense::{Col, ColExt, MatExt};
use crate::system::FrictionSystem;
use eqset::{EqSet, Pair, Row};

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
    /// `2^enumerate_max` combinations; larger ones go to the small-friction test of
    /// [`unique`](self) and count as unverified only if that fails too.
    /// Default 12; valid 0 ..= 16.
    pub enumerate_max: usize,
    /// Rebuild the equality-set inverse from scratch after `max(refresh_every, m)` updates,
    /// m the number of equalities in the set (a rebuild costs O(m³), an update O(m²)); it
    /// is also rebuilt whenever the equalities it solves show a residual above 1e-10 of the
    /// rate scale after a fresh solve. Default 400; must be ≥ 1.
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
        use crate::error::InputError;
        if !(1e-14..=1e-4).contains(&self.gap_tol) {
            return Err(InputError::invalid(
                "gap_tol",
                format!("must satisfy 1e-14 ≤ gap_tol ≤ 1e-4, got {}", self.gap_tol),
            ));
        }
        if self.enumerate_max > 16 {
            return Err(InputError::invalid(
                "enumerate_max",
                format!("must satisfy 0 ≤ enumerate_max ≤ 16, got {}", self.enumerate_max),
            ));
        }
        if self.refresh_every == 0 {
            return Err(InputError::invalid("refresh_every", "must be ≥ 1, got 0"));
        }
        if self.max_events == Some(0) {
            return Err(InputError::invalid("max_events", "must be ≥ 1, got 0"));
        }
        Ok(())
    }
}

/// A rate problem whose uniqueness could not be decided.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UnverifiedEvent {
    /// Load coordinate of the event.
    pub g: f64,
    /// Nodes of the undecided block (0-based).
    pub nodes: Vec<usize>,
}

/// Crossings later than `1 − END_WINDOW` in a segment's parameter are at its end.
const END_WINDOW: f64 = 1e-12;

/// Tolerances of one segment, all relative to its own scales.
#[derive(Debug, Clone, Copy)]
struct Tols {
    /// Forces: `gap_tol · F_s`.
    f: f64,
    /// Displacements: `gap_tol · F_s / k`.
    x: f64,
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
    unverified: Vec<UnverifiedEvent>,
    max_lcp: usize,
    rebuilds: usize,
    k: f64,
    buf: rate::Buffers,
    lemke_work: crate::lcp::LemkeWork,
    modes_lu: crate::dense::LuWork,
    /// Buffers of the positive-definiteness test of rate blocks.
    llt_work: crate::dense::LltWork,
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
            eq: EqSet::new(&sys.stiffness),
            total_dissipation: 0.0,
            events: 0,
            lcp_solves: 0,
            unverified: Vec::new(),
            max_lcp: 0,
            rebuilds: 0,
            k: sys.k_scale(),
            buf: rate::Buffers::default(),
            lemke_work: crate::lcp::LemkeWork::default(),
            modes_lu: crate::dense::LuWork::default(),
            llt_work: crate::dense::LltWork::default(),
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

    /// Rate problems whose uniqueness could not be proven: too large to enumerate, not a
    /// P-matrix by the positive-definite test, and outside the small-friction condition.
    pub fn unverified_events(&self) -> usize {
        self.unverified.len()
    }

    /// Where each unverified rate problem was met and which nodes it involved.
    pub fn unverified_nodes(&self) -> &[UnverifiedEvent] {
        &self.unverified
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
                    row: Row::slip(j, n, s, f),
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

    /// Slip-boundary gaps `((fP + Q)/φ, (fP − Q)/φ)` of node `j` for the forces (or force
    /// rates) `r`, `φ = max(1, f)` (see [`Row::friction`]).
    fn friction_gaps(&self, j: usize, r: &Col<f64>) -> (f64, f64) {
        let n = self.n();
        let (plus, minus) = (
            Row::friction(j, n, 1.0, self.sys.friction[j]),
            Row::friction(j, n, -1.0, self.sys.friction[j]),
        );
        (plus.dot(r), minus.dot(r))
    }

    /// Apex gap `φ P` of node `j` slipping in direction `s` (`sQ + fP = 0`), for the forces
    /// (or force rates) `r`, `φ = max(1, f)`: it vanishes when the slip reaches the apex
    /// `P = Q = 0`. On the slip manifold `φ P = −sQ` for `f > 1`, and that is how it is
    /// computed there: `P` itself is then `|Q|/f`, below the round-off of the sum that
    /// forms it for a huge `f` (1e300), while `Q` is resolved at force scale.
    fn apex_gap(&self, j: usize, s: f64, r: &Col<f64>) -> f64 {
        if self.sys.friction[j] > 1.0 {
            -s * r[j]
        } else {
            r[self.n() + j]
        }
    }

    /// Classify each node from `x` and `R`: interior ones get their state, boundary ones
    /// are returned as critical.
    fn classify(&mut self, x: &Col<f64>, r: &Col<f64>, tol: Tols) -> Vec<usize> {
        let n = self.n();
        let mut crit = Vec::new();
        for j in 0..n {
            let f = self.sys.friction[j];
            let (p, w) = (r[n + j], x[n + j]);
            let (gp, gm) = self.friction_gaps(j, r);
            if w > tol.x {
                self.states[j] = NodeState::Open;
            } else if p > tol.f && f > 0.0 && gp > tol.f && gm > tol.f {
                self.states[j] = NodeState::Stick;
            } else if p > tol.f && f == 0.0 {
                self.states[j] = NodeState::SlipPos;
            } else {
                crit.push(j);
            }
        }
        crit
    }

    /// Length `dt` of the current piece from `t`: the smallest crossing time of a gap
    /// function in `(t, 1)` minus `t` (or `1 − t`), and the nodes whose gaps cross within
    /// round-off of it (the next critical set). `dt` is each gap over its rate, not a
    /// difference of times, so a piece shorter than the round-off of `t` keeps its exact
    /// length: a huge `f` makes a node at `P ≈ 0` shed its shear at a rate ∝ f, in a load
    /// step ∝ 1/f (1e-300) that `t + dt` cannot represent, with a finite slip `ẋ dt`.
    fn next_event(
        &self,
        t: f64,
        x: &Col<f64>,
        r: &Col<f64>,
        xdot: &Col<f64>,
        rdot: &Col<f64>,
    ) -> (f64, Vec<usize>) {
        let n = self.n();
        let mut hits: Vec<(f64, usize)> = Vec::new();
        for j in 0..n {
            let gaps: [(f64, f64); 2] = match self.states[j] {
                NodeState::Stick => {
                    let (gp, gm) = self.friction_gaps(j, r);
                    let (dp, dm) = self.friction_gaps(j, rdot);
                    [(gp, dp), (gm, dm)]
                }
                NodeState::SlipPos | NodeState::SlipNeg if self.sys.friction[j] == 0.0 => {
                    [(r[n + j], rdot[n + j]), (1.0, 0.0)]
                }
                NodeState::SlipPos | NodeState::SlipNeg => {
                    let s = if self.states[j] == NodeState::SlipPos {
                        1.0
                    } else {
                        -1.0
                    };
                    [(self.apex_gap(j, s, r), self.apex_gap(j, s, rdot)), (1.0, 0.0)]
                }
                NodeState::Open => [(x[n + j], xdot[n + j]), (1.0, 0.0)],
            };
            for (phi, dphi) in gaps {
                if dphi < 0.0 {
                    let dt = phi.max(0.0) / -dphi;
                    // A crossing within round-off of the segment's end is left to the
                    // next segment's classification (its sign depends on rounding).
                    if t + dt < 1.0 - END_WINDOW {
                        hits.push((dt, j));
                    }
                }
            }
        }
        let dt_e = hits.iter().map(|h| h.0).fold(1.0 - t, f64::min);
        let window = 1e-12 * (1.0 + (t + dt_e).abs());
        let crit = hits
            .iter()
            .filter(|h| h.0 <= dt_e + window)
            .map(|h| h.1)
            .collect();
        (dt_e, crit)
    }

    /// Account for one piece of length `dt` with rates `(ẋ, Ṙ)` from `(x, R)`: exact
    /// dissipation `−v̇ (Q + Ṙ_Q dt/2) dt` per node, slip variation, and the
    /// opening at the piece's end (the largest opening on a piece is at one of its ends).
    fn account_piece(
        &self,
        report: &mut SegmentReport,
        piece: (&Col<f64>, &Col<f64>, f64),
        r: &Col<f64>,
        x_end: &Col<f64>,
    ) -> f64 {
        let (xdot, rdot, dt) = piece;
        let n = self.n();
        let mut d = 0.0;
        for j in 0..n {
            if xdot[j] != 0.0 {
                let dj = -xdot[j] * (r[j] + 0.5 * rdot[j] * dt) * dt;
                d += dj;
                report.node_dissipation[j] += dj;
                report.slip_variation[j] += (xdot[j] * dt).abs();
            }
            report.max_opening[j] = report.max_opening[j].max(x_end[n + j]);
        }
        d
    }
}

impl Evolver for Exact<'_> {
    fn resolution(&self) -> f64 {
        self.opts.gap_tol
    }

    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure> {
        let n = self.n();
        let ks = &self.sys.stiffness;
        let df = fb - fa;
        let mut report = SegmentReport {
            node_dissipation: vec![0.0; n],
            slip_variation: vec![0.0; n],
            max_opening: (0..n).map(|j| x[n + j]).collect(),
            ..Default::default()
        };
        let fscale = fa.amax().max(fb.amax()).max(f64::MIN_POSITIVE);
        let tol_f = self.opts.gap_tol * fscale;
        let tol = Tols {
            f: tol_f,
            x: tol_f / self.k,
        };
        let max_events = self.opts.max_events.unwrap_or(200 * n + 1000);
        let mut r = fa + &ks.mul_vec(x);
        if df.amax() == 0.0 {
            return Ok(report);
        }
        if !(df.amax().is_finite() && r.amax().is_finite()) {
            return Err(overflow(ga));
        }
        // Fresh equality set for the segment's classification.
        let mut crit = self.classify(x, &r, tol);
        self.eq.clear();
        self.buf.u_current = false;
        let mut pairs = Vec::new();
        for j in 0..n {
            if !crit.contains(&j) {
                pairs.extend(self.pairs_of(j, self.states[j]));
            }
        }
        self.eq.pairs.extend(pairs);
        if self.eq.rebuild(ks).is_err() {
            return Err(self.singular(ga, Vec::new()));
        }
        let mut t = 0.0;
        loop {
            let g_here = ga + t * (gb - ga);
            let (xdot, rdot) = self.resolve(crit, &df, x, &r, tol, g_here)?;
            let (dt, next_crit) = self.next_event(t, x, &r, &xdot, &rdot);
            x.axpy(dt, &xdot);
            // The piece's accounting reads the forces at its start: advance them after.
            let d = self.account_piece(&mut report, (&xdot, &rdot, dt), &r, x);
            r.axpy(dt, &rdot);
            if !(d.is_finite() && x.amax().is_finite()) {
                return Err(overflow(g_here));
            }
            report.dissipation += d;
            self.total_dissipation += d;
            // No crossing before the segment's end: the piece runs to t = 1 exactly.
            t = if next_crit.is_empty() { 1.0 } else { t + dt };
            if trace.records() {
                trace.record(TraceRow {
                    g: ga + t * (gb - ga),
                    states: self.states.clone(),
                    x: x.iter().copied().collect(),
                    forces: r.iter().copied().collect(),
                    dissipation: self.total_dissipation,
                });
            }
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
            crit = next_crit;
        }
        Ok(report)
    }
}

/// The state or the dissipation left the range of f64: the problem's scales (forces,
/// forces²/stiffness) overflow, which no tolerance can repair.
fn overflow(g: f64) -> SegmentFailure {
    SegmentFailure::LcpFailed {
        g,
        message: "forces, displacements or dissipation overflow f64: rescale the problem (units)".into(),
    }
}

#[cfg(test)]
mod tests;
