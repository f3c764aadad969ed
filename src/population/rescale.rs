//! Rescaling a set to a target interaction coefficient (Section 5.1): centres scaled by
//! `c`, `I → I/c`; O(N) plus a bisection on the offending pair.

use super::{interaction_coefficient, positive};
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet, first_close_pair, segment_distance, touch_distance};

/// The set with every centre multiplied by `c` (scaling about the origin; `a`, `phi` kept),
/// not validated.
fn scaled_cracks(set: &CrackSet, c: f64) -> Vec<Crack> {
    set.cracks()
        .iter()
        .map(|k| Crack::new(c * k.x, c * k.y, k.a, k.phi))
        .collect()
}

/// Rescale a set to a target interaction coefficient (Section 5.1): multiply every centre
/// coordinate by `c = I(1)/target` about the origin (so a box `[0,W]×[0,H]` becomes
/// `[0,cW]×[0,cH]`), keeping `a` and `phi`. Every `r^min` scales by `c`, so `I(c) = I(1)/c`
/// (exactly in real arithmetic; to a few ulps in floating point). Returns the set and `c`.
///
/// Errors: `target` not finite and > 0; `N = 1` (I = 0 whatever the scale); and scaling
/// down (`c < 1`) that makes cracks intersect or touch — the message names the pair and the
/// largest target this pair allows.
pub fn rescale_to_interaction(set: &CrackSet, target: f64) -> Result<(CrackSet, f64), InputError> {
    rescale_to_interaction_with_gap(set, target, 0.0)
}

/// [`rescale_to_interaction`], also rejecting a result with two segments closer than `gap`
/// (absolute length, ≥ 0; the cracks keep their size, so `gap` is not scaled).
pub fn rescale_to_interaction_with_gap(
    set: &CrackSet,
    target: f64,
    gap: f64,
) -> Result<(CrackSet, f64), InputError> {
    positive("target_interaction", target)?;
    if !(gap.is_finite() && gap >= 0.0) {
        return Err(InputError::invalid(
            "gap",
            format!("must be finite and ≥ 0, got {gap}"),
        ));
    }
    let i1 = interaction_coefficient(set);
    if set.len() < 2 {
        return Err(InputError::invalid(
            "target_interaction",
            format!("a single crack has I = 0 (no neighbour) at every scale; cannot reach I = {target}"),
        ));
    }
    let c = i1 / target;
    let cracks = scaled_cracks(set, c);
    if let Some((i, j)) = first_close_pair(&cracks, gap) {
        let cij = critical_scale(&set.cracks()[i], &set.cracks()[j], gap, c);
        let what = if gap > 0.0 {
            format!("come closer than the gap {gap}")
        } else {
            "intersect or touch".to_string()
        };
        return Err(InputError::invalid(
            "target_interaction",
            format!(
                "reaching I = {target} from I = {i1} needs the centres scaled by c = {c}, which makes \
                 cracks {i} and {j} (0-based) {what}; they stay apart only for c > {cij}, so this set \
                 reaches at most I = {} — choose a smaller target I",
                i1 / cij
            ),
        ));
    }
    Ok((CrackSet::new(cracks)?, c))
}

/// Smallest scale `c*` above which cracks `p`, `q` (centres scaled by `c`) are farther apart
/// than `max(gap, TOUCH_TOL (a_p + a_q))`, given that they are not at `c_fail`. The set of
/// offending `c` is an interval `[0, c*]`: the offsets `c d` with `d = z_q − z_p` that bring
/// the segments within a distance `g` form the convex, origin-symmetric set
/// `{s e_p − t e_q} ⊕ disc(g)`, which a ray from the origin leaves once. Bisection to 1e-15.
fn critical_scale(p: &Crack, q: &Crack, gap: f64, c_fail: f64) -> f64 {
    let thr = touch_distance(p, q, gap);
    let close = |c: f64| {
        let (pp, qq) = (
            Crack::new(c * p.x, c * p.y, p.a, p.phi),
            Crack::new(c * q.x, c * q.y, q.a, q.phi),
        );
        segment_distance(&pp, &qq) <= thr
    };
    let d = (q.x - p.x).hypot(q.y - p.y);
    let mut lo = c_fail;
    let mut hi = (p.a + q.a + thr) / d * 1.01 + c_fail;
    while close(hi) {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if close(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn critical_scale_of_collinear_pair() {
        // Collinear unit cracks at centre distance 4: they touch when 4 c = 2, c* = 0.5.
        let p = Crack::new(0.0, 0.0, 1.0, 0.0);
        let q = Crack::new(4.0, 0.0, 1.0, 0.0);
        let c = critical_scale(&p, &q, 0.0, 0.1);
        assert!((c - 0.5).abs() < 1e-9, "{c}");
        // With gap 1: 4 c − 2 = 1, c* = 0.75.
        let c = critical_scale(&p, &q, 1.0, 0.1);
        assert!((c - 0.75).abs() < 1e-12, "{c}");
    }
}
