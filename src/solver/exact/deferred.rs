//! Deferred updates of the equality-set inverse, applied column by column inside the next
//! pass over it: a bordering ([`Border`], `stored + L C`) and a downdate (`P − Q T⁻¹ R`).
//! Each is the same axpys in the same order as the immediate update, so the bits do not
//! depend on when it is applied; a column costs O(k m) for k equalities changed.

use super::simd::axpy_terms;

/// A deferred bordering update: the inverse is `stored + L C` with `L` (`size × k`,
/// column `t` at `l[t·size..]`) and `C` (`k × size`, column `j` at `c[j·k..]`), `size`
/// the set's size when it was bordered. `L = [G⁻¹b S⁻¹; −S⁻¹]`, `C = [cG⁻¹, −I]`, and the
/// stored inverse is the old `G⁻¹` padded with zeros, so `stored + L C` is the bordered
/// inverse of `EqSet::add`; applying it to a column is the same axpys in the same order
/// as the immediate update, so the bits are those of the immediate update. A symmetric
/// permutation of the set permutes the rows of `L` and the columns of `C` with the stored
/// inverse; a column whose update has been applied has its column of `C` zeroed.
#[derive(Debug, Default)]
pub(super) struct Border {
    pub(super) k: usize,
    pub(super) size: usize,
    pub(super) l: Vec<f64>,
    pub(super) c: Vec<f64>,
}

impl Border {
    /// Apply the deferred update to column `j` (`col` of length at least `size`).
    pub(super) fn apply(&self, j: usize, col: &mut [f64]) {
        self.apply_rows(j, col, 0..self.size);
    }

    /// The terms `(C[t, j], L_t[rows])` of column `j`'s update with `C[t, j] ≠ 0`.
    pub(super) fn terms(
        &self,
        j: usize,
        rows: std::ops::Range<usize>,
    ) -> impl Iterator<Item = (f64, &[f64])> {
        let (k, size) = (self.k, self.size);
        (0..k)
            .map(move |t| {
                (
                    self.c[j * k + t],
                    &self.l[t * size + rows.start..t * size + rows.end],
                )
            })
            .filter(|t| t.0 != 0.0)
    }

    /// Apply the deferred update to the rows `rows` of column `j`.
    pub(super) fn apply_rows(&self, j: usize, col: &mut [f64], rows: std::ops::Range<usize>) {
        axpy_terms(&mut col[rows.clone()], self.terms(j, rows));
    }

    /// Swap rows `a`, `b` of `L` and columns `a`, `b` of `C`.
    pub(super) fn swap(&mut self, a: usize, b: usize) {
        let (k, size) = (self.k, self.size);
        for t in 0..k {
            self.l.swap(t * size + a, t * size + b);
            self.c.swap(a * k + t, b * k + t);
        }
    }
}

/// The deferred updates of column `j` (`col` of length `keep + k`): the bordering (if any),
/// then the downdate `col[..keep] −= Σ_t col[keep + t] · qt_t` (if `qt`). The rows
/// `keep..` (the downdate's `R`) are bordered first, then each entry of `col[..keep]` gets
/// the bordering's terms and the downdate's in one pass: per entry the sums of the two
/// updates applied one after the other, in the same order.
pub(super) fn update_column(
    col: &mut [f64],
    j: usize,
    keep: usize,
    border: Option<&Border>,
    qt: Option<&[f64]>,
) {
    match (border, qt) {
        (Some(b), None) => b.apply(j, col),
        (None, Some(qt)) => downdate_column(col, keep, qt),
        (Some(b), Some(qt)) => {
            b.apply_rows(j, col, keep..col.len());
            let (top, r) = col.split_at_mut(keep);
            let down = r
                .iter()
                .enumerate()
                .map(|(t, &rt)| (-rt, &qt[t * keep..(t + 1) * keep]));
            axpy_terms(top, b.terms(j, 0..keep).chain(down));
        }
        (None, None) => {}
    }
}

/// One column of the downdate `P − (Q T⁻¹) R`: `col[..keep] −= Σ_t col[keep + t] · qt_t`
/// (`col` of length keep + k, `qt` keep×k column-major).
fn downdate_column(col: &mut [f64], keep: usize, qt: &[f64]) {
    let (top, r) = col.split_at_mut(keep);
    let terms = r
        .iter()
        .enumerate()
        .map(|(t, &rt)| (-rt, &qt[t * keep..(t + 1) * keep]));
    axpy_terms(top, terms);
}
