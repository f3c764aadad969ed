//! Population test fixtures: specs, an O(N²) reference for Eq. (42), sample moments and
//! scaled sets.

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::population::{GeneratedPopulation, PopulationSpec, generate};

pub fn spec(n: usize, mean_a: f64) -> PopulationSpec {
    PopulationSpec {
        n,
        mean_a,
        ..PopulationSpec::default()
    }
}

pub fn gen_ok(s: &PopulationSpec, seed: u64) -> GeneratedPopulation {
    generate(s, seed).unwrap_or_else(|e| panic!("{s:?}: {e}"))
}

/// O(N²) reference for Eq. (42) and the minimum centre distance.
pub fn brute_force(set: &CrackSet) -> (f64, f64) {
    let c = set.cracks();
    let n = c.len();
    let mut sum = 0.0;
    let mut dmin = f64::INFINITY;
    for j in 0..n {
        let r = (0..n)
            .filter(|&i| i != j)
            .map(|i| (c[i].x - c[j].x).hypot(c[i].y - c[j].y))
            .fold(f64::INFINITY, f64::min);
        sum += c[j].a / r;
        dmin = dmin.min(r);
    }
    (sum / n as f64, dmin)
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

pub fn variance(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64
}

pub fn sizes(p: &GeneratedPopulation) -> Vec<f64> {
    p.set.cracks().iter().map(|c| c.a).collect()
}

pub fn scaled(set: &CrackSet, c: f64) -> CrackSet {
    CrackSet::new(
        set.cracks()
            .iter()
            .map(|k| Crack::new(c * k.x, c * k.y, k.a, k.phi))
            .collect(),
    )
    .unwrap()
}
