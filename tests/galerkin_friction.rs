//! The higher-order model's frictional side: friction at the nodes of a crack
//! (`galerkin::nodes`) as a discrete Coulomb system (`GalerkinSystem`), against
//! independent truth: Eq. (44) for a single crack, the first-order model for one mode with
//! the moment projection, the closed frictionless solution, energy balance and the laws at
//! every event, and invariance under rotation and change of units.

mod common;

use crackdamp::dense::{Col, ColExt, MatExt, col};
use crackdamp::galerkin::{
    GalerkinOptions, GalerkinSystem, ModeChoice, Projection, crack_report, replay_steady_cycle,
};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, StressPath, run_cycles};
use crackdamp::solver::exact::ExactOptions;
use crackdamp::system::{Coupling, FrictionSystem};
use faer::linalg::solvers::Solve;

fn mat() -> Material {
    Material::new(1.0, 0.25, Plane::Strain).unwrap()
}

fn opts(m: usize, projection: Projection) -> GalerkinOptions {
    GalerkinOptions {
        modes: ModeChoice::Fixed(m),
        projection,
    }
}

fn run(sys: &FrictionSystem, lambda: f64) -> CycleResult {
    let program = LoadProgram::proportional(sys, lambda);
    let res = run_cycles(sys, &program, None, &CycleOptions::default(), &mut NoTrace);
    assert!(res.converged, "{:?}", res.status);
    res
}

/// A single crack under uniform remote stress: the traction is uniform, so the crack
/// slips as a whole (every node reaches the cone at the same load) and only mode 1 moves:
/// W equals Eq. (44) for every M. Loads cover the closed-slip, slip-separating and
/// shakedown branches.
///
/// Tolerance: 1e-10 relative to W (or `1e-12 Fs²/k` absolute for W = 0). The exact
/// solver integrates each piece exactly, and Eq. (44) is closed form; what differs is the
/// round-off of the node transform (a few ε per entry) and of events of M nodes that
/// coincide in exact arithmetic and are resolved together within the solver's 1e-12
/// window. Higher-mode amplitudes are compared with 1e-11 of the mode-1 amplitude, the
/// round-off of an M-term DST of equal terms.
#[test]
fn single_crack_any_modes_is_eq44() {
    let m = mat();
    let set = CrackSet::new(vec![Crack::new(0.3, -0.2, 0.7, 0.4)]).unwrap();
    let cases = [
        (
            LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
            1.5,
        ),
        (
            LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.3, 1.0, 0.8)),
            2.5,
        ),
        (
            LoadCase::new(0.3, Stress::new(-0.5, 0.2, -1.0), Stress::new(0.1, 0.7, -0.4)),
            1.0,
        ),
        (
            LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
            0.2,
        ),
    ];
    for (case, lambda) in cases {
        let want = crackdamp::uncoupled::dissipation(&set, &m, &case, lambda).unwrap();
        for modes in 1..=8 {
            for coupling in [Coupling::None, Coupling::Full] {
                let projection = if coupling == Coupling::Full {
                    Projection::Moment
                } else {
                    Projection::Galerkin
                };
                if coupling == Coupling::Full && modes > 1 {
                    continue; // a single crack has no coupling: Full = None
                }
                let gs = GalerkinSystem::from_load_case(&set, &m, &case, &opts(modes, projection), coupling)
                    .unwrap();
                assert_eq!(gs.n_nodes(), modes);
                let res = run(&gs.system, lambda);
                let w = res.w.unwrap();
                let program = LoadProgram::proportional(&gs.system, lambda);
                let fs = program.force_scale();
                let zero = 1e-12 * fs * fs / gs.system.k_scale();
                assert!(
                    (w - want.w_total).abs() <= 1e-10 * want.w_total + zero,
                    "M = {modes}, λ = {lambda}: W = {w}, Eq. 44 = {}",
                    want.w_total
                );
                let c = gs.amplitudes(&res.state_at_g1);
                let t = gs.n_nodes();
                for half in [0, t] {
                    let c1 = c[half].abs();
                    for n in 1..modes {
                        assert!(
                            c[half + n].abs() <= 1e-11 * c1.max(fs / gs.system.k_scale()),
                            "M = {modes}: c = {c:?}"
                        );
                    }
                }
                let rep = crack_report(&gs, &program, &res, &ExactOptions::default()).unwrap();
                assert!(rep.steady_cycle_replayed);
                assert!(
                    rep.partial_slip_cracks.is_empty(),
                    "{:?}",
                    rep.partial_slip_cracks
                );
                assert!((rep.per_crack[0] - w).abs() <= 1e-12 * w.abs() + zero);
                assert_eq!(rep.modes, vec![modes]);
            }
        }
    }
}

/// One mode per crack with the moment projection is the first-order model exactly: the
/// node system is the first-order system in other units (Δ = (4/π) v, f = (π/4) F), so
/// W, β, the per-crack W_j and the event count agree. Tolerance 1e-10 relative: the
/// factor π/4 rounds every entry once (1 ulp); the exact solver's decisions are relative
/// to the problem's own scales, so the event sequence is the same and only round-off of
/// O(events) operations separates the two W.
#[test]
fn moment_one_mode_is_first_order() {
    let m = mat();
    let set = crackdamp::samples::rejection_set(12, 0.1, 7);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    for lambda in [0.8, 1.5, 3.0] {
        let fo = FrictionSystem::from_load_case(&set, &m, &case, Coupling::Full).unwrap();
        let gs =
            GalerkinSystem::from_load_case(&set, &m, &case, &opts(1, Projection::Moment), Coupling::Full)
                .unwrap();
        let a = run(&fo, lambda);
        let b = run(&gs.system, lambda);
        let (wa, wb) = (a.w.unwrap(), b.w.unwrap());
        assert!(
            (wa - wb).abs() <= 1e-10 * wa.abs().max(1e-300),
            "λ = {lambda}: {wa} vs {wb}"
        );
        assert_eq!(a.beta, b.beta);
        assert_eq!(a.events, b.events);
        assert_eq!(a.cycles, b.cycles);
        let program = LoadProgram::proportional(&gs.system, lambda);
        let rep = crack_report(&gs, &program, &b, &ExactOptions::default()).unwrap();
        assert_eq!(rep.beta, a.beta);
        for (x, y) in rep.per_crack.iter().zip(&a.node_dissipation) {
            assert!((x - y).abs() <= 1e-10 * wa.abs());
        }
        // Mean jumps: the first-order state.
        let (v, w) = gs.mean_jumps(&b.state_at_g1);
        let n = set.len();
        let scale = program.force_scale() / gs.system.k_scale();
        for j in 0..n {
            assert!((v[j] - a.state_at_g1[j]).abs() <= 1e-10 * scale);
            assert!((w[j] - a.state_at_g1[n + j]).abs() <= 1e-10 * scale);
        }
    }
}

/// f = 0 with compressive mean stress and a small amplitude: every node stays closed
/// and slides freely, so the steady state at g = 1 is the closed frictionless solution
/// `K_vv Δ_v = −Q^ext`, `Δ_w = 0` (a linear solve of the node system's slip block), and
/// W = 0 (f = 0 dissipates nothing). Tolerance 1e-10 × Fs/k: a dense solve of a well
/// conditioned SPD block against the event solver's exact pieces.
#[test]
fn frictionless_closed_solution() {
    let m = mat();
    let set = crackdamp::samples::rejection_set(8, 0.08, 3);
    let case = LoadCase::new(0.0, Stress::new(-1.0, 0.1, -1.2), Stress::new(0.1, 0.4, -0.1));
    let systems = [
        GalerkinSystem::from_load_case(&set, &m, &case, &opts(1, Projection::Moment), Coupling::Full)
            .unwrap(),
        GalerkinSystem::from_load_case(&set, &m, &case, &opts(5, Projection::Galerkin), Coupling::None)
            .unwrap(),
    ];
    let lambda = 1.0;
    for gs in &systems {
        let res = run(&gs.system, lambda);
        let t = gs.n_nodes();
        let program = LoadProgram::proportional(&gs.system, lambda);
        let f1 = &program.vertices[0].1;
        let kvv = gs.system.stiffness.submatrix(0, 0, t, t).to_owned();
        let rhs = Col::<f64>::from_fn(t, |i| -f1[i]);
        let dv = kvv.llt(faer::Side::Lower).unwrap().solve(&rhs);
        let scale = program.force_scale() / gs.system.k_scale();
        for i in 0..t {
            assert!((res.state_at_g1[i] - dv[i]).abs() <= 1e-10 * scale, "node {i}");
            assert!(res.state_at_g1[t + i].abs() <= 1e-12 * scale);
        }
        assert!(res.w.unwrap().abs() <= 1e-12 * program.force_scale().powi(2) / gs.system.k_scale());
    }
}

/// Energy balance on every piece of the steady cycle, and the laws (15)–(20) at every
/// node at every event. On a piece the loads `F` and the state `x` are affine in the load
/// parameter, so the work of the loads `−∫F·dx = −(F_a + F_b)/2 · Δx` is exact; it must
/// equal the dissipation increment plus the change of `½ xᵀKx` (R·dx = Q·dv, since
/// P dw = 0 on every piece). Tolerance `1e-9 Fs²/k` per piece: every term is exact up to
/// round-off of O(T) products of size ≤ Fs²/k each; the laws to `1e-9` of the force and
/// displacement scales (the solver's gap tolerance is 1e-10).
#[test]
fn energy_balance_and_laws_at_every_event() {
    let m = mat();
    let single = CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, 0.6)]).unwrap();
    let set = crackdamp::samples::rejection_set(10, 0.1, 11);
    let echelon = CrackSet::new(vec![
        Crack::new(0.0, 0.0, 1.0, 0.0),
        Crack::new(1.5, 0.5, 1.0, 0.0),
    ])
    .unwrap();
    let case = LoadCase::new(0.5, Stress::new(-1.0, 0.0, -0.6), Stress::new(0.5, 1.0, 0.6));
    let systems = [
        GalerkinSystem::from_load_case(&single, &m, &case, &opts(6, Projection::Galerkin), Coupling::None)
            .unwrap(),
        GalerkinSystem::from_load_case(&set, &m, &case, &opts(1, Projection::Moment), Coupling::Full)
            .unwrap(),
        GalerkinSystem::from_load_case(&set, &m, &case, &opts(3, Projection::Galerkin), Coupling::None)
            .unwrap(),
        // Coupled modes with partial slip (an echelon pair), and a coupled set.
        GalerkinSystem::from_load_case(
            &echelon,
            &m,
            &case,
            &opts(6, Projection::Galerkin),
            Coupling::Full,
        )
        .unwrap(),
        GalerkinSystem::from_load_case(&set, &m, &case, &opts(4, Projection::Galerkin), Coupling::Full)
            .unwrap(),
    ];
    for gs in &systems {
        let lambda = 1.5;
        let sys = &gs.system;
        let res = run(sys, lambda);
        let program = LoadProgram::proportional(sys, lambda);
        let trace = replay_steady_cycle(sys, &program, &res.state_at_g1, &ExactOptions::default()).unwrap();
        let fs = program.force_scale();
        let k = sys.k_scale();
        let t = sys.n();
        let energy = |x: &Col<f64>| 0.5 * x.dot(&sys.stiffness.mul_vec(x));
        let mut pieces = 0;
        let mut d_total = 0.0;
        for seg in &trace {
            let fa = col(&seg.fa);
            let fb = col(&seg.fb);
            let mut x_prev = col(&seg.start);
            let mut f_prev = fa.clone();
            let mut diss_prev: Option<f64> = None;
            for row in &seg.rows {
                let s = (row.g - seg.ga) / (seg.gb - seg.ga);
                let f_here = &fa + (&fb - &fa) * s;
                let x = col(&row.x);
                let dx = &x - &x_prev;
                let work = -0.5 * (&f_prev + &f_here).dot(&dx);
                // The row's dissipation is cumulative over the replay.
                let d_piece = row.dissipation - diss_prev.unwrap_or(d_total);
                let du = energy(&x) - energy(&x_prev);
                assert!(
                    (work - d_piece - du).abs() <= 1e-9 * fs * fs / k,
                    "piece at g = {}: work {work}, dissipation {d_piece}, ΔU {du}",
                    row.g
                );
                assert!(d_piece >= -1e-9 * fs * fs / k);
                // The laws at this event, from the recorded forces.
                for j in 0..t {
                    let (q, p, w) = (row.forces[j], row.forces[t + j], row.x[t + j]);
                    assert!(w >= -1e-9 * fs / k && p >= -1e-9 * fs, "node {j}: w {w}, P {p}");
                    assert!(w * p.max(0.0) <= 1e-9 * fs * fs / k, "node {j}: wP = {}", w * p);
                    assert!(
                        q.abs() <= sys.friction[j] * p.max(0.0) + 1e-9 * fs,
                        "node {j}: Q {q}, P {p}"
                    );
                }
                diss_prev = Some(row.dissipation);
                x_prev = x;
                f_prev = f_here;
                pieces += 1;
            }
            if let Some(d) = diss_prev {
                d_total = d;
            }
        }
        assert!(pieces > 2);
        // The replay is the steady cycle: its dissipation is the run's W.
        let w = res.w.unwrap();
        assert!(
            (d_total - w).abs() <= 1e-9 * w.abs().max(fs * fs / k * 1e-3),
            "{d_total} vs {w}"
        );
    }
}

/// Rotating the crack set and the stresses together, and changing units (lengths × L,
/// μ × G, p0 × P), leave W* and β unchanged. Tolerance 1e-9 relative: the rotated
/// geometry changes every input by round-off and the exact solver's decisions are all
/// relative to the problem's scales, so only O(events) round-off separates the runs.
#[test]
fn rotation_and_units_invariance() {
    let set = crackdamp::samples::rejection_set(8, 0.1, 5);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.2, -0.8), Stress::new(0.3, 1.0, -0.2));
    let lambda = 1.5;
    let m = mat();
    let w_star = |set: &CrackSet, mat: &Material, case: &LoadCase, o: &GalerkinOptions, c: Coupling| {
        let gs = GalerkinSystem::from_load_case(set, mat, case, o, c).unwrap();
        let res = run(&gs.system, lambda);
        let program = LoadProgram::proportional(&gs.system, lambda);
        let rep = crack_report(&gs, &program, &res, &ExactOptions::default()).unwrap();
        (mat.w_star(res.w.unwrap(), case.p0, set.mean_a()), rep.beta)
    };
    for (o, c) in [
        (opts(1, Projection::Moment), Coupling::Full),
        (opts(4, Projection::Galerkin), Coupling::None),
        (opts(4, Projection::Galerkin), Coupling::Full),
    ] {
        let (w0, b0) = w_star(&set, &m, &case, &o, c);
        let th = 0.7;
        let rot = set.transformed(th, 0.3, -0.1).unwrap();
        let rcase = LoadCase::new(case.friction, case.s0.rotated(th), case.s1.rotated(th)).with_p0(case.p0);
        let (w1, b1) = w_star(&rot, &m, &rcase, &o, c);
        assert!((w1 / w0 - 1.0).abs() < 1e-9, "rotation: {w0} vs {w1}");
        assert_eq!(b0, b1);
        let (l, g, p) = (1e3, 7e9, 2.5e6);
        let scaled = CrackSet::new(
            set.cracks()
                .iter()
                .map(|c| Crack::new(c.x * l, c.y * l, c.a * l, c.phi))
                .collect(),
        )
        .unwrap();
        let sm = Material::new(g, 0.25, Plane::Strain).unwrap();
        let scase = case.with_p0(p);
        let (w2, b2) = w_star(&scaled, &sm, &scase, &o, c);
        assert!((w2 / w0 - 1.0).abs() < 1e-9, "units: {w0} vs {w2}");
        assert_eq!(b0, b2);
    }
}

/// A stress path through `S0 ± S1` about `S0` is proportional loading: the node loads of
/// the path's vertices go through the same transform, so the runs agree to round-off
/// (1e-12 relative: the vertex forces are the same sums in another order).
#[test]
fn stress_path_in_node_forces() {
    let m = mat();
    let set = crackdamp::samples::rejection_set(6, 0.1, 2);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.3));
    let gs = GalerkinSystem::from_load_case(&set, &m, &case, &opts(3, Projection::Galerkin), Coupling::None)
        .unwrap();
    let lambda = 1.3;
    let path = StressPath::about(case.s0, &[case.s1, case.s1.scaled(-1.0)], case.p0);
    let prog = gs.stress_path(&set, &path, lambda).unwrap();
    let prop = LoadProgram::proportional(&gs.system, lambda);
    for (a, b) in prog.vertices.iter().zip(&prop.vertices) {
        assert!((&a.1 - &b.1).amax() <= 1e-12 * prop.force_scale());
    }
    let o = CycleOptions::default();
    let a = run_cycles(&gs.system, &prog, None, &o, &mut NoTrace);
    let b = run_cycles(&gs.system, &prop, None, &o, &mut NoTrace);
    assert!((a.w.unwrap() - b.w.unwrap()).abs() <= 1e-12 * b.w.unwrap().abs());
}
