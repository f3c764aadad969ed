//! The exact quasi-static evolution of one frictional node (laws 15–20), an independent
//! check of Eq. (44): on every piece the state (stick, slip±, open) is constant and the
//! forces are linear in the load, so each event is the zero of a linear function. O(1)
//! per event, at most a few events per half cycle.

use crate::error::InputError;
use crate::solver::NodeState;
use serde::Serialize;

/// One frictional node with two degrees of freedom (slip `v`, opening `w`):
/// `Q = Q0 + Q1 g + k v`, `P = P0 + P1 g + k w`, laws (15)–(20).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SingleNode {
    /// Spring stiffness `k > 0` (the same for slip and opening, `A_jj = C_jj`).
    pub k: f64,
    /// Friction coefficient `f ≥ 0`.
    pub f: f64,
    /// Mean shear `Q0`.
    pub q0: f64,
    /// Shear amplitude `Q1`.
    pub q1: f64,
    /// Mean normal force `P0` (compressive positive).
    pub p0: f64,
    /// Normal amplitude `P1`.
    pub p1: f64,
    /// Initial slip `v0` at `g = 0` (used with `w = 0` if admissible, see [`single_node`]).
    pub v0: f64,
}

/// Settings of [`single_node`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SingleNodeSettings {
    /// Maximum number of full cycles `1 → −1 → 1`. Default 100; valid range ≥ 1.
    pub max_cycles: usize,
    /// Steady state when `v` and `w` at `g = 1` repeat to within `tol · F / k`, with `F`
    /// the largest of `|Q0|, |Q1|, |P0|, |P1|, k|v0|`. Default 1e-12; valid range
    /// `0 ≤ tol < 1`.
    pub tol: f64,
}

impl Default for SingleNodeSettings {
    fn default() -> Self {
        SingleNodeSettings {
            max_cycles: 100,
            tol: 1e-12,
        }
    }
}

impl SingleNodeSettings {
    /// Check the ranges stated on the fields.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.max_cycles < 1 {
            return Err(InputError::invalid(
                "max_cycles",
                "must satisfy max_cycles ≥ 1, got 0",
            ));
        }
        if !(self.tol.is_finite() && (0.0..1.0).contains(&self.tol)) {
            return Err(InputError::invalid(
                "tol",
                format!("must satisfy 0 ≤ tol < 1, got {}", self.tol),
            ));
        }
        Ok(())
    }
}

/// Which part of the load history an event belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Initial ramp of the mean load `s (Q0, P0)`, `s: 0 → 1`, from `v = w = 0`
    /// (the event's `g` is `s`).
    Ramp,
    /// First loading `g: 0 → 1`.
    Load,
    /// Full cycle number `n ≥ 1`: `g: 1 → −1 → 1`.
    Cycle(usize),
}

/// One point of the single-node trace: a segment start or a state change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NodeEvent {
    /// Part of the history.
    pub phase: Phase,
    /// Load coordinate (g, or the ramp parameter s).
    pub g: f64,
    /// State on the piece that starts here.
    pub state: NodeState,
    /// Slip here.
    pub v: f64,
    /// Opening here.
    pub w: f64,
    /// Shear force here.
    pub q: f64,
    /// Normal force here.
    pub p: f64,
    /// Dissipation accumulated since the start (ramp included).
    pub dissipation: f64,
}

/// How [`single_node`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SingleNodeStatus {
    /// The state at `g = 1` repeated: `w_cycle` is the steady dissipation per cycle.
    Converged,
    /// `max_cycles` cycles without repetition: `w_cycle` is that of the last cycle.
    MaxCycles,
    /// A segment needed more than the event cap (cannot happen for valid input; reported
    /// rather than guessed). `w_cycle` is that of the last complete cycle (0 if none).
    EventLimit,
}

/// Result of [`single_node`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingleNodeResult {
    /// Dissipation `−∮ Q dv` of the last cycle.
    pub w_cycle: f64,
    /// Number of full cycles run.
    pub cycles: usize,
    /// Convergence status.
    pub status: SingleNodeStatus,
    /// True if `v0` was not admissible at `g = 0` and the mean load was ramped instead.
    pub ramp_used: bool,
    /// Slip at `g = 1` after the last cycle.
    pub v_end: f64,
    /// Opening at `g = 1` after the last cycle.
    pub w_end: f64,
    /// Every segment start and state change.
    pub trace: Vec<NodeEvent>,
}

/// Maximum number of pieces on one monotone segment (at most ~5 are ever needed).
const EVENT_CAP: usize = 64;

/// External (bilateral) forces along a segment, affine in the parameter `t`:
/// `Q_ext = aq + bq t`, `P_ext = ap + bp t`.
#[derive(Clone, Copy)]
struct Drive {
    aq: f64,
    bq: f64,
    ap: f64,
    bp: f64,
}

struct Node {
    k: f64,
    f: f64,
    v: f64,
    w: f64,
    state: NodeState,
    dissipated: f64,
}

impl Node {
    /// Forces `(Q, P)` at parameter `t`: zero when open.
    fn forces(&self, d: &Drive, t: f64) -> (f64, f64) {
        match self.state {
            NodeState::Open => (0.0, 0.0),
            _ => (
                d.aq + d.bq * t + self.k * self.v,
                d.ap + d.bp * t + self.k * self.w,
            ),
        }
    }

    fn record(&self, trace: &mut Vec<NodeEvent>, phase: Phase, d: &Drive, t: f64) {
        let (q, p) = self.forces(d, t);
        trace.push(NodeEvent {
            phase,
            g: t,
            state: self.state,
            v: self.v,
            w: self.w,
            q,
            p,
            dissipation: self.dissipated,
        });
    }

    /// Move the parameter from `t0` to `t1` monotonically; returns the dissipation on the
    /// segment, or `None` if the event cap was hit.
    ///
    /// With `s = |t − t0|` the distance travelled, the rates per unit `s` are `dq = ±bq`,
    /// `dp = ±bp`. Each state has guards (linear in `s`) that must stay `≥ 0`:
    /// stick: `fP − Q` (→ slip−), `fP + Q` (→ slip+), `P` (→ open); slip±: `P` (→ open);
    /// open: `−P_ext` (→ closed, entered as stick, which the stick guards promote to slip
    /// at once if the rates require). The first guard to vanish gives the next event,
    /// exactly (a ratio of two numbers).
    fn segment(
        &mut self,
        d: &Drive,
        t0: f64,
        t1: f64,
        phase: Phase,
        trace: &mut Vec<NodeEvent>,
    ) -> Option<f64> {
        let dir = if t1 >= t0 { 1.0 } else { -1.0 };
        let (k, f) = (self.k, self.f);
        let (dq, dp) = (dir * d.bq, dir * d.bp);
        // A slip continues only if its direction law (20) still holds with the new rates:
        // slip−: k dv/ds = f dp − dq < 0; slip+: k dv/ds = −(f dp + dq) > 0.
        match self.state {
            NodeState::SlipNeg if f * dp - dq >= 0.0 => self.state = NodeState::Stick,
            NodeState::SlipPos if f * dp + dq >= 0.0 => self.state = NodeState::Stick,
            _ => {}
        }
        self.record(trace, phase, d, t0);
        let mut t = t0;
        let mut w_seg = 0.0;
        // Distance to the zero of a guard with value h ≥ 0 and rate r (never if r ≥ 0);
        // a slightly negative h (round-off) and r < 0 is an immediate event.
        let hit = |h: f64, r: f64| if r < 0.0 { h.max(0.0) / -r } else { f64::INFINITY };
        for _ in 0..EVENT_CAP {
            let s_rem = (t1 - t).abs();
            let p = d.ap + d.bp * t;
            let (q, _) = self.forces(d, t);
            let (s_ev, next) = match self.state {
                NodeState::Stick => {
                    // Ties go to the first candidate: opening wins (P → 0 forces Q → 0).
                    let mut best = (hit(p, dp), NodeState::Open);
                    for c in [
                        (hit(f * p - q, f * dp - dq), NodeState::SlipNeg),
                        (hit(f * p + q, f * dp + dq), NodeState::SlipPos),
                    ] {
                        if c.0 < best.0 {
                            best = c;
                        }
                    }
                    best
                }
                NodeState::SlipNeg | NodeState::SlipPos => (hit(p, dp), NodeState::Open),
                NodeState::Open => (hit(-p, -dp), NodeState::Stick),
            };
            let event = s_ev < s_rem;
            let (t_new, ds) = if event {
                (t + dir * s_ev, s_ev)
            } else {
                (t1, s_rem)
            };
            let p_new = d.ap + d.bp * t_new;
            let qe_new = d.aq + d.bq * t_new;
            // P is linear on the piece, so ∫ P ds = P(mid) Δs exactly.
            let p_mid = d.ap + d.bp * (0.5 * (t + t_new));
            match self.state {
                NodeState::Stick => {}
                NodeState::SlipNeg => {
                    // Q = +fP, k dv/ds = f dp − dq < 0:  −∫Q dv = −f P_mid (f dp − dq) Δs / k.
                    w_seg += -f * p_mid * (f * dp - dq) * ds / k;
                    self.v = (f * p_new - qe_new) / k;
                }
                NodeState::SlipPos => {
                    // Q = −fP, k dv/ds = −(f dp + dq) > 0: −∫Q dv = −f P_mid (f dp + dq) Δs / k.
                    w_seg += -f * p_mid * (f * dp + dq) * ds / k;
                    self.v = (-f * p_new - qe_new) / k;
                }
                NodeState::Open => {
                    // Q = P = 0: k v = −Q_ext, k w = −P_ext ≥ 0; no dissipation.
                    self.v = -qe_new / k;
                    self.w = (-p_new / k).max(0.0);
                }
            }
            t = t_new;
            if !event {
                self.dissipated += w_seg;
                return Some(w_seg);
            }
            if next != NodeState::Open {
                self.w = 0.0;
            }
            self.state = next;
            self.record(trace, phase, d, t);
        }
        self.dissipated += w_seg;
        None
    }
}

/// Exact quasi-static evolution of one node (laws 15–20), independent of Eq. (44).
///
/// Protocol: at `g = 0` the node starts closed and stuck with `v = v0`, `w = 0` if that
/// is admissible (`P0 ≥ 0`, `|Q0 + k v0| ≤ f P0`); otherwise `v0` is discarded and the
/// mean load `s (Q0, P0)` is ramped quasi-statically, `s: 0 → 1`, from `v = w = 0`
/// (`ramp_used`). Then `g: 0 → 1`, and full cycles `1 → −1 → 1` until `(v, w)` at
/// `g = 1` repeats (see [`SingleNodeSettings::tol`]). On every piece the state (stick,
/// slip±, open) is constant and all forces are linear in g, so each state change is the
/// zero of a linear function and the dissipation `−∫ Q dv` of a piece is `−Q(mid) Δv`,
/// both exact up to round-off.
///
/// Errors: `k` not finite or `≤ 0`, `f` not finite or `< 0`, non-finite forces or `v0`,
/// invalid settings.
pub fn single_node(node: &SingleNode, settings: &SingleNodeSettings) -> Result<SingleNodeResult, InputError> {
    settings.validate()?;
    if !(node.k.is_finite() && node.k > 0.0) {
        return Err(InputError::invalid(
            "k",
            format!("stiffness must be finite and > 0, got {}", node.k),
        ));
    }
    if !(node.f.is_finite() && node.f >= 0.0) {
        return Err(InputError::invalid(
            "f",
            format!("friction must be finite and ≥ 0, got {}", node.f),
        ));
    }
    for (name, x) in [
        ("q0", node.q0),
        ("q1", node.q1),
        ("p0", node.p0),
        ("p1", node.p1),
        ("v0", node.v0),
    ] {
        if !x.is_finite() {
            return Err(InputError::invalid(name, format!("must be finite, got {x}")));
        }
    }
    let SingleNode {
        k,
        f,
        q0,
        q1,
        p0,
        p1,
        v0,
    } = *node;
    let scale = [q0, q1, p0, p1, k * v0]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let tol_x = settings.tol * scale / k;

    let admissible = p0 >= 0.0 && (q0 + k * v0).abs() <= f * p0;
    let mut n = Node {
        k,
        f,
        v: if admissible { v0 } else { 0.0 },
        w: 0.0,
        state: NodeState::Stick,
        dissipated: 0.0,
    };
    let mut trace = Vec::new();
    let fail = |n: &Node, trace: Vec<NodeEvent>, w_cycle: f64, cycles: usize| SingleNodeResult {
        w_cycle,
        cycles,
        status: SingleNodeStatus::EventLimit,
        ramp_used: !admissible,
        v_end: n.v,
        w_end: n.w,
        trace,
    };
    if !admissible {
        let ramp = Drive {
            aq: 0.0,
            bq: q0,
            ap: 0.0,
            bp: p0,
        };
        if n.segment(&ramp, 0.0, 1.0, Phase::Ramp, &mut trace).is_none() {
            return Ok(fail(&n, trace, 0.0, 0));
        }
    }
    let cyc = Drive {
        aq: q0,
        bq: q1,
        ap: p0,
        bp: p1,
    };
    if n.segment(&cyc, 0.0, 1.0, Phase::Load, &mut trace).is_none() {
        return Ok(fail(&n, trace, 0.0, 0));
    }
    let mut prev = (n.v, n.w);
    let mut w_cycle = 0.0;
    for c in 1..=settings.max_cycles {
        let down = n.segment(&cyc, 1.0, -1.0, Phase::Cycle(c), &mut trace);
        let up = down.and_then(|wd| {
            n.segment(&cyc, -1.0, 1.0, Phase::Cycle(c), &mut trace)
                .map(|wu| wd + wu)
        });
        let Some(wc) = up else {
            return Ok(fail(&n, trace, w_cycle, c - 1));
        };
        w_cycle = wc;
        let now = (n.v, n.w);
        if (now.0 - prev.0).abs() <= tol_x && (now.1 - prev.1).abs() <= tol_x {
            return Ok(SingleNodeResult {
                w_cycle,
                cycles: c,
                status: SingleNodeStatus::Converged,
                ramp_used: !admissible,
                v_end: n.v,
                w_end: n.w,
                trace,
            });
        }
        prev = now;
    }
    Ok(SingleNodeResult {
        w_cycle,
        cycles: settings.max_cycles,
        status: SingleNodeStatus::MaxCycles,
        ramp_used: !admissible,
        v_end: n.v,
        w_end: n.w,
        trace,
    })
}
