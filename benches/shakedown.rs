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
//! Measured (commit of this file; 2-core AMD EPYC VM shared with other jobs, load 3–6,
//! so absolute times are pessimistic by up to ~2×): medians `lambda2` 38 ms / 0.52 s /
//! 9.1 s and `bounds` 0.31 s / 2.8 s / 23.6 s at N = 250 / 500 / 1000;
//! `lambda2_interior_point` 0.59 s at N = 250 (15× the simplex). Work at N = 1000:
//! λ2 = 0.59450, 656 pivots + 2142 flips, 23 critical nodes, residuals 2e-16 / 0;
//! λ1 = 0.51184 (node 315): 448 of 1000 nodes excluded a priori, 392 by the dual bound,
//! 3 node LPs. λ2 alone at N = 1000 measured 5.1 s single-threaded CPU time.
//!
//! After the multi-source crash for λ2 (src/shakedown.rs, *Cost*), timed with a scratch
//! driver around `lambda2_bound` on these systems (same machine, two other single-core
//! jobs running, CPU seconds, before → after): N = 250: 0.04 s → 0.04 s (unchanged,
//! below the multi-source size); N = 500: 0.48 s → 0.18 s (192 + 933 → 110 + 408
//! pivots + flips); N = 1000: 6.9 s → 0.81 s (656 + 2142 → 142 + 523, wall 0.66 s),
//! λ2 identical to the last digit. Other seeds at N = 1000 (not benchmarked here):
//! seed 3 10.8 s → 5.4 s; seeds 1 and 2 unchanged (5.5 s, 8.5 s: the reduced LP's
//! crash is not dual feasible and the single-source crash runs as before).
//!
//! After batching the long-step flips' transposed solves (four at a time), same driver,
//! old and new binaries run alternately (CPU s, before → after; pivots, flips and λ2
//! unchanged): N = 1000 seed 2024 0.68 → 0.67; seeds 1, 2, 3, 5, 6 (not benchmarked
//! here): 5.5 → 4.9, 8.8 → 7.9, 5.2 → 4.9, 7.3 → 6.5, 5.1 → 4.5; N = 500 (seeds 2024,
//! 1, 2) 0.15 / 0.41 / 0.64 s before, the same within ±0.02 s after.
//!
//! After faer's blocked LU for the basis refactorisation (refactorising every 256 instead
//! of 768 updates), same driver, binaries alternated (CPU s, before → after; pivots,
//! flips and λ2 bit-identical): N = 1000 seed 2024 0.66 → 0.49; seeds 1, 2, 3, 5, 6 (not
//! benchmarked here): 4.8 → 3.9, 7.7 → 6.0, 4.4 → 3.4, 6.3 → 4.8, 4.4 → 3.6; N = 500
//! (seeds 2024, 1, 2) 0.16 → 0.15, 0.38 → 0.30, 0.61 → 0.47.

use crackdamp::geometry::{Crack, CrackSet, segment_distance};
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::shakedown::{LpMethod, ShakedownOptions, lambda2_bound, shakedown_bounds};
use crackdamp::system::{Coupling, FrictionSystem};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;

fn crack_set(n: usize, seed: u64) -> CrackSet {
    let a = (0.025 / n as f64).sqrt();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<Crack> = Vec::with_capacity(n);
    while v.len() < n {
        let c = Crack::new(
            rng.random_range(0.0..1.0),
            rng.random_range(0.0..1.0),
            a * rng.random_range(0.5..1.5),
            rng.random_range(0.0..std::f64::consts::PI),
        );
        if v.iter().all(|o| segment_distance(o, &c) > 0.2 * (o.a + c.a)) {
            v.push(c);
        }
    }
    CrackSet::new(v).expect("valid crack set")
}

fn system(n: usize) -> FrictionSystem {
    FrictionSystem::from_cracks(
        &crack_set(n, 2024),
        &Material::default(),
        0.6,
        &Stress::new(-1.0, 0.0, -1.0),
        &Stress::new(0.0, 1.0, 0.0),
        1.0,
        Coupling::Full,
    )
    .expect("valid system")
}

fn bench(c: &mut Criterion) {
    let sizes = [250usize, 500, 1000];
    let systems: Vec<(usize, FrictionSystem)> = sizes.iter().map(|&n| (n, system(n))).collect();
    for (n, sys) in &systems {
        let b = shakedown_bounds(sys, &ShakedownOptions::default());
        let d1 = b.lambda1_detail.as_ref().expect("lambda1 computed");
        let c2 = &b.lambda2_detail.certificate;
        eprintln!(
            "N = {n}: lambda1 = {:?} (node {:?}), lambda2 = {:?}, lambda_uncoupled = {:?}; \
             lambda2: {} pivots + {} flips, residuals {:.1e}/{:.1e}, {} critical nodes, \
             {:.3} s; lambda1: {} frictional nodes, {} excluded a priori, {} by the dual \
             bound, {} LPs, {:.3} s",
            b.lambda1,
            b.lambda1_node,
            b.lambda2,
            b.lambda_uncoupled,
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
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
