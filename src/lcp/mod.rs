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

mod tableau;

use crate::dense::{Col, ColExt, LuWork, Mat, amax, col, mat_amax, mat_iter, mat_vec_into};
use tableau::lemke_scaled;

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
