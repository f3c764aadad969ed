//! λ1 on a dense random set with nearly touching cracks (N = 100, I ≈ 1.0, minimum
//! centre distance 0.0105 with ā ≈ 0.05; `generate --n 100 --mean-a 0.05 --seed 1`).
//! Six node LPs of this set are infeasible (the node cannot reach both slip limits), and
//! the dual simplex stalls on them from the artificial-box start; the search must still
//! certify λ1 (status ok, exit 0), the stalled nodes being proved infeasible by a verified
//! Farkas certificate of clarabel's interior point.
//!
//! Independent truth: every node LP solved by clarabel alone (`LpMethod::InteriorPoint`,
//! no pruning, no crash), λ1 = min over nodes. Tolerance 1e-8 relative between the
//! methods, as in `shakedown_lp.rs`: clarabel runs at gap/feasibility 1e-10 and is
//! polished to a vertex when its duals identify the basis, good to ~1e-10 otherwise.

mod common;

use common::shakedown::*;
use crackdamp::geometry::CrackSet;
use crackdamp::shakedown::*;
use crackdamp::system::Coupling;
use std::path::Path;

/// The nodes whose simplex LP stalled (iteration limit) before the fix.
const STALLED: [usize; 6] = [0, 11, 12, 24, 28, 50];

fn hard_system() -> crackdamp::system::FrictionSystem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lambda1_dense_n100.csv");
    let set = CrackSet::read_csv(&path).unwrap();
    crack_system(&set, 0.6, Coupling::Full)
}

#[test]
fn lambda1_is_certified_on_a_dense_set_with_nearly_touching_cracks() {
    let sys = hard_system();
    let b = shakedown_bounds(&sys, &opts(LpMethod::Simplex));
    assert_eq!(b.lambda1_status, ShakedownStatus::Ok, "{b:?}");
    assert_eq!(b.status, ShakedownStatus::Ok);
    let l1 = b.lambda1.expect("lambda1 certified");
    let l2 = b.lambda2.expect("lambda2");
    // λ2 by the simplex is a certified vertex (exact to ~1e-14 relative): 1e-10 slack.
    assert!(
        l1 >= 0.0 && l1 <= l2 * (1.0 + 1e-10),
        "lambda1 {l1} vs lambda2 {l2}"
    );

    // Brute force by clarabel over all nodes: the same minimum and the same node.
    let mut best: Option<(f64, usize)> = None;
    for j in 0..sys.n() {
        let r = node_lambda1(&sys, j, LpMethod::InteriorPoint).unwrap();
        assert_ne!(
            r.status,
            ShakedownStatus::SolverFailed,
            "node {j}: {:?}",
            r.reason
        );
        if let Some(v) = r.lambda1
            && best.is_none_or(|(bv, _)| v < bv)
        {
            best = Some((v, j));
        }
    }
    let (lb, jb) = best.expect("some node has a value");
    assert!(
        (l1 - lb).abs() <= 1e-8 * lb.abs().max(1e-300),
        "search {l1} vs clarabel {lb}"
    );
    assert_eq!(b.lambda1_node, Some(jb));
}

#[test]
fn stalled_node_lps_are_proved_infeasible_by_both_methods() {
    let sys = hard_system();
    for j in STALLED {
        let s = node_lambda1(&sys, j, LpMethod::Simplex).unwrap();
        assert_eq!(s.status, ShakedownStatus::Ok, "node {j}: {:?}", s.reason);
        assert_eq!(s.lambda1, None, "node {j}");
        // The stall is resolved by a verified Farkas certificate, not by trusting a status.
        let margin = s.certificate.farkas_margin.expect("Farkas certificate");
        assert!(margin > 0.0);
        let c = node_lambda1(&sys, j, LpMethod::InteriorPoint).unwrap();
        assert_eq!(c.status, ShakedownStatus::Ok, "node {j}: {:?}", c.reason);
        assert_eq!(c.lambda1, None, "node {j}");
    }
}
