//! An enclosure `|v − v_ref| ≤ R` of the admissible slips `S(λ_e)` of the sparse model and
//! the a-priori lower bounds of the node LPs derived from it (module doc, *Pruning*).

use super::super::*;
use crate::geometry::Crack;

type C64 = faer::c64;

/// Absolute far-field sums of every row: `(Σ_i |A39_ji| r_i, Σ_i |D39_ji| r_i)` over the
/// pairs `i` not in node `j`'s near row (the model's far pairs, Eq. 39), O(N²) time, O(N)
/// memory. Computed as the sum over all `i ≠ j` minus the near pairs' Eq. (39) values, so
/// that no pair needs a look-up; a relative margin of `2N` ulps plus `1e-13` of the
/// all-pairs sum covers the rounding of the sums (N terms ≥ 0, relative error below N
/// ulps) and of the terms ([`far_abs`]), so the result stays an upper bound.
pub(crate) fn far_abs_sums(d: &LpData, r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = d.n;
    // A dense model holds every pair in its rows: no far pairs.
    let Some(set) = d.cracks else {
        return (vec![0.0; n], vec![0.0; n]);
    };
    let c = set.cracks();
    let e: Vec<C64> = c.iter().map(|x| C64::from_polar(1.0, -2.0 * x.phi)).collect();
    let m = 2.0 * n as f64 * f64::EPSILON + 1e-13;
    (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map(|j| {
            let (mut sa, mut sd) = (0.0f64, 0.0f64);
            for i in 0..n {
                if i == j || r[i] == 0.0 {
                    continue;
                }
                let (a, dd) = far_abs(&c[i], &c[j], e[i], e[j]);
                sa += a * r[i];
                sd += dd * r[i];
            }
            let (mut na, mut nd) = (0.0f64, 0.0f64);
            for &(i, _, _) in &d.rows[j] {
                if i == j || r[i] == 0.0 {
                    continue;
                }
                let (a, dd) = far_abs(&c[i], &c[j], e[i], e[j]);
                na += a * r[i];
                nd += dd * r[i];
            }
            let (sa, sd) = (0.5 * d.k * c[j].a * sa, 0.5 * d.k * c[j].a * sd);
            let (na, nd) = (0.5 * d.k * c[j].a * na, 0.5 * d.k * c[j].a * nd);
            ((sa - na).max(0.0) + m * sa, (sd - nd).max(0.0) + m * sd)
        })
        .unzip()
}

/// `(|A39_ji|, |D39_ji|) / (k a_j / 2)` of the pair (source `ci`, receiver `cj`) with
/// `e_i = e^{−2iφ_i}`, `e_j = e^{−2iφ_j}`: [`pair_far_field`] without trigonometry.
/// With `w = e^{2iα} = (Δx + iΔy)²/r²`: `a = −c0 cos t4`, `d = −c0 (sin t4 − sin(2α − 2φ_i))`,
/// `e^{i t4} = w² e_i e_j`, `c0 = k a_i a_j / (2 r²)`. Agrees with [`pair_far_field`] to
/// a few ulps (tested); the margin of [`far_abs_sums`] covers that.
#[inline]
fn far_abs(ci: &Crack, cj: &Crack, ei: C64, ej: C64) -> (f64, f64) {
    let (dx, dy) = (cj.x - ci.x, cj.y - ci.y);
    let r2 = dx * dx + dy * dy;
    let z = C64::new(dx * dx - dy * dy, 2.0 * dx * dy) / r2;
    let wi = z * ei;
    let t4 = wi * z * ej;
    let c = ci.a / r2;
    (c * t4.re.abs(), c * (t4.im - wi.im).abs())
}

/// Exact far coefficients of node `j` ([`LpData::far_row`]); none for a dense model, whose
/// rows hold every pair.
pub(crate) fn far_row_of(d: &LpData, j: usize) -> FarRow {
    if d.cracks.is_some() {
        d.far_row(j)
    } else {
        Vec::new()
    }
}

/// The enclosure and the bounds derived from it.
pub(crate) struct Enclosure {
    /// `|v_i − v_ref,i| ≤ radius_i` for every `v ∈ S(λ)`, `λ ≥ λ_e`.
    pub(crate) radius: Vec<f64>,
    /// `Σ_l |A39_il| R_l` and `Σ_l |D39_il| R_l` over the far pairs of each row, at `radius`.
    pub(crate) far_a: Vec<f64>,
    pub(crate) far_d: Vec<f64>,
    /// The row-sum ratio `ρ < 1` of the enclosure's M-matrix.
    pub(crate) rho: f64,
    /// Per node a lower bound of `λ1^(j)` (`+∞`: the node cannot reach both limits at
    /// any `λ ≥ lambda`).
    pub(crate) lower: Vec<f64>,
}

/// Outer rounds (each one direct pass over the far pairs) of [`enclosure`].
const OUTER: usize = 2;

/// Jacobi sweeps over the near field per outer round at most.
const INNER: usize = 200;

/// The enclosure of `S(λ_e)` around `v_ref` (with `kv_ref = K [v_ref; 0]`, exact), and
/// the node bounds (module doc, *Pruning*). `None` if the M-matrix
/// `diag(A) − |A − diag A| − f|D|` of the model is not strictly diagonally dominant.
///
/// `unit` is [`far_abs_sums`] at unit radius (the far row sums, which do not depend on
/// the centre or `λ_e`: computed once for all rounds).
pub(crate) fn enclosure(
    d: &LpData,
    kv_ref: &[f64],
    lambda_e: f64,
    unit: &(Vec<f64>, Vec<f64>),
) -> Option<Enclosure> {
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
    let (fa1, fd1) = (&unit.0, &unit.1);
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
    let mut fa_r = fa1.iter().map(|x| x * r0).collect::<Vec<f64>>();
    for outer in 0..OUTER {
        for _ in 0..INNER {
            let next: Vec<f64> = (0..n)
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| ((s[i] + near_abs(i, &r) + far[i]) / diag[i]).min(r[i]))
                .collect();
            let change = next.iter().zip(&r).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            r = next;
            if change <= 1e-6 * r.iter().fold(0.0f64, |m, x| m.max(*x)).max(f64::MIN_POSITIVE) {
                break;
            }
        }
        let (fa, fdn) = far_abs_sums(d, &r);
        far = (0..n).map(|i| fa[i] + d.f[i] * fdn[i]).collect();
        fd = fdn;
        fa_r = fa;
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
        far_a: fa_r,
        far_d: fd,
        rho,
        lower,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The trigonometry-free form equals [`pair_far_field`] to round-off (1e-13 relative
    /// of `c0`: a few ulps of the products, the margin of [`far_abs_sums`]).
    #[test]
    fn far_abs_matches_pair_far_field() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let k = 1.7;
        for _ in 0..2000 {
            let mk = |rng: &mut rand_chacha::ChaCha8Rng| Crack {
                x: rng.random_range(-3.0..3.0),
                y: rng.random_range(-3.0..3.0),
                a: rng.random_range(0.01..0.2),
                phi: rng.random_range(0.0..std::f64::consts::PI),
            };
            let (ci, cj) = (mk(&mut rng), mk(&mut rng));
            let p = pair_far_field(&ci, &cj, k);
            let e = |c: &Crack| C64::from_polar(1.0, -2.0 * c.phi);
            let (a, d) = far_abs(&ci, &cj, e(&ci), e(&cj));
            let s = 0.5 * k * cj.a;
            let c0 = 0.5 * k * ci.a * cj.a / ((ci.x - cj.x).powi(2) + (ci.y - cj.y).powi(2));
            assert!((s * a - p.a.abs()).abs() <= 1e-13 * c0, "{} vs {}", s * a, p.a);
            assert!((s * d - p.d.abs()).abs() <= 1e-13 * c0, "{} vs {}", s * d, p.d);
        }
    }
}
