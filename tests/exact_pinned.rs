//! The exact event solver's results on fixed crack sets, pinned: event counts, cycles, β
//! and W of steady cycles at λ = 1, 3 and 5 (cracks slip; cracks open and close every
//! cycle). The values were recorded with the solver before its inner loops were made
//! allocation-free and its products blocked; any later change of the solver's arithmetic
//! must reproduce them.
//!
//! Tolerances: event counts, cycle counts and β are integers and must be equal. W is a sum
//! of `events` piece dissipations, each a product of rates from the explicit inverse of
//! the equality set; a change of summation order in a kernel (blocked products, vectorised
//! dot products) moves each rate by a few ulps of the rate scale, and W by at most
//! `events · ε` relative in the worst case (1e-12 for the 10⁴ events here would be
//! 2e-12). Measured differences between the two arithmetic orders were below 1e-14, so
//! 1e-12 relative leaves a margin of 100 while catching any change of the event sequence
//! (one event more or less moves W by ≥ 1e-6 relative on these sets).

use crackdamp::geometry::CrackSet;
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::samples::{rejection_set, standard_load};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};

/// What is pinned for one run.
struct Pin {
    cycles: usize,
    events: usize,
    beta: f64,
    w: f64,
}

fn population(n: usize, mean_a: f64, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a,
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

fn run(set: &CrackSet, lambda: f64) -> Pin {
    let sys =
        FrictionSystem::from_load_case(set, &Material::default(), &standard_load(), Coupling::Full).unwrap();
    let prog = LoadProgram::proportional(&sys, lambda);
    let res = run_cycles(&sys, &prog, None, &CycleOptions::default(), &mut NoTrace);
    assert!(res.converged, "{:?}", res.failure);
    assert_eq!(res.unverified_events, 0);
    let pin = Pin {
        cycles: res.cycles,
        events: res.events,
        beta: res.beta,
        w: res.w.expect("steady W"),
    };
    eprintln!(
        "cycles {} events {} beta {} w {:e}",
        pin.cycles, pin.events, pin.beta, pin.w
    );
    pin
}

fn assert_pinned(got: Pin, want: Pin) {
    assert_eq!(got.events, want.events, "events");
    assert_eq!(got.cycles, want.cycles, "cycles");
    assert_eq!(
        got.beta.to_bits(),
        want.beta.to_bits(),
        "beta {} vs {}",
        got.beta,
        want.beta
    );
    let rel = (got.w - want.w).abs() / want.w.abs();
    assert!(rel <= 1e-12, "W {:e} vs {:e}: rel {rel:e}", got.w, want.w);
}

#[test]
fn n10_slip_lambda1() {
    let got = run(&rejection_set(10, 0.1, 1), 1.0);
    assert_pinned(
        got,
        Pin {
            cycles: 5,
            events: 84,
            beta: 0.6,
            w: 6.337383398504672e-2,
        },
    );
}

#[test]
fn n10_slip_lambda3() {
    let got = run(&rejection_set(10, 0.1, 1), 3.0);
    assert_pinned(
        got,
        Pin {
            cycles: 4,
            events: 127,
            beta: 1.0,
            w: 3.6762997385969576e-1,
        },
    );
}

#[test]
fn n100_open_close_lambda5() {
    let got = run(&rejection_set(100, 0.01, 1), 5.0);
    assert_pinned(
        got,
        Pin {
            cycles: 4,
            events: 1288,
            beta: 1.0,
            w: 8.501533387065158e-2,
        },
    );
}

#[test]
fn n100_population_lambda5() {
    let got = run(&population(100, 0.05, 1), 5.0);
    assert_pinned(
        got,
        Pin {
            cycles: 5,
            events: 1612,
            beta: 1.0,
            w: 2.543020381154669e0,
        },
    );
}

#[test]
fn n200_population_lambda5() {
    let got = run(&population(200, 0.035, 2), 5.0);
    assert_pinned(
        got,
        Pin {
            cycles: 6,
            events: 3908,
            beta: 1.0,
            w: 2.199856824304356e0,
        },
    );
}
