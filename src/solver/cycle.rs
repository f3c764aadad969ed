//! The loading protocol and the steady cycle (Sections 4.2, 5).
//!
//! Protocol (fixed; recorded in every output as [`PROTOCOL`]):
//! 1. Start at the program's start point (g = 0, `S = p0 S0` for proportional loading)
//!    with the prescribed slips `v0` (default 0) and `w = 0`, if that state is admissible
//!    (`P ≥ 0`, `|Q| ≤ fP` to a tolerance of `1e-12 ×` force scale). Otherwise `v0` is
//!    discarded and the start point is reached by a quasi-static proportional ramp
//!    `s F_start`, `s: 0 → 1`, from the unloaded state `x = 0` (`initial_ramp_used`).
//! 2. Move to the first vertex of the cycle (g: 0 → 1).
//! 3. Repeat the closed cycle of vertices (g: 1 → −1 → 1), until the state `x` at the
//!    first vertex repeats to `tol × (force scale)/k` in the max norm, or `max_cycles`.
//!
//! W is the dissipation of the last cycle; β the fraction of nodes that slipped (|Δv| >
//! `gap_tol ×` force scale / k on some piece) or were open at some time in the last cycle.
//! Rate independence means only the path of the external forces matters, not g(t).

use super::exact::{Exact, ExactOptions};
use super::incremental::Incremental;
use super::{Evolver, SegmentFailure, TraceSink};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{Stress, nodal_forces};
use crate::system::FrictionSystem;
use nalgebra::DVector;
use serde::Serialize;

/// The protocol, as recorded in outputs.
pub const PROTOCOL: &str = "start at g=0 with v=v0, w=0 if admissible (else ramp s*F(g=0), s:0->1, from x=0); \
then g:0->1; then cycles 1->-1->1 (or the path's vertices) until x at the first vertex repeats to tol*(force scale)/k";

/// "W = 0" threshold relative to (force scale)²/k, where the force scale is the largest
/// external force on the program: round-off leaves ~1e-14 there.
pub const W_ZERO_REL: f64 = 1e-12;

/// A piecewise-linear closed load program in force space.
#[derive(Debug, Clone)]
pub struct LoadProgram {
    /// External forces at the start (g = 0).
    pub start: DVector<f64>,
    /// Cycle vertices `(g, F)`, visited in order and closed back to the first.
    pub vertices: Vec<(f64, DVector<f64>)>,
}

impl LoadProgram {
    /// Proportional periodic loading `F0 + λ g F1`: start at g = 0, vertices g = 1, −1.
    pub fn proportional(sys: &FrictionSystem, lambda: f64) -> Self {
        let up = &sys.mean_load + &sys.amplitude * lambda;
        let down = &sys.mean_load - &sys.amplitude * lambda;
        LoadProgram {
            start: sys.mean_load.clone(),
            vertices: vec![(1.0, up), (-1.0, down)],
        }
    }

    /// A closed path of far-field stress states `p0 S_k` (vertex k at coordinate g = k),
    /// starting at the first vertex. Non-proportional loading (e.g. rotating principal
    /// axes) is a path with more than two distinct directions.
    pub fn stress_path(set: &CrackSet, path: &[Stress], p0: f64) -> Result<Self, InputError> {
        if path.len() < 2 {
            return Err(InputError::invalid("load path", "needs at least two vertices"));
        }
        let vertices: Vec<(f64, DVector<f64>)> = path
            .iter()
            .enumerate()
            .map(|(k, s)| (k as f64, nodal_forces(set, &s.scaled(p0))))
            .collect();
        Ok(LoadProgram {
            start: vertices[0].1.clone(),
            vertices,
        })
    }
}

/// Which algorithm advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Exact event-driven solver ([`Exact`]).
    Exact,
    /// Incremental LCP stepping with this many steps per straight segment ([`Incremental`]).
    Incremental(usize),
}

/// Settings of a cyclic run.
#[derive(Debug, Clone)]
pub struct CycleOptions {
    /// Maximum number of full cycles. Default 200; must be ≥ 1.
    pub max_cycles: usize,
    /// Steady-state tolerance relative to (force scale)/k. Default 1e-9; valid (0, 1e-2].
    pub tol: f64,
    /// Algorithm. Default exact.
    pub method: Method,
    /// Exact-solver settings.
    pub exact: ExactOptions,
}

impl Default for CycleOptions {
    fn default() -> Self {
        CycleOptions {
            max_cycles: 200,
            tol: 1e-9,
            method: Method::Exact,
            exact: ExactOptions::default(),
        }
    }
}

impl CycleOptions {
    /// Check the ranges stated on each field.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.max_cycles == 0 {
            return Err(InputError::invalid("--max-cycles", "must be ≥ 1"));
        }
        if !(self.tol > 0.0 && self.tol <= 1e-2) {
            return Err(InputError::invalid(
                "tol",
                format!("must satisfy 0 < tol ≤ 1e-2, got {}", self.tol),
            ));
        }
        if let Method::Incremental(s) = self.method
            && s == 0
        {
            return Err(InputError::invalid("--steps", "must be ≥ 1"));
        }
        self.exact.validate()
    }
}

/// Outcome of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// A steady cycle was reached.
    Converged,
    /// `max_cycles` cycles ran without the state repeating.
    MaxCycles,
    /// A segment failed (ill-posed rate problem, LCP failure, event cap).
    Failed,
}

/// Result of a cyclic run.
#[derive(Debug, Clone, Serialize)]
pub struct CycleResult {
    /// Outcome.
    pub status: RunStatus,
    /// The failure, if any.
    pub failure: Option<SegmentFailure>,
    /// Dissipation of the last full cycle (`None` if no cycle completed or the run failed).
    pub w: Option<f64>,
    /// Dissipation of every completed cycle.
    pub w_per_cycle: Vec<f64>,
    /// Dissipation of the initial ramp (if any) and of the first leg to the first vertex.
    pub w_initial: f64,
    /// Fraction of nodes active (slip or open) in the last cycle.
    pub beta: f64,
    /// Per node: active in the last cycle.
    pub active_last_cycle: Vec<bool>,
    /// Completed cycles.
    pub cycles: usize,
    /// True iff status is converged.
    pub converged: bool,
    /// Whether v0 was inadmissible and the start was reached by a ramp.
    pub initial_ramp_used: bool,
    /// `x = [v; w]` at the first vertex (g = 1) at the end.
    pub state_at_g1: Vec<f64>,
    /// Events (exact) or steps (incremental) in all.
    pub events: usize,
    /// Rate problems whose uniqueness was not proven (exact method).
    pub unverified_events: usize,
    /// Converged with W of the last cycle below [`W_ZERO_REL`] (force scale)²/k.
    pub shakes_down: bool,
}

impl CycleResult {
    /// A result with status `Failed`, no W and nothing run yet, for `n` nodes (the start
    /// of every run, and the answer when a run cannot start).
    pub(crate) fn failed(n: usize, failure: Option<SegmentFailure>) -> CycleResult {
        CycleResult {
            status: RunStatus::Failed,
            failure,
            w: None,
            w_per_cycle: Vec::new(),
            w_initial: 0.0,
            beta: 0.0,
            active_last_cycle: vec![false; n],
            cycles: 0,
            converged: false,
            initial_ramp_used: false,
            state_at_g1: Vec::new(),
            events: 0,
            unverified_events: 0,
            shakes_down: false,
        }
    }
}

/// True if `x = [v0; 0]` is admissible under external forces `f`.
pub fn admissible(sys: &FrictionSystem, f: &DVector<f64>, x: &DVector<f64>) -> bool {
    let n = sys.n();
    let r = f + &sys.stiffness * x;
    let tol = 1e-12 * f.amax().max(f64::MIN_POSITIVE);
    (0..n).all(|j| r[n + j] >= -tol && r[j].abs() <= sys.friction[j] * r[n + j].max(0.0) + tol)
}

/// Run the protocol on `sys` along `program` from initial slips `v0` (length N; `None` = 0).
pub fn run_cycles(
    sys: &FrictionSystem,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &CycleOptions,
    trace: &mut dyn TraceSink,
) -> CycleResult {
    match opts.method {
        Method::Exact => {
            let mut ev = Exact::with_options(sys, opts.exact.clone());
            let mut res = drive(sys, program, v0, opts, &mut ev, trace);
            res.events = ev.events();
            res.unverified_events = ev.unverified_events();
            res
        }
        Method::Incremental(steps) => {
            let mut ev = Incremental::new(sys, steps);
            drive(sys, program, v0, opts, &mut ev, trace)
        }
    }
}

fn drive(
    sys: &FrictionSystem,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &CycleOptions,
    ev: &mut dyn Evolver,
    trace: &mut dyn TraceSink,
) -> CycleResult {
    let n = sys.n();
    let mut x = DVector::zeros(2 * n);
    if let Some(v0) = v0 {
        x.rows_mut(0, n).copy_from_slice(v0);
    }
    let mut res = CycleResult::failed(n, None);
    let g0 = 0.0;
    let mut steps: usize = 0;
    let mut go = |x: &mut DVector<f64>,
                  fa: &DVector<f64>,
                  fb: &DVector<f64>,
                  ga: f64,
                  gb: f64,
                  active: &mut Vec<bool>|
     -> Result<f64, SegmentFailure> {
        let rep = ev.segment(x, fa, fb, ga, gb, trace)?;
        steps += rep.events;
        for (a, b) in active.iter_mut().zip(&rep.active) {
            *a |= *b;
        }
        Ok(rep.dissipation)
    };
    let mut scratch = vec![false; n];
    if !admissible(sys, &program.start, &x) {
        res.initial_ramp_used = true;
        x.fill(0.0);
        let zero = DVector::zeros(2 * n);
        match go(&mut x, &zero, &program.start, g0, g0, &mut scratch) {
            Ok(d) => res.w_initial += d,
            Err(e) => {
                res.failure = Some(e);
                return res;
            }
        }
    }
    let (g_first, f_first) = &program.vertices[0];
    match go(&mut x, &program.start, f_first, g0, *g_first, &mut scratch) {
        Ok(d) => res.w_initial += d,
        Err(e) => {
            res.failure = Some(e);
            return res;
        }
    }
    let kscale = sys.k_scale();
    let fscale = program
        .vertices
        .iter()
        .map(|v| v.1.amax())
        .fold(program.start.amax(), f64::max)
        .max(f64::MIN_POSITIVE);
    let ss_tol = opts.tol * fscale / kscale;
    let w_zero = W_ZERO_REL * fscale * fscale / kscale;
    let m = program.vertices.len();
    let mut prev = x.clone();
    for _ in 0..opts.max_cycles {
        let mut active = vec![false; n];
        let mut w = 0.0;
        for k in 0..m {
            let (ga, fa) = &program.vertices[k];
            let (gb, fb) = &program.vertices[(k + 1) % m];
            match go(&mut x, fa, fb, *ga, *gb, &mut active) {
                Ok(d) => w += d,
                Err(e) => {
                    res.failure = Some(e);
                    res.status = RunStatus::Failed;
                    res.w = None;
                    res.state_at_g1 = x.iter().copied().collect();
                    return res;
                }
            }
        }
        res.cycles += 1;
        res.w_per_cycle.push(w);
        res.w = Some(w);
        res.active_last_cycle = active;
        let dx = (&x - &prev).amax();
        prev.copy_from(&x);
        // Near shakedown W decays geometrically to 0 and x converges long before W is at
        // round-off level: keep cycling while W is still falling fast, so that a system
        // that shakes down reports W = 0 (below W_ZERO_REL (force scale)²/k).
        let k = res.w_per_cycle.len();
        let decaying = k >= 2 && w > w_zero && w < 0.5 * res.w_per_cycle[k - 2];
        if dx <= ss_tol && !decaying {
            res.status = RunStatus::Converged;
            res.converged = true;
            break;
        }
        res.status = RunStatus::MaxCycles;
    }
    res.shakes_down = res.converged && res.w.is_some_and(|w| w.abs() <= w_zero);
    res.beta = res.active_last_cycle.iter().filter(|a| **a).count() as f64 / n as f64;
    res.state_at_g1 = x.iter().copied().collect();
    res.events = steps;
    res
}
