//! Settings of the dense bounds: the LP method and the pivot cap.

use super::*;

/// Which LP method computes the bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LpMethod {
    /// Dense dual simplex (from an interior-point or fixed-point crash basis): vertex-exact,
    /// fast. Default.
    #[default]
    Simplex,
    /// clarabel's interior-point method, polished to a vertex where possible. Slow for
    /// large N (dense KKT); used as an independent check.
    InteriorPoint,
}

/// Settings of [`shakedown_bounds`].
#[derive(Debug, Clone)]
pub struct ShakedownOptions {
    /// Compute λ1 (one LP per candidate node). Default `true`.
    pub lambda1: bool,
    /// LP method. Default [`LpMethod::Simplex`].
    pub method: LpMethod,
    /// Pivot cap per simplex LP; `0` (default) means `20 (N + 1) + 1000`. Any value ≥ 0.
    pub max_pivots: usize,
}

impl Default for ShakedownOptions {
    fn default() -> Self {
        ShakedownOptions {
            lambda1: true,
            method: LpMethod::Simplex,
            max_pivots: 0,
        }
    }
}

/// Which stiffness model computes the bounds ([`bounds`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelChoice {
    /// By [`crate::solver::auto::choose_bounds_model`]: dense up to
    /// [`crate::solver::auto::BOUNDS_DENSE_MAX_N`] cracks, large-N above. Default.
    #[default]
    Auto,
    /// The dense symmetric stiffness: λ1, λ2 (vertex-exact) and the uncoupled bound.
    Dense,
    /// The sparse operator (exact near pairs, Eq. 39 far field): λ1 and λ2 with their
    /// certified brackets and the uncoupled bound.
    LargeN,
}

impl std::str::FromStr for ModelChoice {
    type Err = InputError;

    /// `auto`, `dense` or `large-n` (also `large_n`).
    fn from_str(s: &str) -> Result<Self, InputError> {
        match s {
            "auto" => Ok(ModelChoice::Auto),
            "dense" => Ok(ModelChoice::Dense),
            "large-n" | "large_n" => Ok(ModelChoice::LargeN),
            _ => Err(InputError::invalid(
                "model",
                format!("must be auto, dense or large-n, got `{s}`"),
            )),
        }
    }
}

/// Default [`Lambda2Options::gap`](large_n::Lambda2Options::gap) of the large-N λ2 in
/// [`BoundsOptions`]: stop once the certified bracket is narrower than this (relative).
pub const DEFAULT_LARGE_N_GAP: f64 = 1e-4;

/// Settings of [`bounds`].
#[derive(Debug, Clone)]
pub struct BoundsOptions {
    /// The model. Default [`ModelChoice::Auto`].
    pub model: ModelChoice,
    /// Settings of the dense bounds. Default [`ShakedownOptions::default`].
    pub dense: ShakedownOptions,
    /// Settings of the large-N λ2. Default [`large_n::Lambda2Options::default`] with
    /// `gap` = [`DEFAULT_LARGE_N_GAP`].
    pub large_n: large_n::Lambda2Options,
    /// Settings of the large-N λ1 (computed when `dense.lambda1` is set, as for the dense
    /// model). Default [`large_n::Lambda1Options::default`].
    pub large_n_lambda1: large_n::Lambda1Options,
}

impl Default for BoundsOptions {
    fn default() -> Self {
        BoundsOptions {
            model: ModelChoice::Auto,
            dense: ShakedownOptions::default(),
            large_n: large_n::Lambda2Options {
                gap: DEFAULT_LARGE_N_GAP,
                ..Default::default()
            },
            large_n_lambda1: large_n::Lambda1Options::default(),
        }
    }
}

/// The problem of [`bounds`].
#[derive(Debug, Clone, Copy)]
pub enum BoundsProblem<'a> {
    /// A crack set with its material, load case and crack interaction.
    Cracks {
        /// The cracks.
        set: &'a CrackSet,
        /// The material.
        material: &'a Material,
        /// Friction, `S0`, `S1`, `p0`.
        case: &'a LoadCase,
        /// Crack interaction (the large-N model needs [`Coupling::Full`]).
        coupling: Coupling,
    },
    /// A discrete system (its loads are part of it); dense model only.
    System(&'a FrictionSystem),
}
