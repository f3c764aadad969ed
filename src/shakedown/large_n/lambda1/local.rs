//! The LP-free local dual bound of one node LP (module doc of [`super`], *Pruning*).

use super::super::*;
use super::enclosure::Enclosure;
use std::collections::HashMap;

/// Near-field rings around the node over which the local dual is corrected.
pub(crate) const LOCAL_RINGS: usize = 2;

/// Jacobi sweeps of the local correction.
pub(crate) const LOCAL_SWEEPS: usize = 12;

/// A lower bound of `λ1^(j)` from weak duality with a local dual and the enclosure `enc`
/// of `S(λ_e)` around `v_ref` (`kv_ref = K [v_ref; 0]`, exact), valid for a node with
/// `λ1^(j) ≥ λ_e` (module doc, *Pruning*, the local bound). Node j's two rows get
/// multiplier −1 (any sign is allowed on them), the nodes within [`LOCAL_RINGS`] near
/// hops a correction `Δ_l` on their forward (`Δ > 0`) or backward row, by Jacobi sweeps
/// that cancel the near part of the stationarity residual `ρ = (Kᵀ u)_v`; every sweep's
/// multipliers give a valid bound `λ ≥ (H + E)/G` (for `G < 0`), the best is returned.
/// `E` bounds `ρ · (v − v_ref)` by the enclosure: `Σ_l |ρ_near,l| R_l` plus
/// `Σ_i |u_Q,i| far_a_i + |u_P,i| far_d_i` for the far pairs. Cost O(patch · near row).
pub(crate) fn local_dual_bound(d: &LpData, enc: &Enclosure, kv_ref: &[f64], j: usize, lambda_e: f64) -> f64 {
    // The patch: j and its near neighbours up to LOCAL_RINGS hops.
    let mut patch: Vec<usize> = vec![j];
    let mut seen: HashMap<usize, usize> = HashMap::from([(j, 0)]);
    let mut frontier = vec![j];
    for _ in 0..LOCAL_RINGS {
        let mut next = Vec::new();
        for &i in &frontier {
            for &(l, _, _) in &d.rows[i] {
                if let std::collections::hash_map::Entry::Vacant(e) = seen.entry(l) {
                    e.insert(patch.len());
                    patch.push(l);
                    next.push(l);
                }
            }
        }
        frontier = next;
    }
    let m = patch.len();
    let mut delta = vec![0.0f64; m];
    let mut best = lambda_e;
    for sweep in 0..=LOCAL_SWEEPS {
        // Multipliers y of the patch's rows 0 and 1 (row 2 carries none), and u.
        let y = |p: usize| -> (f64, f64) {
            let dl = delta[p];
            let (mut y0, mut y1) = ((-dl).max(0.0), dl.max(0.0));
            if patch[p] == j {
                y0 -= 1.0;
                y1 -= 1.0;
            }
            (y0, y1)
        };
        let (mut h_sum, mut g_sum, mut e_far) = (0.0, 0.0, 0.0);
        let mut rho: HashMap<usize, f64> = HashMap::new();
        for p in 0..m {
            let i = patch[p];
            let (y0, y1) = y(p);
            if y0 == 0.0 && y1 == 0.0 {
                continue;
            }
            let (h0, g0) = d.row(i, 0, Some(kv_ref));
            let (h1, g1) = d.row(i, 1, Some(kv_ref));
            h_sum += y0 * h0 + y1 * h1;
            g_sum += y0 * g0 + y1 * g1;
            // u_Q = Σ_t c_Q,t y_t = −y0 + y1, u_P = f (y0 + y1) (coefficients of rows 0, 1).
            let (uq, up) = (y1 - y0, d.f[i] * (y0 + y1));
            e_far += uq.abs() * enc.far_a[i] + up.abs() * enc.far_d[i];
            for &(l, a, dd) in &d.rows[i] {
                *rho.entry(l).or_insert(0.0) += a * uq + dd * up;
            }
        }
        let e_near: f64 = rho.iter().map(|(&l, r)| r.abs() * enc.radius[l]).sum();
        if g_sum < 0.0 {
            let rel = 8.0 * f64::EPSILON * (h_sum.abs() + e_near + e_far);
            best = best.max((h_sum + e_near + e_far + rel) / g_sum);
        }
        if sweep == LOCAL_SWEEPS {
            break;
        }
        for p in 0..m {
            let i = patch[p];
            let r = rho.get(&i).copied().unwrap_or(0.0);
            delta[p] -= r / d.diag(i);
        }
    }
    best
}
