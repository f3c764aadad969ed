//! `[sweep]`: the axes of the study (friction, λ, realisations, target I).

use super::{non_negative, positive};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// An evenly spaced λ range `from, from + (to − from)/(count − 1), …, to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeConfig {
    /// First value; finite and ≥ 0.
    pub from: f64,
    /// Last value; finite and ≥ `from`.
    pub to: f64,
    /// Number of values; ≥ 2 (or 1 when `from = to`).
    pub count: usize,
}

impl RangeConfig {
    /// The values (exactly `from` and `to` at the ends).
    pub fn values(&self) -> Vec<f64> {
        if self.count <= 1 {
            return vec![self.from];
        }
        let m = (self.count - 1) as f64;
        (0..self.count)
            .map(|i| {
                if i + 1 == self.count {
                    self.to
                } else {
                    // (to − from) i / m: correctly rounded when the product is exact (e.g. 3 · 24 / 60 = 1.2).
                    self.from + (self.to - self.from) * i as f64 / m
                }
            })
            .collect()
    }
}

/// Extra λ values around the shakedown bounds `[λ1, λ2]` of each system
/// ([`crate::study::bounds`]): `points` values evenly spaced on `[λ1 − m, λ2 + m]`,
/// `m = margin · max(λ2 − λ1, 0.02 λ2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineConfig {
    /// Number of extra values. Default 16; 2 ≤ points ≤ 10 000.
    #[serde(default = "sixteen")]
    pub points: usize,
    /// Relative margin. Default 0.5; finite and ≥ 0.
    #[serde(default = "half")]
    pub margin: f64,
}

fn sixteen() -> usize {
    16
}
fn half() -> f64 {
    0.5
}

/// `[sweep]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Realisations per random population law. Default 1; 1 ≤ realisations ≤ 10⁶.
    #[serde(default = "one_usize")]
    pub realisations: usize,
    /// Friction coefficients f. Required, non-empty; each finite and ≥ 0.
    pub friction: Vec<f64>,
    /// Explicit load factors λ (each finite and ≥ 0). Default none.
    #[serde(default)]
    pub lambda: Vec<f64>,
    /// Evenly spaced λ ranges. Default none. The λ list of a system is the sorted union of
    /// `lambda`, `lambda_ranges` and `lambda_refine` without repeats; it must not be empty.
    #[serde(default)]
    pub lambda_ranges: Vec<RangeConfig>,
    /// Extra λ values around the shakedown bounds of each system. Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_refine: Option<RefineConfig>,
    /// Target interaction coefficients I (Eq. 42): each realisation's centres are scaled
    /// to reach each value (Section 5.1). Default none (the populations as generated);
    /// each finite and > 0.
    #[serde(default)]
    pub interaction: Vec<f64>,
}

pub(super) fn one_usize() -> usize {
    1
}

impl SweepConfig {
    /// Check the axes against their documented ranges (the error names the field).
    pub(super) fn validate(&self) -> Result<(), StudyError> {
        let s = self;
        if s.friction.is_empty() {
            return Err(StudyError::config(
                "sweep.friction",
                "needs at least one friction coefficient",
            ));
        }
        for (k, f) in s.friction.iter().enumerate() {
            non_negative(&format!("sweep.friction[{k}]"), *f)?;
        }
        for (k, l) in s.lambda.iter().enumerate() {
            non_negative(&format!("sweep.lambda[{k}]"), *l)?;
        }
        for (k, r) in s.lambda_ranges.iter().enumerate() {
            let at = format!("sweep.lambda_ranges[{k}]");
            non_negative(&format!("{at}.from"), r.from)?;
            non_negative(&format!("{at}.to"), r.to)?;
            if r.to < r.from {
                return Err(StudyError::config(
                    format!("{at}.to"),
                    format!("must be ≥ from = {}, got {}", r.from, r.to),
                ));
            }
            if !(1..=1_000_000).contains(&r.count) || (r.count == 1 && r.to > r.from) {
                return Err(StudyError::config(
                    format!("{at}.count"),
                    format!(
                        "must satisfy 2 ≤ count ≤ 10⁶ (1 only when from = to), got {}",
                        r.count
                    ),
                ));
            }
        }
        if let Some(r) = &s.lambda_refine {
            if !(2..=10_000).contains(&r.points) {
                return Err(StudyError::config(
                    "sweep.lambda_refine.points",
                    format!("must satisfy 2 ≤ points ≤ 10 000, got {}", r.points),
                ));
            }
            non_negative("sweep.lambda_refine.margin", r.margin)?;
        }
        if s.lambda.is_empty() && s.lambda_ranges.is_empty() && s.lambda_refine.is_none() {
            return Err(StudyError::config(
                "sweep.lambda",
                "no load factors: give `lambda`, `lambda_ranges` or `lambda_refine`",
            ));
        }
        for (k, i) in s.interaction.iter().enumerate() {
            positive(&format!("sweep.interaction[{k}]"), *i)?;
        }
        Ok(())
    }
}
