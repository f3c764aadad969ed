//! Studies a user can trust: nothing mixed silently (input hashes checked on resume and
//! merge), no foreign directory overwritten, every failed write an error, the traced
//! cycles of the figures covered by shards and merge, work bounded, options that do not
//! go together refused, and the same W*, β, λ and statuses in any consistent units.

use crackdamp::study::config::StudyConfig;
use crackdamp::study::run::{RunOptions, Shard};
use crackdamp::study::{NoProgress, merge, run_study};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crackdamp"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crackdamp-trust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Three cracks as a CSV (`scale` multiplies every length; 1 for the base set).
fn cracks_csv(scale: f64) -> String {
    let rows = [(0.2, 0.3, 0.1, 0.4), (0.6, 0.5, 0.12, 1.9), (0.4, 0.8, 0.08, 2.6)];
    let mut s = String::from("x,y,a,phi\n");
    for (x, y, a, phi) in rows {
        s.push_str(&format!("{},{},{},{phi}\n", x * scale, y * scale, a * scale));
    }
    s
}

/// A study of a crack file with two λ and three starts.
fn file_study(dir: &Path, file: &str, extra: &str) -> StudyConfig {
    let cfg = format!(
        "name = \"file\"\n[[population]]\nfile = \"{file}\"\narea = 1.5\n[[load]]\ns0 = [-1.0, 0.0, -1.0]\n\
         s1 = [0.0, 1.0, 0.0]\n[sweep]\nfriction = [0.6]\nlambda = [0.5, 1.0, 2.0]\n[[initial]]\nstarts = 3\n{extra}"
    );
    std::fs::write(dir.join("study.toml"), cfg).unwrap();
    StudyConfig::read(&dir.join("study.toml")).unwrap()
}

const NO_FIGURES: &str = "[output]\nfigures = []\n";

fn shard(s: &str) -> RunOptions {
    RunOptions {
        shard: Some(Shard::parse(s).unwrap()),
        ..Default::default()
    }
}

#[test]
fn resume_refuses_an_edited_crack_file() {
    let dir = scratch("resume-hash");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    let c = file_study(&dir, "cracks.csv", NO_FIGURES);
    let out = dir.join("out");
    run_study(&c, &out, &shard("1/2"), &NoProgress, &[]).unwrap();
    let stored = read(&out.join("inputs.json"));
    assert!(
        stored.contains("population[0].file") && stored.contains("fnv1a64"),
        "{stored}"
    );
    // Same file: the resume is accepted.
    let resumed = RunOptions {
        resume: true,
        ..shard("1/2")
    };
    run_study(&c, &out, &resumed, &NoProgress, &[]).unwrap();
    // Edit one crack: the resume is refused, naming the file.
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0).replace("0.12", "0.13")).unwrap();
    let e = run_study(&c, &out, &resumed, &NoProgress, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cracks.csv") && e.contains("changed"), "{e}");
}

#[test]
fn merge_refuses_shards_of_two_versions_of_a_crack_file() {
    let dir = scratch("merge-hash");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    let c = file_study(&dir, "cracks.csv", NO_FIGURES);
    let (s1, s2) = (dir.join("s1"), dir.join("s2"));
    run_study(&c, &s1, &shard("1/2"), &NoProgress, &[]).unwrap();
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0).replace("0.12", "0.13")).unwrap();
    run_study(&c, &s2, &shard("2/2"), &NoProgress, &[]).unwrap();
    let e = merge(&[s1.clone(), s2.clone()], &dir.join("m"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cracks.csv") && e.contains("changed"), "{e}");
    // Through the CLI: exit 2 and the file named.
    let out = bin()
        .arg("merge")
        .arg(&s1)
        .arg(&s2)
        .arg("--out")
        .arg(dir.join("m2"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cracks.csv"));
}

#[test]
fn output_directories_of_something_else_are_not_overwritten() {
    let dir = scratch("foreign");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    let c = file_study(&dir, "cracks.csv", NO_FIGURES);
    let foreign = dir.join("mine");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("points.csv"), "precious\n").unwrap();
    let e = run_study(&c, &foreign, &RunOptions::default(), &NoProgress, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a crackdamp output directory"), "{e}");
    assert_eq!(read(&foreign.join("points.csv")), "precious\n");
    // merge --out into it is refused too; into an output directory of the same study it
    // is allowed (it is rewritten with the same tables).
    let (s1, s2, m) = (dir.join("s1"), dir.join("s2"), dir.join("m"));
    run_study(&c, &s1, &shard("1/2"), &NoProgress, &[]).unwrap();
    run_study(&c, &s2, &shard("2/2"), &NoProgress, &[]).unwrap();
    let e = merge(&[s1.clone(), s2.clone()], &foreign, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a crackdamp output directory"), "{e}");
    assert_eq!(read(&foreign.join("points.csv")), "precious\n");
    merge(&[s1.clone(), s2.clone()], &m, &[]).unwrap();
    let first = read(&m.join("points.csv"));
    merge(&[s1, s2], &m, &[]).unwrap();
    assert_eq!(read(&m.join("points.csv")), first);
    // An empty existing directory is fine.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    run_study(&c, &empty, &RunOptions::default(), &NoProgress, &[]).unwrap();
}

#[test]
fn failed_writes_are_errors() {
    let dir = scratch("writes");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    // A figure file that cannot be written (a directory stands in its way): an error, not
    // a figure note with exit 0.
    let c = file_study(&dir, "cracks.csv", "[output]\nfigures = [\"w_lambda\"]\n");
    let out = dir.join("out");
    // Run the points as one shard (no tables), then put the obstacle in and resume.
    run_study(&c, &out, &shard("1/1"), &NoProgress, &[]).unwrap();
    std::fs::remove_file(out.join("shard.json")).unwrap();
    std::fs::create_dir_all(out.join("w_lambda.png")).unwrap();
    let resumed = RunOptions {
        resume: true,
        ..Default::default()
    };
    let e = run_study(&c, &out, &resumed, &NoProgress, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("w_lambda"), "{e}");
    // A table that cannot be written.
    std::fs::remove_dir_all(out.join("w_lambda.png")).unwrap();
    std::fs::remove_file(out.join("points.csv")).unwrap();
    std::fs::create_dir_all(out.join("points.csv")).unwrap();
    let e = run_study(&c, &out, &resumed, &NoProgress, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("points.csv"), "{e}");
    // stdout on a full device: non-zero exit and a message.
    if Path::new("/dev/full").exists() {
        let p = dir.join("study.toml");
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = bin()
            .arg("study")
            .arg(&p)
            .args(["--json", "--quiet", "--out"])
            .arg(dir.join("out-full"))
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains("stdout"));
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = bin()
            .args(["reproduce", "fig3", "--quick", "--print-config"])
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
    }
}

/// The traced cycles of the figures are work items: sharded and merged, the traced-cycle
/// tables are the same as those of one run, and a shard's results hold trace lines.
#[test]
fn traced_cycle_figures_are_covered_by_shards_and_merge() {
    let dir = scratch("traces");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    let figs = "[output]\nfigures = [\"state_maps\", \"dissipation_map\", \"loops\"]\nloops = [1.0, 2.0]\n\
                dissipation_lambda = 2.0\n[[output.state_maps]]\nlambda = 2.0\ng = 0.5\n";
    let c = file_study(&dir, "cracks.csv", figs);
    let (whole, s1, s2, m) = (dir.join("whole"), dir.join("s1"), dir.join("s2"), dir.join("m"));
    let w = run_study(&c, &whole, &RunOptions::default(), &NoProgress, &[]).unwrap();
    // λ = 2 (state map, dissipation map, loop) and λ = 1 (loop): two traced cycles.
    assert_eq!(w.plan.traces.len(), 2);
    assert_eq!(w.traces.len(), 2);
    assert!(w.outcome.unwrap().figure_notes.is_empty());
    let r1 = run_study(&c, &s1, &shard("1/2"), &NoProgress, &[]).unwrap();
    let r2 = run_study(&c, &s2, &shard("2/2"), &NoProgress, &[]).unwrap();
    assert_eq!(r1.traces.len() + r2.traces.len(), 2);
    assert!(read(&s1.join("results.jsonl")).contains("{\"trace\":"));
    merge(&[s1, s2], &m, &[]).unwrap();
    for f in [
        "crack_states.csv",
        "crack_dissipation.csv",
        "loop_lambda_1.csv",
        "loop_lambda_2.csv",
        "points.csv",
    ] {
        assert_eq!(read(&whole.join(f)), read(&m.join(f)), "{f}");
    }
}

#[test]
fn absurd_sweeps_are_refused_and_threads_capped() {
    let dir = scratch("absurd");
    std::fs::write(dir.join("cracks.csv"), cracks_csv(1.0)).unwrap();
    let mut c = file_study(&dir, "cracks.csv", NO_FIGURES);
    c.sweep.lambda_ranges = vec![crackdamp::study::config::RangeConfig {
        from: 0.0,
        to: 1.0,
        count: 1_000_000,
    }];
    c.initial[0].starts = 1_000_000;
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("sweep") && e.contains("starts") && e.contains("CPU-hours"),
        "{e}"
    );
    // A large --threads is lowered with a note and the run goes on.
    let o = bin()
        .arg("study")
        .arg(dir.join("study.toml"))
        .args(["--threads", "100000", "--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("lowered"));
}

#[test]
fn print_config_with_json_is_refused_naming_both() {
    let o = bin()
        .args(["reproduce", "fig3", "--quick", "--print-config", "--json"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--print-config") && err.contains("--json"), "{err}");
}

/// The points table of a study as (status counts, W* min, W* max, β min, β max) per row.
fn points_rows(dir: &Path) -> Vec<Vec<String>> {
    let text = read(&dir.join("points.csv"));
    let mut rows = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    let header = rows.next().unwrap();
    let pick = [
        "W_star_min",
        "W_star_max",
        "beta_min",
        "beta_max",
        "converged",
        "failed",
        "max_cycles",
    ];
    let idx: Vec<usize> = pick
        .iter()
        .map(|p| {
            header
                .iter()
                .position(|h| h == p)
                .unwrap_or_else(|| panic!("no {p} in {header:?}"))
        })
        .collect();
    rows.map(|r| idx.iter().map(|&i| r[i].clone()).collect())
        .collect()
}

/// Units: the same study in SI units (μ = 30 GPa, p0 = 100 MPa, lengths in millimetres
/// of a set given in metres) gives the same W*, β and statuses as μ = p0 = 1.
///
/// Tolerance on W*: 1e-8 relative. Scaling the lengths by 10³ in decimal text perturbs
/// the geometry by ~1e-16 relative; W* is a smooth function of it away from event
/// coincidences, and the steady state is reached to `tol` = 1e-9 of the force scale,
/// so the two runs agree to a few 1e-9 at worst. β and the statuses must be identical.
/// (This holds once the exact solver's tolerances are relative to the problem's scales.)
#[test]
fn a_study_in_si_units_gives_the_same_dimensionless_results() {
    let dir = scratch("units");
    std::fs::write(dir.join("unit.csv"), cracks_csv(1.0)).unwrap();
    std::fs::write(dir.join("si.csv"), cracks_csv(1e3)).unwrap();
    // The W(λ) figure asks the plan for the shakedown bounds λ1, λ2.
    const W_LAMBDA: &str = "[output]\nfigures = [\"w_lambda\"]\n";
    let unit = file_study(&dir, "unit.csv", W_LAMBDA);
    let mut si = file_study(&dir, "si.csv", W_LAMBDA);
    si.material.mu = 3e10;
    si.load[0].p0 = 1e8;
    si.population[0].area = Some(1.5e6);
    let (a, b) = (dir.join("unit"), dir.join("si"));
    run_study(&unit, &a, &RunOptions::default(), &NoProgress, &[]).unwrap();
    run_study(&si, &b, &RunOptions::default(), &NoProgress, &[]).unwrap();
    let (ra, rb) = (points_rows(&a), points_rows(&b));
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        for k in 0..2 {
            let (p, q): (f64, f64) = (x[k].parse().unwrap_or(f64::NAN), y[k].parse().unwrap_or(f64::NAN));
            // Below 1e-10 both are round-off of a zero W (a shaken-down start; the study's
            // W = 0 rule is W ≤ 1e-12 F²/k, far below any dissipating W* of O(1e-3…1)).
            let zero = p.abs() < 1e-10 && q.abs() < 1e-10;
            let close = zero || (p - q).abs() <= 1e-8 * p.abs().max(q.abs());
            assert!(close, "W* {p} (μ = p0 = 1) vs {q} (SI)");
        }
        assert_eq!(x[2..], y[2..], "β and statuses");
    }
    // λ1, λ2 and the Eq. (44) threshold are dimensionless: same to 1e-8 relative (the
    // LP and bisection tolerances are relative, far below that).
    let sys = |d: &Path| {
        let text = read(&d.join("systems.csv"));
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let row: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        ["lambda1", "lambda2", "lambda_uncoupled", "bounds_source"]
            .iter()
            .map(|k| row[header.iter().position(|h| h == k).unwrap()].clone())
            .collect::<Vec<_>>()
    };
    let (sa, sb) = (sys(&a), sys(&b));
    for k in 0..3 {
        let (p, q): (f64, f64) = (sa[k].parse().unwrap(), sb[k].parse().unwrap());
        assert!((p - q).abs() <= 1e-8 * p.abs().max(q.abs()), "λ {p} vs {q}");
    }
    assert_eq!(sa[3], sb[3]);
}
