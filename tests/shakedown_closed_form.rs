//! Shakedown bounds λ1 ≤ λ2 and the uncoupled bound (Section 4.2) against closed forms:
//! one node (Melan's formula, with a self-coupling), one crack, Melan's theorem without
//! slip–normal coupling, a hand-made two-node system with far-apart bounds, and the onset of
//! Appendix A, Eq. (44) dissipation at the uncoupled bound.
//!
//! Tolerances: the simplex answer is a basis vertex solved by LU with iterative refinement,
//! so λ is exact to a few ulps times the basis condition number (measured ≤ 1e-14
//! relative on these systems): 1e-10 relative is used. clarabel runs at gap/feasibility
//! tolerance 1e-10 and is polished to a vertex when its duals identify the basis; without
//! polishing its λ is good to ~1e-10, so 1e-8 relative is used between methods.

mod common;

use approx::assert_relative_eq;
use common::shakedown::*;
use crackdamp::dense::Mat;
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One node alone: the LP reproduces `λ_u = f P0/max(|Q1|, f|P1|)`, independent of `Q0`
/// and `k`; the "elastic" `f P0/(|Q1| + f|P1|)` is strictly smaller (not the bound).
#[test]
fn one_node_lp_reproduces_melan_formula() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..200 {
        let (q0, p0) = (rng.random_range(-1.0..1.0), rng.random_range(0.1..2.0));
        let (q1, p1) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let f = rng.random_range(0.05..1.5);
        let k = rng.random_range(0.5..3.0);
        let one = |q0: f64, k: f64| {
            FrictionSystem::new(
                crackdamp::dense::mat_diagonal(&[k; 2]),
                vec![f],
                crackdamp::dense::col(&[q0, p0]),
                crackdamp::dense::col(&[q1, p1]),
            )
            .unwrap()
        };
        let sys = one(q0, k);
        let expect = f * p0 / q1.abs().max(f * p1.abs());
        let NodeBound::Bounded { lambda, separation } =
            melan_node_bound(&NodeLoad { p0, p1, q1 }, f).unwrap()
        else {
            panic!("bounded expected");
        };
        assert_relative_eq!(lambda, expect, max_relative = 1e-15);
        assert_eq!(separation, f * p1.abs() >= q1.abs());
        let l2 = lambda2_bound(&sys, LpMethod::Simplex);
        assert_relative_eq!(l2.lambda2.unwrap(), expect, max_relative = 1e-10);
        let l1 = node_lambda1(&sys, 0, LpMethod::Simplex).unwrap();
        assert_relative_eq!(l1.lambda1.unwrap(), expect, max_relative = 1e-10);
        // Q0 and k do not matter.
        let other = lambda2_bound(&one(-3.0 * q0 + 0.5, 7.0 * k), LpMethod::Simplex);
        assert_relative_eq!(other.lambda2.unwrap(), expect, max_relative = 1e-10);
        let elastic = f * p0 / (q1.abs() + f * p1.abs());
        assert!(elastic < expect * (1.0 - 1e-12), "{elastic} vs {expect}");
    }
}

/// One node with a self-coupling `D_11 = d` (allowed for user systems): both rows tight
/// give `−f d v + β λ = f P0` and `k v + δ λ = −Q0` (β, δ = half sum / difference of
/// `|Q1 ∓ f P1|`), hence `λ = (f P0 − f d Q0/k)/(β + f d δ/k)` (dual `y± > 0` iff
/// `|f d| < k`).
#[test]
fn one_node_with_self_coupling_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let (q0, p0) = (rng.random_range(-1.0..1.0), rng.random_range(0.5..2.0));
        let (q1, p1) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let f = rng.random_range(0.1..1.0);
        let k = rng.random_range(1.0..3.0);
        let d = rng.random_range(-0.3..0.3);
        let sys = FrictionSystem::new(
            crackdamp::dense::mat_from_rows(2, 2, &[k, d, d, k]),
            vec![f],
            crackdamp::dense::col(&[q0, p0]),
            crackdamp::dense::col(&[q1, p1]),
        )
        .unwrap();
        let (cp, cm) = ((q1 - f * p1).abs(), (q1 + f * p1).abs());
        let (beta, delta) = (0.5 * (cp + cm), 0.5 * (cp - cm));
        let expect = (f * p0 - f * d * q0 / k) / (beta + f * d * delta / k);
        let l2 = lambda2_bound(&sys, LpMethod::Simplex);
        assert_relative_eq!(l2.lambda2.unwrap(), expect, max_relative = 1e-10);
        let v = -(q0 + delta * expect) / k;
        assert_relative_eq!(l2.safe_slip[0], v, max_relative = 1e-9, epsilon = 1e-12);
    }
}

/// Eq. (44): no dissipation below `λ_u`; just above it dissipation starts when the bound
/// is slip-limited, but stays zero when it is separation-limited (the node opens and
/// recloses without slip) — hence the status.
#[test]
fn uncoupled_bound_is_the_onset_of_eq44_dissipation() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let k = 1.3;
    for _ in 0..500 {
        let (p0, q1, p1) = (
            rng.random_range(0.1..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        let f = rng.random_range(0.1..1.0);
        let NodeBound::Bounded { lambda, separation } =
            melan_node_bound(&NodeLoad { p0, p1, q1 }, f).unwrap()
        else {
            panic!()
        };
        if ((f * p1).abs() - q1.abs()).abs() < 1e-3 {
            continue;
        }
        assert!(w_eq44(p0, lambda * (1.0 - 1e-9) * q1, lambda * (1.0 - 1e-9) * p1, f, k) == 0.0);
        let above = w_eq44(p0, lambda * 1.01 * q1, lambda * 1.01 * p1, f, k);
        if separation {
            assert!(above == 0.0, "separation-limited: W = {above}");
        } else {
            assert!(above > 0.0, "slip-limited: W = {above}");
        }
    }
}

/// One crack under S0 = {−1,0,−1}, S1 = {0,1,0}, p0 = 1. Eq. (40): Q0 = 0, P0 = 2a,
/// Q1 = −2a cos 2φ, P1 = 2a sin 2φ, so `λ1 = λ2 = λ_u = f / max(f|sin 2φ|, |cos 2φ|)`
/// (a cancels); separation-limited iff `f|sin 2φ| > |cos 2φ|`.
#[test]
fn single_crack_closed_form() {
    let f = 0.6;
    for k in 0..37 {
        let phi = k as f64 * std::f64::consts::PI / 37.0 + 0.01;
        let set = CrackSet::new(vec![Crack::new(0.2, -0.1, 0.37, phi)]).unwrap();
        let sys = crack_system(&set, f, Coupling::Full);
        let (s2, c2) = (2.0 * phi).sin_cos();
        let expect = f / (f * s2.abs()).max(c2.abs());
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        assert_relative_eq!(b.lambda2.unwrap(), expect, max_relative = 1e-10);
        assert_relative_eq!(b.lambda1.unwrap(), expect, max_relative = 1e-10);
        assert_relative_eq!(b.lambda_uncoupled.unwrap(), expect, max_relative = 1e-14);
        assert_eq!(b.lambda1_node, Some(0));
        let sep = f * s2.abs() > c2.abs();
        let want = if sep {
            ShakedownStatus::SeparationLimited
        } else {
            ShakedownStatus::Ok
        };
        assert_eq!(b.lambda2_status, want, "phi = {phi}");
        assert_eq!(b.lambda1_status, want, "phi = {phi}");
        assert_eq!(b.lambda_uncoupled_status, want, "phi = {phi}");
        assert_eq!(b.separation_node, sep.then_some(0));
    }
}

/// Melan: with D = 0 (no slip–normal coupling) λ1 = λ2 = min_j λ_u,j, for the crack
/// model with `Coupling::None` and for a system with slip–slip coupling A (SPD, dense)
/// and a non-zero mean shear Q0, by both LP methods.
#[test]
fn melan_without_slip_normal_coupling() {
    let set = random_cracks(25, 0.06, 4);
    let sys = crack_system(&set, 0.6, Coupling::None);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 12;
    let mut a = Mat::<f64>::from_fn(n, n, |_, _| rng.random_range(-0.1..0.1));
    a = &a + a.transpose() + Mat::<f64>::identity(n, n) * 2.0;
    let d = Mat::zeros(n, n);
    let c = Mat::<f64>::identity(n, n) * 2.0;
    let fr: Vec<f64> = (0..n).map(|_| rng.random_range(0.2..0.9)).collect();
    let mut f0: Vec<f64> = (0..n).map(|_| rng.random_range(-0.5..0.5)).collect();
    f0.extend((0..n).map(|_| rng.random_range(0.5..1.5)));
    let f1: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let coupled_a = system(&a, &d, &c, fr, f0, f1);
    for s in [&sys, &coupled_a] {
        let lu = lambda_u(s);
        for (method, tol) in [(LpMethod::Simplex, 1e-10), (LpMethod::InteriorPoint, 1e-8)] {
            let b = shakedown_bounds(s, &opts(method));
            assert_relative_eq!(b.lambda2.unwrap(), lu, max_relative = tol);
            assert_relative_eq!(b.lambda1.unwrap(), lu, max_relative = tol);
            assert_eq!(b.lambda1_node, b.lambda_uncoupled_node);
        }
    }
}

/// Hand-made two-node system: A = k I, D = [[0, d], [d', 0]], C = k I; node 0 has
/// P0 = p, Q1 = q, node 1 has P0 = p and no oscillating load. λ2: node 0 needs
/// `λ|q| ≤ f(p + d v1) − k|v0|`, node 1 allows `|k v1| ≤ f(p + d' v0)`; since
/// `f²|d d'| < k²`, v0 = 0 is optimal and `λ2 = f p (1 + f|d|/k)/|q|`. λ1: node 0 at both
/// limits forces v0 = 0, `λ|q| = f(p + d v1)`, minimised at `d v1 = −|d| f p/k`:
/// `λ1 = f p (1 − f|d|/k)/|q|`; node 1 would need `v0 = −p/d'`, unsafe for node 0.
#[test]
fn two_node_system_with_far_apart_bounds() {
    let (k, d, dp, f, p, q) = (1.0, 0.5, 0.3, 0.6, 1.2, 0.8);
    let a = Mat::<f64>::identity(2, 2) * k;
    let dm = crackdamp::dense::mat_from_rows(2, 2, &[0.0, d, dp, 0.0]);
    let sys = system(
        &a,
        &dm,
        &a,
        vec![f, f],
        vec![0.0, 0.0, p, p],
        vec![q, 0.0, 0.0, 0.0],
    );
    let l2 = f * p * (1.0 + f * d / k) / q;
    let l1 = f * p * (1.0 - f * d / k) / q;
    for (method, tol) in [(LpMethod::Simplex, 1e-12), (LpMethod::InteriorPoint, 1e-8)] {
        let b = shakedown_bounds(&sys, &opts(method));
        assert_relative_eq!(b.lambda2.unwrap(), l2, max_relative = tol);
        assert_relative_eq!(b.lambda1.unwrap(), l1, max_relative = tol);
        assert_eq!(b.lambda1_node, Some(0));
        assert_relative_eq!(b.lambda_uncoupled.unwrap(), f * p / q, max_relative = 1e-14);
        // Safe slip at λ2: v0 = 0, v1 = f p/k (sign of d).
        assert!(b.safe_slip_at_lambda2[0].abs() < 1e-9);
        assert_relative_eq!(b.safe_slip_at_lambda2[1], f * p / k, max_relative = 1e-8);
    }
    assert!(
        node_lambda1(&sys, 1, LpMethod::Simplex)
            .unwrap()
            .lambda1
            .is_none()
    );
}

/// The one Melan node bound against Appendix A, Eq. (44) of the library
/// (`uncoupled::eq44`, an independent closed form of the single-node cycle): for a node in
/// complete contact at the mean load (P0 > 0), W = 0 for every λ ≤ λ_u (sampled up to
/// λ_u (1 − 1e-9)), and just above (λ_u (1 + 1e-6)) W > 0 exactly when the bound is
/// slip-limited. At the edge of contact: P0 = 0 gives λ_u = 0, separation-limited; P0 < 0
/// (open at the mean load) has no safe state in complete contact, whatever Eq. (44) says
/// about the open crack.
#[test]
fn melan_node_bound_is_the_onset_of_eq44() {
    use crackdamp::uncoupled::eq44;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let k = 0.7;
    for _ in 0..1000 {
        let load = NodeLoad {
            p0: rng.random_range(0.01..3.0),
            p1: rng.random_range(-2.0..2.0),
            q1: rng.random_range(-2.0..2.0),
        };
        let f = rng.random_range(0.05..1.2);
        let w = |l: f64| eq44(f, k, load.p0, l * load.p1, l * load.q1);
        let NodeBound::Bounded { lambda, separation } = melan_node_bound(&load, f).unwrap() else {
            panic!("bounded expected for {load:?}");
        };
        // Away from the switch |Q1| = f|P1| between the two limits (there a relative
        // perturbation of 1e-6 does not decide the branch).
        if ((f * load.p1).abs() / load.q1.abs() - 1.0).abs() < 1e-3 {
            continue;
        }
        for t in [0.0, 0.3, 0.9, 1.0 - 1e-9] {
            assert!(
                w(t * lambda) == 0.0,
                "{load:?} f {f}: W({t} λ_u) = {}",
                w(t * lambda)
            );
        }
        let above = w(lambda * (1.0 + 1e-6));
        assert_eq!(above > 0.0, !separation, "{load:?} f {f}: W above = {above}");
    }
    let zero = NodeLoad {
        p0: 0.0,
        p1: 0.3,
        q1: 0.5,
    };
    assert_eq!(
        melan_node_bound(&zero, 0.6).unwrap(),
        NodeBound::Bounded {
            lambda: 0.0,
            separation: true
        }
    );
    let open = NodeLoad {
        p0: -0.1,
        p1: 0.3,
        q1: 0.5,
    };
    assert_eq!(melan_node_bound(&open, 0.6).unwrap(), NodeBound::NoSafeState);
    // The λ2 LP of that node alone agrees: no safe state.
    let one = FrictionSystem::new(
        crackdamp::dense::mat_diagonal(&[k; 2]),
        vec![0.6],
        crackdamp::dense::col(&[0.0, open.p0]),
        crackdamp::dense::col(&[open.q1, open.p1]),
    )
    .unwrap();
    assert_eq!(
        lambda2_bound(&one, LpMethod::Simplex).status,
        ShakedownStatus::NoSafeState
    );
}
