//! Steady-state cycle benchmarks (exact event-driven solver): N = 10 (Section 5's size)
//! and N = 100 at λ = 5 (cracks open and close every cycle, Section 5.1).

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use std::hint::black_box;

fn random_set(n: usize, abar: f64, seed: u64) -> CrackSet {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut cracks: Vec<Crack> = Vec::new();
    while cracks.len() < n {
        let c = Crack::new(
            r.random(),
            r.random(),
            abar * r.random_range(0.5..1.5),
            r.random_range(0.0..std::f64::consts::PI),
        );
        if cracks
            .iter()
            .all(|d| ((d.x - c.x).powi(2) + (d.y - c.y).powi(2)).sqrt() > 1.1 * (d.a + c.a))
        {
            cracks.push(c);
        }
    }
    CrackSet::new(cracks).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("steady_cycle");
    g.sample_size(20);
    for (n, abar, lambda) in [(10usize, 0.1, 1.0), (10, 0.1, 3.0), (100, 0.01, 5.0)] {
        let set = random_set(n, abar, 1);
        let sys = FrictionSystem::from_load_case(
            &set,
            &Material::default(),
            &crackdamp::loading::LoadCase {
                friction: 0.6,
                s0: Stress::new(-1.0, 0.0, -1.0),
                s1: Stress::new(0.0, 1.0, 0.0),
                p0: 1.0,
            },
            Coupling::Full,
        )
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
