//! The steady cycle of a node system seen crack by crack: per-crack dissipation, β at
//! crack level, and partial slip and partial contact.
//!
//! - `per_crack[j]` is `W_j`, the sum of the last cycle's dissipation over crack `j`'s
//!   nodes (not normalised).
//! - A crack is active iff any of its nodes is active by the protocol's rule
//!   ([`CycleResult::active_last_cycle`], see [`crate::solver::cycle`]); β is the fraction of
//!   active cracks, `nodes_active_fraction` the fraction of active nodes.
//! - Partial slip: on a piece of the steady cycle (between two events of the exact solver)
//!   crack `j` slips partially if some of its nodes slip (state slip±, and active by the
//!   protocol's rule, so a node that only touches the friction cone with zero slip over
//!   the cycle does not count) while another of its nodes is closed and stuck. Partial
//!   contact: some nodes open while others are closed. The *fraction* is the part of the
//!   cycle it lasts in load parameter: each straight segment of the cycle counts as an
//!   equal share of the cycle, and within it the pieces count by their length in the
//!   segment's coordinate (for proportional loading, the fraction of `∫|dg|` over
//!   `g: 1 → −1 → 1`).
//!
//! The pieces are found by replaying one cycle from the converged state at the first
//! vertex with the exact solver ([`replay_steady_cycle`]): the state there repeats, so
//! the replay is the steady cycle. Cost: one more cycle.
//!
//! [`CrackLevelCycle`] is that report in the form of a cycle result's fields (the CLI's
//! `cycle --json` and the Python package's `CycleResult`): the crack-level values under
//! the keys of a first-order run, the node values under `per_node`. The elastic solve's
//! report of either model is [`ElasticReport`].

use super::{GalerkinSystem, ModeChoice, Projection};
use crate::solver::cycle::{CycleResult, LoadProgram};
use crate::solver::exact::{Exact, ExactOptions};
use crate::solver::{Evolver, NodeState, SegmentFailure, TraceRow};
use serde::Serialize;

/// A crack and the fraction of the steady cycle a condition lasts on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrackFraction {
    /// Crack index (0-based).
    pub crack: usize,
    /// Fraction of the cycle in load parameter (module doc), in `(0, 1]`.
    pub fraction: f64,
}

/// The per-crack view of a cycle on a [`GalerkinSystem`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackCycleReport {
    /// `W_j` per crack: the last cycle's dissipation summed over the crack's nodes.
    pub per_crack: Vec<f64>,
    /// Per crack: any of its nodes active in the last cycle.
    pub active: Vec<bool>,
    /// Fraction of active cracks.
    pub beta: f64,
    /// Modes (and nodes) of every crack.
    pub modes: Vec<usize>,
    /// Fraction of active nodes (the protocol's node-level β).
    pub nodes_active_fraction: f64,
    /// Cracks with partial slip in the steady cycle and how long it lasts.
    pub partial_slip_cracks: Vec<CrackFraction>,
    /// Cracks partly open and partly closed in the steady cycle and how long.
    pub partial_contact_cracks: Vec<CrackFraction>,
    /// Mean slip of every crack at the first vertex (mode-1 amplitude).
    pub mean_slip_at_g1: Vec<f64>,
    /// Mean opening of every crack at the first vertex (mode-1 amplitude).
    pub mean_opening_at_g1: Vec<f64>,
    /// Whether the steady cycle was replayed for the partial slip and contact (only for a
    /// converged run; otherwise both lists are empty).
    pub steady_cycle_replayed: bool,
}

/// Per-crack values of the last cycle at crack level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackValues {
    /// `W_j`: the last cycle's dissipation summed over the crack's nodes.
    #[serde(rename = "W")]
    pub w: Vec<f64>,
    /// Any of the crack's nodes active in the last cycle.
    pub active: Vec<bool>,
}

/// Per-node values of the last cycle (a first-order run's `per_crack`, one entry per node)
/// and the crack of every node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeValues {
    /// Dissipation of the node in the last cycle.
    #[serde(rename = "W")]
    pub w: Vec<f64>,
    /// Total variation of the node's slip over the last cycle.
    pub slip_variation: Vec<f64>,
    /// Largest opening of the node over the last cycle.
    pub max_opening: Vec<f64>,
    /// Active in the last cycle (the protocol's rule).
    pub active: Vec<bool>,
    /// The crack of the node (0-based).
    pub crack: Vec<usize>,
}

/// Slips and openings (per crack or per node).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Jumps {
    /// Slips.
    pub v: Vec<f64>,
    /// Openings.
    pub w: Vec<f64>,
}

/// The fields of a cycle result on the higher-order model's node system seen crack by
/// crack ([`CrackCycleReport`]): `beta`, `per_crack` and `state_at_g1` are per crack
/// (replacing the node-level values a first-order run reports under these keys), the node
/// values are under `per_node` and `node_state_at_g1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackLevelCycle {
    /// `galerkin`.
    pub model: &'static str,
    /// The projection of the mode stiffness.
    pub projection: Projection,
    /// Modes (and nodes) per crack.
    pub modes: Vec<usize>,
    /// Number of nodes `Σ M_j`.
    pub nodes: usize,
    /// Cracks where `modes = auto` stopped at its cap ([`super::capped_cracks`]).
    pub modes_capped: Vec<usize>,
    /// Fraction of cracks with an active node.
    pub beta: f64,
    /// `W_j` and activity per crack.
    pub per_crack: CrackValues,
    /// Mean slip and opening of every crack at the first vertex.
    pub state_at_g1: Jumps,
    /// The node-level values of the run.
    pub per_node: NodeValues,
    /// The node jumps at the first vertex.
    pub node_state_at_g1: Jumps,
    /// Fraction of active nodes.
    pub nodes_active_fraction: f64,
    /// Cracks with partial slip in the steady cycle and how long it lasts.
    pub partial_slip_cracks: Vec<CrackFraction>,
    /// Cracks partly open and partly closed in the steady cycle and how long.
    pub partial_contact_cracks: Vec<CrackFraction>,
    /// Whether the steady cycle was replayed for partial slip and contact.
    pub steady_cycle_replayed: bool,
}

impl CrackLevelCycle {
    /// The crack-level fields of cycle `res` run on `gs` along `program` ([`crack_report`],
    /// which replays a converged steady cycle with the `exact` settings); `modes` is the
    /// mode choice the layout came from (for `modes_capped`).
    pub fn new(
        gs: &GalerkinSystem,
        program: &LoadProgram,
        res: &CycleResult,
        exact: &ExactOptions,
        modes: ModeChoice,
    ) -> Result<Self, SegmentFailure> {
        let rep = crack_report(gs, program, res, exact)?;
        let split = gs.n_nodes().min(res.state_at_g1.len());
        Ok(CrackLevelCycle {
            model: "galerkin",
            projection: gs.projection,
            modes: rep.modes,
            nodes: gs.n_nodes(),
            modes_capped: super::capped_cracks(&gs.layout, modes),
            beta: rep.beta,
            per_crack: CrackValues {
                w: rep.per_crack,
                active: rep.active,
            },
            state_at_g1: Jumps {
                v: rep.mean_slip_at_g1,
                w: rep.mean_opening_at_g1,
            },
            per_node: NodeValues {
                w: res.node_dissipation.clone(),
                slip_variation: res.slip_variation.clone(),
                max_opening: res.max_opening.clone(),
                active: res.active_last_cycle.clone(),
                crack: gs.node_crack.clone(),
            },
            node_state_at_g1: Jumps {
                v: res.state_at_g1[..split].to_vec(),
                w: res.state_at_g1[split..].to_vec(),
            },
            nodes_active_fraction: rep.nodes_active_fraction,
            partial_slip_cracks: rep.partial_slip_cracks,
            partial_contact_cracks: rep.partial_contact_cracks,
            steady_cycle_replayed: rep.steady_cycle_replayed,
        })
    }

    /// Write these fields into the JSON object of the node-level run (replacing its
    /// `beta`, `per_crack` and `state_at_g1`).
    pub fn write_into(&self, out: &mut serde_json::Value) {
        if let (serde_json::Value::Object(o), serde_json::Value::Object(fields)) =
            (out, serde_json::to_value(self).expect("serialisable"))
        {
            o.extend(fields);
        }
    }
}

/// One straight segment of a replayed cycle: its coordinates, the state at its start and
/// the exact solver's rows (one per piece, at the piece's end).
#[derive(Debug, Clone)]
pub struct SegmentTrace {
    /// Load coordinate at the start.
    pub ga: f64,
    /// Load coordinate at the end.
    pub gb: f64,
    /// External forces at the start.
    pub fa: Vec<f64>,
    /// External forces at the end.
    pub fb: Vec<f64>,
    /// `x` at the start.
    pub start: Vec<f64>,
    /// The rows of the pieces, in order.
    pub rows: Vec<TraceRow>,
}

/// Run one cycle of `program` on `sys` from state `x` (at the first vertex) with the exact
/// solver, recording every piece.
pub fn replay_steady_cycle(
    sys: &crate::system::FrictionSystem,
    program: &LoadProgram,
    x: &[f64],
    exact: &ExactOptions,
) -> Result<Vec<SegmentTrace>, SegmentFailure> {
    let mut ev = Exact::with_options(sys, exact.clone());
    replay_cycle_with(&mut ev, program, x)
}

/// Run one cycle of `program` from state `x` (at the first vertex) with the evolver `ev`,
/// recording the rows it reports for every segment.
pub fn replay_cycle_with(
    ev: &mut dyn Evolver,
    program: &LoadProgram,
    x: &[f64],
) -> Result<Vec<SegmentTrace>, SegmentFailure> {
    let mut x = crate::dense::col(x);
    let m = program.vertices.len();
    let mut out = Vec::with_capacity(m);
    for k in 0..m {
        let (ga, fa) = &program.vertices[k];
        let (gb, fb) = &program.vertices[(k + 1) % m];
        let start: Vec<f64> = x.iter().copied().collect();
        let mut rows: Vec<TraceRow> = Vec::new();
        ev.segment(&mut x, fa, fb, *ga, *gb, &mut rows)?;
        out.push(SegmentTrace {
            ga: *ga,
            gb: *gb,
            fa: fa.iter().copied().collect(),
            fb: fb.iter().copied().collect(),
            start,
            rows,
        });
    }
    Ok(out)
}

/// The per-crack report of cycle `res` run on `gs` along `program` (module doc). The
/// steady cycle is replayed (exact solver, `exact` settings) only if `res` converged; a
/// failure of the replay is returned as is.
pub fn crack_report(
    gs: &GalerkinSystem,
    program: &LoadProgram,
    res: &CycleResult,
    exact: &ExactOptions,
) -> Result<CrackCycleReport, SegmentFailure> {
    let nc = gs.layout.n_cracks();
    let t = gs.n_nodes();
    let mut active = vec![false; nc];
    for (i, a) in res.active_last_cycle.iter().enumerate() {
        active[gs.node_crack[i]] |= *a;
    }
    let n_active_nodes = res.active_last_cycle.iter().filter(|a| **a).count();
    let (mean_slip_at_g1, mean_opening_at_g1) = if res.state_at_g1.len() == 2 * t {
        gs.mean_jumps(&res.state_at_g1)
    } else {
        (Vec::new(), Vec::new())
    };
    let mut report = CrackCycleReport {
        per_crack: gs.per_crack_sum(&res.node_dissipation),
        beta: active.iter().filter(|a| **a).count() as f64 / nc.max(1) as f64,
        active,
        modes: gs.layout.all_modes().to_vec(),
        nodes_active_fraction: n_active_nodes as f64 / t.max(1) as f64,
        partial_slip_cracks: Vec::new(),
        partial_contact_cracks: Vec::new(),
        mean_slip_at_g1,
        mean_opening_at_g1,
        steady_cycle_replayed: false,
    };
    if !res.converged || res.state_at_g1.len() != 2 * t {
        return Ok(report);
    }
    let trace = replay_steady_cycle(&gs.system, program, &res.state_at_g1, exact)?;
    let (slip, contact) = partial_fractions(gs, &trace, &res.active_last_cycle);
    report.partial_slip_cracks = nonzero(&slip);
    report.partial_contact_cracks = nonzero(&contact);
    report.steady_cycle_replayed = true;
    Ok(report)
}

/// The cracks with a positive fraction.
fn nonzero(frac: &[f64]) -> Vec<CrackFraction> {
    frac.iter()
        .enumerate()
        .filter(|(_, f)| **f > 0.0)
        .map(|(crack, f)| CrackFraction {
            crack,
            fraction: f.min(1.0),
        })
        .collect()
}

/// Per crack, the fractions of the cycle `trace` with partial slip and with partial
/// contact (module doc); `active` is the protocol's per-node activity.
pub fn partial_fractions(
    gs: &GalerkinSystem,
    trace: &[SegmentTrace],
    active: &[bool],
) -> (Vec<f64>, Vec<f64>) {
    let nc = gs.layout.n_cracks();
    let share = 1.0 / trace.len().max(1) as f64;
    let (mut slip, mut contact) = (vec![0.0; nc], vec![0.0; nc]);
    for seg in trace {
        let len = (seg.gb - seg.ga).abs();
        if len == 0.0 {
            continue;
        }
        let mut g_prev = seg.ga;
        for row in &seg.rows {
            let piece = (row.g - g_prev).abs() / len * share;
            g_prev = row.g;
            if piece == 0.0 {
                continue;
            }
            for j in 0..nc {
                let nodes = gs.layout.range(j);
                let mut flags = [false; 4]; // slipping, stuck, open, closed
                for i in nodes {
                    match row.states[i] {
                        NodeState::SlipPos | NodeState::SlipNeg => {
                            flags[0] |= active.get(i).copied().unwrap_or(false);
                            flags[3] = true;
                        }
                        NodeState::Stick => {
                            flags[1] = true;
                            flags[3] = true;
                        }
                        NodeState::Open => flags[2] = true,
                    }
                }
                if flags[0] && flags[1] {
                    slip[j] += piece;
                }
                if flags[2] && flags[3] {
                    contact[j] += piece;
                }
            }
        }
    }
    (slip, contact)
}
