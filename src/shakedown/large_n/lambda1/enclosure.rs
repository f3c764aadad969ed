//! An enclosure `|v − v_ref| ≤ R` of the admissible slips `S(λ_e)` of the sparse model and
//! the a-priori lower bounds of the node LPs derived from it (module doc, *Pruning*).

use super::super::*;

/// Absolute far-field sums of every row: `(Σ_i |A39_ji| r_i, Σ_i |D39_ji| r_i)` over the
/// pairs `i` not in node `j`'s near row (the model's far pairs, Eq. 39), O(N²) time, O(N)
/// memory. Computed as the sum over all `i ≠ j` minus the near pairs' Eq. (39) values, so
/// that no pair needs a look-up; a relative margin of `2N` ulps of the all-pairs sum
/// covers the rounding of the sums (N terms ≥ 0, relative error below N ulps), so the
/// result stays an upper bound.
pub(crate) fn far_abs_sums(d: &LpData, r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let set = d.cracks.expect("far sums need the cracks");
    let c = set.cracks();
    let n = d.n;
    (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map(|j| {
            let (mut sa, mut sd) = (0.0f64, 0.0f64);
            for i in 0..n {
                if i == j || r[i] == 0.0 {
                    continue;
                }
                let p = pair_far_field(&c[i], &c[j], d.k);
                sa += p.a.abs() * r[i];
                sd += p.d.abs() * r[i];
            }
            let (mut na, mut nd) = (0.0f64, 0.0f64);
            for &(i, _, _) in &d.rows[j] {
                if i == j || r[i] == 0.0 {
                    continue;
                }
                let p = pair_far_field(&c[i], &c[j], d.k);
                na += p.a.abs() * r[i];
                nd += p.d.abs() * r[i];
            }
            // Sums of at most N non-negative terms: relative rounding error below N ulps.
            let m = 2.0 * n as f64 * f64::EPSILON;
            ((sa - na).max(0.0) + m * sa, (sd - nd).max(0.0) + m * sd)
        })
        .unzip()
}

/// The enclosure and the bounds derived from it.
pub(crate) struct Enclosure {
    /// `|v_i − v_ref,i| ≤ radius_i` for every `v ∈ S(λ)`, `λ ≥ lambda`.
    pub(crate) radius: Vec<f64>,
    /// The λ of the safe region enclosed.
    pub(crate) lambda: f64,
    /// The row-sum ratio `ρ < 1` of the enclosure's M-matrix.
    pub(crate) rho: f64,
    /// Per node a lower bound of `λ1^(j)` (`+∞`: the node cannot reach both limits at
    /// any `λ ≥ lambda`).
    pub(crate) lower: Vec<f64>,
    /// Direct O(N²) passes over the far pairs.
    pub(crate) far_passes: usize,
}

/// Outer rounds (each one direct pass over the far pairs) of [`enclosure`].
const OUTER: usize = 2;

/// Jacobi sweeps over the near field per outer round at most.
const INNER: usize = 200;

/// The enclosure of `S(λ_e)` around `v_ref` (with `kv_ref = K [v_ref; 0]`, exact), and
/// the node bounds (module doc, *Pruning*). `None` if the M-matrix
/// `diag(A) − |A − diag A| − f|D|` of the model is not strictly diagonally dominant.
pub(crate) fn enclosure(d: &LpData, kv_ref: &[f64], lambda_e: f64) -> Option<Enclosure> {
    let n = d.n;
    // Larger slack of v_ref at λ_e per node (rows 0, 1); ≥ 0.
    let s: Vec<f64> = (0..n)
        .map(|i| {
            let (h0, g0) = d.row(i, 0, Some(kv_ref));
            let (h1, g1) = d.row(i, 1, Some(kv_ref));
            (h0 - lambda_e * g0).max(h1 - lambda_e * g1).max(0.0)
        })
        .collect();
    let diag: Vec<f64> = (0..n).map(|i| d.diag(i)).collect();
    let near_abs = |i: usize, r: &[f64]| -> f64 {
        d.rows[i]
            .iter()
            .filter(|e| e.0 != i)
            .map(|&(l, a, dd)| (a.abs() + d.f[i] * dd.abs()) * r[l])
            .sum()
    };
    let ones = vec![1.0; n];
    let (fa1, fd1) = far_abs_sums(d, &ones);
    let mut far_passes = 1;
    let mut rho = 0.0f64;
    for i in 0..n {
        let row = near_abs(i, &ones) + fa1[i] + d.f[i] * fd1[i];
        rho = rho.max(row / diag[i]);
    }
    if rho.is_nan() || rho >= 1.0 || diag.iter().any(|&k| k <= 0.0) {
        return None;
    }
    let r0 = (0..n).map(|i| s[i] / diag[i]).fold(0.0f64, f64::max) / (1.0 - rho);
    let mut r = vec![r0; n];
    // Far term of every row at the current radius (valid: R only decreases).
    let mut far: Vec<f64> = (0..n).map(|i| (fa1[i] + d.f[i] * fd1[i]) * r0).collect();
    let mut fd = fd1.iter().map(|x| x * r0).collect::<Vec<f64>>();
    for outer in 0..OUTER {
        for _ in 0..INNER {
            let next: Vec<f64> = (0..n)
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| ((s[i] + near_abs(i, &r) + far[i]) / diag[i]).min(r[i]))
                .collect();
            let change = next
                .iter()
                .zip(&r)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            r = next;
            if change <= 1e-6 * r.iter().fold(0.0f64, |m, x| m.max(*x)).max(f64::MIN_POSITIVE) {
                break;
            }
        }
        let (fa, fdn) = far_abs_sums(d, &r);
        far_passes += 1;
        far = (0..n).map(|i| fa[i] + d.f[i] * fdn[i]).collect();
        fd = fdn;
        if outer + 1 == OUTER {
            break;
        }
    }
    let lower = (0..n)
        .map(|j| {
            let f = d.f[j];
            if f == 0.0 {
                return f64::INFINITY;
            }
            let near_d: f64 = d.rows[j]
                .iter()
                .filter(|e| e.0 != j)
                .map(|&(l, _, dd)| dd.abs() * r[l])
                .sum();
            let (h0, g0) = d.row(j, 0, Some(kv_ref));
            let (h1, g1) = d.row(j, 1, Some(kv_ref));
            // h0 + h1 = 2 f P_j(v_ref); over the enclosure 2 f P_j ≥ h0 + h1 − 2 f Σ|D_jl| R_l.
            let lo = h0 + h1 - 2.0 * f * (near_d + fd[j]);
            let g = g0 + g1;
            if g > 0.0 {
                (lo / g).max(lambda_e)
            } else if lo > 0.0 {
                f64::INFINITY
            } else {
                lambda_e
            }
        })
        .collect();
    Some(Enclosure {
        radius: r,
        lambda: lambda_e,
        rho,
        lower,
        far_passes,
    })
}
