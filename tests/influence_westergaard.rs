//! The Kachanov stiffness (`src/influence.rs`) against the Westergaard field: the truth
//! itself solves the crack boundary-value problem (face tractions, equilibrium,
//! compatibility, decay), `pair_exact` equals its quadrature, and the far field (Eq. 39)
//! has an error falling as (a/r)^4 and a switch costing below 1e-12 k.
//!
//! Sign conventions (errata): `P_j = -∫ σ_y'y' ds`, `Q_j = -∫ σ_x'y' ds` in crack j's frame;
//! face pressure `p̂ = k w_i / (2 a_i)`, face shear `q̂ = k v_i / (2 a_i)` (Eq. 9).

mod common;

use common::westergaard::*;
use crackdamp::geometry::Crack;
use crackdamp::influence::{FAR_FIELD_TOL, far_field_ok, pair, pair_exact, pair_far_field};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

// ---------------------------------------------------------------------------------------
// 0. The truth itself solves the right boundary-value problem.
// ---------------------------------------------------------------------------------------

/// The Westergaard fields satisfy: face tractions `σyy = -1, σxy = 0` (mode I) and
/// `σxy = -1, σyy = 0` (mode II) on both faces; equilibrium and compatibility
/// (`∇²(σxx + σyy) = 0`) off the crack; decay like `(a/r)²` at infinity. With the
/// square-root tip behaviour these fix the solution uniquely.
#[test]
fn westergaard_field_solves_the_crack_problem() {
    let a = 0.7;
    // Faces: y = ±1e-10 a; the y Z' terms there are O(1e-10 (a/√(a²-x²))³) ≤ 1e-7 for
    // |x| ≤ 0.95 a, so 1e-6 tests the traction to far better than any sign/factor slip.
    for k in 0..41 {
        let x = a * (-0.95 + 1.9 * k as f64 / 40.0);
        for y in [1e-10 * a, -1e-10 * a] {
            let z = C64::new(x, y);
            let s1 = westergaard(z, a, 1);
            let s2 = westergaard(z, a, 2);
            assert!(
                (s1[1] + 1.0).abs() < 1e-6 && s1[2].abs() < 1e-6,
                "mode I face {x} {y}: {s1:?}"
            );
            assert!(
                (s2[2] + 1.0).abs() < 1e-6 && s2[1].abs() < 1e-6,
                "mode II face {x} {y}: {s2:?}"
            );
        }
    }
    // Ahead of the tips on y = 0 there is no shear (mode I) / no normal stress (mode II).
    for x in [1.01 * a, 3.0 * a, -1.5 * a] {
        let z = C64::new(x, 0.0);
        assert!(westergaard(z, a, 1)[2].abs() < 1e-15);
        assert!(westergaard(z, a, 2)[1].abs() < 1e-15);
    }
    // Decay: |σ| r² / a² stays bounded (→ 1/2-ish) at r = 1e3..1e6 a.
    for r in [1e3, 1e4, 1e6] {
        for th in [0.3, 1.7, 2.9, -2.2] {
            let z = C64::from_polar(r * a, th);
            for mode in [1, 2] {
                let s = westergaard(z, a, mode);
                let m = s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(m * r * r < 2.0, "no decay at r={r}: {s:?}");
            }
        }
    }
    // Equilibrium and compatibility by central differences, h = 1e-3 a, at points a
    // distance `dist >= 0.3 a` from the crack. A field of size `scale` varying on the length
    // `dist` has first derivatives ~ scale/dist and a Laplacian ~ scale/dist²; the central
    // differences err by O((h/dist)²) ≈ 1e-5 of that (rounding: 1e-16 / (h/dist)² ≈ 1e-10),
    // so residuals below 1e-3 of those sizes mean the identities hold, while any slip in a
    // sign or factor would leave O(1) residuals.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let h = 1e-3 * a;
    let (mut n, mut worst): (usize, f64) = (0, 0.0);
    while n < 200 {
        let z = C64::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let dist = if z.re.abs() <= a {
            z.im.abs()
        } else {
            ((z.re.abs() - a).powi(2) + z.im * z.im).sqrt()
        };
        if dist < 0.3 * a {
            continue;
        }
        n += 1;
        for mode in [1, 2] {
            let f = |dx: f64, dy: f64| westergaard(z + C64::new(dx, dy), a, mode);
            let (xp, xm, yp, ym, c) = (f(h, 0.0), f(-h, 0.0), f(0.0, h), f(0.0, -h), f(0.0, 0.0));
            let dxs = |k: usize| (xp[k] - xm[k]) / (2.0 * h);
            let dys = |k: usize| (yp[k] - ym[k]) / (2.0 * h);
            let scale = c.iter().fold(1e-3f64, |m, x| m.max(x.abs()));
            // ∂σxx/∂x + ∂σxy/∂y = 0, ∂σxy/∂x + ∂σyy/∂y = 0.
            let tol1 = 1e-3 * scale / dist;
            assert!(
                (dxs(0) + dys(2)).abs() < tol1,
                "equilibrium x, mode {mode}, z={z}"
            );
            assert!(
                (dxs(2) + dys(1)).abs() < tol1,
                "equilibrium y, mode {mode}, z={z}"
            );
            let tr = |s: [f64; 3]| s[0] + s[1];
            let lap = (tr(xp) + tr(xm) + tr(yp) + tr(ym) - 4.0 * tr(c)) / (h * h);
            let tol2 = 1e-3 * scale / (dist * dist);
            assert!(lap.abs() < tol2, "compatibility, mode {mode}, z={z}: {lap}");
            worst = worst
                .max((dxs(0) + dys(2)).abs() / tol1)
                .max((dxs(2) + dys(1)).abs() / tol1)
                .max(lap.abs() / tol2);
        }
    }
    eprintln!("Westergaard field: worst finite-difference residual / tolerance = {worst:.2e}");
}

// ---------------------------------------------------------------------------------------
// 1. pair_exact against quadrature of the Westergaard field.
// ---------------------------------------------------------------------------------------

/// `pair_exact` equals the quadrature of the classical field for separated pairs
/// (centre distance 1.2–10 (a_i + a_j)) and close pairs (1.05–1.2), random sizes and
/// orientations, and for the extreme aligned geometries at 1.05 (collinear, stacked, T,
/// tip-to-tip). Tolerance 1e-9 k (the brief's); the quadrature itself is good to ~1e-13 k
/// and the observed worst error is printed (≈1e-14 k).
#[test]
fn pair_exact_matches_westergaard_quadrature() {
    let rule = gauss_legendre(20);
    let k = 1.3;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut pairs = Vec::new();
    for n in 0..600 {
        let rel = if n % 2 == 0 {
            rng.random_range(1.05..1.2)
        } else {
            10f64.powf(rng.random_range(0.08..1.0))
        };
        pairs.push(random_pair(&mut rng, rel));
    }
    // Aligned extremes at centre distance 1.05 (a_i + a_j), gap 0.05 (a_i + a_j).
    let (ai, aj) = (1.0, 0.4);
    let d = 1.05 * (ai + aj);
    for phi in [0.0, 0.4, -2.0] {
        let e = C64::from_polar(d, phi);
        let n = C64::from_polar(d, phi + PI / 2.0);
        pairs.push((Crack::new(0.0, 0.0, ai, phi), Crack::new(e.re, e.im, aj, phi))); // collinear
        pairs.push((Crack::new(0.0, 0.0, ai, phi), Crack::new(n.re, n.im, aj, phi))); // stacked
        pairs.push((
            Crack::new(0.0, 0.0, ai, phi),
            Crack::new(n.re, n.im, aj, phi + PI / 2.0),
        )); // T
        pairs.push((
            Crack::new(0.0, 0.0, ai, phi),
            Crack::new(e.re, e.im, aj, phi + PI / 2.0),
        )); // tip-on
        pairs.push((
            Crack::new(e.re, e.im, aj, phi + PI / 2.0),
            Crack::new(0.0, 0.0, ai, phi),
        )); // reversed
    }
    let mut worst: f64 = 0.0;
    for (ci, cj) in &pairs {
        let q = pair_quadrature(ci, cj, k, &rule);
        let e = pair_exact(ci, cj, k);
        let err = max_diff(&q, &e) / k;
        assert!(
            err <= 1e-9,
            "pair {ci:?} -> {cj:?}: quadrature {q:?}, exact {e:?}"
        );
        worst = worst.max(err);
    }
    eprintln!(
        "worst |pair_exact - quadrature| / k over {} pairs: {worst:.2e}",
        pairs.len()
    );
}

// ---------------------------------------------------------------------------------------
// 2. Far field.
// ---------------------------------------------------------------------------------------

/// The error of Eq. (39) relative to k falls as (a/r)^4: the least-squares log–log slope of
/// `max |exact - far| / k` over r/a ∈ [10, 1000] (13 points) is within ±0.2 of −4, for
/// several random configurations (the r^-6 term shifts the slope by O(1e-2) at r/a = 10).
#[test]
fn far_field_error_falls_as_fourth_power() {
    let mut rng = ChaCha8Rng::seed_from_u64(39);
    let k = 1.0;
    for _ in 0..6 {
        let (ai, aj) = (rng.random_range(0.5..1.0), rng.random_range(0.5..1.0));
        let (phi_i, phi_j, th) = (
            rng.random_range(-4.0..4.0),
            rng.random_range(-4.0..4.0),
            rng.random_range(0.0..TAU),
        );
        let amax = f64::max(ai, aj);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for m in 0..13 {
            let rel = 10f64.powf(1.0 + 2.0 * m as f64 / 12.0);
            let r = rel * amax;
            let ci = Crack::new(0.5, -1.0, ai, phi_i);
            let cj = Crack::new(0.5 + r * th.cos(), -1.0 + r * th.sin(), aj, phi_j);
            let err = max_diff(&pair_exact(&ci, &cj, k), &pair_far_field(&ci, &cj, k)) / k;
            xs.push(rel.ln());
            ys.push(err.ln());
        }
        let n = xs.len() as f64;
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        let slope = sxy / sxx;
        eprintln!("far-field error slope (r/a 10..1000): {slope:.4}");
        assert!((slope + 4.0).abs() < 0.2, "slope {slope}");
    }
}

/// Wherever `far_field_ok` holds, Eq. (39) is within `FAR_FIELD_TOL k = 1e-12 k` of the
/// exact value, and `pair` returns exactly the far-field or the exact form on the two
/// sides of the switch. Pairs straddle the switch distance (≈ 2000 a for equal cracks).
#[test]
fn far_field_switch_costs_below_1e12_k() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let k = 2.0;
    let (mut n_far, mut n_exact, mut worst): (usize, usize, f64) = (0, 0, 0.0);
    for _ in 0..4000 {
        let rel = 10f64.powf(rng.random_range(2.5..4.5)); // r/(a_i + a_j) from 316 to 31600
        let (ci, cj) = random_pair(&mut rng, rel);
        let (e, f, p) = (
            pair_exact(&ci, &cj, k),
            pair_far_field(&ci, &cj, k),
            pair(&ci, &cj, k),
        );
        if far_field_ok(&ci, &cj) {
            n_far += 1;
            let err = max_diff(&e, &f) / k;
            worst = worst.max(err);
            assert!(err < FAR_FIELD_TOL, "far-field error {err:e} for {ci:?} {cj:?}");
            assert_eq!(p, f);
        } else {
            n_exact += 1;
            assert_eq!(p, e);
        }
    }
    eprintln!("switch: {n_far} far-field pairs (worst error {worst:.2e} k), {n_exact} exact pairs");
    assert!(
        n_far > 500 && n_exact > 500,
        "{n_far} / {n_exact}: sample does not straddle the switch"
    );
}
