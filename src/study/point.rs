//! Computing one point: every start of its ensemble through the cyclic protocol
//! ([`crate::solver::cycle`]), and the uncoupled reference.
//!
//! A point is a pure function of the plan and its index: the system is rebuilt from the
//! realisation, the initial slips are drawn from a `ChaCha8Rng` seeded with the group's
//! ensemble seed ([`super::seeds`]; the same draws for every λ of the group), and the
//! solver is deterministic. The result is a [`PointRecord`], one JSON line of
//! `results.jsonl`; floats round-trip exactly through JSON, so a record read back (resume,
//! merge) gives the same tables as the computed one.
//!
//! With `model = "galerkin"` ([`super::config::crack_model`]) every start runs on the
//! higher-order node system ([`crate::galerkin::GalerkinSystem`], `Σ M_j` nodes, built once
//! per point: assembly `O(T² M)` plus the dense exact solver's cost on `T` nodes), β counts
//! a crack active if any of its nodes is, and the uncoupled reference is still Eq. (44)
//! (exact for an isolated crack in either model). The force and stiffness scales recorded
//! for the `W = 0` test are the first-order system's, the problem's own scales in either
//! model.

use super::config::ModelName;
use super::plan::{Group, Plan, Point, build_system};
use crate::dense::ColExt;
use crate::galerkin::{CrackModel, GalerkinSystem};
use crate::geometry::CrackSet;
use crate::material::Material;
use crate::solver::NoTrace;
use crate::solver::cycle::{CycleOptions, LoadProgram, Method, RunStatus, StressPath, run_cycles};
use crate::solver::init::SlipSampler;
use crate::system::Coupling;
use crate::system::FrictionSystem;
use crate::uncoupled::{self, Branch, UncoupledResult};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Outcome of one start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartStatus {
    /// A steady cycle was reached.
    Converged,
    /// `solver.max_cycles` cycles ran without the state repeating.
    MaxCycles,
    /// A segment failed (see `failure`).
    Failed,
}

impl StartStatus {
    /// Name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            StartStatus::Converged => "converged",
            StartStatus::MaxCycles => "max_cycles",
            StartStatus::Failed => "failed",
        }
    }
}

impl From<RunStatus> for StartStatus {
    fn from(s: RunStatus) -> Self {
        match s {
            RunStatus::Converged => StartStatus::Converged,
            RunStatus::MaxCycles => StartStatus::MaxCycles,
            RunStatus::Failed => StartStatus::Failed,
        }
    }
}

/// One start of a point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartRecord {
    /// Start index within the ensemble.
    pub start: usize,
    /// Whether this is the zero start `v(0) = 0`.
    pub zero: bool,
    /// Outcome.
    pub status: StartStatus,
    /// Dissipation of the last cycle (`None` if none completed).
    pub w: Option<f64>,
    /// The run's "W = 0" threshold ([`crate::solver::cycle::CycleResult::w_tol`]; absent in
    /// records written before it was recorded, which then use the point's `W_tol`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_tol: Option<f64>,
    /// Fraction of cracks that slipped or opened in the last cycle.
    pub beta: f64,
    /// Completed cycles.
    pub cycles: usize,
    /// Whether the start was inadmissible and replaced by a ramp.
    pub ramp_used: bool,
    /// Events (exact) or steps (incremental).
    pub events: usize,
    /// Rate problems whose uniqueness was not proven.
    pub unverified_events: usize,
    /// The segment failure, as JSON text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// Everything computed at one point (one line of `results.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// Point index.
    pub index: usize,
    /// Group index (checked against the plan on reading).
    pub group: usize,
    /// Ensemble index.
    pub ensemble: usize,
    /// Load factor λ.
    pub lambda: f64,
    /// Why the point could not be set up (no cracks, invalid system); no starts then.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setup_error: Option<String>,
    /// Why the random starts could not be drawn (then only the zero start ran, if any).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_error: Option<String>,
    /// The starts, in order.
    pub starts: Vec<StartRecord>,
    /// Uncoupled dissipation per cycle (Eq. 44 for proportional loads; the diagonal
    /// system through the exact solver for a path).
    pub w_uncoupled: Option<f64>,
    /// Uncoupled fraction of active cracks: the cracks in a slipping or opening branch of
    /// Eq. (44), over N (proportional loads only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_uncoupled: Option<f64>,
    /// Force scale `max |F|∞` over the load program.
    pub force_scale: f64,
    /// Mean self-stiffness k.
    pub k: f64,
    /// Nodes `Σ M_j` of the higher-order system the starts ran on (`model = "galerkin"`;
    /// `None` for the first-order model, whose nodes are the `N` cracks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<usize>,
    /// With `compare_models = true`: the same point in the other model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compare: Option<ComparedRun>,
    /// Wall time of the point in seconds (provenance only; not in the tables).
    pub seconds: f64,
}

impl PointRecord {
    /// The record without its timing (what must agree between runs).
    pub fn without_timing(&self) -> PointRecord {
        PointRecord {
            seconds: 0.0,
            compare: self.compare.clone().map(|c| ComparedRun { seconds: 0.0, ..c }),
            ..self.clone()
        }
    }

    /// The record as the model `model` computed it: this record for the study's own
    /// `model` (`own`), the [`Self::compare`] starts in this record's frame for the other
    /// model, `None` when the study did not run `model`. Every derived quantity
    /// ([`super::summary`], [`super::tables`]) of one model is the same function of its
    /// view.
    pub fn in_model(&self, own: ModelName, model: ModelName) -> Option<PointRecord> {
        if model == own {
            return Some(self.clone());
        }
        let c = self.compare.as_ref().filter(|c| c.model == model)?;
        Some(PointRecord {
            setup_error: self.setup_error.clone().or_else(|| c.setup_error.clone()),
            init_error: c.init_error.clone(),
            starts: c.starts.clone(),
            nodes: c.nodes,
            compare: None,
            seconds: c.seconds,
            ..self.clone()
        })
    }
}

/// The load program of a group at load factor λ: `F0 + λ g F1` (proportional) or the
/// path vertices `F(p0 (S0 + λ d_k))` at g = k, starting from `F(p0 S0)`
/// ([`StressPath::about`] with centre `S0`).
pub fn program(plan: &Plan, g: &Group, sys: &FrictionSystem, lambda: f64) -> Result<LoadProgram, String> {
    let load = &plan.config.load[g.load];
    if load.s1.is_some() {
        return Ok(LoadProgram::proportional(sys, lambda));
    }
    let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
    // The library's one meaning of λ on a path: scaled about its centre, here `s0`.
    let path = StressPath::about(load.mean(), &load.oscillation_vertices(), load.p0);
    LoadProgram::stress_path(set, &path, lambda).map_err(|e| e.to_string())
}

/// Force scale of a program: the largest |F|∞ of its start and vertices (positive).
pub fn force_scale(p: &LoadProgram) -> f64 {
    p.vertices
        .iter()
        .map(|v| v.1.amax())
        .fold(p.start.amax(), f64::max)
        .max(f64::MIN_POSITIVE)
}

/// The discrete system of a group in the study's crack model.
#[derive(Debug, Clone)]
pub enum ModelSystem {
    /// One node per crack (Kachanov's first-order model).
    FirstOrder(FrictionSystem),
    /// `Σ M_j` nodes ([`crate::galerkin`]).
    Galerkin(Box<GalerkinSystem>),
}

impl ModelSystem {
    /// The discrete elastic Coulomb system the solvers run on.
    pub fn system(&self) -> &FrictionSystem {
        match self {
            ModelSystem::FirstOrder(s) => s,
            ModelSystem::Galerkin(g) => &g.system,
        }
    }

    /// Fraction of cracks active in the last cycle, from the per-node activity of a
    /// run on [`Self::system`] (a crack is active if any of its nodes is).
    pub fn crack_beta(&self, active_nodes: &[bool], node_beta: f64) -> f64 {
        match self {
            ModelSystem::FirstOrder(_) => node_beta,
            ModelSystem::Galerkin(g) => {
                let n = g.layout.n_cracks();
                let mut active = vec![false; n];
                for (i, a) in active_nodes.iter().enumerate() {
                    active[g.node_crack[i]] |= *a;
                }
                active.iter().filter(|a| **a).count() as f64 / n.max(1) as f64
            }
        }
    }
}

/// The system of crack set `set` under load `load` with friction `f` in crack model
/// `model` (first order: [`build_system`]; higher order:
/// [`GalerkinSystem::from_load_case`] with full coupling).
pub fn model_system(
    model: &CrackModel,
    set: &CrackSet,
    mat: &Material,
    load: &super::config::LoadConfig,
    f: f64,
) -> Result<ModelSystem, crate::error::InputError> {
    Ok(match model {
        CrackModel::FirstOrder => ModelSystem::FirstOrder(build_system(set, mat, load, f)?),
        CrackModel::Galerkin(opts) => ModelSystem::Galerkin(Box::new(GalerkinSystem::from_load_case(
            set,
            mat,
            &load.case(f),
            opts,
            Coupling::Full,
        )?)),
    })
}

/// The system of a group in the study's crack model (`Err`: no cracks, or the model's
/// settings or system are invalid).
pub fn group_system(plan: &Plan, g: &Group) -> Result<ModelSystem, String> {
    let model = plan.config.crack_model().map_err(|e| e.to_string())?;
    let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
    model_system(&model, set, &plan.material, &plan.config.load[g.load], g.friction)
        .map_err(|e| e.to_string())
}

/// The load program of a group at load factor λ on its model system ([`program`] for the
/// first-order model; the same path in node forces for the higher-order one).
pub fn model_program(plan: &Plan, g: &Group, ms: &ModelSystem, lambda: f64) -> Result<LoadProgram, String> {
    let gs = match ms {
        ModelSystem::FirstOrder(sys) => return program(plan, g, sys, lambda),
        ModelSystem::Galerkin(gs) => gs,
    };
    let load = &plan.config.load[g.load];
    if load.s1.is_some() {
        return Ok(LoadProgram::proportional(&gs.system, lambda));
    }
    let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
    let path = StressPath::about(load.mean(), &load.oscillation_vertices(), load.p0);
    gs.stress_path(set, &path, lambda).map_err(|e| e.to_string())
}

/// Cycle options of the study.
pub fn cycle_options(plan: &Plan) -> CycleOptions {
    let s = &plan.config.solver;
    CycleOptions {
        max_cycles: s.max_cycles,
        tol: s.tol,
        method: match s.method {
            super::config::MethodConfig::Exact => Method::Exact,
            super::config::MethodConfig::Incremental => Method::Incremental(s.steps),
        },
        ..Default::default()
    }
}

/// The initial slips of an ensemble for a system: the zero start (if asked) then the
/// hit-and-run samples, each tagged `true` for the zero start; plus, if the samples could
/// not be drawn, the reason (the zero start, if asked, is still returned).
pub fn initial_slips(
    plan: &Plan,
    g: &Group,
    ensemble: usize,
    sys: &FrictionSystem,
) -> (Vec<(bool, Vec<f64>)>, Option<String>) {
    let e = &plan.config.initial[ensemble];
    let n = sys.n();
    let mut out = Vec::with_capacity(e.starts);
    if e.zero {
        out.push((true, vec![0.0; n]));
    }
    let k = e.random_starts();
    if k == 0 {
        return (out, None);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(g.init_seeds[ensemble]);
    match SlipSampler::new(sys, e.burn_in, e.thin, &mut rng) {
        Ok(mut s) => {
            for _ in 0..k {
                out.push((false, s.sample(&mut rng)));
            }
            (out, None)
        }
        Err(err) => (out, Some(format!("{k} random start(s) not drawn: {err}"))),
    }
}

/// The starts of one point in the other model of `compare_models = true`
/// ([`super::config::StudyConfig::compared_model`]): the same ensemble (zero start and the
/// random starts drawn with the group's seed on *this* model's system), the same cycle
/// options, so it is what a study with `model` set to this model records at the point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparedRun {
    /// The model of these starts.
    pub model: ModelName,
    /// Why this model's system could not be set up (no starts then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setup_error: Option<String>,
    /// Why the random starts could not be drawn on this model's system.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_error: Option<String>,
    /// Nodes of this model's system (`N` first-order, `Σ M_j` higher-order; `None`
    /// without a system).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<usize>,
    /// The starts, in order.
    pub starts: Vec<StartRecord>,
    /// Wall time of this model's starts in seconds (provenance only).
    pub seconds: f64,
}

/// The system and load program of a group at load factor λ in crack model `model`, from
/// the group's first-order system `fo` and program `fo_prog` (reused for the first-order
/// model).
fn setup_model(
    plan: &Plan,
    g: &Group,
    lambda: f64,
    model: ModelName,
    fo: &FrictionSystem,
    fo_prog: &LoadProgram,
) -> Result<(ModelSystem, LoadProgram), String> {
    match model {
        ModelName::FirstOrder => Ok((ModelSystem::FirstOrder(fo.clone()), fo_prog.clone())),
        ModelName::Galerkin => {
            let crack_model = plan.config.model_of(model).map_err(|e| e.to_string())?;
            let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
            let ms = model_system(
                &crack_model,
                set,
                &plan.material,
                &plan.config.load[g.load],
                g.friction,
            )
            .map_err(|e| e.to_string())?;
            let prog = model_program(plan, g, &ms, lambda)?;
            Ok((ms, prog))
        }
    }
}

/// Run every start of ensemble `ensemble` on a model system: the starts and, if the random
/// starts could not be drawn, why.
fn run_starts(
    plan: &Plan,
    g: &Group,
    ensemble: usize,
    ms: &ModelSystem,
    prog: &LoadProgram,
) -> (Vec<StartRecord>, Option<String>) {
    let sys = ms.system();
    let opts = cycle_options(plan);
    let (starts, init_error) = initial_slips(plan, g, ensemble, sys);
    let mut out = Vec::with_capacity(starts.len());
    for (i, (zero, v0)) in starts.iter().enumerate() {
        let r = run_cycles(sys, prog, Some(v0), &opts, &mut NoTrace);
        out.push(StartRecord {
            start: i,
            zero: *zero,
            status: r.status.into(),
            w: r.w,
            w_tol: Some(r.w_tol),
            beta: ms.crack_beta(&r.active_last_cycle, r.beta),
            cycles: r.cycles,
            ramp_used: r.initial_ramp_used,
            events: r.events,
            unverified_events: r.unverified_events,
            failure: r
                .failure
                .as_ref()
                .map(|f| serde_json::to_string(f).expect("failures serialise")),
        });
    }
    (out, init_error)
}

/// The other model's run of a point ([`ComparedRun`]).
fn compared_run(
    plan: &Plan,
    g: &Group,
    p: &Point,
    model: ModelName,
    fo: &FrictionSystem,
    fo_prog: &LoadProgram,
) -> ComparedRun {
    let t0 = std::time::Instant::now();
    let mut run = ComparedRun {
        model,
        setup_error: None,
        init_error: None,
        nodes: None,
        starts: Vec::new(),
        seconds: 0.0,
    };
    match setup_model(plan, g, p.lambda, model, fo, fo_prog) {
        Ok((ms, prog)) => {
            run.nodes = Some(ms.system().n());
            (run.starts, run.init_error) = run_starts(plan, g, p.ensemble, &ms, &prog);
        }
        Err(e) => run.setup_error = Some(e),
    }
    run.seconds = t0.elapsed().as_secs_f64();
    run
}

/// Compute one point (never panics on bad data: failures are statuses or errors in the
/// record). With `compare_models`, the other model's starts go to
/// [`PointRecord::compare`]; a point whose own model cannot be set up runs neither.
pub fn compute_point(plan: &Plan, p: &Point) -> PointRecord {
    let t0 = std::time::Instant::now();
    let g = &plan.groups[p.group];
    let mut rec = PointRecord {
        index: p.index,
        group: p.group,
        ensemble: p.ensemble,
        lambda: p.lambda,
        setup_error: None,
        init_error: None,
        starts: Vec::new(),
        w_uncoupled: None,
        beta_uncoupled: None,
        force_scale: f64::NAN,
        k: f64::NAN,
        nodes: None,
        compare: None,
        seconds: 0.0,
    };
    // The first-order system gives the problem's own force and stiffness scales (and the
    // uncoupled path reference); the model system is what the starts run on.
    let setup = plan.system(g).and_then(|fo| {
        let fo_prog = program(plan, g, &fo, p.lambda)?;
        let (ms, prog) = setup_model(plan, g, p.lambda, plan.config.model, &fo, &fo_prog)?;
        Ok((ms, prog, fo_prog, fo))
    });
    let (ms, prog, fo_prog, fo) = match setup {
        Ok(x) => x,
        Err(e) => {
            rec.setup_error = Some(e);
            rec.seconds = t0.elapsed().as_secs_f64();
            return rec;
        }
    };
    rec.force_scale = force_scale(&fo_prog);
    rec.k = fo.k_scale();
    if let ModelSystem::Galerkin(gs) = &ms {
        rec.nodes = Some(gs.n_nodes());
    }
    (rec.starts, rec.init_error) = run_starts(plan, g, p.ensemble, &ms, &prog);
    drop(ms);
    if let Some(other) = plan.config.compared_model() {
        rec.compare = Some(compared_run(plan, g, p, other, &fo, &fo_prog));
    }
    let unc = uncoupled_result(plan, g, p.lambda);
    rec.beta_uncoupled = unc.as_ref().map(|u| {
        let active = u
            .branches
            .iter()
            .filter(|b| **b != Branch::ShakedownClosed)
            .count();
        active as f64 / u.branches.len() as f64
    });
    rec.w_uncoupled = match unc {
        Some(u) => Some(u.w_total),
        None => uncoupled_path_w(plan, g, &fo, &fo_prog, &cycle_options(plan)),
    };
    rec.seconds = t0.elapsed().as_secs_f64();
    rec
}

/// Eq. (44) for every crack of a group's realisation at load factor λ: `None` for a
/// path load, a realisation without cracks, or parameters Eq. (44) rejects.
pub fn uncoupled_result(plan: &Plan, g: &Group, lambda: f64) -> Option<UncoupledResult> {
    let load = &plan.config.load[g.load];
    let set = plan.realisation_of(g).cracks.as_ref().ok()?;
    load.amplitude()?;
    uncoupled::dissipation(set, &plan.material, &load.case(g.friction), lambda).ok()
}

/// Uncoupled dissipation of a path load: the diagonal system run through the same
/// protocol from the zero start (each crack alone, Appendix A). `None` for a
/// proportional load (see [`uncoupled_result`]) or when the run did not converge.
fn uncoupled_path_w(
    plan: &Plan,
    g: &Group,
    sys: &FrictionSystem,
    prog: &LoadProgram,
    opts: &CycleOptions,
) -> Option<f64> {
    let load = &plan.config.load[g.load];
    plan.realisation_of(g).cracks.as_ref().ok()?;
    if load.amplitude().is_some() {
        return None;
    }
    // The diagonal of Ks is k for every crack: each crack alone (Appendix A).
    let diag = FrictionSystem {
        stiffness: crate::dense::mat_diagonal(
            &(0..sys.stiffness.nrows())
                .map(|i| sys.stiffness[(i, i)])
                .collect::<Vec<_>>(),
        ),
        ..sys.clone()
    };
    let r = run_cycles(&diag, prog, None, opts, &mut NoTrace);
    if r.converged { r.w } else { None }
}
