//! Independent truth for the Kachanov stiffness: the classical Westergaard field of an
//! isolated crack under uniform face pressure / face shear, implemented from scratch (its own
//! square-root branch, its own stress formulas, its own Gauss–Legendre rule), and integrated
//! along the receiving crack by adaptive quadrature, with the uniform (Kachanov) or the
//! elliptic weight.
//!
//! Sign conventions (errata): `P_j = -∫ σ_y'y' ds`, `Q_j = -∫ σ_x'y' ds` in crack j's frame;
//! face pressure `p̂ = k w_i / (2 a_i)`, face shear `q̂ = k v_i / (2 a_i)` (Eq. 9).

use crackdamp::geometry::{Crack, segment_distance};
use crackdamp::influence::Pair;
use faer::c64;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

pub type C64 = c64;

// ---------------------------------------------------------------------------------------
// Independent truth: the Westergaard field of crack i in its own frame (|x| < a, y = 0).
// ---------------------------------------------------------------------------------------

/// `sqrt(z² - a²)` on the branch `~ z` at infinity with the cut on `[-a, a]`, written as
/// `z sqrt(1 - (a/z)²)` (the principal root's cut `1 - (a/z)² <= 0` is exactly `z ∈ [-a, a]`).
/// A different construction from the library's `sqrt(z - a) sqrt(z + a)`.
pub fn root(z: C64, a: f64) -> C64 {
    let u = C64::new(a, 0.0) / z;
    z * (C64::new(1.0, 0.0) - u * u).sqrt()
}

/// Stress `(σxx, σyy, σxy)` in crack i's frame at `z` for unit face pressure (`mode = 1`) or
/// unit face shear (`mode = 2`), with `Z = z/√(z²-a²) - 1 = a² / (√ (z + √))` and
/// `Z' = -a² / √³`:
/// mode I: `σxx = Re Z - y Im Z'`, `σyy = Re Z + y Im Z'`, `σxy = -y Re Z'`;
/// mode II: `σxx = 2 Im Z + y Re Z'`, `σyy = -y Re Z'`, `σxy = Re Z - y Im Z'`.
pub fn westergaard(z: C64, a: f64, mode: u8) -> [f64; 3] {
    let s = root(z, a);
    let zz = a * a / (s * (z + s));
    let dz = -a * a / (s * s * s);
    let y = z.im;
    match mode {
        1 => [zz.re - y * dz.im, zz.re + y * dz.im, -y * dz.re],
        _ => [2.0 * zz.im + y * dz.re, -y * dz.re, zz.re - y * dz.im],
    }
}

/// Gauss–Legendre nodes and weights on [-1, 1] (Newton on the three-term recurrence).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for m in 2..=n {
                    let p2 = ((2 * m - 1) as f64 * x * p1 - (m - 1) as f64 * p0) / m as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

pub type Vec4 = [f64; 4];

pub fn panel(f: &dyn Fn(f64) -> Vec4, lo: f64, hi: f64, rule: &[(f64, f64)]) -> Vec4 {
    let (m, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let mut out = [0.0; 4];
    for &(x, w) in rule {
        let v = f(m + h * x);
        for k in 0..4 {
            out[k] += h * w * v[k];
        }
    }
    out
}

/// Adaptive bisection with a 20-point Gauss–Legendre rule: a panel is accepted when it
/// agrees with the sum of its halves to `tol` (then the halves' sum is kept, which is far
/// more accurate than the estimate). `tol` is halved on each split, so the total error
/// estimate is below the initial `tol`. Panics if 40 levels do not suffice.
pub fn adaptive(
    f: &dyn Fn(f64) -> Vec4,
    lo: f64,
    hi: f64,
    whole: Vec4,
    tol: f64,
    rule: &[(f64, f64)],
    depth: u32,
) -> Vec4 {
    let mid = 0.5 * (lo + hi);
    let l = panel(f, lo, mid, rule);
    let r = panel(f, mid, hi, rule);
    let sum = [l[0] + r[0], l[1] + r[1], l[2] + r[2], l[3] + r[3]];
    let err = (0..4).map(|k| (sum[k] - whole[k]).abs()).fold(0.0, f64::max);
    if err <= tol {
        return sum;
    }
    assert!(depth < 40, "quadrature did not converge on [{lo}, {hi}]");
    let a = adaptive(f, lo, mid, l, 0.5 * tol, rule, depth + 1);
    let b = adaptive(f, mid, hi, r, 0.5 * tol, rule, depth + 1);
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// The unit-traction forces on crack j at position `t` along it (`t ∈ [-a_j, a_j]`) from
/// the Westergaard field of source `ci`, rotated into j's frame:
/// `[shear/v, shear/w, normal/v, normal/w]` with the errata's signs (`-σ_x'y'`, `-σ_y'y'`).
fn unit_forces<'a>(ci: &'a Crack, cj: &'a Crack) -> impl Fn(f64) -> Vec4 + 'a {
    let to_i = C64::from_polar(1.0, -ci.phi);
    let (zi, zj) = (C64::new(ci.x, ci.y), C64::new(cj.x, cj.y));
    let tj = C64::from_polar(1.0, cj.phi);
    let (sn, cs) = (cj.phi - ci.phi).sin_cos();
    // Rotate i-frame stress into j's frame: (σ_x'y', σ_y'y').
    let rot = move |s: [f64; 3]| {
        let [sxx, syy, sxy] = s;
        (
            cs * sn * (syy - sxx) + (cs * cs - sn * sn) * sxy,
            sn * sn * sxx - 2.0 * sn * cs * sxy + cs * cs * syy,
        )
    };
    move |t: f64| -> Vec4 {
        let z = (zj + tj * t - zi) * to_i;
        let (q1, p1) = rot(westergaard(z, ci.a, 1));
        let (q2, p2) = rot(westergaard(z, ci.a, 2));
        [-q2, -q1, -p2, -p1]
    }
}

/// The coefficients from the integrated unit-traction forces `r` of source `ci`: face
/// pressure `p̂ = k w_i / (2 a_i)`, face shear `q̂ = k v_i / (2 a_i)` (Eq. 9).
fn to_pair(r: Vec4, k: f64, ci: &Crack) -> Pair {
    let scale = k / (2.0 * ci.a);
    Pair {
        a: scale * r[0],
        b: scale * r[1],
        d: scale * r[2],
        c: scale * r[3],
    }
}

/// `(A_ji, B_ji, D_ji, C_ji)` of source `ci` on receiver `cj` by quadrature of the
/// Westergaard field along crack j, with absolute quadrature tolerance `1e-13` on the
/// unit-traction force integrals (they are O(1) for the geometries used).
pub fn pair_quadrature(ci: &Crack, cj: &Crack, k: f64, rule: &[(f64, f64)]) -> Pair {
    let f = unit_forces(ci, cj);
    let whole = panel(&f, -cj.a, cj.a, rule);
    to_pair(adaptive(&f, -cj.a, cj.a, whole, 1e-13, rule, 0), k, ci)
}

/// As [`pair_quadrature`] with the elliptic weight `(4/π) √(1 - s²/a_j²)` on crack j.
pub fn pair_elliptic(ci: &Crack, cj: &Crack, k: f64, rule: &[(f64, f64)]) -> Pair {
    let forces = unit_forces(ci, cj);
    // ∫ f(s) (4/π) √(1 - s²/a²) ds = ∫ f(a sin θ) (4/π) a cos² θ dθ over θ ∈ [-π/2, π/2].
    let f = |th: f64| -> Vec4 {
        let w = 4.0 / PI * cj.a * th.cos().powi(2);
        forces(cj.a * th.sin()).map(|x| x * w)
    };
    let whole = panel(&f, -PI / 2.0, PI / 2.0, rule);
    to_pair(adaptive(&f, -PI / 2.0, PI / 2.0, whole, 1e-13, rule, 0), k, ci)
}

/// A random pair with centre distance `rel (a_i + a_j)` (> 1, so the discs of radius a
/// about the centres are disjoint and the segments cannot meet), arbitrary angles
/// (including outside [0, π)) and semi-lengths in [0.2, 2].
pub fn random_pair(rng: &mut ChaCha8Rng, rel: f64) -> (Crack, Crack) {
    let ai = 0.2 * 10f64.powf(rng.random_range(0.0..1.0));
    let aj = 0.2 * 10f64.powf(rng.random_range(0.0..1.0));
    let r = rel * (ai + aj);
    let th: f64 = rng.random_range(0.0..TAU);
    let (xi, yi) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
    let ci = Crack::new(xi, yi, ai, rng.random_range(-7.0..7.0));
    let cj = Crack::new(
        xi + r * th.cos(),
        yi + r * th.sin(),
        aj,
        rng.random_range(-7.0..7.0),
    );
    assert!(segment_distance(&ci, &cj) >= (rel - 1.0) * (ai + aj) * (1.0 - 1e-12));
    (ci, cj)
}

pub fn max_diff(p: &Pair, q: &Pair) -> f64 {
    [p.a - q.a, p.b - q.b, p.c - q.c, p.d - q.d]
        .iter()
        .fold(0.0, |m, x| m.max(x.abs()))
}
