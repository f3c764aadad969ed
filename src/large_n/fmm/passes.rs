//! The passes of one FMM evaluation, one function each (the order of
//! [`Fmm::evaluate_tree`]): P2M (charges to leaf multipoles), M2M (children to parents),
//! M2L (well-separated interaction lists, at every level ≥ 2), L2L (parents to children),
//! and per leaf L2P (local expansion derivatives at the targets) with P2P (direct sums over
//! the adjacent leaves). Channel 2 (`σ̄ (z̄ − c̄)`) is re-centred exactly in every
//! translation.

use super::{C64, CH, Fields, Fmm, LOCAL_EXTRA};
use rayon::prelude::*;

impl Fmm {
    /// Multipole and local expansion lengths `(p + 1, p + 1 + LOCAL_EXTRA)`.
    fn lengths(&self) -> (usize, usize) {
        (self.p + 1, self.p + 1 + LOCAL_EXTRA)
    }

    /// Zeroed per-level expansion storage (`len` coefficients per cell, levels 2..=L).
    fn per_level(&self, len: usize) -> Vec<Vec<C64>> {
        (0..=self.levels)
            .map(|l| {
                if l >= 2 {
                    vec![C64::new(0.0, 0.0); (1 << (2 * l)) * len]
                } else {
                    Vec::new()
                }
            })
            .collect()
    }

    /// The Eq. (39) fields at every crack in sorted order for sorted strengths `sg`, `tg`:
    /// the five passes below in order.
    pub(super) fn evaluate_tree(&self, sg: &[C64], tg: &[f64]) -> Vec<Fields> {
        let (npm, npl) = self.lengths();
        let mut mult = self.per_level(CH * npm);
        self.p2m(sg, tg, &mut mult);
        self.m2m(&mut mult);
        let mut local = self.per_level(CH * npl);
        self.m2l(&mult, &mut local);
        self.l2l(&mut local);
        self.leaves(&local[self.levels], sg, tg)
    }

    /// P2M: leaf multipoles of the charges, channel 0 `σ̄`, 1 `τ`, 2 `σ̄ conj(z − c)`.
    fn p2m(&self, sg: &[C64], tg: &[f64], mult: &mut [Vec<C64>]) {
        let lv = self.levels;
        let (npm, _) = self.lengths();
        let bm = CH * npm;
        let nside = 1usize << lv;
        let wl = self.side / nside as f64;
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
    }

    /// M2M: parent multipoles from their children (channel 2 re-centred:
    /// `+ conj(c_C − c_P) ×` channel 0).
    fn m2m(&self, mult: &mut [Vec<C64>]) {
        let lv = self.levels;
        let (npm, _) = self.lengths();
        let bm = CH * npm;
        let zero = C64::new(0.0, 0.0);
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
    }

    /// M2L: local expansions of every cell from the multipoles of its interaction list
    /// (children of the parent's neighbours not adjacent to it); channel 2 re-centred:
    /// `+ conj(c_S − c_T) ×` channel 0.
    fn m2l(&self, mult: &[Vec<C64>], local: &mut [Vec<C64>]) {
        let lv = self.levels;
        let (npm, npl) = self.lengths();
        let (bm, bl) = (CH * npm, CH * npl);
        let zero = C64::new(0.0, 0.0);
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
                            m2l_binomial(pre, src, &self.m2l_binom, npm, &mut z);
                            let (z0r, rest) = z.split_at(npl);
                            let (z0i, rest) = rest.split_at(npl);
                            let (z1r, rest) = rest.split_at(npl);
                            let (z1i, rest) = rest.split_at(npl);
                            let (z2r, z2i) = rest.split_at(npl);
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
    }

    /// L2L: child local expansions from their parents (channel 2 re-centred:
    /// `+ conj(c_P − c_C) ×` channel 0).
    fn l2l(&self, local: &mut [Vec<C64>]) {
        let lv = self.levels;
        let (_, npl) = self.lengths();
        let bl = CH * npl;
        let zero = C64::new(0.0, 0.0);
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
    }

    /// Per leaf: L2P (the leaf's local expansion `ll` differentiated at its targets) plus
    /// P2P over the adjacent leaves, source by source over the leaf's targets (split
    /// real/imaginary arrays, independent accumulators: vectorisable). Sorted order.
    fn leaves(&self, ll: &[C64], sg: &[C64], tg: &[f64]) -> Vec<Fields> {
        let lv = self.levels;
        let (_, npl) = self.lengths();
        let bl = CH * npl;
        let zero = C64::new(0.0, 0.0);
        let nside = 1usize << lv;
        let wl = self.side / nside as f64;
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
                for jy in iy.saturating_sub(1)..=(iy + 1).min(nside - 1) {
                    // The three leaves of a row are contiguous in sorted order.
                    let ss = self.leaf_start[jy * nside + ix.saturating_sub(1)] as usize;
                    let se = self.leaf_start[jy * nside + (ix + 1).min(nside - 1) + 1] as usize;
                    let sources = Sources {
                        x: &xs[ss..se],
                        y: &ys[ss..se],
                        re: &sr[ss..se],
                        im: &si[ss..se],
                        tau: &tg[ss..se],
                    };
                    p2p_leaf(tx, ty, &sources, &mut acc);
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

/// The middle factor of an M2L translation: `z = C y` per channel with
/// `y_k = t^{−k} M_k` (`pre`, `src`: three channels of `npm` multipole coefficients),
/// `C[l][k] = C(k + l, l)` (`binom`, column-major), `z` six arrays of `npl` (channel
/// 0, 1, 2, real and imaginary parts), overwritten. Axpys over `l` on split parts, so
/// they vectorise; compiled for the baseline and for AVX2 like [`p2p_leaf`] (same bits).
fn m2l_binomial(pre: &[C64], src: &[C64], binom: &[f64], npm: usize, z: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { m2l_binomial_avx2(pre, src, binom, npm, z) };
        return;
    }
    m2l_binomial_body(pre, src, binom, npm, z);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn m2l_binomial_avx2(pre: &[C64], src: &[C64], binom: &[f64], npm: usize, z: &mut [f64]) {
    m2l_binomial_body(pre, src, binom, npm, z);
}

#[inline(always)]
fn m2l_binomial_body(pre: &[C64], src: &[C64], binom: &[f64], npm: usize, z: &mut [f64]) {
    let npl = z.len() / 6;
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
        let col = &binom[k * npl..(k + 1) * npl];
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
}

/// Source positions and strengths of a P2P sum (split real and imaginary parts).
struct Sources<'a> {
    x: &'a [f64],
    y: &'a [f64],
    re: &'a [f64],
    im: &'a [f64],
    tau: &'a [f64],
}

/// Whether this CPU has AVX2 (checked once).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static AVX2: OnceLock<bool> = OnceLock::new();
        *AVX2.get_or_init(|| std::arch::is_x86_feature_detected!("avx2"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// P2P: add the direct Eq. (39) fields of `src` at the targets `(tx, ty)` to `acc`
/// (six arrays of the targets' length: Φ2, Ψ, Φ4, real and imaginary parts). Source by
/// source over the targets with independent accumulators, so the target loop vectorises;
/// compiled twice, for the baseline and for AVX2 (4-wide), chosen at run time. Rust
/// does not contract `a * b + c` into fused multiply-adds, so both give the same bits.
fn p2p_leaf(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { p2p_leaf_avx2(tx, ty, src, acc) };
        return;
    }
    p2p_leaf_body(tx, ty, src, acc);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn p2p_leaf_avx2(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64]) {
    p2p_leaf_body(tx, ty, src, acc);
}

#[inline(always)]
fn p2p_leaf_body(tx: &[f64], ty: &[f64], src: &Sources, acc: &mut [f64]) {
    let nt = tx.len();
    let (p2r, rest) = acc.split_at_mut(nt);
    let (p2i, rest) = rest.split_at_mut(nt);
    let (psr, rest) = rest.split_at_mut(nt);
    let (psi, rest) = rest.split_at_mut(nt);
    let (p4r, p4i) = rest.split_at_mut(nt);
    let ty = &ty[..nt];
    for q in 0..src.x.len() {
        let (qx, qy, qr, qi, qt) = (src.x[q], src.y[q], src.re[q], src.im[q], src.tau[q]);
        for i in 0..nt {
            let ux = tx[i] - qx;
            let uy = ty[i] - qy;
            let r2 = ux * ux + uy * uy;
            // r2 = 0 only for the target itself (distinct cracks never share a centre):
            // no contribution.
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

/// Direct Eq. (39) fields at `zt` (sorted index `t`, skipped) from sources `range`.
#[inline]
pub(super) fn p2p(
    zt: C64,
    t: usize,
    range: std::ops::Range<usize>,
    z: &[C64],
    sg: &[C64],
    tg: &[f64],
    f: &mut Fields,
) {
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
