//! From a validated [`StudyConfig`] to the list of points to compute.
//!
//! The plan is a pure function of the configuration: every shard, a resumed run and
//! `merge` rebuild the same plan, so a point is identified by its index alone.
//!
//! - **Realisations**: for each population `p` and realisation `r` (one for a crack file)
//!   the cracks are drawn once ([`crate::population::generate`]) and, for each target
//!   `I_i` of `sweep.interaction`, rescaled about the origin to that I
//!   ([`crate::population::rescale_to_interaction_with_gap`], Section 5.1). A failure
//!   (density too high, unreachable target) is kept as the realisation's `error` and
//!   reported by each of its points.
//! - **Groups** (systems): realisation × load × friction. Each has its sorted λ list and,
//!   if asked, the shakedown bounds and Eq. (44) thresholds.
//! - **Points**: group × ensemble × λ, numbered in that nesting order (λ innermost).
//! - **Traces**: the traced steady cycles the figures need ([`super::trace`]), numbered
//!   after the points; points and traces are the run's work items.

use super::StudyError;
use super::bounds::{self, Bounds};
use super::config::StudyConfig;
use super::seeds::{INIT_TAG, derive_seed, realisation_seed};
use crate::geometry::CrackSet;
use crate::influence::{coupling_norm, skew_ratio, stiffness_raw, symmetric_part};
use crate::loading::Stress;
use crate::material::Material;
use crate::population::{generate, interaction_coefficient, rescale_to_interaction_with_gap};
use crate::system::{Coupling, FrictionSystem};
use crate::uncoupled;
use serde::Serialize;

/// One crack set of the study: realisation `realisation` of population `population`,
/// rescaled to target `interaction_target` (if any).
#[derive(Debug, Clone)]
pub struct Realisation {
    /// Population index.
    pub population: usize,
    /// Realisation index.
    pub realisation: usize,
    /// Index into `sweep.interaction` (`None`: as generated).
    pub interaction_index: Option<usize>,
    /// The target I (Eq. 42), if any.
    pub interaction_target: Option<f64>,
    /// Generator seed (`None` for a crack file).
    pub seed: Option<u64>,
    /// The cracks, or why there are none.
    pub cracks: Result<CrackSet, String>,
    /// Interaction coefficient I of the set (Eq. 42); NaN without cracks.
    pub interaction: f64,
    /// Factor applied to the centres (1 without a target).
    pub rescale_factor: f64,
    /// Final box `(W, H)` of a random law (`None` for a file).
    pub box_size: Option<(f64, f64)>,
    /// Region area for damping measures (`None`: unknown).
    pub area: Option<f64>,
    /// Where the area comes from.
    pub area_source: &'static str,
    /// Coupling norm `||D||_F / k` of `Ks` (Section 4.2); NaN without cracks.
    pub coupling_norm: f64,
    /// Skew ratio `||K − Kᵀ||_F / ||K + Kᵀ||_F` of the raw stiffness; NaN without cracks.
    pub skew_ratio: f64,
}

/// A system: realisation × load × friction, with its λ list.
#[derive(Debug, Clone, Serialize)]
pub struct Group {
    /// Index into [`Plan::realisations`].
    pub realisation: usize,
    /// Load index.
    pub load: usize,
    /// Index into `sweep.friction`.
    pub friction_index: usize,
    /// Friction coefficient f.
    pub friction: f64,
    /// Sorted load factors.
    pub lambdas: Vec<f64>,
    /// Shakedown bounds (proportional loads only) of the study's `model`.
    pub bounds: Bounds,
    /// With `compare_models`: the shakedown bounds of the other model (computed when
    /// `bounds` are).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare_bounds: Option<Bounds>,
    /// Eq. (44) thresholds of the uncoupled model (proportional loads): largest λ at which
    /// every crack alone stays closed and stuck.
    pub lambda_uncoupled: Option<f64>,
    /// Largest λ with zero uncoupled dissipation.
    pub lambda_zero_dissipation: Option<f64>,
    /// Seed of each initial-condition ensemble.
    pub init_seeds: Vec<u64>,
}

/// One point: a group, an ensemble and a load factor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    /// Index (0-based, the order of the tables).
    pub index: usize,
    /// Index into [`Plan::groups`].
    pub group: usize,
    /// Ensemble index.
    pub ensemble: usize,
    /// Load factor λ.
    pub lambda: f64,
}

/// The resolved study.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The validated configuration.
    pub config: StudyConfig,
    /// The material.
    pub material: Material,
    /// Crack sets.
    pub realisations: Vec<Realisation>,
    /// Systems.
    pub groups: Vec<Group>,
    /// Points, by index.
    pub points: Vec<Point>,
    /// Traced-cycle work items of the figures, numbered after the points
    /// ([`super::trace`]).
    pub traces: Vec<super::trace::TracePoint>,
    /// The input files the configuration names, with their content hashes as read when
    /// the plan was made ([`super::inputs`]).
    pub inputs: Vec<super::inputs::InputFile>,
}

impl Plan {
    /// Resolve a configuration (validated first).
    pub fn new(config: &StudyConfig) -> Result<Self, StudyError> {
        config.validate()?;
        let material = config.material.material()?;
        let realisations = realisations(config, &material)?;
        let mut groups = Vec::new();
        for (ri, real) in realisations.iter().enumerate() {
            for (li, load) in config.load.iter().enumerate() {
                for (fi, &f) in config.sweep.friction.iter().enumerate() {
                    groups.push(group(config, &material, ri, real, li, load, fi, f));
                }
            }
        }
        let mut points = Vec::new();
        for (gi, g) in groups.iter().enumerate() {
            for e in 0..config.initial.len() {
                for &lambda in &g.lambdas {
                    points.push(Point {
                        index: points.len(),
                        group: gi,
                        ensemble: e,
                        lambda,
                    });
                }
            }
        }
        let mut plan = Plan {
            config: config.clone(),
            material,
            realisations,
            groups,
            points,
            traces: Vec::new(),
            inputs: super::inputs::input_files(config),
        };
        plan.traces = super::trace::trace_points(&plan, plan.points.len());
        Ok(plan)
    }

    /// Number of work items: the points, then the traced cycles.
    pub fn work_items(&self) -> usize {
        self.points.len() + self.traces.len()
    }

    /// The realisation of a group.
    pub fn realisation_of(&self, g: &Group) -> &Realisation {
        &self.realisations[g.realisation]
    }

    /// The frictional system of a group (`Err`: the realisation has no cracks).
    pub fn system(&self, g: &Group) -> Result<FrictionSystem, String> {
        let real = self.realisation_of(g);
        let set = real.cracks.as_ref().map_err(Clone::clone)?;
        build_system(set, &self.material, &self.config.load[g.load], g.friction).map_err(|e| e.to_string())
    }
}

/// The system of a crack set under a load case: `F0 = F^w(p0 S0)`, and `F1 = F^w(p0 S1)`
/// for a proportional load (zero for a path, whose program carries the forces).
pub fn build_system(
    set: &CrackSet,
    mat: &Material,
    load: &super::config::LoadConfig,
    f: f64,
) -> Result<FrictionSystem, crate::error::InputError> {
    FrictionSystem::from_load_case(set, mat, &load.case(f), Coupling::Full)
}

/// A crack set with its generation box (`None` for a file).
type BoxedSet = (CrackSet, Option<(f64, f64)>);

fn realisations(config: &StudyConfig, mat: &Material) -> Result<Vec<Realisation>, StudyError> {
    let mut out = Vec::new();
    let targets: Vec<(Option<usize>, Option<f64>)> = if config.sweep.interaction.is_empty() {
        vec![(None, None)]
    } else {
        config
            .sweep
            .interaction
            .iter()
            .enumerate()
            .map(|(i, t)| (Some(i), Some(*t)))
            .collect()
    };
    for (pi, pop) in config.population.iter().enumerate() {
        let count = if pop.file.is_some() {
            1
        } else {
            config.sweep.realisations
        };
        for r in 0..count {
            // The crack set as generated (or read), with its box and base area.
            let (seed, base): (Option<u64>, Result<BoxedSet, String>) = match (&pop.file, pop.spec()) {
                (Some(path), _) => (
                    None,
                    CrackSet::read_csv(path)
                        .map(|s| (s, None))
                        .map_err(|e| e.to_string()),
                ),
                (None, Some(spec)) => {
                    let seed = pop
                        .seeds
                        .as_ref()
                        .map_or_else(|| realisation_seed(config.seed, r), |s| s[r]);
                    (
                        Some(seed),
                        generate(&spec, seed)
                            .map(|g| (g.set, Some((g.width, g.height))))
                            .map_err(|e| e.to_string()),
                    )
                }
                (None, None) => unreachable!("a population is a file or a law"),
            };
            if let (Some(_), Err(e)) = (&pop.file, &base) {
                // An unreadable crack file is an input error of the whole study.
                return Err(StudyError::config(format!("population[{pi}].file"), e.clone()));
            }
            for &(ii, target) in &targets {
                let scaled = base.clone().and_then(|(set, bx)| match target {
                    None => Ok((set, bx, 1.0)),
                    Some(t) => rescale_to_interaction_with_gap(&set, t, pop.rescale_gap())
                        .map(|(s, c)| (s, bx.map(|(w, h)| (w * c, h * c)), c))
                        .map_err(|e| e.to_string()),
                });
                let (cracks, box_size, factor) = match scaled {
                    Ok((s, b, c)) => (Ok(s), b, c),
                    Err(e) => (Err(e), None, f64::NAN),
                };
                let (area, area_source) = match (config.output.area, pop.area, box_size) {
                    (Some(a), _, _) => (Some(a), "output.area"),
                    (None, Some(a), _) => (Some(a * factor * factor), "population.area × c²"),
                    (None, None, Some((w, h))) => (Some(w * h), "population box"),
                    (None, None, None) => (None, "unknown (give output.area)"),
                };
                let (interaction, cn, skew) = match &cracks {
                    Ok(set) => {
                        let raw = stiffness_raw(set, mat);
                        (
                            interaction_coefficient(set),
                            coupling_norm(&symmetric_part(&raw), mat.k()),
                            skew_ratio(&raw),
                        )
                    }
                    Err(_) => (f64::NAN, f64::NAN, f64::NAN),
                };
                out.push(Realisation {
                    population: pi,
                    realisation: r,
                    interaction_index: ii,
                    interaction_target: target,
                    seed,
                    cracks,
                    interaction,
                    rescale_factor: factor,
                    box_size,
                    area: area.filter(|a| a.is_finite()),
                    area_source,
                    coupling_norm: cn,
                    skew_ratio: skew,
                });
            }
        }
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn group(
    config: &StudyConfig,
    mat: &Material,
    ri: usize,
    real: &Realisation,
    li: usize,
    load: &super::config::LoadConfig,
    fi: usize,
    f: f64,
) -> Group {
    let s = &config.sweep;
    let mut lambdas: Vec<f64> = s.lambda.clone();
    for r in &s.lambda_ranges {
        lambdas.extend(r.values());
    }
    let proportional = load.s1.is_some();
    let want_bounds = proportional
        && (s.lambda_refine.is_some()
            || config.figures().iter().any(|k| {
                matches!(
                    k,
                    super::config::FigureKind::WLambda | super::config::FigureKind::Zoom
                )
            }));
    let (bounds, lu, lz) = match (&real.cracks, proportional) {
        (Ok(set), true) => {
            let case = load.case(f);
            let u = uncoupled::dissipation(set, mat, &case, 1.0).ok();
            let bounds_in = |name: super::config::ModelName| {
                let model = config
                    .model_of(name)
                    .map_err(|e| crate::error::InputError::invalid("model", e.to_string()));
                match model.and_then(|m| super::point::model_system(&m, set, mat, load, f)) {
                    Ok(ms) => bounds::shakedown_bounds(ms.system()),
                    Err(e) => Bounds::unavailable(e.to_string()),
                }
            };
            let b = if want_bounds {
                (bounds_in(config.model), config.compared_model().map(bounds_in))
            } else {
                let b = Bounds::unavailable("not requested");
                (b.clone(), config.compare_models.then_some(b))
            };
            (
                b,
                u.as_ref().and_then(|u| u.lambda_uncoupled),
                u.as_ref().and_then(|u| u.lambda_zero_dissipation),
            )
        }
        (Err(e), _) => {
            let b = Bounds::unavailable(e.clone());
            ((b.clone(), config.compare_models.then_some(b)), None, None)
        }
        (Ok(_), false) => {
            let b = Bounds::unavailable("load path (non-proportional)");
            ((b.clone(), config.compare_models.then_some(b)), None, None)
        }
    };
    let (bounds, compare_bounds) = bounds;
    if let Some(rf) = &s.lambda_refine
        && let Some((lo, hi)) = bounds::refine_interval(&bounds, lu)
    {
        let m = rf.margin * (hi - lo).max(0.02 * hi);
        let (a, b) = ((lo - m).max(0.0), hi + m);
        let n = rf.points;
        lambdas.extend((0..n).map(|k| a + (b - a) * (k as f64 / (n - 1) as f64)));
    }
    lambdas.sort_by(f64::total_cmp);
    lambdas.dedup_by(|x, y| (*x - *y).abs() <= 1e-12 * y.abs().max(1e-300));
    let pop = real.population;
    let init_seeds = (0..config.initial.len())
        .map(|e| {
            derive_seed(
                config.seed,
                &[
                    INIT_TAG,
                    pop as u64,
                    real.realisation as u64,
                    real.interaction_index.map_or(0, |i| i as u64 + 1),
                    li as u64,
                    fi as u64,
                    e as u64,
                ],
            )
        })
        .collect();
    Group {
        realisation: ri,
        load: li,
        friction_index: fi,
        friction: f,
        lambdas,
        bounds,
        compare_bounds,
        lambda_uncoupled: lu,
        lambda_zero_dissipation: lz,
        init_seeds,
    }
}

/// `Stress` of a `[Sxx, Sxy, Syy]` triple.
pub fn stress3(s: &[f64; 3]) -> Stress {
    Stress::new(s[0], s[1], s[2])
}
