//! The uncoupled model on crack sets (Appendix A, Eq. 44 summed per crack): W* invariance
//! under the units and the material, W as the sum of the per-crack closed forms, the
//! closed-form thresholds λ_u and λ_zd on one crack and their bracketing of zero
//! dissipation on random sets, the notes of null thresholds, per-node thresholds against
//! their definition, independence of the thread count, and units far outside 1e±75 giving
//! the same W* (or an input error naming p0, never inf or 0).

use approx::assert_relative_eq;
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::uncoupled::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ------------------------------------------------------------------------------------
// Crack sets
// ------------------------------------------------------------------------------------

/// `n × n` cracks on a grid of pitch 3 with `a ≤ 1.2` (never intersecting), random φ.
fn grid_set(seed: u64, n: usize) -> CrackSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            v.push(Crack::new(
                3.0 * i as f64,
                3.0 * j as f64,
                rng.random_range(0.3..1.2),
                rng.random_range(-3.2..3.2),
            ));
        }
    }
    CrackSet::new(v).unwrap()
}

fn random_stress(rng: &mut ChaCha8Rng) -> Stress {
    Stress::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
}

/// W* = W μ / ((κ+1) p0² ā²) is independent of μ, ν, plane and p0, while W itself scales
/// as p0² (κ+1)/μ; W ≥ 0 per crack; the total is the sum of Eq. (44) per crack.
#[test]
fn w_star_invariance_and_sum() {
    let set = grid_set(5, 6);
    let s0 = Stress::new(-1.0, 0.2, -0.8);
    let s1 = Stress::new(0.3, 0.9, -0.2);
    let mats = [
        Material::new(1.0, 0.25, Plane::Strain).unwrap(),
        Material::new(7.3, 0.1, Plane::Stress).unwrap(),
        Material::new(0.02, 0.45, Plane::Strain).unwrap(),
    ];
    let reference = dissipation(
        &set,
        &mats[0],
        &LoadCase {
            friction: 0.6,
            s0,
            s1,
            p0: 1.0,
        },
        0.8,
    )
    .unwrap();
    assert!(reference.w_total > 0.0);
    let slipping = reference.branches.iter().filter(|b| b.slips()).count();
    assert!(
        slipping >= 5 && slipping < set.len(),
        "want a mix, got {slipping} slipping"
    );
    for m in &mats {
        for p0 in [1.0, 3.7, 0.01] {
            let r = dissipation(
                &set,
                m,
                &LoadCase {
                    friction: 0.6,
                    s0,
                    s1,
                    p0,
                },
                0.8,
            )
            .unwrap();
            assert_relative_eq!(r.w_star, reference.w_star, max_relative = 1e-13);
            let expect =
                reference.w_total * p0 * p0 * (m.kappa() + 1.0) / m.mu / (mats[0].kappa() + 1.0) * mats[0].mu;
            assert_relative_eq!(r.w_total, expect, max_relative = 1e-13);
            assert_eq!(r.branches, reference.branches);
            // Thresholds are ratios of forces: independent of the material, and of p0 up
            // to the round-off of scaling the stresses before Eq. (40).
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-14 * a.abs().max(b.abs()),
                (None, None) => true,
                _ => false,
            };
            assert!(close(r.lambda_uncoupled, reference.lambda_uncoupled));
            assert!(close(
                r.lambda_zero_dissipation,
                reference.lambda_zero_dissipation
            ));
            assert!(r.per_crack.iter().all(|w| *w >= 0.0));
            let direct: f64 = r.per_crack.iter().sum();
            assert_relative_eq!(direct, r.w_total, max_relative = 1e-14);
        }
    }
}

/// Single crack under S0 = {−1, 0, −1}, S1 = {0, 1, 0} (pure shear amplitude).
/// Hand derivation: with normal n = (−sin φ, cos φ) and tangent t = (cos φ, sin φ),
/// S1 n = (cos φ, −sin φ), so σ_nn = −sin 2φ and σ_tn = cos 2φ; Eqs. (2), (8) give
/// P1 = −2a σ_nn = 2a sin 2φ, Q1 = −2a σ_tn = −2a cos 2φ, and S0 gives P0 = 2a. Hence
/// λ_u = min(f P0/|Q1|, P0/|P1|) = f / max(f |sin 2φ|, |cos 2φ|), and
/// λ_zd = ∞ if |cos 2φ| ≤ f |sin 2φ| (it opens before it can slip), else f / |cos 2φ|.
#[test]
fn single_crack_closed_form_thresholds() {
    let mat = Material::default();
    let f = 0.6;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut finite_zd, mut infinite_zd) = (0, 0);
    for _ in 0..300 {
        let phi = rng.random_range(-3.2..3.2);
        let a = rng.random_range(0.1..3.0);
        let set = CrackSet::new(vec![Crack::new(0.3, -0.2, a, phi)]).unwrap();
        let s0 = Stress::new(-1.0, 0.0, -1.0);
        let s1 = Stress::new(0.0, 1.0, 0.0);
        let r = dissipation(
            &set,
            &mat,
            &LoadCase {
                friction: f,
                s0,
                s1,
                p0: 1.0,
            },
            1.0,
        )
        .unwrap();
        let (s2, c2) = (2.0 * phi).sin_cos();
        let lu = f / (f * s2.abs()).max(c2.abs());
        assert_relative_eq!(r.lambda_uncoupled.unwrap(), lu, max_relative = 1e-13);
        let l = crack_loads(&set, &LoadCase::new(f, s0, s1))[0];
        assert_relative_eq!(l.p0, 2.0 * a, max_relative = 1e-14);
        assert_relative_eq!(l.p1, 2.0 * a * s2, epsilon = 1e-14 * a);
        assert_relative_eq!(l.q1, -2.0 * a * c2, epsilon = 1e-14 * a);
        // Stay away from |cos 2φ| = f |sin 2φ| where the classification is round-off.
        let margin = (c2.abs() - f * s2.abs()) / (c2.abs() + f * s2.abs());
        if margin < -1e-9 {
            assert_eq!(r.lambda_zero_dissipation, None);
            assert!(!r.notes.is_empty());
            infinite_zd += 1;
        } else if margin > 1e-9 {
            let lz = r.lambda_zero_dissipation.unwrap();
            assert_relative_eq!(lz, f / c2.abs(), max_relative = 1e-13);
            assert_relative_eq!(lz, lu, max_relative = 1e-13);
            finite_zd += 1;
        }
    }
    assert!(finite_zd > 50 && infinite_zd > 50, "{finite_zd} {infinite_zd}");
}

/// Thresholds on random crack sets and loads: W = 0 just below both, W > 0 just above
/// λ_zd, λ_zd ≥ λ_u, and just above λ_u either W > 0 or a crack has lost complete contact
/// without slipping (then λ_u < λ_zd). A scan of [0, λ_zd) finds no dissipation (the
/// closed form is the *largest* such λ, not merely a local one).
#[test]
fn thresholds_bracket_zero_dissipation() {
    let mat = Material::default();
    let mut rng = ChaCha8Rng::seed_from_u64(123);
    let (mut equal, mut strict) = (0, 0);
    for trial in 0..120 {
        let set = grid_set(1000 + trial, 3);
        let f = rng.random_range(0.1..1.2);
        // Compressive mean load (all P0 > 0) most of the time, arbitrary otherwise.
        let s0 = if trial % 4 == 0 {
            random_stress(&mut rng)
        } else {
            let c = rng.random_range(0.5..2.0);
            let d = rng.random_range(-0.3..0.3) * c;
            Stress::new(-c + d, rng.random_range(-0.2..0.2) * c, -c - d)
        };
        let s1 = random_stress(&mut rng);
        let w_at = |l: f64| {
            dissipation(
                &set,
                &mat,
                &LoadCase {
                    friction: f,
                    s0,
                    s1,
                    p0: 1.0,
                },
                l,
            )
            .unwrap()
        };
        let r = w_at(1.0);
        let lu = r.lambda_uncoupled.expect("S1 ≠ 0 loads some crack");
        match r.lambda_zero_dissipation {
            None => {
                assert!(w_at(1e3 * lu.max(1.0)).w_total == 0.0);
            }
            Some(lz) => {
                assert!(lz >= lu, "lz {lz} < lu {lu}");
                assert!(w_at(lz * (1.0 - 1e-9)).w_total == 0.0);
                let lz_up = if lz > 0.0 { lz * (1.0 + 1e-6) } else { 1e-6 };
                assert!(
                    w_at(lz_up).w_total > 0.0,
                    "trial {trial}: no dissipation above lz = {lz}"
                );
                for i in 0..50 {
                    assert!(w_at(lz * i as f64 / 50.0).w_total == 0.0);
                }
                if (lz - lu).abs() <= 1e-15 * lz {
                    equal += 1;
                }
            }
        }
        assert!(w_at(lu * (1.0 - 1e-9)).w_total == 0.0);
        let above = w_at(if lu > 0.0 { lu * (1.0 + 1e-6) } else { 1e-9 });
        if above.w_total == 0.0 {
            strict += 1;
            assert!(r.lambda_zero_dissipation.is_none_or(|lz| lz > lu));
            // Some crack lost complete contact (opens) without slipping.
            assert!(
                above
                    .branches
                    .iter()
                    .any(|b| matches!(b, Branch::StickSeparating | Branch::AlwaysOpen)),
                "{:?}",
                above.branches
            );
        } else {
            assert!(above.branches.iter().any(|b| b.slips()));
        }
    }
    eprintln!("thresholds: {equal} trials with λ_zd = λ_u, {strict} with W = 0 just above λ_u");
    assert!(equal > 20 && strict > 5, "{equal} {strict}");
}

#[test]
fn null_thresholds_have_notes() {
    let set = grid_set(3, 2);
    let mat = Material::default();
    let s0 = Stress::new(-1.0, 0.0, -1.0);
    // No amplitude: both infinite.
    let r = dissipation(
        &set,
        &mat,
        &LoadCase {
            friction: 0.5,
            s0,
            s1: Stress::default(),
            p0: 1.0,
        },
        2.0,
    )
    .unwrap();
    assert!(r.w_total == 0.0 && r.lambda_uncoupled.is_none() && r.lambda_zero_dissipation.is_none());
    assert!(r.notes.iter().any(|n| n.contains("lambda_uncoupled is infinite")));
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("lambda_zero_dissipation is infinite"))
    );
    // f = 0: no dissipation, λ_u = 0 (any shear slips), λ_zd infinite.
    let s1 = Stress::new(0.0, 1.0, 0.0);
    let r = dissipation(
        &set,
        &mat,
        &LoadCase {
            friction: 0.0,
            s0,
            s1,
            p0: 1.0,
        },
        2.0,
    )
    .unwrap();
    assert!(r.w_total == 0.0);
    assert_eq!(r.lambda_uncoupled, Some(0.0));
    assert!(r.lambda_zero_dissipation.is_none());
    assert!(r.notes.iter().any(|n| n.contains("f = 0")));
    assert!(r.notes.iter().any(|n| n.contains("lambda_uncoupled = 0: f = 0")));
    // Tensile mean load: P0 < 0 on every crack → λ_u = 0 with a note.
    let r = dissipation(
        &set,
        &mat,
        &LoadCase::new(0.5, Stress::new(1.0, 0.0, 1.0), s1),
        0.1,
    )
    .unwrap();
    assert_eq!(r.lambda_uncoupled, Some(0.0));
    assert!(r.notes.iter().any(|n| n.contains("P0 <= 0")));
    assert!(r.w_total == 0.0, "λ = 0.1 < −P0/|P1|: still always open");
    // Invalid inputs: (friction, p0, λ) each out of range or not finite.
    for (friction, p0, lambda) in [
        (-0.1, 1.0, 1.0),
        (f64::NAN, 1.0, 1.0),
        (0.5, 1.0, -1.0),
        (0.5, 1.0, f64::INFINITY),
        (0.5, 0.0, 1.0),
    ] {
        let case = LoadCase { friction, s0, s1, p0 };
        assert!(
            dissipation(&set, &mat, &case, lambda).is_err(),
            "f {friction}, p0 {p0}, λ {lambda}"
        );
    }
}

/// Per-node thresholds against the definition, node by node, including P0 ≤ 0.
#[test]
fn node_thresholds_match_definition() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..500 {
        let f = rng.random_range(0.0..1.2);
        let p0 = rng.random_range(-1.0..2.0);
        let p1 = rng.random_range(-2.0..2.0);
        let q1 = rng.random_range(-2.0..2.0);
        let lu = node_lambda_uncoupled(f, p0, p1, q1);
        let lz = node_lambda_zero_dissipation(f, p0, p1, q1);
        assert!(lz >= lu);
        let w = |l: f64| eq44(f, 1.0, p0, l * p1, l * q1);
        if lu.is_finite() && lu > 0.0 {
            let b = branch(f, p0, lu * (1.0 - 1e-9) * p1, lu * (1.0 - 1e-9) * q1);
            assert_eq!(b, Branch::ShakedownClosed, "closed and stuck below λ_u");
            let b = branch(f, p0, lu * (1.0 + 1e-6) * p1, lu * (1.0 + 1e-6) * q1);
            assert_ne!(b, Branch::ShakedownClosed, "no longer closed and stuck above λ_u");
        }
        if lz.is_finite() {
            assert!(w(lz * (1.0 - 1e-9)) == 0.0);
            let up = if lz > 0.0 { lz * (1.0 + 1e-6) } else { 1e-6 };
            assert!(w(up) > 0.0, "f {f} p0 {p0} p1 {p1} q1 {q1} lz {lz}");
        } else {
            for l in [0.5, 1.0, 10.0, 1e6] {
                assert!(w(l) == 0.0);
            }
        }
    }
}

/// The parallel sum does not depend on the number of threads (bitwise).
#[test]
fn thread_count_does_not_change_results() {
    let set = grid_set(77, 70); // 4900 cracks: above the parallel threshold
    let mat = Material::default();
    let s0 = Stress::new(-1.0, 0.1, -0.7);
    let s1 = Stress::new(0.4, 0.8, 0.1);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                dissipation(
                    &set,
                    &mat,
                    &LoadCase {
                        friction: 0.5,
                        s0,
                        s1,
                        p0: 1.0,
                    },
                    0.9,
                )
                .unwrap()
            })
    };
    let r1 = run(1);
    assert!(r1.w_total > 0.0);
    for t in [2, 3, 4] {
        let r = run(t);
        assert_eq!(r.w_total.to_bits(), r1.w_total.to_bits());
        assert!(
            r.per_crack
                .iter()
                .zip(&r1.per_crack)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(r, r1);
    }
}

/// Units far outside 1e±75: p0 = 1e200 with μ = 1e250 has a representable W ≈ 1e150
/// although every force squared (1e400) overflows; W* must equal the μ = p0 = 1 value
/// (the sum is non-dimensional, so only the rounding of k and the scaled lengths differ:
/// 1e-12 relative). Before, W was inf and W* NaN. A W that is itself outside the f64 range
/// is an input error naming p0, never inf or 0.
#[test]
fn extreme_units_give_the_same_w_star_or_an_error() {
    let set = grid_set(4, 3);
    let case = LoadCase::new(0.4, Stress::new(-1.0, 0.2, -0.6), Stress::new(0.1, 1.0, 0.0));
    let base = dissipation(&set, &Material::default(), &case, 1.3).unwrap();
    assert!(base.w_star > 0.0);
    let big = Material::new(1e250, 0.25, Plane::Strain).unwrap();
    let r = dissipation(&set, &big, &case.with_p0(1e200), 1.3).unwrap();
    assert!(
        (r.w_star / base.w_star - 1.0).abs() < 1e-12,
        "{} {}",
        r.w_star,
        base.w_star
    );
    assert!(r.w_total.is_finite() && r.w_total > 1e140, "{}", r.w_total);
    assert_eq!(r.branches, base.branches);
    let e = dissipation(&set, &Material::default(), &case.with_p0(1e200), 1.3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("p0") && e.contains("outside the range"), "{e}");
    let e = dissipation(&set, &big, &case.with_p0(1e-200), 1.3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("p0"), "{e}");
}
