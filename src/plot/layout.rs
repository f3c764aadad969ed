//! Figure layout, computed before anything is drawn: data ranges, the plot rectangle
//! (margins from the tick-label widths, two passes), the axes, the clipped pixel geometry
//! of series and bands, the marker-line labels and the legend position.
//!
//! Cost: linear in the number of data points, plus the legend search (see
//! [`legend`](super::legend)); at most two layouts per figure (inside, then outside
//! legend).

use super::canvas::{Align, Pt, Rect};
use super::clip::{clip_polygon, clip_polyline};
use super::colour::Rgb;
use super::figure::{Figure, LegendPos, Style, VLine};
use super::font::{ASC, CAP, DESC, text_width};
use super::legend::{Entry, LegendGeom, Placement, legend_cost, place_legend};
use super::ticks::{Axis, Extent, auto_range, fit_horizontal, fit_vertical};
/// Multiplier of all the sizes below: text, lines, paddings are fixed in pixels, i.e. in
/// physical units once the image is printed at its intended ≈ 257 dpi (900 px = 3.5 in).
/// With it tick labels are 28 px (em 24 px ≈ 6.7 pt), axis labels 31 px (≈ 7.4 pt).
pub(super) const SCALE: f64 = 1.4;

/// Sizes in pixels before [`SCALE`].
pub(super) struct Sizes {
    pub(super) s: f64,
}

impl Sizes {
    pub(super) fn title(&self) -> f64 {
        22.0 * self.s
    }
    pub(super) fn label(&self) -> f64 {
        22.0 * self.s
    }
    pub(super) fn tick(&self) -> f64 {
        20.0 * self.s
    }
    pub(super) fn legend(&self) -> f64 {
        19.0 * self.s
    }
    pub(super) fn margin(&self) -> f64 {
        14.0 * self.s
    }
    pub(super) fn line(&self) -> f64 {
        2.6 * self.s
    }
}

/// Frame, ticks and colour-bar outline.
pub(super) const FRAME: Rgb = (0, 0, 0);
/// Grid lines.
pub(super) const GRID: Rgb = (232, 232, 232);
/// Vertical marker lines.
pub(super) const VLINE: Rgb = (70, 70, 70);

/// The data-to-pixel map of a plot: rectangle `r` shows `x.0..x.1` × `y.0..y.1`.
pub(super) struct Map {
    pub(super) r: Rect,
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
}

impl Map {
    pub(super) fn px(&self, x: f64) -> f64 {
        self.r.x0 + (x - self.x.0) / (self.x.1 - self.x.0) * self.r.w()
    }
    pub(super) fn py(&self, y: f64) -> f64 {
        self.r.y1 - (y - self.y.0) / (self.y.1 - self.y.0) * self.r.h()
    }
    pub(super) fn pt(&self, x: f64, y: f64) -> Option<Pt> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let p = (self.px(x), self.py(y));
        (p.0.is_finite() && p.1.is_finite()).then_some(p)
    }
}

/// Everything needed to draw one figure in pixel space, computed before drawing.
pub(super) struct Layout {
    pub(super) map: Map,
    pub(super) xa: Axis,
    pub(super) ya: Axis,
    pub(super) legend_at: Option<Pt>,
    pub(super) vlabels: Vec<(String, Pt, Align, Rect)>,
}

/// Lines (clipped pixel polylines) and markers of each series, in pixel space.
pub(super) struct Geometry {
    pub(super) lines: Vec<Vec<Vec<Pt>>>,
    pub(super) markers: Vec<Vec<Pt>>,
    pub(super) bands: Vec<Vec<Vec<Pt>>>,
}

/// The pixel geometry of every series and band, clipped to the plot rectangle.
pub(super) fn figure_geometry(fig: &Figure, map: &Map) -> Geometry {
    let clip = map.r;
    let mut g = Geometry {
        lines: Vec::new(),
        markers: Vec::new(),
        bands: Vec::new(),
    };
    for s in &fig.series {
        let pts: Vec<Option<Pt>> = s.x.iter().zip(&s.y).map(|(&x, &y)| map.pt(x, y)).collect();
        let has_line = matches!(s.style, Style::Line | Style::Dashed | Style::LinePoints(_));
        let has_marks = matches!(s.style, Style::Points(_) | Style::LinePoints(_));
        g.lines.push(if has_line {
            clip_polyline(&pts, &clip)
        } else {
            Vec::new()
        });
        g.markers.push(if has_marks {
            pts.iter()
                .flatten()
                .copied()
                .filter(|&p| clip.inflate(0.5).contains(p))
                .collect()
        } else {
            Vec::new()
        });
    }
    for b in &fig.bands {
        let mut polys = Vec::new();
        let mut run: Vec<(Pt, Pt)> = Vec::new();
        let mut close = |run: &mut Vec<(Pt, Pt)>| {
            if run.len() >= 2 {
                let mut poly: Vec<Pt> = run.iter().map(|r| r.1).collect();
                poly.extend(run.iter().rev().map(|r| r.0));
                let c = clip_polygon(&poly, &clip);
                if c.len() >= 3 {
                    polys.push(c);
                }
            }
            run.clear();
        };
        for i in 0..b.x.len() {
            let (lo, hi) = (b.lo[i].min(b.hi[i]), b.lo[i].max(b.hi[i]));
            match (map.pt(b.x[i], lo), map.pt(b.x[i], hi)) {
                (Some(p), Some(q)) if b.lo[i].is_finite() && b.hi[i].is_finite() => run.push((p, q)),
                _ => close(&mut run),
            }
        }
        close(&mut run);
        g.bands.push(polys);
    }
    g
}

/// Ranges from the data (or the explicit ranges).
pub(super) fn figure_ranges(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let mut ex = Extent::default();
    let mut ey = Extent::default();
    for s in &fig.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                ex.add(x);
                ey.add(y);
            }
        }
    }
    for b in &fig.bands {
        for i in 0..b.x.len() {
            if b.x[i].is_finite() && (b.lo[i].is_finite() || b.hi[i].is_finite()) {
                ex.add(b.x[i]);
                ey.add(b.lo[i]);
                ey.add(b.hi[i]);
            }
        }
    }
    for v in &fig.vlines {
        ex.add(v.x);
    }
    (
        fig.x_range.unwrap_or_else(|| auto_range(&ex, false)),
        fig.y_range.unwrap_or_else(|| auto_range(&ey, true)),
    )
}

/// Plot rectangle for a figure in a `w × h` canvas, given y tick labels width and the
/// space reserved on the right.
pub(super) struct Frame {
    pub(super) top: f64,
    pub(super) bottom: f64,
    pub(super) left: f64,
}

/// Plot top, bottom and left for a canvas of height `h` and y tick labels `ytick_w` wide.
pub(super) fn figure_frame(fig: &Figure, z: &Sizes, h: f64, ytick_w: f64) -> Frame {
    let m = z.margin();
    let top = if fig.title.is_empty() {
        m + 0.5 * z.tick()
    } else {
        m + 1.35 * z.title()
    };
    let mut bottom = h - m - 9.0 * z.s - (CAP + DESC) * z.tick();
    if !fig.x_label.is_empty() {
        bottom -= 10.0 * z.s + z.label();
    }
    let mut left = m + ytick_w + 9.0 * z.s;
    if !fig.y_label.is_empty() {
        left += z.label() + 10.0 * z.s;
    }
    Frame { top, bottom, left }
}

/// The plot rectangle and axes for a `w × h` canvas: y ticks for the plot height give
/// the left margin (pass 1), then x ticks for the remaining width, shrinking the plot
/// until the last x label stays inside the canvas (pass 2). With `outside`, a column of
/// `legend_w` pixels plus a gap is reserved on the right.
fn plot_frame(
    fig: &Figure,
    z: &Sizes,
    (w, h): (f64, f64),
    legend_w: f64,
    outside: bool,
) -> (Map, Axis, Axis) {
    let ((x0, x1), (y0, y1)) = figure_ranges(fig);
    let m = z.margin();
    // Pass 1: y ticks for the plot height, giving the left margin.
    let f0 = figure_frame(fig, z, h, 0.0);
    let ya = fit_vertical(y0, y1, f0.bottom - f0.top, z.tick());
    let f = figure_frame(fig, z, h, ya.max_label_width(z.tick()));
    let mut right = w - m;
    if outside {
        right -= legend_w + 14.0 * z.s;
    }
    // Pass 2: x ticks; keep the last label inside the canvas.
    let mut xa = fit_horizontal(x0, x1, right - f.left, z.tick());
    for _ in 0..6 {
        let over = match (xa.ticks.last(), xa.labels.last()) {
            (Some(&t), Some(l)) => {
                let px = f.left + (t - x0) / (x1 - x0) * (right - f.left);
                px + 0.5 * text_width(l, z.tick(), false) - (w - m * 0.5)
            }
            _ => 0.0,
        };
        if over <= 0.0 || outside {
            break;
        }
        right -= over;
        xa = fit_horizontal(x0, x1, right - f.left, z.tick());
    }
    let map = Map {
        r: Rect {
            x0: f.left,
            y0: f.top,
            x1: right.max(f.left + 10.0),
            y1: f.bottom.max(f.top + 10.0),
        },
        x: (x0, x1),
        y: (y0, y1),
    };
    (map, xa, ya)
}

/// A complete layout for one choice of legend side: frame, geometry, marker-line labels
/// and the legend search of [`place_legend`].
fn layout_with(
    fig: &Figure,
    z: &Sizes,
    size: (f64, f64),
    entries: &[Entry],
    outside: bool,
) -> (Layout, Geometry, Placement) {
    let (lw, _) = LegendGeom::new(z).size(entries);
    let (map, xa, ya) = plot_frame(fig, z, size, lw, outside);
    let geo = figure_geometry(fig, &map);
    let vlabels = vline_labels(fig, &map, z);
    let label_rects: Vec<Rect> = vlabels.iter().map(|v| v.3).collect();
    let placed = place_legend(fig, entries, &map, &geo, &label_rects, z, outside);
    let layout = Layout {
        map,
        xa,
        ya,
        legend_at: placed.at,
        vlabels,
    };
    (layout, geo, placed)
}

/// Lay out `fig` on a `w × h` canvas. The legend goes where [`place_legend`] finds no data
/// under it; failing that (automatic placement only), the least-covering inside spot if it
/// hides ≤ 5 % of the data samples, else outside on the right, unless that leaves the plot
/// less than 40 % of the width.
pub(super) fn figure_layout(
    fig: &Figure,
    z: &Sizes,
    w: f64,
    h: f64,
    entries: &[Entry],
) -> (Layout, Geometry) {
    let (lw, lh) = LegendGeom::new(z).size(entries);
    let forced_out = fig.legend == LegendPos::Outside && !entries.is_empty();
    let (mut lay, geo, placed) = layout_with(fig, z, (w, h), entries, forced_out);
    if placed.at.is_some() || entries.is_empty() || fig.legend != LegendPos::Auto {
        return (lay, geo);
    }
    let total = legend_cost(&lay.map.r, &geo, &[], &[], z.s).0.max(1);
    let hidden = placed.least.map_or(usize::MAX, |p: Pt| {
        let rect = Rect {
            x0: p.0,
            y0: p.1,
            x1: p.0 + lw,
            y1: p.1 + lh,
        };
        legend_cost(&rect, &geo, &[], &[], z.s).0
    });
    let small_loss = hidden.saturating_mul(20) <= total;
    let (map_o, _, _) = plot_frame(fig, z, (w, h), lw, true);
    if small_loss || map_o.r.w() < 0.4 * w {
        // Last resort when the legend does not fit inside at all: upper left, overflowing.
        let corner = (lay.map.r.x0 + 10.0 * z.s, lay.map.r.y0 + 10.0 * z.s);
        lay.legend_at = placed.least.or(Some(corner));
        return (lay, geo);
    }
    let (lay_o, geo_o, _) = layout_with(fig, z, (w, h), entries, true);
    (lay_o, geo_o)
}

/// Positions of the vline labels: at the top of the plot, right of the line (left if it
/// would leave the plot), stacked downwards when they would overlap.
pub(super) fn vline_labels(fig: &Figure, map: &Map, z: &Sizes) -> Vec<(String, Pt, Align, Rect)> {
    let font = z.tick();
    let mut placed: Vec<(String, Pt, Align, Rect)> = Vec::new();
    let mut order: Vec<&VLine> = fig
        .vlines
        .iter()
        .filter(|v| v.x.is_finite() && v.x >= map.x.0 && v.x <= map.x.1 && !v.label.is_empty())
        .collect();
    order.sort_by(|a, b| a.x.total_cmp(&b.x));
    for v in order {
        let px = map.px(v.x);
        let tw = text_width(&v.label, font, false);
        let pad = 3.0 * z.s;
        let off = 5.0 * z.s;
        let (align, x0) = if px + off + tw + pad < map.r.x1 - 2.0 * z.s {
            (Align::Left, px + off)
        } else {
            (Align::Right, px - off - tw)
        };
        let mut base = map.r.y0 + 8.0 * z.s + ASC * font;
        loop {
            let rect = Rect {
                x0: x0 - pad,
                y0: base - ASC * font - pad,
                x1: x0 + tw + pad,
                y1: base + DESC * font + pad,
            };
            if placed.iter().any(|p| p.3.overlaps(&rect)) && base < map.r.y1 {
                base += 1.25 * font;
                continue;
            }
            let anchor = if align == Align::Left { x0 } else { x0 + tw };
            placed.push((v.label.clone(), (anchor, base), align, rect));
            break;
        }
    }
    placed
}
