//! Eq. (44) summed over a crack set (crack interaction ignored): per-crack dissipation,
//! branches and the two load-factor thresholds, in non-dimensional form (module doc of
//! [`crate::uncoupled`]). O(N), parallel above [`PAR_MIN_LEN`] cracks with results that do
//! not depend on the thread count.

use super::{Branch, SingleNode};
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet};
use crate::loading::{LoadCase, Stress, crack_forces};
use crate::material::Material;
use crate::numerics::{neumaier_sum, to_units};
use rayon::prelude::*;
use serde::Serialize;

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

impl CrackLoad {
    /// Eq. (40) forces of crack `c` under the mean stress `s0` and the amplitude `s1`.
    pub fn of_crack(c: &Crack, s0: &Stress, s1: &Stress) -> Self {
        let (q0, p0) = crack_forces(c, s0);
        let (q1, p1) = crack_forces(c, s1);
        CrackLoad { q0, p0, q1, p1 }
    }
}

/// Eq. (40) forces of every crack in the user's units: mean `p0 S0`, amplitude `p0 S1`
/// (λ = 1).
pub fn crack_loads(set: &CrackSet, case: &LoadCase) -> Vec<CrackLoad> {
    let (m, a) = (case.mean_stress(), case.amplitude_stress());
    set.cracks()
        .iter()
        .map(|c| CrackLoad::of_crack(c, &m, &a))
        .collect()
}

/// The uncoupled dissipation of a crack set and its two load-factor thresholds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UncoupledResult {
    /// Total dissipation per cycle `W = Σ_j W_j` (compensated summation in crack order).
    pub w_total: f64,
    /// `W* = W μ / ((κ + 1) p0² ā²)`.
    pub w_star: f64,
    /// `W_j` of every crack (Eq. 44), in input order. A `W_j` below `f64::MIN_POSITIVE` in
    /// the user's units (while `W` is representable) is flushed to zero.
    pub per_crack: Vec<f64>,
    /// The branch of Eq. (44) of every crack at the requested λ.
    pub branches: Vec<Branch>,
    /// `min_j` [`super::node_lambda_uncoupled`]: the largest λ at which every crack alone
    /// can stay closed and stuck (Melan crack by crack, complete contact). `None` = +∞.
    pub lambda_uncoupled: Option<f64>,
    /// A crack (0-based, the first one) that attains `lambda_uncoupled`.
    pub lambda_uncoupled_crack: Option<usize>,
    /// `min_j` [`super::node_lambda_zero_dissipation`]: the largest λ with `W = 0` on
    /// `[0, λ]`. `None` = +∞.
    pub lambda_zero_dissipation: Option<f64>,
    /// A crack (0-based, the first one) that attains `lambda_zero_dissipation`.
    pub lambda_zero_dissipation_crack: Option<usize>,
    /// Plain-language notes: why a threshold is infinite (`None`) or zero.
    pub notes: Vec<String>,
}

/// Per-crack work is done in parallel above this many cracks (results do not depend on it).
pub const PAR_MIN_LEN: usize = 2048;

/// Validate the load case and `λ ≥ 0` (finite); errors name the field (`friction`, `p0`,
/// `s0`, `s1`, `lambda`).
pub(crate) fn check_load(case: &LoadCase, lambda: f64) -> Result<(), InputError> {
    case.validate()?;
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(InputError::invalid(
            "lambda",
            format!("must be finite and ≥ 0, got {lambda}"),
        ));
    }
    Ok(())
}

/// Uncoupled dissipation of a crack set under `S(t) = p0 (S0 + λ g(t) S1)`, `g` cycling
/// between ±1: per crack Eq. (44) with `k = C_jj = mat.k()`, `P0 = P^w_j(p0 S0)`,
/// `P1 = λ P^w_j(p0 S1)`, `Q1 = λ Q^w_j(p0 S1)` (Eq. 40), summed over cracks, plus the
/// thresholds [`super::node_lambda_uncoupled`] and [`super::node_lambda_zero_dissipation`]
/// minimised over cracks (both independent of λ, p0 and the material).
///
/// Computed in non-dimensional form (lengths by ā, stresses by p0, spring by k) and
/// converted back for `w_total` and `per_crack` only, so `W*`, the thresholds and the
/// branches do not depend on the units. Per-crack values are computed in parallel into a
/// vector and summed sequentially in crack order, so the result is identical for any
/// number of threads.
///
/// Errors: an invalid load case ([`LoadCase::validate`]), `λ` not finite or negative, and
/// a total `W` outside the range of `f64` in the user's units (named `p0`).
pub fn dissipation(
    set: &CrackSet,
    mat: &Material,
    case: &LoadCase,
    lambda: f64,
) -> Result<UncoupledResult, InputError> {
    check_load(case, lambda)?;
    let f = case.friction;
    let abar = set.mean_a();
    // Non-dimensional loads: crack lengths a_j/ā, stresses S0, S1 (units of p0).
    let inv_a = 1.0 / abar;
    // One parallel pass: W_j^nd and the branch into the output vectors, the threshold
    // minima and the open-at-mean count by an exact reduction (minimum, first index on
    // ties), so nothing per crack is kept beyond the output (memory 9 bytes per crack).
    let n = set.len();
    let mut w_nd = vec![0.0; n];
    let mut branches = vec![Branch::ShakedownClosed; n];
    let stats = w_nd
        .par_iter_mut()
        .zip(branches.par_iter_mut())
        .zip(set.cracks().par_iter())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .map(|(j, ((w, b), c))| {
            let l = CrackLoad::of_crack(&Crack { a: c.a * inv_a, ..*c }, &case.s0, &case.s1);
            let node = SingleNode {
                k: 1.0,
                f,
                q0: l.q0,
                q1: lambda * l.q1,
                p0: l.p0,
                p1: lambda * l.p1,
                v0: 0.0,
            };
            let e = node
                .eq44()
                .expect("validated f, k = 1 and finite Eq. (40) forces");
            (*w, *b) = (e.w, e.branch);
            Thresholds::of(j, &l, f)
        })
        .reduce(Thresholds::none, Thresholds::merge);
    let w_nd_total = neumaier_sum(&w_nd);
    // W = W^nd (p0 ā)² / k; W* = W^nd μ / ((κ + 1) k) = (π/16) W^nd (Eq. 34).
    let len_force = case.p0 * abar;
    let factors = [len_force / mat.k(), len_force];
    let w_total = to_units("dissipation W", "p0", w_nd_total, &factors)?;
    let mut per_crack = w_nd;
    per_crack
        .iter_mut()
        .for_each(|w| *w = *w * factors[0] * factors[1]);
    let w_star = w_nd_total * (std::f64::consts::PI / 16.0);
    let (lu, lu_crack) = stats.lu;
    let (lz, lz_crack) = stats.lz;
    let notes = threshold_notes(stats.open_mean, f, (lu, lz), lz_crack);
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

/// The per-crack minima of [`dissipation`]: each threshold's smallest value below +∞
/// with the first crack attaining it (as a scan in crack order with `<`), and the cracks
/// with `P0 ≤ 0` (count, first). Merging is exact and order-free.
#[derive(Debug, Clone, Copy)]
struct Thresholds {
    lu: (f64, Option<usize>),
    lz: (f64, Option<usize>),
    open_mean: (usize, Option<usize>),
}

impl Thresholds {
    fn none() -> Self {
        Thresholds {
            lu: (f64::INFINITY, None),
            lz: (f64::INFINITY, None),
            open_mean: (0, None),
        }
    }

    fn of(j: usize, l: &CrackLoad, f: f64) -> Self {
        let at = |v: f64| {
            if v < f64::INFINITY {
                (v, Some(j))
            } else {
                (f64::INFINITY, None)
            }
        };
        let open = l.p0 <= 0.0;
        Thresholds {
            lu: at(l.lambda_uncoupled(f)),
            lz: at(l.lambda_zero_dissipation(f)),
            open_mean: (usize::from(open), open.then_some(j)),
        }
    }

    fn merge(self, o: Self) -> Self {
        // The smaller value; on equal values the lower index (a sequential scan keeps
        // the first minimum).
        let min = |a: (f64, Option<usize>), b: (f64, Option<usize>)| match (a.1, b.1) {
            (None, _) => b,
            (_, None) => a,
            (Some(i), Some(k)) => match b.0.partial_cmp(&a.0) {
                Some(std::cmp::Ordering::Less) => b,
                Some(std::cmp::Ordering::Equal) if k < i => b,
                _ => a,
            },
        };
        let first = |a: Option<usize>, b: Option<usize>| match (a, b) {
            (Some(i), Some(k)) => Some(i.min(k)),
            _ => a.or(b),
        };
        Thresholds {
            lu: min(self.lu, o.lu),
            lz: min(self.lz, o.lz),
            open_mean: (
                self.open_mean.0 + o.open_mean.0,
                first(self.open_mean.1, o.open_mean.1),
            ),
        }
    }
}

/// Plain-language notes for an infinite or zero threshold `(λu, λz)`; `open_mean` is
/// the number of cracks with `P0 ≤ 0` and the first of them.
fn threshold_notes(
    (n_open_mean, first_open): (usize, Option<usize>),
    f: f64,
    (lu, lz): (f64, f64),
    lz_crack: Option<usize>,
) -> Vec<String> {
    let mut notes = Vec::new();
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
            first_open.expect("counted above")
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
    notes
}
