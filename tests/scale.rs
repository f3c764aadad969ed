//! Large-N path: the sparse operator and the large-N method against the dense
//! model and the exact event-driven solver, on populations small enough for the dense
//! reference (N = 120–200). Loading of Section 5.1: S0 = {−1, 0, −1}, S1 = {0, 1, 0},
//! p0 = 1, f = 0.6, λ = 5 (all cracks active, unique steady state).

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::large_n::{
    LargeOptions, LargeProblem, Method, SparseOptions, SparseStiffness, choose_method, dense_bytes,
    run_large, run_large_problem,
};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};

const F: f64 = 0.6;
const LAMBDA: f64 = 5.0;

fn s0() -> Stress {
    Stress::new(-1.0, 0.0, -1.0)
}
fn s1() -> Stress {
    Stress::new(0.0, 1.0, 0.0)
}
/// This file's load case (F, S0, S1, p0 = 1).
fn case() -> LoadCase {
    LoadCase::new(F, s0(), s1())
}

/// N cracks in the unit square, uniform sizes, ā = 0.1/√N (I ≈ 0.3).
fn population(n: usize, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a: 0.1 / (n as f64).sqrt(),
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

/// The dense system of `set` under this file's load case with `coupling`.
fn system(set: &CrackSet, mat: &Material, coupling: Coupling) -> FrictionSystem {
    FrictionSystem::from_load_case(set, mat, &case(), coupling).unwrap()
}

/// The coupled dense system of `set` under this file's load case (F, S0, S1, p0 = 1).
fn coupled(set: &CrackSet, mat: &Material) -> FrictionSystem {
    system(set, mat, Coupling::Full)
}

fn exact_w(sys: &FrictionSystem) -> f64 {
    let r = run_cycles(
        sys,
        &LoadProgram::proportional(sys, LAMBDA),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert!(r.converged, "{:?}", r.failure);
    r.w.unwrap()
}

/// The dense system whose stiffness is the sparse operator (materialised, symmetrised;
/// its asymmetry is within the operator's bound, far below the 1e-9 check).
fn sparse_system(set: &CrackSet, mat: &Material, eps: f64) -> FrictionSystem {
    let op = SparseStiffness::new(set, mat, &SparseOptions { eps, leaf_target: 2 }).unwrap();
    assert!(op.levels() >= 2, "the FMM tree must be exercised");
    let m = op.to_dense();
    let ms = (&m + m.transpose()) * 0.5;
    let dense = coupled(set, mat);
    FrictionSystem::new(ms, dense.friction, dense.mean_load, dense.amplitude).unwrap()
}

/// The W error of the sparse model (exact solver on the materialised operator) against
/// the dense model falls as `eps` is tightened, and is far inside 1e-3 at the default.
/// Measured (N = 150, seed 3): relative errors 2.4e-5, 1.1e-5, 3.3e-7, 5.4e-8 at
/// eps = 0.5, 0.2, 0.05, 0.01; the dense W is 0.09155.
#[test]
fn sparse_w_error_vanishes_as_eps_tightens() {
    let set = population(150, 3);
    let mat = Material::default();
    let dense = coupled(&set, &mat);
    let w_dense = exact_w(&dense);
    let errs: Vec<f64> = [0.5, 0.2, 0.05, 0.01]
        .iter()
        .map(|&eps| (exact_w(&sparse_system(&set, &mat, eps)) / w_dense - 1.0).abs())
        .collect();
    eprintln!("W_dense = {w_dense}, relative W errors {errs:?}");
    // Coarsest is a real approximation (not exact by accident), finest is 100× better.
    assert!(errs[0] > 1e-7, "{errs:?}");
    assert!(errs[3] < 0.01 * errs[0], "{errs:?}");
    for w in errs.windows(2) {
        // Monotone up to a small non-monotone wiggle of the error's sign pattern.
        assert!(w[1] < 1.5 * w[0], "{errs:?}");
    }
    // Default eps: far inside the acceptance figure of 1e-3.
    let w_def = exact_w(&sparse_system(&set, &mat, crackdamp::large_n::DEFAULT_EPS));
    assert!((w_def / w_dense - 1.0).abs() < 1e-4);
}

/// The large-N method on the dense matrix (no operator error) converges to the exact
/// solver's W as the steps are refined; an uncoupled population is exact at any step
/// (the single-node step is exact), so all error comes from the environment of a node
/// not being linear inside a step. Measured (N = 120, seed 5): relative errors 5.4e-4,
/// 5.9e-5, 3.1e-5, 4.9e-6 at 4, 8, 16, 64 steps per half cycle.
#[test]
fn large_n_converges_to_exact_solver_with_steps() {
    let set = population(120, 5);
    let mat = Material::default();
    let sys = coupled(&set, &mat);
    let w_exact = exact_w(&sys);
    let prob = LargeProblem::from_system(&sys).unwrap();
    let mut errs = Vec::new();
    for steps in [4, 8, 16, 64] {
        let opts = LargeOptions {
            steps,
            far_every: 1,
            tol: 1e-11,
            far_tol: 1e-10,
            ss_tol: 1e-9,
            ..Default::default()
        };
        let r = run_large_problem(&prob, LAMBDA, None, &opts);
        assert!(r.cycle.converged, "{:?}", r.cycle.failure);
        errs.push((r.cycle.w.unwrap() / w_exact - 1.0).abs());
    }
    eprintln!("W_exact = {w_exact}, relative errors at 4, 8, 16, 64 steps: {errs:?}");
    assert!(errs[3] < 1e-4 && errs[2] < 1e-3, "{errs:?}");
    assert!(errs[3] < 0.25 * errs[0], "{errs:?}");

    // Uncoupled: exact (Eq. 44 sum) at 2 and 8 steps per half cycle.
    let unc = crackdamp::uncoupled::dissipation(&set, &mat, &case(), LAMBDA).unwrap();
    let sys0 = system(&set, &mat, Coupling::None);
    let prob0 = LargeProblem::from_system(&sys0).unwrap();
    for steps in [2, 8] {
        let opts = LargeOptions {
            steps,
            ..Default::default()
        };
        let r = run_large_problem(&prob0, LAMBDA, None, &opts);
        let w = r.cycle.w.unwrap();
        assert!(
            (w / unc.w_total - 1.0).abs() < 1e-12,
            "{steps} steps: {w} vs {}",
            unc.w_total
        );
        assert!((r.cycle.beta - 1.0).abs() < 1e-15);
    }
}

/// End to end: `run_large` (sparse operator, FMM, Morton renumbering, default options)
/// against the dense exact solver; the result has the exact solver's shape, and its
/// outputs are in input order (reversing the input order permutes the state only).
/// Measured (N = 200, seed 7): relative W error 7.2e-5.
#[test]
fn run_large_matches_dense_exact_end_to_end() {
    let set = population(200, 7);
    let mat = Material::default();
    let sys = coupled(&set, &mat);
    let exact = run_cycles(
        &sys,
        &LoadProgram::proportional(&sys, LAMBDA),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    let opts = LargeOptions::default();
    let r = run_large(&set, &mat, &case(), LAMBDA, &opts);
    assert!(r.cycle.converged, "{:?}", r.cycle.failure);
    let (we, wl) = (exact.w.unwrap(), r.cycle.w.unwrap());
    eprintln!("N=200: exact {we}, large-N {wl}, rel {:e}", wl / we - 1.0);
    assert!((wl / we - 1.0).abs() < 1e-3);
    assert!((r.cycle.beta - exact.beta).abs() < 1e-12);
    assert_eq!(r.cycle.w_per_cycle.len(), r.cycle.cycles);
    assert_eq!(r.cycle.state_at_g1.len(), 2 * set.len());
    // State at g = 1 close to the exact one (to the discretisation error).
    let dx = exact
        .state_at_g1
        .iter()
        .zip(&r.cycle.state_at_g1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let xs = exact.state_at_g1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(dx < 1e-2 * xs, "state error {dx} vs scale {xs}");

    let rev: Vec<Crack> = set.cracks().iter().rev().copied().collect();
    let rset = CrackSet::new(rev).unwrap();
    let rr = run_large(&rset, &mat, &case(), LAMBDA, &opts);
    assert!((rr.cycle.w.unwrap() / wl - 1.0).abs() < 1e-9);
    let n = set.len();
    for j in 0..n {
        let i = n - 1 - j;
        assert!((rr.cycle.state_at_g1[j] - r.cycle.state_at_g1[i]).abs() <= 1e-6 * xs);
        assert!((rr.cycle.state_at_g1[n + j] - r.cycle.state_at_g1[n + i]).abs() <= 1e-6 * xs);
    }
}

/// Initial slips are honoured in input order: an admissible v0 gives the same start as
/// the exact solver (no ramp), an inadmissible one triggers the ramp, as in PROTOCOL.
#[test]
fn initial_slips_follow_the_protocol() {
    let set = population(60, 11);
    let mat = Material::default();
    let prob = LargeProblem::new(
        &set,
        &mat,
        &case(),
        &SparseOptions {
            eps: 0.1,
            leaf_target: 8,
        },
    )
    .unwrap();
    let opts = LargeOptions::default();
    let r = run_large_problem(&prob, LAMBDA, Some(&vec![0.0; 60]), &opts);
    assert!(!r.cycle.initial_ramp_used);
    let mut big = vec![0.0; 60];
    big[17] = 1.0; // far outside the friction cone at the mean load
    let r2 = run_large_problem(&prob, LAMBDA, Some(&big), &opts);
    assert!(r2.cycle.initial_ramp_used);
    // λ = 5 erases the memory: the same steady W.
    assert!((r2.cycle.w.unwrap() / r.cycle.w.unwrap() - 1.0).abs() < 1e-6);
    // Bad inputs are statuses, not panics.
    let bad = run_large_problem(&prob, f64::NAN, None, &opts);
    assert!(!bad.cycle.converged && bad.cycle.failure.is_some());
    let bad = run_large_problem(&prob, LAMBDA, Some(&[0.0; 3]), &opts);
    assert!(bad.cycle.failure.is_some());
    let bad_opts = LargeOptions {
        steps: 1,
        ..Default::default()
    };
    assert!(bad_opts.validate().is_err());
    assert!(
        LargeProblem::new(
            &set,
            &mat,
            &LoadCase::new(-1.0, s0(), s1()),
            &SparseOptions {
                eps: 0.1,
                leaf_target: 8
            }
        )
        .is_err()
    );
}

/// The automatic choice: dense exact for small N with memory to spare, large-N above
/// the size limit or when the dense matrices would not fit.
#[test]
fn method_choice_rule() {
    let gb = 1u64 << 30;
    assert_eq!(choose_method(100, 8 * gb).method, Method::DenseExact);
    assert_eq!(choose_method(5000, 64 * gb).method, Method::LargeN);
    // N = 400 needs ~ 31 MB dense: refused with only 40 MB available.
    assert!(dense_bytes(400) > 20 << 20);
    assert_eq!(choose_method(400, 40 << 20).method, Method::LargeN);
    assert!(choose_method(400, 40 << 20).reason.contains("available"));
}

/// The operator's `apply` equals the materialised dense matrix times a vector, and
/// `add_near + far_lagged` splits it exactly (the Gauss–Seidel bookkeeping relies on it).
#[test]
fn operator_split_is_consistent() {
    let set = population(300, 2);
    let mat = Material::default();
    let op = SparseStiffness::new(&set, &mat, &SparseOptions::default()).unwrap();
    let n = set.len();
    let x: Vec<f64> = (0..2 * n).map(|i| ((i * 37 % 101) as f64 / 50.0) - 1.0).collect();
    let y = op.apply(&x);
    let mut z = op.far_lagged(&x);
    op.add_near(&x, &mut z);
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in y.iter().zip(&z) {
        assert!((a - b).abs() <= 1e-13 * scale);
    }
    // Against the dense Ks: within the row bound Σ_i eps c_ij (|v_i| + |w_i|).
    let ks = crackdamp::influence::symmetric_part(&crackdamp::influence::stiffness_raw(&set, &mat));
    let yd = &ks * crackdamp::dense::col(&x.clone());
    let cr = set.cracks();
    let k = mat.k();
    for j in 0..n {
        let mut bound = 1e-13 * scale;
        for i in 0..n {
            if i != j {
                let r2 = (cr[i].x - cr[j].x).powi(2) + (cr[i].y - cr[j].y).powi(2);
                bound += op.eps() * k * cr[i].a * cr[j].a / r2 * (x[i].abs() + x[n + i].abs());
            }
        }
        assert!((y[j] - yd[j]).abs() <= bound, "row {j}");
        assert!((y[n + j] - yd[n + j]).abs() <= bound, "row {}", n + j);
    }
}

/// The scale sums of Eq. (44): equal to `uncoupled::dissipation` (per-crack vectors,
/// crack order) to round-off, identical bits for 1 and 2 threads, identical bits between
/// the slice, the stream and the CSV stream, and bad CSV lines named.
#[test]
fn uncoupled_sums_at_scale_agree() {
    use crackdamp::uncoupled::{
        SUM_CHUNK, csv_stream, dissipation, dissipation_streaming, dissipation_sum, random_sizes_angles,
        sin_cos_fast,
    };
    let mat = Material::default();
    let set = population(3000, 4);
    let reference = dissipation(&set, &mat, &case(), LAMBDA).unwrap();
    let pairs: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.a, c.phi)).collect();
    let s = dissipation_sum(&pairs, &mat, &case(), LAMBDA).unwrap();
    // Per-crack values differ by the few-ulp sin_cos_fast difference only.
    assert!((s.w_total / reference.w_total - 1.0).abs() < 1e-13);
    assert!((s.w_star / reference.w_star - 1.0).abs() < 1e-12);
    assert_eq!(s.n, 3000);
    assert_eq!(
        s.slipping as usize,
        reference.per_crack.iter().filter(|w| **w > 0.0).count()
    );

    // More than one batch and a partial chunk; thread-count independence.
    let big = random_sizes_angles(64 * SUM_CHUNK + 12_345, 1e-3, 0.5, 9).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let s1t = one.install(|| dissipation_sum(&big, &mat, &case(), LAMBDA).unwrap());
    let s2t = dissipation_sum(&big, &mat, &case(), LAMBDA).unwrap();
    assert_eq!(s1t.w_total.to_bits(), s2t.w_total.to_bits());
    let st = dissipation_streaming(big.iter().map(|&p| Ok(p)), &mat, &case(), LAMBDA).unwrap();
    assert_eq!(st.w_total.to_bits(), s2t.w_total.to_bits());
    assert_eq!(st.n, big.len() as u64);
    let again = random_sizes_angles(64 * SUM_CHUNK + 12_345, 1e-3, 0.5, 9).unwrap();
    assert_eq!(again, big);
    // The law: mean of a uniform on [ā/2, 3ā/2] is ā (σ/√n ≈ 3e-4 relative), φ in [0, π).
    let mean = big.iter().map(|p| p.0).sum::<f64>() / big.len() as f64;
    assert!((mean / 1e-3 - 1.0).abs() < 2e-3);
    assert!(
        big.iter()
            .all(|p| (5e-4..1.5e-3).contains(&p.0) && (0.0..std::f64::consts::PI).contains(&p.1))
    );

    // CSV stream of the population file.
    let dir = std::env::temp_dir().join(format!("crackdamp-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pop.csv");
    set.write_csv(&path, &["test population".into()]).unwrap();
    let sc = dissipation_streaming(csv_stream(&path).unwrap(), &mat, &case(), LAMBDA).unwrap();
    assert_eq!(sc.w_total.to_bits(), s.w_total.to_bits());
    std::fs::write(&path, "# c\nphi,a\n0.3,0.1\n\n0.2,-1\n").unwrap();
    let e = dissipation_streaming(csv_stream(&path).unwrap(), &mat, &case(), LAMBDA)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 5") && e.contains("`a`"), "{e}");
    std::fs::write(&path, "x,y\n1,2\n").unwrap();
    assert!(csv_stream(&path).is_err());
    std::fs::remove_dir_all(&dir).ok();

    // Bad input: statuses of Result, never panics.
    assert!(dissipation_sum(&[], &mat, &case(), LAMBDA).is_err());
    assert!(dissipation_sum(&[(f64::NAN, 0.0)], &mat, &case(), LAMBDA).is_err());
    assert!(dissipation_sum(&pairs, &mat, &LoadCase::new(-1.0, s0(), s1()), LAMBDA).is_err());

    // sin_cos_fast within 2 ulp (absolute, |sin|, |cos| ≤ 1) of the library, and the
    // fallback for huge arguments.
    for i in 0..200_000u64 {
        let x = (i as f64 * 0.618_033_988_749_895) % 60.0 - 30.0;
        let (a, b) = x.sin_cos();
        let (c, d) = sin_cos_fast(x);
        assert!(
            (a - c).abs() <= 2.0 * f64::EPSILON && (b - d).abs() <= 2.0 * f64::EPSILON,
            "{x}"
        );
    }
    assert_eq!(sin_cos_fast(1e7), 1e7f64.sin_cos());
}

/// λ2 (complete-contact shakedown LP): the dense LP reduces to Melan crack by crack for
/// an uncoupled system; with coupling the sparse-operator LP (far field as a primal and
/// dual fixed point) converges to the dense LP's value and its certified lower bound is
/// admissible. Measured (N = 120, seed 5): dense λ2 = 0.606215 (uncoupled 0.6), sparse
/// 0.606218 (relative error 3.7e-6 at the default eps), 20 LPs.
#[test]
fn lambda2_sparse_matches_dense_lp() {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_dense, lambda2_sparse};
    let set = population(120, 5);
    let mat = Material::default();
    let unc = crackdamp::uncoupled::dissipation(&set, &mat, &case(), LAMBDA).unwrap();
    let sys0 = system(&set, &mat, Coupling::None);
    let r0 = lambda2_dense(&sys0).unwrap();
    assert_eq!(r0.status, Lambda2Status::Converged);
    let lu = unc.lambda_uncoupled.unwrap();
    assert!(
        (r0.lambda2.unwrap() / lu - 1.0).abs() < 1e-8,
        "{:?} vs {lu}",
        r0.lambda2
    );

    let sys = coupled(&set, &mat);
    let rd = lambda2_dense(&sys).unwrap();
    let ld = rd.lambda2.unwrap();
    // The optimal v is admissible at λ2 (direct evaluation), and coupling matters.
    assert!((rd.lambda_certified.unwrap() / ld - 1.0).abs() < 1e-8);
    assert!(
        (ld / lu - 1.0).abs() > 1e-4,
        "coupling should change λ2: {ld} vs {lu}"
    );
    assert!(!rd.critical.is_empty());

    let rs = lambda2_sparse(&set, &mat, F, &s0(), &s1(), 1.0, &Lambda2Options::default()).unwrap();
    eprintln!(
        "λ2 dense {ld}, sparse {:?} ({:?}, {} iterations), certified {:?}",
        rs.lambda2,
        rs.status,
        rs.lambda_history.len(),
        rs.lambda_certified
    );
    assert_eq!(rs.status, Lambda2Status::Converged);
    let ls = rs.lambda2.unwrap();
    assert!((ls / ld - 1.0).abs() < 1e-4, "{ls} vs {ld}");
    let lc = rs.lambda_certified.unwrap();
    assert!(lc <= ls * (1.0 + 1e-8) && lc >= ls * (1.0 - 1e-6), "{lc} vs {ls}");

    // No amplitude: unbounded; bad options: errors.
    let r = lambda2_sparse(
        &set,
        &mat,
        F,
        &s0(),
        &Stress::default(),
        1.0,
        &Lambda2Options::default(),
    )
    .unwrap();
    assert_eq!(r.status, Lambda2Status::Unbounded);
    assert!(r.lambda2.is_none());
    let bad = Lambda2Options {
        bind_tol: 0.0,
        ..Default::default()
    };
    assert!(lambda2_sparse(&set, &mat, F, &s0(), &s1(), 1.0, &bad).is_err());
}

/// The N = 150 population of the sparse-λ2 accuracy tests, the default material, and the
/// vertex-exact dense λ2 of its coupled system (`shakedown::lambda2_bound`, simplex).
fn lambda2_fixture() -> (CrackSet, Material, f64) {
    use crackdamp::shakedown::{LpMethod, lambda2_bound};
    let set = population(150, 3);
    let mat = Material::default();
    let dense = lambda2_bound(&coupled(&set, &mat), LpMethod::Simplex)
        .lambda2
        .unwrap();
    (set, mat, dense)
}

/// λ2 of the sparse model against the vertex-exact dense simplex
/// (`shakedown::lambda2_bound`, the dense model): the error falls as eps tightens and is
/// far inside the per-coefficient bound eps·c_ij (a coupling-weighted sum of coefficient
/// errors, i.e. a small fraction of λ2 − λ_uncoupled). The certified lower bound is
/// admissible for the sparse model, so it may exceed the dense λ2 by the model error but
/// not more.
#[test]
fn lambda2_sparse_converges_to_dense_simplex_as_eps_tightens() {
    use crackdamp::shakedown::large_n::{Lambda2Options, lambda2_sparse};
    let (set, mat, dense) = lambda2_fixture();
    let mut errs = Vec::new();
    for eps in [0.3, 0.1, 0.01] {
        let opts = Lambda2Options {
            eps,
            ..Default::default()
        };
        let r = lambda2_sparse(&set, &mat, F, &s0(), &s1(), 1.0, &opts).unwrap();
        let (l, lc) = (r.lambda2.unwrap(), r.lambda_certified.unwrap());
        let err = (l / dense - 1.0).abs();
        eprintln!("eps {eps}: λ2 {l} (certified ≥ {lc}) vs dense {dense}: {err:.2e}");
        assert!(lc <= l * (1.0 + 1e-9));
        assert!((lc / dense - 1.0).abs() < 1e-4, "{lc} vs {dense}");
        errs.push(err);
    }
    assert!(errs[0] < 1e-4, "{errs:?}");
    assert!(errs[2] < errs[0] && errs[2] < 1e-6, "{errs:?}");
}

/// `crackdamp shakedown --method large-n`: the JSON of the dense command with λ1 not
/// computed, λ2 within 1e-4 of the dense model's, the uncoupled bound identical; options
/// that cannot apply are input errors (exit 2).
#[test]
fn shakedown_command_large_n() {
    let dir = std::env::temp_dir().join(format!("crackdamp-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("c120.csv");
    population(120, 5).write_csv(&csv, &[]).unwrap();
    let exe = env!("CARGO_BIN_EXE_crackdamp");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "shakedown",
            csv.to_str().unwrap(),
            "--friction",
            "0.6",
            "--s0=-1,0,-1",
            "--s1=0,1,0",
        ];
        args.extend_from_slice(extra);
        std::process::Command::new(exe).args(&args).output().unwrap()
    };
    let json = |o: &std::process::Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let d = json(&run(&["--json"]));
    let l = json(&run(&["--method", "large-n", "--json"]));
    assert_eq!(l["method"], "large-n");
    // λ1 of the sparse model (certified bracket), within its model error of the dense one.
    assert_eq!(l["lambda1_status"], d["lambda1_status"]);
    let (a1, b1) = (l["lambda1"].as_f64().unwrap(), d["lambda1"].as_f64().unwrap());
    assert!((a1 / b1 - 1.0).abs() < 2e-4, "{a1} vs {b1}");
    assert_eq!(l["status"], d["status"]);
    assert_eq!(l["lambda_uncoupled"], d["lambda_uncoupled"]);
    assert_eq!(l["lambda_uncoupled_node"], d["lambda_uncoupled_node"]);
    let (a, b) = (l["lambda2"].as_f64().unwrap(), d["lambda2"].as_f64().unwrap());
    assert!((a / b - 1.0).abs() < 1e-4, "{a} vs {b}");
    let (lo, up) = (
        l["lambda2_certified_lower"].as_f64().unwrap(),
        l["lambda2_certified_upper"].as_f64().unwrap(),
    );
    // The default --gap 1e-4 stops at a bracket at least that narrow; lambda2 lies in it.
    assert!(lo <= a && a <= up && up - lo <= 1e-4 * up, "[{lo}, {up}] ∌ {a}");
    assert!((l["lambda2_gap"].as_f64().unwrap() - (up - lo) / up).abs() < 1e-15);
    assert_eq!(l["safe_slip_at_lambda2"].as_array().unwrap().len(), 120);
    let tight = json(&run(&["--method", "large-n", "--gap", "0", "--json"]));
    assert_eq!(tight["lambda2_status"], d["lambda2_status"]);
    for bad in [
        vec!["--method", "large-n", "--verify", "2"],
        vec!["--eps", "0.1"],
        vec!["--gap", "1e-3"],
        vec!["--method", "large-n", "--gap", "1"],
        vec!["--method", "large-n", "--gap", "nan"],
        vec!["--method", "large-n", "--eps", "7"],
        vec!["--method", "large-n", "--coupling", "none"],
    ] {
        let o = run(&bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("error"), "{bad:?}");
    }
}

/// The certified bracket of the sparse λ2: a slip admissible at the lower end (repaired
/// and pulled onto an admissible segment, evaluated directly) and a weak-duality upper end
/// (the LP multipliers made exactly stationary with direct sums). With eps = 0.01 the
/// sparse model is within 2.7e-8 of the dense one (measured, previous test), so the bracket
/// must contain the vertex-exact dense λ2 up to 1e-7. Stopping on `gap` gives a bracket at
/// least that narrow and reports its lower end; run to convergence the bracket closes to
/// the LP's own accuracy (measured 5.7e-9 at N = 1000).
#[test]
fn lambda2_sparse_bracket_contains_the_dense_lp_value() {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_sparse};
    let (set, mat, dense) = lambda2_fixture();
    // The dual certificate uses Kᵀ = K: the model's direct evaluation is symmetric to
    // round-off (x·Ky = y·Kx; near blocks symmetrised, Eq. 39 pairs symmetric bit for bit).
    let op = SparseStiffness::new(&set, &mat, &SparseOptions::default()).unwrap();
    let m = 2 * set.len();
    let x: Vec<f64> = (0..m).map(|i| ((i * 7919 % 113) as f64 / 113.0) - 0.5).collect();
    let y: Vec<f64> = (0..m).map(|i| ((i * 104729 % 97) as f64 / 97.0) - 0.5).collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let (kx, ky) = (op.apply_direct(&x), op.apply_direct(&y));
    let scale = op.k() * (dot(&x, &x) * dot(&y, &y)).sqrt();
    assert!((dot(&x, &ky) - dot(&y, &kx)).abs() < 1e-12 * scale);
    for gap in [1e-3, 1e-5, 0.0] {
        let opts = Lambda2Options {
            eps: 0.01,
            gap,
            ..Default::default()
        };
        let r = lambda2_sparse(&set, &mat, F, &s0(), &s1(), 1.0, &opts).unwrap();
        let (lo, up) = (r.lambda_certified.unwrap(), r.lambda_upper.unwrap());
        eprintln!(
            "gap {gap}: {:?} after {} LPs, [{lo}, {up}] ({:.1e}), dense {dense}",
            r.status,
            r.lambda_history.len(),
            (up - lo) / up
        );
        assert!(
            lo <= dense * (1.0 + 1e-7) && up >= dense * (1.0 - 1e-7),
            "[{lo}, {up}] vs {dense}"
        );
        assert!(r.dual_residual.unwrap() <= 1e-12);
        assert_eq!(r.bracket_history.len(), r.lambda_history.len());
        if gap > 0.0 {
            assert_eq!(r.status, Lambda2Status::Bracketed);
            assert!(up - lo <= gap * up);
            assert_eq!(r.lambda2, Some(lo));
        } else {
            assert_eq!(r.status, Lambda2Status::Converged);
            let l2 = r.lambda2.unwrap();
            assert!(lo <= l2 * (1.0 + 1e-12) && up >= l2 * (1.0 - 1e-9));
            assert!((up - lo) / up < 1e-5, "[{lo}, {up}]");
        }
    }
    let bad = Lambda2Options {
        gap: 1.0,
        ..Default::default()
    };
    assert!(lambda2_sparse(&set, &mat, F, &s0(), &s1(), 1.0, &bad).is_err());
}

/// A λ2 iteration stopped by `max_iter` says so (`MaxIterations`), so the commands exit 3
/// instead of printing a number; its certified lower bound stays admissible.
#[test]
fn lambda2_sparse_reports_unconverged_iteration() {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_sparse};
    let set = population(120, 5);
    let opts = Lambda2Options {
        max_iter: 1,
        ..Default::default()
    };
    let r = lambda2_sparse(&set, &Material::default(), F, &s0(), &s1(), 1.0, &opts).unwrap();
    assert_eq!(r.status, Lambda2Status::MaxIterations);
    assert_eq!(r.lambda_history.len(), 1);
}

/// Separation: under a hydrostatic amplitude (Q1 = 0 on every crack alone) λ2 is reached
/// with a crack at P = 0. The sparse λ2 names such a crack, the dense bounds call the same
/// λ2 separation-limited, and the values agree (to the sparse model's error).
#[test]
fn lambda2_sparse_names_the_separating_crack() {
    use crackdamp::shakedown::large_n::{Lambda2Options, Lambda2Status, lambda2_sparse};
    use crackdamp::shakedown::{LpMethod, ShakedownStatus, lambda2_bound};
    let set = population(60, 2);
    let mat = Material::default();
    let (s0, s1) = (Stress::new(-1.0, 0.0, -1.0), Stress::new(1.0, 0.0, 1.0));
    let sys = FrictionSystem::from_load_case(
        &set,
        &mat,
        &crackdamp::loading::LoadCase::new(F, s0, s1),
        Coupling::Full,
    )
    .unwrap();
    let dense = lambda2_bound(&sys, LpMethod::Simplex);
    assert_eq!(dense.status, ShakedownStatus::SeparationLimited);
    let r = lambda2_sparse(&set, &mat, F, &s0, &s1, 1.0, &Lambda2Options::default()).unwrap();
    assert_eq!(r.status, Lambda2Status::Converged);
    assert!(r.separation_node.is_some());
    let (a, b) = (r.lambda2.unwrap(), dense.lambda2.unwrap());
    assert!((a / b - 1.0).abs() < 1e-4, "{a} vs {b}");
}
