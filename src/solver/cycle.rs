//! The loading protocol and the steady cycle (Sections 4.2, 5): one driver,
//! [`run_protocol`], for every method (exact, incremental, large-N).
//!
//! Protocol (fixed; recorded in every output as [`PROTOCOL`]):
//! 1. Start at the program's start point (g = 0, `S = p0 S0` for proportional loading,
//!    the centre [`StressPath::start`] for a path) with the prescribed slips `v0` (default 0) and
//!    `w = 0`, if that state is admissible (`P ≥ 0`, `|Q| ≤ fP` to a tolerance of
//!    `1e-12 ×` force scale). Otherwise `v0` is discarded and the start point is reached
//!    by a quasi-static proportional ramp `s F_start`, `s: 0 → 1`, from the unloaded
//!    state `x = 0` (`initial_ramp_used`).
//! 2. Move to the first vertex of the cycle (g: 0 → 1).
//! 3. Repeat the closed cycle of vertices (g: 1 → −1 → 1, or the path's vertices) until
//!    the state `x` at the first vertex repeats to `tol × Fs/k` in the max norm and W is
//!    no longer decaying (below), or `max_cycles` cycles ran.
//!
//! *Two-cycle repeat.* A method resolves a state only to its own
//! [`Evolver::resolution`] × `Fs/k` (the exact solver decides event boundaries to
//! `gap_tol`, default 1e-10). With `tol` below that, a steady cycle can end in either of
//! two states closer than the resolution, alternately (seen on a 269-node system at
//! `tol = 1e-12`: states 2.1e-12 Fs/k apart, W of successive cycles equal to 1e-13, for
//! 2000 cycles). So the state also counts as repeating when it equals the state two
//! cycles back to `tol × Fs/k` and the last two end states differ by less than the
//! resolution. For `tol ≥` the resolution (the default `tol = 1e-9` of the exact
//! method) this adds nothing to the first test.
//!
//! The scales are the problem's own ([`Scales`]): `Fs` is the largest external force on
//! the program (start and vertices), `k` the stiffness scale of the [`Operator`]; every
//! tolerance is relative to them, so any consistent units give the same W*, β, statuses
//! and event counts.
//!
//! *Decay rule.* Near shakedown W decays geometrically to 0 and `x` converges long before
//! W is at round-off: while W exceeds the zero threshold and fell by more than half in
//! the last cycle, cycling continues, so a system that shakes down reports W = 0.
//!
//! *W and β.* W is the dissipation of the last cycle; "W = 0" (shakedown) means
//! `|W| ≤ W_tol` ([`CycleResult::w_tol`]) with
//! `W_tol = max(W_ZERO_REL × Fs²/k, resolution × Fs × Σ_j ∫|dv_j|)`: W is the sum of
//! `|Q_j| |dv_j|` over the slipping pieces, and a method that resolves forces only to
//! `resolution × Fs` (the exact solver's `gap_tol`; event boundaries and the forces at them
//! are decided to that) leaves up to that force times the slip travelled in the
//! cycle. Seen (three cracks that open in every cycle and slip freely while open, P = 0):
//! W = −1.8e-12 with Fs = 0.57 and Σ_j ∫|dv_j| = 0.28, a force of 1.1e-11 Fs along the
//! slip, above `W_ZERO_REL Fs²/k` and a tenth of `W_tol`. The decay
//! rule below keeps the stricter `W_ZERO_REL × Fs²/k`, so it never stops cycling earlier. A node counts as active in the steady cycle iff its slip
//! total variation `∫|dv_j|` over the last cycle or its largest opening `w_j` in it
//! exceeds the activity margin `max(ACTIVE_MARGIN_REL, ACTIVE_TOL_FACTOR × tol) × Fs/k`.
//! A node still creeping towards its steady state moves by at most `tol × Fs/k` in the
//! last cycle (that is the convergence test), so it stays at least 100× below the
//! margin and does not count; and for every `tol ≤ 1e-8` the margin is the fixed
//! `1e-6 Fs/k`, so tightening `tol` does not change β. β is the fraction of active nodes.
//! Per node, the last cycle's `W_j`, slip variation and largest opening are reported, so
//! the distance of every node from the margin can be seen.
//!
//! Rate independence means only the path of the external forces matters, not g(t). The
//! driver's own cost is O(N) per segment plus one operator product for the admissibility
//! test; the evolver's cost dominates.

use super::exact::{Exact, ExactOptions};
use super::incremental::Incremental;
use super::{Evolver, Leg, Operator, SegmentFailure, SegmentReport, TraceSink};
use crate::dense::{Col, ColExt};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{Stress, nodal_forces};
use crate::system::FrictionSystem;
use serde::Serialize;

/// The protocol, as recorded in outputs.
pub const PROTOCOL: &str = "start at g=0 with v=v0, w=0 if admissible (else ramp s*F(g=0), s:0->1, from x=0); \
then g:0->1; then cycles 1->-1->1 (or the path's vertices) until x at the first vertex repeats to tol*Fs/k \
(or repeats to tol*Fs/k after two cycles whose states differ by less than the solver's resolution) and W is not \
decaying; beta counts nodes whose slip variation or max opening in the last cycle exceeds \
max(1e-6, 100 tol)*Fs/k";

/// "W = 0" threshold relative to `Fs²/k`, where the force scale `Fs` is the largest
/// external force on the program: round-off leaves ~1e-14 there.
pub const W_ZERO_REL: f64 = 1e-12;

/// Floor of the activity margin of β, relative to `Fs/k` (module doc).
pub const ACTIVE_MARGIN_REL: f64 = 1e-6;

/// The activity margin is at least this multiple of the steady-state tolerance.
pub const ACTIVE_TOL_FACTOR: f64 = 100.0;

/// Smallest and largest magnitude accepted for the problem's scales (`Fs`, `k`, `Fs/k`,
/// `Fs²/k`): inside this range their squares and the solvers' products stay normal
/// floating-point numbers.
pub const SCALE_RANGE: (f64, f64) = (1e-150, 1e150);

/// A closed path of far-field stress vertices `S_k` (in units of `p0`), its centre `S_c`
/// and the stress scale `p0`.
///
/// The one meaning of the load factor for a path: λ scales the path about its centre,
/// vertex k at λ being `p0 (S_c + λ (S_k − S_c))`, and a run starts at the centre `p0 S_c`
/// (g = 0), as proportional loading `S0 ± λ S1` starts at `S0`. A path read from a file is
/// centred on its first vertex ([`StressPath::about_first_vertex`]); a study's path is
/// given as offsets `d_k` about its mean stress `s0` ([`StressPath::about`] with
/// `S_k = s0 + d_k`).
#[derive(Debug, Clone, PartialEq)]
pub struct StressPath {
    /// Vertices in units of `p0`, visited in order and closed back to the first (≥ 2).
    pub vertices: Vec<Stress>,
    /// The centre `S_c` about which λ scales the path, in units of `p0`; the run starts here.
    pub centre: Stress,
    /// Stress scale `p0`, finite and > 0.
    pub p0: f64,
}

impl StressPath {
    /// The path through `vertices`, centred on its first vertex.
    pub fn about_first_vertex(vertices: Vec<Stress>, p0: f64) -> Self {
        let centre = vertices.first().copied().unwrap_or_default();
        StressPath { vertices, centre, p0 }
    }

    /// The path `centre + offsets[k]`, centred on `centre` (a study's `s0` and `path`).
    pub fn about(centre: Stress, offsets: &[Stress], p0: f64) -> Self {
        StressPath {
            vertices: offsets.iter().map(|d| centre.plus(d)).collect(),
            centre,
            p0,
        }
    }

    /// The vertices at load factor `lambda`, in absolute stress:
    /// `p0 (S_c + λ (S_k − S_c))`. λ = 1 is the path exactly as given.
    pub fn scaled_vertices(&self, lambda: f64) -> Vec<Stress> {
        #[allow(clippy::float_cmp)]
        if lambda == 1.0 {
            return self.vertices.iter().map(|s| s.scaled(self.p0)).collect();
        }
        let c = self.centre;
        self.vertices
            .iter()
            .map(|s| c.plus(&s.plus(&c.scaled(-1.0)).scaled(lambda)).scaled(self.p0))
            .collect()
    }

    /// The start of a run on this path, `p0 S_c`.
    pub fn start(&self) -> Stress {
        self.centre.scaled(self.p0)
    }

    /// Check: at least two vertices, finite components, `p0` finite and > 0, `lambda`
    /// finite and ≥ 0; errors name `path`, `p0` or `lambda`.
    pub fn validate(&self, lambda: f64) -> Result<(), InputError> {
        if self.vertices.len() < 2 {
            return Err(InputError::invalid("path", "needs at least two vertices"));
        }
        if let Some(k) = self
            .vertices
            .iter()
            .position(|s| ![s.sxx, s.sxy, s.syy].iter().all(|x| x.is_finite()))
        {
            return Err(InputError::invalid("path", format!("vertex {k} is not finite")));
        }
        let c = self.centre;
        if ![c.sxx, c.sxy, c.syy].iter().all(|x| x.is_finite()) {
            return Err(InputError::invalid("path", "the centre is not finite"));
        }
        if !(self.p0.is_finite() && self.p0 > 0.0) {
            return Err(InputError::invalid(
                "p0",
                format!("must be finite and > 0, got {}", self.p0),
            ));
        }
        check_lambda(lambda)
    }
}

/// Check `lambda` finite and ≥ 0, naming `lambda`.
pub fn check_lambda(lambda: f64) -> Result<(), InputError> {
    if lambda.is_finite() && lambda >= 0.0 {
        Ok(())
    } else {
        Err(InputError::invalid(
            "lambda",
            format!("must be finite and ≥ 0, got {lambda}"),
        ))
    }
}

/// A piecewise-linear closed load program in force space.
#[derive(Debug, Clone)]
pub struct LoadProgram {
    /// External forces at the start (g = 0).
    pub start: Col<f64>,
    /// Cycle vertices `(g, F)`, visited in order and closed back to the first.
    pub vertices: Vec<(f64, Col<f64>)>,
}

impl LoadProgram {
    /// Proportional periodic loading `F0 + λ g F1`: start at g = 0, vertices g = 1, −1.
    pub fn proportional(sys: &FrictionSystem, lambda: f64) -> Self {
        Self::proportional_forces(&sys.mean_load, &sys.amplitude, lambda)
    }

    /// Proportional periodic loading from the mean forces `f0` and the amplitude `f1`.
    pub fn proportional_forces(f0: &Col<f64>, f1: &Col<f64>, lambda: f64) -> Self {
        LoadProgram {
            start: f0.clone(),
            vertices: vec![(1.0, f0 + f1 * lambda), (-1.0, f0 - f1 * lambda)],
        }
    }

    /// A closed path of far-field stress states (vertex k at coordinate g = k) at load
    /// factor `lambda` ([`StressPath::scaled_vertices`]), starting at its centre
    /// ([`StressPath::start`]).
    /// Non-proportional loading (e.g. rotating principal axes) is a path with more than
    /// two distinct directions.
    pub fn stress_path(set: &CrackSet, path: &StressPath, lambda: f64) -> Result<Self, InputError> {
        Self::stress_path_with(path, lambda, &|s| nodal_forces(set, s))
    }

    /// [`LoadProgram::stress_path`] for any map `forces` from an absolute remote stress to
    /// the system's external forces (e.g. the node loads of the higher-order model).
    pub fn stress_path_with(
        path: &StressPath,
        lambda: f64,
        forces: &dyn Fn(&Stress) -> Col<f64>,
    ) -> Result<Self, InputError> {
        path.validate(lambda)?;
        let vertices: Vec<(f64, Col<f64>)> = path
            .scaled_vertices(lambda)
            .iter()
            .enumerate()
            .map(|(k, s)| (k as f64, forces(s)))
            .collect();
        Ok(LoadProgram {
            start: forces(&path.start()),
            vertices,
        })
    }

    /// The force scale `Fs`: the largest `|F|∞` of the start and the vertices (≥ 0).
    pub fn force_scale(&self) -> f64 {
        self.vertices
            .iter()
            .map(|v| v.1.amax())
            .fold(self.start.amax(), f64::max)
    }
}

/// The scales of a problem, to which every tolerance of the protocol is relative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scales {
    /// Force scale `Fs` ([`LoadProgram::force_scale`]).
    pub force: f64,
    /// Stiffness scale `k` ([`Operator::k`]).
    pub k: f64,
}

impl Scales {
    /// The scales of `op` under `program`. Errors (naming `p0`, the usual cause, with the
    /// offending value) if `Fs`, `k`, `Fs/k` or `Fs²/k` is not finite or lies outside
    /// [`SCALE_RANGE`] (a zero load is allowed: nothing moves), or `k ≤ 0`.
    pub fn new(op: &dyn Operator, program: &LoadProgram) -> Result<Scales, InputError> {
        let (lo, hi) = SCALE_RANGE;
        let k = op.k();
        if !(k.is_finite() && k >= lo && k <= hi) {
            return Err(InputError::invalid(
                "stiffness",
                format!(
                    "the stiffness scale k = {k:e} (set by μ) is outside [{lo:e}, {hi:e}]: use units in which it is representable"
                ),
            ));
        }
        let force = program.force_scale();
        if !force.is_finite() {
            return Err(InputError::invalid(
                "p0",
                "the external forces (p0 × crack length) are not finite: p0 or the crack lengths overflow",
            ));
        }
        if force > 0.0 {
            for (what, v) in [
                ("the force scale Fs = p0·a", force),
                ("the displacement scale Fs/k", force / k),
                ("the energy scale Fs²/k", force * force / k),
            ] {
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return Err(InputError::invalid(
                        "p0",
                        format!(
                            "{what} = {v:e} (Fs = {force:e}, k = {k:e}) is outside [{lo:e}, {hi:e}]: \
                             choose units (p0, μ, lengths) in which it is representable"
                        ),
                    ));
                }
            }
        }
        Ok(Scales { force, k })
    }

    /// The displacement tolerance `tol × Fs/k`.
    pub fn displacement(&self, tol: f64) -> f64 {
        tol * self.force / self.k
    }

    /// The "W = 0" threshold `W_ZERO_REL × Fs²/k`.
    pub fn w_zero(&self) -> f64 {
        W_ZERO_REL * self.force * self.force / self.k
    }

    /// The activity margin of β for steady-state tolerance `tol` (module doc).
    pub fn active_margin(&self, tol: f64) -> f64 {
        self.displacement(ACTIVE_MARGIN_REL.max(ACTIVE_TOL_FACTOR * tol))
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

/// The driver's own settings, shared by every method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Protocol {
    /// Maximum number of full cycles; ≥ 1.
    pub max_cycles: usize,
    /// Steady-state tolerance relative to `Fs/k`; valid (0, 1e-2].
    pub tol: f64,
}

impl Protocol {
    /// Check the ranges stated on each field; errors name `max_cycles` or `tol`.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.max_cycles == 0 {
            return Err(InputError::invalid("max_cycles", "must be ≥ 1"));
        }
        if !(self.tol > 0.0 && self.tol <= 1e-2) {
            return Err(InputError::invalid(
                "tol",
                format!("must satisfy 0 < tol ≤ 1e-2, got {}", self.tol),
            ));
        }
        Ok(())
    }
}

/// Settings of a cyclic run with the dense system.
#[derive(Debug, Clone)]
pub struct CycleOptions {
    /// Maximum number of full cycles. Default 200; must be ≥ 1.
    pub max_cycles: usize,
    /// Steady-state tolerance relative to `Fs/k`. Default 1e-9; valid (0, 1e-2].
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
    /// The driver's settings.
    pub fn protocol(&self) -> Protocol {
        Protocol {
            max_cycles: self.max_cycles,
            tol: self.tol,
        }
    }

    /// Check the ranges stated on each field; errors name the field (`max_cycles`,
    /// `tol`, `steps`, or the exact solver's).
    pub fn validate(&self) -> Result<(), InputError> {
        self.protocol().validate()?;
        if let Method::Incremental(s) = self.method
            && s == 0
        {
            return Err(InputError::invalid("steps", "must be ≥ 1"));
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
    /// A segment failed (ill-posed rate problem, LCP failure, event cap, invalid input).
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
    /// Fraction of nodes active in the last cycle (module doc: the β rule).
    pub beta: f64,
    /// Per node: active in the last cycle (β rule).
    pub active_last_cycle: Vec<bool>,
    /// Per node: dissipation `W_j` in the last cycle (not normalised).
    pub node_dissipation: Vec<f64>,
    /// Per node: slip total variation `∫|dv_j|` over the last cycle.
    pub slip_variation: Vec<f64>,
    /// Per node: largest opening `w_j` in the last cycle.
    pub max_opening: Vec<f64>,
    /// The activity margin used for β, in the units of `v` and `w` ([`Scales::active_margin`]).
    pub active_margin: f64,
    /// Completed cycles.
    pub cycles: usize,
    /// True iff status is converged.
    pub converged: bool,
    /// Whether v0 was inadmissible and the start was reached by a ramp.
    pub initial_ramp_used: bool,
    /// `x = [v; w]` at the first vertex (g = 1) at the end.
    pub state_at_g1: Vec<f64>,
    /// Events (exact) or steps (incremental, large-N) in all.
    pub events: usize,
    /// Rate problems whose uniqueness was not proven (exact method).
    pub unverified_events: usize,
    /// Each of those rate problems: its load coordinate and the nodes of the undecided block.
    pub unverified: Vec<super::exact::UnverifiedEvent>,
    /// The "W = 0" threshold of this run (module doc: `max(W_ZERO_REL Fs²/k, resolution ×
    /// Fs × Σ_j ∫|dv_j|)` over the last cycle), in the units of W.
    pub w_tol: f64,
    /// Converged with `|W| ≤` [`CycleResult::w_tol`] in the last cycle.
    pub shakes_down: bool,
}

impl CycleResult {
    /// A result with status `Failed`, no W and nothing run yet, for `n` nodes (the start
    /// of every run, and the answer when a run cannot start).
    pub fn failed(n: usize, failure: Option<SegmentFailure>) -> CycleResult {
        CycleResult {
            status: RunStatus::Failed,
            failure,
            w: None,
            w_per_cycle: Vec::new(),
            w_initial: 0.0,
            beta: 0.0,
            active_last_cycle: vec![false; n],
            node_dissipation: vec![0.0; n],
            slip_variation: vec![0.0; n],
            max_opening: vec![0.0; n],
            active_margin: 0.0,
            cycles: 0,
            converged: false,
            initial_ramp_used: false,
            state_at_g1: Vec::new(),
            events: 0,
            unverified_events: 0,
            unverified: Vec::new(),
            w_tol: 0.0,
            shakes_down: false,
        }
    }

    /// The failure message if the run could not start because of its input
    /// ([`SegmentFailure::InvalidInput`]).
    pub fn input_error(&self) -> Option<&str> {
        match &self.failure {
            Some(SegmentFailure::InvalidInput { message }) => Some(message),
            _ => None,
        }
    }

    /// Reorder every per-node field from internal node `p` to input index `perm[p]`
    /// (the large-N method renumbers nodes).
    pub(crate) fn unpermute(&mut self, perm: &[u32]) {
        let n = perm.len();
        fn scatter<T: Copy + Default>(v: &mut Vec<T>, perm: &[u32]) {
            if v.len() != perm.len() {
                return;
            }
            let mut out = vec![T::default(); v.len()];
            for (p, &i) in perm.iter().enumerate() {
                out[i as usize] = v[p];
            }
            *v = out;
        }
        scatter(&mut self.active_last_cycle, perm);
        scatter(&mut self.node_dissipation, perm);
        scatter(&mut self.slip_variation, perm);
        scatter(&mut self.max_opening, perm);
        if self.state_at_g1.len() == 2 * n {
            let (mut v, mut w) = (self.state_at_g1[..n].to_vec(), self.state_at_g1[n..].to_vec());
            scatter(&mut v, perm);
            scatter(&mut w, perm);
            v.extend(w);
            self.state_at_g1 = v;
        }
    }
}

/// True if `x = [v0; 0]` is admissible under external forces `f` (dense system).
pub fn admissible(sys: &FrictionSystem, f: &Col<f64>, x: &Col<f64>) -> bool {
    admissible_for(sys, f, x)
}

/// True if `x` is admissible under external forces `f`: `P ≥ 0` and `|Q| ≤ fP` to
/// `1e-12 × ‖f‖∞` at every node. A huge friction coefficient (`fP` overflowing to ∞)
/// admits every closed node.
pub fn admissible_for(op: &dyn Operator, f: &Col<f64>, x: &Col<f64>) -> bool {
    let n = op.n();
    let kx = op.apply(x.as_slice());
    let tol = 1e-12 * f.amax().max(f64::MIN_POSITIVE);
    let fr = op.friction();
    (0..n).all(|j| {
        let (q, p) = (f[j] + kx[j], f[n + j] + kx[n + j]);
        let cone = if p > 0.0 { fr[j] * p } else { 0.0 };
        p >= -tol && q.abs() <= cone + tol
    })
}

/// Run the protocol on the dense system `sys` along `program` from initial slips `v0`
/// (length N; `None` = 0) with the method of `opts`.
pub fn run_cycles(
    sys: &FrictionSystem,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &CycleOptions,
    trace: &mut dyn TraceSink,
) -> CycleResult {
    if let Err(e) = opts.validate() {
        return CycleResult::failed(
            sys.n(),
            Some(SegmentFailure::InvalidInput {
                message: e.to_string(),
            }),
        );
    }
    match opts.method {
        Method::Exact => {
            let mut ev = Exact::with_options(sys, opts.exact.clone());
            let mut res = run_protocol(sys, program, v0, &opts.protocol(), &mut ev, trace);
            if res.input_error().is_none() {
                res.events = ev.events();
                res.unverified_events = ev.unverified_events();
                res.unverified = ev.unverified_nodes().to_vec();
            }
            res
        }
        Method::Incremental(steps) => {
            let mut ev = Incremental::new(sys, steps);
            run_protocol(sys, program, v0, &opts.protocol(), &mut ev, trace)
        }
    }
}

/// Check `v0` (length N, finite) and the program's dimensions.
fn check_input(n: usize, program: &LoadProgram, v0: Option<&[f64]>) -> Result<(), InputError> {
    if program.vertices.is_empty() {
        return Err(InputError::invalid("program", "has no vertices"));
    }
    let bad_len = std::iter::once(&program.start)
        .chain(program.vertices.iter().map(|v| &v.1))
        .any(|f| f.len() != 2 * n);
    if bad_len {
        return Err(InputError::invalid(
            "program",
            format!("every force vector must have length 2N = {}", 2 * n),
        ));
    }
    if let Some(v) = v0
        && (v.len() != n || v.iter().any(|x| !x.is_finite()))
    {
        return Err(InputError::invalid(
            "v0",
            format!("must have N = {n} finite values (got {})", v.len()),
        ));
    }
    Ok(())
}

/// THE protocol driver (module doc): run `ev` on operator `op` along `program` from
/// initial slips `v0` (length N; `None` = 0). Invalid input (lengths, non-finite `v0`,
/// unrepresentable scales) gives status `Failed` with [`SegmentFailure::InvalidInput`].
/// `events` is the sum of the segments' counts.
pub fn run_protocol(
    op: &dyn Operator,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    protocol: &Protocol,
    ev: &mut dyn Evolver,
    trace: &mut dyn TraceSink,
) -> CycleResult {
    let n = op.n();
    let invalid = |e: InputError| {
        CycleResult::failed(
            n,
            Some(SegmentFailure::InvalidInput {
                message: e.to_string(),
            }),
        )
    };
    if let Err(e) = protocol.validate().and_then(|_| check_input(n, program, v0)) {
        return invalid(e);
    }
    let scales = match Scales::new(op, program) {
        Ok(s) => s,
        Err(e) => return invalid(e),
    };
    let mut res = CycleResult::failed(n, None);
    res.active_margin = scales.active_margin(protocol.tol);
    let mut x = Col::zeros(2 * n);
    if let Some(v0) = v0 {
        x.as_mut_slice()[..n].copy_from_slice(v0);
    }
    let mut events = 0usize;
    let resolution = ev.resolution();
    let mut go = |x: &mut Col<f64>, leg: Leg, a: (f64, &Col<f64>), b: (f64, &Col<f64>)| {
        ev.begin_leg(leg);
        ev.segment(x, a.1, b.1, a.0, b.0, trace)
    };
    let g0 = 0.0;
    if !admissible_for(op, &program.start, &x) {
        res.initial_ramp_used = true;
        x.fill(0.0);
        let zero = Col::zeros(2 * n);
        match go(&mut x, Leg::Ramp, (g0, &zero), (g0, &program.start)) {
            Ok(r) => {
                res.w_initial += r.dissipation;
                events += r.events;
            }
            Err(e) => {
                res.failure = Some(e);
                res.events = events;
                return res;
            }
        }
    }
    let (g_first, f_first) = &program.vertices[0];
    match go(&mut x, Leg::FirstLeg, (g0, &program.start), (*g_first, f_first)) {
        Ok(r) => {
            res.w_initial += r.dissipation;
            events += r.events;
        }
        Err(e) => {
            res.failure = Some(e);
            res.events = events;
            return res;
        }
    }
    let ss_tol = scales.displacement(protocol.tol);
    let w_zero = scales.w_zero();
    let m = program.vertices.len();
    // A state the solver resolves only to `resolution × Fs/k` may alternate between two
    // end states closer than that (module doc): the two-cycle repeat.
    let res_tol = scales.displacement(resolution).max(ss_tol);
    let mut prev = x.clone();
    let mut prev2: Option<Col<f64>> = None;
    for _ in 0..protocol.max_cycles {
        let mut tally = SegmentReport::zeros(n);
        for k in 0..m {
            let (ga, fa) = &program.vertices[k];
            let (gb, fb) = &program.vertices[(k + 1) % m];
            match go(&mut x, Leg::Cycle, (*ga, fa), (*gb, fb)) {
                Ok(r) => {
                    events += r.events;
                    tally.absorb(&r);
                }
                Err(e) => {
                    res.failure = Some(e);
                    res.status = RunStatus::Failed;
                    res.w = None;
                    res.state_at_g1 = x.iter().copied().collect();
                    res.events = events;
                    return res;
                }
            }
        }
        let w = tally.dissipation;
        res.cycles += 1;
        res.w_per_cycle.push(w);
        res.w = Some(w);
        res.node_dissipation = tally.node_dissipation;
        res.slip_variation = tally.slip_variation;
        res.max_opening = tally.max_opening;
        let dx = (&x - &prev).amax();
        let two_cycle = dx <= res_tol && prev2.as_ref().is_some_and(|p| (&x - p).amax() <= ss_tol);
        match prev2.as_mut() {
            Some(p) => p.copy_from(&prev),
            None if res_tol > ss_tol => prev2 = Some(prev.clone()),
            None => {}
        }
        prev.copy_from(&x);
        let k = res.w_per_cycle.len();
        let decaying = k >= 2 && w > w_zero && w < 0.5 * res.w_per_cycle[k - 2];
        if (dx <= ss_tol || two_cycle) && !decaying {
            res.status = RunStatus::Converged;
            res.converged = true;
            break;
        }
        res.status = RunStatus::MaxCycles;
    }
    if !res.w.is_some_and(f64::is_finite) {
        res.status = RunStatus::Failed;
        res.converged = false;
        res.failure = Some(SegmentFailure::LcpFailed {
            g: program.vertices[0].0,
            message: format!("the dissipation of the last cycle is not finite ({:?})", res.w),
        });
        res.w = None;
    }
    res.w_tol = w_zero.max(resolution * scales.force * res.slip_variation.iter().sum::<f64>());
    res.shakes_down = res.converged && res.w.is_some_and(|w| w.abs() <= res.w_tol);
    let margin = res.active_margin;
    res.active_last_cycle = res
        .slip_variation
        .iter()
        .zip(&res.max_opening)
        .map(|(s, o)| *s > margin || *o > margin)
        .collect();
    res.beta = res.active_last_cycle.iter().filter(|a| **a).count() as f64 / n.max(1) as f64;
    res.state_at_g1 = x.iter().copied().collect();
    res.events = events;
    res
}
