//! Property tests (proptest): CSV read ∘ write is the identity on arbitrary valid crack
//! sets, arbitrary bytes never panic the crack CSV and study TOML readers, and the
//! uncoupled W* (Eq. 44 summed) does not depend on the units.

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::uncoupled::dissipation;
use proptest::prelude::*;
use std::path::Path;

/// Non-intersecting cracks on a grid of pitch 4 with a < 1.9 (never touching), with
/// arbitrary finite bit patterns for the fractional parts: exercises the shortest
/// round-trip float formatting.
fn grid_set() -> impl Strategy<Value = CrackSet> {
    prop::collection::vec((0.01f64..1.9, -1e3f64..1e3, 0.0f64..1.0, 0.0f64..1.0), 1..12).prop_map(|v| {
        let side = (v.len() as f64).sqrt().ceil() as usize;
        let cracks = v
            .iter()
            .enumerate()
            .map(|(k, &(a, phi, ox, oy))| {
                let (i, j) = (k % side, k / side);
                Crack::new(4.0 * i as f64 + 0.1 * ox, 4.0 * j as f64 + 0.1 * oy, a, phi)
            })
            .collect();
        CrackSet::new(cracks).expect("grid pitch 4 > 2 a_max + offsets")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Bit-exact round trip (no tolerance: shortest round-trip formatting is exact).
    #[test]
    fn csv_round_trip_is_bit_exact(set in grid_set()) {
        let text = set.to_csv(&["property test".into()]);
        let back = CrackSet::parse_csv(&text, Path::new("p.csv")).unwrap();
        prop_assert_eq!(set.len(), back.len());
        for (a, b) in set.cracks().iter().zip(back.cracks()) {
            prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
            prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
            prop_assert_eq!(a.a.to_bits(), b.a.to_bits());
            prop_assert_eq!(a.phi.to_bits(), b.phi.to_bits());
        }
    }

    /// Arbitrary bytes (through the file reader, so non-UTF-8 too) give Ok or Err, never a panic.
    #[test]
    fn csv_reader_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let dir = std::env::temp_dir().join(format!("crackdamp-props-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fuzz.csv");
        std::fs::write(&path, &bytes).unwrap();
        let _ = CrackSet::read_csv(&path);
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = CrackSet::parse_csv(text, Path::new("fuzz.csv"));
            let _ = crackdamp::study::config::StudyConfig::from_toml(text, Path::new("fuzz.toml"));
        }
    }

    /// CSV-shaped text around a valid header: stresses the row parser rather than the header.
    #[test]
    fn csv_rows_never_panic(rows in prop::collection::vec("[-0-9.,eE naif#]{0,30}", 0..8)) {
        let text = format!("x,y,a,phi\n{}\n", rows.join("\n"));
        let _ = CrackSet::parse_csv(&text, Path::new("rows.csv"));
    }

    /// Arbitrary text to the study-config reader: Ok or Err, never a panic.
    #[test]
    fn toml_reader_never_panics(text in "[a-z_=\\[\\]\"0-9., \n-]{0,200}") {
        let _ = crackdamp::study::config::StudyConfig::from_toml(&text, Path::new("fuzz.toml"));
    }

    /// W* (uncoupled) is the same when μ, p0 and all lengths are scaled independently by
    /// 1e-9 … 1e12: the sum is done in non-dimensional form, so only the rounding of the
    /// scaled inputs (a few ulp) differs; 1e-9 relative (the brief's bar) is loose by ~6
    /// orders. The thresholds are ratios and the branches discrete: both must agree.
    #[test]
    fn uncoupled_w_star_is_unit_free(
        set in grid_set(),
        el in -9.0f64..12.0, em in -9.0f64..12.0, ep in -9.0f64..12.0,
        f in 0.0f64..1.0, lambda in 0.0f64..3.0,
    ) {
        let (ls, ms, ps) = (10f64.powf(el), 10f64.powf(em), 10f64.powf(ep));
        let s0 = Stress::new(-1.0, 0.3, -0.8);
        let s1 = Stress::new(0.2, 1.0, -0.1);
        let mat = Material::new(1.0, 0.3, Plane::Strain).unwrap();
        let base = dissipation(&set, &mat, &LoadCase::new(f, s0, s1), lambda).unwrap();
        let scaled_set = CrackSet::new(
            set.cracks().iter().map(|c| Crack::new(c.x * ls, c.y * ls, c.a * ls, c.phi)).collect(),
        ).unwrap();
        let mat2 = Material::new(ms, 0.3, Plane::Strain).unwrap();
        let r = dissipation(&scaled_set, &mat2, &LoadCase::new(f, s0, s1).with_p0(ps), lambda).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        prop_assert!(close(base.w_star, r.w_star), "{} vs {}", base.w_star, r.w_star);
        prop_assert_eq!(&base.branches, &r.branches);
        match (base.lambda_uncoupled, r.lambda_uncoupled) {
            (Some(a), Some(b)) => prop_assert!(close(a, b)),
            (a, b) => prop_assert_eq!(a, b),
        }
        match (base.lambda_zero_dissipation, r.lambda_zero_dissipation) {
            (Some(a), Some(b)) => prop_assert!(close(a, b)),
            (a, b) => prop_assert_eq!(a, b),
        }
        // W itself carries the units: W = W* (κ+1) p0² ā² / μ.
        let w = r.w_star * (mat2.kappa() + 1.0) * ps * ps * scaled_set.mean_a().powi(2) / ms;
        prop_assert!(close(w, r.w_total) || (w == 0.0 && r.w_total == 0.0));
    }

    /// The coupled steady cycle (exact solver) of a random small system gives the same W*,
    /// β, status, cycles and events when μ, p0 and all lengths are scaled independently by
    /// 1e-9…1e12. Every tolerance of the protocol and the solver is relative to the
    /// problem's scales, so only round-off of the scaled inputs (a few ulp, amplified by the
    /// event sequence to ~1e-13) differs; 1e-9 relative is the brief's bar. A W that both
    /// runs report as shaken down (`|W| ≤ w_tol`, the solver's force resolution times the
    /// slip travelled) is round-off of a zero W, whose digits carry no units relation (seen:
    /// n = 3, seed = 73, W* = −1.81473e-10 in both, equal to only 1.3e-6). A W far below its
    /// natural scale (W* ≪ 1, i.e. W ≪ Fs²/k) comes from slips that are small differences of
    /// states of size Fs/k, each with an absolute round-off of a few ulp of Fs/k, so it is
    /// compared to 1e-13 in W* units (≈ 500 ulp of the scale) on top of the 1e-9 relative
    /// (seen: n = 3, seed = 62, p0 = 10^2.06, W* = 1.6238155e-8 in one unit system and
    /// 1.6238156e-8 in the other, 1.05e-15 apart: W = 26 `w_tol`, not shaken down).
    #[test]
    fn steady_cycle_w_star_and_beta_are_unit_free(
        n in 2usize..6, seed in 0u64..1000,
        el in -9.0f64..12.0, em in -9.0f64..12.0, ep in -9.0f64..12.0,
        f in 0.1f64..1.0, lambda in 0.2f64..3.0,
    ) {
        use crackdamp::solver::{NoTrace, cycle::{CycleOptions, LoadProgram, run_cycles}};
        use crackdamp::system::{Coupling, FrictionSystem};
        let set = crackdamp::samples::rejection_set(n, 0.08, seed);
        let (ls, ms, ps) = (10f64.powf(el), 10f64.powf(em), 10f64.powf(ep));
        let case = LoadCase::new(f, Stress::new(-1.0, 0.3, -0.8), Stress::new(0.2, 1.0, -0.1));
        let run = |set: &CrackSet, mat: &Material, case: &LoadCase| {
            let sys = FrictionSystem::from_load_case(set, mat, case, Coupling::Full).unwrap();
            let r = run_cycles(&sys, &LoadProgram::proportional(&sys, lambda), None, &CycleOptions::default(), &mut NoTrace);
            let w_star = r.w.map(|w| mat.w_star(w, case.p0, set.mean_a()));
            (r, w_star)
        };
        let mat = Material::new(1.0, 0.3, Plane::Strain).unwrap();
        let (a, wa) = run(&set, &mat, &case);
        let scaled_set = CrackSet::new(
            set.cracks().iter().map(|c| Crack::new(c.x * ls, c.y * ls, c.a * ls, c.phi)).collect(),
        ).unwrap();
        let mat2 = Material::new(ms, 0.3, Plane::Strain).unwrap();
        let (b, wb) = run(&scaled_set, &mat2, &case.with_p0(ps));
        prop_assert_eq!(a.status, b.status);
        prop_assert_eq!(a.cycles, b.cycles);
        prop_assert_eq!(a.events, b.events);
        prop_assert_eq!(a.beta, b.beta);
        prop_assert_eq!(a.shakes_down, b.shakes_down);
        if let (Some(x), Some(y)) = (wa, wb) {
            let zero = a.shakes_down && b.shakes_down;
            prop_assert!(zero || (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-13, "W* {} vs {}", x, y);
        } else {
            prop_assert_eq!(wa.is_some(), wb.is_some());
        }
    }
}
