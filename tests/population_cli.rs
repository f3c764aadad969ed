//! `crackdamp generate` and `crackdamp info` as a user sees them: round trip, same seed
//! same bytes with a target I, a single crack, bad options exiting 2 with a message, and
//! lengths in huge and tiny units.

mod common;

use common::population::*;
use crackdamp::geometry::CrackSet;
use std::path::PathBuf;
use std::process::Command;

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
