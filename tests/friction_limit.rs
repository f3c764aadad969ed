//! Large friction coefficients in the exact solver, on the population of
//! `crackdamp generate --n 10 --mean-a 0.1` under S0 = (−1, 0, −1), S1 = (0, 1, 0), λ = 1.5.
//!
//! A large f means "stick": once the transient is over every closed crack sticks and every
//! open one carries no force, so the steady W is 0 (with all slips frozen the state is a
//! function of g, and a crack's shear when it reopens equals its shear when it closed, 0).
//! Only the first opening of a crack that carries shear dissipates. Beyond a critical f the
//! quasi-static rate problem has no solution at all (slipping one crack lowers its own
//! normal force through an open neighbour faster than f⁻¹ times its shear stiffness can
//! compensate: `M = K_Qv/f − K_Pv < 0`, `q < 0`); that is reported, never hidden.

use crackdamp::dense::{Col, ColExt};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{DEFAULT_SEED, PopulationSpec, generate};
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, run_cycles};
use crackdamp::solver::{NodeState, SegmentFailure, TraceRow};
use crackdamp::system::{Coupling, FrictionSystem};

const LAMBDA: f64 = 1.5;

fn system(f: f64) -> FrictionSystem {
    let spec = PopulationSpec {
        n: 10,
        mean_a: 0.1,
        ..PopulationSpec::default()
    };
    let set = generate(&spec, DEFAULT_SEED).unwrap().set;
    let case = LoadCase::new(f, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap()
}

fn traced(sys: &FrictionSystem) -> (Vec<TraceRow>, CycleResult) {
    let mut rows: Vec<TraceRow> = Vec::new();
    let program = LoadProgram::proportional(sys, LAMBDA);
    let res = run_cycles(sys, &program, None, &CycleOptions::default(), &mut rows);
    (rows, res)
}

fn energy(sys: &FrictionSystem, g: f64, x: &Col<f64>) -> f64 {
    0.5 * x.dot(&(&sys.stiffness * x)) + (&sys.mean_load + &sys.amplitude * (LAMBDA * g)).dot(x)
}

/// Every recorded event satisfies the laws (15)–(20) and the energy balance of its piece.
/// Laws to 1e-9 of the force scale (the solver's boundary tolerance is 1e-10); the friction
/// cone as `(|Q| − fP)/max(1, f)`, the form in which the solver resolves it for any f.
/// Energy: dissipation = λ∫F1·x dg − ΔU per piece (exact for affine x), to 1e-11 of
/// (force scale)²/k, the round-off of those products.
fn check_laws_and_energy(sys: &FrictionSystem, rows: &[TraceRow]) {
    let n = sys.n();
    let tf = 1e-9 * sys.force_scale(LAMBDA);
    let tx = tf / sys.k_scale();
    let escale = sys.force_scale(LAMBDA).powi(2) / sys.k_scale();
    let mut prev: Option<&TraceRow> = None;
    for r in rows {
        let x = crackdamp::dense::col(&r.x.clone());
        for j in 0..n {
            let f = sys.friction[j];
            let phi = f.max(1.0);
            let (q, p, v, w) = (r.forces[j], r.forces[n + j], r.x[j], r.x[n + j]);
            assert!(w >= -tx && p >= -tf, "g {}: node {j} w {w} P {p}", r.g);
            assert!((q.abs() - f * p) / phi <= tf, "g {}: node {j} |Q| {q} > fP", r.g);
            if w > tx {
                assert!(
                    p.abs() <= tf && q.abs() <= tf,
                    "g {}: open node {j} carries force",
                    r.g
                );
            }
            if let Some(pr) = prev {
                let dv = v - pr.x[j];
                match r.states[j] {
                    NodeState::SlipPos => assert!(dv >= -tx && (q + f * p).abs() / phi <= tf),
                    NodeState::SlipNeg => assert!(dv <= tx && (q - f * p).abs() / phi <= tf),
                    NodeState::Stick => assert!(dv.abs() <= tx && (w - pr.x[n + j]).abs() <= tx),
                    NodeState::Open => assert!(p.abs() <= tf && q.abs() <= tf),
                }
            }
        }
        if let Some(pr) = prev {
            let px = crackdamp::dense::col(&pr.x.clone());
            let work = LAMBDA * sys.amplitude.dot(&(&px + &x)) * 0.5 * (r.g - pr.g);
            let du = energy(sys, r.g, &x) - energy(sys, pr.g, &px);
            let d = r.dissipation - pr.dissipation;
            assert!(
                (d - (work - du)).abs() <= 1e-11 * escale,
                "g {}: {d} vs {}",
                r.g,
                work - du
            );
            assert!(d >= -1e-13 * escale, "negative dissipation {d}");
        }
        prev = Some(r);
    }
}

/// f = 1, 10, 1e3, 3e4 converge with proven-unique rates, the laws and the energy balance
/// hold at every event, and the steady W is 0 for f ≥ 10. Before, every f ≥ 1 ended
/// `no_rate_solution` at node 6: Lemke ray-terminated on a solvable apex rate problem.
/// "W = 0": |W*| ≤ 1e-12, W* = W μ/((κ+1) p0² ā²); at f = 1 the same set has W* ≈ 8.6, and
/// the observed |W*| for f ≥ 10 is ≈ 1e-17 (round-off of a few events' products).
#[test]
fn large_friction_converges_and_shakes_down() {
    let mat = Material::default();
    let mut w_star = Vec::new();
    for f in [1.0, 10.0, 1e3, 3e4] {
        let sys = system(f);
        let (rows, res) = traced(&sys);
        assert!(res.converged, "f = {f}: {:?}", res.failure);
        assert_eq!(res.unverified_events, 0, "f = {f}");
        check_laws_and_energy(&sys, &rows);
        let w = mat.w_star(res.w.unwrap(), 1.0, 0.1);
        w_star.push(w);
    }
    assert!(w_star[0] > 1.0, "f = 1 dissipates: W* = {}", w_star[0]);
    for (f, w) in [10.0, 1e3, 3e4].iter().zip(&w_star[1..]) {
        assert!(w.abs() <= 1e-12 * w_star[0], "f = {f}: W* = {w}");
    }
}

/// Beyond f ≈ 4e4 the rate problem at g ≈ 0.795 has no solution (node 0 closed at
/// P = |Q|/f with node 6 open: its 1×1 LCP has q < 0 and M < 0, so neither stick nor slip
/// is admissible). The run must say so (`no_rate_solution` naming node 0), never converge
/// or loop: before, f = 1e300 lost P = |Q|/f to round-off and hit the event limit.
#[test]
fn huge_friction_reports_the_missing_rate_solution() {
    for f in [1e5, 1e300] {
        let sys = system(f);
        let (rows, res) = traced(&sys);
        assert!(!res.converged, "f = {f}");
        match &res.failure {
            Some(SegmentFailure::NoRateSolution { nodes, g }) => {
                assert_eq!(nodes, &vec![0], "f = {f}");
                assert!((g - 0.795).abs() < 1e-3, "f = {f}: g = {g}");
            }
            other => panic!("f = {f}: {other:?}"),
        }
        check_laws_and_energy(&sys, &rows);
    }
}
