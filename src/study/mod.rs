//! Studies: sweeps of the steady-cycle dissipation over load factors λ, friction
//! coefficients f, interaction coefficients I (Eq. 42), realisations, population laws,
//! initial-condition ensembles and load paths (Sections 4.2, 5, 5.1), with tables,
//! provenance and figures; the paper's Figs. 2–6 as presets.
//!
//! Roles:
//! - **Problem / settings**: [`StudyConfig`] ([`config`]; TOML, validated field by field,
//!   sweep size bounded by [`budget`]).
//! - **Plan**: [`Plan`] ([`plan`]) resolves the config into crack sets, systems and
//!   numbered work items — the λ points and the traced cycles of the figures
//!   ([`trace`]) — deterministically, and hashes the input files ([`inputs`]).
//! - **Algorithm**: [`point::compute_point`] runs every start of a point through the
//!   cyclic protocol of [`crate::solver::cycle`]; [`trace::compute_trace`] traces one
//!   steady cycle; [`run::execute`] runs the work items in parallel, writes each as it
//!   completes, resumes and shards; [`store`] holds the output directory's files.
//! - **Output**: [`output::finalize`] writes the tables ([`tables`]), figures
//!   ([`figures`], drawn from records only) and `provenance.json`; [`summary`] derives
//!   min/max over starts, the W = 0 rule, the empirical shakedown range and the I² fit;
//!   [`damping`] the loss factor; [`hysteresis`] the traced steady cycle (loops, crack
//!   states, per-crack dissipation).
//! - **Model comparison**: with `compare_models = true` every point also runs in the other
//!   crack model ([`point::ComparedRun`]); [`compare`] gives each model's view of the
//!   records and the side-by-side tables.
//! - **Presets**: [`reproduce`] (the paper's Figs. 3, 5, 6).
//!
//! Symbols: `lambda` λ (load factor, Eq. 41), `friction`/`f` the Coulomb coefficient,
//! `interaction` 𝓘 of Eq. (42), `w` the dissipation per cycle W, `w_star` W* (Section 5),
//! `beta` β (Fig. 3b), `lambda1`/`lambda2` λ1, λ2 (Section 4.2), `eta` η the loss factor.

pub mod bounds;
pub mod budget;
pub mod compare;
pub mod config;
pub mod damping;
pub mod figures;
pub mod hysteresis;
pub mod inputs;
pub mod output;
pub mod plan;
pub mod point;
pub mod reproduce;
pub mod run;
pub mod seeds;
pub mod store;
pub mod summary;
pub mod tables;
pub mod trace;

pub use config::StudyConfig;
pub use output::{Outcome, finalize};
pub use plan::Plan;
pub use point::PointRecord;
pub use run::{NoProgress, Progress, RunInfo, RunOptions, Shard};
pub use store::Records;
pub use trace::TraceRecord;

use std::path::{Path, PathBuf};

/// Errors of a study (all are input or environment errors; solver failures are statuses
/// in the results).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The configuration file does not parse (TOML syntax, unknown key, wrong type).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A configuration value is out of range.
    #[error("invalid study configuration: `{field}`: {message}")]
    Config {
        /// TOML path of the field (`sweep.friction[1]`).
        field: String,
        /// What is wrong, with the valid range.
        message: String,
    },
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An output file could not be written (a figure; other files are [`StudyError::Io`]).
    #[error("could not write {path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Stored results that cannot be used (resume or merge).
    #[error("{path}: {message}")]
    Results {
        /// The directory or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl StudyError {
    /// A configuration error at `field`.
    pub fn config(field: impl Into<String>, message: impl Into<String>) -> Self {
        StudyError::Config {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A finished (or sharded) run.
#[derive(Debug)]
pub struct StudyRun {
    /// The plan.
    pub plan: Plan,
    /// Records of the points this run owns, sorted by index.
    pub records: Vec<PointRecord>,
    /// Records of the traced cycles this run owns ([`trace`]), sorted by index.
    pub traces: Vec<TraceRecord>,
    /// Timing and counts.
    pub info: RunInfo,
    /// Tables and figures (`None` for a shard: merge the shards to get them).
    pub outcome: Option<Outcome>,
}

/// Plan and run a study into `out`; unless sharded, write its tables, figures and
/// provenance. `command` is recorded in the provenance.
pub fn run_study(
    config: &StudyConfig,
    out: &Path,
    opts: &RunOptions,
    progress: &dyn Progress,
    command: &[String],
) -> Result<StudyRun, StudyError> {
    let plan = Plan::new(config)?;
    let (records, info) = run::execute(&plan, out, opts, progress)?;
    let outcome = if opts.shard.is_none() {
        Some(finalize(
            &plan,
            &records,
            std::slice::from_ref(&info),
            out,
            command,
        )?)
    } else {
        None
    };
    Ok(StudyRun {
        plan,
        records: records.points,
        traces: records.traces,
        info,
        outcome,
    })
}

/// Merge shard directories of one study into `out`: the union of their results, then the
/// same tables, figures and provenance a single run would write. `out` must be new,
/// empty, or an output directory of the same study (same configuration); it must not be
/// one of `dirs`.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    command: &[String],
) -> Result<(Plan, Records, Outcome), StudyError> {
    let (plan, records, infos) = run::gather(dirs)?;
    if let Ok(o) = out.canonicalize()
        && dirs.iter().any(|d| d.canonicalize().is_ok_and(|d| d == o))
    {
        return Err(StudyError::Results {
            path: out.to_path_buf(),
            message: "the output directory must not be one of the merged directories".into(),
        });
    }
    store::check_out_dir(out)?;
    std::fs::create_dir_all(out).map_err(|source| StudyError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let _lock = store::lock_dir(out)?;
    if out.join(store::CONFIG_JSON).exists() {
        let stored = store::read_stored_config(out)?;
        if stored != plan.config {
            return Err(StudyError::Results {
                path: out.to_path_buf(),
                message: "already holds a different study; choose another output directory".into(),
            });
        }
    }
    store::write_file(
        out,
        store::CONFIG_JSON,
        &serde_json::to_string_pretty(&plan.config).expect("configs serialise"),
    )?;
    store::write_file(out, store::CONFIG_TOML, &plan.config.to_toml())?;
    store::write_file(
        out,
        store::INPUTS_JSON,
        &serde_json::to_string_pretty(&plan.inputs).expect("inputs serialise"),
    )?;
    let lines: Vec<store::Record> = records
        .points
        .iter()
        .cloned()
        .map(store::Record::Point)
        .chain(records.traces.iter().cloned().map(store::Record::Trace))
        .collect();
    store::write_file(out, store::RESULTS, &store::results_text(&lines))?;
    let outcome = finalize(&plan, &records, &infos, out, command)?;
    Ok((plan, records, outcome))
}
