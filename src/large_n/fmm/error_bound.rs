//! The FMM truncation error bound: the sampled kernel error of the order-`p`
//! multipole/local approximants ([`kernel_error_sampled`]), its tabulated and
//! safety-factored form ([`kernel_error_bound`]), and the order chosen for an accuracy
//! `eps` ([`fmm_order`]). Why the boundary sampling is the maximum: see
//! [`crate::large_n::operator`] (# Error bound). Cost: [`kernel_error_sampled`] is
//! O(7 (4 npts)² p²); the bound and the order are table look-ups.

use super::{C64, LOCAL_EXTRA, binomials};
use crate::error::InputError;

/// Largest FMM order allowed; [`fmm_order`] fails for an `eps` that would need more.
pub const MAX_ORDER: usize = 30;

/// Worst relative error `max |K_p/K − 1|` of the order-`p` FMM approximant `K_p` of the
/// kernel `K = 1/(z − z_i)^m` (`m` = 2 or 3) over all well-separated source/target
/// placements, found by sampling `npts` points per edge of both cells.
///
/// In units of the cell width, with source offset `ζ` and target offset `ω` from their
/// cell centres (both in the square `[−½, ½]²`) and centre offset `t` (`max(|t_x|,
/// |t_y|) ∈ {2, 3}`), `K_p = t^{−m} Σ_{k ≤ p} Σ_{l ≤ p+2−(m−1)} (k+l+m−1)!/(k! l! (m−1)!)
/// (ζ/t)^k (−ω/t)^l` (multipoles of order `p`, locals of order `p + 2`, translations
/// exact). `K_p/K − 1 = K_p (t + ω − ζ)^m − 1` is a polynomial in `ζ` and `ω`, so by the
/// maximum modulus principle (in each variable) its maximum over the product of the two
/// squares is on the product of their boundaries, which is what is sampled (the seven
/// offsets up to the symmetries of the square).
pub fn kernel_error_sampled(p: usize, m: usize, npts: usize) -> f64 {
    let q = p + LOCAL_EXTRA + 1 - m;
    let b = binomials(p + q + m + 1);
    let coef: Vec<Vec<f64>> = (0..=p)
        .map(|k| (0..=q).map(|l| b[k + l][k] * b[k + l + m - 1][m - 1]).collect())
        .collect();
    let mut edge = Vec::with_capacity(4 * npts);
    for e in 0..4 {
        for i in 0..npts {
            let s = -0.5 + i as f64 / npts as f64;
            edge.push(match e {
                0 => C64::new(s, -0.5),
                1 => C64::new(0.5, s),
                2 => C64::new(-s, 0.5),
                _ => C64::new(-0.5, -s),
            });
        }
    }
    let mut worst: f64 = 0.0;
    for (tx, ty) in [
        (2.0, 0.0),
        (2.0, 1.0),
        (2.0, 2.0),
        (3.0, 0.0),
        (3.0, 1.0),
        (3.0, 2.0),
        (3.0, 3.0),
    ] {
        let t = C64::new(tx, ty);
        let ti = t.inv();
        for &zeta in &edge {
            let x = zeta * ti;
            // inner[l] = Σ_k coef[k][l] x^k
            let mut inner = vec![C64::new(0.0, 0.0); q + 1];
            let mut xk = C64::new(1.0, 0.0);
            for row in &coef {
                for (acc, c) in inner.iter_mut().zip(row) {
                    *acc += xk * *c;
                }
                xk *= x;
            }
            for &om in &edge {
                let y = -om * ti;
                let mut s = C64::new(0.0, 0.0);
                for c in inner.iter().rev() {
                    s = s * y + c;
                }
                let approx = s * ti.powi(m as i32);
                let ratio = approx * (t + om - zeta).powi(m as i32) - 1.0;
                worst = worst.max(ratio.norm());
            }
        }
    }
    worst
}

/// `[e_2(p), e_3(p)]` for `p = 0..=MAX_ORDER` from [`kernel_error_sampled`] with 32
/// points per edge (regenerated and checked by the test `kernel_error_table_is_current`).
/// Entries for `p < 2` are not used.
const KERNEL_ERROR: [[f64; 2]; MAX_ORDER + 1] = include!("kernel_table.in");

/// Safety factor applied to the sampled kernel errors.
pub const KERNEL_ERROR_SAFETY: f64 = 1.25;

/// Relative kernel error bound used for order `p`: `1.25 ×` the sampled maximum
/// ([`kernel_error_sampled`]) of `1/(z − z_i)^m`, `m` = 2 or 3.
pub fn kernel_error_bound(p: usize, m: usize) -> f64 {
    assert!(
        (2..=3).contains(&m) && p <= MAX_ORDER,
        "kernel_error_bound: m ∈ {{2, 3}}, p ≤ {MAX_ORDER}"
    );
    KERNEL_ERROR_SAFETY * KERNEL_ERROR[p][m - 2]
}

/// The FMM order for accuracy `eps`: the smallest `p ≥ 2` with
/// `e_3(p) + 2 e_2(p) ≤ eps` ([`kernel_error_bound`]). Errors if more than
/// [`MAX_ORDER`] would be needed.
pub fn fmm_order(eps: f64) -> Result<usize, InputError> {
    (2..=MAX_ORDER)
        .find(|&p| kernel_error_bound(p, 3) + 2.0 * kernel_error_bound(p, 2) <= eps)
        .ok_or_else(|| {
            InputError::invalid(
                "eps",
                format!("{eps} needs an FMM order above {MAX_ORDER}; use a larger eps"),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::large_n::operator::SparseOptions;

    /// Regenerate with `cargo test --release --lib print_kernel_table -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_kernel_table() {
        println!("[");
        for p in 0..=MAX_ORDER {
            let (e2, e3) = if p < 2 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                (kernel_error_sampled(p, 2, 32), kernel_error_sampled(p, 3, 32))
            };
            println!("    [{e2:e}, {e3:e}],");
        }
        println!("]");
    }

    /// The table holds the sampled maxima (spot-checked at a coarser and the same
    /// density: coarse sampling can only find less), and sampling has converged (the
    /// coarse maximum is within 2 % of the table).
    #[test]
    fn kernel_error_table_is_current() {
        for p in [2, 5, 9, 14] {
            for m in [2, 3] {
                let coarse = kernel_error_sampled(p, m, 8);
                let table = KERNEL_ERROR[p][m - 2];
                assert!(coarse <= table * (1.0 + 1e-12), "p {p} m {m}: {coarse} > {table}");
                assert!(coarse >= 0.98 * table, "p {p} m {m}: sampling not converged");
            }
        }
        assert!((kernel_error_sampled(9, 3, 32) - KERNEL_ERROR[9][1]).abs() <= 1e-12 * KERNEL_ERROR[9][1]);
    }

    #[test]
    fn order_grows_as_eps_tightens() {
        let ps: Vec<usize> = [0.3, 0.1, 1e-2, 1e-4, 1e-6]
            .iter()
            .map(|&e| fmm_order(e).unwrap())
            .collect();
        assert!(ps.windows(2).all(|w| w[0] < w[1]), "{ps:?}");
        for m in [2, 3] {
            for p in 2..MAX_ORDER {
                assert!(kernel_error_bound(p + 1, m) < kernel_error_bound(p, m));
            }
        }
        assert!(SparseOptions::with_eps(0.0).validate().is_err());
        assert!(SparseOptions::with_eps(f64::NAN).validate().is_err());
    }
}
