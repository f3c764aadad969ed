//! Convergence of the higher-order frictional model in the number of modes.

use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem, ModeChoice, Projection, crack_report};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::solver::exact::ExactOptions;
use crackdamp::system::{Coupling, FrictionSystem};

fn mat() -> Material {
    Material::new(1.0, 0.25, Plane::Strain).unwrap()
}

struct Run {
    w_star: f64,
    beta: f64,
    partial: Vec<(usize, f64)>,
}

fn run_model(set: &CrackSet, case: &LoadCase, lambda: f64, modes: Option<usize>) -> Run {
    let m = mat();
    let sys = match modes {
        None => FrictionSystem::from_load_case(set, &m, case, Coupling::Full).unwrap(),
        Some(k) => {
            let o = GalerkinOptions {
                modes: ModeChoice::Fixed(k),
                projection: Projection::Galerkin,
            };
            GalerkinSystem::from_load_case(set, &m, case, &o, Coupling::Full)
                .unwrap()
                .system
        }
    };
    let program = LoadProgram::proportional(&sys, lambda);
    let res = run_cycles(&sys, &program, None, &CycleOptions::default(), &mut NoTrace);
    assert!(
        res.converged && res.unverified_events == 0,
        "{:?} {}",
        res.status,
        res.unverified_events
    );
    let mut partial = Vec::new();
    let mut beta = res.beta;
    if let Some(k) = modes {
        let o = GalerkinOptions {
            modes: ModeChoice::Fixed(k),
            projection: Projection::Galerkin,
        };
        let gs = GalerkinSystem::from_load_case(set, &m, case, &o, Coupling::Full).unwrap();
        let rep = crack_report(&gs, &program, &res, &ExactOptions::default()).unwrap();
        partial = rep
            .partial_slip_cracks
            .iter()
            .map(|c| (c.crack, c.fraction))
            .collect();
        beta = rep.beta;
    }
    Run {
        w_star: m.w_star(res.w.unwrap(), case.p0, set.mean_a()),
        beta,
        partial,
    }
}

fn pair(dx: f64, dy: f64, phi: f64) -> CrackSet {
    CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, phi), Crack::new(dx, dy, 1.0, phi)]).unwrap()
}

/// Relative differences `|W*_M / W*_16 − 1|` for M = 1, 2, 4, 8 and the run at M = 16.
fn errors(set: &CrackSet, case: &LoadCase, lambda: f64) -> ([f64; 4], Run) {
    let reference = run_model(set, case, lambda, Some(16));
    let mut e = [0.0; 4];
    for (k, m) in [1, 2, 4, 8].into_iter().enumerate() {
        e[k] = (run_model(set, case, lambda, Some(m)).w_star / reference.w_star - 1.0).abs();
    }
    (e, reference)
}

/// Convergence of W in M on a stacked pair (spacing a) and an echelon pair (offset
/// 1.5a, 0.5a), both with partial slip at the nodes (part of each crack sticks while
/// the rest slips for 5–20 % of the cycle). Observed (f = 0.6, S0 = −(1, 0, 1),
/// S1 = (0, 1, 0)), error against M = 16:
/// - stacked, λ = 0.8: 6e-3, 9e-4, 1.3e-6, 2.7e-9 at M = 1, 2, 4, 8 — faster than
///   algebraic, about three decades per doubling from M = 2;
/// - echelon, λ = 0.8: 6e-3, 1.2e-3, 2.8e-4, 7.5e-6 — about one decade per doubling at
///   first, then faster: the slip–stick front moves between nodes, and point friction
///   resolves it to the node spacing `O(1/M)`, so the rate is algebraic where the front
///   matters (W itself is a smooth integral of it and converges faster than the front).
///
/// Asserted: the error falls from M = 2 to 4 to 8 and is below 1e-5 at M = 8 (echelon's
/// 7.5e-6 observed; stacked far below), and both pairs show partial slip at M = 16.
#[test]
fn dissipation_converges_in_modes() {
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    for (name, set) in [("stacked", pair(0.0, 1.0, 0.0)), ("echelon", pair(1.5, 0.5, 0.0))] {
        for lambda in [0.8, 1.2] {
            let (e, reference) = errors(&set, &case, lambda);
            assert!(
                e[2] < e[1] && e[3] < e[2] && e[3] < 1e-5,
                "{name}, λ = {lambda}: {e:?}"
            );
            assert_eq!(reference.beta, 1.0);
            assert_eq!(reference.partial.len(), 2, "{name}: {:?}", reference.partial);
            for (_, f) in &reference.partial {
                assert!(*f > 0.03 && *f < 0.5, "{name}: partial slip fraction {f}");
            }
        }
    }
}

/// The first-order model's error on W against the converged model, the issue's
/// collinear pair with gap 0.2a: W*_first-order / W*_converged − 1 = 1.75 % (two digits,
/// so ±0.05 %); observed 1.746 % at λ = 0.8, 1.2 and 2 (the pair slips wholly, so the
/// ratio hardly depends on λ). Stacked pair (spacing a): −2.1 %, −1.5 %, −0.4 % at
/// λ = 0.8, 1.2, 2 (printed, not asserted: a sanity check only).
#[test]
fn first_order_error_on_collinear_pair() {
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let set = pair(2.2, 0.0, 0.0);
    for lambda in [0.8, 1.2, 2.0] {
        let fo = run_model(&set, &case, lambda, None);
        let conv = run_model(&set, &case, lambda, Some(16));
        let d = fo.w_star / conv.w_star - 1.0;
        assert!((d - 0.0175).abs() < 5e-4, "λ = {lambda}: {d}");
        assert!(conv.partial.is_empty());
    }
    let set = pair(0.0, 1.0, 0.0);
    for lambda in [0.8, 1.2, 2.0] {
        let fo = run_model(&set, &case, lambda, None);
        let conv = run_model(&set, &case, lambda, Some(16));
        println!(
            "stacked, λ = {lambda}: {:+.3} %",
            100.0 * (fo.w_star / conv.w_star - 1.0)
        );
    }
}
