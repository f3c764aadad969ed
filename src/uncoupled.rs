//! The uncoupled solution: every crack is a single frictional node with its own spring
//! `k = C_jj` (Appendix A), its dissipation per cycle in closed form (Eq. 44, with the
//! errata's extension to `P0 ≤ 0`), the sums over a crack set, and an exact single-node
//! quasi-static solver that proves Eq. (44) independently.
//!
//! # One node (Appendix A)
//! With the project's sign conventions (errata; laws (15)–(20)) a node has slip `v`,
//! opening `w` and forces
//!
//! ```text
//! Q = Q0 + Q1 g + k v,   P = P0 + P1 g + k w,   g cycling  0 → 1 → −1 → 1 → …
//! ```
//!
//! `Q0 + Q1 g`, `P0 + P1 g` are the bilateral forces (`Q^w`, `P^w` of Eq. 40; P
//! compressive positive), `k` the self-stiffness (`A_jj = C_jj`, Eq. 34), `f` the
//! friction coefficient. Symbols: `p0, p1, q1, q0` in code are `P0, P1, Q1, Q0`; `f` is
//! the paper's `f`; `w` (the energy) is the paper's `W`. A mean shear `Q0` only shifts
//! the slip `v` by `−Q0/k` once the node has slipped or opened, so it does not change
//! the dissipation per cycle. Eq. (44), written with `|P1|`, `|Q1|` (the paper derives
//! it for `P1, Q1 > 0` and extends it by symmetry `g → −g`, `v → −v`):
//!
//! ```text
//! W = 0                                                   P0 + |P1| ≤ 0            (always open)
//!   = 0                                                   |P1| < P0, |Q1| ≤ f P0   (shakedown)
//!   = 4f|Q1|(|Q1| − fP0)(P0|Q1| − fP1²) / (k(Q1² − f²P1²)) |P1| < P0, |Q1| > f P0   (slip, closed)
//!   = 0                                                   |P1| ≥ P0, |Q1| ≤ f|P1|  (opens, sticks)
//!   = f|Q1|(|Q1| − f|P1|)(P0 + |P1|)² / (k|P1|(|Q1| + f|P1|)) |P1| ≥ P0, |Q1| > f|P1|  (opens, slips)
//! ```
//!
//! (the separation branches hold for `−|P1| < P0 ≤ |P1|`, errata). At `|P1| = P0` the
//! two slip formulas agree, so the choice of branch on that line does not matter.
//!
//! # Crack sets
//! Crack `j` under `S(t) = p0 (S0 + λ g(t) S1)` has `P0_j = P^w_j(p0 S0)`,
//! `P1_j = λ P^w_j(p0 S1)`, `Q1_j = λ Q^w_j(p0 S1)` (Eq. 40) and `k = C_jj = mat.k()`;
//! ignoring crack interaction (`B = 0`, and also `A`, `C` off-diagonal) the total is
//! `W = Σ_j W_j` and `W* = W μ / ((κ + 1) p0² ā²)` (Eq. 43, errata).
//!
//! # Roles
//! *Problem*: [`SingleNode`] (one node) or a crack set + material + loads
//! ([`dissipation`]). *Closed form*: [`eq44`], [`eq44_detail`]. *Algorithm*:
//! [`single_node`] (event-driven, exact up to round-off), settings
//! [`SingleNodeSettings`]. *Results*: [`SingleNodeResult`] (with a [`SingleNodeStatus`]
//! and a trace of [`NodeEvent`]s), [`UncoupledResult`].

use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{Stress, crack_forces};
use crate::material::Material;
use crate::solver::NodeState;
use rayon::prelude::*;
use serde::Serialize;

// ---------------------------------------------------------------------------------------
// Eq. (44)
// ---------------------------------------------------------------------------------------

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

/// The branch of Eq. (44) for friction `f`, mean normal force `p0` and amplitudes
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

/// Appendix A, Eq. (44) (errata extension for `P0 ≤ 0`): dissipation per cycle of one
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
    for (name, x) in [("P0", p0), ("P1", p1), ("Q1", q1)] {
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

/// Eq. (44): the dissipation per cycle (see [`eq44_detail`] for the branches).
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

/// The largest load factor at which a node with mean normal force `p0` and unit-λ
/// amplitudes `p1`, `q1` stays closed and stuck throughout the cycle after shakedown
/// (Melan's theorem for one node, complete contact): `min(f P0/|Q1|, P0/|P1|)`, a term
/// with a zero denominator being `+∞`.
///
/// A node with `P0 ≤ 0` (open, or at zero contact force, at the mean load) gets 0: it is
/// not in complete contact even at λ = 0. With `f = 0` any shear amplitude gives 0.
/// Returns `f64::INFINITY` when `P0 > 0` and `P1 = Q1 = 0`.
pub fn node_lambda_uncoupled(f: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    if p0 <= 0.0 {
        return 0.0;
    }
    ratio(f * p0, q1.abs()).min(ratio(p0, p1.abs()))
}

/// The largest Λ such that Eq. (44) gives `W = 0` for every `λ ∈ [0, Λ]`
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
fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 { f64::INFINITY } else { num / den }
}

// ---------------------------------------------------------------------------------------
// Crack sums
// ---------------------------------------------------------------------------------------

/// Bilateral forces of one crack (Eq. 40) under `p0 S0` (mean) and `p0 S1` (amplitude at
/// λ = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrackLoad {
    /// Mean shear `Q^w_j(p0 S0)` (does not affect W).
    pub q0: f64,
    /// Mean normal force `P^w_j(p0 S0)` (compressive positive).
    pub p0: f64,
    /// Shear amplitude at λ = 1, `Q^w_j(p0 S1)`.
    pub q1: f64,
    /// Normal amplitude at λ = 1, `P^w_j(p0 S1)`.
    pub p1: f64,
}

/// Eq. (40) forces of every crack: mean `p0 S0`, amplitude `p0 S1` (λ = 1).
pub fn crack_loads(set: &CrackSet, s0: &Stress, s1: &Stress, p0: f64) -> Vec<CrackLoad> {
    let (m, a) = (s0.scaled(p0), s1.scaled(p0));
    set.cracks()
        .iter()
        .map(|c| {
            let (q0, pm) = crack_forces(c, &m);
            let (q1, p1) = crack_forces(c, &a);
            CrackLoad { q0, p0: pm, q1, p1 }
        })
        .collect()
}

/// The uncoupled dissipation of a crack set and its two load-factor thresholds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UncoupledResult {
    /// Total dissipation per cycle `W = Σ_j W_j` (compensated summation in crack order).
    pub w_total: f64,
    /// `W* = W μ / ((κ + 1) p0² ā²)`.
    pub w_star: f64,
    /// `W_j` of every crack (Eq. 44), in input order.
    pub per_crack: Vec<f64>,
    /// The branch of Eq. (44) of every crack at the requested λ.
    pub branches: Vec<Branch>,
    /// `min_j` [`node_lambda_uncoupled`]: the largest λ at which every crack alone can
    /// stay closed and stuck (Melan crack by crack, complete contact). `None` = +∞.
    pub lambda_uncoupled: Option<f64>,
    /// A crack (0-based, the first one) that attains `lambda_uncoupled`.
    pub lambda_uncoupled_crack: Option<usize>,
    /// `min_j` [`node_lambda_zero_dissipation`]: the largest λ with `W = 0` on `[0, λ]`.
    /// `None` = +∞.
    pub lambda_zero_dissipation: Option<f64>,
    /// A crack (0-based, the first one) that attains `lambda_zero_dissipation`.
    pub lambda_zero_dissipation_crack: Option<usize>,
    /// Plain-language notes: why a threshold is infinite (`None`) or zero.
    pub notes: Vec<String>,
}

/// Per-crack work is done in parallel above this many cracks (results do not depend on it).
const PAR_MIN_LEN: usize = 2048;

/// Validate `f ≥ 0`, `λ ≥ 0` (finite) and `p0 > 0` (finite), naming the CLI option.
fn check_load_parameters(f: f64, lambda: f64, p0: f64) -> Result<(), InputError> {
    crate::loading::check_friction_and_scale(f, p0)?;
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(InputError::invalid(
            "--lambda",
            format!("must be finite and ≥ 0, got {lambda}"),
        ));
    }
    Ok(())
}

/// Uncoupled dissipation of a crack set under `S(t) = p0 (S0 + λ g(t) S1)`, `g` cycling
/// between ±1: per crack Eq. (44) with `k = C_jj = mat.k()`, `P0 = P^w_j(p0 S0)`,
/// `P1 = λ P^w_j(p0 S1)`, `Q1 = λ Q^w_j(p0 S1)` (Eq. 40), summed over cracks, plus the
/// thresholds [`node_lambda_uncoupled`] and [`node_lambda_zero_dissipation`] minimised
/// over cracks (both independent of λ, p0 and the material).
///
/// Per-crack values are computed in parallel into a vector and summed sequentially in
/// crack order, so the result is identical for any number of threads.
///
/// Errors: `f` or `λ` not finite or negative, `p0` not finite or `≤ 0`.
pub fn dissipation(
    set: &CrackSet,
    mat: &Material,
    f: f64,
    s0: &Stress,
    s1: &Stress,
    lambda: f64,
    p0: f64,
) -> Result<UncoupledResult, InputError> {
    check_load_parameters(f, lambda, p0)?;
    let k = mat.k();
    let loads = crack_loads(set, s0, s1, p0);
    // (W_j, branch, λu_j, λz_j), one per crack, in order.
    let per: Vec<(Eq44, f64, f64)> = loads
        .par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|l| {
            let e = eq44_detail(f, k, l.p0, lambda * l.p1, lambda * l.q1)
                .expect("validated f, k > 0 and finite Eq. (40) forces");
            (
                e,
                node_lambda_uncoupled(f, l.p0, l.p1, l.q1),
                node_lambda_zero_dissipation(f, l.p0, l.p1, l.q1),
            )
        })
        .collect();
    let per_crack: Vec<f64> = per.iter().map(|(e, _, _)| e.w).collect();
    let branches: Vec<Branch> = per.iter().map(|(e, _, _)| e.branch).collect();
    let w_total = neumaier_sum(&per_crack);
    let abar = set.mean_a();
    let w_star = w_total * mat.mu / ((mat.kappa() + 1.0) * p0 * p0 * abar * abar);

    let argmin = |sel: &dyn Fn(&(Eq44, f64, f64)) -> f64| -> (f64, Option<usize>) {
        let mut best = (f64::INFINITY, None);
        for (j, x) in per.iter().enumerate() {
            let v = sel(x);
            if v < best.0 {
                best = (v, Some(j));
            }
        }
        best
    };
    let (lu, lu_crack) = argmin(&|x| x.1);
    let (lz, lz_crack) = argmin(&|x| x.2);

    let mut notes = Vec::new();
    let n_open_mean = loads.iter().filter(|l| l.p0 <= 0.0).count();
    if lu.is_infinite() {
        notes.push(
            "lambda_uncoupled is infinite (null): S1 induces no force on any crack (Q1_j = P1_j = 0 for \
             all j) and every crack is in compression at the mean load, so every crack stays closed and \
             stuck for every lambda"
                .to_string(),
        );
    } else if lu == 0.0 && n_open_mean == 0 {
        notes.push(
            "lambda_uncoupled = 0: f = 0 and some crack has a shear amplitude, so it slips at every lambda > 0 \
             (without dissipating)"
                .to_string(),
        );
    } else if n_open_mean > 0 {
        notes.push(format!(
            "lambda_uncoupled = 0: {n_open_mean} crack(s) (first: {}) have P0 <= 0 (open or at zero \
             contact force at the mean load), so complete contact fails at every lambda",
            loads.iter().position(|l| l.p0 <= 0.0).expect("counted above")
        ));
    }
    if lz.is_infinite() {
        if f == 0.0 {
            notes.push(
                "lambda_zero_dissipation is infinite (null): f = 0, frictionless cracks never dissipate"
                    .into(),
            );
        } else {
            notes.push(
                "lambda_zero_dissipation is infinite (null): no crack can dissipate at any lambda; each has \
                 no S1 shear (Q1_j = 0), never reaches compression, or opens and recloses without slipping \
                 (|Q1_j| <= f |P1_j|)"
                    .into(),
            );
        }
    } else if lz == 0.0 {
        notes.push(format!(
            "lambda_zero_dissipation = 0: crack {} has P0 <= 0 and slips on reclosing (|Q1| > f |P1|) at every \
             lambda > 0",
            lz_crack.expect("finite minimum has a crack")
        ));
    }
    let fin = |x: f64| if x.is_finite() { Some(x) } else { None };
    Ok(UncoupledResult {
        w_total,
        w_star,
        per_crack,
        branches,
        lambda_uncoupled: fin(lu),
        lambda_uncoupled_crack: fin(lu).and(lu_crack),
        lambda_zero_dissipation: fin(lz),
        lambda_zero_dissipation_crack: fin(lz).and(lz_crack),
        notes,
    })
}

/// Neumaier's compensated sum, in slice order (deterministic).
fn neumaier_sum(xs: &[f64]) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &x in xs {
        let t = s + x;
        if s.abs() >= x.abs() {
            c += (s - t) + x;
        } else {
            c += (x - t) + s;
        }
        s = t;
    }
    s + c
}

// ---------------------------------------------------------------------------------------
// Exact single-node solver
// ---------------------------------------------------------------------------------------

/// One frictional node with two degrees of freedom (slip `v`, opening `w`):
/// `Q = Q0 + Q1 g + k v`, `P = P0 + P1 g + k w`, laws (15)–(20).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SingleNode {
    /// Spring stiffness `k > 0` (the same for slip and opening, `A_jj = C_jj`).
    pub k: f64,
    /// Friction coefficient `f ≥ 0`.
    pub f: f64,
    /// Mean shear `Q0`.
    pub q0: f64,
    /// Shear amplitude `Q1`.
    pub q1: f64,
    /// Mean normal force `P0` (compressive positive).
    pub p0: f64,
    /// Normal amplitude `P1`.
    pub p1: f64,
    /// Initial slip `v0` at `g = 0` (used with `w = 0` if admissible, see [`single_node`]).
    pub v0: f64,
}

/// Settings of [`single_node`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SingleNodeSettings {
    /// Maximum number of full cycles `1 → −1 → 1`. Default 100; valid range ≥ 1.
    pub max_cycles: usize,
    /// Steady state when `v` and `w` at `g = 1` repeat to within `tol · F / k`, with `F`
    /// the largest of `|Q0|, |Q1|, |P0|, |P1|, k|v0|`. Default 1e-12; valid range
    /// `0 ≤ tol < 1`.
    pub tol: f64,
}

impl Default for SingleNodeSettings {
    fn default() -> Self {
        SingleNodeSettings {
            max_cycles: 100,
            tol: 1e-12,
        }
    }
}

impl SingleNodeSettings {
    /// Check the ranges stated on the fields.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.max_cycles < 1 {
            return Err(InputError::invalid(
                "max_cycles",
                "must satisfy max_cycles ≥ 1, got 0",
            ));
        }
        if !(self.tol.is_finite() && (0.0..1.0).contains(&self.tol)) {
            return Err(InputError::invalid(
                "tol",
                format!("must satisfy 0 ≤ tol < 1, got {}", self.tol),
            ));
        }
        Ok(())
    }
}

/// Which part of the load history an event belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Initial ramp of the mean load `s (Q0, P0)`, `s: 0 → 1`, from `v = w = 0`
    /// (the event's `g` is `s`).
    Ramp,
    /// First loading `g: 0 → 1`.
    Load,
    /// Full cycle number `n ≥ 1`: `g: 1 → −1 → 1`.
    Cycle(usize),
}

/// One point of the single-node trace: a segment start or a state change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NodeEvent {
    /// Part of the history.
    pub phase: Phase,
    /// Load coordinate (g, or the ramp parameter s).
    pub g: f64,
    /// State on the piece that starts here.
    pub state: NodeState,
    /// Slip here.
    pub v: f64,
    /// Opening here.
    pub w: f64,
    /// Shear force here.
    pub q: f64,
    /// Normal force here.
    pub p: f64,
    /// Dissipation accumulated since the start (ramp included).
    pub dissipation: f64,
}

/// How [`single_node`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SingleNodeStatus {
    /// The state at `g = 1` repeated: `w_cycle` is the steady dissipation per cycle.
    Converged,
    /// `max_cycles` cycles without repetition: `w_cycle` is that of the last cycle.
    MaxCycles,
    /// A segment needed more than the event cap (cannot happen for valid input; reported
    /// rather than guessed). `w_cycle` is that of the last complete cycle (0 if none).
    EventLimit,
}

/// Result of [`single_node`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingleNodeResult {
    /// Dissipation `−∮ Q dv` of the last cycle.
    pub w_cycle: f64,
    /// Number of full cycles run.
    pub cycles: usize,
    /// Convergence status.
    pub status: SingleNodeStatus,
    /// True if `v0` was not admissible at `g = 0` and the mean load was ramped instead.
    pub ramp_used: bool,
    /// Slip at `g = 1` after the last cycle.
    pub v_end: f64,
    /// Opening at `g = 1` after the last cycle.
    pub w_end: f64,
    /// Every segment start and state change.
    pub trace: Vec<NodeEvent>,
}

/// Maximum number of pieces on one monotone segment (at most ~5 are ever needed).
const EVENT_CAP: usize = 64;

/// External (bilateral) forces along a segment, affine in the parameter `t`:
/// `Q_ext = aq + bq t`, `P_ext = ap + bp t`.
#[derive(Clone, Copy)]
struct Drive {
    aq: f64,
    bq: f64,
    ap: f64,
    bp: f64,
}

struct Node {
    k: f64,
    f: f64,
    v: f64,
    w: f64,
    state: NodeState,
    dissipated: f64,
}

impl Node {
    /// Forces `(Q, P)` at parameter `t`: zero when open.
    fn forces(&self, d: &Drive, t: f64) -> (f64, f64) {
        match self.state {
            NodeState::Open => (0.0, 0.0),
            _ => (
                d.aq + d.bq * t + self.k * self.v,
                d.ap + d.bp * t + self.k * self.w,
            ),
        }
    }

    fn record(&self, trace: &mut Vec<NodeEvent>, phase: Phase, d: &Drive, t: f64) {
        let (q, p) = self.forces(d, t);
        trace.push(NodeEvent {
            phase,
            g: t,
            state: self.state,
            v: self.v,
            w: self.w,
            q,
            p,
            dissipation: self.dissipated,
        });
    }

    /// Move the parameter from `t0` to `t1` monotonically; returns the dissipation on the
    /// segment, or `None` if the event cap was hit.
    ///
    /// With `s = |t − t0|` the distance travelled, the rates per unit `s` are `dq = ±bq`,
    /// `dp = ±bp`. Each state has guards (linear in `s`) that must stay `≥ 0`:
    /// stick: `fP − Q` (→ slip−), `fP + Q` (→ slip+), `P` (→ open); slip±: `P` (→ open);
    /// open: `−P_ext` (→ closed, entered as stick, which the stick guards promote to slip
    /// at once if the rates require). The first guard to vanish gives the next event,
    /// exactly (a ratio of two numbers).
    fn segment(
        &mut self,
        d: &Drive,
        t0: f64,
        t1: f64,
        phase: Phase,
        trace: &mut Vec<NodeEvent>,
    ) -> Option<f64> {
        let dir = if t1 >= t0 { 1.0 } else { -1.0 };
        let (k, f) = (self.k, self.f);
        let (dq, dp) = (dir * d.bq, dir * d.bp);
        // A slip continues only if its direction law (20) still holds with the new rates:
        // slip−: k dv/ds = f dp − dq < 0; slip+: k dv/ds = −(f dp + dq) > 0.
        match self.state {
            NodeState::SlipNeg if f * dp - dq >= 0.0 => self.state = NodeState::Stick,
            NodeState::SlipPos if f * dp + dq >= 0.0 => self.state = NodeState::Stick,
            _ => {}
        }
        self.record(trace, phase, d, t0);
        let mut t = t0;
        let mut w_seg = 0.0;
        // Distance to the zero of a guard with value h ≥ 0 and rate r (never if r ≥ 0);
        // a slightly negative h (round-off) and r < 0 is an immediate event.
        let hit = |h: f64, r: f64| if r < 0.0 { h.max(0.0) / -r } else { f64::INFINITY };
        for _ in 0..EVENT_CAP {
            let s_rem = (t1 - t).abs();
            let p = d.ap + d.bp * t;
            let (q, _) = self.forces(d, t);
            let (s_ev, next) = match self.state {
                NodeState::Stick => {
                    // Ties go to the first candidate: opening wins (P → 0 forces Q → 0).
                    let mut best = (hit(p, dp), NodeState::Open);
                    for c in [
                        (hit(f * p - q, f * dp - dq), NodeState::SlipNeg),
                        (hit(f * p + q, f * dp + dq), NodeState::SlipPos),
                    ] {
                        if c.0 < best.0 {
                            best = c;
                        }
                    }
                    best
                }
                NodeState::SlipNeg | NodeState::SlipPos => (hit(p, dp), NodeState::Open),
                NodeState::Open => (hit(-p, -dp), NodeState::Stick),
            };
            let event = s_ev < s_rem;
            let (t_new, ds) = if event {
                (t + dir * s_ev, s_ev)
            } else {
                (t1, s_rem)
            };
            let p_new = d.ap + d.bp * t_new;
            let qe_new = d.aq + d.bq * t_new;
            // P is linear on the piece, so ∫ P ds = P(mid) Δs exactly.
            let p_mid = d.ap + d.bp * (0.5 * (t + t_new));
            match self.state {
                NodeState::Stick => {}
                NodeState::SlipNeg => {
                    // Q = +fP, k dv/ds = f dp − dq < 0:  −∫Q dv = −f P_mid (f dp − dq) Δs / k.
                    w_seg += -f * p_mid * (f * dp - dq) * ds / k;
                    self.v = (f * p_new - qe_new) / k;
                }
                NodeState::SlipPos => {
                    // Q = −fP, k dv/ds = −(f dp + dq) > 0: −∫Q dv = −f P_mid (f dp + dq) Δs / k.
                    w_seg += -f * p_mid * (f * dp + dq) * ds / k;
                    self.v = (-f * p_new - qe_new) / k;
                }
                NodeState::Open => {
                    // Q = P = 0: k v = −Q_ext, k w = −P_ext ≥ 0; no dissipation.
                    self.v = -qe_new / k;
                    self.w = (-p_new / k).max(0.0);
                }
            }
            t = t_new;
            if !event {
                self.dissipated += w_seg;
                return Some(w_seg);
            }
            if next != NodeState::Open {
                self.w = 0.0;
            }
            self.state = next;
            self.record(trace, phase, d, t);
        }
        self.dissipated += w_seg;
        None
    }
}

/// Exact quasi-static evolution of one node (laws 15–20), independent of Eq. (44).
///
/// Protocol: at `g = 0` the node starts closed and stuck with `v = v0`, `w = 0` if that
/// is admissible (`P0 ≥ 0`, `|Q0 + k v0| ≤ f P0`); otherwise `v0` is discarded and the
/// mean load `s (Q0, P0)` is ramped quasi-statically, `s: 0 → 1`, from `v = w = 0`
/// (`ramp_used`). Then `g: 0 → 1`, and full cycles `1 → −1 → 1` until `(v, w)` at
/// `g = 1` repeats (see [`SingleNodeSettings::tol`]). On every piece the state (stick,
/// slip±, open) is constant and all forces are linear in g, so each state change is the
/// zero of a linear function and the dissipation `−∫ Q dv` of a piece is `−Q(mid) Δv`,
/// both exact up to round-off.
///
/// Errors: `k` not finite or `≤ 0`, `f` not finite or `< 0`, non-finite forces or `v0`,
/// invalid settings.
pub fn single_node(node: &SingleNode, settings: &SingleNodeSettings) -> Result<SingleNodeResult, InputError> {
    settings.validate()?;
    if !(node.k.is_finite() && node.k > 0.0) {
        return Err(InputError::invalid(
            "k",
            format!("stiffness must be finite and > 0, got {}", node.k),
        ));
    }
    if !(node.f.is_finite() && node.f >= 0.0) {
        return Err(InputError::invalid(
            "f",
            format!("friction must be finite and ≥ 0, got {}", node.f),
        ));
    }
    for (name, x) in [
        ("Q0", node.q0),
        ("Q1", node.q1),
        ("P0", node.p0),
        ("P1", node.p1),
        ("v0", node.v0),
    ] {
        if !x.is_finite() {
            return Err(InputError::invalid(name, format!("must be finite, got {x}")));
        }
    }
    let SingleNode {
        k,
        f,
        q0,
        q1,
        p0,
        p1,
        v0,
    } = *node;
    let scale = [q0, q1, p0, p1, k * v0]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let tol_x = settings.tol * scale / k;

    let admissible = p0 >= 0.0 && (q0 + k * v0).abs() <= f * p0;
    let mut n = Node {
        k,
        f,
        v: if admissible { v0 } else { 0.0 },
        w: 0.0,
        state: NodeState::Stick,
        dissipated: 0.0,
    };
    let mut trace = Vec::new();
    let fail = |n: &Node, trace: Vec<NodeEvent>, w_cycle: f64, cycles: usize| SingleNodeResult {
        w_cycle,
        cycles,
        status: SingleNodeStatus::EventLimit,
        ramp_used: !admissible,
        v_end: n.v,
        w_end: n.w,
        trace,
    };
    if !admissible {
        let ramp = Drive {
            aq: 0.0,
            bq: q0,
            ap: 0.0,
            bp: p0,
        };
        if n.segment(&ramp, 0.0, 1.0, Phase::Ramp, &mut trace).is_none() {
            return Ok(fail(&n, trace, 0.0, 0));
        }
    }
    let cyc = Drive {
        aq: q0,
        bq: q1,
        ap: p0,
        bp: p1,
    };
    if n.segment(&cyc, 0.0, 1.0, Phase::Load, &mut trace).is_none() {
        return Ok(fail(&n, trace, 0.0, 0));
    }
    let mut prev = (n.v, n.w);
    let mut w_cycle = 0.0;
    for c in 1..=settings.max_cycles {
        let down = n.segment(&cyc, 1.0, -1.0, Phase::Cycle(c), &mut trace);
        let up = down.and_then(|wd| {
            n.segment(&cyc, -1.0, 1.0, Phase::Cycle(c), &mut trace)
                .map(|wu| wd + wu)
        });
        let Some(wc) = up else {
            return Ok(fail(&n, trace, w_cycle, c - 1));
        };
        w_cycle = wc;
        let now = (n.v, n.w);
        if (now.0 - prev.0).abs() <= tol_x && (now.1 - prev.1).abs() <= tol_x {
            return Ok(SingleNodeResult {
                w_cycle,
                cycles: c,
                status: SingleNodeStatus::Converged,
                ramp_used: !admissible,
                v_end: n.v,
                w_end: n.w,
                trace,
            });
        }
        prev = now;
    }
    Ok(SingleNodeResult {
        w_cycle,
        cycles: settings.max_cycles,
        status: SingleNodeStatus::MaxCycles,
        ramp_used: !admissible,
        v_end: n.v,
        w_end: n.w,
        trace,
    })
}

// ---------------------------------------------------------------------------------------
// Sums at scale (issue 6): slices, streams and CSV files of 10⁷ cracks
// ---------------------------------------------------------------------------------------

/// Cracks per chunk of the scale sums: chunk boundaries are fixed in crack order, so the
/// reduction (Neumaier within a chunk, then Neumaier over chunk sums in order) gives the
/// same bits for any number of threads.
pub const SUM_CHUNK: usize = 1 << 14;

/// Chunks evaluated in parallel per batch of a stream.
const SUM_BATCH_CHUNKS: usize = 64;

/// The uncoupled dissipation of a large crack population, without per-crack output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UncoupledSum {
    /// Number of cracks.
    pub n: u64,
    /// `W = Σ_j W_j` (Eq. 44), compensated, deterministic.
    pub w_total: f64,
    /// Mean semi-length `ā` (Eq. 43).
    pub mean_a: f64,
    /// `W* = W μ / ((κ + 1) p0² ā²)`.
    pub w_star: f64,
    /// Cracks with `W_j > 0`.
    pub slipping: u64,
}

/// Neumaier partial sum `(s, c)`.
#[derive(Debug, Clone, Copy, Default)]
struct Partial {
    w: (f64, f64),
    a: (f64, f64),
    n: u64,
    slipping: u64,
}

fn neumaier_add(acc: &mut (f64, f64), x: f64) {
    let t = acc.0 + x;
    if acc.0.abs() >= x.abs() {
        acc.1 += (acc.0 - t) + x;
    } else {
        acc.1 += (x - t) + acc.0;
    }
    acc.0 = t;
}

impl Partial {
    fn merge(&mut self, o: &Partial) {
        neumaier_add(&mut self.w, o.w.0);
        neumaier_add(&mut self.w, o.w.1);
        neumaier_add(&mut self.a, o.a.0);
        neumaier_add(&mut self.a, o.a.1);
        self.n += o.n;
        self.slipping += o.slipping;
    }
}

/// Eq. (44) for validated `f ≥ 0`, `k > 0` and finite forces: the same branch
/// conditions as [`branch`] and the same numerator and denominator expressions as
/// [`eq44_detail`] (so the same bits), selected without branches where possible and with
/// a single division.
#[inline]
fn eq44_unchecked(f: f64, k: f64, p0: f64, p1: f64, q1: f64) -> f64 {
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

/// `(sin x, cos x)` within 1 ulp or so of `f64::sin_cos` (tested to 2 ulp), about four
/// times faster: Cody–Waite reduction by π/2 (two-part constant, exact enough for
/// `|x| < 2^20`; larger arguments use `f64::sin_cos`) and the FDLIBM minimax kernels
/// on `[−π/4, π/4]`.
#[inline]
#[allow(clippy::excessive_precision)] // the FDLIBM constants, verbatim
pub fn sin_cos_fast(x: f64) -> (f64, f64) {
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    if x.is_nan() || x.abs() >= 1_048_576.0 {
        return x.sin_cos();
    }
    // Round to nearest (ties to even) with the 1.5·2^52 trick: no libm call, and the
    // quadrant is in the low bits of the shifted sum.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let t = x * INV_PIO2 + SHIFT;
    let quadrant = t.to_bits() & 3;
    let q = t - SHIFT;
    let r = (x - q * PIO2_1) - q * PIO2_1T;
    let z = r * r;
    let sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cr = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + cr);
    // Quadrant 0: (s, c); 1: (c, −s); 2: (−s, −c); 3: (−c, s).
    let swap = quadrant & 1 == 1;
    let (a, b) = if swap { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let sa = if quadrant >= 2 { -a } else { a };
    let sb = if quadrant == 1 || quadrant == 2 { -b } else { b };
    (sa, sb)
}

/// Per-crack evaluator: `p0 S0`, `p0 S1`, `λ`, `f`, `k` fixed.
#[derive(Debug, Clone, Copy)]
struct Evaluator {
    m: Stress,
    s: Stress,
    lambda: f64,
    f: f64,
    k: f64,
}

impl Evaluator {
    #[allow(clippy::too_many_arguments)]
    fn new(
        mat: &Material,
        f: f64,
        s0: &Stress,
        s1: &Stress,
        lambda: f64,
        p0: f64,
    ) -> Result<Self, InputError> {
        check_load_parameters(f, lambda, p0)?;
        Ok(Evaluator {
            m: s0.scaled(p0),
            s: s1.scaled(p0),
            lambda,
            f,
            k: mat.k(),
        })
    }

    /// `W_j` (Eq. 44) of a crack with semi-length `a`, angle `phi`: Eq. (40) for the mean
    /// and the amplitude with one [`sin_cos_fast`] (otherwise the same expressions as
    /// [`crate::loading::crack_forces`]).
    #[inline]
    fn w(&self, a: f64, phi: f64) -> f64 {
        let (s2, c2) = sin_cos_fast(2.0 * phi);
        let (m, s) = (&self.m, &self.s);
        let p0 = -(m.sxx + m.syy) * a + (m.sxx - m.syy) * a * c2 + 2.0 * m.sxy * a * s2;
        let q1 = -2.0 * s.sxy * a * c2 + (s.sxx - s.syy) * a * s2;
        let p1 = -(s.sxx + s.syy) * a + (s.sxx - s.syy) * a * c2 + 2.0 * s.sxy * a * s2;
        eq44_unchecked(self.f, self.k, p0, self.lambda * p1, self.lambda * q1)
    }

    fn chunk(&self, cracks: &[(f64, f64)]) -> Partial {
        let mut p = Partial::default();
        // Σ a in plain arithmetic within a chunk (relative error ≤ 2^14 ε, used only for ā).
        let mut sa = 0.0;
        for &(a, phi) in cracks {
            let w = self.w(a, phi);
            neumaier_add(&mut p.w, w);
            sa += a;
            p.slipping += u64::from(w > 0.0);
        }
        p.a = (sa, 0.0);
        p.n = cracks.len() as u64;
        p
    }

    fn finish(&self, p: Partial, mat: &Material, p0: f64) -> Result<UncoupledSum, InputError> {
        if p.n == 0 {
            return Err(InputError::invalid("cracks", "no cracks to sum over"));
        }
        let w_total = p.w.0 + p.w.1;
        if !w_total.is_finite() {
            return Err(InputError::invalid("cracks", "a crack has a non-finite value"));
        }
        let mean_a = (p.a.0 + p.a.1) / p.n as f64;
        Ok(UncoupledSum {
            n: p.n,
            w_total,
            mean_a,
            w_star: w_total * mat.mu / ((mat.kappa() + 1.0) * p0 * p0 * mean_a * mean_a),
            slipping: p.slipping,
        })
    }
}

/// Uncoupled dissipation (Eq. 44 summed, as [`dissipation`]) of cracks given by their
/// semi-lengths and angles `(a_j, φ_j)` — the only crack data Eq. (44) depends on.
/// Parallel over fixed chunks of [`SUM_CHUNK`] cracks with a deterministic reduction
/// (identical bits for any thread count); memory O(1) beyond the input.
///
/// Errors: as [`dissipation`]; an empty input; non-finite or non-positive `a`,
/// non-finite `φ` (first offending index named).
pub fn dissipation_sum(
    cracks: &[(f64, f64)],
    mat: &Material,
    f: f64,
    s0: &Stress,
    s1: &Stress,
    lambda: f64,
    p0: f64,
) -> Result<UncoupledSum, InputError> {
    let ev = Evaluator::new(mat, f, s0, s1, lambda, p0)?;
    if let Some(j) = cracks
        .iter()
        .position(|&(a, phi)| !(a.is_finite() && a > 0.0 && phi.is_finite()))
    {
        return Err(InputError::invalid(
            "cracks",
            format!("crack {j}: need finite a > 0 and finite phi, got {:?}", cracks[j]),
        ));
    }
    let parts: Vec<Partial> = cracks.par_chunks(SUM_CHUNK).map(|c| ev.chunk(c)).collect();
    let mut total = Partial::default();
    for p in &parts {
        total.merge(p);
    }
    ev.finish(total, mat, p0)
}

/// [`dissipation_sum`] over a stream of `(a_j, φ_j)` (e.g. a file read line by line):
/// batches of 64 chunks are buffered and evaluated in parallel, so memory stays
/// O(batch); the result equals [`dissipation_sum`] of the collected stream bit for bit.
/// The first stream error is returned as is.
pub fn dissipation_streaming<I>(
    stream: I,
    mat: &Material,
    f: f64,
    s0: &Stress,
    s1: &Stress,
    lambda: f64,
    p0: f64,
) -> Result<UncoupledSum, InputError>
where
    I: IntoIterator<Item = Result<(f64, f64), InputError>>,
{
    let ev = Evaluator::new(mat, f, s0, s1, lambda, p0)?;
    let mut it = stream.into_iter();
    let mut total = Partial::default();
    let mut buf: Vec<(f64, f64)> = Vec::with_capacity(SUM_CHUNK * SUM_BATCH_CHUNKS);
    let mut seen: u64 = 0;
    loop {
        buf.clear();
        for item in it.by_ref() {
            let (a, phi) = item?;
            if !(a.is_finite() && a > 0.0 && phi.is_finite()) {
                return Err(InputError::invalid(
                    "cracks",
                    format!(
                        "crack {}: need finite a > 0 and finite phi, got ({a}, {phi})",
                        seen + buf.len() as u64
                    ),
                ));
            }
            buf.push((a, phi));
            if buf.len() == SUM_CHUNK * SUM_BATCH_CHUNKS {
                break;
            }
        }
        if buf.is_empty() {
            break;
        }
        seen += buf.len() as u64;
        let parts: Vec<Partial> = buf.par_chunks(SUM_CHUNK).map(|c| ev.chunk(c)).collect();
        for p in &parts {
            total.merge(p);
        }
        if buf.len() < SUM_CHUNK * SUM_BATCH_CHUNKS {
            break;
        }
    }
    ev.finish(total, mat, p0)
}

/// Stream `(a, φ)` from a crack CSV (header naming at least `a` and `phi`, any order,
/// `#` comment and blank lines skipped), line by line without loading the file. Errors
/// name the file, line and field. Intersections are not checked (Eq. 44 does not
/// depend on positions).
pub fn csv_stream(
    path: &std::path::Path,
) -> Result<impl Iterator<Item = Result<(f64, f64), InputError>>, InputError> {
    use std::io::BufRead;
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut lines = std::io::BufReader::with_capacity(1 << 20, file)
        .lines()
        .enumerate();
    let mut header: Option<(usize, usize, usize)> = None;
    for (k, line) in lines.by_ref() {
        let line = line.map_err(io)?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let names: Vec<&str> = t.split(',').map(str::trim).collect();
        let find = |c: &str| names.iter().position(|n| *n == c);
        match (find("a"), find("phi")) {
            (Some(ia), Some(ip)) => header = Some((ia, ip, names.len())),
            _ => {
                return Err(InputError::Field {
                    path: path.to_path_buf(),
                    line: k + 1,
                    field: "(header)".into(),
                    message: format!("the header must name columns `a` and `phi`, got `{t}`"),
                });
            }
        }
        break;
    }
    let (ia, ip, _) = header.ok_or_else(|| InputError::File {
        path: path.to_path_buf(),
        message: "no header line (expected columns x,y,a,phi)".into(),
    })?;
    let path = path.to_path_buf();
    Ok(lines.filter_map(move |(k, line)| {
        let line = match line {
            Ok(l) => l,
            Err(source) => {
                return Some(Err(InputError::Io {
                    path: path.clone(),
                    source,
                }));
            }
        };
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            return None;
        }
        let mut a = None;
        let mut phi = None;
        for (c, field) in t.split(',').enumerate() {
            if c == ia {
                a = Some(field.trim());
            } else if c == ip {
                phi = Some(field.trim());
            }
        }
        let parse = |v: Option<&str>, name: &str| -> Result<f64, InputError> {
            let v = v.ok_or_else(|| InputError::Field {
                path: path.clone(),
                line: k + 1,
                field: name.into(),
                message: "missing value".into(),
            })?;
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| InputError::Field {
                    path: path.clone(),
                    line: k + 1,
                    field: name.into(),
                    message: format!("not a finite number: `{v}`"),
                })
        };
        Some(parse(a, "a").and_then(|a| {
            if a <= 0.0 {
                Err(InputError::Field {
                    path: path.clone(),
                    line: k + 1,
                    field: "a".into(),
                    message: format!("semi-length must be > 0, got {a}"),
                })
            } else {
                Ok((a, parse(phi, "phi")?))
            }
        }))
    }))
}

/// `n` random `(a, φ)` pairs generated in parallel: `a` uniform on
/// `[ā (1 − spread), ā (1 + spread)]`, `φ` uniform on `[0, π)` (the laws of
/// [`crate::population::SizeLaw::Uniform`] and [`crate::population::Orientation::Uniform`];
/// positions are not drawn, as Eq. (44) does not depend on them). Chunk `c` of
/// [`SUM_CHUNK`] pairs uses stream `c` of `ChaCha8Rng::seed_from_u64(seed)`, so the
/// result does not depend on the thread count. Errors: `ā` not finite and > 0,
/// `spread` outside `[0, 1)`.
pub fn random_sizes_angles(
    n: usize,
    mean_a: f64,
    spread: f64,
    seed: u64,
) -> Result<Vec<(f64, f64)>, InputError> {
    use rand::{Rng, SeedableRng};
    if !(mean_a.is_finite() && mean_a > 0.0) {
        return Err(InputError::invalid(
            "--mean-a",
            format!("must be finite and > 0, got {mean_a}"),
        ));
    }
    if !(spread.is_finite() && (0.0..1.0).contains(&spread)) {
        return Err(InputError::invalid(
            "spread",
            format!("must satisfy 0 ≤ spread < 1, got {spread}"),
        ));
    }
    let mut out = vec![(0.0, 0.0); n];
    let (lo, width) = (mean_a * (1.0 - spread), 2.0 * mean_a * spread);
    out.par_chunks_mut(SUM_CHUNK).enumerate().for_each(|(c, chunk)| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(c as u64);
        for x in chunk {
            let a = lo + width * rng.random::<f64>();
            let phi = std::f64::consts::PI * rng.random::<f64>();
            *x = (a, phi);
        }
    });
    Ok(out)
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
    }

    #[test]
    fn neumaier_is_exact_on_cancellation() {
        assert_relative_eq!(neumaier_sum(&[1e16, 1.0, -1e16]), 1.0);
    }
}
