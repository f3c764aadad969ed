//! The interaction coefficient of Eq. (42) and nearest-neighbour distances of centres,
//! expected O(N) by a bucket grid, computed on coordinates divided by a power of two
//! ([`crate::geometry::length_scale`]) so that any units give the same bits and no square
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
    let l = crate::geometry::length_scale(set.cracks());
    if set.len() < 2 {
        return (Vec::new(), l);
    }
    let inv = 1.0 / l;
    let cracks = set.cracks();
    // The scaled centres, computed where they are read (no coordinate array beside the
    // grid's own slot-ordered copy).
    let point = |k: usize| (cracks[k].x * inv, cracks[k].y * inv);
    let (xmin, ymin, xmax, ymax) = (0..cracks.len())
        .map(point)
        .fold((f64::MAX, f64::MAX, f64::MIN, f64::MIN), |b, p| {
            (b.0.min(p.0), b.1.min(p.1), b.2.max(p.0), b.3.max(p.1))
        });
    let (w, h) = (xmax - xmin, ymax - ymin);
    let n = cracks.len() as f64;
    // About one point per cell; for collinear centres (zero area) a 1-D spacing.
    let cell = if w * h > 0.0 {
        (w * h / n).sqrt()
    } else {
        w.max(h) / n
    };
    let grid = Grid::from_points(cracks.len(), point, cell);
    // One search for all points, in the grid's slot order (row-major cells).
    (grid.nearest_distances(), l)
}

/// Interaction coefficient of Eq. (42):
/// $$ \mathcal{I} = \frac{1}{N} \sum_{j=1}^N \frac{a_j}{r_j^{\min}}, $$
/// `r_j^min` the distance from the centre of crack `j` to the nearest other centre.
///
/// For `N = 1` there is no neighbour and no interaction: we define `I = 0` (the limit of
/// Eq. (42) as the other cracks recede to infinity). Centres of a valid [`CrackSet`] are
/// distinct (two cracks sharing a centre intersect), so every `r_j^min > 0` and `I` is finite.
/// Expected O(N) via [`crate::spatial::Grid::nearest_distances`].
pub fn interaction_coefficient(set: &CrackSet) -> f64 {
    neighbour_summary(set).interaction
}

/// Smallest centre-to-centre distance of the set, `min_j r_j^min`; `None` for `N = 1`.
pub fn min_centre_distance(set: &CrackSet) -> Option<f64> {
    neighbour_summary(set).min_centre_distance
}

/// The two summaries of the nearest-neighbour distances `r_j^min` that `crackdamp info`
/// prints, from one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourSummary {
    /// The interaction coefficient `I` of Eq. (42) ([`interaction_coefficient`]).
    pub interaction: f64,
    /// `min_j r_j^min` ([`min_centre_distance`]); `None` for `N = 1`.
    pub min_centre_distance: Option<f64>,
}

/// [`interaction_coefficient`] and [`min_centre_distance`] from a single
/// nearest-neighbour search (the same bits as the two calls). Expected O(N).
pub fn neighbour_summary(set: &CrackSet) -> NeighbourSummary {
    let (r, l) = nearest_scaled(set);
    if r.is_empty() {
        return NeighbourSummary {
            interaction: 0.0,
            min_centre_distance: None,
        };
    }
    // a / r with both in the unit L (exact scaling): no overflow for huge lengths.
    let inv = 1.0 / l;
    let interaction = set
        .cracks()
        .iter()
        .zip(&r)
        .map(|(c, r)| (c.a * inv) / r)
        .sum::<f64>()
        / set.len() as f64;
    NeighbourSummary {
        interaction,
        min_centre_distance: r.iter().map(|r| r * l).reduce(f64::min),
    }
}
