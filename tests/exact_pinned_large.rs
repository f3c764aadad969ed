//! The exact event solver on a set large enough (N = 400, up to m = 800 equalities) that
//! the scheduled rebuilds, the rates carried by corrections and the deferred downdates all
//! act, pinned to the values of the solver before those changes (which solved the rates
//! afresh at every event and rebuilt every 400 updates): `crackdamp generate --n 400
//! --mean-a 0.025 --seed 1`, `cycle --friction 0.6 --s0=-1,0,-1 --s1 0,1,0 --lambda 5
//! --method exact`.
//!
//! Tolerances: events, cycles and β must be equal. W is a sum of 7707 piece dissipations;
//! the two arithmetic orders were measured to differ by 5.5e-15 relative in W (and ≤ 1.3e-14
//! in any per-crack value), so 1e-12 leaves a margin of 100 while one event more or less
//! moves W by ≥ 1e-6 relative.

use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::samples::standard_load;
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};

#[test]
fn n400_population_lambda5() {
    let spec = PopulationSpec {
        n: 400,
        mean_a: 0.025,
        ..Default::default()
    };
    let set = generate(&spec, 1).unwrap().set;
    let sys =
        FrictionSystem::from_load_case(&set, &Material::default(), &standard_load(), Coupling::Full).unwrap();
    let prog = LoadProgram::proportional(&sys, 5.0);
    let res = run_cycles(&sys, &prog, None, &CycleOptions::default(), &mut NoTrace);
    assert!(res.converged, "{:?}", res.failure);
    assert_eq!(res.unverified_events, 0);
    assert_eq!(res.events, 7707, "events");
    assert_eq!(res.cycles, 6, "cycles");
    assert_eq!(res.beta, 1.0, "beta");
    let (w, want) = (res.w.expect("steady W"), 2.2578304240314386);
    let rel = (w - want).abs() / want;
    assert!(rel <= 1e-12, "W {w:e} vs {want:e}: rel {rel:e}");
}
