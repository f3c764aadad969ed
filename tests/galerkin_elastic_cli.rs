//! `crackdamp elastic` with the higher-order model: keys, the comparison and input errors.
#![cfg(feature = "cli")]

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The collinear pair in a file of its own per call: the tests of this binary run in parallel
/// threads of one process, so a shared path would be rewritten while another test reads it.
fn pair_file() -> std::path::PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("crackdamp-gk-cli-{}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("pair.csv");
    std::fs::write(&p, "x,y,a,phi\n0,0,1,0\n2.2,0,1,0\n").unwrap();
    p
}

/// `--model galerkin` prints v, w, modes and sif per crack; on the collinear pair (gap 0.2 a)
/// the mean opening is Westergaard's 1.4263204209 (tests/galerkin_elastic.rs) to the
/// default mode tolerance 1e-6 of the isolated response 2a/k = 1.178; `--compare-models`
/// gives the first-order value 1.7462 % above it.
#[test]
fn galerkin_elastic_keys_and_comparison() {
    let p = pair_file();
    let p = p.to_str().unwrap();
    let (code, out, err) = run(&[
        "elastic",
        p,
        "--stress",
        "0,0,1",
        "--model",
        "galerkin",
        "--area",
        "10",
        "--compare-models",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["v", "w", "modes", "sif", "compliance", "compare"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let w = v["w"][0].as_f64().unwrap();
    assert!((w - 1.426_320_420_9).abs() < 1e-6 * 1.178);
    for k in ["KI_plus", "KII_plus", "KI_minus", "KII_minus"] {
        assert!(v["sif"][1][k].is_f64());
    }
    let c = &v["compare"]["w"];
    let fo = c["first_order"][0].as_f64().unwrap();
    let conv = c["converged"][0].as_f64().unwrap();
    assert!((100.0 * (fo / conv - 1.0) - 1.7462).abs() < 1e-3);
    assert!(v["compare"]["compliance"]["rel_diff"][1][1].as_f64().unwrap() > 0.0);
    // first-order default: the old keys stay, sif is labelled as an estimate
    let (code, out, _) = run(&["elastic", p, "--stress", "0,0,1", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["shear_traction"].is_array() && v["sif"].is_array());
    assert!(v["sif_kind"].as_str().unwrap().contains("estimate"));
}

/// Closed faces: no opening, for either model.
#[test]
fn closed_faces_have_no_opening() {
    let p = pair_file();
    let p = p.to_str().unwrap();
    for model in ["first-order", "galerkin"] {
        let (code, out, err) = run(&[
            "elastic", p, "--stress", "0,1,1", "--faces", "closed", "--model", model, "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(v["w"].as_array().unwrap().iter().all(|x| x.as_f64() == Some(0.0)));
        assert!(v["v"][0].as_f64().unwrap() > 0.0);
    }
}

/// Bad mode options are input errors (exit 2) naming the option.
#[test]
fn bad_mode_options_name_the_flag() {
    let p = pair_file();
    let p = p.to_str().unwrap();
    for (args, flag) in [
        (vec!["--modes", "0"], "--modes"),
        (vec!["--modes", "many"], "--modes"),
        (vec!["--mode-tol", "2"], "--mode-tol"),
        (vec!["--faces", "ajar"], "--faces"),
    ] {
        let mut a = vec!["elastic", p, "--stress", "0,0,1", "--model", "galerkin"];
        a.extend(args);
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains(flag), "{a:?}: {err}");
    }
}
