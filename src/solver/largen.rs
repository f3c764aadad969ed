//! A large-N evolution method: implicit incremental steps, each a nonsmooth problem solved
//! by projected Gauss–Seidel over the nodes with the sparse operator of
//! [`crate::sparse`], warm-started from the previous step (issue 6).
//!
//! # The step problem
//! Each straight load segment (external forces `F` linear from `fa` to `fb`) is cut into
//! equal steps. Step `n → n+1` is the backward-Euler (Klarbring) step of
//! [`super::incremental`]: with `F = F_{n+1}` find `x_{n+1} = [v; w]` with
//!
//! ```text
//! [Q; P] = F + K̃ x,   w ≥ 0 ⊥ P ≥ 0,   |Q| ≤ fP,   Δv = v − v_n ≠ 0 ⇒ Q = −fP sgn Δv
//! ```
//!
//! (laws (15)–(20) over one step), refined so that a single node is integrated exactly
//! within the step. Since `A_jj = C_jj = k` and `B_jj = D_jj = 0` (Eq. 34), node `j`
//! sees `Q_j = q̃_j + k v_j`, `P_j = p̃_j + k w_j`, where the *environment* `q̃_j, p̃_j`
//! (external forces plus the other nodes) is known at the step start and, given the other
//! nodes' end states, at the step end. Taking the environment linear in between, the
//! node's evolution over the step has a closed form ([`node_step`]): `w = max(0, −p̃/k)`,
//! and in each closed piece the node sticks until its trial shear reaches the cone
//! `|Q| = fP`, then slips at a constant rate; in an open piece `Q = 0`. For a node that
//! does not change state within the step this is the backward-Euler (return-mapping) step
//! of [`super::incremental`]; where it changes state (slip onset, opening, closing) the
//! split of the step is located, so an uncoupled node is integrated exactly whatever the
//! step size, and the coupled error comes only from the environment not being exactly
//! linear within a step (neighbours changing state). A fixed point of the node-by-node
//! sweep (Gauss–Seidel) solves the step problem.
//!
//! # Near and far field
//! The Gauss–Seidel sweep updates the forces of the near neighbours of a node as soon as
//! the node moves (the exact near CSR of [`SparseStiffness::near_row`]). The far part
//! `(F_39 − N_39) x` ([`SparseStiffness::far_lagged`], one FMM evaluation) is held frozen
//! over a *block* of `far_every` steps, linearly interpolated between its exact value at
//! the block start and an estimate at the block end (extrapolated from the previous
//! block). After the block the far field is evaluated at the new state; if it differs
//! from the estimate by more than `far_tol ×` force scale, the block is solved again with
//! the new end value (a fixed-point / waveform iteration, residual-based). Memory is
//! O(N); the cost of a step is O(N · near pairs) plus one FMM evaluation per block.
//!
//! # Convergence of a step
//! Sweeps visit every node once, then only nodes whose near neighbours moved by more than
//! `tol ×` force scale / k (a work list), until no node moves by more than that. The
//! remaining residual of every node is then below `tol ×` force scale times the row sum
//! `Σ_i |K̃_ji| / k` of its near coupling.
//!
//! # Dissipation
//! Per step and node, `ΔW_j = ∫ f P |dv|` over the node's closed slipping pieces of
//! [`node_step`] (exact for the linear environment: `f |Δv| (P(t*) + P(t_2))/2` on a
//! piece slipping from `t*` to `t_2`), Eq. (12).
//!
//! # Protocol
//! [`run_large`] follows [`crate::solver::cycle::PROTOCOL`] exactly (start at g = 0 with
//! `v0` and `w = 0` if admissible, else a ramp; g: 0 → 1; cycles 1 → −1 → 1 until the
//! state at g = 1 repeats to `ss_tol × (force scale)/k`) and returns the same
//! [`CycleResult`], plus the method's details in [`LargeResult`].

use super::SegmentFailure;
use super::cycle::{CycleResult, RunStatus};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{Stress, nodal_forces};
use crate::material::Material;
use crate::sparse::{SparseOptions, SparseStiffness};
use serde::Serialize;
use std::time::Instant;

/// The exact evolution of one node over a step with a linear environment (module doc).
///
/// Node forces `Q = q̃(t) + k v`, `P = p̃(t) + k w`, `t ∈ [0, 1]`, with
/// `q̃(t) = qa + t (qb − qa)`, `p̃(t) = pa + t (pb − pa)`, slip `va` at `t = 0`, friction
/// `f ≥ 0`, laws (15)–(20). Returns `(v(1), w(1), dissipation, opened)`, `opened` true if
/// the node is open (`p̃ < 0`) somewhere in the step. A start state slightly outside the
/// friction cone (round-off, solver tolerance) is projected onto it first without
/// dissipation.
pub fn node_step(k: f64, f: f64, va: f64, qa: f64, pa: f64, qb: f64, pb: f64) -> (f64, f64, f64, bool) {
    let (dq, dp) = (qb - qa, pb - pa);
    let q_at = |t: f64| qa + t * dq;
    let p_at = |t: f64| pa + t * dp;
    // Pieces of constant sign of p̃.
    let mut cuts = [0.0, 1.0, 1.0];
    let mut np = 1;
    if (pa > 0.0 && pb < 0.0) || (pa < 0.0 && pb > 0.0) {
        cuts[1] = (pa / (pa - pb)).clamp(0.0, 1.0);
        np = 2;
    }
    let mut v = va;
    let mut diss = 0.0;
    let mut opened = false;
    for piece in 0..np {
        let (t1, t2) = (cuts[piece], cuts[piece + 1]);
        if t2 <= t1 {
            continue; // empty piece (p̃ changes sign exactly at an end)
        }
        if p_at(0.5 * (t1 + t2)) < 0.0 {
            // Open: Q = 0.
            opened = true;
            v = -q_at(t2) / k;
            continue;
        }
        if f == 0.0 {
            v = -q_at(t2) / k;
            continue;
        }
        let p1 = p_at(t1).max(0.0);
        let q1 = q_at(t1) + k * v;
        // φ+ = Q + fP ≥ 0 (forward slip when 0), φ− = fP − Q ≥ 0 (backward slip).
        let (mut fp1, mut fm1) = (q1 + f * p1, f * p1 - q1);
        if fp1 < 0.0 {
            v = (-f * p1 - q_at(t1)) / k;
            fp1 = 0.0;
            fm1 = 2.0 * f * p1;
        } else if fm1 < 0.0 {
            v = (f * p1 - q_at(t1)) / k;
            fm1 = 0.0;
            fp1 = 2.0 * f * p1;
        }
        let (sp, sm) = (dq + f * dp, f * dp - dq);
        // Earliest t* in [t1, t2) where a cone side is reached while moving outwards.
        let hit = |phi: f64, slope: f64| -> Option<f64> {
            if slope < 0.0 {
                let t = t1 + phi / -slope;
                (t < t2).then_some(t)
            } else {
                None
            }
        };
        let (hp, hm) = (hit(fp1, sp), hit(fm1, sm));
        let (ts, forward) = match (hp, hm) {
            (Some(a), Some(b)) => {
                if a <= b {
                    (a, true)
                } else {
                    (b, false)
                }
            }
            (Some(a), None) => (a, true),
            (None, Some(b)) => (b, false),
            (None, None) => continue, // stick through the piece
        };
        let p_s = p_at(ts).max(0.0);
        let p_2 = p_at(t2).max(0.0);
        let v2 = if forward {
            (-f * p_2 - q_at(t2)) / k
        } else {
            (f * p_2 - q_at(t2)) / k
        };
        diss += f * (v2 - v).abs() * 0.5 * (p_s + p_2);
        v = v2;
    }
    (v, (-pb / k).max(0.0), diss, opened)
}

/// Length (steps) of the first far-field block of a segment (at most `far_every`).
pub const FIRST_BLOCK: usize = 2;

/// Settings of the large-N method. Each field's default and valid range is stated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LargeOptions {
    /// Accuracy of the sparse operator ([`crate::sparse`]). Default
    /// [`crate::sparse::DEFAULT_EPS`]; valid `1e-6 ≤ eps ≤ 0.5`.
    pub eps: f64,
    /// Steps per half cycle (a segment with |Δg| = 2); the first leg g: 0 → 1 and the
    /// initial ramp get half as many. Default 16; valid ≥ 2.
    pub steps: usize,
    /// Gauss–Seidel tolerance relative to the force scale. Default 1e-7; valid
    /// `1e-14 ≤ tol ≤ 1e-3`.
    pub tol: f64,
    /// Steps per far-field block (one FMM evaluation per block and iteration).
    /// Default 4; valid ≥ 1.
    pub far_every: usize,
    /// Far-field consistency tolerance at block ends, relative to the force scale.
    /// Default 1e-5; valid `tol ≤ far_tol ≤ 1e-2`.
    pub far_tol: f64,
    /// Maximum far-field iterations per block (the block is then accepted and counted
    /// in [`LargeResult::far_unconverged_blocks`]). Default 10; valid ≥ 1.
    pub max_far_iter: usize,
    /// Maximum Gauss–Seidel sweeps per step (beyond: the run fails). Default 10 000.
    pub max_sweeps: usize,
    /// Maximum number of cycles. Default 200; valid ≥ 1.
    pub max_cycles: usize,
    /// Steady state when `x` at g = 1 repeats to `ss_tol × (force scale)/k`. Default
    /// 1e-5; valid `far_tol ≤ ss_tol ≤ 1e-2`.
    pub ss_tol: f64,
    /// FMM leaf size (performance only), as [`SparseOptions::leaf_target`]. Default 32.
    pub leaf_target: usize,
}

impl Default for LargeOptions {
    fn default() -> Self {
        LargeOptions {
            eps: crate::sparse::DEFAULT_EPS,
            steps: 16,
            tol: 1e-7,
            far_every: 4,
            far_tol: 1e-5,
            max_far_iter: 10,
            max_sweeps: 10_000,
            max_cycles: 200,
            ss_tol: 1e-5,
            leaf_target: 32,
        }
    }
}

impl LargeOptions {
    /// Check the ranges stated on each field.
    pub fn validate(&self) -> Result<(), InputError> {
        SparseOptions {
            eps: self.eps,
            leaf_target: self.leaf_target,
        }
        .validate()?;
        let bad = |name: &str, msg: String| Err(InputError::invalid(name, msg));
        if self.steps < 2 {
            return bad("--steps", format!("must be ≥ 2, got {}", self.steps));
        }
        if !(1e-14..=1e-3).contains(&self.tol) {
            return bad(
                "--tol",
                format!("must satisfy 1e-14 ≤ tol ≤ 1e-3, got {}", self.tol),
            );
        }
        if self.far_every == 0 {
            return bad("--far-every", "must be ≥ 1, got 0".into());
        }
        if !(self.far_tol >= self.tol && self.far_tol <= 1e-2) {
            return bad(
                "--far-tol",
                format!(
                    "must satisfy tol ≤ far_tol ≤ 1e-2, got {} (tol {})",
                    self.far_tol, self.tol
                ),
            );
        }
        if self.max_far_iter == 0 || self.max_sweeps == 0 || self.max_cycles == 0 {
            return bad(
                "large-N options",
                "max_far_iter, max_sweeps and max_cycles must be ≥ 1".into(),
            );
        }
        if !(self.ss_tol >= self.far_tol && self.ss_tol <= 1e-2) {
            return bad(
                "--ss-tol",
                format!(
                    "must satisfy far_tol ≤ ss_tol ≤ 1e-2, got {} (far_tol {})",
                    self.ss_tol, self.far_tol
                ),
            );
        }
        Ok(())
    }
}

pub use super::auto::{DENSE_MAX_N, Method, MethodChoice, choose_method, dense_bytes};

/// Result of [`run_large`]: the protocol's [`CycleResult`] (identical in meaning to the
/// exact solver's; `events` counts steps) plus the method's details.
#[derive(Debug, Clone, Serialize)]
pub struct LargeResult {
    /// The cyclic result, as [`crate::solver::cycle::run_cycles`] reports it.
    pub cycle: CycleResult,
    /// The settings used.
    pub options: LargeOptions,
    /// FMM order of the operator.
    pub fmm_order: usize,
    /// FMM leaf level (0 = direct summation).
    pub fmm_levels: usize,
    /// Mean number of exact near pairs per crack.
    pub near_pairs_per_crack: f64,
    /// Implicit steps taken (all segments, all far-field iterations).
    pub steps: usize,
    /// Gauss–Seidel sweeps (full or work-list).
    pub sweeps: usize,
    /// Node solves in all sweeps.
    pub node_solves: u64,
    /// FMM evaluations of the far field.
    pub fmm_evaluations: usize,
    /// Blocks solved again because the far field moved by more than `far_tol`.
    pub far_iterations_extra: usize,
    /// Blocks accepted after `max_far_iter` iterations without meeting `far_tol`.
    pub far_unconverged_blocks: usize,
    /// Largest far-field discrepancy of an accepted block, relative to the force scale.
    pub max_far_discrepancy: f64,
    /// Estimated memory held by the operator and the solver, bytes.
    pub memory_bytes: usize,
    /// Wall time to build the operator, seconds.
    pub build_seconds: f64,
    /// Wall time of the evolution, seconds.
    pub solve_seconds: f64,
}

/// Work counters of a run.
#[derive(Debug, Default, Clone)]
struct Counters {
    steps: usize,
    sweeps: usize,
    node_solves: u64,
    fmm: usize,
    far_extra: usize,
    far_unconverged: usize,
    max_far_disc: f64,
}

/// The evolution state and scratch of one run.
struct Evolution<'a> {
    op: &'a SparseStiffness,
    friction: Vec<f64>,
    opts: LargeOptions,
    n: usize,
    k: f64,
    /// `x = [v; w]`.
    x: Vec<f64>,
    /// `k x + N_exact x`, kept up to date by every node update.
    near: Vec<f64>,
    /// Far part at the current state's block start (exact).
    far0: Vec<f64>,
    /// Environment `[q̃; p̃]` (forces without the node's own diagonal term) at the last
    /// step end.
    env: Vec<f64>,
    counters: Counters,
    /// Work list scratch.
    flag: Vec<bool>,
}

/// A saved state for repeating a block.
struct Snapshot {
    x: Vec<f64>,
    near: Vec<f64>,
    env: Vec<f64>,
}

impl<'a> Evolution<'a> {
    fn new(op: &'a SparseStiffness, friction: Vec<f64>, opts: LargeOptions, x: Vec<f64>) -> Self {
        let n = op.n();
        let mut near = vec![0.0; 2 * n];
        op.add_near(&x, &mut near);
        let far0 = op.far_lagged(&x);
        let mut e = Evolution {
            op,
            friction,
            opts,
            n,
            k: op.k(),
            x,
            near,
            far0,
            env: vec![0.0; 2 * n],
            counters: Counters::default(),
            flag: vec![false; n],
        };
        e.counters.fmm = 1;
        e
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            x: self.x.clone(),
            near: self.near.clone(),
            env: self.env.clone(),
        }
    }

    fn restore(&mut self, s: &Snapshot) {
        self.x.copy_from_slice(&s.x);
        self.near.copy_from_slice(&s.near);
        self.env.copy_from_slice(&s.env);
    }

    /// Set the environment from the external load `f` and the exact far field.
    fn set_env(&mut self, f: &[f64]) {
        let k = self.k;
        for ((((e, fc), far), near), x) in self
            .env
            .iter_mut()
            .zip(f)
            .zip(&self.far0)
            .zip(&self.near)
            .zip(&self.x)
        {
            *e = fc + far + near - k * x;
        }
    }

    /// Solve one implicit step at external forces `f` plus far field `far` (both 2N);
    /// returns the step's dissipation and marks active nodes. `xtol` is the state
    /// tolerance for the activity flags.
    fn step(
        &mut self,
        f: &[f64],
        far: &[f64],
        fscale: f64,
        xtol: f64,
        active: &mut [bool],
        g: f64,
    ) -> Result<f64, SegmentFailure> {
        let n = self.n;
        let k = self.k;
        let v_start: Vec<f64> = self.x[..n].to_vec();
        let move_tol = self.opts.tol * fscale / k;
        let mut list: Vec<u32> = (0..n as u32).collect();
        let mut next: Vec<u32> = Vec::new();
        let mut sweeps = 0;
        while !list.is_empty() {
            sweeps += 1;
            if sweeps > self.opts.max_sweeps {
                return Err(SegmentFailure::LcpFailed {
                    g,
                    message: format!(
                        "projected Gauss–Seidel did not converge in {} sweeps ({} nodes still moving by more \
                         than tol = {:e} × force scale); the population may be too strongly interacting for \
                         this method",
                        self.opts.max_sweeps,
                        list.len(),
                        self.opts.tol
                    ),
                });
            }
            for &jj in &list {
                self.flag[jj as usize] = false;
            }
            for &jj in &list {
                let j = jj as usize;
                self.counters.node_solves += 1;
                let (v, w) = (self.x[j], self.x[n + j]);
                let qb = f[j] + far[j] + self.near[j] - k * v;
                let pb = f[n + j] + far[n + j] + self.near[n + j] - k * w;
                let (v_new, w_new, _, _) = node_step(
                    k,
                    self.friction[j],
                    v_start[j],
                    self.env[j],
                    self.env[n + j],
                    qb,
                    pb,
                );
                let (dv, dw) = (v_new - v, w_new - w);
                if dv == 0.0 && dw == 0.0 {
                    continue;
                }
                self.x[j] = v_new;
                self.x[n + j] = w_new;
                self.near[j] += k * dv;
                self.near[n + j] += k * dw;
                let (cols, blocks) = self.op.near_row(j);
                let mark = dv.abs().max(dw.abs()) > move_tol;
                for (&i, b) in cols.iter().zip(blocks) {
                    let i = i as usize;
                    // Block (i, j) is the transpose of (j, i): [A, D; B, C].
                    self.near[i] += b[0] * dv + b[2] * dw;
                    self.near[n + i] += b[1] * dv + b[3] * dw;
                    if mark && !self.flag[i] {
                        self.flag[i] = true;
                        next.push(i as u32);
                    }
                }
            }
            std::mem::swap(&mut list, &mut next);
            next.clear();
            list.sort_unstable();
        }
        self.counters.sweeps += sweeps;
        self.counters.steps += 1;
        // Dissipation and activity from the converged environment; new environment.
        let mut dw_total = 0.0;
        for j in 0..n {
            let qb = f[j] + far[j] + self.near[j] - k * self.x[j];
            let pb = f[n + j] + far[n + j] + self.near[n + j] - k * self.x[n + j];
            let (_, _, d, opened) = node_step(
                k,
                self.friction[j],
                v_start[j],
                self.env[j],
                self.env[n + j],
                qb,
                pb,
            );
            dw_total += d;
            if opened || (self.x[j] - v_start[j]).abs() > xtol || self.x[n + j] > xtol {
                active[j] = true;
            }
            self.env[j] = qb;
            self.env[n + j] = pb;
        }
        Ok(dw_total)
    }

    /// Move the external forces from `fa` to `fb` in `steps` steps (module doc).
    fn segment(
        &mut self,
        fa: &[f64],
        fb: &[f64],
        steps: usize,
        g_of: impl Fn(f64) -> f64,
        fscale: f64,
        active: &mut [bool],
    ) -> Result<f64, SegmentFailure> {
        let n2 = 2 * self.n;
        let xtol = 1e-9 * fscale / self.k;
        let far_abs_tol = self.opts.far_tol * fscale;
        let m = self.opts.far_every;
        // Re-synchronise the incrementally updated near forces once per segment.
        let mut near = vec![0.0; n2];
        self.op.add_near(&self.x, &mut near);
        self.near = near;
        self.set_env(fa);
        let mut diss = 0.0;
        let mut done = 0;
        // Exact far field at the previous block start and that block's length (same
        // segment only): with it the far field inside a block is interpolated
        // quadratically through (previous start, start, end), else linearly.
        let mut prev: Option<(Vec<f64>, usize)> = None;
        let mut f = vec![0.0; n2];
        let mut far = vec![0.0; n2];
        while done < steps {
            // The first block after a reversal is short: there the far field has a kink
            // and only linear interpolation is available.
            let nb = if prev.is_none() { m.min(FIRST_BLOCK) } else { m }.min(steps - done);
            let far_start = self.far0.clone();
            // First estimate of the end value: linear extrapolation of the previous block.
            let mut far_end: Vec<f64> = match &prev {
                Some((fp, np)) => far_start
                    .iter()
                    .zip(fp)
                    .map(|(a, b)| a + (a - b) * nb as f64 / *np as f64)
                    .collect(),
                None => far_start.clone(),
            };
            let snap = self.snapshot();
            let mut iter = 0;
            loop {
                iter += 1;
                let mut block_diss = 0.0;
                let mut block_active = vec![false; self.n];
                for s in 1..=nb {
                    let t = (done + s) as f64 / steps as f64;
                    for c in 0..n2 {
                        f[c] = fa[c] + t * (fb[c] - fa[c]);
                    }
                    let (sf, bf) = (s as f64, nb as f64);
                    match &prev {
                        Some((fp, np)) => {
                            // Lagrange weights at s for nodes −np, 0, nb.
                            let pf = *np as f64;
                            let la = sf * (sf - bf) / (pf * (pf + bf));
                            let l0 = -(sf + pf) * (sf - bf) / (pf * bf);
                            let lb = (sf + pf) * sf / ((pf + bf) * bf);
                            for c in 0..n2 {
                                far[c] = la * fp[c] + l0 * far_start[c] + lb * far_end[c];
                            }
                        }
                        None => {
                            let u = sf / bf;
                            for c in 0..n2 {
                                far[c] = far_start[c] + u * (far_end[c] - far_start[c]);
                            }
                        }
                    }
                    block_diss += self.step(&f, &far, fscale, xtol, &mut block_active, g_of(t))?;
                }
                let exact_end = self.op.far_lagged(&self.x);
                self.counters.fmm += 1;
                let disc = exact_end
                    .iter()
                    .zip(&far_end)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let converged = disc <= far_abs_tol;
                if converged || iter >= self.opts.max_far_iter {
                    if !converged {
                        self.counters.far_unconverged += 1;
                    }
                    self.counters.max_far_disc = self.counters.max_far_disc.max(disc / fscale);
                    prev = Some((far_start, nb));
                    self.far0 = exact_end;
                    self.set_env(&f);
                    diss += block_diss;
                    for (a, b) in active.iter_mut().zip(&block_active) {
                        *a |= *b;
                    }
                    break;
                }
                self.counters.far_extra += 1;
                far_end = exact_end;
                self.restore(&snap);
            }
            done += nb;
        }
        Ok(diss)
    }
}

/// The problem of a crack set for the large-N method: the operator, loads and friction.
pub struct LargeProblem {
    /// The sparse operator.
    pub op: SparseStiffness,
    /// Mean forces `F0 = F^w(p0 S0)` (Eq. 40), length 2N.
    pub mean_load: Vec<f64>,
    /// Amplitude `F1 = F^w(p0 S1)` (λ = 1), length 2N.
    pub amplitude: Vec<f64>,
    /// Friction coefficient of every node.
    pub friction: Vec<f64>,
    /// Seconds to build the operator.
    pub build_seconds: f64,
    /// Internal node order: `perm[p]` is the input index of internal node `p` (cracks are
    /// renumbered along a Morton curve so that near neighbours are close in memory);
    /// `None` = identity. Inputs (`v0`) and outputs are always in input order.
    pub perm: Option<Vec<u32>>,
}

/// Morton (Z-order) permutation of points: `perm[p]` = input index of the `p`-th point.
fn morton_order(pts: &[(f64, f64)]) -> Vec<u32> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let side = (x1 - x0).max(y1 - y0).max(f64::MIN_POSITIVE);
    let spread = |mut v: u64| {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        (v | (v << 1)) & 0x5555_5555
    };
    let mut keyed: Vec<(u64, u32)> = pts
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            let ux = (((x - x0) / side) * 65535.0).clamp(0.0, 65535.0) as u64;
            let uy = (((y - y0) / side) * 65535.0).clamp(0.0, 65535.0) as u64;
            (spread(ux) | (spread(uy) << 1), i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

impl LargeProblem {
    /// Build the operator and the loads of `set` under `S(t) = p0 (S0 + λ g S1)`.
    /// Errors: `friction` not finite and ≥ 0, `p0` not finite and > 0, invalid `eps`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        set: &CrackSet,
        mat: &Material,
        friction: f64,
        s0: &Stress,
        s1: &Stress,
        p0: f64,
        eps: f64,
        leaf_target: usize,
    ) -> Result<Self, InputError> {
        crate::loading::check_friction_and_scale(friction, p0)?;
        let t = Instant::now();
        let pts: Vec<(f64, f64)> = set.cracks().iter().map(|c| (c.x, c.y)).collect();
        let perm = morton_order(&pts);
        let sorted = CrackSet::new(perm.iter().map(|&i| set.cracks()[i as usize]).collect())?;
        let op = SparseStiffness::new(&sorted, mat, &SparseOptions { eps, leaf_target })?;
        Ok(LargeProblem {
            op,
            mean_load: nodal_forces(&sorted, &s0.scaled(p0)).as_slice().to_vec(),
            amplitude: nodal_forces(&sorted, &s1.scaled(p0)).as_slice().to_vec(),
            friction: vec![friction; set.len()],
            build_seconds: t.elapsed().as_secs_f64(),
            perm: Some(perm),
        })
    }

    /// The problem of a given discrete system with the dense stiffness as the operator
    /// ([`SparseStiffness::from_dense`]: all pairs exact, no far field), for validating the
    /// method against [`crate::solver::cycle::run_cycles`] on the same matrix. Errors
    /// unless the system has the crack model's diagonal (`A_jj = C_jj = k`, `B_jj = 0`).
    pub fn from_system(sys: &crate::system::FrictionSystem) -> Result<Self, InputError> {
        Ok(LargeProblem {
            op: SparseStiffness::from_dense(&sys.stiffness)?,
            mean_load: sys.mean_load.as_slice().to_vec(),
            amplitude: sys.amplitude.as_slice().to_vec(),
            friction: sys.friction.clone(),
            build_seconds: 0.0,
            perm: None,
        })
    }
}

/// Steady-cycle dissipation of a crack set by the large-N method (module doc): the
/// sparse operator with accuracy `opts.eps`, loads `S(t) = p0 (S0 + λ g(t) S1)`,
/// friction `f`, zero initial slips. Invalid input gives a result with status
/// `Failed`; use [`LargeProblem::new`] and [`run_large_problem`] for `Result`s.
#[allow(clippy::too_many_arguments)]
pub fn run_large(
    set: &CrackSet,
    mat: &Material,
    friction: f64,
    s0: &Stress,
    s1: &Stress,
    p0: f64,
    lambda: f64,
    opts: &LargeOptions,
) -> LargeResult {
    let built = opts
        .validate()
        .and_then(|_| LargeProblem::new(set, mat, friction, s0, s1, p0, opts.eps, opts.leaf_target));
    match built {
        Ok(prob) => run_large_problem(&prob, lambda, None, opts),
        Err(e) => failed_result(set.len(), opts, e.to_string()),
    }
}

fn failed_result(n: usize, opts: &LargeOptions, message: String) -> LargeResult {
    LargeResult {
        cycle: CycleResult::failed(n, Some(SegmentFailure::LcpFailed { g: 0.0, message })),
        options: *opts,
        fmm_order: 0,
        fmm_levels: 0,
        near_pairs_per_crack: 0.0,
        steps: 0,
        sweeps: 0,
        node_solves: 0,
        fmm_evaluations: 0,
        far_iterations_extra: 0,
        far_unconverged_blocks: 0,
        max_far_discrepancy: 0.0,
        memory_bytes: 0,
        build_seconds: 0.0,
        solve_seconds: 0.0,
    }
}

/// Run the protocol on a built problem at load factor `lambda` from initial slips `v0`
/// (length N; `None` = 0).
pub fn run_large_problem(
    prob: &LargeProblem,
    lambda: f64,
    v0: Option<&[f64]>,
    opts: &LargeOptions,
) -> LargeResult {
    let op = &prob.op;
    let n = op.n();
    if let Err(e) = opts.validate() {
        return failed_result(n, opts, e.to_string());
    }
    if !(lambda.is_finite() && lambda >= 0.0) {
        return failed_result(
            n,
            opts,
            format!("invalid --lambda: must be finite and ≥ 0, got {lambda}"),
        );
    }
    if let Some(v) = v0
        && (v.len() != n || v.iter().any(|x| !x.is_finite()))
    {
        return failed_result(n, opts, format!("v0 must have {n} finite values"));
    }
    let t0 = Instant::now();
    let k = op.k();
    let f0 = &prob.mean_load;
    let up: Vec<f64> = f0
        .iter()
        .zip(&prob.amplitude)
        .map(|(a, b)| a + lambda * b)
        .collect();
    let down: Vec<f64> = f0
        .iter()
        .zip(&prob.amplitude)
        .map(|(a, b)| a - lambda * b)
        .collect();
    let amax = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let fscale = amax(f0).max(amax(&up)).max(amax(&down)).max(f64::MIN_POSITIVE);
    let mut x = vec![0.0; 2 * n];
    if let Some(v) = v0 {
        match &prob.perm {
            Some(p) => {
                for (q, &i) in p.iter().enumerate() {
                    x[q] = v[i as usize];
                }
            }
            None => x[..n].copy_from_slice(v),
        }
    }
    let mut res = failed_result(n, opts, String::new());
    res.cycle.failure = None;
    // Admissibility of [v0; 0] at F0 (same test as cycle::admissible).
    let r: Vec<f64> = op.apply(&x).iter().zip(f0).map(|(a, b)| a + b).collect();
    let tol = 1e-12 * amax(f0).max(f64::MIN_POSITIVE);
    let admissible =
        (0..n).all(|j| r[n + j] >= -tol && r[j].abs() <= prob.friction[j] * r[n + j].max(0.0) + tol);
    let half = (opts.steps / 2).max(1);
    let mut scratch = vec![false; n];
    let zero = vec![0.0; 2 * n];
    if !admissible {
        res.cycle.initial_ramp_used = true;
        x.fill(0.0);
    }
    let mut ev = Evolution::new(op, prob.friction.clone(), *opts, x);
    let finish = |ev: &Evolution, mut res: LargeResult| -> LargeResult {
        let c = &ev.counters;
        res.steps = c.steps;
        res.sweeps = c.sweeps;
        res.node_solves = c.node_solves;
        res.fmm_evaluations = c.fmm;
        res.far_iterations_extra = c.far_extra;
        res.far_unconverged_blocks = c.far_unconverged;
        res.max_far_discrepancy = c.max_far_disc;
        res.cycle.events = c.steps;
        res.cycle.state_at_g1 = ev.x.clone();
        if let Some(p) = &prob.perm {
            let mut x = vec![0.0; 2 * n];
            let mut act = vec![false; n];
            for (q, &i) in p.iter().enumerate() {
                x[i as usize] = ev.x[q];
                x[n + i as usize] = ev.x[n + q];
                if let Some(a) = res.cycle.active_last_cycle.get(q) {
                    act[i as usize] = *a;
                }
            }
            res.cycle.state_at_g1 = x;
            res.cycle.active_last_cycle = act;
        }
        res.fmm_order = op.order();
        res.fmm_levels = op.levels();
        res.near_pairs_per_crack = op.near_pairs() as f64 / n as f64;
        res.memory_bytes = op.memory_bytes() + 2 * n * 8 * 12 + n * 8 * 4;
        res.build_seconds = prob.build_seconds;
        res.solve_seconds = t0.elapsed().as_secs_f64();
        res
    };
    if !admissible {
        match ev.segment(&zero, f0, half, |_| 0.0, fscale, &mut scratch) {
            Ok(d) => res.cycle.w_initial += d,
            Err(e) => {
                res.cycle.failure = Some(e);
                return finish(&ev, res);
            }
        }
    }
    match ev.segment(f0, &up, half, |t| t, fscale, &mut scratch) {
        Ok(d) => res.cycle.w_initial += d,
        Err(e) => {
            res.cycle.failure = Some(e);
            return finish(&ev, res);
        }
    }
    let ss_tol = opts.ss_tol * fscale / k;
    let mut prev = ev.x.clone();
    for _ in 0..opts.max_cycles {
        let mut active = vec![false; n];
        let mut w = 0.0;
        for (fa, fb, ga) in [(&up, &down, 1.0), (&down, &up, -1.0)] {
            match ev.segment(fa, fb, opts.steps, |t| ga - 2.0 * ga * t, fscale, &mut active) {
                Ok(d) => w += d,
                Err(e) => {
                    res.cycle.failure = Some(e);
                    res.cycle.status = RunStatus::Failed;
                    res.cycle.w = None;
                    return finish(&ev, res);
                }
            }
        }
        res.cycle.cycles += 1;
        res.cycle.w_per_cycle.push(w);
        res.cycle.w = Some(w);
        res.cycle.active_last_cycle = active;
        let dx =
            ev.x.iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        prev.copy_from_slice(&ev.x);
        if dx <= ss_tol {
            res.cycle.status = RunStatus::Converged;
            res.cycle.converged = true;
            break;
        }
        res.cycle.status = RunStatus::MaxCycles;
    }
    res.cycle.beta = res.cycle.active_last_cycle.iter().filter(|a| **a).count() as f64 / n as f64;
    let w_zero = super::cycle::W_ZERO_REL * fscale * fscale / k;
    res.cycle.shakes_down = res.cycle.converged && res.cycle.w.is_some_and(|w| w.abs() <= w_zero);
    finish(&ev, res)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Return mapping with many tiny backward-Euler steps: the reference evolution of one
    /// node in a linear environment (first-order accurate in the substep).
    #[allow(clippy::too_many_arguments)]
    fn fine(k: f64, f: f64, va: f64, qa: f64, pa: f64, qb: f64, pb: f64, m: usize) -> (f64, f64) {
        let (mut v, mut diss) = (va, 0.0);
        let mut p_prev = (pa + k * (-pa / k).max(0.0)).max(0.0);
        for s in 1..=m {
            let t = s as f64 / m as f64;
            let (q, p) = (qa + t * (qb - qa), pa + t * (pb - pa));
            let pp = p.max(0.0);
            let qt = q + k * v;
            let v_new = if qt.abs() <= f * pp {
                v
            } else {
                v - (qt - (f * pp).copysign(qt)) / k
            };
            diss += f * 0.5 * (p_prev + pp) * (v_new - v).abs();
            v = v_new;
            p_prev = pp;
        }
        (v, diss)
    }

    /// The closed-form single-node step equals a fine return-mapping integration, and is
    /// exactly additive: two half steps of the same linear environment give the same
    /// state and dissipation as one step.
    #[test]
    fn node_step_is_exact_and_additive() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let k = 1.3;
        for case in 0..3000 {
            let f = if case % 10 == 0 {
                0.0
            } else {
                rng.random_range(0.05..1.0)
            };
            let (pa, pb): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let (qa, qb): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            // A start state inside the cone (or open).
            let pa_c = pa.max(0.0);
            let va = if pa < 0.0 {
                -qa / k
            } else {
                (rng.random_range(-1.0..1.0) * f * pa_c - qa) / k
            };
            let (v1, w1, d1, _) = node_step(k, f, va, qa, pa, qb, pb);
            let (qm, pm) = (0.5 * (qa + qb), 0.5 * (pa + pb));
            let (vh, _, dh, _) = node_step(k, f, va, qa, pa, qm, pm);
            let (v2, w2, d2, _) = node_step(k, f, vh, qm, pm, qb, pb);
            assert!((v1 - v2).abs() < 1e-12, "case {case}: {v1} vs {v2}");
            assert!(
                (w1 - w2).abs() < 1e-15 && (d1 - (dh + d2)).abs() < 1e-12,
                "case {case}"
            );
            let (vf, df) = fine(k, f, va, qa, pa, qb, pb, 20_000);
            assert!((v1 - vf).abs() < 2e-4, "case {case}: {v1} vs fine {vf}");
            assert!((d1 - df).abs() < 2e-4, "case {case}: {d1} vs fine {df}");
            assert!(d1 >= 0.0 && (w1 - (-pb / k).max(0.0)).abs() < 1e-15);
        }
    }
}
