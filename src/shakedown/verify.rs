//! The empirical check of the bounds (`verify`): the λ values at which to run an ensemble
//! of cycles from random admissible slips, and the memory guard of that ensemble. Shared
//! by the CLI's `shakedown --verify` and the Python package.

use crate::error::InputError;

/// The λ values of the empirical check: just below and above λ1 and λ2 (×0.99, ×1.01),
/// and three points between them when λ2 > 1.01 λ1; sorted, duplicates removed.
pub fn verify_lambdas(l1: Option<f64>, l2: Option<f64>) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(l1) = l1 {
        out.extend([0.99 * l1, 1.01 * l1]);
        if let Some(l2) = l2
            && l2 > 1.01 * l1
        {
            out.extend([0.25, 0.5, 0.75].iter().map(|t| l1 + t * (l2 - l1)));
        }
    }
    if let Some(l2) = l2 {
        out.extend([0.99 * l2, 1.01 * l2]);
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-15 * b.abs());
    out
}

/// Refuse a `verify` count `k` whose initial slips alone (K × N doubles, held once more by
/// the ensemble's results) would not fit in half the available memory; the error names
/// `verify`.
pub fn check_verify_size(k: usize, n: usize) -> Result<(), InputError> {
    let need = (k as u128) * (n.max(1) as u128) * 8 * 2;
    let avail = crate::solver::auto::available_bytes().map_or(1u128 << 36, u128::from);
    if need > avail / 2 {
        return Err(InputError::invalid(
            "verify",
            format!(
                "{k} starts of N = {n} slips need about {} GB (2 × K × N × 8 bytes), more than half of the {} GB \
                 available",
                need / 1_000_000_000,
                avail / 1_000_000_000
            ),
        ));
    }
    Ok(())
}

/// The empirical check of bounds `b` on `sys`: at each λ of [`verify_lambdas`], `k` cycles
/// of the protocol from random admissible initial slips (seeded by `seed`, the same starts
/// at every λ), summarised ([`crate::ensemble::summarise`]). Refuses a `k` that does not fit
/// in memory ([`check_verify_size`]).
pub fn verify_checks(
    b: &super::ShakedownBounds,
    sys: &crate::system::FrictionSystem,
    k: usize,
    seed: u64,
) -> Result<Vec<crate::ensemble::EnsembleStats>, InputError> {
    use crate::ensemble::{initial_slips, run_ensemble, summarise};
    check_verify_size(k, sys.n())?;
    let starts = initial_slips(sys, k, seed)?;
    let opts = crate::solver::cycle::CycleOptions::default();
    Ok(verify_lambdas(b.lambda1, b.lambda2)
        .into_iter()
        .map(|lambda| summarise(lambda, &run_ensemble(sys, lambda, &starts, &opts)))
        .collect())
}
