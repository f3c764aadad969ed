//! The status vocabulary of every bound (dense and large-N) and the certificate of an LP answer.

use super::*;

/// Status of a bound (and, for [`ShakedownBounds::status`], the most severe of the three).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShakedownStatus {
    /// A complete-contact bound with no node at `P = 0`.
    Ok,
    /// The bound is reached with a node at `P = 0` (it would open just above); the value is
    /// the complete-contact number.
    SeparationLimited,
    /// No finite bound: a safe state exists for every `λ` (e.g. `F1` loads nothing).
    Unbounded,
    /// No safe state even at `λ = 0` (the mean load alone violates friction or contact).
    NoSafeState,
    /// The LP could not be solved to certified accuracy; no number is given.
    SolverFailed,
    /// Not computed (e.g. λ1 switched off).
    NotComputed,
}

impl ShakedownStatus {
    /// The status in words, as in the JSON (`ok`, `separation_limited`, `unbounded`,
    /// `no_safe_state`, `solver_failed`, `not_computed`).
    pub fn as_str(self) -> &'static str {
        match self {
            ShakedownStatus::Ok => "ok",
            ShakedownStatus::SeparationLimited => "separation_limited",
            ShakedownStatus::Unbounded => "unbounded",
            ShakedownStatus::NoSafeState => "no_safe_state",
            ShakedownStatus::SolverFailed => "solver_failed",
            ShakedownStatus::NotComputed => "not_computed",
        }
    }

    /// The more severe of `self` and `other` (failed > no safe state > unbounded >
    /// separation > ok / not computed; `self` on a tie), as [`ShakedownBounds::status`].
    pub fn worse(self, other: ShakedownStatus) -> ShakedownStatus {
        if other.severity() > self.severity() {
            other
        } else {
            self
        }
    }

    pub(crate) fn severity(self) -> u8 {
        match self {
            ShakedownStatus::Ok | ShakedownStatus::NotComputed => 0,
            ShakedownStatus::SeparationLimited => 1,
            ShakedownStatus::Unbounded => 2,
            ShakedownStatus::NoSafeState => 3,
            ShakedownStatus::SolverFailed => 4,
        }
    }
}

/// How an LP answer was certified.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LpCertificate {
    /// Method used.
    pub method: Option<LpMethod>,
    /// True if the answer is a basis vertex (both feasibilities re-checked).
    pub exact_vertex: bool,
    /// Largest constraint violation, in units of the force scale (rows normalised).
    pub primal_residual: f64,
    /// Largest negative multiplier relative to the largest multiplier (0 for a
    /// dual-feasible vertex).
    pub dual_residual: f64,
    /// Simplex pivots (basis changes that bring in a violated row).
    pub pivots: usize,
    /// Long-step flips (a node moved to its opposite face inside one ratio test).
    pub flips: usize,
    /// Interior-point iterations (of clarabel, or of the interior-point crash of λ2).
    pub ipm_iterations: usize,
    /// The certified bracket `[lower, upper]` of λ2 from the interior-point crash
    /// (a safe slip at `lower`, weak duality for `upper`), when that crash was used.
    pub ipm_bracket: Option<[f64; 2]>,
    /// True if the artificial-box start was needed (crash basis unavailable).
    pub fallback: bool,
    /// For an infeasible LP proved by a verified Farkas certificate (the interior-point
    /// fallback): the relative margin `−hᵀy / Σ|y| − BOX ‖Wᵀy‖₁ / Σ|y|` (> 0) by which the
    /// multipliers `y ≥ 0` exclude every point of the box `|x_i| ≤ BOX` (see
    /// `farkas_margin`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub farkas_margin: Option<f64>,
}

impl std::fmt::Display for ShakedownStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
