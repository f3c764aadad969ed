//! `[[population]]`: a random crack population law or a crack file.

use super::*;
use crate::error::InputError;
use crate::population::{Centres, DEFAULT_MAX_ATTEMPTS, Orientation, PopulationSpec, SizeLaw};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Orientation law of a generated population.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationKind {
    /// φ uniform on [0, π).
    Uniform,
    /// Every crack at `angle` (radians).
    Fixed,
}

/// Semi-length law of a generated population (each has mean `mean_a`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SizeKind {
    /// a = ā.
    Fixed,
    /// a uniform on [ā(1 − spread), ā(1 + spread)].
    Uniform,
    /// Log-normal with coefficient of variation `size_cv`.
    Lognormal,
    /// p(a) ∝ a^(−α) on [a_lo, ratio a_lo].
    PowerLaw,
}

/// Centre process of a generated population.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentresKind {
    /// Independent uniform centres.
    Uniform,
    /// Thomas cluster process (Gaussian offsets).
    Thomas,
    /// Matérn cluster process (offsets uniform in a disc).
    Matern,
}

/// `[[population]]`: a random population law ([`crate::population`]) or a fixed crack
/// file. Generator fields left out take the defaults of [`PopulationSpec`] (N = 100,
/// ā = 0.01, unit box, uniform orientation, uniform sizes with spread 0.5, uniform centres,
/// gap 0); they may not be combined with `file`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PopulationConfig {
    /// Label for tables and legends. Default `"population <index>"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// A crack CSV (header `x,y,a,phi`) instead of a random law; relative to the config
    /// file's directory. A file population has one realisation (index 0), whatever
    /// `sweep.realisations` is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Number of cracks N. Default 100; 1 ≤ n ≤ 10⁸.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<usize>,
    /// Mean semi-length ā (Eq. 43). Default 0.01; finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_a: Option<f64>,
    /// Box width for the centres. Default 1; finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Box height. Default 1; finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// `"uniform"` (default) or `"fixed"` (with `angle`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationKind>,
    /// Fixed angle in radians (only with `orientation = "fixed"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// `"fixed"`, `"uniform"` (default), `"lognormal"` or `"power_law"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_law: Option<SizeKind>,
    /// Relative half-width of the uniform size law. Default 0.5; 0 ≤ spread < 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_spread: Option<f64>,
    /// Coefficient of variation of the log-normal law. Default 0.5; 0 < cv ≤ 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_cv: Option<f64>,
    /// Power-law exponent α. Default 2; −10 ≤ α ≤ 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_alpha: Option<f64>,
    /// Power-law bounds ratio a_hi/a_lo. Default 10; 1 < ratio ≤ 10¹².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_ratio: Option<f64>,
    /// `"uniform"` (default), `"thomas"` or `"matern"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centres: Option<CentresKind>,
    /// Number of cluster parents (cluster processes). Default 10; ≥ 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster_parents: Option<usize>,
    /// Cluster radius (cluster processes). Default 0.05; finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster_radius: Option<f64>,
    /// Minimum segment-to-segment distance at generation. Default 0; finite and ≥ 0.
    /// A positive gap leaves room to compress a population to a larger target I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// Placement attempts per crack. Default 10 000; ≥ 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_attempts: Option<u64>,
    /// Minimum segment distance kept when rescaling to a target I (Section 5.1). Default 0
    /// (cracks may come arbitrarily close but not touch); finite and ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rescale_gap: Option<f64>,
    /// Explicit realisation seeds (length `sweep.realisations`). Default: `seed + r`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<Vec<u64>>,
    /// Area of the region at the generated scale, for W per unit area and the loss factor
    /// (scaled by c² when the centres are scaled by c). Default: the box `width × height`
    /// for a random law; none for a file (then give it here or as `output.area`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
}

impl PopulationConfig {
    /// Label shown in tables.
    pub fn label_or(&self, index: usize) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| format!("population {index}"))
    }

    /// The generator spec (defaults filled in), not validated. `None` for a file.
    ///
    /// Use [`Self::generator_spec`] to also check the fields against each other.
    pub fn spec(&self) -> Option<PopulationSpec> {
        if self.file.is_some() {
            return None;
        }
        let d = PopulationSpec::default();
        let orientation = match self.orientation.unwrap_or(OrientationKind::Uniform) {
            OrientationKind::Uniform => Orientation::Uniform,
            OrientationKind::Fixed => Orientation::Fixed(self.angle.unwrap_or(0.0)),
        };
        let size_law = match self.size_law.unwrap_or(SizeKind::Uniform) {
            SizeKind::Fixed => SizeLaw::Fixed,
            SizeKind::Uniform => SizeLaw::Uniform {
                spread: self.size_spread.unwrap_or(0.5),
            },
            SizeKind::Lognormal => SizeLaw::LogNormal {
                cv: self.size_cv.unwrap_or(0.5),
            },
            SizeKind::PowerLaw => SizeLaw::PowerLaw {
                alpha: self.size_alpha.unwrap_or(2.0),
                ratio: self.size_ratio.unwrap_or(10.0),
            },
        };
        let (parents, radius) = (
            self.cluster_parents.unwrap_or(10),
            self.cluster_radius.unwrap_or(0.05),
        );
        let centres = match self.centres.unwrap_or(CentresKind::Uniform) {
            CentresKind::Uniform => Centres::Uniform,
            CentresKind::Thomas => Centres::Thomas { parents, radius },
            CentresKind::Matern => Centres::Matern { parents, radius },
        };
        Some(PopulationSpec {
            n: self.n.unwrap_or(d.n),
            mean_a: self.mean_a.unwrap_or(d.mean_a),
            width: self.width.unwrap_or(d.width),
            height: self.height.unwrap_or(d.height),
            orientation,
            size_law,
            centres,
            gap: self.gap.unwrap_or(0.0),
            max_attempts: self.max_attempts.unwrap_or(DEFAULT_MAX_ATTEMPTS),
            target_interaction: None,
        })
    }

    /// The generator spec of a random law, the one place a population is built from its
    /// options (`[[population]]` of a study and `crackdamp generate` alike): defaults
    /// filled in as [`Self::spec`] and the options checked against each other (`angle`
    /// needs `orientation = "fixed"`, each size option needs its `size_law`, the cluster
    /// options need a cluster process). The ranges are left to
    /// [`PopulationSpec::validate`]. Errors name the field (`size_cv`, `angle`,
    /// `cluster_parents`, `file` for a file population).
    pub fn generator_spec(&self) -> Result<PopulationSpec, InputError> {
        let spec = self
            .spec()
            .ok_or_else(|| InputError::invalid("file", "a crack file population has no generator"))?;
        let orientation = self.orientation.unwrap_or(OrientationKind::Uniform);
        if self.angle.is_some() && orientation != OrientationKind::Fixed {
            return Err(InputError::invalid("angle", "needs orientation = \"fixed\""));
        }
        let law = self.size_law.unwrap_or(SizeKind::Uniform);
        for (name, set, needed) in [
            ("size_spread", self.size_spread.is_some(), SizeKind::Uniform),
            ("size_cv", self.size_cv.is_some(), SizeKind::Lognormal),
            ("size_alpha", self.size_alpha.is_some(), SizeKind::PowerLaw),
            ("size_ratio", self.size_ratio.is_some(), SizeKind::PowerLaw),
        ] {
            if set && law != needed {
                return Err(InputError::invalid(
                    name,
                    format!("only applies to size_law = \"{}\"", size_kind_name(needed)),
                ));
            }
        }
        let centres = self.centres.unwrap_or(CentresKind::Uniform);
        if centres == CentresKind::Uniform
            && (self.cluster_parents.is_some() || self.cluster_radius.is_some())
        {
            return Err(InputError::invalid(
                "cluster_parents",
                "cluster options need centres = \"thomas\" or \"matern\"",
            ));
        }
        Ok(spec)
    }

    /// Minimum distance kept when rescaling to a target I.
    pub fn rescale_gap(&self) -> f64 {
        self.rescale_gap.unwrap_or(0.0)
    }

    pub(super) fn validate(&self, i: usize, realisations: usize) -> Result<(), StudyError> {
        let at = |f: &str| format!("population[{i}].{f}");
        if self.file.is_some() {
            let generator = [
                ("n", self.n.is_some()),
                ("mean_a", self.mean_a.is_some()),
                ("width", self.width.is_some()),
                ("height", self.height.is_some()),
                ("orientation", self.orientation.is_some()),
                ("angle", self.angle.is_some()),
                ("size_law", self.size_law.is_some()),
                ("size_spread", self.size_spread.is_some()),
                ("size_cv", self.size_cv.is_some()),
                ("size_alpha", self.size_alpha.is_some()),
                ("size_ratio", self.size_ratio.is_some()),
                ("centres", self.centres.is_some()),
                ("cluster_parents", self.cluster_parents.is_some()),
                ("cluster_radius", self.cluster_radius.is_some()),
                ("gap", self.gap.is_some()),
                ("max_attempts", self.max_attempts.is_some()),
                ("seeds", self.seeds.is_some()),
            ];
            if let Some((name, _)) = generator.iter().find(|(_, set)| *set) {
                return Err(StudyError::config(
                    at(name),
                    "a generator option cannot be combined with `file` (a crack file is used as it is)",
                ));
            }
        } else {
            let spec = self.generator_spec().map_err(|e| match e {
                InputError::Invalid { name, message } => StudyError::config(at(&name), message),
                e => StudyError::config(at("(generator)"), e.to_string()),
            })?;
            spec.validate()
                .map_err(|e| StudyError::config(at("(generator)"), e.to_string()))?;
            if let Some(s) = &self.seeds
                && s.len() != realisations
            {
                return Err(StudyError::config(
                    at("seeds"),
                    format!(
                        "must list one seed per realisation (sweep.realisations = {realisations}), got {}",
                        s.len()
                    ),
                ));
            }
        }
        if let Some(g) = self.rescale_gap
            && !(g.is_finite() && g >= 0.0)
        {
            return Err(StudyError::config(
                at("rescale_gap"),
                format!("must be finite and ≥ 0, got {g}"),
            ));
        }
        if let Some(a) = self.area {
            positive(&at("area"), a)?;
        }
        Ok(())
    }
}

fn size_kind_name(k: SizeKind) -> &'static str {
    match k {
        SizeKind::Fixed => "fixed",
        SizeKind::Uniform => "uniform",
        SizeKind::Lognormal => "lognormal",
        SizeKind::PowerLaw => "power_law",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The options are checked against each other with the config field named, the
    /// defaults are those of [`PopulationSpec`] and the documented ones, and a crack file
    /// has no generator.
    #[test]
    fn generator_spec_fills_defaults_and_names_the_field() {
        let d = PopulationConfig::default().generator_spec().unwrap();
        assert_eq!(d, PopulationSpec::default());
        let c = PopulationConfig {
            size_law: Some(SizeKind::PowerLaw),
            size_alpha: Some(1.5),
            centres: Some(CentresKind::Matern),
            cluster_parents: Some(4),
            ..Default::default()
        };
        let s = c.generator_spec().unwrap();
        assert_eq!(
            s.size_law,
            SizeLaw::PowerLaw {
                alpha: 1.5,
                ratio: 10.0
            }
        );
        assert_eq!(
            s.centres,
            Centres::Matern {
                parents: 4,
                radius: 0.05
            }
        );
        for (c, field) in [
            (
                PopulationConfig {
                    size_cv: Some(0.3),
                    ..Default::default()
                },
                "size_cv",
            ),
            (
                PopulationConfig {
                    angle: Some(0.3),
                    ..Default::default()
                },
                "angle",
            ),
            (
                PopulationConfig {
                    cluster_radius: Some(0.1),
                    ..Default::default()
                },
                "cluster_parents",
            ),
            (
                PopulationConfig {
                    file: Some("cracks.csv".into()),
                    ..Default::default()
                },
                "file",
            ),
        ] {
            match c.generator_spec() {
                Err(InputError::Invalid { name, .. }) => assert_eq!(name, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
