//! Steady-state cycle benchmarks (exact event-driven solver): N = 10 (Section 5's size)
//! and N = 100 at λ = 5 (cracks open and close every cycle, Section 5.1), and N = 400 at
//! λ = 5 with the density of the N = 100 case of the docs (`N ā² = 0.25`), and N = 800 at
//! the same density, where the cost per event is dominated by the O(m²) passes over the
//! equality-set inverse (m ≈ 1000–1400, 8–16 MB: out of the caches) and the force rates.
//!
//! `CRACKDAMP_BENCH_LARGE=1` adds N = 1000 (same density; about 20 s per run, 10 samples).

use crackdamp::material::Material;
use crackdamp::samples::{rejection_set, standard_load};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main, measurement::WallTime};
use std::hint::black_box;

/// Probe one case (it must converge; its events and W are printed) and benchmark it.
fn case(g: &mut BenchmarkGroup<'_, WallTime>, n: usize, abar: f64, lambda: f64) {
    let set = rejection_set(n, abar, 1);
    let sys =
        FrictionSystem::from_load_case(&set, &Material::default(), &standard_load(), Coupling::Full).unwrap();
    let prog = LoadProgram::proportional(&sys, lambda);
    let opts = CycleOptions::default();
    let probe = run_cycles(&sys, &prog, None, &opts, &mut NoTrace);
    assert!(probe.converged, "{:?}", probe.failure);
    eprintln!(
        "N={n} λ={lambda}: {} cycles, {} events, W={:?}",
        probe.cycles, probe.events, probe.w
    );
    g.bench_function(format!("N{n}_lambda{lambda}"), |b| {
        b.iter(|| black_box(run_cycles(&sys, &prog, None, &opts, &mut NoTrace)))
    });
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("steady_cycle");
    g.sample_size(20);
    for (n, abar, lambda) in [(10usize, 0.1, 1.0), (10, 0.1, 3.0), (100, 0.01, 5.0)] {
        case(&mut g, n, abar, lambda);
    }
    g.finish();
    let mut g = c.benchmark_group("steady_cycle_large");
    g.sample_size(10);
    let mut cases = vec![(400usize, 0.025), (800, 0.05 / 8f64.sqrt())];
    if std::env::var_os("CRACKDAMP_BENCH_LARGE").is_some() {
        cases.push((1000, 0.05 / 10f64.sqrt()));
    }
    for (n, abar) in cases {
        case(&mut g, n, abar, 5.0);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
