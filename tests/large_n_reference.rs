//! The large-N method at N = 2000 against the dense exact solver's W of the same
//! population, recorded once (the exact solver takes 35 min CPU there, too long for a test):
//! `cargo run --release --example bench -- compare --n 2000` (seed 1, ā = 0.1/√N, f = 0.6,
//! S0 = {−1, 0, −1}, S1 = {0, 1, 0}, λ = 5) gave the large-N W at eps 0.1 and 16 steps a
//! relative error of −2.3e-5 against the exact W; with that run's large-N W
//! (0.1015571444) the exact W is 0.1015571444 / (1 − 2.3e-5) = 0.10155948 (to ±5e-7
//! relative, from the two digits of the recorded error).

use crackdamp::large_n::{LargeOptions, run_large};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};

/// The dense exact solver's steady-cycle W of the population below (module doc).
const W_EXACT_N2000: f64 = 0.10155948;

/// The large-N W at the default options stays within 1e-4 of the exact solver's at
/// N = 2000 (measured 2.1e-5 after the far-field record, 2.3e-5 before; the tolerance
/// is the one the large-N method is specified to at its defaults, ten times its
/// steady-state and far-field tolerances of 1e-5, which set its error floor).
#[test]
fn large_n_matches_recorded_exact_w_at_n2000() {
    let n = 2000;
    let spec = PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    let set = generate(&spec, 1).unwrap().set;
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let r = run_large(&set, &Material::default(), &case, 5.0, &LargeOptions::default());
    assert!(r.cycle.converged, "{:?}", r.cycle.failure);
    let w = r.cycle.w.unwrap();
    let rel = w / W_EXACT_N2000 - 1.0;
    eprintln!("N = 2000: large-N W = {w}, relative to the exact solver {rel:e}");
    assert!(rel.abs() <= 1e-4, "W = {w}, relative error {rel:e}");
}
