//! The two kernels of the equality-set passes, compiled for AVX2 when the CPU has it.
//!
//! The crate is built for the baseline x86-64 target (SSE2), so the compiler's vectorised
//! loops use two lanes. Each kernel here is one generic body compiled twice, for the baseline
//! and with AVX2 enabled (four lanes), and the AVX2 copy runs when the CPU reports the
//! feature. FMA is not enabled and no sum is reassociated by the compiler: every lane does
//! the same rounded multiply and rounded add as the scalar code, in the order the source
//! fixes, so both copies give the same bits on any input (`tests::simd_matches_scalar`).
//! The dot products keep several partial sums (their order is [`dot_ref`]'s, not a
//! sequential sum's): a sequential sum is one chain of dependent additions and ran at a
//! quarter of the axpys' rate.

/// Defines `$name` running `$body`, compiled with AVX2 when the CPU supports it.
macro_rules! dispatch {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),* $(,)?) $(-> $r:ty)? $body:block) => {
        $(#[$m])*
        pub(super) fn $name($($a: $t),*) $(-> $r)? {
            #[inline(always)]
            fn imp($($a: $t),*) $(-> $r)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($a: $t),*) $(-> $r)? {
                    imp($($a),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    return unsafe { avx2($($a),*) };
                }
            }
            imp($($a),*)
        }
    };
}

dispatch! {
    /// `out[i] += a · x[i]` over the common length.
    fn axpy(out: &mut [f64], a: f64, x: &[f64]) {
        for (o, v) in out.iter_mut().zip(x) {
            *o += a * v;
        }
    }
}

dispatch! {
    /// `out[i] += a[0] x[0][i]`, then `+= a[1] x[1][i]`: the bits of two [`axpy`] calls in
    /// that order, with `out` read and written once (each `x` at least as long as `out`).
    fn axpy2(out: &mut [f64], a: [f64; 2], x: [&[f64]; 2]) {
        let n = out.len();
        let (x0, x1) = (&x[0][..n], &x[1][..n]);
        for i in 0..n {
            let mut o = out[i];
            o += a[0] * x0[i];
            o += a[1] * x1[i];
            out[i] = o;
        }
    }
}

dispatch! {
    /// Three [`axpy`] calls in order, `out` read and written once (see [`axpy2`]).
    fn axpy3(out: &mut [f64], a: [f64; 3], x: [&[f64]; 3]) {
        let n = out.len();
        let (x0, x1, x2) = (&x[0][..n], &x[1][..n], &x[2][..n]);
        for i in 0..n {
            let mut o = out[i];
            o += a[0] * x0[i];
            o += a[1] * x1[i];
            o += a[2] * x2[i];
            out[i] = o;
        }
    }
}

dispatch! {
    /// Four [`axpy`] calls in order, `out` read and written once (see [`axpy2`]).
    fn axpy4(out: &mut [f64], a: [f64; 4], x: [&[f64]; 4]) {
        let n = out.len();
        let (x0, x1, x2, x3) = (&x[0][..n], &x[1][..n], &x[2][..n], &x[3][..n]);
        for i in 0..n {
            let mut o = out[i];
            o += a[0] * x0[i];
            o += a[1] * x1[i];
            o += a[2] * x2[i];
            o += a[3] * x3[i];
            out[i] = o;
        }
    }
}

dispatch! {
    /// Eight [`axpy`] calls in order, `out` read and written once (see [`axpy2`]).
    fn axpy8(out: &mut [f64], a: [f64; 8], x: [&[f64]; 8]) {
        let n = out.len();
        let x = x.map(|v| &v[..n]);
        for i in 0..n {
            let mut o = out[i];
            o += a[0] * x[0][i];
            o += a[1] * x[1][i];
            o += a[2] * x[2][i];
            o += a[3] * x[3][i];
            o += a[4] * x[4][i];
            o += a[5] * x[5][i];
            o += a[6] * x[6][i];
            o += a[7] * x[7][i];
            out[i] = o;
        }
    }
}

/// `out += Σ_t a_t x_t` with the bits of one [`axpy`] per term in the order given (each
/// entry gets the same rounded products and sums), eight terms per pass over `out` (a caller
/// that skips zero coefficients filters them out of `terms`). Every `x_t` is at least as
/// long as `out`.
pub(super) fn axpy_terms<'a>(out: &mut [f64], terms: impl IntoIterator<Item = (f64, &'a [f64])>) {
    let mut a = [0.0; 8];
    let mut x: [&[f64]; 8] = [&[]; 8];
    let mut n = 0;
    for (at, xt) in terms {
        a[n] = at;
        x[n] = xt;
        n += 1;
        if n == 8 {
            axpy8(out, a, x);
            n = 0;
        }
    }
    let (mut a, mut x) = (&a[..n], &x[..n]);
    if a.len() >= 4 {
        axpy4(out, [a[0], a[1], a[2], a[3]], [x[0], x[1], x[2], x[3]]);
        (a, x) = (&a[4..], &x[4..]);
    }
    match a.len() {
        1 => axpy(out, a[0], &x[0][..out.len()]),
        2 => axpy2(out, [a[0], a[1]], [x[0], x[1]]),
        3 => axpy3(out, [a[0], a[1], a[2]], [x[0], x[1], x[2]]),
        _ => {}
    }
}

dispatch! {
    /// `x · y` over the common length, in the order of [`dot_ref`]: eight interleaved
    /// partial sums (two four-lane vectors) so that the additions pipeline.
    fn dot(x: &[f64], y: &[f64]) -> f64 {
        let len = x.len().min(y.len());
        let (x, y) = (&x[..len], &y[..len]);
        let mut acc = [0.0f64; 8];
        let body = len / 8 * 8;
        for (xs, ys) in x[..body].chunks_exact(8).zip(y[..body].chunks_exact(8)) {
            for l in 0..8 {
                acc[l] += xs[l] * ys[l];
            }
        }
        let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
        for i in body..len {
            s += x[i] * y[i];
        }
        s
    }
}

/// One group of four columns `cols = A[:, j..j + 4]` of a pass over an m×m matrix for
/// several vectors at once: `out_v += Σ_d b_v[j + d] col_d` for every right-hand side `b_v`
/// (`bs` and `outs` hold them one after the other, each of length m; the bits of one
/// [`axpy4`] per vector) and `left_out_l[j + d] = col_d · y_l` for every row `y_l` (`lefts`,
/// `left_outs` likewise; four lane sums per column, the order of [`dot_ref`] with 4 lanes). Each chunk of four entries of the columns is
/// loaded once for all the vectors instead of once per vector, which is what bounded the
/// pass (load ports, the columns being in L1 after their first read).
pub(super) fn pass4(
    cols: [&[f64]; 4],
    j: usize,
    bs: &[f64],
    outs: &mut [f64],
    lefts: &[f64],
    left_outs: &mut [f64],
) {
    let m = cols[0].len();
    assert!(cols.iter().all(|c| c.len() == m) && j + 4 <= m);
    assert!(bs.len() == outs.len() && lefts.len() == left_outs.len());
    assert!(bs.len().is_multiple_of(m) && lefts.len().is_multiple_of(m));
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above); the lengths are asserted.
        unsafe { pass4_avx2(cols, j, bs, outs, lefts, left_outs) };
        return;
    }
    pass4_body(cols, j, bs, outs, lefts, left_outs);
}

/// The scalar tails of [`pass4`]: rows `body..m` of every `out_v`, and the dot products'
/// lane sums `acc` combined and completed by the rows `body..m`, written to `left_outs`.
fn pass4_tails(
    cols: [&[f64]; 4],
    j: usize,
    (bs, outs): (&[f64], &mut [f64]),
    (lefts, left_outs): (&[f64], &mut [f64]),
    (l0, acc): (usize, &[[[f64; 4]; 4]]),
    do_outs: bool,
) {
    let m = cols[0].len();
    let body = m / 4 * 4;
    if do_outs {
        for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
            let a = &b[j..j + 4];
            for i in body..m {
                let mut o = out[i];
                for d in 0..4 {
                    o += a[d] * cols[d][i];
                }
                out[i] = o;
            }
        }
    }
    for (t, lanes) in acc.iter().enumerate() {
        let y = &lefts[(l0 + t) * m..(l0 + t + 1) * m];
        for d in 0..4 {
            let a = lanes[d];
            let mut s = (a[0] + a[1]) + (a[2] + a[3]);
            for i in body..m {
                s += cols[d][i] * y[i];
            }
            left_outs[(l0 + t) * m + j + d] = s;
        }
    }
}

/// [`pass4`] in plain code: the lefts two at a time (the first group also does the
/// right-hand sides), each entry's operations in the order of [`axpy4`] and [`dot_ref`].
pub(super) fn pass4_body(
    cols: [&[f64]; 4],
    j: usize,
    bs: &[f64],
    outs: &mut [f64],
    lefts: &[f64],
    left_outs: &mut [f64],
) {
    let m = cols[0].len();
    let body = m / 4 * 4;
    let nl = lefts.len() / m;
    for g in 0..nl.div_ceil(2).max(1) {
        let (l0, ln) = (2 * g, nl.saturating_sub(2 * g).min(2));
        let do_outs = g == 0;
        let mut acc = [[[0.0f64; 4]; 4]; 2];
        for i in (0..body).step_by(4) {
            if do_outs {
                for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
                    for lane in 0..4 {
                        let mut o = out[i + lane];
                        for d in 0..4 {
                            o += b[j + d] * cols[d][i + lane];
                        }
                        out[i + lane] = o;
                    }
                }
            }
            for (t, a) in acc.iter_mut().enumerate().take(ln) {
                let y = &lefts[(l0 + t) * m + i..(l0 + t) * m + i + 4];
                for d in 0..4 {
                    for lane in 0..4 {
                        a[d][lane] += cols[d][i + lane] * y[lane];
                    }
                }
            }
        }
        pass4_tails(cols, j, (bs, outs), (lefts, left_outs), (l0, &acc[..ln]), do_outs);
    }
}

/// [`pass4_body`] with AVX2 vectors (a rounded multiply then a rounded add per lane, no
/// FMA), so the bits are those of [`pass4_body`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pass4_avx2(
    cols: [&[f64]; 4],
    j: usize,
    bs: &[f64],
    outs: &mut [f64],
    lefts: &[f64],
    left_outs: &mut [f64],
) {
    use std::arch::x86_64::*;
    let m = cols[0].len();
    let body = m / 4 * 4;
    let (nb, nl) = (bs.len() / m, lefts.len() / m);
    for g in 0..nl.div_ceil(2).max(1) {
        let (l0, ln) = (2 * g, nl.saturating_sub(2 * g).min(2));
        let do_outs = g == 0;
        let mut acc = [[_mm256_setzero_pd(); 4]; 2];
        let mut i = 0;
        while i < body {
            // SAFETY: i + 4 ≤ body ≤ m, the length of every column, of every `out_v`, `b_v`
            // and `y_l` (asserted by `pass4`); j + 4 ≤ m.
            unsafe {
                let c = [
                    _mm256_loadu_pd(cols[0].as_ptr().add(i)),
                    _mm256_loadu_pd(cols[1].as_ptr().add(i)),
                    _mm256_loadu_pd(cols[2].as_ptr().add(i)),
                    _mm256_loadu_pd(cols[3].as_ptr().add(i)),
                ];
                if do_outs {
                    for v in 0..nb {
                        let a = bs.as_ptr().add(v * m + j);
                        let o_ptr = outs.as_mut_ptr().add(v * m + i);
                        let mut o = _mm256_loadu_pd(o_ptr);
                        for (d, cd) in c.iter().enumerate() {
                            o = _mm256_add_pd(o, _mm256_mul_pd(_mm256_set1_pd(*a.add(d)), *cd));
                        }
                        _mm256_storeu_pd(o_ptr, o);
                    }
                }
                for (t, a) in acc.iter_mut().enumerate().take(ln) {
                    let y = _mm256_loadu_pd(lefts.as_ptr().add((l0 + t) * m + i));
                    for d in 0..4 {
                        a[d] = _mm256_add_pd(a[d], _mm256_mul_pd(c[d], y));
                    }
                }
            }
            i += 4;
        }
        let mut lanes = [[[0.0f64; 4]; 4]; 2];
        for t in 0..ln {
            for d in 0..4 {
                // SAFETY: `lanes[t][d]` has room for the four lanes.
                unsafe { _mm256_storeu_pd(lanes[t][d].as_mut_ptr(), acc[t][d]) };
            }
        }
        pass4_tails(
            cols,
            j,
            (bs, outs),
            (lefts, left_outs),
            (l0, &lanes[..ln]),
            do_outs,
        );
    }
}

/// The summation order of [`dot`] and [`pass4`]'s dot products, written out as plain scalar code: partial
/// sums `acc_l = Σ_i x[l + lanes·i] y[l + lanes·i]` over the whole blocks of `lanes`, combined
/// pairwise as [`dot`] (8 lanes) or [`pass4`] (4 lanes) does, then the tail in order.
#[cfg(test)]
pub(super) fn dot_ref(x: &[f64], y: &[f64], lanes: usize) -> f64 {
    let len = x.len().min(y.len());
    let body = len / lanes * lanes;
    let mut acc = vec![0.0f64; lanes];
    for i in 0..body {
        acc[i % lanes] += x[i] * y[i];
    }
    let mut s = if lanes == 8 {
        ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
    } else {
        (acc[0] + acc[1]) + (acc[2] + acc[3])
    };
    for i in body..len {
        s += x[i] * y[i];
    }
    s
}
