//! A uniform-quadtree 2-D fast multipole method for the Cauchy sums of the Eq. (39)
//! fields (module doc of [`crate::large_n::operator`]): tree and translation operators
//! here, one function per pass in `passes` (P2M, M2M, M2L, L2L, L2P with the adjacent
//! P2P), the truncation error bound in [`error_bound`]. Cost per evaluation
//! O(N p + cells · 27 p²) plus the adjacent-leaf direct sums; memory O(N + cells · p).

pub mod error_bound;
mod passes;

use rayon::prelude::*;

pub(crate) type C64 = faer::c64;

/// The three Eq. (39) fields at one target (module doc of [`crate::large_n::operator`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fields {
    pub(crate) phi2: C64,
    pub(crate) psi: C64,
    pub(crate) phi4: C64,
}

/// Binomial coefficients `C(n, k)` for `n ≤ nmax`, as f64.
pub(crate) fn binomials(nmax: usize) -> Vec<Vec<f64>> {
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
pub(crate) const LOCAL_EXTRA: usize = 2;

/// A uniform-quadtree 2-D FMM for the Cauchy sums of the Eq. (39) fields.
#[derive(Debug, Clone)]
pub(crate) struct Fmm {
    /// Leaf level L (cells 2^L × 2^L); 0 = direct summation.
    pub(crate) levels: usize,
    pub(crate) p: usize,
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
    pub(crate) fn new(zs: &[C64], p: usize, leaf_target: usize) -> Self {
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

    pub(crate) fn memory_bytes(&self) -> usize {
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
    pub(crate) fn evaluate_direct(&self, sigma: &[C64], tau: &[f64]) -> Vec<Fields> {
        let n = self.z.len();
        let sg: Vec<C64> = self.order.iter().map(|&i| sigma[i as usize]).collect();
        let tg: Vec<f64> = self.order.iter().map(|&i| tau[i as usize]).collect();
        let sorted: Vec<Fields> = (0..n)
            .into_par_iter()
            .map(|t| {
                let mut f = Fields::default();
                passes::p2p(self.z[t], t, 0..n, &self.z, &sg, &tg, &mut f);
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
    pub(crate) fn evaluate(&self, sigma: &[C64], tau: &[f64]) -> Vec<Fields> {
        let n = self.z.len();
        let sg: Vec<C64> = self.order.iter().map(|&i| sigma[i as usize]).collect();
        let tg: Vec<f64> = self.order.iter().map(|&i| tau[i as usize]).collect();
        let sorted = if self.levels == 0 {
            (0..n)
                .into_par_iter()
                .map(|t| {
                    let mut f = Fields::default();
                    passes::p2p(self.z[t], t, 0..n, &self.z, &sg, &tg, &mut f);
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
}
