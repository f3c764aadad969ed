//! `CrackdampError` (a `ValueError`) and the mapping of library errors to it.
//!
//! Library errors name struct fields (`max_cycles`, `p0`); the Python API's keyword
//! arguments carry the command-line option's name with `-` → `_` (`--max-cycles` →
//! `max_cycles`), so a message reads like the CLI's with the keyword in place of the
//! option. The few fields whose option has another name are renamed here, as the CLI
//! renames them to its flags.

use crackdamp::error::InputError;
use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;

create_exception!(
    crackdamp,
    CrackdampError,
    PyValueError,
    "Invalid input to crackdamp: the message names the keyword argument, file, line or field."
);

/// Field names whose keyword argument has another name (the CLI's table, as keywords).
const FIELD_KEYWORDS: &[(&str, &str)] = &[
    ("f", "friction"),
    ("lambda", "lambda_"),
    ("steps_per_segment", "steps"),
    ("ss_tol", "tol"),
    ("v0", "init"),
    ("width", "box"),
    ("height", "box"),
    ("spread", "size_spread"),
    ("cv", "size_cv"),
    ("alpha", "power_alpha"),
    ("ratio", "power_ratio"),
    ("parents", "clusters"),
    ("radius", "cluster_radius"),
    ("target_interaction", "target_i"),
];

/// The keyword argument that sets library field `name`.
pub fn keyword_for(name: &str) -> String {
    FIELD_KEYWORDS
        .iter()
        .find(|(f, _)| *f == name)
        .map_or_else(|| name.to_string(), |(_, k)| (*k).to_string())
}

/// A library input error as a `CrackdampError`, naming keyword arguments.
pub fn input_error(e: InputError) -> PyErr {
    let e = match e {
        InputError::Invalid { name, message } => InputError::Invalid {
            name: keyword_for(&name),
            message,
        },
        InputError::Conflict { name, other, reason } => InputError::Conflict {
            name: keyword_for(&name),
            other: keyword_for(&other),
            reason,
        },
        InputError::Overflow { name, value } => InputError::Overflow {
            name: keyword_for(&name),
            value,
        },
        e => e,
    };
    CrackdampError::new_err(e.to_string())
}

/// `invalid {name}: {message}` as a `CrackdampError`.
pub fn invalid(name: &str, message: impl std::fmt::Display) -> PyErr {
    CrackdampError::new_err(format!("invalid {name}: {message}"))
}

/// A message as a `CrackdampError`.
pub fn error(message: impl Into<String>) -> PyErr {
    CrackdampError::new_err(message.into())
}

/// `Result<T, InputError>` → `PyResult<T>`.
pub trait OrPy<T> {
    /// Map the error with [`input_error`].
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T> OrPy<T> for Result<T, InputError> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(input_error)
    }
}

/// A finite value `> 0` for keyword `name`.
pub fn check_positive(name: &str, x: f64) -> pyo3::PyResult<f64> {
    if !(x.is_finite() && x > 0.0) {
        return Err(invalid(name, format!("must be finite and > 0, got {x}")));
    }
    Ok(x)
}
