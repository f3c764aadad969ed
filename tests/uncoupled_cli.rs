//! `crackdamp uncoupled` as a user sees it: the JSON shape and its values against the
//! library, and bad inputs exiting 2 with a message.

use approx::assert_relative_eq;
use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::uncoupled::*;

// ------------------------------------------------------------------------------------
// CLI
// ------------------------------------------------------------------------------------

fn temp_csv(name: &str, body: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("crackdamp-uncoupled-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_json_shape_and_values() {
    let path = temp_csv("two.csv", "# two cracks\nx,y,a,phi\n0,0,1,0.3\n5,0,0.5,1.2\n");
    let p = path.to_str().unwrap();
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1.5",
        "--p0",
        "2",
        "--mu",
        "3",
        "--nu",
        "0.3",
        "--plane",
        "stress",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.trim().lines().count(), 1, "exactly one JSON object");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let set = CrackSet::parse_csv("x,y,a,phi\n0,0,1,0.3\n5,0,0.5,1.2\n", std::path::Path::new("x")).unwrap();
    let mat = Material::new(3.0, 0.3, Plane::Stress).unwrap();
    let case = LoadCase::new(0.5, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)).with_p0(2.0);
    let r = dissipation(&set, &mat, &case, 1.5).unwrap();
    assert!(r.w_total > 0.0);
    assert_relative_eq!(j["W"].as_f64().unwrap(), r.w_total, max_relative = 1e-15);
    assert_relative_eq!(j["W_star"].as_f64().unwrap(), r.w_star, max_relative = 1e-15);
    let pc: Vec<f64> = j["per_crack"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(pc.len(), 2);
    for (a, b) in pc.iter().zip(&r.per_crack) {
        assert_relative_eq!(*a, *b, max_relative = 1e-15);
    }
    assert_eq!(j["branches"].as_array().unwrap().len(), 2);
    assert_relative_eq!(
        j["lambda_uncoupled"].as_f64().unwrap(),
        r.lambda_uncoupled.unwrap(),
        max_relative = 1e-15
    );
    assert!(j["lambda_zero_dissipation"].is_number() || j["lambda_zero_dissipation"].is_null());
    // Null thresholds come with notes.
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,0,0",
        "--lambda",
        "1",
        "--json",
    ]);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["lambda_uncoupled"].is_null() && j["lambda_zero_dissipation"].is_null());
    assert!(j["notes"].as_array().unwrap().len() >= 2);
    assert!(j["W"].as_f64().unwrap() == 0.0);
    // Human-readable output works too.
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1",
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("lambda_uncoupled"));
    assert!(cli(&["uncoupled", "--help"]).status.success());
}

#[test]
fn cli_bad_inputs_exit_2() {
    let path = temp_csv("one.csv", "x,y,a,phi\n0,0,1,0.3\n");
    let p = path.to_str().unwrap();
    let base = [
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1",
        "--json",
    ];
    let with = |opt: &str, val: &str| -> Vec<String> {
        let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        let i = v.iter().position(|s| s == opt).unwrap();
        v[i + 1] = val.to_string();
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (with("--friction", "-0.1"), "--friction"),
        (with("--friction", "nan"), "--friction"),
        (with("--lambda", "-1"), "--lambda"),
        (with("--lambda", "inf"), "--lambda"),
        (with("--s0", "1,2"), "--s0"),
        (with("--s1", "1,x,2"), "--s1"),
        (
            [base.to_vec(), vec!["--p0", "0"]]
                .concat()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--p0",
        ),
        (
            [base.to_vec(), vec!["--mu", "-1"]]
                .concat()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--mu",
        ),
        (with(p, "/nonexistent/cracks.csv"), "nonexistent"),
    ];
    for (args, needle) in cases {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_crackdamp"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(needle),
            "{args:?}: stderr `{err}` should name {needle}"
        );
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
        assert!(!err.contains("panicked"));
    }
    // Missing required option (clap) also exits 2.
    assert_eq!(cli(&["uncoupled", p, "--friction", "0.5"]).status.code(), Some(2));
}
