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

dispatch! {
    /// The dot products of four columns with `y`, each in the order of [`dot_ref`] with
    /// four partial sums per column (four four-lane vectors, independent chains).
    fn dot4(cols: [&[f64]; 4], y: &[f64]) -> [f64; 4] {
        let len = y.len().min(cols[0].len()).min(cols[1].len()).min(cols[2].len()).min(cols[3].len());
        let y = &y[..len];
        let body = len / 4 * 4;
        let mut acc = [[0.0f64; 4]; 4];
        for (c, col) in cols.iter().enumerate() {
            let col = &col[..len];
            let a = &mut acc[c];
            for (xs, ys) in col[..body].chunks_exact(4).zip(y[..body].chunks_exact(4)) {
                for l in 0..4 {
                    a[l] += xs[l] * ys[l];
                }
            }
        }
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
