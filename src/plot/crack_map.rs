//! Crack maps: every crack as a segment between its tips, x and y to the same scale with
//! one tick step on both axes, coloured plainly, by node state (legend with counts) or by
//! a value per crack (colour bar).
//!
//! Layout iterates three times (tick labels → label widths → scale → ticks) so the frame,
//! the right-hand column and the equal-step axes agree. Cost: O(N log N) for N cracks
//! (sorting the draw order and the median length), then one stroke per crack.

use std::path::Path;

use plotters::prelude::DrawingBackend;

use super::canvas::{Align, Canvas, DrawResult, Pt, Rect};
use super::colour::{OKABE_ITO, Rgb, value_colour};
use super::draw::{draw_axis_titles, draw_frame, draw_title_and_letter, fit_size};
use super::error::PlotError;
use super::font::{ASC, CAP, DESC, text_width};
use super::layout::{FRAME, Map, SCALE, Sizes};
use super::legend::{Entry, LegendGeom, Swatch, draw_legend};
use super::output::{Scene, write_outputs};
use super::ticks::{Axis, Extent, auto_range, axis_with_step, fit_horizontal, fit_vertical};
use super::validate::{check_len, check_size, check_text};
use crate::geometry::Crack;
use crate::solver::NodeState;
/// How cracks are coloured in [`crack_map`].
#[derive(Debug, Clone)]
pub enum CrackColour {
    /// All cracks in one dark colour.
    Plain,
    /// By node state (one per crack): stick grey, slip+ vermillion, slip− blue, open
    /// bluish green; the legend gives the count of each.
    State(Vec<NodeState>),
    /// Continuous value per crack (e.g. dissipation) on a colour scale with a colour bar
    /// titled `label`; darker is larger. Non-finite values are drawn light grey.
    Value {
        /// One value per crack.
        values: Vec<f64>,
        /// Colour-bar title.
        label: String,
    },
}

/// Default crack-map size in pixels.
pub const CRACK_MAP_SIZE: (u32, u32) = (900, 720);

/// Map of the cracks as segments between their tips ([`Crack::tips`]), x and y to the same
/// scale, in a frame with axis ticks, coloured per `colour` (legend or colour bar on the
/// right). Writes `stem.png` and `stem.svg` at [`CRACK_MAP_SIZE`].
pub fn crack_map(cracks: &[Crack], colour: CrackColour, title: &str, stem: &Path) -> Result<(), PlotError> {
    crack_map_sized(cracks, colour, title, CRACK_MAP_SIZE, stem)
}

/// [`crack_map`] with an explicit image size.
pub fn crack_map_sized(
    cracks: &[Crack],
    colour: CrackColour,
    title: &str,
    size: (u32, u32),
    stem: &Path,
) -> Result<(), PlotError> {
    check_size(size, stem)?;
    check_text(title, stem)?;
    match &colour {
        CrackColour::Plain => {}
        CrackColour::State(states) => {
            check_len("colour states (one per crack)", cracks.len(), states.len(), stem)?
        }
        CrackColour::Value { values, label } => {
            check_len("colour values (one per crack)", cracks.len(), values.len(), stem)?;
            check_text(label, stem)?;
        }
    }
    write_outputs(
        &CrackScene {
            cracks,
            colour: &colour,
            title,
            size,
        },
        stem,
    )
}

/// Stick: neutral grey, drawn first.
const STICK: Rgb = (150, 150, 150);
/// Positive slip: vermillion.
const SLIP_POS: Rgb = OKABE_ITO[1];
/// Negative slip: blue.
const SLIP_NEG: Rgb = OKABE_ITO[0];
/// Open: bluish green.
const OPEN: Rgb = OKABE_ITO[2];
/// A non-finite value on a value map.
const NO_VALUE: Rgb = (205, 205, 205);
/// All cracks of a plain map.
const PLAIN: Rgb = (25, 25, 25);

/// The scene of one crack map.
struct CrackScene<'a> {
    cracks: &'a [Crack],
    colour: &'a CrackColour,
    title: &'a str,
    size: (u32, u32),
}

/// Value range of the colour scale (including 0 when all values ≥ 0).
fn value_range(values: &[f64]) -> (f64, f64) {
    let mut e = Extent::default();
    values.iter().for_each(|&v| e.add(v));
    match e.0 {
        None => (0.0, 1.0),
        Some((lo, hi)) => {
            let lo = if lo >= 0.0 { 0.0 } else { lo };
            if hi > lo {
                (lo, hi)
            } else {
                auto_range(&Extent(Some((lo, hi))), false)
            }
        }
    }
}

/// The colour scale of a value map: the values, the colour-bar title and the range.
struct ValueScale<'a> {
    values: &'a [f64],
    label: &'a str,
    lo: f64,
    hi: f64,
}

/// Data window of the map: the tips' bounding box padded by 4 % of the larger span on
/// both axes (equal padding keeps the aspect ratio honest).
struct Window {
    x: (f64, f64),
    y: (f64, f64),
}

impl Window {
    /// Widths of the window along x and y.
    fn span(&self) -> (f64, f64) {
        (self.x.1 - self.x.0, self.y.1 - self.y.0)
    }
}

/// The frame of a crack map: plot rectangle, the two axes with one tick step, and the
/// colour-bar axis of a value map.
struct CrackFrame {
    plot: Rect,
    xa: Axis,
    ya: Axis,
    cbar: Option<Axis>,
}

/// Tick step of an axis (∞ with fewer than two ticks).
fn step(a: &Axis) -> f64 {
    match a.ticks.as_slice() {
        [p, q, ..] => q - p,
        _ => f64::INFINITY,
    }
}

impl CrackScene<'_> {
    /// Tips of each crack in data coordinates; `None` for a crack with a non-finite tip.
    fn tips(&self) -> Vec<Option<(Pt, Pt)>> {
        self.cracks
            .iter()
            .map(|c| {
                let (a, b) = c.tips();
                [a.0, a.1, b.0, b.1]
                    .iter()
                    .all(|v| v.is_finite())
                    .then_some((a, b))
            })
            .collect()
    }

    /// Legend entries of a state map (with the count of each state); empty otherwise.
    fn entries(&self) -> Vec<Entry> {
        let CrackColour::State(states) = self.colour else {
            return Vec::new();
        };
        let count = |s: NodeState| states.iter().filter(|&&x| x == s).count();
        [
            (NodeState::Stick, "stick", STICK),
            (NodeState::SlipPos, "slip +", SLIP_POS),
            (NodeState::SlipNeg, "slip −", SLIP_NEG),
            (NodeState::Open, "open", OPEN),
        ]
        .into_iter()
        .map(|(s, name, rgb)| Entry {
            label: format!("{name} ({})", count(s)),
            swatch: Swatch::Line {
                rgb,
                dashed: false,
                marker: None,
            },
        })
        .collect()
    }

    /// The colour scale of a value map; `None` for the other colourings.
    fn value_scale(&self) -> Option<ValueScale<'_>> {
        match self.colour {
            CrackColour::Value { values, label } => {
                let (lo, hi) = value_range(values);
                Some(ValueScale {
                    values,
                    label,
                    lo,
                    hi,
                })
            }
            _ => None,
        }
    }

    /// Top of the plot area (below the title, if any).
    fn top(&self, z: &Sizes) -> f64 {
        if self.title.is_empty() {
            z.margin() + 0.5 * z.tick()
        } else {
            z.margin() + 1.35 * z.title()
        }
    }
}

/// The padded data window of the tips (unit square when there are none).
fn window(tips: &[Option<(Pt, Pt)>]) -> Window {
    let mut ex = Extent::default();
    let mut ey = Extent::default();
    for (a, b) in tips.iter().flatten() {
        ex.add(a.0);
        ex.add(b.0);
        ey.add(a.1);
        ey.add(b.1);
    }
    // Same padding on both axes: 4 % of the larger span.
    match (ex.0, ey.0) {
        (Some((xa, xb)), Some((ya, yb))) => {
            let span = (xb - xa).max(yb - ya);
            let pad = if span > 0.0 && span.is_finite() {
                0.04 * span
            } else {
                1.0
            };
            Window {
                x: (xa - pad, xb + pad),
                y: (ya - pad, yb + pad),
            }
        }
        _ => Window {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        },
    }
}

/// Gap between the plot and the right-hand column (legend or colour bar), before scaling.
const COLUMN_GAP: f64 = 22.0;
/// Width of the colour bar, before scaling.
const BAR_W: f64 = 22.0;

/// Plot rectangle and axes of a crack map, iterated three times (tick labels → widths →
/// scale → ticks) so the y-label width, the right-hand column (`entries` legend or the
/// colour bar of `vals`) and the equal scale agree. Both axes get one tick step: the step
/// of the axis with the coarser fitted step, or failing an exact match, the coarser of
/// the two fitted steps on both.
fn crack_frame(
    z: &Sizes,
    (w, h): (f64, f64),
    top: f64,
    win: &Window,
    entries: &[Entry],
    vals: Option<&ValueScale<'_>>,
) -> CrackFrame {
    let ((x0, x1), (y0, y1)) = (win.x, win.y);
    let (sx, sy) = win.span();
    let m = z.margin();
    let gap = COLUMN_GAP * z.s;
    let lg = LegendGeom::new(z);
    let bottom = h - m - 9.0 * z.s - (CAP + DESC) * z.tick() - 10.0 * z.s - z.label();
    let fixed_left = m + z.label() + 10.0 * z.s + 9.0 * z.s;

    let mut ytick_w = text_width("0.00", z.tick(), false);
    let mut right_w = 0.0;
    let mut plot = Rect {
        x0: 0.0,
        y0: 0.0,
        x1: 1.0,
        y1: 1.0,
    };
    let mut axes = (Axis::new(x0, x1, 5), Axis::new(y0, y1, 5));
    let mut cbar = None;
    for _ in 0..3 {
        let avail_w = w - m - fixed_left - ytick_w - right_w;
        let avail_h = bottom - top;
        let scale = (avail_w / sx).min(avail_h / sy).max(1e-9);
        let (pw, ph) = (sx * scale, sy * scale);
        let total = fixed_left + ytick_w + pw + right_w;
        let x_off = ((w - m - total) * 0.5).max(0.0);
        let y_off = ((avail_h - ph) * 0.5).max(0.0);
        plot = Rect {
            x0: x_off + fixed_left + ytick_w,
            y0: top + y_off,
            x1: x_off + fixed_left + ytick_w + pw,
            y1: top + y_off + ph,
        };
        // One tick step for both axes (equal scales read best with equal steps).
        let xa = fit_horizontal(x0, x1, pw, z.tick());
        let ya = fit_vertical(y0, y1, ph, z.tick());
        let (n_x, n_y) = if step(&xa) >= step(&ya) {
            (
                xa.ticks.len().max(2),
                ((sy / sx) * xa.ticks.len() as f64).ceil() as usize + 1,
            )
        } else {
            (
                ((sx / sy) * ya.ticks.len() as f64).ceil() as usize + 1,
                ya.ticks.len().max(2),
            )
        };
        let (mut xa2, mut ya2) = (Axis::new(x0, x1, n_x), Axis::new(y0, y1, n_y));
        if (step(&xa2) - step(&ya2)).abs() > 1e-9 * step(&xa2).min(step(&ya2)) {
            // Fall back to the coarser of the two fitted axes' steps on both.
            let target = step(&xa).max(step(&ya));
            xa2 = axis_with_step(x0, x1, target).unwrap_or(xa);
            ya2 = axis_with_step(y0, y1, target).unwrap_or(ya);
        }
        ytick_w = ya2.max_label_width(z.tick());
        axes = (xa2, ya2);
        right_w = if !entries.is_empty() {
            gap + lg.size(entries).0
        } else if let Some(v) = vals {
            let ca = fit_vertical(v.lo, v.hi, ph, z.tick());
            let t = ca.title(v.label);
            let wv = gap
                + BAR_W * z.s
                + 7.0 * z.s
                + ca.max_label_width(z.tick())
                + 12.0 * z.s
                + if t.is_empty() { 0.0 } else { z.label() };
            cbar = Some(ca);
            wv
        } else {
            0.0
        };
    }
    let (xa, ya) = axes;
    CrackFrame { plot, xa, ya, cbar }
}

/// Stroke width of the cracks: 20 % of the median crack length on screen, within
/// [1.3, 3] × the size scale.
fn crack_width(cracks: &[Crack], px_per_unit: f64, z: &Sizes) -> f64 {
    let mut lens: Vec<f64> = cracks
        .iter()
        .map(|k| 2.0 * k.a * px_per_unit)
        .filter(|v| v.is_finite())
        .collect();
    lens.sort_by(f64::total_cmp);
    let med = lens.get(lens.len() / 2).copied().unwrap_or(10.0);
    (0.2 * med).clamp(1.3 * z.s, 3.0 * z.s)
}

/// Colour of each drawable crack, in draw order: grey/neutral first, then active states
/// / increasing value on top. Returns `(crack index, colour)` pairs.
fn draw_order(
    colour: &CrackColour,
    tips: &[Option<(Pt, Pt)>],
    vals: Option<&ValueScale<'_>>,
) -> Vec<(usize, Rgb)> {
    let mut order: Vec<(usize, Rgb, f64)> = Vec::new();
    for (i, t) in tips.iter().enumerate() {
        if t.is_none() {
            continue;
        }
        let (rgb, key) = match colour {
            CrackColour::Plain => (PLAIN, 0.0),
            CrackColour::State(st) => match st[i] {
                NodeState::Stick => (STICK, 0.0),
                NodeState::Open => (OPEN, 1.0),
                NodeState::SlipPos => (SLIP_POS, 2.0),
                NodeState::SlipNeg => (SLIP_NEG, 2.0),
            },
            CrackColour::Value { .. } => match vals {
                Some(v) if v.values[i].is_finite() => {
                    let t = (v.values[i] - v.lo) / (v.hi - v.lo);
                    (value_colour(t), t)
                }
                _ => (NO_VALUE, -1.0),
            },
        };
        order.push((i, rgb, key));
    }
    order.sort_by(|a, b| a.2.total_cmp(&b.2));
    order.into_iter().map(|(i, rgb, _)| (i, rgb)).collect()
}

/// The colour bar of a value map, [`BAR_W`] wide at `x0`, spanning the plot's height:
/// 96 bands of the scale, a frame, ticks with labels on the right, the rotated title.
fn draw_colour_bar<DB: DrawingBackend>(
    c: &Canvas<'_, DB>,
    x0: f64,
    plot: &Rect,
    v: &ValueScale<'_>,
    ca: &Axis,
    z: &Sizes,
) -> DrawResult {
    let (lo, hi) = (v.lo, v.hi);
    let bar = Rect {
        x0,
        y0: plot.y0,
        x1: x0 + BAR_W * z.s,
        y1: plot.y1,
    };
    let n = 96;
    for j in 0..n {
        let (t0, t1) = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
        c.fill_rect(
            Rect {
                x0: bar.x0,
                y0: bar.y1 - t1 * bar.h() - 0.5,
                x1: bar.x1,
                y1: bar.y1 - t0 * bar.h(),
            },
            value_colour(0.5 * (t0 + t1)),
            1.0,
        )?;
    }
    c.stroke_rect(bar, FRAME, 1.2 * z.s)?;
    let f = z.tick();
    for (&t, l) in ca.ticks.iter().zip(&ca.labels) {
        let y = bar.y1 - (t - lo) / (hi - lo) * bar.h();
        if y < bar.y0 - 0.5 || y > bar.y1 + 0.5 {
            continue;
        }
        c.polyline(&[(bar.x1, y), (bar.x1 + 6.0 * z.s, y)], FRAME, 1.2 * z.s)?;
        c.text(l, bar.x1 + 9.0 * z.s, y + 0.5 * CAP * f, f, Align::Left, false)?;
    }
    let m = z.margin();
    let lx = bar.x1 + 9.0 * z.s + ca.max_label_width(f) + 12.0 * z.s + ASC * z.label();
    let cy = 0.5 * (bar.y0 + bar.y1);
    let t = ca.title(v.label);
    let size = fit_size(&t, z.label(), 2.0 * (cy - m).min(c.h - m - cy), false);
    c.text_up(&t, lx, cy, size, Align::Center)
}

impl Scene for CrackScene<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, c: &Canvas<'_, DB>) -> DrawResult {
        let z = Sizes { s: SCALE };
        c.clear()?;
        let tips = self.tips();
        let win = window(&tips);
        let entries = self.entries();
        let vals = self.value_scale();
        let fr = crack_frame(&z, (c.w, c.h), self.top(&z), &win, &entries, vals.as_ref());
        let map = Map {
            r: fr.plot,
            x: win.x,
            y: win.y,
        };
        let lw = crack_width(self.cracks, fr.plot.w() / win.span().0, &z);
        for (i, rgb) in draw_order(self.colour, &tips, vals.as_ref()) {
            if let Some((a, b)) = tips[i]
                && let (Some(p), Some(q)) = (map.pt(a.0, a.1), map.pt(b.0, b.1))
            {
                c.polyline(&[p, q], rgb, lw)?;
            }
        }
        draw_frame(c, &map, &fr.xa, &fr.ya, &z)?;
        let ytw = fr.ya.max_label_width(z.tick());
        draw_axis_titles(c, &map, &fr.xa.title("x"), &fr.ya.title("y"), &z, ytw)?;

        // Right-hand column: legend (states) or colour bar (values).
        let rx = fr.plot.x1 + COLUMN_GAP * z.s;
        if !entries.is_empty() {
            draw_legend(c, &LegendGeom::new(&z), &entries, (rx, fr.plot.y0), &z, 3.0 * z.s)?;
        } else if let (Some(v), Some(ca)) = (&vals, &fr.cbar) {
            draw_colour_bar(c, rx, &fr.plot, v, ca, &z)?;
        }
        draw_title_and_letter(c, self.title, None, &map, &z)
    }
}
