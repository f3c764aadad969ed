//! `crackdamp study CONFIG.toml`: a sweep from a configuration file (tables, provenance,
//! figures; parallel, resumable, shardable). Shared pieces of `reproduce` and `merge`.

use super::{CliError, CmdResult, EXIT_INPUT, EXIT_SOLVER, print_json, write_stdout};
use crackdamp::study::{self, Outcome, Progress, RunOptions, Shard, StudyConfig, StudyError, StudyRun};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

impl From<StudyError> for CliError {
    fn from(e: StudyError) -> Self {
        // Run options are named by their field in the library; say the flag here.
        let message = match &e {
            StudyError::Config { field, message }
                if matches!(field.as_str(), "shard" | "threads" | "out") =>
            {
                format!("invalid --{field}: {message}")
            }
            _ => e.to_string(),
        };
        // Results that could not be written are an output failure, not bad input.
        let code = match e {
            StudyError::Write { .. } => super::EXIT_OUTPUT,
            _ => EXIT_INPUT,
        };
        CliError { code, message }
    }
}

/// Options shared by `study` and `reproduce`.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// Output directory (created; default: the study's name in the current directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run only slice K of N (1 ≤ K ≤ N) of the points, for array jobs; combine the
    /// slices with `crackdamp merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue an interrupted run in --out without recomputing finished points.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Print one JSON object (summary and files) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Region area for W per unit area and the loss factor (overrides `output.area` and
    /// the population box; > 0).
    #[arg(long, allow_hyphen_values = true)]
    pub area: Option<f64>,
    /// Run every point in both crack models (sets `compare_models = true`): the tables,
    /// summary and figures carry the first-order value, the converged (galerkin) value and
    /// their relative difference. The higher-order model uses the configuration's `modes`
    /// and `mode_tol` (default `auto`, 1e-6).
    #[arg(long)]
    pub compare_models: bool,
}

impl RunArgs {
    /// The configuration with `--area` and `--compare-models` applied (validated again by
    /// the caller).
    pub fn apply(&self, mut c: StudyConfig) -> StudyConfig {
        if let Some(a) = self.area {
            c.output.area = Some(a);
        }
        if self.compare_models {
            c.compare_models = true;
        }
        c
    }

    /// The library's run options.
    pub fn options(&self) -> Result<RunOptions, CliError> {
        if self.threads == Some(0) {
            return Err(CliError::input("invalid --threads: must be ≥ 1, got 0"));
        }
        let cap = study::run::max_threads();
        let threads = match self.threads {
            Some(t) if t > cap => {
                eprintln!("crackdamp: note: --threads {t} lowered to {cap} (4 × the available cores)");
                Some(cap)
            }
            t => t,
        };
        Ok(RunOptions {
            threads,
            shard: self.shard.as_deref().map(Shard::parse).transpose()?,
            resume: self.resume,
        })
    }
}

/// A progress bar on stderr (points done, rate, ETA), or nothing.
pub struct Bar(Option<ProgressBar>);

impl Bar {
    /// A bar unless `quiet` or stderr is not a terminal.
    pub fn new(quiet: bool) -> Self {
        if quiet || !std::io::stderr().is_terminal() {
            return Bar(None);
        }
        let pb = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{wide_bar}] {pos}/{len} points  {rate}  ETA {eta}",
            )
            .expect("valid template")
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.1} points/s", s.per_sec());
                },
            )
            .progress_chars("=> "),
        );
        Bar(Some(pb))
    }
}

impl Progress for Bar {
    fn start(&self, total: usize, done: usize) {
        if let Some(b) = &self.0 {
            b.set_length(total as u64);
            b.set_position(done as u64);
            b.reset_eta();
        }
    }
    fn tick(&self) {
        if let Some(b) = &self.0 {
            b.inc(1);
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// Command line, for the provenance.
pub fn command_line() -> Vec<String> {
    std::env::args().collect()
}

/// `writeln!` into a `String` (which cannot fail).
macro_rules! outln {
    ($t:ident, $($a:tt)*) => {
        let _ = writeln!($t, $($a)*);
    };
}

/// Print the outcome of a run (human or JSON) and choose the exit status: 3 if a start
/// did not converge or a point could not be set up, else 0.
pub fn report(run: &StudyRun, out: &Path, json: bool) -> CmdResult {
    let info = &run.info;
    match &run.outcome {
        Some(o) => report_outcome(o, out, json, Some(info)),
        None => {
            let s = info.shard.expect("no outcome only for shards");
            let bad = run
                .records
                .iter()
                .filter(|r| {
                    r.setup_error.is_some()
                        || r.starts
                            .iter()
                            .any(|s| s.status != study::point::StartStatus::Converged)
                })
                .count();
            if json {
                print_json(&serde_json::json!({
                    "shard": format!("{}/{}", s.k, s.n),
                    "out": out,
                    "run": info,
                    "points_with_problems": bad,
                }));
            } else {
                let mut text = String::new();
                outln!(
                    text,
                    "shard {}/{}: {} of {} points in {} ({} computed, {} resumed, {:.1} s on {} threads); \
                     combine the shards with `crackdamp merge`",
                    s.k,
                    s.n,
                    info.points_owned,
                    info.points_total,
                    out.display(),
                    info.points_computed,
                    info.points_resumed,
                    info.wall_seconds,
                    info.threads
                );
                write_stdout(&text);
            }
            Ok(if bad > 0 {
                ExitCode::from(EXIT_SOLVER)
            } else {
                ExitCode::SUCCESS
            })
        }
    }
}

/// Print a finalised study's outcome.
pub fn report_outcome(o: &Outcome, out: &Path, json: bool, info: Option<&study::RunInfo>) -> CmdResult {
    let st = &o.statuses;
    if json {
        print_json(&serde_json::json!({
            "out": out,
            "run": info,
            "statuses": st,
            "highlights": o.highlights,
            "files": o.files,
            "figure_notes": o.figure_notes,
        }));
    } else {
        let mut text = String::new();
        if let Some(i) = info {
            outln!(
                text,
                "{} points ({} computed, {} resumed) in {:.1} s on {} threads; sum of point times {:.1} s",
                i.points_total,
                i.points_computed,
                i.points_resumed,
                i.wall_seconds,
                i.threads,
                i.point_seconds
            );
        }
        outln!(
            text,
            "starts: {} converged of {} requested ({} max_cycles, {} failed); {} setup errors, {} unverified events",
            st.converged,
            st.requested,
            st.max_cycles,
            st.failed,
            st.setup_errors,
            st.unverified_events
        );
        if let Some(c) = &st.compare {
            outln!(
                text,
                "compared model: {} converged of {} requested ({} max_cycles, {} failed); {} setup errors, {} unverified events",
                c.converged,
                c.requested,
                c.max_cycles,
                c.failed,
                c.setup_errors,
                c.unverified_events
            );
        }
        let opt = |v: &serde_json::Value| v.as_f64().map_or("—".to_string(), |x| format!("{x:.4}"));
        if let Some(systems) = o.highlights["systems"].as_array() {
            // Systems with a λ sweep (one λ says nothing about bounds).
            let swept: Vec<&serde_json::Value> = systems
                .iter()
                .filter(|s| s["lambda_count"].as_u64().unwrap_or(0) > 1)
                .collect();
            for s in swept.iter().take(8) {
                let label = s["label"].as_str().unwrap_or("");
                outln!(
                    text,
                    "  {}I = {}: λ1 = {}, λ2 = {} ({}); on the grid: all starts shake down up to λ = {}, none from λ = {}, \
                     unique W from λ = {}; W/W_uncoupled at λ = {}: {}",
                    if label.is_empty() {
                        String::new()
                    } else {
                        format!("{label}: ")
                    },
                    opt(&s["interaction"]),
                    opt(&s["lambda1"]),
                    opt(&s["lambda2"]),
                    s["bounds_source"].as_str().unwrap_or(""),
                    opt(&s["lambda1_grid"]),
                    opt(&s["lambda2_grid"]),
                    opt(&s["lambda_unique_grid"]),
                    opt(&s["largest_lambda"]),
                    opt(&s["ratio_at_largest_lambda"]),
                );
            }
            if swept.len() > 8 {
                outln!(text, "  … {} more systems in systems.csv", swept.len() - 8);
            }
        }
        if let Some(fits) = o.highlights["interaction_fits"].as_array() {
            for f in fits {
                outln!(
                    text,
                    "  fit W/W_uncoupled − 1 = c I² at λ = {}: c = {} ± {} (mean ± std over {} realisations)",
                    opt(&f["lambda"]),
                    opt(&f["c_mean"]),
                    opt(&f["c_std"]),
                    f["realisations"]
                );
            }
        }
        compare_summary(&mut text, o);
        for n in &o.figure_notes {
            eprintln!("crackdamp: figure: {n}");
        }
        outln!(text, "wrote {} files to {}", o.files.len(), out.display());
        write_stdout(&text);
    }
    if !st.all_converged() {
        eprintln!(
            "crackdamp: {} of {} requested starts did not converge or could not run (see points.csv, starts.csv)",
            st.requested - st.converged,
            st.requested
        );
        if let Some(c) = &st.compare {
            eprintln!(
                "crackdamp: compared model: {} of {} requested starts did not converge or could not run, \
                 {} unverified events (see compare.csv)",
                c.requested - c.converged,
                c.requested,
                c.unverified_events
            );
        }
        return Ok(ExitCode::from(EXIT_SOLVER));
    }
    Ok(ExitCode::SUCCESS)
}

/// The lines of `highlights.compare` (first-order against converged I² fits and the
/// ratio at the largest λ of swept systems), if the study compared the models.
fn compare_summary(text: &mut String, o: &Outcome) {
    let c = &o.highlights["compare"];
    if c.is_null() {
        return;
    }
    let pct = |v: &serde_json::Value| {
        v.as_f64()
            .map_or("—".to_string(), |x| format!("{:+.2} %", 100.0 * x))
    };
    let opt = |v: &serde_json::Value| v.as_f64().map_or("—".to_string(), |x| format!("{x:.4}"));
    for f in c["interaction_fits"].as_array().into_iter().flatten() {
        outln!(
            text,
            "  compare models at λ = {}: c = {} ± {} first-order, {} ± {} converged (galerkin); first-order − converged: {}",
            opt(&f["lambda"]),
            opt(&f["c_mean"]["first_order"]),
            opt(&f["c_std"]["first_order"]),
            opt(&f["c_mean"]["galerkin"]),
            opt(&f["c_std"]["galerkin"]),
            pct(&f["c_mean"]["rel_diff"]),
        );
    }
    let systems = c["systems"].as_array().map_or(&[][..], |v| v.as_slice());
    let swept: Vec<&serde_json::Value> = o.highlights["systems"]
        .as_array()
        .into_iter()
        .flatten()
        .zip(systems)
        .filter(|(s, _)| s["lambda_count"].as_u64().unwrap_or(0) > 1)
        .map(|(_, c)| c)
        .collect();
    for s in swept.iter().take(8) {
        let r = &s["ratio_at_largest_lambda"];
        outln!(
            text,
            "  compare models{}: λ1 = {} / {}, λ2 = {} / {}, W/W_uncoupled at the largest λ = {} / {} (first-order / converged; {})",
            s["label"]
                .as_str()
                .filter(|l| !l.is_empty())
                .map_or(String::new(), |l| format!(" {l}")),
            opt(&s["lambda1"]["first_order"]),
            opt(&s["lambda1"]["galerkin"]),
            opt(&s["lambda2"]["first_order"]),
            opt(&s["lambda2"]["galerkin"]),
            opt(&r["first_order"]),
            opt(&r["galerkin"]),
            pct(&r["rel_diff"]),
        );
    }
    outln!(text, "  per point: compare.csv; per system: compare_systems.csv");
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Study configuration (TOML; see examples/*.toml).
    pub config: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
}

pub fn run(a: &Args) -> CmdResult {
    let config = a.run.apply(StudyConfig::read(&a.config)?);
    config.validate()?;
    let opts = a.run.options()?;
    let out = a.run.out.clone().unwrap_or_else(|| PathBuf::from(&config.name));
    let bar = Bar::new(a.run.quiet);
    let run = study::run_study(&config, &out, &opts, &bar, &command_line())?;
    report(&run, &out, a.run.json)
}
