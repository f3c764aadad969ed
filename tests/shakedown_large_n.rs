//! The large-N λ2 (sparse operator, working-set LP, certified bracket) against the dense
//! model's vertex-exact λ2 (dense simplex on the same crack set) at N = 1000, the size at
//! which both are affordable in a test. Loading of Section 5.1: S0 = {−1, 0, −1},
//! S1 = {0, 1, 0}, p0 = 1, f = 0.6; population with I ≈ 0.3 (ā = 0.1/√N, unit square).

use crackdamp::geometry::CrackSet;
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_large_n};
use crackdamp::shakedown::{LpMethod, ShakedownStatus, lambda2_bound};
use crackdamp::system::{Coupling, FrictionSystem};

mod common;
use common::shakedown::{dilute_population as population, standard_case as case};

/// At N = 1000 the certified bracket of the large-N λ2 (stopped at `gap = 1e-4`) contains
/// the dense simplex's λ2 up to the sparse model's own error, and the reported λ2 (the
/// bracket's lower end) is within the gap plus that error of it.
///
/// Tolerance: the bracket bounds λ2 of the *sparse model* (exact near pairs, Eq. 39 for the
/// rest, eps = 0.1), which differs from the dense model's λ2 by the operator error: measured
/// 4.5e-6 relative at N = 1000 run to convergence (docs/performance.md), 3.7e-6 at N = 120
/// (tests/scale.rs). `MODEL` = 2e-5 allows four times that; a wrong bracket (a slip that is
/// not admissible, a dual that is not stationary) is off by the far-field lag, 1e-3 and more.
#[test]
fn large_n_bracket_contains_the_dense_lambda2_at_n1000() {
    const MODEL: f64 = 2e-5;
    let set = population(1000, 1);
    let mat = Material::default();
    let sys = FrictionSystem::from_load_case(&set, &mat, &case(), Coupling::Full).unwrap();
    let dense = lambda2_bound(&sys, LpMethod::Simplex);
    assert_eq!(dense.status, ShakedownStatus::Ok);
    let dense = dense.lambda2.unwrap();
    let gap = 1e-4;
    let opts = Lambda2Options {
        gap,
        ..Default::default()
    };
    let r = lambda2_large_n(&set, &mat, &case(), &opts).unwrap();
    let (lo, up) = (r.lambda_certified.unwrap(), r.lambda_upper.unwrap());
    eprintln!(
        "N = 1000: {:?} after {} LPs ({} interior-point iterations, {:.1} s), [{lo}, {up}] ({:.1e}), dense {dense}",
        r.status,
        r.lambda_history.len(),
        r.lp_iterations,
        r.total_seconds,
        (up - lo) / up
    );
    assert_eq!(r.status, Lambda2Status::Bracketed);
    assert_eq!(r.bound_status(), ShakedownStatus::Ok);
    assert!(up - lo <= gap * up, "[{lo}, {up}]");
    assert!(lo <= dense * (1.0 + MODEL), "lower {lo} above dense {dense}");
    assert!(up >= dense * (1.0 - MODEL), "upper {up} below dense {dense}");
    let l2 = r.lambda2.unwrap();
    assert_eq!(l2, lo);
    assert!((l2 / dense - 1.0).abs() <= gap + MODEL, "{l2} vs {dense}");
    assert!(r.dual_residual.unwrap() <= 1e-12);
    assert_eq!(r.v.len(), 1000);
}

/// The very dilute set of the next two tests (N = 200, I ≈ 5e-5, seed 4), its material and
/// the dense simplex's λ2.
fn very_dilute_set() -> (CrackSet, Material, f64) {
    let spec = PopulationSpec {
        n: 200,
        mean_a: 0.0005,
        ..Default::default()
    };
    let set = generate(&spec, 4).unwrap().set;
    let mat = Material::default();
    let sys = FrictionSystem::from_load_case(&set, &mat, &case(), Coupling::Full).unwrap();
    let dense = lambda2_bound(&sys, LpMethod::Simplex).lambda2.unwrap();
    (set, mat, dense)
}

/// A dilute population (I ≈ 5e-5): the far field of the first LP's slips is so small that
/// its certificates, evaluated while the second LP is solved, already close the bracket.
/// The run then stops on the first LP (the second is solved but not used: one λ in the
/// history) with a bracket that contains the dense simplex's λ2. Tolerance as above: the
/// sparse model differs from the dense one by its operator error, far below the 2e-5
/// allowed (the far field itself is of relative size I here).
#[test]
fn first_lp_certificates_close_the_bracket_while_the_second_lp_runs() {
    const MODEL: f64 = 2e-5;
    let (set, mat, dense) = very_dilute_set();
    let gap = 1e-4;
    let opts = Lambda2Options {
        gap,
        ..Default::default()
    };
    let r = lambda2_large_n(&set, &mat, &case(), &opts).unwrap();
    let (lo, up) = (r.lambda_certified.unwrap(), r.lambda_upper.unwrap());
    assert_eq!(r.status, Lambda2Status::Bracketed);
    assert_eq!(r.lambda_history.len(), 1, "{:?}", r.lambda_history);
    assert_eq!(r.bracket_history, vec![[Some(lo), Some(up)]]);
    assert!(up - lo <= gap * up, "[{lo}, {up}]");
    assert!(
        lo <= dense * (1.0 + MODEL) && up >= dense * (1.0 - MODEL),
        "[{lo}, {up}] vs {dense}"
    );
    assert_eq!(r.lambda2, Some(lo));
    assert_eq!(r.v.len(), 200);
}

/// With one LP allowed, the first LP's certificates (deferred to run beside a next LP
/// that never comes) are evaluated after the loop: the bracket history then shows them,
/// and a bracket they close is reported as bracketed, not as out of iterations (a false
/// solver failure). Same dilute set and tolerance as above.
#[test]
fn certificates_of_the_last_lp_enter_the_history_and_the_status() {
    const MODEL: f64 = 2e-5;
    let (set, mat, dense) = very_dilute_set();
    let opts = Lambda2Options {
        gap: 1e-4,
        max_iter: 1,
        ..Default::default()
    };
    let r = lambda2_large_n(&set, &mat, &case(), &opts).unwrap();
    let (lo, up) = (r.lambda_certified.unwrap(), r.lambda_upper.unwrap());
    assert_eq!(r.bracket_history, vec![[Some(lo), Some(up)]]);
    assert!(up - lo <= 1e-4 * up, "[{lo}, {up}]");
    assert_eq!(r.status, Lambda2Status::Bracketed);
    assert_eq!(r.bound_status(), ShakedownStatus::Ok);
    assert_eq!(r.lambda2, Some(lo));
    assert!(lo <= dense * (1.0 + MODEL) && up >= dense * (1.0 - MODEL));
}
