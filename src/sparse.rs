//! A sparse / hierarchical stiffness operator for large crack populations (issue 6).
//!
//! The dense symmetric stiffness `Ks = (K + Kᵀ)/2` of [`crate::influence`] is 2N×2N:
//! 3.2 GB at N = 10⁴. Its off-diagonal coefficients decay as `(a/r)²` but do not sum to
//! something negligible in 2-D (the far field of a population has a shape-dependent
//! mean part), so it cannot simply be truncated. This module represents `Ks` as
//!
//! ```text
//! K̃ = k I + N_exact + (F_39 − N_39)
//! ```
//!
//! * `N_exact` (near field, CSR): for every pair closer than the near radius
//!   `r_ij² < 2 C (a_i² + a_j²) / eps` (`C` = [`FAR_FIELD_C`]) the exact symmetrised
//!   coefficients, computed exactly as the dense assembly does ([`crate::influence::pair`]).
//! * `F_39` (far field): the leading far-field form Eq. (39) summed over **all** pairs
//!   `i ≠ j` by a 2-D fast multipole method (uniform quadtree, multipole and local
//!   expansions of order `p`, direct summation between adjacent leaves), and `N_39`
//!   the same Eq. (39) coefficients of the near pairs (CSR), subtracted so that near pairs
//!   are counted once, exactly.
//!
//! # Eq. (39) as complex fields
//! With `E_i = e^{2iφ_i}`, source strengths `σ_i = a_i Ē_i (v_i − i w_i)` and
//! `τ_i = a_i w_i`, and `u = z_j − z_i`, Eq. (39) (with the errata's `D_ji`) is exactly
//!
//! ```text
//! Q_j + i P_j = −(k/2) a_j Ē_j (Φ4 + i Ψ) + i (k/2) a_j Im Φ2,
//! Φ4 = Σ_i σ_i u/ū³,   Φ2 = Σ_i σ_i /ū²,   Ψ = Σ_i τ_i /ū²
//! ```
//!
//! (checked against [`crate::influence::pair_far_field`] in the tests). The conjugates
//! `Φ̄2 = Σ σ̄_i/(z − z_i)²`, `Ψ̄ = Σ τ_i/(z − z_i)²` and
//! `Φ̄4 = (z̄ − c̄) Σ σ̄_i/(z − z_i)³ − Σ σ̄_i (z̄_i − c̄)/(z − z_i)³` are derivatives of
//! Cauchy sums `Σ q_i/(z − z_i)`, which the FMM expands (three charge channels:
//! `σ̄_i`, `τ_i`, `σ̄_i (z̄_i − c̄)` with `c` the current cell centre, re-centred exactly in
//! every translation so that no term is larger than the field it builds).
//!
//! # Error bound (the accuracy parameter `eps`)
//! Let `c_ij = k a_i a_j / r_ij²`. For every pair `i ≠ j` and every one of the four
//! coefficients (A, B, D, C) of row `j`, column `i`:
//!
//! ```text
//! |K̃_ji − Ks_ji| ≤ eps · c_ij
//! ```
//!
//! * near pairs: `N_exact` equals the dense `Ks` entry (same code); the only error is the
//!   FMM's (below) where a near pair is not in adjacent leaves.
//! * far pairs: Eq. (39) differs from the exact coefficient by at most
//!   `C k a_i a_j (a_i² + a_j²)/r⁴ ≤ (eps/2) c_ij` by the choice of the near radius.
//! * FMM: the effective kernel of a well-separated pair is the double power series of
//!   `1/(z − z_i)^m` about the two cell centres, truncated at order `p` for multipoles and
//!   `p + 2` for local expansions (translations are exact re-expansions). Its relative
//!   error `e_m(p)` is a polynomial in the source and target offsets, so its maximum
//!   over the two cells is on their boundaries (maximum modulus principle); it is sampled
//!   there for the seven separated offsets up to symmetry ([`kernel_error_sampled`],
//!   converged in the sampling density, tabulated) and used with a safety factor 1.25
//!   ([`kernel_error_bound`]). The coefficient error is at most `c_ij (e_3 + 2 e_2)/2`;
//!   `p` is the smallest order with `e_3 + 2 e_2 ≤ eps` ([`fmm_order`]: p = 8, 10, 13,
//!   17 at eps = 0.3, 0.1, 0.01, 1e-3). This part of the bound rests on sampling, not a
//!   proof; a rigorous absolute-value majorant of the tail exists but needs p ≈ 21 at
//!   eps = 0.1 and is far from sharp.
//!
//! In practice the errors are far below the bound: measured W errors 1e-5–4e-5 relative
//! at eps = 0.3–0.5 and 5e-8 at eps = 0.01 (tests/scale.rs, `crackdamp bench compare`).
//! The bound is per coefficient; a row of `K̃ − Ks` therefore sums to at most
//! `eps Σ_i c_ij`. `K̃` is not exactly symmetric (the FMM error is not), by at most the
//! same bound. Memory is O(N): the near CSR holds about `π R² n` pairs per crack
//! (`n` the number density, `R` the near radius), the FMM O(N p) coefficients.

use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::influence::{FAR_FIELD_C, pair, pair_far_field};
use crate::material::Material;
use crate::spatial::Grid;
use nalgebra::{Complex, DMatrix};
use rayon::prelude::*;

type C64 = Complex<f64>;

/// Default accuracy parameter (per-coefficient relative error bound, module doc).
pub const DEFAULT_EPS: f64 = 0.1;

/// Largest FMM order allowed; [`fmm_order`] fails for an `eps` that would need more.
pub const MAX_ORDER: usize = 30;

/// Settings of the sparse operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SparseOptions {
    /// Per-coefficient relative accuracy `eps` (module doc). Default [`DEFAULT_EPS`];
    /// valid `1e-6 ≤ eps ≤ 0.5`.
    pub eps: f64,
    /// Target number of cracks per FMM leaf (performance only; the error bound does not
    /// depend on it): the leaf level is the smallest with at most this many cracks per
    /// leaf on average. Default 32; valid 1 ..= 1024.
    pub leaf_target: usize,
}

impl Default for SparseOptions {
    fn default() -> Self {
        SparseOptions {
            eps: DEFAULT_EPS,
            leaf_target: 32,
        }
    }
}

impl SparseOptions {
    /// Settings with this `eps` and the default leaf size.
    pub fn with_eps(eps: f64) -> Self {
        SparseOptions {
            eps,
            ..Default::default()
        }
    }

    /// Check the ranges stated on each field.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(self.eps.is_finite() && (1e-6..=0.5).contains(&self.eps)) {
            return Err(InputError::invalid(
                "--eps",
                format!("must satisfy 1e-6 ≤ eps ≤ 0.5, got {}", self.eps),
            ));
        }
        if !(1..=1024).contains(&self.leaf_target) {
            return Err(InputError::invalid(
                "leaf_target",
                format!("must satisfy 1 ≤ leaf_target ≤ 1024, got {}", self.leaf_target),
            ));
        }
        Ok(())
    }
}

/// Squared near radius of a pair: `2 C (a_i² + a_j²) / eps` (`C` = [`FAR_FIELD_C`]), the
/// distance beyond which Eq. (39) is within `(eps/2) k a_i a_j / r²` of the exact value.
pub fn near_radius_sq(ai: f64, aj: f64, eps: f64) -> f64 {
    2.0 * FAR_FIELD_C * (ai * ai + aj * aj) / eps
}

/// Worst relative error `max |K_p/K − 1|` of the order-`p` FMM approximant `K_p` of the
/// kernel `K = 1/(z − z_i)^m` (`m` = 2 or 3) over all well-separated source/target
/// placements, found by sampling `npts` points per edge of both cells.
///
/// In units of the cell width, with source offset `ζ` and target offset `ω` from their
/// cell centres (both in the square `[−½, ½]²`) and centre offset `t` (`max(|t_x|,
/// |t_y|) ∈ {2, 3}`), `K_p = t^{−m} Σ_{k ≤ p} Σ_{l ≤ p+2−(m−1)} (k+l+m−1)!/(k! l! (m−1)!)
/// (ζ/t)^k (−ω/t)^l` (multipoles of order `p`, locals of order `p + 2`, translations
/// exact). `K_p/K − 1 = K_p (t + ω − ζ)^m − 1` is a polynomial in `ζ` and `ω`, so by the
/// maximum modulus principle (in each variable) its maximum over the product of the two
/// squares is on the product of their boundaries, which is what is sampled (the seven
/// offsets up to the symmetries of the square).
pub fn kernel_error_sampled(p: usize, m: usize, npts: usize) -> f64 {
    let q = p + LOCAL_EXTRA + 1 - m;
    let b = binomials(p + q + m + 1);
    let coef: Vec<Vec<f64>> = (0..=p)
        .map(|k| (0..=q).map(|l| b[k + l][k] * b[k + l + m - 1][m - 1]).collect())
        .collect();
    let mut edge = Vec::with_capacity(4 * npts);
    for e in 0..4 {
        for i in 0..npts {
            let s = -0.5 + i as f64 / npts as f64;
            edge.push(match e {
                0 => C64::new(s, -0.5),
                1 => C64::new(0.5, s),
                2 => C64::new(-s, 0.5),
                _ => C64::new(-0.5, -s),
            });
        }
    }
    let mut worst: f64 = 0.0;
    for (tx, ty) in [
        (2.0, 0.0),
        (2.0, 1.0),
        (2.0, 2.0),
        (3.0, 0.0),
        (3.0, 1.0),
        (3.0, 2.0),
        (3.0, 3.0),
    ] {
        let t = C64::new(tx, ty);
        let ti = t.inv();
        for &zeta in &edge {
            let x = zeta * ti;
            // inner[l] = Σ_k coef[k][l] x^k
            let mut inner = vec![C64::new(0.0, 0.0); q + 1];
            let mut xk = C64::new(1.0, 0.0);
            for row in &coef {
                for (acc, c) in inner.iter_mut().zip(row) {
                    *acc += xk * *c;
                }
                xk *= x;
            }
            for &om in &edge {
                let y = -om * ti;
                let mut s = C64::new(0.0, 0.0);
                for c in inner.iter().rev() {
                    s = s * y + c;
                }
                let approx = s * ti.powi(m as i32);
                let ratio = approx * (t + om - zeta).powi(m as i32) - 1.0;
                worst = worst.max(ratio.norm());
            }
        }
    }
    worst
}

/// `[e_2(p), e_3(p)]` for `p = 0..=MAX_ORDER` from [`kernel_error_sampled`] with 32
/// points per edge (regenerated and checked by the test `kernel_error_table_is_current`).
/// Entries for `p < 2` are not used.
const KERNEL_ERROR: [[f64; 2]; MAX_ORDER + 1] = include!("sparse_kernel_table.in");

/// Safety factor applied to the sampled kernel errors.
pub const KERNEL_ERROR_SAFETY: f64 = 1.25;

/// Relative kernel error bound used for order `p`: `1.25 ×` the sampled maximum
/// ([`kernel_error_sampled`]) of `1/(z − z_i)^m`, `m` = 2 or 3.
pub fn kernel_error_bound(p: usize, m: usize) -> f64 {
    assert!(
        (2..=3).contains(&m) && p <= MAX_ORDER,
        "kernel_error_bound: m ∈ {{2, 3}}, p ≤ {MAX_ORDER}"
    );
    KERNEL_ERROR_SAFETY * KERNEL_ERROR[p][m - 2]
}

/// The FMM order for accuracy `eps`: the smallest `p ≥ 2` with
/// `e_3(p) + 2 e_2(p) ≤ eps` ([`kernel_error_bound`]). Errors if more than
/// [`MAX_ORDER`] would be needed.
pub fn fmm_order(eps: f64) -> Result<usize, InputError> {
    (2..=MAX_ORDER)
        .find(|&p| kernel_error_bound(p, 3) + 2.0 * kernel_error_bound(p, 2) <= eps)
        .ok_or_else(|| {
            InputError::invalid(
                "--eps",
                format!("{eps} needs an FMM order above {MAX_ORDER}; use a larger eps"),
            )
        })
}

/// Coefficients `[A, B, D, C]` of row `j` (forces Q_j, P_j), column `i` (v_i, w_i).
pub type Block = [f64; 4];

/// The sparse / hierarchical stiffness operator (module doc).
#[derive(Debug, Clone)]
pub struct SparseStiffness {
    n: usize,
    k: f64,
    eps: f64,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    exact: Vec<Block>,
    model: Vec<Block>,
    a: Vec<f64>,
    e2: Vec<C64>,
    fmm: Fmm,
    /// False for an operator built from a dense matrix (no far field).
    far: bool,
}

impl SparseStiffness {
    /// Build the operator of `set` (module doc). Cost O(N (near pairs per crack + p²)),
    /// memory O(N). Errors: invalid options.
    pub fn new(set: &CrackSet, mat: &Material, opts: &SparseOptions) -> Result<Self, InputError> {
        opts.validate()?;
        let eps = opts.eps;
        let p = fmm_order(eps)?;
        let cracks = set.cracks();
        let n = cracks.len();
        let k = mat.k();
        let amax = cracks.iter().map(|c| c.a).fold(0.0, f64::max);
        let pts: Vec<(f64, f64)> = cracks.iter().map(|c| (c.x, c.y)).collect();
        let rmax = near_radius_sq(amax, amax, eps).sqrt();
        let grid = Grid::new(&pts, rmax);
        let rows: Vec<Vec<(u32, Block, Block)>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let cj = &cracks[j];
                let reach = near_radius_sq(cj.a, amax, eps).sqrt();
                let mut row = Vec::new();
                grid.for_each_near(cj.x, cj.y, reach, |i| {
                    if i == j {
                        return;
                    }
                    let ci = &cracks[i];
                    let r2 = (ci.x - cj.x).powi(2) + (ci.y - cj.y).powi(2);
                    if r2 >= near_radius_sq(ci.a, cj.a, eps) {
                        return;
                    }
                    let pji = pair(ci, cj, k); // source i, receiver j
                    let pij = pair(cj, ci, k);
                    let ex = [
                        0.5 * (pji.a + pij.a),
                        0.5 * (pji.b + pij.d),
                        0.5 * (pji.d + pij.b),
                        0.5 * (pji.c + pij.c),
                    ];
                    let f = pair_far_field(ci, cj, k);
                    row.push((i as u32, ex, [f.a, f.b, f.d, f.c]));
                });
                row.sort_by_key(|e| e.0);
                row
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let total: usize = rows.iter().map(Vec::len).sum();
        let mut col = Vec::with_capacity(total);
        let mut exact = Vec::with_capacity(total);
        let mut model = Vec::with_capacity(total);
        for row in rows {
            for (i, e, m) in row {
                col.push(i);
                exact.push(e);
                model.push(m);
            }
            row_ptr.push(col.len());
        }
        let zs: Vec<C64> = cracks.iter().map(|c| C64::new(c.x, c.y)).collect();
        let fmm = Fmm::new(&zs, p, opts.leaf_target);
        Ok(SparseStiffness {
            n,
            k,
            eps,
            row_ptr,
            col,
            exact,
            model,
            a: cracks.iter().map(|c| c.a).collect(),
            e2: cracks.iter().map(|c| C64::from_polar(1.0, 2.0 * c.phi)).collect(),
            fmm,
            far: true,
        })
    }

    /// The operator of a given dense symmetric stiffness `ks` (2N×2N, rows `[Q; P]`,
    /// columns `[v; w]`): every nonzero off-diagonal block is a near pair and there is
    /// no far field. For validating the large-N solver against the exact one on the same
    /// matrix. Errors unless the diagonal is `k` (the same for all 2N entries, to 1e-12
    /// relative) and `B_jj = D_jj = 0` (the crack model's Eq. 34).
    pub fn from_dense(ks: &DMatrix<f64>) -> Result<Self, InputError> {
        let m = ks.nrows();
        if m == 0 || m != ks.ncols() || !m.is_multiple_of(2) {
            return Err(InputError::invalid("stiffness", "must be square 2N×2N"));
        }
        let n = m / 2;
        let k = ks[(0, 0)];
        for j in 0..n {
            let ok = (ks[(j, j)] - k).abs() <= 1e-12 * k.abs()
                && (ks[(n + j, n + j)] - k).abs() <= 1e-12 * k.abs()
                && ks[(j, n + j)] == 0.0
                && ks[(n + j, j)] == 0.0
                && k > 0.0;
            if !ok {
                return Err(InputError::invalid(
                    "stiffness",
                    format!(
                        "node {j}: the large-N method needs A_jj = C_jj = k > 0 (uniform) and B_jj = D_jj = 0"
                    ),
                ));
            }
        }
        let mut row_ptr = vec![0];
        let (mut col, mut exact, mut model) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..n {
                let b = [ks[(j, i)], ks[(j, n + i)], ks[(n + j, i)], ks[(n + j, n + i)]];
                if i != j && b.iter().any(|x| *x != 0.0) {
                    col.push(i as u32);
                    exact.push(b);
                    model.push([0.0; 4]);
                }
            }
            row_ptr.push(col.len());
        }
        let zs = vec![C64::new(0.0, 0.0); n];
        Ok(SparseStiffness {
            n,
            k,
            eps: 0.0,
            row_ptr,
            col,
            exact,
            model,
            a: vec![0.0; n],
            e2: vec![C64::new(1.0, 0.0); n],
            fmm: Fmm::new(&zs, 2, usize::MAX / 8),
            far: false,
        })
    }

    /// Number of cracks N.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Self-stiffness `k = A_jj = C_jj` (Eq. 34).
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The accuracy parameter.
    pub fn eps(&self) -> f64 {
        self.eps
    }

    /// The FMM expansion order `p`.
    pub fn order(&self) -> usize {
        self.fmm.p
    }

    /// FMM leaf level (0 = direct summation for small N).
    pub fn levels(&self) -> usize {
        self.fmm.levels
    }

    /// Number of stored (directed) near pairs.
    pub fn near_pairs(&self) -> usize {
        self.col.len()
    }

    /// Near pairs of row `j`: column indices and the exact symmetrised blocks `[A, B, D, C]`
    /// (forces on `j` per unit `v_i`, `w_i`). Row `i` holds the transposed blocks of the
    /// same pairs: `A_ij = A_ji`, `C_ij = C_ji`, `B_ij = D_ji`, `D_ij = B_ji`.
    pub fn near_row(&self, j: usize) -> (&[u32], &[Block]) {
        let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
        (&self.col[s..e], &self.exact[s..e])
    }

    /// Bytes held by the operator (CSR, per-crack data and FMM tree and coefficients).
    pub fn memory_bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col.len() * (4 + 64) + self.n * (8 + 16) + self.fmm.memory_bytes()
    }

    /// `y = K̃ x` for `x = [v; w]` (length 2N), `y = [Q; P]` contributions (module doc).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = self.far_lagged(x);
        self.add_near(x, &mut y);
        y
    }

    /// `y += k x + N_exact x` (diagonal and exact near pairs).
    pub fn add_near(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        let (yq, yp) = y.split_at_mut(n);
        yq.par_iter_mut()
            .zip(yp.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(j, (q, p))| {
                let (mut sq, mut sp) = (self.k * x[j], self.k * x[n + j]);
                let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
                for (&i, b) in self.col[s..e].iter().zip(&self.exact[s..e]) {
                    let (v, w) = (x[i as usize], x[n + i as usize]);
                    sq += b[0] * v + b[1] * w;
                    sp += b[2] * v + b[3] * w;
                }
                *q += sq;
                *p += sp;
            });
    }

    /// The far part `(F_39 − N_39) x` (everything but the diagonal and the exact near
    /// pairs), the part a Gauss–Seidel sweep over the near field keeps frozen.
    pub fn far_lagged(&self, x: &[f64]) -> Vec<f64> {
        let mut y = self.far_field_all(x);
        self.subtract_near_model(x, &mut y);
        y
    }

    /// `y −= N_39 x`: removes the Eq. (39) values of the near pairs (which the near CSR
    /// holds exactly) from an all-pairs far field.
    fn subtract_near_model(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        let (yq, yp) = y.split_at_mut(n);
        yq.par_iter_mut()
            .zip(yp.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(j, (q, p))| {
                let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
                for (&i, b) in self.col[s..e].iter().zip(&self.model[s..e]) {
                    let (v, w) = (x[i as usize], x[n + i as usize]);
                    *q -= b[0] * v + b[1] * w;
                    *p -= b[2] * v + b[3] * w;
                }
            });
    }

    /// `K̃_39 x` with the far field summed directly (all pairs, O(N²) time, O(N) memory):
    /// the exact near pairs plus Eq. (39) for every other pair, without FMM error. For
    /// certification and validation.
    pub fn apply_direct(&self, x: &[f64]) -> Vec<f64> {
        let mut y = self.fields_to_forces(x, true);
        self.subtract_near_model(x, &mut y);
        self.add_near(x, &mut y);
        y
    }

    /// `F_39 x`: Eq. (39) summed over all pairs `i ≠ j` by the FMM.
    pub fn far_field_all(&self, x: &[f64]) -> Vec<f64> {
        self.fields_to_forces(x, false)
    }

    fn fields_to_forces(&self, x: &[f64], direct: bool) -> Vec<f64> {
        let n = self.n;
        assert_eq!(x.len(), 2 * n, "x must have length 2N");
        if !self.far {
            return vec![0.0; 2 * n];
        }
        let sigma: Vec<C64> = (0..n)
            .map(|i| self.e2[i].conj() * C64::new(x[i], -x[n + i]) * self.a[i])
            .collect();
        let tau: Vec<f64> = (0..n).map(|i| self.a[i] * x[n + i]).collect();
        let fields = if direct {
            self.fmm.evaluate_direct(&sigma, &tau)
        } else {
            self.fmm.evaluate(&sigma, &tau)
        };
        let mut y = vec![0.0; 2 * n];
        let h = 0.5 * self.k;
        for (j, f) in fields.iter().enumerate() {
            let aj = self.a[j];
            let z = -(self.e2[j].conj() * (f.phi4 + C64::i() * f.psi)) * (h * aj)
                + C64::new(0.0, h * aj * f.phi2.im);
            y[j] = z.re;
            y[n + j] = z.im;
        }
        y
    }

    /// The operator as a dense 2N×2N matrix (column `c` = `K̃ e_c`), for validation on
    /// small N only: O(N²) memory and 2N operator applications.
    pub fn to_dense(&self) -> DMatrix<f64> {
        let m = 2 * self.n;
        let cols: Vec<Vec<f64>> = (0..m)
            .into_par_iter()
            .map(|c| {
                let mut e = vec![0.0; m];
                e[c] = 1.0;
                self.apply(&e)
            })
            .collect();
        DMatrix::from_fn(m, m, |r, c| cols[c][r])
    }
}

/// The three Eq. (39) fields at one target (module doc).
#[derive(Debug, Clone, Copy, Default)]
struct Fields {
    phi2: C64,
    psi: C64,
    phi4: C64,
}

/// Binomial coefficients `C(n, k)` for `n ≤ nmax`, as f64.
fn binomials(nmax: usize) -> Vec<Vec<f64>> {
    let mut rows = vec![vec![1.0]];
    for nn in 1..=nmax {
        let prev = &rows[nn - 1];
        let mut r = vec![1.0; nn + 1];
        for k in 1..nn {
            r[k] = prev[k - 1] + prev[k];
        }
        rows.push(r);
    }
    rows
}

/// Charge channels per cell (`σ̄`, `τ`, `σ̄ (z̄ − c̄)`).
const CH: usize = 3;

/// Local expansions carry `p + 1 + LOCAL_EXTRA` terms, so that the second derivative
/// (the `1/(z − z_i)³` kernel) is still of order `p`.
const LOCAL_EXTRA: usize = 2;

/// A uniform-quadtree 2-D FMM for the Cauchy sums of the Eq. (39) fields.
#[derive(Debug, Clone)]
struct Fmm {
    /// Leaf level L (cells 2^L × 2^L); 0 = direct summation.
    levels: usize,
    p: usize,
    x0: f64,
    y0: f64,
    side: f64,
    /// Sorted position → original index.
    order: Vec<u32>,
    /// Leaf ranges in sorted order (4^L + 1 entries).
    leaf_start: Vec<u32>,
    /// Positions in sorted order.
    z: Vec<C64>,
    /// Per level: cell holds at least one crack.
    nonempty: Vec<Vec<bool>>,
    /// M2L factors by offset `(tx + 3) * 7 + (ty + 3)`: `t^{−k}` (k < p + 1) and
    /// `(−1)^l t^{−(l+1)}` (l < p + 3); the matrix is
    /// `T[l][k] = (−1)^l t^{−(l+1)} C(k+l, l) t^{−k}`.
    m2l_pre: Vec<Vec<C64>>,
    m2l_post: Vec<Vec<C64>>,
    /// `C(k + l, l)`, column-major `[k][l]` (shared by all offsets).
    m2l_binom: Vec<f64>,
    /// M2M matrices by child position `cx + 2 cy`, row-major `[k][j]`.
    m2m: Vec<Vec<C64>>,
    /// L2L matrices by child position, row-major `[m][l]`.
    l2l: Vec<Vec<C64>>,
}

impl Fmm {
    fn new(zs: &[C64], p: usize, leaf_target: usize) -> Self {
        let n = zs.len();
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for z in zs {
            xmin = xmin.min(z.re);
            ymin = ymin.min(z.im);
            xmax = xmax.max(z.re);
            ymax = ymax.max(z.im);
        }
        let side = (xmax - xmin).max(ymax - ymin).max(f64::MIN_POSITIVE) * (1.0 + 1e-12) + f64::MIN_POSITIVE;
        // Smallest L with N / 4^L ≤ leaf_target; direct summation below L = 2.
        let mut levels = 0usize;
        while levels < 10 && (n as f64) / 4f64.powi(levels as i32) > leaf_target as f64 {
            levels += 1;
        }
        if levels < 2 {
            levels = 0;
        }
        let mut fmm = Fmm {
            levels,
            p,
            x0: xmin,
            y0: ymin,
            side,
            order: (0..n as u32).collect(),
            leaf_start: vec![0, n as u32],
            z: zs.to_vec(),
            nonempty: Vec::new(),
            m2l_pre: Vec::new(),
            m2l_post: Vec::new(),
            m2l_binom: Vec::new(),
            m2m: Vec::new(),
            l2l: Vec::new(),
        };
        if levels == 0 {
            return fmm;
        }
        let nside = 1usize << levels;
        let leaf_of: Vec<usize> = zs.iter().map(|z| fmm.cell_index(*z, levels)).collect();
        let mut counts = vec![0u32; nside * nside + 1];
        for &l in &leaf_of {
            counts[l + 1] += 1;
        }
        for c in 0..nside * nside {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut order = vec![0u32; n];
        for (i, &l) in leaf_of.iter().enumerate() {
            order[fill[l] as usize] = i as u32;
            fill[l] += 1;
        }
        fmm.z = order.iter().map(|&i| zs[i as usize]).collect();
        fmm.order = order;
        fmm.leaf_start = counts;
        let mut nonempty = vec![Vec::new(); levels + 1];
        nonempty[levels] = (0..nside * nside)
            .map(|c| fmm.leaf_start[c + 1] > fmm.leaf_start[c])
            .collect();
        for l in (0..levels).rev() {
            let s = 1usize << l;
            let child = &nonempty[l + 1];
            nonempty[l] = (0..s * s)
                .map(|c| {
                    let (ix, iy) = (c % s, c / s);
                    (0..4).any(|q| child[(2 * iy + q / 2) * 2 * s + 2 * ix + q % 2])
                })
                .collect();
        }
        fmm.nonempty = nonempty;
        fmm.build_translations();
        fmm
    }

    fn memory_bytes(&self) -> usize {
        let cells: usize = (2..=self.levels).map(|l| 1usize << (2 * l)).sum();
        self.order.len() * (4 + 16)
            + self.leaf_start.len() * 4
            + cells * CH * (2 * self.p + 2 + LOCAL_EXTRA) * 16
            + (40 + 8) * (self.p + 1 + LOCAL_EXTRA) * (self.p + 1 + LOCAL_EXTRA) * 16
    }

    fn cell_index(&self, z: C64, level: usize) -> usize {
        let s = 1usize << level;
        let fx = ((z.re - self.x0) / self.side * s as f64).floor();
        let fy = ((z.im - self.y0) / self.side * s as f64).floor();
        let ix = fx.clamp(0.0, (s - 1) as f64) as usize;
        let iy = fy.clamp(0.0, (s - 1) as f64) as usize;
        iy * s + ix
    }

    fn centre(&self, level: usize, ix: usize, iy: usize) -> C64 {
        let w = self.side / (1usize << level) as f64;
        C64::new(self.x0 + (ix as f64 + 0.5) * w, self.y0 + (iy as f64 + 0.5) * w)
    }

    fn build_translations(&mut self) {
        let (npm, npl) = (self.p + 1, self.p + 1 + LOCAL_EXTRA);
        let b = binomials(npm + npl + 2);
        let mut pre = vec![Vec::new(); 49];
        let mut post = vec![Vec::new(); 49];
        for tx in -3i32..=3 {
            for ty in -3i32..=3 {
                if tx.abs().max(ty.abs()) < 2 {
                    continue;
                }
                let ti = C64::new(tx as f64, ty as f64).inv();
                let o = ((tx + 3) * 7 + ty + 3) as usize;
                // L_l = (1/w) Σ_k C(k+l, l) (−1)^l t^{−(k+l+1)} M_k
                pre[o] = (0..npm).map(|k| ti.powi(k as i32)).collect();
                post[o] = (0..npl)
                    .map(|l| ti.powi(l as i32 + 1) * if l % 2 == 0 { 1.0 } else { -1.0 })
                    .collect();
            }
        }
        self.m2l_binom = (0..npm)
            .flat_map(|k| (0..npl).map(move |l| (l, k)))
            .map(|(l, k)| b[k + l][l])
            .collect();
        self.m2l_pre = pre;
        self.m2l_post = post;
        let mut m2m = Vec::new();
        let mut l2l = Vec::new();
        for pos in 0..4 {
            let (cx, cy) = ((pos % 2) as f64, (pos / 2) as f64);
            let d = C64::new((cx - 0.5) / 2.0, (cy - 0.5) / 2.0);
            let mut mm = vec![C64::new(0.0, 0.0); npm * npm];
            for k in 0..npm {
                for j in 0..=k {
                    // M^P_k = Σ_j C(k,j) 2^{-j} d^{k-j} M^C_j
                    mm[k * npm + j] = d.powi((k - j) as i32) * (b[k][j] * 0.5f64.powi(j as i32));
                }
            }
            let mut ll = vec![C64::new(0.0, 0.0); npl * npl];
            for m in 0..npl {
                for l in m..npl {
                    // L^C_m = Σ_{l≥m} C(l,m) 2^{-m} d^{l-m} L^P_l
                    ll[m * npl + l] = d.powi((l - m) as i32) * (b[l][m] * 0.5f64.powi(m as i32));
                }
            }
            m2m.push(mm);
            l2l.push(ll);
        }
        self.m2m = m2m;
        self.l2l = l2l;
    }

    /// Eq. (39) fields at every crack by direct summation over all pairs (original order).
    fn evaluate_direct(&self, sigma: &[C64], tau: &[f64]) -> Vec<Fields> {
        let n = self.z.len();
        let sg: Vec<C64> = self.order.iter().map(|&i| sigma[i as usize]).collect();
        let tg: Vec<f64> = self.order.iter().map(|&i| tau[i as usize]).collect();
        let sorted: Vec<Fields> = (0..n)
            .into_par_iter()
            .map(|t| {
                let mut f = Fields::default();
                p2p(self.z[t], t, 0..n, &self.z, &sg, &tg, &mut f);
                f
            })
            .collect();
        let mut out = vec![Fields::default(); n];
        for (s, &i) in self.order.iter().enumerate() {
            out[i as usize] = sorted[s];
        }
        out
    }

    /// Eq. (39) fields at every crack (original order) for source strengths `sigma`,
    /// `tau` (original order).
    fn evaluate(&self, sigma: &[C64], tau: &[f64]) -> Vec<Fields> {
        let n = self.z.len();
        let sg: Vec<C64> = self.order.iter().map(|&i| sigma[i as usize]).collect();
        let tg: Vec<f64> = self.order.iter().map(|&i| tau[i as usize]).collect();
        let sorted = if self.levels == 0 {
            (0..n)
                .into_par_iter()
                .map(|t| {
                    let mut f = Fields::default();
                    p2p(self.z[t], t, 0..n, &self.z, &sg, &tg, &mut f);
                    f
                })
                .collect::<Vec<_>>()
        } else {
            self.evaluate_tree(&sg, &tg)
        };
        let mut out = vec![Fields::default(); n];
        for (s, &i) in self.order.iter().enumerate() {
            out[i as usize] = sorted[s];
        }
        out
    }

    fn evaluate_tree(&self, sg: &[C64], tg: &[f64]) -> Vec<Fields> {
        let lv = self.levels;
        let (npm, npl) = (self.p + 1, self.p + 1 + LOCAL_EXTRA);
        let (bm, bl) = (CH * npm, CH * npl);
        let zero = C64::new(0.0, 0.0);
        // Multipoles per level (levels 2..=L used).
        let mut mult: Vec<Vec<C64>> = (0..=lv)
            .map(|l| {
                if l >= 2 {
                    vec![zero; (1 << (2 * l)) * bm]
                } else {
                    Vec::new()
                }
            })
            .collect();
        let nside = 1usize << lv;
        let wl = self.side / nside as f64;
        // P2M: channel 0 charge σ̄, 1 τ, 2 σ̄ conj(z − c).
        mult[lv].par_chunks_mut(bm).enumerate().for_each(|(c, m)| {
            let (s, e) = (self.leaf_start[c] as usize, self.leaf_start[c + 1] as usize);
            if s == e {
                return;
            }
            let cc = self.centre(lv, c % nside, c / nside);
            for t in s..e {
                let d = self.z[t] - cc;
                let dl = d / wl;
                let q0 = sg[t].conj();
                let q1 = C64::new(tg[t], 0.0);
                let q2 = q0 * d.conj();
                let mut pw = C64::new(1.0, 0.0);
                for k in 0..npm {
                    m[k] += q0 * pw;
                    m[npm + k] += q1 * pw;
                    m[2 * npm + k] += q2 * pw;
                    pw *= dl;
                }
            }
        });
        // M2M (channel 2 re-centred: + conj(c_C − c_P) × channel 0).
        for l in (2..lv).rev() {
            let (lower, upper) = mult.split_at_mut(l + 1);
            let parent = &mut lower[l];
            let child = &upper[0];
            let s = 1usize << l;
            let wc = self.side / (2 * s) as f64;
            parent.par_chunks_mut(bm).enumerate().for_each(|(c, m)| {
                if !self.nonempty[l][c] {
                    return;
                }
                let (ix, iy) = (c % s, c / s);
                for pos in 0..4 {
                    let (cx, cy) = (pos % 2, pos / 2);
                    let ci = (2 * iy + cy) * 2 * s + 2 * ix + cx;
                    if !self.nonempty[l + 1][ci] {
                        continue;
                    }
                    let src = &child[ci * bm..(ci + 1) * bm];
                    let mat = &self.m2m[pos];
                    let dconj = C64::new((cx as f64 - 0.5) * wc, -(cy as f64 - 0.5) * wc);
                    for k in 0..npm {
                        let (mut a0, mut a1, mut a2) = (zero, zero, zero);
                        for j in 0..=k {
                            let t = mat[k * npm + j];
                            a0 += t * src[j];
                            a1 += t * src[npm + j];
                            a2 += t * src[2 * npm + j];
                        }
                        m[k] += a0;
                        m[npm + k] += a1;
                        m[2 * npm + k] += a2 + dconj * a0;
                    }
                }
            });
        }
        // M2L (channel 2 re-centred: + conj(c_S − c_T) × channel 0).
        let mut local: Vec<Vec<C64>> = (0..=lv)
            .map(|l| {
                if l >= 2 {
                    vec![zero; (1 << (2 * l)) * bl]
                } else {
                    Vec::new()
                }
            })
            .collect();
        for l in 2..=lv {
            let s = 1usize << l;
            let w = self.side / s as f64;
            let inv_w = 1.0 / w;
            let ml = &mult[l];
            local[l].par_chunks_mut(bl).enumerate().for_each(|(c, out)| {
                if !self.nonempty[l][c] {
                    return;
                }
                let (ix, iy) = (c % s, c / s);
                let (px, py) = (ix / 2, iy / 2);
                let ps = s / 2;
                let mut acc = vec![zero; bl];
                let mut z = vec![0.0; 6 * npl];
                for qy in py.saturating_sub(1)..=(py + 1).min(ps - 1) {
                    for qx in px.saturating_sub(1)..=(px + 1).min(ps - 1) {
                        for pos in 0..4 {
                            let (jx, jy) = (2 * qx + pos % 2, 2 * qy + pos / 2);
                            let tx = ix as i32 - jx as i32;
                            let ty = iy as i32 - jy as i32;
                            if tx.abs().max(ty.abs()) < 2 {
                                continue;
                            }
                            let sc = jy * s + jx;
                            if !self.nonempty[l][sc] {
                                continue;
                            }
                            let src = &ml[sc * bm..(sc + 1) * bm];
                            let o = ((tx + 3) * 7 + ty + 3) as usize;
                            let (pre, post) = (&self.m2l_pre[o], &self.m2l_post[o]);
                            // conj(c_S − c_T) = −w (tx − i ty).
                            let dconj = C64::new(-(tx as f64) * w, ty as f64 * w);
                            // y = t^{−k} M_k per channel, z = C y (real matrix, as axpys
                            // over l on split real/imaginary parts), then
                            // L_l += (−1)^l t^{−(l+1)} z_l.
                            z.iter_mut().for_each(|v| *v = 0.0);
                            let (z0r, rest) = z.split_at_mut(npl);
                            let (z0i, rest) = rest.split_at_mut(npl);
                            let (z1r, rest) = rest.split_at_mut(npl);
                            let (z1i, rest) = rest.split_at_mut(npl);
                            let (z2r, z2i) = rest.split_at_mut(npl);
                            for k in 0..npm {
                                let y0 = pre[k] * src[k];
                                let y1 = pre[k] * src[npm + k];
                                let y2 = pre[k] * src[2 * npm + k];
                                let col = &self.m2l_binom[k * npl..(k + 1) * npl];
                                for li in 0..npl {
                                    let bk = col[li];
                                    z0r[li] += bk * y0.re;
                                    z0i[li] += bk * y0.im;
                                    z1r[li] += bk * y1.re;
                                    z1i[li] += bk * y1.im;
                                    z2r[li] += bk * y2.re;
                                    z2i[li] += bk * y2.im;
                                }
                            }
                            for li in 0..npl {
                                let sc = post[li];
                                let a0 = C64::new(z0r[li], z0i[li]);
                                acc[li] += sc * a0;
                                acc[npl + li] += sc * C64::new(z1r[li], z1i[li]);
                                acc[2 * npl + li] += sc * (C64::new(z2r[li], z2i[li]) + dconj * a0);
                            }
                        }
                    }
                }
                for (o, a) in out.iter_mut().zip(&acc) {
                    *o += a * inv_w;
                }
            });
        }
        // L2L (channel 2 re-centred: + conj(c_P − c_C) × channel 0).
        for l in 2..lv {
            let (upper, lower) = local.split_at_mut(l + 1);
            let parent = &upper[l];
            let child = &mut lower[0];
            let s = 2usize << l; // child side
            let wp = self.side / (1usize << l) as f64;
            child.par_chunks_mut(bl).enumerate().for_each(|(c, out)| {
                if !self.nonempty[l + 1][c] {
                    return;
                }
                let (ix, iy) = (c % s, c / s);
                let pc = (iy / 2) * (s / 2) + ix / 2;
                let pos = (ix % 2) + 2 * (iy % 2);
                let src = &parent[pc * bl..(pc + 1) * bl];
                let mat = &self.l2l[pos];
                // c_C − c_P = wp ((cx−½) + i(cy−½))/2; conj(c_P − c_C) = −conj(c_C − c_P).
                let dconj = C64::new(
                    -((ix % 2) as f64 - 0.5) * wp / 2.0,
                    ((iy % 2) as f64 - 0.5) * wp / 2.0,
                );
                for mi in 0..npl {
                    let (mut a0, mut a1, mut a2) = (zero, zero, zero);
                    for li in mi..npl {
                        let t = mat[mi * npl + li];
                        a0 += t * src[li];
                        a1 += t * src[npl + li];
                        a2 += t * src[2 * npl + li];
                    }
                    out[mi] += a0;
                    out[npl + mi] += a1;
                    out[2 * npl + mi] += a2 + dconj * a0;
                }
            });
        }
        // L2P + P2P per leaf. P2P runs source by source over the leaf's targets (split
        // real/imaginary arrays, independent accumulators: vectorisable).
        let ll = &local[lv];
        let xs: Vec<f64> = self.z.iter().map(|z| z.re).collect();
        let ys: Vec<f64> = self.z.iter().map(|z| z.im).collect();
        let (sr, si): (Vec<f64>, Vec<f64>) = sg.iter().map(|z| (z.re, z.im)).unzip();
        let per_leaf: Vec<Vec<Fields>> = (0..nside * nside)
            .into_par_iter()
            .map(|c| {
                let (s, e) = (self.leaf_start[c] as usize, self.leaf_start[c + 1] as usize);
                if s == e {
                    return Vec::new();
                }
                let (ix, iy) = (c % nside, c / nside);
                let cc = self.centre(lv, ix, iy);
                let coef = &ll[c * bl..(c + 1) * bl];
                let iw = 1.0 / wl;
                let iw2 = iw * iw;
                let nt = e - s;
                let (tx, ty) = (&xs[s..e], &ys[s..e]);
                let mut acc = vec![0.0; 6 * nt];
                {
                    let (p2r, rest) = acc.split_at_mut(nt);
                    let (p2i, rest) = rest.split_at_mut(nt);
                    let (psr, rest) = rest.split_at_mut(nt);
                    let (psi, rest) = rest.split_at_mut(nt);
                    let (p4r, p4i) = rest.split_at_mut(nt);
                    for jy in iy.saturating_sub(1)..=(iy + 1).min(nside - 1) {
                        // The three leaves of a row are contiguous in sorted order.
                        let ss = self.leaf_start[jy * nside + ix.saturating_sub(1)] as usize;
                        let se = self.leaf_start[jy * nside + (ix + 1).min(nside - 1) + 1] as usize;
                        for q in ss..se {
                            let (qx, qy, qr, qi, qt) = (xs[q], ys[q], sr[q], si[q], tg[q]);
                            for i in 0..nt {
                                let ux = tx[i] - qx;
                                let uy = ty[i] - qy;
                                let r2 = ux * ux + uy * uy;
                                // r2 = 0 only for the target itself (distinct cracks
                                // never share a centre): no contribution.
                                let ir2 = if r2 > 0.0 { 1.0 / r2 } else { 0.0 };
                                let i2 = ir2 * ir2;
                                let (er, ei) = (ux * ux - uy * uy, 2.0 * ux * uy); // u²
                                let (vr, vi) = (er * i2, ei * i2); // 1/ū² = u²/|u|⁴
                                p2r[i] += qr * vr - qi * vi;
                                p2i[i] += qr * vi + qi * vr;
                                psr[i] += qt * vr;
                                psi[i] += qt * vi;
                                // u/ū³ = u⁴/|u|⁶ = (1/ū²) u² / |u|²
                                let wr = (er * vr - ei * vi) * ir2;
                                let wi = (er * vi + ei * vr) * ir2;
                                p4r[i] += qr * wr - qi * wi;
                                p4i[i] += qr * wi + qi * wr;
                            }
                        }
                    }
                }
                let mut out = Vec::with_capacity(nt);
                for i in 0..nt {
                    let d = self.z[s + i] - cc;
                    let om = d * iw;
                    // φ' = (1/w) Σ l L_l ω^{l−1};  φ''/2 = (1/w²) Σ l(l−1)/2 L_l ω^{l−2}.
                    let (mut d1_0, mut d1_1, mut d2_0, mut d2_2) = (zero, zero, zero, zero);
                    for li in (1..npl).rev() {
                        let f1 = li as f64;
                        d1_0 = d1_0 * om + coef[li] * f1;
                        d1_1 = d1_1 * om + coef[npl + li] * f1;
                    }
                    for li in (2..npl).rev() {
                        let f2 = (li * (li - 1) / 2) as f64;
                        d2_0 = d2_0 * om + coef[li] * f2;
                        d2_2 = d2_2 * om + coef[2 * npl + li] * f2;
                    }
                    let c_phi2 = -d1_0 * iw;
                    let c_psi = -d1_1 * iw;
                    let c_phi4 = (d.conj() * d2_0 - d2_2) * iw2;
                    out.push(Fields {
                        phi2: c_phi2.conj() + C64::new(acc[i], acc[nt + i]),
                        psi: c_psi.conj() + C64::new(acc[2 * nt + i], acc[3 * nt + i]),
                        phi4: c_phi4.conj() + C64::new(acc[4 * nt + i], acc[5 * nt + i]),
                    });
                }
                out
            })
            .collect();
        per_leaf.into_iter().flatten().collect()
    }
}

/// Direct Eq. (39) fields at `zt` (sorted index `t`, skipped) from sources `range`.
#[inline]
fn p2p(zt: C64, t: usize, range: std::ops::Range<usize>, z: &[C64], sg: &[C64], tg: &[f64], f: &mut Fields) {
    for s in range {
        if s == t {
            continue;
        }
        let u = zt - z[s];
        let inv = u / u.norm_sqr(); // 1/ū
        let inv2 = inv * inv;
        f.phi2 += sg[s] * inv2;
        f.psi += inv2 * tg[s];
        f.phi4 += sg[s] * u * inv2 * inv;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Crack;
    use crate::influence::stiffness_raw;
    use crate::influence::symmetric_part;
    use rand::{Rng, SeedableRng};

    fn random_cracks(n: usize, abar: f64, seed: u64) -> CrackSet {
        let spec = crate::population::PopulationSpec {
            n,
            mean_a: abar,
            ..Default::default()
        };
        let _ = seed;
        crate::population::generate(&spec, seed).unwrap().set
    }

    /// The complex-field form of Eq. (39) equals `pair_far_field` coefficient by
    /// coefficient (a direct sum over one source, unit v then unit w).
    #[test]
    fn complex_fields_reproduce_eq39() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mat = Material::default();
        let k = mat.k();
        for _ in 0..200 {
            let ci = Crack::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.01..0.1),
                rng.random_range(0.0..3.2),
            );
            let cj = Crack::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.01..0.1),
                rng.random_range(0.0..3.2),
            );
            let f = pair_far_field(&ci, &cj, k);
            let set = CrackSet::new(vec![ci, cj]);
            let Ok(set) = set else { continue };
            let op = SparseStiffness::new(&set, &mat, &SparseOptions::with_eps(0.5)).unwrap();
            // far_field_all with x = unit v_0, then unit w_0; row 1 is crack j.
            let y = op.far_field_all(&[1.0, 0.0, 0.0, 0.0]);
            let scale = f.a.abs().max(f.b.abs()).max(f.c.abs()).max(f.d.abs());
            assert!((y[1] - f.a).abs() <= 1e-12 * scale, "A {} {}", y[1], f.a);
            assert!((y[3] - f.d).abs() <= 1e-12 * scale, "D {} {}", y[3], f.d);
            let y = op.far_field_all(&[0.0, 0.0, 1.0, 0.0]);
            assert!((y[1] - f.b).abs() <= 1e-12 * scale, "B {} {}", y[1], f.b);
            assert!((y[3] - f.c).abs() <= 1e-12 * scale, "C {} {}", y[3], f.c);
        }
    }

    /// The FMM sum equals the direct O(N²) sum of Eq. (39) within the stated bound
    /// `eps c_ij` summed over pairs (checked per row against Σ_i eps c_ij |x_i|).
    #[test]
    fn fmm_matches_direct_sum_within_bound() {
        let set = random_cracks(600, 0.004, 9);
        let mat = Material::default();
        let k = mat.k();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let n = set.len();
        let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        for eps in [0.3, 0.05, 1e-3] {
            let op = SparseStiffness::new(&set, &mat, &SparseOptions::with_eps(eps)).unwrap();
            assert!(op.levels() >= 3, "tree must be exercised");
            let y = op.far_field_all(&x);
            let cr = set.cracks();
            for j in (0..n).step_by(7) {
                let (mut q, mut p, mut bound) = (0.0, 0.0, 0.0);
                for i in 0..n {
                    if i == j {
                        continue;
                    }
                    let f = pair_far_field(&cr[i], &cr[j], k);
                    q += f.a * x[i] + f.b * x[n + i];
                    p += f.d * x[i] + f.c * x[n + i];
                    let r2 = (cr[i].x - cr[j].x).powi(2) + (cr[i].y - cr[j].y).powi(2);
                    bound += 0.5 * eps * k * cr[i].a * cr[j].a / r2 * (x[i].abs() + x[n + i].abs());
                }
                assert!(
                    (y[j] - q).abs() <= bound + 1e-13,
                    "eps {eps} row {j}: {} vs {q}",
                    y[j]
                );
                assert!((y[n + j] - p).abs() <= bound + 1e-13, "eps {eps}");
            }
        }
    }

    /// Every coefficient of the materialised operator is within `eps c_ij` of the dense
    /// `Ks` (the module's error bound), and near pairs are exact.
    #[test]
    fn operator_within_bound_of_dense() {
        let set = random_cracks(150, 0.008, 2);
        let mat = Material::default();
        let k = mat.k();
        let ks = symmetric_part(&stiffness_raw(&set, &mat));
        let n = set.len();
        let cr = set.cracks();
        for eps in [0.2, 0.02] {
            let op = SparseStiffness::new(&set, &mat, &SparseOptions { eps, leaf_target: 2 }).unwrap();
            assert!(op.levels() >= 2);
            let m = op.to_dense();
            for j in 0..n {
                for i in 0..n {
                    let idx = [(j, i), (j, n + i), (n + j, i), (n + j, n + i)];
                    if i == j {
                        for (r, c) in idx {
                            assert!((m[(r, c)] - ks[(r, c)]).abs() <= 1e-12 * k);
                        }
                        continue;
                    }
                    let r2 = (cr[i].x - cr[j].x).powi(2) + (cr[i].y - cr[j].y).powi(2);
                    let cij = k * cr[i].a * cr[j].a / r2;
                    for (r, c) in idx {
                        let err = (m[(r, c)] - ks[(r, c)]).abs();
                        assert!(
                            err <= eps * cij + 1e-14 * k,
                            "eps {eps} ({r},{c}): {err} > {}",
                            eps * cij
                        );
                    }
                }
            }
        }
    }

    /// Regenerate with `cargo test --release --lib print_kernel_table -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_kernel_table() {
        println!("[");
        for p in 0..=MAX_ORDER {
            let (e2, e3) = if p < 2 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                (kernel_error_sampled(p, 2, 32), kernel_error_sampled(p, 3, 32))
            };
            println!("    [{e2:e}, {e3:e}],");
        }
        println!("]");
    }

    /// The table holds the sampled maxima (spot-checked at a coarser and the same
    /// density: coarse sampling can only find less), and sampling has converged (the
    /// coarse maximum is within 2 % of the table).
    #[test]
    fn kernel_error_table_is_current() {
        for p in [2, 5, 9, 14] {
            for m in [2, 3] {
                let coarse = kernel_error_sampled(p, m, 8);
                let table = KERNEL_ERROR[p][m - 2];
                assert!(coarse <= table * (1.0 + 1e-12), "p {p} m {m}: {coarse} > {table}");
                assert!(coarse >= 0.98 * table, "p {p} m {m}: sampling not converged");
            }
        }
        assert!((kernel_error_sampled(9, 3, 32) - KERNEL_ERROR[9][1]).abs() <= 1e-12 * KERNEL_ERROR[9][1]);
    }

    #[test]
    fn order_grows_as_eps_tightens() {
        let ps: Vec<usize> = [0.3, 0.1, 1e-2, 1e-4, 1e-6]
            .iter()
            .map(|&e| fmm_order(e).unwrap())
            .collect();
        assert!(ps.windows(2).all(|w| w[0] < w[1]), "{ps:?}");
        for m in [2, 3] {
            for p in 2..MAX_ORDER {
                assert!(kernel_error_bound(p + 1, m) < kernel_error_bound(p, m));
            }
        }
        assert!(SparseOptions::with_eps(0.0).validate().is_err());
        assert!(SparseOptions::with_eps(f64::NAN).validate().is_err());
    }
}
