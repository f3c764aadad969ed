//! The large-N evolver: implicit steps, each a nonsmooth problem solved by projected
//! Gauss–Seidel over the nodes ([`node_step`] per node) with the near/far split of the
//! sparse operator, the far field held over blocks of steps (module doc of
//! [`crate::large_n`]). [`LargeEvolver`] implements [`Evolver`] so the protocol driver
//! [`crate::solver::cycle::run_protocol`] runs it like the dense methods.

use super::LargeOptions;
use super::far_history::FarHistory;
use super::group_newton::{GroupFactor, GroupState, GroupStep, newton_group};
use super::groups::NodeGroups;
use super::node_operator::NodeOperator;
use super::operator::SparseStiffness;
use crate::dense::{Col, ColExt};
use crate::solver::{Evolver, Leg, NodeState, SegmentFailure, SegmentReport, TraceRow, TraceSink};

pub use super::node_step::{NodeEnv, NodeLaw, NodeStep, node_step};

/// Length (steps) of the first far-field block of a segment (at most `far_every`).
pub const FIRST_BLOCK: usize = 2;

/// Work counters of a run.
#[derive(Debug, Default, Clone)]
pub(crate) struct Counters {
    pub(crate) steps: usize,
    pub(crate) sweeps: usize,
    pub(crate) node_solves: u64,
    pub(crate) fmm: usize,
    pub(crate) far_extra: usize,
    pub(crate) far_unconverged: usize,
    pub(crate) max_far_disc: f64,
}

/// The evolution state and scratch of one run.
struct Evolution<'a, O: NodeOperator + ?Sized> {
    op: &'a O,
    friction: &'a [f64],
    opts: LargeOptions,
    n: usize,
    /// `k_j = A_jj = C_jj` of every node.
    k: Vec<f64>,
    /// Nodes solved together in a sweep (`None`: node by node).
    groups: Option<&'a NodeGroups>,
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
    /// The far field's change over each block of recent segments (first estimates).
    history: FarHistory,
    /// The state at the start of the previous step of the current segment (group sweeps
    /// only): a cold step starts from the extrapolation `2 x_n − x_{n−1}`.
    prev_start: Option<Vec<f64>>,
    /// The last Newton factorisation of each node group (group sweeps only).
    factors: Vec<GroupFactor>,
}

/// A saved state for repeating a block.
struct Snapshot {
    x: Vec<f64>,
    near: Vec<f64>,
    env: Vec<f64>,
}

impl<'a, O: NodeOperator + ?Sized> Evolution<'a, O> {
    fn new(
        op: &'a O,
        friction: &'a [f64],
        opts: LargeOptions,
        groups: Option<&'a NodeGroups>,
        x: Vec<f64>,
    ) -> Self {
        let n = op.n();
        let mut near = vec![0.0; 2 * n];
        op.add_near(&x, &mut near);
        let far0 = op.far_lagged(&x);
        let mut e = Evolution {
            op,
            friction,
            opts,
            n,
            k: (0..n).map(|j| op.diag(j)).collect(),
            groups,
            x,
            near,
            far0,
            env: vec![0.0; 2 * n],
            counters: Counters::default(),
            flag: vec![false; n],
            history: FarHistory::default(),
            prev_start: None,
            factors: Vec::new(),
        };
        e.counters.fmm = 1;
        e
    }

    /// Replace the state by `x` (changed outside the evolver, e.g. reset for the initial
    /// ramp): recompute the near forces and the far field (one FMM evaluation).
    fn resync(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
        let mut near = vec![0.0; 2 * self.n];
        self.op.add_near(&self.x, &mut near);
        self.near = near;
        self.far0 = self.op.far_lagged(&self.x);
        self.counters.fmm += 1;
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
        let k = self.k.iter().chain(&self.k);
        for (((((e, fc), far), near), x), k) in self
            .env
            .iter_mut()
            .zip(f)
            .zip(&self.far0)
            .zip(&self.near)
            .zip(&self.x)
            .zip(k)
        {
            *e = fc + far + near - k * x;
        }
    }

    /// Solve one implicit step at external forces `f` plus far field `far` (both 2N),
    /// adding the step's dissipation, per-node dissipation, slip variation and openings
    /// to `rep`. The Gauss–Seidel iteration starts from `guess` (length 2N) if given,
    /// else from the state at the step start. With `states` the node states of the step
    /// (a step is one piece of a trace) are written there.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        f: &[f64],
        far: &[f64],
        fscale: f64,
        rep: &mut SegmentReport,
        g: f64,
        guess: Option<&[f32]>,
        states: Option<&mut Vec<NodeState>>,
    ) -> Result<(), SegmentFailure> {
        let n = self.n;
        let v_start: Vec<f64> = self.x[..n].to_vec();
        if let Some(guess) = guess {
            for (x, &g) in self.x.iter_mut().zip(guess) {
                *x = f64::from(g);
            }
            self.near.fill(0.0);
            self.op.add_near(&self.x, &mut self.near);
        } else if self.groups.is_some() {
            // A cold step of a group sweep starts from the linear extrapolation of the
            // last two step starts of the segment (the iterate only: every node is still
            // solved from its state at the step start).
            let start = self.x.clone();
            if let Some(prev) = self.prev_start.take() {
                for (x, p) in self.x.iter_mut().zip(&prev) {
                    *x += *x - p;
                }
                self.near.fill(0.0);
                self.op.add_near(&self.x, &mut self.near);
            }
            self.prev_start = Some(start);
        }
        let sweeps = match self.groups {
            None => self.sweep_nodes(f, far, fscale, g, &v_start)?,
            Some(groups) => self.sweep_groups(groups, f, far, fscale, g, &v_start)?,
        };
        self.counters.sweeps += sweeps;
        self.counters.steps += 1;
        // Dissipation and activity from the converged environment; new environment.
        let mut states = states;
        if let Some(s) = states.as_deref_mut() {
            s.clear();
        }
        for j in 0..n {
            let k = self.k[j];
            let qb = f[j] + far[j] + self.near[j] - k * self.x[j];
            let pb = f[n + j] + far[n + j] + self.near[n + j] - k * self.x[n + j];
            let law = NodeLaw {
                k,
                friction: self.friction[j],
            };
            let env = NodeEnv {
                q: [self.env[j], qb],
                p: [self.env[n + j], pb],
            };
            let s = node_step(law, v_start[j], env);
            rep.dissipation += s.dissipation;
            rep.node_dissipation[j] += s.dissipation;
            rep.slip_variation[j] += s.slip_variation;
            self.env[j] = qb;
            self.env[n + j] = pb;
            if let Some(st) = states.as_deref_mut() {
                let dv = self.x[j] - v_start[j];
                st.push(if self.x[n + j] > 0.0 {
                    NodeState::Open
                } else if dv.abs() <= self.opts.tol * fscale / k {
                    NodeState::Stick
                } else if dv > 0.0 {
                    NodeState::SlipPos
                } else {
                    NodeState::SlipNeg
                });
            }
        }
        rep.note_opening(&self.x);
        rep.events += 1;
        Ok(())
    }

    /// The end state of node `j` in the step for the current environment (the node's
    /// forces without its own diagonal term from `f + far + near`), by [`node_step`]
    /// from its slip `va` at the step start.
    #[inline]
    fn solve_node(&self, j: usize, f: &[f64], far: &[f64], va: f64) -> (f64, f64) {
        let n = self.n;
        let k = self.k[j];
        let (v, w) = (self.x[j], self.x[n + j]);
        let qb = f[j] + far[j] + self.near[j] - k * v;
        let pb = f[n + j] + far[n + j] + self.near[n + j] - k * w;
        let law = NodeLaw {
            k,
            friction: self.friction[j],
        };
        let env = NodeEnv {
            q: [self.env[j], qb],
            p: [self.env[n + j], pb],
        };
        let s = node_step(law, va, env);
        (s.v, s.w)
    }

    fn not_converged(&self, g: f64, moving: usize, what: &str) -> SegmentFailure {
        SegmentFailure::LcpFailed {
            g,
            message: format!(
                "projected Gauss–Seidel did not converge in {} sweeps ({moving} {what} still moving by more \
                 than tol = {:e} × force scale); the population may be too strongly interacting for \
                 this method",
                self.opts.max_sweeps, self.opts.tol
            ),
        }
    }

    /// Point Gauss–Seidel over the nodes with a work list (module doc); returns the
    /// number of sweeps.
    fn sweep_nodes(
        &mut self,
        f: &[f64],
        far: &[f64],
        fscale: f64,
        g: f64,
        v_start: &[f64],
    ) -> Result<usize, SegmentFailure> {
        let n = self.n;
        let mut list: Vec<u32> = (0..n as u32).collect();
        let mut next: Vec<u32> = Vec::new();
        let mut sweeps = 0;
        while !list.is_empty() {
            sweeps += 1;
            if sweeps > self.opts.max_sweeps {
                return Err(self.not_converged(g, list.len(), "nodes"));
            }
            for &jj in &list {
                self.flag[jj as usize] = false;
            }
            for &jj in &list {
                let j = jj as usize;
                self.counters.node_solves += 1;
                let (v_new, w_new) = self.solve_node(j, f, far, v_start[j]);
                let (dv, dw) = (v_new - self.x[j], w_new - self.x[n + j]);
                if dv == 0.0 && dw == 0.0 {
                    continue;
                }
                let k = self.k[j];
                self.x[j] = v_new;
                self.x[n + j] = w_new;
                self.near[j] += k * dv;
                self.near[n + j] += k * dw;
                let (cols, blocks) = self.op.near_row(j);
                let mark = dv.abs().max(dw.abs()) > self.opts.tol * fscale / k;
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
        Ok(sweeps)
    }

    /// Block Gauss–Seidel over the node groups with a work list of groups (module doc of
    /// [`super::groups`]): each visited group is solved by the Newton iteration of
    /// [`super::group_newton`] if it has at least [`LargeOptions::newton_min_nodes`]
    /// nodes, else (or if that gives up) iterated node by node (over-relaxed by
    /// [`LargeOptions::group_omega`]), updating only the couplings inside the group, until
    /// none of its nodes moves by more than the tolerance; then its net change is passed
    /// to the other groups' forces, and a group is visited again when the forces on one
    /// of its nodes changed by more than `tol ×` force scale since it was solved. Returns
    /// the number of (outer) sweeps.
    #[allow(clippy::too_many_arguments)]
    fn sweep_groups(
        &mut self,
        groups: &NodeGroups,
        f: &[f64],
        far: &[f64],
        fscale: f64,
        g: f64,
        v_start: &[f64],
    ) -> Result<usize, SegmentFailure> {
        let n = self.n;
        let ng = groups.len();
        let mut gflag = vec![false; ng];
        let mut acc = vec![0.0; 2 * n];
        // Force change on each node since its group was last solved (|ΔQ| + |ΔP|).
        let mut pending = vec![0.0; n];
        let mut local = vec![u32::MAX; n];
        if self.factors.len() != ng {
            self.factors = vec![GroupFactor::default(); ng];
        }
        let force_tol = self.opts.tol * fscale;
        let mut list: Vec<u32> = (0..ng as u32).collect();
        let mut next: Vec<u32> = Vec::new();
        let mut sweeps = 0;
        while !list.is_empty() {
            sweeps += 1;
            if sweeps > self.opts.max_sweeps {
                return Err(self.not_converged(g, list.len(), "node groups"));
            }
            for &gg in &list {
                gflag[gg as usize] = false;
            }
            for &gg in &list {
                let members = groups.nodes(gg as usize);
                for &j in members {
                    pending[j as usize] = 0.0;
                }
                // A node alone is solved exactly: no over-relaxation.
                let omega = if members.len() > 1 {
                    self.opts.group_omega
                } else {
                    1.0
                };
                let mut inner = 0;
                let mut solved = false;
                if members.len() >= self.opts.newton_min_nodes {
                    let step = GroupStep {
                        groups,
                        group: gg as usize,
                        k: &self.k,
                        friction: self.friction,
                        f,
                        far,
                        env: &self.env,
                        v_start,
                        force_tol,
                    };
                    let mut state = GroupState {
                        x: &mut self.x,
                        near: &mut self.near,
                        acc: &mut acc,
                    };
                    let out = newton_group(&step, &mut state, &mut local, &mut self.factors[gg as usize]);
                    self.counters.node_solves += out.node_solves;
                    solved = out.converged;
                }
                // The point sweep (over-relaxed), also where the Newton iteration gave up.
                while !solved {
                    inner += 1;
                    if inner > self.opts.max_sweeps {
                        return Err(self.not_converged(g, members.len(), "nodes of a group"));
                    }
                    let mut moved = false;
                    for &j in members {
                        let j = j as usize;
                        self.counters.node_solves += 1;
                        let (mut v_new, mut w_new) = self.solve_node(j, f, far, v_start[j]);
                        // Over-relaxation of the moves that depend on the environment
                        // (a stuck node's end slip, a closed node's zero opening do not).
                        if omega > 1.0 {
                            if v_new - v_start[j] != 0.0 {
                                v_new = self.x[j] + omega * (v_new - self.x[j]);
                            }
                            if w_new > 0.0 {
                                w_new = self.x[n + j] + omega * (w_new - self.x[n + j]);
                            }
                        }
                        let (dv, dw) = (v_new - self.x[j], w_new - self.x[n + j]);
                        if dv == 0.0 && dw == 0.0 {
                            continue;
                        }
                        let k = self.k[j];
                        self.x[j] = v_new;
                        self.x[n + j] = w_new;
                        self.near[j] += k * dv;
                        self.near[n + j] += k * dw;
                        acc[j] += dv;
                        acc[n + j] += dw;
                        let (cols, blocks) = groups.inner_row(j);
                        for (&i, b) in cols.iter().zip(blocks) {
                            let i = i as usize;
                            self.near[i] += b[0] * dv + b[2] * dw;
                            self.near[n + i] += b[1] * dv + b[3] * dw;
                        }
                        moved |= dv.abs().max(dw.abs()) > self.opts.tol * fscale / k;
                    }
                    solved = !moved;
                }
                for &j in members {
                    let j = j as usize;
                    let (dv, dw) = (acc[j], acc[n + j]);
                    if dv == 0.0 && dw == 0.0 {
                        continue;
                    }
                    acc[j] = 0.0;
                    acc[n + j] = 0.0;
                    let (cols, blocks) = self.op.near_row(j);
                    for (&i, b) in cols.iter().zip(blocks) {
                        let i = i as usize;
                        let gi = groups.group_of(i);
                        if gi == gg as usize {
                            continue;
                        }
                        let (dq, dp) = (b[0] * dv + b[2] * dw, b[1] * dv + b[3] * dw);
                        self.near[i] += dq;
                        self.near[n + i] += dp;
                        pending[i] += dq.abs() + dp.abs();
                        if pending[i] > force_tol && !gflag[gi] {
                            gflag[gi] = true;
                            next.push(gi as u32);
                        }
                    }
                }
            }
            std::mem::swap(&mut list, &mut next);
            next.clear();
            list.sort_unstable();
        }
        Ok(sweeps)
    }

    /// Move the external forces from `fa` (at `g = ga`) to `fb` (at `gb`) in `steps`
    /// steps (module doc), adding what happened to `rep`.
    #[allow(clippy::too_many_arguments)]
    fn segment(
        &mut self,
        fa: &[f64],
        fb: &[f64],
        steps: usize,
        (ga, gb): (f64, f64),
        fscale: f64,
        rep: &mut SegmentReport,
        trace: &mut dyn TraceSink,
    ) -> Result<(), SegmentFailure> {
        let g_of = |t: f64| ga + (gb - ga) * t;
        let tracing = trace.records();
        let mut states: Vec<NodeState> = Vec::new();
        let mut rows: Vec<TraceRow> = Vec::new();
        let n2 = 2 * self.n;
        let far_abs_tol = self.opts.far_tol * fscale;
        let m = self.opts.far_every;
        // Re-synchronise the incrementally updated near forces once per segment.
        let mut near = vec![0.0; n2];
        self.op.add_near(&self.x, &mut near);
        self.near = near;
        self.set_env(fa);
        self.prev_start = None;
        let mut done = 0;
        // Exact far field at the previous block start and that block's length (same
        // segment only): with it the far field inside a block is interpolated
        // quadratically through (previous start, start, end), else linearly.
        let mut prev: Option<(Vec<f64>, usize)> = None;
        let mut f = vec![0.0; n2];
        let mut far = vec![0.0; n2];
        let mut record = self.history.begin(fa, fb, steps, (ga, gb));
        let mut block_index = 0;
        while done < steps {
            // The first block after a reversal is short: there the far field has a kink
            // and only linear interpolation is available.
            let nb = if prev.is_none() { m.min(FIRST_BLOCK) } else { m }.min(steps - done);
            let far_start = self.far0.clone();
            // First estimate of the end value: the change over this block on the last
            // run of the segment (far_history), else linear extrapolation of the
            // previous block.
            let mut far_end: Vec<f64> = match (record.estimate(block_index, &far_start), &prev) {
                (Some(e), _) => e,
                (None, Some((fp, np))) => far_start
                    .iter()
                    .zip(fp)
                    .map(|(a, b)| a + (a - b) * nb as f64 / *np as f64)
                    .collect(),
                (None, None) => far_start.clone(),
            };
            let snap = self.snapshot();
            let mut iter = 0;
            loop {
                iter += 1;
                let mut block = SegmentReport::zeros(self.n);
                rows.clear();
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
                    let index = done + s - 1;
                    let guess = record.state(index, n2);
                    let st = tracing.then_some(&mut states);
                    self.step(&f, &far, fscale, &mut block, g_of(t), guess, st)?;
                    record.set_state(index, &self.x);
                    if tracing {
                        rows.push(self.trace_row(&f, &far, g_of(t), &states, block.dissipation));
                    }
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
                    record.record(block_index, &far_start, &exact_end);
                    prev = Some((far_start, nb));
                    self.far0 = exact_end;
                    self.set_env(&f);
                    let base = rep.dissipation;
                    rep.absorb(&block);
                    for mut row in rows.drain(..) {
                        row.dissipation += base;
                        trace.record(row);
                    }
                    break;
                }
                // The repeated block's steps count as work done.
                rep.events += block.events;
                self.counters.far_extra += 1;
                far_end = exact_end;
                self.restore(&snap);
            }
            done += nb;
            block_index += 1;
        }
        self.history.finish(record);
        Ok(())
    }

    /// The trace row of the step just solved: node `states`, the state, the forces
    /// `f + far + K̃_near x` and `dissipation`, that of the block so far (the caller adds
    /// that of the segment before the block).
    fn trace_row(&self, f: &[f64], far: &[f64], g: f64, states: &[NodeState], dissipation: f64) -> TraceRow {
        TraceRow {
            g,
            states: states.to_vec(),
            x: self.x.clone(),
            forces: f
                .iter()
                .zip(far)
                .zip(&self.near)
                .map(|((a, b), c)| a + b + c)
                .collect(),
            dissipation,
        }
    }
}

/// The large-N method as an [`Evolver`]: `steps` implicit steps per cycle segment, half
/// as many on the initial ramp and the first leg ([`LargeOptions::steps`]). Tolerances
/// are relative to the program's force scale `fscale`, given at construction. With a
/// recording trace sink every step is a row (the node states of the step, see
/// [`LargeEvolver::segment`]). The state is kept between segments; a state changed by the
/// caller is re-synchronised (one far-field evaluation).
pub struct LargeEvolver<'a, O: NodeOperator + ?Sized = SparseStiffness> {
    op: &'a O,
    friction: &'a [f64],
    opts: LargeOptions,
    fscale: f64,
    leg: Leg,
    groups: Option<&'a NodeGroups>,
    evo: Option<Evolution<'a, O>>,
}

impl<'a, O: NodeOperator + ?Sized> LargeEvolver<'a, O> {
    /// An evolver over `op` with per-node `friction` (length N) and force scale
    /// `fscale > 0` ([`crate::solver::cycle::LoadProgram::force_scale`]), sweeping node
    /// by node.
    pub fn new(op: &'a O, friction: &'a [f64], opts: LargeOptions, fscale: f64) -> Self {
        LargeEvolver {
            op,
            friction,
            opts,
            fscale: fscale.max(f64::MIN_POSITIVE),
            leg: Leg::Cycle,
            groups: None,
            evo: None,
        }
    }

    /// The same evolver sweeping the node `groups` as blocks ([`super::groups`]; built
    /// for this `op`).
    pub fn with_groups(mut self, groups: &'a NodeGroups) -> Self {
        assert_eq!(groups.n(), self.op.n(), "groups of another operator");
        self.groups = Some(groups);
        self
    }

    /// Work counters so far.
    pub(crate) fn counters(&self) -> Counters {
        self.evo.as_ref().map(|e| e.counters.clone()).unwrap_or_default()
    }

    /// Steps of a segment of the current leg.
    fn steps(&self) -> usize {
        match self.leg {
            Leg::Cycle => self.opts.steps,
            Leg::Ramp | Leg::FirstLeg => (self.opts.steps / 2).max(1),
        }
    }
}

impl<O: NodeOperator + ?Sized> Evolver for LargeEvolver<'_, O> {
    fn begin_leg(&mut self, leg: Leg) {
        self.leg = leg;
    }

    /// Advance over the segment in [`LargeEvolver`]'s step count. `events` counts the
    /// implicit steps taken, those of far-field blocks solved again included; a segment
    /// with `fa = fb` takes no step. Fails with [`SegmentFailure::LcpFailed`] when a
    /// step's Gauss–Seidel iteration does not converge in `max_sweeps` sweeps. A
    /// recording `trace` gets one row per accepted step: the node states over the step
    /// (open if open at its end; slipping in the direction of its net slip if that
    /// exceeds the Gauss–Seidel tolerance; else stuck), at the resolution of the steps.
    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure> {
        let n = self.op.n();
        let mut rep = SegmentReport::zeros(n);
        rep.note_opening(x.as_slice());
        if fa == fb {
            return Ok(rep);
        }
        let steps = self.steps();
        let evo = match &mut self.evo {
            Some(e) => {
                if e.x.as_slice() != x.as_slice() {
                    e.resync(x.as_slice());
                }
                e
            }
            None => self.evo.insert(Evolution::new(
                self.op,
                self.friction,
                self.opts,
                self.groups,
                x.as_slice().to_vec(),
            )),
        };
        let result = evo.segment(
            fa.as_slice(),
            fb.as_slice(),
            steps,
            (ga, gb),
            self.fscale,
            &mut rep,
            trace,
        );
        x.as_mut_slice().copy_from_slice(&evo.x);
        result.map(|_| rep)
    }
}
