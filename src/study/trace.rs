//! The traced steady cycles behind the crack-state maps, the dissipation map and the
//! hysteresis loops, computed as work items of the run like the points.
//!
//! The figures of [`super::figures`] draw from records only. The ones that need a traced
//! steady cycle (`state_maps`, `dissipation_map`, `loops`) get it from a [`TraceRecord`]:
//! for every distinct load factor λ those figures ask for (in the order state maps,
//! dissipation map, loops), the plan holds a [`TracePoint`] numbered after the λ points,
//! and [`compute_trace`] reaches the steady cycle of the study's first system (population
//! 0, realisation 0, first target I, load 0, first f) from the zero start
//! ([`super::hysteresis::steady_cycle`]) and keeps what the figures draw: each crack's
//! dissipation, the crack states of every state map at that λ, the loop vertices, and
//! the uncoupled per-crack W (Eq. 44). Trace records are lines of `results.jsonl` like
//! point records (wrapped as `{"trace": {…}}`), so `--shard`, `--resume` and `merge` cover
//! that work. Cost: one steady-cycle run and one traced cycle per λ, O(events · N²).

use super::config::{FigureKind, Leg};
use super::hysteresis::{LoopPoint, loop_points, steady_cycle};
use super::plan::Plan;
use super::point::{cycle_options, uncoupled_result};
use crate::solver::NodeState;
use serde::{Deserialize, Serialize};

/// A traced-cycle work item: the first system at load factor λ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TracePoint {
    /// Work-item index: `plan.points.len() + k` for the k-th trace.
    pub index: usize,
    /// Load factor λ.
    pub lambda: f64,
}

/// The crack states of one state map (`output.state_maps[map]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSnapshot {
    /// Index into `output.state_maps`.
    pub map: usize,
    /// One character per crack: `s` stick, `+` slip in the positive sense, `-` slip in
    /// the negative sense, `o` open.
    pub states: String,
}

/// What the traced-cycle figures draw at one λ (one `{"trace": …}` line of
/// `results.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceRecord {
    /// Work-item index (see [`TracePoint::index`]).
    pub index: usize,
    /// Load factor λ.
    pub lambda: f64,
    /// Why there is no traced cycle (no cracks, invalid system, no steady state): the
    /// figures that need it report this as their note.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Total dissipation of the traced cycle.
    pub w: f64,
    /// Dissipation of each crack over the traced cycle.
    pub per_crack: Vec<f64>,
    /// Eq. (44) dissipation of each crack alone (proportional loads; `None` otherwise or
    /// when it could not be evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_crack_uncoupled: Option<Vec<f64>>,
    /// Crack states of the state maps at this λ.
    #[serde(default)]
    pub states: Vec<StateSnapshot>,
    /// Loop vertices, when `output.loops` holds this λ and the load is proportional.
    #[serde(default)]
    pub loop_points: Vec<LoopPoint>,
    /// Wall time in seconds (provenance only).
    pub seconds: f64,
}

impl TraceRecord {
    /// The record without its timing (what must agree between runs).
    pub fn without_timing(&self) -> TraceRecord {
        TraceRecord {
            seconds: 0.0,
            ..self.clone()
        }
    }

    /// The crack states of state map `map`, if recorded.
    pub fn states_of(&self, map: usize) -> Option<Vec<NodeState>> {
        self.states
            .iter()
            .find(|s| s.map == map)
            .map(|s| s.states.chars().map(state_of_char).collect())
    }
}

/// The traced-cycle work items a configuration asks for (module doc), numbered from
/// `first_index`.
pub fn trace_points(plan: &Plan, first_index: usize) -> Vec<TracePoint> {
    let figs = plan.config.figures();
    let out = &plan.config.output;
    let mut lambdas: Vec<f64> = Vec::new();
    if figs.contains(&FigureKind::StateMaps) {
        lambdas.extend(out.state_maps.iter().map(|m| m.lambda));
    }
    if figs.contains(&FigureKind::DissipationMap)
        && let Some(l) = dissipation_lambda(plan)
    {
        lambdas.push(l);
    }
    if figs.contains(&FigureKind::Loops) {
        lambdas.extend(out.loops.iter().copied());
    }
    let mut seen: Vec<u64> = Vec::new();
    let mut points = Vec::new();
    for l in lambdas {
        if !seen.contains(&l.to_bits()) {
            seen.push(l.to_bits());
            points.push(TracePoint {
                index: first_index + points.len(),
                lambda: l,
            });
        }
    }
    points
}

/// λ of the dissipation map: `output.dissipation_lambda`, else the largest λ of the first
/// system.
pub fn dissipation_lambda(plan: &Plan) -> Option<f64> {
    plan.config
        .output
        .dissipation_lambda
        .or_else(|| plan.groups.first().and_then(|g| g.lambdas.last().copied()))
}

/// Compute one traced-cycle work item (never panics on bad data: failures are kept in
/// `error`).
pub fn compute_trace(plan: &Plan, t: &TracePoint) -> TraceRecord {
    let t0 = std::time::Instant::now();
    let mut rec = TraceRecord {
        index: t.index,
        lambda: t.lambda,
        error: None,
        w: 0.0,
        per_crack: Vec::new(),
        per_crack_uncoupled: None,
        states: Vec::new(),
        loop_points: Vec::new(),
        seconds: 0.0,
    };
    if let Err(e) = fill(plan, t.lambda, &mut rec) {
        rec.error = Some(e);
    }
    rec.seconds = t0.elapsed().as_secs_f64();
    rec
}

fn fill(plan: &Plan, lambda: f64, rec: &mut TraceRecord) -> Result<(), String> {
    let g = plan.groups.first().ok_or("the study has no system")?;
    let real = plan.realisation_of(g);
    let set = real.cracks.as_ref().map_err(Clone::clone)?;
    let sys = plan.system(g)?;
    let cyc = steady_cycle(&sys, lambda, None, &cycle_options(plan))?;
    rec.w = cyc.w();
    rec.per_crack = cyc.per_crack.clone();
    let out = &plan.config.output;
    for (k, m) in out.state_maps.iter().enumerate() {
        if m.lambda.to_bits() == lambda.to_bits() {
            rec.states.push(StateSnapshot {
                map: k,
                states: cyc.states_at(m.g, m.leg).into_iter().map(char_of_state).collect(),
            });
        }
    }
    let load = &plan.config.load[g.load];
    rec.per_crack_uncoupled = uncoupled_result(plan, g, lambda).map(|u| u.per_crack);
    if let Some(s1) = load.amplitude()
        && out.loops.iter().any(|l| l.to_bits() == lambda.to_bits())
    {
        rec.loop_points = loop_points(set, &sys, &cyc, &s1, load.p0, real.area.unwrap_or(1.0));
    }
    Ok(())
}

/// The name of a leg in tables and titles.
pub fn leg_name(leg: Leg) -> &'static str {
    match leg {
        Leg::Down => "unloading",
        Leg::Up => "reloading",
    }
}

fn char_of_state(s: NodeState) -> char {
    match s {
        NodeState::Stick => 's',
        NodeState::SlipPos => '+',
        NodeState::SlipNeg => '-',
        NodeState::Open => 'o',
    }
}

fn state_of_char(c: char) -> NodeState {
    match c {
        '+' => NodeState::SlipPos,
        '-' => NodeState::SlipNeg,
        'o' => NodeState::Open,
        _ => NodeState::Stick,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_characters_round_trip() {
        for s in [
            NodeState::Stick,
            NodeState::SlipPos,
            NodeState::SlipNeg,
            NodeState::Open,
        ] {
            assert_eq!(state_of_char(char_of_state(s)), s);
        }
    }
}
