//! The node operator the large-N evolution runs on ([`NodeOperator`]), and its dense
//! form for node systems of up to a few thousand nodes ([`DenseNodeOperator`]).
//!
//! The evolution of [`super::evolution`] needs of the symmetric stiffness `K̃` (rows
//! `[Q; P]`, columns `[v; w]`, `N` nodes) only:
//! - its diagonal, which must be the crack model's form `A_jj = C_jj = k_j > 0`,
//!   `B_jj = D_jj = 0` (Eq. 34: the self block of a straight crack decouples shear and
//!   normal), so that a node in a fixed environment is integrated in closed form by
//!   [`super::node_step`]; `k_j` may differ from node to node (the nodes of the
//!   higher-order model, [`crate::galerkin`]);
//! - the near couplings of every row (updated as soon as a node moves in a Gauss–Seidel
//!   sweep), and their product with a state;
//! - the rest of `K̃ x` (the far field), held frozen over a block of steps.
//!
//! The first-order sparse operator [`SparseStiffness`] (uniform `k_j = k`, FMM far
//! field) and [`DenseNodeOperator`] (every nonzero off-diagonal block near, no far field)
//! implement it. [`DenseNodeOperator`] can also split its pairs by a predicate into near
//! and far (for the higher-order model: the node pairs of nearby cracks near), so that a
//! node move updates only its near neighbours and the weak far couplings are applied
//! once per far-field block. Cost of the dense form: memory `36 N²` bytes of blocks and
//! column indices, a product `O(N²)`.

use super::operator::{Block, SparseStiffness};
use crate::dense::Mat;
use crate::error::InputError;
use rayon::prelude::*;

/// Relative tolerance of the diagonal form check of [`DenseNodeOperator::from_dense`]:
/// `|A_jj − C_jj|` and `|B_jj|, |D_jj|` at most this times `k_j`. The node stiffness of
/// the higher-order model has these exactly equal (respectively zero) up to the
/// round-off of its `O(M)`-term transforms, about 1e-15 relative.
pub const DIAGONAL_FORM_TOL: f64 = 1e-12;

/// A symmetric node stiffness as the large-N evolution uses it (module doc). Forces on
/// node `j` per unit `v_i`, `w_i` are [`Block`]s `[∂Q_j/∂v_i, ∂Q_j/∂w_i, ∂P_j/∂v_i,
/// ∂P_j/∂w_i]`; row `i` holds the transposed blocks of the same near pairs.
pub trait NodeOperator: Sync {
    /// Number of nodes `N`.
    fn n(&self) -> usize;
    /// `A_jj = C_jj = k_j > 0` of node `j`.
    fn diag(&self, j: usize) -> f64;
    /// Off-diagonal near couplings of row `j`: column indices and blocks.
    fn near_row(&self, j: usize) -> (&[u32], &[Block]);
    /// `y += diag·x + near·x` for `x = [v; w]`, `y = [Q; P]` (both length 2N).
    fn add_near(&self, x: &[f64], y: &mut [f64]);
    /// The rest of `K̃ x` (everything but the diagonal and the near couplings), the part
    /// frozen over a far-field block.
    fn far_lagged(&self, x: &[f64]) -> Vec<f64>;
    /// Bytes held by the operator.
    fn memory_bytes(&self) -> usize;
    /// FMM expansion order of the far field (0: none).
    fn fmm_order(&self) -> usize {
        0
    }
    /// FMM leaf level (0: direct summation or no far field).
    fn fmm_levels(&self) -> usize {
        0
    }
    /// Number of stored (directed) near pairs.
    fn near_pairs(&self) -> usize {
        (0..self.n()).map(|j| self.near_row(j).0.len()).sum()
    }
    /// Stiffness scale: the mean of the diagonal (the protocol's `k`,
    /// [`crate::solver::Operator::k`]).
    fn k_scale(&self) -> f64 {
        let n = self.n();
        (0..n).map(|j| self.diag(j)).sum::<f64>() / n.max(1) as f64
    }
    /// `K̃ x`: far part plus diagonal and near couplings.
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = self.far_lagged(x);
        self.add_near(x, &mut y);
        y
    }
}

impl NodeOperator for SparseStiffness {
    fn n(&self) -> usize {
        SparseStiffness::n(self)
    }
    fn diag(&self, _j: usize) -> f64 {
        self.k()
    }
    fn near_row(&self, j: usize) -> (&[u32], &[Block]) {
        SparseStiffness::near_row(self, j)
    }
    fn add_near(&self, x: &[f64], y: &mut [f64]) {
        SparseStiffness::add_near(self, x, y)
    }
    fn far_lagged(&self, x: &[f64]) -> Vec<f64> {
        SparseStiffness::far_lagged(self, x)
    }
    fn memory_bytes(&self) -> usize {
        SparseStiffness::memory_bytes(self)
    }
    fn fmm_order(&self) -> usize {
        self.order()
    }
    fn fmm_levels(&self) -> usize {
        self.levels()
    }
    fn near_pairs(&self) -> usize {
        SparseStiffness::near_pairs(self)
    }
    fn k_scale(&self) -> f64 {
        self.k()
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        SparseStiffness::apply(self, x)
    }
}

/// A dense symmetric node stiffness as a [`NodeOperator`]: the off-diagonal blocks of
/// the pairs a predicate calls near are the near couplings (CSR, columns ascending), the
/// other nonzero blocks the far part (a second CSR, applied whole by
/// [`NodeOperator::far_lagged`]).
#[derive(Debug, Clone)]
pub struct DenseNodeOperator {
    n: usize,
    diag: Vec<f64>,
    near: Csr,
    far: Csr,
}

/// Rows of blocks.
#[derive(Debug, Clone, Default)]
struct Csr {
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    blocks: Vec<Block>,
}

impl Csr {
    fn from_rows(rows: Vec<Vec<(u32, Block)>>) -> Self {
        let mut row_ptr = Vec::with_capacity(rows.len() + 1);
        row_ptr.push(0);
        let total = rows.iter().map(Vec::len).sum();
        let (mut col, mut blocks) = (Vec::with_capacity(total), Vec::with_capacity(total));
        for row in rows {
            for (i, b) in row {
                col.push(i);
                blocks.push(b);
            }
            row_ptr.push(col.len());
        }
        Csr { row_ptr, col, blocks }
    }

    fn row(&self, j: usize) -> (&[u32], &[Block]) {
        let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
        (&self.col[s..e], &self.blocks[s..e])
    }

    /// `y_j += Σ_i B_ji x_i` (plus `diag_j x_j` if given), rows in parallel.
    fn add_product(&self, x: &[f64], y: &mut [f64], diag: Option<&[f64]>) {
        let diag = match diag {
            Some(d) => Diagonal::PerNode(d),
            None => Diagonal::None,
        };
        add_block_rows(&self.row_ptr, &self.col, &self.blocks, diag, x, y, 64);
    }

    fn bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col.len() * (4 + 32)
    }
}

impl DenseNodeOperator {
    /// The operator of a dense symmetric stiffness `ks` (2N×2N, rows `[Q; P]`, columns
    /// `[v; w]`) with every nonzero off-diagonal block near and no far part.
    /// `k_j` is the mean of `A_jj` and `C_jj`. Errors (naming `stiffness` and the node)
    /// unless every node has the form `A_jj = C_jj = k_j > 0`, `B_jj = D_jj = 0` to
    /// [`DIAGONAL_FORM_TOL`] relative.
    pub fn from_dense(ks: &Mat<f64>) -> Result<Self, InputError> {
        Self::from_dense_split(ks, &|_, _| true)
    }

    /// As [`Self::from_dense`], with the pairs `(j, i)` for which `near(j, i)` is false
    /// (a symmetric predicate) in the far part.
    pub fn from_dense_split(
        ks: &Mat<f64>,
        near: &(dyn Fn(usize, usize) -> bool + Sync),
    ) -> Result<Self, InputError> {
        let m = ks.nrows();
        if m == 0 || m != ks.ncols() || !m.is_multiple_of(2) {
            return Err(InputError::invalid("stiffness", "must be square 2N×2N"));
        }
        let n = m / 2;
        let mut diag = Vec::with_capacity(n);
        for j in 0..n {
            let (a, c) = (ks[(j, j)], ks[(n + j, n + j)]);
            let (b, d) = (ks[(j, n + j)], ks[(n + j, j)]);
            let k = 0.5 * (a + c);
            let tol = DIAGONAL_FORM_TOL * k.abs();
            let ok = k > 0.0 && k.is_finite() && (a - c).abs() <= tol && b.abs() <= tol && d.abs() <= tol;
            if !ok {
                return Err(InputError::invalid(
                    "stiffness",
                    format!(
                        "node {j}: the large-N method needs A_jj = C_jj > 0 and B_jj = D_jj = 0, got \
                         A_jj = {a:e}, C_jj = {c:e}, B_jj = {b:e}, D_jj = {d:e}"
                    ),
                ));
            }
            diag.push(k);
        }
        type Rows = Vec<Vec<(u32, Block)>>;
        let (near_rows, far_rows): (Rows, Rows) = (0..n)
            .into_par_iter()
            .map(|j| {
                let (mut nr, mut fr) = (Vec::new(), Vec::new());
                for i in (0..n).filter(|&i| i != j) {
                    let b = [ks[(j, i)], ks[(j, n + i)], ks[(n + j, i)], ks[(n + j, n + i)]];
                    if b.iter().any(|x| *x != 0.0) {
                        if near(j, i) {
                            nr.push((i as u32, b));
                        } else {
                            fr.push((i as u32, b));
                        }
                    }
                }
                (nr, fr)
            })
            .unzip();
        Ok(DenseNodeOperator {
            n,
            diag,
            near: Csr::from_rows(near_rows),
            far: Csr::from_rows(far_rows),
        })
    }

    /// Number of stored (directed) far pairs.
    pub fn far_pairs(&self) -> usize {
        self.far.col.len()
    }
}

impl NodeOperator for DenseNodeOperator {
    fn n(&self) -> usize {
        self.n
    }
    fn diag(&self, j: usize) -> f64 {
        self.diag[j]
    }
    fn near_row(&self, j: usize) -> (&[u32], &[Block]) {
        self.near.row(j)
    }
    fn add_near(&self, x: &[f64], y: &mut [f64]) {
        self.near.add_product(x, y, Some(&self.diag));
    }
    fn far_lagged(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        if !self.far.col.is_empty() {
            self.far.add_product(x, &mut y, None);
        }
        y
    }
    fn memory_bytes(&self) -> usize {
        self.near.bytes() + self.far.bytes() + self.n * 8
    }
    fn near_pairs(&self) -> usize {
        self.near.col.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense node operator applies the matrix it was built from (a random symmetric
    /// matrix with the diagonal form; 1e-13 relative: sums of 2N O(1) products), and a
    /// matrix with a shear–normal diagonal coupling is refused naming the node.
    #[test]
    fn dense_node_operator_applies_its_matrix() {
        let n = 7;
        let m = 2 * n;
        let mut a = Mat::from_fn(m, m, |r, c| (((r * 31 + c * 17) % 23) as f64 - 11.0) / 23.0);
        for r in 0..m {
            for c in 0..r {
                a[(c, r)] = a[(r, c)];
            }
        }
        for j in 0..n {
            let k = 3.0 + j as f64;
            a[(j, j)] = k;
            a[(n + j, n + j)] = k;
            a[(j, n + j)] = 0.0;
            a[(n + j, j)] = 0.0;
        }
        let op = DenseNodeOperator::from_dense(&a).unwrap();
        let x: Vec<f64> = (0..m).map(|i| (i as f64 * 0.7).sin()).collect();
        let y = op.apply(&x);
        for r in 0..m {
            let want: f64 = (0..m).map(|c| a[(r, c)] * x[c]).sum();
            assert!((y[r] - want).abs() < 1e-13 * 10.0, "row {r}");
        }
        assert!((op.diag(3) - 6.0).abs() < 1e-15);
        // Split into near (|i − j| ≤ 2) and far: the same product.
        let split = DenseNodeOperator::from_dense_split(&a, &|j, i| j.abs_diff(i) <= 2).unwrap();
        assert!(split.far_pairs() > 0 && split.near_pairs() > 0);
        let y2 = split.apply(&x);
        for r in 0..m {
            assert!((y2[r] - y[r]).abs() < 1e-13 * 10.0, "row {r}");
        }
        a[(n + 2, 2)] = 0.5;
        let e = DenseNodeOperator::from_dense(&a).unwrap_err().to_string();
        assert!(e.contains("stiffness") && e.contains("node 2"), "{e}");
    }
}

/// The diagonal added by [`add_block_rows`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Diagonal<'a> {
    /// No diagonal.
    None,
    /// The same `k` on every node.
    Uniform(f64),
    /// `k_j` per node.
    PerNode(&'a [f64]),
}

/// `y_j += d_j x_j + Σ_i B_ji x_i` for the block rows `row_ptr`, `col`, `blocks` (CSR,
/// `x = [v; w]`, `y = [Q; P]`), rows in parallel with at least `min_len` rows a task. Each
/// row's sum runs in column order from the diagonal term, so the result does not depend on
/// the split or the thread count.
pub(crate) fn add_block_rows(
    row_ptr: &[usize],
    col: &[u32],
    blocks: &[Block],
    diag: Diagonal<'_>,
    x: &[f64],
    y: &mut [f64],
    min_len: usize,
) {
    let n = row_ptr.len() - 1;
    let (yq, yp) = y.split_at_mut(n);
    yq.par_iter_mut()
        .zip(yp.par_iter_mut())
        .enumerate()
        .with_min_len(min_len)
        .for_each(|(j, (q, p))| {
            let (mut sq, mut sp) = match diag {
                Diagonal::None => (0.0, 0.0),
                Diagonal::Uniform(k) => (k * x[j], k * x[n + j]),
                Diagonal::PerNode(d) => (d[j] * x[j], d[j] * x[n + j]),
            };
            let (s, e) = (row_ptr[j], row_ptr[j + 1]);
            for (&i, b) in col[s..e].iter().zip(&blocks[s..e]) {
                let (v, w) = (x[i as usize], x[n + i as usize]);
                sq += b[0] * v + b[1] * w;
                sp += b[2] * v + b[3] * w;
            }
            *q += sq;
            *p += sp;
        });
}
