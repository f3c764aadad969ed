//! Error types shared by the library.
//!
//! Input errors carry enough context (file, line, field) for a user to find the
//! offending value; numerical failures are *not* errors but statuses inside results
//! (see [`crate::solver`]).

use std::path::PathBuf;

/// Everything that can be wrong with user input or configuration.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A value in a file could not be parsed or is out of range.
    #[error("{path}: line {line}, field `{field}`: {message}")]
    Field {
        /// File the value came from (`<memory>` for in-process data).
        path: PathBuf,
        /// 1-based line number in that file.
        line: usize,
        /// Name of the column / field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A whole file is malformed (missing header, empty, unreadable).
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Two cracks intersect or touch: the Kachanov model is invalid there.
    #[error(
        "{context}cracks {i} and {j} (0-based) intersect or touch (their segments are at most 1e-9 (a_i + a_j) apart); the first-order model is invalid for intersecting cracks"
    )]
    Intersecting {
        /// Prefix naming the source (e.g. a file path), may be empty.
        context: String,
        /// First crack index (0-based).
        i: usize,
        /// Second crack index (0-based).
        j: usize,
    },
    /// An invalid option or parameter value.
    #[error("invalid {name}: {message}")]
    Invalid {
        /// Parameter name as the user knows it (e.g. `--friction`).
        name: String,
        /// What is wrong, including the valid range.
        message: String,
    },
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl InputError {
    /// Shorthand for [`InputError::Invalid`].
    pub fn invalid(name: impl Into<String>, message: impl Into<String>) -> Self {
        InputError::Invalid {
            name: name.into(),
            message: message.into(),
        }
    }
}

/// Check that `x` is finite, naming the parameter otherwise.
pub fn require_finite(name: &str, x: f64) -> Result<f64, InputError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(InputError::invalid(name, format!("must be finite, got {x}")))
    }
}
