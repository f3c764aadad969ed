//! Dense primal–dual interior point for the λ2 LP: the crash of the exact dual simplex.
//!
//! # Formulation
//!
//! With `z = A v` (the slips' own shear; `A` is symmetric positive definite) the row
//! `(s, j)` of the λ2 LP, `(s A_j − f_j D_j)·v + λ c^s_j ≤ h^s_j`, reads
//!
//! ```text
//! s z_j − f_j (H z)_j + λ c^s_j ≤ h^s_j,      H = D A⁻¹,  (F H)ᵀ = A⁻¹ Dᵀ F = G,
//! ```
//!
//! the `G` of the fixed-point crash. In these coordinates the normal matrix of a
//! primal–dual step, `K = Wᵀ Δ W` with `Δ = Y S⁻¹` over the 2N rows, is
//!
//! ```text
//! K_zz = diag(δ⁺ + δ⁻) − diag(δ⁺ − δ⁻) Gᵀ − G diag(δ⁺ − δ⁻) + G diag(δ⁺ + δ⁻) Gᵀ,
//! K_zλ = (δ⁺c⁺ − δ⁻c⁻) − G (δ⁺c⁺ + δ⁻c⁻),    K_λλ = Σ δ⁺c⁺² + δ⁻c⁻²,
//! ```
//!
//! one symmetric rank-N product (`U Uᵀ`, `U = G diag(δ⁺ + δ⁻)^½`, half a GEMM) and one
//! dense Cholesky factorisation (faer, on all cores) per iteration, instead of the
//! `2N × N` product of the `v` form. The matrix is scaled to unit diagonal before it is
//! factored.
//!
//! # Method
//!
//! Mehrotra's predictor–corrector (Mehrotra 1992, SIAM J. Optim. 2) with up to
//! [`GONDZIO`] multiple-centrality correctors (Gondzio 1996, Comput. Optim. Appl. 6),
//! from a primal-feasible, perfectly centred start: `z = 0`, `λ = ½ min_r h_r/c_r`,
//! `y = ξ/s`. The residuals are recomputed in double precision every iteration; the
//! normal matrix is formed and factored in single precision (twice as fast) until that
//! factorisation fails, a step is shorter than [`SINGLE_MIN_STEP`], or the dual residual
//! exceeds the relative duality gap `m μ/|λ|` (past that point single-precision
//! directions let complementarity collapse before dual feasibility), then in double.
//!
//! Near the end each iteration evaluates a certified bracket of λ2 from its iterate:
//!
//! - lower: `min_r (h_r − W_r z)/c_r`, the largest λ at which the iterate's `z` is safe;
//! - upper: weak duality. `t = y⁺ + y⁻` is raised to `t ≥ |G t|` (a contraction) so that
//!   `y⁺ = (t + u)/2, y⁻ = (t − u)/2 ≥ 0` with `u = G t` are stationary (`Wᵀ_z y = 0`)
//!   up to the rounding of `G t`, then `λ2 ≤ hᵀy / cᵀy`.
//!
//! Both ends hold up to the rounding of `G = A⁻¹ Dᵀ F` (~1e-15 relative); the test
//! `ipm_crash_reaches_the_simplex_vertex` checks that they contain the simplex vertex.
//!
//! Once the bracket is narrower than [`TRY_GAP`] relative, the `N + 1` rows with the
//! largest `y_r / s_r` are offered to the caller as a basis; at that width they are the
//! optimal basis on every random set tried (the optimal partition is identified), and
//! the dual simplex started there only certifies it (0–1 pivots). A refused basis
//! narrows the target 100× (at most [`TRIES`] offers, down to [`IPM_GAP`]). Anything
//! unusual — a failed factorisation, no progress, no convergence in [`IPM_MAX_ITER`]
//! iterations (an infeasible or unbounded LP) — ends without an offer, and the caller
//! falls back to the simplex crashes: the interior point changes the work, never the
//! answer, which is always the simplex vertex with its own certificate.

use super::Model;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::linalg::solvers::Solve;
use faer::{Accum, Col, Mat, MatRef, Par, Side};

/// Relative width of the certified bracket at which the basis is first offered.
pub(super) const TRY_GAP: f64 = 1e-8;
/// The narrowest target after refused offers.
const IPM_GAP: f64 = 1e-10;
/// Offers at most.
const TRIES: usize = 3;
/// Iteration cap (random sets at N = 300–1000 need 10–15).
pub(super) const IPM_MAX_ITER: usize = 60;
/// Gondzio correctors per iteration (each one more solve with the same factor).
const GONDZIO: usize = 4;
/// A single-precision step shorter than this switches to double precision.
const SINGLE_MIN_STEP: f64 = 0.2;
/// The bracket is evaluated once `m μ ≤ CERTIFY_FROM |λ|` (`m` rows, mean complementarity `μ`).
const CERTIFY_FROM: f64 = 1e-6;
/// Fraction of the step to the boundary.
const STEP: f64 = 0.995;

/// What the interior point hands to the simplex.
pub(super) struct IpmCrash {
    /// The `N + 1` rows with the largest `y_r / s_r` (row indices of the λ2 LP).
    pub basis: Vec<usize>,
    /// The certified bracket `[lower, upper]` of λ2 at the last iterate.
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
}

/// Scaled LP data in `z` coordinates (forces divided by the force scale).
struct Rows<'a> {
    n: usize,
    /// `G = A⁻¹ Dᵀ F` and `Gᵀ = F D A⁻¹` (column-major).
    g: &'a Mat<f64>,
    gt: &'a Mat<f64>,
    /// `h` and `c` of the rows `[(+, 0..N), (−, 0..N)]`.
    h: Vec<f64>,
    c: Vec<f64>,
    par: Par,
}

impl Rows<'_> {
    fn gemv(&self, a: MatRef<'_, f64>, x: &[f64]) -> Vec<f64> {
        let xc = Col::<f64>::from_fn(self.n, |i| x[i]);
        let mut out = Col::<f64>::zeros(self.n);
        matmul(out.as_mut(), Accum::Replace, a, xc.as_ref(), 1.0, self.par);
        out.iter().copied().collect()
    }

    /// `W_z z + λ c` for all 2N rows.
    fn apply(&self, z: &[f64], lambda: f64) -> Vec<f64> {
        let n = self.n;
        let hz = self.gemv(self.gt.as_ref(), z);
        let mut out = vec![0.0; 2 * n];
        for j in 0..n {
            out[j] = z[j] - hz[j] + lambda * self.c[j];
            out[n + j] = -z[j] - hz[j] + lambda * self.c[n + j];
        }
        out
    }

    /// `Wᵀ y`: its `z` part and its `λ` entry.
    fn apply_t(&self, y: &[f64]) -> (Vec<f64>, f64) {
        let n = self.n;
        let t: Vec<f64> = (0..n).map(|j| y[j] + y[n + j]).collect();
        let u = self.gemv(self.g.as_ref(), &t);
        let z = (0..n).map(|j| y[j] - y[n + j] - u[j]).collect();
        (z, y.iter().zip(&self.c).map(|(a, b)| a * b).sum())
    }

    /// Largest λ at which `z` is safe, given `w = W_z z + λ c` at any `λ` (lower end of
    /// the bracket; `−∞` if none).
    fn lower(&self, w: &[f64], lambda: f64) -> f64 {
        let mut lo = f64::INFINITY;
        for ((&h, &c), &wr) in self.h.iter().zip(&self.c).zip(w) {
            let slack = h - (wr - lambda * c);
            if c > 0.0 {
                lo = lo.min(slack / c);
            } else if slack < 0.0 {
                return f64::NEG_INFINITY;
            }
        }
        lo
    }

    /// Weak-duality upper bound from multipliers `y ≥ 0` (`∞` if none can be made).
    fn upper(&self, y: &[f64]) -> f64 {
        let n = self.n;
        let mut t: Vec<f64> = (0..n).map(|j| y[j] + y[n + j]).collect();
        for _ in 0..30 {
            let u = self.gemv(self.g.as_ref(), &t);
            if (0..n).all(|j| t[j] >= u[j].abs()) {
                let (mut num, mut den) = (0.0, 0.0);
                for j in 0..n {
                    let (yp, ym) = (0.5 * (t[j] + u[j]), 0.5 * (t[j] - u[j]));
                    num += yp * self.h[j] + ym * self.h[n + j];
                    den += yp * self.c[j] + ym * self.c[n + j];
                }
                return if den > 0.0 { num / den } else { f64::INFINITY };
            }
            for j in 0..n {
                t[j] = t[j].max(u[j].abs() * (1.0 + 1e-12));
            }
        }
        f64::INFINITY
    }

    /// The normal matrix `Wᵀ Δ W` (`(N+1)²`, λ last, lower triangle) in precision `T`,
    /// symmetrically scaled to unit diagonal, factored.
    fn normal_factor<T: faer::traits::RealField + Copy + Into<f64>>(
        &self,
        d: &[f64],
        cast: impl Fn(f64) -> T + Copy,
    ) -> Option<NormalFactor<T>> {
        let n = self.n;
        let dsum: Vec<f64> = (0..n).map(|j| d[j] + d[n + j]).collect();
        let ddif: Vec<f64> = (0..n).map(|j| d[j] - d[n + j]).collect();
        let root: Vec<f64> = dsum.iter().map(|x| x.sqrt()).collect();
        let mut u = Mat::<T>::zeros(n, n);
        for j in 0..n {
            let r = root[j];
            let (src, dst) = (self.g.col_as_slice(j), u.col_as_slice_mut(j));
            for (d, &g) in dst.iter_mut().zip(src) {
                *d = cast(g * r);
            }
        }
        let mut k = Mat::<T>::zeros(n + 1, n + 1);
        tri_matmul(
            k.as_mut().submatrix_mut(0, 0, n, n),
            BlockStructure::TriangularLower,
            Accum::Replace,
            u.as_ref(),
            BlockStructure::Rectangular,
            u.transpose(),
            BlockStructure::Rectangular,
            cast(1.0),
            self.par,
        );
        drop(u);
        let w1: Vec<f64> = (0..n)
            .map(|j| d[j] * self.c[j] - d[n + j] * self.c[n + j])
            .collect();
        let w2: Vec<f64> = (0..n)
            .map(|j| d[j] * self.c[j] + d[n + j] * self.c[n + j])
            .collect();
        let gw2 = self.gemv(self.g.as_ref(), &w2);
        for j in 0..n {
            let (gj, gtj) = (self.g.col_as_slice(j), self.gt.col_as_slice(j));
            let kj = k.col_as_slice_mut(j);
            let dj = ddif[j];
            // − (diag(δ⁺−δ⁻) Gᵀ + G diag(δ⁺−δ⁻))_ij for i ≥ j
            for i in j..n {
                kj[i] -= cast(ddif[i] * gtj[i] + gj[i] * dj);
            }
            kj[j] += cast(dsum[j]);
            kj[n] = cast(w1[j] - gw2[j]);
        }
        k[(n, n)] = cast((0..2 * n).map(|r| d[r] * self.c[r] * self.c[r]).sum());
        // Unit diagonal: K̃ = S K S with S = diag(K)^-½ (the IPM's range of Δ is diagonal).
        let mut scale = vec![cast(1.0); n + 1];
        for i in 0..=n {
            let kii: f64 = k[(i, i)].into();
            if !(kii > 0.0 && kii.is_finite()) {
                return None;
            }
            scale[i] = cast(1.0 / kii.sqrt());
        }
        for j in 0..=n {
            let sj = scale[j];
            let kj = k.col_as_slice_mut(j);
            for i in j..=n {
                kj[i] *= scale[i] * sj;
            }
        }
        let llt = k.llt(Side::Lower).ok()?;
        Some(NormalFactor { llt, scale })
    }
}

/// A factored, scaled normal matrix in precision `T`.
struct NormalFactor<T: faer::traits::RealField> {
    llt: faer::linalg::solvers::Llt<T>,
    scale: Vec<T>,
}

/// The normal-matrix solve of one iteration, in double or single precision.
enum Normal {
    F64(NormalFactor<f64>),
    F32(NormalFactor<f32>),
}

impl Normal {
    /// `K x = b` in place (`b` in double precision either way).
    fn solve(&self, b: &mut [f64]) {
        match self {
            Normal::F64(f) => {
                let mut col = Col::<f64>::from_fn(b.len(), |i| b[i] * f.scale[i]);
                f.llt.solve_in_place(col.as_mut().as_mat_mut());
                b.iter_mut()
                    .enumerate()
                    .for_each(|(i, x)| *x = col[i] * f.scale[i]);
            }
            Normal::F32(f) => {
                let mut col = Col::<f32>::from_fn(b.len(), |i| b[i] as f32 * f.scale[i]);
                f.llt.solve_in_place(col.as_mut().as_mat_mut());
                b.iter_mut()
                    .enumerate()
                    .for_each(|(i, x)| *x = f64::from(col[i] * f.scale[i]));
            }
        }
    }
}

/// One Newton direction `(Δx, Δs, Δy)`: for a complementarity target `rc` together with
/// the primal and dual residuals `rp`, `rd`, or (a centrality corrector) for `rc` alone.
struct Step {
    dx: Vec<f64>,
    ds: Vec<f64>,
    dy: Vec<f64>,
}

/// Longest step `α ≤ 1` keeping `v + α dv ≥ 0`.
fn max_step(v: &[f64], dv: &[f64]) -> f64 {
    v.iter()
        .zip(dv)
        .filter(|(_, d)| **d < 0.0)
        .map(|(v, d)| -v / d)
        .fold(1.0, f64::min)
}

/// The interior point on `model` with `G = A⁻¹ Dᵀ F` and `Gᵀ` given. Each offered basis
/// goes to `accept`; returns what `accept` made of the first basis it took (`None` if it
/// took none, or if no basis could be offered: see the module doc) and the iterations.
///
/// One algorithm, kept whole (about 160 lines): one Mehrotra–Gondzio iteration per pass
/// of the loop (residuals, bracket, normal matrix, predictor, corrector, centrality
/// correctors, step), each part sharing the iterate.
pub(super) fn lambda2_crash<T>(
    model: &Model,
    g: &Mat<f64>,
    gt: &Mat<f64>,
    mut accept: impl FnMut(IpmCrash) -> Option<T>,
) -> (Option<T>, usize) {
    let mut gap = TRY_GAP;
    let mut tries = 0;
    let n = model.n;
    let m = 2 * n;
    let fs = model.fs;
    let rows = Rows {
        n,
        g,
        gt,
        h: model.hp.iter().chain(&model.hm).map(|x| x / fs).collect(),
        c: model.cp.iter().chain(&model.cm).map(|x| x / fs).collect(),
        par: Par::rayon(0),
    };
    let (h, c) = (&rows.h, &rows.c);
    let hmax = h.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    if !(hmax > 0.0 && hmax.is_finite()) {
        return (None, 0);
    }
    // Start: primal feasible (if z = 0 is safe at λ = 0) and centred, s∘y = ξ.
    let lo0 = rows.lower(&vec![0.0; m], 0.0);
    let mut lambda = if lo0.is_finite() { 0.5 * lo0.max(0.0) } else { 0.0 };
    let mut z = vec![0.0; n];
    let mut s: Vec<f64> = (0..m).map(|r| (h[r] - lambda * c[r]).max(1e-3 * hmax)).collect();
    let csum: f64 = (0..m).map(|r| c[r] / s[r]).sum();
    if csum.is_nan() || csum <= 0.0 {
        return (None, 0);
    }
    let mut y: Vec<f64> = s.iter().map(|sr| 1.0 / (csum * sr)).collect();
    let (mut best_lo, mut best_hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut single = true;
    for it in 0..IPM_MAX_ITER {
        let w = rows.apply(&z, lambda);
        let rp: Vec<f64> = (0..m).map(|r| h[r] - w[r] - s[r]).collect();
        let (wz, wl) = rows.apply_t(&y);
        let rd: Vec<f64> = wz.iter().map(|v| -v).chain(std::iter::once(1.0 - wl)).collect();
        let mu = s.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / m as f64;
        // The certified bracket (two to a few matrix–vector products) only once the
        // duality-gap estimate m μ is small; it is the stopping test.
        if m as f64 * mu <= CERTIFY_FROM * lambda.abs() {
            best_lo = best_lo.max(rows.lower(&w, lambda));
            best_hi = best_hi.min(rows.upper(&y));
        }
        if best_hi.is_finite() && best_hi - best_lo <= gap * best_hi.abs() {
            let mut idx: Vec<usize> = (0..m).collect();
            idx.sort_by(|&a, &b| (y[b] / s[b]).total_cmp(&(y[a] / s[a])).then(a.cmp(&b)));
            idx.truncate(n + 1);
            let crash = IpmCrash {
                basis: idx,
                lower: best_lo,
                upper: best_hi,
            };
            if let Some(t) = accept(crash) {
                return (Some(t), it);
            }
            tries += 1;
            if tries == TRIES {
                return (None, it);
            }
            // Not yet the optimal partition: iterate on, to a narrower bracket.
            gap = (gap * 1e-2).max(IPM_GAP);
        }
        if !(mu.is_finite() && mu > 0.0) {
            return (None, it);
        }
        // Single-precision directions stop reducing the dual residual once it is about
        // the size of the relative duality gap; past that point complementarity would
        // collapse before dual feasibility is reached: double precision from here on.
        let rd_norm = rd.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        if single && rd_norm > m as f64 * mu / lambda.abs().max(f64::MIN_POSITIVE) {
            single = false;
        }
        let d: Vec<f64> = (0..m).map(|r| y[r] / s[r]).collect();
        // Single precision until its factorisation fails or its step is short (twice as
        // fast; the directions need only a few digits, the residuals are recomputed in
        // double precision every iteration).
        let normal = match single
            .then(|| rows.normal_factor::<f32>(&d, |x| x as f32))
            .flatten()
        {
            Some(f) => Normal::F32(f),
            None => {
                single = false;
                match rows.normal_factor::<f64>(&d, |x| x) {
                    Some(f) => Normal::F64(f),
                    None => return (None, it),
                }
            }
        };
        // Direction for complementarity target rc (rp, rd included iff `full`).
        let solve = |rc: &[f64], full: bool| -> Step {
            let q: Vec<f64> = (0..m)
                .map(|r| (rc[r] - if full { y[r] * rp[r] } else { 0.0 }) / s[r])
                .collect();
            let (qz, ql) = rows.apply_t(&q);
            let rhs: Vec<f64> = (0..=n)
                .map(|i| if full { rd[i] } else { 0.0 } - if i < n { qz[i] } else { ql })
                .collect();
            let mut dx = rhs.clone();
            normal.solve(&mut dx);
            let wdx = rows.apply(&dx[..n], dx[n]);
            let ds: Vec<f64> = (0..m).map(|r| if full { rp[r] } else { 0.0 } - wdx[r]).collect();
            let dy = (0..m).map(|r| (rc[r] - y[r] * ds[r]) / s[r]).collect();
            Step { dx, ds, dy }
        };
        let aff = solve(&s.iter().zip(&y).map(|(a, b)| -a * b).collect::<Vec<_>>(), true);
        let (ap, ad) = (max_step(&s, &aff.ds), max_step(&y, &aff.dy));
        let mu_aff = (0..m)
            .map(|r| (s[r] + ap * aff.ds[r]) * (y[r] + ad * aff.dy[r]))
            .sum::<f64>()
            / m as f64;
        let sigma = (mu_aff / mu).powi(3).min(1.0);
        let target = sigma * mu;
        let rc: Vec<f64> = (0..m)
            .map(|r| target - s[r] * y[r] - aff.ds[r] * aff.dy[r])
            .collect();
        let mut dir = solve(&rc, true);
        let (mut ap, mut ad) = (max_step(&s, &dir.ds), max_step(&y, &dir.dy));
        for _ in 0..GONDZIO {
            let trial = (1.5 * ap.min(ad)).min(1.0);
            let rcc: Vec<f64> = (0..m)
                .map(|r| {
                    let v = (s[r] + trial * dir.ds[r]) * (y[r] + trial * dir.dy[r]);
                    if v < 0.1 * target {
                        0.1 * target - v
                    } else if v > 10.0 * target {
                        (10.0 * target - v).max(-10.0 * target)
                    } else {
                        0.0
                    }
                })
                .collect();
            let corr = solve(&rcc, false);
            let ds: Vec<f64> = dir.ds.iter().zip(&corr.ds).map(|(a, b)| a + b).collect();
            let dy: Vec<f64> = dir.dy.iter().zip(&corr.dy).map(|(a, b)| a + b).collect();
            let (nap, nad) = (max_step(&s, &ds), max_step(&y, &dy));
            if nap.min(nad) < 1.01 * ap.min(ad) {
                break;
            }
            dir.dx.iter_mut().zip(&corr.dx).for_each(|(a, b)| *a += b);
            dir.ds = ds;
            dir.dy = dy;
            (ap, ad) = (nap, nad);
        }
        if single && ap.min(ad) < SINGLE_MIN_STEP {
            single = false;
        }
        let (ap, ad) = ((STEP * ap).min(1.0), (STEP * ad).min(1.0));
        if !(ap > 0.0 && ad > 0.0) {
            return (None, it);
        }
        z.iter_mut().zip(&dir.dx).for_each(|(a, b)| *a += ap * b);
        lambda += ap * dir.dx[n];
        s.iter_mut().zip(&dir.ds).for_each(|(a, b)| *a += ap * b);
        y.iter_mut().zip(&dir.dy).for_each(|(a, b)| *a += ad * b);
    }
    (None, IPM_MAX_ITER)
}
