//! Shakedown bounds λ1 ≤ λ2 and the uncoupled bound (Section 4.2), against independent
//! truth: closed forms (one node, one crack, a hand-made two-node system), Appendix A
//! Eq. (44), vertex enumeration of the *uncompressed* 4N-row LP (all four combinations of
//! extremes), clarabel's interior point as a second method, and brute force over nodes for
//! the pruned λ1 search.
//!
//! Tolerances: the simplex answer is a basis vertex solved by LU with iterative refinement,
//! so λ is exact to a few ulps times the basis condition number (measured ≤ 1e-14
//! relative on these systems): 1e-10 relative is used. clarabel runs at gap/feasibility
//! tolerance 1e-10 and is polished to a vertex when its duals identify the basis; without
//! polishing its λ is good to ~1e-10, so 1e-8 relative is used between methods.

use approx::assert_relative_eq;
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use crackdamp::shakedown::*;
use crackdamp::system::{Coupling, FrictionSystem};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const S0: Stress = Stress::new(-1.0, 0.0, -1.0);
const S1: Stress = Stress::new(0.0, 1.0, 0.0);

/// Seeded rejection sampling of non-overlapping cracks in the unit square.
fn random_cracks(n: usize, a_mean: f64, seed: u64) -> CrackSet {
    crackdamp::samples::rejection_set(n, a_mean, seed)
}

fn crack_system(set: &CrackSet, f: f64, coupling: Coupling) -> FrictionSystem {
    FrictionSystem::from_load_case(
        set,
        &Material::default(),
        &crackdamp::loading::LoadCase {
            friction: f,
            s0: S0,
            s1: S1,
            p0: 1.0,
        },
        coupling,
    )
    .unwrap()
}

fn lambda_u(sys: &FrictionSystem) -> f64 {
    lambda_uncoupled(sys).lambda.unwrap()
}

/// A system from blocks `A`, `D`, `C` (so `B = Dᵀ`).
fn system(
    a: &DMatrix<f64>,
    d: &DMatrix<f64>,
    c: &DMatrix<f64>,
    f: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
) -> FrictionSystem {
    FrictionSystem::new(blocks(a, d, c), f, DVector::from_vec(f0), DVector::from_vec(f1)).unwrap()
}

/// The stiffness `[[A, Dᵀ], [D, C]]`.
fn blocks(a: &DMatrix<f64>, d: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut ks = DMatrix::zeros(2 * n, 2 * n);
    ks.view_mut((0, 0), (n, n)).copy_from(a);
    ks.view_mut((n, 0), (n, n)).copy_from(d);
    ks.view_mut((0, n), (n, n)).copy_from(&d.transpose());
    ks.view_mut((n, n), (n, n)).copy_from(c);
    ks
}

fn opts(method: LpMethod) -> ShakedownOptions {
    ShakedownOptions {
        method,
        ..Default::default()
    }
}

/// Appendix A, Eq. (44) with the errata's extension, for amplitude `(Q1, P1)`.
fn w_eq44(p0: f64, q1: f64, p1: f64, f: f64, k: f64) -> f64 {
    let (q, p) = (q1.abs(), p1.abs());
    if p0 + p <= 0.0 {
        0.0
    } else if p < p0 {
        if q <= f * p0 {
            0.0
        } else {
            4.0 * f * q * (q - f * p0) * (p0 * q - f * p * p) / (k * (q * q - f * f * p * p))
        }
    } else if q <= f * p {
        0.0
    } else {
        f * q * (q - f * p) * (p0 + p).powi(2) / (k * p * (q + f * p))
    }
}

/// One node alone: the LP reproduces `λ_u = f P0/max(|Q1|, f|P1|)`, independent of `Q0`
/// and `k`; the "elastic" `f P0/(|Q1| + f|P1|)` is strictly smaller (not the bound).
#[test]
fn one_node_lp_reproduces_melan_formula() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..200 {
        let (q0, p0) = (rng.random_range(-1.0..1.0), rng.random_range(0.1..2.0));
        let (q1, p1) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let f = rng.random_range(0.05..1.5);
        let k = rng.random_range(0.5..3.0);
        let one = |q0: f64, k: f64| {
            FrictionSystem::new(
                DMatrix::from_diagonal_element(2, 2, k),
                vec![f],
                DVector::from_vec(vec![q0, p0]),
                DVector::from_vec(vec![q1, p1]),
            )
            .unwrap()
        };
        let sys = one(q0, k);
        let expect = f * p0 / q1.abs().max(f * p1.abs());
        let NodeBound::Bounded { lambda, separation } =
            melan_node_bound(&NodeLoad { p0, p1, q1 }, f).unwrap()
        else {
            panic!("bounded expected");
        };
        assert_relative_eq!(lambda, expect, max_relative = 1e-15);
        assert_eq!(separation, f * p1.abs() >= q1.abs());
        let l2 = lambda2_bound(&sys, LpMethod::Simplex);
        assert_relative_eq!(l2.lambda2.unwrap(), expect, max_relative = 1e-10);
        let l1 = node_lambda1(&sys, 0, LpMethod::Simplex).unwrap();
        assert_relative_eq!(l1.lambda1.unwrap(), expect, max_relative = 1e-10);
        // Q0 and k do not matter.
        let other = lambda2_bound(&one(-3.0 * q0 + 0.5, 7.0 * k), LpMethod::Simplex);
        assert_relative_eq!(other.lambda2.unwrap(), expect, max_relative = 1e-10);
        let elastic = f * p0 / (q1.abs() + f * p1.abs());
        assert!(elastic < expect * (1.0 - 1e-12), "{elastic} vs {expect}");
    }
}

/// One node with a self-coupling `D_11 = d` (allowed for user systems): both rows tight
/// give `−f d v + β λ = f P0` and `k v + δ λ = −Q0` (β, δ = half sum / difference of
/// `|Q1 ∓ f P1|`), hence `λ = (f P0 − f d Q0/k)/(β + f d δ/k)` (dual `y± > 0` iff
/// `|f d| < k`).
#[test]
fn one_node_with_self_coupling_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let (q0, p0) = (rng.random_range(-1.0..1.0), rng.random_range(0.5..2.0));
        let (q1, p1) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let f = rng.random_range(0.1..1.0);
        let k = rng.random_range(1.0..3.0);
        let d = rng.random_range(-0.3..0.3);
        let sys = FrictionSystem::new(
            DMatrix::from_row_slice(2, 2, &[k, d, d, k]),
            vec![f],
            DVector::from_vec(vec![q0, p0]),
            DVector::from_vec(vec![q1, p1]),
        )
        .unwrap();
        let (cp, cm) = ((q1 - f * p1).abs(), (q1 + f * p1).abs());
        let (beta, delta) = (0.5 * (cp + cm), 0.5 * (cp - cm));
        let expect = (f * p0 - f * d * q0 / k) / (beta + f * d * delta / k);
        let l2 = lambda2_bound(&sys, LpMethod::Simplex);
        assert_relative_eq!(l2.lambda2.unwrap(), expect, max_relative = 1e-10);
        let v = -(q0 + delta * expect) / k;
        assert_relative_eq!(l2.safe_slip[0], v, max_relative = 1e-9, epsilon = 1e-12);
    }
}

/// Eq. (44): no dissipation below `λ_u`; just above it dissipation starts when the bound
/// is slip-limited, but stays zero when it is separation-limited (the node opens and
/// recloses without slip) — hence the status.
#[test]
fn uncoupled_bound_is_the_onset_of_eq44_dissipation() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let k = 1.3;
    for _ in 0..500 {
        let (p0, q1, p1) = (
            rng.random_range(0.1..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        let f = rng.random_range(0.1..1.0);
        let NodeBound::Bounded { lambda, separation } =
            melan_node_bound(&NodeLoad { p0, p1, q1 }, f).unwrap()
        else {
            panic!()
        };
        if ((f * p1).abs() - q1.abs()).abs() < 1e-3 {
            continue;
        }
        assert!(w_eq44(p0, lambda * (1.0 - 1e-9) * q1, lambda * (1.0 - 1e-9) * p1, f, k) == 0.0);
        let above = w_eq44(p0, lambda * 1.01 * q1, lambda * 1.01 * p1, f, k);
        if separation {
            assert!(above == 0.0, "separation-limited: W = {above}");
        } else {
            assert!(above > 0.0, "slip-limited: W = {above}");
        }
    }
}

/// One crack under S0 = {−1,0,−1}, S1 = {0,1,0}, p0 = 1. Eq. (40): Q0 = 0, P0 = 2a,
/// Q1 = −2a cos 2φ, P1 = 2a sin 2φ, so `λ1 = λ2 = λ_u = f / max(f|sin 2φ|, |cos 2φ|)`
/// (a cancels); separation-limited iff `f|sin 2φ| > |cos 2φ|`.
#[test]
fn single_crack_closed_form() {
    let f = 0.6;
    for k in 0..37 {
        let phi = k as f64 * std::f64::consts::PI / 37.0 + 0.01;
        let set = CrackSet::new(vec![Crack::new(0.2, -0.1, 0.37, phi)]).unwrap();
        let sys = crack_system(&set, f, Coupling::Full);
        let (s2, c2) = (2.0 * phi).sin_cos();
        let expect = f / (f * s2.abs()).max(c2.abs());
        let b = shakedown_bounds(&sys, &ShakedownOptions::default());
        assert_relative_eq!(b.lambda2.unwrap(), expect, max_relative = 1e-10);
        assert_relative_eq!(b.lambda1.unwrap(), expect, max_relative = 1e-10);
        assert_relative_eq!(b.lambda_uncoupled.unwrap(), expect, max_relative = 1e-14);
        assert_eq!(b.lambda1_node, Some(0));
        let sep = f * s2.abs() > c2.abs();
        let want = if sep {
            ShakedownStatus::SeparationLimited
        } else {
            ShakedownStatus::Ok
        };
        assert_eq!(b.lambda2_status, want, "phi = {phi}");
        assert_eq!(b.lambda1_status, want, "phi = {phi}");
        assert_eq!(b.lambda_uncoupled_status, want, "phi = {phi}");
        assert_eq!(b.separation_node, sep.then_some(0));
    }
}

/// Melan: with D = 0 (no slip–normal coupling) λ1 = λ2 = min_j λ_u,j, for the crack
/// model with `Coupling::None` and for a system with slip–slip coupling A (SPD, dense)
/// and a non-zero mean shear Q0, by both LP methods.
#[test]
fn melan_without_slip_normal_coupling() {
    let set = random_cracks(25, 0.06, 4);
    let sys = crack_system(&set, 0.6, Coupling::None);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 12;
    let mut a = DMatrix::<f64>::from_fn(n, n, |_, _| rng.random_range(-0.1..0.1));
    a = &a + a.transpose() + DMatrix::identity(n, n) * 2.0;
    let d = DMatrix::zeros(n, n);
    let c = DMatrix::identity(n, n) * 2.0;
    let fr: Vec<f64> = (0..n).map(|_| rng.random_range(0.2..0.9)).collect();
    let mut f0: Vec<f64> = (0..n).map(|_| rng.random_range(-0.5..0.5)).collect();
    f0.extend((0..n).map(|_| rng.random_range(0.5..1.5)));
    let f1: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let coupled_a = system(&a, &d, &c, fr, f0, f1);
    for s in [&sys, &coupled_a] {
        let lu = lambda_u(s);
        for (method, tol) in [(LpMethod::Simplex, 1e-10), (LpMethod::InteriorPoint, 1e-8)] {
            let b = shakedown_bounds(s, &opts(method));
            assert_relative_eq!(b.lambda2.unwrap(), lu, max_relative = tol);
            assert_relative_eq!(b.lambda1.unwrap(), lu, max_relative = tol);
            assert_eq!(b.lambda1_node, b.lambda_uncoupled_node);
        }
    }
}

/// Hand-made two-node system: A = k I, D = [[0, d], [d', 0]], C = k I; node 0 has
/// P0 = p, Q1 = q, node 1 has P0 = p and no oscillating load. λ2: node 0 needs
/// `λ|q| ≤ f(p + d v1) − k|v0|`, node 1 allows `|k v1| ≤ f(p + d' v0)`; since
/// `f²|d d'| < k²`, v0 = 0 is optimal and `λ2 = f p (1 + f|d|/k)/|q|`. λ1: node 0 at both
/// limits forces v0 = 0, `λ|q| = f(p + d v1)`, minimised at `d v1 = −|d| f p/k`:
/// `λ1 = f p (1 − f|d|/k)/|q|`; node 1 would need `v0 = −p/d'`, unsafe for node 0.
#[test]
fn two_node_system_with_far_apart_bounds() {
    let (k, d, dp, f, p, q) = (1.0, 0.5, 0.3, 0.6, 1.2, 0.8);
    let a = DMatrix::identity(2, 2) * k;
    let dm = DMatrix::from_row_slice(2, 2, &[0.0, d, dp, 0.0]);
    let sys = system(
        &a,
        &dm,
        &a,
        vec![f, f],
        vec![0.0, 0.0, p, p],
        vec![q, 0.0, 0.0, 0.0],
    );
    let l2 = f * p * (1.0 + f * d / k) / q;
    let l1 = f * p * (1.0 - f * d / k) / q;
    for (method, tol) in [(LpMethod::Simplex, 1e-12), (LpMethod::InteriorPoint, 1e-8)] {
        let b = shakedown_bounds(&sys, &opts(method));
        assert_relative_eq!(b.lambda2.unwrap(), l2, max_relative = tol);
        assert_relative_eq!(b.lambda1.unwrap(), l1, max_relative = tol);
        assert_eq!(b.lambda1_node, Some(0));
        assert_relative_eq!(b.lambda_uncoupled.unwrap(), f * p / q, max_relative = 1e-14);
        // Safe slip at λ2: v0 = 0, v1 = f p/k (sign of d).
        assert!(b.safe_slip_at_lambda2[0].abs() < 1e-9);
        assert_relative_eq!(b.safe_slip_at_lambda2[1], f * p / k, max_relative = 1e-8);
    }
    assert!(
        node_lambda1(&sys, 1, LpMethod::Simplex)
            .unwrap()
            .lambda1
            .is_none()
    );
}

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
fn vertices(rows: &[Row], eq: &[Row]) -> Vec<Vector3<f64>> {
    let mut out = vec![];
    let m = rows.len();
    let mut pick = |sel: Vec<Row>| {
        let mat = Matrix3::from_fn(|i, c| sel[i].a[c]);
        if mat.determinant().abs() < 1e-12 {
            return;
        }
        let x = mat
            .lu()
            .solve(&Vector3::new(sel[0].b, sel[1].b, sel[2].b))
            .unwrap();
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
        let a = DMatrix::from_row_slice(2, 2, &[1.0, a01, a01, rng.random_range(0.8..1.5)]);
        let d = DMatrix::from_row_slice(
            2,
            2,
            &[0.0, rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4), 0.0],
        );
        let c = DMatrix::identity(2, 2);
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
        let mut x = DVector::zeros(2 * n);
        x.rows_mut(0, n).copy_from_slice(&b.safe_slip_at_lambda2);
        for g in [-1.0, 1.0] {
            let forces = sys.forces(l2, g, &x);
            assert!(forces.rows(n, n).min() >= -1e-10 * scale);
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
        let gv = &full.g * DVector::from_column_slice(&v);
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

/// Status cases: nothing oscillates (unbounded), a node in tension at the mean load (no
/// safe state), a frictionless node (contact row, excluded from λ1), and the JSON keys.
#[test]
fn statuses_and_json() {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.1, 1.0]);
    let d = DMatrix::from_row_slice(2, 2, &[0.0, 0.05, -0.05, 0.0]);
    let c = DMatrix::identity(2, 2);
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

/// If the fixed-point crash is unavailable (here `A` is not positive definite, so no
/// Cholesky factor) the artificial-box start gives the same vertex as clarabel.
#[test]
fn box_fallback_agrees_with_interior_point() {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.5, 1.5, 1.0]);
    let d = DMatrix::from_row_slice(2, 2, &[0.0, 0.1, -0.2, 0.0]);
    let c = DMatrix::identity(2, 2) * 3.0;
    // A = [[1, 1.5], [1.5, 1]] is indefinite, which `FrictionSystem::new` refuses; the
    // system is built field by field because this test is about the LP on such a system.
    let sys = FrictionSystem {
        stiffness: blocks(&a, &d, &c),
        friction: vec![0.6, 0.4],
        mean_load: DVector::from_vec(vec![0.1, -0.2, 1.0, 0.8]),
        amplitude: DVector::from_vec(vec![0.7, -0.4, 0.2, 0.1]),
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

/// The cracks of `set` with every length (positions and half-lengths) times `len`.
fn scaled_set(set: &CrackSet, len: f64) -> CrackSet {
    CrackSet::new(
        set.cracks()
            .iter()
            .map(|c| Crack::new(c.x * len, c.y * len, c.a * len, c.phi))
            .collect(),
    )
    .unwrap()
}

/// (μ, p0, length) factors of the unit tests: each scaled independently from 1e-9 to
/// 1e12, plus SI inputs (μ = 30 GPa, p0 = 100 MPa, lengths in metres for cracks given in
/// millimetres).
const UNIT_SCALINGS: [(f64, f64, f64); 7] = [
    (1e-9, 1e12, 1e-9),
    (1e12, 1e-9, 1e12),
    (1e12, 1e12, 1e12),
    (1e-9, 1e-9, 1e-9),
    (1e12, 1.0, 1e-9),
    (7.3e-4, 2.9e5, 1.7e3),
    (3e10, 1e8, 1e-3),
];

/// `a` and `b` equal to `rel` relative (both zero counts as equal).
fn same(a: Option<f64>, b: Option<f64>, rel: f64) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= rel * x.abs().max(y.abs()),
        (None, None) => true,
        _ => false,
    }
}

/// Units: λ1, λ2, λ_u (dimensionless), their statuses, nodes and critical nodes do not
/// depend on the units of μ, p0 and the lengths. Every tolerance of the LPs is relative
/// to the problem's own scales (slip by F/k, forces by F), so the scaled problems differ
/// only by the rounding of their inputs: 1e-9 relative on λ is far above that (the
/// vertex is exact to ~1e-14) and far below any physical difference. The load cases
/// include a separation-limited one whose λ1 is exactly 0 (old main printed round-off
/// such as 4.4e-33 there, and a value of that size is not invariant).
#[test]
fn dense_bounds_are_invariant_under_units() {
    let cases = [
        (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
        (Stress::new(0.0, 0.0, -1.0), Stress::new(1.0, 0.0, 1.0)),
        (Stress::new(-1.0, 0.6, -1.0), Stress::new(1.0, 0.0, 0.0)),
    ];
    for seed in [21u64, 22] {
        let base = random_cracks(12, 0.08, seed);
        for (s0, s1) in cases {
            let case = crackdamp::loading::LoadCase::new(0.6, s0, s1);
            let at = |mu: f64, p0: f64, len: f64| {
                let set = scaled_set(&base, len);
                let mat = Material::new(mu, 0.25, crackdamp::material::Plane::Strain).unwrap();
                let sys =
                    FrictionSystem::from_load_case(&set, &mat, &case.with_p0(p0), Coupling::Full).unwrap();
                shakedown_bounds(&sys, &ShakedownOptions::default())
            };
            let r = at(1.0, 1.0, 1.0);
            for (mu, p0, len) in UNIT_SCALINGS {
                let b = at(mu, p0, len);
                let ctx = format!("seed {seed}, {s0:?}/{s1:?}, mu {mu}, p0 {p0}, len {len}");
                assert!(
                    same(b.lambda1, r.lambda1, 1e-9),
                    "{ctx}: λ1 {:?} vs {:?}",
                    b.lambda1,
                    r.lambda1
                );
                assert!(
                    same(b.lambda2, r.lambda2, 1e-9),
                    "{ctx}: λ2 {:?} vs {:?}",
                    b.lambda2,
                    r.lambda2
                );
                assert!(same(b.lambda_uncoupled, r.lambda_uncoupled, 1e-9), "{ctx}");
                assert_eq!(
                    (
                        b.lambda1_status,
                        b.lambda2_status,
                        b.lambda_uncoupled_status,
                        b.status
                    ),
                    (
                        r.lambda1_status,
                        r.lambda2_status,
                        r.lambda_uncoupled_status,
                        r.status
                    ),
                    "{ctx}"
                );
                assert_eq!(b.lambda1_node, r.lambda1_node, "{ctx}");
                assert_eq!(b.lambda_uncoupled_node, r.lambda_uncoupled_node, "{ctx}");
                assert_eq!(b.lambda2_critical_nodes, r.lambda2_critical_nodes, "{ctx}");
                assert_eq!(b.separation_node, r.separation_node, "{ctx}");
            }
        }
    }
}

/// Units for the large-N λ2: the same invariance for the sparse model's λ2, its certified
/// bracket and its status (the working-set LP is solved in non-dimensional form; its
/// tolerances are relative to the force scale and to the stiffness of the model).
#[test]
fn large_n_lambda2_is_invariant_under_units() {
    use crackdamp::shakedown::large_n::{Lambda2Options, lambda2_large_n};
    let base = random_cracks(40, 0.04, 31);
    let case = crackdamp::loading::LoadCase::new(0.6, S0, S1);
    let opts = Lambda2Options {
        gap: 1e-4,
        ..Default::default()
    };
    let at = |mu: f64, p0: f64, len: f64| {
        let mat = Material::new(mu, 0.25, crackdamp::material::Plane::Strain).unwrap();
        lambda2_large_n(&scaled_set(&base, len), &mat, &case.with_p0(p0), &opts).unwrap()
    };
    let r = at(1.0, 1.0, 1.0);
    for (mu, p0, len) in [UNIT_SCALINGS[0], UNIT_SCALINGS[1], UNIT_SCALINGS[6]] {
        let b = at(mu, p0, len);
        let ctx = format!("mu {mu}, p0 {p0}, len {len}");
        assert_eq!(b.status, r.status, "{ctx}");
        assert_eq!(b.bound_status(), r.bound_status(), "{ctx}");
        assert_eq!(b.lambda_history.len(), r.lambda_history.len(), "{ctx}");
        assert!(
            same(b.lambda2, r.lambda2, 1e-9),
            "{ctx}: {:?} vs {:?}",
            b.lambda2,
            r.lambda2
        );
        assert!(same(b.lambda_certified, r.lambda_certified, 1e-9), "{ctx}");
        assert!(same(b.lambda_upper, r.lambda_upper, 1e-9), "{ctx}");
        assert_eq!(b.separation_node, r.separation_node, "{ctx}");
    }
}

/// The one Melan node bound against Appendix A, Eq. (44) of the library
/// (`uncoupled::eq44`, an independent closed form of the single-node cycle): for a node in
/// complete contact at the mean load (P0 > 0), W = 0 for every λ ≤ λ_u (sampled up to
/// λ_u (1 − 1e-9)), and just above (λ_u (1 + 1e-6)) W > 0 exactly when the bound is
/// slip-limited. At the edge of contact: P0 = 0 gives λ_u = 0, separation-limited; P0 < 0
/// (open at the mean load) has no safe state in complete contact, whatever Eq. (44) says
/// about the open crack.
#[test]
fn melan_node_bound_is_the_onset_of_eq44() {
    use crackdamp::uncoupled::eq44;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let k = 0.7;
    for _ in 0..1000 {
        let load = NodeLoad {
            p0: rng.random_range(0.01..3.0),
            p1: rng.random_range(-2.0..2.0),
            q1: rng.random_range(-2.0..2.0),
        };
        let f = rng.random_range(0.05..1.2);
        let w = |l: f64| eq44(f, k, load.p0, l * load.p1, l * load.q1);
        let NodeBound::Bounded { lambda, separation } = melan_node_bound(&load, f).unwrap() else {
            panic!("bounded expected for {load:?}");
        };
        // Away from the switch |Q1| = f|P1| between the two limits (there a relative
        // perturbation of 1e-6 does not decide the branch).
        if ((f * load.p1).abs() / load.q1.abs() - 1.0).abs() < 1e-3 {
            continue;
        }
        for t in [0.0, 0.3, 0.9, 1.0 - 1e-9] {
            assert!(
                w(t * lambda) == 0.0,
                "{load:?} f {f}: W({t} λ_u) = {}",
                w(t * lambda)
            );
        }
        let above = w(lambda * (1.0 + 1e-6));
        assert_eq!(above > 0.0, !separation, "{load:?} f {f}: W above = {above}");
    }
    let zero = NodeLoad {
        p0: 0.0,
        p1: 0.3,
        q1: 0.5,
    };
    assert_eq!(
        melan_node_bound(&zero, 0.6).unwrap(),
        NodeBound::Bounded {
            lambda: 0.0,
            separation: true
        }
    );
    let open = NodeLoad {
        p0: -0.1,
        p1: 0.3,
        q1: 0.5,
    };
    assert_eq!(melan_node_bound(&open, 0.6).unwrap(), NodeBound::NoSafeState);
    // The λ2 LP of that node alone agrees: no safe state.
    let one = FrictionSystem::new(
        DMatrix::from_diagonal_element(2, 2, k),
        vec![0.6],
        DVector::from_vec(vec![0.0, open.p0]),
        DVector::from_vec(vec![open.q1, open.p1]),
    )
    .unwrap();
    assert_eq!(
        lambda2_bound(&one, LpMethod::Simplex).status,
        ShakedownStatus::NoSafeState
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
        &crackdamp::loading::LoadCase {
            friction: 0.6,
            s0: Stress::new(0.0, 0.0, -1.0),
            s1: Stress::new(1.0, 0.0, 1.0),
            p0: 1.0,
        },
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
        &crackdamp::loading::LoadCase {
            friction: 0.0,
            s0: Stress::new(-1.0, 0.0, -1.0),
            s1: Stress::new(0.0, 1.0, 0.0),
            p0: 1.0,
        },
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
/// large-N result has the dense result's type, λ1 not computed, and the same uncoupled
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
    assert_eq!(large.lambda1_status, ShakedownStatus::NotComputed);
    assert!(large.lambda1.is_none());
    assert_eq!(large.lambda_uncoupled, dense.lambda_uncoupled);
    assert_eq!(large.lambda_uncoupled_node, dense.lambda_uncoupled_node);
    assert_eq!(large.lambda2_status, dense.lambda2_status);
    // The sparse model is within 1e-4 of the dense one at the default eps (tests/scale.rs).
    let (a, b) = (large.lambda2.unwrap(), dense.lambda2.unwrap());
    assert!((a / b - 1.0).abs() < 1e-4, "{a} vs {b}");
    let json = serde_json::to_value(&large).unwrap();
    assert_eq!(json["method"], "large-n");
    assert_eq!(json["lambda1_status"], "not_computed");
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
    // 10⁶ cracks on a grid: the dense model needs ~144 TB and is refused up front.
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
            msg.contains("invalid model") && msg.contains("N = 1000000") && msg.contains("TB"),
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
