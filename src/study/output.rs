//! Provenance and the finishing step of a complete study: [`finalize`] writes the tables
//! ([`super::tables`]), the figures ([`super::figures`]) and `provenance.json`, and
//! counts the statuses. Dependencies run one way: output → figures → tables.
//! includes it).

use super::StudyError;
use super::plan::Plan;
use super::point::PointRecord;
use super::run::{RunInfo, write_file};
use super::store::Records;
use super::summary::{PointSummary, empirical_bounds, fit_i2, lambda_series, mean_std, ratio};
use super::tables::{
    interaction_fits, points_table, ratio_curves, realisations_table, representative_w, starts_table,
    systems_table,
};
use crate::solver::cycle::PROTOCOL;
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Counts over the whole study.
#[derive(Debug, Clone, Default, Serialize)]
pub struct StatusCounts {
    /// Points.
    pub points: usize,
    /// Starts run.
    pub starts: usize,
    /// Starts requested.
    pub requested: usize,
    /// Converged starts.
    pub converged: usize,
    /// Starts that hit max_cycles.
    pub max_cycles: usize,
    /// Failed starts.
    pub failed: usize,
    /// Points that could not be set up.
    pub setup_errors: usize,
    /// Points whose random starts could not be drawn.
    pub init_errors: usize,
    /// Rate problems whose uniqueness was not proven.
    pub unverified_events: usize,
}

impl StatusCounts {
    /// Every requested start ran and converged.
    pub fn all_converged(&self) -> bool {
        self.converged == self.requested && self.setup_errors == 0 && self.init_errors == 0
    }
}

/// What [`finalize`] wrote and found.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// Files written (tables, figures, provenance).
    pub files: Vec<PathBuf>,
    /// Status counts.
    pub statuses: StatusCounts,
    /// Headline numbers per system (bounds, fit), as in `provenance.json`.
    pub highlights: serde_json::Value,
    /// Problems met while drawing figures (the tables are complete regardless).
    pub figure_notes: Vec<String>,
}

/// Write the tables, figures and `provenance.json` of a complete study into `out`.
/// `all` must hold every work item of the plan (sorted by index); `runs` are the run
/// infos to record; `command` the command line. A file that cannot be written is an
/// error.
pub fn finalize(
    plan: &Plan,
    all: &Records,
    runs: &[RunInfo],
    out: &Path,
    command: &[String],
) -> Result<Outcome, StudyError> {
    let t0 = std::time::Instant::now();
    let records = &all.points[..];
    assert_eq!(records.len(), plan.points.len(), "finalize needs every point");
    let mut files = Vec::new();
    let summaries: Vec<PointSummary> = records.iter().map(|r| PointSummary::of(plan, r)).collect();

    let tables = [
        ("points.csv", points_table(plan, records, &summaries)),
        ("starts.csv", starts_table(plan, records)),
        ("realisations.csv", realisations_table(plan)),
        ("systems.csv", systems_table(plan, records)),
    ];
    for (name, text) in tables {
        write_file(out, name, &text)?;
        files.push(out.join(name));
    }
    let fits = interaction_fits(plan, records);
    if let Some((fit, spread)) = &fits {
        write_file(out, "fit.csv", fit)?;
        write_file(out, "spread.csv", spread)?;
        files.push(out.join("fit.csv"));
        files.push(out.join("spread.csv"));
    }

    let mut statuses = StatusCounts {
        points: records.len(),
        ..Default::default()
    };
    for (r, s) in records.iter().zip(&summaries) {
        statuses.starts += s.starts;
        statuses.requested += s.requested;
        statuses.converged += s.converged;
        statuses.max_cycles += s.max_cycles;
        statuses.failed += s.failed;
        statuses.unverified_events += s.unverified_events;
        statuses.setup_errors += usize::from(r.setup_error.is_some());
        statuses.init_errors += usize::from(r.init_error.is_some());
    }

    let highlights = highlights(plan, records);
    let drawn = super::figures::draw(plan, records, &all.traces, out);
    if let Some(first) = drawn.write_failures.first() {
        return Err(StudyError::Write {
            path: out.to_path_buf(),
            message: format!(
                "{first} ({} figure file(s) not written)",
                drawn.write_failures.len()
            ),
        });
    }
    files.extend(drawn.files);
    let figure_notes = drawn.notes;

    let mut provenance = json!({
        "crackdamp_version": env!("CARGO_PKG_VERSION"),
        "study": plan.config.name,
        "command": command,
        "config": plan.config,
        "seeds": {
            "master": plan.config.seed,
            "rule": "realisation r of a population: seed + r (wrapping) unless the population lists `seeds`; \
                     initial-condition ensembles: derive_seed(master, [INIT_TAG, population, realisation, \
                     interaction index + 1 (0: none), load, friction index, ensemble]) (SplitMix64 chain)",
            "realisations": plan.realisations.iter().map(|r| json!({
                "population": r.population, "realisation": r.realisation,
                "interaction_target": r.interaction_target, "seed": r.seed,
            })).collect::<Vec<_>>(),
            "initial": plan.groups.iter().enumerate().map(|(i, g)| json!({"group": i, "seeds": g.init_seeds})).collect::<Vec<_>>(),
        },
        "timings": {
            "runs": runs,
            "point_seconds_total": records.iter().map(|r| r.seconds).sum::<f64>(),
            "finalize_seconds": t0.elapsed().as_secs_f64(),
        },
        "statuses": statuses,
        "realisations": plan.realisations.iter().map(|r| json!({
            "population": r.population, "realisation": r.realisation,
            "interaction_target": r.interaction_target,
            "n": r.cracks.as_ref().map(|s| s.len()).ok(),
            "mean_a": r.cracks.as_ref().map(|s| s.mean_a()).ok(),
            "interaction": finite(r.interaction),
            "coupling_norm": finite(r.coupling_norm),
            "skew_ratio": finite(r.skew_ratio),
            "area": r.area, "area_source": r.area_source,
            "error": r.cracks.as_ref().err(),
        })).collect::<Vec<_>>(),
        "highlights": highlights,
        "definitions": {
            "protocol": PROTOCOL,
            "W": "dissipation of the last (steady) cycle; min/max over converged starts",
            "W_zero": "W counts as zero when W <= 1e-12 F^2/k (solver::cycle::W_ZERO_REL; F the force scale of the load program, k the mean self-stiffness); column W_tol",
            "W_star": "W mu / ((kappa + 1) p0^2 abar^2) (Section 5)",
            "ratio": "W / W_uncoupled (Eq. 44 summed over cracks); empty when W_uncoupled is zero",
            "beta": "fraction of cracks that slip or open in the steady cycle",
            "W_per_area": "W / A, A the region area (realisations.csv)",
            "eta": "loss factor W / (2 pi U_peak), U_peak = A max_k u(lambda p0 d_k) of the intact matrix",
            "representative_W": "W of the first start (the zero start when included), used across realisations",
        },
        "files": files.iter().map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned())).collect::<Vec<_>>(),
        "figure_notes": figure_notes,
    });
    if !plan.inputs.is_empty() {
        provenance["inputs"] = json!(plan.inputs);
    }
    write_file(
        out,
        "provenance.json",
        &serde_json::to_string_pretty(&provenance).expect("provenance serialises"),
    )?;
    files.push(out.join("provenance.json"));
    Ok(Outcome {
        files,
        statuses,
        highlights,
        figure_notes,
    })
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Headline numbers: per system the bounds and grid range; per family the I² fit.
fn highlights(plan: &Plan, records: &[PointRecord]) -> serde_json::Value {
    let mut systems = Vec::new();
    for (gi, g) in plan.groups.iter().enumerate() {
        for e in 0..plan.config.initial.len() {
            let series = lambda_series(plan, records, gi, e);
            let grid: Vec<(f64, PointSummary)> = series.iter().map(|(r, s)| (r.lambda, s.clone())).collect();
            let emp = empirical_bounds(&grid);
            let last = series.last();
            systems.push(json!({
                "group": gi, "ensemble": e,
                "label": super::summary::curve_label(plan, g, e),
                "lambda_count": g.lambdas.len(),
                "interaction": finite(plan.realisation_of(g).interaction),
                "lambda1": g.bounds.lambda1, "lambda2": g.bounds.lambda2, "bounds_source": g.bounds.source,
                "lambda1_grid": emp.lambda1, "lambda2_grid": emp.lambda2, "lambda_unique_grid": emp.lambda_unique,
                "lambda_uncoupled": g.lambda_uncoupled,
                "largest_lambda": last.map(|(r, _)| r.lambda),
                "ratio_at_largest_lambda": last.and_then(|(r, s)| ratio(representative_w(r), r, s)),
                "beta_at_largest_lambda": last.and_then(|(_, s)| s.beta_min),
            }));
        }
    }
    let mut fits = Vec::new();
    if plan.config.sweep.interaction.len() >= 2 {
        let curves = ratio_curves(plan, records);
        let mut by_family: BTreeMap<(usize, usize, usize, usize, u64), Vec<f64>> = BTreeMap::new();
        for ((p, _r, l, f, e, lb), pts) in &curves {
            if let Some((c, _)) = fit_i2(pts) {
                by_family.entry((*p, *l, *f, *e, *lb)).or_default().push(c);
            }
        }
        for ((p, l, f, e, lb), cs) in by_family {
            let (m, sd) = mean_std(&cs).unwrap_or((f64::NAN, f64::NAN));
            fits.push(json!({
                "population": p, "load": l, "friction": plan.config.sweep.friction[f], "ensemble": e,
                "lambda": f64::from_bits(lb), "realisations": cs.len(),
                "c_mean": finite(m), "c_std": finite(sd), "c": cs,
                "model": "W/W_uncoupled - 1 = c I^2 (least squares through the origin, per realisation)",
            }));
        }
    }
    json!({"systems": systems, "interaction_fits": fits})
}
