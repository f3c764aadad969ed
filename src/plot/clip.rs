//! Clipping pixel geometry to the plot rectangle: Liang–Barsky for segments and
//! polylines with gaps, Sutherland–Hodgman for the band polygons. Both are linear in the
//! number of vertices.

use super::canvas::{Pt, Rect};
/// Liang–Barsky: parameter interval of segment a→b inside `r`.
pub(super) fn clip_segment(a: Pt, b: Pt, r: &Rect) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p.abs() < 1e-12 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    Some((t0, t1))
}

/// The point at parameter `t` on the segment a→b.
pub(super) fn lerp(a: Pt, b: Pt, t: f64) -> Pt {
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

/// Clip a polyline with gaps (`None`) to `r`; returns the visible pieces.
pub(super) fn clip_polyline(pts: &[Option<Pt>], r: &Rect) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    let flush = |cur: &mut Vec<Pt>, out: &mut Vec<Vec<Pt>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in pts.windows(2) {
        match (w[0], w[1]) {
            (Some(a), Some(b)) => match clip_segment(a, b, r) {
                Some((t0, t1)) => {
                    if t0 > 0.0 || cur.is_empty() {
                        flush(&mut cur, &mut out);
                        cur.push(lerp(a, b, t0));
                    }
                    cur.push(lerp(a, b, t1));
                    if t1 < 1.0 {
                        flush(&mut cur, &mut out);
                    }
                }
                None => flush(&mut cur, &mut out),
            },
            _ => flush(&mut cur, &mut out),
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Sutherland–Hodgman clip of a polygon to `r`.
pub(super) fn clip_polygon(poly: &[Pt], r: &Rect) -> Vec<Pt> {
    let mut pts = poly.to_vec();
    // (inside test, intersection) for the four edges.
    type Edge = (fn(Pt, &Rect) -> bool, fn(Pt, Pt, &Rect) -> Pt);
    let edges: [Edge; 4] = [
        (
            |p, r| p.0 >= r.x0,
            |a, b, r| lerp(a, b, (r.x0 - a.0) / (b.0 - a.0)),
        ),
        (
            |p, r| p.0 <= r.x1,
            |a, b, r| lerp(a, b, (r.x1 - a.0) / (b.0 - a.0)),
        ),
        (
            |p, r| p.1 >= r.y0,
            |a, b, r| lerp(a, b, (r.y0 - a.1) / (b.1 - a.1)),
        ),
        (
            |p, r| p.1 <= r.y1,
            |a, b, r| lerp(a, b, (r.y1 - a.1) / (b.1 - a.1)),
        ),
    ];
    for (inside, cut) in edges {
        if pts.is_empty() {
            break;
        }
        let input = std::mem::take(&mut pts);
        let mut prev = input[input.len() - 1];
        for &p in &input {
            match (inside(p, r), inside(prev, r)) {
                (true, true) => pts.push(p),
                (true, false) => {
                    pts.push(cut(prev, p, r));
                    pts.push(p);
                }
                (false, true) => pts.push(cut(prev, p, r)),
                (false, false) => {}
            }
            prev = p;
        }
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside_part() {
        let r = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let pieces = clip_polyline(&[Some((-5.0, 5.0)), Some((5.0, 5.0)), Some((15.0, 5.0))], &r);
        assert_eq!(pieces.len(), 1);
        assert!((pieces[0][0].0 - 0.0).abs() < 1e-12 && (pieces[0][2].0 - 10.0).abs() < 1e-12);
        let poly = clip_polygon(&[(-5.0, -5.0), (15.0, -5.0), (15.0, 5.0), (-5.0, 5.0)], &r);
        // Shoelace area of the clipped 10 × 5 rectangle; all coordinates are small
        // integers, so only rounding in the cut parameters (≈ 1e-15) separates it from 50.
        let area: f64 = (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            .abs()
            / 2.0;
        assert!((area - 50.0).abs() < 1e-9, "clipped area {area}");
    }
}
