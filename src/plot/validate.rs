//! Checks on a figure description before anything is drawn: image sizes, array lengths,
//! explicit ranges and that every label can be drawn with the embedded font.

use std::path::Path;

use super::error::PlotError;
use super::figure::Figure;
use super::font::missing_glyphs;

/// Smallest accepted figure (or panel) side in pixels.
pub const MIN_SIDE: u32 = 240;
/// Largest accepted image side in pixels (also for a whole multi-panel image).
pub const MAX_SIDE: u32 = 12_000;

/// Each side in `MIN_SIDE..=MAX_SIDE`.
pub(super) fn check_size((w, h): (u32, u32), stem: &Path) -> Result<(), PlotError> {
    let ok = |v: u32| (MIN_SIDE..=MAX_SIDE).contains(&v);
    if ok(w) && ok(h) {
        Ok(())
    } else {
        Err(PlotError::Size {
            path: stem.to_path_buf(),
            width: w,
            height: h,
        })
    }
}

/// Array `what` has the `expected` length.
pub(super) fn check_len(what: &str, expected: usize, got: usize, stem: &Path) -> Result<(), PlotError> {
    if expected == got {
        Ok(())
    } else {
        Err(PlotError::Length {
            path: stem.to_path_buf(),
            what: what.to_string(),
            expected,
            got,
        })
    }
}

/// Every character of `text` is in the embedded font.
pub(super) fn check_text(text: &str, stem: &Path) -> Result<(), PlotError> {
    match missing_glyphs(text).first() {
        None => Ok(()),
        Some(&ch) => Err(PlotError::Glyph {
            path: stem.to_path_buf(),
            text: text.to_string(),
            ch,
        }),
    }
}

/// An explicit range is finite with `lo < hi`.
pub(super) fn check_range(r: Option<(f64, f64)>, axis: &'static str, stem: &Path) -> Result<(), PlotError> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(PlotError::Range {
            path: stem.to_path_buf(),
            axis,
            lo,
            hi,
        }),
        _ => Ok(()),
    }
}

/// All checks on one figure (ranges, labels, series and band lengths).
pub(super) fn validate_figure(fig: &Figure, stem: &Path) -> Result<(), PlotError> {
    check_range(fig.x_range, "x", stem)?;
    check_range(fig.y_range, "y", stem)?;
    for t in [&fig.title, &fig.x_label, &fig.y_label] {
        check_text(t, stem)?;
    }
    for (i, s) in fig.series.iter().enumerate() {
        check_len(
            &format!("series[{i}].y ({:?})", s.label),
            s.x.len(),
            s.y.len(),
            stem,
        )?;
        check_text(&s.label, stem)?;
    }
    for (i, b) in fig.bands.iter().enumerate() {
        check_len(
            &format!("bands[{i}].lo ({:?})", b.label),
            b.x.len(),
            b.lo.len(),
            stem,
        )?;
        check_len(
            &format!("bands[{i}].hi ({:?})", b.label),
            b.x.len(),
            b.hi.len(),
            stem,
        )?;
        check_text(&b.label, stem)?;
    }
    for v in &fig.vlines {
        check_text(&v.label, stem)?;
    }
    Ok(())
}
