//! The input files of a study and their content hashes, so that a resumed run or a merge
//! never mixes results computed from two versions of one file.
//!
//! Every file the configuration names (today the crack sets `population[p].file`) is
//! hashed with 64-bit FNV-1a (the `fnv` crate: a fixed, published algorithm, so the hash
//! is the same on every platform and Rust version) over its bytes. The list is written to
//! `inputs.json` of the output directory and to `provenance.json`; `--resume` and `merge`
//! compare it with the files as they are now and refuse, naming the file, when a hash
//! differs. Cost: one read of each input file.

use super::StudyError;
use super::config::StudyConfig;
use serde::{Deserialize, Serialize};
use std::hash::Hasher;
use std::path::{Path, PathBuf};

/// One input file of a study.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The configuration field that names it (`population[0].file`).
    pub field: String,
    /// The path as configured.
    pub path: PathBuf,
    /// FNV-1a 64-bit hash of the content as 16 hex digits; `None` if the file could not
    /// be read (the realisation then reports the error).
    pub fnv1a64: Option<String>,
    /// Size in bytes (`None` if unreadable).
    pub bytes: Option<u64>,
}

/// FNV-1a 64-bit hash of `bytes` as 16 lower-case hex digits.
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    format!("{:016x}", h.finish())
}

/// The input files of a configuration, hashed now.
pub fn input_files(config: &StudyConfig) -> Vec<InputFile> {
    config
        .population
        .iter()
        .enumerate()
        .filter_map(|(p, pop)| pop.file.as_ref().map(|f| (p, f)))
        .map(|(p, path)| {
            let content = std::fs::read(path).ok();
            InputFile {
                field: format!("population[{p}].file"),
                path: path.clone(),
                fnv1a64: content.as_deref().map(fnv1a64_hex),
                bytes: content.map(|c| c.len() as u64),
            }
        })
        .collect()
}

/// Read the input list stored in an output directory (`None` if the directory has none:
/// written by an older crackdamp).
pub fn read_inputs(dir: &Path) -> Result<Option<Vec<InputFile>>, StudyError> {
    let p = dir.join(super::store::INPUTS_JSON);
    match std::fs::read_to_string(&p) {
        Ok(t) => serde_json::from_str(&t)
            .map(Some)
            .map_err(|e| StudyError::Results {
                path: p,
                message: format!("not a crackdamp input list: {e}"),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(StudyError::Io { path: p, source }),
    }
}

/// Check the inputs stored in `dir` against `current` (the files as they are now):
/// an error naming the first file whose content differs. `what` says what would be mixed
/// ("the interrupted run", "this shard").
pub fn check_inputs(dir: &Path, current: &[InputFile], what: &str) -> Result<(), StudyError> {
    let stored = read_inputs(dir)?;
    let Some(stored) = stored else {
        if current.is_empty() {
            return Ok(());
        }
        return Err(StudyError::Results {
            path: dir.to_path_buf(),
            message: format!(
                "has no {} (written by an older crackdamp), so it cannot be checked that {} is unchanged; \
                 rerun into a new output directory",
                super::store::INPUTS_JSON,
                current[0].path.display()
            ),
        });
    };
    for c in current {
        let s = stored.iter().find(|s| s.field == c.field);
        if s.is_none_or(|s| s.fnv1a64 != c.fnv1a64) {
            let show = |h: Option<&String>| h.map_or("unreadable".to_string(), |h| format!("FNV-1a {h}"));
            return Err(StudyError::Results {
                path: c.path.clone(),
                message: format!(
                    "`{}` changed since {what} in {} ({} then, {} now): results of two versions of the file \
                     would be mixed; restore the file or run into a new output directory",
                    c.field,
                    dir.display(),
                    show(s.and_then(|s| s.fnv1a64.as_ref())),
                    show(c.fnv1a64.as_ref())
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published FNV-1a 64 test vectors (Fowler–Noll–Vo reference `test_fnv.c`).
    #[test]
    fn fnv1a64_matches_the_reference_vectors() {
        assert_eq!(fnv1a64_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64_hex(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a64_hex(b"foobar"), "85944171f73967e8");
    }
}
