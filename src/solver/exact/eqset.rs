//! The equality set of the exact solver and its explicit inverse.
//!
//! On a piece of constant node states the rates solve one linear system: for each slip
//! node `(Q̇_j + s_j f_j Ṗ_j)/φ_j = 0` (unknown `v̇_j`; `φ_j = max(1, f_j)` keeps the row
//! at force scale for any `f_j`), for each open node `Q̇_j = Ṗ_j = 0` (unknowns `v̇_j, ẇ_j`);
//! stuck nodes have `ẋ = 0`. With `Ṙ = ΔF + Ks ẋ` this is `G u = −(row · ΔF)` with
//! `G[r][c] = row_r · Ks[:, col_c]` (m×m, m = |U| ≤ 2N).
//!
//! [`EqSet`] keeps `G⁻¹` explicitly: nodes joining the set are appended by a bordering
//! (Schur-complement) update and nodes leaving it are removed by the inverse downdate, each
//! O(m² k) for k equalities changed, instead of an O(m³) refactorisation per event. A full
//! rebuild (LU, O(m³)) happens every `refresh_every` updates, when the set is emptied, and
//! whenever the caller sees a residual of the equalities above its tolerance.

use crate::dense::{Col, ColExt, Mat, mat_amax, mat_mul};

/// A row combination `c1 e_{i1} + c2 e_{i2}` of the force vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) i1: usize,
    pub(super) c1: f64,
    pub(super) i2: usize,
    pub(super) c2: f64,
}

impl Row {
    pub(super) fn single(i: usize) -> Self {
        Row {
            i1: i,
            c1: 1.0,
            i2: i,
            c2: 0.0,
        }
    }
    /// The slip-boundary function `(s Q_j + f P_j)/φ` of node `j` (of `n`), `φ = max(1, f)`:
    /// coefficients at most 1 in size for any `f`, so a huge `f` neither overflows `f P`
    /// nor dwarfs `Q` (for `f ≤ 1` it is `s Q + f P` exactly).
    pub(super) fn friction(j: usize, n: usize, s: f64, f: f64) -> Self {
        let phi = f.max(1.0);
        Row {
            i1: j,
            c1: s / phi,
            i2: n + j,
            c2: f / phi,
        }
    }

    /// The slip equality `(Q_j + s f P_j)/φ` of node `j` slipping in direction `s`
    /// (`φ = max(1, f)` as in [`Row::friction`]).
    pub(super) fn slip(j: usize, n: usize, s: f64, f: f64) -> Self {
        let phi = f.max(1.0);
        Row {
            i1: j,
            c1: 1.0 / phi,
            i2: n + j,
            c2: s * (f / phi),
        }
    }

    pub(super) fn dot(&self, v: &Col<f64>) -> f64 {
        self.c1 * v[self.i1] + self.c2 * v[self.i2]
    }
    pub(super) fn dot_col(&self, ks: &Mat<f64>, col: usize) -> f64 {
        self.c1 * ks[(self.i1, col)] + self.c2 * ks[(self.i2, col)]
    }
}

/// One equality of the equality set: unknown dof `col`, equation `row · Ṙ = 0`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub(super) node: usize,
    pub(super) col: usize,
    pub(super) row: Row,
}

/// The equality set with an explicit inverse of `G[r][c] = row_r · Ks[:, col_c]`.
#[derive(Debug, Clone)]
pub(super) struct EqSet {
    pub(super) pairs: Vec<Pair>,
    pub(super) inv: Mat<f64>,
    pub(super) updates: usize,
}

/// The equality system is numerically singular.
pub(super) struct Singular;

impl EqSet {
    pub(super) fn empty() -> Self {
        EqSet {
            pairs: Vec::new(),
            inv: Mat::zeros(0, 0),
            updates: 0,
        }
    }

    fn g(&self, ks: &Mat<f64>, r: &Pair, c: &Pair) -> f64 {
        r.row.dot_col(ks, c.col)
    }

    pub(super) fn rebuild(&mut self, ks: &Mat<f64>) -> Result<(), Singular> {
        let m = self.pairs.len();
        let g = Mat::from_fn(m, m, |r, c| self.g(ks, &self.pairs[r], &self.pairs[c]));
        self.inv = invert(g)?;
        self.updates = 0;
        Ok(())
    }

    /// Bordering update: append `new` pairs. With `G' = [[G, b], [c, d]]` and the Schur
    /// complement `S = d − c G⁻¹ b`:
    /// `G'⁻¹ = [[G⁻¹ + G⁻¹b S⁻¹ cG⁻¹, −G⁻¹b S⁻¹], [−S⁻¹ cG⁻¹, S⁻¹]]`, O(m² k) in place.
    pub(super) fn add(&mut self, ks: &Mat<f64>, new: &[Pair], refresh_every: usize) -> Result<(), Singular> {
        if new.is_empty() {
            return Ok(());
        }
        let m = self.pairs.len();
        let k = new.len();
        if m == 0 || self.updates >= refresh_every {
            self.pairs.extend_from_slice(new);
            return self.rebuild(ks);
        }
        let b = Mat::from_fn(m, k, |r, c| self.g(ks, &self.pairs[r], &new[c]));
        let c = Mat::from_fn(k, m, |r, cc| self.g(ks, &new[r], &self.pairs[cc]));
        let d = Mat::from_fn(k, k, |r, cc| self.g(ks, &new[r], &new[cc]));
        let mut inv_b = Mat::zeros(m, k);
        for t in 0..k {
            let col = mat_vec(&self.inv, b.col_as_slice(t));
            inv_b.col_as_slice_mut(t).copy_from_slice(&col);
        }
        let mut c_inv = Mat::zeros(k, m);
        for t in 0..k {
            let row: Vec<f64> = (0..m).map(|j| c[(t, j)]).collect();
            let v = vec_mat(&row, &self.inv);
            for (j, x) in v.into_iter().enumerate() {
                c_inv[(t, j)] = x;
            }
        }
        let c_inv_b = mat_mul(c.as_ref(), inv_b.as_ref());
        let s_inv = invert(Mat::from_fn(k, k, |i, j| d[(i, j)] - c_inv_b[(i, j)]))?;
        let left = mat_mul(inv_b.as_ref(), s_inv.as_ref()); // G⁻¹b S⁻¹, m×k
        let bottom = mat_mul(s_inv.as_ref(), c_inv.as_ref()); // S⁻¹ cG⁻¹, k×m
        for t in 0..k {
            rank1(&mut self.inv, 1.0, left.col_as_slice(t), |j| c_inv[(t, j)]);
        }
        // Grow in place (faer keeps spare capacity) and write the new border.
        self.inv.resize_with(m + k, m + k, |_, _| 0.0);
        for j in 0..m {
            let col = self.inv.col_as_slice_mut(j);
            for t in 0..k {
                col[m + t] = -bottom[(t, j)];
            }
        }
        for t in 0..k {
            let col = self.inv.col_as_slice_mut(m + t);
            for (o, v) in col[..m].iter_mut().zip(left.col_as_slice(t)) {
                *o = -v;
            }
            col[m..].copy_from_slice(s_inv.col_as_slice(t));
        }
        self.pairs.extend_from_slice(new);
        self.updates += 1;
        Ok(())
    }

    /// Schur-complement downdate: drop every pair of `node`. The dropped slots are swapped
    /// to the end (rows and columns of the inverse together), then the inverse of the kept
    /// block is `P − Q T⁻¹ R` with the blocks of the old inverse, O(m² k) in place.
    pub(super) fn remove_node(
        &mut self,
        ks: &Mat<f64>,
        node: usize,
        refresh_every: usize,
    ) -> Result<(), Singular> {
        let k = self.pairs.iter().filter(|p| p.node == node).count();
        if k == 0 {
            return Ok(());
        }
        let m = self.pairs.len();
        if m == k || self.updates >= refresh_every {
            self.pairs.retain(|p| p.node != node);
            return self.rebuild(ks);
        }
        // Move the dropped slots to positions m-k..m.
        let mut end = m;
        let mut s = 0;
        while s < end {
            if self.pairs[s].node == node {
                end -= 1;
                if s != end {
                    self.pairs.swap(s, end);
                    swap_rows_and_columns(&mut self.inv, s, end);
                }
            } else {
                s += 1;
            }
        }
        let keep = m - k;
        let q = self.inv.submatrix(0, keep, keep, k).to_owned();
        let r = self.inv.submatrix(keep, 0, k, keep).to_owned();
        let t_inv = invert(self.inv.submatrix(keep, keep, k, k).to_owned())?;
        let qt = mat_mul(q.as_ref(), t_inv.as_ref());
        self.inv.truncate(keep, keep);
        for t in 0..k {
            rank1(&mut self.inv, -1.0, qt.col_as_slice(t), |j| r[(t, j)]);
        }
        self.pairs.truncate(keep);
        self.updates += 1;
        Ok(())
    }

    /// `−G⁻¹ (row_r · v)_r`.
    pub(super) fn solve_neg(&self, rhs: impl Fn(&Row) -> f64) -> Col<f64> {
        let b: Vec<f64> = self.pairs.iter().map(|p| -rhs(&p.row)).collect();
        let mut out = Col::zeros(b.len());
        out.as_mut_slice().copy_from_slice(&mat_vec(&self.inv, &b));
        out
    }
}

/// `A ← A + alpha x yᵀ` (`y_j` given by `y(j)`), one column axpy at a time.
fn rank1(a: &mut Mat<f64>, alpha: f64, x: &[f64], y: impl Fn(usize) -> f64) {
    for j in 0..a.ncols() {
        let s = alpha * y(j);
        for (aij, xi) in a.col_as_slice_mut(j).iter_mut().zip(x) {
            *aij += s * xi;
        }
    }
}

/// Swap rows `a, b` and columns `a, b` of a square matrix (a symmetric permutation).
fn swap_rows_and_columns(m: &mut Mat<f64>, a: usize, b: usize) {
    for j in 0..m.ncols() {
        let col = m.col_as_slice_mut(j);
        col.swap(a, b);
    }
    let n = m.nrows();
    for i in 0..n {
        let t = m[(i, a)];
        m[(i, a)] = m[(i, b)];
        m[(i, b)] = t;
    }
}

/// `A b` for square column-major `A`, as axpys over contiguous columns.
fn mat_vec(a: &Mat<f64>, b: &[f64]) -> Vec<f64> {
    let m = a.nrows();
    let mut out = vec![0.0; m];
    for (j, &bj) in b.iter().enumerate() {
        if bj != 0.0 {
            for (o, x) in out.iter_mut().zip(a.col_as_slice(j)) {
                *o += bj * x;
            }
        }
    }
    out
}

/// `cᵀ A` for square column-major `A`, as dot products with contiguous columns.
fn vec_mat(c: &[f64], a: &Mat<f64>) -> Vec<f64> {
    (0..a.ncols())
        .map(|j| a.col_as_slice(j).iter().zip(c).map(|(x, y)| x * y).sum())
        .collect()
}

/// `G⁻¹` by LU with partial pivoting (faer); singular when a pivot is NaN or
/// `|u_ii| ≤ 1e-13 max|G|`.
fn invert(m: Mat<f64>) -> Result<Mat<f64>, Singular> {
    if m.nrows() == 0 {
        return Ok(m);
    }
    let scale = mat_amax(&m);
    let inv = crate::dense::inverse_checked(&m, 1e-13 * scale).ok_or(Singular)?;
    if crate::dense::mat_iter(&inv).any(|v| !v.is_finite()) {
        return Err(Singular);
    }
    Ok(inv)
}
