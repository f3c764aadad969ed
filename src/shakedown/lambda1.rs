//! λ1 by the extremal-constraint criterion: one LP per node (both rows of the node tight,
//! minimise λ), with a-priori and weak-duality pruning so that only a few node LPs are
//! solved; the search solves rounds of node LPs in parallel (sizes 1, 2, 4, …
//! [`SEARCH_ROUND_MAX`], each against the best value at its start, folded in candidate
//! order, so that every count is independent of threads and timing) and is exact (a node is
//! skipped only if a rigorous lower bound exceeds the best value found).

use super::*;

/// `λ1^(j)` of one node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeLambda1 {
    /// The node (0-based).
    pub node: usize,
    /// `λ1^(j)`, or `None` if the node cannot reach both limits in any `S(λ)` (or failure).
    pub lambda1: Option<f64>,
    /// Status.
    pub status: ShakedownStatus,
    /// The minimising slip (empty without a value).
    pub slip: Vec<f64>,
    /// Node at `P = 0` at the optimum, if any.
    pub separation_node: Option<usize>,
    /// Reason when there is no value.
    pub reason: Option<String>,
    /// Certificate.
    pub certificate: LpCertificate,
}

/// λ1 over all nodes with search statistics.
#[derive(Debug, Clone, Serialize)]
pub struct Lambda1Bound {
    /// λ1, or `None`.
    pub lambda1: Option<f64>,
    /// The minimising node (0-based).
    pub node: Option<usize>,
    /// Status.
    pub status: ShakedownStatus,
    /// Node at `P = 0` at the minimiser, if any.
    pub separation_node: Option<usize>,
    /// Minimising slip (empty without a value).
    pub slip: Vec<f64>,
    /// Reason when there is no value.
    pub reason: Option<String>,
    /// Frictional nodes considered.
    pub frictional_nodes: usize,
    /// Nodes excluded by the a-priori enclosure bound. This and the next three are work
    /// counters: on more than one thread they depend on thread timing (the pruning bound
    /// tightens as threads finish nodes), as timings do; λ1, `node` and `slip` do not.
    pub pruned_a_priori: usize,
    /// Nodes excluded by the fixed-point dual bound.
    pub pruned_dual: usize,
    /// Node LPs solved.
    pub lps_solved: usize,
    /// Of those, infeasible (node cannot reach both limits).
    pub infeasible: usize,
    /// Nodes whose LP failed and could not be excluded by a bound. A failed node whose lower
    /// bound is λ1 (to the pruning margin), e.g. any node when λ1 = 0, can at most tie with
    /// the minimiser and is not listed: the value is certified, and `node` is the least
    /// certified minimiser.
    pub failed_nodes: Vec<usize>,
    /// Certificate of the minimiser's LP.
    pub certificate: LpCertificate,
}

/// `λ1^(j)` of one node (its own LP, no pruning).
pub fn node_lambda1(sys: &FrictionSystem, node: usize, method: LpMethod) -> Result<NodeLambda1, InputError> {
    if node >= sys.n() {
        return Err(InputError::invalid(
            "node",
            format!("must be < N = {}, got {node}", sys.n()),
        ));
    }
    let ctx = Ctx::new(sys);
    Ok(ctx.node_lambda1(node, method, 0))
}
/// Work counters of the λ1 search.
#[derive(Default)]
pub(crate) struct SearchCounts {
    pub(crate) visited: usize,
    pub(crate) pruned_dual: usize,
    pub(crate) lps: usize,
    pub(crate) infeasible: usize,
    pub(crate) pivots: usize,
    pub(crate) flips: usize,
    pub(crate) ipm_iterations: usize,
    /// Failed node LPs with their lower bound.
    pub(crate) failed: Vec<(usize, f64)>,
}

/// Largest round of node LPs the λ1 search solves in parallel (rounds grow 1, 2, 4, … up to
/// this): enough to keep 16 cores busy once the first rounds have set a level that prunes.
const SEARCH_ROUND_MAX: usize = 16;

impl Ctx {
    pub(crate) fn node_spec(&self, j: usize) -> LpSpec {
        LpSpec {
            goal: -1.0,
            free: vec![j, self.model.n + j],
        }
    }

    pub(crate) fn node_lambda1(&self, j: usize, method: LpMethod, max_pivots: usize) -> NodeLambda1 {
        if self.model.f[j] == 0.0 {
            return self.node_result(
                j,
                LpResult {
                    status: LpStatus::Failed,
                    x: vec![],
                    exact: false,
                    certificate: LpCertificate::default(),
                },
            );
        }
        let spec = self.node_spec(j);
        let res = solve_lp(
            &self.model,
            &self.data,
            self.ops.as_ref(),
            &spec,
            &[j],
            method,
            max_pivots,
        );
        let res = if method == LpMethod::Simplex
            && !matches!(res.status, LpStatus::Optimal | LpStatus::Infeasible)
        {
            self.certified_ipm_fallback(&spec, j, max_pivots, res)
        } else {
            res
        };
        self.node_result(j, res)
    }

    pub(crate) fn node_result(&self, j: usize, res: LpResult) -> NodeLambda1 {
        let mut out = NodeLambda1 {
            node: j,
            lambda1: None,
            status: ShakedownStatus::SolverFailed,
            slip: vec![],
            separation_node: None,
            reason: None,
            certificate: res.certificate.clone(),
        };
        if self.model.f[j] == 0.0 {
            out.status = ShakedownStatus::NotComputed;
            out.reason = Some("frictionless node (cannot dissipate)".into());
            return out;
        }
        match res.status {
            LpStatus::Optimal => {
                let lambda = self.lambda_of(&res.x);
                let v = self.model.unscale_v(&res.x);
                let tol = if res.exact { TIGHT_TOL } else { TIGHT_TOL_IPM };
                out.separation_node = self.model.separation_node(&v, lambda, tol);
                out.status = if out.separation_node.is_some() {
                    ShakedownStatus::SeparationLimited
                } else {
                    ShakedownStatus::Ok
                };
                out.lambda1 = Some(lambda);
                out.slip = v;
            }
            LpStatus::Infeasible => {
                out.status = ShakedownStatus::Ok;
                out.reason = Some("the node cannot reach both slip limits in any S(lambda)".into());
            }
            LpStatus::Unbounded => {
                out.status = ShakedownStatus::Unbounded;
                out.reason = Some("unbounded".into());
            }
            other => out.reason = Some(format!("LP solver: {other:?}")),
        }
        out
    }

    pub(crate) fn lambda1_search(
        &self,
        opts: &ShakedownOptions,
        l2: &Lambda2Bound,
        stats: &mut ShakedownStats,
    ) -> Lambda1Bound {
        let model = &self.model;
        let n = model.n;
        let frictional: Vec<usize> = (0..n).filter(|&j| model.f[j] > 0.0).collect();
        let mut out = Lambda1Bound {
            lambda1: None,
            node: None,
            status: ShakedownStatus::SolverFailed,
            separation_node: None,
            slip: vec![],
            reason: None,
            frictional_nodes: frictional.len(),
            pruned_a_priori: 0,
            pruned_dual: 0,
            lps_solved: 0,
            infeasible: 0,
            failed_nodes: vec![],
            certificate: LpCertificate::default(),
        };
        if l2.status == ShakedownStatus::NoSafeState {
            out.status = ShakedownStatus::NoSafeState;
            out.reason = Some("no safe state at lambda = 0".into());
            return out;
        }
        if frictional.is_empty() {
            // f = 0 everywhere: Q ≡ 0, nothing slips against friction, nothing dissipates.
            out.status = ShakedownStatus::NotComputed;
            out.reason = Some(
                "every node is frictionless (f = 0): no node dissipates, so lambda1 is not defined".into(),
            );
            return out;
        }
        let threshold = l2.lambda2.unwrap_or(f64::INFINITY);
        let v_ref = if l2.safe_slip.is_empty() {
            vec![0.0; n]
        } else {
            l2.safe_slip.clone()
        };
        let lb0: Vec<f64> = match enclosure_bounds(model, &v_ref) {
            Some(b) => b.lambda1_lower,
            None => vec![0.0; n],
        };
        // Pruning margin: relative, plus the round-off floor of a zero λ (`lambda_of`), so
        // that nodes tying at λ = 0 are all visited whatever the units.
        let floor = ZERO_LAMBDA_REL * self.lambda_scale;
        let slack = |x: f64| x + 1e-9 * x.abs() + floor;
        let mut cand: Vec<usize> = frictional
            .iter()
            .copied()
            .filter(|&j| lb0[j] <= slack(threshold))
            .collect();
        out.pruned_a_priori = frictional.len() - cand.len();
        let rank: Vec<usize> = {
            let mut r = vec![0; n];
            for (k, &j) in self.order.iter().enumerate() {
                r[j] = k;
            }
            r
        };
        cand.sort_by(|&a, &b| lb0[a].total_cmp(&lb0[b]).then(rank[a].cmp(&rank[b])));
        // (value, node, result) of the best node so far.
        let mut best: Option<(f64, usize, NodeLambda1)> = None;
        let level =
            |b: &Option<(f64, usize, NodeLambda1)>| b.as_ref().map_or(threshold, |x| x.0.min(threshold));
        let mut c = SearchCounts::default();
        let method = opts.method;
        // Many fixed points follow: one O(N³) solve for G makes each application a matvec.
        let explicit = if method == LpMethod::Simplex && cand.len() > 64 {
            self.ops.as_ref().map(|o| o.with_explicit_g(model))
        } else {
            None
        };
        let ops_fp = explicit.as_ref().or(self.ops.as_ref());
        // Rounds of candidates of sizes 1, 2, 4, … SEARCH_ROUND_MAX, each solved in parallel
        // against the level at the round's start and folded in candidate order: every count
        // and every failed node is the same whatever the number of threads or their timing.
        let mut k = 0;
        let mut round = 1;
        while k < cand.len() {
            let lev = level(&best);
            let cut = slack(lev);
            // Candidates are sorted by lb0: past the first excluded one all are excluded.
            let end = (k + round).min(cand.len());
            let end = k + cand[k..end].iter().take_while(|&&j| lb0[j] <= cut).count();
            if end == k {
                break;
            }
            let results: Vec<_> = cand[k..end]
                .par_iter()
                .map(|&j| (j, self.search_node(j, lb0[j], opts, ops_fp, &|| cut)))
                .collect();
            for (j, found) in results {
                c.visited += 1;
                let Some((res, lower)) = found else {
                    c.pruned_dual += 1;
                    continue;
                };
                c.lps += 1;
                c.pivots += res.certificate.pivots;
                c.flips += res.certificate.flips;
                c.ipm_iterations += res.certificate.ipm_iterations;
                match res.status {
                    LpStatus::Infeasible => c.infeasible += 1,
                    LpStatus::Optimal => {}
                    _ => c.failed.push((j, lower)),
                }
                if res.status == LpStatus::Optimal {
                    let val = self.lambda_of(&res.x);
                    let better = best.as_ref().is_none_or(|(bv, bj, _)| match val.total_cmp(bv) {
                        std::cmp::Ordering::Less => true,
                        std::cmp::Ordering::Equal => j < *bj,
                        std::cmp::Ordering::Greater => false,
                    });
                    if better {
                        let r = self.node_result(j, res);
                        best = Some((val, j, r));
                    }
                }
            }
            k = end;
            round = (2 * round).min(SEARCH_ROUND_MAX);
        }
        out.pruned_a_priori += cand.len() - c.visited;
        out.pruned_dual = c.pruned_dual;
        out.lps_solved = c.lps;
        out.infeasible = c.infeasible;
        stats.lp_solves += c.lps;
        stats.simplex_pivots += c.pivots;
        stats.simplex_flips += c.flips;
        stats.ipm_iterations += c.ipm_iterations;
        let failed = c.failed;
        let final_level = best.as_ref().map_or(threshold, |b| b.0);
        // A failed node matters only if its lower bound does not exclude it. Once a certified
        // node gives λ1, a failed node whose bound is at least λ1 less the pruning margin can
        // only tie with it (every node LP has λ ≥ 0, so at λ1 = 0 every failed node ties at
        // most): the value is certified whatever that LP's answer. Without a value the rule
        // stays the candidates' (bound within the margin of λ2).
        let cut = |lb: f64| match best {
            Some(_) => lb < final_level - (slack(final_level) - final_level),
            None => lb <= slack(final_level),
        };
        out.failed_nodes = failed.iter().filter(|(_, lb)| cut(*lb)).map(|x| x.0).collect();
        self.conclude_search(&mut out, best, threshold);
        out
    }

    /// The λ1 of the search from its best node (`(value, node, result)`), or the reason
    /// there is none, given the failed node LPs already in `out.failed_nodes`.
    fn conclude_search(
        &self,
        out: &mut Lambda1Bound,
        best: Option<(f64, usize, NodeLambda1)>,
        threshold: f64,
    ) {
        let model = &self.model;
        match best {
            Some((val, j, r)) => {
                out.lambda1 = Some(val);
                out.node = Some(j);
                out.separation_node = r.separation_node;
                out.slip = r.slip;
                out.certificate = r.certificate;
                out.status = if !out.failed_nodes.is_empty() {
                    out.reason = Some(
                        "some node LPs failed (the simplex did not finish and the interior point's answer \
                         could not be certified by a re-checked vertex or a verified Farkas certificate); \
                         lambda1 is not certified"
                            .into(),
                    );
                    out.lambda1 = None;
                    out.node = None;
                    ShakedownStatus::SolverFailed
                } else {
                    r.status
                };
            }
            None => {
                if !out.failed_nodes.is_empty() {
                    out.status = ShakedownStatus::SolverFailed;
                    out.reason = Some("node LPs failed".into());
                } else if threshold.is_finite() && model.prow.is_empty() {
                    // Without frictionless nodes some node has both rows tight at the λ2
                    // vertex (module docs), so this contradicts λ1 ≤ λ2: not certified.
                    out.status = ShakedownStatus::SolverFailed;
                    out.reason = Some(
                    "no node LP reached both slip limits for lambda <= lambda2, although the lambda2 vertex \
                     has such a node: not certified"
                        .into(),
                );
                } else if threshold.is_finite() {
                    // Frictionless nodes (contact rows) can make λ2 without any frictional
                    // node at both limits: the criterion then gives no λ1 below λ2.
                    out.status = ShakedownStatus::NotComputed;
                    out.reason = Some(
                    "no frictional node reaches both slip limits for lambda <= lambda2 (the bound is set by \
                     frictionless nodes): lambda1 is not below lambda2"
                        .into(),
                );
                } else {
                    out.status = ShakedownStatus::Unbounded;
                    out.reason = Some("no node can reach both slip limits at any lambda".into());
                }
            }
        }
    }

    /// The LP of candidate node `j` of the λ1 search with a-priori lower bound `lower`:
    /// with the simplex, first the node's fixed-point dual bound (`None` if it exceeds the
    /// current level, `level()`, slack included), then the LP from the fixed-point crash.
    /// Returns the result and the node's best lower bound.
    fn search_node(
        &self,
        j: usize,
        mut lower: f64,
        opts: &ShakedownOptions,
        ops_fp: Option<&CouplingOps>,
        level: &dyn Fn() -> f64,
    ) -> Option<(LpResult, f64)> {
        let model = &self.model;
        let spec = self.node_spec(j);
        if opts.method != LpMethod::Simplex {
            let res = solve_lp(model, &self.data, None, &spec, &[j], opts.method, opts.max_pivots);
            return Some((res, lower));
        }
        let mut crash = None;
        if let Some(ops) = ops_fp
            && let Some((lb, t)) = node_dual_bound(model, ops, j, level())
        {
            lower = lower.max(lb);
            crash = Some(t);
        }
        if lower > level() {
            return None;
        }
        // The crash needs the converged sign pattern.
        let crash = crash.and_then(|t| {
            ops_fp
                .and_then(|ops| ops.fixed_point(model, j, -1.0, 1e-14, Some(t)))
                .map(|(_, u)| u)
        });
        Some((
            self.solve_node(&spec, j, crash.as_deref(), opts.max_pivots),
            lower,
        ))
    }

    /// Simplex on one node LP with its crash (if any), else the box fallback.
    pub(crate) fn solve_node(
        &self,
        spec: &LpSpec,
        j: usize,
        crash: Option<&[f64]>,
        max_pivots: usize,
    ) -> LpResult {
        if let Some(u) = crash {
            let maxp = if max_pivots == 0 {
                20 * self.data.nc + 1000
            } else {
                max_pivots
            };
            let lp = Lp {
                data: &self.data,
                spec,
                boxed: false,
            };
            let run = dual_simplex(&lp, crash_basis(self.model.n, j, u), maxp, 0);
            if !matches!(run.status, LpStatus::NotDualFeasible | LpStatus::Singular) {
                let exact = run.status == LpStatus::Optimal;
                return LpResult {
                    status: run.status,
                    certificate: LpCertificate {
                        method: Some(LpMethod::Simplex),
                        exact_vertex: exact,
                        primal_residual: run.primal_residual,
                        dual_residual: run.dual_residual,
                        pivots: run.pivots,
                        flips: run.flips,
                        ..Default::default()
                    },
                    x: run.x,
                    exact,
                };
            }
        }
        let res = solve_lp(
            &self.model,
            &self.data,
            None,
            spec,
            &[],
            LpMethod::Simplex,
            max_pivots,
        );
        if matches!(res.status, LpStatus::Optimal | LpStatus::Infeasible) {
            return res;
        }
        self.certified_ipm_fallback(spec, j, max_pivots, res)
    }

    /// The node LP by clarabel when the simplex failed (`failed`): accepted only if
    /// certified by the existing machinery, i.e. polished to a basis vertex whose primal
    /// and dual feasibility `finish` re-checked (else an interior point accepted by the
    /// rule of `LpMethod::InteriorPoint`, residuals at most `TIGHT_TOL_IPM`), or
    /// infeasible with a verified Farkas certificate ([`farkas_margin`]). Otherwise the
    /// simplex failure is returned with the interior-point work added.
    ///
    /// Needed where the simplex stalls: a node whose LP is infeasible (it cannot reach both
    /// limits) has a dual ray, but from the artificial-box start the dual simplex sits at
    /// the dual-degenerate vertex `y = e_τ` (every other multiplier 0, all steps θ = 0)
    /// and Bland's rule does not end the stall within the pivot cap when cracks nearly
    /// touch (primal values of order `BOX` times the condition of `G`, so that the
    /// violations that select the entering row are round-off dominated).
    fn certified_ipm_fallback(
        &self,
        spec: &LpSpec,
        j: usize,
        max_pivots: usize,
        mut failed: LpResult,
    ) -> LpResult {
        let mut ipm = solve_lp(
            &self.model,
            &self.data,
            None,
            spec,
            &[j],
            LpMethod::InteriorPoint,
            max_pivots,
        );
        let certified = match ipm.status {
            // A vertex re-checked by `finish`, or else clarabel's point under the rule of
            // the interior-point method itself: not `AlmostSolved` (`solve_lp` fails those)
            // and feasible in our own arithmetic to `TIGHT_TOL_IPM` (force scale, unit rows),
            // with `exact_vertex = false` in its certificate.
            LpStatus::Optimal => {
                ipm.exact
                    || (ipm.certificate.primal_residual <= TIGHT_TOL_IPM
                        && ipm.certificate.dual_residual <= TIGHT_TOL_IPM)
            }
            LpStatus::Infeasible => ipm.certificate.farkas_margin.is_some(),
            _ => false,
        };
        if certified {
            ipm.certificate.pivots += failed.certificate.pivots;
            ipm.certificate.flips += failed.certificate.flips;
            ipm.certificate.fallback = true;
            return ipm;
        }
        failed.certificate.ipm_iterations += ipm.certificate.ipm_iterations;
        failed
    }
}
