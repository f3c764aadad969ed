//! Incremental time stepping with one LCP per step (Klarbring's formulation; Klarbring
//! and Björkman 1988, cited in Section 4.1): a second algorithm for the quasi-static
//! evolution under the Coulomb laws (15)–(20), independent of the event-driven
//! [`super::exact`] solver.
//!
//! # Formulation
//!
//! Each straight load segment (external forces `F` linear from `fa` to `fb`, coordinate
//! `g` from `ga` to `gb`) is cut into `steps_per_segment` equal steps. Step `n → n+1` is
//! an implicit (backward-Euler) step: with `F = F_{n+1}`, unknowns
//!
//! ```text
//! z = (w_{n+1}, Δv⁺, Δv⁻) ≥ 0,        v_{n+1} = v_n + Δv⁺ − Δv⁻,
//! [Q; P]_{n+1} = F_{n+1} + Ks [v_{n+1}; w_{n+1}],
//! ```
//!
//! and complementary variables
//!
//! ```text
//! u = (P_{n+1},  f P_{n+1} + Q_{n+1},  f P_{n+1} − Q_{n+1}) ≥ 0,    zᵀu = 0,
//! ```
//!
//! i.e. `w P = 0` (Eqs. 15–17), `|Q| ≤ fP` (Eq. 18), and forward slip `Δv⁺ > 0` only
//! with `Q = −fP`, backward slip `Δv⁻ > 0` only with `Q = +fP` (Eqs. 19–20). With
//! `Ks = [[A, B], [Bᵀ, C]]`, `F = diag(f)`, trial forces `Qt = F_Q + A v_n`,
//! `Pt = F_P + Bᵀ v_n`, this is `LCP(q, M)` with
//!
//! ```text
//!     [ C        Bᵀ       −Bᵀ      ]        [ Pt       ]
//! M = [ F C + B  F Bᵀ + A −(F Bᵀ + A)],  q = [ F Pt + Qt ]
//!     [ F C − B  F Bᵀ − A −(F Bᵀ − A)]       [ F Pt − Qt ]
//! ```
//!
//! `M` is constant; only `q` changes from step to step. The LCP is solved with `M / u`
//! for `u z`, `u` the power of two nearest the stiffness scale `k` (an exact rescaling
//! that makes the data O(1) in any units of stiffness). The LCP is solved by
//! [`crate::lcp::lemke`] (a stick step, `q ≥ 0`, costs no pivot), after a verified warm
//! start from the previous step's active set ([`Incremental::with_warm_start`]).
//!
//! # Open nodes
//!
//! At an open node (`w > 0`, so `P = 0`) both slip complementarities read `±Q ≥ 0`, so
//! `Q = 0` and `Δv⁺`, `Δv⁻` may *both* be positive: only the net slip `Δv⁺ − Δv⁻` is
//! determined (by `Q = 0`). The state update uses the net slip
//! `v_{n+1} = v_n + Δv⁺ − Δv⁻` and never the split; so do the dissipation (below) and
//! the trace state (sign of the net slip).
//!
//! # Dissipation (quadrature)
//!
//! Per step, `ΔW = Σ_j f_j P_{n+1,j} |Δv⁺_j − Δv⁻_j|`, which equals
//! `Σ_j f_j P_{n+1,j} (Δv⁺_j + Δv⁻_j) = −Q_{n+1} · Δv` on an exact LCP solution (both
//! slips positive only where `P = 0` or `f = 0`) and is nonnegative by construction.
//! It is the right-endpoint (implicit) rule for `−∫ Q dv` (Eq. 12): **first order** in
//! the step size. For an uncoupled node the state at step ends is exact (the slip
//! equations are algebraic in `g`), so the only error is the quadrature one,
//! `≈ (h/2) Σ f |dP/dg| |Δv|` over slip phases; it vanishes when `P` is constant.
//!
//! # Energy balance
//!
//! With `Π = ½ xᵀKs x + Fᵀx`, each step satisfies exactly (given complementarity)
//! `x_nᵀ ΔF = ΔΠ + ΔW + P_{n+1}·w_n + ½ ΔxᵀKsΔx`: the last two terms are the
//! discretisation defect (≥ 0, `O(h²)` per step, `O(h)` in total).

use super::{Evolver, NodeState, SegmentFailure, SegmentReport, TraceRow, TraceSink};
use crate::dense::{Col, ColExt, Mat, MatExt};
use crate::error::InputError;
use crate::lcp::{LcpStatus, LemkeOptions, lemke, solve_basis};
use crate::system::FrictionSystem;

/// Work counters of the LCP solves.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LcpStats {
    /// LCPs solved (one per step).
    pub solves: usize,
    /// Of which trivial (`q ≥ 0`: all nodes stick, no pivot).
    pub trivial: usize,
    /// Total Lemke pivots.
    pub pivots: usize,
    /// Largest pivot count of one solve.
    pub max_pivots: usize,
    /// Solves answered by the warm start (previous step's active set, verified), with
    /// no Lemke run.
    pub warm: usize,
}

/// The power of two nearest `k` (1 if `k` is not a positive finite number): the LCPs are
/// solved with `M / unit` for `unit · z`, so that their data are O(1) in any units of
/// stiffness, and the scaling is exact in floating point.
fn stiffness_unit(k: f64) -> f64 {
    if k.is_finite() && k > 0.0 {
        2f64.powi(k.log2().round() as i32)
    } else {
        1.0
    }
}

/// The incremental (one LCP per step) evolver.
#[derive(Debug, Clone)]
pub struct Incremental<'a> {
    sys: &'a FrictionSystem,
    steps_per_segment: usize,
    lemke: LemkeOptions,
    state_tol: f64,
    m: Mat<f64>,
    /// `M / unit`, the matrix the LCPs are solved with (`unit` a power of two near `k`).
    m_unit: Mat<f64>,
    /// The power of two nearest the stiffness scale `k`.
    unit: f64,
    warm_start: bool,
    /// Support of the previous step's `z` (the guessed complementary basis).
    support: Option<Vec<bool>>,
    dissipated: f64,
    stats: LcpStats,
}

/// Default relative tolerance for classifying node states (see
/// [`Incremental::with_state_tol`]).
pub const STATE_TOL: f64 = 1e-9;

impl<'a> Incremental<'a> {
    /// An evolver cutting each segment into `steps_per_segment` equal steps (`0` is
    /// treated as 1; use [`Incremental::try_new`] to reject it), with default
    /// [`LemkeOptions`] (pivot cap `50·3N + 100`) and [`STATE_TOL`].
    pub fn new(sys: &'a FrictionSystem, steps_per_segment: usize) -> Self {
        let n = sys.n();
        let ks = &sys.stiffness;
        // Blocks of Ks = [[A, B], [Bᵀ, C]] and F = diag(f):
        // M = [[C, Bᵀ, −Bᵀ], [FC + B, FBᵀ + A, −(FBᵀ + A)], [FC − B, FBᵀ − A, −(FBᵀ − A)]].
        let f = &sys.friction;
        let m = Mat::from_fn(3 * n, 3 * n, |r, col| {
            let (bi, i) = (r / n, r % n);
            let (bj, j) = (col / n, col % n);
            let a = ks[(i, j)];
            let b = ks[(i, n + j)];
            let bt = ks[(n + i, j)];
            let c = ks[(n + i, n + j)];
            let fc = f[i] * c;
            let fbt = f[i] * bt;
            match (bi, bj) {
                (0, 0) => c,
                (0, 1) => bt,
                (0, _) => -bt,
                (1, 0) => fc + b,
                (1, 1) => fbt + a,
                (1, _) => -(fbt + a),
                (_, 0) => fc - b,
                (_, 1) => fbt - a,
                _ => -(fbt - a),
            }
        });
        let unit = stiffness_unit(sys.k_scale());
        Incremental {
            sys,
            steps_per_segment: steps_per_segment.max(1),
            lemke: LemkeOptions::default(),
            state_tol: STATE_TOL,
            m_unit: Mat::from_fn(3 * n, 3 * n, |i, j| m[(i, j)] / unit),
            unit,
            m,
            warm_start: true,
            support: None,
            dissipated: 0.0,
            stats: LcpStats::default(),
        }
    }

    /// Like [`Incremental::new`], but `steps_per_segment` must be ≥ 1.
    pub fn try_new(sys: &'a FrictionSystem, steps_per_segment: usize) -> Result<Self, InputError> {
        if steps_per_segment == 0 {
            return Err(InputError::invalid("steps_per_segment", "must be ≥ 1, got 0"));
        }
        Ok(Self::new(sys, steps_per_segment))
    }

    /// Use these Lemke options (validated: `0 < tol ≤ 1e-3`).
    pub fn with_lemke(mut self, opts: LemkeOptions) -> Result<Self, InputError> {
        opts.validate()?;
        self.lemke = opts;
        Ok(self)
    }

    /// Relative tolerance for the reported states and `active` flags, default
    /// [`STATE_TOL`], valid range `(0, 1e-3]`: a node is open when
    /// `w > tol · X`, slipping when `|Δv| > tol · X`, with the displacement scale
    /// `X = max(‖fa‖∞, ‖fb‖∞) / k` (`k` = [`FrictionSystem::k_scale`]; the system's
    /// [`FrictionSystem::force_scale`] replaces the forces if both vanish).
    pub fn with_state_tol(mut self, tol: f64) -> Result<Self, InputError> {
        if !(tol > 0.0 && tol <= 1e-3) {
            return Err(InputError::invalid(
                "state tolerance",
                format!("must satisfy 0 < tol ≤ 1e-3, got {tol}"),
            ));
        }
        self.state_tol = tol;
        Ok(self)
    }

    /// Warm start (default on): before running Lemke, try the complementary basis of the
    /// previous step's solution (`z` basic where it was positive) with
    /// [`crate::lcp::solve_basis`], and accept it only if it passes the residual check.
    /// While the node states do not change this replaces Lemke by one linear solve. When
    /// the step LCP has several solutions, the warm start may pick another one than Lemke
    /// (both are valid); with `false` every step runs Lemke from scratch.
    pub fn with_warm_start(mut self, on: bool) -> Self {
        self.warm_start = on;
        self
    }

    /// Steps per segment.
    pub fn steps_per_segment(&self) -> usize {
        self.steps_per_segment
    }

    /// The constant LCP matrix `M` (3N×3N) of the module docs.
    pub fn lcp_matrix(&self) -> &Mat<f64> {
        &self.m
    }

    /// Dissipation accumulated over all segments since construction (or the last
    /// [`Incremental::reset`]); the value recorded in [`TraceRow::dissipation`].
    pub fn dissipated(&self) -> f64 {
        self.dissipated
    }

    /// Work counters of the LCP solves so far.
    pub fn stats(&self) -> LcpStats {
        self.stats
    }

    /// Zero the accumulated dissipation and the counters, and forget the warm start.
    pub fn reset(&mut self) {
        self.dissipated = 0.0;
        self.stats = LcpStats::default();
        self.support = None;
    }

    /// `q` of the step LCP for forces `f` (length 2N) and the current slips `v`.
    fn lcp_rhs(&self, f: &Col<f64>, x: &Col<f64>) -> Col<f64> {
        let n = self.sys.n();
        let ks = &self.sys.stiffness;
        let v = &x.as_slice()[..n];
        let kv = crate::dense::mat_vec(ks.submatrix(0, 0, n, n), v);
        let kpv = crate::dense::mat_vec(ks.submatrix(n, 0, n, n), v);
        let qt: Vec<f64> = (0..n).map(|j| f[j] + kv[j]).collect();
        let pt: Vec<f64> = (0..n).map(|j| f[n + j] + kpv[j]).collect();
        let mut q = Col::zeros(3 * n);
        for j in 0..n {
            let fj = self.sys.friction[j];
            q[j] = pt[j];
            q[n + j] = fj * pt[j] + qt[j];
            q[2 * n + j] = fj * pt[j] - qt[j];
        }
        q
    }
}

impl Evolver for Incremental<'_> {
    /// Advance over the segment in `steps_per_segment` implicit steps (module docs).
    ///
    /// On success `x` is the state at `gb`, one [`TraceRow`] is recorded per step, and
    /// `events` is the number of steps. On failure `x` is the state at the end of the
    /// last completed step and the error names the `g` of the failed step: Lemke ray
    /// termination gives [`SegmentFailure::NoRateSolution`] (with the nodes whose trial
    /// state violates the friction cone), a pivot limit or failed residual check gives
    /// [`SegmentFailure::LcpFailed`]. Wrong dimensions or non-finite data also give
    /// `LcpFailed` (at `ga`).
    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure> {
        let n = self.sys.n();
        for (name, len) in [("x", x.len()), ("fa", fa.len()), ("fb", fb.len())] {
            if len != 2 * n {
                return Err(SegmentFailure::LcpFailed {
                    g: ga,
                    message: format!("{name} has length {len}, expected 2N = {}", 2 * n),
                });
            }
        }
        if x.iter().chain(fa.iter()).chain(fb.iter()).any(|v| !v.is_finite())
            || !(ga.is_finite() && gb.is_finite())
        {
            return Err(SegmentFailure::LcpFailed {
                g: ga,
                message: "non-finite state, forces or load coordinate".into(),
            });
        }
        let k = self.sys.k_scale();
        let fscale = fa.amax().max(fb.amax());
        let fscale = if fscale > 0.0 {
            fscale
        } else {
            self.sys.force_scale(1.0)
        };
        let xtol = self.state_tol * fscale / k;

        let steps = self.steps_per_segment;
        let mut report = SegmentReport::zeros(n);
        report.note_opening(x.as_slice());
        for s in 1..=steps {
            let (t, g) = if s == steps {
                (1.0, gb)
            } else {
                let t = s as f64 / steps as f64;
                (t, ga + (gb - ga) * t)
            };
            let f = fa * (1.0 - t) + fb * t;
            let q = self.lcp_rhs(&f, x);
            self.stats.solves += 1;
            let warm = if self.warm_start && q.iter().any(|&v| v < 0.0) {
                self.support
                    .as_ref()
                    .filter(|s| s.iter().any(|&b| b))
                    .and_then(|s| solve_basis(&self.m_unit, &q, s, self.lemke.tol))
            } else {
                None
            };
            let sol = match warm {
                Some(sol) => {
                    self.stats.warm += 1;
                    sol
                }
                None => {
                    let sol = lemke(&self.m_unit, &q, &self.lemke);
                    if sol.pivots == 0 {
                        self.stats.trivial += 1;
                    }
                    sol
                }
            };
            self.stats.pivots += sol.pivots;
            self.stats.max_pivots = self.stats.max_pivots.max(sol.pivots);
            match sol.status {
                LcpStatus::Solved => {}
                LcpStatus::RayTermination => {
                    let nodes = (0..n)
                        .filter(|&j| q[j] < 0.0 || q[n + j] < 0.0 || q[2 * n + j] < 0.0)
                        .collect();
                    return Err(SegmentFailure::NoRateSolution { g, nodes });
                }
                other => {
                    return Err(SegmentFailure::LcpFailed {
                        g,
                        message: format!(
                            "Lemke {other:?} after {} pivots (residual {:.3e}, cap {})",
                            sol.pivots,
                            sol.residual,
                            self.lemke.pivot_cap(3 * n)
                        ),
                    });
                }
            }
            // The LCP was solved for `unit · z` (matrix `M / unit`); exact (power of two).
            let z = &(&sol.z / self.unit);
            // Guessed basis for the next step: the support of z, with at most one of
            // Δv⁺_j, Δv⁻_j (both positive only at open nodes; keep the net direction, as
            // both together make the basis singular).
            let mut support: Vec<bool> = z.iter().map(|&v| v > 0.0).collect();
            for j in 0..n {
                if support[n + j] && support[2 * n + j] {
                    let fwd = z[n + j] >= z[2 * n + j];
                    support[n + j] = fwd;
                    support[2 * n + j] = !fwd;
                }
            }
            self.support = Some(support);
            let mut states = Vec::with_capacity(n);
            let mut step_w = 0.0;
            for j in 0..n {
                let dv = z[n + j] - z[2 * n + j];
                x[j] += dv;
                x[n + j] = z[j];
            }
            let forces = &f + &self.sys.stiffness.mul_vec(x);
            for j in 0..n {
                let dv = z[n + j] - z[2 * n + j];
                // An open node (w > 0) has P = 0 by complementarity: no dissipation,
                // whatever the round-off in P and however large f.
                let wj = if z[j] > 0.0 {
                    0.0
                } else {
                    self.sys.friction[j] * forces[n + j].max(0.0) * dv.abs()
                };
                step_w += wj;
                report.node_dissipation[j] += wj;
                report.slip_variation[j] += dv.abs();
                let state = if z[j] > xtol {
                    NodeState::Open
                } else if dv > xtol {
                    NodeState::SlipPos
                } else if dv < -xtol {
                    NodeState::SlipNeg
                } else {
                    NodeState::Stick
                };
                states.push(state);
            }
            report.note_opening(x.as_slice());
            report.dissipation += step_w;
            report.events += 1;
            self.dissipated += step_w;
            trace.record(TraceRow {
                g,
                states,
                x: x.as_slice().to_vec(),
                forces: forces.as_slice().to_vec(),
                dissipation: self.dissipated,
            });
        }
        Ok(report)
    }
}
