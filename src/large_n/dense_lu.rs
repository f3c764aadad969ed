//! A small dense LU factorisation with partial pivoting (row-major, sequential), for the
//! Newton solves of node groups ([`super::group_newton`]). Cost `r³/3` multiply–adds to
//! factor, `r²` to solve.

/// `P A = L U` of a square matrix (module doc).
#[derive(Debug, Clone, Default)]
pub(super) struct DenseLu {
    /// `L` (unit diagonal, below) and `U` (on and above), row-major.
    a: Vec<f64>,
    /// Row `i` of `P A` is row `perm[i]` of `A`.
    perm: Vec<usize>,
    r: usize,
}

impl DenseLu {
    /// Factor the `r × r` row-major matrix `a`; false (and unusable) if a pivot is zero,
    /// not finite or below `1e-13 ×` the largest entry (numerically singular).
    pub(super) fn factor(&mut self, mut a: Vec<f64>, r: usize) -> bool {
        assert_eq!(a.len(), r * r);
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut perm: Vec<usize> = (0..r).collect();
        for c in 0..r {
            let (mut piv, mut best) = (c, a[c * r + c].abs());
            for i in c + 1..r {
                let v = a[i * r + c].abs();
                if v > best {
                    (piv, best) = (i, v);
                }
            }
            if !(best.is_finite() && best > 1e-13 * scale) {
                self.r = 0;
                return false;
            }
            if piv != c {
                for k in 0..r {
                    a.swap(c * r + k, piv * r + k);
                }
                perm.swap(c, piv);
            }
            let d = a[c * r + c];
            let (top, rest) = a.split_at_mut((c + 1) * r);
            let prow = &top[c * r + c + 1..c * r + r];
            for row in rest.chunks_exact_mut(r) {
                let l = row[c] / d;
                row[c] = l;
                if l != 0.0 {
                    for (x, u) in row[c + 1..].iter_mut().zip(prow) {
                        *x -= l * u;
                    }
                }
            }
        }
        (self.a, self.perm, self.r) = (a, perm, r);
        true
    }

    /// Overwrite `b` (length r) with `A⁻¹ b`.
    pub(super) fn solve(&self, b: &mut [f64]) {
        let r = self.r;
        assert_eq!(b.len(), r);
        let mut y: Vec<f64> = self.perm.iter().map(|&i| b[i]).collect();
        for i in 0..r {
            let row = &self.a[i * r..i * r + i];
            let s: f64 = row.iter().zip(&y[..i]).map(|(l, y)| l * y).sum();
            y[i] -= s;
        }
        for i in (0..r).rev() {
            let row = &self.a[i * r + i + 1..(i + 1) * r];
            let s: f64 = row.iter().zip(&y[i + 1..]).map(|(u, y)| u * y).sum();
            y[i] = (y[i] - s) / self.a[i * r + i];
        }
        b.copy_from_slice(&y);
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
        lu.solve(&mut y);
        for (u, v) in y.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
    }
}
