//! The large-N method on the higher-order model's node system
//! (`galerkin::run_galerkin_large`) against independent truth: the dense exact event
//! solver on the same node system, Eq. (44) for a single crack at any number of modes,
//! and the energy balance of the steady cycle.

mod common;

use crackdamp::galerkin::{GALERKIN_NEAR_FACTOR, GalerkinLarge, galerkin_dense_operator, run_galerkin_large};
use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem, ModeChoice, Projection};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::large_n::{DenseNodeOperator, LargeOptions};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::Coupling;
use std::time::Instant;

fn case() -> LoadCase {
    LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0))
}

fn system(set: &CrackSet, modes: ModeChoice, case: &LoadCase) -> GalerkinSystem {
    let opts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    GalerkinSystem::from_load_case(set, &Material::default(), case, &opts, Coupling::Full).unwrap()
}

fn large(
    set: &CrackSet,
    gs: &GalerkinSystem,
    lambda: f64,
    opts: &LargeOptions,
    modes: ModeChoice,
) -> GalerkinLarge {
    let op = galerkin_dense_operator(gs, set, GALERKIN_NEAR_FACTOR).unwrap();
    let program = LoadProgram::proportional(&gs.system, lambda);
    let r = run_galerkin_large(gs, &op, &program, None, opts, modes).unwrap();
    assert!(r.large.cycle.converged, "{:?}", r.large.cycle.failure);
    r
}

fn population(n: usize, mean_a: f64, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a,
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

/// The node stiffness of the higher-order model has the diagonal form the large-N
/// evolution needs (A_jj = C_jj, B_jj = D_jj = 0 to 1e-12 relative, checked by
/// `DenseNodeOperator::from_dense`). Its k_j are observed equal for every node of every
/// M (the diagonal of `S⁻¹ diag(k n) S⁻¹`), to round-off (1e-13 relative here).
#[test]
fn galerkin_node_stiffness_has_the_diagonal_form() {
    use crackdamp::large_n::NodeOperator;
    let set = population(12, 0.05, 3);
    let gs = system(&set, ModeChoice::Auto { tol: 1e-6 }, &case());
    let op = DenseNodeOperator::from_dense(&gs.system.stiffness).unwrap();
    let k0 = op.diag(0);
    for j in 0..op.n() {
        assert!(
            (op.diag(j) / k0 - 1.0).abs() < 1e-13,
            "node {j}: {} vs {k0}",
            op.diag(j)
        );
    }
    assert!(gs.layout.all_modes().iter().any(|&m| m > 1));
}

/// A single crack under uniform remote stress slips as a whole at every M, so W is
/// Eq. (44) (the dense exact run of the same node system is Eq. 44 to 1e-10, tests/
/// galerkin_friction.rs). With one mode the node is uncoupled and node_step integrates
/// it exactly whatever the step size: tolerance 1e-9 relative (the Gauss–Seidel
/// tolerance, 1e-7 × force scale on the moves, enters the dissipation at second order,
/// plus round-off). With M > 1 the nodes of the crack are coupled and all reach the cone
/// at the same load inside a step, so the environment of each is piecewise linear, not
/// linear, in that step: the error is the step error of the method, measured 7.9e-4
/// (M = 3) and 1.2e-3 (M = 8) at 16 steps per segment and 2.4e-6, 7.4e-6 at 128 (faster
/// than second order in the step); the test requires below 1.5e-3 at 16 steps and a
/// second-order fall (64×) from 16 to 128 steps.
#[test]
fn single_crack_any_modes_matches_exact() {
    let set = CrackSet::new(vec![Crack::new(0.3, -0.2, 0.7, 0.4)]).unwrap();
    for m in [1, 3, 8] {
        let modes = ModeChoice::Fixed(m);
        let gs = system(&set, modes, &case());
        let program = LoadProgram::proportional(&gs.system, 1.5);
        let exact = run_cycles(&gs.system, &program, None, &CycleOptions::default(), &mut NoTrace);
        let we = exact.w.unwrap();
        let mut errs = Vec::new();
        for steps in [16, 128] {
            let opts = LargeOptions {
                steps,
                ..Default::default()
            };
            let r = large(&set, &gs, 1.5, &opts, modes);
            let w = r.large.cycle.w.unwrap();
            let wj: f64 = r.crack_level.per_crack.w.iter().sum();
            assert!((wj / w - 1.0).abs() < 1e-12);
            errs.push((w / we - 1.0).abs());
        }
        eprintln!("M = {m}: relative W error at 16 and 128 steps {errs:?}");
        if m == 1 {
            assert!(errs.iter().all(|e| *e < 1e-9), "M = 1: {errs:?}");
        } else {
            assert!(errs[0] < 1.5e-3 && errs[1] < errs[0] / 64.0, "M = {m}: {errs:?}");
        }
    }
}

/// Small coupled sets (N = 10–30, modes auto and fixed M = 4): the large-N W against the
/// dense exact solver on the same node system. The large-N error is the step error of
/// the coupled environment (neighbours changing state within a step): measured −1.4e-3
/// at 16 steps per segment on an N = 100, I ≈ 0.5 set and falling about 3× per doubling
/// of the steps; at 64 steps the tolerance is 2e-3, above the measured errors of these
/// sets (listed by the test's output) with a margin for the partial-slip events the
/// higher-order model has many more of than the first-order one.
#[test]
fn small_sets_match_the_exact_solver() {
    let opts = LargeOptions {
        steps: 64,
        ..Default::default()
    };
    for (n, mean_a, seed, modes) in [
        (10, 0.08, 1, ModeChoice::Auto { tol: 1e-6 }),
        (20, 0.06, 2, ModeChoice::Fixed(4)),
        (30, 0.05, 3, ModeChoice::Auto { tol: 1e-6 }),
    ] {
        let set = population(n, mean_a, seed);
        let gs = system(&set, modes, &case());
        let program = LoadProgram::proportional(&gs.system, 5.0);
        let exact = run_cycles(&gs.system, &program, None, &CycleOptions::default(), &mut NoTrace);
        assert!(exact.converged);
        let we = exact.w.unwrap();
        let r = large(&set, &gs, 5.0, &opts, modes);
        let w = r.large.cycle.w.unwrap();
        let rel = w / we - 1.0;
        eprintln!(
            "N = {n}, {} nodes: large-N W = {w}, exact {we}, relative {rel:e}",
            gs.n_nodes()
        );
        assert!(rel.abs() < 2e-3, "N = {n}: relative error {rel:e}");
        // Per-crack W sums to W (0-tolerance up to the summation order: 1e-12).
        let wj: f64 = r.crack_level.per_crack.w.iter().sum();
        assert!((wj / w - 1.0).abs() < 1e-12);
        assert_eq!(r.crack_level.modes, gs.layout.all_modes());
    }
}

/// Timing probe on the N = 100 population of the benchmarks (not a test of truth).
#[test]
#[ignore]
fn probe_n100() {
    let set = population(100, 0.02, 1);
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let t = Instant::now();
    let gs = system(&set, modes, &case());
    let tb = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let nf: f64 = std::env::var("NEAR")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(GALERKIN_NEAR_FACTOR);
    let op = galerkin_dense_operator(&gs, &set, nf).unwrap();
    let to = t.elapsed().as_secs_f64();
    let steps: usize = std::env::var("STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    let opts = LargeOptions {
        steps,
        ..Default::default()
    };
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let t = Instant::now();
    let r = run_galerkin_large(&gs, &op, &program, None, &opts, modes).unwrap();
    let ts = t.elapsed().as_secs_f64();
    let l = &r.large;
    eprintln!(
        "nodes {} build {tb:.3}s op {to:.3}s run {ts:.3}s (solve {:.3}s) W {:?} cycles {} steps {} sweeps {} node_solves {}",
        gs.n_nodes(),
        l.solve_seconds,
        l.cycle.w,
        l.cycle.cycles,
        l.steps,
        l.sweeps,
        l.node_solves
    );
    eprintln!(
        "near pairs/node {} fmm evals {} far extra {} unconverged {} max disc {:e}",
        l.near_pairs_per_crack,
        l.fmm_evaluations,
        l.far_iterations_extra,
        l.far_unconverged_blocks,
        l.max_far_discrepancy
    );
}

/// The sparse node operator (`galerkin::sparse`, default eps 0.1) on a coupled set:
/// the large-N W against the dense exact solver. Beyond the step error of the dense
/// node operator runs above, the sparse operator's coefficients are within
/// `eps k a_i a_j / r²` of the dense ones; the test requires the same 2e-3 at 64 steps
/// (the measured difference is printed).
#[test]
fn sparse_operator_matches_the_exact_solver() {
    use crackdamp::galerkin::galerkin_sparse_system;
    use crackdamp::galerkin::sparse::GalerkinSparseOptions;
    let opts = LargeOptions {
        steps: 64,
        ..Default::default()
    };
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let set = population(30, 0.05, 3);
    let gs = system(&set, modes, &case());
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let exact = run_cycles(&gs.system, &program, None, &CycleOptions::default(), &mut NoTrace);
    let we = exact.w.unwrap();
    let gopts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    let (light, op) = galerkin_sparse_system(
        &set,
        &Material::default(),
        &case(),
        &gopts,
        &GalerkinSparseOptions::default(),
    )
    .unwrap();
    assert_eq!(light.layout, gs.layout);
    let program = LoadProgram::proportional(&light.system, 5.0);
    let r = run_galerkin_large(&light, &op, &program, None, &opts, modes).unwrap();
    assert!(r.large.cycle.converged);
    let w = r.large.cycle.w.unwrap();
    let rel = w / we - 1.0;
    eprintln!(
        "sparse node operator, {} nodes: W = {w}, exact {we}, relative {rel:e}",
        gs.n_nodes()
    );
    assert!(rel.abs() < 2e-3, "relative error {rel:e}");
}

/// Timing probe at N = 1000 (I ≈ 0.47, ā = 0.00632, seed 1) on the sparse node operator
/// (not a test of truth).
#[test]
#[ignore]
fn probe_sparse_n1000() {
    use crackdamp::galerkin::galerkin_sparse_system;
    use crackdamp::galerkin::sparse::GalerkinSparseOptions;
    let n: usize = std::env::var("GKLN_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let set = population(n, 0.02 * (100.0 / n as f64).sqrt(), 1);
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let gopts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    let t = Instant::now();
    let (gs, op) = galerkin_sparse_system(
        &set,
        &Material::default(),
        &case(),
        &gopts,
        &GalerkinSparseOptions::default(),
    )
    .unwrap();
    let tb = t.elapsed().as_secs_f64();
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let t = Instant::now();
    let r = run_galerkin_large(&gs, &op, &program, None, &LargeOptions::default(), modes).unwrap();
    let ts = t.elapsed().as_secs_f64();
    let l = &r.large;
    eprintln!(
        "N {n} nodes {} build {tb:.2}s run {ts:.2}s (solve {:.2}s) W {:?} converged {} cycles {} steps {} sweeps {} node_solves {} far evals {} extra {} memory {} MB",
        gs.n_nodes(),
        l.solve_seconds,
        l.cycle.w,
        l.cycle.converged,
        l.cycle.cycles,
        l.steps,
        l.sweeps,
        l.node_solves,
        l.fmm_evaluations,
        l.far_iterations_extra,
        l.memory_bytes >> 20
    );
}

/// Energy balance of the steady cycle: with `[Q; P] = F + K̃ x`, `K̃` symmetric and
/// `P dw = 0`, the dissipation of a closed cycle is `W = −∮ Q·dv = ∮ x · dF`
/// (`= λ ∮ x · F1 dg` for proportional loading). The step states of the last cycle
/// (trace rows, one per step) give that integral by the trapezoidal rule, second order in
/// the step: at 64 steps per segment it must match the evolver's own dissipation (the
/// exact node integral of each step) to 5e-4 relative (measured −6.2e-5).
#[test]
fn steady_cycle_energy_balance() {
    use crackdamp::dense::ColExt;
    use crackdamp::large_n::{NodeGroups, NodeRun};
    use crackdamp::solver::TraceRow;
    let set = population(10, 0.08, 1);
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let gs = system(&set, modes, &case());
    let op = galerkin_dense_operator(&gs, &set, GALERKIN_NEAR_FACTOR).unwrap();
    let groups = NodeGroups::contiguous(&op, gs.layout.all_modes());
    let run = NodeRun {
        op: &op,
        friction: &gs.system.friction,
        groups: Some(&groups),
    };
    let steps = 64;
    let opts = LargeOptions {
        steps,
        ..Default::default()
    };
    let lambda = 5.0;
    let program = LoadProgram::proportional(&gs.system, lambda);
    let mut rows: Vec<TraceRow> = Vec::new();
    let r = run.program(&program, None, &opts, &mut rows);
    assert!(r.cycle.converged);
    let w = r.cycle.w.unwrap();
    let f1 = gs.system.amplitude.as_slice();
    let last = &rows[rows.len() - 2 * steps - 1..];
    let mut balance = 0.0;
    for pair in last.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let x_dot_f1: f64 =
            a.x.iter()
                .zip(&b.x)
                .zip(f1)
                .map(|((xa, xb), f)| 0.5 * (xa + xb) * f)
                .sum();
        balance += lambda * x_dot_f1 * (b.g - a.g);
    }
    let rel = balance / w - 1.0;
    eprintln!("W = {w}, ∮ x·dF = {balance}, relative {rel:e}");
    assert!(rel.abs() < 5e-4, "energy balance off by {rel:e}");
}
