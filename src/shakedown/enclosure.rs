//! LP-free bounds from an enclosure of the safe region `S(0)` (used to prune the λ1 search).

use super::*;

/// A-priori (LP-free) bounds from an enclosure of `S(0)` ([`a_priori_bounds`]).
#[derive(Debug, Clone)]
pub struct AprioriBounds {
    /// `|v_i − v_ref,i| ≤ radius_i` for every `v ∈ S(λ)`, `λ ≥ 0`.
    pub radius: Vec<f64>,
    /// Upper bound on λ2 (`+∞` if no node limits it).
    pub lambda2_upper: f64,
    /// Per node a lower bound on `λ1^(j)` (`+∞`: node cannot reach both limits;
    /// frictionless nodes `+∞`, they are excluded from λ1).
    pub lambda1_lower: Vec<f64>,
    /// The row-sum ratio `ρ < 1` of the enclosure's M-matrix.
    pub rho: f64,
}

/// A-priori bounds from the enclosure `|v − v_ref| ≤ R` of `S(0)` with `v_ref = 0`
/// (`None` if the enclosure's M-matrix `diag(A) − |A − diag A| − F|D|` is not strictly
/// diagonally dominant). Derivation: for `v ∈ S(λ)`, `λ ≥ 0`, `z = v − v_ref`, the two rows
/// of node `i` give `|(A z)_i| ≤ S_i + f_i |(D z)_i|` with `S_i` the larger slack of `v_ref`
/// at `λ = 0`, hence `(diag A − |Ã| − F|D|) |z| ≤ S` and `|z| ≤ R` by Jacobi iteration from
/// above (every iterate is a valid bound). Then, from the node's width
/// `2(f P0_j − λ β_j + f (D v)_j)`: `λ2 ≤ min_j f_j (P0_j + (D v_ref)_j + Σ_l |D_jl| R_l)/β_j`
/// and `λ1^(j) ≥ f_j (P0_j + (D v_ref)_j − Σ_l |D_jl| R_l)/β_j`.
pub fn a_priori_bounds(sys: &FrictionSystem) -> Option<AprioriBounds> {
    let model = Model::new(sys);
    enclosure_bounds(&model, &vec![0.0; model.n])
}

/// Enclosure `|v − v_ref| ≤ R` of `S(0)` and the bounds derived from it
/// ([`a_priori_bounds`]).
pub(crate) fn enclosure_bounds(model: &Model, v_ref: &[f64]) -> Option<AprioriBounds> {
    let n = model.n;
    let av = crate::dense::mat_vec(model.a.as_ref(), v_ref);
    let dv = crate::dense::mat_vec(model.d.as_ref(), v_ref);
    // Larger slack of v_ref at λ = 0 per node (contact rows of frictionless nodes do not
    // bound |A z| and are not needed).
    let s: Vec<f64> = (0..n)
        .map(|i| {
            let sp = model.hp[i] - (av[i] - model.f[i] * dv[i]);
            let sm = model.hm[i] - (-av[i] - model.f[i] * dv[i]);
            sp.max(sm).max(0.0)
        })
        .collect();
    let nmat = Mat::from_fn(n, n, |i, l| {
        let off = if i == l { 0.0 } else { model.a[(i, l)].abs() };
        off + model.f[i] * model.d[(i, l)].abs()
    });
    let diag: Vec<f64> = (0..n).map(|i| model.a[(i, i)]).collect();
    let mut rho = 0.0_f64;
    for i in 0..n {
        rho = rho.max((0..n).map(|l| nmat[(i, l)]).sum::<f64>() / diag[i]);
    }
    if rho.is_nan() || rho >= 1.0 {
        return None;
    }
    let r0 = (0..n).map(|i| s[i] / diag[i]).fold(0.0_f64, f64::max) / (1.0 - rho);
    let mut r = crate::dense::col_full(n, r0);
    let sv = crate::dense::col(&s);
    for _ in 0..200 {
        let nr = nmat.mul_vec(&r);
        let next = Col::from_fn(n, |i| (sv[i] + nr[i]) / diag[i]);
        let change = r
            .iter()
            .zip(next.iter())
            .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs()));
        r = next;
        if change <= 1e-6 * r.amax().max(f64::MIN_POSITIVE) {
            break;
        }
    }
    let dabs_r = Col::from_fn(n, |j| (0..n).map(|l| model.d[(j, l)].abs() * r[l]).sum::<f64>());
    let mut lambda2_upper = f64::INFINITY;
    let mut lambda1_lower = vec![f64::INFINITY; n];
    for j in 0..n {
        let beta = model.q1[j].abs().max(model.f[j] * model.p1[j].abs());
        let f = model.f[j];
        let hi = f * (model.p0[j] + dv[j] + dabs_r[j]);
        let lo = f * (model.p0[j] + dv[j] - dabs_r[j]);
        if beta > 0.0 {
            lambda2_upper = lambda2_upper.min(hi / beta);
        }
        if f == 0.0 && model.p1[j] != 0.0 {
            lambda2_upper = lambda2_upper.min((model.p0[j] + dv[j] + dabs_r[j]) / model.p1[j].abs());
        }
        if f > 0.0 {
            lambda1_lower[j] = if beta > 0.0 {
                (lo / beta).max(0.0)
            } else if lo > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
        }
    }
    Some(AprioriBounds {
        radius: r.iter().copied().collect(),
        lambda2_upper: lambda2_upper.max(0.0),
        lambda1_lower,
        rho,
    })
}
