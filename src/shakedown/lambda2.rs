//! λ2, the largest λ with a safe state: one LP, started from the interior-point crash
//! (N ≥ `IPM_MIN`), the multi-source crash (N ≥ `MULTI_SOURCE_MIN`) or the single-source
//! fixed-point crash, certified by the dual simplex.

use super::*;

/// λ2 and its maximising safe slip.
#[derive(Debug, Clone, Serialize)]
pub struct Lambda2Bound {
    /// λ2, or `None` (see `status` and `reason`).
    pub lambda2: Option<f64>,
    /// Status of this bound.
    pub status: ShakedownStatus,
    /// A maximising safe slip `v` (length N; empty without λ2). In the coupled case the
    /// optimum is generically unique; with `D = 0` it is one vertex of a larger face.
    pub safe_slip: Vec<f64>,
    /// Nodes with both compressed rows tight at the optimum (0-based).
    pub critical_nodes: Vec<usize>,
    /// The node at `P = 0` if separation-limited.
    pub separation_node: Option<usize>,
    /// Why there is no number, if there is none.
    pub reason: Option<String>,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// λ2 alone (with its safe slip), by `method`.
pub fn lambda2_bound(sys: &FrictionSystem, method: LpMethod) -> Lambda2Bound {
    let ctx = Ctx::new(sys);
    ctx.lambda2(method, 0)
}

impl Ctx {
    pub(crate) fn lambda2(&self, method: LpMethod, max_pivots: usize) -> Lambda2Bound {
        let spec = LpSpec::lambda2();
        // No row loads λ (zero amplitude) and v = 0 is safe: λ2 = ∞ without an LP (the
        // simplex can cycle on this degenerate unbounded problem).
        let m = self.data.m - 1;
        if (0..m).all(|r| self.data.raw_e[r] == 0.0 && self.data.h[r] >= 0.0) {
            return self.lambda2_result(
                &spec,
                LpResult {
                    status: LpStatus::Unbounded,
                    x: vec![],
                    exact: true,
                    certificate: LpCertificate {
                        method: Some(method),
                        ..Default::default()
                    },
                },
            );
        }
        let (crashed, ipm_iterations, ipm_bracket) = if method == LpMethod::Simplex {
            let (run, its, bracket) = self.ipm_simplex(max_pivots);
            (
                run.or_else(|| self.multi_source_simplex(max_pivots)),
                its,
                bracket,
            )
        } else {
            (None, 0, None)
        };
        let res = match crashed {
            Some(run) => LpResult::from_run(
                run,
                LpCertificate {
                    method: Some(method),
                    ipm_iterations,
                    ipm_bracket,
                    ..Default::default()
                },
            ),
            None => solve_lp(
                &self.model,
                &self.data,
                self.ops.as_ref(),
                &spec,
                &self.sources(),
                method,
                max_pivots,
            ),
        };
        self.lambda2_result(&spec, res)
    }

    /// The [`Lambda2Bound`] of a solved λ2 LP.
    pub(crate) fn lambda2_result(&self, spec: &LpSpec, res: LpResult) -> Lambda2Bound {
        let mut out = Lambda2Bound {
            lambda2: None,
            status: ShakedownStatus::SolverFailed,
            safe_slip: vec![],
            critical_nodes: vec![],
            separation_node: None,
            reason: None,
            certificate: res.certificate.clone(),
        };
        match res.status {
            LpStatus::Optimal => {
                let n = self.model.n;
                let lambda = self.lambda_of(&res.x);
                let v = self.model.unscale_v(&res.x);
                let tol = if res.exact { TIGHT_TOL } else { TIGHT_TOL_IPM };
                let lp = Lp {
                    data: &self.data,
                    spec,
                    boxed: false,
                };
                let mut s = vec![0.0; self.data.m];
                lp.slacks(&res.x, &mut s);
                out.critical_nodes = (0..n).filter(|&j| s[j] <= tol && s[n + j] <= tol).collect();
                out.separation_node = self.model.separation_node(&v, lambda, tol);
                out.status = if out.separation_node.is_some() {
                    ShakedownStatus::SeparationLimited
                } else {
                    ShakedownStatus::Ok
                };
                out.lambda2 = Some(lambda);
                out.safe_slip = v;
            }
            LpStatus::Infeasible => {
                out.status = ShakedownStatus::NoSafeState;
                out.reason = Some("no safe slip exists even at lambda = 0".into());
            }
            LpStatus::Unbounded => {
                out.status = ShakedownStatus::Unbounded;
                out.reason = Some(
                    "a safe slip exists for every lambda (the amplitude does not load the friction limits)"
                        .into(),
                );
            }
            other => {
                out.reason = Some(format!("LP solver: {other:?}"));
            }
        }
        out
    }

    /// Single-source crash candidates for λ2: the three weakest nodes.
    pub(crate) fn sources(&self) -> Vec<usize> {
        self.order.iter().take(3).copied().collect()
    }

    /// λ2 by the dual simplex from the interior-point crash ([`ipm`]):
    /// `(run, iterations, bracket)`, the run `None` if the crash is unavailable
    /// (N < [`IPM_MIN`], frictionless nodes, `A` not positive definite), the interior point
    /// did not converge, or its basis is not dual feasible. The iterations (and the
    /// bracket, if reached) are reported either way.
    pub(crate) fn ipm_simplex(&self, max_pivots: usize) -> (Option<LpRun>, usize, Option<[f64; 2]>) {
        let model = &self.model;
        let n = model.n;
        let Some(ops) = self.ops.as_ref() else {
            return (None, 0, None);
        };
        if n < IPM_MIN || !model.prow.is_empty() {
            return (None, 0, None);
        }
        let g = ops.explicit_g(model);
        let gt = g.transpose().to_owned();
        let spec = LpSpec::lambda2();
        let lp = Lp {
            data: &self.data,
            spec: &spec,
            boxed: false,
        };
        let maxp = pivot_cap(n + 1, max_pivots);
        // The simplex accepts the interior point's basis if it is dual feasible (after at
        // most eight sign repairs); it then only certifies the vertex.
        let (out, iterations) = ipm::lambda2_crash(model, g, &gt, |crash| {
            let run = dual_simplex(&lp, crash.basis, maxp, 8);
            (!matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular))
                .then_some((run, [crash.lower, crash.upper]))
        });
        match out {
            Some((run, bracket)) => (Some(run), iterations, Some(bracket)),
            None => (None, iterations, None),
        }
    }
}
