//! The interaction coefficient of Eq. (42) and nearest-neighbour distances of centres,
//! expected O(N) by a bucket grid, computed on coordinates divided by a power of two
//! ([`crate::numerics::length_scale`]) so that any units give the same bits and no square
//! overflows.

use crate::geometry::CrackSet;
use crate::spatial::Grid;

/// Distances from each crack centre to the nearest other centre, `r_j^min` of Eq. (42),
/// in crack order. Empty for a single crack (no neighbour). Expected O(N) (grid).
pub fn nearest_neighbour_distances(set: &CrackSet) -> Vec<f64> {
    let (r, l) = nearest_scaled(set);
    r.into_iter().map(|r| r * l).collect()
}

/// `r_j^min / L` and the length unit `L` (a power of two, so the scaling is exact).
fn nearest_scaled(set: &CrackSet) -> (Vec<f64>, f64) {
    let l = crate::numerics::length_scale(set.cracks());
    if set.len() < 2 {
        return (Vec::new(), l);
    }
    let inv = 1.0 / l;
    let pts: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.x * inv, c.y * inv)).collect();
    let (xmin, ymin, xmax, ymax) = pts.iter().fold((f64::MAX, f64::MAX, f64::MIN, f64::MIN), |b, p| {
        (b.0.min(p.0), b.1.min(p.1), b.2.max(p.0), b.3.max(p.1))
    });
    let (w, h) = (xmax - xmin, ymax - ymin);
    let n = pts.len() as f64;
    // About one point per cell; for collinear centres (zero area) a 1-D spacing.
    let cell = if w * h > 0.0 {
        (w * h / n).sqrt()
    } else {
        w.max(h) / n
    };
    let grid = Grid::new(&pts, cell);
    // Query in row-major cell order rather than crack order: neighbouring queries then
    // touch the same cells, which keeps a large grid in cache (3-4× faster at N = 10^5).
    // The result does not depend on the query order.
    let h = grid.cell_size();
    let mut order: Vec<(u64, u32)> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (row, col) = (((p.1 - ymin) / h) as u64, ((p.0 - xmin) / h) as u64);
            ((row << 32) | col.min(u32::MAX as u64), i as u32)
        })
        .collect();
    order.sort_unstable();
    let mut r = vec![0.0; pts.len()];
    for (_, i) in order {
        let i = i as usize;
        r[i] = grid
            .nearest_other(i)
            .expect("a grid over >= 2 points always has a nearest other point")
            .1;
    }
    (r, l)
}

/// Interaction coefficient of Eq. (42):
/// $$ \mathcal{I} = \frac{1}{N} \sum_{j=1}^N \frac{a_j}{r_j^{\min}}, $$
/// `r_j^min` the distance from the centre of crack `j` to the nearest other centre.
///
/// For `N = 1` there is no neighbour and no interaction: we define `I = 0` (the limit of
/// Eq. (42) as the other cracks recede to infinity). Centres of a valid [`CrackSet`] are
/// distinct (two cracks sharing a centre intersect), so every `r_j^min > 0` and `I` is finite.
/// Expected O(N) via [`crate::spatial::Grid::nearest_other`].
pub fn interaction_coefficient(set: &CrackSet) -> f64 {
    let (r, l) = nearest_scaled(set);
    if r.is_empty() {
        return 0.0;
    }
    // a / r with both in the unit L (exact scaling): no overflow for huge lengths.
    let inv = 1.0 / l;
    set.cracks()
        .iter()
        .zip(&r)
        .map(|(c, r)| (c.a * inv) / r)
        .sum::<f64>()
        / set.len() as f64
}

/// Smallest centre-to-centre distance of the set, `min_j r_j^min`; `None` for `N = 1`.
pub fn min_centre_distance(set: &CrackSet) -> Option<f64> {
    nearest_neighbour_distances(set).into_iter().reduce(f64::min)
}
