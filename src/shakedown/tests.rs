use super::*;
use rand::{Rng, SeedableRng};

/// The bench's random set of `n` cracks under the standard load case with amplitude `s1`.
fn random_system(n: usize, seed: u64, s1: &crate::loading::Stress) -> FrictionSystem {
    use crate::test_support::{rejection_set, standard_system};
    standard_system(&rejection_set(n, seed), s1)
}

fn shear() -> crate::loading::Stress {
    crate::loading::Stress::new(0.0, 1.0, 0.0)
}

/// The λ2 vertex of the single-source simplex (no interior point, no reduced LP).
fn single_source_lambda2(ctx: &Ctx) -> f64 {
    let spec = LpSpec::lambda2();
    let res = solve_lp(
        &ctx.model,
        &ctx.data,
        ctx.ops.as_ref(),
        &spec,
        &ctx.sources(),
        LpMethod::Simplex,
        0,
    );
    assert_eq!(res.status, LpStatus::Optimal);
    res.x[ctx.model.n]
}

/// The interior-point crash converges on random sets above `IPM_MIN`, its certified
/// bracket contains the λ2 of the single-source simplex (an independent route), and
/// the dual simplex started from its basis reaches that same vertex in a handful of
/// basis changes.
#[test]
fn ipm_crash_reaches_the_simplex_vertex() {
    let n = 300;
    for seed in [2024u64, 1, 7] {
        let ctx = Ctx::new(&random_system(n, seed, &shear()));
        let exact = single_source_lambda2(&ctx);
        let (run, its, bracket) = ctx.ipm_simplex(0);
        let run = run.unwrap_or_else(|| panic!("seed {seed}: no interior-point crash"));
        assert_eq!(run.status, LpStatus::Optimal, "seed {seed}");
        assert!(
            (1..ipm::IPM_MAX_ITER).contains(&its),
            "seed {seed}: {its} iterations"
        );
        // Both are vertex-exact (residuals ≤ CERT_TOL) and the optimum is generically
        // unique: the two agree to rounding.
        let lambda = run.x[n];
        assert!(
            (lambda - exact).abs() <= 1e-12 * exact,
            "seed {seed}: {lambda} vs {exact}"
        );
        // The bracket is certified independently of both simplex runs (a safe slip,
        // weak duality); 1e-13 relative allows for the rounding of its sums.
        let [lo, hi] = bracket.unwrap();
        assert!(
            lo <= exact * (1.0 + 1e-13) && exact <= hi * (1.0 + 1e-13),
            "seed {seed}: [{lo}, {hi}] vs {exact}"
        );
        assert!(hi - lo <= ipm::TRY_GAP * hi, "seed {seed}: bracket [{lo}, {hi}]");
        // The point of the crash: its basis is (nearly) the optimal one.
        assert!(
            run.pivots + run.flips <= 20,
            "seed {seed}: {} pivots + {} flips",
            run.pivots,
            run.flips
        );
    }
}

/// With no amplitude the λ2 LP is unbounded: the interior point declines (no crash,
/// no number) and the simplex reports `Unbounded`.
#[test]
fn ipm_crash_declines_an_unbounded_lp() {
    let sys = random_system(IPM_MIN, 3, &crate::loading::Stress::new(0.0, 0.0, 0.0));
    let ctx = Ctx::new(&sys);
    let (run, _, bracket) = ctx.ipm_simplex(0);
    assert!(run.is_none() && bracket.is_none());
    let b = ctx.lambda2(LpMethod::Simplex, 0);
    assert_eq!(b.status, ShakedownStatus::Unbounded);
    assert!(b.lambda2.is_none());
}

/// The multi-source crash (a reduced LP of the weakest nodes) and today's
/// single-source crash reach the same λ2 vertex on random crack sets above
/// `MULTI_SOURCE_MIN`; at least one seed must actually take the multi-source path.
#[test]
fn multi_source_crash_matches_single_source() {
    let n = 400;
    let mut taken = 0;
    for seed in [2024u64, 1, 3] {
        let ctx = Ctx::new(&random_system(n, seed, &shear()));
        let l1 = single_source_lambda2(&ctx);
        let Some(multi) = ctx.multi_source_simplex(0) else {
            continue;
        };
        taken += 1;
        assert_eq!(multi.status, LpStatus::Optimal, "seed {seed}");
        let l2 = multi.x[n];
        // Both are vertex-exact (residuals ≤ CERT_TOL); the optimum is generically
        // unique, so the two values agree to rounding.
        assert!((l1 - l2).abs() <= 1e-12 * l1.abs(), "seed {seed}: {l1} vs {l2}");
    }
    assert!(taken > 0, "no seed took the multi-source path");
}

/// LU solves with B and Bᵀ and product-form updates agree with a direct dense solve.
#[test]
fn lu_and_eta_updates_solve_exactly() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let n = 37;
    let bm = Mat::<f64>::from_fn(n, n, |i, j| {
        rng.random_range(-1.0..1.0) + if i == j { 3.0 } else { 0.0 }
    });
    let rowmajor: Vec<f64> = (0..n * n).map(|k| bm[(k / n, k % n)]).collect();
    let lu = DenseLu::factor(rowmajor, n).unwrap();
    let b: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut x = b.clone();
    lu.solve(&mut x);
    let mut z = b.clone();
    lu.solve_t(&mut z);
    let bv = crate::dense::col(&b);
    let rx = &bm * crate::dense::col(&x) - &bv;
    let rz = bm.transpose() * crate::dense::col(&z) - &bv;
    // Backward-stable LU of a well-conditioned 37×37 matrix: residual ~1e-15.
    assert!(
        rx.amax() < 1e-12 && rz.amax() < 1e-12,
        "{} {}",
        rx.amax(),
        rz.amax()
    );
    // Replace rows 3 and 10 via etas and compare with the explicitly modified matrix.
    let mut fac = Factor { lu, etas: vec![] };
    let mut cur = bm.clone();
    for (p, seed) in [(3usize, 1u64), (10, 2)] {
        let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let newrow: Vec<f64> = (0..n).map(|_| r2.random_range(-1.0..1.0)).collect();
        let mut alpha = newrow.clone();
        fac.solve_t(&mut alpha);
        fac.etas.push((p, alpha));
        for c in 0..n {
            cur[(p, c)] = newrow[c];
        }
    }
    let mut x = b.clone();
    fac.solve(&mut x);
    let mut z = b.clone();
    fac.solve_t(&mut z);
    let rx = &cur * crate::dense::col(&x) - &bv;
    let rz = cur.transpose() * crate::dense::col(&z) - &bv;
    assert!(
        rx.amax() < 1e-10 && rz.amax() < 1e-10,
        "{} {}",
        rx.amax(),
        rz.amax()
    );
    // The batched transposed solve gives the single solves' results (same operations
    // in the same order per right-hand side), for a partly filled batch too.
    let rhs: Vec<Vec<f64>> = (0..LANES - 1)
        .map(|k| (0..n).map(|i| b[i] * (k + 1) as f64 + i as f64).collect())
        .collect();
    for (v, zk) in rhs.iter().zip(fac.solve_t_many(&rhs)) {
        let mut single = v.clone();
        fac.solve_t(&mut single);
        assert_eq!(single, zk);
    }
}

/// `farkas_margin` on `x ≥ 1, x ≤ −1` (infeasible; `y = (1, 1)` is an exact Farkas ray with
/// margin `−hᵀy / Σy = 1`), on a non-certificate `y` of the same LP, and on the feasible
/// `−1 ≤ x ≤ 1` (no `y ≥ 0` has `hᵀy < 0`). Rows `(x, λ)` with `λ`'s coefficient 0.
#[test]
fn farkas_margin_accepts_only_verified_rays() {
    let lp_of = |h: Vec<f64>| LpData {
        w: vec![-1.0, 0.0, 1.0, 0.0],
        h,
        raw_e: vec![0.0; 2],
        norm: vec![1.0; 2],
        m: 2,
        nc: 2,
    };
    let spec = LpSpec::lambda2();
    let infeasible = lp_of(vec![-1.0, -1.0]);
    let lp = Lp {
        data: &infeasible,
        spec: &spec,
        boxed: false,
    };
    let m = farkas_margin(&lp, &[1.0, 1.0]).expect("exact ray");
    // Only the f64 round-off term (4 ε Σy per entry, times BOX) is subtracted.
    assert!((m - 1.0).abs() < 1e-9, "margin {m}");
    assert_eq!(farkas_margin(&lp, &[1.0, 0.0]), None);
    assert_eq!(farkas_margin(&lp, &[-1.0, -1.0]), None);
    let feasible = lp_of(vec![1.0, 1.0]);
    let lp = Lp {
        data: &feasible,
        spec: &spec,
        boxed: false,
    };
    assert_eq!(farkas_margin(&lp, &[1.0, 1.0]), None);
}
