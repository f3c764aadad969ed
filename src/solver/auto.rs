//! Method choice: which model and algorithm a run uses when the user asks for `auto`.
//!
//! One policy for cycles and for shakedown bounds, with one set of thresholds, so that the
//! command-line tool, the Python bindings and library users all get the same choice:
//! - a steady cycle uses the dense exact event-driven solver up to [`DENSE_MAX_N`] cracks
//!   while its memory ([`dense_bytes`]) fits in half of the available memory, and the
//!   large-N method above ([`choose_method`]);
//! - shakedown bounds use the dense model (λ1 and λ2 by the exact simplex) up to
//!   [`BOUNDS_DENSE_MAX_N`] cracks, and the sparse operator's λ2 above
//!   ([`choose_bounds_model`]).
//!
//! The available memory is read from the operating system ([`available_bytes`]); where it
//! cannot be read the memory condition is taken as met.

use serde::Serialize;

/// Which method [`choose_method`] picked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Dense stiffness and the exact event-driven solver.
    DenseExact,
    /// Sparse operator and the incremental projected Gauss–Seidel method of the large-N module.
    LargeN,
}

/// The outcome of [`choose_method`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodChoice {
    /// The method.
    pub method: Method,
    /// Estimated peak memory of the dense exact path, bytes ([`dense_bytes`]).
    pub dense_bytes: u64,
    /// Why (one sentence, for the output).
    pub reason: String,
}

/// Largest N for which [`choose_method`] picks the dense exact solver (its cost grows
/// as O(N³) per cycle).
pub const DENSE_MAX_N: usize = 500;

/// Largest N for which [`choose_bounds_model`] picks the dense shakedown model (λ1 and λ2
/// by the exact dual simplex; memory about `60 N²` bytes).
pub const BOUNDS_DENSE_MAX_N: usize = 2000;

/// Estimated peak memory of the dense exact path: the raw `K`, `Ks` and the solver's
/// equality-set inverse, `3 (2N)² × 8` bytes, plus 16 MB.
pub fn dense_bytes(n: usize) -> u64 {
    let m = 2 * n as u64;
    3 * m * m * 8 + (16 << 20)
}

/// Choose between the dense exact solver and the large-N method: dense exact iff
/// `N ≤ DENSE_MAX_N` and [`dense_bytes`]`(N) ≤ available_bytes / 2`; otherwise large-N.
pub fn choose_method(n: usize, available_bytes: u64) -> MethodChoice {
    let dense = dense_bytes(n);
    if n <= DENSE_MAX_N && dense <= available_bytes / 2 {
        MethodChoice {
            method: Method::DenseExact,
            dense_bytes: dense,
            reason: format!(
                "N = {n} ≤ {DENSE_MAX_N} and the dense path needs about {} MB of {} MB available",
                dense >> 20,
                available_bytes >> 20
            ),
        }
    } else {
        let why = if n > DENSE_MAX_N {
            format!("N = {n} > {DENSE_MAX_N} (the exact solver costs O(N³) per cycle)")
        } else {
            format!(
                "the dense path needs about {} MB, more than half of the {} MB available",
                dense >> 20,
                available_bytes >> 20
            )
        };
        MethodChoice {
            method: Method::LargeN,
            dense_bytes: dense,
            reason: why,
        }
    }
}

/// Which model [`choose_bounds_model`] picked for the shakedown bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundsModel {
    /// Dense stiffness: λ1 and λ2, each by the exact simplex.
    Dense,
    /// Sparse (FMM) operator: λ2 with a certified bracket, no λ1.
    LargeN,
}

/// The outcome of [`choose_bounds_model`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundsChoice {
    /// The model.
    pub model: BoundsModel,
    /// Why (one sentence, for the output).
    pub reason: String,
}

/// Choose the shakedown model for `n` cracks: dense iff `N ≤ BOUNDS_DENSE_MAX_N`.
pub fn choose_bounds_model(n: usize) -> BoundsChoice {
    if n <= BOUNDS_DENSE_MAX_N {
        BoundsChoice {
            model: BoundsModel::Dense,
            reason: format!("auto: N = {n} ≤ {BOUNDS_DENSE_MAX_N}"),
        }
    } else {
        BoundsChoice {
            model: BoundsModel::LargeN,
            reason: format!("auto: N = {n} > {BOUNDS_DENSE_MAX_N}"),
        }
    }
}

/// Memory available to new allocations, bytes (`MemAvailable` of `/proc/meminfo`), or
/// `None` where the operating system does not say.
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_pick_the_stated_model() {
        let gb = 1u64 << 30;
        assert_eq!(choose_method(100, 8 * gb).method, Method::DenseExact);
        assert_eq!(choose_method(DENSE_MAX_N + 1, 64 * gb).method, Method::LargeN);
        assert_eq!(choose_bounds_model(BOUNDS_DENSE_MAX_N).model, BoundsModel::Dense);
        assert_eq!(
            choose_bounds_model(BOUNDS_DENSE_MAX_N + 1).model,
            BoundsModel::LargeN
        );
    }
}
