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
        /// The struct field or function parameter, snake_case as in the code
        /// (`friction`, `max_cycles`, `tol`); the command-line tool shows it as its
        /// option (`--max-cycles`).
        name: String,
        /// What is wrong, including the valid range.
        message: String,
    },
    /// Two settings that cannot be combined (one of them would be silently ignored).
    #[error("{name} cannot be used with {other}: {reason}")]
    Conflict {
        /// The setting that does not apply (field name, as in [`InputError::Invalid`]).
        name: String,
        /// The setting that makes it inapplicable.
        other: String,
        /// Why.
        reason: String,
    },
    /// A value so large or small that the computation would overflow or underflow
    /// the floating-point range (a silent 0, ∞ or NaN otherwise).
    #[error("invalid {name}: {value:e} is outside the floating-point range this computation needs")]
    Overflow {
        /// The field or parameter, as in [`InputError::Invalid`].
        name: String,
        /// The offending value.
        value: f64,
    },
    /// A dense allocation refused before it is attempted: it would not fit in memory.
    #[error(
        "{what} needs {} but only {} of memory is available",
        human_bytes(*bytes),
        human_bytes(*available)
    )]
    TooLarge {
        /// What would be allocated (e.g. "the dense 2N×2N stiffness for N = 100000").
        what: String,
        /// Bytes it needs.
        bytes: u64,
        /// Bytes available (MemAvailable).
        available: u64,
    },
    /// A symmetric matrix that must be positive definite is not (its Cholesky
    /// factorisation fails).
    #[error(
        "{name} is not positive definite: smallest eigenvalue {min_eigenvalue:.6e} (max |entry| {scale:.6e}); \
         the elastic energy ½ xᵀKx must be positive for every x ≠ 0"
    )]
    NotPositiveDefinite {
        /// The matrix (field name, e.g. `stiffness`).
        name: String,
        /// Its smallest eigenvalue, in the matrix's units (NaN if the eigenvalue
        /// solver did not converge).
        min_eigenvalue: f64,
        /// `max|K_ij|`, the scale the test is relative to.
        scale: f64,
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

/// `bytes` as `12.3 GB` (decimal units), for messages.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    match b {
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b if b >= 1e3 => format!("{:.1} kB", b / 1e3),
        _ => format!("{bytes} bytes"),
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
