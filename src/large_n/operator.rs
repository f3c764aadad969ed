//! A sparse / hierarchical stiffness operator for large crack populations.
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
//!   there for the seven separated offsets up to symmetry ([`super::fmm::error_bound::kernel_error_sampled`],
//!   converged in the sampling density, tabulated) and used with a safety factor 1.25
//!   ([`super::fmm::error_bound::kernel_error_bound`]). The coefficient error is at most `c_ij (e_3 + 2 e_2)/2`;
//!   `p` is the smallest order with `e_3 + 2 e_2 ≤ eps` ([`super::fmm::error_bound::fmm_order`]: p = 8, 10, 13,
//!   17 at eps = 0.3, 0.1, 0.01, 1e-3). This part of the bound rests on sampling, not a
//!   proof; a rigorous absolute-value majorant of the tail exists but needs p ≈ 21 at
//!   eps = 0.1 and is far from sharp.
//!
//! In practice the errors are far below the bound: measured W errors 1e-5–4e-5 relative
//! at eps = 0.3–0.5 and 5e-8 at eps = 0.01 (tests/scale.rs).
//! The bound is per coefficient; a row of `K̃ − Ks` therefore sums to at most
//! `eps Σ_i c_ij`. `K̃` is not exactly symmetric (the FMM error is not), by at most the
//! same bound. Memory is O(N): the near CSR holds about `π R² n` pairs per crack
//! (`n` the number density, `R` the near radius), the FMM O(N p) coefficients.

use super::fmm::Fmm;
use super::fmm::error_bound::fmm_order;
use super::node_operator::{Diagonal, add_block_rows};
use crate::dense::Mat;
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::influence::{FAR_FIELD_C, pair, pair_far_field};
use crate::material::Material;
use crate::numerics::advise_huge_pages;
use crate::spatial::Grid;
use rayon::prelude::*;

type C64 = faer::c64;

/// Default accuracy parameter (per-coefficient relative error bound, module doc).
pub const DEFAULT_EPS: f64 = 0.1;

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
                "eps",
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
        // The Gauss–Seidel sweeps read these at random: huge pages keep the TLB's reach.
        advise_huge_pages(&mut col);
        advise_huge_pages(&mut exact);
        advise_huge_pages(&mut model);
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
    pub fn from_dense(ks: &Mat<f64>) -> Result<Self, InputError> {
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
        let diag = Diagonal::Uniform(self.k);
        add_block_rows(&self.row_ptr, &self.col, &self.exact, diag, x, y, 1024);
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
    pub fn to_dense(&self) -> Mat<f64> {
        let m = 2 * self.n;
        let cols: Vec<Vec<f64>> = (0..m)
            .into_par_iter()
            .map(|c| {
                let mut e = vec![0.0; m];
                e[c] = 1.0;
                self.apply(&e)
            })
            .collect();
        Mat::from_fn(m, m, |r, c| cols[c][r])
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
}
