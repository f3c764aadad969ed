//! The resultant-force functions of a crack's modes and the quadrature rules that project
//! them on another crack.
//!
//! Source crack `i` in its own frame scaled by `a_i` is the segment `[−1, 1]`. A jump
//! `c_n φ_n` on it (slip or opening, [`super::basis`]) has the Muskhelishvili potentials of
//! a dislocation density; with the Cauchy integral
//! `∫ √(1 − ξ²) U_{n−1}(ξ) / (ζ − ξ) dξ = π dⁿ`, `d = ζ − S = 1/(ζ + S)`,
//! `S = √(ζ − 1) √(ζ + 1)` (principal roots, cut on `[−1, 1]`), the resultant force across
//! a line ending at `ζ` is `−i (k/2) c_n Ψ_n(ζ)` with (bars are complex conjugates)
//!
//! ```text
//! Ψ_{v,n}(ζ) =  (i/2) [dⁿ + d̄ⁿ − n (ζ̄ − ζ) d̄ⁿ / S̄]     (slip mode n)
//! Ψ_{w,n}(ζ) = −(1/2) [dⁿ + d̄ⁿ + n (ζ̄ − ζ) d̄ⁿ / S̄]     (opening mode n)
//! ```
//!
//! For `n = 1` these are exactly `ψ_v`, `ψ_w` of Eqs. (27)–(28) (errata), see
//! [`crate::influence::psi_vw`] (tested below); like them they are homogeneous of degree 0 in
//! `(ζ, a)`. In the receiving crack `j`'s frame (rotation `e^{−i(φ_j − φ_i)}`), the real
//! part of the resultant is the shear (Q) force and the imaginary part the normal (P) force,
//! with the first-order model's signs.
//!
//! Projection on the receiver (`t ∈ [−1, 1]` along `j`, `R(t)` the resultant from a fixed
//! point to `t`): the Galerkin force of receiver mode `m` is, by parts,
//! `F_m = −∫ R φ_m' dt = (4m/π) ∫ R(t) T_m(t) / √(1 − t²) dt`, evaluated by `Q`-point
//! Gauss–Chebyshev quadrature (first kind), `F_m ≈ (4m/Q) Σ_q R(t_q) cos(m θ_q)`,
//! `θ_q = (2q − 1)π/(2Q)`; constants in `R` drop out. The moment force with test function
//! `P_{m−1}` (Legendre; `P_0 = 1` is the first-order average) is
//! `F_m = R(1) − (−1)^{m−1} R(−1) − ∫ R P'_{m−1} dt` by Gauss–Legendre.
//!
//! Accuracy: `R` is analytic in `t` except on the image of the source segment (and its
//! mirror image, from the conjugated terms), so its Chebyshev coefficients decay like
//! `ρ^{−l}`, `ρ` the Bernstein-ellipse parameter `|t + √(t² − 1)|` of the source's nearest
//! point in the receiver's frame ([`bernstein_rho`]). A `Q`-point rule is exact up to degree
//! `2Q − 1`, so the error of `F_m` is `O(ρ^{m − 2Q})` relative to the scale of `R`.
//! [`quadrature_points`] takes `2Q ≥ M + 44 / ln ρ` (so `ρ^{m−2Q} ≤ e^{−44} ≈ 8e−20` for
//! every `m ≤ M`, leaving room for the algebraic prefactor of the square-root singularities on
//! the ellipse), rounded up to a tabulated size.

use faer::c64;
use std::sync::OnceLock;

/// The resultant functions `(Ψ_{v,n}(ζ), Ψ_{w,n}(ζ))` for `n = 1..=m_max`, written to
/// `out[n − 1]`; `ζ` is in the source's frame scaled by its semi-length, off `[−1, 1]`.
pub fn mode_resultants(zeta: c64, out: &mut [(c64, c64)]) {
    let s = (zeta - 1.0).sqrt() * (zeta + 1.0).sqrt();
    let d = (zeta + s).inv();
    let sb_inv = s.conj().inv();
    // (ζ̄ − ζ) / S̄ = −2i Im ζ / S̄
    let g = c64::new(0.0, -2.0 * zeta.im) * sb_inv;
    let mut dn = c64::new(1.0, 0.0);
    for (k, o) in out.iter_mut().enumerate() {
        let n = (k + 1) as f64;
        dn *= d;
        let dbn = dn.conj();
        let a = dn + dbn;
        let b = g * dbn * n;
        let v = (a - b) * 0.5;
        *o = (c64::new(-v.im, v.re), (a + b) * -0.5);
    }
}

/// Bernstein-ellipse parameter `ρ(t) = A + √(A² − 1)`, `A = (|t − 1| + |t + 1|)/2`, of a
/// point `t` of the receiver's scaled frame (`ρ = 1` on `[−1, 1]`).
pub fn rho_at(t: c64) -> f64 {
    let a = 0.5 * ((t - 1.0).norm() + (t + 1.0).norm());
    let a = a.max(1.0);
    a + ((a - 1.0) * (a + 1.0)).sqrt()
}

/// Smallest Bernstein parameter over the segment `[p, q]` (receiver's scaled frame):
/// `A` is convex along a line, so a golden-section search on the sum of focal distances
/// finds the minimum to round-off (80 steps shrink the bracket by `10⁻¹⁶`).
pub fn bernstein_rho(p: c64, q: c64) -> f64 {
    let f = |s: f64| {
        let t = p + (q - p) * s;
        (t - 1.0).norm() + (t + 1.0).norm()
    };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..80 {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    let best = f(0.0).min(f(1.0)).min(f1).min(f2);
    let a = (0.5 * best).max(1.0);
    a + ((a - 1.0) * (a + 1.0)).sqrt()
}

/// Exponent of the accuracy target of the projections: `ρ^{m−2Q} ≤ e^{−QUAD_EXPONENT}`.
pub const QUAD_EXPONENT: f64 = 44.0;

/// Largest number of quadrature points of one projection (source nearer than about
/// `10⁻⁶` of the receiver's length: beyond this size the accuracy target is not met, which
/// [`quadrature_points`] reports as `None`).
pub const MAX_QUAD_POINTS: usize = 1 << 16;

/// Tabulated rule sizes: `8, 12, 16, 24, 32, …` up to [`MAX_QUAD_POINTS`].
fn sizes() -> &'static [usize] {
    static S: OnceLock<Vec<usize>> = OnceLock::new();
    S.get_or_init(|| {
        let mut v = Vec::new();
        let mut p = 8;
        while p <= MAX_QUAD_POINTS {
            v.push(p);
            if p + p / 2 <= MAX_QUAD_POINTS {
                v.push(p + p / 2);
            }
            p *= 2;
        }
        v
    })
}

/// Points `Q` of the projection on a receiver with `m` modes of a source whose nearest
/// point has Bernstein parameter `rho` (module doc: `2Q ≥ m + 44/ln ρ`), rounded up to a
/// tabulated size; the index of that size in the table. `None` if more than
/// [`MAX_QUAD_POINTS`] would be needed.
pub fn quadrature_points(m: usize, rho: f64) -> Option<(usize, usize)> {
    let need = if rho.is_finite() {
        0.5 * (m as f64 + QUAD_EXPONENT / rho.ln().max(1e-300)) + 1.0
    } else {
        0.5 * m as f64 + 1.0
    };
    let need = need.max(m as f64 + 1.0);
    sizes()
        .iter()
        .position(|&q| q as f64 >= need)
        .map(|i| (sizes()[i], i))
}

/// The `idx`-th tabulated rule size, `None` beyond the table.
pub fn table_size(idx: usize) -> Option<usize> {
    sizes().get(idx).copied()
}

/// A quadrature rule on `[−1, 1]`: nodes and weights.
#[derive(Debug, Clone)]
pub struct Rule {
    /// Nodes `t_q`.
    pub t: Vec<f64>,
    /// Weights (Gauss–Chebyshev: `π/Q` for the weight `1/√(1 − t²)`; Gauss–Legendre: the
    /// unweighted rule's weights).
    pub w: Vec<f64>,
}

/// `Q`-point Gauss–Chebyshev rule (first kind), nodes `cos((2q − 1)π/(2Q))`.
pub fn gauss_chebyshev(q: usize) -> Rule {
    let t = (1..=q)
        .map(|i| ((2 * i - 1) as f64 * std::f64::consts::PI / (2 * q) as f64).cos())
        .collect();
    Rule {
        t,
        w: vec![std::f64::consts::PI / q as f64; q],
    }
}

/// `Q`-point Gauss–Legendre rule by Newton's method on `P_Q` from the asymptotic initial
/// guesses (converges to round-off in a few steps for every `Q`).
pub fn gauss_legendre(q: usize) -> Rule {
    let mut t = vec![0.0; q];
    let mut w = vec![0.0; q];
    for i in 0..q.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (q as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, d) = legendre_and_derivative(q, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < 1e-16 {
                let (_, d) = legendre_and_derivative(q, x);
                dp = d;
                break;
            }
        }
        let wi = 2.0 / ((1.0 - x * x) * dp * dp);
        t[i] = x;
        w[i] = wi;
        t[q - 1 - i] = -x;
        w[q - 1 - i] = wi;
    }
    Rule { t, w }
}

/// `(P_n(x), P_n'(x))` by the three-term recurrence.
fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for l in 1..n {
        let p2 = ((2 * l + 1) as f64 * x * p1 - l as f64 * p0) / (l + 1) as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// The tabulated Gauss–Chebyshev rule of table index `idx` (see [`quadrature_points`]),
/// built once.
pub fn chebyshev_rule(idx: usize) -> &'static Rule {
    static R: OnceLock<Vec<OnceLock<Rule>>> = OnceLock::new();
    let v = R.get_or_init(|| sizes().iter().map(|_| OnceLock::new()).collect());
    v[idx].get_or_init(|| gauss_chebyshev(sizes()[idx]))
}

/// The tabulated Gauss–Legendre rule of table index `idx`, built once.
pub fn legendre_rule(idx: usize) -> &'static Rule {
    static R: OnceLock<Vec<OnceLock<Rule>>> = OnceLock::new();
    let v = R.get_or_init(|| sizes().iter().map(|_| OnceLock::new()).collect());
    v[idx].get_or_init(|| gauss_legendre(sizes()[idx]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mode 1 of the generalised resultants is the first-order ψ_v, ψ_w of influence.rs
    /// (the same algebra rearranged: a few ulp of O(1) values away from the crack, 1e-13).
    #[test]
    fn mode_one_is_the_first_order_resultant() {
        let mut out = [(c64::new(0.0, 0.0), c64::new(0.0, 0.0)); 3];
        for &(x, y) in &[
            (2.0, 0.3),
            (-1.5, -0.7),
            (0.2, 0.4),
            (0.0, -3.0),
            (7.0, 5.0),
            (1.01, 0.0),
        ] {
            let z = c64::new(x, y);
            mode_resultants(z, &mut out);
            let (v, w) = crate::influence::psi_vw(z, 1.0);
            assert!((out[0].0 - v).norm() < 1e-13, "{z}: {} vs {v}", out[0].0);
            assert!((out[0].1 - w).norm() < 1e-13, "{z}: {} vs {w}", out[0].1);
        }
    }

    /// Gauss–Legendre integrates x^k exactly up to degree 2Q − 1 (round-off 1e-14).
    #[test]
    fn legendre_rule_is_exact_for_polynomials() {
        for q in [1usize, 2, 5, 8, 24, 96] {
            let r = gauss_legendre(q);
            for k in 0..2 * q {
                let s: f64 = r.t.iter().zip(&r.w).map(|(t, w)| w * t.powi(k as i32)).sum();
                let want = if k % 2 == 0 { 2.0 / (k + 1) as f64 } else { 0.0 };
                assert!((s - want).abs() < 1e-13, "q {q} k {k}: {s}");
            }
        }
    }

    /// The Bernstein parameter of a segment: golden section against a dense scan.
    #[test]
    fn bernstein_rho_is_the_segment_minimum() {
        let segs = [
            (c64::new(1.2, -0.5), c64::new(1.3, 0.8)),
            (c64::new(-3.0, 1.0), c64::new(3.0, 1.0)),
            (c64::new(1.05, 0.0), c64::new(3.05, 0.0)),
        ];
        for (p, q) in segs {
            let scan = (0..=100_000)
                .map(|k| rho_at(p + (q - p) * (k as f64 / 1e5)))
                .fold(f64::MAX, f64::min);
            let r = bernstein_rho(p, q);
            assert!(r <= scan + 1e-9 && r > scan - 1e-6, "{r} vs {scan}");
        }
    }
}
