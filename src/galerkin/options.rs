//! The choice of crack model and its settings.

use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// Default convergence target of `--modes auto`: the mean jumps of every crack are
/// converged to this fraction of the crack's isolated response.
pub const DEFAULT_MODE_TOL: f64 = 1e-6;

/// How the traction of one crack's mode is projected on another crack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    /// Work-conjugate projection on the receiving crack's modes (symmetric by
    /// reciprocity). Default.
    #[default]
    Galerkin,
    /// Unweighted averages of the traction on the receiving crack (Kachanov's average
    /// tractions): with one mode per crack it is exactly the first-order model.
    Moment,
}

/// How many modes each crack carries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeChoice {
    /// The same `M ≥ 1` for every crack.
    Fixed(usize),
    /// `M_j` per crack from its neighbours' distance and size, so that the mean jumps are
    /// converged to `tol` relative to the crack's isolated response.
    Auto {
        /// Relative convergence target (default [`DEFAULT_MODE_TOL`]).
        tol: f64,
    },
}

impl Default for ModeChoice {
    fn default() -> Self {
        ModeChoice::Auto {
            tol: DEFAULT_MODE_TOL,
        }
    }
}

/// Settings of the higher-order model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GalerkinOptions {
    /// Modes per crack.
    pub modes: ModeChoice,
    /// Projection of tractions on modes.
    pub projection: Projection,
}

/// Largest number of modes per crack accepted (`--modes`).
pub const MAX_MODES: usize = 256;

impl GalerkinOptions {
    /// Check the settings; errors name the field (`modes`, `mode_tol`).
    pub fn validate(&self) -> Result<(), InputError> {
        match self.modes {
            ModeChoice::Fixed(m) if m == 0 || m > MAX_MODES => Err(InputError::invalid(
                "modes",
                format!("must be between 1 and {MAX_MODES} (or `auto`), got {m}"),
            )),
            ModeChoice::Auto { tol } if !(tol.is_finite() && tol > 0.0 && tol < 1.0) => Err(
                InputError::invalid("mode_tol", format!("must be in (0, 1), got {tol}")),
            ),
            _ => Ok(()),
        }
    }
}

/// The crack model: the paper's first-order model or the converging higher-order one.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrackModel {
    /// Kachanov's first-order model (one node per crack). Default.
    #[default]
    FirstOrder,
    /// Modes per crack and friction at points ([`crate::galerkin`]).
    Galerkin(GalerkinOptions),
}

impl CrackModel {
    /// `first-order` or `galerkin`.
    pub fn name(&self) -> &'static str {
        match self {
            CrackModel::FirstOrder => "first-order",
            CrackModel::Galerkin(_) => "galerkin",
        }
    }
}
