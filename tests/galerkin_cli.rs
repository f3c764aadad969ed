//! The crack-model options on the command line (`--model`, `--modes`, `--mode-tol`,
//! `--compare-models`): the default first-order output is unchanged (byte for byte on the
//! README's worked example, against outputs recorded before the options existed), the
//! higher-order model's cycle report, the comparison, and the errors naming options.

use std::process::{Command, Output};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/first_order");

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .current_dir(DATA)
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn recorded(name: &str) -> String {
    std::fs::read_to_string(format!("{DATA}/{name}")).unwrap()
}

/// Remove the machine-dependent keys (the available memory in `method_reason`, the solver
/// timings in `stats`) before comparing JSON text.
fn strip(mut v: serde_json::Value) -> String {
    if let Some(o) = v.as_object_mut() {
        o.remove("method_reason");
        o.remove("stats");
    }
    v.to_string()
}

const CASE: [&str; 7] = [
    "cracks.csv",
    "--friction",
    "0.6",
    "--s0",
    "-1,0,-1",
    "--s1",
    "0,1,0",
];

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = CASE.to_vec();
    v.extend_from_slice(extra);
    v
}

/// `cycle`, `shakedown`, `uncoupled` and `stiffness` without the new options print what
/// they printed before them: the text output byte for byte, the JSON output byte for byte
/// up to the machine-dependent keys.
#[test]
fn first_order_output_is_unchanged() {
    let mut cy = vec!["cycle"];
    cy.extend(args(&["--lambda", "1.5"]));
    let out = run(&cy);
    assert_eq!(String::from_utf8_lossy(&out.stdout), recorded("cycle.txt"));
    cy.push("--json");
    let now = json(&run(&cy));
    let then: serde_json::Value = serde_json::from_str(&recorded("cycle.json")).unwrap();
    assert_eq!(strip(now), strip(then));
    // --model first-order given explicitly is the default.
    cy.extend(["--model", "first-order"]);
    let explicit = json(&run(&cy));
    assert_eq!(
        strip(explicit),
        strip(serde_json::from_str(&recorded("cycle.json")).unwrap())
    );

    let mut sh = vec!["shakedown"];
    sh.extend(args(&[]));
    assert_eq!(String::from_utf8_lossy(&run(&sh).stdout), recorded("shake.txt"));
    sh.push("--json");
    let then: serde_json::Value = serde_json::from_str(&recorded("shake.json")).unwrap();
    assert_eq!(strip(json(&run(&sh))), strip(then));

    let mut un = vec!["uncoupled"];
    un.extend(args(&["--lambda", "1.5", "--json"]));
    assert_eq!(String::from_utf8_lossy(&run(&un).stdout), recorded("unc.json"));
    let st = run(&["stiffness", "cracks.csv", "--json"]);
    assert_eq!(String::from_utf8_lossy(&st.stdout), recorded("stiff.json"));
}

/// `cycle --model galerkin`: the crack-level report. `per_crack.W` sums the nodes' W_j to
/// W (relative 1e-12: a sum of the same terms in another order); β is the fraction of
/// cracks with an active node; the node values are under `per_node`.
#[test]
fn galerkin_cycle_report() {
    let mut a = vec!["cycle"];
    a.extend(args(&[
        "--lambda", "1.5", "--model", "galerkin", "--modes", "3", "--json",
    ]));
    let v = json(&run(&a));
    let w = v["W"].as_f64().unwrap();
    let per: Vec<f64> = v["per_crack"]["W"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(per.len(), 10);
    assert!((per.iter().sum::<f64>() - w).abs() <= 1e-12 * w.abs());
    assert_eq!(v["modes"], serde_json::json!(vec![3; 10]));
    assert_eq!(v["per_node"]["W"].as_array().unwrap().len(), 30);
    let active = v["per_crack"]["active"].as_array().unwrap();
    let beta = active.iter().filter(|x| x.as_bool().unwrap()).count() as f64 / 10.0;
    assert_eq!(v["beta"].as_f64().unwrap(), beta);
    assert!(v["nodes_active_fraction"].as_f64().unwrap() <= 1.0);
    for c in v["partial_slip_cracks"].as_array().unwrap() {
        let f = c["fraction"].as_f64().unwrap();
        assert!(f > 0.0 && f <= 1.0 && c["crack"].as_u64().unwrap() < 10);
    }
    assert!(v["W_star"].as_f64().unwrap() > 0.0);
    assert_eq!(v["state_at_g1"]["v"].as_array().unwrap().len(), 10);
}

/// `--compare-models` reports both values and `(first − converged)/|converged|`, the
/// difference recomputed here to round-off (1e-15 relative: one subtraction and division).
#[test]
fn compare_models() {
    let mut a = vec!["cycle"];
    a.extend(args(&[
        "--lambda",
        "1.5",
        "--compare-models",
        "--modes",
        "4",
        "--json",
    ]));
    let v = json(&run(&a));
    let c = &v["compare_models"];
    let (fo, g) = (
        c["first_order"]["W"].as_f64().unwrap(),
        c["galerkin"]["W"].as_f64().unwrap(),
    );
    assert_eq!(fo, v["W"].as_f64().unwrap());
    let d = c["relative_difference"]["W"].as_f64().unwrap();
    assert!((d - (fo - g) / g).abs() <= 1e-15 * d.abs().max(1e-300));
    assert_eq!(c["galerkin"]["modes"], serde_json::json!(vec![4; 10]));

    let mut s = vec!["shakedown"];
    s.extend(args(&["--compare-models", "--modes", "2", "--json"]));
    let v = json(&run(&s));
    let c = &v["compare_models"];
    assert_eq!(c["first_order"]["lambda2"], v["lambda2"]);
    assert!(c["galerkin"]["lambda2"].as_f64().unwrap() > 0.0);
    assert!(c["relative_difference"]["lambda1"].is_number());
}

/// Errors name the options: the large-N method with a model comparison, `--modes 0`,
/// `--compare-models` on a single-model command, `--model galerkin` with a bare system.
#[test]
fn option_errors() {
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            [
                vec!["cycle"],
                args(&[
                    "--lambda",
                    "1",
                    "--model",
                    "galerkin",
                    "--compare-models",
                    "--modes",
                    "2",
                    "--method",
                    "large-n",
                ]),
            ]
            .concat(),
            &["--method", "large-n", "comparison"],
        ),
        (
            [
                vec!["shakedown"],
                args(&["--model", "galerkin", "--modes", "2", "--method", "large-n"]),
            ]
            .concat(),
            &["--method", "large-n", "higher-order model", "galerkin"],
        ),
        (
            [
                vec!["cycle"],
                args(&["--lambda", "1", "--model", "galerkin", "--modes", "0"]),
            ]
            .concat(),
            &["--modes"],
        ),
        (
            [
                vec!["cycle"],
                args(&["--lambda", "1", "--model", "galerkin", "--modes", "x"]),
            ]
            .concat(),
            &["--modes"],
        ),
        (
            vec!["stiffness", "cracks.csv", "--compare-models"],
            &["--compare-models"],
        ),
        (
            [vec!["uncoupled"], args(&["--lambda", "1", "--compare-models"])].concat(),
            &["--compare-models"],
        ),
    ];
    for (a, words) in cases {
        let out = run(&a);
        assert_eq!(out.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        for w in words {
            assert!(err.contains(w), "{a:?}: {err}");
        }
    }
}
