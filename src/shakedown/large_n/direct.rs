//! Direct evaluation of the sparse model's operator for the certified bracket: the exact
//! near pairs plus Eq. (39) for every other pair, summed over all N² pairs without FMM
//! error (the same model as [`SparseStiffness::apply_direct`], to rounding).
//!
//! With `E_i = e^{2iφ_i}`, `σ_i = a_i Ē_i (v_i − i w_i)`, `τ_i = a_i w_i` and
//! `u = z_j − z_i`, Eq. (39) summed over all `i ≠ j` is
//! `Q_j + i P_j = −(k/2) a_j Ē_j (Φ4 + i Ψ) + i (k/2) a_j Im Φ2` with
//! `Φ2 = Σ σ_i/ū²`, `Ψ = Σ τ_i/ū²`, `Φ4 = Σ σ_i u/ū³` (the field form of
//! [`crate::large_n::operator`]); the near pairs then get `exact − Eq. (39)` from a CSR
//! and every node its diagonal `k`. Lengths are divided by a power of two
//! ([`crate::geometry::length_scale`]), which changes no bit of the coefficients and keeps
//! `|u|⁶` in range whatever the units.
//!
//! Cost: O(N²) pair terms (about 25 flops each) in blocks of [`TARGET_BLOCK`] targets
//! against all sources, laid out so that the compiler vectorises the pair loop (AVX2 when
//! the CPU has it, chosen at run time), the blocks split over the rayon pool; O(N) memory
//! besides the near CSR. At N = 10⁴ this is about four times faster than
//! [`SparseStiffness::apply_direct`], whose pair loop is scalar complex arithmetic
//! (0.3 s against 1.2 s on the shared machine, docs/performance.md, "Shakedown λ2 at N = 10⁴: the certified bracket").

use super::*;
use crate::geometry::length_scale;

/// Targets per block of the pair loop (accumulators stay in L1: 6 × 8 × 64 bytes).
pub(crate) const TARGET_BLOCK: usize = 64;

/// The model's operator for direct evaluation (module doc).
pub(crate) struct DirectModel {
    n: usize,
    k: f64,
    /// Centres and half-lengths divided by the length scale.
    x: Vec<f64>,
    y: Vec<f64>,
    a: Vec<f64>,
    /// `e^{2iφ}` per crack: real and imaginary parts.
    er: Vec<f64>,
    ei: Vec<f64>,
    /// Near pairs of row `j` at `row_ptr[j]..row_ptr[j + 1]`: column and the block
    /// `[A, B, D, C]` of exact minus Eq. (39).
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    corr: Vec<[f64; 4]>,
}

/// Source strengths of one evaluation, structure of arrays.
struct Sources<'a> {
    x: &'a [f64],
    y: &'a [f64],
    re: &'a [f64],
    im: &'a [f64],
    tau: &'a [f64],
}

impl DirectModel {
    /// The model of `op` on the cracks of `set` (the cracks `op` was built from).
    pub(crate) fn new(set: &CrackSet, op: &SparseStiffness) -> DirectModel {
        let c = set.cracks();
        let n = c.len();
        let l = length_scale(c);
        let k = op.k();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let (mut col, mut corr) = (Vec::new(), Vec::new());
        for (j, cj) in c.iter().enumerate() {
            let (cols, blocks) = op.near_row(j);
            for (&i, b) in cols.iter().zip(blocks) {
                let m = pair_far_field(&c[i as usize], cj, k);
                col.push(i);
                corr.push([b[0] - m.a, b[1] - m.b, b[2] - m.d, b[3] - m.c]);
            }
            row_ptr.push(col.len());
        }
        DirectModel {
            n,
            k,
            x: c.iter().map(|q| q.x / l).collect(),
            y: c.iter().map(|q| q.y / l).collect(),
            a: c.iter().map(|q| q.a / l).collect(),
            er: c.iter().map(|q| (2.0 * q.phi).cos()).collect(),
            ei: c.iter().map(|q| (2.0 * q.phi).sin()).collect(),
            row_ptr,
            col,
            corr,
        }
    }

    /// `y = K̃ x` for `x = [v; w]` (length 2N): `[Q; P]` (module doc).
    pub(crate) fn apply(&self, xv: &[f64]) -> Vec<f64> {
        let n = self.n;
        assert_eq!(xv.len(), 2 * n, "x must have length 2N");
        let (v, w) = xv.split_at(n);
        let mut re = vec![0.0; n];
        let mut im = vec![0.0; n];
        let mut tau = vec![0.0; n];
        for i in 0..n {
            let (er, ei, a) = (self.er[i], self.ei[i], self.a[i]);
            re[i] = a * (er * v[i] - ei * w[i]);
            im[i] = -a * (er * w[i] + ei * v[i]);
            tau[i] = a * w[i];
        }
        let src = Sources {
            x: &self.x,
            y: &self.y,
            re: &re,
            im: &im,
            tau: &tau,
        };
        let mut out = vec![0.0; 2 * n];
        let (oq, op) = out.split_at_mut(n);
        let h = 0.5 * self.k;
        oq.par_chunks_mut(TARGET_BLOCK)
            .zip(op.par_chunks_mut(TARGET_BLOCK))
            .enumerate()
            .for_each(|(b, (q, p))| {
                let s = b * TARGET_BLOCK;
                let e = s + q.len();
                let mut acc = [0.0; 6 * TARGET_BLOCK];
                pair_block(&self.x[s..e], &self.y[s..e], &src, &mut acc);
                let nt = e - s;
                for t in 0..nt {
                    let j = s + t;
                    let [p2i, psr, psi, p4r, p4i] = [1, 2, 3, 4, 5].map(|c| acc[c * TARGET_BLOCK + t]);
                    // Ē_j (Φ4 + iΨ)
                    let (xr, xi) = (p4r - psi, p4i + psr);
                    let (er, ei) = (self.er[j], self.ei[j]);
                    let (pr, pi) = (er * xr + ei * xi, er * xi - ei * xr);
                    let ha = h * self.a[j];
                    let mut yq = -ha * pr;
                    let mut yp = -ha * pi + ha * p2i;
                    yq += self.k * v[j];
                    yp += self.k * w[j];
                    for r in self.row_ptr[j]..self.row_ptr[j + 1] {
                        let (i, c) = (self.col[r] as usize, &self.corr[r]);
                        yq += c[0] * v[i] + c[1] * w[i];
                        yp += c[2] * v[i] + c[3] * w[i];
                    }
                    q[t] = yq;
                    p[t] = yp;
                }
            });
        out
    }
}

/// The field sums of one block of targets from all sources into `acc` (six channels of
/// [`TARGET_BLOCK`]: Re Φ2, Im Φ2, Re Ψ, Im Ψ, Re Φ4, Im Φ4).
fn pair_block(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64; 6 * TARGET_BLOCK]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { pair_block_avx2(tx, ty, src, acc) };
        return;
    }
    pair_block_body(tx, ty, src, acc);
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    use std::sync::OnceLock;
    static AVX2: OnceLock<bool> = OnceLock::new();
    *AVX2.get_or_init(|| std::arch::is_x86_feature_detected!("avx2"))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pair_block_avx2(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64; 6 * TARGET_BLOCK]) {
    pair_block_body(tx, ty, src, acc);
}

#[inline(always)]
fn pair_block_body(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64; 6 * TARGET_BLOCK]) {
    let nt = tx.len().min(TARGET_BLOCK);
    let (tx, ty) = (&tx[..nt], &ty[..nt]);
    let (p2r, rest) = acc.split_at_mut(TARGET_BLOCK);
    let (p2i, rest) = rest.split_at_mut(TARGET_BLOCK);
    let (psr, rest) = rest.split_at_mut(TARGET_BLOCK);
    let (psi, rest) = rest.split_at_mut(TARGET_BLOCK);
    let (p4r, p4i) = rest.split_at_mut(TARGET_BLOCK);
    let (p2r, p2i, psr, psi, p4r, p4i) = (
        &mut p2r[..nt],
        &mut p2i[..nt],
        &mut psr[..nt],
        &mut psi[..nt],
        &mut p4r[..nt],
        &mut p4i[..nt],
    );
    for q in 0..src.x.len() {
        let (qx, qy, qr, qi, qt) = (src.x[q], src.y[q], src.re[q], src.im[q], src.tau[q]);
        for i in 0..nt {
            let ux = tx[i] - qx;
            let uy = ty[i] - qy;
            let r2 = ux * ux + uy * uy;
            // r2 = 0 only for the target itself (distinct cracks never share a centre).
            let ir2 = if r2 > 0.0 { 1.0 / r2 } else { 0.0 };
            let i2 = ir2 * ir2;
            let (er, ei) = (ux * ux - uy * uy, 2.0 * ux * uy); // u²
            let (vr, vi) = (er * i2, ei * i2); // 1/ū² = u²/|u|⁴
            p2r[i] += qr * vr - qi * vi;
            p2i[i] += qr * vi + qi * vr;
            psr[i] += qt * vr;
            psi[i] += qt * vi;
            // u/ū³ = (1/ū²) u² / |u|²
            let wr = (er * vr - ei * vi) * ir2;
            let wi = (er * vi + ei * vr) * ir2;
            p4r[i] += qr * wr - qi * wi;
            p4i[i] += qr * wi + qi * wr;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::population::{PopulationSpec, generate};
    use rand::{Rng, SeedableRng};

    /// The direct model equals the operator's own direct evaluation. Tolerance: both sum
    /// the same N terms per row in different orders (and the near correction once as
    /// `exact − Eq. 39` instead of twice), so they differ by rounding, at most about
    /// `N ε` of the largest term: 1e-12 of the result's scale at N = 400 is ten times that.
    #[test]
    fn direct_model_matches_apply_direct() {
        let spec = PopulationSpec {
            n: 400,
            mean_a: 0.1 / 20.0,
            ..Default::default()
        };
        let set = generate(&spec, 3).unwrap().set;
        let mat = Material::default();
        let op = SparseStiffness::new(&set, &mat, &SparseOptions::default()).unwrap();
        let dm = DirectModel::new(&set, &op);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..3 {
            let x: Vec<f64> = (0..800).map(|_| rng.random_range(-1.0..1.0)).collect();
            let (a, b) = (dm.apply(&x), op.apply_direct(&x));
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = a.iter().zip(&b).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(err <= 1e-12 * scale, "{err} vs scale {scale}");
        }
    }
}
