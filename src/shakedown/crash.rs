//! Crash bases for the dual simplex: the fixed point `t = ±e_s + |G t|`, `G = A⁻¹ Dᵀ F`
//! (single source), the reduced-LP start (multi-source), and the weak-duality bounds of
//! the fixed-point duals.

use super::*;

pub(crate) struct CouplingOps {
    /// Cholesky factor of `A` (faer).
    pub(crate) llt: faer::linalg::solvers::Llt<f64>,
    /// `G = A⁻¹ Dᵀ F` formed explicitly (one O(N³) solve) when many applications follow.
    pub(crate) g: Option<faer::Mat<f64>>,
    /// The explicit `G` once formed ([`Self::explicit_g`]): λ2's interior point and the
    /// λ1 search share one solve.
    pub(crate) g_formed: std::sync::OnceLock<faer::Mat<f64>>,
}

impl CouplingOps {
    pub(crate) fn new(model: &Model) -> Option<CouplingOps> {
        let a = faer::Mat::<f64>::from_fn(model.n, model.n, |i, j| model.a[(i, j)]);
        Some(CouplingOps {
            llt: a.llt(faer::Side::Lower).ok()?,
            g: None,
            g_formed: std::sync::OnceLock::new(),
        })
    }

    /// `G = A⁻¹ Dᵀ F` explicitly (column-major), formed on first use.
    pub(crate) fn explicit_g(&self, model: &Model) -> &faer::Mat<f64> {
        use faer::linalg::solvers::Solve;
        self.g_formed.get_or_init(|| {
            let mut g = faer::Mat::<f64>::from_fn(model.n, model.n, |i, j| model.dt[(i, j)] * model.f[j]);
            self.llt.solve_in_place(g.as_mut());
            g
        })
    }

    /// Form `G` explicitly: worth it before hundreds of fixed points (the λ1 search).
    pub(crate) fn with_explicit_g(&self, model: &Model) -> CouplingOps {
        CouplingOps {
            llt: self.llt.clone(),
            g: Some(self.explicit_g(model).clone()),
            g_formed: std::sync::OnceLock::new(),
        }
    }

    /// `u = G t = A⁻¹ Dᵀ (F t)`.
    pub(crate) fn g_apply(&self, model: &Model, t: &[f64]) -> Vec<f64> {
        use faer::linalg::solvers::Solve;
        if let Some(g) = &self.g {
            let mut u = vec![0.0; model.n];
            // Row-wise dots of the column-major G would stride; accumulate columns instead.
            for (j, &tj) in t.iter().enumerate() {
                if tj != 0.0 {
                    for (ui, gij) in u.iter_mut().zip(g.col(j).iter()) {
                        *ui += gij * tj;
                    }
                }
            }
            return u;
        }
        let ft: Vec<f64> = t.iter().zip(&model.f).map(|(t, f)| t * f).collect();
        let w = crate::dense::mat_vec(model.dt.as_ref(), &ft);
        let mut col = faer::Col::<f64>::from_fn(model.n, |i| w[i]);
        self.llt.solve_in_place(col.as_mut().as_mat_mut());
        col.iter().copied().collect()
    }

    /// Fixed point `t_s = ts`, `t_i = |(G t)_i|` (i ≠ s), iterated from `t0` (or `ts e_s`)
    /// until the change is below `tol` relative. Returns `(t, u = G t)`.
    pub(crate) fn fixed_point(
        &self,
        model: &Model,
        s: usize,
        ts: f64,
        tol: f64,
        t0: Option<Vec<f64>>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        self.fixed_point_steps(model, s, ts, tol, t0, 2000)
    }

    /// As [`Self::fixed_point`] but returning the iterate after at most `steps`
    /// iterations (converged or not; `None` only on divergence).
    pub(crate) fn fixed_point_steps(
        &self,
        model: &Model,
        s: usize,
        ts: f64,
        tol: f64,
        t0: Option<Vec<f64>>,
        steps: usize,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut pin = vec![None; model.n];
        pin[s] = Some(ts);
        let t0 = t0.unwrap_or_else(|| pin.iter().map(|p| p.unwrap_or(0.0)).collect());
        self.pinned_fixed_point(model, &pin, tol, t0, steps)
    }

    /// Fixed point `t_i = pin_i` where pinned, `t_i = |(G t)_i|` elsewhere, iterated from
    /// `t` for at most `steps` iterations (stopping criteria of [`Self::fixed_point`]).
    pub(crate) fn pinned_fixed_point(
        &self,
        model: &Model,
        pin: &[Option<f64>],
        tol: f64,
        mut t: Vec<f64>,
        steps: usize,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = model.n;
        let mut prev = f64::INFINITY;
        for it in 0..steps.min(2000) {
            if it + 1 == steps {
                let u = self.g_apply(model, &t);
                return Some((t, u));
            }
            let u = self.g_apply(model, &t);
            let (mut diff, mut big) = (0.0_f64, 0.0_f64);
            for i in 0..n {
                let ti = pin[i].unwrap_or(u[i].abs());
                diff = diff.max((ti - t[i]).abs());
                big = big.max(ti.abs());
                t[i] = ti;
            }
            if !big.is_finite() || big > 1e8 {
                return None;
            }
            if diff <= tol * big || (diff <= 1e-11 * big && diff >= 0.9 * prev) {
                let u = self.g_apply(model, &t);
                return Some((t, u));
            }
            prev = diff;
        }
        None
    }
}

/// The type-A basis: row `(sgn u_i, i)` for every node but the source, both rows there.
pub(crate) fn crash_basis(n: usize, s: usize, u: &[f64]) -> Vec<usize> {
    (0..n)
        .map(|i| if i == s || u[i] >= 0.0 { i } else { n + i })
        .chain(std::iter::once(n + s))
        .collect()
}

/// The fixed point of node `s` for λ1 (`t_s = −1`) with its weak-duality bound, checked
/// every few iterations so that nodes whose bound already exceeds `level` stop early.
/// Returns `(bound, t)` (bound `0` if no valid bound could be made).
pub(crate) fn node_dual_bound(
    model: &Model,
    ops: &CouplingOps,
    s: usize,
    level: f64,
) -> Option<(f64, Vec<f64>)> {
    let mut t: Option<Vec<f64>> = None;
    // Iterations per stage (checks after 6, 10 and 14 iterations), then to 1e-9.
    for (k, tol) in [(6usize, 1e-4), (4, 1e-6), (4, 1e-8), (usize::MAX, 1e-9)] {
        let (tt, uu) = ops.fixed_point_steps(model, s, -1.0, tol, t.take(), k)?;
        let lb = dual_lower_bound(model, ops, s, &tt, &uu).unwrap_or(0.0);
        if lb > level || k == usize::MAX {
            return Some((lb, tt));
        }
        t = Some(tt);
    }
    None
}

/// Weak-duality lower bound on `λ1^(s)` from the fixed-point dual (`t_s = −1`), made
/// exactly feasible by inflating `t` until `t_i ≥ |(G t)_i|` is verified.
pub(crate) fn dual_lower_bound(
    model: &Model,
    ops: &CouplingOps,
    s: usize,
    t: &[f64],
    u: &[f64],
) -> Option<f64> {
    let n = model.n;
    let deficit = (0..n)
        .filter(|&i| i != s)
        .map(|i| u[i].abs() - t[i])
        .fold(0.0_f64, f64::max);
    let tmax = t.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut rho = if deficit > 0.0 { 2.0 * deficit } else { 0.0 };
    for _ in 0..8 {
        let tt: Vec<f64> = (0..n).map(|i| if i == s { t[i] } else { t[i] + rho }).collect();
        let uu = if rho > 0.0 {
            ops.g_apply(model, &tt)
        } else {
            u.to_vec()
        };
        if (0..n).all(|i| i == s || tt[i] >= uu[i].abs()) {
            let mut num = 0.0;
            let mut den = 0.0;
            for i in 0..n {
                let beta = 0.5 * (model.cp[i] + model.cm[i]);
                let delta = 0.5 * (model.cp[i] - model.cm[i]);
                num += model.f[i] * model.p0[i] * tt[i] - model.q0[i] * uu[i];
                den += beta * tt[i] + delta * uu[i];
            }
            return (den < 0.0).then(|| (num / den).max(0.0));
        }
        rho = (4.0 * rho).max(1e-15 * tmax.max(1.0));
    }
    None
}

/// The dual simplex from the single-source crash of each of `sources` in turn (the first
/// that is dual feasible); `None` if none is (or `G` does not contract). The pivots of
/// rejected starts are added to `wasted`.
pub(crate) fn single_source_simplex(
    model: &Model,
    lp: &Lp,
    ops: &CouplingOps,
    sources: &[usize],
    max_pivots: usize,
    wasted: &mut usize,
) -> Option<LpRun> {
    for &src in sources {
        let Some((_, u)) = ops.fixed_point(model, src, lp.spec.goal, 1e-14, None) else {
            continue;
        };
        // λ2-type crash needs both multipliers of the source ≥ 0: t_s = 1 ≥ |u_s|.
        if lp.spec.free.is_empty() && u[src].abs() > 1.0 {
            continue;
        }
        let run = dual_simplex(lp, crash_basis(model.n, src, &u), max_pivots, 0);
        match run.status {
            LpStatus::NotDualFeasible | LpStatus::Singular => *wasted += run.pivots,
            _ => return Some(run),
        }
    }
    None
}

impl Ctx {
    /// λ2 by the dual simplex from the multi-source crash, with the work of the reduced LP
    /// included in the counts; `None` if the crash is unavailable or not dual feasible.
    ///
    /// The reduced LP is λ2 of the `3N/5` weakest nodes alone (the others held at zero slip;
    /// solved the same way, recursively, down to [`MULTI_SOURCE_MIN`] nodes). Its optimal
    /// basis gives the critical set `C` (both rows), the set `Z` without a tight row and
    /// the multipliers `t_C`; the crash is the fixed point `t_C` pinned, `t_Z = 0`,
    /// `t_i = |(G t)_i|` elsewhere, with row `sgn (G t)_i` for every other node
    /// (`|Z| = |C| − 1`, so these are `N + 1` rows).
    pub(crate) fn multi_source_simplex(&self, max_pivots: usize) -> Option<LpRun> {
        let model = &self.model;
        let n = model.n;
        let ops = self.ops.as_ref()?;
        if n < MULTI_SOURCE_MIN || !model.prow.is_empty() {
            return None;
        }
        let maxp = pivot_cap(n + 1, max_pivots);
        let mut weak: Vec<usize> = self.order[..3 * n / 5].to_vec();
        weak.sort_unstable();
        let sub = Ctx::from_model(model.subset(&weak));
        let spec = LpSpec::lambda2();
        let sub_lp = Lp {
            data: &sub.data,
            spec: &spec,
            boxed: false,
        };
        let mut wasted = 0;
        let red = sub.multi_source_simplex(max_pivots).or_else(|| {
            single_source_simplex(
                &sub.model,
                &sub_lp,
                sub.ops.as_ref()?,
                &sub.sources(),
                maxp,
                &mut wasted,
            )
        })?;
        if red.status != LpStatus::Optimal {
            return None;
        }
        // Multipliers of the unnormalised rows: t = y⁺ + y⁻ of each reduced node.
        let m = weak.len();
        let mut yp = vec![0.0; m];
        let mut ym = vec![0.0; m];
        for (&r, &yr) in red.basis.iter().zip(&red.y) {
            let y = yr / sub.data.norm[r];
            match r {
                r if r < m => yp[r] = y,
                r if r < 2 * m => ym[r - m] = y,
                _ => return None, // λ ≥ 0 tight: nothing to learn
            }
        }
        let in_rows = |k: usize| red.basis.contains(&k);
        let mut pin = vec![None; n];
        let mut both = vec![false; n];
        for (k, &j) in weak.iter().enumerate() {
            match (in_rows(k), in_rows(m + k)) {
                (true, true) => {
                    pin[j] = Some(yp[k] + ym[k]);
                    both[j] = true;
                }
                (false, false) => pin[j] = Some(0.0),
                _ => {}
            }
        }
        let mut t0 = vec![0.0; n];
        for (k, &j) in weak.iter().enumerate() {
            t0[j] = yp[k] + ym[k];
        }
        let (_, u) = ops.pinned_fixed_point(model, &pin, 1e-12, t0, 2000)?;
        let basis: Vec<usize> = (0..n)
            .flat_map(|j| match (both[j], pin[j]) {
                (true, _) => vec![j, n + j],
                (false, Some(_)) => vec![],
                (false, None) => vec![if u[j] >= 0.0 { j } else { n + j }],
            })
            .collect();
        if basis.len() != n + 1 {
            return None;
        }
        let lp = Lp {
            data: &self.data,
            spec: &spec,
            boxed: false,
        };
        let mut run = dual_simplex(&lp, basis, maxp, 8);
        if matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular) {
            return None;
        }
        run.pivots += red.pivots + wasted;
        run.flips += red.flips;
        Some(run)
    }
}
