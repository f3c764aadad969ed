//! The protocol driver (`solver::cycle::run_protocol`) as a user sees it: β counts the
//! nodes active in the steady cycle whatever the tolerance, the per-crack margins are
//! reported, results do not depend on the units, unrepresentable scales and options that
//! do not apply are input errors, `--lambda` scales a `--path` about its centre, and
//! a huge friction coefficient means "always stick".

use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::large_n::{LargeOptions, LargeProblem, SparseOptions, run_large_program};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::population::{PopulationSpec, generate};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{
    CycleOptions, CycleResult, LoadProgram, Method, RunStatus, StressPath, run_cycles,
};
use crackdamp::system::{Coupling, FrictionSystem};
use std::process::Command;

fn population(n: usize, mean_a: f64, seed: u64) -> CrackSet {
    let spec = PopulationSpec {
        n,
        mean_a,
        ..Default::default()
    };
    generate(&spec, seed).unwrap().set
}

/// The case of the β defect: N = 20, ā = 0.05, seed 6, f = 0.4, a non-proportional-looking
/// proportional load at λ = 0.4. Two cracks slip in the steady cycle; two more are still
/// creeping (slip per cycle ~1e-11 Fs/k at tol = 1e-9) and must not count.
fn beta_case() -> (FrictionSystem, LoadProgram) {
    let set = population(20, 0.05, 6);
    let case = LoadCase::new(0.4, Stress::new(-1.2, 0.12, -0.7), Stress::new(0.25, 1.0, -0.15));
    let sys = FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap();
    let prog = LoadProgram::proportional(&sys, 0.4);
    (sys, prog)
}

fn with_tol(tol: f64, method: Method) -> CycleOptions {
    CycleOptions {
        tol,
        method,
        ..Default::default()
    }
}

/// β is the same at tol = 1e-9 and 1e-11 (the old rule, |Δv| > 1e-10 Fs/k on some piece,
/// gave 0.25 and 0.1): the activity margin (1e-6 Fs/k) is 1000× the default tolerance, so
/// a node creeping at the tolerance never counts, and it does not move with tol ≤ 1e-8.
#[test]
fn beta_does_not_change_when_tol_is_tightened() {
    let (sys, prog) = beta_case();
    let r9 = run_cycles(&sys, &prog, None, &with_tol(1e-9, Method::Exact), &mut NoTrace);
    let r11 = run_cycles(&sys, &prog, None, &with_tol(1e-11, Method::Exact), &mut NoTrace);
    assert!(
        r9.converged && r11.converged,
        "{:?} {:?}",
        r9.failure,
        r11.failure
    );
    assert_eq!(r9.active_last_cycle, r11.active_last_cycle);
    assert_eq!(r9.beta, 0.1, "two of twenty cracks slip in the steady cycle");
    // The margins: active nodes are far above the margin, the others far below it.
    for (s, o) in r9.slip_variation.iter().zip(&r9.max_opening) {
        let m = s.max(*o);
        assert!(
            m > 1e3 * r9.active_margin || m < 1e-3 * r9.active_margin,
            "{m} vs {}",
            r9.active_margin
        );
    }
    // More random cases: β at the two tolerances agrees.
    for seed in 0..6 {
        let set = population(12, 0.07, 100 + seed);
        let case = LoadCase::new(0.5, Stress::new(-1.0, 0.3, -0.8), Stress::new(0.2, 1.0, -0.1));
        let sys = FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap();
        for lambda in [0.3, 0.6, 1.2] {
            let prog = LoadProgram::proportional(&sys, lambda);
            let a = run_cycles(&sys, &prog, None, &with_tol(1e-9, Method::Exact), &mut NoTrace);
            let b = run_cycles(&sys, &prog, None, &with_tol(1e-11, Method::Exact), &mut NoTrace);
            if a.converged && b.converged {
                assert_eq!(a.beta, b.beta, "seed {seed} λ {lambda}");
            }
        }
    }
}

/// Per-node reports: the W_j sum to W (to round-off: the same pieces summed in another
/// order, 1e-12 relative), a node is active iff its slip variation or opening exceeds the
/// margin, and every vector has length N — for the exact and the incremental methods.
#[test]
fn per_node_reports_add_up() {
    let paper = {
        let set = population(8, 0.1, 21);
        let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
        let sys = FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap();
        let prog = LoadProgram::proportional(&sys, 1.5);
        (sys, prog)
    };
    for ((sys, prog), method) in [(beta_case(), Method::Exact), (paper, Method::Incremental(64))] {
        let r = run_cycles(&sys, &prog, None, &with_tol(1e-9, method), &mut NoTrace);
        assert!(r.converged, "{method:?}: {:?}", r.failure);
        let n = sys.n();
        assert_eq!(r.node_dissipation.len(), n);
        assert_eq!(r.slip_variation.len(), n);
        assert_eq!(r.max_opening.len(), n);
        let w = r.w.unwrap();
        let sum: f64 = r.node_dissipation.iter().sum();
        assert!(
            (sum - w).abs() <= 1e-12 * w.abs().max(1e-300),
            "{method:?}: {sum} vs {w}"
        );
        for j in 0..n {
            let act = r.slip_variation[j] > r.active_margin || r.max_opening[j] > r.active_margin;
            assert_eq!(act, r.active_last_cycle[j]);
            assert!(r.node_dissipation[j] >= -1e-15 * w.abs());
        }
    }
}

/// Scale the problem: lengths by `l`, μ by `mu`, p0 by `p0`.
fn scaled_set(set: &CrackSet, l: f64) -> CrackSet {
    CrackSet::new(
        set.cracks()
            .iter()
            .map(|c| Crack::new(c.x * l, c.y * l, c.a * l, c.phi))
            .collect(),
    )
    .unwrap()
}

/// What must not depend on the units.
fn invariants(r: &CycleResult, mat: &Material, p0: f64, abar: f64) -> (f64, f64, RunStatus, usize, bool) {
    let w_star = mat.w_star(r.w.unwrap_or(f64::NAN), p0, abar);
    (w_star, r.beta, r.status, r.events, r.initial_ramp_used)
}

fn assert_same(a: (f64, f64, RunStatus, usize, bool), b: (f64, f64, RunStatus, usize, bool), what: &str) {
    assert!((a.0 / b.0 - 1.0).abs() <= 1e-9, "{what}: W* {} vs {}", a.0, b.0);
    assert_eq!((a.1, a.2, a.3, a.4), (b.1, b.2, b.3, b.4), "{what}");
}

/// `run(l, μ, p0)` converges at unit scales and gives the same invariants at every factor
/// of [`FACTORS`].
fn assert_unit_invariant(method: &str, run: impl Fn(f64, f64, f64) -> (f64, f64, RunStatus, usize, bool)) {
    let base = run(1.0, 1.0, 1.0);
    assert_eq!(base.2, RunStatus::Converged);
    for (l, mu, p0) in FACTORS {
        assert_same(
            run(l, mu, p0),
            base,
            &format!("{method} at L×{l:e}, μ×{mu:e}, p0×{p0:e}"),
        );
    }
}

const FACTORS: [(f64, f64, f64); 6] = [
    (1e-9, 1.0, 1.0),
    (1e12, 1.0, 1.0),
    (1.0, 1e-9, 1.0),
    (1.0, 1e12, 1.0),
    (1.0, 1.0, 1e-9),
    (1e3, 3e10, 1e8),
];

/// W* (to 1e-9 relative), β, status, ramp use and event counts are identical when
/// lengths, μ and p0 are scaled independently by 1e-9 … 1e12, for the incremental method
/// through `run_cycles` (every tolerance of the driver is relative to Fs and k; the LCPs
/// are solved in units of k).
#[test]
fn incremental_is_unit_invariant() {
    dense_unit_invariance(Method::Incremental(64));
}

/// The same through the exact event-driven solver (its rate-problem and Lemke tolerances
/// are relative to the problem's scales).
#[test]
fn exact_is_unit_invariant() {
    dense_unit_invariance(Method::Exact);
}

fn dense_unit_invariance(method: Method) {
    let set = population(8, 0.1, 21);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    {
        let opts = with_tol(1e-9, method);
        let run = |l: f64, mu: f64, p0: f64| {
            let mat = Material::new(mu, 0.25, Plane::Strain).unwrap();
            let s = scaled_set(&set, l);
            let sys = FrictionSystem::from_load_case(&s, &mat, &case.with_p0(p0), Coupling::Full).unwrap();
            let r = run_cycles(
                &sys,
                &LoadProgram::proportional(&sys, 1.5),
                None,
                &opts,
                &mut NoTrace,
            );
            invariants(&r, &mat, p0, s.mean_a())
        };
        assert_unit_invariant(&format!("{method:?}"), run);
    }
}

/// The same for the large-N method (sparse operator with its FMM tree: N = 40, leaf 4).
#[test]
fn large_n_is_unit_invariant() {
    let set = population(40, 0.03, 4);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let opts = LargeOptions::default();
    let sparse = SparseOptions {
        eps: opts.eps,
        leaf_target: 4,
    };
    let run = |l: f64, mu: f64, p0: f64| {
        let mat = Material::new(mu, 0.25, Plane::Strain).unwrap();
        let s = scaled_set(&set, l);
        let prob = LargeProblem::new(&s, &mat, &case.with_p0(p0), &sparse).unwrap();
        let r = run_large_program(&prob, &prob.proportional(3.0).unwrap(), None, &opts);
        invariants(&r.cycle, &mat, p0, s.mean_a())
    };
    assert_unit_invariant("large-N", run);
}

/// A stress path through the large-N method: the same steady W as the dense exact solver
/// on the same path within the method's discretisation error (measured 2e-4 relative at
/// 16 steps per edge; 1e-2 allowed), and λ scales it about its centre (its first vertex).
#[test]
fn large_n_takes_stress_paths() {
    let set = population(30, 0.04, 9);
    let mat = Material::default();
    let verts: Vec<Stress> = (0..4)
        .map(|k| {
            let t = k as f64 * std::f64::consts::FRAC_PI_2;
            Stress::new(-1.0 + 0.9 * t.cos(), 0.9 * t.sin(), -1.0 - 0.9 * t.cos())
        })
        .collect();
    let path = StressPath::about_first_vertex(verts.clone(), 1.0);
    let case = LoadCase::new(0.5, verts[0], Stress::default());
    let sys = FrictionSystem::from_load_case(&set, &mat, &case, Coupling::Full).unwrap();
    let exact = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &path, 1.0).unwrap(),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert!(exact.converged, "{:?}", exact.failure);
    let prob = LargeProblem::new(&set, &mat, &case, &SparseOptions::default()).unwrap();
    let r = run_large_program(
        &prob,
        &prob.stress_path(&path, 1.0).unwrap(),
        None,
        &LargeOptions::default(),
    );
    assert!(r.cycle.converged, "{:?}", r.cycle.failure);
    let (we, wl) = (exact.w.unwrap(), r.cycle.w.unwrap());
    assert!(we > 0.0 && (wl / we - 1.0).abs() < 1e-2, "{wl} vs {we}");
    // λ scales the path about its centre, here its first vertex: the path at λ = 0.5 is
    // the path whose vertices are halfway to the first one.
    let c = verts[0];
    let half = StressPath::about_first_vertex(
        verts
            .iter()
            .map(|s| c.plus(&s.plus(&c.scaled(-1.0)).scaled(0.5)))
            .collect(),
        1.0,
    );
    let a = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &path, 0.5).unwrap(),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    let b = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &half, 1.0).unwrap(),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert!((a.w.unwrap() - b.w.unwrap()).abs() <= 1e-9 * a.w.unwrap().abs().max(1e-300));
    // λ = 0: the constant load at the centre, nothing dissipates.
    let z = run_cycles(
        &sys,
        &LoadProgram::stress_path(&set, &path, 0.0).unwrap(),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert!(z.converged && z.shakes_down);
}

/// Three cracks that open in every cycle and slip freely while open (P = 0) dissipate
/// nothing, but the exact solver's forces at the events are resolved only to `gap_tol × Fs`,
/// so W of the steady cycle is a round-off of −1.8e-12 (Fs = 0.57, slip travelled 0.28),
/// above `W_ZERO_REL Fs²/k`. The run's threshold `w_tol` (force resolution × slip
/// travelled) covers it, so the run shakes down. The dissipating first cycle (9.5e-4) is
/// 6e7 times `w_tol`, so the threshold cannot hide real friction work.
#[test]
fn round_off_of_freely_slipping_open_cracks_is_a_zero_w() {
    let set = crackdamp::samples::rejection_set(3, 0.08, 73);
    let case = LoadCase::new(0.773, Stress::new(-1.0, 0.3, -0.8), Stress::new(0.2, 1.0, -0.1));
    let sys = FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap();
    let r = run_cycles(
        &sys,
        &LoadProgram::proportional(&sys, 2.83),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    let w = r.w.unwrap();
    let slip: f64 = r.slip_variation.iter().sum();
    assert!(r.converged && r.shakes_down, "W = {w:e}, w_tol = {:e}", r.w_tol);
    assert!(w.abs() <= r.w_tol && w.abs() > 1e-13, "W = {w:e}");
    // w_tol is the force resolution (gap_tol = 1e-10 of Fs) times the slip travelled.
    assert!(
        r.w_tol > 1e-11 * slip && r.w_tol < 1e-9 * slip,
        "w_tol = {:e}, slip {slip}",
        r.w_tol
    );
    assert!(r.w_per_cycle[0] > 1e7 * r.w_tol, "{:?}", r.w_per_cycle);
}

/// f = 1e300 means "always stick": the start is admissible (f P does not break the
/// admissibility test) and the large-N method converges with W = 0 (closed nodes stick,
/// opening nodes release their shear with P = 0, no dissipation).
#[test]
fn huge_friction_always_sticks() {
    let set = population(10, 0.1, 20110101);
    let mat = Material::default();
    let case = LoadCase::new(1e300, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let sys = FrictionSystem::from_load_case(&set, &mat, &case, Coupling::Full).unwrap();
    let x0 = crackdamp::dense::Col::<f64>::zeros(2 * sys.n());
    assert!(crackdamp::solver::cycle::admissible(&sys, &sys.mean_load, &x0));
    let prob = LargeProblem::new(&set, &mat, &case, &SparseOptions::default()).unwrap();
    let l = run_large_program(
        &prob,
        &prob.proportional(1.5).unwrap(),
        None,
        &LargeOptions::default(),
    );
    assert!(
        l.cycle.converged && l.cycle.shakes_down,
        "{:?} {:?}",
        l.cycle.failure,
        l.cycle.w
    );
}

/// Unrepresentable scales are refused before anything runs, naming the value.
#[test]
fn overflowing_scales_are_input_errors() {
    let set = population(6, 0.1, 3);
    let case = LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)).with_p0(1e200);
    let sys = FrictionSystem::from_load_case(&set, &Material::default(), &case, Coupling::Full).unwrap();
    let r = run_cycles(
        &sys,
        &LoadProgram::proportional(&sys, 1.0),
        None,
        &CycleOptions::default(),
        &mut NoTrace,
    );
    assert_eq!(r.status, RunStatus::Failed);
    assert!(r.w.is_none() && !r.converged);
    let msg = r.input_error().expect("an input error");
    assert!(msg.contains("p0") && msg.contains("e199"), "{msg}");
}

// ---- the command line ----

fn crackdamp(args: &[&str], dir: &std::path::Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn workdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-protocol-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const LOAD: [&str; 6] = [
    "--friction",
    "0.4",
    "--s0=-1.2,0.12,-0.7",
    "--s1=0.25,1,-0.15",
    "--lambda",
    "0.4",
];

/// `cycle --json` reports per crack W_j, slip variation, max opening and activity, and
/// β = 0.1 at both tolerances of the defect report.
#[test]
fn cli_reports_per_crack_margins_and_stable_beta() {
    let d = workdir("beta");
    let (c, _, e) = crackdamp(
        &[
            "generate", "--n", "20", "--mean-a", "0.05", "--seed", "6", "-o", "n20.csv",
        ],
        &d,
    );
    assert_eq!(c, 0, "{e}");
    let mut betas = Vec::new();
    for tol in ["1e-9", "1e-11"] {
        let mut args = vec!["cycle", "n20.csv", "--json", "--tol", tol];
        args.extend(LOAD);
        let (c, out, e) = crackdamp(&args, &d);
        assert_eq!(c, 0, "{e}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let pc = &v["per_crack"];
        for key in ["W", "slip_variation", "max_opening", "active"] {
            assert_eq!(pc[key].as_array().unwrap().len(), 20, "{key}");
        }
        let sum: f64 = pc["W"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum();
        let w = v["W"].as_f64().unwrap();
        assert!((sum - w).abs() <= 1e-12 * w);
        assert!(v["active_margin"].as_f64().unwrap() > 0.0);
        betas.push(v["beta"].as_f64().unwrap());
    }
    assert_eq!(betas, vec![0.1, 0.1]);
}

/// Options that do not apply are input errors naming both options; p0 = 1e200 is an input
/// error naming p0; `--method large-n` takes `--path`.
#[test]
fn cli_rejects_options_that_do_not_apply() {
    let d = workdir("opts");
    let (c, _, e) = crackdamp(
        &["generate", "--n", "10", "--mean-a", "0.1", "-o", "base.csv"],
        &d,
    );
    assert_eq!(c, 0, "{e}");
    let base = [
        "cycle",
        "base.csv",
        "--friction",
        "0.6",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
    ];
    let with = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend(extra);
        crackdamp(&a, &d)
    };
    for (extra, names) in [
        (&["--method", "exact", "--steps", "10"][..], ["--steps", "exact"]),
        (&["--method", "exact", "--eps", "0.1"][..], ["--eps", "exact"]),
        (&["--seed", "3"][..], ["--seed", "--init"]),
        (&["--p0", "1e200"][..], ["--p0", "e199"]),
    ] {
        let (c, _, e) = with(extra);
        assert_eq!(c, 2, "{extra:?}: {e}");
        for n in names {
            assert!(e.contains(n), "{extra:?}: `{n}` not in {e}");
        }
    }
    std::fs::write(d.join("path.csv"), "sxx,sxy,syy\n-1,0.8,-1\n-1,-0.8,-1\n").unwrap();
    let (c, out, e) = crackdamp(
        &[
            "cycle",
            "base.csv",
            "--friction",
            "0.6",
            "--path",
            "path.csv",
            "--method",
            "large-n",
            "--json",
        ],
        &d,
    );
    assert_eq!(c, 0, "{e}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["W"].as_f64().unwrap() > 0.0);
}

/// One meaning of λ on a path for the command line and studies: a study's path `s0 + d_k`
/// ([`StressPath::about`]) and the same vertices read as a file centred on its first
/// vertex agree when `s0` is that vertex, at every λ, and both start at the centre.
#[test]
fn path_scaling_is_one_rule_for_files_and_studies() {
    let s0 = Stress::new(-1.0, 0.1, -0.8);
    let d = [
        Stress::default(),
        Stress::new(0.3, 0.5, -0.2),
        Stress::new(-0.4, 0.2, 0.1),
    ];
    let study = StressPath::about(s0, &d, 2.0);
    let file = StressPath::about_first_vertex(study.vertices.clone(), 2.0);
    assert_eq!(study.start(), s0.scaled(2.0));
    assert_eq!(file.start(), study.start());
    for lambda in [0.0, 0.5, 1.0, 3.0] {
        for ((a, b), dk) in study
            .scaled_vertices(lambda)
            .iter()
            .zip(file.scaled_vertices(lambda))
            .zip(&d)
        {
            let want = s0.plus(&dk.scaled(lambda)).scaled(2.0);
            // Two roundings of O(1) stresses: 4 ulp of the largest component.
            for (x, y) in [
                (a.sxx, want.sxx),
                (a.sxy, want.sxy),
                (a.syy, want.syy),
                (b.sxx, want.sxx),
            ] {
                assert!((x - y).abs() <= 4.0 * f64::EPSILON * 8.0, "{x} vs {y}");
            }
        }
    }
}
