//! Steady-state cycle benchmarks (exact event-driven solver): N = 10 (Section 5's size)
//! and N = 100 at λ = 5 (cracks open and close every cycle, Section 5.1).

use crackdamp::material::Material;
use crackdamp::samples::{rejection_set, standard_load};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("steady_cycle");
    g.sample_size(20);
    for (n, abar, lambda) in [(10usize, 0.1, 1.0), (10, 0.1, 3.0), (100, 0.01, 5.0)] {
        let set = rejection_set(n, abar, 1);
        let sys =
            FrictionSystem::from_load_case(&set, &Material::default(), &standard_load(), Coupling::Full)
                .unwrap();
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
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
