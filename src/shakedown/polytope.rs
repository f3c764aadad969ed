//! The safe region `S(λ)` as a polytope in slip space, and its Chebyshev centre.

use super::*;

/// The safe region `S(λ)` as `G v ≤ h` (rows labelled).
#[derive(Debug, Clone)]
pub struct SlipPolytope {
    /// Row matrix (rows × N).
    pub g: Mat<f64>,
    /// Right-hand side.
    pub h: Col<f64>,
    /// What each row is.
    pub rows: Vec<PolytopeRow>,
}

/// Label of one polytope row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolytopeRow {
    /// Node (0-based).
    pub node: usize,
    /// Load coordinate of the row.
    pub g: f64,
    /// Kind of inequality.
    pub kind: RowKind,
}

/// Kind of a safe-region inequality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    /// `Q − f P ≤ 0` (no backward slip, `v̇ < 0` would need `Q = fP`).
    Forward,
    /// `−Q − f P ≤ 0`.
    Backward,
    /// `P ≥ 0` (kept only for frictionless nodes, implied otherwise).
    Contact,
}

impl SlipPolytope {
    /// Largest violation `max_r (G v − h)_r` (≤ 0 inside).
    pub fn max_violation(&self, v: &[f64]) -> f64 {
        let gv = crate::dense::mat_vec(self.g.as_ref(), v);
        (0..self.h.len())
            .map(|r| gv[r] - self.h[r])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A central point of `S(λ)`: the Chebyshev centre (largest Euclidean ball in slip space).
#[derive(Debug, Clone, Serialize)]
pub struct ChebyshevSlip {
    /// The centre `v` (length N), `None` if `S(λ)` is empty or the LP failed.
    pub slip: Option<Vec<f64>>,
    /// Ball radius in slip units (0 at `λ = λ2`).
    pub radius: f64,
    /// `Ok`, `NoSafeState`, `Unbounded` (region unbounded), `SolverFailed`.
    pub status: ShakedownStatus,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// The safe region `S(λ)` at the given load coordinates: for each `g` in `g_values` and
/// each node the forward and backward friction rows, plus `P ≥ 0` rows for frictionless
/// nodes (implied otherwise). With `g_values = [−1, 1]` these are the 4N rows; for
/// `λ ≥ 0` half of them are dominated (module docs).
pub fn admissible_slip_polytope(
    sys: &FrictionSystem,
    lambda: f64,
    g_values: &[f64],
) -> Result<SlipPolytope, InputError> {
    check_lambda(lambda)?;
    if g_values.is_empty() || g_values.iter().any(|g| !g.is_finite()) {
        return Err(InputError::invalid(
            "g_values",
            "must be a non-empty list of finite load coordinates",
        ));
    }
    let n = sys.n();
    let ks = &sys.stiffness;
    let mut rows = Vec::new();
    let mut gmat: Vec<f64> = Vec::new();
    let mut h = Vec::new();
    for &g in g_values {
        for j in 0..n {
            let f = sys.friction[j];
            let (q0, p0) = (sys.mean_load[j], sys.mean_load[n + j]);
            let (q1, p1) = (sys.amplitude[j], sys.amplitude[n + j]);
            let (q, p) = (q0 + lambda * g * q1, p0 + lambda * g * p1);
            for (s, kind) in [(1.0, RowKind::Forward), (-1.0, RowKind::Backward)] {
                gmat.extend((0..n).map(|i| s * ks[(j, i)] - f * ks[(n + j, i)]));
                h.push(-(s * q - f * p));
                rows.push(PolytopeRow { node: j, g, kind });
            }
            if f == 0.0 {
                gmat.extend((0..n).map(|i| -ks[(n + j, i)]));
                h.push(p);
                rows.push(PolytopeRow {
                    node: j,
                    g,
                    kind: RowKind::Contact,
                });
            }
        }
    }
    Ok(SlipPolytope {
        g: crate::dense::mat_from_rows(rows.len(), n, &gmat),
        h: crate::dense::col(&h),
        rows,
    })
}

/// A central safe slip at `λ` (the Chebyshev centre of `S(λ)`), `None` if `S(λ)` is
/// empty (or the LP failed / the region is unbounded; see [`chebyshev_slip`]).
pub fn safe_slip(sys: &FrictionSystem, lambda: f64) -> Result<Option<Vec<f64>>, InputError> {
    Ok(chebyshev_slip(sys, lambda, LpMethod::Simplex)?.slip)
}

/// The Chebyshev centre of `S(λ)`: `max r` s.t. `G_r v + ‖G_r‖ r ≤ h_r`, `r ≥ 0`
/// (compressed rows). `radius = 0` at `λ = λ2`.
pub fn chebyshev_slip(
    sys: &FrictionSystem,
    lambda: f64,
    method: LpMethod,
) -> Result<ChebyshevSlip, InputError> {
    check_lambda(lambda)?;
    let model = Model::new(sys);
    let data = LpData::build(&model, Column::Chebyshev(lambda));
    let ops = CouplingOps::new(&model);
    let n = model.n;
    // Source of the crash: the node with the smallest uncoupled radius.
    let mut src: Vec<(f64, usize)> = (0..n)
        .map(|j| {
            let w = model.hp[j] + model.hm[j] - lambda * (model.cp[j] + model.cm[j]);
            (w / (data.raw_e[j] + data.raw_e[n + j]).max(1e-300), j)
        })
        .collect();
    src.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let sources: Vec<usize> = src.iter().take(3).map(|x| x.1).collect();
    let spec = LpSpec::lambda2();
    let res = solve_lp(&model, &data, ops.as_ref(), &spec, &sources, method, 0);
    let mut out = ChebyshevSlip {
        slip: None,
        radius: 0.0,
        status: ShakedownStatus::SolverFailed,
        certificate: res.certificate.clone(),
    };
    match res.status {
        LpStatus::Optimal => {
            out.radius = res.x[n] * model.fs / model.ks;
            out.slip = Some(model.unscale_v(&res.x));
            out.status = ShakedownStatus::Ok;
        }
        LpStatus::Infeasible => out.status = ShakedownStatus::NoSafeState,
        LpStatus::Unbounded => out.status = ShakedownStatus::Unbounded,
        _ => {}
    }
    Ok(out)
}

pub(crate) fn check_lambda(lambda: f64) -> Result<(), InputError> {
    if lambda.is_finite() && lambda >= 0.0 {
        Ok(())
    } else {
        Err(InputError::invalid(
            "lambda",
            format!("load factor must satisfy 0 ≤ lambda < inf, got {lambda}"),
        ))
    }
}
