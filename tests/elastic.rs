//! The open-crack response (`src/elastic.rs`) against closed forms and exact identities.

use crackdamp::dense::ColExt;
use crackdamp::elastic::{MatrixKind, OpenCracks, elastic_response, mean_strain, response_vector};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::influence::{stiffness_raw, symmetric_part};
use crackdamp::loading::Stress;
use crackdamp::material::{Material, Plane};
use crackdamp::samples::gap_set_in_box;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Resolved tractions `(σ_x'y', σ_y'y')` on a crack at angle `phi`, by direct tensor
/// projection `t·σ·n`, `n·σ·n` with `t = (cos φ, sin φ)`, `n = (-sin φ, cos φ)`.
fn resolved(s: &Stress, phi: f64) -> (f64, f64) {
    let (sn, cs) = phi.sin_cos();
    let (t, n) = ([cs, sn], [-sn, cs]);
    let sig = [[s.sxx, s.sxy], [s.sxy, s.syy]];
    let proj = |u: [f64; 2], v: [f64; 2]| -> f64 {
        (0..2)
            .map(|i| (0..2).map(|j| u[i] * sig[i][j] * v[j]).sum::<f64>())
            .sum()
    };
    (proj(t, n), proj(n, n))
}

/// Effective plane modulus `E'` from `mu, nu` alone (`E = 2 mu (1 + nu)`; plane strain
/// `E' = E / (1 - nu²)`), independent of the library's `kappa`.
fn e_prime(m: &Material) -> f64 {
    let e = 2.0 * m.mu * (1.0 + m.nu);
    match m.plane {
        Plane::Strain => e / (1.0 - m.nu * m.nu),
        Plane::Stress => e,
    }
}

fn random_stress(rng: &mut ChaCha8Rng) -> Stress {
    Stress::new(
        rng.random_range(-3.0..3.0),
        rng.random_range(-3.0..3.0),
        rng.random_range(-3.0..3.0),
    )
}

fn materials() -> [Material; 3] {
    [
        Material::new(1.0, 0.25, Plane::Strain).unwrap(),
        Material::new(2.5, 0.4, Plane::Stress).unwrap(),
        Material::new(0.3, -0.2, Plane::Strain).unwrap(),
    ]
}

/// An isolated open crack under any remote stress has average face tractions equal to the
/// remote resolved tractions (the perturbation cancels them, Section 2), and its mean
/// opening is Eq. (9), `w = π (κ+1) σ_y'y' a / (8 μ) = π a σ_y'y' / E'` (the mean of the
/// Griffith ellipse of height `4 σ a / E'`; the same for `v` with `σ_x'y'`), here written
/// with `E'` from `mu, nu` alone. Tolerance 1e-12 relative to
/// |σ| (a diagonal solve: a few roundings).
#[test]
fn isolated_crack_reproduces_resolved_tractions() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for m in materials() {
        for _ in 0..200 {
            let c = Crack::new(
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(0.01..3.0),
                rng.random_range(-7.0..7.0),
            );
            let set = CrackSet::new(vec![c]).unwrap();
            let s = random_stress(&mut rng);
            let (tau, sig) = resolved(&s, c.phi);
            let scale = s.sxx.abs().max(s.sxy.abs()).max(s.syy.abs());
            for kind in [MatrixKind::Raw, MatrixKind::Symmetric] {
                let r = elastic_response(&set, &m, &s, kind).unwrap();
                assert!((r.shear_traction[0] - tau).abs() <= 1e-12 * scale);
                assert!((r.normal_traction[0] - sig).abs() <= 1e-12 * scale);
                let w = PI * c.a * sig / e_prime(&m);
                let v = PI * c.a * tau / e_prime(&m);
                let jump = PI * c.a * scale / e_prime(&m);
                assert!((r.w[0] - w).abs() <= 1e-12 * jump);
                assert!((r.v[0] - v).abs() <= 1e-12 * jump);
            }
        }
    }
}

/// Single crack: the compliance contribution is the classical
/// `Δε = (2π a² / (E' A)) sym(n ⊗ σ n)` (from the mean jumps `v = π a σ_x'y'/E'`,
/// `w = π a σ_y'y'/E'` and `Δε = (2a/A) sym(n ⊗ [u])`, using `t tᵀ + n nᵀ = I`), e.g.
/// `ΔS_yyyy = 2π a²/(E' A)` for a crack along x. Built here column by column from unit
/// stresses in the Voigt order `εxx, εyy, 2εxy` vs `Sxx, Syy, Sxy`. Relative 1e-12.
#[test]
fn single_crack_compliance_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for m in materials() {
        for _ in 0..50 {
            let c = Crack::new(0.0, 1.0, rng.random_range(0.1..2.0), rng.random_range(-4.0..4.0));
            let area = rng.random_range(5.0..50.0);
            let set = CrackSet::new(vec![c]).unwrap();
            let got = OpenCracks::new(&set, &m, MatrixKind::Symmetric)
                .unwrap()
                .compliance(area);
            let (sn, cs) = c.phi.sin_cos();
            let n = [-sn, cs];
            let f = 2.0 * PI * c.a * c.a / (e_prime(&m) * area);
            let units = [
                [[1.0, 0.0], [0.0, 0.0]],
                [[0.0, 0.0], [0.0, 1.0]],
                [[0.0, 1.0], [1.0, 0.0]],
            ];
            for (col, sig) in units.iter().enumerate() {
                let sn_ = [
                    sig[0][0] * n[0] + sig[0][1] * n[1],
                    sig[1][0] * n[0] + sig[1][1] * n[1],
                ];
                let eps = |i: usize, j: usize| 0.5 * f * (n[i] * sn_[j] + n[j] * sn_[i]);
                let want = [eps(0, 0), eps(1, 1), 2.0 * eps(0, 1)];
                for row in 0..3 {
                    assert!(
                        (got[row][col] - want[row]).abs() <= 1e-12 * f,
                        "{row},{col}: {} vs {}",
                        got[row][col],
                        want[row]
                    );
                }
            }
        }
    }
    // The textbook number: crack along x, plane strain, ΔS_yyyy = 2π a² (1 - ν²) / (E A).
    let m = Material::new(1.0, 0.3, Plane::Strain).unwrap();
    let set = CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, 0.0)]).unwrap();
    let s = OpenCracks::new(&set, &m, MatrixKind::Raw)
        .unwrap()
        .compliance(10.0);
    let e = 2.0 * 1.0 * 1.3;
    assert!((s[1][1] - 2.0 * PI * (1.0 - 0.09) / (e * 10.0)).abs() < 1e-14);
    assert!(s[0][0].abs() < 1e-15 && s[0][1].abs() < 1e-15);
}

/// Largest `|a_ij|` of a 3×3 array.
fn amax3(s: &[[f64; 3]; 3]) -> f64 {
    s.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// Largest `|S_ij - S_ji|` relative to the largest `|S_ij|`.
fn asym(s: &[[f64; 3]; 3]) -> f64 {
    let d: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| s[i][j] - s[j][i]));
    amax3(&d) / amax3(s)
}

/// Maxwell–Betti: with the symmetric `Ks` the compliance `S = Lᵀ Ks⁻¹ L / A` (L maps the
/// stress to `-F^w`, and `σ : Δε = -(F^w)ᵀ x / A`) is symmetric. Dense random sets (close
/// pairs, so K is noticeably unsymmetric): `S` symmetric to 1e-12 of its largest entry
/// with `Ks` (LU solve of a well-conditioned 2N system), while the raw K gives a visible
/// (> 1e-8) asymmetry — the test can tell the two apart.
#[test]
fn compliance_is_symmetric_with_ks() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let m = Material::default();
    for _ in 0..5 {
        let set = gap_set_in_box(&mut rng, 25, 3.5, 0.1);
        let ss = OpenCracks::new(&set, &m, MatrixKind::Symmetric)
            .unwrap()
            .compliance(49.0);
        let sr = OpenCracks::new(&set, &m, MatrixKind::Raw)
            .unwrap()
            .compliance(49.0);
        let (a_s, a_r) = (asym(&ss), asym(&sr));
        eprintln!("compliance asymmetry: symmetric K {a_s:.2e}, raw K {a_r:.2e}");
        assert!(a_s < 1e-12 && a_r > 1e-8);
        // The energy is positive: the cracks soften the plate.
        for (i, row) in ss.iter().enumerate() {
            assert!(row[i] > 0.0);
        }
    }
}

/// For a sparse set the raw and symmetric K give nearly equal responses. Rigorous check:
/// `x_r - x_s = -K⁻¹ (K - Ks) x_s`, so `|x_r - x_s| ≤ |K⁻¹|₂ |K - Ks|₂ |x_s|`; the observed
/// difference obeys the bound, and both are small (bound < 2e-3, difference < 5e-4
/// relative, for segment gaps ≥ 3 with a ≤ 1) because the skew part decays as (a/r)^4
/// while K is dominated by `k I`.
#[test]
fn raw_and_symmetric_agree_for_sparse_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let m = Material::new(1.0, 0.3, Plane::Stress).unwrap();
    for _ in 0..5 {
        let set = gap_set_in_box(&mut rng, 20, 20.0, 3.0);
        let k = stiffness_raw(&set, &m);
        let ks = symmetric_part(&k);
        let kinv_norm = 1.0
            / k.singular_values()
                .unwrap()
                .into_iter()
                .fold(f64::INFINITY, f64::min);
        let skew_norm = (&k - &ks)
            .singular_values()
            .unwrap()
            .into_iter()
            .fold(0.0, f64::max);
        let bound = kinv_norm * skew_norm;
        let s = random_stress(&mut rng);
        let xr = response_vector(&elastic_response(&set, &m, &s, MatrixKind::Raw).unwrap());
        let xs = response_vector(&elastic_response(&set, &m, &s, MatrixKind::Symmetric).unwrap());
        let rel = (&xr - &xs).norm_l2() / xs.norm_l2();
        eprintln!("sparse set: |x_raw - x_sym| / |x_sym| = {rel:.2e} (bound {bound:.2e})");
        assert!(rel <= bound * (1.0 + 1e-6) + 1e-14 && bound < 2e-3 && rel < 5e-4);
    }
}

/// Dilute limit: cracks ≥ 200 a apart barely interact (first-order coupling O((a/r)²) ≈
/// 2.5e-5), so the compliance is the sum of the single-crack closed forms to 1e-4.
#[test]
fn dilute_compliance_is_sum_of_isolated() {
    let m = Material::default();
    let cracks: Vec<Crack> = (0..9)
        .map(|i| {
            Crack::new(
                200.0 * (i % 3) as f64,
                200.0 * (i / 3) as f64,
                0.5 + 0.05 * i as f64,
                0.7 * i as f64,
            )
        })
        .collect();
    let set = CrackSet::new(cracks.clone()).unwrap();
    let area = 1e6;
    let got = OpenCracks::new(&set, &m, MatrixKind::Symmetric)
        .unwrap()
        .compliance(area);
    let mut want = [[0.0; 3]; 3];
    for c in &cracks {
        let one = CrackSet::new(vec![*c]).unwrap();
        let s1 = OpenCracks::new(&one, &m, MatrixKind::Symmetric)
            .unwrap()
            .compliance(area);
        for i in 0..3 {
            for j in 0..3 {
                want[i][j] += s1[i][j];
            }
        }
    }
    let d: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| got[i][j] - want[i][j]));
    assert!(amax3(&d) < 1e-4 * amax3(&want));
}

/// Objectivity: rotating and translating the whole set together with the stress leaves
/// the local responses `v, w` unchanged (K and F^w are both frame-indifferent).
/// Tolerance 1e-10 relative (rounding of the transformed geometry, amplified by the
/// O(10) condition number of K for gaps ≥ 0.1).
#[test]
fn response_is_objective() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let m = Material::default();
    let set = gap_set_in_box(&mut rng, 15, 3.0, 0.1);
    let s = random_stress(&mut rng);
    let x0 = response_vector(&elastic_response(&set, &m, &s, MatrixKind::Symmetric).unwrap());
    for (th, dx, dy) in [(0.9, 1.0, 2.0), (-2.0, -30.0, 4.0)] {
        let moved = set.transformed(th, dx, dy).unwrap();
        let x1 =
            response_vector(&elastic_response(&moved, &m, &s.rotated(th), MatrixKind::Symmetric).unwrap());
        assert!(
            (&x1 - &x0).norm_l2() <= 1e-10 * x0.norm_l2(),
            "{}",
            (&x1 - &x0).norm_l2() / x0.norm_l2()
        );
    }
}

/// `mean_strain` is linear in the jumps and reproduces the definition for a hand case:
/// a crack along y (φ = π/2, n = (-1, 0)) with opening w only gives `εxx = 2 a w / A`.
#[test]
fn mean_strain_hand_case() {
    let set = CrackSet::new(vec![Crack::new(0.0, 0.0, 1.5, PI / 2.0)]).unwrap();
    let e = mean_strain(&set, &[0.0], &[0.2], 3.0);
    assert!((e[0] - 2.0 * 1.5 * 0.2 / 3.0).abs() < 1e-15 && e[1].abs() < 1e-15 && e[2].abs() < 1e-15);
    // Pure slip v along t = (0, 1) on the plane with normal n = (-1, 0): 2εxy = -2 a v / A.
    let e = mean_strain(&set, &[0.2], &[0.0], 3.0);
    assert!(e[0].abs() < 1e-15 && e[1].abs() < 1e-15 && (e[2] + 2.0 * 1.5 * 0.2 / 3.0).abs() < 1e-15);
}

/// The open-crack solve (faer's blocked Cholesky/LU) gives the Householder-QR answer to
/// round-off: both solve the same K x = −F by backward-stable factorisations, so the
/// difference is bounded by cond(K) ε ‖x‖; K is well conditioned for gaps ≥ 0.2 (a + a′)
/// (cond < 10), so 1e-11 relative leaves three orders of margin.
#[test]
fn open_crack_solve_matches_qr_reference() {
    use crackdamp::influence::{stiffness_raw, symmetric_part};
    use crackdamp::loading::nodal_forces;
    use faer::linalg::solvers::Solve;
    let set = crackdamp::samples::rejection_set(60, 0.03, 5);
    let m = Material::default();
    let s = Stress::new(0.3, -1.0, 0.7);
    for kind in [MatrixKind::Raw, MatrixKind::Symmetric] {
        let raw = stiffness_raw(&set, &m);
        let k = if kind == MatrixKind::Raw {
            raw
        } else {
            symmetric_part(&raw)
        };
        let minus_f = nodal_forces(&set, &s) * -1.0;
        let x_ref = k.qr().solve(&minus_f);
        let x = response_vector(&OpenCracks::new(&set, &m, kind).unwrap().solve(&s));
        let err = (&x - &x_ref).amax() / x_ref.amax();
        assert!(err < 1e-11, "{kind:?}: {err:e}");
    }
}

/// 10⁶ cracks: the dense 2N×2N path would need 96 TB; it is refused before allocating,
/// with the size and the large-N method in the message (it aborted with SIGABRT before).
#[test]
fn dense_open_crack_solve_checks_memory_first() {
    let n_side = 1000;
    let cracks: Vec<Crack> = (0..n_side * n_side)
        .map(|k| Crack::new(3.0 * (k % n_side) as f64, 3.0 * (k / n_side) as f64, 1.0, 0.3))
        .collect();
    let set = CrackSet::new(cracks).unwrap();
    let m = Material::default();
    let e = OpenCracks::try_new(&set, &m, MatrixKind::Symmetric, None)
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("GB") && e.contains("large-n"), "{e}");
    let e = crackdamp::influence::stiffness_raw_checked(&set, &m, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("GB") && e.contains("large-n"), "{e}");
}

/// Normalised open-crack slips `k v / (2 a S)` do not depend on the units: lengths scaled
/// by 1e-9 … 1e250, μ and the stress independently. K is assembled in a power-of-two unit,
/// so only the rounding of the scaled inputs differs (1e-12 relative, conditioning < 10).
#[test]
fn elastic_is_unit_free() {
    let set = crackdamp::samples::rejection_set(20, 0.05, 3);
    let s = Stress::new(0.3, -1.0, 0.7);
    let norm = |set: &CrackSet, mu: f64, p: f64| -> Vec<f64> {
        let m = Material::new(mu, 0.25, Plane::Strain).unwrap();
        let r = OpenCracks::new(set, &m, MatrixKind::Symmetric)
            .unwrap()
            .try_solve(&s.scaled(p))
            .unwrap();
        r.shear_traction
            .iter()
            .chain(&r.normal_traction)
            .map(|t| t / p)
            .collect()
    };
    let base = norm(&set, 1.0, 1.0);
    for (l, mu, p) in [(1e-9, 3e10, 1e8), (1e12, 1e-6, 1e-9), (1e250, 1e5, 1e3)] {
        let scaled = CrackSet::new(
            set.cracks()
                .iter()
                .map(|c| Crack::new(c.x * l, c.y * l, c.a * l, c.phi))
                .collect(),
        )
        .unwrap();
        let got = norm(&scaled, mu, p);
        for (a, b) in base.iter().zip(&got) {
            assert!(
                (a - b).abs() <= 1e-12 * base.iter().fold(0.0f64, |m, x| m.max(x.abs())),
                "{l} {mu} {p}: {a} {b}"
            );
        }
    }
}
