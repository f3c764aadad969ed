//! The size, orientation and clustering laws of random populations against closed-form
//! moments (fixed, uniform, log-normal, power law by independent quadrature), uniform or
//! fixed orientations, and cluster processes that cluster with offsets following their law.
//!
//! Statistical tolerances are 5 standard errors computed from the exact law (a fixed seed
//! makes each check deterministic; 5σ means a correct generator fails a given check with
//! probability ~6e-7 for a new seed). With 20 000 samples, 5σ on the mean is 1 % of ā for the
//! uniform law (w = 0.5), 1.8 % for the log-normal with cv = 0.5 and 7 % with cv = 2, so a
//! misparametrised mean (e.g. forgetting the −σ²/2, a 12 % error at cv = 0.5) fails.

mod common;

use common::population::*;
use crackdamp::population::{
    Centres, GeneratedPopulation, Orientation, PopulationSpec, SizeLaw, nearest_neighbour_distances,
};
use std::f64::consts::PI;

/// Composite Simpson rule on [a, b] with 2000 panels (integrands here are smooth
/// exponentials; error ~1e-13 relative).
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let m = 2000;
    let h = (b - a) / m as f64;
    let mut s = f(a) + f(b);
    for k in 1..m {
        s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

// ---------------------------------------------------------------- size laws

/// 20 000 cracks with ā = 0.002 in the unit square (density N ā² = 0.08).
fn sample(law: SizeLaw, seed: u64) -> Vec<f64> {
    let s = PopulationSpec {
        size_law: law,
        ..spec(20_000, 0.002)
    };
    sizes(&gen_ok(&s, seed))
}

#[test]
fn fixed_and_uniform_sizes() {
    let a = sample(SizeLaw::Fixed, 1);
    assert!(a.iter().all(|x| x.to_bits() == 0.002f64.to_bits()));
    for w in [0.2, 0.5, 0.95] {
        let a = sample(SizeLaw::Uniform { spread: w }, 2);
        let (lo, hi) = (0.002 * (1.0 - w), 0.002 * (1.0 + w));
        assert!(a.iter().all(|&x| x >= lo && x <= hi));
        // Uniform on [lo, hi]: std = (hi − lo)/√12; 5 standard errors of the mean.
        let se = (hi - lo) / 12f64.sqrt() / (a.len() as f64).sqrt();
        assert!((mean(&a) - 0.002).abs() < 5.0 * se, "w={w}: {}", mean(&a));
        // Variance: SE of the sample variance = σ² √(2/(n−1) + κ/n), κ = −6/5 (uniform).
        let v = (hi - lo).powi(2) / 12.0;
        let sev = v * (2.0 / (a.len() - 1) as f64 - 1.2 / a.len() as f64).sqrt();
        assert!((variance(&a) - v).abs() < 5.0 * sev);
    }
}

#[test]
fn lognormal_sizes_have_the_requested_mean_and_cv() {
    for (cv, seed) in [(0.5, 3), (2.0, 4)] {
        let a = sample(SizeLaw::LogNormal { cv }, seed);
        let n = a.len() as f64;
        let m = 0.002;
        // Mean: SE = cv ā / √n (the std of the law is cv ā).
        assert!(
            (mean(&a) - m).abs() < 5.0 * cv * m / n.sqrt(),
            "cv={cv}: {}",
            mean(&a)
        );
        // ln a ~ Normal(ln ā − σ²/2, σ²), σ² = ln(1 + cv²): check both moments.
        let s2 = (1.0 + cv * cv).ln();
        let l: Vec<f64> = a.iter().map(|x| x.ln()).collect();
        assert!((mean(&l) - (m.ln() - s2 / 2.0)).abs() < 5.0 * (s2 / n).sqrt());
        assert!((variance(&l) - s2).abs() < 5.0 * s2 * (2.0 / (n - 1.0)).sqrt());
        if cv <= 1.0 {
            // Sample CV s/m by the delta method with the exact lognormal moments
            // E a^k = ā^k (1 + cv²)^{k(k−1)/2} (scale-free: take ā = 1).
            let mu = |k: i32| (1.0 + cv * cv).powf((k * (k - 1)) as f64 / 2.0);
            let (m1, m2, m3, m4) = (mu(1), mu(2), mu(3), mu(4));
            let var = m2 - m1 * m1;
            let c3 = m3 - 3.0 * m1 * m2 + 2.0 * m1.powi(3);
            let c4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1.powi(4);
            let sd = var.sqrt();
            let (g_s2, g_m) = (1.0 / (2.0 * sd * m1), -sd / (m1 * m1));
            let var_cv = (g_s2 * g_s2 * (c4 - var * var) + g_m * g_m * var + 2.0 * g_s2 * g_m * c3) / n;
            let cv_hat = variance(&a).sqrt() / mean(&a);
            assert!((cv_hat - cv).abs() < 5.0 * var_cv.sqrt(), "cv {cv_hat} vs {cv}");
        }
    }
}

/// Mean, and E, Var of t = ln(a/a_lo), of p(a) ∝ a^(−α) on [a_lo, R a_lo], by quadrature in t
/// (density ∝ e^{(1−α) t} on [0, ln R]), independently of the library's closed form.
fn power_law_moments(alpha: f64, ratio: f64) -> (f64, f64, f64) {
    let l = ratio.ln();
    let w = |t: f64| ((1.0 - alpha) * t).exp();
    let z = simpson(w, 0.0, l);
    let mean_over_lo = simpson(|t| w(t) * t.exp(), 0.0, l) / z;
    let et = simpson(|t| w(t) * t, 0.0, l) / z;
    let vt = simpson(|t| w(t) * (t - et).powi(2), 0.0, l) / z;
    (mean_over_lo, et, vt)
}

#[test]
fn power_law_sizes_recover_mean_bounds_and_exponent() {
    for (alpha, ratio, seed) in [(1.0, 10.0, 5), (2.0, 10.0, 6), (2.5, 100.0, 7), (0.5, 5.0, 8)] {
        let a = sample(SizeLaw::PowerLaw { alpha, ratio }, seed);
        let n = a.len() as f64;
        let (m_lo, _, _) = power_law_moments(alpha, ratio);
        let lo = 0.002 / m_lo;
        let hi = lo * ratio;
        assert!(
            a.iter()
                .all(|&x| x >= lo * (1.0 - 1e-12) && x <= hi * (1.0 + 1e-12))
        );
        // Mean within 5 SE (std of the law from E a² by quadrature).
        let l = ratio.ln();
        let w = |t: f64| ((1.0 - alpha) * t).exp();
        let e2 = simpson(|t| w(t) * (2.0 * t).exp(), 0.0, l) / simpson(w, 0.0, l) * lo * lo;
        let sd = (e2 - 0.002f64.powi(2)).sqrt();
        assert!(
            (mean(&a) - 0.002).abs() < 5.0 * sd / n.sqrt(),
            "α={alpha}: {}",
            mean(&a)
        );
        // Exponent MLE with known bounds: solve E_α[t] = mean(t) (E_α[t] decreases in α);
        // SE = 1/√(n Var_α(t)) (Fisher information of this exponential family).
        let tbar = mean(&a.iter().map(|x| (x / lo).ln()).collect::<Vec<_>>());
        let (mut lo_a, mut hi_a) = (alpha - 5.0, alpha + 5.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo_a + hi_a);
            if power_law_moments(mid, ratio).1 > tbar {
                lo_a = mid;
            } else {
                hi_a = mid;
            }
        }
        let mle = 0.5 * (lo_a + hi_a);
        let se = 1.0 / (n * power_law_moments(alpha, ratio).2).sqrt();
        assert!((mle - alpha).abs() < 5.0 * se, "α={alpha}: MLE {mle} ± {se}");
    }
}

// ---------------------------------------------------------------- orientation, clustering

#[test]
fn orientations_uniform_or_fixed() {
    let p = gen_ok(&spec(20_000, 0.002), 12);
    let phi: Vec<f64> = p.set.cracks().iter().map(|c| c.phi).collect();
    let n = phi.len() as f64;
    assert!(phi.iter().all(|&x| (0.0..PI).contains(&x)));
    // Axial mean: E cos 2φ = E sin 2φ = 0, variance 1/2 each.
    let c2 = mean(&phi.iter().map(|x| (2.0 * x).cos()).collect::<Vec<_>>());
    let s2 = mean(&phi.iter().map(|x| (2.0 * x).sin()).collect::<Vec<_>>());
    assert!(c2.abs() < 5.0 * (0.5 / n).sqrt() && s2.abs() < 5.0 * (0.5 / n).sqrt());
    // Kolmogorov–Smirnov against U[0, π): D√n < 1.95 (p = 0.001).
    let mut u: Vec<f64> = phi.iter().map(|x| x / PI).collect();
    u.sort_by(f64::total_cmp);
    let d = u
        .iter()
        .enumerate()
        .map(|(i, &x)| (x - i as f64 / n).abs().max(((i + 1) as f64 / n - x).abs()))
        .fold(0.0, f64::max);
    assert!(d * n.sqrt() < 1.95, "KS D√n = {}", d * n.sqrt());
    let f = gen_ok(
        &PopulationSpec {
            orientation: Orientation::Fixed(-0.7),
            ..spec(500, 0.005)
        },
        1,
    );
    assert!(
        f.set
            .cracks()
            .iter()
            .all(|c| c.phi.to_bits() == (-0.7f64).to_bits())
    );
}

fn mean_nn_ratio(p: &GeneratedPopulation) -> f64 {
    // Mean nearest-neighbour distance over the Poisson value 0.5/√λ, λ = N/(W H).
    let lambda = p.set.len() as f64 / (p.width * p.height);
    mean(&nearest_neighbour_distances(&p.set)) / (0.5 / lambda.sqrt())
}

#[test]
fn cluster_processes_cluster() {
    let n = 2000;
    let base = spec(n, 0.0005);
    let u = mean_nn_ratio(&gen_ok(&base, 1));
    // Binomial points in a bounded box: edge effects raise the ratio by a few per cent;
    // the hard core (2 a ≈ 0.001 ≪ 0.011) is negligible.
    assert!((0.95..1.15).contains(&u), "uniform ratio {u}");
    for centres in [
        Centres::Thomas {
            parents: 20,
            radius: 0.02,
        },
        Centres::Matern {
            parents: 20,
            radius: 0.03,
        },
    ] {
        let p = gen_ok(&PopulationSpec { centres, ..base }, 2);
        let r = mean_nn_ratio(&p);
        // 100 points per cluster of area ~π R²: local spacing ~0.5/√(100/(π R²)) ≈ 0.002,
        // a ratio ≈ 0.2; "clearly below 1" is < 0.5.
        assert!(r < 0.5, "{centres:?}: ratio {r}");
        assert_eq!(p.parents.len(), 20);
        assert_eq!(p.parent_of.len(), n);
    }
}

#[test]
fn cluster_offsets_follow_their_law() {
    // Tiny cracks (ā = 3e-5: rejection probability ≲ 0.2 % at a cluster's core, so it
    // hardly biases the offsets); only parents farther than 6 R from every edge, so the
    // box truncation is < 1e-8.
    let r = 0.01;
    let inner = |p: (f64, f64)| p.0.min(p.1).min(1.0 - p.0).min(1.0 - p.1) > 6.0 * r;
    for (centres, e_d2, sd_d2, seed) in [
        // Thomas: d² = R²(z1² + z2²) ~ Exp(mean 2R²), std 2R².
        (
            Centres::Thomas {
                parents: 10,
                radius: r,
            },
            2.0 * r * r,
            2.0 * r * r,
            21,
        ),
        // Matérn: d² uniform on [0, R²], mean R²/2, std R²/√12; and d ≤ R always.
        (
            Centres::Matern {
                parents: 10,
                radius: r,
            },
            0.5 * r * r,
            r * r / 12f64.sqrt(),
            22,
        ),
    ] {
        let p = gen_ok(
            &PopulationSpec {
                centres,
                ..spec(4000, 3e-5)
            },
            seed,
        );
        let d2: Vec<f64> = p
            .set
            .cracks()
            .iter()
            .zip(&p.parent_of)
            .filter(|(_, k)| inner(p.parents[**k]))
            .map(|(c, &k)| (c.x - p.parents[k].0).powi(2) + (c.y - p.parents[k].1).powi(2))
            .collect();
        assert!(d2.len() > 500, "{} offspring away from the edges", d2.len());
        let se = sd_d2 / (d2.len() as f64).sqrt();
        assert!(
            (mean(&d2) - e_d2).abs() < 5.0 * se,
            "{centres:?}: {} vs {e_d2}",
            mean(&d2)
        );
        if let Centres::Matern { .. } = centres {
            assert!(d2.iter().all(|&x| x <= r * r * (1.0 + 1e-12)));
        }
    }
}
