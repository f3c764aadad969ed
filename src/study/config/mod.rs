//! Study configuration: the TOML file of `crackdamp study` (and the presets of
//! `crackdamp reproduce`), its defaults and its validation.
//!
//! A study is the Cartesian product of its axes (see [`super::plan`]):
//! population laws (`[[population]]`) × realisations × target interaction coefficients
//! (`sweep.interaction`, Eq. 42) × load cases (`[[load]]`) × friction coefficients
//! (`sweep.friction`) × initial-condition ensembles (`[[initial]]`) × load factors λ
//! (`sweep.lambda`, `sweep.lambda_ranges`, `sweep.lambda_refine`).
//!
//! Every field's doc states its default and valid range; [`StudyConfig::validate`] repeats
//! the range in its message and names the field by its TOML path
//! (`population[0].mean_a`, `sweep.friction[2]`, …). Unknown keys are rejected by the
//! parser (`deny_unknown_fields`), so a misspelt key is an error, not a silent default.

mod initial;
mod load;
mod material;
mod model;
mod output;
mod population;
mod sweep;

pub use initial::*;
pub use load::*;
pub use material::*;
pub use model::*;
pub use output::*;
pub use population::*;
pub use sweep::*;

use super::StudyError;
use crate::population::DEFAULT_SEED;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The whole study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Name, used in figure titles and the composite figure's file name. Default `"study"`;
    /// 1–64 characters from `A–Z a–z 0–9 _ - .`.
    #[serde(default = "default_name")]
    pub name: String,
    /// Master seed. Realisation `r` of a population is drawn with seed `seed + r`
    /// (wrapping) unless the population lists its own `seeds`; initial-condition samples use
    /// seeds derived from it ([`super::seeds`]). Default 20110101.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Crack model of every cycle run (and of the shakedown bounds): `"first-order"`
    /// (default, the paper's) or `"galerkin"` (modes per crack, friction at points;
    /// [`model`](self::crack_model)). The trace figures (`state_maps`, `dissipation_map`,
    /// `loops`) need the first-order model.
    #[serde(default, skip_serializing_if = "ModelName::is_first_order")]
    pub model: ModelName,
    /// Modes per crack of `model = "galerkin"`: a number 1..=256 or `"auto"` (default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes: Option<ModesConfig>,
    /// Target of `modes = "auto"`, relative to each crack's isolated response; in (0, 1),
    /// default 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode_tol: Option<f64>,
    /// Run every point in both models: the starts in `model`, and again in the other one
    /// (the higher-order model with `modes`, `mode_tol`; [`super::point::ComparedRun`]).
    /// The tables, the summary and the figures then carry the first-order value, the
    /// converged value and their relative difference
    /// ([`crate::models::relative_difference`]). Default `false`.
    #[serde(default, skip_serializing_if = "is_false")]
    pub compare_models: bool,
    /// Material. Default μ = 1, ν = 0.25, plane strain.
    #[serde(default)]
    pub material: MaterialConfig,
    /// Crack population laws (`[[population]]`, at least one).
    #[serde(default)]
    pub population: Vec<PopulationConfig>,
    /// Load cases (`[[load]]`, at least one).
    #[serde(default)]
    pub load: Vec<LoadConfig>,
    /// Sweep axes.
    pub sweep: SweepConfig,
    /// Initial-condition ensembles (`[[initial]]`). Default: one ensemble with the zero
    /// start only.
    #[serde(default = "default_initial")]
    pub initial: Vec<InitialConfig>,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverConfig,
    /// Outputs (area for damping measures, figures).
    #[serde(default)]
    pub output: OutputConfig,
}

fn default_name() -> String {
    "study".into()
}
fn default_seed() -> u64 {
    DEFAULT_SEED
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn default_initial() -> Vec<InitialConfig> {
    vec![InitialConfig::default()]
}

pub(crate) fn positive(field: &str, x: f64) -> Result<(), StudyError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(StudyError::config(
            field,
            format!("must be finite and > 0, got {x}"),
        ))
    }
}

pub(crate) fn non_negative(field: &str, x: f64) -> Result<(), StudyError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(StudyError::config(
            field,
            format!("must be finite and ≥ 0, got {x}"),
        ))
    }
}

pub(crate) fn finite3(field: &str, s: &[f64; 3]) -> Result<(), StudyError> {
    if let Some(k) = s.iter().position(|x| !x.is_finite()) {
        return Err(StudyError::config(
            field,
            format!("component {k} of [Sxx, Sxy, Syy] is not finite ({})", s[k]),
        ));
    }
    Ok(())
}

impl StudyConfig {
    /// Parse TOML text (no validation; see [`Self::validate`]). `origin` names the file in
    /// messages.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self, StudyError> {
        toml::from_str(text).map_err(|e| StudyError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Read, parse and validate a TOML file; relative crack-file paths are resolved
    /// against the file's directory.
    pub fn read(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut c = Self::from_toml(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        for p in &mut c.population {
            if let Some(f) = &p.file
                && f.is_relative()
            {
                p.file = Some(dir.join(f));
            }
        }
        c.validate()?;
        Ok(c)
    }

    /// The config as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a study config always serialises to TOML")
    }

    /// Check every field against its documented range; the error names the field.
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.name.is_empty()
            || self.name.len() > 64
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(StudyError::config(
                "name",
                format!(
                    "must be 1–64 characters from A–Z a–z 0–9 _ - . (it names files), got {:?}",
                    self.name
                ),
            ));
        }
        self.material.material()?;
        self.crack_model()?;
        let s = &self.sweep;
        if !(1..=1_000_000).contains(&s.realisations) {
            return Err(StudyError::config(
                "sweep.realisations",
                format!("must satisfy 1 ≤ realisations ≤ 10⁶, got {}", s.realisations),
            ));
        }
        if self.population.is_empty() {
            return Err(StudyError::config(
                "population",
                "at least one [[population]] table is needed",
            ));
        }
        for (i, p) in self.population.iter().enumerate() {
            p.validate(i, s.realisations)?;
        }
        if self.load.is_empty() {
            return Err(StudyError::config(
                "load",
                "at least one [[load]] table is needed",
            ));
        }
        for (i, l) in self.load.iter().enumerate() {
            l.validate(i)?;
        }
        s.validate()?;
        validate_initial(&self.initial)?;
        self.solver.validate()?;
        let proportional = self.load.first().is_some_and(|l| l.s1.is_some());
        let figures = self.figures();
        if !self.model.is_first_order()
            && let Some(f) = figures.iter().find(|f| {
                matches!(
                    f,
                    FigureKind::StateMaps | FigureKind::DissipationMap | FigureKind::Loops
                )
            })
        {
            return Err(StudyError::config(
                "model",
                format!(
                    "the figure {} traces the first-order model's cycle and is not available with \
                     model = \"galerkin\"; drop it from output.figures",
                    toml::Value::try_from(f).map_or_else(|_| format!("{f:?}"), |v| v.to_string())
                ),
            ));
        }
        self.output.validate(&figures, proportional)?;
        self.check_size()
    }

    /// The crack model of the keys `model`, `modes`, `mode_tol` ([`crack_model`]).
    pub fn crack_model(&self) -> Result<crate::galerkin::CrackModel, StudyError> {
        self.model_of(self.model)
    }

    /// The other model of `compare_models = true` (`None` without it): the first-order
    /// model when `model = "galerkin"`, else the higher-order one with `modes`, `mode_tol`.
    pub fn compared_model(&self) -> Option<ModelName> {
        self.compare_models.then_some(match self.model {
            ModelName::FirstOrder => ModelName::Galerkin,
            ModelName::Galerkin => ModelName::FirstOrder,
        })
    }

    /// The crack model `name` with this study's `modes`, `mode_tol` (which belong to the
    /// higher-order model whichever of the two is `model`).
    pub fn model_of(&self, name: ModelName) -> Result<crate::galerkin::CrackModel, StudyError> {
        let galerkin_keys = self.model == ModelName::Galerkin || self.compare_models;
        if !galerkin_keys {
            return crack_model(self.model, self.modes.as_ref(), self.mode_tol);
        }
        let model = crack_model(ModelName::Galerkin, self.modes.as_ref(), self.mode_tol)?;
        Ok(match name {
            ModelName::FirstOrder => crate::galerkin::CrackModel::FirstOrder,
            ModelName::Galerkin => model,
        })
    }

    /// Upper bounds on the number of points and of starts of the sweep (before the λ
    /// lists are built; as floats, since the product of the axes may overflow).
    pub fn size_bounds(&self) -> (f64, f64) {
        let s = &self.sweep;
        let per_population: f64 = self
            .population
            .iter()
            .map(|p| {
                if p.file.is_some() {
                    1.0
                } else {
                    s.realisations as f64
                }
            })
            .sum();
        let systems = per_population
            * (s.interaction.len().max(1) as f64)
            * self.load.len() as f64
            * s.friction.len() as f64;
        let lambdas = s.lambda.len() as f64
            + s.lambda_ranges.iter().map(|r| r.count as f64).sum::<f64>()
            + s.lambda_refine.map_or(0.0, |r| r.points as f64);
        let points = systems * self.initial.len() as f64 * lambdas;
        let starts = systems * lambdas * self.initial.iter().map(|e| e.starts as f64).sum::<f64>();
        (points, starts)
    }

    /// Refuse sweeps larger than [`super::budget::MAX_POINTS`] points or
    /// [`super::budget::MAX_STARTS`] starts.
    fn check_size(&self) -> Result<(), StudyError> {
        use super::budget::{MAX_POINTS, MAX_STARTS};
        let (points, starts) = self.size_bounds();
        if points > MAX_POINTS || starts > MAX_STARTS {
            return Err(StudyError::config(
                "sweep",
                format!(
                    "the sweep has up to {points:.3e} points and {starts:.3e} starts (limits {MAX_POINTS:.0e} and \
                     {MAX_STARTS:.0e}): at ~1 ms a start that is {:.1e} CPU-hours at the very least; shrink it",
                    starts * 1e-3 / 3600.0
                ),
            ));
        }
        Ok(())
    }

    /// The figures to draw (`output.figures`, or the automatic choice).
    pub fn figures(&self) -> Vec<FigureKind> {
        if let Some(f) = &self.output.figures {
            return f.clone();
        }
        let s = &self.sweep;
        let many_lambda = s.lambda.len() + s.lambda_ranges.iter().map(|r| r.count).sum::<usize>() > 1
            || s.lambda_refine.is_some();
        let mut f = Vec::new();
        if many_lambda {
            f.extend([FigureKind::WLambda, FigureKind::Beta]);
        }
        if s.interaction.len() > 1 {
            f.push(FigureKind::RatioInteraction);
        }
        f.push(FigureKind::CrackMap);
        f
    }
}
