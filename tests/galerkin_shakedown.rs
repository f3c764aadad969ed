//! Shakedown bounds on a higher-order node system whose node LPs have nearly dependent
//! rows (the nodes of one crack): `examples/model_error.sh`'s I = 0.6 population of seed
//! 11 (`crackdamp generate --n 10 --mean-a 0.1 --seed 11 --target-i 0.6`), `--modes auto`
//! (133 nodes), f = 0.6, S0 = −(1, 0, 1), S1 = (0, 1, 0).
//!
//! Nodes 24–26 (crack 1) cannot reach both slip limits in any S(λ). The dual simplex stalls
//! on their LPs from the box start, and clarabel's infeasibility rays leave `‖Wᵀy‖₁` about
//! 1e-3 of `|hᵀy|` (or clarabel stops short of a status): too large for the box bound of the
//! Farkas check, so λ1 was `solver_failed`. The ray made exact on its support
//! (`shakedown::lp::refined_ray`) verifies, so the nodes are certified infeasible and λ1 is
//! certified.

use crackdamp::galerkin::{GalerkinOptions, GalerkinSystem};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::shakedown::{LpMethod, ShakedownOptions, ShakedownStatus, node_lambda1, shakedown_bounds};
use crackdamp::system::Coupling;
use std::path::Path;

fn system() -> GalerkinSystem {
    system_of("set-I0.6-s11.txt")
}

fn system_of(file: &str) -> GalerkinSystem {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/galerkin")
        .join(file);
    let set = CrackSet::read_csv(&p).unwrap();
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    GalerkinSystem::from_load_case(
        &set,
        &Material::default(),
        &case,
        &GalerkinOptions::default(),
        Coupling::Full,
    )
    .unwrap()
}

/// The stalled nodes are certified infeasible (a verified Farkas margin) by either method,
/// as their neighbours 23 and 27 are by the simplex; λ1 is certified, at most λ2 (below λ1
/// every start shakes down, below λ2 some), and its node's LP by clarabel gives the same
/// value to 1e-6 relative (the interior point's own tolerance).
#[test]
fn lambda1_is_certified_on_nearly_dependent_node_rows() {
    let gs = system();
    assert_eq!(gs.n_nodes(), 133);
    for j in [24, 25, 26] {
        for method in [LpMethod::Simplex, LpMethod::InteriorPoint] {
            let r = node_lambda1(&gs.system, j, method).unwrap();
            assert_eq!(
                r.status,
                ShakedownStatus::Ok,
                "node {j} {method:?}: {:?}",
                r.reason
            );
            assert!(
                r.lambda1.is_none() && r.certificate.farkas_margin.is_some(),
                "node {j}"
            );
        }
    }
    for j in [23, 27] {
        let r = node_lambda1(&gs.system, j, LpMethod::Simplex).unwrap();
        assert!(r.status == ShakedownStatus::Ok && r.lambda1.is_none(), "node {j}");
    }
    let b = shakedown_bounds(&gs.system, &ShakedownOptions::default());
    assert_ne!(b.lambda1_status, ShakedownStatus::SolverFailed);
    let (l1, l2) = (b.lambda1.unwrap(), b.lambda2.unwrap());
    assert!(l1 <= l2 * (1.0 + 1e-9), "λ1 = {l1} > λ2 = {l2}");
    let ipm = node_lambda1(&gs.system, b.lambda1_node.unwrap(), LpMethod::InteriorPoint).unwrap();
    let l1_ipm = ipm.lambda1.unwrap();
    assert!((l1_ipm / l1 - 1.0).abs() < 1e-6, "{l1_ipm} vs {l1}");
}

/// The I = 0.6 set of seed 9 (169 nodes): node 74 (crack 6, 78 modes) reaches both slip
/// limits at λ = 0 with P = 0, by either LP method, so λ1 = 0, separation-limited at node
/// 74. The LPs of nodes 73 and 78 (same crack) fail in both methods (the simplex stalls,
/// clarabel stops without a status), but every node LP has λ ≥ 0, so they can at most tie
/// with λ1 = 0: the value is certified, not `solver_failed`.
#[test]
fn failed_node_lps_that_can_only_tie_do_not_uncertify_lambda1() {
    let gs = system_of("set-I0.6-s9.txt");
    assert_eq!(gs.n_nodes(), 169);
    for method in [LpMethod::Simplex, LpMethod::InteriorPoint] {
        let r = node_lambda1(&gs.system, 74, method).unwrap();
        assert_eq!(r.status, ShakedownStatus::SeparationLimited, "{method:?}");
        assert_eq!(r.lambda1, Some(0.0), "{method:?}");
    }
    let b = shakedown_bounds(&gs.system, &ShakedownOptions::default());
    assert_eq!(
        b.lambda1_status,
        ShakedownStatus::SeparationLimited,
        "{:?}",
        b.lambda1_detail
    );
    assert_eq!((b.lambda1, b.lambda1_node), (Some(0.0), Some(74)));
    assert!(b.lambda2.unwrap() > 0.6, "{:?}", b.lambda2);
}
