//! Quasi-static evolution of the discrete frictional system ([`crate::system::FrictionSystem`])
//! under the Coulomb laws (15)–(20):
//!
//! ```text
//! w ≥ 0, P ≥ 0, wP = 0;   |Q| ≤ fP;   |Q| < fP ⇒ v̇ = 0;   |Q| = fP > 0 ⇒ sgn v̇ = −sgn Q
//! ```
//!
//! with `[Q; P] = F + Ks x`, `x = [v; w]`, and `F` the external (bilateral) forces moving
//! along straight segments of a load path. Friction dissipates `Ẇ = −Σ Q_j v̇_j ≥ 0`
//! (Eq. 12).
//!
//! Roles: the *problem* is an [`Operator`] (the dense [`FrictionSystem`] or the sparse
//! operator of [`crate::large_n`]) plus a [`LoadProgram`](cycle::LoadProgram); the
//! *algorithm* is an [`Evolver`] (the exact event-driven [`exact`] solver, the
//! incremental LCP stepper [`incremental`], or the large-N Gauss–Seidel stepper of
//! [`crate::large_n`]); each straight segment returns a [`SegmentReport`] or a
//! [`SegmentFailure`] (a status, never a guess). One driver,
//! [`cycle::run_protocol`], runs the loading protocol over any pair of them.

pub mod auto;
pub mod cycle;
pub mod exact;
pub mod incremental;
pub mod init;

use crate::dense::{Col, ColExt};
use crate::system::FrictionSystem;
use serde::Serialize;

/// State of one node during a piece of the evolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeState {
    /// Separated: `w > 0` (or at the boundary with opening rate ≥ 0), `Q = P = 0`.
    Open,
    /// Closed and stuck: `v̇ = 0`, `|Q| ≤ fP`.
    Stick,
    /// Closed, slipping forward: `v̇ > 0`, `Q = −fP`.
    SlipPos,
    /// Closed, slipping backward: `v̇ < 0`, `Q = +fP`.
    SlipNeg,
}

impl NodeState {
    /// Single-letter code used in traces: `o`, `s`, `+`, `-`.
    pub fn code(self) -> char {
        match self {
            NodeState::Open => 'o',
            NodeState::Stick => 's',
            NodeState::SlipPos => '+',
            NodeState::SlipNeg => '-',
        }
    }
}

/// One recorded point of the evolution (an event of the exact solver, or a step end of
/// the incremental one).
#[derive(Debug, Clone, Serialize)]
pub struct TraceRow {
    /// Load-path coordinate (g for proportional loading).
    pub g: f64,
    /// Node states on the piece that *ends* here.
    pub states: Vec<NodeState>,
    /// `x = [v; w]` here.
    pub x: Vec<f64>,
    /// Forces `[Q; P]` here.
    pub forces: Vec<f64>,
    /// Dissipation accumulated since the start of the run.
    pub dissipation: f64,
}

/// What a straight segment of loading did.
#[derive(Debug, Clone, Default)]
pub struct SegmentReport {
    /// Frictional dissipation on the segment, `−∫ Q·dv` (≥ 0 up to round-off).
    pub dissipation: f64,
    /// Events (exact) or steps (incremental) on the segment.
    pub events: usize,
    /// Per node `j` (length N): the frictional dissipation `W_j = −∫ Q_j dv_j` on the
    /// segment (Eq. 12 restricted to one node); sums to [`SegmentReport::dissipation`].
    pub node_dissipation: Vec<f64>,
    /// Per node `j` (length N): the total variation of the slip on the segment,
    /// `∫ |dv_j|` (the sum of `|Δv_j|` over the pieces or steps of the segment).
    pub slip_variation: Vec<f64>,
    /// Per node `j` (length N): the largest opening `w_j` on the segment, its start and
    /// end states included (`0` for a node that stays closed).
    pub max_opening: Vec<f64>,
}

impl SegmentReport {
    /// An empty report for `n` nodes: nothing dissipated, no events, all per-node values 0.
    pub fn zeros(n: usize) -> Self {
        SegmentReport {
            dissipation: 0.0,
            events: 0,
            node_dissipation: vec![0.0; n],
            slip_variation: vec![0.0; n],
            max_opening: vec![0.0; n],
        }
    }

    /// Add `other` (a later part of the same segment or cycle): sums of dissipation,
    /// events, per-node dissipation and slip variation; maxima of the openings.
    pub fn absorb(&mut self, other: &SegmentReport) {
        self.dissipation += other.dissipation;
        self.events += other.events;
        for (a, b) in self.node_dissipation.iter_mut().zip(&other.node_dissipation) {
            *a += b;
        }
        for (a, b) in self.slip_variation.iter_mut().zip(&other.slip_variation) {
            *a += b;
        }
        for (a, b) in self.max_opening.iter_mut().zip(&other.max_opening) {
            *a = a.max(*b);
        }
    }

    /// Raise [`SegmentReport::max_opening`] to the openings `w = x[N..2N]` of state `x`.
    pub fn note_opening(&mut self, x: &[f64]) {
        let n = self.max_opening.len();
        for (m, w) in self.max_opening.iter_mut().zip(&x[n..]) {
            *m = m.max(*w);
        }
    }
}

/// Why a segment could not be completed with a guaranteed answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SegmentFailure {
    /// The rate problem at an event has no solution (Lemke ray termination).
    NoRateSolution {
        /// Load coordinate of the event.
        g: f64,
        /// Critical nodes (0-based).
        nodes: Vec<usize>,
    },
    /// The rate problem has several solutions that lead to different evolutions.
    AmbiguousRate {
        /// Load coordinate of the event.
        g: f64,
        /// Critical nodes (0-based).
        nodes: Vec<usize>,
    },
    /// The LCP solver hit its pivot cap or failed its residual check.
    LcpFailed {
        /// Load coordinate.
        g: f64,
        /// What happened.
        message: String,
    },
    /// Too many events on one segment (suspected cycling).
    EventLimit {
        /// Load coordinate reached.
        g: f64,
        /// The cap.
        limit: usize,
    },
    /// The problem cannot be run as given (wrong lengths, non-finite data, or scales
    /// outside the representable range of [`cycle::Scales`]); nothing was computed.
    InvalidInput {
        /// What is wrong, naming the parameter.
        message: String,
    },
}

/// Sink for trace rows (the exact solver records every event).
pub trait TraceSink {
    /// Record one row.
    fn record(&mut self, row: TraceRow);
    /// Whether this sink keeps rows (`false` lets an evolver skip building them).
    fn records(&self) -> bool {
        true
    }
}

/// A sink that drops everything.
pub struct NoTrace;

impl TraceSink for NoTrace {
    fn record(&mut self, _row: TraceRow) {}
    fn records(&self) -> bool {
        false
    }
}

impl TraceSink for Vec<TraceRow> {
    fn record(&mut self, row: TraceRow) {
        self.push(row);
    }
}

/// Which part of the protocol a segment belongs to ([`Evolver::begin_leg`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leg {
    /// The quasi-static ramp from the unloaded state to the start point.
    Ramp,
    /// From the start point to the first vertex of the cycle.
    FirstLeg,
    /// An edge of the closed cycle.
    Cycle,
}

/// The discrete system as the protocol driver sees it: `[Q; P] = F + Ks x` with `N`
/// nodes, friction coefficients and a stiffness scale for tolerances.
pub trait Operator {
    /// Number of nodes `N`.
    fn n(&self) -> usize;
    /// Stiffness scale `k`: the mean of the diagonal of `Ks` (every diagonal entry is `k`
    /// for a crack set, Eq. 34). Displacement tolerances are `tol × (force scale) / k`.
    fn k(&self) -> f64;
    /// Friction coefficient of every node (length N).
    fn friction(&self) -> &[f64];
    /// `Ks x` for `x = [v; w]` (length 2N).
    fn apply(&self, x: &[f64]) -> Vec<f64>;
}

impl Operator for FrictionSystem {
    fn n(&self) -> usize {
        FrictionSystem::n(self)
    }
    fn k(&self) -> f64 {
        self.k_scale()
    }
    fn friction(&self) -> &[f64] {
        &self.friction
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        crate::dense::mat_vec(self.stiffness.as_ref(), x)
            .as_slice()
            .to_vec()
    }
}

/// An algorithm that advances the state along a straight load segment.
pub trait Evolver {
    /// Called by the protocol driver before each segment with the part of the protocol
    /// it belongs to (methods whose step count depends on it, like the large-N one, use
    /// it; the default ignores it).
    fn begin_leg(&mut self, _leg: Leg) {}

    /// How finely the method resolves a state, relative to the displacement scale `Fs/k`
    /// (the exact solver decides event boundaries to its `gap_tol`); 0 (the default) for a
    /// method that claims none. The protocol driver accepts a two-cycle repeat whose cycles
    /// differ by less than this (module doc of [`cycle`]).
    fn resolution(&self) -> f64 {
        0.0
    }

    /// Move the external forces from `fa` (at coordinate `ga`) to `fb` (at `gb`) along a
    /// straight line, updating `x` in place, and report dissipation, per-node slip and openings.
    #[allow(clippy::too_many_arguments)]
    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure>;
}
