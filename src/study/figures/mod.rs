//! The study's figures (PNG + SVG through [`crate::plot`]) and the tables behind the
//! traced-cycle figures (loops, crack states, per-crack dissipation).
//!
//! | kind | file | content |
//! |---|---|---|
//! | `w_lambda` | `w_lambda` | W* against λ: △ min and ○ max over the starts with the band between, the uncoupled Eq. (44) curve, λ1, λ2 (Fig. 3a) |
//! | `zoom` | `w_lambda_zoom` | the same on `[λ1, λ2]` widened by the refine margin (Fig. 3c) |
//! | `beta` | `beta_lambda` | β min/max against λ, and the uncoupled fraction of active cracks (Fig. 3b) |
//! | `ratio_lambda` | `ratio_lambda` | W/W_uncoupled against λ per realisation; (b) against log₁₀ λ (Fig. 6); with `compare_models` both models and (c) the first-order error (`ratios.rs`) |
//! | `ratio_interaction` | `ratio_interaction` | W/W_uncoupled against I per realisation with `1 + c I²`; (b) its spread (Fig. 5); with `compare_models` (a) first-order, (b) converged, (c) spread of both, (d) the first-order error (`ratios.rs`) |
//! | `crack_map` | `crack_map_p<k>` | the cracks of realisation 0 (Figs. 2, 4) |
//! | `state_maps` | `crack_states_<k>` | crack states (stick, slip±, open) at chosen λ, g, leg |
//! | `dissipation_map` | `crack_dissipation` | each crack's W per cycle |
//! | `loops` | `loop_lambda_<λ>` | (a) F₁·x against λg (area W), (b) S₁:Δε (the cracks' strain ε_c) against λ g p₀ (area W/A) |
//!
//! Figures draw from the plan and the records only, never running a solver: the λ
//! curves from the point records, the traced-cycle figures from the trace records of
//! [`super::trace`] (the first system of the study — population 0, realisation 0, first
//! target I, load 0, first f — from the zero start). A figure that cannot be drawn is
//! reported as a note; the tables are complete regardless. A file that cannot be
//! written is an error ([`Drawn::write_failures`]).

use super::config::{FigureKind, ModelName};
use super::plan::{Group, Plan};
use super::point::PointRecord;
use super::summary::{PointSummary, curve_label, distinct_labels, empirical_bounds, lambda_series};
use super::trace::TraceRecord;
use crate::plot::PlotError;
use crate::plot::{
    Band, CrackColour, Figure, LegendPos, Marker, OKABE_ITO, Series, Style, VLine, crack_map, save_panels,
};
use std::path::{Path, PathBuf};

mod maps;
mod ratios;

/// Most curves drawn in one figure (the palette has 8 colours; more would not read).
const MAX_CURVES: usize = 8;

/// W* axis label.
const W_STAR: &str = "W* = Wμ / ((κ+1) p₀² ā²)";

/// What [`draw`] did.
#[derive(Debug, Clone, Default)]
pub struct Drawn {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Figures that could not be drawn, and why.
    pub notes: Vec<String>,
    /// Files that could not be written (each also a note): the study fails on these.
    pub write_failures: Vec<String>,
}

/// Draw every configured figure into `out` from the point records and the trace
/// records (by index, [`super::trace`]).
/// `compared`: with `compare_models`, the other model and its view of the records
/// ([`super::compare::ModelViews`]), drawn beside the study's own by the ratio figures.
pub fn draw(
    plan: &Plan,
    records: &[PointRecord],
    compared: Option<(ModelName, &[PointRecord])>,
    traces: &[TraceRecord],
    out: &Path,
) -> Drawn {
    let mut d = Drawer {
        plan,
        records,
        compared,
        traces,
        out,
        files: Vec::new(),
        notes: Vec::new(),
        write_failures: Vec::new(),
        panels: Vec::new(),
    };
    for kind in plan.config.figures() {
        let r = match kind {
            FigureKind::WLambda => d.w_lambda(false),
            FigureKind::Zoom => d.w_lambda(true),
            FigureKind::Beta => d.beta(),
            FigureKind::RatioLambda => d.ratio_lambda(),
            FigureKind::RatioInteraction => d.ratio_interaction(),
            FigureKind::CrackMap => d.crack_maps(),
            FigureKind::StateMaps => d.state_maps(),
            FigureKind::DissipationMap => d.dissipation_map(),
            FigureKind::Loops => d.loops(),
        };
        if let Err(e) = r {
            d.notes.push(format!("{}: {e}", kind.stem()));
        }
    }
    let wanted = &plan.config.output.panels;
    if !wanted.is_empty() {
        let figs: Vec<Figure> = wanted
            .iter()
            .filter_map(|k| d.panels.iter().find(|(kk, _)| kk == k).map(|(_, f)| f.clone()))
            .collect();
        if figs.len() == wanted.len() {
            let stem = out.join(&plan.config.name);
            // Stacked in one column (as the paper's Fig. 3) up to three panels, else two columns.
            let cols = if figs.len() <= 3 { 1 } else { 2 };
            match save_panels(&figs, cols, &stem) {
                Ok(()) => d.push_files(&stem),
                Err(e) => {
                    let e = d.plot_error(e);
                    d.notes.push(format!("panels: {e}"));
                }
            }
        } else {
            d.notes
                .push("panels: some panel figures could not be drawn".into());
        }
    }
    Drawn {
        files: d.files,
        notes: d.notes,
        write_failures: d.write_failures,
    }
}

struct Drawer<'a> {
    plan: &'a Plan,
    records: &'a [PointRecord],
    /// The other model's view of the records (`compare_models`).
    compared: Option<(ModelName, &'a [PointRecord])>,
    traces: &'a [TraceRecord],
    out: &'a Path,
    files: Vec<PathBuf>,
    notes: Vec<String>,
    write_failures: Vec<String>,
    /// Single figures available for the composite.
    panels: Vec<(FigureKind, Figure)>,
}

/// Per (group, ensemble): λ, W* min, W* max, W* uncoupled, β min, β max.
struct Curve {
    label: String,
    group: usize,
    ensemble: usize,
    lambda: Vec<f64>,
    w_min: Vec<f64>,
    w_max: Vec<f64>,
    w_unc: Vec<f64>,
    beta_unc: Vec<f64>,
    beta_min: Vec<f64>,
    beta_max: Vec<f64>,
    starts: usize,
    summaries: Vec<PointSummary>,
}

impl Curve {
    /// The empirical λ1, λ2 of the curve's points ([`empirical_bounds`] over `(λ, summary)`).
    fn empirical_bounds(&self) -> super::summary::EmpiricalBounds {
        let grid: Vec<(f64, PointSummary)> = self
            .lambda
            .iter()
            .copied()
            .zip(self.summaries.iter().cloned())
            .collect();
        empirical_bounds(&grid)
    }
}

fn nan(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

impl<'a> Drawer<'a> {
    fn push_files(&mut self, stem: &Path) {
        self.files.push(stem.with_extension("png"));
        self.files.push(stem.with_extension("svg"));
    }

    /// The text of a plot error; a failed write is also kept as a write failure.
    fn plot_error(&mut self, e: PlotError) -> String {
        let text = e.to_string();
        if matches!(e, PlotError::Io { .. }) {
            self.write_failures.push(text.clone());
        }
        text
    }

    fn save(&mut self, fig: &Figure, name: &str) -> Result<(), String> {
        let stem = self.out.join(name);
        fig.save(&stem).map_err(|e| self.plot_error(e))?;
        self.push_files(&stem);
        Ok(())
    }

    fn save_stack(&mut self, figs: &[Figure], cols: usize, name: &str) -> Result<(), String> {
        let stem = self.out.join(name);
        save_panels(figs, cols, &stem).map_err(|e| self.plot_error(e))?;
        self.push_files(&stem);
        Ok(())
    }

    fn save_map(
        &mut self,
        set: &crate::geometry::CrackSet,
        colour: CrackColour,
        title: &str,
        name: &str,
    ) -> Result<(), String> {
        let stem = self.out.join(name);
        crack_map(set.cracks(), colour, title, &stem).map_err(|e| self.plot_error(e))?;
        self.push_files(&stem);
        Ok(())
    }

    fn write_csv(&mut self, name: &str, text: &str) -> Result<(), String> {
        let p = self.out.join(name);
        if let Err(e) = std::fs::write(&p, text) {
            let text = format!("{}: {e}", p.display());
            self.write_failures.push(text.clone());
            return Err(text);
        }
        self.files.push(p);
        Ok(())
    }

    /// The trace record at λ (the steady cycle of the first system), or why there is none.
    fn traced(&self, lambda: f64) -> Result<&'a TraceRecord, String> {
        let t = self
            .plan
            .traces
            .iter()
            .find(|t| t.lambda.to_bits() == lambda.to_bits())
            .ok_or_else(|| format!("λ = {lambda}: no traced cycle in the plan"))?;
        let traces = self.traces;
        let rec = traces
            .iter()
            .find(|r| r.index == t.index)
            .ok_or_else(|| format!("λ = {lambda}: traced cycle missing from the results"))?;
        match &rec.error {
            Some(e) => Err(e.clone()),
            None => Ok(rec),
        }
    }

    fn proportional(&self, g: &Group) -> bool {
        self.plan.config.load[g.load].s1.is_some()
    }

    /// The λ curves of the study (at most MAX_CURVES), labelled by what differs between
    /// them; the shared description is [`Self::shared`].
    fn curves(&self) -> Vec<Curve> {
        let mut out = self.collect_curves();
        let keys: Vec<(usize, usize)> = out.iter().map(|c| (c.group, c.ensemble)).collect();
        let (labels, _) = distinct_labels(self.plan, &keys);
        for (c, l) in out.iter_mut().zip(labels) {
            c.label = l;
        }
        out
    }

    /// What the curves of [`Self::curves`] have in common (for titles).
    fn shared(&self, curves: &[Curve]) -> String {
        let keys: Vec<(usize, usize)> = curves.iter().map(|c| (c.group, c.ensemble)).collect();
        distinct_labels(self.plan, &keys).1
    }

    fn collect_curves(&self) -> Vec<Curve> {
        let plan = self.plan;
        let mut out = Vec::new();
        for (gi, g) in plan.groups.iter().enumerate() {
            for e in 0..plan.config.initial.len() {
                if out.len() >= MAX_CURVES {
                    return out;
                }
                let series = lambda_series(plan, self.records, gi, e);
                if series.len() < 2 {
                    continue;
                }
                let real = plan.realisation_of(g);
                let abar = real.cracks.as_ref().map_or(f64::NAN, |s| s.mean_a());
                let p0 = plan.config.load[g.load].p0;
                let ws = |w: Option<f64>| nan(w.map(|w| plan.material.w_star(w, p0, abar)));
                let label = curve_label(plan, g, e);
                let ensemble = e;
                out.push(Curve {
                    label,
                    ensemble,
                    group: gi,
                    lambda: series.iter().map(|(r, _)| r.lambda).collect(),
                    w_min: series.iter().map(|(_, s)| ws(s.w_min)).collect(),
                    w_max: series.iter().map(|(_, s)| ws(s.w_max)).collect(),
                    w_unc: series.iter().map(|(r, _)| ws(r.w_uncoupled)).collect(),
                    beta_unc: series.iter().map(|(r, _)| nan(r.beta_uncoupled)).collect(),
                    beta_min: series.iter().map(|(_, s)| nan(s.beta_min)).collect(),
                    beta_max: series.iter().map(|(_, s)| nan(s.beta_max)).collect(),
                    starts: plan.config.initial[e].starts,
                    summaries: series.iter().map(|(_, s)| s.clone()).collect(),
                });
            }
        }
        out
    }

    /// λ1, λ2 markers of a curve: the shakedown bounds, else the grid estimates.
    fn bound_lines(&self, c: &Curve) -> Vec<VLine> {
        let g = &self.plan.groups[c.group];
        match (g.bounds.lambda1, g.bounds.lambda2) {
            (Some(l1), Some(l2)) => vec![
                VLine {
                    label: format!("λ₁ = {l1:.4}"),
                    x: l1,
                },
                VLine {
                    label: format!("λ₂ = {l2:.4}"),
                    x: l2,
                },
            ],
            _ => {
                let e = c.empirical_bounds();
                let mut v = Vec::new();
                if let Some(l) = e.lambda1 {
                    v.push(VLine {
                        label: format!("λ₁ ≥ {l:.3} (grid)"),
                        x: l,
                    });
                }
                if let Some(l) = e.lambda2 {
                    v.push(VLine {
                        label: format!("λ₂ ≤ {l:.3} (grid)"),
                        x: l,
                    });
                }
                v
            }
        }
    }

    /// "first 8 of 72 curves" / "6 curves".
    fn curves_caption(&self, shown: usize) -> String {
        let total = self.plan.groups.len() * self.plan.config.initial.len();
        if shown < total {
            format!("first {shown} of {total} curves")
        } else {
            format!("{shown} curves")
        }
    }

    fn title_of(&self, g: &Group) -> String {
        let plan = self.plan;
        let real = plan.realisation_of(g);
        let n = real.cracks.as_ref().map_or(0, |s| s.len());
        format!("N = {n}, I = {:.3}, f = {}", real.interaction, g.friction)
    }

    fn w_lambda(&mut self, zoom: bool) -> Result<(), String> {
        let curves = self.curves();
        let Some(first) = curves.first() else {
            return Err("needs at least two λ values".into());
        };
        let g0 = &self.plan.groups[first.group];
        let window = if zoom {
            let interval = match (g0.bounds.lambda1, g0.bounds.lambda2) {
                (Some(a), Some(b)) => Some((a, b)),
                _ => {
                    let e = first.empirical_bounds();
                    e.lambda1.zip(e.lambda2)
                }
            };
            let (a, b) = interval.ok_or("no shakedown range to zoom on")?;
            let margin = self.plan.config.sweep.lambda_refine.map_or(0.5, |r| r.margin);
            let m = margin * (b - a).max(0.02 * b);
            Some(((a - m).max(0.0), b + m))
        } else {
            None
        };
        let keep = |l: f64| window.is_none_or(|(a, b)| l >= a && l <= b);
        let mut fig = Figure::new(
            &if zoom {
                format!("Zoom on the shakedown range — {}", self.title_of(g0))
            } else {
                format!("Dissipation per cycle — {}", self.title_of(g0))
            },
            "load factor λ",
            W_STAR,
        );
        let many = curves.len() > 1;
        for (i, c) in curves.iter().enumerate() {
            let idx: Vec<usize> = (0..c.lambda.len()).filter(|&k| keep(c.lambda[k])).collect();
            let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
            let (x, lo, hi, unc) = (pick(&c.lambda), pick(&c.w_min), pick(&c.w_max), pick(&c.w_unc));
            let colour = curve_colour(i);
            fig.bands.push(Band {
                label: String::new(),
                x: x.clone(),
                lo: lo.clone(),
                hi: hi.clone(),
                colour: Some(colour),
            });
            let proportional = self.proportional(&self.plan.groups[c.group]);
            if many {
                // One legend entry per curve: the maximum as a line, the minimum as
                // triangles, the uncoupled curve dashed in the same colour.
                fig.series.push(
                    Series::line(&c.label, x.clone(), hi)
                        .with_style(Style::LinePoints(Marker::Circle))
                        .with_colour(colour),
                );
                fig.series
                    .push(Series::points("", x.clone(), lo, Marker::Triangle).with_colour(colour));
                if proportional {
                    fig.series.push(
                        Series::line("", x, unc)
                            .with_style(Style::Dashed)
                            .with_colour(colour),
                    );
                }
            } else {
                fig.series.push(
                    Series::points(
                        &format!("min over {} starts", c.starts),
                        x.clone(),
                        lo,
                        Marker::Triangle,
                    )
                    .with_colour(colour),
                );
                fig.series.push(
                    Series::points(
                        &format!("max over {} starts", c.starts),
                        x.clone(),
                        hi,
                        Marker::Circle,
                    )
                    .with_colour(colour),
                );
                if proportional {
                    fig.series
                        .push(Series::line("uncoupled, Eq. (44)", x, unc).with_colour((0, 0, 0)));
                }
            }
        }
        if many {
            // Key entries for the symbols shared by all curves (no data).
            fig.series
                .push(Series::line("○ max, △ min over starts", vec![], vec![]).with_colour((0, 0, 0)));
            fig.series.push(
                Series::line("uncoupled, Eq. (44)", vec![], vec![])
                    .with_style(Style::Dashed)
                    .with_colour((0, 0, 0)),
            );
            fig.legend = LegendPos::Outside;
            fig.size = (1300, 600);
            fig.title = format!(
                "{} — {}{}",
                if zoom {
                    "Zoom on the shakedown range"
                } else {
                    "Dissipation per cycle"
                },
                shared_prefix(&self.shared(&curves)),
                self.curves_caption(curves.len())
            );
        }
        if !many {
            fig.vlines = self.bound_lines(first);
        }
        if let Some((a, b)) = window {
            fig.x_range = Some((a, b));
            let ys: Vec<f64> = fig
                .series
                .iter()
                .flat_map(|s| s.y.iter().copied())
                .filter(|y| y.is_finite())
                .collect();
            let top = ys.iter().copied().fold(0.0, f64::max);
            fig.y_range = Some((0.0, if top > 0.0 { 1.08 * top } else { 1.0 }));
        }
        let (kind, name) = if zoom {
            (FigureKind::Zoom, "w_lambda_zoom")
        } else {
            (FigureKind::WLambda, "w_lambda")
        };
        self.save(&fig, name)?;
        self.panels.push((kind, fig));
        Ok(())
    }

    fn beta(&mut self) -> Result<(), String> {
        let curves = self.curves();
        let Some(first) = curves.first() else {
            return Err("needs at least two λ values".into());
        };
        let plan = self.plan;
        let g0 = &plan.groups[first.group];
        let mut fig = Figure::new(
            &format!("Fraction of active cracks — {}", self.title_of(g0)),
            "load factor λ",
            "β (fraction of cracks that slip or open)",
        );
        let many = curves.len() > 1;
        for (i, c) in curves.iter().enumerate() {
            let colour = curve_colour(i);
            if many {
                fig.series.push(
                    Series::line(&c.label, c.lambda.clone(), c.beta_max.clone())
                        .with_style(Style::LinePoints(Marker::Square))
                        .with_colour(colour),
                );
                continue;
            }
            fig.series.push(
                Series::points(
                    "β min over starts",
                    c.lambda.clone(),
                    c.beta_min.clone(),
                    Marker::Square,
                )
                .with_colour(colour),
            );
            if c.beta_max
                .iter()
                .zip(&c.beta_min)
                .any(|(a, b)| (a - b).abs() > 0.0)
            {
                fig.series.push(
                    Series::points(
                        "β max over starts",
                        c.lambda.clone(),
                        c.beta_max.clone(),
                        Marker::Cross,
                    )
                    .with_colour(colour),
                );
            }
        }
        if many {
            fig.legend = LegendPos::Outside;
            fig.size = (1300, 600);
            fig.title = format!(
                "Fraction of active cracks (max over starts) — {}{}",
                shared_prefix(&self.shared(&curves)),
                self.curves_caption(curves.len())
            );
        }
        // Uncoupled: fraction of cracks in an active branch of Eq. (44) (slip or opening).
        let load = &plan.config.load[g0.load];
        if let (false, Ok(_), Some(_)) = (many, &plan.realisation_of(g0).cracks, load.amplitude()) {
            fig.series.push(
                Series::line(
                    "uncoupled (Eq. 44 branches)",
                    first.lambda.clone(),
                    first.beta_unc.clone(),
                )
                .with_colour((0, 0, 0)),
            );
        }
        // Headroom above β = 1 for the λ₁, λ₂ labels, which are drawn at the top.
        fig.y_range = Some((0.0, 1.3));
        if !many {
            fig.vlines = self.bound_lines(first);
            fig.legend = LegendPos::LowerRight;
        }
        self.save(&fig, "beta_lambda")?;
        self.panels.push((FigureKind::Beta, fig));
        Ok(())
    }

    /// Save `main` above `companion` as `<name>.png/.svg` and keep `main` for the
    /// summary panels.
    fn save_with_companion(
        &mut self,
        name: &str,
        kind: FigureKind,
        main: Figure,
        companion: Figure,
    ) -> Result<(), String> {
        self.save_stack(&[main.clone(), companion], 1, name)?;
        self.panels.push((kind, main));
        Ok(())
    }
}

/// A y range around the finite data of a figure's series (10 % margins, span ≥ `min_span`):
/// ratios near 1 would otherwise be squashed by the automatic range, which includes 0.
fn fit_y(fig: &mut Figure, min_span: f64) {
    let ys: Vec<f64> = fig
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|y| y.is_finite())
        .collect();
    let (lo, hi) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if lo.is_finite() && hi.is_finite() {
        let mid = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo).max(min_span) * 1.2;
        fig.y_range = Some((mid - half, mid + half));
    }
}

/// Colour of curve `i`: the Okabe–Ito palette without its black, which marks the
/// reference curves (uncoupled, fits).
fn curve_colour(i: usize) -> crate::plot::Rgb {
    const ORDER: [usize; 7] = [0, 1, 2, 3, 4, 5, 7];
    OKABE_ITO[ORDER[i % ORDER.len()]]
}

/// `"shared; "` or nothing.
fn shared_prefix(shared: &str) -> String {
    if shared.is_empty() {
        String::new()
    } else {
        format!("{shared}; ")
    }
}

fn nlen(plan: &Plan, g: &Group) -> usize {
    plan.realisation_of(g).cracks.as_ref().map_or(0, |s| s.len())
}
