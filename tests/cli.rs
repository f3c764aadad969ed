//! The command-line contract: JSON shapes, negative-number options, bad input (exit
//! status 2 with a message naming what is wrong; never a panic), failed writes (exit
//! status 1 with a message; a closed pipe stays quiet), the bare-system checks, and the
//! benchmark example.

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
}

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("crackdamp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    bin().args(args).output().unwrap()
}

/// `<cmd> <csv>` under this file's load case (`--friction 0.6 --s0=-1,0,-1 --s1 0,1,0`),
/// followed by `extra`.
fn with_load(cmd: &str, csv: &str, extra: &[&str]) -> Vec<String> {
    let load = ["--friction", "0.6", "--s0=-1,0,-1", "--s1", "0,1,0"];
    [cmd, csv]
        .iter()
        .chain(&load)
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
}

const GOOD: &str = "x,y,a,phi\n0,0,0.1,0.3\n0.5,0.1,0.1,1.2\n0.2,0.6,0.15,2.0\n";

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn json_shapes() {
    let c = tmp("good.csv", GOOD);
    let c = c.to_str().unwrap();
    let s = json(&run(&["stiffness", c, "--json"]));
    for k in ["n", "kappa", "k", "raw", "symmetric", "skew_ratio"] {
        assert!(s.get(k).is_some(), "stiffness lacks {k}");
    }
    assert_eq!(s["raw"].as_array().unwrap().len(), 6);
    let e = json(&run(&[
        "elastic",
        c,
        "--stress",
        "-1,0.2,0.5",
        "--json",
        "--area",
        "2",
    ]));
    for k in ["v", "w", "shear_traction", "normal_traction", "compliance"] {
        assert!(e.get(k).is_some(), "elastic lacks {k}");
    }
    let u = json(&run(&with_load("uncoupled", c, &["--lambda", "2", "--json"])));
    for k in [
        "W",
        "W_star",
        "per_crack",
        "lambda_uncoupled",
        "lambda_zero_dissipation",
    ] {
        assert!(u.get(k).is_some(), "uncoupled lacks {k}");
    }
    let y = json(&run(&with_load("cycle", c, &["--lambda", "2", "--json"])));
    for k in [
        "status",
        "W",
        "W_star",
        "beta",
        "cycles",
        "converged",
        "initial_ramp_used",
        "W_per_cycle",
        "state_at_g1",
        "events",
    ] {
        assert!(y.get(k).is_some(), "cycle lacks {k}");
    }
    assert_eq!(y["status"], "converged");
    // The uncoupled solver inside `cycle` equals Eq. (44) of `uncoupled`.
    let yn = json(&run(&with_load(
        "cycle",
        c,
        &["--lambda", "2", "--coupling", "none", "--json"],
    )));
    let (a, b) = (yn["W"].as_f64().unwrap(), u["W"].as_f64().unwrap());
    assert!((a - b).abs() <= 1e-10 * b, "{a} vs {b}");
}

#[test]
fn system_json_and_trace() {
    let sys = tmp(
        "sys.json",
        r#"{"stiffness": [[2,0.1,0,0.05],[0.1,2,0.05,0],[0,0.05,2,0.2],[0.05,0,0.2,2]], "friction": 0.5,
            "mean_load": [0,0,1,1], "amplitude": [1,-0.5,0.2,0.1]}"#,
    );
    let trace = std::env::temp_dir().join(format!("crackdamp-trace-{}.csv", std::process::id()));
    let y = json(&run(&[
        "cycle",
        "--system",
        sys.to_str().unwrap(),
        "--lambda",
        "2",
        "--trace",
        trace.to_str().unwrap(),
        "--json",
    ]));
    assert!(y["W_star"].is_null());
    assert!(y["W"].as_f64().unwrap() > 0.0);
    let t = std::fs::read_to_string(&trace).unwrap();
    assert!(t.starts_with("event,g,node,state,v,w,Q,P,dissipation\n"));
    assert!(t.lines().count() > 3);
}

#[test]
fn not_converged_exits_3_and_still_prints() {
    let c = tmp("good3.csv", GOOD);
    let out = run(&with_load(
        "cycle",
        c.to_str().unwrap(),
        &["--lambda", "0.6", "--max-cycles", "1", "--tol", "1e-12", "--json"],
    ));
    // Either it converged in one cycle (exit 0) or it must say so with exit 3.
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    if v["converged"] == false {
        assert_eq!(out.status.code(), Some(3));
        assert_eq!(v["status"], "max_cycles");
    }
}

/// At least ten kinds of bad input, each exit 2 with a message and no panic.
#[test]
fn bad_inputs_exit_2_with_a_message() {
    let good = tmp("g.csv", GOOD);
    let good = good.to_str().unwrap();
    let nan = tmp("nan.csv", "x,y,a,phi\n0,0,0.1,0\n1,NaN,0.1,0\n");
    let neg = tmp("neg.csv", "x,y,a,phi\n0,0,-0.1,0\n");
    let inter = tmp("inter.csv", "x,y,a,phi\n0,0,1,0\n0,0,1,1.5\n");
    let nocol = tmp("nocol.csv", "x,y,a\n0,0,1\n");
    let empty = tmp("empty.csv", "x,y,a,phi\n# nothing\n");
    let text = tmp("text.csv", "x,y,a,phi\n0,0,zero,0\n");
    let short = tmp("short.csv", "x,y,a,phi\n0,0,1\n");
    let badjson = tmp(
        "bad.json",
        r#"{"stiffness": [[1,2],[3]], "friction": 0.5, "mean_load": [0,1], "amplitude": [1,0]}"#,
    );
    let asym = tmp(
        "asym.json",
        r#"{"stiffness": [[1,0.5],[0.1,1]], "friction": 0.5, "mean_load": [0,1], "amplitude": [1,0]}"#,
    );
    let init = tmp("init.csv", "v0\n0.1\n");
    let path1 = tmp("path1.csv", "sxx,sxy,syy\n-1,0,-1\n");
    // A well-formed `cycle` run on `good`, to which each case adds one bad option.
    let cycle = [
        "cycle",
        good,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
    ];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["stiffness", nan.to_str().unwrap()], "line 3"),
        (vec!["stiffness", neg.to_str().unwrap()], "> 0"),
        (vec!["stiffness", inter.to_str().unwrap()], "intersect"),
        (vec!["stiffness", nocol.to_str().unwrap()], "phi"),
        (vec!["stiffness", empty.to_str().unwrap()], "no cracks"),
        (vec!["stiffness", text.to_str().unwrap()], "`a`"),
        (vec!["stiffness", short.to_str().unwrap()], "phi"),
        (vec!["stiffness", "/nonexistent/cracks.csv"], "nonexistent"),
        (vec!["elastic", good, "--stress", "1,2"], "--stress"),
        (
            vec!["elastic", good, "--stress", "1,2,3", "--area", "-1"],
            "--area",
        ),
        (vec!["stiffness", good, "--nu", "0.6"], "nu"),
        (vec!["stiffness", good, "--mu", "0"], "mu"),
        (
            vec![
                "uncoupled",
                good,
                "--friction",
                "-0.1",
                "--s0",
                "-1,0,-1",
                "--s1",
                "0,1,0",
                "--lambda",
                "1",
            ],
            "friction",
        ),
        ([&cycle[..], &["--lambda", "nan"]].concat(), "--lambda"),
        (
            vec!["cycle", good, "--s0", "-1,0,-1", "--s1", "0,1,0", "--lambda", "1"],
            "--friction",
        ),
        (
            vec![
                "cycle",
                good,
                "--friction",
                "0.5",
                "--s0",
                "-1,x,-1",
                "--s1",
                "0,1,0",
            ],
            "--s0",
        ),
        (
            vec!["cycle", "--system", badjson.to_str().unwrap(), "--lambda", "1"],
            "row",
        ),
        (
            vec!["cycle", "--system", asym.to_str().unwrap(), "--lambda", "1"],
            "symmetric",
        ),
        (
            [&cycle[..], &["--init", init.to_str().unwrap()]].concat(),
            "expected 3",
        ),
        (
            vec![
                "cycle",
                good,
                "--friction",
                "0.5",
                "--path",
                path1.to_str().unwrap(),
            ],
            "two vertices",
        ),
        ([&cycle[..], &["--max-cycles", "0"]].concat(), "max-cycles"),
        (
            [&cycle[..], &["--method", "incremental", "--steps", "0"]].concat(),
            "steps",
        ),
    ];
    for (args, needle) in &cases {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: status {:?}, stderr {err}",
            out.status
        );
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{args:?}: message `{err}` lacks `{needle}`"
        );
    }
}

/// `shakedown --verify`: below λ1 every random start shakes down, above λ2 none does.
#[test]
fn shakedown_json_and_verify() {
    let c = tmp("sd.csv", GOOD);
    let v = json(&run(&with_load(
        "shakedown",
        c.to_str().unwrap(),
        &["--verify", "8", "--json"],
    )));
    for k in [
        "lambda1",
        "lambda1_node",
        "lambda2",
        "lambda_uncoupled",
        "safe_slip_at_lambda2",
        "status",
        "verify",
    ] {
        assert!(v.get(k).is_some(), "shakedown lacks {k}");
    }
    let (l1, l2) = (v["lambda1"].as_f64().unwrap(), v["lambda2"].as_f64().unwrap());
    assert!(l1 <= l2 * (1.0 + 1e-9), "λ1 {l1} > λ2 {l2}");
    let ver = v["verify"].as_array().unwrap();
    let first = &ver[0];
    let last = &ver[ver.len() - 1];
    assert!(
        first["lambda"].as_f64().unwrap() < l1 && first["fraction_cyclic"].as_f64().unwrap() == 0.0,
        "{first}"
    );
    assert!(
        last["lambda"].as_f64().unwrap() > l2 && last["fraction_cyclic"].as_f64().unwrap() == 1.0,
        "{last}"
    );
    let out = run(&[
        "shakedown",
        c.to_str().unwrap(),
        "--friction",
        "0.6",
        "--s0",
        "-1,0",
        "--s1",
        "0,1,0",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// The stderr of a run that must fail with `code`, checked for no panic.
fn fails(args: &[&str], code: i32) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err
}

/// Run with stdout sent to `/dev/full` (every write fails with ENOSPC).
fn run_to_full(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    bin().args(args).stdout(full).output().unwrap()
}

/// A write to stdout that fails (a full disk) is an error in every command: status 1 and
/// a message, in text and JSON output. (These commands exited 0 with nothing written.)
#[test]
fn failed_stdout_write_exits_1_with_a_message() {
    if !std::path::Path::new("/dev/full").exists() {
        eprintln!("skipped: no /dev/full on this system");
        return;
    }
    let c = tmp("full.csv", GOOD);
    let c = c.to_str().unwrap();
    let with_load = |cmd: &str, extra: &[&str]| with_load(cmd, c, extra);
    let cases: Vec<Vec<String>> = vec![
        vec!["info".into(), c.into()],
        vec!["info".into(), c.into(), "--json".into()],
        vec!["stiffness".into(), c.into()],
        vec!["stiffness".into(), c.into(), "--json".into()],
        vec!["elastic".into(), c.into(), "--stress".into(), "-1,0.2,0.5".into()],
        with_load("uncoupled", &["--lambda", "2"]),
        with_load("uncoupled", &["--lambda", "2", "--json"]),
        with_load("cycle", &["--lambda", "2"]),
        with_load("cycle", &["--lambda", "2", "--json"]),
        with_load("shakedown", &[]),
        with_load("shakedown", &["--json"]),
        vec!["reproduce".into(), "fig3".into(), "--print-config".into()],
    ];
    for args in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = run_to_full(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: stderr {err}");
        assert!(err.contains("cannot write to stdout"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Output files: a failed write is an error too (any non-zero status, with the file).
    for args in [
        ["generate", "--n", "5", "--mean-a", "0.05", "-o", "/dev/full"]
            .map(String::from)
            .to_vec(),
        with_load("cycle", &["--lambda", "2", "--trace", "/dev/full"]),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains("/dev/full"), "{args:?}: {err}");
    }
}

/// A closed pipe (`crackdamp ... | head`) ends the program quietly with status 0.
#[test]
fn closed_pipe_is_quiet() {
    // 200 cracks: the 400×400 matrices of `stiffness --json` are far more than a pipe holds,
    // so the writer meets the closed end whatever the timing.
    let mut text = String::from("x,y,a,phi\n");
    for i in 0..200 {
        text.push_str(&format!(
            "{},{},0.01,{}\n",
            (i % 20) as f64,
            (i / 20) as f64,
            0.1 * i as f64
        ));
    }
    let c = tmp("pipe.csv", &text);
    let mut child = bin()
        .args(["stiffness", c.to_str().unwrap(), "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr {err}");
    assert!(err.is_empty(), "stderr {err}");
}

/// Every numeric option takes a negative value in both forms (`--tol -1`, `--tol=-1`), so
/// that the value reaches validation and the message gives its range, instead of clap's
/// "unexpected argument '-1'".
#[test]
fn negative_values_reach_validation() {
    let c = tmp("neg-opts.csv", GOOD);
    let c = c.to_str().unwrap();
    let cycle = ["cycle", c, "--friction", "0.5", "--s0=-1,0,-1", "--s1", "0,1,0"];
    let shakedown = [
        "shakedown",
        c,
        "--friction",
        "0.5",
        "--s0=-1,0,-1",
        "--s1",
        "0,1,0",
    ];
    let stiffness = ["stiffness", c];
    let elastic = ["elastic", c, "--stress", "1,0,0"];
    let uncoupled = [
        "uncoupled",
        c,
        "--friction",
        "0.5",
        "--s0=-1,0,-1",
        "--s1",
        "0,1,0",
    ];
    // (command and options, option under test, its value, more options, text of the message)
    type Case<'a> = (&'a [&'a str], &'a str, &'a str, &'a [&'a str], &'a str);
    let cases: Vec<Case> = vec![
        (&cycle, "--tol", "-1", &[], "--tol"),
        (&cycle, "--tol", "-1e-3", &[], "--tol"),
        (&cycle, "--max-cycles", "-1", &[], "--max-cycles"),
        (&cycle, "--lambda", "-2", &[], "--lambda"),
        (&cycle, "--seed", "-3", &["--init", "random"], "--seed"),
        (&cycle, "--steps", "-4", &["--method", "incremental"], "--steps"),
        (&cycle, "--eps", "-0.1", &["--method", "large-n"], "eps"),
        (
            &["generate", "--mean-a", "0.1", "-o", "x.csv"],
            "--n",
            "-5",
            &[],
            "--n",
        ),
        (
            &["generate", "--n", "5", "-o", "x.csv"],
            "--mean-a",
            "-0.1",
            &[],
            "mean",
        ),
        (&shakedown, "--verify", "-2", &[], "--verify"),
        (&uncoupled, "--lambda", "-1", &[], "lambda"),
        (&stiffness, "--mu", "-1", &[], "mu"),
        (&elastic, "--area", "-1", &[], "--area"),
        (
            &["reproduce", "fig3", "--print-config"],
            "--threads",
            "-1",
            &[],
            "--threads",
        ),
    ];
    for (head, opt, value, tail, needle) in &cases {
        let joined = format!("{opt}={value}");
        for pair in [vec![*opt, *value], vec![joined.as_str()]] {
            let args: Vec<&str> = head.iter().chain(&pair).chain(tail.iter()).copied().collect();
            let err = fails(&args, 2);
            assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
            assert!(err.contains(needle), "{args:?}: message `{err}` lacks `{needle}`");
        }
    }
}

/// A two-node bare system in the units given by `c`: stiffness and loads scaled together,
/// so the slips are the same and W scales by `c` (W = force × slip).
fn system_json(c: f64, k_offdiag: f64) -> String {
    let k = [
        [2.0, 0.1, 0.0, k_offdiag],
        [0.1, 2.0, 0.05, 0.0],
        [0.0, 0.05, 2.0, 0.2],
        [k_offdiag, 0.0, 0.2, 2.0],
    ];
    let k: Vec<Vec<f64>> = k.iter().map(|r| r.iter().map(|x| x * c).collect()).collect();
    let f0: Vec<f64> = [0.0, 0.0, 1.0, 1.0].iter().map(|x| x * c).collect();
    let f1: Vec<f64> = [1.0, -0.5, 0.2, 0.1].iter().map(|x| x * c).collect();
    serde_json::json!({"stiffness": k, "friction": 0.5, "mean_load": f0, "amplitude": f1}).to_string()
}

/// `--mu`, `--nu`, `--plane` (and the other crack-set options) with `--system` are
/// errors naming both options: a bare system's JSON already holds what they would set.
#[test]
fn bare_system_refuses_options_it_ignores() {
    let sys = tmp("bare.json", &system_json(1.0, 0.05));
    let sys = sys.to_str().unwrap();
    for cmd in ["cycle", "shakedown"] {
        for extra in [
            ["--mu", "2"],
            ["--nu", "0.3"],
            ["--plane", "stress"],
            ["--coupling", "none"],
            ["--p0", "3"],
            ["--friction", "0.4"],
        ] {
            let args = [cmd, "--system", sys, extra[0], extra[1]];
            let err = fails(&args, 2);
            assert!(
                err.contains(extra[0]) && err.contains("--system"),
                "{args:?}: {err}"
            );
        }
        // The defaults alone are not "given".
        let out = run(&[cmd, "--system", sys]);
        assert!(
            out.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// A `--system` stiffness must be positive definite: an indefinite one (eigenvalues
/// 1 ± 2 on a 2×2 block) is refused with exit 2 and its smallest eigenvalue, where the old
/// check (symmetry and a positive diagonal) let `shakedown` report status "ok". The test
/// is relative to max|K|: the same system in units scaled by 1e-9 … 1e12 is accepted or
/// refused alike, and an accepted one gives W scaled by the same factor (relative 1e-9:
/// the exact solver's events are the same, only rounding differs).
#[test]
fn bare_system_stiffness_must_be_positive_definite() {
    let mut w_ref = None;
    for c in [1e-9, 1e-3, 1.0, 1e6, 1e12] {
        let good = tmp(&format!("spd-{c:e}.json"), &system_json(c, 0.05));
        let y = json(&run(&[
            "cycle",
            "--system",
            good.to_str().unwrap(),
            "--lambda",
            "2",
            "--json",
        ]));
        assert_eq!(y["status"], "converged", "scale {c}");
        let w = y["W"].as_f64().unwrap() / c;
        let w0 = *w_ref.get_or_insert(w);
        assert!((w / w0 - 1.0).abs() < 1e-9, "scale {c}: W/c = {w} vs {w0}");
        // Off-diagonal 2.5 > 2: the block [[2, 2.5], [2.5, 2]] has eigenvalue −0.5 (times c).
        let bad = tmp(&format!("indef-{c:e}.json"), &system_json(c, 2.5));
        for cmd in ["shakedown", "cycle"] {
            let err = fails(&[cmd, "--system", bad.to_str().unwrap()], 2);
            assert!(err.contains("not positive definite"), "{cmd} scale {c}: {err}");
            assert!(err.contains("smallest eigenvalue -"), "{cmd} scale {c}: {err}");
        }
    }
}

/// Library errors name struct fields (`tol`); the tool shows them as options (`--tol`).
#[test]
fn library_fields_are_shown_as_options() {
    let c = tmp("fields.csv", GOOD);
    let err = fails(
        &[
            "cycle",
            c.to_str().unwrap(),
            "--friction",
            "0.5",
            "--s0=-1,0,-1",
            "--s1",
            "0,1,0",
            "--tol",
            "0.5",
        ],
        2,
    );
    assert!(err.contains("invalid --tol:"), "{err}");
}

/// The benchmark example (`cargo run --release --example bench -- ...`), next to this test
/// binary; `cargo test` builds it, a run of only this test file may not.
fn bench_example() -> Option<PathBuf> {
    let deps = std::env::current_exe().ok()?.parent()?.to_path_buf();
    let exe = deps
        .parent()?
        .join("examples")
        .join(format!("bench{}", std::env::consts::EXE_SUFFIX));
    exe.exists().then_some(exe)
}

/// The bench example: one JSON object with the method used and the measurements; the
/// automatic choice picks dense exact for a small population and large-N when forced;
/// bad input (including `--repeat 0`, which used to run once) exits with status 2 and a
/// message naming the option.
#[test]
fn bench_example_reports_method_and_memory() {
    let Some(exe) = bench_example() else {
        eprintln!("skipped: the bench example is not built (`cargo test` builds it)");
        return;
    };
    let run = |args: &[&str]| Command::new(&exe).args(args).output().unwrap();
    let out = run(&["scale", "--n", "60", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["method"], "dense-exact");
    assert!(v["W"].as_f64().unwrap() > 0.0 && v["W_uncoupled"].as_f64().unwrap() > 0.0);
    assert!(v["peak_rss_bytes"].as_u64().unwrap() > 0);
    let out = run(&["scale", "--n", "60", "--method", "large-n", "--json"]);
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(w["method"], "large-n");
    // The large-N method's default accuracy (eps 0.1, 16 steps) gives W to ~1e-4 at N = 60.
    let (a, b) = (v["W"].as_f64().unwrap(), w["W"].as_f64().unwrap());
    assert!((a / b - 1.0).abs() < 1e-3, "{a} vs {b}");
    for (args, needle) in [
        (vec!["scale", "--n", "0"], "--n"),
        (vec!["scale", "--n", "60", "--eps", "2"], "eps"),
        (vec!["uncoupled", "--n", "1000", "--repeat", "0"], "--repeat"),
    ] {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// A dense run that cannot fit is refused before anything is allocated (exit 2, the size
/// named, the large-N method suggested), instead of aborting on a failed allocation:
/// 10⁵ cracks need two 2N×2N matrices of 640 GB in all for `cycle --method exact`.
#[test]
fn dense_cycle_that_cannot_fit_is_refused() {
    let dir = std::env::temp_dir().join(format!("crackdamp-cli-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("big.csv");
    let g = bin()
        .args(["generate", "--n", "100000", "--mean-a", "0.0002", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let o = bin()
        .arg("cycle")
        .arg(&csv)
        .args([
            "--friction",
            "0.6",
            "--s0",
            "-1,0,-1",
            "--s1",
            "0,1,0",
            "--lambda",
            "1",
        ])
        .args(["--method", "exact"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("large-n") && err.contains("GB"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
