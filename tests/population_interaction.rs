//! The interaction coefficient (Eq. 42) against hand values and an O(N²) brute force, its
//! exact 1/c scaling law, rescaling to a target and the intersection interval under scaling.

mod common;

use common::population::*;
use crackdamp::geometry::{Crack, CrackSet, TOUCH_TOL, segment_distance};
use crackdamp::population::{
    Centres, PopulationSpec, SizeLaw, interaction_coefficient, min_centre_distance,
    nearest_neighbour_distances, rescale_to_interaction, rescale_to_interaction_with_gap,
};
use std::f64::consts::PI;

// ---------------------------------------------------------------- Eq. (42)

#[test]
fn interaction_coefficient_matches_hand_values() {
    // Two cracks 2 apart: I = (0.5/2 + 0.25/2)/2.
    let s = CrackSet::new(vec![
        Crack::new(0.0, 0.0, 0.5, 0.0),
        Crack::new(0.0, 2.0, 0.25, 1.0),
    ])
    .unwrap();
    assert!(rel(interaction_coefficient(&s), 0.1875) < 1e-15);
    assert!(rel(min_centre_distance(&s).unwrap(), 2.0) < 1e-15);
    // Collinear centres 0, 1, 3 (a = 0.1, vertical cracks): r_min = 1, 1, 2.
    let s = CrackSet::new(
        [0.0, 1.0, 3.0]
            .iter()
            .map(|&x| Crack::new(x, 0.0, 0.1, PI / 2.0))
            .collect(),
    )
    .unwrap();
    assert!(rel(interaction_coefficient(&s), 0.25 / 3.0) < 1e-15);
    assert_eq!(nearest_neighbour_distances(&s), vec![1.0, 1.0, 2.0]);
    // A single crack has no neighbour: I = 0 by definition, no minimum distance.
    let s = CrackSet::new(vec![Crack::new(0.3, 0.4, 0.1, 0.0)]).unwrap();
    assert!(interaction_coefficient(&s).abs() < f64::MIN_POSITIVE);
    assert!(min_centre_distance(&s).is_none() && nearest_neighbour_distances(&s).is_empty());
}

#[test]
fn interaction_coefficient_matches_brute_force() {
    // Grid r_min and the reference differ by ≤ 2 ulps per term (sqrt of squares vs
    // hypot); the sums then agree to ~N ε relative — 1e-12 covers N = 2000.
    let centres = [
        Centres::Uniform,
        Centres::Thomas {
            parents: 5,
            radius: 0.03,
        },
        Centres::Matern {
            parents: 3,
            radius: 0.05,
        },
    ];
    let mut checked = 0;
    for (k, &n) in [2usize, 3, 10, 137, 2000].iter().enumerate() {
        for (m, &centres) in centres.iter().enumerate() {
            let s = PopulationSpec {
                centres,
                size_law: SizeLaw::LogNormal { cv: 0.7 },
                width: if m == 1 { 3.0 } else { 1.0 },
                height: if m == 2 { 0.5 } else { 1.0 },
                ..spec(n, 0.2 / (n as f64).sqrt())
            };
            let p = gen_ok(&s, 100 + (k * 3 + m) as u64);
            let (i_bf, d_bf) = brute_force(&p.set);
            let i = interaction_coefficient(&p.set);
            assert!(rel(i, i_bf) < 1e-12, "n={n} {centres:?}: {i} vs {i_bf}");
            assert!(rel(p.interaction, i_bf) < 1e-12);
            assert!(rel(min_centre_distance(&p.set).unwrap(), d_bf) < 1e-15);
            checked += 1;
        }
    }
    assert_eq!(checked, 15);
}

#[test]
fn interaction_scales_as_one_over_c() {
    // I(c) = I(1)/c exactly in real arithmetic; in floats each r_min carries a few ulps,
    // so 1e-13 relative.
    // Small cracks (ā = 2e-4) so that shrinking by 2 stays valid.
    let p = gen_ok(&spec(300, 2e-4), 5);
    let i1 = interaction_coefficient(&p.set);
    for c in [0.5, 0.9, 2.0, 3.7, 1e3] {
        let ic = interaction_coefficient(&scaled(&p.set, c));
        assert!(rel(ic * c, i1) < 1e-13, "c={c}: {ic} vs {i1}/c");
    }
}

#[test]
fn rescale_hits_target() {
    let p = gen_ok(&spec(200, 0.005), 9);
    let i1 = p.interaction;
    // Up-scaling targets, and one 2 % above I(1) (shrinking by 1/1.02, still valid).
    for target in [0.01, 0.1, 1.02 * i1] {
        let (s, c) = rescale_to_interaction(&p.set, target).unwrap();
        assert!(rel(interaction_coefficient(&s), target) < 1e-12, "{target}");
        assert!(rel(c, i1 / target) < 1e-15);
        // a and phi are untouched, centres multiplied by c.
        for (k, o) in s.cracks().iter().zip(p.set.cracks()) {
            assert_eq!((k.a, k.phi), (o.a, o.phi));
            assert!(rel(k.x, c * o.x) < 1e-15 || o.x.abs() < 1e-300);
        }
    }
    // Through the spec: the box is scaled by the same factor.
    let s = PopulationSpec {
        target_interaction: Some(0.1),
        width: 2.0,
        ..spec(100, 0.01)
    };
    let q = gen_ok(&s, 3);
    assert!(rel(q.interaction, 0.1) < 1e-12, "{}", q.interaction);
    assert!(rel(q.width, 2.0 * q.rescale_factor) < 1e-15 && rel(q.height, q.rescale_factor) < 1e-15);
    let (x0, y0, x1, y1) = q.set.bounding_box();
    assert!(x0 >= 0.0 && y0 >= 0.0 && x1 <= q.width && y1 <= q.height);
}

#[test]
fn rescale_into_intersection_is_a_clear_error() {
    let p = gen_ok(&spec(100, 0.01), 1);
    let e = rescale_to_interaction(&p.set, 50.0).unwrap_err().to_string();
    assert!(e.contains("intersect") && e.contains("at most I ="), "{e}");
    // The bound in the message is honest: a target 1 % above it also fails.
    let bound: f64 = e
        .split("at most I = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(bound > p.interaction && bound < 50.0);
    assert!(rescale_to_interaction(&p.set, bound * 1.01).is_err());
    // With a gap the limit is reached earlier.
    let (_, c) = rescale_to_interaction(&p.set, p.interaction * 1.05).unwrap();
    assert!(c < 1.0);
    assert!(rescale_to_interaction_with_gap(&p.set, p.interaction * 1.05, 1.0).is_err());
    // Invalid targets and a single crack.
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            rescale_to_interaction(&p.set, t)
                .unwrap_err()
                .to_string()
                .contains("> 0")
        );
    }
    let one = CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, 0.0)]).unwrap();
    let e = rescale_to_interaction(&one, 0.3).unwrap_err().to_string();
    assert!(e.contains("single crack"), "{e}");
}

#[test]
fn intersection_under_scaling_is_an_interval() {
    // The claim behind the reported bound: for a pair, the offending scales c form an
    // interval [0, c*]. Check on random pairs over a fine grid of c.
    let p = gen_ok(&spec(60, 0.05), 77);
    let c = p.set.cracks();
    for i in 0..c.len() {
        for j in (i + 1)..c.len() {
            let mut apart = false;
            for k in 1..=400 {
                let s = k as f64 / 400.0;
                let a = Crack::new(s * c[i].x, s * c[i].y, c[i].a, c[i].phi);
                let b = Crack::new(s * c[j].x, s * c[j].y, c[j].a, c[j].phi);
                let close = segment_distance(&a, &b) <= TOUCH_TOL * (a.a + b.a);
                assert!(!(apart && close), "pair {i},{j} re-intersects at c = {s}");
                apart |= !close;
            }
        }
    }
}
