//! Shakedown statuses and refusals: unbounded, no safe state, frictionless nodes, zero
//! and separation-limited bounds, the JSON keys, bad input as errors, the one `bounds` entry
//! point for the dense and large-N models (refusing a dense model that cannot fit in
//! memory), and `crackdamp shakedown` as a user sees it.

mod common;

use approx::assert_relative_eq;
use common::shakedown::*;
use crackdamp::dense::Mat;
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};

/// Status cases: nothing oscillates (unbounded), a node in tension at the mean load (no
/// safe state), a frictionless node (contact row, excluded from λ1), and the JSON keys.
#[test]
fn statuses_and_json() {
    let a = crackdamp::dense::mat_from_rows(2, 2, &[1.0, 0.1, 0.1, 1.0]);
    let d = crackdamp::dense::mat_from_rows(2, 2, &[0.0, 0.05, -0.05, 0.0]);
    let c = Mat::<f64>::identity(2, 2);
    let zero = system(&a, &d, &c, vec![0.5, 0.5], vec![0.0, 0.0, 1.0, 1.0], vec![0.0; 4]);
    let b = shakedown_bounds(&zero, &ShakedownOptions::default());
    assert_eq!(b.lambda2_status, ShakedownStatus::Unbounded);
    assert!(b.lambda2.is_none() && b.lambda2_detail.reason.is_some());
    assert_eq!(b.lambda_uncoupled_status, ShakedownStatus::Unbounded);
    assert_eq!(b.status, ShakedownStatus::Unbounded);

    let tension = system(
        &a,
        &d,
        &c,
        vec![0.5, 0.5],
        vec![0.0, 0.0, 1.0, -0.1],
        vec![1.0, 0.0, 0.0, 0.0],
    );
    let b = shakedown_bounds(&tension, &ShakedownOptions::default());
    assert_eq!(b.lambda2_status, ShakedownStatus::NoSafeState);
    assert_eq!(b.lambda1_status, ShakedownStatus::NoSafeState);
    assert_eq!(b.lambda_uncoupled_status, ShakedownStatus::NoSafeState);
    assert!(b.lambda2.is_none() && b.lambda1.is_none());

    // Node 1 frictionless with no oscillating shear: only its contact row limits λ
    // (uncoupled: P0/|P1| = 2, separation-limited); node 0 gives f P0/|Q1| = 0.5.
    let fl = system(
        &a,
        &d,
        &c,
        vec![0.5, 0.0],
        vec![0.0, 0.0, 1.0, 1.0],
        vec![1.0, 0.0, 0.0, 0.5],
    );
    let b = shakedown_bounds(&fl, &ShakedownOptions::default());
    assert_relative_eq!(b.lambda_uncoupled.unwrap(), 0.5, max_relative = 1e-15);
    assert_eq!(b.lambda1_node, Some(0));
    let poly = admissible_slip_polytope(&fl, 0.3, &[-1.0, 1.0]).unwrap();
    assert_eq!(poly.rows.len(), 2 * 4 + 2);
    let ipm = shakedown_bounds(&fl, &opts(LpMethod::InteriorPoint));
    assert_relative_eq!(ipm.lambda2.unwrap(), b.lambda2.unwrap(), max_relative = 1e-8);

    let set = random_cracks(8, 0.08, 12);
    let b = shakedown_bounds(&crack_system(&set, 0.6, Coupling::Full), &Default::default());
    let json = serde_json::to_value(&b).unwrap();
    for key in [
        "lambda1",
        "lambda1_node",
        "lambda2",
        "lambda_uncoupled",
        "safe_slip_at_lambda2",
        "status",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["status"], "ok");
    assert_eq!(json["safe_slip_at_lambda2"].as_array().unwrap().len(), 8);
}

/// Bad input is an error, never a panic.
#[test]
fn invalid_input() {
    let set = random_cracks(3, 0.05, 13);
    let sys = crack_system(&set, 0.6, Coupling::Full);
    assert!(safe_slip(&sys, -0.1).is_err());
    assert!(safe_slip(&sys, f64::NAN).is_err());
    assert!(admissible_slip_polytope(&sys, 0.1, &[]).is_err());
    assert!(admissible_slip_polytope(&sys, 0.1, &[f64::INFINITY]).is_err());
    assert!(node_lambda1(&sys, 3, LpMethod::Simplex).is_err());
    assert!(
        melan_node_bound(
            &NodeLoad {
                p0: 1.0,
                p1: 0.0,
                q1: f64::NAN
            },
            0.5
        )
        .is_err()
    );
    assert!(
        melan_node_bound(
            &NodeLoad {
                p0: 1.0,
                p1: 0.0,
                q1: 1.0
            },
            -0.5
        )
        .is_err()
    );
}

/// A λ that is zero up to round-off is 0 (old main returned 4.4e-33 for λ1 of this case),
/// a separation-limited λ2 is the complete-contact number with the crack named (never
/// `None`), and with f = 0 everywhere λ1 is `not_computed` (nothing dissipates), not a
/// solver failure.
#[test]
fn zero_bounds_separation_and_frictionless_statuses() {
    let set = random_cracks(10, 0.1, 3);
    let sys = FrictionSystem::from_load_case(
        &set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(0.6, Stress::new(0.0, 0.0, -1.0), Stress::new(1.0, 0.0, 1.0)),
        Coupling::Full,
    )
    .unwrap();
    let b = shakedown_bounds(&sys, &ShakedownOptions::default());
    if let Some(l1) = b.lambda1 {
        assert!(l1 == 0.0 || l1 > 1e-6, "λ1 = {l1}: round-off must read 0");
    }
    assert_eq!(b.lambda2_status, ShakedownStatus::SeparationLimited);
    assert!(b.lambda2.is_some_and(|l| l > 0.0) && b.lambda2_detail.separation_node.is_some());
    assert_eq!(b.separation_node, b.lambda2_detail.separation_node);

    let frictionless = FrictionSystem::from_load_case(
        &set,
        &Material::default(),
        &crackdamp::loading::LoadCase::new(0.0, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
        Coupling::Full,
    )
    .unwrap();
    let b = shakedown_bounds(&frictionless, &ShakedownOptions::default());
    assert_eq!(b.lambda1_status, ShakedownStatus::NotComputed);
    assert_ne!(b.status, ShakedownStatus::SolverFailed);
    assert_eq!(
        b.lambda2,
        Some(0.0),
        "any oscillating shear slips a frictionless crack"
    );
}

/// One entry point for both models: `bounds` picks the model by the library policy, the
/// large-N result has the dense result's type, λ1 close to the dense one, and the same uncoupled
/// bound bit for bit; a dense model that cannot fit in memory is refused before anything
/// is allocated, naming the size (old main aborted on the allocation).
#[test]
fn bounds_entry_point_for_both_models() {
    let set = random_cracks(30, 0.05, 17);
    let case = crackdamp::loading::LoadCase::new(0.6, S0, S1);
    let mat = Material::default();
    let problem = BoundsProblem::Cracks {
        set: &set,
        material: &mat,
        case: &case,
        coupling: Coupling::Full,
    };
    let dense = bounds(problem, &BoundsOptions::default()).unwrap();
    assert_eq!(dense.method, crackdamp::solver::auto::BoundsModel::Dense);
    let large = bounds(
        problem,
        &BoundsOptions {
            model: ModelChoice::LargeN,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(large.method, crackdamp::solver::auto::BoundsModel::LargeN);
    // The large-N model computes λ1 too (its certified bracket), within the sparse model's
    // error of the dense λ1 (tests/shakedown_large_n_lambda1.rs: 1e-4).
    assert_eq!(large.lambda1_status, dense.lambda1_status);
    let (a1, b1) = (large.lambda1.unwrap(), dense.lambda1.unwrap());
    assert!((a1 / b1 - 1.0).abs() < 2e-4, "{a1} vs {b1}");
    assert_eq!(large.lambda_uncoupled, dense.lambda_uncoupled);
    assert_eq!(large.lambda_uncoupled_node, dense.lambda_uncoupled_node);
    assert_eq!(large.lambda2_status, dense.lambda2_status);
    // The sparse model is within 1e-4 of the dense one at the default eps (tests/scale.rs).
    let (a, b) = (large.lambda2.unwrap(), dense.lambda2.unwrap());
    assert!((a / b - 1.0).abs() < 1e-4, "{a} vs {b}");
    let json = serde_json::to_value(&large).unwrap();
    assert_eq!(json["method"], "large-n");
    assert_eq!(
        json["lambda1_status"],
        serde_json::to_value(dense.lambda1_status).unwrap()
    );
    // Library errors name the field, not a command-line flag.
    let none = BoundsProblem::Cracks {
        set: &set,
        material: &mat,
        case: &case,
        coupling: Coupling::None,
    };
    let e = bounds(
        none,
        &BoundsOptions {
            model: ModelChoice::LargeN,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("invalid coupling"), "{e}");
    // 10⁶ cracks on a grid: the dense model needs 144 N² bytes = 144000 GB and is refused up
    // front, naming the field that chooses it and the size.
    if crackdamp::solver::auto::available_bytes().is_some() {
        let n = 1000;
        let grid: Vec<Crack> = (0..n * n)
            .map(|k| Crack::new((k % n) as f64, (k / n) as f64, 0.1, 0.3))
            .collect();
        let big = CrackSet::new(grid).unwrap();
        let e = bounds(
            BoundsProblem::Cracks {
                set: &big,
                material: &mat,
                case: &case,
                coupling: Coupling::Full,
            },
            &BoundsOptions {
                model: ModelChoice::Dense,
                ..Default::default()
            },
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("invalid model") && msg.contains("N = 1000000") && msg.contains("144000.0 GB"),
            "{msg}"
        );
    }
}

/// `crackdamp shakedown` as a user sees it: the text output has plain words and numbers
/// (old main printed `node Some(7)`, `status = Ok`), a bound that is zero reads `0`;
/// f = 0 is a well-posed run (exit 0, old main exited 3 saying an LP "failed its
/// certificate"); `--verify` with an absurd count is refused with the size before
/// anything is allocated (old main aborted, exit 134).
#[test]
fn shakedown_command_text_and_refusals() {
    let dir = std::env::temp_dir().join(format!("crackdamp-shakedown-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("c10.csv");
    random_cracks(10, 0.1, 3).write_csv(&csv, &[]).unwrap();
    let exe = env!("CARGO_BIN_EXE_crackdamp");
    let run = |args: &[&str]| {
        let mut all = vec!["shakedown", csv.to_str().unwrap()];
        all.extend_from_slice(args);
        std::process::Command::new(exe).args(&all).output().unwrap()
    };
    let plain = |o: &std::process::Output| {
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        for debug in [
            "Some(",
            "None",
            "Ok",
            "SeparationLimited",
            "SolverFailed",
            "NotComputed",
        ] {
            assert!(!text.contains(debug), "debug text `{debug}` in:\n{text}");
        }
        text
    };
    let o = run(&["--friction", "0.6", "--s0=-1,0,-1", "--s1=0,1,0"]);
    assert_eq!(o.status.code(), Some(0));
    let text = plain(&o);
    assert!(text.contains("status           = ok"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("lambda1") && l.contains("(node ")),
        "{text}"
    );

    let o = run(&["--friction", "0.6", "--s0=0,0,-1", "--s1=1,0,1"]);
    assert_eq!(o.status.code(), Some(0));
    let text = plain(&o);
    assert!(text.contains("separation_limited"), "{text}");
    assert!(!text.contains("e-3"), "round-off printed as a bound:\n{text}");

    let o = run(&["--friction", "0", "--s0=-1,0,-1", "--s1=0,1,0"]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("certificate"), "{err}");
    let text = plain(&o);
    assert!(text.contains("lambda1          = not computed"), "{text}");

    let o = run(&[
        "--friction",
        "0.6",
        "--s0=-1,0,-1",
        "--s1=0,1,0",
        "--verify",
        "100000000000",
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--verify") && err.contains("GB"), "{err}");
}
