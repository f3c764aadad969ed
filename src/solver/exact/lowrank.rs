//! The updates of the equality-set inverse since it was last written out, kept as a sum of
//! rank-1 terms: `G⁻¹ = S + Σ_t L_t C_tᵀ` with `S` the stored matrix.
//!
//! A bordering by k equalities adds k terms (`L = [G⁻¹b S⁻¹; −S⁻¹]`, `C = [cG⁻¹, −I]`), a
//! downdate by k equalities adds k terms (`L = −Q T⁻¹`, `C = R`). Reading the inverse then
//! costs one read of `S` plus O(K m) per right-hand side or left row (K terms), instead of a
//! read-write pass over `S` at every update: the terms are written into `S` in one pass only
//! when there are more than [`max_terms`] of them ([`LowRank::write_into`], O(K m²) flops,
//! one read-write of `S` per [`max_terms`] terms).
//!
//! Every entry of a term at or beyond the set's size is zero, so a bordering that grows the
//! set pads the existing terms with zeros as the bordering formula needs.

use super::simd::{axpy_terms, dot};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Terms kept before they are written into the stored inverse of an m×m set:
/// `m / 32`, at least 4 and at most 32 (about 10 events' updates at m ≥ 1024). A read of
/// the inverse pays 4 K m flops per vector for K terms (two dots and two axpys of length m
/// per term), about 2 p K m per event for p vectors and K/2 terms on average, against one
/// read-write pass over the m² entries of `S` saved per term; so K stays a small fraction
/// of m.
pub(super) fn max_terms(m: usize) -> usize {
    (m / 32).clamp(4, 32)
}

/// The terms `L_t`, `C_t` (each of stride `ld`, entries `m..ld` zero).
#[derive(Debug, Default)]
pub(super) struct LowRank {
    /// Number of terms.
    pub(super) k: usize,
    /// Stride of the term vectors (the stored inverse's column stride).
    ld: usize,
    /// `L_t` at `l[t·ld..(t + 1)·ld]`.
    l: Vec<f64>,
    /// `C_t` at `c[t·ld..(t + 1)·ld]`.
    c: Vec<f64>,
}

impl LowRank {
    /// Drop every term.
    pub(super) fn clear(&mut self) {
        self.k = 0;
    }

    /// Set the stride; only without terms.
    pub(super) fn set_ld(&mut self, ld: usize) {
        debug_assert!(self.k == 0 || self.ld == ld);
        self.ld = ld;
    }

    /// A new zero term `(L_t, C_t)`, each of length `ld`.
    pub(super) fn push(&mut self) -> (&mut [f64], &mut [f64]) {
        let (ld, t) = (self.ld, self.k);
        self.k += 1;
        for v in [&mut self.l, &mut self.c] {
            if v.len() < (t + 1) * ld {
                v.resize((t + 1) * ld, 0.0);
            }
            v[t * ld..(t + 1) * ld].fill(0.0);
        }
        (
            &mut self.l[t * ld..(t + 1) * ld],
            &mut self.c[t * ld..(t + 1) * ld],
        )
    }

    /// `L_t` (length `ld`).
    pub(super) fn l(&self, t: usize) -> &[f64] {
        &self.l[t * self.ld..(t + 1) * self.ld]
    }

    /// `C_t` (length `ld`).
    pub(super) fn c(&self, t: usize) -> &[f64] {
        &self.c[t * self.ld..(t + 1) * self.ld]
    }

    /// Swap entries `a`, `b` of every term (a symmetric permutation of the inverse).
    pub(super) fn swap(&mut self, a: usize, b: usize) {
        let ld = self.ld;
        for t in 0..self.k {
            self.l.swap(t * ld + a, t * ld + b);
            self.c.swap(t * ld + a, t * ld + b);
        }
    }

    /// Zero the entries `keep..m` of every term (the set shrinks to `keep`).
    pub(super) fn truncate(&mut self, keep: usize, m: usize) {
        let ld = self.ld;
        for t in 0..self.k {
            self.l[t * ld + keep..t * ld + m].fill(0.0);
            self.c[t * ld + keep..t * ld + m].fill(0.0);
        }
    }

    /// `out += Σ_t (C_t · b) L_t` over the first `m` entries (`b`, `out` of length m).
    pub(super) fn add_solve(&self, m: usize, b: &[f64], out: &mut [f64]) {
        if self.k == 0 {
            return;
        }
        let w: Vec<f64> = (0..self.k).map(|t| dot(&self.c(t)[..m], b)).collect();
        let terms = (0..self.k).map(|t| (w[t], &self.l(t)[..m]));
        axpy_terms(out, terms.filter(|t| t.0 != 0.0));
    }

    /// `out += Σ_t (l · L_t) C_t` over the first `m` entries (`row`, `out` of length m).
    pub(super) fn add_left(&self, m: usize, row: &[f64], out: &mut [f64]) {
        if self.k == 0 {
            return;
        }
        let v: Vec<f64> = (0..self.k).map(|t| dot(row, &self.l(t)[..m])).collect();
        let terms = (0..self.k).map(|t| (v[t], &self.c(t)[..m]));
        axpy_terms(out, terms.filter(|t| t.0 != 0.0));
    }

    /// `col += Σ_t C_t[j] L_t` (column `j` of the terms; `col` of length at most `ld`).
    pub(super) fn add_column(&self, j: usize, col: &mut [f64]) {
        let m = col.len();
        let terms = (0..self.k).map(|t| (self.c(t)[j], &self.l(t)[..m]));
        axpy_terms(col, terms.filter(|t| t.0 != 0.0));
    }

    /// `row += Σ_t L_t[i] C_t` (row `i` of the terms; `row` of length at most `ld`).
    pub(super) fn add_row(&self, i: usize, row: &mut [f64]) {
        let m = row.len();
        let terms = (0..self.k).map(|t| (self.l(t)[i], &self.c(t)[..m]));
        axpy_terms(row, terms.filter(|t| t.0 != 0.0));
    }

    /// Write the terms into the stored `m × m` matrix (`data`, column stride `ld`) and drop
    /// them: `S += L C` by faer's blocked `matmul` on the calling thread (one read-write
    /// pass over `S`, 2 K m² flops in register-blocked kernels).
    pub(super) fn write_into(&mut self, data: &mut [f64], m: usize) {
        let (ld, k) = (self.ld, self.k);
        self.k = 0;
        if m == 0 || k == 0 {
            return;
        }
        let s = MatMut::from_column_major_slice_with_stride_mut(&mut data[..(m - 1) * ld + m], m, m, ld);
        let l = MatRef::from_column_major_slice_with_stride(&self.l[..(k - 1) * ld + m], m, k, ld);
        let c = MatRef::from_column_major_slice_with_stride(&self.c[..(k - 1) * ld + m], m, k, ld);
        matmul(s, Accum::Add, l, c.transpose(), 1.0, Par::Seq);
    }
}
