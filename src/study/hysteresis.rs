//! The steady cycle traced event by event: hysteresis loops, crack states at a chosen g,
//! and each crack's dissipation per cycle.
//!
//! With `U(x, g) = ½ xᵀ Ks x + F(g)ᵀ x` the forces are `R = ∂U/∂x = F + Ks x`. Around a
//! closed cycle `∮ dU = 0`, i.e. `∮ R·dx = −∮ x·dF`, and `R·dx = Q·dv + P·dw = Q·dv`
//! (`P dw = 0` by complementarity). For proportional loading `dF = λ F1 dg`, so
//!
//! ```text
//! W = −∮ Q·dv = ∮ (F1·x) d(λ g):
//! ```
//!
//! the loop of the generalised displacement `F1·x` against the load factor `λ g` encloses
//! W (clockwise). By Eq. (40), `F^w(S)·x = −Σ 2a_j (σ n_j)·(v_j t_j + w_j n_j) = −A σ:ε_c`
//! with `ε_c` the cracks' contribution to the mean strain of a region of area A
//! ([`crate::elastic::mean_strain`]), so `S1:ε_c = −F1·x / (A p0)`: the loop of `S1:ε_c`
//! against the oscillating stress factor `λ g p0` is the same loop, of area W / A (the
//! energy dissipated per unit area and cycle). `S1:ε_c = S1xx εxx + S1yy εyy + 2 S1xy εxy`;
//! for pure shear `S1 = {0, 1, 0}` it is the engineering shear strain `2εxy`.
//!
//! On a piece of constant state set the exact solver's `x` and `R` are affine in g, so the
//! polygon through the recorded events *is* the loop, and a crack's dissipation on a
//! piece is exactly `−½ (Q_j(a) + Q_j(b)) (v_j(b) − v_j(a))`.

use super::config::Leg;
use crate::dense::MatExt;
use crate::elastic::mean_strain;
use crate::geometry::CrackSet;
use crate::loading::Stress;
use crate::solver::cycle::{CycleOptions, CycleResult, LoadProgram, Method, run_cycles};
use crate::solver::exact::Exact;
use crate::solver::incremental::Incremental;
use crate::solver::{Evolver, NoTrace, NodeState, TraceRow};
use crate::system::FrictionSystem;

/// One steady cycle `g: 1 → −1 → 1` of a proportional load, traced.
#[derive(Debug, Clone)]
pub struct SteadyCycle {
    /// Load factor λ.
    pub lambda: f64,
    /// The run that reached the steady state.
    pub run: CycleResult,
    /// `rows[0]` is the state at g = 1; then every event of the traced cycle, the last
    /// at g = 1 again. `dissipation` accumulates from 0 over the traced cycle.
    pub rows: Vec<TraceRow>,
    /// Index of the row at g = −1 (end of the unloading leg).
    pub turn: usize,
    /// Dissipation of each crack over the traced cycle.
    pub per_crack: Vec<f64>,
}

/// Reach the steady state of `sys` at load factor λ from initial slips `v0` (`None`: zero),
/// then trace one more cycle from the state at g = 1. `Err` if the run did not converge
/// or the traced cycle failed.
pub fn steady_cycle(
    sys: &FrictionSystem,
    lambda: f64,
    v0: Option<&[f64]>,
    opts: &CycleOptions,
) -> Result<SteadyCycle, String> {
    let prog = LoadProgram::proportional(sys, lambda);
    let run = run_cycles(sys, &prog, v0, opts, &mut NoTrace);
    if !run.converged {
        return Err(format!(
            "λ = {lambda}: no steady state ({:?}{})",
            run.status,
            run.failure.as_ref().map_or(String::new(), |f| format!(", {f:?}"))
        ));
    }
    let n = sys.n();
    let mut x = crate::dense::col(&run.state_at_g1);
    let (f_up, f_down) = (&prog.vertices[0].1, &prog.vertices[1].1);
    let mut rows: Vec<TraceRow> = Vec::new();
    let mut ev: Box<dyn Evolver + '_> = match opts.method {
        Method::Exact => Box::new(Exact::with_options(sys, opts.exact.clone())),
        Method::Incremental(s) => Box::new(Incremental::new(sys, s)),
    };
    ev.segment(&mut x, f_up, f_down, 1.0, -1.0, &mut rows)
        .map_err(|e| format!("λ = {lambda}: traced cycle failed: {e:?}"))?;
    let turn = rows.len();
    ev.segment(&mut x, f_down, f_up, -1.0, 1.0, &mut rows)
        .map_err(|e| format!("λ = {lambda}: traced cycle failed: {e:?}"))?;
    let x0 = crate::dense::col(&run.state_at_g1);
    let first = TraceRow {
        g: 1.0,
        states: rows
            .first()
            .map_or_else(|| vec![NodeState::Stick; n], |r| r.states.clone()),
        forces: (f_up + &sys.stiffness.mul_vec(&x0)).iter().copied().collect(),
        x: run.state_at_g1.clone(),
        dissipation: 0.0,
    };
    rows.insert(0, first);
    let mut per_crack = vec![0.0; n];
    for w in rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for (j, d) in per_crack.iter_mut().enumerate() {
            *d -= 0.5 * (a.forces[j] + b.forces[j]) * (b.x[j] - a.x[j]);
        }
    }
    Ok(SteadyCycle {
        lambda,
        run,
        rows,
        turn,
        per_crack,
    })
}

impl SteadyCycle {
    /// Total dissipation of the traced cycle (sum over the pieces).
    pub fn w(&self) -> f64 {
        self.rows.last().map_or(0.0, |r| r.dissipation)
    }

    /// Crack states on the piece containing `g` on `leg`.
    pub fn states_at(&self, g: f64, leg: Leg) -> Vec<NodeState> {
        let rows = &self.rows;
        let pick = match leg {
            Leg::Down => (1..=self.turn).find(|&k| rows[k].g <= g).unwrap_or(self.turn),
            Leg::Up => ((self.turn + 1)..rows.len())
                .find(|&k| rows[k].g >= g)
                .unwrap_or(rows.len() - 1),
        };
        rows[pick.min(rows.len() - 1)].states.clone()
    }
}

/// One vertex of a hysteresis loop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopPoint {
    /// Cycle coordinate g.
    pub g: f64,
    /// Load factor `λ g`.
    pub lambda_g: f64,
    /// Generalised displacement `F1·x`.
    pub f1x: f64,
    /// Oscillating stress factor `λ g p0`.
    pub stress: f64,
    /// Cracks' strain conjugate to S1, `S1:ε_c` (module doc).
    pub strain: f64,
    /// Dissipation accumulated since g = 1.
    pub dissipation: f64,
}

/// The loop vertices of a traced cycle (`area`: region area A for the strain).
pub fn loop_points(
    set: &CrackSet,
    sys: &FrictionSystem,
    cycle: &SteadyCycle,
    s1: &Stress,
    p0: f64,
    area: f64,
) -> Vec<LoopPoint> {
    let n = sys.n();
    cycle
        .rows
        .iter()
        .map(|r| {
            let f1x: f64 = sys.amplitude.iter().zip(&r.x).map(|(a, b)| a * b).sum();
            let e = mean_strain(set, &r.x[..n], &r.x[n..], area);
            LoopPoint {
                g: r.g,
                lambda_g: cycle.lambda * r.g,
                f1x,
                stress: cycle.lambda * r.g * p0,
                strain: s1.sxx * e[0] + s1.syy * e[1] + s1.sxy * e[2],
                dissipation: r.dissipation,
            }
        })
        .collect()
}

/// `∮ y dx` of a closed polyline by the trapezoidal rule (exact for a polygon): positive
/// for a clockwise loop.
pub fn loop_integral(x: &[f64], y: &[f64]) -> f64 {
    let m = x.len().min(y.len());
    (0..m)
        .map(|k| {
            let j = (k + 1) % m;
            0.5 * (y[k] + y[j]) * (x[j] - x[k])
        })
        .sum()
}
