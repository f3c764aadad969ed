//! Running a study: points in parallel, results written as they complete, resume,
//! shards, merge.
//!
//! The output directory and its files are described in [`super::store`].
//!
//! Determinism: a work item's record depends only on the plan and its index
//! ([`super::point`], [`super::trace`]); the tables sort records by index. Thread count, shards and resumes
//! therefore change nothing in the tables. Shard `K/N` takes the work items with
//! `index mod N = K − 1` (round-robin, which balances the λ-dependent cost).

use super::StudyError;
use super::inputs::check_inputs;
use super::plan::Plan;
use super::point::compute_point;
use super::store::{Record, Records, check_out_dir, collect_records, config_json, io_err, results_text};
use super::trace::compute_trace;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub use super::store::{
    CONFIG_JSON, CONFIG_TOML, INPUTS_JSON, LOCK, RESULTS, RUN_JSON, SHARD_JSON, first_difference, lock_dir,
    read_results, read_stored_config, write_file,
};

/// Slice `k` (1-based) of `n` of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, 1 ≤ k ≤ n.
    pub k: usize,
    /// Number of slices, n ≥ 1.
    pub n: usize,
}

impl Shard {
    /// Parse `K/N` (1 ≤ K ≤ N).
    pub fn parse(s: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::config("shard", format!("must be K/N with 1 ≤ K ≤ N, got {s:?}"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether point `index` belongs to this shard.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads (`None`: rayon's default, one per core); at most [`max_threads`]
    /// (larger values are lowered to it).
    pub threads: Option<usize>,
    /// Run only this slice.
    pub shard: Option<Shard>,
    /// Continue an interrupted run in the same directory.
    pub resume: bool,
}

/// Progress reporting (the CLI draws a bar; the library never prints).
pub trait Progress: Sync {
    /// `total` points to do in this run, of which `done` were already finished.
    fn start(&self, total: usize, done: usize);
    /// One more point finished.
    fn tick(&self);
    /// The run is over.
    fn finish(&self);
}

/// No progress reporting.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: usize, _: usize) {}
    fn tick(&self) {}
    fn finish(&self) {}
}

/// Timing and counts of one run of a directory (`run.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunInfo {
    /// The shard, if any.
    pub shard: Option<Shard>,
    /// Worker threads used.
    pub threads: usize,
    /// Points of the plan (all shards).
    pub points_total: usize,
    /// Points owned by this run.
    pub points_owned: usize,
    /// Points found finished on resume.
    pub points_resumed: usize,
    /// Points computed in this run.
    pub points_computed: usize,
    /// Wall time of the computation in seconds (this run; earlier runs not included).
    pub wall_seconds: f64,
    /// Sum of the points' own times (≈ CPU time of the solver) over all records.
    pub point_seconds: f64,
}

/// Most worker threads: 4 × the available cores (more only adds contention).
pub fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Check a directory that holds an earlier run before resuming it: the same
/// configuration, the same input files, the same shard. Returns the records found.
fn resume_records(plan: &Plan, out: &Path, opts: &RunOptions) -> Result<BTreeMap<usize, Record>, StudyError> {
    let cfg_path = out.join(CONFIG_JSON);
    let results_path = out.join(RESULTS);
    let shard_path = out.join(SHARD_JSON);
    let stored = read_stored_config(out)?;
    if stored != plan.config {
        let d = first_difference(&config_json(&stored), &config_json(&plan.config), "")
            .unwrap_or_else(|| "?".into());
        return Err(StudyError::Results {
            path: cfg_path,
            message: format!(
                "the configuration differs from the one of the interrupted run (first difference at `{d}`); \
                 resume with the same configuration, or choose another output directory"
            ),
        });
    }
    check_inputs(out, &plan.inputs, "the interrupted run")?;
    let stored_shard: Option<Shard> = match std::fs::read_to_string(&shard_path) {
        Ok(t) => Some(serde_json::from_str(&t).map_err(|e| StudyError::Results {
            path: shard_path.clone(),
            message: e.to_string(),
        })?),
        Err(_) => None,
    };
    if stored_shard != opts.shard {
        return Err(StudyError::Results {
            path: out.to_path_buf(),
            message: format!(
                "was run as shard {:?}, resumed as shard {:?}; use the same shard",
                stored_shard.map(|s| format!("{}/{}", s.k, s.n)),
                opts.shard.map(|s| format!("{}/{}", s.k, s.n))
            ),
        });
    }
    let (recs, _dropped) = read_results(&results_path, true)?;
    let done = collect_records(plan, recs, &results_path)?;
    if let Some(s) = opts.shard
        && let Some(i) = done.keys().find(|i| !s.owns(**i))
    {
        return Err(StudyError::Results {
            path: results_path,
            message: format!("work item {i} does not belong to shard {}/{}", s.k, s.n),
        });
    }
    // Rewrite the file with whole records only (drops a partial last line).
    std::fs::write(&results_path, results_text(done.values())).map_err(io_err(&results_path))?;
    Ok(done)
}

/// Write the configuration, the input list and the shard of a new run.
fn write_run_files(plan: &Plan, out: &Path, opts: &RunOptions) -> Result<(), StudyError> {
    write_file(
        out,
        CONFIG_JSON,
        &serde_json::to_string_pretty(&plan.config).expect("configs serialise"),
    )?;
    write_file(out, CONFIG_TOML, &plan.config.to_toml())?;
    write_file(
        out,
        INPUTS_JSON,
        &serde_json::to_string_pretty(&plan.inputs).expect("inputs serialise"),
    )?;
    if let Some(s) = opts.shard {
        write_file(
            out,
            SHARD_JSON,
            &serde_json::to_string(&s).expect("shards serialise"),
        )?;
    }
    Ok(())
}

/// Compute one work item: a point or a traced cycle.
fn compute_item(plan: &Plan, i: usize) -> Record {
    match plan.points.get(i) {
        Some(p) => Record::Point(compute_point(plan, p)),
        None => Record::Trace(compute_trace(plan, &plan.traces[i - plan.points.len()])),
    }
}

/// Run (or resume) a study into `out`. Returns the records of the work items this run
/// owns (all unless sharded), sorted by index, and the run's info. Does not write the
/// tables: see [`super::output::finalize`]. Refuses a directory that is not empty and
/// not an output directory ([`check_out_dir`]), a run whose estimated time is absurd
/// ([`super::budget`]), and a resume whose configuration or input files changed.
pub fn execute(
    plan: &Plan,
    out: &Path,
    opts: &RunOptions,
    progress: &dyn Progress,
) -> Result<(Records, RunInfo), StudyError> {
    check_out_dir(out)?;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let _lock = lock_dir(out)?;
    let results_path = out.join(RESULTS);
    let exists = out.join(CONFIG_JSON).exists() || results_path.exists();
    if exists && !opts.resume {
        return Err(StudyError::Results {
            path: out.to_path_buf(),
            message: "already holds a study (config.json or results.jsonl); resume it, \
                      or choose another output directory"
                .into(),
        });
    }
    let mut done = if exists {
        resume_records(plan, out, opts)?
    } else {
        BTreeMap::new()
    };
    let owned: Vec<usize> = (0..plan.work_items())
        .filter(|i| opts.shard.is_none_or(|s| s.owns(*i)))
        .collect();
    let todo: Vec<usize> = owned.iter().copied().filter(|i| !done.contains_key(i)).collect();
    let threads = opts
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .clamp(1, max_threads());
    super::budget::check_time(plan, &todo, threads)?;
    if !exists {
        write_run_files(plan, out, opts)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| StudyError::config("threads", e.to_string()))?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&results_path)
        .map_err(io_err(&results_path))?;
    let writer = Mutex::new(std::io::BufWriter::new(file));
    let new: Mutex<Vec<Record>> = Mutex::new(Vec::with_capacity(todo.len()));
    let write_error: Mutex<Option<std::io::Error>> = Mutex::new(None);
    progress.start(owned.len(), done.len());
    let t0 = std::time::Instant::now();
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|&i| {
            let rec = compute_item(plan, i);
            let line = rec.to_line();
            {
                let mut w = writer.lock().expect("writer lock");
                let r = w
                    .write_all(line.as_bytes())
                    .and_then(|_| w.write_all(b"\n"))
                    .and_then(|_| w.flush());
                if let Err(e) = r {
                    write_error.lock().expect("error lock").get_or_insert(e);
                }
            }
            new.lock().expect("records lock").push(rec);
            progress.tick();
        });
    });
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    let flushed = writer
        .into_inner()
        .expect("writer lock")
        .into_inner()
        .map_err(|e| e.into_error())
        .and_then(|f| f.sync_all());
    if let Some(e) = write_error.into_inner().expect("error lock").or(flushed.err()) {
        return Err(io_err(&results_path)(e));
    }
    let is_point = |i: &usize| *i < plan.points.len();
    let resumed = done.keys().filter(|i| is_point(i)).count();
    let new = new.into_inner().expect("records lock");
    let computed = new.iter().filter(|r| is_point(&r.index())).count();
    for r in new {
        done.insert(r.index(), r);
    }
    let records = Records::from_map(done);
    let info = RunInfo {
        shard: opts.shard,
        threads,
        points_total: plan.points.len(),
        points_owned: owned.iter().filter(|i| is_point(i)).count(),
        points_resumed: resumed,
        points_computed: computed,
        wall_seconds: wall,
        point_seconds: records.points.iter().map(|r| r.seconds).sum(),
    };
    write_file(
        out,
        RUN_JSON,
        &serde_json::to_string_pretty(&info).expect("info serialises"),
    )?;
    Ok((records, info))
}

/// The records of several shard (or complete) directories of one study, checked to share
/// one configuration and one set of input files (as they are now) and to cover every work
/// item of its plan exactly once (identical repeats allowed). Returns the plan, the
/// records sorted by index and each directory's run info.
pub fn gather(dirs: &[PathBuf]) -> Result<(Plan, Records, Vec<RunInfo>), StudyError> {
    let first = dirs
        .first()
        .ok_or_else(|| StudyError::config("dirs", "give at least one directory"))?;
    let config = read_stored_config(first)?;
    for d in &dirs[1..] {
        let c = read_stored_config(d)?;
        if c != config {
            let diff = first_difference(&config_json(&config), &config_json(&c), "").unwrap_or_default();
            return Err(StudyError::Results {
                path: d.clone(),
                message: format!(
                    "holds a different study than {} (first difference at `{diff}`)",
                    first.display()
                ),
            });
        }
    }
    let plan = Plan::new(&config)?;
    for d in dirs {
        check_inputs(d, &plan.inputs, "that shard was run")?;
    }
    let mut all: BTreeMap<usize, Record> = BTreeMap::new();
    let mut infos = Vec::new();
    for d in dirs {
        let p = d.join(RESULTS);
        // A shard that was interrupted must be resumed before merging: no partial tails.
        let (recs, _) = read_results(&p, false)?;
        for (i, r) in collect_records(&plan, recs, &p)? {
            if let Some(old) = all.get(&i) {
                if !old.same_result(&r) {
                    return Err(StudyError::Results {
                        path: p.clone(),
                        message: format!("work item {i}: differs from the same item in another directory"),
                    });
                }
                continue;
            }
            all.insert(i, r);
        }
        if let Ok(t) = std::fs::read_to_string(d.join(RUN_JSON))
            && let Ok(info) = serde_json::from_str::<RunInfo>(&t)
        {
            infos.push(info);
        }
    }
    let missing: Vec<usize> = (0..plan.work_items()).filter(|i| !all.contains_key(i)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        return Err(StudyError::Results {
            path: first.clone(),
            message: format!(
                "the directories cover {} of {} work items; missing {} (first: {}) — run or resume the missing shards",
                all.len(),
                plan.work_items(),
                missing.len(),
                shown.join(", ")
            ),
        });
    }
    Ok((plan, Records::from_map(all), infos))
}
