//! The interior-point method of clarabel on the same LP (an independent check), polished
//! to a vertex by the dual simplex where its duals identify the basis.

use super::*;
use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

pub(crate) struct IpmRun {
    pub(crate) status: LpStatus,
    /// clarabel reported `AlmostSolved` (reduced accuracy).
    pub(crate) almost: bool,
    pub(crate) x: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) iterations: usize,
    pub(crate) r_prim: f64,
    pub(crate) r_dual: f64,
}

pub(crate) fn run_clarabel(lp: &Lp) -> IpmRun {
    let d = lp.data;
    let (m, nc) = (d.m, d.nc);
    let mut order: Vec<usize> = lp.spec.free.clone();
    order.extend((0..m).filter(|r| !lp.is_free(*r)));
    let mut colptr = Vec::with_capacity(nc + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for c in 0..nc {
        for (k, &r) in order.iter().enumerate() {
            let v = d.w[r * nc + c];
            if v != 0.0 {
                rowval.push(k);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let amat = CscMatrix::new(m, nc, colptr, rowval, nzval);
    let pmat = CscMatrix::<f64>::zeros((nc, nc));
    let mut q = vec![0.0; nc];
    q[nc - 1] = -lp.spec.goal;
    let b_rhs: Vec<f64> = order.iter().map(|&r| d.h[r]).collect();
    let nfree = lp.spec.free.len();
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if nfree > 0 {
        cones.push(ZeroConeT(nfree));
    }
    cones.push(NonnegativeConeT(m - nfree));
    let fail = |status| IpmRun {
        status,
        almost: false,
        x: vec![],
        z: vec![],
        iterations: 0,
        r_prim: f64::INFINITY,
        r_dual: f64::INFINITY,
    };
    // Tight tolerances first; clarabel sometimes stalls (NumericalError /
    // InsufficientProgress) on infeasible problems at those, so retry at its defaults.
    let mut solver = None;
    for tight in [true, false] {
        let mut b = DefaultSettingsBuilder::default();
        b.verbose(false).max_iter(200);
        if tight {
            b.tol_gap_abs(1e-10).tol_gap_rel(1e-10).tol_feas(1e-10);
        }
        let Ok(settings) = b.build() else {
            return fail(LpStatus::Failed);
        };
        let Ok(mut sv) = DefaultSolver::new(&pmat, &q, &amat, &b_rhs, &cones, settings) else {
            return fail(LpStatus::Failed);
        };
        sv.solve();
        let stalled = matches!(
            sv.solution.status,
            SolverStatus::NumericalError | SolverStatus::InsufficientProgress
        );
        solver = Some(sv);
        if !stalled {
            break;
        }
    }
    let Some(solver) = solver else {
        return fail(LpStatus::Failed);
    };
    let sol = &solver.solution;

    let status = match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => LpStatus::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => LpStatus::Infeasible,
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => LpStatus::Unbounded,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => LpStatus::IterationLimit,
        _ => LpStatus::Failed,
    };
    let mut z = vec![0.0; m];
    for (k, &r) in order.iter().enumerate() {
        z[r] = sol.z[k];
    }
    IpmRun {
        status,
        almost: sol.status == SolverStatus::AlmostSolved,
        x: sol.x.clone(),
        z,
        iterations: sol.iterations as usize,
        r_prim: sol.r_prim,
        r_dual: sol.r_dual,
    }
}
