//! Shakedown bounds of a crack set on either crack model, with the comparison of the two:
//! the first-order bounds ([`bounds`] on the cracks, or on their dense system when the
//! empirical check needs it), the higher-order bounds (the dense bounds of the node system
//! of [`GalerkinSystem`], the stiffness model chosen on the NODE count: the sparse operator
//! carries no modes, so it is refused), and [`ModelComparison::shakedown`] when both run.
//! The CLI's `shakedown` and the Python package call [`crack_model_bounds`] and print.

use crate::error::InputError;
use crate::galerkin::{CrackModel, GalerkinSystem};
use crate::geometry::CrackSet;
use crate::loading::LoadCase;
use crate::material::Material;
use crate::models::{ModelComparison, ModelSelection};
use crate::shakedown::{
    BoundsOptions, BoundsProblem, ModelChoice, ShakedownBounds, bounds, check_dense_memory, choose_model,
};
use crate::solver::auto::BoundsModel;
use crate::system::{Coupling, FrictionSystem};
use serde::Serialize;

/// The stiffness-model settings of the bounds: the method choice and the sparse operator's
/// accuracy `eps` and bracket width `gap` (`None`: the defaults of [`BoundsOptions`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessSettings {
    /// Dense, large-N, or chosen by size ([`choose_model`]).
    pub choice: ModelChoice,
    /// Accuracy of the sparse operator (large-N only).
    pub eps: Option<f64>,
    /// Relative width at which the certified λ2 bracket stops (large-N only).
    pub gap: Option<f64>,
}

impl StiffnessSettings {
    /// The options of [`bounds`] on stiffness model `model`. `eps` and `gap` belong to the
    /// sparse operator: given with the dense model they are refused (field `eps` or `gap`
    /// against `method`); `eps` must be finite and > 0, and both pass
    /// [`crate::shakedown::large_n::Lambda2Options::validate`].
    pub fn options(&self, model: BoundsModel) -> Result<BoundsOptions, InputError> {
        let mut opts = BoundsOptions {
            model: self.choice,
            ..Default::default()
        };
        if model == BoundsModel::Dense {
            if let Some(name) = [("eps", self.eps), ("gap", self.gap)]
                .iter()
                .find_map(|(n, v)| v.is_some().then_some(*n))
            {
                return Err(InputError::Conflict {
                    name: name.into(),
                    other: "method".into(),
                    reason: "eps and gap belong to the sparse operator's lambda2; they apply only with the \
                             large-n method (or auto above 2000 cracks)"
                        .into(),
                });
            }
            return Ok(opts);
        }
        if let Some(e) = self.eps {
            if !(e.is_finite() && e > 0.0) {
                return Err(InputError::invalid(
                    "eps",
                    format!("must be finite and > 0, got {e}"),
                ));
            }
            opts.large_n.eps = e;
        }
        if let Some(g) = self.gap {
            opts.large_n.gap = g;
        }
        opts.large_n.validate()?;
        Ok(opts)
    }
}

/// A crack-set shakedown problem: cracks, material, load case and coupling.
#[derive(Debug, Clone, Copy)]
pub struct CrackBoundsProblem<'a> {
    /// The cracks.
    pub set: &'a CrackSet,
    /// Elastic constants.
    pub material: &'a Material,
    /// Friction and loads.
    pub case: &'a LoadCase,
    /// Crack interaction.
    pub coupling: Coupling,
}

/// The node system of a higher-order result, as reported beside its bounds.
#[derive(Debug, Clone, Serialize)]
pub struct NodeSystemFields {
    /// Always `"galerkin"`.
    pub model: &'static str,
    /// Modes per crack (crack order).
    pub modes: Vec<usize>,
    /// Number of friction nodes (Σ modes).
    pub nodes: usize,
    /// The crack of each node (0-based).
    pub node_crack: Vec<usize>,
}

/// The bounds of [`crack_model_bounds`].
#[derive(Debug, Clone)]
pub struct CrackModelBounds {
    /// The bounds of the selected model.
    pub bounds: ShakedownBounds,
    /// The dense system the empirical check runs on (the first-order system when the check
    /// was asked for, the node system of a higher-order result); `None` otherwise.
    pub system: Option<FrictionSystem>,
    /// The node system's fields when the result is the higher-order model's.
    pub galerkin: Option<NodeSystemFields>,
    /// The other model's bounds, when compared.
    pub compared: Option<ShakedownBounds>,
    /// Both models' λ1, λ2 and their relative difference, when compared.
    pub comparison: Option<ModelComparison>,
}

/// The first-order bounds of `p` (and its dense system when `verify`).
fn first_order(
    p: &CrackBoundsProblem<'_>,
    s: &StiffnessSettings,
    verify: bool,
) -> Result<(ShakedownBounds, Option<FrictionSystem>), InputError> {
    let choice = choose_model(p.set.len(), s.choice);
    let opts = s.options(choice.model)?;
    if !verify {
        let problem = BoundsProblem::Cracks {
            set: p.set,
            material: p.material,
            case: p.case,
            coupling: p.coupling,
        };
        return Ok((bounds(problem, &opts)?, None));
    }
    if choice.model == BoundsModel::LargeN {
        return Err(InputError::Conflict {
            name: "verify".into(),
            other: "method".into(),
            reason: format!(
                "the empirical check runs the dense evolution and is available with the dense model only \
                 (N ≤ 2000 or the dense method); this run uses the sparse operator ({})",
                choice.reason
            ),
        });
    }
    // The evolution needs the system: built once for the bounds and the check.
    check_dense_memory(p.set.len())?;
    let sys = FrictionSystem::from_load_case(p.set, p.material, p.case, p.coupling)?;
    let mut b = bounds(BoundsProblem::System(&sys), &opts)?;
    b.method_reason = choice.reason;
    Ok((b, Some(sys)))
}

/// The higher-order bounds of `p`: the dense bounds of its node system.
fn higher_order(
    p: &CrackBoundsProblem<'_>,
    s: &StiffnessSettings,
    sel: &ModelSelection,
) -> Result<(ShakedownBounds, GalerkinSystem), InputError> {
    if s.choice == ModelChoice::LargeN {
        return Err(InputError::invalid(
            "method",
            "large-n cannot run the higher-order model (model = galerkin, or its comparison by compare_models; the \
             sparse operator carries one node per crack); use dense or auto",
        ));
    }
    let gs = GalerkinSystem::from_load_case(p.set, p.material, p.case, &sel.galerkin_options(), p.coupling)?;
    let choice = choose_model(gs.n_nodes(), s.choice);
    if choice.model == BoundsModel::LargeN {
        return Err(InputError::invalid(
            "method",
            format!(
                "auto chose the sparse operator for {} nodes ({}), which cannot run the higher-order model (model = \
                 galerkin); use dense or fewer modes",
                gs.n_nodes(),
                choice.reason
            ),
        ));
    }
    let mut b = bounds(BoundsProblem::System(&gs.system), &s.options(BoundsModel::Dense)?)?;
    b.method_reason = format!(
        "{} (the higher-order model's {} nodes)",
        choice.reason,
        gs.n_nodes()
    );
    Ok((b, gs))
}

/// Shakedown bounds λ1 ≤ λ2 of the crack-set problem `p` on the crack model of `sel`, with
/// the other model's bounds and the comparison when `sel.compare_models`; `verify` asks for
/// the dense system the empirical check ([`crate::shakedown::verify_checks`]) runs on. A bound the
/// solver could not certify is in the status of its [`ShakedownBounds`], not an error.
pub fn crack_model_bounds(
    p: &CrackBoundsProblem<'_>,
    s: &StiffnessSettings,
    sel: &ModelSelection,
    verify: bool,
) -> Result<CrackModelBounds, InputError> {
    match sel.model {
        CrackModel::FirstOrder => {
            let compared = match sel.compare_models {
                true => Some(higher_order(p, s, sel)?),
                false => None,
            };
            let (b, system) = first_order(p, s, verify)?;
            let comparison = compared
                .as_ref()
                .map(|(g, gs)| ModelComparison::shakedown(&b, g, gs.layout.all_modes()));
            Ok(CrackModelBounds {
                bounds: b,
                system,
                galerkin: None,
                compared: compared.map(|(g, _)| g),
                comparison,
            })
        }
        CrackModel::Galerkin(_) => {
            let compared = match sel.compare_models {
                true => Some(first_order(p, s, false)?.0),
                false => None,
            };
            let (b, gs) = higher_order(p, s, sel)?;
            let comparison = compared
                .as_ref()
                .map(|fo| ModelComparison::shakedown(fo, &b, gs.layout.all_modes()));
            Ok(CrackModelBounds {
                galerkin: Some(NodeSystemFields {
                    model: "galerkin",
                    modes: gs.layout.all_modes().to_vec(),
                    nodes: gs.n_nodes(),
                    node_crack: gs.node_crack.clone(),
                }),
                bounds: b,
                system: Some(gs.system),
                compared,
                comparison,
            })
        }
    }
}
