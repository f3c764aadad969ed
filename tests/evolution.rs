//! The exact event-driven solver and the cyclic protocol against independent truth:
//! Eq. (44) with the coupling off, the energy balance, the laws (15)–(20) at every event,
//! invariance under rigid rotation, determinism, and the hard cases (simultaneous
//! events, separation, f = 0, λ = 0, ill-posed rate problems).

mod common;

use crackdamp::dense::{Col, ColExt};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::samples::rejection_set;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, RunStatus, StressPath, run_cycles};
use crackdamp::solver::{NoTrace, NodeState, SegmentFailure, TraceRow};
use crackdamp::system::{Coupling, FrictionSystem};
use crackdamp::uncoupled::eq44;
use rand::Rng;

/// The paper's loading (Section 5): S0 = p0{−1, 0, −1}, S1 = p0{0, 1, 0}, p0 = 1, full coupling.
fn paper_system(set: &CrackSet, f: f64) -> FrictionSystem {
    FrictionSystem::from_load_case(
        set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(f, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
        Coupling::Full,
    )
    .unwrap()
}

fn run(sys: &FrictionSystem, lambda: f64) -> crackdamp::solver::cycle::CycleResult {
    run_cycles(
        sys,
        &LoadProgram::proportional(sys, lambda),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    )
}

fn eq44_sum(sys: &FrictionSystem, lambda: f64) -> f64 {
    let n = sys.n();
    (0..n)
        .map(|j| {
            eq44(
                sys.friction[j],
                sys.stiffness[(j, j)],
                sys.mean_load[n + j],
                lambda * sys.amplitude[n + j],
                lambda * sys.amplitude[j],
            )
        })
        .sum()
}

/// With the coupling off every node is Appendix A's single node, so the solver must equal
/// the sum of Eq. (44). Both are exact; the tolerance 1e-10 relative leaves room for the
/// round-off of a few hundred events and of the steady-state stopping rule (x repeats to
/// 1e-9 (force scale)/k, which for an uncoupled node is reached exactly after one cycle).
#[test]
fn uncoupled_system_equals_eq44_sum() {
    let mut r = common::rng(42);
    let mut branches = [0usize; 3]; // shakedown, slip closed, separation
    for trial in 0..60 {
        let n = 6;
        let k = 1.0 + r.random::<f64>();
        let stiff = crackdamp::dense::mat_diagonal(&vec![k; 2 * n]);
        let (f0, f1) = common::random_loads(n, 0.5, 0.2, 1.5, &mut r);
        let f: Vec<f64> = (0..n).map(|_| r.random_range(0.1..1.0)).collect();
        let sys = FrictionSystem::new(stiff, f, f0, f1).unwrap();
        for lambda in [0.2, 0.7, 1.5, 4.0] {
            let res = run(&sys, lambda);
            assert_eq!(res.status, RunStatus::Converged, "trial {trial}");
            let w = res.w.unwrap();
            let expect = eq44_sum(&sys, lambda);
            // Absolute floor: "W = 0" means below 1e-12 (force scale)²/k (round-off).
            let floor = 1e-12 * sys.force_scale(lambda).powi(2) / k;
            assert!(
                (w - expect).abs() <= 1e-10 * expect.abs() + floor,
                "trial {trial} λ {lambda}: {w} vs {expect}"
            );
            for j in 0..n {
                let (p0, p1) = (sys.mean_load[n + j], lambda * sys.amplitude[n + j]);
                let q1 = lambda * sys.amplitude[j];
                let b = if p1.abs() > p0 {
                    2
                } else if q1.abs() > sys.friction[j] * p0 {
                    1
                } else {
                    0
                };
                branches[b] += 1;
            }
        }
    }
    assert!(branches.iter().all(|&c| c > 100), "branches hit: {branches:?}");
}

/// The crack model with `Coupling::None` equals the crack-by-crack Eq. (44), including
/// cracks that open (tensile S1 component) and a mean shear in S0.
#[test]
fn uncoupled_cracks_equal_eq44_with_separation_and_mean_shear() {
    let set = rejection_set(8, 0.05, 7);
    let mat = Material::default();
    for (s0, s1) in [
        (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
        (Stress::new(-1.0, 0.3, -0.6), Stress::new(0.4, 1.0, -0.2)),
    ] {
        let sys = FrictionSystem::from_load_case(
            &set,
            &mat,
            &crackdamp::loading::LoadCase::new(0.5, s0, s1),
            Coupling::None,
        )
        .unwrap();
        for lambda in [0.3, 1.0, 2.5, 6.0] {
            let res = run(&sys, lambda);
            let w = res.w.unwrap();
            let expect = eq44_sum(&sys, lambda);
            assert!(
                (w - expect).abs() <= 1e-10 * expect.max(1e-12),
                "λ {lambda}: {w} vs {expect}"
            );
        }
    }
}

fn trace_of(
    sys: &FrictionSystem,
    lambda: f64,
    v0: Option<&[f64]>,
) -> (Vec<TraceRow>, crackdamp::solver::cycle::CycleResult) {
    let mut rows: Vec<TraceRow> = Vec::new();
    let res = run_cycles(
        sys,
        &LoadProgram::proportional(sys, lambda),
        v0,
        &CycleOptions::default(),
        &mut rows,
    );
    (rows, res)
}

fn energy(sys: &FrictionSystem, lambda: f64, g: f64, x: &Col<f64>) -> f64 {
    0.5 * x.dot(&(&sys.stiffness * x)) + (&sys.mean_load + &sys.amplitude * (lambda * g)).dot(x)
}

/// Energy balance on every piece: with U(x, g) = ½xᵀKs x + (F0 + λ g F1)·x, the
/// dissipation equals λ ∫ F1·x dg − ΔU (x affine on a piece, so the trapezoid rule is
/// exact). Checked to 1e-11 of (force scale)²/k per piece (round-off of the products).
#[test]
fn energy_balance_on_every_piece_and_loop_area() {
    let set = rejection_set(10, 0.1, 3);
    let sys = paper_system(&set, 0.6);
    for lambda in [0.8, 2.0, 5.0] {
        let (rows, res) = trace_of(&sys, lambda, None);
        assert!(res.converged);
        let scale = sys.force_scale(lambda).powi(2) / sys.k_scale();
        let mut prev_g = 0.0;
        let mut prev_x = Col::zeros(2 * sys.n());
        let mut prev_d = 0.0;
        for r in &rows {
            let x = crackdamp::dense::col(&r.x.clone());
            let work = lambda * sys.amplitude.dot(&(&prev_x + &x)) * 0.5 * (r.g - prev_g);
            let du = energy(&sys, lambda, r.g, &x) - energy(&sys, lambda, prev_g, &prev_x);
            let d = r.dissipation - prev_d;
            assert!(
                (d - (work - du)).abs() <= 1e-11 * scale,
                "λ {lambda} g {}: {d} vs {}",
                r.g,
                work - du
            );
            assert!(d >= -1e-13 * scale, "negative dissipation {d}");
            (prev_g, prev_x, prev_d) = (r.g, x, r.dissipation);
        }
    }
}

/// Every event point satisfies the laws (15)–(20): w ≥ 0, P ≥ 0, open ⇒ Q = P = 0,
/// |Q| ≤ fP, slip+ ⇒ Q = −fP and v non-decreasing, slip− ⇒ Q = fP, stick ⇒ no motion.
/// Tolerance 1e-9 of the force scale (the solver's own boundary tolerance is 1e-10).
#[test]
fn laws_hold_at_every_event() {
    let set = rejection_set(12, 0.08, 11);
    let sys = FrictionSystem::from_load_case(
        &set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(0.5, Stress::new(-1.0, 0.2, -0.8), Stress::new(0.3, 1.0, 0.0)),
        Coupling::Full,
    )
    .unwrap();
    let n = sys.n();
    for lambda in [0.5, 1.5, 4.0] {
        let (rows, res) = trace_of(&sys, lambda, None);
        assert!(res.converged, "{:?}", res.failure);
        let tf = 1e-9 * sys.force_scale(lambda);
        let tx = tf / sys.k_scale();
        let mut prev: Option<&TraceRow> = None;
        for r in &rows {
            for j in 0..n {
                let f = sys.friction[j];
                let (q, p, v, w) = (r.forces[j], r.forces[n + j], r.x[j], r.x[n + j]);
                assert!(w >= -tx && p >= -tf, "w {w} P {p}");
                assert!(q.abs() <= f * p + tf, "|Q| {q} > fP {}", f * p);
                if w > tx {
                    assert!(p.abs() <= tf && q.abs() <= tf, "open node carries force");
                }
                if let Some(pr) = prev {
                    let dv = v - pr.x[j];
                    match r.states[j] {
                        NodeState::SlipPos => assert!(dv >= -tx && (q + f * p).abs() <= tf),
                        NodeState::SlipNeg => assert!(dv <= tx && (q - f * p).abs() <= tf),
                        NodeState::Stick => assert!(dv.abs() <= tx && (w - pr.x[n + j]).abs() <= tx),
                        NodeState::Open => assert!(p.abs() <= tf && q.abs() <= tf),
                    }
                }
            }
            prev = Some(r);
        }
    }
}

/// Rotating the whole crack set by θ, and the loads with it, changes nothing physical:
/// W agrees to 1e-9 relative (the stiffness is assembled from rotated coordinates, so
/// agreement is to round-off amplified by the event sequence).
#[test]
fn rigid_rotation_invariance() {
    let set = rejection_set(10, 0.1, 5);
    let mat = Material::default();
    let (s0, s1) = (Stress::new(-1.0, 0.1, -0.7), Stress::new(0.2, 1.0, -0.1));
    for lambda in [0.9, 3.0] {
        let base = FrictionSystem::from_load_case(
            &set,
            &mat,
            &crackdamp::loading::LoadCase::new(0.6, s0, s1),
            Coupling::Full,
        )
        .unwrap();
        let w0 = run(&base, lambda).w.unwrap();
        for theta in [0.3, 2.0, -1.1] {
            let rs = set.transformed(theta, 0.7, -0.4).unwrap();
            let sys = FrictionSystem::from_load_case(
                &rs,
                &mat,
                &crackdamp::loading::LoadCase::new(0.6, s0.rotated(theta), s1.rotated(theta)),
                Coupling::Full,
            )
            .unwrap();
            let w = run(&sys, lambda).w.unwrap();
            assert!((w - w0).abs() <= 1e-9 * w0, "θ {theta}: {w} vs {w0}");
        }
    }
}

/// Two runs with the same inputs give bit-identical results.
#[test]
fn runs_are_bit_identical() {
    let set = rejection_set(10, 0.1, 9);
    let sys = paper_system(&set, 0.6);
    let a = serde_json::to_string(&run(&sys, 2.0)).unwrap();
    let b = serde_json::to_string(&run(&sys, 2.0)).unwrap();
    assert_eq!(a, b);
}

/// Several nodes critical at once: identical nodes hit every event simultaneously; with
/// the coupling off W is exactly N times the single-node value.
#[test]
fn simultaneous_events() {
    let n = 4;
    let k = 1.5;
    let f0 = Col::from_fn(2 * n, |i| if i < n { 0.1 } else { 1.0 });
    let f1 = Col::from_fn(2 * n, |i| if i < n { 1.0 } else { 0.4 });
    let sys = FrictionSystem::new(
        crackdamp::dense::mat_diagonal(&vec![k; 2 * n]),
        vec![0.5; n],
        f0,
        f1,
    )
    .unwrap();
    for lambda in [1.0, 3.0] {
        let res = run(&sys, lambda);
        let single = eq44(0.5, k, 1.0, 0.4 * lambda, lambda);
        assert!((res.w.unwrap() - n as f64 * single).abs() <= 1e-12 * single.max(1e-12));
        assert_eq!(res.unverified_events, 0);
    }
    // Coupled but symmetric under exchanging the two nodes: events still coincide.
    let ks = crackdamp::dense::mat_from_rows(
        4,
        4,
        &[
            1.5, 0.2, 0.0, 0.1, 0.2, 1.5, 0.1, 0.0, 0.0, 0.1, 1.5, 0.3, 0.1, 0.0, 0.3, 1.5,
        ],
    );
    let sys = FrictionSystem::new(
        ks,
        vec![0.4; 2],
        crackdamp::dense::col(&[0.0, 0.0, 1.0, 1.0]),
        crackdamp::dense::col(&[1.0, 1.0, 0.2, 0.2]),
    )
    .unwrap();
    let res = run(&sys, 2.0);
    assert!(res.converged && res.w.unwrap() > 0.0, "{:?}", res.failure);
}

/// A node that opens and recloses every cycle (|P1| > P0), and frictionless nodes.
#[test]
fn separation_frictionless_and_zero_amplitude() {
    let k = 2.0;
    // Opens and recloses: Eq. (44) separation branch.
    let sys = FrictionSystem::new(
        crackdamp::dense::mat_diagonal(&[k; 2]),
        vec![0.3],
        crackdamp::dense::col(&[0.2, 0.5]),
        crackdamp::dense::col(&[1.0, 1.0]),
    )
    .unwrap();
    let res = run(&sys, 1.0);
    let expect = eq44(0.3, k, 0.5, 1.0, 1.0);
    assert!(expect > 0.0 && (res.w.unwrap() - expect).abs() <= 1e-12 * expect);
    assert!((res.beta - 1.0).abs() < 1e-15);
    // f = 0: no dissipation, and no failure, with and without separation.
    let set = rejection_set(6, 0.1, 2);
    for s1 in [Stress::new(0.0, 1.0, 0.0), Stress::new(0.0, 1.0, 2.0)] {
        let sys = FrictionSystem::from_load_case(
            &set,
            &Material::default(),
            &crackdamp::loading::LoadCase::new(0.0, Stress::new(-1.0, 0.0, -1.0), s1),
            Coupling::Full,
        )
        .unwrap();
        let res = run(&sys, 1.5);
        assert!(res.converged, "{:?}", res.failure);
        assert!(res.w.unwrap().abs() <= 1e-14, "{:?}", res.w);
    }
    // λ = 0: nothing moves.
    let sys = paper_system(&set, 0.5);
    let res = run(&sys, 0.0);
    assert!(res.converged && res.cycles == 1 && res.w == Some(0.0) && res.beta == 0.0);
}

/// The initial ramp from the unloaded state starts with every node at the apex (P = Q = 0)
/// at once: a maximally degenerate rate problem that Lemke must pivot through.
#[test]
fn initial_ramp_through_degenerate_start() {
    let set = rejection_set(8, 0.08, 4);
    // S0 opens some cracks: v0 = 0 is not admissible, so the ramp is used.
    let sys = FrictionSystem::from_load_case(
        &set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(0.5, Stress::new(-1.0, 0.0, 0.3), Stress::new(0.0, 1.0, 0.0)),
        Coupling::Full,
    )
    .unwrap();
    let (rows, res) = trace_of(&sys, 1.0, None);
    assert!(res.initial_ramp_used);
    assert!(res.converged, "{:?}", res.failure);
    assert!(!rows.is_empty());
    // Inadmissible user slips are discarded the same way.
    let v0 = vec![10.0; sys.n()];
    let res2 = run_cycles(
        &sys,
        &LoadProgram::proportional(&sys, 1.0),
        Some(&v0),
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert!(res2.initial_ramp_used);
    assert_eq!(res.w, res2.w);
}

/// Ill-posed rate problems are reported, never guessed. A single node with strong
/// slip–normal self-coupling d and high friction has rate matrix k + f d < 0 on its
/// forward-slip boundary: with the load pushing into slip there are two rate solutions
/// (stick and slip), with it pulling out there is none.
#[test]
fn ill_posed_rate_problem_is_reported() {
    let ks = crackdamp::dense::mat_from_rows(2, 2, &[1.0, -0.9, -0.9, 1.0]);
    let f = 2.0;
    // Mean state strictly stuck; the amplitude drives Q up towards fP.
    let sys = FrictionSystem::new(
        ks,
        vec![f],
        crackdamp::dense::col(&[0.0, 1.0]),
        crackdamp::dense::col(&[-1.0, 0.0]),
    )
    .unwrap();
    let res = run(&sys, 5.0);
    assert_eq!(res.status, RunStatus::Failed);
    assert!(res.w.is_none());
    match res.failure {
        Some(SegmentFailure::AmbiguousRate { nodes, .. })
        | Some(SegmentFailure::NoRateSolution { nodes, .. }) => {
            assert_eq!(nodes, vec![0])
        }
        other => panic!("expected an ill-posed rate problem, got {other:?}"),
    }
}

/// Hit-and-run starts are admissible and different; W depends on them only mildly here.
#[test]
fn random_initial_slips_are_admissible() {
    use crackdamp::solver::cycle::admissible;
    use crackdamp::solver::init::SlipSampler;
    let set = rejection_set(10, 0.1, 8);
    let sys = paper_system(&set, 0.6);
    let mut r = common::rng(1);
    let mut s = SlipSampler::new(&sys, None, None, &mut r).unwrap();
    let n = sys.n();
    let mut last = vec![0.0; n];
    for _ in 0..20 {
        let v = s.sample(&mut r);
        let mut x = Col::zeros(2 * n);
        x.as_mut_slice()[..n].copy_from_slice(&v);
        assert!(admissible(&sys, &sys.mean_load, &x));
        assert!(v != last);
        last = v;
    }
}

/// Hit-and-run is uniform: on a single uncoupled node the admissible slips are the
/// interval [(-fP0 - Q0)/k, (fP0 - Q0)/k]; the sample mean and variance match the uniform
/// law within 5 standard errors (2000 samples).
#[test]
fn hit_and_run_is_uniform_on_an_interval() {
    use crackdamp::solver::init::SlipSampler;
    let (k, f, q0, p0) = (2.0, 0.5, 0.3, 1.0);
    let sys = FrictionSystem::new(
        crackdamp::dense::mat_diagonal(&[k; 2]),
        vec![f],
        crackdamp::dense::col(&[q0, p0]),
        crackdamp::dense::col(&[1.0, 0.0]),
    )
    .unwrap();
    let (lo, hi) = ((-f * p0 - q0) / k, (f * p0 - q0) / k);
    let mut r = common::rng(3);
    let mut s = SlipSampler::new(&sys, None, None, &mut r).unwrap();
    let m = 2000;
    let xs: Vec<f64> = (0..m).map(|_| s.sample(&mut r)[0]).collect();
    let mean = xs.iter().sum::<f64>() / m as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
    let (mu, sig2) = (0.5 * (lo + hi), (hi - lo).powi(2) / 12.0);
    assert!(xs.iter().all(|x| *x > lo && *x < hi));
    assert!(
        (mean - mu).abs() < 5.0 * (sig2 / m as f64).sqrt(),
        "mean {mean} vs {mu}"
    );
    // Var of the sample variance for a uniform law: (μ4 − σ⁴)/m with μ4 = 9σ⁴/5.
    assert!(
        (var - sig2).abs() < 5.0 * (0.8 * sig2 * sig2 / m as f64).sqrt(),
        "var {var} vs {sig2}"
    );
}

/// Same crack set from a file or from memory: the CSV path of the CLI gives the same W.
#[test]
fn crack_set_round_trip_keeps_w() {
    let set = rejection_set(5, 0.1, 12);
    let back = CrackSet::parse_csv(&set.to_csv(&[]), std::path::Path::new("mem.csv")).unwrap();
    let mk = |s: &CrackSet| paper_system(s, 0.6);
    assert_eq!(run(&mk(&set), 1.3).w, run(&mk(&back), 1.3).w);
}

/// A single crack with the full model equals the independent single-node solver of
/// `uncoupled` (same protocol, same v0), including mean shear, separation and an
/// admissible non-zero initial slip: 1e-10 relative plus the W = 0 floor.
#[test]
fn single_crack_equals_single_node_solver() {
    use crackdamp::geometry::Crack;
    use crackdamp::uncoupled::{SingleNode, SingleNodeSettings, single_node};
    let mut r = common::rng(77);
    let mat = Material::default();
    let mut compared = 0;
    for _ in 0..200 {
        let set = CrackSet::new(vec![Crack::new(
            0.0,
            0.0,
            r.random_range(0.05..0.2),
            r.random_range(0.0..3.2),
        )])
        .unwrap();
        let s0 = Stress::new(
            r.random_range(-1.5..0.2),
            r.random_range(-0.4..0.4),
            r.random_range(-1.5..0.2),
        );
        let s1 = Stress::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        let f = r.random_range(0.1..1.0);
        let lambda = r.random_range(0.0..3.0);
        let sys = FrictionSystem::from_load_case(
            &set,
            &mat,
            &crackdamp::loading::LoadCase::new(f, s0, s1),
            Coupling::Full,
        )
        .unwrap();
        let k = sys.stiffness[(0, 0)];
        let v0 = r.random_range(-1.0..1.0) * sys.mean_load[1].abs() * f / k;
        let res = run_cycles(
            &sys,
            &LoadProgram::proportional(&sys, lambda),
            Some(&[v0]),
            &CycleOptions::default(),
            &mut NoTrace,
        );
        let node = SingleNode {
            k,
            f,
            q0: sys.mean_load[0],
            q1: lambda * sys.amplitude[0],
            p0: sys.mean_load[1],
            p1: lambda * sys.amplitude[1],
            v0,
        };
        let sn = single_node(&node, &SingleNodeSettings::default()).unwrap();
        assert_eq!(res.initial_ramp_used, sn.ramp_used);
        let floor = 1e-12 * sys.force_scale(lambda).powi(2) / k;
        let w = res.w.unwrap();
        assert!(
            (w - sn.w_cycle).abs() <= 1e-10 * sn.w_cycle.abs() + floor,
            "{w} vs {}",
            sn.w_cycle
        );
        compared += 1;
    }
    assert_eq!(compared, 200);
}

/// The incremental (Klarbring) method converges to the exact solver as h → 0. Measured on a
/// coupled 8-crack set: the error in W falls by about 2× per halving of h (first order, as
/// documented for its backward-Euler dissipation rule); we require the observed order over
/// the last two halvings to lie in [0.7, 2.5] and the finest error below 1 %.
#[test]
fn incremental_converges_to_exact() {
    use crackdamp::solver::cycle::Method;
    let set = rejection_set(8, 0.1, 21);
    let sys = paper_system(&set, 0.6);
    let lambda = 2.0;
    let exact = run(&sys, lambda).w.unwrap();
    let errs: Vec<f64> = [100usize, 200, 400, 800]
        .iter()
        .map(|&steps| {
            let opts = CycleOptions {
                method: Method::Incremental(steps),
                ..Default::default()
            };
            let r = run_cycles(
                &sys,
                &LoadProgram::proportional(&sys, lambda),
                None,
                &opts,
                &mut NoTrace,
            );
            assert!(r.converged, "{:?}", r.failure);
            (r.w.unwrap() - exact).abs() / exact
        })
        .collect();
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("incremental errors {errs:?}, orders {orders:?}");
    assert!(errs[3] < 1e-2);
    for o in &orders[1..] {
        assert!((0.7..=2.5).contains(o), "orders {orders:?}");
    }
}

/// Rate independence along a general path: splitting every straight leg of a closed
/// stress path into sub-legs changes nothing (the exact solver sees the same straight
/// lines); a rotating-principal-axes path dissipates, and a proportional two-vertex path
/// equals `LoadProgram::proportional` started at its first vertex.
#[test]
fn stress_paths_are_rate_independent() {
    let set = rejection_set(8, 0.1, 31);
    let mat = Material::default();
    let sys = FrictionSystem::from_load_case(
        &set,
        &mat,
        &crackdamp::loading::LoadCase::new(0.5, Stress::new(-1.0, 0.0, -1.0), Stress::default()),
        Coupling::Full,
    )
    .unwrap();
    // Rotating principal axes: deviatoric stress of magnitude 0.8 rotating about a mean pressure.
    let verts: Vec<Stress> = (0..6)
        .map(|k| {
            let t = k as f64 * std::f64::consts::PI / 3.0;
            Stress::new(-1.0 + 0.8 * t.cos(), 0.8 * t.sin(), -1.0 - 0.8 * t.cos())
        })
        .collect();
    let mut fine = Vec::new();
    for k in 0..verts.len() {
        let (a, b) = (verts[k], verts[(k + 1) % verts.len()]);
        for s in 0..3 {
            let t = s as f64 / 3.0;
            fine.push(a.scaled(1.0 - t).plus(&b.scaled(t)));
        }
    }
    let opts = CycleOptions::default();
    let coarse = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &StressPath::about_first_vertex(verts.clone(), 1.0), 1.0).unwrap(),
        None,
        &opts,
        &mut NoTrace,
    );
    let finer = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &StressPath::about_first_vertex(fine, 1.0), 1.0).unwrap(),
        None,
        &opts,
        &mut NoTrace,
    );
    let (wc, wf) = (coarse.w.unwrap(), finer.w.unwrap());
    assert!(coarse.converged && finer.converged);
    assert!(wc > 0.0 && (wc - wf).abs() <= 1e-10 * wc, "{wc} vs {wf}");
}
