//! The higher-order model on the command line above `DENSE_MAX_N` friction nodes: `auto`
//! runs the large-N method on its node operator and says why; `--method exact` still runs
//! the dense exact solver, and both give the same W to the large-N method's step error.

use std::process::{Command, Output};

fn run(dir: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .current_dir(dir)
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

/// Six cracks with 84 modes each (504 nodes > 500): auto picks large-n on the node
/// operator and reports per crack; the dense exact run of the same input agrees on W to
/// 2e-3 (the step error at 16 steps per segment, measured 1e-3–1.4e-3 on such sets).
#[test]
fn galerkin_above_dense_max_nodes_runs_large_n() {
    let dir = std::env::temp_dir().join(format!("crackdamp-gkln-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("six.csv"),
        "x,y,a,phi\n0,0,0.1,0.3\n0.25,0.05,0.08,1.2\n0.1,0.3,0.12,2.0\n-0.3,0.1,0.09,0.7\n0.4,-0.3,0.1,2.6\n-0.1,-0.3,0.11,1.6\n",
    )
    .unwrap();
    let base = [
        "cycle",
        "six.csv",
        "--model",
        "galerkin",
        "--modes",
        "84",
        "--friction",
        "0.6",
        "--s0=-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "5",
        "--json",
    ];
    let large = json(&run(&dir, &base));
    assert!(
        large["method"].as_str().unwrap().starts_with("large-n"),
        "{}",
        large["method"]
    );
    assert!(
        large["method_reason"]
            .as_str()
            .unwrap()
            .contains("friction nodes")
    );
    assert_eq!(large["nodes"], 504);
    assert_eq!(large["per_crack"]["W"].as_array().unwrap().len(), 6);
    assert_eq!(large["per_node"]["W"].as_array().unwrap().len(), 504);
    let mut args = base.to_vec();
    args.extend(["--method", "exact"]);
    let exact = json(&run(&dir, &args));
    assert_eq!(exact["method"], "exact");
    let (wl, we) = (large["W"].as_f64().unwrap(), exact["W"].as_f64().unwrap());
    assert!((wl / we - 1.0).abs() < 2e-3, "large-n W {wl}, exact {we}");
    let _ = std::fs::remove_dir_all(&dir);
}
