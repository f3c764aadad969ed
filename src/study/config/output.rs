//! `[output]`: the area for damping measures and the figures to draw.

use super::{non_negative, positive};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// Figures a study can draw (`output.figures`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FigureKind {
    /// W* against λ: min and max over the starts, the uncoupled Eq. (44) curve, λ1, λ2.
    WLambda,
    /// W* against λ zoomed on [λ1, λ2] (Fig. 3c).
    Zoom,
    /// β (fraction of cracks that slip or open in the steady cycle) against λ (Fig. 3b).
    Beta,
    /// W / W_uncoupled against λ, one curve per realisation (Fig. 6).
    RatioLambda,
    /// W / W_uncoupled against I with the I² fit (Fig. 5).
    RatioInteraction,
    /// Crack map of realisation 0 (Figs. 2, 4).
    CrackMap,
    /// Crack maps coloured by state (stick, slip, open) at `output.state_maps`.
    StateMaps,
    /// Crack map coloured by each crack's dissipation per cycle at `output.dissipation_lambda`.
    DissipationMap,
    /// Hysteresis loops at `output.loops`.
    Loops,
}

impl FigureKind {
    /// File stem (without directory) of the figure.
    pub fn stem(self) -> &'static str {
        match self {
            FigureKind::WLambda => "w_lambda",
            FigureKind::Zoom => "w_lambda_zoom",
            FigureKind::Beta => "beta_lambda",
            FigureKind::RatioLambda => "ratio_lambda",
            FigureKind::RatioInteraction => "ratio_interaction",
            FigureKind::CrackMap => "crack_map",
            FigureKind::StateMaps => "crack_states",
            FigureKind::DissipationMap => "crack_dissipation",
            FigureKind::Loops => "loop",
        }
    }
}

/// Which leg of the cycle a state map refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Leg {
    /// Unloading, g: 1 → −1. Default.
    #[default]
    Down,
    /// Reloading, g: −1 → 1.
    Up,
}

/// A crack-state map: the state of every crack at load factor `lambda`, cycle coordinate
/// `g` on `leg` of the steady cycle (zero start, first system of the study).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateMapConfig {
    /// Load factor; finite and ≥ 0.
    pub lambda: f64,
    /// Cycle coordinate; −1 ≤ g ≤ 1.
    pub g: f64,
    /// `"down"` (default) or `"up"`.
    #[serde(default)]
    pub leg: Leg,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Area of the region for W per unit area and the loss factor, overriding the
    /// population's. Default none; finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
    /// Figures to draw. Default (absent): W* and β against λ when there are several λ,
    /// the ratio against I when there are several I, and the crack map. `[]`: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub figures: Option<Vec<FigureKind>>,
    /// Figures combined, in this order, into one multi-panel figure `<name>.png`
    /// (each must also be in `figures`). Default none.
    #[serde(default)]
    pub panels: Vec<FigureKind>,
    /// State maps to draw (`state_maps` figure).
    #[serde(default)]
    pub state_maps: Vec<StateMapConfig>,
    /// Load factors of the hysteresis loops (`loops` figure); each finite and > 0.
    #[serde(default)]
    pub loops: Vec<f64>,
    /// Load factor of the dissipation map. Default: the largest λ of the study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dissipation_lambda: Option<f64>,
    /// Target I whose realisation 0 is drawn in the crack map. Default: the first target
    /// (or the population as generated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_interaction: Option<f64>,
    /// Largest λ of the linear-axis panel of the ratio-against-λ figure (the second
    /// panel shows all λ against log₁₀ λ). Default: all λ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio_lambda_max: Option<f64>,
}

impl OutputConfig {
    /// Check the outputs against their documented ranges (the error names the field);
    /// `figures` are the figures to draw, `proportional` whether load 0 is proportional.
    pub(super) fn validate(&self, figures: &[FigureKind], proportional: bool) -> Result<(), StudyError> {
        let o = self;
        if let Some(a) = o.area {
            positive("output.area", a)?;
        }
        for (k, p) in o.panels.iter().enumerate() {
            if matches!(
                p,
                FigureKind::CrackMap | FigureKind::StateMaps | FigureKind::DissipationMap | FigureKind::Loops
            ) {
                return Err(StudyError::config(
                    format!("output.panels[{k}]"),
                    "panels can be w_lambda, zoom, beta, ratio_lambda or ratio_interaction",
                ));
            }
            if !figures.contains(p) {
                return Err(StudyError::config(
                    format!("output.panels[{k}]"),
                    format!("figure `{}` is not in output.figures", p.stem()),
                ));
            }
        }
        for (k, m) in o.state_maps.iter().enumerate() {
            non_negative(&format!("output.state_maps[{k}].lambda"), m.lambda)?;
            if !(m.g.is_finite() && (-1.0..=1.0).contains(&m.g)) {
                return Err(StudyError::config(
                    format!("output.state_maps[{k}].g"),
                    format!("must satisfy −1 ≤ g ≤ 1, got {}", m.g),
                ));
            }
        }
        for (k, l) in o.loops.iter().enumerate() {
            positive(&format!("output.loops[{k}]"), *l)?;
        }
        if let Some(l) = o.dissipation_lambda {
            positive("output.dissipation_lambda", l)?;
        }
        if let Some(i) = o.map_interaction {
            positive("output.map_interaction", i)?;
        }
        if let Some(l) = o.ratio_lambda_max {
            positive("output.ratio_lambda_max", l)?;
        }
        if !proportional && (figures.contains(&FigureKind::Loops) || figures.contains(&FigureKind::StateMaps))
        {
            return Err(StudyError::config(
                "output.figures",
                "loops and state maps need load[0] to be proportional (`s1`, not `path`)",
            ));
        }
        Ok(())
    }
}
