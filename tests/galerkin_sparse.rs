//! The sparse higher-order operator (`galerkin::sparse`) against the dense node stiffness of
//! `GalerkinSystem` built with the same layout, on random populations.
//!
//! The bound under test (module doc of `galerkin::sparse`): every mode coefficient of a pair
//! of distinct cracks is within `eps c_ij`, `c_ij = k a_i a_j / r²`, so node entry `(q, p)`
//! is within `eps c_ij σ_j(q) σ_i(p)`, `σ(q) = Σ_m |S⁻¹_qm|`; near pairs and each crack's own
//! block are the dense entries.

use crackdamp::galerkin::nodes::inverse_jump_matrix;
use crackdamp::galerkin::sparse::GalerkinSparse;
use crackdamp::galerkin::{
    GalerkinOptions, GalerkinSparseOptions, GalerkinSystem, ModeChoice, ModeLayout, Projection, choose_layout,
};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::material::{Material, Plane};
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::samples::standard_load;
use crackdamp::system::Coupling;
use rand::{Rng, SeedableRng};

fn mat() -> Material {
    Material::new(1.0, 0.25, Plane::Strain).unwrap()
}

/// `n` cracks in the unit square at interaction coefficient about `i` (mean semi-length
/// `0.4 i / √n`, the ratio measured for the generator's default sizes and gap).
fn population(n: usize, i: f64, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a: 0.4 * i / (n as f64).sqrt(),
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

/// The dense node stiffness of the model with `modes`, and its layout.
fn dense(set: &CrackSet, modes: ModeChoice) -> (faer::Mat<f64>, ModeLayout) {
    let o = GalerkinOptions {
        modes,
        projection: Projection::Galerkin,
    };
    let gs = GalerkinSystem::from_load_case(set, &mat(), &standard_load(), &o, Coupling::Full).unwrap();
    (gs.system.stiffness, gs.layout)
}

/// Per node: its crack, index within the crack and `σ(q) = Σ_m |S⁻¹_qm|`.
fn node_info(layout: &ModeLayout) -> (Vec<usize>, Vec<f64>) {
    let mut crack = Vec::new();
    let mut sigma = Vec::new();
    for j in 0..layout.n_cracks() {
        let m = layout.modes(j);
        let s = inverse_jump_matrix(m);
        for q in 0..m {
            crack.push(j);
            sigma.push((0..m).map(|l| s[q * m + l].abs()).sum());
        }
    }
    (crack, sigma)
}

fn c_ij(set: &CrackSet, i: usize, j: usize, k: f64) -> f64 {
    let (ci, cj) = (&set.cracks()[i], &set.cracks()[j]);
    k * ci.a * cj.a / ((ci.x - cj.x).powi(2) + (ci.y - cj.y).powi(2))
}

/// Every entry of the materialised operator within the stated bound of the dense one; the
/// near rows (own block and near pairs) equal to the dense entries bit for bit; returns the
/// largest error/bound ratio.
fn check_entries(set: &CrackSet, kd: &faer::Mat<f64>, op: &GalerkinSparse, eps: f64) -> f64 {
    let k = mat().k();
    let t = op.n();
    let (crack, sigma) = node_info(op.layout());
    let m = op.to_dense();
    let mut worst: f64 = 0.0;
    for r in 0..2 * t {
        let (rn, rh) = (r % t, r / t);
        for c in 0..2 * t {
            let cn = c % t;
            let err = (m[(r, c)] - kd[(r, c)]).abs();
            if crack[rn] == crack[cn] {
                // Own block: the exact arithmetic of the dense assembly; the far sum adds and
                // the operator subtracts the same interactions of a crack's own three
                // far-field points (O(k) terms), so to their round-off, 1e-14 k.
                assert!(err <= 1e-14 * k, "own block ({r}, {c}): {err}");
                continue;
            }
            let bound = eps * c_ij(set, crack[rn], crack[cn], k) * sigma[rn] * sigma[cn];
            assert!(
                err <= bound + 1e-15 * k,
                "({r}, {c}): error {err} > bound {bound}"
            );
            worst = worst.max(err / bound);
        }
        // The stored near row equals the dense entries exactly.
        if rh == 0 {
            assert_eq!(op.diag(rn).to_bits(), kd[(r, r)].to_bits());
            let (cols, blocks) = op.near_row(rn);
            for (&i, b) in cols.iter().zip(blocks) {
                let i = i as usize;
                let want = [kd[(rn, i)], kd[(rn, t + i)], kd[(t + rn, i)], kd[(t + rn, t + i)]];
                for s in 0..4 {
                    assert_eq!(b[s].to_bits(), want[s].to_bits(), "near row {rn} col {i} [{s}]");
                }
            }
        }
    }
    worst
}

/// Auto and fixed layouts at I = 0.2 and 0.5, two accuracies: every entry within the bound
/// (this also checks the calibrated coupling estimate of the truncation), near blocks
/// bit-equal to the dense ones.
#[test]
fn entries_within_bound_and_near_blocks_exact() {
    for (n, i, seed, modes) in [
        (60, 0.5, 1, ModeChoice::Auto { tol: 1e-6 }),
        (80, 0.2, 2, ModeChoice::Fixed(4)),
        (50, 0.6, 3, ModeChoice::Auto { tol: 1e-4 }),
    ] {
        let set = population(n, i, seed);
        let (kd, layout) = dense(&set, modes);
        for eps in [0.3, 0.02] {
            for near_coupling in [0.04, 1.0] {
                let opts = GalerkinSparseOptions {
                    eps,
                    near_coupling,
                    leaf_target: 4,
                };
                let op = GalerkinSparse::new(&set, &mat(), &layout, &opts).unwrap();
                let worst = check_entries(&set, &kd, &op, eps);
                println!(
                    "n {n} I {i} {modes:?} T {} eps {eps} nc {near_coupling}: near {} middle {} worst error/bound {worst:.3e}",
                    op.n(),
                    op.near_pairs(),
                    op.middle_pairs()
                );
            }
        }
    }
}

/// `K̃ x` against the dense `Ks x` for random `x` on larger sets (N = 300, FMM tree in use):
/// every component within the row sum of the per-entry bound.
#[test]
fn apply_matches_dense_within_bound() {
    let k = mat().k();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (n, i, seed, modes) in [
        (300, 0.4, 11, ModeChoice::Fixed(3)),
        (200, 0.3, 12, ModeChoice::Auto { tol: 1e-6 }),
    ] {
        let set = population(n, i, seed);
        let (kd, layout) = dense(&set, modes);
        let t = layout.total();
        let (crack, sigma) = node_info(&layout);
        for eps in [0.1, 0.01] {
            let op =
                GalerkinSparse::new(&set, &mat(), &layout, &GalerkinSparseOptions::with_eps(eps)).unwrap();
            let x: Vec<f64> = (0..2 * t).map(|_| rng.random_range(-1.0..1.0)).collect();
            let y = op.apply(&x);
            let yd = &kd * faer::ColRef::from_slice(&x);
            // Row bound Σ_p eps c_ij σ(q) σ(p) (|v_p| + |w_p|) over nodes of other cracks.
            let mut worst: f64 = 0.0;
            let mut worst_abs: f64 = 0.0;
            for r in 0..2 * t {
                let q = r % t;
                let bound: f64 = (0..t)
                    .filter(|&p| crack[p] != crack[q])
                    .map(|p| {
                        eps * c_ij(&set, crack[p], crack[q], k)
                            * sigma[q]
                            * sigma[p]
                            * (x[p].abs() + x[t + p].abs())
                    })
                    .sum();
                let err = (y[r] - yd[r]).abs();
                assert!(err <= bound + 1e-13 * k, "row {r}: {err} > {bound}");
                worst = worst.max(err / bound);
                worst_abs = worst_abs.max(err / k);
            }
            println!("n {n} T {t} eps {eps}: worst error/bound {worst:.3e}, worst error/k {worst_abs:.3e}");
        }
    }
}

/// The operator is symmetric to the bound (twice the per-entry bound: each side within it
/// of the symmetric dense matrix); exactly so except for the FMM part, checked against a
/// direct symmetric reading of the near rows.
#[test]
fn symmetric_to_the_bound() {
    let set = population(120, 0.4, 5);
    let layout = choose_layout(&set, &mat(), ModeChoice::Fixed(3), Coupling::Full).unwrap();
    let eps = 0.1;
    let op = GalerkinSparse::new(
        &set,
        &mat(),
        &layout,
        &GalerkinSparseOptions {
            eps,
            near_coupling: 0.04,
            leaf_target: 4,
        },
    )
    .unwrap();
    let k = mat().k();
    let t = op.n();
    let (crack, sigma) = node_info(&layout);
    let m = op.to_dense();
    for r in 0..2 * t {
        for c in 0..r {
            let (rn, cn) = (r % t, c % t);
            let asym = (m[(r, c)] - m[(c, r)]).abs();
            let bound = if crack[rn] == crack[cn] {
                1e-14 * k
            } else {
                2.0 * eps * c_ij(&set, crack[rn], crack[cn], k) * sigma[rn] * sigma[cn]
            };
            assert!(asym <= bound + 1e-15 * k, "({r}, {c}): {asym}");
        }
    }
    // Near rows: row i holds the transposed couplings of row j exactly.
    for j in 0..t {
        let (cols, blocks) = op.near_row(j);
        for (&i, b) in cols.iter().zip(blocks) {
            let (ci, bi) = op.near_row(i as usize);
            let at = ci
                .iter()
                .position(|&c| c as usize == j)
                .expect("the transposed coupling");
            let e = bi[at];
            assert_eq!([e[0], e[2], e[1], e[3]].map(f64::to_bits), b.map(f64::to_bits));
        }
    }
}

/// Rotating the whole set, scaling its lengths by 3.7 and the shear modulus by 2.5 gives the
/// same operator (times 2.5): node forces in crack frames, homogeneous of degree 0 in length.
/// Zones and near blocks depend on ratios only; the FMM error is not invariant, so the
/// comparison allows twice the bound of the apply test.
#[test]
fn rotation_and_scaling_invariance() {
    let set = population(150, 0.4, 21);
    let (th, s, g) = (0.7f64, 3.7, 2.5);
    let moved: Vec<Crack> = set
        .cracks()
        .iter()
        .map(|c| {
            let (x, y) = (c.x * th.cos() - c.y * th.sin(), c.x * th.sin() + c.y * th.cos());
            Crack::new(s * x + 1.3, s * y - 0.4, s * c.a, c.phi + th)
        })
        .collect();
    let moved = CrackSet::new(moved).unwrap();
    let m2 = Material::new(g, 0.25, Plane::Strain).unwrap();
    let layout = ModeLayout::new((0..150).map(|j| 1 + j % 4).collect());
    let eps = 0.05;
    let opts = GalerkinSparseOptions::with_eps(eps);
    let a = GalerkinSparse::new(&set, &mat(), &layout, &opts).unwrap();
    let b = GalerkinSparse::new(&moved, &m2, &layout, &opts).unwrap();
    assert_eq!(a.near_pairs(), b.near_pairs());
    assert_eq!(a.middle_pairs(), b.middle_pairs());
    let t = layout.total();
    let (crack, sigma) = node_info(&layout);
    let k = mat().k();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    let x: Vec<f64> = (0..2 * t).map(|_| rng.random_range(-1.0..1.0)).collect();
    let (ya, yb) = (a.apply(&x), b.apply(&x));
    for r in 0..2 * t {
        let q = r % t;
        let bound: f64 = (0..t)
            .filter(|&p| crack[p] != crack[q])
            .map(|p| {
                eps * c_ij(&set, crack[p], crack[q], k) * sigma[q] * sigma[p] * (x[p].abs() + x[t + p].abs())
            })
            .sum();
        let err = (yb[r] / g - ya[r]).abs();
        assert!(err <= 2.0 * bound + 1e-12 * k, "row {r}: {err} > 2 × {bound}");
    }
    // Near rows (own blocks and near pairs) to round-off.
    for j in 0..t {
        let (ca, ba) = a.near_row(j);
        let (cb, bb) = b.near_row(j);
        assert_eq!(ca, cb);
        for (u, v) in ba.iter().zip(bb) {
            for s in 0..4 {
                assert!((v[s] / g - u[s]).abs() <= 1e-12 * k, "near row {j}");
            }
        }
    }
}

/// Memory per crack stays flat as N grows at fixed density and modes (O(N) memory).
#[test]
fn memory_is_linear_in_n() {
    let mut per_crack = Vec::new();
    for n in [250, 1000, 4000] {
        let set = population(n, 0.35, 31);
        let layout = ModeLayout::uniform(n, 4);
        let op = GalerkinSparse::new(&set, &mat(), &layout, &GalerkinSparseOptions::default()).unwrap();
        per_crack.push(op.memory_bytes() as f64 / n as f64);
    }
    println!("bytes per crack: {per_crack:?}");
    // Boundary cracks have fewer neighbours, so small sets use a little less per crack;
    // growth by more than 1.5 from N = 1000 to 4000 (most cracks interior at both) would
    // be super-linear.
    assert!(per_crack[2] <= 1.5 * per_crack[1], "{per_crack:?}");
}

/// Bad options and a layout for another set are errors naming the field.
#[test]
fn errors_name_the_field() {
    let set = population(10, 0.3, 1);
    let layout = ModeLayout::uniform(10, 2);
    let name = |r: Result<GalerkinSparse, crackdamp::error::InputError>| match r {
        Err(crackdamp::error::InputError::Invalid { name, .. }) => name,
        other => panic!("expected an invalid-field error, got {:?}", other.map(|_| ())),
    };
    let bad = |o: GalerkinSparseOptions| name(GalerkinSparse::new(&set, &mat(), &layout, &o));
    assert_eq!(bad(GalerkinSparseOptions::with_eps(0.0)), "eps");
    assert_eq!(bad(GalerkinSparseOptions::with_eps(f64::NAN)), "eps");
    assert_eq!(
        bad(GalerkinSparseOptions {
            near_coupling: 0.0,
            ..Default::default()
        }),
        "near_coupling"
    );
    assert_eq!(
        bad(GalerkinSparseOptions {
            leaf_target: 0,
            ..Default::default()
        }),
        "leaf_target"
    );
    let wrong = ModeLayout::uniform(9, 2);
    assert_eq!(
        name(GalerkinSparse::new(
            &set,
            &mat(),
            &wrong,
            &GalerkinSparseOptions::default()
        )),
        "modes"
    );
}

/// Build time, apply time and memory at `GKFAR_N` cracks (default 1000), I ≈ 0.37, for the
/// automatic layouts at mode_tol 1e-6 and 1e-3 and eps in `GKFAR_EPS` (default 0.1,0.01)
/// (for docs/perf; run with
/// `cargo test --release --test galerkin_sparse measure -- --ignored --nocapture`).
#[test]
#[ignore]
fn measure() {
    use std::time::Instant;
    let n: usize = std::env::var("GKFAR_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let spec = PopulationSpec {
        n,
        mean_a: 0.149 / (n as f64).sqrt(),
        ..Default::default()
    };
    let set = generate(&spec, 20110101).unwrap().set;
    println!(
        "N {n}, I {:.3}",
        crackdamp::population::interaction_coefficient(&set)
    );
    for tol in [1e-6, 1e-3] {
        let t0 = Instant::now();
        let layout = choose_layout(&set, &mat(), ModeChoice::Auto { tol }, Coupling::Full).unwrap();
        let tl = t0.elapsed().as_secs_f64();
        let t = layout.total();
        let mmax = layout.all_modes().iter().max().unwrap();
        println!("mode_tol {tol}: T {t}, max M {mmax}, layout {tl:.2} s");
        let eps_list: Vec<f64> = std::env::var("GKFAR_EPS")
            .ok()
            .map(|s| s.split(',').filter_map(|e| e.parse().ok()).collect())
            .unwrap_or(vec![0.1, 0.01]);
        for &eps in &eps_list {
            let t0 = Instant::now();
            let op =
                GalerkinSparse::new(&set, &mat(), &layout, &GalerkinSparseOptions::with_eps(eps)).unwrap();
            let tb = t0.elapsed().as_secs_f64();
            let x: Vec<f64> = (0..2 * t)
                .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
                .collect();
            let t0 = Instant::now();
            let reps = 5;
            for _ in 0..reps {
                std::hint::black_box(op.apply(&x));
            }
            let ta = t0.elapsed().as_secs_f64() / reps as f64;
            let t0 = Instant::now();
            let mut y = vec![0.0; 2 * t];
            for _ in 0..reps {
                op.add_near(&x, &mut y);
            }
            let tn = t0.elapsed().as_secs_f64() / reps as f64;
            let near_entries: usize = (0..t).map(|j| op.near_row(j).0.len()).sum();
            println!(
                "  eps {eps}: build {tb:.2} s, apply {:.1} ms (add_near {:.1} ms), memory {:.1} MB ({:.0} B/crack), near pairs {}, middle pairs {}, near entries {near_entries}, FMM order {}",
                ta * 1e3,
                tn * 1e3,
                op.memory_bytes() as f64 / 1e6,
                op.memory_bytes() as f64 / n as f64,
                op.near_pairs(),
                op.middle_pairs(),
                op.order()
            );
        }
    }
}

/// The two constants of the zones, on pairs drawn independently of their calibration (other
/// seed, wider size ratio): every mode coefficient (m, n ≤ 10) within
/// `E_mn k a_i a_j / r²` (coupling estimate, `G` = `COUPLING_G`) above the quadrature's
/// round-off floor (1e-14 k: the projections are accurate to about 1e-16 of their scale),
/// and the Galerkin mode-1 coefficients within `C_G k a_i a_j (a_i² + a_j²) / r⁴` of Eq. (39)
/// for `r ≥ 2 (a_i + a_j)` (modes 1–2 of the three-point far field: the unit test of
/// `galerkin::sparse::blocks`). The calibration found ratios up to 0.5 of both constants.
#[test]
fn coupling_estimate_and_far_field_constant() {
    use crackdamp::galerkin::kernel::bernstein_rho;
    use crackdamp::galerkin::pair_block;
    use crackdamp::galerkin::sparse::zones::{COUPLING_G, GALERKIN_FAR_FIELD_C};
    use faer::c64;
    let inv_rho = |ci: &Crack, cj: &Crack| {
        let ei = c64::new(ci.phi.cos(), ci.phi.sin());
        let ej = c64::new(cj.phi.cos(), cj.phi.sin());
        let to_i = ei.conj() / ci.a;
        let zj = c64::new(cj.x - ci.x, cj.y - ci.y);
        1.0 / bernstein_rho((zj + ej * cj.a) * to_i, (zj - ej * cj.a) * to_i)
    };
    let fact = |n: usize| (1..=n).map(|v| v as f64).product::<f64>();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let mm = 10;
    let (mut worst_g, mut worst_c): (f64, f64) = (0.0, 0.0);
    let mut tested = 0;
    while tested < 1500 {
        let ai: f64 = rng.random_range(0.1..3.0);
        let aj: f64 = rng.random_range(0.1..3.0);
        let s: f64 = rng.random_range(1.05f64.ln()..200f64.ln()).exp();
        let th: f64 = rng.random_range(0.0..6.3);
        let r = s * (ai + aj);
        let ci = Crack::new(0.3, -0.2, ai, rng.random_range(0.0..3.2));
        let cj = Crack::new(
            0.3 + r * th.cos(),
            -0.2 + r * th.sin(),
            aj,
            rng.random_range(0.0..3.2),
        );
        if crackdamp::geometry::segment_distance(&ci, &cj) < 0.05 * (ai + aj) {
            continue;
        }
        tested += 1;
        let blk = pair_block(&ci, &cj, mm, mm, 1.0, Projection::Galerkin).unwrap();
        let (x, y) = (inv_rho(&ci, &cj), inv_rho(&cj, &ci));
        let cij = ai * aj / (r * r);
        for m in 1..=mm {
            for n in 1..=mm {
                let at = (m - 1) * mm + n - 1;
                let v = [blk.a[at], blk.b[at], blk.c[at], blk.d[at]]
                    .iter()
                    .fold(0.0f64, |u, w| u.max(w.abs()));
                let e = COUPLING_G * (m + n) as f64 * fact(m + n - 1) / (fact(m - 1) * fact(n - 1))
                    * x.powi(n as i32 - 1)
                    * y.powi(m as i32 - 1)
                    * cij;
                assert!(v <= e + 1e-14, "s {s}: ({m}, {n}) {v} > {e}");
                if v > 1e-14 {
                    worst_g = worst_g.max(v / e);
                }
            }
        }
        if s >= 2.0 {
            let f = crackdamp::influence::pair_far_field(&ci, &cj, 1.0);
            let d = [f.a - blk.a[0], f.b - blk.b[0], f.c - blk.c[0], f.d - blk.d[0]]
                .iter()
                .fold(0.0f64, |u, w| u.max(w.abs()));
            let bound = GALERKIN_FAR_FIELD_C * ai * aj * (ai * ai + aj * aj) / r.powi(4);
            assert!(d <= bound + 1e-15, "s {s}: Eq. (39) off by {d} > {bound}");
            worst_c = worst_c.max(d / bound);
        }
    }
    println!("largest |K_mn| / estimate {worst_g:.3}, largest Eq. (39) error / bound {worst_c:.3}");
}

/// Small sets: one crack (no pairs, the operator is its own node block), a collinear pair
/// with a gap of 0.05 a and a stacked pair at a (near, all 24 modes), and the same pairs
/// pulled apart to 30 a (middle zone; the truncation of the bound). The materialised
/// operator against the dense one: own blocks and near pairs to round-off of the far sum
/// (1e-14 k), middle pairs within the bound.
#[test]
fn single_crack_and_pairs() {
    use crackdamp::samples::{collinear_pair, stacked_pair};
    let one = CrackSet::new(vec![Crack::new(0.2, 0.1, 0.5, 0.4)]).unwrap();
    for (set, m, eps) in [
        (one, 5, 0.1),
        (collinear_pair(1.0, 2.05), 24, 0.1),
        (stacked_pair(1.0, 1.0), 24, 0.01),
        (collinear_pair(1.0, 30.0), 6, 0.1),
        (stacked_pair(1.0, 30.0), 6, 1e-3),
    ] {
        let (kd, layout) = dense(&set, ModeChoice::Fixed(m));
        let op = GalerkinSparse::new(&set, &mat(), &layout, &GalerkinSparseOptions::with_eps(eps)).unwrap();
        let worst = check_entries(&set, &kd, &op, eps);
        println!(
            "N {} M {m} eps {eps}: near {} middle {} worst error/bound {worst:.3e}",
            set.len(),
            op.near_pairs(),
            op.middle_pairs()
        );
    }
}

/// What the bound means for a result: the open-crack elastic solution (traction-free faces,
/// `K̃ Δ = −f` for the node loads `f` of a remote stress) by conjugate gradients on `K̃`,
/// against the dense Cholesky solution, N = 300 at I = 0.4. The mean jumps (mode-1
/// amplitudes) differ from the dense ones by far less than `eps` of each crack's isolated
/// response `2 a_j |S|/k` (asserted: the operator's error is at most `eps` of the
/// interaction terms, which are below the self term in a set that the dense solve can
/// factor); the measured values are printed for docs/perf.
#[test]
fn open_crack_solution_error() {
    use crackdamp::loading::Stress;
    use faer::linalg::solvers::Solve;
    let set = population(300, 0.4, 41);
    let o = GalerkinOptions {
        modes: ModeChoice::Auto { tol: 1e-4 },
        projection: Projection::Galerkin,
    };
    let gs = GalerkinSystem::from_load_case(&set, &mat(), &standard_load(), &o, Coupling::Full).unwrap();
    let s = Stress::new(1.0, 0.3, 0.8);
    let f: Vec<f64> = gs.stress_forces(&set, &s).iter().map(|v| -v).collect();
    let t = gs.n_nodes();
    let ch = gs.system.stiffness.llt(faer::Side::Lower).unwrap();
    let mut xd = faer::Mat::<f64>::from_fn(2 * t, 1, |i, _| f[i]);
    ch.solve_in_place(xd.as_mut());
    let xd: Vec<f64> = (0..2 * t).map(|i| xd[(i, 0)]).collect();
    let (vd, wd) = gs.mean_jumps(&xd);
    let k = mat().k();
    for eps in [0.3, 0.1, 0.01] {
        let op =
            GalerkinSparse::new(&set, &mat(), &gs.layout, &GalerkinSparseOptions::with_eps(eps)).unwrap();
        // Conjugate gradients to a relative residual of 1e-13.
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut x = vec![0.0; 2 * t];
        let mut r = f.clone();
        let mut p = r.clone();
        let mut rr = dot(&r, &r);
        let stop = 1e-26 * rr;
        let mut iters = 0;
        while rr > stop && iters < 4 * t {
            let ap = op.apply(&p);
            let alpha = rr / dot(&p, &ap);
            for i in 0..2 * t {
                x[i] += alpha * p[i];
                r[i] -= alpha * ap[i];
            }
            let rn = dot(&r, &r);
            for i in 0..2 * t {
                p[i] = r[i] + (rn / rr) * p[i];
            }
            rr = rn;
            iters += 1;
        }
        let (v, w) = gs.mean_jumps(&x);
        let smax = 1.0;
        let worst = (0..set.len())
            .map(|j| {
                let u = 2.0 * set.cracks()[j].a * smax / k;
                ((v[j] - vd[j]).abs()).max((w[j] - wd[j]).abs()) / u
            })
            .fold(0.0f64, f64::max);
        println!(
            "T {t} eps {eps}: CG {iters} iterations, largest mean-jump error {worst:.3e} of the isolated response"
        );
        assert!(worst < eps, "eps {eps}: {worst}");
    }
}
