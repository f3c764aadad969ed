//! The crack model in studies (`model`, `modes`, `mode_tol`): a `model = "galerkin"` study
//! runs every start on the higher-order node system, against a direct run of that system
//! outside the study; the configuration keys are validated naming the key.

use crackdamp::galerkin::{
    CrackModel, GalerkinOptions, GalerkinSystem, ModeChoice, Projection, crack_report,
};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{LoadProgram, run_cycles};
use crackdamp::study::config::StudyConfig;
use crackdamp::study::point::{StartStatus, cycle_options};
use crackdamp::study::run::RunOptions;
use crackdamp::study::{NoProgress, run_study};
use crackdamp::system::{Coupling, FrictionSystem};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-study-model-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Three cracks rescaled to I = 0.4 (close enough that the models differ by about a
/// per cent), the README's load, two λ, two friction coefficients, zero start plus one
/// random start (which exercises the initial-slip sampler on the node system).
const BODY: &str = r#"
[[population]]
n = 3
mean_a = 0.1
gap = 0.05

[[load]]
s0 = [-1.0, 0.0, -1.0]
s1 = [0.0, 1.0, 0.0]

[sweep]
friction = [0.6, 0.4]
lambda = [1.5, 5.0]
interaction = [0.4]

[[initial]]
starts = 2

[output]
figures = []
"#;

fn config(head: &str) -> StudyConfig {
    let c = StudyConfig::from_toml(
        &format!("name = \"model\"\nseed = 3\n{head}\n{BODY}"),
        Path::new("m.toml"),
    )
    .unwrap();
    c.validate().unwrap();
    c
}

/// Every point of a `model = "galerkin"`, `modes = 4` study against the node system built
/// and run directly (`GalerkinSystem::from_load_case`, the study's cycle options, zero
/// start): the same computation, so W agrees to round-off of nothing — asserted bit for
/// bit — and β is the crack-level β of `galerkin::crack_report` (a crack is active if any
/// of its nodes is), computed independently of the study's count. The first-order study
/// of the same config gives a W that differs (by more than 1e-6 relative: the models
/// differ by about 1e-3 here), so the model really reaches the runs; and the first-order
/// study equals the first-order system run directly, bit for bit.
#[test]
fn galerkin_study_runs_the_node_system() {
    let gal = config("model = \"galerkin\"\nmodes = 4");
    let fo = config("");
    let dir = scratch("gal");
    let run = run_study(&gal, &dir, &RunOptions::default(), &NoProgress, &[]).unwrap();
    let run_fo = run_study(&fo, &scratch("fo"), &RunOptions::default(), &NoProgress, &[]).unwrap();
    let plan = &run.plan;
    let opts = cycle_options(plan);
    let gopts = GalerkinOptions {
        modes: ModeChoice::Fixed(4),
        projection: Projection::Galerkin,
    };
    assert_eq!(gal.crack_model().unwrap(), CrackModel::Galerkin(gopts));
    assert_eq!(run.records.len(), 4);
    for (rec, rec_fo) in run.records.iter().zip(&run_fo.records) {
        let p = &plan.points[rec.index];
        let g = &plan.groups[p.group];
        let set = plan.realisation_of(g).cracks.as_ref().unwrap();
        let case = plan.config.load[g.load].case(g.friction);
        let gs = GalerkinSystem::from_load_case(set, &plan.material, &case, &gopts, Coupling::Full).unwrap();
        assert_eq!(gs.n_nodes(), 12);
        let prog = LoadProgram::proportional(&gs.system, p.lambda);
        let res = run_cycles(&gs.system, &prog, None, &opts, &mut NoTrace);
        assert!(res.converged);
        let rep = crack_report(&gs, &prog, &res, &opts.exact).unwrap();
        let zero = &rec.starts[0];
        assert!(zero.zero && zero.status == StartStatus::Converged);
        assert_eq!(
            zero.w.unwrap().to_bits(),
            res.w.unwrap().to_bits(),
            "λ = {}",
            p.lambda
        );
        assert_eq!(zero.beta, rep.beta);
        assert_eq!(rec.starts.len(), 2, "{:?}", rec.init_error);
        assert!(rec.starts.iter().all(|s| s.status == StartStatus::Converged));

        let sys = FrictionSystem::from_load_case(set, &plan.material, &case, Coupling::Full).unwrap();
        let r1 = run_cycles(
            &sys,
            &LoadProgram::proportional(&sys, p.lambda),
            None,
            &opts,
            &mut NoTrace,
        );
        let w_fo = rec_fo.starts[0].w.unwrap();
        assert_eq!(w_fo.to_bits(), r1.w.unwrap().to_bits());
        let rel = (w_fo / zero.w.unwrap() - 1.0).abs();
        assert!(rel > 1e-6, "λ = {}: the models agree to {rel}", p.lambda);
        // The uncoupled reference (Eq. 44) and the problem's scales are model-independent.
        assert_eq!(rec.w_uncoupled, rec_fo.w_uncoupled);
        assert_eq!(rec.force_scale.to_bits(), rec_fo.force_scale.to_bits());
    }
    // The keys survive the config's TOML round trip (written to the output directory).
    let again = StudyConfig::from_toml(&gal.to_toml(), Path::new("again.toml")).unwrap();
    assert_eq!(again, gal);
    assert!(
        !fo.to_toml().contains("\nmodel ="),
        "the default model writes no key"
    );
}

/// `modes = "auto"` (the default with `model = "galerkin"`) with a `mode_tol` runs too.
#[test]
fn galerkin_study_with_auto_modes() {
    let c = config("model = \"galerkin\"\nmode_tol = 1e-4");
    let run = run_study(&c, &scratch("auto"), &RunOptions::default(), &NoProgress, &[]).unwrap();
    for rec in &run.records {
        assert!(rec.setup_error.is_none(), "{:?}", rec.setup_error);
        assert!(
            rec.starts
                .iter()
                .all(|s| s.status == StartStatus::Converged && s.w.unwrap() > 0.0)
        );
    }
}

#[test]
fn model_keys_are_validated_naming_the_key() {
    let cases = [
        ("modes = 4", "modes"),
        ("mode_tol = 1e-3", "mode_tol"),
        ("model = \"galerkin\"\nmodes = 0", "modes"),
        ("model = \"galerkin\"\nmodes = 257", "modes"),
        ("model = \"galerkin\"\nmodes = \"many\"", "modes"),
        ("model = \"galerkin\"\nmode_tol = 1.0", "mode_tol"),
        ("model = \"galerkin\"\nmodes = 3\nmode_tol = 1e-3", "mode_tol"),
    ];
    for (head, key) in cases {
        let c = StudyConfig::from_toml(&format!("{head}\n{BODY}"), Path::new("m.toml")).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("`{key}`")), "{head}: {e}");
    }
    let body = BODY.replace("figures = []", "figures = [\"loops\"]\nloops = [1.5]");
    let c = StudyConfig::from_toml(&format!("model = \"galerkin\"\n{body}"), Path::new("m.toml")).unwrap();
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("`model`") && e.contains("loops"), "{e}");
    let e = StudyConfig::from_toml(&format!("model = \"second-order\"\n{BODY}"), Path::new("m.toml"))
        .unwrap_err();
    assert!(e.to_string().contains("m.toml"), "{e}");
}

/// A load path through the vertices ±(0, 1, 0) is the proportional cycle 0 → 1 → −1 → 1 of
/// S1 = (0, 1, 0): the higher-order study on the path (node forces of every vertex through
/// `GalerkinSystem::stress_path`) gives the W of the proportional study, and its uncoupled
/// reference (each crack alone, run through the protocol) gives Eq. (44). Tolerance 1e-9
/// relative: the vertex forces are the same sums in another order (1e-15), and the exact
/// solver then integrates the same pieces; only event-ordering round-off separates the runs,
/// as in the rotation tests of the higher-order model.
#[test]
fn galerkin_path_study_equals_the_proportional_one() {
    let head = "model = \"galerkin\"\nmodes = 3";
    let prop = config(head);
    let path_body = BODY.replace(
        "s1 = [0.0, 1.0, 0.0]",
        "path = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]",
    );
    let path = StudyConfig::from_toml(
        &format!("name = \"model\"\nseed = 3\n{head}\n{path_body}"),
        Path::new("p.toml"),
    )
    .unwrap();
    path.validate().unwrap();
    let a = run_study(&prop, &scratch("prop"), &RunOptions::default(), &NoProgress, &[]).unwrap();
    let b = run_study(&path, &scratch("path"), &RunOptions::default(), &NoProgress, &[]).unwrap();
    assert_eq!(a.records.len(), b.records.len());
    for (x, y) in a.records.iter().zip(&b.records) {
        let (wx, wy) = (x.starts[0].w.unwrap(), y.starts[0].w.unwrap());
        assert!(
            (wx - wy).abs() <= 1e-9 * wx.abs(),
            "λ = {}: {wx} vs {wy}",
            x.lambda
        );
        assert_eq!(x.starts[0].beta, y.starts[0].beta);
        let (ux, uy) = (x.w_uncoupled.unwrap(), y.w_uncoupled.unwrap());
        assert!(
            (ux - uy).abs() <= 1e-9 * ux.abs(),
            "λ = {}: {ux} vs {uy}",
            x.lambda
        );
    }
}
