//! The crack model of a study's cycle runs: the top-level keys `model`, `modes` and
//! `mode_tol` (the study spelling of `--model`, `--modes`, `--mode-tol`).
//!
//! ```toml
//! model = "galerkin"   # or "first-order" (default)
//! modes = "auto"       # or a number of modes per crack, 1 ≤ M ≤ 256 (galerkin only)
//! mode_tol = 1e-6      # target of modes = "auto" (galerkin only)
//! compare_models = true # also run every point in the other model
//! ```
//!
//! `modes` and `mode_tol` set the higher-order model: they need `model = "galerkin"` or
//! `compare_models = true` (which runs the higher-order model beside the first-order one).

use super::super::StudyError;
use crate::galerkin::{CrackModel, DEFAULT_MODE_TOL, GalerkinOptions, MAX_MODES, ModeChoice, Projection};
use serde::{Deserialize, Serialize};

/// `model`: the crack model of every cycle run of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelName {
    /// Kachanov's first-order model, one node per crack (the paper's). Default.
    #[default]
    FirstOrder,
    /// The higher-order model of [`crate::galerkin`]: modes per crack, friction at points.
    Galerkin,
}

impl ModelName {
    /// Whether this is the default (first-order) model (for `skip_serializing_if`).
    pub fn is_first_order(&self) -> bool {
        *self == ModelName::FirstOrder
    }
}

/// `modes`: a number of modes for every crack, or `"auto"`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ModesConfig {
    /// The same number `M` on every crack.
    Count(usize),
    /// A name; only `"auto"` is valid (per crack from its neighbours, to `mode_tol`).
    Name(String),
}

/// The crack model of the keys `model`, `modes`, `mode_tol` (module doc); errors name the
/// key. `modes` and `mode_tol` need `model = "galerkin"`, `mode_tol` needs `modes = "auto"`
/// (or no `modes`, whose default is `"auto"`).
pub fn crack_model(
    model: ModelName,
    modes: Option<&ModesConfig>,
    mode_tol: Option<f64>,
) -> Result<CrackModel, StudyError> {
    if model == ModelName::FirstOrder {
        if modes.is_some() {
            return Err(StudyError::config(
                "modes",
                "needs model = \"galerkin\" or compare_models = true",
            ));
        }
        if mode_tol.is_some() {
            return Err(StudyError::config(
                "mode_tol",
                "needs model = \"galerkin\" or compare_models = true",
            ));
        }
        return Ok(CrackModel::FirstOrder);
    }
    let tol = mode_tol.unwrap_or(DEFAULT_MODE_TOL);
    if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
        return Err(StudyError::config(
            "mode_tol",
            format!("must be in (0, 1), got {tol}"),
        ));
    }
    let choice = match modes {
        None => ModeChoice::Auto { tol },
        Some(ModesConfig::Name(s)) if s == "auto" => ModeChoice::Auto { tol },
        Some(ModesConfig::Name(s)) => {
            return Err(StudyError::config(
                "modes",
                format!("must be \"auto\" or a number 1..={MAX_MODES}, got {s:?}"),
            ));
        }
        Some(ModesConfig::Count(m)) => {
            if !(1..=MAX_MODES).contains(m) {
                return Err(StudyError::config(
                    "modes",
                    format!("must be \"auto\" or a number 1..={MAX_MODES}, got {m}"),
                ));
            }
            if mode_tol.is_some() {
                return Err(StudyError::config(
                    "mode_tol",
                    "applies to modes = \"auto\" only (modes is a fixed number here)",
                ));
            }
            ModeChoice::Fixed(*m)
        }
    };
    Ok(CrackModel::Galerkin(GalerkinOptions {
        modes: choice,
        projection: Projection::Galerkin,
    }))
}
