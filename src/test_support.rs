//! Scaffolding shared by the unit tests (compiled for tests only).

use crate::geometry::CrackSet;
use crate::loading::Stress;
use crate::material::Material;
use crate::system::{Coupling, FrictionSystem};

/// The coupled system of `set` under the standard load case of the tests and benches:
/// f = 0.6, S0 = {−1, 0, −1} (hydrostatic compression), amplitude `s1`, p0 = 1, default
/// material.
pub(crate) fn standard_system(set: &CrackSet, s1: &Stress) -> FrictionSystem {
    FrictionSystem::from_load_case(
        set,
        &Material::default(),
        &crate::loading::LoadCase {
            friction: 0.6,
            s0: Stress::new(-1.0, 0.0, -1.0),
            s1: *s1,
            p0: 1.0,
        },
        Coupling::Full,
    )
    .unwrap()
}

/// `n` random cracks of [`crate::samples::rejection_set`] at the bench's density
/// ([`crate::samples::bench_mean_a`]), so that tests and timings share sets.
pub(crate) fn rejection_set(n: usize, seed: u64) -> CrackSet {
    crate::samples::rejection_set(n, crate::samples::bench_mean_a(n), seed)
}

/// The standard system (amplitude S1 = {0, 1, 0}) of a generated population of `n` cracks
/// at I ≈ 0.3 (`mean_a = 0.1/√n` in the unit square), the shakedown tests' sets.
pub(crate) fn population_system(n: usize, seed: u64) -> FrictionSystem {
    let spec = crate::population::PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    let set = crate::population::generate(&spec, seed).unwrap().set;
    standard_system(&set, &Stress::new(0.0, 1.0, 0.0))
}
