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

use super::GalerkinSystem;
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
