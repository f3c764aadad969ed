//! Random populations and the interaction coefficient (Eq. 42): checks against brute force,
//! exact scaling laws, closed-form moments of the size laws, and the CLI.
//!
//! Statistical tolerances are 5 standard errors computed from the exact law (a fixed seed
//! makes each check deterministic; 5σ means a correct generator fails a given check with
//! probability ~6e-7 for a new seed). With 20 000 samples, 5σ on the mean is 1 % of ā for the
//! uniform law (w = 0.5), 1.8 % for the log-normal with cv = 0.5 and 7 % with cv = 2, so a
//! misparametrised mean (e.g. forgetting the −σ²/2, a 12 % error at cv = 0.5) fails.

use crackdamp::geometry::{Crack, CrackSet, TOUCH_TOL, segment_distance};
use crackdamp::population::{
    Centres, GeneratedPopulation, Orientation, PopulationSpec, SizeLaw, generate, interaction_coefficient,
    min_centre_distance, nearest_neighbour_distances, rescale_to_interaction,
    rescale_to_interaction_with_gap,
};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn spec(n: usize, mean_a: f64) -> PopulationSpec {
    PopulationSpec {
        n,
        mean_a,
        ..PopulationSpec::default()
    }
}

fn gen_ok(s: &PopulationSpec, seed: u64) -> GeneratedPopulation {
    generate(s, seed).unwrap_or_else(|e| panic!("{s:?}: {e}"))
}

/// O(N²) reference for Eq. (42) and the minimum centre distance.
fn brute_force(set: &CrackSet) -> (f64, f64) {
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

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn variance(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64
}

fn sizes(p: &GeneratedPopulation) -> Vec<f64> {
    p.set.cracks().iter().map(|c| c.a).collect()
}

fn scaled(set: &CrackSet, c: f64) -> CrackSet {
    CrackSet::new(
        set.cracks()
            .iter()
            .map(|k| Crack::new(c * k.x, c * k.y, k.a, k.phi))
            .collect(),
    )
    .unwrap()
}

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

// ---------------------------------------------------------------- Eq. (42)

#[test]
fn interaction_coefficient_matches_hand_values() {
    // Two cracks 2 apart: I = (0.5/2 + 0.25/2)/2.
    let s = CrackSet::new(vec![
        Crack::new(0.0, 0.0, 0.5, 0.0),
        Crack::new(0.0, 2.0, 0.25, 1.0),
    ])
    .unwrap();
    assert!(rel(interaction_coefficient(&s), 0.1875) < 1e-15);
    assert!(rel(min_centre_distance(&s).unwrap(), 2.0) < 1e-15);
    // Collinear centres 0, 1, 3 (a = 0.1, vertical cracks): r_min = 1, 1, 2.
    let s = CrackSet::new(
        [0.0, 1.0, 3.0]
            .iter()
            .map(|&x| Crack::new(x, 0.0, 0.1, PI / 2.0))
            .collect(),
    )
    .unwrap();
    assert!(rel(interaction_coefficient(&s), 0.25 / 3.0) < 1e-15);
    assert_eq!(nearest_neighbour_distances(&s), vec![1.0, 1.0, 2.0]);
    // A single crack has no neighbour: I = 0 by definition, no minimum distance.
    let s = CrackSet::new(vec![Crack::new(0.3, 0.4, 0.1, 0.0)]).unwrap();
    assert!(interaction_coefficient(&s).abs() < f64::MIN_POSITIVE);
    assert!(min_centre_distance(&s).is_none() && nearest_neighbour_distances(&s).is_empty());
}

#[test]
fn interaction_coefficient_matches_brute_force() {
    // Grid r_min and the reference differ by ≤ 2 ulps per term (sqrt of squares vs
    // hypot); the sums then agree to ~N ε relative — 1e-12 covers N = 2000.
    let centres = [
        Centres::Uniform,
        Centres::Thomas {
            parents: 5,
            radius: 0.03,
        },
        Centres::Matern {
            parents: 3,
            radius: 0.05,
        },
    ];
    let mut checked = 0;
    for (k, &n) in [2usize, 3, 10, 137, 2000].iter().enumerate() {
        for (m, &centres) in centres.iter().enumerate() {
            let s = PopulationSpec {
                centres,
                size_law: SizeLaw::LogNormal { cv: 0.7 },
                width: if m == 1 { 3.0 } else { 1.0 },
                height: if m == 2 { 0.5 } else { 1.0 },
                ..spec(n, 0.2 / (n as f64).sqrt())
            };
            let p = gen_ok(&s, 100 + (k * 3 + m) as u64);
            let (i_bf, d_bf) = brute_force(&p.set);
            let i = interaction_coefficient(&p.set);
            assert!(rel(i, i_bf) < 1e-12, "n={n} {centres:?}: {i} vs {i_bf}");
            assert!(rel(p.interaction, i_bf) < 1e-12);
            assert!(rel(min_centre_distance(&p.set).unwrap(), d_bf) < 1e-15);
            checked += 1;
        }
    }
    assert_eq!(checked, 15);
}

#[test]
fn interaction_scales_as_one_over_c() {
    // I(c) = I(1)/c exactly in real arithmetic; in floats each r_min carries a few ulps,
    // so 1e-13 relative.
    // Small cracks (ā = 2e-4) so that shrinking by 2 stays valid.
    let p = gen_ok(&spec(300, 2e-4), 5);
    let i1 = interaction_coefficient(&p.set);
    for c in [0.5, 0.9, 2.0, 3.7, 1e3] {
        let ic = interaction_coefficient(&scaled(&p.set, c));
        assert!(rel(ic * c, i1) < 1e-13, "c={c}: {ic} vs {i1}/c");
    }
}

#[test]
fn rescale_hits_target() {
    let p = gen_ok(&spec(200, 0.005), 9);
    let i1 = p.interaction;
    // Up-scaling targets, and one 2 % above I(1) (shrinking by 1/1.02, still valid).
    for target in [0.01, 0.1, 1.02 * i1] {
        let (s, c) = rescale_to_interaction(&p.set, target).unwrap();
        assert!(rel(interaction_coefficient(&s), target) < 1e-12, "{target}");
        assert!(rel(c, i1 / target) < 1e-15);
        // a and phi are untouched, centres multiplied by c.
        for (k, o) in s.cracks().iter().zip(p.set.cracks()) {
            assert_eq!((k.a, k.phi), (o.a, o.phi));
            assert!(rel(k.x, c * o.x) < 1e-15 || o.x.abs() < 1e-300);
        }
    }
    // Through the spec: the box is scaled by the same factor.
    let s = PopulationSpec {
        target_interaction: Some(0.1),
        width: 2.0,
        ..spec(100, 0.01)
    };
    let q = gen_ok(&s, 3);
    assert!(rel(q.interaction, 0.1) < 1e-12, "{}", q.interaction);
    assert!(rel(q.width, 2.0 * q.rescale_factor) < 1e-15 && rel(q.height, q.rescale_factor) < 1e-15);
    let (x0, y0, x1, y1) = q.set.bounding_box();
    assert!(x0 >= 0.0 && y0 >= 0.0 && x1 <= q.width && y1 <= q.height);
}

#[test]
fn rescale_into_intersection_is_a_clear_error() {
    let p = gen_ok(&spec(100, 0.01), 1);
    let e = rescale_to_interaction(&p.set, 50.0).unwrap_err().to_string();
    assert!(e.contains("intersect") && e.contains("at most I ="), "{e}");
    // The bound in the message is honest: a target 1 % above it also fails.
    let bound: f64 = e
        .split("at most I = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(bound > p.interaction && bound < 50.0);
    assert!(rescale_to_interaction(&p.set, bound * 1.01).is_err());
    // With a gap the limit is reached earlier.
    let (_, c) = rescale_to_interaction(&p.set, p.interaction * 1.05).unwrap();
    assert!(c < 1.0);
    assert!(rescale_to_interaction_with_gap(&p.set, p.interaction * 1.05, 1.0).is_err());
    // Invalid targets and a single crack.
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            rescale_to_interaction(&p.set, t)
                .unwrap_err()
                .to_string()
                .contains("> 0")
        );
    }
    let one = CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, 0.0)]).unwrap();
    let e = rescale_to_interaction(&one, 0.3).unwrap_err().to_string();
    assert!(e.contains("single crack"), "{e}");
}

#[test]
fn intersection_under_scaling_is_an_interval() {
    // The claim behind the reported bound: for a pair, the offending scales c form an
    // interval [0, c*]. Check on random pairs over a fine grid of c.
    let p = gen_ok(&spec(60, 0.05), 77);
    let c = p.set.cracks();
    for i in 0..c.len() {
        for j in (i + 1)..c.len() {
            let mut apart = false;
            for k in 1..=400 {
                let s = k as f64 / 400.0;
                let a = Crack::new(s * c[i].x, s * c[i].y, c[i].a, c[i].phi);
                let b = Crack::new(s * c[j].x, s * c[j].y, c[j].a, c[j].phi);
                let close = segment_distance(&a, &b) <= TOUCH_TOL * (a.a + b.a);
                assert!(!(apart && close), "pair {i},{j} re-intersects at c = {s}");
                apart |= !close;
            }
        }
    }
}

// ---------------------------------------------------------------- reproducibility, validity

#[test]
fn same_seed_same_file_different_seed_different_file() {
    let specs = [
        spec(500, 0.005),
        PopulationSpec {
            size_law: SizeLaw::PowerLaw {
                alpha: 2.5,
                ratio: 30.0,
            },
            centres: Centres::Thomas {
                parents: 7,
                radius: 0.05,
            },
            gap: 1e-3,
            target_interaction: Some(0.2),
            ..spec(500, 0.004)
        },
        PopulationSpec {
            size_law: SizeLaw::LogNormal { cv: 1.0 },
            centres: Centres::Matern {
                parents: 4,
                radius: 0.1,
            },
            orientation: Orientation::Fixed(0.3),
            ..spec(500, 0.004)
        },
    ];
    for s in &specs {
        let a = gen_ok(s, 42).to_csv(&["extra".into()]);
        let b = gen_ok(s, 42).to_csv(&["extra".into()]);
        let c = gen_ok(s, 43).to_csv(&["extra".into()]);
        assert_eq!(a, b);
        assert_ne!(a, c);
        // Provenance survives as comments; the cracks round-trip bit for bit.
        assert!(a.contains("# seed: 42") && a.contains("# spec: {") && a.contains("# extra"));
        let back = CrackSet::parse_csv(&a, Path::new("p.csv")).unwrap();
        assert_eq!(back, gen_ok(s, 42).set);
    }
}

#[test]
fn pinned_realisation_for_the_default_seed() {
    // Regression pin, not an independent truth: these rows were produced by this
    // implementation (ChaCha8 via rand_chacha 0.9, rand 0.9's 53-bit [0, 1) floats). With
    // uniform sizes, orientations and centres no transcendental enters the draws (phi = π u),
    // so they are portable bit for bit. If this fails, the draw sequence changed and files
    // published with a seed can no longer be regenerated: declare it.
    let p = gen_ok(&spec(5, 0.01), crackdamp::population::DEFAULT_SEED);
    let text = p.set.to_csv(&[]);
    assert_eq!(
        text,
        "x,y,a,phi\n\
         0.8703014667863268,0.5784124356457342,0.008806763665722826,1.567073510789947\n\
         0.4127840612201741,0.8175225321806282,0.005189409247411437,2.359100021908674\n\
         0.6165498228848839,0.005975894589618336,0.014403601790768432,2.412972416551383\n\
         0.8249159594779791,0.15724939030079,0.007845229524242481,1.1205753835322039\n\
         0.9484527408601111,0.23624198418818576,0.014027502289378695,1.599649814183353\n"
    );
    assert_eq!(p.attempts, 5);
}

#[test]
fn streams_are_independent_of_the_centre_process() {
    // Sizes (stream 0) and orientations (stream 1) do not depend on how centres are drawn.
    let u = gen_ok(&spec(300, 0.003), 8);
    let t = gen_ok(
        &PopulationSpec {
            centres: Centres::Thomas {
                parents: 3,
                radius: 0.1,
            },
            ..spec(300, 0.003)
        },
        8,
    );
    for (a, b) in u.set.cracks().iter().zip(t.set.cracks()) {
        assert_eq!((a.a.to_bits(), a.phi.to_bits()), (b.a.to_bits(), b.phi.to_bits()));
    }
    assert_ne!(u.set.cracks()[0].x.to_bits(), t.set.cracks()[0].x.to_bits());
}

#[test]
fn generated_sets_are_valid() {
    // Brute-force O(N²) check, independent of the generator's grid, for every law and
    // centre process, with and without a gap; centres lie in the box [0, W) × [0, H).
    let laws = [
        SizeLaw::Fixed,
        SizeLaw::Uniform { spread: 0.9 },
        SizeLaw::LogNormal { cv: 1.5 },
        SizeLaw::PowerLaw {
            alpha: 1.0,
            ratio: 50.0,
        },
    ];
    let procs = [
        Centres::Uniform,
        Centres::Thomas {
            parents: 4,
            radius: 0.15,
        },
        Centres::Matern {
            parents: 4,
            radius: 0.25,
        },
    ];
    let mut seed = 0;
    for law in laws {
        for centres in procs {
            for gap in [0.0, 0.01] {
                seed += 1;
                // Fairly dense: N ā² / (W H) = 0.058 in a 2 × 0.5 box.
                let s = PopulationSpec {
                    size_law: law,
                    centres,
                    gap,
                    width: 2.0,
                    height: 0.5,
                    ..spec(400, 0.012)
                };
                let p = gen_ok(&s, seed);
                let c = p.set.cracks();
                assert_eq!(c.len(), 400);
                for (i, k) in c.iter().enumerate() {
                    assert!(
                        k.x >= 0.0 && k.x < 2.0 && k.y >= 0.0 && k.y < 0.5,
                        "{law:?} {centres:?}"
                    );
                    for (j, m) in c.iter().enumerate().skip(i + 1) {
                        let d = segment_distance(k, m);
                        assert!(
                            d > gap.max(TOUCH_TOL * (k.a + m.a)),
                            "{law:?} {centres:?} gap {gap}: cracks {i},{j} at {d}"
                        );
                    }
                }
                assert!(p.attempts >= 400);
            }
        }
    }
}

#[test]
fn hundred_thousand_cracks_in_a_few_seconds() {
    // ā = 0.1/√N: density N ā² = 0.01, Poisson estimate I ≈ ā π √N ≈ 0.31.
    let n = 100_000;
    let t = Instant::now();
    let p = gen_ok(&spec(n, 0.1 / (n as f64).sqrt()), 11);
    let i = interaction_coefficient(&p.set);
    let dt = t.elapsed().as_secs_f64();
    assert_eq!(p.set.len(), n);
    assert!((0.2..0.4).contains(&i), "I = {i}");
    assert!(dt < 5.0, "took {dt} s");
}

#[test]
fn impossible_density_is_an_error_in_bounded_time() {
    for (n, a, attempts) in [(10_000, 0.1, 10_000), (2_000, 0.05, 20), (100_000, 0.05, 10_000)] {
        let t = Instant::now();
        let s = PopulationSpec {
            max_attempts: attempts,
            ..spec(n, a)
        };
        let e = generate(&s, 1).unwrap_err().to_string();
        let dt = t.elapsed().as_secs_f64();
        assert!(
            e.contains("density") && e.contains("too high") && e.contains("placed") && e.contains("attempts"),
            "{e}"
        );
        // Library errors name fields (mean_a, width, height), never CLI flags.
        assert!(
            e.contains("mean_a") && e.contains("width") && !e.contains("--"),
            "{e}"
        );
        assert!(dt < 5.0, "took {dt} s");
    }
}

#[test]
fn invalid_specs_are_rejected_with_their_range() {
    let base = spec(10, 0.01);
    let cases: Vec<(PopulationSpec, &str)> = vec![
        (PopulationSpec { n: 0, ..base }, "1 ≤ n"),
        (PopulationSpec { mean_a: 0.0, ..base }, "> 0"),
        (
            PopulationSpec {
                mean_a: f64::NAN,
                ..base
            },
            "> 0",
        ),
        (PopulationSpec { width: -1.0, ..base }, "invalid width"),
        (
            PopulationSpec {
                height: f64::INFINITY,
                ..base
            },
            "invalid height",
        ),
        (
            PopulationSpec {
                orientation: Orientation::Fixed(f64::NAN),
                ..base
            },
            "finite",
        ),
        (
            PopulationSpec {
                size_law: SizeLaw::Uniform { spread: 1.0 },
                ..base
            },
            "0 ≤ spread < 1",
        ),
        (
            PopulationSpec {
                size_law: SizeLaw::LogNormal { cv: 0.0 },
                ..base
            },
            "0 < cv ≤ 100",
        ),
        (
            PopulationSpec {
                size_law: SizeLaw::PowerLaw {
                    alpha: 11.0,
                    ratio: 10.0,
                },
                ..base
            },
            "−10 ≤ α ≤ 10",
        ),
        (
            PopulationSpec {
                size_law: SizeLaw::PowerLaw {
                    alpha: 2.0,
                    ratio: 1.0,
                },
                ..base
            },
            "1 < ratio",
        ),
        (
            PopulationSpec {
                centres: Centres::Thomas {
                    parents: 0,
                    radius: 0.1,
                },
                ..base
            },
            "1 ≤ parents",
        ),
        (
            PopulationSpec {
                centres: Centres::Matern {
                    parents: 2,
                    radius: 0.0,
                },
                ..base
            },
            "invalid radius",
        ),
        (PopulationSpec { gap: -1e-3, ..base }, "≥ 0"),
        (
            PopulationSpec {
                max_attempts: 0,
                ..base
            },
            "≥ 1",
        ),
        (
            PopulationSpec {
                target_interaction: Some(0.0),
                ..base
            },
            "> 0",
        ),
    ];
    for (s, needle) in cases {
        let e = generate(&s, 1).unwrap_err().to_string();
        assert!(e.contains(needle), "{s:?}: {e}");
        assert!(s.validate().is_err());
    }
    assert!(PopulationSpec::default().validate().is_ok());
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

// ---------------------------------------------------------------- CLI

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-population-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "status {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn cli_generate_then_info_round_trip() {
    let f = tmp("rt.csv");
    let g = json_of(
        &bin()
            .args([
                "generate", "--n", "300", "--mean-a", "0.004", "--seed", "7", "--json", "-o",
            ])
            .arg(&f)
            .output()
            .unwrap(),
    );
    let i = json_of(&bin().arg("info").arg(&f).arg("--json").output().unwrap());
    assert_eq!(g["n"], 300);
    assert_eq!(i["n"], 300);
    assert_eq!(g["seed"], 7);
    assert!(rel(g["rescale_factor"].as_f64().unwrap(), 1.0) < 1e-15);
    // The CSV round-trips bit for bit, so both commands see the same numbers.
    let (gi, ii) = (
        g["I"].as_f64().unwrap(),
        i["interaction_coefficient"].as_f64().unwrap(),
    );
    assert!(rel(gi, ii) < 1e-15, "{gi} vs {ii}");
    assert!(rel(g["mean_a"].as_f64().unwrap(), i["mean_a"].as_f64().unwrap()) < 1e-15);
    let set = CrackSet::read_csv(&f).unwrap();
    let (i_bf, d_bf) = brute_force(&set);
    assert!(rel(ii, i_bf) < 1e-12);
    assert!(rel(i["min_centre_distance"].as_f64().unwrap(), d_bf) < 1e-15);
    let bb: Vec<f64> = i["bounding_box"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let b = set.bounding_box();
    assert_eq!(bb, vec![b.0, b.1, b.2, b.3]);
    assert!(bb[0] >= 0.0 && bb[1] >= 0.0 && bb[2] < 1.0 && bb[3] < 1.0);
    // Provenance: version, options with defaults resolved, seed.
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.contains(&format!("# crackdamp {}", env!("CARGO_PKG_VERSION"))));
    assert!(text.contains("# options: crackdamp generate --n 300 --mean-a 0.004 --box 1,1 --seed 7"));
    assert!(text.contains("--size-law uniform --size-spread 0.5"));
}

#[test]
fn cli_same_seed_same_bytes_and_target_i() {
    let args = [
        "generate",
        "--n",
        "200",
        "--mean-a",
        "0.005",
        "--size-law",
        "powerlaw",
        "--power-alpha",
        "1",
        "--clusters",
        "5",
        "--cluster-radius",
        "0.1",
        "--cluster-kind",
        "matern",
        "--target-i",
        "0.25",
        "--box",
        "2,1",
        "--orientation",
        "-0.25",
    ];
    let (f1, f2) = (tmp("s1.csv"), tmp("s2.csv"));
    let g = json_of(
        &bin()
            .args(args)
            .arg("--json")
            .arg("-o")
            .arg(&f1)
            .output()
            .unwrap(),
    );
    let out = bin().args(args).arg("-o").arg(&f2).output().unwrap();
    assert!(out.status.success() && out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("generated 200 cracks"));
    assert_eq!(std::fs::read(&f1).unwrap(), std::fs::read(&f2).unwrap());
    assert!(rel(g["I"].as_f64().unwrap(), 0.25) < 1e-12);
    let c = g["rescale_factor"].as_f64().unwrap();
    let bx = g["box"].as_array().unwrap();
    assert!(rel(bx[0].as_f64().unwrap(), 2.0 * c) < 1e-15 && rel(bx[1].as_f64().unwrap(), c) < 1e-15);
    let set = CrackSet::read_csv(&f1).unwrap();
    assert!(
        set.cracks()
            .iter()
            .all(|k| k.phi.to_bits() == (-0.25f64).to_bits())
    );
}

#[test]
fn cli_info_single_crack() {
    let f = tmp("one.csv");
    std::fs::write(&f, "x,y,a,phi\n0.5,0.5,0.1,0\n").unwrap();
    let i = json_of(&bin().arg("info").arg(&f).arg("--json").output().unwrap());
    assert!(i["min_centre_distance"].is_null());
    assert!(i["interaction_coefficient"].as_f64().unwrap().abs() < f64::MIN_POSITIVE);
    let out = bin().arg("info").arg(&f).output().unwrap();
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("single crack"));
}

#[test]
fn cli_bad_options_exit_2_with_a_message() {
    let f = tmp("bad.csv");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--n", "0", "--mean-a", "0.01"], "1 ≤ n"),
        (vec!["--n", "10", "--mean-a", "-1"], "--mean-a"),
        (vec!["--n", "10", "--mean-a", "nan"], "--mean-a"),
        (vec!["--n", "10", "--mean-a", "0.01", "--box", "1"], "--box"),
        (vec!["--n", "10", "--mean-a", "0.01", "--box", "0,1"], "--box"),
        (vec!["--n", "10", "--mean-a", "0.01", "--target-i", "0"], "target"),
        (
            vec!["--n", "100", "--mean-a", "0.01", "--target-i", "100"],
            "intersect",
        ),
        (vec!["--n", "10000", "--mean-a", "0.1"], "too high"),
        (
            vec![
                "--n",
                "10",
                "--mean-a",
                "0.01",
                "--size-law",
                "fixed",
                "--size-spread",
                "0.2",
            ],
            "--size-spread",
        ),
        (
            vec!["--n", "10", "--mean-a", "0.01", "--size-spread", "1.5"],
            "0 ≤ spread < 1",
        ),
        (
            vec![
                "--n",
                "10",
                "--mean-a",
                "0.01",
                "--size-law",
                "powerlaw",
                "--power-ratio",
                "1",
            ],
            "1 < ratio",
        ),
        (
            vec!["--n", "10", "--mean-a", "0.01", "--clusters", "5"],
            "--cluster-radius",
        ),
        (
            vec!["--n", "10", "--mean-a", "0.01", "--cluster-kind", "matern"],
            "--clusters",
        ),
        (
            vec!["--n", "10", "--mean-a", "0.01", "--orientation", "abc"],
            "--orientation",
        ),
        (vec!["--n", "10", "--mean-a", "0.01", "--gap", "-1"], "gap"),
        (vec!["--n", "-3", "--mean-a", "0.01"], "--n"),
    ];
    for (args, needle) in cases {
        let out = bin()
            .arg("generate")
            .args(&args)
            .arg("-o")
            .arg(&f)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    // info: missing file, intersecting cracks.
    let out = bin().arg("info").arg(tmp("does-not-exist.csv")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::write(&f, "x,y,a,phi\n0,0,1,0\n0.5,0,1,1.5\n").unwrap();
    let out = bin().arg("info").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("intersect"), "{err}");
}

/// `info` in any length unit: two cracks with a = 1e300 at centre distance 3e300 have
/// I = (1/2)(1/3 + 1/3) = 1/3 and r_min = 3e300 (they reported I = 0 and a null distance
/// before: squares of 1e300 overflow). The grid works in a power-of-two unit, which is
/// exact, so the answer is the same as at a = 1 to the last bits of 3e300/1e300 (1e-15).
#[test]
fn cli_info_in_huge_and_tiny_units() {
    for (scale, name) in [(1e300, "huge.csv"), (1e-300, "tiny.csv"), (1.0, "unit.csv")] {
        let f = tmp(name);
        std::fs::write(
            &f,
            format!(
                "x,y,a,phi\n0,0,{s},0\n{t},0,{s},0.5\n",
                s = scale,
                t = 3.0 * scale
            ),
        )
        .unwrap();
        let i = json_of(&bin().arg("info").arg(&f).arg("--json").output().unwrap());
        let ic = i["interaction_coefficient"].as_f64().unwrap();
        assert!((ic - 1.0 / 3.0).abs() < 1e-15, "{scale}: I = {ic}");
        let d = i["min_centre_distance"].as_f64().expect("a distance, not null");
        assert!((d / (3.0 * scale) - 1.0).abs() < 1e-15, "{scale}: {d}");
    }
}
