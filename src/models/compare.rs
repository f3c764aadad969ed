//! The first-order model's error on a result: a value of the first-order model against the
//! same value of the converged higher-order model.
//!
//! - [`relative_difference`]: the rule, `(first − converged) / |converged|`.
//! - [`ModelSelection`]: which model a run reports and whether the other one is computed
//!   too (`model`, `modes`, `mode_tol`, `compare_models`).
//! - [`ModelComparison`]: the `compare_models` object of a cycle (W, W*, β) or of the
//!   shakedown bounds (λ1, λ2): both values, their relative difference, both statuses,
//!   and a note when the compared run has no guaranteed answer.
//! - [`ElasticComparison`]: the `compare` object of an elastic solve (mean jumps relative
//!   to each crack's isolated response, compliance relative to its largest entry).
//!
//! Cost: the comparison itself is O(N); the compared run costs what a run of that model costs.

use super::ElasticReport;
use crate::galerkin::{CrackFraction, CrackLevelCycle, CrackModel, GalerkinOptions, ModeChoice};
use crate::geometry::CrackSet;
use crate::loading::Stress;
use crate::material::Material;
use crate::shakedown::ShakedownBounds;
use crate::solver::cycle::CycleResult;
use serde::Serialize;
use std::collections::BTreeMap;

/// The `definition` of every [`ModelComparison`].
pub const RELATIVE_DIFFERENCE_DEFINITION: &str =
    "relative_difference = (first_order - galerkin) / |galerkin|; null if undefined";

/// The `note` of a [`ModelComparison`] whose compared cycle is not guaranteed.
pub const COMPARED_NOT_GUARANTEED: &str = "the compared run has no guaranteed steady state (see its status)";

/// `(first − converged) / |converged|`, or `None` when it is undefined (both zero, or a
/// missing value); `Some(0)` when both are exactly equal.
pub fn relative_difference(first: Option<f64>, converged: Option<f64>) -> Option<f64> {
    let (a, b) = (first?, converged?);
    #[allow(clippy::float_cmp)]
    if a == b {
        return Some(0.0);
    }
    if b == 0.0 {
        return None;
    }
    Some((a - b) / b.abs())
}

/// The mode count of the higher-order model written as text (the `--modes` option): a
/// whole number (`M` on every crack) or `auto` (any case; surrounding blanks ignored), with
/// `mode_tol` the target of `auto`. `None` if the text is neither; the range of `M` is
/// checked by [`GalerkinOptions::validate`].
pub fn parse_modes(text: &str, mode_tol: f64) -> Option<ModeChoice> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("auto") {
        return Some(ModeChoice::Auto { tol: mode_tol });
    }
    t.parse().ok().map(ModeChoice::Fixed)
}

/// The crack model a run reports, and whether the other model is computed and compared.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModelSelection {
    /// The model whose values are the result.
    pub model: CrackModel,
    /// Settings of the higher-order model when it is the compared one (`model` first-order
    /// with `compare_models`); with `model` galerkin its own settings are used.
    pub galerkin: GalerkinOptions,
    /// Also compute the other model and report both values.
    pub compare_models: bool,
}

impl ModelSelection {
    /// The other model, when `compare_models`.
    pub fn compared(&self) -> Option<CrackModel> {
        self.compare_models.then_some(match self.model {
            CrackModel::FirstOrder => CrackModel::Galerkin(self.galerkin),
            CrackModel::Galerkin(_) => CrackModel::FirstOrder,
        })
    }

    /// True if the higher-order model runs (as the result or as the compared model).
    pub fn needs_galerkin(&self) -> bool {
        self.compare_models || matches!(self.model, CrackModel::Galerkin(_))
    }

    /// The settings of the higher-order model whenever it runs.
    pub fn galerkin_options(&self) -> GalerkinOptions {
        match self.model {
            CrackModel::Galerkin(o) => o,
            CrackModel::FirstOrder => self.galerkin,
        }
    }
}

/// One model's side of a [`ModelComparison`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparedModel {
    /// The compared values by name (`W`, `W_star`, `beta`, or `lambda1`, `lambda2`).
    #[serde(flatten)]
    pub values: BTreeMap<String, Option<f64>>,
    /// The run's status (as its result serialises it).
    pub status: serde_json::Value,
    /// Modes per crack (the higher-order side only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<Vec<usize>>,
    /// Cracks with partial slip in the steady cycle (a higher-order cycle only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub partial_slip_cracks: Option<Vec<CrackFraction>>,
}

/// The `compare_models` object: each value of the first-order model and of the
/// higher-order model, their [`relative_difference`], and a note when the compared run
/// (the one that is not the result) has no guaranteed answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelComparison {
    /// The first-order model's values.
    pub first_order: ComparedModel,
    /// The higher-order model's values.
    pub galerkin: ComparedModel,
    /// `(first_order − galerkin) / |galerkin|` per value (`None` if undefined).
    pub relative_difference: BTreeMap<String, Option<f64>>,
    /// [`RELATIVE_DIFFERENCE_DEFINITION`].
    pub definition: &'static str,
    /// [`COMPARED_NOT_GUARANTEED`] when the compared cycle is not guaranteed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<&'static str>,
}

/// A compared value: its name, the first-order value, the higher-order value.
type NamedPair<'a> = (&'a str, Option<f64>, Option<f64>);

/// A run's status as its result serialises it.
fn status_value(s: impl Serialize) -> serde_json::Value {
    serde_json::to_value(s).expect("statuses serialise")
}

impl ModelComparison {
    /// Both sides from `(name, first-order value, higher-order value)` triples and the statuses.
    fn from_values(
        values: &[NamedPair<'_>],
        first_order_status: serde_json::Value,
        galerkin_status: serde_json::Value,
    ) -> Self {
        let side = |pick: fn(&NamedPair<'_>) -> Option<f64>, status| ComparedModel {
            values: values.iter().map(|v| (v.0.to_string(), pick(v))).collect(),
            status,
            modes: None,
            partial_slip_cracks: None,
        };
        ModelComparison {
            first_order: side(|v| v.1, first_order_status),
            galerkin: side(|v| v.2, galerkin_status),
            relative_difference: values
                .iter()
                .map(|(k, a, b)| (k.to_string(), relative_difference(*a, *b)))
                .collect(),
            definition: RELATIVE_DIFFERENCE_DEFINITION,
            note: None,
        }
    }

    /// [`ModelComparison::cycle`] of the run of the selected model `primary` (`main`) and
    /// the run of the other model (`other`), each with its crack-level report when it is
    /// the higher-order model's (`None` for the first-order run): the pair is put in
    /// (first-order, higher-order) order here, so callers need not.
    ///
    /// # Panics
    /// If the higher-order run of the pair has no report (a caller's bug).
    pub fn cycle_of_runs(
        primary: &CrackModel,
        main: (&CycleResult, Option<&CrackLevelCycle>),
        other: (&CycleResult, Option<&CrackLevelCycle>),
        w_star_factor: Option<f64>,
    ) -> Self {
        let (fo, g) = match primary {
            CrackModel::FirstOrder => (main, other),
            CrackModel::Galerkin(_) => (other, main),
        };
        let report = g.1.expect("the higher-order run has its crack-level report");
        Self::cycle(fo.0, g.0, report, w_star_factor, primary)
    }

    /// W, W* and β of a cycle run on both models: `first_order` on the first-order system,
    /// `galerkin` on the higher-order node system with its crack-level report `report`
    /// (β at crack level); `w_star_factor` is `W*/W` of the crack set (None for none).
    /// `primary` is the model whose run is the result: the note is set when the OTHER run
    /// did not converge or has unverified rate problems.
    pub fn cycle(
        first_order: &CycleResult,
        galerkin: &CycleResult,
        report: &CrackLevelCycle,
        w_star_factor: Option<f64>,
        primary: &CrackModel,
    ) -> Self {
        let w_star = |r: &CycleResult| match (r.w, w_star_factor) {
            (Some(w), Some(c)) => Some(w * c),
            _ => None,
        };
        let mut c = Self::from_values(
            &[
                ("W", first_order.w, galerkin.w),
                ("W_star", w_star(first_order), w_star(galerkin)),
                ("beta", Some(first_order.beta), Some(report.beta)),
            ],
            status_value(first_order.status),
            status_value(galerkin.status),
        );
        c.galerkin.modes = Some(report.modes.clone());
        c.galerkin.partial_slip_cracks = Some(report.partial_slip_cracks.clone());
        let compared = match primary {
            CrackModel::FirstOrder => galerkin,
            CrackModel::Galerkin(_) => first_order,
        };
        if !compared.converged || compared.unverified_events > 0 {
            c.note = Some(COMPARED_NOT_GUARANTEED);
        }
        c
    }

    /// λ1 and λ2 of the shakedown bounds of both models (`modes`: the higher-order
    /// model's modes per crack). A bound that could not be certified shows in its side's
    /// status (`solver_failed`).
    pub fn shakedown(first_order: &ShakedownBounds, galerkin: &ShakedownBounds, modes: &[usize]) -> Self {
        let mut c = Self::from_values(
            &[
                ("lambda1", first_order.lambda1, galerkin.lambda1),
                ("lambda2", first_order.lambda2, galerkin.lambda2),
            ],
            status_value(first_order.status),
            status_value(galerkin.status),
        );
        c.galerkin.modes = Some(modes.to_vec());
        c
    }

    /// False when the compared run has no guaranteed answer (the note is set).
    pub fn compared_guaranteed(&self) -> bool {
        self.note.is_none()
    }
}

/// First-order against converged values of one mean jump per crack.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpComparison {
    /// The first-order model's values.
    pub first_order: Vec<f64>,
    /// The higher-order model's values.
    pub converged: Vec<f64>,
    /// `(first_order − converged) / (2 a_j |S| / k)` per crack (0 for a zero stress).
    pub diff_over_isolated: Vec<f64>,
}

/// First-order against converged compliance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplianceComparison {
    /// The first-order model's compliance.
    pub first_order: [[f64; 3]; 3],
    /// The higher-order model's compliance.
    pub converged: [[f64; 3]; 3],
    /// `(first_order − converged)` over the largest `|converged|` entry (0 if all zero).
    pub rel_diff: [[f64; 3]; 3],
}

/// The `compare` object of an elastic solve on both models.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticComparison {
    /// Mean slips.
    pub v: JumpComparison,
    /// Mean openings.
    pub w: JumpComparison,
    /// The higher-order model's modes per crack.
    pub modes: Option<Vec<usize>>,
    /// The compliances, when both solves computed one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compliance: Option<ComplianceComparison>,
}

/// The largest principal stress magnitude of `s`.
fn stress_scale(s: &Stress) -> f64 {
    let c = 0.5 * (s.sxx + s.syy);
    let r = (0.25 * (s.sxx - s.syy).powi(2) + s.sxy * s.sxy).sqrt();
    (c + r).abs().max((c - r).abs())
}

impl ElasticComparison {
    /// Compare the first-order solve `fo` with the converged solve `conv` of `set` under
    /// stress `s`: jump differences relative to each crack's isolated response
    /// `2 a_j |S| / k` (`|S|` the largest principal stress magnitude, `k` of Eq. 34), the
    /// compliance difference relative to the converged compliance's largest entry.
    pub fn new(set: &CrackSet, mat: &Material, s: &Stress, fo: &ElasticReport, conv: &ElasticReport) -> Self {
        let scale = stress_scale(s);
        let iso: Vec<f64> = set.cracks().iter().map(|c| 2.0 * c.a * scale / mat.k()).collect();
        let jumps = |x: &[f64], y: &[f64]| JumpComparison {
            first_order: x.to_vec(),
            converged: y.to_vec(),
            diff_over_isolated: x
                .iter()
                .zip(y)
                .zip(&iso)
                .map(|((a, b), i)| if *i > 0.0 { (a - b) / i } else { 0.0 })
                .collect(),
        };
        let compliance = match (fo.compliance, conv.compliance) {
            (Some(a), Some(b)) => {
                let m = b.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                let mut d = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        d[i][j] = if m > 0.0 { (a[i][j] - b[i][j]) / m } else { 0.0 };
                    }
                }
                Some(ComplianceComparison {
                    first_order: a,
                    converged: b,
                    rel_diff: d,
                })
            }
            _ => None,
        };
        ElasticComparison {
            v: jumps(&fo.v, &conv.v),
            w: jumps(&fo.w, &conv.w),
            modes: conv.modes.clone(),
            compliance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_difference_cases() {
        assert_eq!(
            relative_difference(Some(1.1), Some(1.0)),
            Some(0.10000000000000009)
        );
        assert_eq!(
            relative_difference(Some(-0.9), Some(-1.0)),
            Some(0.09999999999999998)
        );
        assert_eq!(relative_difference(Some(0.0), Some(0.0)), Some(0.0));
        assert_eq!(relative_difference(Some(1.0), Some(0.0)), None);
        assert_eq!(relative_difference(None, Some(1.0)), None);
    }

    #[test]
    fn modes_text() {
        assert_eq!(parse_modes(" Auto ", 1e-4), Some(ModeChoice::Auto { tol: 1e-4 }));
        assert_eq!(parse_modes("3", 1e-6), Some(ModeChoice::Fixed(3)));
        // 0 parses; its range is GalerkinOptions::validate's to refuse.
        assert_eq!(parse_modes("0", 1e-6), Some(ModeChoice::Fixed(0)));
        assert_eq!(parse_modes("-1", 1e-6), None);
        assert_eq!(parse_modes("x", 1e-6), None);
    }

    #[test]
    fn selection_compares_the_other_model() {
        let g = GalerkinOptions {
            modes: ModeChoice::Fixed(2),
            ..Default::default()
        };
        let s = ModelSelection {
            model: CrackModel::FirstOrder,
            galerkin: g,
            compare_models: true,
        };
        assert_eq!(s.compared(), Some(CrackModel::Galerkin(g)));
        assert!(s.needs_galerkin());
        let s = ModelSelection {
            model: CrackModel::Galerkin(g),
            galerkin: GalerkinOptions::default(),
            compare_models: true,
        };
        assert_eq!(s.compared(), Some(CrackModel::FirstOrder));
        assert_eq!(s.galerkin_options(), g);
        let s = ModelSelection::default();
        assert_eq!(s.compared(), None);
        assert!(!s.needs_galerkin());
    }

    /// The serialised object has the keys the CLI prints (sorted by serde_json's map).
    #[test]
    fn comparison_keys() {
        let c = ModelComparison::from_values(
            &[("lambda1", Some(1.1), Some(1.0)), ("lambda2", None, Some(2.0))],
            serde_json::json!("ok"),
            serde_json::json!("ok"),
        );
        let v = serde_json::to_value(&c).unwrap();
        assert_eq!(
            v["first_order"],
            serde_json::json!({"lambda1": 1.1, "lambda2": null, "status": "ok"})
        );
        assert_eq!(
            v["relative_difference"]["lambda1"],
            serde_json::json!(0.10000000000000009)
        );
        assert!(v["relative_difference"]["lambda2"].is_null());
        assert!(v.get("note").is_none());
        assert_eq!(v["definition"], RELATIVE_DIFFERENCE_DEFINITION);
    }
}
