//! Which zone a crack pair falls in, and how many of its modes the middle zone keeps.
//!
//! Every estimate below only grows with `x` and `y`, so upper bounds of them give a
//! conservative zone: the build uses the cheap bound `inv_rho_bound` for pairs farther apart
//! than `4 (a_i + a_j)` and the exact `inv_rho` for closer ones.
//!
//! Coupling estimate (module doc of [`super`]): for a pair, source `i` and receiver `j`, at
//! centre distance `r`, with `x = 1/ρ_i` (`ρ_i` the Bernstein parameter of `j`'s nearest
//! point in `i`'s scaled frame) and `y = 1/ρ_j` (the same for `i` in `j`'s frame), every
//! coefficient of receiver mode `m`, source mode `n` satisfies
//!
//! ```text
//! |K_mn| ≤ E_mn c_ij,   E_mn = G (m + n) (m + n − 1)! / ((m − 1)! (n − 1)!) x^{n−1} y^{m−1},
//! ```
//!
//! `c_ij = k a_i a_j / r²`, with `G` = [`COUPLING_G`]. The form is the far-field asymptote
//! (source mode `n` has the field of a `2^{−n}`-scaled multipole of order `n`, receiver mode
//! `m` picks the `(m − 1)`-th Taylor term of the traction along it); `G` is twice the largest
//! ratio measured over 4000 random pairs (sizes 0.2–2, centre distances 1.05–100 times
//! `a_i + a_j`, segment gaps ≥ 0.05 (a_i + a_j), all `m, n ≤ 12` above the quadrature's
//! round-off floor; the largest ratio, 0.75, is at `m = n = 1`), re-checked by the tests.
//!
//! The coefficients of modes 1–2 of the Galerkin projection differ from the far-field point
//! form of [`super`] (Eq. (39) between three points per crack) by at most
//! `C_G k a_i a_j (a_i² + a_j²) / r⁴`, `C_G` = [`GALERKIN_FAR_FIELD_C`] (the next term of the
//! multipole expansion, as [`crate::influence::FAR_FIELD_C`] for the first-order model;
//! measured over 4000 random pairs with `r ≥ 2 (a_i + a_j)`: ≤ 1.87 for mode 1 × mode 1,
//! ≤ 0.51 for 1 × 2 and 2 × 1, ≤ 0.16 for 2 × 2; used with a factor of about 2).

use super::super::kernel::bernstein_rho;
use crate::geometry::Crack;
use faer::c64;

/// Safety-scaled constant `G` of the mode coupling estimate (module doc).
pub const COUPLING_G: f64 = 1.5;

/// `C_G`: `|K_mn − far-field point form| ≤ C_G k a_i a_j (a_i² + a_j²) / r⁴` for the
/// Galerkin coefficients of modes `m, n ≤ 2` (module doc).
pub const GALERKIN_FAR_FIELD_C: f64 = 4.0;

/// The zone of a crack pair (module doc of [`super`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Zone {
    /// All modes exactly, as node blocks.
    Near,
    /// Modes `1..=li` of the source side `i` and `1..=lj` of `j`, as mode blocks (all modes
    /// of both where the truncation rule keeps them all).
    Middle {
        /// Modes kept of crack `i`.
        li: usize,
        /// Modes kept of crack `j`.
        lj: usize,
    },
    /// Modes 1–2 of each crack through the far-field point form and the fast multipole
    /// method.
    Far,
}

/// `1/ρ` for the Bernstein parameter `ρ` of a point at distance at least `d` from the centre
/// of a crack of semi-length `a`: `A + √(A² − 1)` with `A = d/a` is a lower bound of `ρ`
/// (the sum of focal distances is at least twice the distance from the centre).
pub(super) fn inv_rho_bound(d: f64, a: f64) -> f64 {
    let big_a = (d / a).max(1.0);
    1.0 / (big_a + ((big_a - 1.0) * (big_a + 1.0)).sqrt())
}

/// `1/ρ` of crack `cj`'s nearest point in crack `ci`'s scaled frame.
pub(super) fn inv_rho(ci: &Crack, cj: &Crack) -> f64 {
    let ei = c64::new(ci.phi.cos(), ci.phi.sin());
    let ej = c64::new(cj.phi.cos(), cj.phi.sin());
    let to_i = ei.conj() / ci.a;
    let zj = c64::new(cj.x - ci.x, cj.y - ci.y);
    1.0 / bernstein_rho((zj + ej * cj.a) * to_i, (zj - ej * cj.a) * to_i)
}

/// The modes `(li, lj)` to keep of source `i` (`mi` modes) and receiver `j` (`mj` modes) so
/// that every dropped coefficient has `E_mn ≤ eps` (module doc): `li` is the largest `n`
/// and `lj` the largest `m` of an entry with `E_mn > eps` (at least 1 each). The
/// estimate is symmetric (`E_mn(x, y) = E_nm(y, x)`), so the pair seen from `j` keeps
/// `(lj, li)`.
pub(super) fn keep_modes(x: f64, y: f64, mi: usize, mj: usize, eps: f64) -> (usize, usize) {
    let (mut li, mut lj) = (1, 1);
    let mut ym = 1.0; // y^{m−1}
    for m in 1..=mj {
        let mut f = m as f64; // (m + n − 1)! / ((m − 1)! (n − 1)!) at n = 1
        let mut xn = 1.0; // x^{n−1}
        let mut row_max: f64 = 0.0;
        for n in 1..=mi {
            let e = COUPLING_G * (m + n) as f64 * f * xn * ym;
            row_max = row_max.max(e);
            if e > eps && (m, n) != (1, 1) {
                li = li.max(n);
                lj = lj.max(m);
            }
            // E_{m,n+1}/E_{m,n} = (m + n + 1) x / n: once below 1 the row only falls.
            if e <= eps && (m + n + 1) as f64 * x < n as f64 {
                break;
            }
            f *= (m + n) as f64 / n as f64;
            xn *= x;
        }
        // E_{m+1,n}/E_{m,n} = (m + n + 1) y / m ≤ (m + mi + 1) y / m: below 1, every later
        // row is entrywise smaller than this one.
        if row_max <= eps && (m + mi + 1) as f64 * y < m as f64 {
            break;
        }
        ym *= y;
        if ym == 0.0 {
            break;
        }
    }
    (li, lj)
}

/// Whether the far-field point form is within `(eps/2) c_ij` of the Galerkin coefficients
/// of modes 1–2.
pub(super) fn eq39_ok(ai: f64, aj: f64, r2: f64, eps: f64) -> bool {
    r2 * eps >= 2.0 * GALERKIN_FAR_FIELD_C * (ai * ai + aj * aj)
}

/// The zone of the pair from the couplings' bounds `x`, `y` (exact or upper bounds of
/// `1/ρ`), `r²` and the sizes; `near_coupling` as in [`super::GalerkinSparseOptions`].
#[allow(clippy::too_many_arguments)]
pub(super) fn classify(
    x: f64,
    y: f64,
    (ai, aj): (f64, f64),
    r2: f64,
    (mi, mj): (usize, usize),
    eps: f64,
    near_coupling: f64,
) -> Zone {
    if ai * aj >= near_coupling * r2 {
        return Zone::Near;
    }
    let (li, lj) = keep_modes(x, y, mi, mj, eps);
    if li <= super::FAR_MODES && lj <= super::FAR_MODES && eq39_ok(ai, aj, r2, eps) {
        Zone::Far
    } else {
        Zone::Middle { li, lj }
    }
}

/// A search radius around a crack of semi-length `aj` with `mj` modes beyond which every
/// pair (partner semi-length ≤ `amax`, modes ≤ `mmax`) is [`Zone::Far`]: the bounds
/// [`inv_rho_bound`] only fall with distance and rise with the partner's size, so the
/// radius found for the largest partner holds for all.
pub(super) fn far_radius(aj: f64, mj: usize, amax: f64, mmax: usize, eps: f64, near_coupling: f64) -> f64 {
    let mut r = 2.0 * (aj + amax);
    loop {
        let x = inv_rho_bound(r - aj, amax);
        let y = inv_rho_bound(r - amax, aj);
        if classify(x, y, (amax, aj), r * r, (mmax, mj), eps, near_coupling) == Zone::Far {
            return r;
        }
        r *= 1.05;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keep rule against a brute-force scan of every entry.
    #[test]
    fn keep_modes_matches_brute_force() {
        let fact = |n: usize| (1..=n).map(|v| v as f64).product::<f64>();
        for &(x, y) in &[
            (0.3f64, 0.1f64),
            (0.05, 0.4),
            (0.45, 0.45),
            (0.01, 0.02),
            (0.2, 0.0),
        ] {
            for &eps in &[0.3, 0.1, 1e-3] {
                let (mi, mj) = (9, 7);
                let (mut li, mut lj) = (1, 1);
                for m in 1..=mj {
                    for n in 1..=mi {
                        let e = COUPLING_G * (m + n) as f64 * fact(m + n - 1) / (fact(m - 1) * fact(n - 1))
                            * x.powi(n as i32 - 1)
                            * y.powi(m as i32 - 1);
                        if e > eps && (m, n) != (1, 1) {
                            li = li.max(n);
                            lj = lj.max(m);
                        }
                    }
                }
                assert_eq!(keep_modes(x, y, mi, mj, eps), (li, lj), "x {x} y {y} eps {eps}");
            }
        }
    }

    /// The cheap bound is an upper bound of the exact `1/ρ`.
    #[test]
    fn rho_bound_is_conservative() {
        let ci = Crack::new(0.0, 0.0, 1.0, 0.3);
        for k in 0..50 {
            let t = k as f64 * 0.37;
            let cj = Crack::new(
                3.0 * t.cos() * (1.0 + 0.1 * k as f64),
                2.5 * t.sin() + 3.0,
                0.7,
                t,
            );
            let r = (cj.x.powi(2) + cj.y.powi(2)).sqrt();
            assert!(inv_rho(&ci, &cj) <= inv_rho_bound(r - cj.a, ci.a) * (1.0 + 1e-12));
        }
    }
}
