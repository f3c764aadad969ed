//! Bounds on the work a study may ask for, checked before anything is allocated or run:
//! a configuration whose sweep has more than [`MAX_POINTS`] points or [`MAX_STARTS`]
//! starts is refused by [`super::StudyConfig::validate`], and a run whose estimated wall
//! time exceeds [`MAX_WALL_SECONDS`] is refused by [`super::run::execute`] with the
//! estimate (split it into shards, or shrink it).
//!
//! The estimate is deliberately rough (an order of magnitude): one start of a system of
//! N cracks costs about `C · N^2.5` seconds of one core, `C` = [`SECONDS_PER_START`]
//! fitted on the exact solver (4·10⁻⁴ s at N = 10, 0.13 s at N = 100, the `reproduce
//! fig3/fig5 --quick` studies on one core of the reference machine); a traced cycle
//! counts as two starts. The higher-order model (`model = "galerkin"`, or the compared
//! runs of `compare_models`) runs on `T = Σ M_j` nodes and costs `C · T^2.5` a start, with
//! `T = M N` for a fixed `modes = M` and `T ≈ 4 N` for `modes = "auto"` (2.7–6.6 N on the
//! fig5 populations at I ≤ 0.42, `mode_tol` 1e-2…1e-6). The estimate is divided by the
//! worker threads.

use super::StudyError;
use super::config::{ModelName, ModesConfig};
use super::plan::Plan;

/// Most points a study may have.
pub const MAX_POINTS: f64 = 1e7;
/// Most starts (points × starts per point) a study may have.
pub const MAX_STARTS: f64 = 1e9;
/// Longest estimated wall time of one run: 30 days.
pub const MAX_WALL_SECONDS: f64 = 30.0 * 86400.0;
/// `C` of the cost model (module doc).
pub const SECONDS_PER_START: f64 = 1.3e-6;

/// Estimated seconds of one start at N cracks (module doc).
pub fn start_seconds(n: usize) -> f64 {
    SECONDS_PER_START * (n.max(1) as f64).powf(2.5)
}

/// Nodes of a system of `n` cracks in crack model `model` (module doc).
fn model_nodes(plan: &Plan, model: ModelName, n: usize) -> usize {
    match (model, &plan.config.modes) {
        (ModelName::FirstOrder, _) => n,
        (ModelName::Galerkin, Some(ModesConfig::Count(m))) => m * n,
        (ModelName::Galerkin, _) => 4 * n,
    }
}

/// Estimated wall time of computing work items `todo` of `plan` on `threads` threads.
pub fn estimate_seconds(plan: &Plan, todo: &[usize], threads: usize) -> f64 {
    let n_of = |group: usize| {
        let g = &plan.groups[group];
        plan.realisation_of(g).cracks.as_ref().map_or(0, |s| s.len())
    };
    let models: Vec<ModelName> = std::iter::once(plan.config.model)
        .chain(plan.config.compared_model())
        .collect();
    let point_start = |n: usize| -> f64 {
        models
            .iter()
            .map(|m| start_seconds(model_nodes(plan, *m, n)))
            .sum()
    };
    let cpu: f64 = todo
        .iter()
        .map(|&i| match plan.points.get(i) {
            Some(p) => plan.config.initial[p.ensemble].starts as f64 * point_start(n_of(p.group)),
            None => 2.0 * start_seconds(if plan.groups.is_empty() { 0 } else { n_of(0) }),
        })
        .sum();
    cpu / threads.max(1) as f64
}

/// Refuse a run whose estimated wall time exceeds [`MAX_WALL_SECONDS`].
pub fn check_time(plan: &Plan, todo: &[usize], threads: usize) -> Result<(), StudyError> {
    let t = estimate_seconds(plan, todo, threads);
    if t > MAX_WALL_SECONDS {
        return Err(StudyError::config(
            "sweep",
            format!(
                "the run would take about {:.0} days on {threads} threads ({} work items; estimate {:.1e} s, \
                 limit {} days): split it into shards or shrink the sweep",
                t / 86400.0,
                todo.len(),
                t,
                MAX_WALL_SECONDS / 86400.0
            ),
        ));
    }
    Ok(())
}
