//! The two kernels of the equality-set passes, compiled for AVX2 when the CPU has it.
//!
//! The crate is built for the baseline x86-64 target (SSE2), so the compiler's vectorised
//! loops use two lanes. Each kernel here is one generic body compiled twice, for the baseline
//! and with AVX2 enabled (four lanes), and the AVX2 copy runs when the CPU reports the
//! feature. FMA is not enabled: every lane does the same rounded multiply and rounded add
//! as the scalar loop, in the same order, so both copies give the same bits on any input
//! (`tests::simd_matches_scalar`).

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
    /// The dot products of four columns with `y`, each summed sequentially from `Sum`'s
    /// starting value (the bits of `col.iter().zip(y).map(|(x, y)| x * y).sum()`), as four
    /// independent chains, which hides the latency of the additions.
    fn dot4(cols: [&[f64]; 4], y: &[f64]) -> [f64; 4] {
        let start: f64 = std::iter::empty::<f64>().sum();
        let mut acc = [start; 4];
        let len = y.len().min(cols[0].len()).min(cols[1].len()).min(cols[2].len()).min(cols[3].len());
        let (c0, c1, c2, c3) = (&cols[0][..len], &cols[1][..len], &cols[2][..len], &cols[3][..len]);
        for (i, yi) in y[..len].iter().enumerate() {
            acc[0] += c0[i] * yi;
            acc[1] += c1[i] * yi;
            acc[2] += c2[i] * yi;
            acc[3] += c3[i] * yi;
        }
        acc
    }
}
