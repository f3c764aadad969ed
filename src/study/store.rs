//! The output directory of a study: its files, its lock, the records file and the
//! checks that keep one directory to one study on one set of inputs.
//!
//! Layout (written by [`super::run::execute`], [`super::merge`] and
//! [`super::output::finalize`]):
//!
//! - `config.json` — the configuration (exact floats), checked on `--resume` and `merge`;
//!   `config.toml` — the same as TOML, for reading and re-running;
//! - `inputs.json` — every input file the configuration names (crack sets), with its
//!   FNV-1a 64-bit content hash ([`super::inputs`]), checked on `--resume` and `merge`;
//! - `shard.json` — `{"k": K, "n": N}` for a sharded run;
//! - `results.jsonl` — one record per line, appended and flushed as each work item
//!   finishes (in completion order): a [`PointRecord`] per point, `{"trace": …}` (a
//!   [`TraceRecord`]) per traced cycle of the figures. An interrupted run leaves whole
//!   lines plus at most a partial last line, which `--resume` drops;
//! - the tables, figures and `provenance.json` ([`super::output`]) of a complete study.
//!
//! A directory that exists and holds anything else (no `config.json`) is not written
//! into: [`check_out_dir`].

use super::StudyError;
use super::config::StudyConfig;
use super::plan::Plan;
use super::point::PointRecord;
use super::trace::TraceRecord;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

/// File names inside an output directory.
pub const RESULTS: &str = "results.jsonl";
/// Configuration (JSON, exact).
pub const CONFIG_JSON: &str = "config.json";
/// Configuration (TOML, for people).
pub const CONFIG_TOML: &str = "config.toml";
/// Input files and their content hashes.
pub const INPUTS_JSON: &str = "inputs.json";
/// Shard description.
pub const SHARD_JSON: &str = "shard.json";
/// Timing of one run (shard or whole) of the directory.
pub const RUN_JSON: &str = "run.json";

pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Lock file of an output directory.
pub const LOCK: &str = ".lock";

/// Take the directory's advisory lock (released when the returned file is dropped or the
/// process ends, also when it is killed), so that two runs cannot write one directory.
pub fn lock_dir(dir: &Path) -> Result<std::fs::File, StudyError> {
    let p = dir.join(LOCK);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&p)
        .map_err(io_err(&p))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(StudyError::Results {
            path: dir.to_path_buf(),
            message:
                "another crackdamp run is writing to this directory; wait for it or choose another output directory"
                    .into(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(io_err(&p)(e)),
    }
}

/// Write `text` to `dir/name`.
pub fn write_file(dir: &Path, name: &str, text: &str) -> Result<(), StudyError> {
    let p = dir.join(name);
    std::fs::write(&p, text).map_err(io_err(&p))
}

/// Read the configuration stored in a directory.
pub fn read_stored_config(dir: &Path) -> Result<StudyConfig, StudyError> {
    let p = dir.join(CONFIG_JSON);
    let text = std::fs::read_to_string(&p).map_err(io_err(&p))?;
    serde_json::from_str(&text).map_err(|e| StudyError::Results {
        path: p.clone(),
        message: format!("not a crackdamp study configuration: {e}"),
    })
}

/// The first JSON path where two values differ (for "the configuration changed" messages).
pub fn first_difference(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = first_difference(u, v, &p) {
                            return Some(d);
                        }
                    }
                    _ => return Some(p),
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{path} (length {} vs {})", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (u, v))| first_difference(u, v, &format!("{path}[{i}]")))
        }
        _ => (a != b).then(|| path.to_string()),
    }
}

pub(crate) fn config_json(c: &StudyConfig) -> serde_json::Value {
    serde_json::to_value(c).expect("configs serialise")
}

/// One line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// A point (written as the bare record).
    Point(PointRecord),
    /// A traced cycle (written as `{"trace": …}`).
    Trace(TraceRecord),
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceLine {
    trace: TraceRecord,
}

impl Record {
    /// Work-item index.
    pub fn index(&self) -> usize {
        match self {
            Record::Point(r) => r.index,
            Record::Trace(t) => t.index,
        }
    }

    /// Wall time of the item in seconds.
    pub fn seconds(&self) -> f64 {
        match self {
            Record::Point(r) => r.seconds,
            Record::Trace(t) => t.seconds,
        }
    }

    /// Whether two records agree except for their timing.
    pub fn same_result(&self, other: &Record) -> bool {
        match (self, other) {
            (Record::Point(a), Record::Point(b)) => a.without_timing() == b.without_timing(),
            (Record::Trace(a), Record::Trace(b)) => a.without_timing() == b.without_timing(),
            _ => false,
        }
    }

    /// The JSON line (without the newline).
    pub fn to_line(&self) -> String {
        match self {
            Record::Point(r) => serde_json::to_string(r),
            Record::Trace(t) => serde_json::to_string(&TraceLine { trace: t.clone() }),
        }
        .expect("records serialise")
    }

    /// Parse one line.
    pub fn from_line(line: &str) -> Result<Record, String> {
        if line.trim_start().starts_with("{\"trace\"") {
            serde_json::from_str::<TraceLine>(line)
                .map(|t| Record::Trace(t.trace))
                .map_err(|e| format!("not a trace record: {e}"))
        } else {
            serde_json::from_str::<PointRecord>(line)
                .map(Record::Point)
                .map_err(|e| format!("not a point record: {e}"))
        }
    }
}

/// The records of a run or of merged runs, split by kind and sorted by index.
#[derive(Debug, Clone, Default)]
pub struct Records {
    /// Point records.
    pub points: Vec<PointRecord>,
    /// Trace records.
    pub traces: Vec<TraceRecord>,
}

impl Records {
    /// Split records (sorted by index) by kind.
    pub fn from_map(map: BTreeMap<usize, Record>) -> Self {
        let mut out = Records::default();
        for r in map.into_values() {
            match r {
                Record::Point(p) => out.points.push(p),
                Record::Trace(t) => out.traces.push(t),
            }
        }
        out
    }
}

/// Read `results.jsonl`: whole lines only. A last line that does not parse (an
/// interrupted write) is dropped when `allow_partial_tail`; any other bad line is an error.
/// Returns the records and whether a partial tail was dropped.
pub fn read_results(path: &Path, allow_partial_tail: bool) -> Result<(Vec<Record>, bool), StudyError> {
    let f = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), false)),
        Err(e) => return Err(io_err(path)(e)),
    };
    let lines: Vec<String> = std::io::BufReader::new(f)
        .lines()
        .collect::<Result<_, _>>()
        .map_err(io_err(path))?;
    let mut out = Vec::with_capacity(lines.len());
    let mut dropped = false;
    let last = lines.iter().rposition(|l| !l.trim().is_empty());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match Record::from_line(line) {
            Ok(r) => out.push(r),
            Err(e) => {
                if allow_partial_tail && Some(i) == last {
                    dropped = true;
                } else {
                    return Err(StudyError::Results {
                        path: path.to_path_buf(),
                        message: format!("line {}: {e}", i + 1),
                    });
                }
            }
        }
    }
    Ok((out, dropped))
}

/// Check records against a plan (index range; group, ensemble and λ of a point; λ of a
/// trace) and collect them by index; two different records for one index are an error,
/// identical repeats are kept once.
pub fn collect_records(
    plan: &Plan,
    records: Vec<Record>,
    origin: &Path,
) -> Result<BTreeMap<usize, Record>, StudyError> {
    let mut map: BTreeMap<usize, Record> = BTreeMap::new();
    for r in records {
        let i = r.index();
        let bad = |m: String| StudyError::Results {
            path: origin.to_path_buf(),
            message: format!("work item {i}: {m}"),
        };
        let fits = match &r {
            Record::Point(r) => plan.points.get(i).map(|p| {
                p.group == r.group && p.ensemble == r.ensemble && p.lambda.to_bits() == r.lambda.to_bits()
            }),
            Record::Trace(t) => i
                .checked_sub(plan.points.len())
                .and_then(|k| plan.traces.get(k))
                .map(|p| p.lambda.to_bits() == t.lambda.to_bits()),
        };
        match fits {
            None => {
                return Err(bad(format!(
                    "index out of range or of the wrong kind (the plan has {} points and {} traced cycles)",
                    plan.points.len(),
                    plan.traces.len()
                )));
            }
            Some(false) => return Err(bad("does not match the plan of this configuration".into())),
            Some(true) => {}
        }
        if let Some(old) = map.get(&i) {
            if !old.same_result(&r) {
                return Err(bad("two different results for the same work item".into()));
            }
            continue;
        }
        map.insert(i, r);
    }
    Ok(map)
}

/// The text of `results.jsonl` holding `records`.
pub fn results_text<'a>(records: impl IntoIterator<Item = &'a Record>) -> String {
    let mut text = String::new();
    for r in records {
        text.push_str(&r.to_line());
        text.push('\n');
    }
    text
}

/// Refuse to write into `dir` if it exists, is not empty (its lock file aside) and is not
/// a crackdamp output directory (it has no readable `config.json`): same-named files of
/// whatever it holds would be overwritten. Whether it holds the *same* study is checked by
/// the caller against the stored configuration.
pub fn check_out_dir(dir: &Path) -> Result<(), StudyError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err(dir)(e)),
    };
    if !dir.is_dir() {
        return Err(StudyError::Results {
            path: dir.to_path_buf(),
            message: "is not a directory".into(),
        });
    }
    let mut other = None;
    for e in entries {
        let e = e.map_err(io_err(dir))?;
        if e.file_name() != LOCK {
            other = Some(e.file_name());
            break;
        }
    }
    let Some(example) = other else {
        return Ok(());
    };
    if dir.join(CONFIG_JSON).is_file() && read_stored_config(dir).is_ok() {
        return Ok(());
    }
    Err(StudyError::Results {
        path: dir.to_path_buf(),
        message: format!(
            "exists, is not empty (it holds {:?}, …) and is not a crackdamp output directory (no {CONFIG_JSON}); \
             its files would be overwritten: choose a new or empty output directory",
            example.to_string_lossy()
        ),
    })
}
