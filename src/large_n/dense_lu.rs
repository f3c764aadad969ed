//! The dense LU factorisation of a node group's Newton matrix ([`super::group_newton`]):
//! faer's LU with partial pivoting ([`crate::dense::lu_checked`]) on a row-major matrix,
//! kept between visits of the group. Cost `2r³/3` flops to factor, `2r²` to solve.

use crate::dense::{Mat, lu_checked};
use faer::linalg::solvers::{PartialPivLu, Solve};

/// `P A = L U` of a square matrix (module doc), or nothing before a successful factorisation.
#[derive(Debug, Clone, Default)]
pub(super) struct DenseLu {
    lu: Option<PartialPivLu<f64>>,
}

impl DenseLu {
    /// Factor the `r × r` row-major matrix `a`; false (and unusable) if a pivot is not
    /// finite or at most `1e-13 ×` the largest entry (numerically singular).
    pub(super) fn factor(&mut self, a: Vec<f64>, r: usize) -> bool {
        assert_eq!(a.len(), r * r);
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let m = Mat::from_fn(r, r, |i, j| a[i * r + j]);
        self.lu = lu_checked(&m, 1e-13 * scale).filter(|lu| {
            let u = lu.U();
            (0..r).all(|i| u[(i, i)].is_finite())
        });
        self.lu.is_some()
    }

    /// Overwrite `b` (length r) with `A⁻¹ b`; false (and `b` unchanged) without a
    /// successful factorisation.
    pub(super) fn solve(&self, b: &mut [f64]) -> bool {
        let Some(lu) = self.lu.as_ref() else {
            return false;
        };
        let x = lu.solve(crate::dense::col(b));
        for (i, v) in b.iter_mut().enumerate() {
            *v = x[i];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// LU solve of a random non-symmetric system against the product: residual at
    /// round-off (1e-12 relative on a well-conditioned 40×40 matrix).
    #[test]
    fn lu_solves_a_random_system() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let r = 40;
        let a: Vec<f64> = (0..r * r)
            .map(|i| rng.random_range(-1.0..1.0) + if i % (r + 1) == 0 { 5.0 } else { 0.0 })
            .collect();
        let x: Vec<f64> = (0..r).map(|_| rng.random_range(-1.0..1.0)).collect();
        let b: Vec<f64> = (0..r)
            .map(|i| (0..r).map(|j| a[i * r + j] * x[j]).sum())
            .collect();
        let mut lu = DenseLu::default();
        assert!(lu.factor(a, r));
        let mut y = b;
        assert!(lu.solve(&mut y));
        for (u, v) in y.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
    }

    /// A numerically singular matrix (two equal rows) is refused, and a refused or missing
    /// factorisation does not solve.
    #[test]
    fn singular_matrices_are_refused() {
        let mut lu = DenseLu::default();
        let mut b = vec![1.0, 2.0];
        assert!(!lu.solve(&mut b));
        assert!(!lu.factor(vec![1.0, 2.0, 1.0, 2.0], 2));
        assert!(!lu.solve(&mut b) && b == [1.0, 2.0]);
        assert!(!lu.factor(vec![1.0, f64::NAN, 0.0, 1.0], 2));
    }
}
