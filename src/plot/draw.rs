//! Painting a laid-out figure: grid, bands, marker lines, series, frame with ticks and
//! labels, marker-line labels, legend, axis titles and title; and the two scenes that
//! [`output`](super::output) renders (one figure, or a grid of lettered panels).

use plotters::prelude::DrawingBackend;

use super::canvas::{Align, Canvas, DrawResult};
use super::figure::{Figure, Style};
use super::font::{ASC, CAP, DESC, text_width};
use super::layout::{FRAME, GRID, Map, SCALE, Sizes, VLINE, figure_layout};
use super::legend::{
    BAND_ALPHA, LegendGeom, band_colour, draw_legend, draw_marker, legend_entries, series_colour,
};
use super::output::Scene;
use super::ticks::Axis;
/// Light grid lines at the major ticks (behind everything else).
pub(super) fn draw_grid<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    map: &Map,
    xa: &Axis,
    ya: &Axis,
    z: &Sizes,
) -> DrawResult {
    let r = map.r;
    for &t in &xa.ticks {
        let x = map.px(t);
        if x > r.x0 + 1.0 && x < r.x1 - 1.0 {
            c.polyline(&[(x, r.y0), (x, r.y1)], GRID, 1.0 * z.s)?;
        }
    }
    for &t in &ya.ticks {
        let y = map.py(t);
        if y > r.y0 + 1.0 && y < r.y1 - 1.0 {
            c.polyline(&[(r.x0, y), (r.x1, y)], GRID, 1.0 * z.s)?;
        }
    }
    Ok(())
}

/// Frame, inward ticks on all four sides, tick labels (left and bottom).
pub(super) fn draw_frame<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    map: &Map,
    xa: &Axis,
    ya: &Axis,
    z: &Sizes,
) -> DrawResult {
    let r = map.r;
    let tick = 7.0 * z.s;
    let tw = 1.3 * z.s;
    for &t in &xa.ticks {
        let x = map.px(t);
        if x < r.x0 - 0.5 || x > r.x1 + 0.5 {
            continue;
        }
        c.polyline(&[(x, r.y1), (x, r.y1 - tick)], FRAME, tw)?;
        c.polyline(&[(x, r.y0), (x, r.y0 + tick)], FRAME, tw)?;
    }
    for &t in &ya.ticks {
        let y = map.py(t);
        if y < r.y0 - 0.5 || y > r.y1 + 0.5 {
            continue;
        }
        c.polyline(&[(r.x0, y), (r.x0 + tick, y)], FRAME, tw)?;
        c.polyline(&[(r.x1, y), (r.x1 - tick, y)], FRAME, tw)?;
    }
    c.stroke_rect(r, FRAME, 1.5 * z.s)?;
    let f = z.tick();
    for (&t, l) in xa.ticks.iter().zip(&xa.labels) {
        let x = map.px(t);
        if x >= r.x0 - 0.5 && x <= r.x1 + 0.5 {
            c.text(l, x, r.y1 + 9.0 * z.s + CAP * f, f, Align::Center, false)?;
        }
    }
    for (&t, l) in ya.ticks.iter().zip(&ya.labels) {
        let y = map.py(t);
        if y >= r.y0 - 0.5 && y <= r.y1 + 0.5 {
            c.text(l, r.x0 - 9.0 * z.s, y + 0.5 * CAP * f, f, Align::Right, false)?;
        }
    }
    Ok(())
}

/// Axis titles: x centred below the tick labels, y rotated left of the tick labels.
pub(super) fn draw_axis_titles<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    map: &Map,
    x_title: &str,
    y_title: &str,
    z: &Sizes,
    ytick_w: f64,
) -> DrawResult {
    let r = map.r;
    let f = z.tick();
    let l = z.label();
    let xb = r.y1 + 9.0 * z.s + (CAP + DESC) * f + 10.0 * z.s + ASC * l;
    let (cx, cy) = (0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1));
    let m = z.margin();
    let lx = fit_size(x_title, l, 2.0 * (cx - m).min(c.w - m - cx), false);
    c.text(x_title, cx, xb, lx, Align::Center, false)?;
    let yb = r.x0 - 9.0 * z.s - ytick_w - 10.0 * z.s - DESC * l;
    let ly = fit_size(y_title, l, r.h() + 20.0 * z.s, false);
    c.text_up(y_title, yb, cy, ly, Align::Center)
}

/// `size`, reduced (to at most 60 %) so that `text` fits in `avail` pixels.
pub(super) fn fit_size(text: &str, size: f64, avail: f64, bold: bool) -> f64 {
    let w = text_width(text, size, bold);
    if w <= avail || w <= 0.0 {
        size
    } else {
        (size * avail / w).max(0.6 * size)
    }
}

/// Draw one figure on `c` (a whole image or a panel cell), with the panel letter if any.
pub(super) fn draw_figure<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    fig: &Figure,
    letter: Option<char>,
) -> DrawResult {
    let z = Sizes { s: SCALE };
    c.clear()?;
    let entries = legend_entries(fig);
    let (lay, geo) = figure_layout(fig, &z, c.w, c.h, &entries);
    let map = &lay.map;
    let lw = z.line();

    draw_grid(c, map, &lay.xa, &lay.ya, &z)?;
    for (i, polys) in geo.bands.iter().enumerate() {
        let rgb = band_colour(&fig.bands[i], i);
        for p in polys {
            c.polygon(p, rgb, BAND_ALPHA)?;
        }
    }
    for v in &fig.vlines {
        if let Some(p) = map.pt(v.x, map.y.0)
            && p.0 >= map.r.x0
            && p.0 <= map.r.x1
        {
            c.dashed(
                &[(p.0, map.r.y0), (p.0, map.r.y1)],
                VLINE,
                1.4 * z.s,
                7.0 * z.s,
                5.0 * z.s,
            )?;
        }
    }
    for (i, s) in fig.series.iter().enumerate() {
        let rgb = series_colour(s, i);
        for piece in &geo.lines[i] {
            if s.style == Style::Dashed {
                c.dashed(piece, rgb, lw, 10.0 * z.s, 6.0 * z.s)?;
            } else {
                c.polyline(piece, rgb, lw)?;
            }
        }
        if let Style::Points(m) | Style::LinePoints(m) = s.style {
            for &p in &geo.markers[i] {
                draw_marker(c, m, p, rgb, z.s)?;
            }
        }
    }
    draw_frame(c, map, &lay.xa, &lay.ya, &z)?;
    let vf = z.tick();
    for (label, p, align, rect) in &lay.vlabels {
        c.fill_rect(*rect, (255, 255, 255), 0.85)?;
        c.text_c(label, *p, vf, *align, (0, 0, 0))?;
    }
    if let Some(at) = lay.legend_at {
        draw_legend(c, &LegendGeom::new(&z), &entries, at, &z, lw)?;
    }
    let ytick_w = lay.ya.max_label_width(z.tick());
    draw_axis_titles(
        c,
        map,
        &lay.xa.title(&fig.x_label),
        &lay.ya.title(&fig.y_label),
        &z,
        ytick_w,
    )?;
    draw_title_and_letter(c, &fig.title, letter, map, &z)
}

/// The panel letter "(a)" at the top left and the title centred over the plot (kept
/// inside the canvas and clear of the letter, shrunk if too long).
pub(super) fn draw_title_and_letter<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    title: &str,
    letter: Option<char>,
    map: &Map,
    z: &Sizes,
) -> DrawResult {
    let m = z.margin();
    // Same gap above the plot as the figure layout reserves (top = m + 1.35 title).
    let base = (m + ASC * z.title()).max(map.r.y0 - (1.35 - ASC) * z.title());
    let mut left_limit = m;
    if let Some(ch) = letter {
        let s = format!("({ch})");
        c.text(&s, m, base, z.title(), Align::Left, true)?;
        left_limit += text_width(&s, z.title(), true) + 12.0 * z.s;
    }
    if !title.is_empty() {
        let size = fit_size(title, z.title(), c.w - m - left_limit, false);
        let tw = text_width(title, size, false);
        let cx = (0.5 * (map.r.x0 + map.r.x1))
            .min(c.w - m - 0.5 * tw)
            .max(left_limit + 0.5 * tw);
        c.text(title, cx, base, size, Align::Center, false)?;
    }
    Ok(())
}

/// The scene of a single figure.
pub(super) struct FigureScene<'a> {
    pub(super) fig: &'a Figure,
}

impl Scene for FigureScene<'_> {
    fn size(&self) -> (u32, u32) {
        self.fig.size
    }
    fn draw<DB: DrawingBackend>(&self, c: &Canvas<'_, DB>) -> DrawResult {
        draw_figure(c, self.fig, None)
    }
}

/// The scene of `rows × cols` panels, each in a `cell`-sized area, lettered in order.
pub(super) struct PanelScene<'a> {
    pub(super) figs: &'a [Figure],
    pub(super) cols: usize,
    pub(super) rows: usize,
    pub(super) cell: (u32, u32),
}

impl Scene for PanelScene<'_> {
    fn size(&self) -> (u32, u32) {
        (self.cell.0 * self.cols as u32, self.cell.1 * self.rows as u32)
    }
    fn draw<DB: DrawingBackend>(&self, c: &Canvas<'_, DB>) -> DrawResult {
        c.clear()?;
        let areas = c.area.split_evenly((self.rows, self.cols));
        for (i, (fig, area)) in self.figs.iter().zip(&areas).enumerate() {
            let sub = Canvas {
                area,
                k: c.k,
                svg: c.svg,
                w: f64::from(self.cell.0),
                h: f64::from(self.cell.1),
            };
            let letter = char::from_u32('a' as u32 + (i % 26) as u32);
            draw_figure(&sub, fig, letter)?;
        }
        Ok(())
    }
}
