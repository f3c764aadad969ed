//! The shakedown bounds λ1 ≤ λ2 of a system (Section 4.2; Ahn, Bertocchi & Barber 2008):
//! λ1 by the extremal-constraint criterion, λ2 the largest λ with a safe state in
//! complete contact (above it no start shakes down in contact; see
//! [`crate::shakedown`] for what each does and does not prove). This is the only place
//! the study uses them, so that the study follows the `shakedown` module's API in one
//! function.

use crate::system::FrictionSystem;
use serde::{Deserialize, Serialize};

/// Largest N for which the bounds are computed by default: λ2 is one LP, λ1 one LP per
/// node that survives the a-priori and dual pruning ([`crate::shakedown`]), so the cost
/// grows quickly with N.
pub const MAX_N: usize = 200;

/// Shakedown bounds of one system, or why they are missing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// λ1 (`None`: not available).
    pub lambda1: Option<f64>,
    /// λ2 (`None`: not available).
    pub lambda2: Option<f64>,
    /// Where they come from (`"shakedown"`), or `"unavailable"`.
    pub source: String,
    /// Why they are missing, or the algorithm's status.
    pub note: Option<String>,
}

impl Bounds {
    /// No bounds, with the reason.
    pub fn unavailable(note: impl Into<String>) -> Self {
        Bounds {
            lambda1: None,
            lambda2: None,
            source: "unavailable".into(),
            note: Some(note.into()),
        }
    }
}

/// λ1, λ2 of `sys` under proportional loading `F0 + λ g F1`
/// ([`crate::shakedown::shakedown_bounds`] with its default options). A bound whose status
/// is neither `ok` nor `separation_limited` is reported as missing, with the status and
/// the module's notes.
pub fn shakedown_bounds(sys: &FrictionSystem) -> Bounds {
    use crate::shakedown::{ShakedownOptions, ShakedownStatus};
    if sys.n() > MAX_N {
        return Bounds::unavailable(format!(
            "not computed for N = {} > {MAX_N} (one LP per candidate node)",
            sys.n()
        ));
    }
    let b = crate::shakedown::shakedown_bounds(sys, &ShakedownOptions::default());
    let usable = |s: ShakedownStatus| matches!(s, ShakedownStatus::Ok | ShakedownStatus::SeparationLimited);
    let name = |s: ShakedownStatus| {
        serde_json::to_value(s)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    };
    let mut note = format!(
        "lambda1: {}, lambda2: {}",
        name(b.lambda1_status),
        name(b.lambda2_status)
    );
    for n in &b.notes {
        note.push_str("; ");
        note.push_str(n);
    }
    Bounds {
        lambda1: b.lambda1.filter(|_| usable(b.lambda1_status)),
        lambda2: b.lambda2.filter(|_| usable(b.lambda2_status)),
        source: "shakedown".into(),
        note: Some(note),
    }
}

/// The interval to refine the λ grid on: `[λ1, λ2]` if known, else `[0.9, 1.1] λu` around
/// the uncoupled first-slip factor λu (Eq. 44 thresholds), else none.
pub fn refine_interval(b: &Bounds, lambda_uncoupled: Option<f64>) -> Option<(f64, f64)> {
    match (b.lambda1, b.lambda2) {
        (Some(l1), Some(l2)) if l1.is_finite() && l2.is_finite() => Some((l1.min(l2), l1.max(l2))),
        _ => lambda_uncoupled
            .filter(|l| l.is_finite() && *l > 0.0)
            .map(|l| (0.9 * l, 1.1 * l)),
    }
}
