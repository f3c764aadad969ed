//! The large-N method on the node system of the higher-order model ([`crate::galerkin`]).
//!
//! The node stiffness of the higher-order model has the diagonal form the evolution needs
//! (`A_jj = C_jj = k_j`, `B_jj = D_jj = 0`: the self block of a straight crack decouples
//! shear and normal, so its node transform does too), with `k_j` varying from node to
//! node. [`run_galerkin_large`] runs the protocol on any [`NodeOperator`] of such a
//! system with the nodes of each crack, or of each cluster of strongly coupled cracks
//! ([`crate::large_n::clusters`], merged by [`LargeOptions::cluster_threshold`]), solved
//! as one block ([`NodeGroups`], by the Newton iteration of
//! [`crate::large_n::group_newton`]): on the dense node operator ([`DenseNodeOperator`],
//! up to a few thousand nodes) or a sparse one.
//!
//! The crack-level report ([`CrackLevelCycle`]: `W_j` per crack, β at crack level, modes,
//! the fraction of active nodes, partial slip and partial contact) is the dense path's,
//! with one difference: the steady cycle is replayed by the large-N evolver (one more
//! cycle from the converged state at the first vertex, warm-started from the last), so
//! the fractions of partial slip and contact are resolved to the steps, a step counting
//! as partial slip when some node of the crack slips over it by more than the
//! Gauss–Seidel tolerance while another stays closed and stuck.

mod sparse_system;
pub use sparse_system::galerkin_sparse_system;

use crate::error::InputError;
use crate::galerkin::{
    CrackLevelCycle, GalerkinSystem, ModeChoice, SegmentTrace, partial_fractions, replay_cycle_with,
};
use crate::galerkin::{GalerkinOptions, GalerkinSparseOptions, choose_layout};
use crate::geometry::CrackSet;
use crate::large_n::{
    DenseNodeOperator, LargeOptions, LargeResult, NodeGroups, NodeOperator, NodeRun, crack_clusters,
};
use crate::loading::LoadCase;
use crate::material::Material;
use crate::solver::auto::{NodeOperatorKind, choose_node_operator};
use crate::solver::cycle::{LoadProgram, Scales, StressPath};
use crate::solver::exact::ExactOptions;
use crate::solver::{Evolver, Leg, SegmentFailure};
use crate::system::Coupling;

/// A large-N run on a higher-order node system: the method's result (node level) and
/// the crack-level report.
#[derive(Debug, Clone)]
pub struct GalerkinLarge {
    /// The run on the nodes.
    pub large: LargeResult,
    /// The crack-level fields of the run (module doc).
    pub crack_level: CrackLevelCycle,
}

/// Default [`galerkin_dense_operator`] near factor: crack pairs closer than this many
/// times the sum of their half-lengths are near.
pub const GALERKIN_NEAR_FACTOR: f64 = 2.0;

/// The dense node operator of a higher-order system `gs` of crack set `set`
/// ([`DenseNodeOperator::from_dense_split`] on its node stiffness): the node pairs of one
/// crack, and of two cracks whose centres are closer than `near_factor (a_i + a_j)`, are
/// near; the others far (`f64::INFINITY`: all near). Errors if the stiffness lacks the
/// diagonal form, or `near_factor` is not positive (naming `near_factor`).
pub fn galerkin_dense_operator(
    gs: &GalerkinSystem,
    set: &CrackSet,
    near_factor: f64,
) -> Result<DenseNodeOperator, InputError> {
    if near_factor.is_nan() || near_factor <= 0.0 {
        return Err(InputError::invalid(
            "near_factor",
            format!("must be > 0, got {near_factor}"),
        ));
    }
    let cracks = set.cracks();
    let near = |j: usize, i: usize| {
        let (cj, ci) = (gs.node_crack[j], gs.node_crack[i]);
        if ci == cj {
            return true;
        }
        let (a, b) = (&cracks[ci], &cracks[cj]);
        let r = near_factor * (a.a + b.a);
        (a.x - b.x).powi(2) + (a.y - b.y).powi(2) < r * r
    };
    DenseNodeOperator::from_dense_split(&gs.system.stiffness, &near)
}

/// How a result of [`run_galerkin_large`] on [`galerkin_dense_operator`] names the
/// method: `large-n (… steps per cycle segment) on the dense node operator (near factor …)`.
pub fn galerkin_label(opts: &LargeOptions, near_factor: f64) -> String {
    format!(
        "large-n ({} steps per cycle segment) on the dense node operator (near factor {near_factor})",
        opts.steps
    )
}

/// Run the large-N method on `op`, the node operator of `gs` (same node order: the mode
/// layout's), along `program` (node forces, e.g. [`crate::solver::cycle::LoadProgram::proportional`]
/// of `gs.system` or [`GalerkinSystem::stress_path`]) from initial node slips `v0`
/// (`None` = 0), the nodes of each crack or crack cluster solved as a block (module
/// doc); `modes` is the mode choice
/// the layout came from (for `modes_capped`). The replay of the steady cycle for the
/// partial slip is the large-N evolver's (module doc); its failure is returned.
pub fn run_galerkin_large<O: NodeOperator + ?Sized>(
    gs: &GalerkinSystem,
    op: &O,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &LargeOptions,
    modes: ModeChoice,
) -> Result<GalerkinLarge, SegmentFailure> {
    assert_eq!(op.n(), gs.n_nodes(), "the operator of another node system");
    let sizes = gs.layout.all_modes();
    let groups = NodeGroups::from_lists(op, &crack_clusters(op, sizes, &opts.clusters()));
    let run = NodeRun {
        op,
        friction: &gs.system.friction,
        groups: Some(&groups),
    };
    let (large, ev) = run.program_with(program, v0, opts, &mut crate::solver::NoTrace);
    // The report without the exact solver's replay (an unconverged view skips it), then
    // the partial fractions from the large-N replay.
    let mut view = large.cycle.clone();
    view.converged = false;
    let mut crack_level = CrackLevelCycle::new(gs, program, &view, &ExactOptions::default(), modes)?;
    if let (true, Some(mut ev)) = (large.cycle.converged, ev) {
        let trace = replay(&mut ev, program, &large.cycle.state_at_g1)?;
        let (slip, contact) = partial_fractions(gs, &trace, &large.cycle.active_last_cycle);
        crack_level.partial_slip_cracks = nonzero(&slip);
        crack_level.partial_contact_cracks = nonzero(&contact);
        crack_level.steady_cycle_replayed = true;
    }
    Ok(GalerkinLarge { large, crack_level })
}

/// One cycle of `program` from `x` (the state at the first vertex) with the evolver `ev`,
/// one trace row per step.
fn replay(
    ev: &mut dyn Evolver,
    program: &LoadProgram,
    x: &[f64],
) -> Result<Vec<SegmentTrace>, SegmentFailure> {
    ev.begin_leg(Leg::Cycle);
    replay_cycle_with(ev, program, x)
}

/// The cracks with a positive fraction (fractions capped at 1).
fn nonzero(frac: &[f64]) -> Vec<crate::galerkin::CrackFraction> {
    frac.iter()
        .enumerate()
        .filter(|(_, f)| **f > 0.0)
        .map(|(crack, f)| crate::galerkin::CrackFraction {
            crack,
            fraction: f.min(1.0),
        })
        .collect()
}

/// A higher-order problem for the large-N method as a user states it: the crack set,
/// material, load case (with an optional closed stress path, whose centre is the case's
/// mean load), λ, the model's options and the large-N settings.
#[derive(Debug, Clone, Copy)]
pub struct GalerkinLargeCase<'a> {
    /// The cracks.
    pub set: &'a CrackSet,
    /// The material.
    pub mat: &'a Material,
    /// Friction, mean load and amplitude (`p0 (S0 + λ S1 g)`).
    pub case: &'a LoadCase,
    /// A closed stress path instead of proportional loading, if any.
    pub path: Option<&'a StressPath>,
    /// The load factor λ.
    pub lambda: f64,
    /// Modes, mode tolerance and projection of the higher-order model.
    pub galerkin: &'a GalerkinOptions,
    /// The large-N method's settings.
    pub opts: &'a LargeOptions,
}

/// A finished [`GalerkinLargeCase::run`]: the run, the operator it ran on and why.
#[derive(Debug, Clone)]
pub struct GalerkinLargeRun {
    /// The node-level result and the crack-level report.
    pub run: GalerkinLarge,
    /// The friction nodes `T = Σ M_j`.
    pub nodes: usize,
    /// The method and operator, for the output (`large-n (… steps …) on the … node operator`).
    pub label: String,
    /// Why this node operator ([`choose_node_operator`]).
    pub operator_reason: String,
    /// `W* / W` of this problem ([`Material::w_star`] with W = 1).
    pub w_star_factor: f64,
}

/// Why a [`GalerkinLargeCase::run`] returned no result.
#[derive(Debug)]
pub enum GalerkinLargeError {
    /// The input (a field, the scales of the problem) was refused.
    Input(InputError),
    /// The replay of the steady cycle for the partial-slip report failed.
    Replay(SegmentFailure),
}

impl From<InputError> for GalerkinLargeError {
    fn from(e: InputError) -> Self {
        GalerkinLargeError::Input(e)
    }
}

impl GalerkinLargeCase<'_> {
    /// The number of friction nodes the mode layout gives (`T = Σ M_j`): the length of
    /// the initial slips a run takes.
    pub fn nodes(&self) -> Result<usize, InputError> {
        Ok(choose_layout(self.set, self.mat, self.galerkin.modes, Coupling::Full)?.total())
    }

    /// Run the case on the node operator [`choose_node_operator`] picks for its node count
    /// and `available_bytes`: the dense node operator ([`galerkin_dense_operator`] at
    /// [`GALERKIN_NEAR_FACTOR`]) or the sparse one ([`galerkin_sparse_system`], default
    /// accuracy), from initial node slips `v0` (`None` = 0), by [`run_galerkin_large`].
    pub fn run(
        &self,
        v0: Option<&[f64]>,
        available_bytes: u64,
    ) -> Result<GalerkinLargeRun, GalerkinLargeError> {
        self.case.validate()?;
        self.opts.validate()?;
        let nodes = self.nodes()?;
        if let Some(v0) = v0
            && v0.len() != nodes
        {
            return Err(InputError::invalid(
                "v0",
                format!(
                    "has {} slips, the higher-order model has {nodes} friction nodes",
                    v0.len()
                ),
            )
            .into());
        }
        let choice = choose_node_operator(nodes, available_bytes);
        let w_star_factor = self.mat.w_star(1.0, self.case.p0, self.set.mean_a());
        let program_of = |gs: &GalerkinSystem| -> Result<LoadProgram, InputError> {
            match self.path {
                Some(path) => gs.stress_path(self.set, path, self.lambda),
                None => Ok(LoadProgram::proportional(&gs.system, self.lambda)),
            }
        };
        let finish = |gs: &GalerkinSystem, op: &dyn NodeOperator, label: String| {
            let program = program_of(gs)?;
            let node_run = NodeRun {
                op,
                friction: &gs.system.friction,
                groups: None,
            };
            Scales::new(&node_run, &program)?;
            let run = run_galerkin_large(gs, op, &program, v0, self.opts, self.galerkin.modes)
                .map_err(GalerkinLargeError::Replay)?;
            Ok(GalerkinLargeRun {
                run,
                nodes,
                label,
                operator_reason: choice.reason.clone(),
                w_star_factor,
            })
        };
        if choice.operator == NodeOperatorKind::Dense {
            let gs =
                GalerkinSystem::from_load_case(self.set, self.mat, self.case, self.galerkin, Coupling::Full)?;
            let op = galerkin_dense_operator(&gs, self.set, GALERKIN_NEAR_FACTOR)?;
            finish(&gs, &op, galerkin_label(self.opts, GALERKIN_NEAR_FACTOR))
        } else {
            let (gs, op) = galerkin_sparse_system(
                self.set,
                self.mat,
                self.case,
                self.galerkin,
                &GalerkinSparseOptions::default(),
            )?;
            let label = format!(
                "large-n ({} steps per cycle segment) on the sparse node operator (eps = {})",
                self.opts.steps,
                op.eps()
            );
            finish(&gs, &op, label)
        }
    }
}
