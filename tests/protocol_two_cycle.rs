//! The protocol's two-cycle repeat (`solver::cycle` module doc): with a steady-state
//! tolerance below the exact solver's resolution (`gap_tol` = 1e-10 Fs/k), a steady cycle
//! can end alternately in two states closer than that resolution, and the plain repeat
//! test never passes. Set: realisation 2 of the `reproduce fig6` preset (N = 100,
//! ā = 0.01, I = 0.38; `generate --n 100 --mean-a 0.01 --seed 20110103 --size-spread 0.5
//! --gap 0.025`, centres scaled by 0.49210502865499267), the higher-order model at
//! `mode_tol = 1e-2` (269 nodes), f = 0.6, S0 = −(1, 0, 1), S1 = (0, 1, 0), λ = 1.25:
//! with `tol = 1e-12` the end states alternate 2.1e-12 Fs/k apart for 2000 cycles.

use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem, ModeChoice};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::Coupling;
use std::path::Path;

#[test]
fn a_two_state_alternation_below_the_resolution_is_a_steady_cycle() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/galerkin/fig6-r2-I0.38.csv");
    let set = CrackSet::read_csv(&p).unwrap();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let opts = GalerkinOptions {
        modes: ModeChoice::Auto { tol: 1e-2 },
        ..Default::default()
    };
    let gs =
        GalerkinSystem::from_load_case(&set, &Material::default(), &case, &opts, Coupling::Full).unwrap();
    assert_eq!(gs.n_nodes(), 269);
    let program = LoadProgram::proportional(&gs.system, 1.25);
    let run = |tol: f64, max_cycles: usize| {
        let o = CycleOptions {
            tol,
            max_cycles,
            ..Default::default()
        };
        run_cycles(&gs.system, &program, None, &o, &mut NoTrace)
    };
    let tight = run(1e-12, 40);
    assert!(
        tight.converged,
        "{:?} after {} cycles",
        tight.status, tight.cycles
    );
    assert_eq!(tight.unverified_events, 0);
    // The default tolerance (1e-9, above the resolution: the plain repeat test) converges
    // too; both W are the same steady cycle's, equal to the round-off of a 269-node
    // cycle's sum (measured 3e-13 relative; 1e-10 leaves room, far below any physical
    // difference).
    let default = run(1e-9, 40);
    assert!(default.converged);
    let (a, b) = (tight.w.unwrap(), default.w.unwrap());
    assert!((a - b).abs() <= 1e-10 * b.abs(), "{a} vs {b}");
    assert!(
        tight.cycles > default.cycles,
        "{} vs {}",
        tight.cycles,
        default.cycles
    );
}
