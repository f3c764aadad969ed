//! The dense linear-algebra types of the crate and a few small kernels on them.
//!
//! Every dense matrix is a faer [`Mat<f64>`] and every dense vector a faer [`Col<f64>`]
//! (re-exported here). Decompositions are faer's (blocked Cholesky / LU); large products
//! use faer's `matmul`. The kernels below are the ones the event-driven solver calls in
//! its inner loops, written as plain loops in a fixed summation order:
//!
//! - [`mat_vec`] `A x` as one axpy per column in column order (O(mn)),
//! - [`mat_mul`] `A B` as [`mat_vec`] per column of `B` (O(mnk), for products with one
//!   small dimension),
//! - [`dot`] with eight interleaved partial sums (O(n)),
//! - [`amax`] / [`mat_amax`] `max |x_i|` (NaN entries ignored, 0 for an empty input).
//!
//! The fixed order makes results independent of the CPU's SIMD width, so a system gives the
//! same W, β and event counts on every machine.

pub use faer::{Col, ColRef, Mat, MatRef};

/// Vector operations on a [`Col<f64>`] in the fixed order of this module's kernels
/// (faer's owned column is always contiguous, so the slice views never fail).
pub trait ColExt {
    /// The entries as a slice.
    fn as_slice(&self) -> &[f64];
    /// The entries as a mutable slice.
    fn as_mut_slice(&mut self) -> &mut [f64];
    /// Number of entries.
    fn len(&self) -> usize {
        self.as_slice().len()
    }
    /// Whether the column has no entries.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `max_i |x_i|` ([`amax`]).
    fn amax(&self) -> f64 {
        amax(self.as_slice())
    }
    /// `xᵀ y` ([`dot`]).
    fn dot(&self, y: &Col<f64>) -> f64 {
        dot(self.as_slice(), y.as_slice())
    }
    /// `x ← x + a y`, entry by entry.
    fn axpy(&mut self, a: f64, y: &Col<f64>) {
        for (xi, yi) in self.as_mut_slice().iter_mut().zip(y.as_slice()) {
            *xi += a * yi;
        }
    }
}

impl ColExt for Col<f64> {
    fn as_slice(&self) -> &[f64] {
        self.as_ref()
            .try_as_col_major()
            .expect("an owned faer column is contiguous")
            .as_slice()
    }
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self.as_mut()
            .try_as_col_major_mut()
            .expect("an owned faer column is contiguous")
            .as_slice_mut()
    }
}

/// Matrix operations on a [`Mat<f64>`] in the fixed order of this module's kernels.
pub trait MatExt {
    /// `max_ij |a_ij|` ([`mat_amax`]).
    fn amax(&self) -> f64;
    /// `A x` ([`mat_vec`]).
    fn mul_vec(&self, x: &Col<f64>) -> Col<f64>;
    /// Every entry, column by column.
    fn entries(&self) -> impl Iterator<Item = &f64> + '_;
}

impl MatExt for Mat<f64> {
    fn amax(&self) -> f64 {
        mat_amax(self)
    }
    fn mul_vec(&self, x: &Col<f64>) -> Col<f64> {
        mat_vec(self.as_ref(), x.as_slice())
    }
    fn entries(&self) -> impl Iterator<Item = &f64> + '_ {
        mat_iter(self)
    }
}

/// A column holding a copy of `values`.
pub fn col(values: &[f64]) -> Col<f64> {
    Col::from_fn(values.len(), |i| values[i])
}

/// A column of `n` entries all equal to `value`.
pub fn col_full(n: usize, value: f64) -> Col<f64> {
    Col::from_fn(n, |_| value)
}

/// A matrix from row-major `values` (`nrows × ncols`).
pub fn mat_from_rows(nrows: usize, ncols: usize, values: &[f64]) -> Mat<f64> {
    assert_eq!(values.len(), nrows * ncols, "mat_from_rows: length mismatch");
    Mat::from_fn(nrows, ncols, |i, j| values[i * ncols + j])
}

/// A square diagonal matrix with diagonal `d`.
pub fn mat_diagonal(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// The diagonal of a matrix as a column.
pub fn diagonal(a: &Mat<f64>) -> Col<f64> {
    Col::from_fn(a.nrows().min(a.ncols()), |i| a[(i, i)])
}

/// `max_i |x_i|` (0 for an empty slice; NaN entries do not count).
pub fn amax(x: &[f64]) -> f64 {
    x.iter()
        .fold(0.0, |m: f64, v| if v.abs() > m { v.abs() } else { m })
}

/// `max_ij |a_ij|` (0 for an empty matrix; NaN entries do not count).
pub fn mat_amax(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| amax(a.col_as_slice(j)))
        .fold(0.0, f64::max)
}

/// Every entry of `a`, column by column.
pub fn mat_iter(a: &Mat<f64>) -> impl Iterator<Item = &f64> + '_ {
    (0..a.ncols()).flat_map(move |j| a.col_as_slice(j).iter())
}

/// `aᵀ b` with eight interleaved partial sums, combined as `(s0+s4)+(s1+s5)+(s2+s6)+(s3+s7)`,
/// then the remainder in order.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "dot: length mismatch");
    let mut acc = [0.0f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for t in 0..8 {
            acc[t] += x[t] * y[t];
        }
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        res += x * y;
    }
    res
}

/// `A x` as one axpy per column of `A`, in column order.
pub fn mat_vec(a: MatRef<'_, f64>, x: &[f64]) -> Col<f64> {
    assert_eq!(a.ncols(), x.len(), "mat_vec: dimension mismatch");
    let mut out = Col::zeros(a.nrows());
    mat_vec_into(a, x, out.as_mut_slice());
    out
}

/// `out = A x` (as [`mat_vec`], into a buffer of length `nrows`).
pub fn mat_vec_into(a: MatRef<'_, f64>, x: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (j, &xj) in x.iter().enumerate() {
        let colj = a.col(j);
        match colj.try_as_col_major() {
            Some(c) => {
                for (o, v) in out.iter_mut().zip(c.as_slice()) {
                    *o += v * xj;
                }
            }
            None => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o += colj[i] * xj;
                }
            }
        }
    }
}

/// `A B` as [`mat_vec`] per column of `B`: for products with a small dimension (the
/// bordering updates of the exact solver); large products use faer's `matmul`.
pub fn mat_mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    assert_eq!(a.ncols(), b.nrows(), "mat_mul: dimension mismatch");
    let mut out = Mat::zeros(a.nrows(), b.ncols());
    let mut buf = vec![0.0; b.nrows()];
    for j in 0..b.ncols() {
        for (i, v) in buf.iter_mut().enumerate() {
            *v = b[(i, j)];
        }
        mat_vec_into(a, &buf, out.col_as_slice_mut(j));
    }
    out
}

/// `A` factorised by faer's LU with partial pivoting, refused (`None`) when a pivot is NaN
/// or `|u_ii| ≤ min_pivot` (numerically singular at the caller's threshold).
pub fn lu_checked(a: &Mat<f64>, min_pivot: f64) -> Option<faer::linalg::solvers::PartialPivLu<f64>> {
    let lu = a.partial_piv_lu();
    let u = lu.U();
    let singular = (0..u.nrows()).any(|i| {
        let d = u[(i, i)];
        d.is_nan() || d.abs() <= min_pivot
    });
    (!singular).then_some(lu)
}

/// `A⁻¹` by [`lu_checked`] (`None` when numerically singular at `min_pivot`).
pub fn inverse_checked(a: &Mat<f64>, min_pivot: f64) -> Option<Mat<f64>> {
    use faer::linalg::solvers::DenseSolveCore;
    match a.nrows() {
        0 => return Some(Mat::zeros(0, 0)),
        // The commonest case in the exact solver's bordering updates (one equality joins
        // or leaves): the LU of a 1×1 matrix is the entry itself, and its inverse 1/a is
        // what the general routine returns, without its allocations.
        1 => {
            let d = a[(0, 0)];
            return (!(d.is_nan() || d.abs() <= min_pivot)).then(|| Mat::from_fn(1, 1, |_, _| 1.0 / d));
        }
        _ => {}
    }
    lu_checked(a, min_pivot).map(|lu| lu.inverse())
}

/// `A⁻¹ b` by [`lu_checked`] (`None` when numerically singular at `min_pivot`).
pub fn solve_checked(a: &Mat<f64>, b: &[f64], min_pivot: f64) -> Option<Col<f64>> {
    use faer::linalg::solvers::Solve;
    if a.nrows() == 0 {
        return Some(Col::zeros(0));
    }
    lu_checked(a, min_pivot).map(|lu| lu.solve(col(b)))
}

/// faer's LU with partial pivoting and its solve, on buffers kept between calls: the
/// many small systems of a rate problem (one per node mode, one per Lemke clean-up) then
/// allocate nothing. It runs faer's own in-place kernels (`lu_in_place`,
/// `solve_in_place_with_conj`), so its results are bit-identical to [`solve_checked`]
/// (tested below).
pub struct LuWork {
    lu: Mat<f64>,
    x: Mat<f64>,
    inv: Mat<f64>,
    fwd: Vec<usize>,
    bwd: Vec<usize>,
    mem: faer::dyn_stack::MemBuffer,
    mem_len: usize,
}

impl std::fmt::Debug for LuWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LuWork")
            .field("capacity", &self.lu.nrows())
            .finish()
    }
}

impl Default for LuWork {
    fn default() -> Self {
        LuWork {
            lu: Mat::zeros(0, 0),
            x: Mat::zeros(0, 1),
            inv: Mat::zeros(0, 0),
            fwd: Vec::new(),
            bwd: Vec::new(),
            mem: faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            mem_len: 0,
        }
    }
}

/// Reused buffers for the positive-definiteness test of small symmetric matrices by faer's
/// in-place Cholesky (the kernel and default regularisation of `faer::Llt::new`, so the
/// same decision), without an allocation per test.
pub struct LltWork {
    l: Mat<f64>,
    mem: faer::dyn_stack::MemBuffer,
    mem_len: usize,
}

impl std::fmt::Debug for LltWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LltWork")
            .field("capacity", &self.l.nrows())
            .finish()
    }
}

impl Default for LltWork {
    fn default() -> Self {
        LltWork {
            l: Mat::zeros(0, 0),
            mem: faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            mem_len: 0,
        }
    }
}

impl LltWork {
    /// True if the `k×k` symmetric matrix whose lower triangle is `A_ij = a(i, j)`
    /// (`i ≥ j`) has a Cholesky factor `L Lᵀ` (faer's LLᵀ succeeds).
    pub fn is_positive_definite(&mut self, k: usize, a: impl Fn(usize, usize) -> f64) -> bool {
        use faer::dyn_stack::{MemStack, StackReq};
        use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
        self.l.resize_with(k, k, |_, _| 0.0);
        for j in 0..k {
            for (i, v) in self.l.col_as_slice_mut(j).iter_mut().enumerate() {
                *v = if i >= j { a(i, j) } else { 0.0 };
            }
        }
        let par = factor_parallelism(k);
        let req: StackReq = cholesky_in_place_scratch::<f64>(k, par, Default::default());
        if req.size_bytes() > self.mem_len {
            self.mem = faer::dyn_stack::MemBuffer::new(req);
            self.mem_len = req.size_bytes();
        }
        cholesky_in_place(
            self.l.as_mut(),
            Default::default(),
            par,
            MemStack::new(&mut self.mem),
            Default::default(),
        )
        .is_ok()
    }
}

/// Below this order a factorisation (LU, Cholesky) runs on the calling thread: the exact solver factors many tiny
/// matrices (Schur complements of 1–4 rows, rate blocks), where handing work to the rayon
/// pool costs more than the factorisation (measured: 25 % of a 10-crack steady cycle).
const LU_PARALLEL_MIN: usize = 192;

/// faer's global parallelism for a factorisation of order `k` ≥ [`LU_PARALLEL_MIN`], sequential below.
fn factor_parallelism(k: usize) -> faer::Par {
    if k >= LU_PARALLEL_MIN {
        faer::get_global_parallelism()
    } else {
        faer::Par::Seq
    }
}

impl LuWork {
    /// Factor the `k×k` matrix `A_ij = a(i, j)` in place (faer's `lu_in_place`) with scratch
    /// for `rhs_cols` right-hand sides or an inverse; `false` when a pivot is NaN or
    /// `|u_ii| ≤ min_pivot`.
    fn factor(&mut self, k: usize, a: impl Fn(usize, usize) -> f64, min_pivot: f64) -> bool {
        use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
        use faer::linalg::lu::partial_pivoting::{factor, inverse, solve};
        self.lu.resize_with(k, k, |_, _| 0.0);
        for j in 0..k {
            for (i, v) in self.lu.col_as_slice_mut(j).iter_mut().enumerate() {
                *v = a(i, j);
            }
        }
        let par = factor_parallelism(k);
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, f64>(k, k, par, Default::default()),
            solve::solve_in_place_scratch::<usize, f64>(k, 1, par),
            inverse::inverse_scratch::<usize, f64>(k, par),
        ]);
        if req.size_bytes() > self.mem_len {
            self.mem = MemBuffer::new(req);
            self.mem_len = req.size_bytes();
        }
        self.fwd.resize(k, 0);
        self.bwd.resize(k, 0);
        factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.fwd,
            &mut self.bwd,
            par,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        !(0..k).any(|i| {
            let d = self.lu[(i, i)];
            d.is_nan() || d.abs() <= min_pivot
        })
    }

    /// `A⁻¹ b` for the `k×k` matrix `A_ij = a(i, j)`, `None` when a pivot of its LU is NaN
    /// or `|u_ii| ≤ min_pivot` ([`solve_checked`]'s rule and arithmetic).
    pub fn solve_checked(
        &mut self,
        k: usize,
        a: impl Fn(usize, usize) -> f64,
        b: impl Fn(usize) -> f64,
        min_pivot: f64,
    ) -> Option<&[f64]> {
        use faer::dyn_stack::MemStack;
        self.x.resize_with(k, 1, |_, _| 0.0);
        for i in 0..k {
            self.x[(i, 0)] = b(i);
        }
        if k == 0 {
            return Some(self.x.col_as_slice(0));
        }
        if !self.factor(k, a, min_pivot) {
            return None;
        }
        let par = factor_parallelism(k);
        // SAFETY: `fwd` and `bwd` are the inverse permutations written by `lu_in_place`.
        let perm = unsafe { faer::perm::PermRef::new_unchecked(&self.fwd, &self.bwd, k) };
        faer::linalg::lu::partial_pivoting::solve::solve_in_place_with_conj(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            faer::Conj::No,
            self.x.as_mut(),
            par,
            MemStack::new(&mut self.mem),
        );
        Some(self.x.col_as_slice(0))
    }

    /// `A⁻¹` for the `k×k` matrix `A_ij = a(i, j)` (into a buffer of this workspace),
    /// `None` when numerically singular ([`inverse_checked`]'s rule and arithmetic,
    /// including its direct `1/a` for `k = 1`).
    pub fn inverse_checked(
        &mut self,
        k: usize,
        a: impl Fn(usize, usize) -> f64,
        min_pivot: f64,
    ) -> Option<&Mat<f64>> {
        use faer::dyn_stack::MemStack;
        self.inv.resize_with(k, k, |_, _| 0.0);
        if k == 1 {
            let d = a(0, 0);
            if d.is_nan() || d.abs() <= min_pivot {
                return None;
            }
            self.inv[(0, 0)] = 1.0 / d;
            return Some(&self.inv);
        }
        if k == 0 {
            return Some(&self.inv);
        }
        if !self.factor(k, a, min_pivot) {
            return None;
        }
        let par = factor_parallelism(k);
        // SAFETY: `fwd` and `bwd` are the inverse permutations written by `lu_in_place`.
        let perm = unsafe { faer::perm::PermRef::new_unchecked(&self.fwd, &self.bwd, k) };
        faer::linalg::lu::partial_pivoting::inverse::inverse(
            self.inv.as_mut(),
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            par,
            MemStack::new(&mut self.mem),
        );
        Some(&self.inv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact small cases (integers: every sum is exact, so equality is the right test).
    #[test]
    #[allow(clippy::float_cmp)]
    fn kernels_on_exact_integers() {
        let a = mat_from_rows(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(mat_vec(a.as_ref(), &[1.0, 0.0, -1.0]).as_slice(), &[-2.0, -2.0]);
        let b = mat_from_rows(3, 1, &[1.0, 0.0, -1.0]);
        assert_eq!(mat_mul(a.as_ref(), b.as_ref()).col_as_slice(0), &[-2.0, -2.0]);
        let x: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(dot(&x, &x), 506.0);
        assert_eq!(amax(&[1.0, -7.0, f64::NAN, 3.0]), 7.0);
        assert_eq!(mat_amax(&a), 6.0);
        assert_eq!(diagonal(&a).as_slice(), &[1.0, 5.0]);
        assert_eq!(
            mat_iter(&a).copied().collect::<Vec<_>>(),
            vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0]
        );
    }

    /// [`LltWork`] must decide positive definiteness as faer's allocating `Llt::new` does
    /// (the second route): random symmetric matrices around the definiteness boundary
    /// (`B Bᵀ + s I` with `s` from clearly negative to clearly positive), sizes 1–12 and 200.
    #[test]
    fn llt_work_decides_as_faer_llt() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut work = LltWork::default();
        let (mut yes, mut no) = (0, 0);
        for trial in 0..300 {
            let k = if trial == 299 { 200 } else { 1 + trial % 12 };
            let b = Mat::from_fn(k, k, |_, _| rng.random_range(-1.0..1.0));
            let shift = rng.random_range(-0.5..0.5);
            let a = Mat::from_fn(k, k, |i, j| {
                (0..k).map(|l| b[(i, l)] * b[(j, l)]).sum::<f64>() + if i == j { shift } else { 0.0 }
            });
            let want = a.llt(faer::Side::Lower).is_ok();
            assert_eq!(
                work.is_positive_definite(k, |i, j| a[(i, j)]),
                want,
                "trial {trial}"
            );
            if want { yes += 1 } else { no += 1 }
        }
        // Both verdicts occur, so the comparison tests both branches.
        assert!(yes > 20 && no > 20, "{yes} definite, {no} not");
    }

    /// [`LuWork`] runs faer's kernels in place: its solutions must equal
    /// [`solve_checked`]'s bit for bit, and its singularity verdicts likewise.
    #[test]
    fn lu_work_is_bit_identical_to_solve_checked() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut work = LuWork::default();
        for trial in 0..400 {
            let k = if trial >= 397 {
                [40, 97, 200][trial - 397]
            } else {
                1 + trial % 13
            };
            let a = Mat::from_fn(k, k, |_, _| rng.random_range(-1.0..1.0));
            let b: Vec<f64> = (0..k).map(|_| rng.random_range(-1.0..1.0)).collect();
            // Every fifth matrix is singular (a repeated column) or near it.
            let mut a = a;
            if trial % 5 == 0 && k > 1 {
                for i in 0..k {
                    a[(i, k - 1)] = a[(i, 0)] * if trial % 10 == 0 { 1.0 } else { 1.0 + 1e-14 };
                }
            }
            let min_pivot = 1e-12;
            let want = solve_checked(&a, &b, min_pivot);
            let got = work.solve_checked(k, |i, j| a[(i, j)], |i| b[i], min_pivot);
            match (want, got) {
                (Some(w), Some(g)) => {
                    let w: Vec<u64> = w.iter().map(|v| v.to_bits()).collect();
                    let g: Vec<u64> = g.iter().map(|v| v.to_bits()).collect();
                    assert_eq!(w, g, "trial {trial}");
                }
                (None, None) => {}
                (w, g) => panic!("trial {trial}: {:?} vs {:?}", w.is_some(), g.is_some()),
            }
            let want = inverse_checked(&a, min_pivot);
            let got = work.inverse_checked(k, |i, j| a[(i, j)], min_pivot);
            match (want, got) {
                (Some(w), Some(g)) => {
                    let w: Vec<u64> = mat_iter(&w).map(|v| v.to_bits()).collect();
                    let g: Vec<u64> = mat_iter(g).map(|v| v.to_bits()).collect();
                    assert_eq!(w, g, "inverse, trial {trial}");
                }
                (None, None) => {}
                (w, g) => panic!("inverse, trial {trial}: {:?} vs {:?}", w.is_some(), g.is_some()),
            }
        }
    }
}
