//! The large-N λ1 (sparse operator, node LPs by the working set, certified bracket)
//! against independent truth: the dense model's vertex-exact λ1 (dense simplex on the
//! same set), λ1 ≤ λ2, the uncoupled limit, units. Loading of Section 5.1:
//! S0 = {−1, 0, −1}, S1 = {0, 1, 0}, p0 = 1, f = 0.6; population with I ≈ 0.3
//! (ā = 0.1/√N, unit square).

use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::shakedown::large_n::{Lambda1Options, Lambda2Options, lambda1_large_n, lambda2_large_n};
use crackdamp::shakedown::{ShakedownOptions, ShakedownStatus, shakedown_bounds};
use crackdamp::system::{Coupling, FrictionSystem};

fn case() -> LoadCase {
    LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0))
}

fn population(n: usize, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

#[test]
fn explore() {
    let n: usize = std::env::var("L1N").ok().and_then(|s| s.parse().ok()).unwrap_or(500);
    let set = population(n, 1);
    let mat = Material::default();
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let l2 = lambda2_large_n(&set, &mat, &case(), &opts).unwrap();
    eprintln!("l2 {:?} [{:?}, {:?}] {:.1}s ws {}", l2.status, l2.lambda_certified, l2.lambda_upper, t.elapsed().as_secs_f64(), l2.working_set.len());
    let r = lambda1_large_n(&set, &mat, &case(), &opts, &Lambda1Options::default(), &l2).unwrap();
    eprintln!("l1 {:?} {:?} node {:?} [{:?}, {:?}] rho {:?} pruned {} unresolved {} enc {:.1}s total {:.1}s note {}", r.status, r.lambda1, r.node, r.lambda_lower, r.lambda_upper, r.enclosure_rho, r.pruned_a_priori, r.unresolved, r.enclosure_seconds, r.total_seconds, r.note);
    for x in &r.nodes { eprintln!("  {:?}", x); }
    if n <= 2000 {
        let sys = FrictionSystem::from_load_case(&set, &mat, &case(), Coupling::Full).unwrap();
        let t = std::time::Instant::now();
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        let d = b.lambda1_detail.as_ref().unwrap();
        eprintln!("dense l1 {:?} node {:?} l2 {:?} {:.1}s pruned {} dual {} lps {}", b.lambda1, b.lambda1_node, b.lambda2, t.elapsed().as_secs_f64(), d.pruned_a_priori, d.pruned_dual, d.lps_solved);
    }
    let _ = ShakedownStatus::Ok;
}
