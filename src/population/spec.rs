//! The settings of a random population: laws of orientation, size and centres, with
//! their documented ranges and [`PopulationSpec::validate`].

use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// Default seed of the CLI and of examples (the paper's year, 2011-01-01).
pub const DEFAULT_SEED: u64 = 20110101;

/// Default per-crack placement attempt budget ([`PopulationSpec::max_attempts`]).
pub const DEFAULT_MAX_ATTEMPTS: u64 = 10_000;

/// Largest accepted N (grid indices are `u32`; memory ~ 100 bytes per crack).
pub const MAX_CRACKS: usize = 100_000_000;

/// Orientation law of the cracks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// `phi` uniform on `[0, π)` (isotropic: a crack at `phi` and `phi + π` is the same).
    Uniform,
    /// Every crack at this angle (radians, finite).
    Fixed(f64),
}

/// Law of the semi-lengths `a`. Every law is parametrised so that its mean is
/// [`PopulationSpec::mean_a`] = `ā` (Eq. 43) exactly; the sample mean fluctuates about it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SizeLaw {
    /// `a = ā` for every crack.
    Fixed,
    /// `a` uniform on `[ā (1 − spread), ā (1 + spread)]`; valid `0 ≤ spread < 1`
    /// (CLI default 0.5).
    Uniform {
        /// Relative half-width `w` of the interval.
        spread: f64,
    },
    /// Log-normal with mean `ā` and coefficient of variation `cv` (std/mean):
    /// `ln a ~ Normal(μ, σ²)`, `σ² = ln(1 + cv²)`, `μ = ln ā − σ²/2`; valid `0 < cv ≤ 100`
    /// (CLI default 0.5).
    LogNormal {
        /// Coefficient of variation.
        cv: f64,
    },
    /// "Quasi-fractal" power law `p(a) ∝ a^(−α)` on `[a_lo, a_hi]` with `a_hi = ratio · a_lo`
    /// and `a_lo` chosen so that the mean is `ā` ([`power_law_bounds`](super::power_law_bounds)); `α = 1` (log-uniform)
    /// included. Valid `−10 ≤ α ≤ 10`, `1 < ratio ≤ 1e12` (CLI defaults α = 2, ratio = 10).
    PowerLaw {
        /// Exponent α.
        alpha: f64,
        /// Bounds ratio `a_hi / a_lo`.
        ratio: f64,
    },
}

/// Process of the crack centres in the box `[0, W] × [0, H]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Centres {
    /// Independent, uniform in the box (binomial process; hard-core after rejection).
    Uniform,
    /// Thomas cluster process: `parents` parent points uniform in the box; each placement
    /// attempt picks a parent uniformly at random and offsets it by independent Gaussian
    /// components of standard deviation `radius`.
    Thomas {
        /// Number of parents `K ≥ 1`.
        parents: usize,
        /// Gaussian standard deviation (> 0, finite).
        radius: f64,
    },
    /// Matérn cluster process: as Thomas, but the offset is uniform in the disc of radius
    /// `radius` about the parent.
    Matern {
        /// Number of parents `K ≥ 1`.
        parents: usize,
        /// Disc radius (> 0, finite).
        radius: f64,
    },
}

/// Everything that defines a random population; see the module doc for the algorithm.
///
/// Box-edge policy of the cluster processes: an offspring centre that falls outside the
/// box is **rejected** (redrawn, counting as one attempt), not wrapped; clusters whose
/// parent lies near an edge are truncated by it. All centres therefore lie in the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PopulationSpec {
    /// Number of cracks N. Default 100 (Section 5.1); valid `1 ≤ n ≤ 10^8`.
    pub n: usize,
    /// Mean semi-length ā (Eq. 43), the mean of the size law. Default 0.01 (Section 5.1);
    /// valid finite and > 0.
    pub mean_a: f64,
    /// Box width W (centres have `0 ≤ x < W`). Default 1; valid finite and > 0.
    pub width: f64,
    /// Box height H (centres have `0 ≤ y < H`). Default 1; valid finite and > 0.
    pub height: f64,
    /// Orientation law. Default [`Orientation::Uniform`]; a fixed angle must be finite.
    pub orientation: Orientation,
    /// Semi-length law. Default `Uniform { spread: 0.5 }` (sizes "randomly assigned",
    /// Section 5); ranges on [`SizeLaw`].
    pub size_law: SizeLaw,
    /// Centre process. Default [`Centres::Uniform`]; `parents ≥ 1`, `radius` finite > 0.
    pub centres: Centres,
    /// Minimum segment-to-segment distance between cracks (absolute length). Default 0
    /// (only intersecting or touching cracks are rejected); valid finite and ≥ 0.
    pub gap: f64,
    /// Placement attempts allowed per crack before giving up with a "density too high"
    /// error. Default 10 000 ([`DEFAULT_MAX_ATTEMPTS`]); valid ≥ 1.
    pub max_attempts: u64,
    /// If set, rescale the centres (and the box) after generation so that the interaction
    /// coefficient of Eq. (42) equals this value (Section 5.1, [`rescale_to_interaction`](super::rescale_to_interaction)).
    /// Default `None`; valid finite and > 0.
    pub target_interaction: Option<f64>,
}

impl Default for PopulationSpec {
    fn default() -> Self {
        PopulationSpec {
            n: 100,
            mean_a: 0.01,
            width: 1.0,
            height: 1.0,
            orientation: Orientation::Uniform,
            size_law: SizeLaw::Uniform { spread: 0.5 },
            centres: Centres::Uniform,
            gap: 0.0,
            max_attempts: DEFAULT_MAX_ATTEMPTS,
            target_interaction: None,
        }
    }
}

pub(super) fn positive(name: &str, x: f64) -> Result<(), InputError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(InputError::invalid(
            name,
            format!("must be finite and > 0, got {x}"),
        ))
    }
}

impl PopulationSpec {
    /// Check every field against the ranges documented on it.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(1..=MAX_CRACKS).contains(&self.n) {
            return Err(InputError::invalid(
                "n",
                format!("must satisfy 1 ≤ n ≤ {MAX_CRACKS}, got {}", self.n),
            ));
        }
        positive("mean_a", self.mean_a)?;
        positive("width", self.width)?;
        positive("height", self.height)?;
        if let Orientation::Fixed(phi) = self.orientation
            && !phi.is_finite()
        {
            return Err(InputError::invalid(
                "orientation",
                format!("a fixed angle must be finite (radians), got {phi}"),
            ));
        }
        match self.size_law {
            SizeLaw::Fixed => {}
            SizeLaw::Uniform { spread } => {
                if !(spread.is_finite() && (0.0..1.0).contains(&spread)) {
                    return Err(InputError::invalid(
                        "spread",
                        format!("must satisfy 0 ≤ spread < 1 (a on [ā(1−w), ā(1+w)]), got {spread}"),
                    ));
                }
            }
            SizeLaw::LogNormal { cv } => {
                if !(cv.is_finite() && cv > 0.0 && cv <= 100.0) {
                    return Err(InputError::invalid(
                        "cv",
                        format!("must satisfy 0 < cv ≤ 100, got {cv}"),
                    ));
                }
            }
            SizeLaw::PowerLaw { alpha, ratio } => {
                if !(alpha.is_finite() && (-10.0..=10.0).contains(&alpha)) {
                    return Err(InputError::invalid(
                        "alpha",
                        format!("must satisfy −10 ≤ α ≤ 10, got {alpha}"),
                    ));
                }
                if !(ratio.is_finite() && ratio > 1.0 && ratio <= 1e12) {
                    return Err(InputError::invalid(
                        "ratio",
                        format!("must satisfy 1 < ratio ≤ 1e12, got {ratio}"),
                    ));
                }
            }
        }
        match self.centres {
            Centres::Uniform => {}
            Centres::Thomas { parents, radius } | Centres::Matern { parents, radius } => {
                if !(1..=MAX_CRACKS).contains(&parents) {
                    return Err(InputError::invalid(
                        "parents",
                        format!("must satisfy 1 ≤ parents ≤ {MAX_CRACKS}, got {parents}"),
                    ));
                }
                positive("radius", radius)?;
            }
        }
        if !(self.gap.is_finite() && self.gap >= 0.0) {
            return Err(InputError::invalid(
                "gap",
                format!("must be finite and ≥ 0, got {}", self.gap),
            ));
        }
        if self.max_attempts < 1 {
            return Err(InputError::invalid("max_attempts", "must be ≥ 1, got 0"));
        }
        if let Some(t) = self.target_interaction {
            positive("target_interaction", t)?;
        }
        Ok(())
    }
}
