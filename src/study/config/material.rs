//! `[material]`: the elastic constants and the plane model.

use crate::material::{Material, Plane};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// Plane model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PlaneConfig {
    /// κ = 3 − 4ν. Default.
    #[default]
    Strain,
    /// κ = (3 − ν)/(1 + ν).
    Stress,
}

/// `[material]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Shear modulus μ. Default 1; finite and > 0.
    #[serde(default = "one")]
    pub mu: f64,
    /// Poisson's ratio ν. Default 0.25; −1 < ν < 0.5.
    #[serde(default = "quarter")]
    pub nu: f64,
    /// `"strain"` (default) or `"stress"`.
    #[serde(default)]
    pub plane: PlaneConfig,
}

pub(super) fn one() -> f64 {
    1.0
}
fn quarter() -> f64 {
    0.25
}

impl Default for MaterialConfig {
    fn default() -> Self {
        MaterialConfig {
            mu: 1.0,
            nu: 0.25,
            plane: PlaneConfig::Strain,
        }
    }
}

impl MaterialConfig {
    /// The validated material.
    pub fn material(&self) -> Result<Material, StudyError> {
        let plane = match self.plane {
            PlaneConfig::Strain => Plane::Strain,
            PlaneConfig::Stress => Plane::Stress,
        };
        Material::new(self.mu, self.nu, plane).map_err(|e| StudyError::config("material", e.to_string()))
    }
}
