//! Shared helpers for integration tests: seeded random systems, and per-area fixtures in
//! submodules (crack sets come from `crackdamp::samples`).
#![allow(dead_code)]

pub mod population;
pub mod shakedown;
pub mod westergaard;

use crackdamp::dense::{Col, Mat};
use rand::{Rng, SeedableRng};

/// Seeded RNG.
pub fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed)
}

/// A random symmetric positive definite stiffness 2N×2N with diagonal `k` and
/// off-diagonal entries uniform in ±`c` (diagonally dominant for small c).
pub fn random_stiffness(n: usize, k: f64, c: f64, r: &mut impl Rng) -> Mat<f64> {
    let mut a = Mat::<f64>::from_fn(2 * n, 2 * n, |_, _| r.random_range(-c..c));
    a = (&a + a.transpose()) * 0.5;
    for i in 0..2 * n {
        a[(i, i)] = k;
    }
    a
}

/// Random loads: mean shear in ±`q0`, mean pressure in [p_lo, p_hi], amplitudes in ±1.
pub fn random_loads(n: usize, q0: f64, p_lo: f64, p_hi: f64, r: &mut impl Rng) -> (Col<f64>, Col<f64>) {
    let f0 = Col::from_fn(2 * n, |i| {
        if i < n {
            r.random_range(-q0..=q0)
        } else {
            r.random_range(p_lo..p_hi)
        }
    });
    let f1 = Col::from_fn(2 * n, |_| r.random_range(-1.0..1.0));
    (f0, f1)
}
