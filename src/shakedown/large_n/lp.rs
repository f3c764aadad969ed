//! The working-set LP of the large-N λ2: exact rows for the working set, near rows with
//! lagged far forces for the others, solved by clarabel in non-dimensional form.

use super::*;

/// Exact far coefficients `(i, A39_ji, D39_ji)` of one node.
pub(crate) type FarRow = Vec<(usize, f64, f64)>;

/// The LP data of one system.
pub(crate) struct LpData<'a> {
    pub(crate) n: usize,
    pub(crate) k: f64,
    pub(crate) f: Vec<f64>,
    pub(crate) f0: Vec<f64>,
    pub(crate) f1: Vec<f64>,
    /// Per node j: `(i, A_ji, D_ji)` of the near (or all) coefficients, diagonal included.
    pub(crate) rows: Vec<Vec<(usize, f64, f64)>>,
    /// The cracks, for the exact Eq. (39) far rows of the working set (`None`: dense).
    pub(crate) cracks: Option<&'a CrackSet>,
}

/// `(coefficient of Q, coefficient of P)` of constraint type `t`: 0 `fP − Q`, 1
/// `fP + Q`, 2 `P`, each at its more restrictive extreme `g = −sgn(c_Q Q1 + c_P P1)` (row
/// `3 j + t`; for λ ≥ 0 the pair of `g = ±1` rows collapses exactly to it).
pub(crate) fn coefficients(f: f64, t: usize) -> (f64, f64) {
    match t {
        0 => (-1.0, f),
        1 => (1.0, f),
        _ => (0.0, 1.0),
    }
}

/// Whether a node's separation row `P ≥ 0` (type 2) is implied by its two cone rows, so
/// that the working-set LP can leave it out: for `f > 0` the sum of the rows `fP ∓ Q`
/// at their worst extremes gives `2f P(v) ≥ λ (|fP1 − Q1| + |fP1 + Q1|) ≥ 2 λ f |P1|`
/// (λ ≥ 0), which is the separation row. The LP then has `2N` node rows instead of `3N`
/// and the same feasible set and optimum; the left-out rows get multiplier 0.
pub(crate) fn implied_rows(f: f64) -> bool {
    f > 0.0
}

/// The LP data and operator of the sparse model of `set` (exact near pairs, Eq. 39 beyond, accuracy
/// `opts.eps`): the model of [`lambda2_large_n`] and [`lambda1_large_n`].
pub(crate) fn sparse_model<'a>(
    set: &'a CrackSet,
    mat: &Material,
    case: &LoadCase,
    opts: &Lambda2Options,
) -> Result<(SparseStiffness, LpData<'a>), InputError> {
    let op = SparseStiffness::new(
        set,
        mat,
        &SparseOptions {
            eps: opts.eps,
            leaf_target: opts.leaf_target,
        },
    )?;
    let n = set.len();
    let rows = (0..n)
        .map(|j| {
            let (cols, blocks) = op.near_row(j);
            let mut r: Vec<(usize, f64, f64)> = vec![(j, op.k(), 0.0)];
            r.extend(cols.iter().zip(blocks).map(|(&i, b)| (i as usize, b[0], b[2])));
            r
        })
        .collect();
    let d = LpData {
        n,
        k: op.k(),
        f: vec![case.friction; n],
        f0: nodal_forces(set, &case.s0.scaled(case.p0)).as_slice().to_vec(),
        f1: nodal_forces(set, &case.s1.scaled(case.p0)).as_slice().to_vec(),
        rows,
        cracks: Some(set),
    };
    Ok((op, d))
}

/// Which node rows a working-set LP has ([`LpData::assemble`]).
#[derive(Clone, Copy)]
pub(crate) struct LpShape {
    /// Leave out the implied separation rows of frictional nodes ([`implied_rows`]).
    pub(crate) leave_implied: bool,
    /// Add the reversed width row `−(row_j0 + row_j1) ≥ 0` of this node (λ1's node LP).
    pub(crate) width_node: Option<usize>,
}

/// The constraint data of a working-set LP in clarabel's form `A x + s = b`, `s` in
/// `{0}^meq × ℝ₊^(m − meq)`.
pub(crate) struct LpMatrix {
    pub(crate) a: CscMatrix<f64>,
    pub(crate) b: Vec<f64>,
    /// Equality rows (two per working node), first.
    pub(crate) meq: usize,
    /// `(node, type)` of the node rows, in order after the equalities.
    pub(crate) lp_rows: Vec<(usize, usize)>,
    /// The width row, after the node rows.
    pub(crate) width_row: Option<usize>,
}

/// One LP solution.
pub(crate) struct LpSolution {
    pub(crate) lambda: f64,
    /// `[v; 0]` (length 2N), physical units.
    pub(crate) x: Vec<f64>,
    /// Multipliers and slacks of the 3N node rows.
    pub(crate) z: Vec<f64>,
    pub(crate) s: Vec<f64>,
    pub(crate) iterations: u32,
    pub(crate) seconds: f64,
}

pub(crate) enum LpOutcome {
    Solved(LpSolution),
    Infeasible,
    Failed(String),
}

impl LpData<'_> {
    pub(crate) fn fscale(&self) -> f64 {
        self.f0
            .iter()
            .chain(&self.f1)
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE)
    }

    /// Exact far coefficients `(i, A39_ji, D39_ji)` of node `j` (all pairs not in its row).
    pub(crate) fn far_row(&self, j: usize) -> FarRow {
        let set = self.cracks.expect("far rows need the cracks");
        let c = set.cracks();
        let mut near: Vec<usize> = self.rows[j].iter().map(|e| e.0).collect();
        near.sort_unstable();
        (0..self.n)
            .filter(|i| near.binary_search(i).is_err())
            .map(|i| {
                let p = pair_far_field(&c[i], &c[j], self.k);
                (i, p.a, p.d)
            })
            .collect()
    }

    /// The constraint data `A x + s = b` of a working-set LP: exact rows for `work` (with
    /// their far rows `far_rows`), the far forces `far` (`[Q; P]`) as data for the other
    /// nodes, the node rows of `shape`, then `λ ≥ 0` (the collapsed rows assume it) and
    /// `λ ≤ LAMBDA_CAP`. Variables (scaled): `ṽ = v k / fs` (N), λ, then `F̃_Q, F̃_P`
    /// (force / fs) per working node. The one builder of the λ2 LP ([`LpData::solve`])
    /// and of λ1's node LPs (`lambda1/node.rs`).
    pub(crate) fn assemble(
        &self,
        (work, far_rows, far): (&[usize], &[FarRow], &[f64]),
        shape: LpShape,
    ) -> LpMatrix {
        let n = self.n;
        let fs = self.fscale();
        let nw = work.len();
        let nv = n + 1 + 2 * nw;
        let meq = 2 * nw;
        // Node rows `(j, t)` in the LP: all three, or without the separation row `P ≥ 0`
        // of a node with `f_j > 0`, which the two cone rows imply ([`implied_rows`]).
        let lp_rows: Vec<(usize, usize)> = (0..n)
            .flat_map(|j| {
                let keep = !(shape.leave_implied && implied_rows(self.f[j]));
                (0..3).filter(move |&t| t < 2 || keep).map(move |t| (j, t))
            })
            .collect();
        let nr = lp_rows.len();
        let width_row = shape.width_node.map(|_| meq + nr);
        let m = meq + nr + usize::from(width_row.is_some()) + 2;
        let mut pos = vec![usize::MAX; n];
        for (w, &j) in work.iter().enumerate() {
            pos[j] = w;
        }
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv];
        // Equalities: F̃_Q,w − Σ_i (A39_ji / k) ṽ_i = 0 and likewise for P.
        for (w, fr) in far_rows.iter().enumerate() {
            for &(i, a, d) in fr {
                if a != 0.0 {
                    cols[i].push((2 * w, -a / self.k));
                }
                if d != 0.0 {
                    cols[i].push((2 * w + 1, -d / self.k));
                }
            }
            cols[n + 1 + 2 * w].push((2 * w, 1.0));
            cols[n + 2 + 2 * w].push((2 * w + 1, 1.0));
        }
        let mut b = vec![0.0; m];
        for (k, &(j, t)) in lp_rows.iter().enumerate() {
            let r = meq + k;
            // The width row is minus the sum of the width node's rows 0 and 1.
            let mirror = width_row.filter(|_| shape.width_node == Some(j) && t < 2);
            let mut push = |c: usize, v: f64| {
                cols[c].push((r, v));
                if let Some(wr) = mirror {
                    cols[c].push((wr, -v));
                }
            };
            let (cq, cp) = coefficients(self.f[j], t);
            for &(i, a, d) in &self.rows[j] {
                let val = (cq * a + cp * d) / self.k;
                if val != 0.0 {
                    push(i, -val);
                }
            }
            // Worst extreme: the λ term is −λ |c_Q Q1 + c_P P1|.
            let gc = -(cq * self.f1[j] + cp * self.f1[n + j]).abs() / fs;
            if gc != 0.0 {
                push(n, -gc);
            }
            let mut h = cq * self.f0[j] + cp * self.f0[n + j];
            if pos[j] == usize::MAX {
                h += cq * far[j] + cp * far[n + j];
            } else {
                let w = pos[j];
                if cq != 0.0 {
                    push(n + 1 + 2 * w, -cq);
                }
                push(n + 2 + 2 * w, -cp);
            }
            b[r] = h / fs;
            if let Some(wr) = mirror {
                b[wr] -= h / fs;
            }
        }
        cols[n].push((m - 2, -1.0)); // λ ≥ 0
        cols[n].push((m - 1, 1.0)); // λ ≤ LAMBDA_CAP
        b[m - 1] = LAMBDA_CAP;
        let mut colptr = vec![0usize];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for c in cols.iter_mut() {
            c.sort_by_key(|e| e.0);
            // The width row receives two entries per column of its node's rows: merge them.
            let mut k = 0;
            while k < c.len() {
                let (r, mut v) = c[k];
                k += 1;
                while k < c.len() && c[k].0 == r {
                    v += c[k].1;
                    k += 1;
                }
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        LpMatrix {
            a: CscMatrix::new(m, nv, colptr, rowval, nzval),
            b,
            meq,
            lp_rows,
            width_row,
        }
    }

    /// Solve the λ2 LP ([`LpData::assemble`] without the implied rows, objective `max λ +
    /// qvᵀ ṽ`) to clarabel's gap and feasibility tolerance `tol`.
    pub(crate) fn solve(
        &self,
        work: &[usize],
        far_rows: &[FarRow],
        far: &[f64],
        qv: &[f64],
        tol: f64,
    ) -> LpOutcome {
        let n = self.n;
        let fs = self.fscale();
        let shape = LpShape {
            leave_implied: true,
            width_node: None,
        };
        let lp = self.assemble((work, far_rows, far), shape);
        let (meq, nr) = (lp.meq, lp.lp_rows.len());
        let mut q = vec![0.0; lp.a.n];
        q[..n].copy_from_slice(qv);
        q[n] = -1.0;
        let t = Instant::now();
        let solver = match clarabel_lp(&lp.a, &q, &lp.b, (meq, nr + 2), tol) {
            Ok(s) => s,
            Err(e) => return LpOutcome::Failed(e),
        };
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return LpOutcome::Infeasible;
            }
            other => return LpOutcome::Failed(format!("clarabel: {other:?}")),
        }
        let mut x = vec![0.0; 2 * n];
        for (xi, si) in x.iter_mut().zip(&sol.x[..n]) {
            *xi = si * fs / self.k;
        }
        // An implied row has multiplier 0 (a valid dual of the full LP: its optimum is
        // the same) and is never reported binding.
        let (mut z, mut s) = (vec![0.0; 3 * n], vec![f64::INFINITY; 3 * n]);
        for (k, &(j, t)) in lp.lp_rows.iter().enumerate() {
            z[3 * j + t] = sol.z[meq + k];
            s[3 * j + t] = sol.s[meq + k];
        }
        LpOutcome::Solved(LpSolution {
            lambda: sol.x[n],
            x,
            z,
            s,
            iterations: sol.iterations,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// The self-stiffness `k_jj` of node `j` (its own slip moves its `Q` by `k_jj v_j`).
    pub(crate) fn diag(&self, j: usize) -> f64 {
        self.rows[j].iter().find(|e| e.0 == j).map_or(self.k, |e| e.1)
    }

    /// Row `(j, t)` as `(h, g)`: its value `h − λ g` at the worst extreme, with
    /// `h = c_Q (Q0 + kv_Q) + c_P (P0 + kv_P)` and `g = |c_Q Q1 + c_P P1|`; `kv` the forces
    /// of the slips (`None`: no slip).
    pub(crate) fn row(&self, j: usize, t: usize, kv: Option<&[f64]>) -> (f64, f64) {
        let n = self.n;
        let (cq, cp) = coefficients(self.f[j], t);
        let (kq, kp) = kv.map_or((0.0, 0.0), |k| (k[j], k[n + j]));
        (
            cq * (self.f0[j] + kq) + cp * (self.f0[n + j] + kp),
            (cq * self.f1[j] + cp * self.f1[n + j]).abs(),
        )
    }

    /// `u = Σ_t y_jt (c_Q,t, c_P,t)` per node `j` of `nodes` (zero elsewhere), `[u_Q; u_P]`
    /// for multipliers `y` of the 3N node rows: `(Kᵀ u)_v` is their stationarity residual.
    pub(crate) fn dual_forces(&self, y: &[f64], nodes: impl Iterator<Item = usize>) -> Vec<f64> {
        let n = self.n;
        let mut u = vec![0.0; 2 * n];
        for j in nodes {
            for t in 0..3 {
                let (cq, cp) = coefficients(self.f[j], t);
                u[j] += cq * y[3 * j + t];
                u[n + j] += cp * y[3 * j + t];
            }
        }
        u
    }

    /// True slacks (relative to the force scale) of every row at `λ`, `x = [v; 0]`, with
    /// the full forces `kv = K x`.
    pub(crate) fn slacks(&self, lambda: f64, kv: &[f64]) -> Vec<f64> {
        let fs = self.fscale();
        (0..3 * self.n)
            .map(|r| {
                let (h, g) = self.row(r / 3, r % 3, Some(kv));
                (h - lambda * g) / fs
            })
            .collect()
    }
}

/// Gap and feasibility tolerance of the working-set LPs (relative, clarabel's).
pub(crate) const LP_TOL: f64 = 1e-10;

/// Working-set LPs that only seed the far-field lag: with `gap > 0` they are solved to
/// `gap / 10` instead of 1e-10 (module doc, *Certified bracket*).
pub const SEED_LPS: usize = 2;

/// Largest change of the far forces between two working-set LPs, relative to the force
/// scale (the far-field lag's convergence measure, `far_change` in the results).
pub(crate) fn far_change(new: &[f64], old: &[f64], fscale: f64) -> f64 {
    new.iter()
        .zip(old)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / fscale
}

/// Gap and feasibility tolerance of the working-set LP number `k` (0-based). Every LP is
/// solved to [`LP_TOL`] except, with a bracket target `gap > 0`, the first two, which
/// seed the lag: the first has no far forces at all, the second those of the first's
/// slips, which saw no far field (their data differ from the model by about the whole far
/// field: the far forces change by 3e-3 and 1e-2 of the force scale after them at
/// N = 10⁴, I ≈ 0.3). Their certificates are valid whatever they return, and `gap / 10`
/// (clamped to `[LP_TOL, 1e-5]`) lets a dilute set's first LP still close the bracket.
/// A loose tolerance for the later LPs as well saves more iterations but leaves the
/// certified ends dependent on the units at 1e-9 (an interior point stopped off the
/// optimal face amplifies the rounding of the inputs; docs/perf/lam2b.md), so they stay at
/// [`LP_TOL`], which also washes out the seeds' rounding (5e-14 at N = 1000).
pub(crate) fn lp_tolerance(gap: f64, k: usize) -> f64 {
    if gap > 0.0 && k < SEED_LPS {
        (0.1 * gap).clamp(LP_TOL, 1e-5)
    } else {
        LP_TOL
    }
}

/// One clarabel solve of `min qᵀx` s.t. `A x + s = b`, `s ∈ {0}^meq × ℝ₊^nineq`, at the
/// working-set LPs' tolerances (gap and feasibility 1e-10, 200 iterations): the solver after
/// `solve()`, or why it could not start.
pub(crate) fn clarabel_lp(
    a: &CscMatrix<f64>,
    q: &[f64],
    b: &[f64],
    (meq, nineq): (usize, usize),
    tol: f64,
) -> Result<DefaultSolver<f64>, String> {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .max_iter(200)
        .build()
        .map_err(|e| format!("clarabel settings: {e:?}"))?;
    let cones = if meq > 0 {
        vec![ZeroConeT(meq), NonnegativeConeT(nineq)]
    } else {
        vec![NonnegativeConeT(nineq)]
    };
    let p = CscMatrix::<f64>::zeros((q.len(), q.len()));
    let mut solver =
        DefaultSolver::new(&p, q, a, b, &cones, settings).map_err(|e| format!("clarabel: {e:?}"))?;
    solver.solve();
    Ok(solver)
}
