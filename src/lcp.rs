//! Linear complementarity problems: Lemke's complementary pivoting method with a
//! lexicographic (degeneracy-safe) ratio test, a residual check, and brute-force
//! enumeration of complementary bases for small problems.
//!
//! `LCP(q, M)`: find `z ∈ ℝⁿ` with
//!
//! ```text
//! z ≥ 0,   w = M z + q ≥ 0,   zᵀ w = 0.
//! ```
//!
//! Roles: the *problem* is the pair `(M, q)`; the *settings* are [`LemkeOptions`]; the
//! *algorithm* is [`lemke`]; the *result* is an [`LcpSolution`] carrying an
//! [`LcpStatus`] (a status, never a panic). [`check`] measures how well any `z` solves
//! the problem, and [`enumerate`] lists every solution at a nonsingular complementary
//! basis (an independent reference for `n ≤` [`ENUMERATE_MAX_N`]).
//!
//! # Algorithm ([`lemke`])
//!
//! Lemke's scheme (Cottle, Pang & Stone, *The Linear Complementarity Problem*, 1992,
//! Section 4.4; Murty, *Linear Complementarity, Linear and Nonlinear Programming*,
//! 1988, Chapter 2) augments the system with an artificial variable `z0 ≥ 0` and the
//! covering vector `d = 1` (all ones):
//!
//! ```text
//! I w − M z − d z0 = q,
//! ```
//!
//! starts from the basis `{w}` and, after `z0` enters at the most negative `q_i`,
//! moves along almost-complementary bases: the complement of the variable that just
//! left the basis enters next. It stops when `z0` leaves (a solution), when the entering
//! column has no positive entry (ray termination: for copositive-plus `M`, e.g. a
//! P-matrix or a positive semi-definite one, this proves the LCP has no solution), or at
//! the pivot cap.
//!
//! Numerics:
//! - The basis inverse `B⁻¹` (n×n) and the basic values `x̄ = B⁻¹ q` are kept explicitly
//!   and updated by a rank-one (Gauss–Jordan) pivot; every [`REFACTOR_EVERY`] pivots they
//!   are recomputed from the *original* columns of the current basis by an LU
//!   factorisation with partial pivoting, so round-off does not accumulate along a long
//!   pivot path.
//! - Ratio test: lexicographic minimum of the rows `(x̄_i, B⁻¹_{i,·}) / ā_i` over
//!   `ā_i > tol ‖ā‖∞` (Cottle–Pang–Stone Section 4.9, degeneracy resolution): the rows of `B⁻¹` are linearly
//!   independent, so the lexicographic minimum is unique and Lemke's method cannot cycle
//!   even on degenerate problems. Floating-point ties at each level are decided with the
//!   relative tolerance `tol` (see [`LemkeOptions::tol`]); `z0` is preferred among rows
//!   tied at the first level (the step then ends at a solution).
//! - On termination the complementary basis is re-solved from the original data
//!   (`B x_B = q`, LU), `z ≥ 0` is restored by clamping entries below zero that are
//!   within the tolerance, `w = M z + q` is recomputed from `M` and `q` (never read off
//!   the tableau), and the result must pass [`check`] with `tol`, or the status is
//!   [`LcpStatus::CheckFailed`].

use crate::dense::{Col, ColExt, LuWork, Mat, amax, col, mat_amax, mat_iter, mat_vec_into};

/// The basis inverse is recomputed from the original columns by LU every this many
/// pivots (and at the end).
pub const REFACTOR_EVERY: usize = 50;

/// Largest `n` accepted by [`enumerate`] (it solves `2ⁿ` principal systems).
pub const ENUMERATE_MAX_N: usize = 16;

/// Relative size of an LU pivot below which [`enumerate`] treats a principal block as
/// singular (`1e3 ε`).
const SINGULAR_PIVOT: f64 = 1e3 * f64::EPSILON;

/// Settings of [`lemke`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LemkeOptions {
    /// Pivot cap (counting the first pivot of `z0`). `0`, the default, means
    /// `50 n + 100` for a problem of size `n` (see [`LemkeOptions::pivot_cap`]); any
    /// positive value is used as given. Lemke's method with the lexicographic rule
    /// visits each almost-complementary basis at most once, so the cap only guards
    /// against pathological (exponential) paths.
    pub max_pivots: usize,
    /// Relative tolerance, default `1e-10`, valid range `(0, 1e-3]`. It is used
    /// (i) as the relative pivot threshold: a row is eligible in the ratio test when
    /// `ā_i > tol ‖ā‖∞`; (ii) for ties in the ratio test: row `i` ties with the minimum
    /// ratio `θ` when `x̄_i − θ ā_i ≤ tol (‖x̄‖∞ + θ ‖ā‖∞)` (and likewise for each column
    /// of `B⁻¹` at the deeper lexicographic levels); (iii) as the acceptance threshold
    /// of the final [`check`], whose residual is relative to the problem scale
    /// `S = max(‖q‖∞, ‖M‖max ‖z‖∞, ‖w‖∞)`.
    pub tol: f64,
}

impl Default for LemkeOptions {
    fn default() -> Self {
        LemkeOptions {
            max_pivots: 0,
            tol: 1e-10,
        }
    }
}

impl LemkeOptions {
    /// The pivot cap for a problem of size `n`: `max_pivots`, or `50 n + 100` when
    /// `max_pivots == 0`.
    pub fn pivot_cap(&self, n: usize) -> usize {
        if self.max_pivots == 0 {
            50 * n + 100
        } else {
            self.max_pivots
        }
    }

    /// Check the ranges documented on the fields.
    pub fn validate(&self) -> Result<(), crate::error::InputError> {
        if !(self.tol > 0.0 && self.tol <= 1e-3) {
            return Err(crate::error::InputError::invalid(
                "lemke tol",
                format!("must satisfy 0 < tol ≤ 1e-3, got {}", self.tol),
            ));
        }
        Ok(())
    }
}

/// How [`lemke`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LcpStatus {
    /// `z0` left the basis and the cleaned-up `z` passed [`check`] with `tol`.
    Solved,
    /// The entering column had no eligible positive entry. For copositive-plus `M`
    /// (P-matrices, positive semi-definite matrices) this proves that the LCP has no
    /// solution; in general it only means Lemke's method failed.
    RayTermination,
    /// The pivot cap ([`LemkeOptions::pivot_cap`]) was reached.
    PivotLimit,
    /// The final basis did not give a `z` passing [`check`] (numerically bad basis), or
    /// the input was invalid (wrong dimensions, non-finite entries, bad options; then
    /// `residual = ∞` and `pivots = 0`; see [`validate`] for a message).
    CheckFailed,
}

/// Result of [`lemke`].
#[derive(Debug, Clone)]
pub struct LcpSolution {
    /// How the solve ended.
    pub status: LcpStatus,
    /// `z` (length n). For [`LcpStatus::Solved`] a solution with `z ≥ 0` exactly; for
    /// the other statuses the last almost-complementary point without `z0` (not a
    /// solution).
    pub z: Col<f64>,
    /// `w = M z + q`, recomputed from the data.
    pub w: Col<f64>,
    /// Number of pivots performed (0 for the trivial solution `q ≥ 0`).
    pub pivots: usize,
    /// [`check`] of `z` (with floor 0).
    pub residual: f64,
}

/// Validate the shapes and entries of an LCP: `M` square n×n, `q` of length n, all
/// entries finite.
pub fn validate(m: &Mat<f64>, q: &Col<f64>) -> Result<(), crate::error::InputError> {
    let n = q.nrows();
    if m.nrows() != n || m.ncols() != n {
        return Err(crate::error::InputError::invalid(
            "LCP",
            format!(
                "M must be {n}×{n} to match q of length {n}, got {}×{}",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    if mat_iter(m).chain(q.iter()).any(|x| !x.is_finite()) {
        return Err(crate::error::InputError::invalid("LCP", "M and q must be finite"));
    }
    Ok(())
}

/// Scaled residual of a candidate `z` for `LCP(q, M)`:
///
/// ```text
/// u = ‖M‖max z  (z in force units),  w = M z + q,
/// S = max(‖q‖∞, ‖u‖∞, ‖w‖∞, floor),
/// r = max_i max( (−u_i)⁺, (−w_i)⁺, min(|u_i|, |w_i|) ) / S.
/// ```
///
/// The first two terms are `‖min(z,0)‖∞` and `‖min(w,0)‖∞`; the third is the
/// complementarity defect of each pair, in linear units: `min(|u_i|,|w_i|)² ≤ |u_i w_i|
/// ≤ S min(|u_i|,|w_i|)`, so `|z_i w_i| ≤ r S² / ‖M‖max` and `|zᵀw| ≤ n r S² / ‖M‖max`.
/// `r = 0` exactly for an exact solution, and `r ≤ tol` is what [`lemke`] accepts.
///
/// `tol` is an *absolute* floor on the scale `S`, in the units of `q` (pass `0.0` for a
/// purely relative residual, as [`lemke`] does; a positive floor stops problems whose
/// data are pure round-off from being judged relative to themselves). With `S = 0`
/// (`q = 0`, `z = 0`) the residual is 0. Dimension mismatch or non-finite data give
/// `f64::INFINITY`. If `‖M‖max = 0` the `z` scale is 1.
pub fn check(m: &Mat<f64>, q: &Col<f64>, z: &Col<f64>, tol: f64) -> f64 {
    let n = q.nrows();
    if m.nrows() != n || m.ncols() != n || z.nrows() != n {
        return f64::INFINITY;
    }
    if mat_iter(m).chain(q.iter()).any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    let mut w = vec![0.0; n];
    check_with(m, q.as_slice(), z.as_slice(), tol, &mut w)
}

/// [`check`] for data of matching shapes with `M` and `q` known finite, computing
/// `w = M z + q` into the scratch `w` (length n).
fn check_with(m: &Mat<f64>, q: &[f64], z: &[f64], tol: f64, w: &mut [f64]) -> f64 {
    if z.iter().any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    m_z_plus_q_into(m, z, q, w);
    check_scaled(m, q, z, w, tol)
}

/// The residual of [`check`] from `w = M z + q` already formed (`M`, `q` finite).
fn check_scaled(m: &Mat<f64>, q: &[f64], z: &[f64], w: &[f64], tol: f64) -> f64 {
    if z.iter().any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    let ma = mat_amax(m);
    let sm = if ma > 0.0 { ma } else { 1.0 };
    let s = amax(q)
        .max(sm * amax(z))
        .max(amax(w))
        .max(if tol.is_finite() { tol.max(0.0) } else { 0.0 });
    if s <= 0.0 {
        return 0.0;
    }
    let mut r: f64 = 0.0;
    for (&zi, &wi) in z.iter().zip(w) {
        let u = sm * zi;
        r = r
            .max((-u).max(0.0))
            .max((-wi).max(0.0))
            .max(u.abs().min(wi.abs()));
    }
    r / s
}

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

/// `w = M z + q` into `w` (the product in the fixed order of [`crate::dense::mat_vec`]).
fn m_z_plus_q_into(m: &Mat<f64>, z: &[f64], q: &[f64], w: &mut [f64]) {
    mat_vec_into(m.as_ref(), z, w);
    for (wi, qi) in w.iter_mut().zip(q) {
        *wi += qi;
    }
}

/// `M z + q` (the product in the fixed order of [`crate::dense::mat_vec`]).
fn m_z_plus_q(m: &Mat<f64>, z: &Col<f64>, q: &Col<f64>) -> Col<f64> {
    let mut w = Col::zeros(q.nrows());
    m_z_plus_q_into(m, z.as_slice(), q.as_slice(), w.as_mut_slice());
    w
}

fn finish(m: &Mat<f64>, q: &Col<f64>, status: LcpStatus, z: Col<f64>, pivots: usize) -> LcpSolution {
    let w = m_z_plus_q(m, &z, q);
    let residual = check_scaled(m, q.as_slice(), z.as_slice(), w.as_slice(), 0.0);
    LcpSolution {
        status,
        z,
        w,
        pivots,
        residual,
    }
}

/// Solve `LCP(q, M)` by Lemke's method (see the [module docs](self) for the algorithm
/// and the numerics).
///
/// Returns the trivial solution `z = 0` with 0 pivots when `q ≥ 0`. Never panics and
/// never loops: every exit is an [`LcpStatus`]. Invalid input (see [`validate`]) or
/// invalid options give [`LcpStatus::CheckFailed`] with `residual = ∞`.
pub fn lemke(m: &Mat<f64>, q: &Col<f64>, opts: &LemkeOptions) -> LcpSolution {
    lemke_with(&mut LemkeWork::default(), m, q, opts)
}

/// Buffers of [`lemke`] kept between solves ([`lemke_with`]): the tableau, the scaled copy
/// of the problem and an LU workspace, so a solver that calls Lemke at every event does
/// not allocate them each time.
#[derive(Debug)]
pub struct LemkeWork {
    binv: Mat<f64>,
    basis: Vec<usize>,
    xb: Vec<f64>,
    col: Vec<f64>,
    u: Vec<f64>,
    row: Vec<f64>,
    rows: Vec<usize>,
    ties: Vec<usize>,
    kept: Vec<usize>,
    ms: Mat<f64>,
    r: Vec<f64>,
    c: Vec<f64>,
    qs: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    lu: LuWork,
}

impl Default for LemkeWork {
    fn default() -> Self {
        LemkeWork {
            binv: Mat::zeros(0, 0),
            basis: Vec::new(),
            xb: Vec::new(),
            col: Vec::new(),
            u: Vec::new(),
            row: Vec::new(),
            rows: Vec::new(),
            ties: Vec::new(),
            kept: Vec::new(),
            ms: Mat::zeros(0, 0),
            r: Vec::new(),
            c: Vec::new(),
            qs: Vec::new(),
            z: Vec::new(),
            w: Vec::new(),
            lu: LuWork::default(),
        }
    }
}

/// [`lemke`] on the buffers of `work` (same arithmetic, same result).
pub fn lemke_with(work: &mut LemkeWork, m: &Mat<f64>, q: &Col<f64>, opts: &LemkeOptions) -> LcpSolution {
    let out = lemke_into(work, m, q, opts);
    LcpSolution {
        status: out.status,
        z: col(&work.z),
        w: col(&work.w),
        pivots: out.pivots,
        residual: out.residual,
    }
}

/// How [`lemke_into`] ended: the fields of [`LcpSolution`] other than `z` and `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LemkeOutcome {
    /// How the solve ended.
    pub status: LcpStatus,
    /// Number of pivots performed.
    pub pivots: usize,
    /// [`check`] of `z`.
    pub residual: f64,
}

impl LemkeWork {
    /// `z` of the last [`lemke_into`].
    pub fn z(&self) -> &[f64] {
        &self.z
    }

    /// `w = M z + q` of the last [`lemke_into`].
    pub fn w(&self) -> &[f64] {
        &self.w
    }
}

/// [`lemke`] without allocating its result: `z` and `w` are left in `work`
/// ([`LemkeWork::z`], [`LemkeWork::w`]); same arithmetic, same values.
pub fn lemke_into(work: &mut LemkeWork, m: &Mat<f64>, q: &Col<f64>, opts: &LemkeOptions) -> LemkeOutcome {
    let n = q.nrows();
    work.z.clear();
    work.z.resize(n, 0.0);
    work.w.clear();
    work.w.resize(n, 0.0);
    if validate(m, q).is_err() || opts.validate().is_err() {
        work.w.copy_from_slice(q.as_slice());
        return LemkeOutcome {
            status: LcpStatus::CheckFailed,
            pivots: 0,
            residual: f64::INFINITY,
        };
    }
    if q.iter().all(|&x| x >= 0.0) {
        return finish_into(work, m, q.as_slice(), LcpStatus::Solved, 0);
    }
    // The tableau mixes w (units of q) and z (units of q / M) in one basis, and its ratio
    // and tie tests compare them: work on the equilibrated `LCP(R q / b, R M C)` (row and
    // column scalings R, C and b powers of two, so exact; z = b C z', same solutions), so
    // that the pivots depend neither on the units nor on badly scaled rows or columns.
    let (mut r, mut c, mut qs) = (
        std::mem::take(&mut work.r),
        std::mem::take(&mut work.c),
        std::mem::take(&mut work.qs),
    );
    r.clear();
    r.extend((0..n).map(|i| {
        1.0 / pow2_near((0..n).fold(
            0.0,
            |a: f64, j| if m[(i, j)].abs() > a { m[(i, j)].abs() } else { a },
        ))
    }));
    c.clear();
    c.extend((0..n).map(|j| {
        1.0 / pow2_near(
            m.col_as_slice(j)
                .iter()
                .zip(&r)
                .map(|(v, ri)| (ri * v).abs())
                .fold(0.0, f64::max),
        )
    }));
    qs.clear();
    qs.extend((0..n).map(|i| q[i] * r[i]));
    let b = pow2_near(amax(&qs));
    // Scalings are exact powers of two, so "all are one" is an exact test.
    #[allow(clippy::float_cmp)]
    let unscaled = r.iter().chain(c.iter()).all(|&v| v == 1.0) && b == 1.0;
    let out = if unscaled {
        let (status, pivots) = lemke_scaled(work, m, q.as_slice(), opts);
        finish_into(work, m, q.as_slice(), status, pivots)
    } else {
        let mut ms = std::mem::replace(&mut work.ms, Mat::zeros(0, 0));
        ms.resize_with(n, n, |_, _| 0.0);
        for j in 0..n {
            for (i, v) in ms.col_as_slice_mut(j).iter_mut().enumerate() {
                *v = r[i] * m[(i, j)] * c[j];
            }
        }
        qs.iter_mut().for_each(|v| *v /= b);
        let (status, pivots) = lemke_scaled(work, &ms, &qs, opts);
        work.ms = ms;
        for (zi, ci) in work.z.iter_mut().zip(&c) {
            *zi = *zi * ci * b;
        }
        finish_into(work, m, q.as_slice(), status, pivots)
    };
    (work.r, work.c, work.qs) = (r, c, qs);
    out
}

/// `w = M z + q` and the residual of `z = work.z` ([`finish`] on the buffers of `work`).
fn finish_into(
    work: &mut LemkeWork,
    m: &Mat<f64>,
    q: &[f64],
    status: LcpStatus,
    pivots: usize,
) -> LemkeOutcome {
    m_z_plus_q_into(m, &work.z, q, &mut work.w);
    let residual = check_scaled(m, q, &work.z, &work.w, 0.0);
    LemkeOutcome {
        status,
        pivots,
        residual,
    }
}

/// The power of two nearest to `x > 0` (1 for zero or non-finite `x`), within the normal
/// range of f64.
fn pow2_near(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = x.log2().round().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(e)
}

/// [`lemke`] on data already scaled to O(1) (no validation, `q` not all ≥ 0).
fn lemke_scaled(work: &mut LemkeWork, m: &Mat<f64>, q: &[f64], opts: &LemkeOptions) -> (LcpStatus, usize) {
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

/// Solve `LCP(q, M)` at one given complementary basis: `z` basic where `zbasic[i]`, `w`
/// basic elsewhere (a warm start from a guessed active set, e.g. the previous step's).
///
/// Solves `M_αα z_α = −q_α` by LU, clamps `z ≥ 0`, and returns the solution (status
/// [`LcpStatus::Solved`], `pivots = 0`) only if it passes [`check`] with `tol`; `None`
/// if the guess is wrong (some `z_α` or `w` negative beyond `tol`), the block is
/// (numerically) singular (same pivot test as [`enumerate`]), or the input is invalid. A returned solution is a verified solution; it
/// equals Lemke's whenever the solution is unique.
pub fn solve_basis(m: &Mat<f64>, q: &Col<f64>, zbasic: &[bool], tol: f64) -> Option<LcpSolution> {
    let n = q.nrows();
    if zbasic.len() != n || validate(m, q).is_err() {
        return None;
    }
    let alpha: Vec<usize> = (0..n).filter(|&i| zbasic[i]).collect();
    let k = alpha.len();
    let mut z = Col::zeros(n);
    if k > 0 {
        let sub = Mat::from_fn(k, k, |r, c| m[(alpha[r], alpha[c])]);
        let rhs: Vec<f64> = alpha.iter().map(|&i| -q[i]).collect();
        let scale = mat_amax(&sub);
        let za = crate::dense::solve_checked(&sub, &rhs, SINGULAR_PIVOT * k as f64 * scale)?;
        for (r, &i) in alpha.iter().enumerate() {
            z[i] = za[r];
        }
    }
    if check(m, q, &z, 0.0) > tol {
        return None;
    }
    let z = z.map(|v| v.max(0.0));
    let sol = finish(m, q, LcpStatus::Solved, z, 0);
    (sol.residual <= tol).then_some(sol)
}

/// All solutions of `LCP(q, M)` at nonsingular complementary bases, by enumeration.
///
/// For each of the `2ⁿ` index sets `α` (z basic on `α`, w basic elsewhere) it solves
/// `M_αα z_α = −q_α` (LU); the candidate is accepted when [`check`] (floor 0) is
/// `≤ tol`, then clamped to `z ≥ 0`. Candidates closer than `100 tol` (relative,
/// in the `z` scale `S / ‖M‖max`) to an accepted one are merged. Solutions that exist
/// only at singular principal submatrices (e.g. continua of solutions for singular `M`)
/// are found only through their vertices at nonsingular bases.
///
/// A principal block whose LU (partial pivoting) has a pivot `|u_ii| ≤ 1e3 ε k ‖M_αα‖max`
/// (k its size) is treated as singular and skipped.
///
/// Returns an empty vector for `n >` [`ENUMERATE_MAX_N`] (too expensive, `2ⁿ` solves)
/// and for invalid input (see [`validate`]); callers must check `n` themselves to tell
/// that apart from "no solution".
pub fn enumerate(m: &Mat<f64>, q: &Col<f64>, tol: f64) -> Vec<Col<f64>> {
    let n = q.nrows();
    if n > ENUMERATE_MAX_N || validate(m, q).is_err() {
        return Vec::new();
    }
    let sm = if mat_amax(m) > 0.0 { mat_amax(m) } else { 1.0 };
    let mut out: Vec<Col<f64>> = Vec::new();
    for mask in 0u32..(1u32 << n) {
        let alpha: Vec<usize> = (0..n).filter(|&i| mask & (1 << i) != 0).collect();
        let k = alpha.len();
        let mut z = Col::zeros(n);
        if k > 0 {
            let sub = Mat::from_fn(k, k, |r, c| m[(alpha[r], alpha[c])]);
            let rhs: Vec<f64> = alpha.iter().map(|&i| -q[i]).collect();
            let scale = mat_amax(&sub);
            // Numerically singular principal block (e.g. two columns that are exact
            // negatives of each other): its "solution" is round-off, skip it.
            let Some(za) = crate::dense::solve_checked(&sub, &rhs, SINGULAR_PIVOT * k as f64 * scale) else {
                continue;
            };
            for (r, &i) in alpha.iter().enumerate() {
                z[i] = za[r];
            }
        }
        if check(m, q, &z, 0.0) > tol {
            continue;
        }
        let z = z.map(|v| v.max(0.0));
        let w = m_z_plus_q(m, &z, q);
        let scale = amax(q.as_slice())
            .max(sm * amax(z.as_slice()))
            .max(amax(w.as_slice()))
            / sm;
        if !out.iter().any(|o| {
            o.iter()
                .zip(z.iter())
                .fold(0.0, |a: f64, (x, y)| a.max((x - y).abs()))
                <= 100.0 * tol * scale
        }) {
            out.push(z);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dense::col_full;

    #[test]
    fn trivial_and_one_dimensional() {
        let m = Mat::from_fn(1, 1, |_, _| 2.0);
        let s = lemke(&m, &col_full(1, 3.0), &LemkeOptions::default());
        assert_eq!(s.status, LcpStatus::Solved);
        assert_eq!(s.pivots, 0);
        let s = lemke(&m, &col_full(1, -3.0), &LemkeOptions::default());
        assert_eq!(s.status, LcpStatus::Solved);
        approx::assert_relative_eq!(s.z[0], 1.5, max_relative = 1e-15);
        assert!(s.residual <= 1e-15);
    }

    #[test]
    fn empty_problem() {
        let (m, q) = (Mat::zeros(0, 0), Col::zeros(0));
        let s = lemke(&m, &q, &LemkeOptions::default());
        assert_eq!((s.status, s.pivots), (LcpStatus::Solved, 0));
        assert!(s.residual <= 0.0);
        assert_eq!(enumerate(&m, &q, 1e-10).len(), 1);
    }

    #[test]
    fn invalid_input_is_a_status() {
        let m = Mat::from_fn(2, 1, |_, _| 1.0);
        let s = lemke(&m, &col_full(2, -1.0), &LemkeOptions::default());
        assert_eq!(s.status, LcpStatus::CheckFailed);
        assert!(s.residual.is_infinite());
        let m = Mat::from_fn(1, 1, |_, _| f64::NAN);
        assert!(validate(&m, &col_full(1, 1.0)).is_err());
        assert!(check(&m, &col_full(1, 1.0), &Col::zeros(1), 0.0).is_infinite());
    }
}
