//! Lemke's method against independent truth: enumeration of complementary bases,
//! closed-form (triangular) solutions, projection iterations, a textbook example, and
//! infeasibility proofs.

use crackdamp::dense::{Col, ColExt, Mat};
use crackdamp::lcp::{LcpStatus, LemkeOptions, check, enumerate, lemke};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| StandardNormal.sample(rng))
}

fn randv(rng: &mut ChaCha8Rng, n: usize) -> Col<f64> {
    Col::from_fn(n, |_| StandardNormal.sample(rng))
}

/// 2-norm condition number from the singular values.
fn cond(m: &Mat<f64>) -> f64 {
    let s = m.singular_values().unwrap();
    s.iter().copied().fold(0.0, f64::max) / s.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Kinds of P-matrix used below (all have positive principal minors, so the LCP has
/// exactly one solution for every q: Cottle–Pang–Stone 1992, Section 3.3).
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// `AᵀA + εI`, symmetric positive definite.
    Spd,
    /// `AᵀA + εI + (S − Sᵀ)`: positive definite, non-symmetric.
    PdSkew,
    /// `D1 (PD + skew) D2`, positive diagonal scalings: still a P-matrix (principal
    /// minors are multiplied by positive numbers) but in general not positive definite.
    ScaledPd,
    /// Lower triangular with positive diagonal and large off-diagonal entries: a
    /// P-matrix (principal minors are products of diagonal entries), far from PD.
    Triangular,
}

fn p_matrix(rng: &mut ChaCha8Rng, n: usize, kind: Kind) -> Mat<f64> {
    let a = randn(rng, n, n);
    let spd = a.transpose() * &a + Mat::<f64>::identity(n, n) * 0.1;
    match kind {
        Kind::Spd => spd,
        Kind::PdSkew => {
            let s = randn(rng, n, n);
            spd + (&s - s.transpose())
        }
        Kind::ScaledPd => {
            let s = randn(rng, n, n);
            let pd = spd + (&s - s.transpose()) * 0.5;
            let d1 = Col::from_fn(n, |_| 10f64.powf(rng.random_range(-1.0..1.0)));
            let d2 = Col::from_fn(n, |_| 10f64.powf(rng.random_range(-1.0..1.0)));
            Mat::from_fn(n, n, |i, j| d1[i] * pd[(i, j)] * d2[j])
        }
        Kind::Triangular => Mat::from_fn(n, n, |i, j| {
            if i == j {
                rng.random_range(0.5..2.0)
            } else if i > j {
                let x: f64 = StandardNormal.sample(rng);
                3.0 * x
            } else {
                0.0
            }
        }),
    }
}

const KINDS: [Kind; 4] = [Kind::Spd, Kind::PdSkew, Kind::ScaledPd, Kind::Triangular];

/// Error tolerance for comparing two solutions of a P-matrix LCP: both come from solving
/// a principal system of condition ≤ ~κ(M) (exactly ≤ κ(M) for SPD by interlacing), so
/// their forward errors are ~ n κ ε ‖z‖; a factor 100 covers the constant of LU.
fn p_tol(m: &Mat<f64>, z: &Col<f64>) -> f64 {
    100.0 * m.nrows() as f64 * cond(m) * f64::EPSILON * z.amax().max(1.0)
}

#[test]
fn p_matrix_lcps_match_enumeration() {
    let mut rng = ChaCha8Rng::seed_from_u64(20110101);
    let opts = LemkeOptions::default();
    let mut worst_ratio: f64 = 0.0;
    let mut max_piv_ratio: f64 = 0.0;
    let mut count = 0;
    for n in 1..=10 {
        for kind in KINDS {
            for _ in 0..6 {
                let m = p_matrix(&mut rng, n, kind);
                let q = randv(&mut rng, n) * 3.0;
                let s = lemke(&m, &q, &opts);
                assert_eq!(s.status, LcpStatus::Solved, "n={n} {kind:?}");
                assert!(s.residual <= opts.tol);
                assert!(s.z.iter().all(|&v| v >= 0.0), "z ≥ 0 exactly after clean-up");
                let all = enumerate(&m, &q, 1e-10);
                assert_eq!(all.len(), 1, "P-matrix ⇒ unique solution (n={n}, {kind:?})");
                let err = (&s.z - &all[0]).amax();
                let tol = p_tol(&m, &s.z);
                assert!(err <= tol, "n={n} {kind:?}: |Δz| = {err:e} > {tol:e}");
                worst_ratio = worst_ratio.max(err / tol);
                assert!(s.pivots <= opts.pivot_cap(n));
                max_piv_ratio = max_piv_ratio.max(s.pivots as f64 / n as f64);
                count += 1;
            }
        }
    }
    // Lemke on random P-matrix problems needs O(n) pivots in practice (≤ n + 1 for
    // z-only paths); 3n is a generous empirical bound, the cap 50n+100 is far away.
    assert!(max_piv_ratio <= 3.0, "max pivots/n = {max_piv_ratio}");
    eprintln!("{count} P-LCPs n≤10: worst |Δz|/tol = {worst_ratio:.2e}, max pivots/n = {max_piv_ratio:.2}");
}

/// Exact solution of a lower-triangular P-matrix LCP by forward substitution:
/// `z_i = max(0, −(q_i + Σ_{j<i} M_ij z_j)/M_ii)`.
fn triangular_lcp(m: &Mat<f64>, q: &Col<f64>) -> Col<f64> {
    let n = q.len();
    let mut z = Col::zeros(n);
    for i in 0..n {
        let r: f64 = q[i] + (0..i).map(|j| m[(i, j)] * z[j]).sum::<f64>();
        z[i] = (-r / m[(i, i)]).max(0.0);
    }
    z
}

/// Projection iteration `z ← max(0, z − α (M z + q))` with `α = μ/L²` (μ = smallest
/// eigenvalue of the symmetric part, L = ‖M‖₂): a contraction with factor
/// `√(1 − μ²/L²)` for positive definite M, an independent solver of the same LCP.
fn projection_lcp(m: &Mat<f64>, q: &Col<f64>) -> Col<f64> {
    let n = q.len();
    let sym = (m + m.transpose()) * 0.5;
    let mu = sym
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let l = m.singular_values().unwrap().into_iter().fold(0.0, f64::max);
    let alpha = mu / (l * l);
    let rate = (1.0 - (mu / l).powi(2)).sqrt();
    let iters = ((1e-15f64).ln() / rate.ln()).ceil() as usize + 10;
    let mut z = Col::zeros(n);
    for _ in 0..iters {
        let w = m * &z + q;
        z = (&z - w * alpha).map(|v| v.max(0.0));
    }
    z
}

#[test]
fn larger_p_matrix_lcps_match_independent_solvers() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let opts = LemkeOptions::default();
    let mut pivots = Vec::new();
    for n in [12, 16, 20, 25, 30, 40] {
        // Positive definite (symmetric or not): projection iteration. A well-conditioned
        // matrix keeps the projection method fast; Lemke does not care.
        for kind in [Kind::Spd, Kind::PdSkew] {
            let a = randn(&mut rng, n, n) * (1.0 / (n as f64).sqrt());
            let mut m = Mat::<f64>::identity(n, n) * 2.0 + a.transpose() * &a;
            if let Kind::PdSkew = kind {
                let s = randn(&mut rng, n, n) * (0.3 / (n as f64).sqrt());
                m += &s - s.transpose();
            }
            let q = randv(&mut rng, n);
            let s = lemke(&m, &q, &opts);
            assert_eq!(s.status, LcpStatus::Solved);
            let zr = projection_lcp(&m, &q);
            // Projection stops at a contraction error ≤ 1e-15 relative; both are ~1e-14.
            let err = (&s.z - &zr).amax();
            assert!(err <= 1e-11 * zr.amax().max(1.0), "n={n} {kind:?}: {err:e}");
            pivots.push((n, s.pivots));
        }
        // Triangular P-matrix: exact forward substitution.
        let m = p_matrix(&mut rng, n, Kind::Triangular);
        let q = randv(&mut rng, n) * 3.0;
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "triangular n={n}");
        let zr = triangular_lcp(&m, &q);
        let err = (&s.z - &zr).amax();
        // Forward substitution with off-diagonals ~3 amplifies round-off geometrically
        // along the column; compare relative to the largest z and the residual scale.
        assert!(err <= 1e-9 * zr.amax().max(1.0), "triangular n={n}: {err:e}");
        pivots.push((n, s.pivots));
        // Scaled PD (P but not PD): uniqueness makes a small residual sufficient.
        let m = p_matrix(&mut rng, n, Kind::ScaledPd);
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "scaled n={n}");
        pivots.push((n, s.pivots));
    }
    for &(n, p) in &pivots {
        assert!(p <= opts.pivot_cap(n));
    }
    eprintln!("pivots (n, pivots): {pivots:?}");
}

#[test]
fn degenerate_problems_do_not_cycle() {
    let opts = LemkeOptions::default();
    // q = 0: trivial solution, no pivot.
    let m = crackdamp::dense::mat_from_rows(2, 2, &[1.0, 2.0, -1.0, 3.0]);
    let s = lemke(&m, &Col::zeros(2), &opts);
    assert_eq!((s.status, s.pivots), (LcpStatus::Solved, 0));

    // All q equal: every row ties at the first pivot; M = I + J makes later ratios tie
    // too. Solution by symmetry: z_i = 1/(n+1).
    for n in [2, 5, 12, 30] {
        let m = Mat::<f64>::identity(n, n) + Mat::<f64>::full(n, n, 1.0);
        let q = crackdamp::dense::col_full(n, -1.0);
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "n={n}");
        for &z in s.z.iter() {
            approx::assert_relative_eq!(z, 1.0 / (n as f64 + 1.0), max_relative = 1e-12);
        }
        assert!(s.pivots <= opts.pivot_cap(n));
    }

    // q with zeros (degenerate basic values from the start).
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut worst = 0usize;
    for trial in 0..400 {
        let n = 2 + trial % 7;
        // Small-integer data: exact ties everywhere. Diagonal dominance makes M a P-matrix.
        let mut m = Mat::from_fn(n, n, |_, _| rng.random_range(-2i32..=2) as f64);
        for i in 0..n {
            let off: f64 = (0..n).filter(|&j| j != i).map(|j| m[(i, j)].abs()).sum();
            m[(i, i)] = off + rng.random_range(1i32..=2) as f64;
        }
        let q = Col::from_fn(n, |_| rng.random_range(-2i32..=1) as f64);
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "trial {trial}: {m:?} {q:?}");
        let all = enumerate(&m, &q, 1e-10);
        assert_eq!(all.len(), 1);
        assert!((&s.z - &all[0]).amax() <= 1e-12 * all[0].amax().max(1.0));
        worst = worst.max(s.pivots);
        assert!(s.pivots <= opts.pivot_cap(n));
    }
    assert!(worst <= 3 * 8, "integer degenerate P-LCPs: max pivots {worst}");

    // Integer positive semi-definite (copositive-plus, often singular) problems built
    // feasible from a complementary pair with many zeros in z*, w* and hence in q:
    // degenerate at almost every pivot. Lemke must end at a solution (Cottle–Pang–Stone
    // 1992, Section 4.4, copositive-plus case), which the residual check verifies.
    for trial in 0..300 {
        let n = 2 + trial % 8;
        let r = 1 + trial % n;
        let a = Mat::from_fn(r, n, |_, _| rng.random_range(-1i32..=1) as f64);
        let m = a.transpose() * &a;
        let zs = Col::from_fn(n, |_| {
            if rng.random_bool(0.4) {
                rng.random_range(0i32..=1) as f64
            } else {
                0.0
            }
        });
        let ws = Col::from_fn(n, |i| {
            if zs[i] > 0.0 {
                0.0
            } else {
                rng.random_range(0i32..=1) as f64
            }
        });
        let q = &ws - &m * &zs;
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "PSD trial {trial}: {m:?} {q:?}");
        assert!(s.pivots <= opts.pivot_cap(n));
        worst = worst.max(s.pivots);
    }

    // Repeated rows (singular PSD M, a continuum of solutions z1 + z2 = 1 when q is
    // repeated too): copositive-plus and feasible, so Lemke must stop at a solution.
    let m = crackdamp::dense::mat_from_rows(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    let q = crackdamp::dense::col(&[-1.0, -1.0]);
    let s = lemke(&m, &q, &opts);
    assert_eq!(s.status, LcpStatus::Solved);
    approx::assert_relative_eq!(s.z.sum(), 1.0, max_relative = 1e-14);
    // Enumeration sees the two vertex solutions (1,0) and (0,1).
    assert_eq!(enumerate(&m, &q, 1e-10).len(), 2);

    // Rank-deficient PSD with repeated rows, q built from a known complementary pair so
    // the problem is feasible (then copositive-plus ⇒ Lemke solves it).
    for n in [4, 9, 20] {
        let a = randn(&mut rng, 2, n);
        let mut m = a.transpose() * &a;
        let (r0, r1) = (0, n - 1);
        for j in 0..n {
            m[(r1, j)] = m[(r0, j)];
            m[(j, r1)] = m[(j, r0)];
        }
        m[(r1, r1)] = m[(r0, r0)];
        let zs = Col::from_fn(n, |i| if i % 2 == 0 { 1.0 } else { 0.0 });
        let ws = Col::from_fn(n, |i| if i % 2 == 0 { 0.0 } else { 0.5 });
        let q = &ws - &m * &zs;
        let s = lemke(&m, &q, &opts);
        assert_eq!(s.status, LcpStatus::Solved, "PSD n={n}");
        assert!(check(&m, &q, &s.z, 0.0) <= 1e-10);
    }
}

#[test]
fn infeasible_problems_ray_terminate_quickly() {
    let opts = LemkeOptions::default();
    // w = −z − 1 < 0 for every z ≥ 0.
    let m = Mat::<f64>::full(1, 1, -1.0);
    let q = crackdamp::dense::col_full(1, -1.0);
    let s = lemke(&m, &q, &opts);
    assert_eq!(s.status, LcpStatus::RayTermination);
    assert!(s.pivots <= 2, "{}", s.pivots);
    assert!(enumerate(&m, &q, 1e-10).is_empty());

    // Copositive (indeed PSD) but infeasible: z1 − z2 ≥ 1 and z2 − z1 ≥ 1 add to 0 ≥ 2.
    // For copositive-plus M, ray termination ⇔ infeasibility (Cottle–Pang–Stone 1992, Section 4.4).
    let m = crackdamp::dense::mat_from_rows(2, 2, &[1.0, -1.0, -1.0, 1.0]);
    let q = crackdamp::dense::col(&[-1.0, -1.0]);
    let s = lemke(&m, &q, &opts);
    assert_eq!(s.status, LcpStatus::RayTermination);
    assert!(s.pivots <= 3, "{}", s.pivots);
    assert!(enumerate(&m, &q, 1e-10).is_empty());

    // Murty (1988), Example 2.9 (he prints the tableau of w − M z = q, whose z-columns
    // are −M): row 1 reads w1 = −z1 − 3 z3 − 3 < 0 for all z ≥ 0, so it is infeasible.
    let m = crackdamp::dense::mat_from_rows(3, 3, &[-1.0, 0.0, -3.0, 1.0, -2.0, -5.0, -2.0, -1.0, -2.0]);
    let q = crackdamp::dense::col(&[-3.0, -2.0, -1.0]);
    let s = lemke(&m, &q, &opts);
    assert_eq!(s.status, LcpStatus::RayTermination);
    assert!(s.pivots <= 4, "{}", s.pivots);
    assert!(enumerate(&m, &q, 1e-10).is_empty());
}

#[test]
fn murty_example_2_8() {
    // Murty, "Linear Complementarity, Linear and Nonlinear Programming" (1988),
    // Example 2.8 (his tableau is that of w − M z = q, so its z-columns are −M; the same
    // convention as ours). Published solution (w; z) = (0, 0, 0, 0; 2, 1, 3, 1); by hand,
    // M (2, 1, 3, 1) + q = (−3, −5, 9, 5) + q = 0 exactly.
    let m = crackdamp::dense::mat_from_rows(
        4,
        4,
        &[
            1.0, -1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, 1.0, 2.0, 0.0, 1.0, 1.0, 0.0, 2.0,
        ],
    );
    let q = crackdamp::dense::col(&[3.0, 5.0, -9.0, -5.0]);
    let s = lemke(&m, &q, &LemkeOptions::default());
    assert_eq!(s.status, LcpStatus::Solved);
    let expect = [2.0, 1.0, 3.0, 1.0];
    for (i, &e) in expect.iter().enumerate() {
        approx::assert_abs_diff_eq!(s.z[i], e, epsilon = 1e-13);
        approx::assert_abs_diff_eq!(s.w[i], 0.0, epsilon = 1e-13);
    }
}

#[test]
fn pivot_cap_is_a_status() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 8;
    let m = p_matrix(&mut rng, n, Kind::Spd);
    let q = crackdamp::dense::col_full(n, -1.0);
    let full = lemke(&m, &q, &LemkeOptions::default());
    assert_eq!(full.status, LcpStatus::Solved);
    assert!(full.pivots > 2);
    let capped = lemke(
        &m,
        &q,
        &LemkeOptions {
            max_pivots: 2,
            ..Default::default()
        },
    );
    assert_eq!(capped.status, LcpStatus::PivotLimit);
    assert_eq!(capped.pivots, 2);
    assert_eq!(LemkeOptions::default().pivot_cap(10), 600);
}

#[test]
fn badly_scaled_rows_and_columns() {
    // D1 M D2 with scalings over 10 decades: same complementary structure, z scales by
    // D2⁻¹ and w by D1. The solution of the scaled problem maps back to the unscaled one.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 10;
    let m = p_matrix(&mut rng, n, Kind::Spd);
    let q = randv(&mut rng, n);
    let d1 = Col::from_fn(n, |i| 10f64.powi(i as i32 - 5));
    let d2 = Col::from_fn(n, |i| 10f64.powi(4 - i as i32));
    let ms = Mat::from_fn(n, n, |i, j| d1[i] * m[(i, j)] * d2[j]);
    let qs = Col::from_fn(n, |i| d1[i] * q[i]);
    let s = lemke(&m, &q, &LemkeOptions::default());
    let ss = lemke(&ms, &qs, &LemkeOptions::default());
    assert_eq!(s.status, LcpStatus::Solved);
    assert_eq!(ss.status, LcpStatus::Solved);
    // Same support (complementary basis) ...
    for i in 0..n {
        assert_eq!(
            s.z[i] > 0.0,
            ss.z[i] > 0.0,
            "support differs at {i}: {:?} {:?} {:?}",
            s.z,
            ss.z,
            s.w
        );
    }
    // ... and the same z after unscaling, to the accuracy of the unscaled solve.
    let back = Col::from_fn(n, |i| ss.z[i] * d2[i]);
    assert!((&back - &s.z).amax() <= p_tol(&m, &s.z));
}

#[test]
fn solve_basis_accepts_only_verified_guesses() {
    use crackdamp::lcp::solve_basis;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let n = 6;
    let m = p_matrix(&mut rng, n, Kind::PdSkew);
    let q = randv(&mut rng, n);
    let s = lemke(&m, &q, &LemkeOptions::default());
    assert_eq!(s.status, LcpStatus::Solved);
    let support: Vec<bool> = s.z.iter().map(|&v| v > 0.0).collect();
    let warm = solve_basis(&m, &q, &support, 1e-10).expect("the right basis is accepted");
    assert_eq!(warm.pivots, 0);
    assert!((&warm.z - &s.z).amax() <= p_tol(&m, &s.z));
    // Flipping any one index gives a wrong basis for this nondegenerate problem.
    for i in 0..n {
        let mut wrong = support.clone();
        wrong[i] = !wrong[i];
        assert!(solve_basis(&m, &q, &wrong, 1e-10).is_none(), "flip {i}");
    }
    // A singular block (two equal columns) is refused rather than solved by round-off.
    let m = crackdamp::dense::mat_from_rows(2, 2, &[1.0, -1.0, -1.0, 1.0]);
    assert!(solve_basis(&m, &crackdamp::dense::col(&[0.0, 0.0]), &[true, true], 1e-10).is_none());
    assert!(solve_basis(&m, &Col::zeros(2), &[true], 1e-10).is_none());
}

#[test]
fn units_do_not_change_the_pivots() {
    // LCP(c_q q, c_M M) has the solution z c_q / c_M. Lemke works on a power-of-two
    // equilibrated copy, so its pivot sequence must not depend on c_q, c_M over 21 decades
    // (before, its ratio tests compared w- and z-entries of the basis directly); z agrees
    // to the accuracy of the unscaled solve.
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let n = 12;
    for kind in [Kind::Spd, Kind::PdSkew, Kind::Triangular] {
        let m = p_matrix(&mut rng, n, kind);
        let q = randv(&mut rng, n);
        let base = lemke(&m, &q, &LemkeOptions::default());
        assert_eq!(base.status, LcpStatus::Solved);
        for (cq, cm) in [(1e-9, 3e10), (1e8, 1e12), (3e-7, 1e-9), (1e12, 7.0)] {
            let s = lemke(&(&m * cm), &(&q * cq), &LemkeOptions::default());
            assert_eq!(s.status, LcpStatus::Solved, "{kind:?} {cq} {cm}");
            assert_eq!(s.pivots, base.pivots, "{kind:?} {cq} {cm}");
            let back = &s.z * (cm / cq);
            assert!(
                (&back - &base.z).amax() <= p_tol(&m, &base.z),
                "{kind:?} {cq} {cm}"
            );
        }
    }
}

/// One `LemkeWork` reused across problems of growing and shrinking size, scaled and
/// unscaled, solvable and ray-terminating, must give exactly what a fresh `lemke` gives:
/// the workspace carries buffers, never state (bit-for-bit equality is the right test: the
/// same operations run in the same order).
#[test]
fn reused_workspace_is_bit_identical_to_fresh_solves() {
    use crackdamp::lcp::{LemkeWork, lemke_with};
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut work = LemkeWork::default();
    let kinds = [Kind::Spd, Kind::PdSkew, Kind::ScaledPd, Kind::Triangular];
    let bits = |c: &Col<f64>| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for trial in 0..120 {
        let n = [1, 7, 3, 12, 2, 9, 5][trial % 7];
        let mut m = p_matrix(&mut rng, n, kinds[trial % 4]);
        if trial % 5 == 0 {
            // Badly scaled rows: the scaled path of Lemke.
            for j in 0..n {
                m[(0, j)] *= 1e6;
            }
        }
        if trial % 11 == 0 {
            // Copositive but infeasible for this q: a ray termination.
            m = Mat::from_fn(n, n, |i, j| if i == j { 0.0 } else { 1.0 });
        }
        let q = randv(&mut rng, n);
        let want = lemke(&m, &q, &LemkeOptions::default());
        let got = lemke_with(&mut work, &m, &q, &LemkeOptions::default());
        assert_eq!(got.status, want.status, "trial {trial}");
        assert_eq!(got.pivots, want.pivots, "trial {trial}");
        assert_eq!(got.residual.to_bits(), want.residual.to_bits(), "trial {trial}");
        assert_eq!(bits(&got.z), bits(&want.z), "trial {trial}");
        assert_eq!(bits(&got.w), bits(&want.w), "trial {trial}");
    }
}
