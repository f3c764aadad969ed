//! The ratio figures: W/W_uncoupled against λ (Fig. 6) and against I with the I² fit
//! (Fig. 5), from the point records of the study's model and, with `compare_models`, of
//! the other model (its view, [`crate::study::compare::ModelViews`]).
//!
//! With both models the figures put them side by side: against I, (a) the first-order
//! curves and fit, (b) the converged (higher-order) ones on the same y range, each panel
//! with the other model's fit for reference, (c) the spread over realisations of both,
//! (d) the first-order model's relative error `(W_fo − W_ga)/|W_ga|` per realisation;
//! against λ, (a) λ ≤ `ratio_lambda_max` and (b) log₁₀ λ with first-order curves solid
//! (●) and converged ones dashed (■) in the realisation's colour, (c) the relative error.

use super::{Drawer, MAX_CURVES, curve_colour, fit_y, nlen};
use crate::models::relative_difference;
use crate::plot::{Figure, LegendPos, Marker, Rgb, Series, Style};
use crate::study::config::{FigureKind, ModelName};
use crate::study::plan::Plan;
use crate::study::point::PointRecord;
use crate::study::summary::{PointSummary, fit_i2, group_label, lambda_series, mean_std, ratio};
use crate::study::tables::{CurveKey, num, ratio_curves, representative_w};

/// Grey of the other model's reference lines.
const GREY: Rgb = (130, 130, 130);

/// Display name of a model in legends and titles.
fn model_title(m: ModelName) -> &'static str {
    match m {
        ModelName::FirstOrder => "first-order",
        ModelName::Galerkin => "converged (galerkin)",
    }
}

/// A family of the ratio-against-I curves: (population, load, friction index, ensemble,
/// λ bits) — a [`CurveKey`] without the realisation.
type Family = (usize, usize, usize, usize, u64);

fn family_of(k: &CurveKey) -> Family {
    (k.0, k.2, k.3, k.4, k.5)
}

/// One model's data of the ratio-against-I figure.
struct InteractionData {
    model: ModelName,
    /// `(realisation, [(I, ratio)])`, sorted by realisation.
    members: Vec<(usize, Vec<(f64, f64)>)>,
    /// The fitted c of each realisation ([`fit_i2`]).
    cs: Vec<f64>,
    /// Mean I and the standard deviation of the ratio over realisations at each target.
    spread: (Vec<f64>, Vec<f64>),
}

impl InteractionData {
    fn of(plan: &Plan, records: &[PointRecord], fam: Family, model: ModelName) -> Self {
        let members: Vec<(usize, Vec<(f64, f64)>)> = ratio_curves(plan, records)
            .into_iter()
            .filter(|(k, _)| family_of(k) == fam)
            .map(|(k, v)| (k.1, v))
            .collect();
        let cs = members
            .iter()
            .filter_map(|(_, p)| fit_i2(p).map(|f| f.0))
            .collect();
        let mut sx = Vec::new();
        let mut sy = Vec::new();
        for ii in 0..plan.config.sweep.interaction.len() {
            let vals: Vec<(f64, f64)> = records
                .iter()
                .filter_map(|rec| {
                    let g = &plan.groups[rec.group];
                    let real = plan.realisation_of(g);
                    (real.interaction_index == Some(ii)
                        && (
                            real.population,
                            g.load,
                            g.friction_index,
                            rec.ensemble,
                            rec.lambda.to_bits(),
                        ) == fam)
                        .then(|| {
                            ratio(representative_w(rec), rec, &PointSummary::of(plan, rec))
                                .map(|q| (real.interaction, q))
                        })
                        .flatten()
                })
                .collect();
            if vals.len() >= 2 {
                let (_, s) = mean_std(&vals.iter().map(|v| v.1).collect::<Vec<_>>()).expect("non-empty");
                sx.push(vals.iter().map(|v| v.0).sum::<f64>() / vals.len() as f64);
                sy.push(s);
            }
        }
        InteractionData {
            model,
            members,
            cs,
            spread: (sx, sy),
        }
    }

    fn imax(&self) -> f64 {
        self.members
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.0))
            .fold(0.0, f64::max)
    }

    /// The fit line `1 + c̄ I²` on `[0, imax]` with `c̄ ± sd` in the label.
    fn fit_line(&self, imax: f64, colour: Rgb, prefix: &str) -> Option<Series> {
        let (m, sd) = mean_std(&self.cs)?;
        let xs: Vec<f64> = (0..=50).map(|k| imax * k as f64 / 50.0).collect();
        Some(
            Series::line(
                &format!("{prefix}1 + c I², c = {m:.3} ± {sd:.3}"),
                xs.clone(),
                xs.iter().map(|i| 1.0 + m * i * i).collect(),
            )
            .with_style(Style::Dashed)
            .with_colour(colour),
        )
    }

    /// The realisations' curves, their fit and (if given) another model's fit in grey.
    fn panel(&self, title: &str, imax: f64, reference: Option<&InteractionData>) -> Figure {
        let mut fig = Figure::new(title, "interaction coefficient I (Eq. 42)", "W / W_uncoupled");
        for (i, (r, pts)) in self.members.iter().enumerate() {
            let label = if i < MAX_CURVES {
                format!("realisation {r}")
            } else {
                String::new()
            };
            fig.series.push(
                Series::line(
                    &label,
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
                .with_style(Style::LinePoints(Marker::Circle))
                .with_colour(curve_colour(i)),
            );
        }
        let prefix = |d: &InteractionData| {
            if reference.is_some() {
                format!("{}: ", model_title(d.model))
            } else {
                String::new()
            }
        };
        if let Some(s) = self.fit_line(imax, (0, 0, 0), &prefix(self)) {
            fig.series.push(s);
        }
        if let Some(s) = reference.and_then(|o| o.fit_line(imax, GREY, &prefix(o))) {
            fig.series.push(s);
        }
        fig.legend = LegendPos::Outside;
        fig.size = (1100, 600);
        fig
    }

    /// The spread series: std over realisations, and sd(c) I² (dashed) which it should
    /// follow if every realisation is quadratic in I.
    fn spread_series(&self, imax: f64, colour: Rgb, prefix: &str) -> Vec<Series> {
        let mut out = vec![
            Series::line(
                &format!("{prefix}std. dev. over realisations"),
                self.spread.0.clone(),
                self.spread.1.clone(),
            )
            .with_style(Style::LinePoints(Marker::Square))
            .with_colour(colour),
        ];
        if let Some((_, sd)) = mean_std(&self.cs) {
            let xs: Vec<f64> = (0..=50).map(|k| imax * k as f64 / 50.0).collect();
            out.push(
                Series::line(
                    &format!("{prefix}std. dev. of c × I²"),
                    xs.clone(),
                    xs.iter().map(|i| sd * i * i).collect(),
                )
                .with_style(Style::Dashed)
                .with_colour(colour),
            );
        }
        out
    }
}

/// Per realisation (by position in `a`), the relative difference of `a`'s and `b`'s
/// values at the same abscissa (bit for bit): `(x, (a − b)/|b|)` in per cent.
fn error_curve(a: &[(f64, f64)], b: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>) {
    a.iter()
        .filter_map(|(x, ya)| {
            let yb = b.iter().find(|(xb, _)| xb.to_bits() == x.to_bits())?.1;
            relative_difference(Some(*ya), Some(yb)).map(|d| (*x, 100.0 * d))
        })
        .unzip()
}

/// Label of the first-order error axis.
const ERROR_AXIS: &str = "first-order error (W_fo − W_ga)/|W_ga|, %";

impl Drawer<'_> {
    /// The (first-order, galerkin) pair of one model's data and the other's.
    fn ordered<T>(own: (ModelName, T), other: T) -> (T, T) {
        match own.0 {
            ModelName::FirstOrder => (own.1, other),
            ModelName::Galerkin => (other, own.1),
        }
    }

    /// Ratio curves against I, fit `1 + c I²` and spread (Fig. 5); both models side by
    /// side with `compare_models` (module doc).
    pub(super) fn ratio_interaction(&mut self) -> Result<(), String> {
        let plan = self.plan;
        if plan.config.sweep.interaction.len() < 2 {
            return Err("needs at least two target I".into());
        }
        // The first family (population, load, friction, ensemble, λ) only.
        let Some(fam) = ratio_curves(plan, self.records).keys().next().map(family_of) else {
            return Err("no ratio values (uncoupled W zero everywhere?)".into());
        };
        let lambda = f64::from_bits(fam.4);
        let f = plan.config.sweep.friction[fam.2];
        let title = format!("W / W_uncoupled against I — λ = {}, f = {f}", num(lambda));
        let own = InteractionData::of(plan, self.records, fam, plan.config.model);
        let Some((m, recs)) = self.compared else {
            let imax = own.imax();
            let mut fig = own.panel(&title, imax, None);
            fit_y(&mut fig, 0.01);
            let mut spread = spread_figure(own.members.len(), lambda);
            spread.series = own.spread_series(imax, (0, 0, 0), "");
            return self.save_with_companion("ratio_interaction", FigureKind::RatioInteraction, fig, spread);
        };
        let other = InteractionData::of(plan, recs, fam, m);
        let imax = own.imax().max(other.imax());
        let (fo, ga) = Self::ordered((plan.config.model, &own), &other);
        let mut a = fo.panel(&format!("first-order model: {title}"), imax, Some(ga));
        let mut b = ga.panel(&format!("converged model: {title}"), imax, Some(fo));
        fit_y(&mut a, 0.01);
        fit_y(&mut b, 0.01);
        let (lo, hi) = (
            a.y_range.unwrap().0.min(b.y_range.unwrap().0),
            a.y_range.unwrap().1.max(b.y_range.unwrap().1),
        );
        a.y_range = Some((lo, hi));
        b.y_range = Some((lo, hi));
        let mut spread = spread_figure(own.members.len(), lambda);
        spread.series = fo.spread_series(imax, (0, 0, 0), "first-order: ");
        spread
            .series
            .extend(ga.spread_series(imax, OKABE_VERMILLION, "converged: "));
        let mut err = Figure::new(
            &format!("first-order error against I — λ = {}", num(lambda)),
            "interaction coefficient I (Eq. 42)",
            ERROR_AXIS,
        );
        for (i, (r, pts)) in fo.members.iter().enumerate() {
            let Some((_, gpts)) = ga.members.iter().find(|(rg, _)| rg == r) else {
                continue;
            };
            let (x, y) = error_curve(pts, gpts);
            let label = if i < MAX_CURVES {
                format!("realisation {r}")
            } else {
                String::new()
            };
            err.series.push(
                Series::line(&label, x, y)
                    .with_style(Style::LinePoints(Marker::Circle))
                    .with_colour(curve_colour(i)),
            );
        }
        for fig in [&mut spread, &mut err] {
            fig.legend = LegendPos::Outside;
            fig.size = (1100, 600);
        }
        self.save_stack(&[a.clone(), b, spread, err], 2, "ratio_interaction")?;
        self.panels.push((FigureKind::RatioInteraction, a));
        Ok(())
    }

    /// Ratio curves against λ: one per (realisation, …) group, first ensemble (Fig. 6);
    /// with `compare_models` both models' curves and the first-order error (module doc).
    pub(super) fn ratio_lambda(&mut self) -> Result<(), String> {
        let plan = self.plan;
        let own = lambda_curves(plan, self.records);
        if own.is_empty() {
            return Err("no curve with two or more λ values with non-zero uncoupled W".into());
        }
        let other = self.compared.map(|(_, recs)| lambda_curves(plan, recs));
        let g0 = &plan.groups[0];
        let r0 = plan.realisation_of(g0);
        let title = if plan.config.sweep.interaction.len() == 1 {
            format!(
                "W / W_uncoupled against λ — N = {}, I = {:.3}, f = {}",
                nlen(plan, g0),
                r0.interaction,
                g0.friction
            )
        } else {
            format!(
                "W / W_uncoupled against λ — N = {}, f = {}",
                nlen(plan, g0),
                g0.friction
            )
        };
        let lmax = plan.config.output.ratio_lambda_max;
        let mut lin = Figure::new(&title, "load factor λ", "W / W_uncoupled");
        let mut log = Figure::new(&title, "log₁₀ λ", "W / W_uncoupled");
        let (fo, ga) = match &other {
            None => (&own, None),
            Some(o) => {
                let (fo, ga) = Self::ordered((plan.config.model, &own), o);
                (fo, Some(ga))
            }
        };
        let curve_sets: Vec<(&Vec<LambdaCurve>, bool)> = std::iter::once((fo, false))
            .chain(ga.map(|g| (g, true)))
            .collect();
        for (curves, converged) in curve_sets {
            for c in curves {
                let colour = curve_colour(c.slot);
                let label = if converged { "" } else { c.label.as_str() };
                let (xl, yl): (Vec<f64>, Vec<f64>) = c
                    .points
                    .iter()
                    .filter(|(l, _)| lmax.is_none_or(|m| *l <= m))
                    .copied()
                    .unzip();
                let xlog: Vec<f64> = c.points.iter().map(|p| p.0.log10()).collect();
                let y: Vec<f64> = c.points.iter().map(|p| p.1).collect();
                for (fig, x, y) in [(&mut lin, xl, yl), (&mut log, xlog, y)] {
                    if converged {
                        fig.series.push(
                            Series::line("", x.clone(), y.clone())
                                .with_style(Style::Dashed)
                                .with_colour(colour),
                        );
                        fig.series
                            .push(Series::points("", x, y, Marker::Square).with_colour(colour));
                    } else {
                        fig.series.push(
                            Series::line(label, x, y)
                                .with_style(Style::LinePoints(Marker::Circle))
                                .with_colour(colour),
                        );
                    }
                }
            }
        }
        for f in [&mut lin, &mut log] {
            let xs: Vec<f64> = f.series.iter().flat_map(|s| s.x.iter().copied()).collect();
            let (a, b) = (
                xs.iter().copied().fold(f64::INFINITY, f64::min),
                xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            f.series.push(
                Series::line("uncoupled (ratio 1)", vec![a, b], vec![1.0, 1.0])
                    .with_style(Style::Dashed)
                    .with_colour((0, 0, 0)),
            );
            if ga.is_some() {
                f.series.push(
                    Series::line("● solid: first-order", vec![], vec![])
                        .with_style(Style::LinePoints(Marker::Circle))
                        .with_colour((0, 0, 0)),
                );
                f.series.push(
                    Series::line("■ dashed: converged (galerkin)", vec![], vec![])
                        .with_style(Style::Dashed)
                        .with_colour((0, 0, 0)),
                );
            }
            f.legend = LegendPos::Outside;
            f.size = (1100, 600);
            fit_y(f, 0.01);
        }
        lin.title = format!("{title} (λ ≤ {})", lmax.map_or("all".into(), num));
        let Some(ga) = ga else {
            return self.save_with_companion("ratio_lambda", FigureKind::RatioLambda, lin, log);
        };
        let mut err = Figure::new("first-order error against λ", "log₁₀ λ", ERROR_AXIS);
        for c in fo {
            let Some(cg) = ga.iter().find(|g| g.group == c.group) else {
                continue;
            };
            let (x, y) = error_curve(&c.points, &cg.points);
            err.series.push(
                Series::line(&c.label, x.iter().map(|l| l.log10()).collect(), y)
                    .with_style(Style::LinePoints(Marker::Circle))
                    .with_colour(curve_colour(c.slot)),
            );
        }
        err.legend = LegendPos::Outside;
        err.size = (1100, 600);
        self.save_stack(&[lin.clone(), log, err], 1, "ratio_lambda")?;
        self.panels.push((FigureKind::RatioLambda, lin));
        Ok(())
    }
}

/// The spread figure's frame (series added by the caller).
fn spread_figure(realisations: usize, lambda: f64) -> Figure {
    let mut f = Figure::new(
        &format!("Spread over {realisations} realisations — λ = {}", num(lambda)),
        "interaction coefficient I (Eq. 42)",
        "std. dev. of W / W_uncoupled",
    );
    f.legend = LegendPos::Outside;
    f.size = (1100, 600);
    f
}

/// Vermillion of the Okabe–Ito palette: the converged model's spread.
const OKABE_VERMILLION: Rgb = crate::plot::OKABE_ITO[1];

/// One realisation's ratio against λ.
struct LambdaCurve {
    group: usize,
    /// Colour slot: the group index, so a realisation has one colour in both models.
    slot: usize,
    label: String,
    /// `(λ, W/W_uncoupled)`, sorted by λ.
    points: Vec<(f64, f64)>,
}

/// The ratio curves against λ of the first ensemble of every group with two or more
/// ratios (at most [`MAX_CURVES`]).
fn lambda_curves(plan: &Plan, records: &[PointRecord]) -> Vec<LambdaCurve> {
    let mut out = Vec::new();
    for (gi, g) in plan.groups.iter().enumerate() {
        let series = lambda_series(plan, records, gi, 0);
        let points: Vec<(f64, f64)> = series
            .iter()
            .filter_map(|(r, s)| ratio(representative_w(r), r, s).map(|q| (r.lambda, q)))
            .collect();
        if points.len() >= 2 && out.len() < MAX_CURVES {
            out.push(LambdaCurve {
                group: gi,
                slot: gi,
                label: group_label(plan, g),
                points,
            });
        }
    }
    out
}
