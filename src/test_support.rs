//! Scaffolding shared by the unit tests (compiled for tests only).

use crate::geometry::{Crack, CrackSet, segment_distance};
use crate::loading::Stress;
use crate::material::Material;
use crate::system::{Coupling, FrictionSystem};
use rand::{Rng, SeedableRng};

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

/// `n` random cracks by the rejection sampler of benches/shakedown.rs: uniform centres in
/// the unit square, density 0.025, half-lengths ×(0.5…1.5), no two closer than
/// 0.2 (a + a′). Kept bit-identical to the bench so that tests and timings share sets.
pub(crate) fn rejection_set(n: usize, seed: u64) -> CrackSet {
    let a = (0.025 / n as f64).sqrt();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<Crack> = Vec::with_capacity(n);
    while v.len() < n {
        let c = Crack::new(
            rng.random_range(0.0..1.0),
            rng.random_range(0.0..1.0),
            a * rng.random_range(0.5..1.5),
            rng.random_range(0.0..std::f64::consts::PI),
        );
        if v.iter().all(|o| segment_distance(o, &c) > 0.2 * (o.a + c.a)) {
            v.push(c);
        }
    }
    CrackSet::new(v).unwrap()
}
