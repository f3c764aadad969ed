//! The study's tables, a pure function of the plan and the records.
//!
//! Tables (CSV, one header line, rows sorted by index; byte-identical for any thread
//! count, shard split or resume, since they are a function of the plan and the records
//! only — timings are kept out of them):
//! only — timings are kept out of them):
//!
//! - `points.csv` — one row per point: W min/max over converged starts, W* (Section 5),
//!   the uncoupled W (Eq. 44), the ratio W/W_uncoupled, β, status counts, W per unit area
//!   and the loss factor η ([`super::damping`]);
//! - `starts.csv` — one row per start: status, W, β, cycles, events;
//! - `realisations.csv` — per crack set: seed, N, ā, I (Eq. 42), rescale factor, box, area,
//!   the coupling norm `||D||_F/k` and the skew ratio (Section 4.2);
//! - `systems.csv` — per system and ensemble: λ1, λ2 ([`super::bounds`]), the range seen on
//!   the λ grid ([`super::summary::EmpiricalBounds`]), the Eq. (44) thresholds;
//! - `fit.csv`, `spread.csv` — with several target I: the fit `W/W_u − 1 = c I²` per
//!   realisation, its mean and spread, and the spread of the ratio at each I (Fig. 5).
//!
//! Numbers are written with the shortest representation that reads back to the same
//! `f64` (plain decimal for 1e-5 ≤ |x| < 1e15, otherwise exponent form); missing values
//! are empty fields. The "representative" W of a point (used for ratios against I and
//! λ across realisations) is the W of its first start (the zero start when the ensemble

use super::damping::{loss_factor, peak_density};
use super::plan::Plan;
use super::point::PointRecord;
use super::summary::{PointSummary, empirical_bounds, fit_i2, lambda_series, mean_std, ratio};
use std::collections::BTreeMap;

/// Shortest round-trip text of a float (module doc); empty for non-finite values.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-5..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// [`num`] of a value, empty when missing.
pub fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, num)
}

/// A CSV text (LF line ends) from a header and rows.
pub fn csv_text(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(header).expect("in-memory CSV");
    for r in rows {
        w.write_record(r).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("CSV of UTF-8 fields is UTF-8")
}

/// Representative W of a point: its first start's W if that start converged.
pub fn representative_w(rec: &PointRecord) -> Option<f64> {
    rec.starts
        .first()
        .filter(|s| s.status == super::point::StartStatus::Converged)
        .and_then(|s| s.w)
}

/// The mean half-length ā of a record's realisation (NaN without cracks) and its load's
/// p0: the scales of W* = W μ / ((κ+1) p0² ā²).
pub(crate) fn w_star_scales(plan: &Plan, r: &PointRecord) -> (f64, f64) {
    let g = &plan.groups[r.group];
    let abar = plan
        .realisation_of(g)
        .cracks
        .as_ref()
        .map_or(f64::NAN, |c| c.mean_a());
    (abar, plan.config.load[g.load].p0)
}

/// The columns that identify a point, first in `points.csv` and `compare.csv`.
pub(crate) const POINT_ID_COLUMNS: [&str; 9] = [
    "index",
    "population",
    "realisation",
    "interaction_target",
    "interaction",
    "load",
    "friction",
    "lambda",
    "ensemble",
];

/// The values of [`POINT_ID_COLUMNS`] for record `r`.
pub(crate) fn point_id_values(plan: &Plan, r: &PointRecord) -> Vec<String> {
    let g = &plan.groups[r.group];
    let real = plan.realisation_of(g);
    vec![
        r.index.to_string(),
        real.population.to_string(),
        real.realisation.to_string(),
        opt(real.interaction_target),
        num(real.interaction),
        g.load.to_string(),
        num(g.friction),
        num(r.lambda),
        r.ensemble.to_string(),
    ]
}

/// `points.csv`: one row per point (`sums` are the records' summaries, in order).
pub fn points_table(plan: &Plan, records: &[PointRecord], sums: &[PointSummary]) -> String {
    let mut header: Vec<&str> = POINT_ID_COLUMNS.to_vec();
    header.extend([
        "starts_requested",
        "starts_run",
        "converged",
        "max_cycles",
        "failed",
        "unverified_events",
        "W_min",
        "W_max",
        "W_zero_start",
        "W_star_min",
        "W_star_max",
        "W_uncoupled",
        "W_star_uncoupled",
        "ratio_min",
        "ratio_max",
        "beta_min",
        "beta_max",
        "zero_count",
        "unique",
        "W_tol",
        "area",
        "W_per_area_min",
        "W_per_area_max",
        "U_peak",
        "eta_min",
        "eta_max",
        "eta_uncoupled",
        "setup_error",
        "init_error",
    ]);
    let rows: Vec<Vec<String>> = records
        .iter()
        .zip(sums)
        .map(|(r, s)| {
            let g = &plan.groups[r.group];
            let real = plan.realisation_of(g);
            let load = &plan.config.load[g.load];
            let abar = real.cracks.as_ref().map_or(f64::NAN, |c| c.mean_a());
            let ws = |w: Option<f64>| w.map(|w| plan.material.w_star(w, load.p0, abar));
            let u_peak = real
                .area
                .map(|a| a * peak_density(&plan.material, &load.oscillation_vertices(), r.lambda, load.p0));
            let per_area = |w: Option<f64>| w.zip(real.area).map(|(w, a)| w / a);
            let eta = |w: Option<f64>| w.zip(u_peak).and_then(|(w, u)| loss_factor(w, u));
            let mut row = point_id_values(plan, r);
            row.extend([
                s.requested.to_string(),
                s.starts.to_string(),
                s.converged.to_string(),
                s.max_cycles.to_string(),
                s.failed.to_string(),
                s.unverified_events.to_string(),
                opt(s.w_min),
                opt(s.w_max),
                opt(s.w_zero_start),
                opt(ws(s.w_min)),
                opt(ws(s.w_max)),
                opt(r.w_uncoupled),
                opt(ws(r.w_uncoupled)),
                opt(ratio(s.w_min, r, s)),
                opt(ratio(s.w_max, r, s)),
                opt(s.beta_min),
                opt(s.beta_max),
                s.zero_count.to_string(),
                s.unique().map_or(String::new(), |u| u.to_string()),
                num(s.w_tol),
                opt(real.area),
                opt(per_area(s.w_min)),
                opt(per_area(s.w_max)),
                opt(u_peak),
                opt(eta(s.w_min)),
                opt(eta(s.w_max)),
                opt(eta(r.w_uncoupled)),
                r.setup_error.clone().unwrap_or_default(),
                r.init_error.clone().unwrap_or_default(),
            ]);
            row
        })
        .collect();
    csv_text(&header, &rows)
}

/// `starts.csv`: one row per start.
pub fn starts_table(plan: &Plan, records: &[PointRecord]) -> String {
    let header = [
        "index",
        "start",
        "zero",
        "status",
        "W",
        "W_star",
        "beta",
        "cycles",
        "ramp_used",
        "events",
        "unverified_events",
        "failure",
    ];
    let mut rows = Vec::new();
    for r in records {
        let (abar, p0) = w_star_scales(plan, r);
        for s in &r.starts {
            rows.push(vec![
                r.index.to_string(),
                s.start.to_string(),
                s.zero.to_string(),
                s.status.name().to_string(),
                opt(s.w),
                opt(s.w.map(|w| plan.material.w_star(w, p0, abar))),
                num(s.beta),
                s.cycles.to_string(),
                s.ramp_used.to_string(),
                s.events.to_string(),
                s.unverified_events.to_string(),
                s.failure.clone().unwrap_or_default(),
            ]);
        }
    }
    csv_text(&header, &rows)
}

/// `realisations.csv`: one row per crack set.
pub fn realisations_table(plan: &Plan) -> String {
    let header = [
        "id",
        "population",
        "population_label",
        "realisation",
        "seed",
        "interaction_target",
        "n",
        "mean_a",
        "interaction",
        "rescale_factor",
        "box_width",
        "box_height",
        "area",
        "area_source",
        "coupling_norm",
        "skew_ratio",
        "error",
    ];
    let rows: Vec<Vec<String>> = plan
        .realisations
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let set = r.cracks.as_ref().ok();
            vec![
                i.to_string(),
                r.population.to_string(),
                plan.config.population[r.population].label_or(r.population),
                r.realisation.to_string(),
                r.seed.map_or(String::new(), |s| s.to_string()),
                opt(r.interaction_target),
                set.map_or(String::new(), |s| s.len().to_string()),
                set.map_or(String::new(), |s| num(s.mean_a())),
                num(r.interaction),
                num(r.rescale_factor),
                opt(r.box_size.map(|b| b.0)),
                opt(r.box_size.map(|b| b.1)),
                opt(r.area),
                r.area_source.to_string(),
                num(r.coupling_norm),
                num(r.skew_ratio),
                r.cracks.as_ref().err().cloned().unwrap_or_default(),
            ]
        })
        .collect();
    csv_text(&header, &rows)
}

/// `systems.csv`: one row per system and ensemble.
pub fn systems_table(plan: &Plan, records: &[PointRecord]) -> String {
    let header = [
        "group",
        "realisation_id",
        "population",
        "realisation",
        "interaction_target",
        "load",
        "load_label",
        "friction",
        "ensemble",
        "lambda_count",
        "lambda1",
        "lambda2",
        "bounds_source",
        "bounds_note",
        "lambda1_grid",
        "lambda2_grid",
        "lambda_unique_grid",
        "lambda_uncoupled",
        "lambda_zero_dissipation",
    ];
    let mut rows = Vec::new();
    for (gi, g) in plan.groups.iter().enumerate() {
        let real = plan.realisation_of(g);
        for e in 0..plan.config.initial.len() {
            let series: Vec<(f64, PointSummary)> = lambda_series(plan, records, gi, e)
                .into_iter()
                .map(|(r, s)| (r.lambda, s))
                .collect();
            let emp = empirical_bounds(&series);
            rows.push(vec![
                gi.to_string(),
                g.realisation.to_string(),
                real.population.to_string(),
                real.realisation.to_string(),
                opt(real.interaction_target),
                g.load.to_string(),
                plan.config.load[g.load].label_or(g.load),
                num(g.friction),
                e.to_string(),
                g.lambdas.len().to_string(),
                opt(g.bounds.lambda1),
                opt(g.bounds.lambda2),
                g.bounds.source.clone(),
                g.bounds.note.clone().unwrap_or_default(),
                opt(emp.lambda1),
                opt(emp.lambda2),
                opt(emp.lambda_unique),
                opt(g.lambda_uncoupled),
                opt(g.lambda_zero_dissipation),
            ]);
        }
    }
    csv_text(&header, &rows)
}

/// Key of a curve across target I: (population, realisation, load, friction, ensemble, λ bits).
pub type CurveKey = (usize, usize, usize, usize, usize, u64);

/// `(I, ratio)` points of each realisation's curve against I (representative W).
pub fn ratio_curves(plan: &Plan, records: &[PointRecord]) -> BTreeMap<CurveKey, Vec<(f64, f64)>> {
    let mut curves: BTreeMap<CurveKey, Vec<(f64, f64)>> = BTreeMap::new();
    for r in records {
        let g = &plan.groups[r.group];
        let real = plan.realisation_of(g);
        if real.interaction_target.is_none() {
            continue;
        }
        let s = PointSummary::of(plan, r);
        if let Some(q) = ratio(representative_w(r), r, &s) {
            curves
                .entry((
                    real.population,
                    real.realisation,
                    g.load,
                    g.friction_index,
                    r.ensemble,
                    r.lambda.to_bits(),
                ))
                .or_default()
                .push((real.interaction, q));
        }
    }
    for v in curves.values_mut() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    curves
}

/// One row of `fit.csv`: the fit `W/W_u − 1 = c I²` of one realisation's curve against I
/// ([`fit_i2`]), or the `mean` (with `c_std`) or `pooled` fit of a family (all but the
/// realisation).
#[derive(Debug, Clone, PartialEq)]
pub struct FitRow {
    /// Population index.
    pub population: usize,
    /// Realisation index, `"mean"` or `"pooled"`.
    pub realisation: String,
    /// Load index.
    pub load: usize,
    /// Index into `sweep.friction`.
    pub friction_index: usize,
    /// Ensemble index.
    pub ensemble: usize,
    /// Load factor λ.
    pub lambda: f64,
    /// Points (realisations for `mean`).
    pub points: usize,
    /// The coefficient c (mean over realisations for `mean`).
    pub c: f64,
    /// Sample standard deviation of c over realisations (`mean` only).
    pub c_std: Option<f64>,
    /// RMS residual (not for `mean`).
    pub rms: Option<f64>,
}

impl FitRow {
    /// The row's key: everything but the fitted values.
    pub fn key(&self) -> (usize, &str, usize, usize, usize, u64) {
        (
            self.population,
            &self.realisation,
            self.load,
            self.friction_index,
            self.ensemble,
            self.lambda.to_bits(),
        )
    }
}

/// One row of `spread.csv`: the realisations' ratios at one target I of a family.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadRow {
    /// Population index.
    pub population: usize,
    /// Load index.
    pub load: usize,
    /// Index into `sweep.friction`.
    pub friction_index: usize,
    /// Ensemble index.
    pub ensemble: usize,
    /// Load factor λ.
    pub lambda: f64,
    /// The target I.
    pub interaction_target: f64,
    /// The ratios W/W_uncoupled of the realisations at this target.
    pub ratios: Vec<f64>,
}

/// The rows of `fit.csv` and `spread.csv` (see [`interaction_fits`]).
pub fn fit_rows(plan: &Plan, records: &[PointRecord]) -> (Vec<FitRow>, Vec<SpreadRow>) {
    let curves = ratio_curves(plan, records);
    // Family: everything but the realisation.
    type Family = (usize, usize, usize, usize, u64);
    type Members = Vec<(usize, Vec<(f64, f64)>)>;
    let mut fam: BTreeMap<Family, Members> = BTreeMap::new();
    for ((p, r, l, f, e, lb), pts) in &curves {
        fam.entry((*p, *l, *f, *e, *lb))
            .or_default()
            .push((*r, pts.clone()));
    }
    let mut fits = Vec::new();
    let mut spreads = Vec::new();
    for ((p, l, f, e, lb), members) in &fam {
        let lambda = f64::from_bits(*lb);
        let row = |realisation: String, points: usize, c: f64, c_std: Option<f64>, rms: Option<f64>| FitRow {
            population: *p,
            realisation,
            load: *l,
            friction_index: *f,
            ensemble: *e,
            lambda,
            points,
            c,
            c_std,
            rms,
        };
        let mut cs = Vec::new();
        let mut pooled = Vec::new();
        for (r, pts) in members {
            if let Some((c, rms)) = fit_i2(pts) {
                cs.push(c);
                fits.push(row(r.to_string(), pts.len(), c, None, Some(rms)));
            }
            pooled.extend(pts.iter().copied());
        }
        if let Some((m, sd)) = mean_std(&cs) {
            fits.push(row("mean".into(), cs.len(), m, Some(sd), None));
        }
        if let Some((c, rms)) = fit_i2(&pooled) {
            fits.push(row("pooled".into(), pooled.len(), c, None, Some(rms)));
        }
        // Spread at each target I (the realisations' ratios at that target).
        for (ii, t) in plan.config.sweep.interaction.iter().enumerate() {
            let ratios: Vec<f64> = records
                .iter()
                .filter_map(|rec| {
                    let g = &plan.groups[rec.group];
                    let real = plan.realisation_of(g);
                    (real.population == *p
                        && g.load == *l
                        && g.friction_index == *f
                        && rec.ensemble == *e
                        && rec.lambda.to_bits() == *lb
                        && real.interaction_index == Some(ii))
                    .then(|| ratio(representative_w(rec), rec, &PointSummary::of(plan, rec)))
                    .flatten()
                })
                .collect();
            spreads.push(SpreadRow {
                population: *p,
                load: *l,
                friction_index: *f,
                ensemble: *e,
                lambda,
                interaction_target: *t,
                ratios,
            });
        }
    }
    (fits, spreads)
}

/// `fit.csv` and `spread.csv` when the study has several target I: the fit
/// `W/W_u − 1 = c I²` per realisation, its mean and spread, the pooled fit, and the
/// spread of the ratio at each I (Fig. 5).
pub fn interaction_fits(plan: &Plan, records: &[PointRecord]) -> Option<(String, String)> {
    if plan.config.sweep.interaction.len() < 2 {
        return None;
    }
    let (fits, spreads) = fit_rows(plan, records);
    let header = [
        "population",
        "realisation",
        "load",
        "friction",
        "ensemble",
        "lambda",
        "points",
        "c",
        "c_std",
        "rms",
    ];
    let fr = |f: usize| num(plan.config.sweep.friction[f]);
    let fit_rows: Vec<Vec<String>> = fits
        .iter()
        .map(|r| {
            vec![
                r.population.to_string(),
                r.realisation.clone(),
                r.load.to_string(),
                fr(r.friction_index),
                r.ensemble.to_string(),
                num(r.lambda),
                r.points.to_string(),
                num(r.c),
                opt(r.c_std),
                opt(r.rms),
            ]
        })
        .collect();
    let spread_header = [
        "population",
        "load",
        "friction",
        "ensemble",
        "lambda",
        "interaction_target",
        "realisations",
        "ratio_mean",
        "ratio_std",
        "ratio_min",
        "ratio_max",
    ];
    let spread_rows: Vec<Vec<String>> = spreads
        .iter()
        .map(|r| {
            let (m, sd) = mean_std(&r.ratios).unwrap_or((f64::NAN, f64::NAN));
            vec![
                r.population.to_string(),
                r.load.to_string(),
                fr(r.friction_index),
                r.ensemble.to_string(),
                num(r.lambda),
                num(r.interaction_target),
                r.ratios.len().to_string(),
                num(m),
                num(sd),
                opt(r.ratios.iter().copied().reduce(f64::min)),
                opt(r.ratios.iter().copied().reduce(f64::max)),
            ]
        })
        .collect();
    Some((
        csv_text(&header, &fit_rows),
        csv_text(&spread_header, &spread_rows),
    ))
}
