//! Lemke's tableau: the explicit basis inverse, its Gauss–Jordan pivots, the
//! lexicographic ratio test and the clean-up of the final basis (see the
//! [module docs](super) for the method). Cost per pivot O(n²); the buffers come from a
//! [`LemkeWork`] so a pivot allocates nothing.

use super::{LcpStatus, LemkeOptions, LemkeWork, REFACTOR_EVERY, check_with};
use crate::dense::{ColExt, LuWork, Mat, amax, col, mat_iter, mat_vec_into};

/// Dense Lemke tableau: basis, explicit `B⁻¹` and `x̄ = B⁻¹ q`, and the scratch vectors
/// of one pivot (allocated once per solve, so a pivot allocates nothing).
///
/// Variables are numbered `0..n` for `w`, `n..2n` for `z`, `2n` for `z0`; their
/// original columns in `I w − M z − d z0 = q` are `e_i`, `−M_{·,j}`, `−d`.
struct Tableau<'a> {
    m: &'a Mat<f64>,
    q: &'a [f64],
    n: usize,
    basis: Vec<usize>,
    binv: Mat<f64>,
    xb: Vec<f64>,
    /// The entering column `ā = B⁻¹ a_var` of the current pivot.
    col: Vec<f64>,
    /// Scratch of [`Tableau::pivot`]: the update vector and the pivot row of `B⁻¹`.
    u: Vec<f64>,
    row: Vec<f64>,
    /// Scratch of the ratio test: eligible rows and the rows tied at each level.
    rows: Vec<usize>,
    ties: Vec<usize>,
    kept: Vec<usize>,
}

impl<'a> Tableau<'a> {
    /// The starting tableau (basis `{w}`, `B⁻¹ = I`), on the buffers of `work`.
    fn new(m: &'a Mat<f64>, q: &'a [f64], work: &mut LemkeWork) -> Self {
        let n = q.len();
        let mut binv = std::mem::replace(&mut work.binv, Mat::zeros(0, 0));
        binv.resize_with(n, n, |_, _| 0.0);
        for j in 0..n {
            let c = binv.col_as_slice_mut(j);
            c.fill(0.0);
            c[j] = 1.0;
        }
        let vec_n = |v: &mut Vec<f64>| {
            let mut v = std::mem::take(v);
            v.clear();
            v.resize(n, 0.0);
            v
        };
        let mut basis = std::mem::take(&mut work.basis);
        basis.clear();
        basis.extend(0..n);
        let mut xb = vec_n(&mut work.xb);
        xb.copy_from_slice(q);
        let take = |v: &mut Vec<usize>| {
            let mut v = std::mem::take(v);
            v.clear();
            v
        };
        Tableau {
            m,
            q,
            n,
            basis,
            binv,
            xb,
            col: vec_n(&mut work.col),
            u: vec_n(&mut work.u),
            row: vec_n(&mut work.row),
            rows: take(&mut work.rows),
            ties: take(&mut work.ties),
            kept: take(&mut work.kept),
        }
    }

    /// Return the buffers to `work` for the next solve.
    fn give_back(self, work: &mut LemkeWork) {
        work.binv = self.binv;
        work.basis = self.basis;
        work.xb = self.xb;
        work.col = self.col;
        work.u = self.u;
        work.row = self.row;
        work.rows = self.rows;
        work.ties = self.ties;
        work.kept = self.kept;
    }

    fn z0(&self) -> usize {
        2 * self.n
    }

    fn complement(&self, var: usize) -> usize {
        if var < self.n { var + self.n } else { var - self.n }
    }

    /// Write the original column of a variable into `out` (length n).
    fn column_into(&self, var: usize, out: &mut [f64]) {
        let n = self.n;
        if var < n {
            out.fill(0.0);
            out[var] = 1.0;
        } else if var < 2 * n {
            let c = self.m.col_as_slice(var - n);
            for (o, v) in out.iter_mut().zip(c) {
                *o = -v;
            }
        } else {
            out.fill(-1.0);
        }
    }

    /// `ā = B⁻¹ a_var`, into `self.col`.
    fn entering_column(&mut self, var: usize) {
        let n = self.n;
        let col = &mut self.col;
        if var < n {
            col.copy_from_slice(self.binv.col_as_slice(var));
        } else if var < 2 * n {
            mat_vec_into(self.binv.as_ref(), self.m.col_as_slice(var - n), col);
            col.iter_mut().for_each(|v| *v = -*v);
        } else {
            // Minus the sum of the columns, added in column order.
            col.fill(0.0);
            for j in 0..n {
                for (o, v) in col.iter_mut().zip(self.binv.col_as_slice(j)) {
                    *o += v;
                }
            }
            col.iter_mut().for_each(|v| *v = -*v);
        }
    }

    /// Gauss–Jordan pivot on row `r` with the entering column `self.col = B⁻¹ a_var`:
    /// `B⁻¹ ← B⁻¹ − u B⁻¹_{r,·}`, `u = (col − e_r)/col_r` (and the same for `x̄`).
    fn pivot(&mut self, r: usize, var: usize) {
        let p = self.col[r];
        let u = &mut self.u;
        u.copy_from_slice(&self.col);
        u[r] -= 1.0;
        u.iter_mut().for_each(|v| *v /= p);
        for (j, rj) in self.row.iter_mut().enumerate() {
            *rj = self.binv[(r, j)];
        }
        // Rank-1 update B⁻¹ ← B⁻¹ − u rowᵀ, column by column.
        for (j, &rj) in self.row.iter().enumerate() {
            for (b, &ui) in self.binv.col_as_slice_mut(j).iter_mut().zip(u.iter()) {
                *b += -rj * ui;
            }
        }
        let xr = self.xb[r];
        for (x, &ui) in self.xb.iter_mut().zip(u.iter()) {
            *x += -xr * ui;
        }
        self.basis[r] = var;
    }

    fn basis_matrix(&self) -> Mat<f64> {
        let mut b = Mat::zeros(self.n, self.n);
        for (r, &var) in self.basis.iter().enumerate() {
            self.column_into(var, b.col_as_slice_mut(r));
        }
        b
    }

    /// Recompute `B⁻¹` and `x̄` from the original columns (LU with partial pivoting).
    /// Keeps the updated values if the basis matrix is numerically singular.
    fn refactor(&mut self) {
        use faer::linalg::solvers::{DenseSolveCore, Solve};
        let lu = self.basis_matrix().partial_piv_lu();
        let (inv, x) = (lu.inverse(), lu.solve(col(self.q)));
        if mat_iter(&inv).chain(x.iter()).all(|v| v.is_finite()) {
            self.binv = inv;
            self.xb.copy_from_slice(x.as_slice());
        }
    }

    /// `z` of the basis re-solved from the original data (`B x_B = q` by faer's LU with
    /// partial pivoting, on the workspace `lu`) into `out`; `false` if `x_B` is not finite.
    fn resolve_z(&self, lu: &mut LuWork, out: &mut [f64]) -> bool {
        let n = self.n;
        let entry = |i: usize, r: usize| {
            let var = self.basis[r];
            if var < n {
                if i == var { 1.0 } else { 0.0 }
            } else if var < 2 * n {
                -self.m[(i, var - n)]
            } else {
                -1.0
            }
        };
        match lu.solve_checked(n, entry, |i| self.q[i], f64::NEG_INFINITY) {
            Some(x) if x.iter().all(|v| v.is_finite()) => {
                self.z_into(x, out);
                true
            }
            _ => false,
        }
    }

    /// `z` read from basic values `xb` into `z` (length n; nonbasic z are 0, `z0` is
    /// dropped).
    fn z_into(&self, xb: &[f64], z: &mut [f64]) {
        let n = self.n;
        z.fill(0.0);
        for (r, &var) in self.basis.iter().enumerate() {
            if (n..2 * n).contains(&var) {
                z[var - n] = xb[r];
            }
        }
    }

    /// Ratio test for the entering column `self.col`; `None` means ray termination.
    fn ratio_test(&mut self, tol: f64) -> Option<usize> {
        let amax = amax(&self.col);
        if !(amax > 0.0 && amax.is_finite()) {
            return None;
        }
        self.rows.clear();
        let col = &self.col;
        self.rows.extend((0..self.n).filter(|&i| col[i] > tol * amax));
        if self.rows.is_empty() {
            return None;
        }
        let mut lex = Lex {
            rows: &self.rows,
            ties: &mut self.ties,
            kept: &mut self.kept,
        };
        Some(lex.min(&self.binv, &self.xb, &self.basis, self.n, &self.col, true, tol))
    }
}

/// The scratch of one lexicographic ratio test.
struct Lex<'s> {
    rows: &'s [usize],
    ties: &'s mut Vec<usize>,
    kept: &'s mut Vec<usize>,
}

impl Lex<'_> {
    /// Lexicographic minimum ratio test over `rows` with positive denominators `den`:
    /// minimise `(x̄_i, B⁻¹_{i,·}) / den_i`. With `clamp`, `x̄_i` is replaced by
    /// `max(x̄_i, 0)` (basic values are nonnegative in exact arithmetic after the first
    /// pivot). Returns the chosen row; prefers `z0` (variable `2n`) among first-level ties.
    #[allow(clippy::too_many_arguments)]
    fn min(
        &mut self,
        binv: &Mat<f64>,
        xb: &[f64],
        basis: &[usize],
        n: usize,
        den: &[f64],
        clamp: bool,
        tol: f64,
    ) -> usize {
        let rows = self.rows;
        let dmax = rows.iter().map(|&i| den[i]).fold(0.0, f64::max);
        let xval = |i: usize| if clamp { xb[i].max(0.0) } else { xb[i] };
        let theta = rows
            .iter()
            .map(|&i| xval(i) / den[i])
            .fold(f64::INFINITY, f64::min);
        let thr = tol * (amax(xb) + theta.abs() * dmax);
        let fallback = rows[0];
        let ties = &mut *self.ties;
        ties.clear();
        ties.extend(rows.iter().copied().filter(|&i| xval(i) - theta * den[i] <= thr));
        if ties.is_empty() {
            // Only with non-finite values (a blown-up tableau); the caller's final
            // check reports it.
            return fallback;
        }
        if let Some(&r) = ties.iter().find(|&&i| basis[i] == 2 * n) {
            return r;
        }
        let mut k = 0;
        while ties.len() > 1 && k < n {
            let c = binv.col_as_slice(k);
            let mu = ties.iter().map(|&i| c[i] / den[i]).fold(f64::INFINITY, f64::min);
            let thr = tol * (amax(c) + mu.abs() * dmax);
            self.kept.clear();
            self.kept
                .extend(ties.iter().copied().filter(|&i| c[i] - mu * den[i] <= thr));
            if self.kept.is_empty() {
                break;
            }
            std::mem::swap(ties, self.kept);
            k += 1;
        }
        // Still tied (only possible through round-off): take the largest pivot.
        ties.iter()
            .copied()
            .max_by(|&a, &b| den[a].total_cmp(&den[b]))
            .unwrap_or(fallback)
    }
}

/// [`lemke`] on data already scaled to O(1) (no validation, `q` not all ≥ 0).
pub(super) fn lemke_scaled(
    work: &mut LemkeWork,
    m: &Mat<f64>,
    q: &[f64],
    opts: &LemkeOptions,
) -> (LcpStatus, usize) {
    let mut t = Tableau::new(m, q, work);
    let out = lemke_path(&mut t, opts, work);
    t.give_back(work);
    out
}

/// Lemke's pivot path and clean-up on the tableau `t`: the status and the pivot count,
/// with `z` (of the scaled problem) left in `work.z`.
fn lemke_path(t: &mut Tableau<'_>, opts: &LemkeOptions, work: &mut LemkeWork) -> (LcpStatus, usize) {
    let (m, q, n) = (t.m, t.q, t.n);
    let tol = opts.tol;
    let cap = opts.pivot_cap(n);
    let z0 = t.z0();

    // First pivot: z0 enters at the lexicographically most negative row of (q, I).
    let ones = vec![1.0; n];
    t.rows.extend(0..n);
    let r = Lex {
        rows: &t.rows,
        ties: &mut t.ties,
        kept: &mut t.kept,
    }
    .min(&t.binv, &t.xb, &t.basis, n, &ones, false, tol);
    let mut leaving = t.basis[r];
    t.entering_column(z0);
    t.pivot(r, z0);
    let mut pivots = 1;

    loop {
        let entering = t.complement(leaving);
        if pivots >= cap {
            t.z_into(&t.xb, &mut work.z);
            return (LcpStatus::PivotLimit, pivots);
        }
        if pivots.is_multiple_of(REFACTOR_EVERY) {
            t.refactor();
        }
        t.entering_column(entering);
        let Some(r) = t.ratio_test(tol) else {
            t.z_into(&t.xb, &mut work.z);
            return (LcpStatus::RayTermination, pivots);
        };
        leaving = t.basis[r];
        t.pivot(r, entering);
        pivots += 1;
        if leaving == z0 {
            break;
        }
    }

    // Clean-up: candidates from the re-solved basis and from the tableau, each raw and
    // clamped to z ≥ 0; keep the one with the smallest residual.
    let (mut raw, mut clamped) = (vec![0.0; n], vec![0.0; n]);
    let mut best: Option<f64> = None;
    for source in 0..2 {
        if source == 0 {
            if !t.resolve_z(&mut work.lu, &mut raw) {
                continue;
            }
        } else {
            t.z_into(&t.xb, &mut raw);
        }
        for (c, v) in clamped.iter_mut().zip(&raw) {
            *c = v.max(0.0);
        }
        for cand in [&clamped, &raw] {
            let r = check_with(m, q, cand, 0.0, &mut work.w);
            if best.is_none_or(|rb| r < rb) {
                best = Some(r);
                work.z.copy_from_slice(cand);
            }
        }
    }
    let r = best.expect("at least the tableau candidate exists");
    let status = if r <= tol {
        LcpStatus::Solved
    } else {
        LcpStatus::CheckFailed
    };
    (status, pivots)
}
