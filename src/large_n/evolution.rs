//! The large-N evolver: implicit steps, each a nonsmooth problem solved by projected
//! Gauss–Seidel over the nodes ([`node_step`] per node) with the near/far split of the
//! sparse operator, the far field held over blocks of steps (module doc of
//! [`crate::large_n`]). [`LargeEvolver`] implements [`Evolver`] so the protocol driver
//! [`crate::solver::cycle::run_protocol`] runs it like the dense methods.

use super::LargeOptions;
use super::far_history::FarHistory;
use super::operator::SparseStiffness;
use crate::dense::{Col, ColExt};
use crate::solver::{Evolver, Leg, SegmentFailure, SegmentReport, TraceSink};

/// Length (steps) of the first far-field block of a segment (at most `far_every`).
pub const FIRST_BLOCK: usize = 2;

/// A node's own law: diagonal stiffness `k` (`A_jj = C_jj = k`, Eq. 34) and friction `f ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeLaw {
    /// Diagonal stiffness `k > 0`.
    pub k: f64,
    /// Friction coefficient `f ≥ 0`.
    pub friction: f64,
}

/// The environment of a node over a step: `q̃, p̃` (the node's forces without its own
/// diagonal term) at the step start and end, taken linear in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeEnv {
    /// `q̃` at the start and the end of the step.
    pub q: [f64; 2],
    /// `p̃` at the start and the end of the step.
    pub p: [f64; 2],
}

/// What [`node_step`] did over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeStep {
    /// Slip at the step end.
    pub v: f64,
    /// Opening at the step end.
    pub w: f64,
    /// Frictional dissipation `∫ f P |dv|` of the step (Eq. 12).
    pub dissipation: f64,
    /// Slip total variation `∫ |dv|` of the step.
    pub slip_variation: f64,
    /// True if the node is open (`p̃ < 0`) somewhere in the step.
    pub opened: bool,
}

/// The exact evolution of one node over a step with a linear environment (module doc).
///
/// Node forces `Q = q̃(t) + k v`, `P = p̃(t) + k w`, `t ∈ [0, 1]`, with
/// `q̃(t) = qa + t (qb − qa)`, `p̃(t) = pa + t (pb − pa)` (`env`), slip `va` at `t = 0`,
/// laws (15)–(20). A start state slightly outside the friction cone (round-off, solver
/// tolerance) is projected onto it first without dissipation (that projection counts in
/// the slip variation). A friction coefficient so large that `f P` overflows means
/// "always stick".
pub fn node_step(law: NodeLaw, va: f64, env: NodeEnv) -> NodeStep {
    let (k, f) = (law.k, law.friction);
    let ([qa, qb], [pa, pb]) = (env.q, env.p);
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
    let mut tv = 0.0;
    let mut opened = false;
    for piece in 0..np {
        let (t1, t2) = (cuts[piece], cuts[piece + 1]);
        if t2 <= t1 {
            continue; // empty piece (p̃ changes sign exactly at an end)
        }
        if p_at(0.5 * (t1 + t2)) < 0.0 {
            // Open: Q = 0.
            opened = true;
            let v2 = -q_at(t2) / k;
            tv += (v2 - v).abs();
            v = v2;
            continue;
        }
        if f == 0.0 {
            let v2 = -q_at(t2) / k;
            tv += (v2 - v).abs();
            v = v2;
            continue;
        }
        let p1 = p_at(t1).max(0.0);
        let q1 = q_at(t1) + k * v;
        // φ+ = Q + fP ≥ 0 (forward slip when 0), φ− = fP − Q ≥ 0 (backward slip).
        if !(f * pa.abs().max(pb.abs())).is_finite() {
            continue; // f P overflows: the node sticks through the piece
        }
        let cone = f * p1;
        let (mut fp1, mut fm1) = (q1 + cone, cone - q1);
        if fp1 < 0.0 {
            let v1 = (-cone - q_at(t1)) / k;
            tv += (v1 - v).abs();
            v = v1;
            fp1 = 0.0;
            fm1 = 2.0 * cone;
        } else if fm1 < 0.0 {
            let v1 = (cone - q_at(t1)) / k;
            tv += (v1 - v).abs();
            v = v1;
            fm1 = 0.0;
            fp1 = 2.0 * cone;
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
        tv += (v2 - v).abs();
        v = v2;
    }
    NodeStep {
        v,
        w: (-pb / k).max(0.0),
        dissipation: diss,
        slip_variation: tv,
        opened,
    }
}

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
struct Evolution<'a> {
    op: &'a SparseStiffness,
    friction: &'a [f64],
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
    /// The far field's change over each block of recent segments (first estimates).
    history: FarHistory,
}

/// A saved state for repeating a block.
struct Snapshot {
    x: Vec<f64>,
    near: Vec<f64>,
    env: Vec<f64>,
}

impl<'a> Evolution<'a> {
    fn new(op: &'a SparseStiffness, friction: &'a [f64], opts: LargeOptions, x: Vec<f64>) -> Self {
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
            history: FarHistory::default(),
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

    /// Solve one implicit step at external forces `f` plus far field `far` (both 2N),
    /// adding the step's dissipation, per-node dissipation, slip variation and openings
    /// to `rep`. The Gauss–Seidel iteration starts from `guess` (length 2N) if given,
    /// else from the state at the step start.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        f: &[f64],
        far: &[f64],
        fscale: f64,
        rep: &mut SegmentReport,
        g: f64,
        guess: Option<&[f32]>,
    ) -> Result<(), SegmentFailure> {
        let n = self.n;
        let k = self.k;
        let v_start: Vec<f64> = self.x[..n].to_vec();
        if let Some(guess) = guess {
            for (x, &g) in self.x.iter_mut().zip(guess) {
                *x = f64::from(g);
            }
            self.near.fill(0.0);
            self.op.add_near(&self.x, &mut self.near);
        }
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
                let law = NodeLaw {
                    k,
                    friction: self.friction[j],
                };
                let env = NodeEnv {
                    q: [self.env[j], qb],
                    p: [self.env[n + j], pb],
                };
                let NodeStep {
                    v: v_new, w: w_new, ..
                } = node_step(law, v_start[j], env);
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
        for j in 0..n {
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
        }
        rep.note_opening(&self.x);
        rep.events += 1;
        Ok(())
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
    ) -> Result<(), SegmentFailure> {
        let g_of = |t: f64| ga + (gb - ga) * t;
        let n2 = 2 * self.n;
        let far_abs_tol = self.opts.far_tol * fscale;
        let m = self.opts.far_every;
        // Re-synchronise the incrementally updated near forces once per segment.
        let mut near = vec![0.0; n2];
        self.op.add_near(&self.x, &mut near);
        self.near = near;
        self.set_env(fa);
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
                    self.step(&f, &far, fscale, &mut block, g_of(t), guess)?;
                    record.set_state(index, &self.x);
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
                    rep.absorb(&block);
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
}

/// The large-N method as an [`Evolver`]: `steps` implicit steps per cycle segment, half
/// as many on the initial ramp and the first leg ([`LargeOptions::steps`]). Tolerances
/// are relative to the program's force scale `fscale`, given at construction. Records no
/// trace rows. The state is kept between segments; a state changed by the caller is
/// re-synchronised (one FMM evaluation).
pub struct LargeEvolver<'a> {
    op: &'a SparseStiffness,
    friction: &'a [f64],
    opts: LargeOptions,
    fscale: f64,
    leg: Leg,
    evo: Option<Evolution<'a>>,
}

impl<'a> LargeEvolver<'a> {
    /// An evolver over `op` with per-node `friction` (length N) and force scale
    /// `fscale > 0` ([`crate::solver::cycle::LoadProgram::force_scale`]).
    pub fn new(op: &'a SparseStiffness, friction: &'a [f64], opts: LargeOptions, fscale: f64) -> Self {
        LargeEvolver {
            op,
            friction,
            opts,
            fscale: fscale.max(f64::MIN_POSITIVE),
            leg: Leg::Cycle,
            evo: None,
        }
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

impl Evolver for LargeEvolver<'_> {
    fn begin_leg(&mut self, leg: Leg) {
        self.leg = leg;
    }

    /// Advance over the segment in [`LargeEvolver`]'s step count. `events` counts the
    /// implicit steps taken, those of far-field blocks solved again included; a segment
    /// with `fa = fb` takes no step. Fails with [`SegmentFailure::LcpFailed`] when a
    /// step's Gauss–Seidel iteration does not converge in `max_sweeps` sweeps.
    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        _trace: &mut dyn TraceSink,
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
        );
        x.as_mut_slice().copy_from_slice(&evo.x);
        result.map(|_| rep)
    }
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
            let law = NodeLaw { k, friction: f };
            let step = |va: f64, q: [f64; 2], p: [f64; 2]| {
                let s = node_step(law, va, NodeEnv { q, p });
                (s.v, s.w, s.dissipation, s.slip_variation)
            };
            let (v1, w1, d1, tv1) = step(va, [qa, qb], [pa, pb]);
            let (qm, pm) = (0.5 * (qa + qb), 0.5 * (pa + pb));
            let (vh, _, dh, tvh) = step(va, [qa, qm], [pa, pm]);
            let (v2, w2, d2, tv2) = step(vh, [qm, qb], [pm, pb]);
            assert!(
                (tv1 - (tvh + tv2)).abs() < 1e-12,
                "case {case}: slip variation not additive"
            );
            assert!(tv1 >= (v1 - va).abs() - 1e-15);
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
