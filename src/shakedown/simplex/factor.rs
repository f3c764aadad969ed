//! The basis file of the dual simplex: a dense LU with partial pivoting (faer's blocked
//! factorisation; the triangular solves with `B` and `Bᵀ` are our own), product-form (eta)
//! updates, and batched transposed solves for the long-step ratio test.

use super::*;

/// the latency of one floating-point add chain).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0_f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (acc[0] + acc[4]) + (acc[1] + acc[5]) + (acc[2] + acc[6]) + (acc[3] + acc[7]) + tail
}

pub(crate) struct DenseLu {
    pub(crate) n: usize,
    pub(crate) a: Vec<f64>,
    pub(crate) perm: Vec<usize>,
}

impl DenseLu {
    /// `P B = L U`; `None` if a pivot falls below `1e-13 max|B|` (singular). Blocked
    /// partial-pivoting LU of faer, in place in the row-major array (unit `L` strictly
    /// below the diagonal, `U` on and above it).
    pub(crate) fn factor(mut a: Vec<f64>, n: usize) -> Option<DenseLu> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
        let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if !(scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let par = faer::Par::Seq;
        let mut perm = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let mut buf = MemBuffer::new(lu_in_place_scratch::<usize, f64>(n, n, par, Default::default()));
        let mat = faer::MatMut::from_row_major_slice_mut(&mut a, n, n);
        let _ = lu_in_place(
            mat,
            &mut perm,
            &mut perm_inv,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        if !(0..n).all(|k| a[k * n + k].abs() > 1e-13 * scale) {
            return None;
        }
        Some(DenseLu { n, a, perm })
    }

    /// `B x = b` in place.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        let mut x: Vec<f64> = (0..n).map(|k| b[self.perm[k]]).collect();
        for k in 0..n {
            let s = dot(&a[k * n..k * n + k], &x[..k]);
            x[k] -= s;
        }
        for k in (0..n).rev() {
            let s = dot(&a[k * n + k + 1..(k + 1) * n], &x[k + 1..]);
            x[k] = (x[k] - s) / a[k * n + k];
        }
        b.copy_from_slice(&x);
    }

    /// `Bᵀ z = b` in place (`Bᵀ = Uᵀ Lᵀ P`).
    pub(crate) fn solve_t(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        let mut w = b.to_vec();
        for k in 0..n {
            w[k] /= a[k * n + k];
            let wk = w[k];
            if wk != 0.0 {
                for (wj, &u) in w[k + 1..].iter_mut().zip(&a[k * n + k + 1..(k + 1) * n]) {
                    *wj -= u * wk;
                }
            }
        }
        for k in (0..n).rev() {
            let qk = w[k];
            if qk != 0.0 {
                let (head, _) = w.split_at_mut(k);
                for (wj, &l) in head.iter_mut().zip(&a[k * n..k * n + k]) {
                    *wj -= l * qk;
                }
            }
        }
        for k in 0..n {
            b[self.perm[k]] = w[k];
        }
    }

    /// `Bᵀ z = b` for [`LANES`] right-hand sides at once (`b[i]` holds entry `i` of each):
    /// one pass over the factors instead of one per right-hand side.
    pub(crate) fn solve_t_lanes(&self, b: &mut [[f64; LANES]]) {
        let n = self.n;
        let a = &self.a;
        let mut w = b.to_vec();
        for k in 0..n {
            let piv = a[k * n + k];
            w[k].iter_mut().for_each(|x| *x /= piv);
            let wk = w[k];
            for (wj, &u) in w[k + 1..].iter_mut().zip(&a[k * n + k + 1..(k + 1) * n]) {
                for r in 0..LANES {
                    wj[r] -= u * wk[r];
                }
            }
        }
        for k in (0..n).rev() {
            let qk = w[k];
            for (wj, &l) in w[..k].iter_mut().zip(&a[k * n..k * n + k]) {
                for r in 0..LANES {
                    wj[r] -= l * qk[r];
                }
            }
        }
        for k in 0..n {
            b[self.perm[k]] = w[k];
        }
    }
}

/// Right-hand sides of one batched transposed solve ([`DenseLu::solve_t_lanes`]).
pub(crate) const LANES: usize = 4;

/// `z ← E⁻ᵀ z` for the eta factor `E = I + e_p (α − e_p)ᵀ`.
pub(crate) fn eta_solve_t(p: usize, al: &[f64], b: &mut [f64]) {
    let zp = b[p] / al[p];
    for (i, (bi, a)) in b.iter_mut().zip(al).enumerate() {
        if i != p {
            *bi -= a * zp;
        }
    }
    b[p] = zp;
}

/// The basis matrix `B_k = E_k ⋯ E_1 B_0` with `E = I + e_p (α − e_p)ᵀ` (row `p` of the
/// basis replaced by the row `Σ_i α_i B_i`).
pub(crate) struct Factor {
    pub(crate) lu: DenseLu,
    pub(crate) etas: Vec<(usize, Vec<f64>)>,
}

impl Factor {
    pub(crate) fn new(lp: &Lp, basis: &[usize]) -> Option<Factor> {
        let n = lp.data.nc;
        let mut b = vec![0.0; n * n];
        for (i, &r) in basis.iter().enumerate() {
            lp.row(r, &mut b[i * n..(i + 1) * n]);
        }
        Some(Factor {
            lu: DenseLu::factor(b, n)?,
            etas: Vec::new(),
        })
    }

    /// `B x = b` in place.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        for (p, al) in self.etas.iter().rev() {
            let d = dot(al, b);
            b[*p] -= (d - b[*p]) / al[*p];
        }
        self.lu.solve(b);
    }

    /// `Bᵀ z = b` in place.
    pub(crate) fn solve_t(&self, b: &mut [f64]) {
        self.lu.solve_t(b);
        for (p, al) in &self.etas {
            eta_solve_t(*p, al, b);
        }
    }

    /// `Bᵀ z_k = b_k` for up to [`LANES`] right-hand sides in one pass over `B₀`'s
    /// factors; returns the solutions in order.
    pub(crate) fn solve_t_many(&self, rhs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = self.lu.n;
        let mut b = vec![[0.0; LANES]; n];
        for (r, v) in rhs.iter().enumerate() {
            for i in 0..n {
                b[i][r] = v[i];
            }
        }
        self.lu.solve_t_lanes(&mut b);
        for (p, al) in &self.etas {
            let zp: [f64; LANES] = std::array::from_fn(|r| b[*p][r] / al[*p]);
            for (bi, a) in b.iter_mut().zip(al) {
                for r in 0..LANES {
                    bi[r] -= a * zp[r];
                }
            }
            b[*p] = zp;
        }
        (0..rhs.len()).map(|r| b.iter().map(|l| l[r]).collect()).collect()
    }
}

/// Transposed solves `B⁻ᵀ W_b` of opposite rows for the long-step ratio test, computed
/// [`LANES`] at a time for the rows most likely to be flipped next; each entry records
/// how many eta factors it has seen, the later ones are applied when it is taken.
/// Cleared when the basis is refactorised.
#[derive(Default)]
pub(crate) struct FlipCache {
    pub(crate) entries: Vec<(usize, Vec<f64>, usize)>,
}

impl FlipCache {
    /// `B⁻ᵀ W_b` for the current basis: from the cache, else solved together with up to
    /// `LANES − 1` rows of `more` not yet cached (further candidates, most likely first).
    pub(crate) fn get(
        &mut self,
        lp: &Lp,
        fac: &Factor,
        b: usize,
        more: impl Iterator<Item = usize>,
    ) -> Vec<f64> {
        if let Some(k) = self.entries.iter().position(|e| e.0 == b) {
            let (_, mut v, seen) = self.entries.swap_remove(k);
            for (p, al) in &fac.etas[seen..] {
                eta_solve_t(*p, al, &mut v);
            }
            return v;
        }
        if self.entries.len() > 4 * LANES {
            self.entries.clear();
        }
        let n = lp.data.nc;
        let mut rows = vec![b];
        for r in more {
            if rows.len() == LANES {
                break;
            }
            if !rows.contains(&r) && self.entries.iter().all(|e| e.0 != r) {
                rows.push(r);
            }
        }
        let rhs: Vec<Vec<f64>> = rows
            .iter()
            .map(|&r| {
                let mut v = vec![0.0; n];
                lp.row(r, &mut v);
                v
            })
            .collect();
        let mut sol = fac.solve_t_many(&rhs).into_iter();
        let first = sol.next().expect("one right-hand side");
        let seen = fac.etas.len();
        self.entries
            .extend(rows[1..].iter().zip(sol).map(|(&r, v)| (r, v, seen)));
        first
    }
}
