//! Isotropic linear elastic material: shear modulus `mu`, Poisson's ratio `nu`, and the
//! 2-D state (plane strain / plane stress) that fixes Kolosov's constant `kappa`.

use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// The 2-D idealisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Plane {
    /// Plane strain: `kappa = 3 - 4 nu`.
    #[default]
    Strain,
    /// Plane stress: `kappa = (3 - nu) / (1 + nu)` (errata: the paper's `1 - nu` is a slip).
    Stress,
}

/// Elastic constants. Defaults: `mu = 1`, `nu = 0.25`, plane strain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Shear modulus μ (> 0). Default 1.
    pub mu: f64,
    /// Poisson's ratio ν, `-1 < nu < 0.5`. Default 0.25.
    pub nu: f64,
    /// Plane strain or plane stress. Default plane strain.
    pub plane: Plane,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            mu: 1.0,
            nu: 0.25,
            plane: Plane::Strain,
        }
    }
}

impl Material {
    /// Validated constructor: `mu > 0` finite and `-1 < nu < 0.5`.
    pub fn new(mu: f64, nu: f64, plane: Plane) -> Result<Self, InputError> {
        if !(mu.is_finite() && mu > 0.0) {
            return Err(InputError::invalid(
                "mu",
                format!("shear modulus must satisfy 0 < mu < inf, got {mu}"),
            ));
        }
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(InputError::invalid(
                "nu",
                format!("Poisson's ratio must satisfy -1 < nu < 0.5, got {nu}"),
            ));
        }
        Ok(Material { mu, nu, plane })
    }

    /// Kolosov's constant κ (Section 2, errata).
    pub fn kappa(&self) -> f64 {
        match self.plane {
            Plane::Strain => 3.0 - 4.0 * self.nu,
            Plane::Stress => (3.0 - self.nu) / (1.0 + self.nu),
        }
    }

    /// Self-stiffness `k = A_jj = C_jj = 16 mu / (pi (kappa + 1))` (Eq. 34).
    pub fn k(&self) -> f64 {
        16.0 * self.mu / (std::f64::consts::PI * (self.kappa() + 1.0))
    }
}

impl Material {
    /// Normalised dissipation `W* = W mu / ((kappa + 1) p0² ā²)` (Section 5), as `W` times
    /// the factor `w_star(1, p0, ā)`, so that a caller scaling by that factor gets the same
    /// bits.
    pub fn w_star(&self, w: f64, p0: f64, abar: f64) -> f64 {
        w * (self.mu / ((self.kappa() + 1.0) * p0 * p0 * abar * abar))
    }
}
