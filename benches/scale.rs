//! Large-N benchmarks: the sparse operator (build, one FMM far-field
//! evaluation, near part), the large-N steady cycle (N = 10³, 10⁴ and, in its own group
//! `large_n_steady_cycle_100k`, 10⁵), the uncoupled sum and the certified
//! λ2 bracket at N = 10⁴ (`cargo bench --bench scale -- lambda2` alone), and the
//! higher-order model's steady cycle by the large-N method at N = 100 (`--modes auto`;
//! `cargo bench --bench scale -- galerkin` alone; population ā = 0.02, seed 1, I ≈ 0.52,
//! 937 friction nodes) and at N = 1000 on the sparse node operator (ā = 0.00632,
//! ~10⁴ nodes; `-- steady_cycle_n1000_sparse` alone).
//!
//! Populations: `population::generate`, N cracks in the unit square, sizes uniform on
//! [ā/2, 3ā/2], ā = 0.1/√N (I ≈ 0.27–0.31). Loading S0 = {−1, 0, −1}, S1 = {0, 1, 0},
//! p0 = 1, f = 0.6, λ = 5. Run: `cargo bench --bench scale`. The full-size timings
//! (N = 10⁴, 10⁵ steady state, 10⁷ uncoupled) are `crackdamp bench scale|uncoupled`,
//! which also report CPU time, peak memory (VmHWM) and the machine.

use crackdamp::geometry::CrackSet;
use crackdamp::large_n::{LargeOptions, SparseOptions, SparseStiffness, run_large};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::uncoupled::{dissipation_sum, random_sizes_angles};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn population(n: usize) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    generate(&spec, 1).expect("moderate density always places").set
}

fn bench_operator(c: &mut Criterion) {
    let mat = Material::default();
    let mut g = c.benchmark_group("sparse_operator");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for n in [10_000usize, 100_000] {
        let set = population(n);
        let opts = SparseOptions::default();
        g.bench_with_input(BenchmarkId::new("build", n), &set, |b, s| {
            b.iter(|| SparseStiffness::new(black_box(s), &mat, &opts).unwrap())
        });
        let op = SparseStiffness::new(&set, &mat, &opts).unwrap();
        let x: Vec<f64> = (0..2 * n)
            .map(|i| ((i * 7919 % 1000) as f64 - 500.0) * 1e-6)
            .collect();
        g.bench_with_input(BenchmarkId::new("far_field_fmm", n), &x, |b, x| {
            b.iter(|| op.far_field_all(black_box(x)))
        });
        g.bench_with_input(BenchmarkId::new("near_part", n), &x, |b, x| {
            b.iter(|| {
                let mut y = vec![0.0; 2 * n];
                op.add_near(black_box(x), &mut y);
                y
            })
        });
    }
    g.finish();
}

fn bench_cycle(c: &mut Criterion) {
    let mat = Material::default();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let mut g = c.benchmark_group("large_n_steady_cycle");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for n in [1_000usize, 10_000] {
        let set = population(n);
        let opts = LargeOptions::default();
        g.bench_with_input(BenchmarkId::from_parameter(n), &set, |b, s| {
            b.iter(|| {
                let r = run_large(black_box(s), &mat, &case, 5.0, &opts);
                assert!(r.cycle.converged);
                r.cycle.w
            })
        });
    }
    g.finish();
    // The 10⁵ goal (< 30 s): ten samples of one run each, several minutes in all.
    let mut g = c.benchmark_group("large_n_steady_cycle_100k");
    g.sample_size(10).measurement_time(Duration::from_secs(120));
    let n = 100_000;
    let set = population(n);
    let opts = LargeOptions::default();
    g.bench_with_input(BenchmarkId::from_parameter(n), &set, |b, s| {
        b.iter(|| {
            let r = run_large(black_box(s), &mat, &case, 5.0, &opts);
            assert!(r.cycle.converged);
            r.cycle.w
        })
    });
    g.finish();
}

fn bench_uncoupled(c: &mut Criterion) {
    let mat = Material::default();
    let (s0, s1) = (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let mut g = c.benchmark_group("uncoupled_sum");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let n = 1_000_000;
    let pairs = random_sizes_angles(n, 1e-4, 0.5, 1).unwrap();
    g.bench_function(BenchmarkId::from_parameter(n), |b| {
        b.iter(|| dissipation_sum(black_box(&pairs), &mat, &LoadCase::new(0.6, s0, s1), 5.0).unwrap())
    });
    g.finish();
}

/// The certified λ2 bracket of the sparse model at N = 10⁴ to a relative width of 1e-3
/// (`crackdamp bench lambda2 --n 10000 --gap 1e-3` reports the same run with its bracket,
/// CPU time and peak memory). About 40 s per sample: ten samples take several minutes.
/// Measured (2-core machine, otherwise idle): median 32.5 s [31.0, 33.7].
fn bench_lambda2(c: &mut Criterion) {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_sparse};
    let mat = Material::default();
    let (s0, s1) = (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let mut g = c.benchmark_group("lambda2_bracket");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    let n = 10_000;
    let set = population(n);
    let opts = Lambda2Options {
        gap: 1e-3,
        ..Default::default()
    };
    g.bench_function(BenchmarkId::from_parameter(n), |b| {
        b.iter(|| {
            let r = lambda2_sparse(black_box(&set), &mat, 0.6, &s0, &s1, 1.0, &opts).unwrap();
            assert_eq!(r.status, Lambda2Status::Bracketed);
            r.lambda_certified
        })
    });
    g.finish();
}

/// The higher-order model at N = 100, `modes = auto`, λ = 5: the node system build
/// (mode and node stiffness) and the large-N run on the split dense node operator.
fn bench_galerkin(c: &mut Criterion) {
    use crackdamp::galerkin::{GALERKIN_NEAR_FACTOR, galerkin_dense_operator, run_galerkin_large};
    use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem, ModeChoice, Projection};
    use crackdamp::solver::cycle::LoadProgram;
    use crackdamp::system::Coupling;
    let mat = Material::default();
    let spec = PopulationSpec {
        n: 100,
        mean_a: 0.02,
        ..Default::default()
    };
    let set = generate(&spec, 1).expect("places").set;
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let modes = ModeChoice::Auto { tol: 1e-6 };
    let opts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    let build = || GalerkinSystem::from_load_case(&set, &mat, &case, &opts, Coupling::Full).unwrap();
    let mut g = c.benchmark_group("galerkin_large_n");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("build_n100", |b| b.iter(|| black_box(build())));
    let gs = build();
    let program = LoadProgram::proportional(&gs.system, 5.0);
    g.bench_function("steady_cycle_n100", |b| {
        b.iter(|| {
            let op = galerkin_dense_operator(&gs, &set, GALERKIN_NEAR_FACTOR).unwrap();
            let r = run_galerkin_large(&gs, &op, &program, None, &LargeOptions::default(), modes).unwrap();
            assert!(r.large.cycle.converged);
            r.large.cycle.w
        })
    });
    g.finish();
    bench_galerkin_sparse_n1000(c, &mat, &case, modes);
}

/// The higher-order model at N = 1000 (ā = 0.00632, seed 1, I ≈ 0.47, `modes = auto`,
/// ~10⁴ friction nodes) by the large-N method on the sparse node operator
/// (`galerkin_sparse_system`, the CLI's choice above 4000 nodes): one steady cycle at
/// λ = 5, build excluded (~30 s per sample: sample size 10).
fn bench_galerkin_sparse_n1000(
    c: &mut Criterion,
    mat: &Material,
    case: &LoadCase,
    modes: crackdamp::galerkin::ModeChoice,
) {
    use crackdamp::galerkin::sparse::GalerkinSparseOptions;
    use crackdamp::galerkin::{GalerkinOptions, Projection, galerkin_sparse_system, run_galerkin_large};
    use crackdamp::solver::cycle::LoadProgram;
    let spec = PopulationSpec {
        n: 1000,
        mean_a: 0.2 / 1000f64.sqrt(),
        ..Default::default()
    };
    let set = generate(&spec, 1).expect("places").set;
    let opts = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    let (gs, op) = galerkin_sparse_system(&set, mat, case, &opts, &GalerkinSparseOptions::default()).unwrap();
    let program = LoadProgram::proportional(&gs.system, 5.0);
    let mut g = c.benchmark_group("galerkin_large_n");
    g.sample_size(10).measurement_time(Duration::from_secs(300));
    g.bench_function("steady_cycle_n1000_sparse", |b| {
        b.iter(|| {
            let r = run_galerkin_large(&gs, &op, &program, None, &LargeOptions::default(), modes).unwrap();
            assert!(r.large.cycle.converged);
            r.large.cycle.w
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench_operator, bench_cycle, bench_uncoupled, bench_lambda2, bench_galerkin
}
criterion_main!(benches);
