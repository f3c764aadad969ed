//! The large-N method: the sparse (near exact + FMM far field) operator of
//! [`operator`] and an evolution by implicit incremental steps, each a nonsmooth problem
//! solved by projected Gauss–Seidel over the nodes, warm-started from the previous step
//! ([`evolution`]). Memory O(N); the protocol is the one driver of
//! [`crate::solver::cycle`].
//!
//! The evolution runs on any [`NodeOperator`] (a diagonal `k_j` per node, near couplings,
//! a far part): the first-order [`SparseStiffness`], or the node system of the
//! higher-order model ([`crate::galerkin::run_galerkin_large`], on [`DenseNodeOperator`] or a sparse node
//! operator), whose nodes of one crack, or of a cluster of strongly coupled cracks
//! ([`clusters`]), are solved together as a block ([`groups`]; by an active-set Newton
//! iteration, [`group_newton`], for groups of several nodes); [`NodeRun`] runs a cycle
//! on any operator.
//!
//! # The step problem
//! Each straight load segment (external forces `F` linear from `fa` to `fb`) is cut into
//! equal steps. Step `n → n+1` is the backward-Euler (Klarbring) step of
//! [`crate::solver::incremental`]: with `F = F_{n+1}` find `x_{n+1} = [v; w]` with
//!
//! ```text
//! [Q; P] = F + K̃ x,   w ≥ 0 ⊥ P ≥ 0,   |Q| ≤ fP,   Δv = v − v_n ≠ 0 ⇒ Q = −fP sgn Δv
//! ```
//!
//! (laws (15)–(20) over one step), refined so that a single node is integrated exactly
//! within the step. Since `A_jj = C_jj = k_j` and `B_jj = D_jj = 0` (Eq. 34; `k_j = k`
//! in the first-order model), node `j` sees `Q_j = q̃_j + k_j v_j`, `P_j = p̃_j + k_j w_j`,
//! where the *environment* `q̃_j, p̃_j`
//! (external forces plus the other nodes) is known at the step start and, given the other
//! nodes' end states, at the step end. Taking the environment linear in between, the
//! node's evolution over the step has a closed form ([`evolution::node_step`]): `w = max(0, −p̃/k)`,
//! and in each closed piece the node sticks until its trial shear reaches the cone
//! `|Q| = fP`, then slips at a constant rate; in an open piece `Q = 0`. For a node that
//! does not change state within the step this is the backward-Euler (return-mapping) step
//! of [`crate::solver::incremental`]; where it changes state (slip onset, opening, closing) the
//! split of the step is located, so an uncoupled node is integrated exactly whatever the
//! step size, and the coupled error comes only from the environment not being exactly
//! linear within a step (neighbours changing state). A fixed point of the node-by-node
//! sweep (Gauss–Seidel) solves the step problem.
//!
//! # Near and far field
//! The Gauss–Seidel sweep updates the forces of the near neighbours of a node as soon as
//! the node moves (the exact near CSR of [`operator::SparseStiffness::near_row`]). The far part
//! `(F_39 − N_39) x` ([`operator::SparseStiffness::far_lagged`], one FMM evaluation) is held frozen
//! over a *block* of `far_every` steps, linearly interpolated between its exact value at
//! the block start and an estimate at the block end (extrapolated from the previous
//! block). After the block the far field is evaluated at the new state; if it differs
//! from the estimate by more than `far_tol ×` force scale, the block is solved again with
//! the new end value (a fixed-point / waveform iteration, residual-based). The iteration
//! contracts by a factor of about 0.01 per pass, so its cost is set by the first estimate:
//! when the same load segment was run before (every cycle after the first), the estimate
//! is the block's exact start value plus the far field's change over the same block on
//! that run, and each step's Gauss–Seidel iteration starts from the state recorded at the
//! end of the same step (`far_history`); from the second cycle on a block then takes one
//! FMM evaluation and a step about one sweep. Memory is O(N) (the record: 168 bytes per
//! crack and segment at the default 16 steps); the cost of a step is O(N · near pairs)
//! plus one FMM evaluation per block.
//!
//! # Convergence of a step
//! Sweeps visit every node once, then only nodes whose near neighbours moved by more than
//! `tol ×` force scale / k (a work list), until no node moves by more than that. The
//! remaining residual of every node is then below `tol ×` force scale times the row sum
//! `Σ_i |K̃_ji| / k` of its near coupling.
//!
//! # Dissipation
//! Per step and node, `ΔW_j = ∫ f P |dv|` over the node's closed slipping pieces of
//! [`evolution::node_step`] (exact for the linear environment: `f |Δv| (P(t*) + P(t_2))/2` on a
//! piece slipping from `t*` to `t_2`), Eq. (12).
//!
//! # Protocol
//! [`run_large_problem`] and [`run_large_program`] run
//! [`crate::solver::cycle::run_protocol`] with the [`evolution::LargeEvolver`] (the same
//! admissibility test, ramp, legs, steady-state test, decay rule and β rule as the dense
//! methods, at tolerance [`LargeOptions::ss_tol`]) and return the same [`CycleResult`],
//! in input node order, plus the method's details in [`LargeResult`]. Proportional
//! loading and closed stress paths ([`crate::solver::cycle::StressPath`]) are both
//! programs of the driver.

pub mod clusters;
mod dense_lu;
pub mod evolution;
mod far_history;
pub mod fmm;
pub mod group_newton;
pub mod groups;
pub mod node_operator;
mod node_step;
pub mod operator;

pub use clusters::{ClusterOptions, crack_clusters, crack_couplings};
pub use evolution::{FIRST_BLOCK, LargeEvolver, NodeEnv, NodeLaw, NodeStep, node_step};
pub use fmm::error_bound::{
    KERNEL_ERROR_SAFETY, MAX_ORDER, fmm_order, kernel_error_bound, kernel_error_sampled,
};
pub use groups::NodeGroups;
pub use node_operator::{DIAGONAL_FORM_TOL, DenseNodeOperator, NodeOperator};
pub use operator::*;

use crate::dense::ColExt;
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{LoadCase, nodal_forces};
use crate::material::Material;
use crate::solver::cycle::{CycleResult, LoadProgram, Protocol, StressPath, check_lambda, run_protocol};
use crate::solver::{NoTrace, Operator, SegmentFailure, TraceSink};
use serde::Serialize;
use std::time::Instant;

/// Settings of the large-N method. Each field's default and valid range is stated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LargeOptions {
    /// Accuracy of the sparse operator ([`operator`]). Default
    /// [`operator::DEFAULT_EPS`]; valid `1e-6 ≤ eps ≤ 0.5`.
    pub eps: f64,
    /// Steps per cycle segment (a half cycle g: 1 → −1 for proportional loading, one edge
    /// of a stress path); the first leg and the initial ramp get half as many. Default
    /// 16; valid ≥ 2.
    pub steps: usize,
    /// Gauss–Seidel tolerance relative to the force scale. Default 1e-7; valid
    /// `1e-14 ≤ tol ≤ 1e-3`.
    pub tol: f64,
    /// Steps per far-field block (one FMM evaluation per block and iteration).
    /// Default 4; valid ≥ 1.
    pub far_every: usize,
    /// Far-field consistency tolerance at block ends, relative to the force scale.
    /// Default 1e-5; valid `tol ≤ far_tol ≤ 1e-2`.
    pub far_tol: f64,
    /// Maximum far-field iterations per block (the block is then accepted and counted
    /// in [`LargeResult::far_unconverged_blocks`]). Default 10; valid ≥ 1.
    pub max_far_iter: usize,
    /// Maximum Gauss–Seidel sweeps per step (beyond: the run fails). Default 10 000.
    pub max_sweeps: usize,
    /// Maximum number of cycles. Default 200; valid ≥ 1.
    pub max_cycles: usize,
    /// Steady state when `x` at g = 1 repeats to `ss_tol × (force scale)/k`. Default
    /// 1e-5; valid `far_tol ≤ ss_tol ≤ 1e-2`.
    pub ss_tol: f64,
    /// FMM leaf size (performance only), as [`SparseOptions::leaf_target`]. Default 32.
    pub leaf_target: usize,
    /// Over-relaxation factor ω of the node moves inside a node group (the nodes of a
    /// crack of the higher-order model, [`NodeGroups`]; performance only: the converged
    /// step is the same fixed point). Default 1.5 (measured fastest of 1, 1.3, 1.5, 1.7
    /// on an N = 100 set with 937 nodes); valid `1 ≤ ω < 2`. Not used node by node.
    pub group_omega: f64,
    /// Crack clusters swept as one node group: two cracks of the higher-order model whose
    /// coupling measure ([`clusters`]) is at least this are merged (performance only: the
    /// converged step is the same fixed point). Default [`DEFAULT_CLUSTER_THRESHOLD`];
    /// valid `> 0`. Not used node by node.
    pub cluster_threshold: f64,
    /// Largest node count of a merged crack cluster ([`clusters`]). Default
    /// [`DEFAULT_CLUSTER_MAX_NODES`]; valid `≥ 1` (1: every crack its own group).
    pub cluster_max_nodes: usize,
    /// Node groups of at least this many nodes are solved by an active-set Newton
    /// iteration ([`group_newton`]) before any point sweep (performance only). Default
    /// [`group_newton::NEWTON_MIN_NODES`]; `usize::MAX` never.
    pub newton_min_nodes: usize,
}

/// Default [`LargeOptions::cluster_threshold`].
pub const DEFAULT_CLUSTER_THRESHOLD: f64 = 0.03;
/// Default [`LargeOptions::cluster_max_nodes`].
pub const DEFAULT_CLUSTER_MAX_NODES: usize = 1024;

impl Default for LargeOptions {
    fn default() -> Self {
        LargeOptions {
            eps: DEFAULT_EPS,
            steps: 16,
            tol: 1e-7,
            far_every: 4,
            far_tol: 1e-5,
            max_far_iter: 10,
            max_sweeps: 10_000,
            max_cycles: 200,
            ss_tol: 1e-5,
            leaf_target: 32,
            group_omega: 1.5,
            cluster_threshold: DEFAULT_CLUSTER_THRESHOLD,
            cluster_max_nodes: DEFAULT_CLUSTER_MAX_NODES,
            newton_min_nodes: group_newton::NEWTON_MIN_NODES,
        }
    }
}

impl LargeOptions {
    /// Check the ranges stated on each field.
    pub fn validate(&self) -> Result<(), InputError> {
        SparseOptions {
            eps: self.eps,
            leaf_target: self.leaf_target,
        }
        .validate()?;
        let bad = |name: &str, msg: String| Err(InputError::invalid(name, msg));
        if self.steps < 2 {
            return bad("steps", format!("must be ≥ 2, got {}", self.steps));
        }
        if !(1e-14..=1e-3).contains(&self.tol) {
            return bad(
                "tol",
                format!("must satisfy 1e-14 ≤ tol ≤ 1e-3, got {}", self.tol),
            );
        }
        if self.far_every == 0 {
            return bad("far_every", "must be ≥ 1, got 0".into());
        }
        if !(self.far_tol >= self.tol && self.far_tol <= 1e-2) {
            return bad(
                "far_tol",
                format!(
                    "must satisfy tol ≤ far_tol ≤ 1e-2, got {} (tol {})",
                    self.far_tol, self.tol
                ),
            );
        }
        if self.max_far_iter == 0 || self.max_sweeps == 0 || self.max_cycles == 0 {
            return bad(
                "max_cycles",
                "max_far_iter, max_sweeps and max_cycles must be ≥ 1".into(),
            );
        }
        if !(1.0..2.0).contains(&self.group_omega) {
            return bad(
                "group_omega",
                format!("must satisfy 1 ≤ group_omega < 2, got {}", self.group_omega),
            );
        }
        self.clusters().validate()?;
        if !(self.ss_tol >= self.far_tol && self.ss_tol <= 1e-2) {
            return bad(
                "ss_tol",
                format!(
                    "must satisfy far_tol ≤ ss_tol ≤ 1e-2, got {} (far_tol {})",
                    self.ss_tol, self.far_tol
                ),
            );
        }
        Ok(())
    }

    /// The crack clustering settings ([`clusters::crack_clusters`]).
    pub fn clusters(&self) -> ClusterOptions {
        ClusterOptions {
            threshold: self.cluster_threshold,
            max_nodes: self.cluster_max_nodes,
        }
    }
}

pub use crate::solver::auto::{DENSE_MAX_N, Method, MethodChoice, choose_method, dense_bytes};

/// Result of [`run_large`]: the protocol's [`CycleResult`] (identical in meaning to the
/// exact solver's; `events` counts steps) plus the method's details.
#[derive(Debug, Clone, Serialize)]
pub struct LargeResult {
    /// The cyclic result of the protocol driver, in input node order.
    pub cycle: CycleResult,
    /// The settings used.
    pub options: LargeOptions,
    /// FMM order of the operator.
    pub fmm_order: usize,
    /// FMM leaf level (0 = direct summation).
    pub fmm_levels: usize,
    /// Mean number of exact near pairs per crack.
    pub near_pairs_per_crack: f64,
    /// Implicit steps taken (all segments, all far-field iterations).
    pub steps: usize,
    /// Gauss–Seidel sweeps (full or work-list).
    pub sweeps: usize,
    /// Node solves in all sweeps.
    pub node_solves: u64,
    /// FMM evaluations of the far field.
    pub fmm_evaluations: usize,
    /// Blocks solved again because the far field moved by more than `far_tol`.
    pub far_iterations_extra: usize,
    /// Blocks accepted after `max_far_iter` iterations without meeting `far_tol`.
    pub far_unconverged_blocks: usize,
    /// Largest far-field discrepancy of an accepted block, relative to the force scale.
    pub max_far_discrepancy: f64,
    /// Estimated memory held by the operator and the solver, bytes.
    pub memory_bytes: usize,
    /// Wall time to build the operator, seconds.
    pub build_seconds: f64,
    /// Wall time of the evolution, seconds.
    pub solve_seconds: f64,
}

/// The problem of a crack set for the large-N method: the operator, loads and friction.
pub struct LargeProblem {
    /// The sparse operator.
    pub op: SparseStiffness,
    /// Mean forces `F0 = F^w(p0 S0)` (Eq. 40), length 2N.
    pub mean_load: Vec<f64>,
    /// Amplitude `F1 = F^w(p0 S1)` (λ = 1), length 2N.
    pub amplitude: Vec<f64>,
    /// Friction coefficient of every node.
    pub friction: Vec<f64>,
    /// Seconds to build the operator.
    pub build_seconds: f64,
    /// Internal node order: `perm[p]` is the input index of internal node `p` (cracks are
    /// renumbered along a Morton curve so that near neighbours are close in memory);
    /// `None` = identity. Inputs (`v0`) and outputs are always in input order.
    pub perm: Option<Vec<u32>>,
    /// The cracks in internal order (`None` for a bare system), for stress paths.
    pub cracks: Option<CrackSet>,
}

/// Morton (Z-order) permutation of points: `perm[p]` = input index of the `p`-th point.
fn morton_order(pts: &[(f64, f64)]) -> Vec<u32> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let side = (x1 - x0).max(y1 - y0).max(f64::MIN_POSITIVE);
    let spread = |mut v: u64| {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        (v | (v << 1)) & 0x5555_5555
    };
    let mut keyed: Vec<(u64, u32)> = pts
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            let ux = (((x - x0) / side) * 65535.0).clamp(0.0, 65535.0) as u64;
            let uy = (((y - y0) / side) * 65535.0).clamp(0.0, 65535.0) as u64;
            (spread(ux) | (spread(uy) << 1), i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

impl LargeProblem {
    /// Build the operator and the loads of `set` under `S(t) = p0 (S0 + λ g S1)` of
    /// `load` (λ is given to the run). Errors: an invalid `load` ([`LoadCase::validate`])
    /// or invalid sparse options.
    pub fn new(
        set: &CrackSet,
        mat: &Material,
        load: &LoadCase,
        sparse: &SparseOptions,
    ) -> Result<Self, InputError> {
        load.validate()?;
        let t = Instant::now();
        let pts: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.x, c.y)).collect();
        let perm = morton_order(&pts);
        let sorted = CrackSet::new(perm.iter().map(|&i| set.cracks()[i as usize]).collect())?;
        let op = SparseStiffness::new(&sorted, mat, sparse)?;
        Ok(LargeProblem {
            op,
            mean_load: nodal_forces(&sorted, &load.mean_stress()).as_slice().to_vec(),
            amplitude: nodal_forces(&sorted, &load.amplitude_stress())
                .as_slice()
                .to_vec(),
            friction: vec![load.friction; set.len()],
            build_seconds: t.elapsed().as_secs_f64(),
            perm: Some(perm),
            cracks: Some(sorted),
        })
    }

    /// The problem of a given discrete system with the dense stiffness as the operator
    /// ([`SparseStiffness::from_dense`]: all pairs exact, no far field), for validating the
    /// method against [`crate::solver::cycle::run_cycles`] on the same matrix. Errors
    /// unless the system has the crack model's diagonal (`A_jj = C_jj = k`, `B_jj = 0`).
    pub fn from_system(sys: &crate::system::FrictionSystem) -> Result<Self, InputError> {
        Ok(LargeProblem {
            op: SparseStiffness::from_dense(&sys.stiffness)?,
            mean_load: sys.mean_load.as_slice().to_vec(),
            amplitude: sys.amplitude.as_slice().to_vec(),
            friction: sys.friction.clone(),
            build_seconds: 0.0,
            perm: None,
            cracks: None,
        })
    }

    /// Proportional loading `F0 + λ g F1` at load factor `lambda` (finite, ≥ 0), in the
    /// problem's internal node order.
    pub fn proportional(&self, lambda: f64) -> Result<LoadProgram, InputError> {
        check_lambda(lambda)?;
        let f0 = crate::dense::col(&self.mean_load);
        let f1 = crate::dense::col(&self.amplitude);
        Ok(LoadProgram::proportional_forces(&f0, &f1, lambda))
    }

    /// The closed stress path `path` at load factor `lambda`
    /// ([`StressPath::scaled_vertices`]), in the problem's internal node order. Errors
    /// for a problem built [`LargeProblem::from_system`] (it has no cracks).
    pub fn stress_path(&self, path: &StressPath, lambda: f64) -> Result<LoadProgram, InputError> {
        let set = self.cracks.as_ref().ok_or_else(|| {
            InputError::invalid("path", "a stress path needs a crack set, not a bare system")
        })?;
        LoadProgram::stress_path(set, path, lambda)
    }
}

impl Operator for LargeProblem {
    fn n(&self) -> usize {
        self.op.n()
    }
    fn k(&self) -> f64 {
        self.op.k()
    }
    fn friction(&self) -> &[f64] {
        &self.friction
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        self.op.apply(x)
    }
}

/// Steady-cycle dissipation of a crack set by the large-N method (module doc): the
/// sparse operator with accuracy `opts.eps`, the proportional loading of `load` at
/// factor `lambda`, zero initial slips. Invalid input gives a result with status
/// `Failed` ([`SegmentFailure::InvalidInput`]); use [`LargeProblem::new`] and
/// [`run_large_problem`] for `Result`s.
pub fn run_large(
    set: &CrackSet,
    mat: &Material,
    load: &LoadCase,
    lambda: f64,
    opts: &LargeOptions,
) -> LargeResult {
    let sparse = SparseOptions {
        eps: opts.eps,
        leaf_target: opts.leaf_target,
    };
    let built = opts
        .validate()
        .and_then(|_| LargeProblem::new(set, mat, load, &sparse));
    match built {
        Ok(prob) => run_large_problem(&prob, lambda, None, opts),
        Err(e) => failed_result(set.len(), opts, e.to_string()),
    }
}

fn failed_result(n: usize, opts: &LargeOptions, message: String) -> LargeResult {
    LargeResult {
        cycle: CycleResult::failed(n, Some(SegmentFailure::InvalidInput { message })),
        options: *opts,
        fmm_order: 0,
        fmm_levels: 0,
        near_pairs_per_crack: 0.0,
        steps: 0,
        sweeps: 0,
        node_solves: 0,
        fmm_evaluations: 0,
        far_iterations_extra: 0,
        far_unconverged_blocks: 0,
        max_far_discrepancy: 0.0,
        memory_bytes: 0,
        build_seconds: 0.0,
        solve_seconds: 0.0,
    }
}

/// Run the protocol on a built problem under proportional loading at load factor
/// `lambda` from initial slips `v0` (input order, length N; `None` = 0).
pub fn run_large_problem(
    prob: &LargeProblem,
    lambda: f64,
    v0: Option<&[f64]>,
    opts: &LargeOptions,
) -> LargeResult {
    match prob.proportional(lambda) {
        Ok(program) => run_large_program(prob, &program, v0, opts),
        Err(e) => failed_result(prob.op.n(), opts, e.to_string()),
    }
}

/// The settings a cyclic run of the large-N method takes from its caller (the CLI's
/// `--max-cycles`, `--steps`, `--eps`, `--tol`); `None` keeps the [`LargeOptions`] default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LargeSettings {
    /// [`LargeOptions::max_cycles`].
    pub max_cycles: usize,
    /// [`LargeOptions::steps`].
    pub steps: Option<usize>,
    /// [`LargeOptions::eps`].
    pub eps: Option<f64>,
    /// [`LargeOptions::ss_tol`].
    pub ss_tol: Option<f64>,
}

impl LargeOptions {
    /// The defaults with `settings` applied, validated ([`LargeOptions::validate`]).
    pub fn with_settings(settings: &LargeSettings) -> Result<Self, InputError> {
        let d = LargeOptions::default();
        let opts = LargeOptions {
            max_cycles: settings.max_cycles,
            steps: settings.steps.unwrap_or(d.steps),
            eps: settings.eps.unwrap_or(d.eps),
            ss_tol: settings.ss_tol.unwrap_or(d.ss_tol),
            ..d
        };
        opts.validate()?;
        Ok(opts)
    }

    /// How a result names the method: `large-n (eps = …, … steps per cycle segment)`.
    pub fn label(&self) -> String {
        format!(
            "large-n (eps = {}, {} steps per cycle segment)",
            self.eps, self.steps
        )
    }
}

/// A whole cyclic run of the large-N method on a crack set: the problem built with the
/// sparse options of `opts`, the load program of `path` (or proportional loading) at
/// `lambda`, the problem's scales checked ([`crate::solver::cycle::Scales`]), then
/// [`run_large_program`] from `v0`. Errors: invalid input (load case, path, scales).
pub fn run_large_case(
    set: &CrackSet,
    mat: &Material,
    case: &LoadCase,
    path: Option<&StressPath>,
    lambda: f64,
    v0: Option<&[f64]>,
    opts: &LargeOptions,
) -> Result<LargeResult, InputError> {
    let sparse = SparseOptions {
        eps: opts.eps,
        leaf_target: opts.leaf_target,
    };
    let prob = LargeProblem::new(set, mat, case, &sparse)?;
    let program = match path {
        Some(path) => prob.stress_path(path, lambda),
        None => prob.proportional(lambda),
    }?;
    crate::solver::cycle::Scales::new(&prob, &program)?;
    Ok(run_large_program(&prob, &program, v0, opts))
}

/// Run the protocol on a built problem along `program` (in the problem's internal node
/// order: build it with [`LargeProblem::proportional`] or [`LargeProblem::stress_path`])
/// from initial slips `v0` (input order, length N; `None` = 0). The result is in input
/// order.
pub fn run_large_program(
    prob: &LargeProblem,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &LargeOptions,
) -> LargeResult {
    let n = prob.op.n();
    // v0 in internal order (a wrong length is reported by the driver).
    let v0_internal: Option<Vec<f64>> = v0.map(|v| match &prob.perm {
        Some(p) if v.len() == n => p.iter().map(|&i| v[i as usize]).collect(),
        _ => v.to_vec(),
    });
    let run = NodeRun {
        op: &prob.op,
        friction: &prob.friction,
        groups: None,
    };
    let mut res = run.program(program, v0_internal.as_deref(), opts, &mut NoTrace);
    res.build_seconds = prob.build_seconds;
    if let Some(p) = &prob.perm {
        res.cycle.unpermute(p);
    }
    res
}

/// A cyclic run of the large-N method on any [`NodeOperator`]: the operator, the friction
/// of every node and optionally node groups swept as blocks ([`NodeGroups`]).
pub struct NodeRun<'a, O: NodeOperator + ?Sized> {
    /// The node operator.
    pub op: &'a O,
    /// Friction coefficient of every node (length N).
    pub friction: &'a [f64],
    /// Groups solved together in a sweep (`None`: node by node).
    pub groups: Option<&'a NodeGroups>,
}

impl<O: NodeOperator + ?Sized> Operator for NodeRun<'_, O> {
    fn n(&self) -> usize {
        self.op.n()
    }
    fn k(&self) -> f64 {
        self.op.k_scale()
    }
    fn friction(&self) -> &[f64] {
        self.friction
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        self.op.apply(x)
    }
}

impl<O: NodeOperator + ?Sized> NodeRun<'_, O> {
    /// Run the protocol along `program` (in the operator's node order) from initial slips
    /// `v0` (`None` = 0), giving `trace` one row per step. `build_seconds` is 0 (the
    /// caller sets it).
    pub fn program(
        &self,
        program: &LoadProgram,
        v0: Option<&[f64]>,
        opts: &LargeOptions,
        trace: &mut dyn TraceSink,
    ) -> LargeResult {
        self.program_with(program, v0, opts, trace).0
    }

    /// [`NodeRun::program`], also returning the evolver (at the final state, with its
    /// far-field history) for a replay of the steady cycle.
    pub fn program_with(
        &self,
        program: &LoadProgram,
        v0: Option<&[f64]>,
        opts: &LargeOptions,
        trace: &mut dyn TraceSink,
    ) -> (LargeResult, Option<LargeEvolver<'_, O>>) {
        let op = self.op;
        let n = op.n();
        if let Err(e) = opts.validate() {
            return (failed_result(n, opts, e.to_string()), None);
        }
        let t0 = Instant::now();
        let protocol = Protocol {
            max_cycles: opts.max_cycles,
            tol: opts.ss_tol,
        };
        let mut ev = LargeEvolver::new(op, self.friction, *opts, program.force_scale());
        if let Some(g) = self.groups {
            ev = ev.with_groups(g);
        }
        let cycle = run_protocol(self, program, v0, &protocol, &mut ev, trace);
        let c = ev.counters();
        let res = LargeResult {
            cycle,
            options: *opts,
            fmm_order: op.fmm_order(),
            fmm_levels: op.fmm_levels(),
            near_pairs_per_crack: op.near_pairs() as f64 / n.max(1) as f64,
            steps: c.steps,
            sweeps: c.sweeps,
            node_solves: c.node_solves,
            fmm_evaluations: c.fmm,
            far_iterations_extra: c.far_extra,
            far_unconverged_blocks: c.far_unconverged,
            max_far_discrepancy: c.max_far_disc,
            // Operator, state and scratch vectors, and the far-field record of the two
            // segments of a cycle (one 2N f32 vector per step and per block).
            memory_bytes: op.memory_bytes()
                + self
                    .groups
                    .map_or(0, |g| g.memory_bytes() + g.newton_bytes(opts.newton_min_nodes))
                + 2 * n * 8 * 12
                + n * 8 * 4
                + 2 * (opts.steps + opts.steps / opts.far_every + 1) * 2 * n * 4,
            build_seconds: 0.0,
            solve_seconds: t0.elapsed().as_secs_f64(),
        };
        (res, Some(ev))
    }
}
