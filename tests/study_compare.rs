//! `compare_models = true` in studies: every point runs in both crack models; the compared
//! run is checked against direct `crackdamp cycle` runs, the relative differences are
//! recomputed from the tables, resume repeats no finished run of either model, shards
//! merge into the tables of a single run, and the fig5/fig6 presets carry the converged
//! curves.

use crackdamp::models::relative_difference;
use crackdamp::study::config::{ModelName, StudyConfig};
use crackdamp::study::reproduce::{PaperFigure, preset};
use crackdamp::study::run::{RunOptions, Shard};
use crackdamp::study::{NoProgress, StudyRun, merge, run_study};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-study-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn run(c: &StudyConfig, dir: &Path, opts: RunOptions) -> StudyRun {
    run_study(c, dir, &opts, &NoProgress, &[]).unwrap()
}

/// A CSV table as (header, rows).
fn table(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read(p);
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    (header, rows)
}

fn field(header: &[String], row: &[String], name: &str) -> Option<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    (!row[i].is_empty()).then(|| row[i].parse().unwrap())
}

/// Two cracks of unequal size, 0.28 apart and at 50° to each other: close enough that
/// the models differ by more than 1e-4 in W, with partial slip in the higher-order one.
const PAIR: &str = "x,y,a,phi\n0.0,0.0,0.1,0.3\n0.25,0.12,0.08,1.17\n";

/// The study of [`PAIR`]: two λ, zero start, the cycle command's defaults for the solver
/// (`tol = 1e-9`, 200 cycles, exact), so a point is the same computation as a direct
/// `crackdamp cycle` run.
fn pair_study(dir: &Path, modes: &str) -> StudyConfig {
    std::fs::write(dir.join("pair.csv"), PAIR).unwrap();
    let cfg = format!(
        "name = \"pair\"\ncompare_models = true\nmodes = {modes}\n\
         [[population]]\nfile = \"pair.csv\"\n\
         [[load]]\ns0 = [-1.0, 0.0, -1.0]\ns1 = [0.0, 1.0, 0.0]\n\
         [sweep]\nfriction = [0.6]\nlambda = [1.5, 5.0]\n\
         [solver]\ntol = 1e-9\n[output]\nfigures = []\n"
    );
    std::fs::write(dir.join("pair.toml"), cfg).unwrap();
    StudyConfig::read(&dir.join("pair.toml")).unwrap()
}

/// Each point's compared run (higher-order model, 4 modes) against `crackdamp cycle
/// --model galerkin --modes 4 --compare-models --json` on the same crack file and load:
/// the same computation, so W (both models), β and the cycle and event counts agree bit
/// for bit, and so does the relative difference of `compare.csv`, recomputed here with
/// `models::relative_difference` from the table's own first-order and converged values
/// (which read back exactly: the tables print round-trip floats). W* and the ratio's
/// relative differences are recomputed the same way. The compared record equals the
/// record of a `model = "galerkin"` study of the same configuration (timing aside).
#[test]
fn compared_runs_equal_direct_cycle_runs() {
    let dir = scratch("pair");
    let c = pair_study(&dir, "4");
    let r = run(&c, &dir.join("out"), RunOptions::default());
    assert!(r.outcome.as_ref().unwrap().statuses.all_converged());
    let (h, rows) = table(&dir.join("out/compare.csv"));
    assert_eq!(rows.len(), 2);
    for (rec, row) in r.records.iter().zip(&rows) {
        let out = bin()
            .arg("cycle")
            .arg(dir.join("pair.csv"))
            .args([
                "--friction",
                "0.6",
                "--s0=-1,0,-1",
                "--s1=0,1,0",
                "--model",
                "galerkin",
            ])
            .args(["--modes", "4", "--compare-models", "--json", "--lambda"])
            .arg(rec.lambda.to_string())
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let cmp = rec.compare.as_ref().expect("compared run");
        assert_eq!(cmp.model, ModelName::Galerkin);
        assert_eq!(cmp.nodes, Some(8));
        let (fo, ga) = (&rec.starts[0], &cmp.starts[0]);
        assert_eq!(ga.w.unwrap().to_bits(), j["W"].as_f64().unwrap().to_bits());
        assert_eq!(ga.beta, j["beta"].as_f64().unwrap());
        assert_eq!(ga.cycles as u64, j["cycles"].as_u64().unwrap());
        assert_eq!(ga.events as u64, j["events"].as_u64().unwrap());
        let jc = &j["compare_models"];
        assert_eq!(
            fo.w.unwrap().to_bits(),
            jc["first_order"]["W"].as_f64().unwrap().to_bits()
        );
        let (wf, wg) = (field(&h, row, "W_first_order"), field(&h, row, "W_galerkin"));
        assert_eq!(wf, fo.w);
        assert_eq!(wg, ga.w);
        let d = field(&h, row, "W_rel_diff");
        assert_eq!(d, relative_difference(wf, wg));
        assert_eq!(d, jc["relative_difference"]["W"].as_f64());
        assert!(d.unwrap().abs() > 1e-4, "the models agree to {d:?}");
        for q in ["W_star", "beta", "ratio", "W_min", "W_max"] {
            let (a, b) = (
                field(&h, row, &format!("{q}_first_order")),
                field(&h, row, &format!("{q}_galerkin")),
            );
            assert!(a.is_some() && b.is_some(), "{q}");
            assert_eq!(
                field(&h, row, &format!("{q}_rel_diff")),
                relative_difference(a, b),
                "{q}"
            );
        }
        assert_eq!(
            field(&h, row, "W_star_galerkin").map(f64::to_bits),
            j["W_star"].as_f64().map(f64::to_bits)
        );
    }
    // The compared run is what a higher-order study records at the point.
    let mut g = c.clone();
    g.model = ModelName::Galerkin;
    g.compare_models = false;
    let rg = run(&g, &dir.join("gal"), RunOptions::default());
    for (a, b) in r.records.iter().zip(&rg.records) {
        let cmp = a.compare.as_ref().unwrap();
        let b = b.without_timing();
        assert_eq!(cmp.starts, b.starts);
        assert_eq!(cmp.nodes, b.nodes);
    }
    // And the reverse comparison (model = galerkin, compare_models) swaps the roles only.
    g.compare_models = true;
    let rr = run(&g, &dir.join("rev"), RunOptions::default());
    assert_eq!(
        read(&dir.join("rev/compare.csv")),
        read(&dir.join("out/compare.csv"))
    );
    assert_eq!(
        rr.records[0].compare.as_ref().unwrap().model,
        ModelName::FirstOrder
    );
}

/// Keys of the comparison are validated naming the key: `modes` and `mode_tol` need
/// `model = "galerkin"` or `compare_models = true`.
#[test]
fn compare_keys_are_validated() {
    let dir = scratch("keys");
    let c = pair_study(&dir, "\"auto\"");
    assert!(c.validate().is_ok());
    let mut bad = c.clone();
    bad.compare_models = false;
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("`modes`") && e.contains("compare_models"), "{e}");
}

/// An interrupted comparing study, resumed: only the dropped points run (in both
/// models), the kept records — both models' starts with their own timings, which a
/// recomputation would change — stay as they were, and the tables equal an uninterrupted
/// run's. Two shards merged give the same tables.
#[test]
fn resume_and_shards_cover_the_compared_runs() {
    let dir = scratch("resume");
    let mut c = pair_study(&dir, "3");
    c.sweep.lambda = vec![1.0, 1.5, 2.5, 5.0];
    let whole = dir.join("whole");
    run(&c, &whole, RunOptions::default());
    let cut = dir.join("cut");
    run(&c, &cut, RunOptions::default());
    let text = read(&cut.join("results.jsonl"));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4);
    let kept = [lines[0], lines[2]];
    std::fs::write(
        cut.join("results.jsonl"),
        format!("{}\n{}\n{}", kept[0], kept[1], &lines[1][..lines[1].len() / 2]),
    )
    .unwrap();
    let r = run(
        &c,
        &cut,
        RunOptions {
            resume: true,
            ..Default::default()
        },
    );
    assert_eq!(r.info.points_computed, 2);
    assert_eq!(r.info.points_resumed, 2);
    let after = read(&cut.join("results.jsonl"));
    for k in kept {
        assert!(after.lines().any(|l| l == k), "a kept record was recomputed");
    }
    for f in ["compare.csv", "compare_systems.csv", "points.csv", "starts.csv"] {
        assert_eq!(read(&cut.join(f)), read(&whole.join(f)), "{f}");
    }
    let shards: Vec<PathBuf> = (1..=2).map(|k| dir.join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        run(
            &c,
            d,
            RunOptions {
                shard: Some(Shard { k: k + 1, n: 2 }),
                ..Default::default()
            },
        );
    }
    merge(&shards, &dir.join("merged"), &[]).unwrap();
    for f in ["compare.csv", "compare_systems.csv", "points.csv"] {
        assert_eq!(read(&dir.join("merged").join(f)), read(&whole.join(f)), "{f}");
    }
}

/// The quick fig5 and fig6 presets, on a smaller population (N = 40 instead of 100, the
/// tests' usual stand-in, to keep the test short): the converged model runs at every point
/// (`compare.csv` has both W), the I² fit is reported for both models (`fit_compare.csv`,
/// the summary's `compare` highlights) and the figures draw both curves (legend texts in
/// the SVG).
#[test]
fn quick_presets_carry_the_converged_curves() {
    for fig in [PaperFigure::Fig5, PaperFigure::Fig6] {
        let mut c = preset(fig, true, None, None);
        assert!(c.compare_models);
        c.population[0].n = Some(40);
        c.population[0].mean_a = Some(0.016);
        c.population[0].gap = Some(0.04);
        c.sweep.realisations = 2;
        if fig == PaperFigure::Fig5 {
            c.sweep.interaction = vec![0.1, 0.25, 0.4];
        } else {
            c.sweep.lambda = vec![1.0, 5.0, 100.0];
        }
        let dir = scratch(fig.name());
        let r = run(&c, &dir, RunOptions::default());
        let o = r.outcome.as_ref().unwrap();
        assert!(o.statuses.all_converged(), "{:?}", o.statuses);
        let (h, rows) = table(&dir.join("compare.csv"));
        assert_eq!(rows.len(), r.records.len());
        for row in &rows {
            assert!(field(&h, row, "W_galerkin").unwrap() > 0.0);
            assert!(field(&h, row, "ratio_rel_diff").is_some());
        }
        let svg_name = match fig {
            PaperFigure::Fig5 => "ratio_interaction.svg",
            _ => "ratio_lambda.svg",
        };
        let svg = read(&dir.join(svg_name));
        if fig == PaperFigure::Fig5 {
            let (fh, frows) = table(&dir.join("fit_compare.csv"));
            let mean = frows.iter().find(|r| r[1] == "mean").expect("mean fit row");
            assert!(field(&fh, mean, "c_first_order").is_some());
            assert!(field(&fh, mean, "c_galerkin").is_some());
            let f = &o.highlights["compare"]["interaction_fits"][0];
            assert!(f["c_mean"]["galerkin"].as_f64().is_some(), "{f}");
            assert!(
                svg.contains("converged (galerkin): 1 + c I²"),
                "no converged fit in the figure"
            );
            assert!(svg.contains("first-order: 1 + c I²"));
        } else {
            assert!(
                svg.contains("dashed: converged (galerkin)"),
                "no converged curves in the figure"
            );
            assert!(svg.contains("first-order error"));
        }
    }
}
