//! The error type of figure writing.

use std::path::PathBuf;

use super::validate::{MAX_SIDE, MIN_SIDE};

/// Why a figure could not be written. Every variant names the file (or, before anything is
/// written, the output stem) it concerns.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Two arrays that must match in length do not.
    #[error("{}: {what} has {got} values, expected {expected}", path.display())]
    Length {
        /// Output stem.
        path: PathBuf,
        /// Which array, as a field path (e.g. `series[1].y ("mean")`).
        what: String,
        /// Required length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An explicit axis range (`x_range` or `y_range`) is not finite with `lo < hi`.
    #[error("{}: {axis}_range [{lo}, {hi}] is invalid (need finite lo < hi)", path.display())]
    Range {
        /// Output stem.
        path: PathBuf,
        /// `x` or `y`.
        axis: &'static str,
        /// Lower end given.
        lo: f64,
        /// Upper end given.
        hi: f64,
    },
    /// Image size outside `MIN_SIDE..=MAX_SIDE`.
    #[error(
        "{}: image size {width}×{height} px is invalid (each side must be in {MIN_SIDE}..={MAX_SIDE})",
        path.display()
    )]
    Size {
        /// Output stem.
        path: PathBuf,
        /// Width requested.
        width: u32,
        /// Height requested.
        height: u32,
    },
    /// A label uses a character the embedded font cannot draw.
    #[error(
        "{}: text {text:?} uses {ch:?} (U+{:04X}), which the embedded DejaVu Sans font lacks",
        path.display(),
        *ch as u32
    )]
    Glyph {
        /// Output stem.
        path: PathBuf,
        /// The offending label.
        text: String,
        /// The first missing character.
        ch: char,
    },
    /// Other invalid request (no panels, zero columns, …).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// Output stem.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Drawing or writing a file failed.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        message: String,
    },
}
