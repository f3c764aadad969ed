//! `study`: plan and run a study (the CLI's `crackdamp study`) from a TOML file or a dict
//! of the same structure, writing its tables, figures and provenance to `out`.

use crate::convert::{json_to_py, py_to_json};
use crate::errors::{error, invalid};
use crate::record::Record;
use crackdamp::study::{self as lib, NoProgress, RunOptions, Shard, StudyConfig, StudyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use std::path::PathBuf;

fn study_error(e: StudyError) -> PyErr {
    error(e.to_string())
}

/// Run a study. `config` is the path of a study TOML file or a dict with the same keys;
/// `out` defaults to the configuration's `name`. Returns `out`, `files`, `statuses`
/// (counts; `statuses["requested"] - statuses["converged"]` starts not guaranteed),
/// `highlights` and `info` (timings); the tables are in `out`. `compare_models=True` runs
/// every point in both crack models (as the configuration's `compare_models = true`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (config, *, out = None, threads = None, shard = None, resume = false, area = None, compare_models = false))]
pub fn study(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    shard: Option<&str>,
    resume: bool,
    area: Option<f64>,
    compare_models: bool,
) -> PyResult<Record> {
    let mut cfg = if let Ok(d) = config.cast::<PyDict>() {
        let value = py_to_json(d.as_any())?;
        serde_json::from_value::<StudyConfig>(value).map_err(|e| invalid("config", e))?
    } else {
        let path: PathBuf = config
            .extract()
            .map_err(|_| invalid("config", "expected the path of a study TOML file or a dict"))?;
        StudyConfig::read(&path).map_err(study_error)?
    };
    if let Some(a) = area {
        cfg.output.area = Some(a);
    }
    if compare_models {
        cfg.compare_models = true;
    }
    cfg.validate().map_err(study_error)?;
    if threads == Some(0) {
        return Err(invalid("threads", "must be ≥ 1, got 0"));
    }
    let opts = RunOptions {
        threads: threads.map(|t| t.min(lib::run::max_threads())),
        shard: shard.map(Shard::parse).transpose().map_err(study_error)?,
        resume,
    };
    let out = out.unwrap_or_else(|| PathBuf::from(&cfg.name));
    let command = vec!["python".to_string(), "crackdamp.study".to_string()];
    let run = py
        .detach(|| lib::run_study(&cfg, &out, &opts, &NoProgress, &command))
        .map_err(study_error)?;
    let d = PyDict::new(py);
    d.set_item("out", out.display().to_string())?;
    d.set_item(
        "info",
        json_to_py(py, &serde_json::to_value(&run.info).expect("serialisable"))?,
    )?;
    d.set_item("points", run.records.len())?;
    if let Some(o) = &run.outcome {
        let files: Vec<String> = o.files.iter().map(|f| f.display().to_string()).collect();
        d.set_item("files", files)?;
        d.set_item(
            "statuses",
            json_to_py(py, &serde_json::to_value(&o.statuses).expect("serialisable"))?,
        )?;
        d.set_item("highlights", json_to_py(py, &o.highlights)?)?;
        d.set_item("figure_notes", o.figure_notes.clone())?;
        d.set_item("all_converged", o.statuses.all_converged())?;
    }
    Ok(Record::new("StudyResult", d))
}
