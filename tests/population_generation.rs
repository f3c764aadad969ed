//! Random populations are reproducible (same seed, same set; a pinned realisation;
//! independent streams), valid (no intersections, inside the domain), fast at N = 100 000,
//! and refuse impossible densities and invalid specs with their range.

mod common;

use common::population::*;
use crackdamp::geometry::{CrackSet, TOUCH_TOL, segment_distance};
use crackdamp::population::{
    Centres, Orientation, PopulationSpec, SizeLaw, generate, interaction_coefficient,
};
use std::path::Path;
use std::time::Instant;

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
