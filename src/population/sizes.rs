//! Samplers of the semi-length laws ([`super::SizeLaw`]), each with mean `ā` exactly:
//! inverse CDFs, or `rand_distr`'s portable `StandardNormal`. O(1) per draw.

use super::SizeLaw;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// `(R^s − 1)/s` for `R = e^L`, continuous at `s = 0` (value `L`); no cancellation.
fn expm1_ratio(s: f64, l: f64) -> f64 {
    if s.abs() < 1e-12 { l } else { (s * l).exp_m1() / s }
}

/// Bounds `(a_lo, a_hi)` of the power law `p(a) ∝ a^(−α)` on `[a_lo, ratio · a_lo]` whose
/// mean is `mean_a`. With `t = ln(a/a_lo) ∈ [0, L]`, `L = ln ratio`:
/// `mean/a_lo = ∫ e^{(2−α)t} dt / ∫ e^{(1−α)t} dt = f(2−α)/f(1−α)`, `f(s) = (e^{sL} − 1)/s`
/// (`f(0) = L`, which covers α = 1 and α = 2).
pub fn power_law_bounds(mean_a: f64, alpha: f64, ratio: f64) -> (f64, f64) {
    let l = ratio.ln();
    let lo = mean_a * expm1_ratio(1.0 - alpha, l) / expm1_ratio(2.0 - alpha, l);
    (lo, lo * ratio)
}

/// Precomputed sampler of a [`SizeLaw`] with mean `ā`.
pub(super) enum Sizes {
    Fixed(f64),
    Uniform { lo: f64, width: f64 },
    LogNormal { mu: f64, sigma: f64 },
    PowerLaw { lo: f64, s: f64, l: f64, em1: f64 },
}

impl Sizes {
    pub(super) fn new(law: SizeLaw, mean: f64) -> Self {
        match law {
            SizeLaw::Fixed => Sizes::Fixed(mean),
            SizeLaw::Uniform { spread } => Sizes::Uniform {
                lo: mean * (1.0 - spread),
                width: 2.0 * mean * spread,
            },
            SizeLaw::LogNormal { cv } => {
                let s2 = cv.mul_add(cv, 1.0).ln();
                Sizes::LogNormal {
                    mu: mean.ln() - 0.5 * s2,
                    sigma: s2.sqrt(),
                }
            }
            SizeLaw::PowerLaw { alpha, ratio } => {
                let (lo, _) = power_law_bounds(mean, alpha, ratio);
                let (s, l) = (1.0 - alpha, ratio.ln());
                Sizes::PowerLaw {
                    lo,
                    s,
                    l,
                    em1: (s * l).exp_m1(),
                }
            }
        }
    }

    pub(super) fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match *self {
            Sizes::Fixed(a) => a,
            Sizes::Uniform { lo, width } => lo + width * rng.random::<f64>(),
            Sizes::LogNormal { mu, sigma } => {
                let z: f64 = rng.sample(StandardNormal);
                sigma.mul_add(z, mu).exp()
            }
            Sizes::PowerLaw { lo, s, l, em1 } => {
                // Inverse CDF in t = ln(a/lo): F(t) = (e^{st} − 1)/(e^{sL} − 1), s = 1 − α.
                let u = rng.random::<f64>();
                let t = if s.abs() < 1e-12 {
                    u * l
                } else {
                    (u * em1).ln_1p() / s
                };
                lo * t.clamp(0.0, l).exp()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_law_bounds_limits() {
        // α = 0 is uniform on [lo, R lo]: mean = lo (1 + R)/2.
        let (lo, hi) = power_law_bounds(1.0, 0.0, 3.0);
        assert!((lo - 0.5).abs() < 1e-15 && (hi - 1.5).abs() < 1e-15, "{lo} {hi}");
        // α = 1 (log-uniform): mean = lo (R − 1)/ln R; α = 2: mean = lo R ln R/(R − 1).
        let r: f64 = 10.0;
        let (lo, _) = power_law_bounds(1.0, 1.0, r);
        assert!((lo * (r - 1.0) / r.ln() - 1.0).abs() < 1e-14);
        let (lo, _) = power_law_bounds(1.0, 2.0, r);
        assert!((lo * r * r.ln() / (r - 1.0) - 1.0).abs() < 1e-14);
        // Continuity across α = 1 and α = 2 (the special-cased exponents).
        for a0 in [1.0, 2.0] {
            let (l0, _) = power_law_bounds(1.0, a0, r);
            let (l1, _) = power_law_bounds(1.0, a0 + 1e-9, r);
            assert!((l0 - l1).abs() < 1e-8, "{a0}: {l0} {l1}");
        }
    }
}
