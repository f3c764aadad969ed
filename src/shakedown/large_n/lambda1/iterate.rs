//! The working-set iteration of one node LP and its certified bracket.

use super::super::*;
use super::enclosure::far_row_of;
use super::node::*;

/// The starting point of every node iteration: the λ2 run's working set (with its exact
/// far rows) and the far forces of its slip.
pub(crate) struct Start {
    pub(crate) work: Vec<usize>,
    pub(crate) far_rows: Vec<FarRow>,
    pub(crate) far: Vec<f64>,
}

/// The certified bracket of one node LP.
pub(crate) struct NodeBracket {
    /// `λ1^(j) ≥ lower` (weak duality; `+∞`: the node cannot reach both limits).
    pub(crate) lower: f64,
    /// The best witness of `λ1^(j) ≤ witness.lambda`.
    pub(crate) witness: Option<Witness>,
    /// LPs solved.
    pub(crate) lps: usize,
    /// Interior-point iterations and seconds in the LPs.
    pub(crate) ipm_iterations: u32,
    pub(crate) lp_seconds: f64,
    /// The last LP failure, if any.
    pub(crate) failure: Option<String>,
    /// Stationarity residual of the best dual.
    pub(crate) dual_residual: Option<f64>,
    /// Size of the final working set.
    pub(crate) working_set: usize,
}

impl NodeBracket {
    /// True once `upper − lower ≤ gap · upper` (or the node is proved infeasible).
    pub(crate) fn closed(&self, gap: f64) -> bool {
        self.lower == f64::INFINITY
            || self
                .witness
                .as_ref()
                .is_some_and(|w| w.lambda - self.lower <= gap * w.lambda)
    }
}

/// The node-`j` LP iterated like the λ2 working set (module doc of [`super::super`]):
/// each pass one LP ([`solve_node`]), the far forces at its slip, the objective
/// correction of the lagged rows, a dual lower bound ([`node_dual_lower`]) and a witness
/// ([`node_witness`]); nodes whose rows are violated beyond the lag or carry a
/// significant multiplier join the working set. Stops when the bracket is closed to `gap`,
/// when `cut` (the best witness of another node, slack included) is below the lower end
/// (the node cannot improve λ1), when nothing joins and λ repeats, or after `max_iter`
/// LPs.
pub(crate) fn node_bracket(
    d: &LpData,
    op: &SparseStiffness,
    ops: &Ops,
    j: usize,
    start: &Start,
    opts: &Lambda1Options,
    cut: f64,
) -> NodeBracket {
    let n = d.n;
    let mut work = start.work.clone();
    let mut far_rows: Vec<FarRow> = start.far_rows.clone();
    if work.binary_search(&j).is_err() {
        let p = work.partition_point(|&w| w < j);
        work.insert(p, j);
        far_rows.insert(p, far_row_of(d, j));
    }
    let mut far = start.far.clone();
    let mut qv = vec![0.0; n];
    let mut out = NodeBracket {
        lower: 0.0,
        witness: None,
        lps: 0,
        ipm_iterations: 0,
        lp_seconds: 0.0,
        failure: None,
        dual_residual: None,
        working_set: 0,
    };
    let mut last_lambda: Option<f64> = None;
    for _ in 0..opts.max_iter {
        let (ns, y) = match solve_node(d, j, &work, &far_rows, &far, &qv) {
            NodeOutcome::Solved(ns) => {
                let y = effective_multipliers(&ns, j);
                (Some(ns), y)
            }
            NodeOutcome::Infeasible(y) => (None, y),
            NodeOutcome::Failed(e) => {
                out.failure = Some(e);
                break;
            }
        };
        out.lps += 1;
        if let Some(b) = node_dual_lower(d, &y, j, ops)
            && b.lower > out.lower
        {
            out.lower = b.lower;
            out.dual_residual = Some(b.residual);
        }
        let Some(ns) = ns else {
            // Lagged LP infeasible: its certificate, if it holds for the model, proved
            // infeasibility above; otherwise the lag is the cause and nothing more is known.
            if out.lower < f64::INFINITY {
                out.failure = Some("the node LP with lagged far forces is infeasible".into());
            }
            break;
        };
        let sol = ns.sol;
        out.ipm_iterations += sol.iterations;
        out.lp_seconds += sol.seconds;
        let far_new = op.far_lagged(&sol.x);
        let far_change = lp::far_change(&far_new, &far, d.fscale());
        far = far_new;
        let u = d.dual_forces(&y, (0..n).filter(|i| work.binary_search(i).is_err()));
        let fu = op.far_lagged(&u);
        for (q, r) in qv.iter_mut().zip(&fu[..n]) {
            *q = -r / d.k;
        }
        let kv = (ops.apply)(&sol.x);
        if let Some(w) = node_witness(d, &sol.x[..n], &kv, ops)
            && out.witness.as_ref().is_none_or(|b| w.lambda < b.lambda)
        {
            out.witness = Some(w);
        }
        if out.closed(opts.gap) || out.lower > cut {
            break;
        }
        let slack = d.slacks(sol.lambda, &kv);
        let ymax = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let viol = opts.bind_tol.max(10.0 * far_change);
        let joined: Vec<usize> = (0..n)
            .filter(|i| work.binary_search(i).is_err())
            .filter(|&i| (0..3).any(|c| slack[3 * i + c] < -viol || y[3 * i + c].abs() > 1e-2 * ymax))
            .collect();
        let steady = last_lambda.is_some_and(|l| (l - sol.lambda).abs() <= 1e-9 * sol.lambda.abs());
        last_lambda = Some(sol.lambda);
        if joined.is_empty() && steady {
            break;
        }
        let new_rows: Vec<FarRow> = joined.par_iter().map(|&i| far_row_of(d, i)).collect();
        let mut all: Vec<(usize, FarRow)> = work
            .drain(..)
            .zip(far_rows.drain(..))
            .chain(joined.into_iter().zip(new_rows))
            .collect();
        all.sort_by_key(|e| e.0);
        for (i, r) in all {
            work.push(i);
            far_rows.push(r);
        }
    }
    out.working_set = work.len();
    out
}
