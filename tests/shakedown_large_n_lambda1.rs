//! The large-N λ1 (sparse operator, node LPs by the working set, certified bracket)
//! against independent truth: the dense model's vertex-exact λ1 (dense simplex on the
//! same set, and on the same matrix), λ1 ≤ λ2, the uncoupled limit (Melan: λ1 = λ2 =
//! min_j λ_u,j), units, statuses. Loading of Section 5.1: S0 = {−1, 0, −1},
//! S1 = {0, 1, 0}, p0 = 1, f = 0.6; populations with I ≈ 0.3 (ā = 0.1/√N, unit square).

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::LoadCase;
use crackdamp::material::{Material, Plane};
use crackdamp::shakedown::large_n::{
    Lambda1Options, Lambda2Options, lambda1_dense, lambda1_large_n, lambda2_dense, lambda2_large_n,
};
use crackdamp::shakedown::{ShakedownOptions, ShakedownStatus, shakedown_bounds};
use crackdamp::system::{Coupling, FrictionSystem};
use crackdamp::uncoupled::node_lambda_uncoupled;

mod common;
use common::shakedown::{dilute_population as population, standard_case as case};

fn gap_opts() -> Lambda2Options {
    Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    }
}

/// The search and its bracket on the *same matrix* as the dense simplex (the dense
/// stiffness given to the large-N machinery, no far field): the certified bracket contains
/// the vertex-exact dense λ1 and is narrower than the gap, and the node is the same.
/// Tolerance 1e-9 relative: the dense vertex's own (its residuals are ~1e-14); the bracket
/// ends are certified (weak duality, a witness to 1e-9 of the force scale).
#[test]
fn lambda1_on_the_dense_matrix_contains_the_dense_simplex_value() {
    let set = population(300, 1);
    let mat = Material::default();
    let sys = FrictionSystem::from_load_case(&set, &mat, &case(), Coupling::Full).unwrap();
    let dense = shakedown_bounds(&sys, &ShakedownOptions::default());
    assert_eq!(dense.lambda1_status, ShakedownStatus::Ok);
    let exact = dense.lambda1.unwrap();
    let l2 = lambda2_dense(&sys).unwrap();
    let opts = Lambda1Options::default();
    let r = lambda1_dense(&sys, &opts, &l2).unwrap();
    eprintln!(
        "N = 300 dense matrix: {:?} [{:?}, {:?}], exact {exact} (node {:?}), {} pruned, {:?}",
        r.status, r.lambda_lower, r.lambda_upper, dense.lambda1_node, r.pruned_a_priori, r.nodes
    );
    assert_eq!(r.status, ShakedownStatus::Ok, "{}", r.note);
    let (lo, up) = (r.lambda_lower.unwrap(), r.lambda_upper.unwrap());
    assert!(
        lo <= exact * (1.0 + 1e-9) && up >= exact * (1.0 - 1e-9),
        "[{lo}, {up}] vs {exact}"
    );
    assert!(up - lo <= opts.gap * up);
    assert_eq!(r.lambda1, Some(up));
    assert_eq!(r.node, dense.lambda1_node);
    // Every solved node's a-priori bound is below its certified value (the pruning rule).
    for x in &r.nodes {
        if let Some(u) = x.upper {
            assert!(x.a_priori <= u * (1.0 + 1e-9), "{x:?}");
        }
    }
}

/// The sparse model's λ1 against the dense simplex's λ1 on the same crack set (N = 500),
/// and λ1 ≤ λ2 between the two certified brackets.
///
/// Tolerance: the large-N λ1 is that of the *sparse model* (exact near pairs, Eq. 39 for the
/// rest, eps = 0.1). Its distance to the dense model is the operator error, which for λ1
/// (one node's local configuration) was measured 3.1e-5 relative at N = 500 (λ2: 4e-6);
/// `MODEL` = 1e-4 allows three times that. A wrong bracket or a wrong node is off by the
/// spread of the node values, 1e-2 and more.
#[test]
fn large_n_lambda1_against_the_dense_lambda1_at_n500() {
    const MODEL: f64 = 1e-4;
    let set = population(500, 1);
    let mat = Material::default();
    let sys = FrictionSystem::from_load_case(&set, &mat, &case(), Coupling::Full).unwrap();
    let dense = shakedown_bounds(&sys, &ShakedownOptions::default());
    let exact = dense.lambda1.unwrap();
    let l2 = lambda2_large_n(&set, &mat, &case(), &gap_opts()).unwrap();
    let opts = Lambda1Options::default();
    let r = lambda1_large_n(&set, &mat, &case(), &gap_opts(), &opts, &l2).unwrap();
    eprintln!(
        "N = 500: {:?} [{:?}, {:?}] node {:?}, dense {exact} node {:?}; {} pruned, {} node LPs, {:.1} s",
        r.status,
        r.lambda_lower,
        r.lambda_upper,
        r.node,
        dense.lambda1_node,
        r.pruned_a_priori,
        r.nodes.len(),
        r.total_seconds
    );
    assert_eq!(r.status, ShakedownStatus::Ok, "{}", r.note);
    let (lo, up) = (r.lambda_lower.unwrap(), r.lambda_upper.unwrap());
    assert!(up - lo <= opts.gap * up, "[{lo}, {up}]");
    assert!(
        (up / exact - 1.0).abs() <= MODEL + opts.gap,
        "{up} vs dense {exact}"
    );
    assert_eq!(r.node, dense.lambda1_node);
    assert_eq!(r.slip.len(), 500);
    // λ1 ≤ λ2: the certified upper end of λ1 is below the certified lower end of λ2.
    assert!(
        up <= l2.lambda_certified.unwrap(),
        "{up} vs λ2 {:?}",
        l2.lambda_certified
    );
    let b = r.bound();
    assert_eq!(b.lambda1, r.lambda1);
    assert_eq!(b.certificate.ipm_bracket, Some([lo, up]));
}

/// Melan's limit: without coupling (`D = 0`) both rows of a node are tight only at its
/// uncoupled bound, so `λ1 = λ2 = min_j λ_u,j` (module doc of `crate::shakedown`) with the
/// closed form of `crate::uncoupled`. The bracket is certified to the gap; 1e-9 relative
/// besides is the rounding of the node forces.
#[test]
fn uncoupled_limit_is_the_melan_bound() {
    let set = population(60, 3);
    let mat = Material::default();
    let c = case();
    let sys = FrictionSystem::from_load_case(&set, &mat, &c, Coupling::None).unwrap();
    let n = sys.n();
    let melan = (0..n)
        .map(|j| {
            node_lambda_uncoupled(
                sys.friction[j],
                sys.mean_load[n + j],
                sys.amplitude[n + j],
                sys.amplitude[j],
            )
        })
        .fold(f64::INFINITY, f64::min);
    let l2 = lambda2_dense(&sys).unwrap();
    let opts = Lambda1Options::default();
    let r = lambda1_dense(&sys, &opts, &l2).unwrap();
    assert_eq!(r.status, ShakedownStatus::Ok, "{}", r.note);
    let (lo, up) = (r.lambda_lower.unwrap(), r.lambda_upper.unwrap());
    assert!(
        lo <= melan * (1.0 + 1e-9) && up >= melan * (1.0 - 1e-9),
        "[{lo}, {up}] vs {melan}"
    );
    assert!((up / melan - 1.0).abs() <= opts.gap + 1e-9);
    // Widely spaced cracks with the sparse model: the coupling is (a/r)² ≈ 1e-6, so λ1
    // is the Melan bound to that order.
    let far: Vec<Crack> = (0..25)
        .map(|k| {
            Crack::new(
                100.0 * (k % 5) as f64,
                100.0 * (k / 5) as f64,
                0.1 + 0.01 * k as f64,
                0.3 * k as f64,
            )
        })
        .collect();
    let far = CrackSet::new(far).unwrap();
    let sysf = FrictionSystem::from_load_case(&far, &mat, &c, Coupling::None).unwrap();
    let m = sysf.n();
    let melan_f = (0..m)
        .map(|j| {
            node_lambda_uncoupled(
                c.friction,
                sysf.mean_load[m + j],
                sysf.amplitude[m + j],
                sysf.amplitude[j],
            )
        })
        .fold(f64::INFINITY, f64::min);
    let l2f = lambda2_large_n(&far, &mat, &c, &gap_opts()).unwrap();
    let rf = lambda1_large_n(&far, &mat, &c, &gap_opts(), &opts, &l2f).unwrap();
    assert_eq!(rf.status, ShakedownStatus::Ok, "{}", rf.note);
    assert!(
        (rf.lambda1.unwrap() / melan_f - 1.0).abs() <= 1e-4,
        "{:?} vs {melan_f}",
        rf.lambda1
    );
}

/// Units: λ1 and its bracket, node and status are the same in SI (μ = 30 GPa, p0 = 100 MPa,
/// lengths in metres for cracks given in millimetres) and at extreme scalings, to the
/// 1e-9 of the large-N λ2 units test (every tolerance of the node LPs, the dual correction
/// and the witness is relative to the force scale and the model's stiffness).
#[test]
fn large_n_lambda1_is_invariant_under_units() {
    let base = population(40, 31);
    let c = case();
    let at = |mu: f64, p0: f64, len: f64| {
        let mat = Material::new(mu, 0.25, Plane::Strain).unwrap();
        let set = CrackSet::new(
            base.cracks()
                .iter()
                .map(|x| Crack::new(x.x * len, x.y * len, x.a * len, x.phi))
                .collect(),
        )
        .unwrap();
        let cc = c.with_p0(p0);
        let l2 = lambda2_large_n(&set, &mat, &cc, &gap_opts()).unwrap();
        lambda1_large_n(&set, &mat, &cc, &gap_opts(), &Lambda1Options::default(), &l2).unwrap()
    };
    let r = at(1.0, 1.0, 1.0);
    assert_eq!(r.status, ShakedownStatus::Ok, "{}", r.note);
    let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
        (None, None) => true,
        _ => false,
    };
    for (mu, p0, len) in [(3e10, 1e8, 1e-3), (1e-9, 1e12, 1e-9), (1e12, 1e-9, 1e12)] {
        let b = at(mu, p0, len);
        let ctx = format!("mu {mu}, p0 {p0}, len {len}");
        assert_eq!(b.status, r.status, "{ctx}");
        assert_eq!(b.node, r.node, "{ctx}");
        assert!(
            same(b.lambda1, r.lambda1),
            "{ctx}: {:?} vs {:?}",
            b.lambda1,
            r.lambda1
        );
        assert!(same(b.lambda_lower, r.lambda_lower), "{ctx}");
        assert!(same(b.lambda_upper, r.lambda_upper), "{ctx}");
    }
}

/// Statuses and errors: frictionless → `not_computed`; a bracket that cannot close to the
/// requested gap within the passes allowed → `not_computed` with no number (the certified
/// bracket stays in the result); invalid options name the field.
#[test]
fn statuses_and_errors() {
    let set = population(60, 2);
    let mat = Material::default();
    let c = case();
    let l2 = lambda2_large_n(&set, &mat, &c, &gap_opts()).unwrap();
    let frictionless = LoadCase { friction: 0.0, ..c };
    let l2f = lambda2_large_n(&set, &mat, &frictionless, &gap_opts()).unwrap();
    let r = lambda1_large_n(
        &set,
        &mat,
        &frictionless,
        &gap_opts(),
        &Lambda1Options::default(),
        &l2f,
    )
    .unwrap();
    assert_eq!(r.status, ShakedownStatus::NotComputed);
    assert!(r.lambda1.is_none());
    // A gap no bracket reaches in one pass: the search's limit, not a solver failure, so
    // `not_computed` and no number, the certified bracket kept.
    let tight = Lambda1Options {
        gap: 1e-15,
        max_iter: 1,
        ..Default::default()
    };
    let r = lambda1_large_n(&set, &mat, &c, &gap_opts(), &tight, &l2).unwrap();
    assert_eq!(r.status, ShakedownStatus::NotComputed, "{r:?}");
    assert!(r.lambda1.is_none() && r.node.is_none());
    assert!(r.note.contains("not computed to gap"), "{}", r.note);
    let (lo, up) = (r.lambda_lower.unwrap(), r.lambda_upper.unwrap());
    assert!(lo <= up);
    for (opts, field) in [
        (
            Lambda1Options {
                gap: 0.0,
                ..Default::default()
            },
            "gap",
        ),
        (
            Lambda1Options {
                max_node_lps: 0,
                ..Default::default()
            },
            "max_node_lps",
        ),
        (
            Lambda1Options {
                max_iter: 0,
                ..Default::default()
            },
            "max_iter",
        ),
        (
            Lambda1Options {
                bind_tol: 0.5,
                ..Default::default()
            },
            "bind_tol",
        ),
    ] {
        let e = lambda1_large_n(&set, &mat, &c, &gap_opts(), &opts, &l2).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
    let other = population(61, 2);
    let e = lambda1_large_n(&other, &mat, &c, &gap_opts(), &Lambda1Options::default(), &l2).unwrap_err();
    assert!(e.to_string().contains("l2"), "{e}");
}
