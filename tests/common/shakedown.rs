//! Shakedown test fixtures: the standard load case on crack sets, systems built from
//! blocks, LP options, and Appendix A, Eq. (44) written out independently.

use crackdamp::dense::Mat;
use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};

pub const S0: Stress = Stress::new(-1.0, 0.0, -1.0);

pub const S1: Stress = Stress::new(0.0, 1.0, 0.0);

/// The load case of Section 5.1 the large-N bounds are tested on: f = 0.6, S0, S1, p0 = 1.
pub fn standard_case() -> crackdamp::loading::LoadCase {
    crackdamp::loading::LoadCase::new(0.6, S0, S1)
}

/// A generated population of `n` cracks at I ≈ 0.3 (ā = 0.1/√n in the unit square).
pub fn dilute_population(n: usize, seed: u64) -> CrackSet {
    let spec = crackdamp::population::PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    crackdamp::population::generate(&spec, seed).unwrap().set
}

/// Seeded rejection sampling of non-overlapping cracks in the unit square.
pub fn random_cracks(n: usize, a_mean: f64, seed: u64) -> CrackSet {
    crackdamp::samples::rejection_set(n, a_mean, seed)
}

pub fn crack_system(set: &CrackSet, f: f64, coupling: Coupling) -> FrictionSystem {
    FrictionSystem::from_load_case(
        set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(f, S0, S1),
        coupling,
    )
    .unwrap()
}

pub fn lambda_u(sys: &FrictionSystem) -> f64 {
    lambda_uncoupled(sys).lambda.unwrap()
}

/// A system from blocks `A`, `D`, `C` (so `B = Dᵀ`).
pub fn system(
    a: &Mat<f64>,
    d: &Mat<f64>,
    c: &Mat<f64>,
    f: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
) -> FrictionSystem {
    FrictionSystem::new(
        blocks(a, d, c),
        f,
        crackdamp::dense::col(&f0),
        crackdamp::dense::col(&f1),
    )
    .unwrap()
}

/// The stiffness `[[A, Dᵀ], [D, C]]`.
pub fn blocks(a: &Mat<f64>, d: &Mat<f64>, c: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (false, true) => d[(i - n, j)],
        (true, false) => d[(j - n, i)],
        (false, false) => c[(i - n, j - n)],
    })
}

pub fn opts(method: LpMethod) -> ShakedownOptions {
    ShakedownOptions {
        method,
        ..Default::default()
    }
}

/// Appendix A, Eq. (44) with the errata's extension, for amplitude `(Q1, P1)`.
pub fn w_eq44(p0: f64, q1: f64, p1: f64, f: f64, k: f64) -> f64 {
    let (q, p) = (q1.abs(), p1.abs());
    if p0 + p <= 0.0 {
        0.0
    } else if p < p0 {
        if q <= f * p0 {
            0.0
        } else {
            4.0 * f * q * (q - f * p0) * (p0 * q - f * p * p) / (k * (q * q - f * f * p * p))
        }
    } else if q <= f * p {
        0.0
    } else {
        f * q * (q - f * p) * (p0 + p).powi(2) / (k * p * (q + f * p))
    }
}
