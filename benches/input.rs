//! Input at file speed: a 10⁶-crack CSV read and validated (parsing and the intersection
//! check), `crackdamp uncoupled`'s work on it (read + Eq. 44 summed with per-crack
//! output), `crackdamp info`'s (read + interaction coefficient Eq. 42 and minimum
//! centre distance from one nearest-neighbour search) and `crackdamp generate`'s (draw,
//! validate, Eq. 42, the CSV text written to a sink); and, to split those totals, the
//! parts on the set in memory: the intersection check alone (`intersection_check`),
//! the nearest-neighbour search alone (`neighbour_summary`) and Eq. (44) alone
//! (`eq44`). Reading alone is `read_validate` minus `intersection_check`.
//!
//! The file is made in the setup by `population::generate` (N = 10⁶ cracks in the
//! 1000 × 1000 box, sizes uniform on [ā/2, 3ā/2], ā = 0.1, I ≈ 0.27, the same
//! population as `crackdamp generate --n 1000000 --mean-a 0.1 --box 1000,1000`) and
//! written to a temporary directory, removed at the end. Loading for `uncoupled`:
//! S0 = {−1, 0, −1}, S1 = {0, 1, 0}, p0 = 1, f = 0.3, λ = 1. Run:
//! `cargo bench --bench input`. Whole-process time and peak memory of the same three
//! commands are in docs/performance.md, "Crack input at file speed" (`/usr/bin/time`);
//! `cargo run --release --example bench -- input --cracks FILE --generate 1000000`
//! reports each case's time and peak memory in one run.

use crackdamp::geometry::{CrackSet, first_close_pair};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate, neighbour_summary};
use crackdamp::uncoupled::dissipation;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const N: usize = 1_000_000;

/// The population of the benchmark (`crackdamp generate --n 1000000 --mean-a 0.1 --box
/// 1000,1000`).
fn spec() -> PopulationSpec {
    PopulationSpec {
        n: N,
        mean_a: 0.1,
        width: 1000.0,
        height: 1000.0,
        ..Default::default()
    }
}

/// The 10⁶-crack file in a fresh temporary directory.
fn make_file() -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("crackdamp-bench-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let set = generate(&spec(), 1).expect("moderate density always places").set;
    let path = dir.join("cracks.csv");
    set.write_csv(&path, &["benchmark population".into()])
        .expect("write the crack file");
    (dir, path)
}

fn bench_input(c: &mut Criterion) {
    let (dir, path) = make_file();
    let mat = Material::default();
    let case = LoadCase::new(0.3, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let mut g = c.benchmark_group("input_1e6");
    g.sample_size(10).measurement_time(Duration::from_secs(12));
    g.bench_function("read_validate", |b| {
        b.iter(|| CrackSet::read_csv(black_box(&path)).unwrap())
    });
    g.bench_function("uncoupled", |b| {
        b.iter(|| {
            let set = CrackSet::read_csv(black_box(&path)).unwrap();
            dissipation(&set, &mat, &case, 1.0).unwrap().w_total
        })
    });
    g.bench_function("info", |b| {
        b.iter(|| {
            let set = CrackSet::read_csv(black_box(&path)).unwrap();
            neighbour_summary(&set)
        })
    });
    let set = CrackSet::read_csv(&path).unwrap();
    g.bench_function("intersection_check", |b| {
        b.iter(|| first_close_pair(black_box(set.cracks()), 0.0))
    });
    g.bench_function("neighbour_summary", |b| {
        b.iter(|| neighbour_summary(black_box(&set)))
    });
    g.bench_function("eq44", |b| {
        b.iter(|| dissipation(black_box(&set), &mat, &case, 1.0).unwrap().w_total)
    });
    drop(set);
    g.bench_function("generate", |b| {
        b.iter(|| {
            let pop = generate(black_box(&spec()), 1).unwrap();
            pop.write_csv_to(&mut std::io::sink(), &[]).unwrap();
            pop.interaction
        })
    });
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group! {
    name = benches;
    // No plots: the plotting backend needs fonts the benchmark machine may lack.
    config = Criterion::default().without_plots();
    targets = bench_input
}
criterion_main!(benches);
