//! Canonical problems with their answers, shared by unit tests, integration tests and
//! benches (as russell_ode's `samples`): the standard load case, a single crack with the
//! closed forms of Eq. (44) and its thresholds, a collinear and a stacked pair, the seeded
//! N = 10 set, THE crack rejection sampler [`rejection_set`], and the box sampler with an
//! absolute segment gap [`gap_set_in_box`] of the stiffness tests.
//!
//! Everything here is deterministic: the same arguments give the same cracks bit for bit.

use crate::geometry::{Crack, CrackSet, segment_distance};
use crate::loading::{LoadCase, Stress};
use rand::{Rng, SeedableRng};

/// The standard load case of the tests and benches: `f = 0.6`, `S0 = {−1, 0, −1}`
/// (hydrostatic compression), `S1 = {0, 1, 0}` (pure shear), `p0 = 1`.
pub fn standard_load() -> LoadCase {
    LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0))
}

/// Mean semi-length of [`rejection_set`] in the shakedown benches and unit tests:
/// `√(0.025 / N)`, i.e. a density `N ā² = 0.025` in the unit square.
pub fn bench_mean_a(n: usize) -> f64 {
    (0.025 / n as f64).sqrt()
}

/// `n` random cracks by rejection: centres uniform in the unit square, semi-lengths
/// `mean_a × U(0.5, 1.5)`, angles `U(0, π)`, drawn in the order `x, y, a, φ` with
/// `random_range` from `ChaCha8Rng::seed_from_u64(seed)`; a candidate is kept iff its
/// segment is farther than `0.2 (a + a′)` from every kept crack.
///
/// This is the acceptance rule and draw sequence of the shakedown benches and tests (the
/// majority of the former copies), so sets used by tests and timings agree. Cost O(N²)
/// segment distances; meant for N up to a few thousand at moderate density
/// (`N mean_a² ≲ 0.05`).
///
/// # Panics
/// If the set cannot be completed within `1000 n + 10⁶` draws (density too high) —
/// this is a fixture, not a user-facing generator ([`crate::population::generate`] is).
pub fn rejection_set(n: usize, mean_a: f64, seed: u64) -> CrackSet {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let draw = || {
        Crack::new(
            rng.random_range(0.0..1.0),
            rng.random_range(0.0..1.0),
            mean_a * rng.random_range(0.5..1.5),
            rng.random_range(0.0..std::f64::consts::PI),
        )
    };
    reject(n, draw, |o, c| segment_distance(o, c) > 0.2 * (o.a + c.a))
        .unwrap_or_else(|| panic!("rejection_set: density too high for {n} cracks of mean_a {mean_a}"))
}

/// `n` random cracks by rejection in the box `[−side, side)²`, drawn from the caller's
/// `rng` (so consecutive sets continue one stream): centre `x, y` uniform in the box,
/// semi-length `U(0.3, 1)`, angle `U(−4, 4)` (beyond `[0, π)` on purpose: the stiffness is
/// checked for any angle), in that order with `random_range`; a candidate is kept iff its
/// segment is farther than the absolute distance `min_gap` from every kept crack.
///
/// The fixture of the stiffness and elastic-solve tests, whose tolerances are argued from
/// `min_gap` (a coefficient's sensitivity to position is O(k / gap)). Cost O(N²) segment
/// distances.
///
/// # Panics
/// If the set cannot be completed within `1000 n + 10⁶` draws (box too small for `n`
/// cracks at that gap).
pub fn gap_set_in_box(rng: &mut impl Rng, n: usize, side: f64, min_gap: f64) -> CrackSet {
    let draw = || {
        Crack::new(
            rng.random_range(-side..side),
            rng.random_range(-side..side),
            rng.random_range(0.3..1.0),
            rng.random_range(-4.0..4.0),
        )
    };
    reject(n, draw, |o, c| segment_distance(c, o) > min_gap).unwrap_or_else(|| {
        panic!("gap_set_in_box: {n} cracks do not fit in a box of half-side {side} at gap {min_gap}")
    })
}

/// The rejection loop of the samplers: draw candidates until `n` are kept, a candidate `c`
/// being kept iff `keep(o, c)` for every kept crack `o`; `None` after `1000 n + 10⁶`
/// draws. Cost O(N²) `keep` calls.
fn reject(
    n: usize,
    mut draw: impl FnMut() -> Crack,
    keep: impl Fn(&Crack, &Crack) -> bool,
) -> Option<CrackSet> {
    let mut v: Vec<Crack> = Vec::with_capacity(n);
    let budget = 1000 * n as u64 + 1_000_000;
    for _ in 0..budget {
        if v.len() == n {
            break;
        }
        let c = draw();
        if v.iter().all(|o| keep(o, &c)) {
            v.push(c);
        }
    }
    (v.len() == n).then(|| CrackSet::new(v).expect("the acceptance rule keeps the cracks apart"))
}

/// The seeded N = 10 set: [`rejection_set`]`(10, 0.1, 1)`.
pub fn seeded_set_10() -> CrackSet {
    rejection_set(10, 0.1, 1)
}

/// A single crack of semi-length `a` at angle `phi` at the origin, with the closed forms
/// of its answers under a load case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleCrack {
    /// Semi-length.
    pub a: f64,
    /// Angle (radians).
    pub phi: f64,
}

impl SingleCrack {
    /// The one-crack set.
    pub fn set(&self) -> CrackSet {
        CrackSet::new(vec![Crack::new(0.0, 0.0, self.a, self.phi)]).expect("one valid crack")
    }

    /// Under [`standard_load`] (`S0 = −p0 I`, `S1 = p0 {0,1,0}`): Eq. (40) gives
    /// `P0 = 2 a p0`, `P1 = 2 a p0 sin 2φ`, `Q1 = −2 a p0 cos 2φ`, so the closed-form
    /// Melan threshold is `λu = min(f P0/|Q1|, P0/|P1|) = min(f/|cos 2φ|, 1/|sin 2φ|)`.
    pub fn standard_lambda_uncoupled(&self, f: f64) -> f64 {
        let (s, c) = (2.0 * self.phi).sin_cos();
        let r = |num: f64, den: f64| if den == 0.0 { f64::INFINITY } else { num / den };
        r(f, c.abs()).min(r(1.0, s.abs()))
    }

    /// Under [`standard_load`] with `φ = 0` (so `P1 = 0`, `|Q1| = 2 a p0 λ`) and `λ > f`,
    /// Eq. (44) closed branch: `W = 4 f |Q1| (|Q1| − f P0) P0 |Q1| / (k Q1²)`
    /// `= 4 f (2 a p0)² (λ − f) / k`.
    pub fn standard_w_phi0(&self, f: f64, lambda: f64, k: f64, p0: f64) -> f64 {
        let q = 2.0 * self.a * p0;
        if lambda <= f {
            0.0
        } else {
            4.0 * f * q * q * (lambda - f) / k
        }
    }
}

/// Two collinear cracks of semi-length `a` along x with centre distance `d > 2a`.
pub fn collinear_pair(a: f64, d: f64) -> CrackSet {
    CrackSet::new(vec![Crack::new(0.0, 0.0, a, 0.0), Crack::new(d, 0.0, a, 0.0)])
        .expect("collinear pair needs d > 2a")
}

/// Two parallel cracks of semi-length `a` along x, stacked at vertical distance `h > 0`.
pub fn stacked_pair(a: f64, h: f64) -> CrackSet {
    CrackSet::new(vec![Crack::new(0.0, 0.0, a, 0.0), Crack::new(0.0, h, a, 0.0)])
        .expect("stacked pair needs h > 0")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Material;
    use crate::uncoupled::dissipation;

    /// The single-crack closed forms agree with the library's Eq. (44) sum to round-off
    /// (a few ulp of products of O(1) numbers: 1e-13 relative).
    #[test]
    fn single_crack_answers() {
        let mat = Material::default();
        let case = standard_load();
        let c = SingleCrack { a: 0.3, phi: 0.0 };
        let r = dissipation(&c.set(), &mat, &case, 1.5).unwrap();
        let w = c.standard_w_phi0(0.6, 1.5, mat.k(), 1.0);
        assert!((r.w_total / w - 1.0).abs() < 1e-13, "{} {w}", r.w_total);
        let c = SingleCrack { a: 0.3, phi: 0.4 };
        let r = dissipation(&c.set(), &mat, &case, 1.0).unwrap();
        let lu = c.standard_lambda_uncoupled(0.6);
        assert!((r.lambda_uncoupled.unwrap() / lu - 1.0).abs() < 1e-13);
    }

    #[test]
    fn rejection_set_is_deterministic_and_spaced() {
        let a = rejection_set(30, bench_mean_a(30), 7);
        assert_eq!(a, rejection_set(30, bench_mean_a(30), 7));
        for (i, p) in a.cracks().iter().enumerate() {
            for q in &a.cracks()[i + 1..] {
                assert!(segment_distance(p, q) > 0.2 * (p.a + q.a));
            }
        }
        assert_eq!(seeded_set_10().len(), 10);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let b = gap_set_in_box(&mut rng, 12, 3.0, 0.05);
        for (i, p) in b.cracks().iter().enumerate() {
            assert!(p.x.abs() <= 3.0 && p.y.abs() <= 3.0);
            for q in &b.cracks()[i + 1..] {
                assert!(segment_distance(p, q) > 0.05);
            }
        }
        assert_eq!(collinear_pair(1.0, 3.0).len(), 2);
        assert_eq!(stacked_pair(1.0, 0.5).len(), 2);
    }
}
