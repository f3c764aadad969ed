//! Drawing in logical pixels on either `plotters` backend: rectangles, polygons, discs,
//! stroked and dashed polylines and aligned (optionally rotated) text. A [`Canvas`] scales
//! logical pixels by `k` (3 for the supersampled PNG, 4 SVG user units per pixel) and
//! rounds to the backend's integer coordinates.
//!
//! Bitmap polylines are drawn as one quad per segment plus round joins, so sharp reversals
//! (hysteresis loops) never fold; SVG polylines are single `<polyline>` paths.

use plotters::coord::Shift;
use plotters::element::{Circle, PathElement, Polygon, Rectangle};
use plotters::prelude::{DrawingArea, DrawingBackend, RGBAColor, RGBColor};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform, ShapeStyle, TextStyle};

use super::colour::Rgb;
use super::font::em_frac;
/// A point in logical pixels (x right, y down).
pub(super) type Pt = (f64, f64);
/// Outcome of a drawing call; the error is the backend's message.
pub(super) type DrawResult = Result<(), String>;

/// An axis-aligned rectangle in logical pixels, `x0 ≤ x1`, `y0 ≤ y1` (y down).
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) x1: f64,
    pub(super) y1: f64,
}

impl Rect {
    pub(super) fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub(super) fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub(super) fn contains(&self, p: Pt) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
    pub(super) fn inflate(&self, d: f64) -> Rect {
        Rect {
            x0: self.x0 - d,
            y0: self.y0 - d,
            x1: self.x1 + d,
            y1: self.y1 + d,
        }
    }
    pub(super) fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// Horizontal alignment of text at its anchor.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Align {
    Left,
    Center,
    Right,
}

/// Drawing in logical pixels; `k` device pixels per logical pixel (3 for the supersampled
/// PNG, 1 for SVG).
pub(super) struct Canvas<'a, DB: DrawingBackend> {
    pub(super) area: &'a DrawingArea<DB, Shift>,
    pub(super) k: f64,
    pub(super) svg: bool,
    /// Logical size of this canvas (a panel cell or the whole image).
    pub(super) w: f64,
    pub(super) h: f64,
}

/// A `plotters` style of colour `rgb` at opacity `alpha`, filled or stroked `width` device px.
pub(super) fn shape(rgb: Rgb, alpha: f64, filled: bool, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: RGBAColor(rgb.0, rgb.1, rgb.2, alpha),
        filled,
        stroke_width: width,
    }
}

/// A backend error as its message.
pub(super) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

impl<DB: DrawingBackend> Canvas<'_, DB> {
    /// Logical pixels to rounded device pixels (clamped far outside any image).
    pub(super) fn dev(&self, p: Pt) -> (i32, i32) {
        let c = |v: f64| (v * self.k).round().clamp(-1e7, 1e7) as i32;
        (c(p.0), c(p.1))
    }

    /// A filled rectangle.
    pub(super) fn fill_rect(&self, r: Rect, rgb: Rgb, alpha: f64) -> DrawResult {
        let (a, b) = (self.dev((r.x0, r.y0)), self.dev((r.x1, r.y1)));
        self.area
            .draw(&Rectangle::new([a, b], shape(rgb, alpha, true, 1)))
            .map_err(err)
    }

    /// The outline of rectangle `r` (a closed polyline through its four corners).
    pub(super) fn stroke_rect(&self, r: Rect, rgb: Rgb, width: f64) -> DrawResult {
        self.polyline(
            &[
                (r.x0, r.y0),
                (r.x1, r.y0),
                (r.x1, r.y1),
                (r.x0, r.y1),
                (r.x0, r.y0),
            ],
            rgb,
            width,
        )
    }

    /// Paint the whole canvas white (the background of every figure).
    pub(super) fn clear(&self) -> DrawResult {
        self.fill_rect(
            Rect {
                x0: 0.0,
                y0: 0.0,
                x1: self.w,
                y1: self.h,
            },
            (255, 255, 255),
            1.0,
        )
    }

    /// A filled polygon (nothing for fewer than 3 vertices).
    pub(super) fn polygon(&self, pts: &[Pt], rgb: Rgb, alpha: f64) -> DrawResult {
        if pts.len() < 3 {
            return Ok(());
        }
        let v: Vec<(i32, i32)> = pts.iter().map(|&p| self.dev(p)).collect();
        self.area
            .draw(&Polygon::new(v, shape(rgb, alpha, true, 1)))
            .map_err(err)
    }

    /// A filled disc of logical radius `r` (at least one device pixel).
    pub(super) fn disc(&self, c: Pt, r: f64, rgb: Rgb) -> DrawResult {
        let rad = (r * self.k).round().max(1.0) as i32;
        self.area
            .draw(&Circle::new(self.dev(c), rad, shape(rgb, 1.0, true, 1)))
            .map_err(err)
    }

    /// A stroked polyline of logical width `width` with round joins and caps.
    pub(super) fn polyline(&self, pts: &[Pt], rgb: Rgb, width: f64) -> DrawResult {
        if pts.len() < 2 {
            return Ok(());
        }
        if self.svg {
            let v: Vec<(i32, i32)> = pts.iter().map(|&p| self.dev(p)).collect();
            let w = (width * self.k).round().max(1.0) as u32;
            return self
                .area
                .draw(&PathElement::new(v, shape(rgb, 1.0, false, w)))
                .map_err(err);
        }
        // Bitmap: each segment as its own quad plus discs at the vertices. (plotters'
        // polygonised wide paths fold over themselves at sharp reversals, as in a
        // hysteresis loop; separate quads cannot.)
        let r = 0.5 * width;
        for s in pts.windows(2) {
            let (a, b) = (s[0], s[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = dx.hypot(dy);
            if len * self.k < 0.5 {
                continue;
            }
            let (nx, ny) = (-dy / len * r, dx / len * r);
            self.polygon(
                &[
                    (a.0 + nx, a.1 + ny),
                    (b.0 + nx, b.1 + ny),
                    (b.0 - nx, b.1 - ny),
                    (a.0 - nx, a.1 - ny),
                ],
                rgb,
                1.0,
            )?;
        }
        if width * self.k >= 2.5 {
            for &p in pts {
                self.disc(p, r, rgb)?;
            }
        }
        Ok(())
    }

    /// A dashed polyline: `on` px drawn, `off` px skipped, continuing across vertices.
    pub(super) fn dashed(&self, pts: &[Pt], rgb: Rgb, width: f64, on: f64, off: f64) -> DrawResult {
        for piece in dash_pieces(pts, on, off) {
            self.polyline(&piece, rgb, width)?;
        }
        Ok(())
    }

    /// Text with its baseline at `y`, horizontally aligned at `x`.
    pub(super) fn text(&self, s: &str, x: f64, y: f64, size: f64, align: Align, bold: bool) -> DrawResult {
        self.text_impl(s, x, y, size, align, bold, false, (0, 0, 0))
    }

    /// Coloured text with its baseline at `p.1`.
    pub(super) fn text_c(&self, s: &str, p: Pt, size: f64, align: Align, rgb: Rgb) -> DrawResult {
        self.text_impl(s, p.0, p.1, size, align, false, false, rgb)
    }

    /// Text reading bottom-to-top with its baseline at `x`, aligned along y at `y`
    /// (`Center`: centred at `y`).
    pub(super) fn text_up(&self, s: &str, x: f64, y: f64, size: f64, align: Align) -> DrawResult {
        self.text_impl(s, x, y, size, align, false, true, (0, 0, 0))
    }

    /// All text goes through here: baseline placement per backend, rotation, style.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn text_impl(
        &self,
        s: &str,
        x: f64,
        y: f64,
        size: f64,
        align: Align,
        bold: bool,
        up: bool,
        rgb: Rgb,
    ) -> DrawResult {
        if s.is_empty() {
            return Ok(());
        }
        // Baseline offset below the anchor for VPos::Top. Bitmap (ab_glyph): glyphs are
        // drawn with the baseline at anchor + size/2. SVG: dy = 0.76 em, and we pass a
        // size such that 1 em matches the bitmap's em (font-size = size/1.24 in plotters).
        let (dev_size, off) = if self.svg {
            let em = em_frac();
            (size * self.k * 1.24 * em, 0.76 * em * size)
        } else {
            (size * self.k, 0.5 * size)
        };
        let style = if bold { FontStyle::Bold } else { FontStyle::Normal };
        let h = match align {
            Align::Left => HPos::Left,
            Align::Center => HPos::Center,
            Align::Right => HPos::Right,
        };
        let colour = RGBColor(rgb.0, rgb.1, rgb.2);
        let mut ts = TextStyle::from(FontDesc::new(FontFamily::SansSerif, dev_size, style))
            .color(&colour)
            .pos(Pos::new(h, VPos::Top));
        let pos = if up {
            ts = ts.transform(FontTransform::Rotate270);
            self.dev((x - off, y))
        } else {
            self.dev((x, y - off))
        };
        self.area.draw_text(s, &ts, pos).map_err(err)
    }
}

/// Split a polyline into dash pieces (`on` drawn, `off` skipped, logical px).
pub(super) fn dash_pieces(pts: &[Pt], on: f64, off: f64) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    let mut drawing = true;
    let mut left = on;
    for s in pts.windows(2) {
        let (mut a, b) = (s[0], s[1]);
        let mut seg = (b.0 - a.0).hypot(b.1 - a.1);
        if drawing && cur.is_empty() {
            cur.push(a);
        }
        while seg > left {
            let t = left / seg;
            let m = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if drawing {
                cur.push(m);
                out.push(std::mem::take(&mut cur));
            } else {
                cur.push(m);
            }
            drawing = !drawing;
            seg -= left;
            left = if drawing { on } else { off };
            a = m;
        }
        left -= seg;
        if drawing {
            cur.push(b);
        }
    }
    if drawing && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dash_pieces_cover_the_on_fraction() {
        let p = dash_pieces(&[(0.0, 0.0), (100.0, 0.0)], 6.0, 4.0);
        let on: f64 = p.iter().map(|q| q[q.len() - 1].0 - q[0].0).sum();
        // 10 full periods of 6 on / 4 off; the sum of a few exact binary fractions.
        assert!((on - 60.0).abs() < 1e-9, "on length {on}");
    }
}
