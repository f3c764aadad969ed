//! Appendix A, Eq. (44): the branch and the closed-form dissipation per cycle of one
//! node, and the two load-factor thresholds of a node. O(1) per node.

use super::{CrackLoad, SingleNode};
use crate::error::InputError;
use serde::Serialize;

/// Which case of Eq. (44) (with the errata's extension) a node is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// `|P1| < P0`, `|Q1| ≤ f P0`: always closed; shakes down, `W = 0`.
    ShakedownClosed,
    /// `|P1| < P0`, `|Q1| > f P0`: always closed, slips both ways, `W > 0` (if `f > 0`).
    SlipClosed,
    /// `−|P1| < P0 ≤ |P1|`, `|Q1| ≤ f |P1|`: opens and recloses without slipping, `W = 0`.
    StickSeparating,
    /// `−|P1| < P0 ≤ |P1|`, `|Q1| > f |P1|`: opens and slips on reclosing, `W > 0` (if `f > 0`).
    SlipSeparating,
    /// `P0 + |P1| ≤ 0`: never in compression (at most touching with zero force), `W = 0`.
    AlwaysOpen,
}

impl Branch {
    /// All branches, in declaration order.
    pub const ALL: [Branch; 5] = [
        Branch::ShakedownClosed,
        Branch::SlipClosed,
        Branch::StickSeparating,
        Branch::SlipSeparating,
        Branch::AlwaysOpen,
    ];

    /// The snake_case name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Branch::ShakedownClosed => "shakedown_closed",
            Branch::SlipClosed => "slip_closed",
            Branch::StickSeparating => "stick_separating",
            Branch::SlipSeparating => "slip_separating",
            Branch::AlwaysOpen => "always_open",
        }
    }

    /// True for the two slipping branches (where `W > 0` whenever `f > 0`).
    pub fn slips(self) -> bool {
        matches!(self, Branch::SlipClosed | Branch::SlipSeparating)
    }
}

/// Eq. (44) evaluated: the dissipation per cycle and the branch it came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eq44 {
    /// Dissipation per cycle `W ≥ 0`.
    pub w: f64,
    /// The case of Eq. (44).
    pub branch: Branch,
}

/// The branch of Eq. (44) (positional form of [`SingleNode::branch`]) for friction `f`,
/// mean normal force `p0` and amplitudes
/// `p1`, `q1` (the spring does not enter). Boundaries: `|Q1| = f P0` and `|Q1| = f |P1|`
/// count as sticking (W is continuous there and zero on the line); `|P1| = P0 > 0`
/// counts as separating (the node touches zero force at one extreme; both slip formulas
/// agree there); `P0 + |P1| = 0` is always open. Inputs are not validated here (see
/// [`eq44_detail`]); NaN inputs yield an unspecified branch.
pub fn branch(f: f64, p0: f64, p1: f64, q1: f64) -> Branch {
    let (a, b) = (q1.abs(), p1.abs());
    if p0 + b <= 0.0 {
        Branch::AlwaysOpen
    } else if b < p0 {
        if a <= f * p0 {
            Branch::ShakedownClosed
        } else {
            Branch::SlipClosed
        }
    } else if a <= f * b {
        Branch::StickSeparating
    } else {
        Branch::SlipSeparating
    }
}

/// Appendix A, Eq. (44) (errata extension for `P0 ≤ 0`), positional form of
/// [`SingleNode::eq44`] (kept for existing callers; the named-field form cannot be called
/// with swapped forces): dissipation per cycle of one
/// node with bilateral forces `P = P0 + P1 g`, `Q = Q1 g` (a mean shear `Q0` does not
/// change W), spring `k`, friction `f`, `g` cycling between ±1.
///
/// The formulas are evaluated in factored form, `Q1² − f²P1² = (|Q1| − f|P1|)(|Q1| + f|P1|)`.
/// Every denominator is strictly positive inside its branch (`|Q1| > fP0 > f|P1|` on the
/// closed slip branch, `|P1| > |P0| ≥ 0` and `|Q1| > f|P1|` on the separating one), so
/// boundaries (`P1 = 0`, `Q1 = 0`, `f = 0`, the equalities) never produce NaN.
///
/// Errors: `f` not finite or `< 0`, `k` not finite or `≤ 0`, a non-finite force.
pub fn eq44_detail(f: f64, k: f64, p0: f64, p1: f64, q1: f64) -> Result<Eq44, InputError> {
    if !(f.is_finite() && f >= 0.0) {
        return Err(InputError::invalid(
            "f",
            format!("friction must be finite and ≥ 0, got {f}"),
        ));
    }
    if !(k.is_finite() && k > 0.0) {
        return Err(InputError::invalid(
            "k",
            format!("stiffness must be finite and > 0, got {k}"),
        ));
    }
    for (name, x) in [("p0", p0), ("p1", p1), ("q1", q1)] {
        if !x.is_finite() {
            return Err(InputError::invalid(name, format!("must be finite, got {x}")));
        }
    }
    let br = branch(f, p0, p1, q1);
    let (a, b) = (q1.abs(), p1.abs());
    let w = match br {
        Branch::AlwaysOpen | Branch::ShakedownClosed | Branch::StickSeparating => 0.0,
        // 4 f |Q1| (|Q1| − f P0)(P0 |Q1| − f P1²) / (k (|Q1| − f|P1|)(|Q1| + f|P1|))
        Branch::SlipClosed => {
            4.0 * f * a * (a - f * p0) * (p0 * a - f * b * b) / (k * (a - f * b) * (a + f * b))
        }
        // f |Q1| (|Q1| − f|P1|)(P0 + |P1|)² / (k |P1| (|Q1| + f|P1|))
        Branch::SlipSeparating => {
            let s = p0 + b;
            f * a * (a - f * b) * s * s / (k * b * (a + f * b))
        }
    };
    // Inside its branch every factor is ≥ 0; max(0) only removes a −0.0.
    Ok(Eq44 {
        w: w.max(0.0),
        branch: br,
    })
}

/// Eq. (44): the dissipation per cycle (see [`eq44_detail`] for the branches), positional
/// form of [`SingleNode::eq44`].
///
/// # Panics
/// If the inputs are invalid (`f < 0`, `k ≤ 0`, non-finite values); use
/// [`eq44_detail`] for a `Result`.
pub fn eq44(f: f64, k: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    match eq44_detail(f, k, p0, p1, q1) {
        Ok(e) => e.w,
        Err(e) => panic!("eq44: {e}"),
    }
}

/// One-node Melan bound, positional form of [`CrackLoad::lambda_uncoupled`] (kept for the
/// shakedown bounds): the largest load factor at which a node with mean normal force `p0` and unit-λ
/// amplitudes `p1`, `q1` stays closed and stuck throughout the cycle after shakedown
/// (Melan's theorem for one node, complete contact), delegating to
/// [`super::melan_node_bound`]: `f P0 / max(|Q1|, f |P1|)` (= `min(f P0/|Q1|, P0/|P1|)`),
/// a zero denominator giving `+∞`.
///
/// A node with `P0 ≤ 0` (open, or at zero contact force, at the mean load) gets 0: it is
/// not in complete contact even at λ = 0. With `f = 0` any shear amplitude gives 0.
/// Returns `f64::INFINITY` when `P0 > 0` and `P1 = Q1 = 0`.
pub fn node_lambda_uncoupled(f: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    use super::{NodeBound, NodeLoad};
    // The one Melan node bound; "no safe state" (P0 < 0) is 0 here, as documented above.
    match super::node_bound(&NodeLoad { p0, p1, q1 }, f) {
        NodeBound::Bounded { lambda, .. } => lambda,
        NodeBound::Unbounded => f64::INFINITY,
        NodeBound::NoSafeState => 0.0,
    }
}

/// Positional form of [`CrackLoad::lambda_zero_dissipation`]: the largest Λ such that
/// Eq. (44) gives `W = 0` for every `λ ∈ [0, Λ]`
/// (amplitudes `λ p1`, `λ q1`), in closed form:
///
/// * `f = 0`, `q1 = 0`, or `|q1| ≤ f |p1|` (the node may open but recloses without
///   slipping): `+∞`;
/// * else, `P0 > 0`: `f P0 / |q1|` (then `f P0/|q1| < P0/|p1|`, so the node is still
///   closed when it first slips);
/// * else (`P0 ≤ 0`): always open up to `λ = −P0/|p1|`, slipping on reclosing beyond
///   (`+∞` if `p1 = 0`: never in compression).
///
/// Always `≥` [`node_lambda_uncoupled`].
pub fn node_lambda_zero_dissipation(f: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    let (a, b) = (q1.abs(), p1.abs());
    if f == 0.0 || a == 0.0 || a <= f * b {
        f64::INFINITY
    } else if p0 > 0.0 {
        f * p0 / a
    } else {
        ratio(-p0, b)
    }
}

/// `num / den` with `x / 0 = +∞` (`num ≥ 0`, `den ≥ 0`).
pub(crate) fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 { f64::INFINITY } else { num / den }
}

/// Eq. (44) for validated `f ≥ 0`, `k > 0` and finite forces: the same branch
/// conditions as [`branch`] and the same numerator and denominator expressions as
/// [`eq44_detail`] (so the same bits), selected without branches where possible and with
/// a single division.
#[inline]
pub(crate) fn eq44_unchecked(f: f64, k: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    let (a, b) = (q1.abs(), p1.abs());
    // SlipClosed: 4f|Q1|(|Q1| − fP0)(P0|Q1| − fP1²) / (k(|Q1| − f|P1|)(|Q1| + f|P1|)).
    let num_c = 4.0 * f * a * (a - f * p0) * (p0 * a - f * b * b);
    let den_c = k * (a - f * b) * (a + f * b);
    // SlipSeparating: f|Q1|(|Q1| − f|P1|)(P0 + |P1|)² / (k|P1|(|Q1| + f|P1|)).
    let s = p0 + b;
    let num_s = f * a * (a - f * b) * s * s;
    let den_s = k * b * (a + f * b);
    let closed = b < p0;
    let slips = if closed {
        a > f * p0
    } else {
        p0 + b > 0.0 && a > f * b
    };
    let (num, den) = if closed { (num_c, den_c) } else { (num_s, den_s) };
    let (num, den) = if slips { (num, den) } else { (0.0, 1.0) };
    (num / den).max(0.0)
}

impl SingleNode {
    /// The branch of Eq. (44) for this node (`k`, `q0`, `v0` do not enter); see [`branch`].
    pub fn branch(&self) -> Branch {
        branch(self.f, self.p0, self.p1, self.q1)
    }

    /// Appendix A, Eq. (44): the steady dissipation per cycle of this node and its branch
    /// (`q0` and `v0` do not change it); see [`eq44_detail`] for the formulas.
    ///
    /// Errors: `f` not finite or `< 0`, `k` not finite or `≤ 0`, a non-finite force.
    pub fn eq44(&self) -> Result<Eq44, InputError> {
        eq44_detail(self.f, self.k, self.p0, self.p1, self.q1)
    }
}

impl CrackLoad {
    /// One-node Melan bound for friction `f`: `min(f P0/|Q1|, P0/|P1|)`, 0 if `P0 ≤ 0`
    /// (see [`node_lambda_uncoupled`]; `q0` does not enter).
    pub fn lambda_uncoupled(&self, f: f64) -> f64 {
        node_lambda_uncoupled(f, self.p0, self.p1, self.q1)
    }

    /// The largest Λ with `W = 0` (Eq. 44) on `[0, Λ]` for friction `f` (see
    /// [`node_lambda_zero_dissipation`]).
    pub fn lambda_zero_dissipation(&self, f: f64) -> f64 {
        node_lambda_zero_dissipation(f, self.p0, self.p1, self.q1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The paper's worked branch values: P0 = 1, P1 = 0.5, Q1 = 1, f = 0.5, k = 1 gives
    /// 4·0.5·1·0.5·(1 − 0.125)/(1 − 0.0625) = 0.875/0.9375 (hand-evaluated).
    #[test]
    fn eq44_hand_value() {
        let w = eq44(0.5, 1.0, 1.0, 0.5, 1.0);
        assert_relative_eq!(w, 0.875 / 0.9375, max_relative = 1e-15);
        assert_eq!(branch(0.5, 1.0, 0.5, 1.0), Branch::SlipClosed);
        let node = SingleNode {
            k: 1.0,
            f: 0.5,
            q0: 0.3,
            q1: 1.0,
            p0: 1.0,
            p1: 0.5,
            v0: 0.0,
        };
        assert_eq!(node.eq44().unwrap().w.to_bits(), w.to_bits());
        assert_eq!(node.branch(), Branch::SlipClosed);
    }

    /// The branch-free kernel of the streaming sum gives the same bits as Eq. (44) with
    /// its checks, on every branch and on the boundaries.
    #[test]
    fn unchecked_kernel_matches_eq44() {
        for &(f, p0, p1, q1) in &[
            (0.5, 1.0, 0.5, 1.0),
            (0.5, 1.0, 0.5, 0.2),
            (0.5, 0.5, 1.0, 2.0),
            (0.5, 0.5, 1.0, 0.3),
            (0.5, -2.0, 1.0, 2.0),
            (0.5, 1.0, 1.0, 2.0),
            (0.0, 1.0, 0.5, 1.0),
        ] {
            let w = eq44(f, 2.0, p0, p1, q1);
            assert_eq!(
                eq44_unchecked(f, 2.0, p0, p1, q1).to_bits(),
                w.to_bits(),
                "{f} {p0} {p1} {q1}"
            );
        }
    }
}
