//! The Melan bound of one node alone and the uncoupled (crack-by-crack) bound.

use super::*;

/// The uncoupled (node-by-node Melan) bound.
#[derive(Debug, Clone, Serialize)]
pub struct UncoupledBound {
    /// `min_j λ_u,j`, or `None`.
    pub lambda: Option<f64>,
    /// The minimising node.
    pub node: Option<usize>,
    /// Status.
    pub status: ShakedownStatus,
    /// The minimising node if it is limited by `P = 0`.
    pub separation_node: Option<usize>,
}

pub(crate) use crate::uncoupled::node_bound;
pub use crate::uncoupled::{NodeBound, NodeLoad, melan_node_bound};

/// The [`NodeLoad`] of node `j` of a system.
pub(crate) fn system_node_load(sys: &FrictionSystem, j: usize) -> NodeLoad {
    let n = sys.n();
    NodeLoad {
        p0: sys.mean_load[n + j],
        p1: sys.amplitude[n + j],
        q1: sys.amplitude[j],
    }
}

/// `lambda_uncoupled = min_j λ_u,j` ([`melan_node_bound`] with each node's own loads).
pub fn lambda_uncoupled(sys: &FrictionSystem) -> UncoupledBound {
    uncoupled_of((0..sys.n()).map(|j| (system_node_load(sys, j), sys.friction[j])))
}

/// `min_j λ_u,j` over nodes given as `(load, friction)` in order (ties: the first node).
pub(crate) fn uncoupled_of(nodes: impl Iterator<Item = (NodeLoad, f64)>) -> UncoupledBound {
    let mut best: Option<(f64, usize, bool)> = None;
    for (j, (load, f)) in nodes.enumerate() {
        match node_bound(&load, f) {
            NodeBound::NoSafeState => {
                return UncoupledBound {
                    lambda: None,
                    node: Some(j),
                    status: ShakedownStatus::NoSafeState,
                    separation_node: None,
                };
            }
            NodeBound::Bounded { lambda, separation } => {
                if best.is_none_or(|(b, _, _)| lambda < b) {
                    best = Some((lambda, j, separation));
                }
            }
            NodeBound::Unbounded => {}
        }
    }
    match best {
        Some((l, j, sep)) => UncoupledBound {
            lambda: Some(l),
            node: Some(j),
            status: if sep {
                ShakedownStatus::SeparationLimited
            } else {
                ShakedownStatus::Ok
            },
            separation_node: sep.then_some(j),
        },
        None => UncoupledBound {
            lambda: None,
            node: None,
            status: ShakedownStatus::Unbounded,
            separation_node: None,
        },
    }
}
