//! `compare_models = true`: the first-order model's error on every result of a study.
//!
//! Every point record carries its starts in the study's `model` and, in
//! [`PointRecord::compare`], in the other model. [`ModelViews`] splits the records into one
//! list per model (each record as that model computed it, [`PointRecord::in_model`]), so a
//! derived quantity of one model (summaries, the W = 0 rule, ratios, the I² fit, the
//! figures' curves) is the same function the single-model study uses, applied to that
//! model's view. The tables here put the two models side by side with their relative
//! difference `(first − converged)/|converged|` ([`relative_difference`]; positive: the
//! first-order model over-estimates):
//!
//! - `compare.csv` — per point: the representative W (first start), W min/max over
//!   converged starts, W* (Section 5), β and W/W_uncoupled, each as
//!   `<q>_first_order, <q>_galerkin, <q>_rel_diff`, with both models' node counts and
//!   converged starts;
//! - `compare_systems.csv` — per system and ensemble: λ1, λ2 (shakedown bounds, when
//!   computed) and the range seen on the λ grid, in both models;
//! - `fit_compare.csv` — with several target I: the fit `W/W_u − 1 = c I²` of every
//!   realisation, its mean (with the spread `c_std`) and the pooled fit, in both models.
//!
//! Cost: a pass over the records per table (the runs themselves are in the records).

use super::config::ModelName;
use super::plan::Plan;
use super::point::PointRecord;
use super::summary::{PointSummary, empirical_bounds, lambda_series, ratio};
use super::tables::{
    FitRow, POINT_ID_COLUMNS, csv_text, fit_rows, num, opt, point_id_values, representative_w, w_star_scales,
};
use crate::models::relative_difference;
use std::collections::BTreeMap;

/// The records of a comparing study, once per model.
#[derive(Debug, Clone)]
pub struct ModelViews {
    /// The records as the first-order model computed them.
    pub first_order: Vec<PointRecord>,
    /// The records as the higher-order model computed them.
    pub galerkin: Vec<PointRecord>,
}

impl ModelViews {
    /// The views of a study's records (`None` unless `compare_models = true`). A record
    /// without its compared run (impossible for records of this plan, which
    /// [`super::store::collect_records`] checks) counts as a point that could not be set up.
    pub fn of(plan: &Plan, records: &[PointRecord]) -> Option<Self> {
        plan.config.compared_model()?;
        let own = plan.config.model;
        let view = |m: ModelName| -> Vec<PointRecord> {
            records
                .iter()
                .map(|r| {
                    r.in_model(own, m).unwrap_or_else(|| PointRecord {
                        setup_error: Some(format!("no {} run in the record", model_key(m))),
                        starts: Vec::new(),
                        compare: None,
                        ..r.clone()
                    })
                })
                .collect()
        };
        Some(ModelViews {
            first_order: view(ModelName::FirstOrder),
            galerkin: view(ModelName::Galerkin),
        })
    }

    /// The view of `model`.
    pub fn get(&self, model: ModelName) -> &[PointRecord] {
        match model {
            ModelName::FirstOrder => &self.first_order,
            ModelName::Galerkin => &self.galerkin,
        }
    }
}

/// The column suffix and JSON key of a model: `first_order` or `galerkin`.
pub fn model_key(m: ModelName) -> &'static str {
    match m {
        ModelName::FirstOrder => "first_order",
        ModelName::Galerkin => "galerkin",
    }
}

/// `<q>_first_order, <q>_galerkin, <q>_rel_diff` for each quantity name.
fn triple_header(names: &[&str]) -> Vec<String> {
    names
        .iter()
        .flat_map(|q| {
            [
                format!("{q}_first_order"),
                format!("{q}_galerkin"),
                format!("{q}_rel_diff"),
            ]
        })
        .collect()
}

/// The three fields of a quantity: first-order value, converged value, relative difference.
fn triple(first: Option<f64>, converged: Option<f64>) -> [String; 3] {
    [
        opt(first),
        opt(converged),
        opt(relative_difference(first, converged)),
    ]
}

/// The compared quantities of one point in one model: representative W, W min, W max,
/// W*, β (first start), W/W_uncoupled.
fn point_values(plan: &Plan, r: &PointRecord) -> [Option<f64>; 6] {
    let s = PointSummary::of(plan, r);
    let (abar, p0) = w_star_scales(plan, r);
    let w = representative_w(r);
    let beta = r
        .starts
        .first()
        .filter(|st| st.status == super::point::StartStatus::Converged)
        .map(|st| st.beta);
    [
        w,
        s.w_min,
        s.w_max,
        w.map(|w| plan.material.w_star(w, p0, abar)),
        beta,
        ratio(w, r, &s),
    ]
}

/// `compare.csv` (module doc).
pub fn compare_table(plan: &Plan, records: &[PointRecord], views: &ModelViews) -> String {
    let quantities = ["W", "W_min", "W_max", "W_star", "beta", "ratio"];
    let mut header: Vec<String> = POINT_ID_COLUMNS
        .iter()
        .chain(&[
            "starts_requested",
            "nodes_first_order",
            "nodes_galerkin",
            "converged_first_order",
            "converged_galerkin",
        ])
        .map(|s| s.to_string())
        .collect();
    header.extend(triple_header(&quantities));
    header.extend(["error_first_order".to_string(), "error_galerkin".to_string()]);
    let rows: Vec<Vec<String>> = views
        .first_order
        .iter()
        .zip(&views.galerkin)
        .zip(records)
        .map(|((fo, ga), raw)| {
            let g = &plan.groups[fo.group];
            let real = plan.realisation_of(g);
            let n_cracks = real.cracks.as_ref().ok().map(|s| s.len());
            let nodes = |m: ModelName| match m {
                ModelName::FirstOrder => n_cracks.filter(|_| fo.setup_error.is_none()),
                ModelName::Galerkin => raw
                    .compare
                    .as_ref()
                    .filter(|c| c.model == ModelName::Galerkin)
                    .and_then(|c| c.nodes)
                    .or(raw.nodes),
            };
            let (sf, sg) = (PointSummary::of(plan, fo), PointSummary::of(plan, ga));
            let mut row = point_id_values(plan, fo);
            row.extend([
                sf.requested.to_string(),
                nodes(ModelName::FirstOrder).map_or(String::new(), |n| n.to_string()),
                nodes(ModelName::Galerkin).map_or(String::new(), |n| n.to_string()),
                sf.converged.to_string(),
                sg.converged.to_string(),
            ]);
            let (vf, vg) = (point_values(plan, fo), point_values(plan, ga));
            for (a, b) in vf.iter().zip(&vg) {
                row.extend(triple(*a, *b));
            }
            let err = |r: &PointRecord| {
                [r.setup_error.clone(), r.init_error.clone()]
                    .into_iter()
                    .flatten()
                    .collect::<Vec<_>>()
                    .join("; ")
            };
            row.push(err(fo));
            row.push(err(ga));
            row
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    csv_text(&header, &rows)
}

/// `compare_systems.csv` (module doc).
pub fn compare_systems_table(plan: &Plan, views: &ModelViews) -> String {
    let quantities = [
        "lambda1",
        "lambda2",
        "lambda1_grid",
        "lambda2_grid",
        "lambda_unique_grid",
    ];
    let mut header: Vec<String> = [
        "group",
        "realisation_id",
        "population",
        "realisation",
        "interaction_target",
        "load",
        "friction",
        "ensemble",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(triple_header(&quantities));
    let own = plan.config.model;
    let mut rows = Vec::new();
    for (gi, g) in plan.groups.iter().enumerate() {
        let real = plan.realisation_of(g);
        let (own_b, other_b) = (Some(&g.bounds), g.compare_bounds.as_ref());
        let (bf, bg) = match own {
            ModelName::FirstOrder => (own_b, other_b),
            ModelName::Galerkin => (other_b, own_b),
        };
        for e in 0..plan.config.initial.len() {
            let grid = |recs: &[PointRecord]| {
                let series: Vec<(f64, PointSummary)> = lambda_series(plan, recs, gi, e)
                    .into_iter()
                    .map(|(r, s)| (r.lambda, s))
                    .collect();
                empirical_bounds(&series)
            };
            let (ef, eg) = (grid(&views.first_order), grid(&views.galerkin));
            let mut row = vec![
                gi.to_string(),
                g.realisation.to_string(),
                real.population.to_string(),
                real.realisation.to_string(),
                opt(real.interaction_target),
                g.load.to_string(),
                num(g.friction),
                e.to_string(),
            ];
            row.extend(triple(bf.and_then(|b| b.lambda1), bg.and_then(|b| b.lambda1)));
            row.extend(triple(bf.and_then(|b| b.lambda2), bg.and_then(|b| b.lambda2)));
            row.extend(triple(ef.lambda1, eg.lambda1));
            row.extend(triple(ef.lambda2, eg.lambda2));
            row.extend(triple(ef.lambda_unique, eg.lambda_unique));
            rows.push(row);
        }
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    csv_text(&header, &rows)
}

/// The fits `W/W_u − 1 = c I²` of both models joined by key (realisation, `mean`,
/// `pooled` of each family): `(key row of the first-order model or else the galerkin one,
/// first-order row, galerkin row)`, in the first-order rows' order then the rest.
pub fn joined_fits(plan: &Plan, views: &ModelViews) -> Vec<(FitRow, Option<FitRow>, Option<FitRow>)> {
    let (ff, _) = fit_rows(plan, &views.first_order);
    let (fg, _) = fit_rows(plan, &views.galerkin);
    let mut gal: BTreeMap<(usize, String, usize, usize, usize, u64), FitRow> = fg
        .into_iter()
        .map(|r| {
            let k = r.key();
            ((k.0, k.1.to_string(), k.2, k.3, k.4, k.5), r.clone())
        })
        .collect();
    let mut out = Vec::new();
    for f in ff {
        let k = f.key();
        let g = gal.remove(&(k.0, k.1.to_string(), k.2, k.3, k.4, k.5));
        out.push((f.clone(), Some(f), g));
    }
    for g in gal.into_values() {
        out.push((g.clone(), None, Some(g)));
    }
    out
}

/// `fit_compare.csv` (module doc; `None` with fewer than two target I).
pub fn fit_compare_table(plan: &Plan, views: &ModelViews) -> Option<String> {
    if plan.config.sweep.interaction.len() < 2 {
        return None;
    }
    let mut header: Vec<String> = [
        "population",
        "realisation",
        "load",
        "friction",
        "ensemble",
        "lambda",
        "points_first_order",
        "points_galerkin",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(triple_header(&["c"]));
    header.extend(
        [
            "c_std_first_order",
            "c_std_galerkin",
            "rms_first_order",
            "rms_galerkin",
        ]
        .map(String::from),
    );
    let rows: Vec<Vec<String>> = joined_fits(plan, views)
        .into_iter()
        .map(|(k, f, g)| {
            let mut row = vec![
                k.population.to_string(),
                k.realisation.clone(),
                k.load.to_string(),
                num(plan.config.sweep.friction[k.friction_index]),
                k.ensemble.to_string(),
                num(k.lambda),
                f.as_ref().map_or(String::new(), |r| r.points.to_string()),
                g.as_ref().map_or(String::new(), |r| r.points.to_string()),
            ];
            row.extend(triple(f.as_ref().map(|r| r.c), g.as_ref().map(|r| r.c)));
            row.push(opt(f.as_ref().and_then(|r| r.c_std)));
            row.push(opt(g.as_ref().and_then(|r| r.c_std)));
            row.push(opt(f.as_ref().and_then(|r| r.rms)));
            row.push(opt(g.as_ref().and_then(|r| r.rms)));
            row
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    Some(csv_text(&header, &rows))
}
