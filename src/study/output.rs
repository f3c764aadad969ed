//! Provenance and the finishing step of a complete study: [`finalize`] writes the tables
//! ([`super::tables`]), the figures ([`super::figures`]) and `provenance.json`, and
//! counts the statuses. Dependencies run one way: output → figures → tables.
//! includes it).

use super::StudyError;
use super::compare::{ModelViews, compare_systems_table, compare_table, fit_compare_table, model_key};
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
    /// With `compare_models`: the same counts of the other model's runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<Box<StatusCounts>>,
}

impl StatusCounts {
    /// The counts of point records (summaries in the same order).
    pub fn of(records: &[PointRecord], summaries: &[PointSummary]) -> Self {
        let mut st = StatusCounts {
            points: records.len(),
            ..Default::default()
        };
        for (r, s) in records.iter().zip(summaries) {
            st.starts += s.starts;
            st.requested += s.requested;
            st.converged += s.converged;
            st.max_cycles += s.max_cycles;
            st.failed += s.failed;
            st.unverified_events += s.unverified_events;
            st.setup_errors += usize::from(r.setup_error.is_some());
            st.init_errors += usize::from(r.init_error.is_some());
        }
        st
    }

    /// Every requested start ran and converged (in both models with `compare_models`).
    pub fn all_converged(&self) -> bool {
        self.converged == self.requested
            && self.setup_errors == 0
            && self.init_errors == 0
            && self.compare.as_ref().is_none_or(|c| c.all_converged())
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

    let views = ModelViews::of(plan, records);
    let mut statuses = StatusCounts::of(records, &summaries);
    if let (Some(v), Some(other)) = (&views, plan.config.compared_model()) {
        let recs = v.get(other);
        let sums: Vec<PointSummary> = recs.iter().map(|r| PointSummary::of(plan, r)).collect();
        statuses.compare = Some(Box::new(StatusCounts::of(recs, &sums)));
        let mut tables = vec![
            ("compare.csv", compare_table(plan, records, v)),
            ("compare_systems.csv", compare_systems_table(plan, v)),
        ];
        if let Some(t) = fit_compare_table(plan, v) {
            tables.push(("fit_compare.csv", t));
        }
        for (name, text) in tables {
            write_file(out, name, &text)?;
            files.push(out.join(name));
        }
    }

    let mut highlights = highlights(plan, records);
    if let Some(v) = &views {
        add_compare_highlights(&mut highlights, plan, v);
    }
    let compared = views
        .as_ref()
        .zip(plan.config.compared_model())
        .map(|(v, m)| (m, v.get(m)));
    let drawn = super::figures::draw(plan, records, compared, &all.traces, out);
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
            "W_zero": "W counts as zero when W <= max(1e-12 F^2/k, r F S) (solver::cycle::W_ZERO_REL; F the force scale of the load program, k the mean self-stiffness, r the solver's force resolution relative to F (gap_tol for the exact method), S the summed slip variation of the start's last cycle: results.jsonl w_tol); column W_tol is the first term",
            "W_star": "W mu / ((kappa + 1) p0^2 abar^2) (Section 5)",
            "ratio": "W / W_uncoupled (Eq. 44 summed over cracks); empty when W_uncoupled is zero",
            "beta": "fraction of cracks that slip or open in the steady cycle",
            "W_per_area": "W / A, A the region area (realisations.csv)",
            "eta": "loss factor W / (2 pi U_peak), U_peak = A max_k u(lambda p0 d_k) of the intact matrix",
            "representative_W": "W of the first start (the zero start when included), used across realisations",
            "compare_models": "with compare_models = true every point also runs in the other crack model (record field `compare`); compare*.csv and highlights.compare give first-order value, galerkin value and (first - converged)/|converged|",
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

/// The other model's headline numbers beside the study's own (`highlights.compare`): per
/// system λ1, λ2 and W/W_uncoupled at the largest λ, per family the I² fit `c`, each as
/// `{first_order, galerkin, rel_diff}` ([`crate::models::relative_difference`]).
fn add_compare_highlights(h: &mut serde_json::Value, plan: &Plan, views: &ModelViews) {
    use super::config::ModelName;
    use crate::models::relative_difference;
    let triple = |f: Option<f64>, g: Option<f64>| json!({"first_order": f, "galerkin": g, "rel_diff": relative_difference(f, g)});
    let hf = highlights(plan, &views.first_order);
    let hg = highlights(plan, &views.galerkin);
    let own = plan.config.model;
    let bounds_of = |g: &super::plan::Group, m: ModelName| {
        if m == own {
            Some(g.bounds.clone())
        } else {
            g.compare_bounds.clone()
        }
    };
    let mut systems = Vec::new();
    for (sf, sg) in hf["systems"]
        .as_array()
        .into_iter()
        .flatten()
        .zip(hg["systems"].as_array().into_iter().flatten())
    {
        let gi = sf["group"].as_u64().unwrap_or(0) as usize;
        let g = &plan.groups[gi];
        let (bf, bg) = (
            bounds_of(g, ModelName::FirstOrder),
            bounds_of(g, ModelName::Galerkin),
        );
        systems.push(json!({
            "group": sf["group"], "ensemble": sf["ensemble"], "label": sf["label"],
            "lambda1": triple(bf.as_ref().and_then(|b| b.lambda1), bg.as_ref().and_then(|b| b.lambda1)),
            "lambda2": triple(bf.as_ref().and_then(|b| b.lambda2), bg.as_ref().and_then(|b| b.lambda2)),
            "lambda1_grid": triple(sf["lambda1_grid"].as_f64(), sg["lambda1_grid"].as_f64()),
            "lambda2_grid": triple(sf["lambda2_grid"].as_f64(), sg["lambda2_grid"].as_f64()),
            "ratio_at_largest_lambda": triple(
                sf["ratio_at_largest_lambda"].as_f64(),
                sg["ratio_at_largest_lambda"].as_f64()
            ),
        }));
    }
    let mut fits = Vec::new();
    let key = |f: &serde_json::Value| {
        ["population", "load", "friction", "ensemble", "lambda"].map(|k| f[k].clone())
    };
    let none = serde_json::Value::Null;
    for ff in hf["interaction_fits"].as_array().into_iter().flatten() {
        let fg = hg["interaction_fits"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|g| key(g) == key(ff))
            .unwrap_or(&none);
        fits.push(json!({
            "population": ff["population"], "load": ff["load"], "friction": ff["friction"],
            "ensemble": ff["ensemble"], "lambda": ff["lambda"],
            "c_mean": triple(ff["c_mean"].as_f64(), fg["c_mean"].as_f64()),
            "c_std": {"first_order": ff["c_std"], "galerkin": fg["c_std"]},
            "realisations": {"first_order": ff["realisations"], "galerkin": fg["realisations"]},
            "c": {"first_order": ff["c"], "galerkin": fg["c"]},
        }));
    }
    let other = plan.config.compared_model().unwrap_or_default();
    h["compare"] = json!({
        "models": [model_key(own), model_key(other)],
        "rel_diff": "(first_order - galerkin) / |galerkin|",
        "systems": systems,
        "interaction_fits": fits,
    });
}
