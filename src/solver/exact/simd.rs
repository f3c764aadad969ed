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

/// `out += Σ_t a_t x_t` with the bits of one [`axpy`] per term in the order given (each
/// entry gets the same rounded products and sums), four terms per pass over `out` (a caller
/// that skips zero coefficients filters them out of `terms`). Every `x_t` is at least as
/// long as `out`.
pub(super) fn axpy_terms<'a>(out: &mut [f64], terms: impl IntoIterator<Item = (f64, &'a [f64])>) {
    let mut a = [0.0; 4];
    let mut x: [&[f64]; 4] = [&[]; 4];
    let mut n = 0;
    for (at, xt) in terms {
        a[n] = at;
        x[n] = xt;
        n += 1;
        if n == 4 {
            axpy4(out, a, x);
            n = 0;
        }
    }
    match n {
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

/// The dot products of four columns with `y`, each in the order of [`dot_ref`] with four
/// partial sums per column (one four-lane vector per column, four independent chains).
pub(super) fn dot4(cols: [&[f64]; 4], y: &[f64]) -> [f64; 4] {
    let len = y
        .len()
        .min(cols[0].len())
        .min(cols[1].len())
        .min(cols[2].len())
        .min(cols[3].len());
    let (y, body) = (&y[..len], len / 4 * 4);
    let cols = cols.map(|c| &c[..len]);
    #[cfg(target_arch = "x86_64")]
    let acc = if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { dot4_body_avx2(cols, &y[..body]) }
    } else {
        dot4_body(cols, &y[..body])
    };
    #[cfg(not(target_arch = "x86_64"))]
    let acc = dot4_body(cols, &y[..body]);
    let mut out = [0.0; 4];
    for (c, col) in cols.iter().enumerate() {
        let a = acc[c];
        let mut s = (a[0] + a[1]) + (a[2] + a[3]);
        for i in body..len {
            s += col[i] * y[i];
        }
        out[c] = s;
    }
    out
}

/// The lane sums of [`dot4`] over `y` (a multiple of 4 long), plain code.
fn dot4_body(cols: [&[f64]; 4], y: &[f64]) -> [[f64; 4]; 4] {
    let mut acc = [[0.0f64; 4]; 4];
    for (i, ys) in y.chunks_exact(4).enumerate() {
        for (c, col) in cols.iter().enumerate() {
            for l in 0..4 {
                acc[c][l] += col[4 * i + l] * ys[l];
            }
        }
    }
    acc
}

/// [`dot4_body`] with AVX2 vectors: per column one vector of the four lane sums, each step a
/// rounded multiply then a rounded add per lane (no FMA), so the bits are those of
/// [`dot4_body`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn dot4_body_avx2(cols: [&[f64]; 4], y: &[f64]) -> [[f64; 4]; 4] {
    use std::arch::x86_64::*;
    let n = y.len();
    assert!(cols.iter().all(|c| c.len() >= n) && n.is_multiple_of(4));
    let mut acc = [_mm256_setzero_pd(); 4];
    let mut i = 0;
    while i < n {
        // SAFETY: i + 4 ≤ n ≤ the length of `y` and of every column (asserted above).
        unsafe {
            let yv = _mm256_loadu_pd(y.as_ptr().add(i));
            for c in 0..4 {
                let xv = _mm256_loadu_pd(cols[c].as_ptr().add(i));
                acc[c] = _mm256_add_pd(acc[c], _mm256_mul_pd(xv, yv));
            }
        }
        i += 4;
    }
    let mut out = [[0.0f64; 4]; 4];
    for c in 0..4 {
        // SAFETY: `out[c]` has room for the four lanes.
        unsafe { _mm256_storeu_pd(out[c].as_mut_ptr(), acc[c]) };
    }
    out
}

/// The summation order of [`dot`] and [`dot4`], written out as plain scalar code: partial
/// sums `acc_l = Σ_i x[l + lanes·i] y[l + lanes·i]` over the whole blocks of `lanes`, combined
/// pairwise as [`dot`] (8 lanes) or [`dot4`] (4 lanes) does, then the tail in order.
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
