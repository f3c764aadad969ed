//! The higher-order model's rate problems at partial slip: a crack's nodes reaching the
//! slip cone nearly together while a node of a neighbour sits at the apex give blocks of
//! 12–22 slip-boundary nodes plus one apex node, too many for the enumeration of all node
//! modes. These runs used to end unverified (exit 3) although each such block has exactly
//! one solution (a full enumeration of all its `2^b · 4` modes finds one, checked once
//! while diagnosing: docs/performance.md, "Higher-order model: correctness and mode economy"). The apex-mode enumeration with a P-matrix
//! Schur complement (`solver::exact::unique`) proves them.
//!
//! Sets: `examples/model_error.sh`'s I = 0.6 population of seed 20 (seed 7 at λ = 5 is the same case, slower)
//! (`crackdamp generate --n 10 --mean-a 0.1 --seed S --target-i 0.6`), f = 0.6,
//! S0 = −(1, 0, 1), S1 = (0, 1, 0), `--modes auto`.

use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::Coupling;
use std::path::Path;

fn set(name: &str) -> CrackSet {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/galerkin")
        .join(name);
    CrackSet::read_csv(&p).unwrap()
}

/// Seed 20 at λ = 1.5 and 5 (4 and 5 unverified rate problems before): converged with
/// every rate problem proven unique.
#[test]
fn partial_slip_blocks_are_proven_unique() {
    let mat = Material::default();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let gs = GalerkinSystem::from_load_case(
        &set("set-I0.6-s20.txt"),
        &mat,
        &case,
        &GalerkinOptions::default(),
        Coupling::Full,
    )
    .unwrap();
    for lambda in [1.5, 5.0] {
        let program = LoadProgram::proportional(&gs.system, lambda);
        let r = run_cycles(&gs.system, &program, None, &CycleOptions::default(), &mut NoTrace);
        assert!(r.converged, "λ = {lambda}: {:?}", r.status);
        assert_eq!(r.unverified_events, 0, "λ = {lambda}: {:?}", r.unverified);
    }
}
