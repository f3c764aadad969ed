//! Shakedown bounds are the user's units' business only: λ1, λ2, λ_u, their statuses and
//! critical nodes, and the large-N λ2 with its certified bracket, do not change when μ, p0
//! and the lengths are scaled independently from 1e-9 to 1e12 or given in SI.

mod common;

use common::shakedown::*;
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};

/// The cracks of `set` with every length (positions and half-lengths) times `len`.
fn scaled_set(set: &CrackSet, len: f64) -> CrackSet {
    CrackSet::new(
        set.cracks()
            .iter()
            .map(|c| Crack::new(c.x * len, c.y * len, c.a * len, c.phi))
            .collect(),
    )
    .unwrap()
}

/// (μ, p0, length) factors of the unit tests: each scaled independently from 1e-9 to
/// 1e12, plus SI inputs (μ = 30 GPa, p0 = 100 MPa, lengths in metres for cracks given in
/// millimetres).
const UNIT_SCALINGS: [(f64, f64, f64); 7] = [
    (1e-9, 1e12, 1e-9),
    (1e12, 1e-9, 1e12),
    (1e12, 1e12, 1e12),
    (1e-9, 1e-9, 1e-9),
    (1e12, 1.0, 1e-9),
    (7.3e-4, 2.9e5, 1.7e3),
    (3e10, 1e8, 1e-3),
];

/// `a` and `b` equal to `rel` relative (both zero counts as equal).
fn same(a: Option<f64>, b: Option<f64>, rel: f64) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= rel * x.abs().max(y.abs()),
        (None, None) => true,
        _ => false,
    }
}

/// Units: λ1, λ2, λ_u (dimensionless), their statuses, nodes and critical nodes do not
/// depend on the units of μ, p0 and the lengths. Every tolerance of the LPs is relative
/// to the problem's own scales (slip by F/k, forces by F), so the scaled problems differ
/// only by the rounding of their inputs: 1e-9 relative on λ is far above that (the
/// vertex is exact to ~1e-14) and far below any physical difference. The load cases
/// include a separation-limited one whose λ1 is exactly 0 (old main printed round-off
/// such as 4.4e-33 there, and a value of that size is not invariant).
#[test]
fn dense_bounds_are_invariant_under_units() {
    let cases = [
        (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
        (Stress::new(0.0, 0.0, -1.0), Stress::new(1.0, 0.0, 1.0)),
        (Stress::new(-1.0, 0.6, -1.0), Stress::new(1.0, 0.0, 0.0)),
    ];
    for seed in [21u64, 22] {
        let base = random_cracks(12, 0.08, seed);
        for (s0, s1) in cases {
            let case = crackdamp::loading::LoadCase::new(0.6, s0, s1);
            let at = |mu: f64, p0: f64, len: f64| {
                let set = scaled_set(&base, len);
                let mat = Material::new(mu, 0.25, crackdamp::material::Plane::Strain).unwrap();
                let sys =
                    FrictionSystem::from_load_case(&set, &mat, &case.with_p0(p0), Coupling::Full).unwrap();
                shakedown_bounds(&sys, &ShakedownOptions::default())
            };
            let r = at(1.0, 1.0, 1.0);
            for (mu, p0, len) in UNIT_SCALINGS {
                let b = at(mu, p0, len);
                let ctx = format!("seed {seed}, {s0:?}/{s1:?}, mu {mu}, p0 {p0}, len {len}");
                assert!(
                    same(b.lambda1, r.lambda1, 1e-9),
                    "{ctx}: λ1 {:?} vs {:?}",
                    b.lambda1,
                    r.lambda1
                );
                assert!(
                    same(b.lambda2, r.lambda2, 1e-9),
                    "{ctx}: λ2 {:?} vs {:?}",
                    b.lambda2,
                    r.lambda2
                );
                assert!(same(b.lambda_uncoupled, r.lambda_uncoupled, 1e-9), "{ctx}");
                assert_eq!(
                    (
                        b.lambda1_status,
                        b.lambda2_status,
                        b.lambda_uncoupled_status,
                        b.status
                    ),
                    (
                        r.lambda1_status,
                        r.lambda2_status,
                        r.lambda_uncoupled_status,
                        r.status
                    ),
                    "{ctx}"
                );
                assert_eq!(b.lambda1_node, r.lambda1_node, "{ctx}");
                assert_eq!(b.lambda_uncoupled_node, r.lambda_uncoupled_node, "{ctx}");
                assert_eq!(b.lambda2_critical_nodes, r.lambda2_critical_nodes, "{ctx}");
                assert_eq!(b.separation_node, r.separation_node, "{ctx}");
            }
        }
    }
}

/// Units for the large-N λ2: the same invariance for the sparse model's λ2, its certified
/// bracket and its status (the working-set LP is solved in non-dimensional form; its
/// tolerances are relative to the force scale and to the stiffness of the model).
#[test]
fn large_n_lambda2_is_invariant_under_units() {
    use crackdamp::shakedown::large_n::{Lambda2Options, lambda2_large_n};
    let base = random_cracks(40, 0.04, 31);
    let case = crackdamp::loading::LoadCase::new(0.6, S0, S1);
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let at = |mu: f64, p0: f64, len: f64| {
        let mat = Material::new(mu, 0.25, crackdamp::material::Plane::Strain).unwrap();
        lambda2_large_n(&scaled_set(&base, len), &mat, &case.with_p0(p0), &opts).unwrap()
    };
    let r = at(1.0, 1.0, 1.0);
    for (mu, p0, len) in [UNIT_SCALINGS[0], UNIT_SCALINGS[1], UNIT_SCALINGS[6]] {
        let b = at(mu, p0, len);
        let ctx = format!("mu {mu}, p0 {p0}, len {len}");
        assert_eq!(b.status, r.status, "{ctx}");
        assert_eq!(b.bound_status(), r.bound_status(), "{ctx}");
        assert_eq!(b.lambda_history.len(), r.lambda_history.len(), "{ctx}");
        assert!(
            same(b.lambda2, r.lambda2, 1e-9),
            "{ctx}: {:?} vs {:?}",
            b.lambda2,
            r.lambda2
        );
        assert!(same(b.lambda_certified, r.lambda_certified, 1e-9), "{ctx}");
        assert!(same(b.lambda_upper, r.lambda_upper, 1e-9), "{ctx}");
        assert_eq!(b.separation_node, r.separation_node, "{ctx}");
    }
}

/// Units for the large-N λ2 at N = 1000, where the bracket takes about 15 working-set LPs
/// (the first two solved to `gap / 10` only): the LP data are non-dimensional (slips times
/// `k / fs`, forces over the force scale `fs`), so both unit systems solve the same LPs to
/// the rounding of their inputs, and the bracket's ends agree to 1e-9 as for the small
/// set above (measured 5e-14; with every LP solved to `gap / 10` it was 9.4e-10, which is
/// why the later ones are solved to 1e-10).
#[test]
fn large_n_lambda2_bracket_at_n1000_is_invariant_under_units() {
    use crackdamp::shakedown::large_n::{Lambda2Options, lambda2_large_n};
    let base = dilute_population(1000, 1);
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let at = |mu: f64, p0: f64, len: f64| {
        let mat = Material::new(mu, 0.25, crackdamp::material::Plane::Strain).unwrap();
        lambda2_large_n(&scaled_set(&base, len), &mat, &standard_case().with_p0(p0), &opts).unwrap()
    };
    let r = at(1.0, 1.0, 1.0);
    let (mu, p0, len) = UNIT_SCALINGS[0];
    let b = at(mu, p0, len);
    let ctx = format!("mu {mu}, p0 {p0}, len {len}");
    assert_eq!(b.status, r.status, "{ctx}");
    assert_eq!(b.lambda_history.len(), r.lambda_history.len(), "{ctx}");
    for (x, y) in [
        (b.lambda2, r.lambda2),
        (b.lambda_certified, r.lambda_certified),
        (b.lambda_upper, r.lambda_upper),
    ] {
        assert!(same(x, y, 1e-9), "{ctx}: {x:?} vs {y:?}");
    }
}
