//! The shakedown LPs (Section 4.2) against independent methods: vertex enumeration of the
//! *uncompressed* 4N-row LP (all four combinations of extremes), clarabel's interior point
//! as a second method, brute force over nodes for the pruned λ1 search, the equivalence of
//! the compressed rows, and the artificial-box start.
//!
//! Tolerances: the simplex answer is a basis vertex solved by LU with iterative refinement,
//! so λ is exact to a few ulps times the basis condition number (measured ≤ 1e-14
//! relative on these systems): 1e-10 relative is used. clarabel runs at gap/feasibility
//! tolerance 1e-10 and is polished to a vertex when its duals identify the basis; without
//! polishing its λ is good to ~1e-10, so 1e-8 relative is used between methods.

mod common;

use approx::assert_relative_eq;
use common::shakedown::*;
use crackdamp::dense::{Col, ColExt, Mat};
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};
use faer::linalg::solvers::Solve;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A row `a·(v0, v1, λ) ≤ b` of the uncompressed safe region of a two-node system.
#[derive(Clone, Copy)]
struct Row {
    a: [f64; 3],
    b: f64,
    node: usize,
    g: f64,
    s: f64,
}

/// All 8 friction rows `s Q_j(v, g) − f P_j(v, g) ≤ 0` at g = ±1, plus `λ ≥ 0`.
fn uncompressed_rows(sys: &FrictionSystem) -> Vec<Row> {
    let ks = &sys.stiffness;
    let mut rows = vec![];
    for g in [-1.0, 1.0] {
        for j in 0..2 {
            for s in [1.0, -1.0] {
                let f = sys.friction[j];
                let a = [
                    s * ks[(j, 0)] - f * ks[(2 + j, 0)],
                    s * ks[(j, 1)] - f * ks[(2 + j, 1)],
                    g * (s * sys.amplitude[j] - f * sys.amplitude[2 + j]),
                ];
                let b = -(s * sys.mean_load[j] - f * sys.mean_load[2 + j]);
                rows.push(Row { a, b, node: j, g, s });
            }
        }
    }
    rows.push(Row {
        a: [0.0, 0.0, -1.0],
        b: 0.0,
        node: 9,
        g: 0.0,
        s: 0.0,
    });
    rows
}

/// Vertices of `{x : rows}` lying on all `eq` rows: every choice of `3 − |eq|` further rows.
fn vertices(rows: &[Row], eq: &[Row]) -> Vec<Col<f64>> {
    let mut out = vec![];
    let m = rows.len();
    let mut pick = |sel: Vec<Row>| {
        let mat = Mat::<f64>::from_fn(3, 3, |i, c| sel[i].a[c]);
        if mat.determinant().abs() < 1e-12 {
            return;
        }
        let x = mat
            .partial_piv_lu()
            .solve(crackdamp::dense::col(&[sel[0].b, sel[1].b, sel[2].b]));
        let ok = rows
            .iter()
            .all(|r| r.a[0] * x[0] + r.a[1] * x[1] + r.a[2] * x[2] <= r.b + 1e-10);
        if ok {
            out.push(x);
        }
    };
    match eq.len() {
        0 => {
            for i in 0..m {
                for j in i + 1..m {
                    for k in j + 1..m {
                        pick(vec![rows[i], rows[j], rows[k]]);
                    }
                }
            }
        }
        2 => {
            for r in rows {
                pick(vec![eq[0], eq[1], *r]);
            }
        }
        _ => unreachable!(),
    }
    out
}

/// Random coupled two-node systems, by vertex enumeration of the uncompressed LP (no use
/// of the 2N-row compression): λ2 = max λ over vertices; for each node, of the four
/// combinations (forward limit at g_a, backward at g_b), the restrictive one
/// `g_a = sgn(Q1 − f P1)`, `g_b = sgn(−Q1 − f P1)` gives λ1^(j), the other three are
/// infeasible or only possible at λ = 0.
#[test]
fn two_node_vertex_enumeration_all_four_combinations() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut compared = 0;
    for _ in 0..60 {
        let a01 = rng.random_range(-0.2..0.2);
        let a = crackdamp::dense::mat_from_rows(2, 2, &[1.0, a01, a01, rng.random_range(0.8..1.5)]);
        let d = crackdamp::dense::mat_from_rows(
            2,
            2,
            &[0.0, rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4), 0.0],
        );
        let c = Mat::<f64>::identity(2, 2);
        let fr = vec![rng.random_range(0.3..0.9), rng.random_range(0.3..0.9)];
        let f0 = vec![
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            rng.random_range(0.5..1.5),
            rng.random_range(0.5..1.5),
        ];
        let f1: Vec<f64> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
        let sys = system(&a, &d, &c, fr.clone(), f0, f1);
        let rows = uncompressed_rows(&sys);
        let l2_enum = vertices(&rows, &[])
            .iter()
            .map(|x| x[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        assert_relative_eq!(b.lambda2.unwrap(), l2_enum, max_relative = 1e-9);
        let mut l1_enum = f64::INFINITY;
        for (j, &f) in fr.iter().enumerate() {
            let (q1, p1) = (sys.amplitude[j], sys.amplitude[2 + j]);
            let (ga, gb) = ((q1 - f * p1).signum(), (-q1 - f * p1).signum());
            for g_a in [-1.0, 1.0] {
                for g_b in [-1.0, 1.0] {
                    let find =
                        |s: f64, g: f64| *rows.iter().find(|r| r.node == j && r.s == s && r.g == g).unwrap();
                    let eq = [find(1.0, g_a), find(-1.0, g_b)];
                    let lam = vertices(&rows, &eq)
                        .iter()
                        .map(|x| x[2])
                        .fold(f64::INFINITY, f64::min);
                    if g_a == ga && g_b == gb {
                        let lib = node_lambda1(&sys, j, LpMethod::Simplex).unwrap();
                        match lib.lambda1 {
                            Some(l) => {
                                assert_relative_eq!(l, lam, max_relative = 1e-9, epsilon = 1e-12);
                                l1_enum = l1_enum.min(lam);
                                compared += 1;
                            }
                            None => assert!(lam.is_infinite(), "library infeasible, enum {lam}"),
                        }
                    } else {
                        assert!(lam.is_infinite() || lam.abs() < 1e-10, "combo gives {lam}");
                    }
                }
            }
        }
        assert_relative_eq!(b.lambda1.unwrap(), l1_enum, max_relative = 1e-9, epsilon = 1e-12);
        assert!(b.lambda1.unwrap() <= b.lambda2.unwrap() * (1.0 + 1e-12));
    }
    assert!(compared >= 60, "too few feasible node LPs compared: {compared}");
}

/// Coupled random crack sets (crack density N a² ≈ 0.1): a-priori bounds bracket
/// λ1 ≤ λ2; both LP methods agree; the pruned λ1 search equals the minimum over all node
/// LPs; the safe slips satisfy the 4N inequalities; just above λ2 there is none.
#[test]
fn coupled_crack_sets() {
    for seed in [7u64, 8, 9] {
        let set = random_cracks(30, 0.06, seed);
        let sys = crack_system(&set, 0.6, Coupling::Full);
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        let (l1, l2) = (b.lambda1.unwrap(), b.lambda2.unwrap());
        assert!(l1 <= l2 * (1.0 + 1e-12), "{l1} {l2}");
        let ap = a_priori_bounds(&sys).expect("diagonally dominant");
        let lo = ap.lambda1_lower.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            lo <= l1 && l2 <= ap.lambda2_upper,
            "{lo} {l1} {l2} {}",
            ap.lambda2_upper
        );
        assert!(!b.lambda2_critical_nodes.is_empty());
        assert!(b.lambda2_detail.certificate.exact_vertex);
        // Brute force over all nodes (no pruning).
        let all = (0..sys.n())
            .filter_map(|j| node_lambda1(&sys, j, LpMethod::Simplex).unwrap().lambda1)
            .fold(f64::INFINITY, f64::min);
        assert_relative_eq!(l1, all, max_relative = 1e-12);
        let ipm = shakedown_bounds(&sys, &opts(LpMethod::InteriorPoint));
        assert_relative_eq!(ipm.lambda2.unwrap(), l2, max_relative = 1e-8);
        assert_relative_eq!(ipm.lambda1.unwrap(), l1, max_relative = 1e-8);
        assert_eq!(ipm.lambda1_node, b.lambda1_node);
        // Safe slips: at λ2 (LP vertex), at λ2(1 − 1e-6) (Chebyshev centre), none above.
        let scale = sys.force_scale(l2);
        let poly = admissible_slip_polytope(&sys, l2, &[-1.0, 1.0]).unwrap();
        assert!(poly.max_violation(&b.safe_slip_at_lambda2) <= 1e-10 * scale);
        // No node opens before λ2 at the safe slip: P ≥ 0 at both extremes (w = 0).
        let n = sys.n();
        let mut x = Col::zeros(2 * n);
        for (xi, v) in x.as_mut_slice().iter_mut().zip(&b.safe_slip_at_lambda2) {
            *xi = *v;
        }
        for g in [-1.0, 1.0] {
            let forces = sys.forces(l2, g, &x);
            assert!(
                forces.as_slice()[n..]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
                    >= -1e-10 * scale
            );
        }
        let below = l2 * (1.0 - 1e-6);
        let v = safe_slip(&sys, below).unwrap().expect("safe slip below lambda2");
        let poly = admissible_slip_polytope(&sys, below, &[-1.0, 1.0]).unwrap();
        assert!(
            poly.max_violation(&v) <= 1e-12 * scale,
            "{}",
            poly.max_violation(&v)
        );
        assert!(safe_slip(&sys, l2 * (1.0 + 1e-3)).unwrap().is_none());
        let ch = chebyshev_slip(&sys, l2 * (1.0 + 1e-3), LpMethod::Simplex).unwrap();
        assert_eq!(ch.status, ShakedownStatus::NoSafeState);
    }
}

/// The compressed rows are exactly the 4N rows at g = ±1: random slips violate the
/// 4N-row system iff they violate the restrictive half (used by both LPs).
#[test]
fn restrictive_half_of_the_rows_is_equivalent() {
    let set = random_cracks(15, 0.06, 10);
    let sys = crack_system(&set, 0.5, Coupling::Full);
    let n = sys.n();
    let lambda = 0.4;
    let full = admissible_slip_polytope(&sys, lambda, &[-1.0, 1.0]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let centre = safe_slip(&sys, lambda).unwrap().unwrap();
    for _ in 0..200 {
        let v: Vec<f64> = centre.iter().map(|c| c + rng.random_range(-0.02..0.02)).collect();
        let viol_full = full.max_violation(&v);
        let mut viol_half = f64::NEG_INFINITY;
        let gv = crackdamp::dense::mat_vec(full.g.as_ref(), &v);
        for (r, row) in full.rows.iter().enumerate() {
            let j = row.node;
            let (q1, p1, f) = (sys.amplitude[j], sys.amplitude[n + j], sys.friction[j]);
            let s = if row.kind == RowKind::Forward { 1.0 } else { -1.0 };
            if row.g == (s * q1 - f * p1).signum() {
                viol_half = viol_half.max(gv[r] - full.h[r]);
            }
        }
        assert_relative_eq!(viol_full, viol_half, max_relative = 1e-12, epsilon = 1e-15);
    }
}

/// If the fixed-point crash is unavailable (here `A` is not positive definite, so no
/// Cholesky factor) the artificial-box start gives the same vertex as clarabel.
#[test]
fn box_fallback_agrees_with_interior_point() {
    let a = crackdamp::dense::mat_from_rows(2, 2, &[1.0, 1.5, 1.5, 1.0]);
    let d = crackdamp::dense::mat_from_rows(2, 2, &[0.0, 0.1, -0.2, 0.0]);
    let c = Mat::<f64>::identity(2, 2) * 3.0;
    // A = [[1, 1.5], [1.5, 1]] is indefinite, which `FrictionSystem::new` refuses; the
    // system is built field by field because this test is about the LP on such a system.
    let sys = FrictionSystem {
        stiffness: blocks(&a, &d, &c),
        friction: vec![0.6, 0.4],
        mean_load: crackdamp::dense::col(&[0.1, -0.2, 1.0, 0.8]),
        amplitude: crackdamp::dense::col(&[0.7, -0.4, 0.2, 0.1]),
    };
    let s = shakedown_bounds(&sys, &ShakedownOptions::default());
    assert!(s.lambda2_detail.certificate.fallback);
    let i = shakedown_bounds(&sys, &opts(LpMethod::InteriorPoint));
    assert_relative_eq!(s.lambda2.unwrap(), i.lambda2.unwrap(), max_relative = 1e-8);
    assert_relative_eq!(s.lambda1.unwrap(), i.lambda1.unwrap(), max_relative = 1e-8);
    let rows = uncompressed_rows(&sys);
    let l2_enum = vertices(&rows, &[])
        .iter()
        .map(|x| x[2])
        .fold(f64::NEG_INFINITY, f64::max);
    assert_relative_eq!(s.lambda2.unwrap(), l2_enum, max_relative = 1e-9);
}

/// A λ1 search with many candidates (where `G = A⁻¹ Dᵀ F` is formed explicitly for the
/// fixed-point bounds) equals the minimum over all node LPs, and both bounds of the
/// pruning are respected.
#[test]
fn large_lambda1_search_matches_brute_force() {
    let set = random_cracks(150, 0.02, 14);
    let sys = crack_system(&set, 0.6, Coupling::Full);
    let b = shakedown_bounds(&sys, &ShakedownOptions::default());
    let d = b.lambda1_detail.as_ref().unwrap();
    assert!(d.frictional_nodes - d.pruned_a_priori > 64, "{d:?}");
    assert!(d.failed_nodes.is_empty());
    let (node, l1) = (0..sys.n())
        .filter_map(|j| Some((j, node_lambda1(&sys, j, LpMethod::Simplex).unwrap().lambda1?)))
        .fold((usize::MAX, f64::INFINITY), |a, x| if x.1 < a.1 { x } else { a });
    assert_relative_eq!(b.lambda1.unwrap(), l1, max_relative = 1e-12);
    assert_eq!(b.lambda1_node, Some(node));
    assert!(l1 <= b.lambda2.unwrap());
}
