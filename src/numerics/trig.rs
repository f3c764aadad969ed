//! A fast `(sin x, cos x)` for the hot loop of the 10⁷-crack uncoupled sum: Cody–Waite
//! argument reduction by π/2 and the FDLIBM minimax kernels, about four times faster than
//! `f64::sin_cos` and within 2 ulp of it.

/// `(sin x, cos x)` within 1 ulp or so of `f64::sin_cos` (tested to 2 ulp), about four
/// times faster: Cody–Waite reduction by π/2 (two-part constant, exact enough for
/// `|x| < 2^20`; larger arguments use `f64::sin_cos`) and the FDLIBM minimax kernels
/// on `[−π/4, π/4]`.
#[inline]
#[allow(clippy::excessive_precision)] // the FDLIBM constants, verbatim
pub fn sin_cos_fast(x: f64) -> (f64, f64) {
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    if x.is_nan() || x.abs() >= 1_048_576.0 {
        return x.sin_cos();
    }
    // Round to nearest (ties to even) with the 1.5·2^52 trick: no libm call, and the
    // quadrant is in the low bits of the shifted sum.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let t = x * INV_PIO2 + SHIFT;
    let quadrant = t.to_bits() & 3;
    let q = t - SHIFT;
    let r = (x - q * PIO2_1) - q * PIO2_1T;
    let z = r * r;
    let sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cr = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + cr);
    // Quadrant 0: (s, c); 1: (c, −s); 2: (−s, −c); 3: (−c, s).
    let swap = quadrant & 1 == 1;
    let (a, b) = if swap { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let sa = if quadrant >= 2 { -a } else { a };
    let sb = if quadrant == 1 || quadrant == 2 { -b } else { b };
    (sa, sb)
}
