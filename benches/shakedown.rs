//! Shakedown bounds on random crack sets (`cargo bench --bench shakedown`).
//!
//! Method: N cracks by seeded rejection sampling in the unit square (semi-lengths uniform
//! in `[0.5, 1.5] a`, a = sqrt(0.025/N), i.e. crack density N a² = 0.025 — a = 0.005 at
//! N = 1000; gaps > 0.2 (a_i + a_j)), `FrictionSystem::from_cracks` with f = 0.6,
//! S0 = {−1,0,−1}, S1 = {0,1,0}, p0 = 1, default material. Building the stiffness is not
//! timed. Groups by size: `lambda2` (dual simplex), `bounds` (λ2 + uncoupled + the pruned
//! λ1 search) and, at the smallest size only, `lambda2_interior_point` (clarabel) for
//! comparison. Criterion reports medians; each size also prints the LP work once
//! (pivots, long-step flips, λ1 search counts, λ values) on stderr.
//!
//! Group `lambda2_random_sets`: λ2 at N = 1000 on six random sets (seeds 1, 2, 3, 5, 6,
//! 2024), so that the figure is not one lucky realisation. Measurements and their
//! history: `docs/performance.md`; current figures: README, "Speed".

use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::samples;
use crackdamp::shakedown::{LpMethod, ShakedownOptions, lambda2_bound, shakedown_bounds};
use crackdamp::system::{Coupling, FrictionSystem};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn crack_set(n: usize, seed: u64) -> CrackSet {
    samples::rejection_set(n, samples::bench_mean_a(n), seed)
}

fn system(n: usize, seed: u64) -> FrictionSystem {
    FrictionSystem::from_load_case(
        &crack_set(n, seed),
        &Material::default(),
        &crackdamp::loading::LoadCase {
            friction: 0.6,
            s0: Stress::new(-1.0, 0.0, -1.0),
            s1: Stress::new(0.0, 1.0, 0.0),
            p0: 1.0,
        },
        Coupling::Full,
    )
    .expect("valid system")
}

fn bench(c: &mut Criterion) {
    let sizes = [250usize, 500, 1000];
    let systems: Vec<(usize, FrictionSystem)> = sizes.iter().map(|&n| (n, system(n, 2024))).collect();
    for (n, sys) in &systems {
        let b = shakedown_bounds(sys, &ShakedownOptions::default());
        let d1 = b.lambda1_detail.as_ref().expect("lambda1 computed");
        let c2 = &b.lambda2_detail.certificate;
        eprintln!(
            "N = {n}: lambda1 = {:?} (node {:?}), lambda2 = {:?}, lambda_uncoupled = {:?}; \
             lambda2: {} interior-point iterations, {} pivots + {} flips, residuals {:.1e}/{:.1e}, {} critical nodes, \
             {:.3} s; lambda1: {} frictional nodes, {} excluded a priori, {} by the dual \
             bound, {} LPs, {:.3} s",
            b.lambda1,
            b.lambda1_node,
            b.lambda2,
            b.lambda_uncoupled,
            c2.ipm_iterations,
            c2.pivots,
            c2.flips,
            c2.primal_residual,
            c2.dual_residual,
            b.lambda2_critical_nodes.len(),
            b.stats.lambda2_seconds,
            d1.frictional_nodes,
            d1.pruned_a_priori,
            d1.pruned_dual,
            d1.lps_solved,
            b.stats.lambda1_seconds,
        );
    }
    let mut g = c.benchmark_group("lambda2");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    for (n, sys) in &systems {
        g.bench_with_input(BenchmarkId::from_parameter(n), sys, |bch, s| {
            bch.iter(|| black_box(lambda2_bound(s, LpMethod::Simplex)))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("lambda2_random_sets");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    for seed in [1u64, 2, 3, 5, 6, 2024] {
        let sys = system(1000, seed);
        let b = lambda2_bound(&sys, LpMethod::Simplex);
        eprintln!(
            "N = 1000, seed {seed}: lambda2 = {:?}, {} critical nodes, {} interior-point iterations, \
             {} pivots + {} flips",
            b.lambda2,
            b.critical_nodes.len(),
            b.certificate.ipm_iterations,
            b.certificate.pivots,
            b.certificate.flips
        );
        g.bench_with_input(BenchmarkId::new("n1000_seed", seed), &sys, |bch, s| {
            bch.iter(|| black_box(lambda2_bound(s, LpMethod::Simplex)))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("bounds");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    for (n, sys) in &systems {
        g.bench_with_input(BenchmarkId::from_parameter(n), sys, |bch, s| {
            bch.iter(|| black_box(shakedown_bounds(s, &ShakedownOptions::default())))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("lambda2_interior_point");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    let (n, sys) = &systems[0];
    g.bench_with_input(BenchmarkId::from_parameter(n), sys, |bch, s| {
        bch.iter(|| black_box(lambda2_bound(s, LpMethod::InteriorPoint)))
    });
    g.finish();
}

// No plots: the plotters backend needs fonts the benchmark machines may not have.
/// λ2 of the large-N model at N = 10⁴ (`lambda2_large_n`, default options: eps 0.1, certified
/// bracket to `gap = 1e-4`) on a population with I ≈ 0.3 (ā = 0.1/√N in the unit square),
/// f = 0.6, S0 = {−1,0,−1}, S1 = {0,1,0}. About 8.5 s per sample on the lightly loaded
/// 2-core machine, 11–14 s beside another build (three LPs, 80 interior-point iterations,
/// and the certified brackets), so ten samples with a one-sample warm-up; run alone with
/// `cargo bench --bench shakedown -- lambda2_large_n`. λ1 of the large-N model: `bench_large_n_lambda1`.
fn bench_large_n(c: &mut Criterion) {
    use crackdamp::loading::LoadCase;
    use crackdamp::population::{PopulationSpec, generate};
    use crackdamp::shakedown::large_n::{Lambda2Options, lambda2_large_n};
    let n = 10_000;
    let spec = PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    let set = generate(&spec, 1).expect("population").set;
    let mat = Material::default();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let mut g = c.benchmark_group("lambda2_large_n");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(60));
    g.bench_function(BenchmarkId::from_parameter(n), |bch| {
        bch.iter(|| black_box(lambda2_large_n(&set, &mat, &case, &opts).expect("valid input")))
    });
    g.finish();
}

criterion_group! {
    name = large_n;
    config = Criterion::default().without_plots();
    targets = bench_large_n
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
/// λ1 of the large-N model (`lambda1_large_n`, default options: certified bracket to
/// `gap = 1e-4`, at most 8 node LPs) at N = 2000 and 10⁴ on the populations of
/// `bench_large_n` (I ≈ 0.3, f = 0.6, S0 = {−1,0,−1}, S1 = {0,1,0}), from a λ2 result
/// computed once outside the timing. Minutes per sample on the 2-core machine: run alone
/// with `cargo bench --bench shakedown -- lambda1_large_n`. Figures: docs/performance.md, "Shakedown λ1 for large populations".
fn bench_large_n_lambda1(c: &mut Criterion) {
    use crackdamp::loading::LoadCase;
    use crackdamp::population::{PopulationSpec, generate};
    use crackdamp::shakedown::large_n::{Lambda1Options, Lambda2Options, lambda1_large_n, lambda2_large_n};
    let mat = Material::default();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let mut g = c.benchmark_group("lambda1_large_n");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(60));
    for n in [2000, 10_000] {
        let spec = PopulationSpec {
            n,
            mean_a: 0.1 / (n as f64).sqrt(),
            ..Default::default()
        };
        let set = generate(&spec, 1).expect("population").set;
        let l2 = lambda2_large_n(&set, &mat, &case, &opts).expect("valid input");
        g.bench_function(BenchmarkId::from_parameter(n), |bch| {
            bch.iter(|| {
                black_box(
                    lambda1_large_n(&set, &mat, &case, &opts, &Lambda1Options::default(), &l2)
                        .expect("valid input"),
                )
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = large_n_lambda1;
    config = Criterion::default().without_plots();
    targets = bench_large_n_lambda1
}

criterion_main!(benches, large_n, large_n_lambda1);
