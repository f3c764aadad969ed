//! Assembly cost of the Kachanov stiffness: `stiffness_raw` at N = 100 and N = 1000 random
//! non-intersecting cracks, and `symmetric_part` at N = 1000.
//!
//! Cracks: [`crackdamp::samples::rejection_set`] at the shakedown benches' density
//! (`N ā² = 0.025` in the unit square, seeded, so every run times the same set). At these
//! sizes every pair is within the exact range (the far-field switch needs r ≳ 2000 a), so
//! this times the exact Eqs. (24)–(33) throughout. Timings: docs/performance.md.
//!
//! Run: `cargo bench --bench stiffness -- --warm-up-time 1 --measurement-time 3`.

use crackdamp::geometry::CrackSet;
use crackdamp::influence::{stiffness_raw, symmetric_part};
use crackdamp::material::Material;
use crackdamp::samples;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn random_set(n: usize, seed: u64) -> CrackSet {
    samples::rejection_set(n, samples::bench_mean_a(n), seed)
}

fn bench_stiffness(c: &mut Criterion) {
    let mat = Material::default();
    let mut g = c.benchmark_group("stiffness_raw");
    for n in [100, 1000] {
        let set = random_set(n, 42);
        g.bench_with_input(BenchmarkId::from_parameter(n), &set, |b, set| {
            b.iter(|| stiffness_raw(black_box(set), black_box(&mat)))
        });
    }
    g.finish();

    let set = random_set(1000, 42);
    let k = stiffness_raw(&set, &mat);
    let mut g = c.benchmark_group("symmetric_part");
    g.bench_with_input(BenchmarkId::from_parameter(1000), &k, |b, k| {
        b.iter(|| symmetric_part(black_box(k)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // No plots: the plotters backend needs system fonts, absent on the CI/build machines.
    config = Criterion::default().without_plots();
    targets = bench_stiffness
}
criterion_main!(benches);
