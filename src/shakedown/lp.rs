//! One LP by either method, and the per-system context (model, rows, coupling operators)
//! shared by λ1 and λ2.

use super::*;

pub(crate) struct LpResult {
    pub(crate) status: LpStatus,
    pub(crate) x: Vec<f64>,
    pub(crate) exact: bool,
    pub(crate) certificate: LpCertificate,
}

impl LpResult {
    /// The result of a simplex run, its work added to `cert`.
    pub(crate) fn from_run(run: LpRun, mut cert: LpCertificate) -> LpResult {
        cert.pivots += run.pivots;
        cert.flips += run.flips;
        cert.exact_vertex = run.status == LpStatus::Optimal;
        cert.primal_residual = run.primal_residual;
        cert.dual_residual = run.dual_residual;
        LpResult {
            status: run.status,
            x: run.x,
            exact: cert.exact_vertex,
            certificate: cert,
        }
    }
}

/// The pivot cap of an LP with `nc` columns: `max_pivots`, or `20 nc + 1000` for `0`.
pub(crate) fn pivot_cap(nc: usize, max_pivots: usize) -> usize {
    if max_pivots == 0 {
        20 * nc + 1000
    } else {
        max_pivots
    }
}

pub(crate) fn solve_lp(
    model: &Model,
    data: &LpData,
    ops: Option<&CouplingOps>,
    spec: &LpSpec,
    sources: &[usize],
    method: LpMethod,
    max_pivots: usize,
) -> LpResult {
    let maxp = pivot_cap(data.nc, max_pivots);
    let lp = Lp {
        data,
        spec,
        boxed: false,
    };
    let mut cert = LpCertificate {
        method: Some(method),
        ..Default::default()
    };
    let from_run = LpResult::from_run;
    if method == LpMethod::InteriorPoint {
        // clarabel stalls on some infeasible problems with the node's two rows as
        // equalities; the equivalent form keeps them as inequalities and adds the
        // reversed width row `width_j ≤ 0` (both rows tight ⇔ width 0).
        let plain = LpSpec {
            goal: spec.goal,
            free: vec![],
        };
        let aug = spec
            .free
            .first()
            .map(|&j| data.with_row(width_row(model, j % model.n)));
        // The LP clarabel solves (the augmented form for a node LP).
        let solved = match &aug {
            Some(aug) => Lp {
                data: aug,
                spec: &plain,
                boxed: false,
            },
            None => Lp {
                data,
                spec,
                boxed: false,
            },
        };
        let ipm = run_clarabel(&solved);
        cert.ipm_iterations = ipm.iterations;
        let mut ipm = ipm;
        if ipm.status != LpStatus::Optimal {
            // An infeasibility claim is kept only with a verified ray; a stalled run's
            // multipliers are tried as a ray too (a verified ray proves infeasibility
            // whatever produced it).
            cert.farkas_margin = farkas_margin(&solved, &ipm.z)
                .or_else(|| farkas_margin(&solved, &refined_ray(&solved, &ipm.z)));
            if cert.farkas_margin.is_some() {
                ipm.status = LpStatus::Infeasible;
            }
        }
        if ipm.status != LpStatus::Optimal {
            return LpResult {
                status: ipm.status,
                x: vec![],
                exact: false,
                certificate: cert,
            };
        }
        // Polish: the N+1 rows with the largest duals (free rows first) as a basis.
        let mut idx: Vec<usize> = (0..data.m).filter(|r| !lp.is_free(*r)).collect();
        idx.sort_by(|&a, &b| ipm.z[b].total_cmp(&ipm.z[a]).then(a.cmp(&b)));
        let mut basis = spec.free.clone();
        basis.extend(idx.into_iter().take(data.nc - spec.free.len()));
        let run = dual_simplex(&lp, basis, 4 * data.nc + 100, 0);
        if run.status == LpStatus::Optimal {
            return from_run(run, cert);
        }
        if ipm.almost {
            // Reduced accuracy and not certified by a vertex: no number.
            return LpResult {
                status: LpStatus::Failed,
                x: vec![],
                exact: false,
                certificate: cert,
            };
        }
        let mut s = vec![0.0; data.m];
        lp.slacks(&ipm.x, &mut s);
        cert.primal_residual = s
            .iter()
            .enumerate()
            .map(|(r, v)| if lp.is_free(r) { v.abs() } else { (-v).max(0.0) })
            .fold(0.0_f64, f64::max);
        cert.dual_residual = ipm.r_dual;
        let _ = ipm.r_prim;
        return LpResult {
            status: LpStatus::Optimal,
            x: ipm.x,
            exact: false,
            certificate: cert,
        };
    }
    if let Some(ops) = ops
        && let Some(run) = single_source_simplex(model, &lp, ops, sources, maxp, &mut cert.pivots)
    {
        return from_run(run, cert);
    }
    // Fallback: artificial box; any basis of box rows matching sgn(goal) is dual feasible.
    cert.fallback = true;
    let lpb = Lp {
        data,
        spec,
        boxed: true,
    };
    let nc = data.nc;
    let basis: Vec<usize> = (0..nc)
        .map(|c| {
            if c == nc - 1 && spec.goal < 0.0 {
                data.m + 2 * c + 1
            } else {
                data.m + 2 * c
            }
        })
        .collect();
    let run = dual_simplex(&lpb, basis, maxp.max(40 * nc + 1000), 0);
    from_run(run, cert)
}

/// Verified Farkas certificate of infeasibility of `W x ≤ h` (free rows equalities) from
/// multipliers `y` (an interior-point infeasibility certificate; negative entries of
/// non-free rows are set to 0). For any `x`, `yᵀ W x ≤ yᵀ h` on the feasible set, i.e.
/// `rᵀ x ≤ hᵀ y` with `r = Wᵀ y`; if `hᵀ y + BOX ‖r‖₁ < 0` no point with `|x_i| ≤ BOX`
/// is feasible (the same box the simplex's bounded form uses: a solution outside it is
/// reported unbounded there). The residual `r` is formed in f64 with unit-length rows, so
/// its round-off is at most `(nc + m) ε Σ|y|` per entry; that is added to `‖r‖₁`.
/// Returns the margin relative to `Σ|y|` when positive, else `None` (not proved).
pub(crate) fn farkas_margin(lp: &Lp, y: &[f64]) -> Option<f64> {
    let (m, nc) = (lp.data.m, lp.data.nc);
    if y.len() != m || y.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let yc: Vec<f64> = (0..m)
        .map(|r| if lp.is_free(r) { y[r] } else { y[r].max(0.0) })
        .collect();
    let ysum: f64 = yc.iter().map(|v| v.abs()).sum();
    if ysum <= 0.0 {
        return None;
    }
    let mut res = vec![0.0; nc];
    let mut hy = 0.0;
    for (r, &yr) in yc.iter().enumerate() {
        if yr != 0.0 {
            for (o, w) in res.iter_mut().zip(&lp.data.w[r * nc..(r + 1) * nc]) {
                *o += w * yr;
            }
            hy += lp.data.h[r] * yr;
        }
    }
    let roundoff = (nc + m) as f64 * f64::EPSILON * ysum;
    let r1: f64 = res.iter().map(|v| v.abs() + roundoff).sum();
    let margin = (-hy - BOX * r1) / ysum;
    (margin > 0.0).then_some(margin)
}

/// An interior-point ray `y` made exact where it can be: the rows of its support (free
/// rows, and rows with `y_r > 1e-8 max y`) keep the part of `y` orthogonal to the column
/// space of their `W` rows (`y_S − U_r U_rᵀ y_S`, `U_r` the left singular vectors of
/// `W_S` with singular values above `1e-9` of the largest), so that `Wᵀ y` drops from the
/// interior point's tolerance to round-off. Clarabel's rays of the node LPs of nearly
/// dependent rows (the nodes of one crack of the higher-order model) leave `‖Wᵀy‖₁` a
/// thousandth of `|hᵀy|`, too large for the box bound of [`farkas_margin`]. This only
/// proposes a candidate: [`farkas_margin`] verifies it. Returns `y` unchanged if the SVD
/// fails. Cost: one SVD of `|S| × nc`.
pub(crate) fn refined_ray(lp: &Lp, y: &[f64]) -> Vec<f64> {
    let (m, nc) = (lp.data.m, lp.data.nc);
    if y.len() != m || y.iter().any(|v| !v.is_finite()) {
        return y.to_vec();
    }
    let ymax = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let support: Vec<usize> = (0..m)
        .filter(|&r| {
            if lp.is_free(r) {
                y[r] != 0.0
            } else {
                y[r] > 1e-8 * ymax
            }
        })
        .collect();
    if support.is_empty() {
        return y.to_vec();
    }
    let a = faer::Mat::<f64>::from_fn(support.len(), nc, |i, c| lp.data.w[support[i] * nc + c]);
    let Ok(svd) = a.thin_svd() else {
        return y.to_vec();
    };
    let (u, sv) = (svd.U(), svd.S().column_vector());
    let smax = (0..sv.nrows()).fold(0.0f64, |a, i| a.max(sv[i]));
    let mut ys: Vec<f64> = support.iter().map(|&r| y[r]).collect();
    for k in 0..sv.nrows() {
        if sv[k] > 1e-9 * smax {
            let d: f64 = (0..ys.len()).map(|i| u[(i, k)] * ys[i]).sum();
            for (i, v) in ys.iter_mut().enumerate() {
                *v -= d * u[(i, k)];
            }
        }
    }
    let mut out = vec![0.0; m];
    for (&r, v) in support.iter().zip(ys) {
        out[r] = v;
    }
    out
}

pub(crate) struct Ctx {
    pub(crate) model: Model,
    pub(crate) data: LpData,
    pub(crate) ops: Option<CouplingOps>,
    /// Nodes ordered by their uncoupled bound (crash sources for λ2).
    pub(crate) order: Vec<usize>,
    /// The problem's own λ scale `max_r |h_r| / max_r c_r` over the (normalised,
    /// non-dimensional) rows: a λ below `ZERO_LAMBDA_REL` times it is round-off.
    pub(crate) lambda_scale: f64,
}

impl Ctx {
    pub(crate) fn new(sys: &FrictionSystem) -> Ctx {
        Ctx::from_model(Model::new(sys))
    }

    pub(crate) fn from_model(model: Model) -> Ctx {
        let data = LpData::build(&model, Column::Amplitude);
        let ops = CouplingOps::new(&model);
        let mut keyed: Vec<(f64, usize)> = (0..model.n)
            .map(|j| {
                let load = NodeLoad {
                    p0: model.p0[j],
                    p1: model.p1[j],
                    q1: model.q1[j],
                };
                let l = match node_bound(&load, model.f[j]) {
                    NodeBound::NoSafeState => -1.0,
                    NodeBound::Bounded { lambda, .. } => lambda,
                    NodeBound::Unbounded => f64::INFINITY,
                };
                (l, j)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let rows = data.m - 1;
        let hmax = data.h[..rows].iter().fold(0.0_f64, |m, h| m.max(h.abs()));
        let cmax = (0..rows).fold(0.0_f64, |m, r| m.max(data.w[r * data.nc + data.nc - 1]));
        let lambda_scale = if cmax > 0.0 { hmax / cmax } else { 0.0 };
        Ctx {
            model,
            data,
            ops,
            order: keyed.into_iter().map(|k| k.1).collect(),
            lambda_scale,
        }
    }

    /// The λ of an LP solution `x = (v̂, λ)`, clamped at 0 and set to 0 when it is zero to
    /// round-off: below `ZERO_LAMBDA_REL` times the problem's λ scale.
    pub(crate) fn lambda_of(&self, x: &[f64]) -> f64 {
        let l = x[self.model.n].max(0.0);
        if l <= ZERO_LAMBDA_REL * self.lambda_scale {
            0.0
        } else {
            l
        }
    }
}
