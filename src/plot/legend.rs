//! Legends: the entries of a figure (one per labelled series or band), their geometry,
//! the cost of a candidate position (how much data it would hide) and the drawing of the
//! box with its swatches and labels.

use plotters::prelude::DrawingBackend;

use super::canvas::{Align, Canvas, DrawResult, Pt, Rect};
use super::clip::lerp;
use super::colour::{OKABE_ITO, Rgb};
use super::figure::{Band, Figure, LegendPos, Marker, Series, Style};
use super::font::{CAP, text_width};
use super::layout::{Geometry, Map, Sizes};

/// The sample drawn left of a legend label.
#[derive(Clone, Copy)]
pub(super) enum Swatch {
    Line {
        rgb: Rgb,
        dashed: bool,
        marker: Option<Marker>,
    },
    Points {
        rgb: Rgb,
        marker: Marker,
    },
    Patch {
        rgb: Rgb,
    },
}

/// One legend row.
pub(super) struct Entry {
    pub(super) label: String,
    pub(super) swatch: Swatch,
}

/// Opacity of band fills.
pub(super) const BAND_ALPHA: f64 = 0.25;

/// Colour of series `i`: its own, else the Okabe–Ito colour of its index.
pub(super) fn series_colour(s: &Series, i: usize) -> Rgb {
    s.colour.unwrap_or(OKABE_ITO[i % OKABE_ITO.len()])
}

/// Colour of band `i`: its own, else the Okabe–Ito colour of its index.
pub(super) fn band_colour(b: &Band, i: usize) -> Rgb {
    b.colour.unwrap_or(OKABE_ITO[i % OKABE_ITO.len()])
}

/// Legend rows: labelled series in order, then labelled bands.
pub(super) fn legend_entries(fig: &Figure) -> Vec<Entry> {
    let mut v = Vec::new();
    for (i, s) in fig.series.iter().enumerate() {
        if s.label.is_empty() {
            continue;
        }
        let rgb = series_colour(s, i);
        let swatch = match s.style {
            Style::Line => Swatch::Line {
                rgb,
                dashed: false,
                marker: None,
            },
            Style::Dashed => Swatch::Line {
                rgb,
                dashed: true,
                marker: None,
            },
            Style::Points(m) => Swatch::Points { rgb, marker: m },
            Style::LinePoints(m) => Swatch::Line {
                rgb,
                dashed: false,
                marker: Some(m),
            },
        };
        v.push(Entry {
            label: s.label.clone(),
            swatch,
        });
    }
    for (i, b) in fig.bands.iter().enumerate() {
        if !b.label.is_empty() {
            v.push(Entry {
                label: b.label.clone(),
                swatch: Swatch::Patch {
                    rgb: band_colour(b, i),
                },
            });
        }
    }
    v
}

/// Legend metrics in pixels: font size, padding, row height, swatch length, gap.
pub(super) struct LegendGeom {
    pub(super) font: f64,
    pub(super) pad: f64,
    pub(super) row: f64,
    pub(super) sample: f64,
    pub(super) gap: f64,
}

impl LegendGeom {
    /// The metrics for the size scale `z`.
    pub(super) fn new(z: &Sizes) -> Self {
        LegendGeom {
            font: z.legend(),
            pad: 9.0 * z.s,
            row: 1.45 * z.legend(),
            sample: 38.0 * z.s,
            gap: 9.0 * z.s,
        }
    }
    /// Width and height of the legend box holding `entries`.
    pub(super) fn size(&self, entries: &[Entry]) -> (f64, f64) {
        let tw = entries
            .iter()
            .map(|e| text_width(&e.label, self.font, false))
            .fold(0.0, f64::max);
        (
            2.0 * self.pad + self.sample + self.gap + tw,
            2.0 * self.pad * 0.6 + self.row * entries.len() as f64,
        )
    }
}

/// A point marker of shape `m` centred at `p`, scaled by `s`.
pub(super) fn draw_marker<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    m: Marker,
    p: Pt,
    rgb: Rgb,
    s: f64,
) -> DrawResult {
    match m {
        Marker::Circle => c.disc(p, 5.0 * s, rgb),
        Marker::Square => {
            let h = 4.6 * s;
            c.fill_rect(
                Rect {
                    x0: p.0 - h,
                    y0: p.1 - h,
                    x1: p.0 + h,
                    y1: p.1 + h,
                },
                rgb,
                1.0,
            )
        }
        Marker::Triangle => {
            let r = 6.4 * s;
            c.polygon(
                &[
                    (p.0, p.1 - r),
                    (p.0 + 0.866 * r, p.1 + 0.5 * r),
                    (p.0 - 0.866 * r, p.1 + 0.5 * r),
                ],
                rgb,
                1.0,
            )
        }
        Marker::Cross => {
            let h = 5.0 * s;
            c.polyline(&[(p.0 - h, p.1 - h), (p.0 + h, p.1 + h)], rgb, 2.0 * s)?;
            c.polyline(&[(p.0 - h, p.1 + h), (p.0 + h, p.1 - h)], rgb, 2.0 * s)
        }
    }
}

/// The legend box with its top-left corner at `at`: background, border, rows.
pub(super) fn draw_legend<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    g: &LegendGeom,
    entries: &[Entry],
    at: Pt,
    z: &Sizes,
    line_w: f64,
) -> DrawResult {
    let (w, h) = g.size(entries);
    let r = Rect {
        x0: at.0,
        y0: at.1,
        x1: at.0 + w,
        y1: at.1 + h,
    };
    c.fill_rect(r, (255, 255, 255), 0.92)?;
    c.stroke_rect(r, (160, 160, 160), 1.0 * z.s)?;
    for (i, e) in entries.iter().enumerate() {
        let cy = r.y0 + 0.6 * g.pad + g.row * (i as f64 + 0.5);
        let (sx0, sx1) = (r.x0 + g.pad, r.x0 + g.pad + g.sample);
        match e.swatch {
            Swatch::Line { rgb, dashed, marker } => {
                let seg = [(sx0, cy), (sx1, cy)];
                if dashed {
                    c.dashed(&seg, rgb, line_w, 9.0 * z.s, 5.0 * z.s)?;
                } else {
                    c.polyline(&seg, rgb, line_w)?;
                }
                if let Some(m) = marker {
                    draw_marker(c, m, (0.5 * (sx0 + sx1), cy), rgb, z.s)?;
                }
            }
            Swatch::Points { rgb, marker } => {
                draw_marker(c, marker, (sx0 + 0.3 * g.sample, cy), rgb, z.s)?;
                draw_marker(c, marker, (sx0 + 0.7 * g.sample, cy), rgb, z.s)?;
            }
            Swatch::Patch { rgb } => {
                let hh = 0.36 * g.font;
                c.fill_rect(
                    Rect {
                        x0: sx0,
                        y0: cy - hh,
                        x1: sx1,
                        y1: cy + hh,
                    },
                    rgb,
                    BAND_ALPHA + 0.1,
                )?;
            }
        }
        c.text(
            &e.label,
            sx1 + g.gap,
            cy + 0.5 * CAP * g.font,
            g.font,
            Align::Left,
            false,
        )?;
    }
    Ok(())
}
/// Result of the legend search: the chosen position (a fixed corner, the outside column,
/// or the first data-free candidate), and for [`LegendPos::Auto`] the least-covering
/// inside candidate as a fallback. Positions are the legend box's top-left corner.
pub(super) struct Placement {
    /// Where the legend goes; `None`: no legend, or no data-free spot was found.
    pub(super) at: Option<Pt>,
    /// The inside candidate hiding the fewest data samples (automatic placement only).
    pub(super) least: Option<Pt>,
}

/// Search a legend position in the plot rectangle of `map`. Fixed positions are placed
/// at their corner, `outside` right of the plot; automatic placement tries the four
/// corners, then 7 stations down each side edge, then 9 along the vertical centre line,
/// and takes the first candidate that covers no data (preferring fewer crossed marker
/// lines); vline labels (`labels`) count as data.
pub(super) fn place_legend(
    fig: &Figure,
    entries: &[Entry],
    map: &Map,
    geo: &Geometry,
    labels: &[Rect],
    z: &Sizes,
    outside: bool,
) -> Placement {
    let none = Placement {
        at: None,
        least: None,
    };
    if entries.is_empty() || fig.legend == LegendPos::Hidden {
        return none;
    }
    let (lw, lh) = LegendGeom::new(z).size(entries);
    let r = map.r;
    let ins = 10.0 * z.s;
    if outside {
        return Placement {
            at: Some((r.x1 + 14.0 * z.s, r.y0)),
            least: None,
        };
    }
    let corner = match fig.legend {
        LegendPos::Auto => None,
        LegendPos::UpperLeft => Some((r.x0 + ins, r.y0 + ins)),
        LegendPos::LowerLeft => Some((r.x0 + ins, r.y1 - ins - lh)),
        LegendPos::LowerRight => Some((r.x1 - ins - lw, r.y1 - ins - lh)),
        _ => Some((r.x1 - ins - lw, r.y0 + ins)),
    };
    if corner.is_some() {
        return Placement {
            at: corner,
            least: None,
        };
    }
    let vx: Vec<f64> = fig
        .vlines
        .iter()
        .filter_map(|v| map.pt(v.x, map.y.0).map(|p| p.0))
        .collect();
    // Candidates: the four corners, then stations down the right and left edges, then
    // along the vertical centre line.
    let (xl, xr, xc) = (r.x0 + ins, r.x1 - ins - lw, 0.5 * (r.x0 + r.x1 - lw));
    let (yt, yb) = (r.y0 + ins, r.y1 - ins - lh);
    let mut cands = vec![(xr, yt), (xl, yt), (xr, yb), (xl, yb)];
    let steps = 8;
    for j in 1..steps {
        let y = yt + (yb - yt) * f64::from(j) / f64::from(steps);
        cands.push((xr, y));
        cands.push((xl, y));
    }
    for j in 0..=steps {
        cands.push((xc, yt + (yb - yt) * f64::from(j) / f64::from(steps)));
    }
    let mut best: Option<(usize, Pt)> = None;
    let mut least: Option<((usize, usize), Pt)> = None;
    for at in cands {
        let rect = Rect {
            x0: at.0,
            y0: at.1,
            x1: at.0 + lw,
            y1: at.1 + lh,
        };
        if rect.x0 < r.x0 || rect.y1 > r.y1 || rect.y0 < r.y0 {
            continue; // does not fit inside
        }
        // First data-free candidate, preferring fewer crossed marker lines.
        let (hard, soft) = legend_cost(&rect, geo, &vx, labels, z.s);
        if hard == 0 && best.is_none_or(|(b, _)| soft < b) {
            best = Some((soft, at));
        }
        if least.is_none_or(|(b, _)| (hard, soft) < b) {
            least = Some(((hard, soft), at));
        }
    }
    Placement {
        at: best.map(|b| b.1),
        least: least.map(|b| b.1),
    }
}

/// How much of the data a candidate legend rectangle would cover: (hard hits, soft hits).
/// Hard: line samples every 3 px, markers, band interior samples, vline labels. Soft:
/// vertical marker lines crossing it.
pub(super) fn legend_cost(r: &Rect, geo: &Geometry, vx: &[f64], labels: &[Rect], s: f64) -> (usize, usize) {
    let rr = r.inflate(5.0 * s);
    let mut hard = 0;
    for pieces in &geo.lines {
        for piece in pieces {
            for w in piece.windows(2) {
                let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
                let n = (len / (3.0 * s)).ceil().max(1.0) as usize;
                hard += (0..=n)
                    .filter(|&j| rr.contains(lerp(w[0], w[1], j as f64 / n as f64)))
                    .count();
            }
        }
    }
    for marks in &geo.markers {
        hard += marks.iter().filter(|&&p| rr.inflate(6.0 * s).contains(p)).count();
    }
    // Band interiors: sample a grid in the rectangle, test point-in-polygon.
    for polys in &geo.bands {
        for poly in polys {
            for iy in 0..=6 {
                for ix in 0..=12 {
                    let p = (
                        rr.x0 + rr.w() * ix as f64 / 12.0,
                        rr.y0 + rr.h() * iy as f64 / 6.0,
                    );
                    if point_in_polygon(p, poly) {
                        hard += 1;
                    }
                }
            }
        }
    }
    hard += 1000 * labels.iter().filter(|l| l.overlaps(&rr)).count();
    let soft = vx.iter().filter(|&&x| x >= rr.x0 && x <= rr.x1).count();
    (hard, soft)
}

/// Even–odd rule point-in-polygon test.
pub(super) fn point_in_polygon(p: Pt, poly: &[Pt]) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < (b.0 - a.0) * (p.1 - a.1) / (b.1 - a.1) + a.0 {
            inside = !inside;
        }
        j = i;
    }
    inside
}
