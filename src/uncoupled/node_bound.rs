//! The Melan bound of one node alone (complete contact), the one implementation behind the
//! uncoupled thresholds of Appendix A and the shakedown bounds ([`crate::shakedown`]
//! re-exports it). Cost: O(1) per node.

use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// The loads of one node alone that its Melan bound depends on: the mean normal force
/// and the change of the forces per unit `g` at `λ = 1` (Eq. 40 forces of one crack, or
/// one node of a [`FrictionSystem`](crate::system::FrictionSystem)). The mean shear `Q0` and the self-stiffness do not
/// enter (module docs of [`crate::shakedown`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NodeLoad {
    /// Mean normal force `P0` (compressive positive).
    pub p0: f64,
    /// Normal-force amplitude `P1` at `λ = 1`.
    pub p1: f64,
    /// Shear-force amplitude `Q1` at `λ = 1`.
    pub q1: f64,
}

/// The bound of one node alone ([`melan_node_bound`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeBound {
    /// `P0 < 0`: the node is open at the mean load, so no state in complete contact is
    /// safe at any `λ ≥ 0` (the λ2 LP is infeasible for it).
    NoSafeState,
    /// Finite bound; `separation` if it is reached at `P = 0`.
    Bounded {
        /// `λ_u`.
        lambda: f64,
        /// True if limited by separation (`f|P1| ≥ |Q1|`, or `P0 = 0`).
        separation: bool,
    },
    /// No oscillating load on the node: any `λ` is safe.
    Unbounded,
}

/// The Melan bound of one node alone, complete contact (derivation in the module docs of
/// [`crate::shakedown`]): the largest `λ` at which a constant slip keeps the node closed
/// and stuck over the whole cycle,
///
/// ```text
/// λ_u = f P0 / max(|Q1|, f |P1|) = min(f P0/|Q1|, P0/|P1|)      (P0 ≥ 0),
/// ```
///
/// a term with a zero denominator being `+∞` ([`NodeBound::Unbounded`] if both are).
/// Frictionless nodes (`f = 0`): `0` if `Q1 ≠ 0`, else `P0/|P1|` (contact only).
///
/// The cases at the edge of contact, from the mechanics of one node:
/// - `P0 < 0`: the node is open at the mean load. No state in complete contact exists at
///   any `λ`, so the answer is [`NodeBound::NoSafeState`], not a number. (Appendix A,
///   Eq. 44, then gives `W = 0` while `λ|P1| ≤ −P0` because the crack stays open, which
///   is not shakedown in contact.)
/// - `P0 = 0`: at `λ = 0` the node is closed at zero normal force and safe; any
///   oscillating load makes it open or slip, so `λ_u = 0`, separation-limited.
///
/// For `P0 > 0` this is exactly the onset of dissipation in Eq. (44): `W = 0` for
/// `λ ≤ λ_u`, and `W > 0` just above unless the bound is separation-limited (then the node
/// opens and recloses without slip). Errors: a non-finite load or `friction < 0`.
pub fn melan_node_bound(load: &NodeLoad, friction: f64) -> Result<NodeBound, InputError> {
    let NodeLoad { p0, p1, q1 } = *load;
    for (name, x) in [("p0", p0), ("q1", q1), ("p1", p1), ("friction", friction)] {
        if !x.is_finite() {
            return Err(InputError::invalid(name, format!("must be finite, got {x}")));
        }
    }
    if friction < 0.0 {
        return Err(InputError::invalid(
            "friction",
            format!("must be ≥ 0, got {friction}"),
        ));
    }
    Ok(node_bound(load, friction))
}

/// [`melan_node_bound`] for validated inputs.
pub(crate) fn node_bound(load: &NodeLoad, f: f64) -> NodeBound {
    let NodeLoad { p0, p1, q1 } = *load;
    if p0 < 0.0 {
        return NodeBound::NoSafeState;
    }
    if f > 0.0 {
        let beta = q1.abs().max(f * p1.abs());
        if beta == 0.0 {
            return NodeBound::Unbounded;
        }
        NodeBound::Bounded {
            lambda: f * p0 / beta,
            separation: f * p1.abs() >= q1.abs() || p0 == 0.0,
        }
    } else if q1 != 0.0 {
        NodeBound::Bounded {
            lambda: 0.0,
            separation: p0 == 0.0,
        }
    } else if p1 != 0.0 {
        NodeBound::Bounded {
            lambda: p0 / p1.abs(),
            separation: true,
        }
    } else {
        NodeBound::Unbounded
    }
}
