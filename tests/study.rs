//! Studies: the fig3 acceptance properties on a fixed seed, determinism under threads,
//! shards and resume, configuration errors, presets = examples, hysteresis identities,
//! and small variants of the fig5 / fig6 trends.

use crackdamp::study::config::StudyConfig;
use crackdamp::study::hysteresis::{loop_integral, loop_points, steady_cycle};
use crackdamp::study::plan::Plan;
use crackdamp::study::point::{StartStatus, cycle_options};
use crackdamp::study::reproduce::{PaperFigure, preset};
use crackdamp::study::run::{RunOptions, Shard};
use crackdamp::study::summary::{lambda_series, ratio};
use crackdamp::study::{NoProgress, StudyError, merge, run_study};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const TABLES: [&str; 4] = ["points.csv", "starts.csv", "realisations.csv", "systems.csv"];

/// A small study touching every axis that matters for determinism: two realisations, two
/// friction coefficients, five λ, three starts (zero + two hit-and-run samples), two
/// target I; no figures (tables only).
const TINY: &str = r#"
name = "tiny"
seed = 7

[[population]]
n = 6
mean_a = 0.1
gap = 0.05

[[load]]
s0 = [-1.0, 0.0, -1.0]
s1 = [0.0, 1.0, 0.0]

[sweep]
realisations = 2
friction = [0.5, 0.7]
lambda = [0.0, 0.4, 0.8, 1.5, 3.0]
interaction = [0.2, 0.3]

[[initial]]
starts = 3

[output]
figures = []
"#;

fn tiny() -> StudyConfig {
    let c = StudyConfig::from_toml(TINY, Path::new("tiny.toml")).unwrap();
    c.validate().unwrap();
    c
}

fn run_dir(c: &StudyConfig, dir: &Path, opts: RunOptions) -> crackdamp::study::StudyRun {
    run_study(c, dir, &opts, &NoProgress, &[]).unwrap()
}

fn assert_same_tables(a: &Path, b: &Path) {
    for t in TABLES {
        assert_eq!(
            read(&a.join(t)),
            read(&b.join(t)),
            "{t} differs between {a:?} and {b:?}"
        );
    }
}

#[test]
fn fig3_quick_shows_the_papers_trends() {
    let c = preset(PaperFigure::Fig3, true, None, None);
    let dir = scratch("fig3q");
    let run = run_dir(&c, &dir, RunOptions::default());
    let (plan, recs) = (&run.plan, &run.records);
    assert_eq!(plan.groups.len(), 1);
    let series = lambda_series(plan, recs, 0, 0);
    for (r, s) in &series {
        assert!(
            s.complete(),
            "λ = {}: {} of {} starts converged",
            r.lambda,
            s.converged,
            s.requested
        );
    }
    let g = &plan.groups[0];
    // λ1, λ2 from the shakedown module (Ahn et al.'s bounds), checked against the runs.
    assert_eq!(g.bounds.source, "shakedown", "{:?}", g.bounds.note);
    let (l1, l2) = (g.bounds.lambda1.expect("λ1"), g.bounds.lambda2.expect("λ2"));
    assert!(l1 <= l2, "λ1 = {l1} > λ2 = {l2}");
    // Below λ1: W = 0 for every start (hence a zero minimum) and nothing slips.
    let below: Vec<_> = series.iter().filter(|(r, _)| r.lambda < l1).collect();
    assert!(below.len() >= 10, "the grid must sample below λ1");
    for (r, s) in &below {
        assert!(
            s.all_zero(),
            "λ = {} < λ1: a start dissipates (max W = {:?})",
            r.lambda,
            s.w_max
        );
        assert_eq!(s.beta_max, Some(0.0), "λ = {}", r.lambda);
    }
    // Between λ1 and λ2: some λ where the minimum is zero and the maximum is not.
    let mixed = series
        .iter()
        .filter(|(r, _)| r.lambda > l1 && r.lambda < l2)
        .any(|(_, s)| s.w_min.unwrap() <= s.w_tol && s.w_max.unwrap() > 100.0 * s.w_tol);
    assert!(mixed, "no λ in ({l1}, {l2}) with zero min and positive max W");
    // Above λ2 every start dissipates; from λ = 1.5 on W is unique (min = max).
    for (r, s) in series.iter().filter(|(r, _)| r.lambda > l2) {
        assert!(s.none_zero(), "λ = {} > λ2 but a start shook down", r.lambda);
        if r.lambda >= 1.5 {
            assert_eq!(
                s.unique(),
                Some(true),
                "λ = {}: W from {:?} to {:?}",
                r.lambda,
                s.w_min,
                s.w_max
            );
        }
    }
    // Just above λ2 the initial conditions matter (min < max by more than round-off).
    let spread = series
        .iter()
        .filter(|(r, _)| r.lambda > l2 && r.lambda < 1.0)
        .any(|(_, s)| s.unique() == Some(false));
    assert!(spread, "no dependence on initial conditions above λ2");
    // β → 1, and the coupled W approaches the uncoupled one at large λ (paper: somewhat
    // less; within 15 %).
    let (last, s) = series.last().unwrap();
    assert!((last.lambda - 3.0).abs() < 1e-12);
    assert_eq!(s.beta_min, Some(1.0));
    let q = ratio(s.w_min, last, s).unwrap();
    assert!((q - 1.0).abs() < 0.15, "W/W_uncoupled at λ = 3: {q}");
    // Outputs: tables, figures and provenance.
    for f in [
        "points.csv",
        "starts.csv",
        "systems.csv",
        "realisations.csv",
        "provenance.json",
        "w_lambda.png",
        "w_lambda.svg",
        "w_lambda_zoom.png",
        "beta_lambda.png",
        "crack_map_p0.png",
        "fig3-quick.png",
        "crack_states_0.png",
        "crack_dissipation.png",
        "loop_lambda_0.8.png",
        "loop_lambda_2.csv",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let notes = &run.outcome.as_ref().unwrap().figure_notes;
    assert!(notes.is_empty(), "{notes:?}");
}

#[test]
fn cli_reproduce_fig3_quick_and_provenance() {
    let dir = scratch("cli-fig3q");
    let t = std::time::Instant::now();
    let out = bin()
        .args(["reproduce", "fig3", "--quick", "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The acceptance bound is one minute on two cores; it takes about a second.
    assert!(secs < 60.0, "fig3 --quick took {secs} s");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["statuses"]["failed"], 0);
    let p: serde_json::Value = serde_json::from_str(&read(&dir.join("provenance.json"))).unwrap();
    assert_eq!(p["crackdamp_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(p["config"]["name"], "fig3-quick");
    assert_eq!(p["seeds"]["master"], 20110101);
    assert!(p["timings"]["runs"][0]["wall_seconds"].as_f64().unwrap() > 0.0);
    let r = &p["realisations"][0];
    // The default fig3 realisation: I close to the paper's 0.49.
    assert!((r["interaction"].as_f64().unwrap() - 0.4965).abs() < 1e-3, "{r}");
    assert!(r["coupling_norm"].as_f64().unwrap() > 0.0);
    assert!(r["skew_ratio"].as_f64().unwrap() > 0.0 && r["skew_ratio"].as_f64().unwrap() < 0.1);
    assert_eq!(p["statuses"]["converged"], p["statuses"]["requested"]);
}

#[test]
fn threads_do_not_change_results() {
    let c = tiny();
    let (a, b) = (scratch("threads1"), scratch("threads2"));
    run_dir(
        &c,
        &a,
        RunOptions {
            threads: Some(1),
            ..Default::default()
        },
    );
    run_dir(
        &c,
        &b,
        RunOptions {
            threads: Some(2),
            ..Default::default()
        },
    );
    assert_same_tables(&a, &b);
    // The study really sweeps: 2 realisations × 2 I × 2 f × 5 λ points, 3 starts each.
    assert_eq!(read(&a.join("points.csv")).lines().count(), 1 + 40);
    assert_eq!(read(&a.join("starts.csv")).lines().count(), 1 + 120);
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let c = tiny();
    let (whole, s1, s2, s3, merged) = (
        scratch("whole"),
        scratch("shard1"),
        scratch("shard2"),
        scratch("shard3"),
        scratch("merged"),
    );
    run_dir(&c, &whole, RunOptions::default());
    let r1 = run_dir(
        &c,
        &s1,
        RunOptions {
            shard: Some(Shard::parse("1/2").unwrap()),
            ..Default::default()
        },
    );
    let r2 = run_dir(
        &c,
        &s2,
        RunOptions {
            shard: Some(Shard::parse("2/2").unwrap()),
            ..Default::default()
        },
    );
    assert!(
        r1.outcome.is_none() && r2.outcome.is_none(),
        "shards write no tables"
    );
    assert_eq!(r1.records.len() + r2.records.len(), 40);
    assert!(!s1.join("points.csv").exists());
    // An incomplete set of shards is refused, naming what is missing.
    let e = merge(std::slice::from_ref(&s1), &merged, &[]).unwrap_err();
    assert!(e.to_string().contains("missing 20"), "{e}");
    // A shard of another study is refused.
    let mut other = tiny();
    other.seed = 8;
    run_dir(
        &other,
        &s3,
        RunOptions {
            shard: Some(Shard::parse("2/2").unwrap()),
            ..Default::default()
        },
    );
    let e = merge(&[s1.clone(), s3.clone()], &merged, &[]).unwrap_err();
    assert!(
        e.to_string().contains("different study") && e.to_string().contains("seed"),
        "{e}"
    );
    merge(&[s1.clone(), s2.clone()], &merged, &[]).unwrap();
    assert_same_tables(&whole, &merged);
    // The CLI does the same (and the order of the directories does not matter).
    let merged2 = scratch("merged-cli");
    let out = bin()
        .arg("merge")
        .arg(&s2)
        .arg(&s1)
        .arg("--out")
        .arg(&merged2)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_tables(&whole, &merged2);
    assert!(matches!(Shard::parse("3/2"), Err(StudyError::Config { .. })));
    assert!(Shard::parse("0/2").is_err() && Shard::parse("x").is_err());
}

#[test]
fn resume_after_an_interruption_gives_the_same_tables() {
    let c = tiny();
    let (whole, cut) = (scratch("resume-whole"), scratch("resume-cut"));
    run_dir(&c, &whole, RunOptions::default());
    run_dir(
        &c,
        &cut,
        RunOptions {
            threads: Some(1),
            ..Default::default()
        },
    );
    // Interrupt: drop every third record and leave half of another line at the end.
    let text = read(&cut.join("results.jsonl"));
    let lines: Vec<&str> = text.lines().collect();
    let kept: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 0)
        .map(|(_, l)| *l)
        .collect();
    let partial = &lines[0][..lines[0].len() / 2];
    let dropped = lines.len() - kept.len();
    let mut t = kept.join("\n");
    t.push('\n');
    t.push_str(partial);
    std::fs::write(cut.join("results.jsonl"), t).unwrap();
    for f in TABLES {
        std::fs::remove_file(cut.join(f)).unwrap();
    }
    // Without --resume the directory is refused; with it only the missing points run.
    let e = run_study(&c, &cut, &RunOptions::default(), &NoProgress, &[]).unwrap_err();
    assert!(e.to_string().contains("resume"), "{e}");
    let r = run_dir(
        &c,
        &cut,
        RunOptions {
            resume: true,
            threads: Some(2),
            ..Default::default()
        },
    );
    assert_eq!(r.info.points_computed, dropped);
    assert_eq!(r.info.points_resumed, 40 - dropped);
    assert_same_tables(&whole, &cut);
    // Resuming with another configuration is refused, naming the field.
    let mut other = tiny();
    other.sweep.friction[1] = 0.8;
    let e = run_study(
        &other,
        &cut,
        &RunOptions {
            resume: true,
            ..Default::default()
        },
        &NoProgress,
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("sweep.friction[1]"), "{e}");
}

#[test]
fn config_errors_name_the_field() {
    let cases: [(&str, &str); 9] = [
        ("[sweep]\nfriction = [0.5, -1]\nlambda = [1]", "sweep.friction[1]"),
        ("[sweep]\nfriction = [0.5]\nlambda = [-1]", "sweep.lambda[0]"),
        ("[sweep]\nfriction = [0.5]", "sweep.lambda"),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\nrealisations = 0",
            "sweep.realisations",
        ),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\ninteraction = [0.0]",
            "sweep.interaction[0]",
        ),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\n[solver]\ntol = 1.0",
            "solver.tol",
        ),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\n[[initial]]\nstarts = 0",
            "initial[0].starts",
        ),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\n[output]\nloops = [0.0]",
            "output.loops[0]",
        ),
        (
            "[sweep]\nfriction = [0.5]\nlambda = [1]\n[output]\npanels = [\"loops\"]",
            "output.panels[0]",
        ),
    ];
    let head =
        "[[population]]\nn = 3\nmean_a = 0.05\n[[load]]\ns0 = [-1.0, 0.0, -1.0]\ns1 = [0.0, 1.0, 0.0]\n";
    for (body, field) in cases {
        let c = StudyConfig::from_toml(&format!("{head}{body}"), Path::new("c.toml")).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
    }
    let bad_pop = "[[population]]\nn = 3\nmean_a = -0.05\n[[load]]\ns0 = [-1.0, 0.0, -1.0]\ns1 = [0.0, 1.0, 0.0]\n[sweep]\nfriction = [0.5]\nlambda = [1]";
    let e = StudyConfig::from_toml(bad_pop, Path::new("c.toml"))
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("population[0]") && e.contains("mean_a"), "{e}");
    let no_s1 =
        "[[population]]\nn = 3\n[[load]]\ns0 = [-1.0, 0.0, -1.0]\n[sweep]\nfriction = [0.5]\nlambda = [1]";
    let e = StudyConfig::from_toml(no_s1, Path::new("c.toml"))
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("load[0].s1"), "{e}");
    // Parse errors: an unknown key and a wrong type name the key (and the line).
    let e = StudyConfig::from_toml(
        &format!("{head}[sweep]\nfriction = [0.5]\nlamda = [1]"),
        Path::new("c.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("lamda") && e.contains("line"), "{e}");
    // Through the CLI: exit 2 and the field on stderr, nothing on stdout.
    let dir = scratch("bad-config");
    let p = dir.join("bad.toml");
    std::fs::write(&p, format!("{head}[sweep]\nfriction = [0.5, -1]\nlambda = [1]")).unwrap();
    let out = bin()
        .arg("study")
        .arg(&p)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sweep.friction[1]"));
    assert!(out.stdout.is_empty());
    let out = bin().args(["study", "/nonexistent/study.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    for bad in [["--shard", "3/2"], ["--threads", "0"]] {
        std::fs::write(&p, TINY).unwrap();
        let out = bin()
            .arg("study")
            .arg(&p)
            .args(bad)
            .arg("--out")
            .arg(dir.join("o2"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
    }
    let out = bin()
        .args(["reproduce", "fig3", "--friction", "-0.5", "--quick"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn examples_are_the_presets_and_configs_round_trip() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    for fig in [PaperFigure::Fig3, PaperFigure::Fig5, PaperFigure::Fig6] {
        let path = root.join(format!("{}.toml", fig.name()));
        let ex = StudyConfig::read(&path).unwrap();
        assert_eq!(
            ex,
            preset(fig, false, None, None),
            "{} differs from the preset",
            path.display()
        );
        for quick in [false, true] {
            let c = preset(fig, quick, Some(5), Some(0.4));
            c.validate().unwrap();
            let back = StudyConfig::from_toml(&c.to_toml(), Path::new("x.toml")).unwrap();
            assert_eq!(back, c);
            let json: StudyConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
            assert_eq!(json, c);
        }
    }
    // The general example parses, validates and plans.
    let general = StudyConfig::read(&root.join("sweep.toml")).unwrap();
    let plan = Plan::new(&general).unwrap();
    assert!(plan.points.len() > 1);
}

/// Hysteresis identities on the fig3 realisation, at a λ with slip only and one with
/// opening: the loop area of F1·x against λg is W; the per-crack dissipations sum to W;
/// the cracks' strain conjugate to S1 is −F1·x/(A p0) at every event (Eq. 40 against the
/// mean-strain formula, two independent routes).
#[test]
fn loop_area_is_w_and_strain_is_the_generalised_displacement() {
    let plan = Plan::new(&preset(PaperFigure::Fig3, true, None, None)).unwrap();
    let g = &plan.groups[0];
    let sys = plan.system(g).unwrap();
    let set = plan.realisation_of(g).cracks.as_ref().unwrap().clone();
    let load = &plan.config.load[0];
    let s1 = load.amplitude().unwrap();
    let area = 1.7;
    for lambda in [0.8, 2.0] {
        let cyc = steady_cycle(&sys, lambda, None, &cycle_options(&plan)).unwrap();
        let w_run = cyc.run.w.unwrap();
        let scale = w_run.abs();
        // The traced cycle repeats the steady one: the same W to the steady-state
        // tolerance (1e-12 relative state change ⇒ ~1e-10 relative W with margin).
        assert!((cyc.w() - w_run).abs() <= 1e-9 * scale, "{} vs {w_run}", cyc.w());
        let pts = loop_points(&set, &sys, &cyc, &s1, load.p0, area);
        let xs: Vec<f64> = pts.iter().map(|p| p.lambda_g).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p.f1x).collect();
        // Exact for the polygon through the events; round-off of a few hundred terms.
        let a = loop_integral(&xs, &ys);
        assert!(
            (a - cyc.w()).abs() <= 1e-9 * scale,
            "λ = {lambda}: loop area {a} vs W {}",
            cyc.w()
        );
        let per: f64 = cyc.per_crack.iter().sum();
        assert!(
            (per - cyc.w()).abs() <= 1e-9 * scale,
            "λ = {lambda}: Σ W_j = {per} vs {}",
            cyc.w()
        );
        assert!(cyc.per_crack.iter().all(|w| *w >= -1e-12 * scale));
        let fx = ys.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        for p in &pts {
            let expect = -p.f1x / (area * load.p0);
            assert!(
                (p.strain - expect).abs() <= 1e-12 * fx / area,
                "{} vs {expect}",
                p.strain
            );
        }
        // The strain loop has area W/A.
        let sx: Vec<f64> = pts.iter().map(|p| p.stress).collect();
        let sy: Vec<f64> = pts.iter().map(|p| p.strain).collect();
        let b = -loop_integral(&sx, &sy);
        assert!((b - cyc.w() / area).abs() <= 1e-9 * scale / area);
    }
    // At λ = 2 some crack opens at some time in the cycle.
    let cyc = steady_cycle(&sys, 2.0, None, &cycle_options(&plan)).unwrap();
    assert!(
        cyc.rows
            .iter()
            .any(|r| r.states.contains(&crackdamp::solver::NodeState::Open))
    );
}

/// A path load that visits ±S1 is the proportional load (same W); its uncoupled
/// reference, the diagonal system through the exact solver, equals Eq. (44); and the
/// damping columns follow their definitions (pure shear: u = (λ p0)²/(2μ)).
#[test]
fn path_loads_and_damping_measures() {
    let text = r#"
name = "paths"
[[population]]
n = 5
mean_a = 0.1
gap = 0.05
area = 2.0
[[load]]
s0 = [-1.0, 0.0, -1.0]
s1 = [0.0, 1.0, 0.0]
p0 = 2.0
[[load]]
s0 = [-1.0, 0.0, -1.0]
path = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]
p0 = 2.0
[sweep]
friction = [0.6]
lambda = [0.5, 1.0, 2.5]
[output]
figures = []
"#;
    let c = StudyConfig::from_toml(text, Path::new("p.toml")).unwrap();
    let dir = scratch("paths");
    let run = run_dir(&c, &dir, RunOptions::default());
    let plan = &run.plan;
    let by = |load: usize, l: f64| {
        run.records
            .iter()
            .find(|r| plan.groups[r.group].load == load && (r.lambda - l).abs() < 1e-12)
            .unwrap()
    };
    for l in [0.5, 1.0, 2.5] {
        let (p, q) = (by(0, l), by(1, l));
        assert_eq!(p.starts[0].status, StartStatus::Converged);
        let (wp, wq) = (p.starts[0].w.unwrap(), q.starts[0].w.unwrap());
        let scale = wp.abs().max(1e-300);
        // Same program up to the vertex coordinates: identical to round-off.
        assert!((wp - wq).abs() <= 1e-10 * scale, "λ = {l}: {wp} vs {wq}");
        let (up, uq) = (p.w_uncoupled.unwrap(), q.w_uncoupled.unwrap());
        // Eq. (44) against the exact solver on the diagonal system (proven equal in
        // tests/uncoupled_node.rs to ~1e-12; 1e-9 leaves room for the steady-state test).
        assert!(
            (up - uq).abs() <= 1e-9 * up.abs().max(1e-12),
            "λ = {l}: Eq. 44 {up} vs diagonal {uq}"
        );
    }
    // Damping columns: area = 2 (population.area, no rescale), η = W/(2π A u).
    let pts = read(&dir.join("points.csv"));
    let mut rows = pts.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in rows {
        let f: Vec<&str> = line.split(',').collect();
        let lambda: f64 = f[col("lambda")].parse().unwrap();
        let w: f64 = f[col("W_min")].parse().unwrap();
        let area: f64 = f[col("area")].parse().unwrap();
        assert!((area - 2.0).abs() < 1e-15);
        let u_peak: f64 = f[col("U_peak")].parse().unwrap();
        let expect_u = area * (lambda * 2.0f64).powi(2) / 2.0; // μ = 1
        assert!(
            (u_peak - expect_u).abs() <= 1e-14 * expect_u,
            "{u_peak} vs {expect_u}"
        );
        let per_area: f64 = f[col("W_per_area_min")].parse().unwrap();
        assert!((per_area - w / area).abs() <= 1e-15 * (w / area).abs().max(1e-300));
        if w > 0.0 {
            let eta: f64 = f[col("eta_min")].parse().unwrap();
            let expect = w / (2.0 * std::f64::consts::PI * expect_u);
            assert!((eta - expect).abs() <= 1e-13 * expect, "{eta} vs {expect}");
        }
    }
}

/// A smaller variant of fig5 (N = 40 instead of 100, 3 realisations, 3 targets): the
/// spread of W/W_uncoupled over realisations grows with I, and the I² fit is reported.
#[test]
fn fig5_small_variant_spread_grows_with_i() {
    let mut c = preset(PaperFigure::Fig5, true, None, None);
    c.name = "fig5-small".into();
    c.population[0].n = Some(40);
    c.population[0].mean_a = Some(0.016);
    c.population[0].gap = Some(0.04);
    c.sweep.realisations = 3;
    c.sweep.interaction = vec![0.1, 0.25, 0.4];
    c.output.figures = Some(vec![]);
    let dir = scratch("fig5-small");
    let run = run_dir(&c, &dir, RunOptions::default());
    assert!(run.outcome.as_ref().unwrap().statuses.all_converged());
    let spread = read(&dir.join("spread.csv"));
    let sd: Vec<f64> = spread
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(8).unwrap().parse().unwrap())
        .collect();
    assert_eq!(sd.len(), 3);
    assert!(sd[0] < sd[1] && sd[1] < sd[2], "spread against I: {sd:?}");
    let fit = read(&dir.join("fit.csv"));
    let mean = fit
        .lines()
        .find(|l| l.split(',').nth(1) == Some("mean"))
        .expect("mean fit row");
    let c_mean: f64 = mean.split(',').nth(7).unwrap().parse().unwrap();
    assert!(c_mean.is_finite());
    let h = &run.outcome.as_ref().unwrap().highlights["interaction_fits"][0];
    assert_eq!(h["realisations"], 3);
    assert!(h["c_std"].as_f64().unwrap() > 0.0);
}

/// A smaller variant of fig6 (N = 40, 2 realisations): W/W_uncoupled settles at large λ.
/// Once the mean stress is negligible both W scale as λ², so the ratio's change per decade
/// of λ must shrink; it does so by a factor of about 6 per decade in the full fig6 runs
/// (cracks keep switching between the closed and separating branches of Eq. (44) up to
/// λ ≈ 1/|sin 2φ|), and we require at least 2 — a drifting ratio would not halve.
#[test]
fn fig6_small_variant_ratio_tends_to_a_constant() {
    let mut c = preset(PaperFigure::Fig6, true, None, None);
    c.name = "fig6-small".into();
    c.population[0].n = Some(40);
    c.population[0].mean_a = Some(0.016);
    c.population[0].gap = Some(0.04);
    c.sweep.realisations = 2;
    c.sweep.lambda = vec![10.0, 100.0, 1000.0, 10000.0];
    c.output.figures = Some(vec![]);
    let dir = scratch("fig6-small");
    let run = run_dir(&c, &dir, RunOptions::default());
    let plan = &run.plan;
    for gi in 0..plan.groups.len() {
        let s = lambda_series(plan, &run.records, gi, 0);
        let q: Vec<f64> = s.iter().map(|(r, su)| ratio(su.w_min, r, su).unwrap()).collect();
        let d: Vec<f64> = q.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        assert!(
            d[1] <= d[0] / 2.0 + 1e-4 && d[2] <= d[1] / 2.0 + 1e-4,
            "realisation {gi}: ratios {q:?}"
        );
    }
}

/// A population read from a crack file (relative to the config file), with its area
/// given; generator options next to `file` are refused.
#[test]
fn file_populations() {
    let dir = scratch("file-pop");
    let set = crackdamp::geometry::CrackSet::new(vec![
        crackdamp::geometry::Crack::new(0.2, 0.3, 0.1, 0.4),
        crackdamp::geometry::Crack::new(0.6, 0.5, 0.12, 1.9),
        crackdamp::geometry::Crack::new(0.4, 0.8, 0.08, 2.6),
    ])
    .unwrap();
    set.write_csv(&dir.join("cracks.csv"), &[]).unwrap();
    let cfg = "name = \"file\"\n[[population]]\nfile = \"cracks.csv\"\narea = 1.5\n[[load]]\ns0 = [-1.0, 0.0, -1.0]\n\
               s1 = [0.0, 1.0, 0.0]\n[sweep]\nrealisations = 4\nfriction = [0.6]\nlambda = [0.5, 1.0]\n[output]\nfigures = []\n";
    std::fs::write(dir.join("study.toml"), cfg).unwrap();
    let c = StudyConfig::read(&dir.join("study.toml")).unwrap();
    let run = run_dir(&c, &dir.join("out"), RunOptions::default());
    // One realisation for a file, whatever sweep.realisations says.
    assert_eq!(run.plan.realisations.len(), 1);
    assert_eq!(run.records.len(), 2);
    let real = read(&dir.join("out/realisations.csv"));
    assert!(real.contains("population.area"), "{real}");
    std::fs::write(dir.join("bad.toml"), cfg.replace("area = 1.5", "n = 3")).unwrap();
    let e = StudyConfig::read(&dir.join("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("population[0].n") && e.contains("file"), "{e}");
    std::fs::write(dir.join("missing.toml"), cfg.replace("cracks.csv", "nope.csv")).unwrap();
    let c = StudyConfig::read(&dir.join("missing.toml")).unwrap();
    let e = Plan::new(&c).unwrap_err().to_string();
    assert!(e.contains("population[0].file") && e.contains("nope.csv"), "{e}");
}
