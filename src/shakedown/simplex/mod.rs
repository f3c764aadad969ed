//! The dual simplex on `max goal·τ s.t. W x ≤ h` (x free, equality rows allowed) with
//! Devex pricing and a long-step ratio test, and the final vertex certificate.

use super::*;

pub(crate) mod factor;
use factor::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LpStatus {
    Optimal,
    Infeasible,
    Unbounded,
    IterationLimit,
    Singular,
    NotDualFeasible,
    Failed,
}

/// What to optimise: `goal = +1` maximises τ, `−1` minimises it; `free` rows are
/// equalities.
pub(crate) struct LpSpec {
    pub(crate) goal: f64,
    pub(crate) free: Vec<usize>,
}

impl LpSpec {
    /// λ2: maximise τ = λ, no equalities.
    pub(crate) fn lambda2() -> LpSpec {
        LpSpec {
            goal: 1.0,
            free: vec![],
        }
    }
}

pub(crate) struct Lp<'a> {
    pub(crate) data: &'a LpData,
    pub(crate) spec: &'a LpSpec,
    pub(crate) boxed: bool,
}

impl Lp<'_> {
    pub(crate) fn rows(&self) -> usize {
        self.data.m + if self.boxed { 2 * self.data.nc } else { 0 }
    }
    pub(crate) fn is_free(&self, r: usize) -> bool {
        self.spec.free.contains(&r)
    }
    /// The other friction row of the same node, if `r` is a node row.
    pub(crate) fn opposite(&self, r: usize) -> Option<usize> {
        let n = self.data.nc - 1;
        if r < n {
            Some(r + n)
        } else if r < 2 * n {
            Some(r - n)
        } else {
            None
        }
    }
    pub(crate) fn is_box(&self, r: usize) -> bool {
        r >= self.data.m
    }
    pub(crate) fn rhs(&self, r: usize) -> f64 {
        if r < self.data.m { self.data.h[r] } else { BOX }
    }
    pub(crate) fn row(&self, r: usize, out: &mut [f64]) {
        let nc = self.data.nc;
        if r < self.data.m {
            out.copy_from_slice(&self.data.w[r * nc..(r + 1) * nc]);
        } else {
            out.iter_mut().for_each(|x| *x = 0.0);
            let k = r - self.data.m;
            out[k / 2] = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        }
    }
    /// `out = W d` for all rows.
    pub(crate) fn products(&self, d: &[f64], out: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (dense, boxes) = out.split_at_mut(m);
        dense.par_chunks_mut(256).enumerate().for_each(|(c, chunk)| {
            for (k, o) in chunk.iter_mut().enumerate() {
                let r = c * 256 + k;
                *o = dot(&self.data.w[r * nc..(r + 1) * nc], d);
            }
        });
        for (k, o) in boxes.iter_mut().enumerate() {
            *o = if k.is_multiple_of(2) { d[k / 2] } else { -d[k / 2] };
        }
    }

    /// `out_a = W a`, `out_b = W b` in one pass over `W`.
    pub(crate) fn products2(&self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (da, ba) = out_a.split_at_mut(m);
        let (db, bb) = out_b.split_at_mut(m);
        da.par_chunks_mut(256)
            .zip(db.par_chunks_mut(256))
            .enumerate()
            .for_each(|(c, (ca, cb))| {
                for (k, (oa, ob)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
                    let r = c * 256 + k;
                    let row = &self.data.w[r * nc..(r + 1) * nc];
                    *oa = dot(row, a);
                    *ob = dot(row, b);
                }
            });
        for (k, (oa, ob)) in ba.iter_mut().zip(bb.iter_mut()).enumerate() {
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            *oa = sign * a[k / 2];
            *ob = sign * b[k / 2];
        }
    }

    /// `s = h − W x` for all rows.
    pub(crate) fn slacks(&self, x: &[f64], s: &mut [f64]) {
        let nc = self.data.nc;
        let m = self.data.m;
        let (dense, boxes) = s.split_at_mut(m);
        dense.par_chunks_mut(256).enumerate().for_each(|(c, chunk)| {
            for (k, sr) in chunk.iter_mut().enumerate() {
                let r = c * 256 + k;
                let row = &self.data.w[r * nc..(r + 1) * nc];
                *sr = self.data.h[r] - dot(row, x);
            }
        });
        for (k, sr) in boxes.iter_mut().enumerate() {
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            *sr = BOX - sign * x[k / 2];
        }
    }
}

pub(crate) struct LpRun {
    pub(crate) status: LpStatus,
    pub(crate) x: Vec<f64>,
    /// The final basis and its multipliers `y_B` (empty unless `finish` was reached).
    pub(crate) basis: Vec<usize>,
    pub(crate) y: Vec<f64>,
    pub(crate) pivots: usize,
    pub(crate) flips: usize,
    pub(crate) primal_residual: f64,
    pub(crate) dual_residual: f64,
}

impl LpRun {
    pub(crate) fn fail(status: LpStatus, pivots: usize) -> LpRun {
        LpRun {
            status,
            x: vec![],
            basis: vec![],
            y: vec![],
            pivots,
            flips: 0,
            primal_residual: f64::INFINITY,
            dual_residual: f64::INFINITY,
        }
    }
}

/// Primal simplex on the dual `min hᵀy, Wᵀy = g, y ≥ 0` (free rows: `y` unrestricted),
/// i.e. a dual simplex on `max gᵀx, W x ≤ h`: the basis keeps `y_B = B⁻ᵀ g ≥ 0`, a
/// violated row (negative reduced cost = slack) enters, the ratio test on `y` picks the
/// leaving row. Devex pricing (Forrest–Goldfarb reference weights); its pivot-row entries
/// `(W d)_j`, `d = B⁻¹ e_p`, are the same product that updates the slacks.
///
/// A start that is not dual feasible fails (`NotDualFeasible`) unless `repairs > 0`: then
/// up to `repairs` rounds move every one-tight node with a negative multiplier to its
/// opposite row before the first pivot (a node with both rows and a negative multiplier
/// still fails).
///
/// One algorithm, kept whole (about 190 lines): the iteration reads as pricing, ratio
/// test, dual and primal updates, Devex weights and refactorisation in order; its parts
/// with their own state are [`sign_repair`], [`price`] and [`long_step_ratio_test`].
pub(crate) fn dual_simplex(lp: &Lp, basis: Vec<usize>, max_pivots: usize, mut repairs: usize) -> LpRun {
    let n = lp.data.nc;
    let rows = lp.rows();
    let mut in_basis = vec![false; rows];
    for &r in &basis {
        in_basis[r] = true;
    }
    let Some(fac) = Factor::new(lp, &basis) else {
        return LpRun::fail(LpStatus::Singular, 0);
    };
    let mut st = BasisState {
        basis,
        in_basis,
        fac,
        cache: FlipCache::default(),
    };
    let mut g = vec![0.0; n];
    g[n - 1] = lp.spec.goal;
    let mut x = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut s = vec![0.0; rows];
    let mut wd = vec![0.0; rows];
    let mut wz = vec![0.0; rows];
    let mut weight = vec![1.0; rows];
    let mut rowbuf = vec![0.0; n];
    let mut pivots = 0;
    let mut flips = 0usize;
    let mut degenerate_run = 0usize;
    let mut fresh = true;
    // Basis changes since x, y, s were last derived from the factorisation directly.
    let mut since_fresh = 0usize;
    loop {
        if fresh {
            since_fresh = 0;
            for (i, &r) in st.basis.iter().enumerate() {
                x[i] = lp.rhs(r);
            }
            st.fac.solve(&mut x);
            y.copy_from_slice(&g);
            st.fac.solve_t(&mut y);
            lp.slacks(&x, &mut s);
            fresh = false;
        }
        let ymax = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let dtol = DUAL_TOL * ymax.max(f64::MIN_POSITIVE);
        if pivots == 0
            && st
                .basis
                .iter()
                .zip(&y)
                .any(|(&r, &yi)| !lp.is_free(r) && yi < -1e3 * dtol)
        {
            if repairs == 0 {
                return LpRun::fail(LpStatus::NotDualFeasible, 0);
            }
            repairs -= 1;
            let Some(k) = sign_repair(lp, &mut st, &y, dtol, &mut rowbuf) else {
                return LpRun::fail(LpStatus::NotDualFeasible, 0);
            };
            flips += k;
            if st.fac.etas.len() >= REFACTOR_EVERY {
                match Factor::new(lp, &st.basis) {
                    Some(f) => st.fac = f,
                    None => return LpRun::fail(LpStatus::Singular, 0),
                }
                st.cache.entries.clear();
            }
            fresh = true;
            continue;
        }
        // Pricing: a violated free row first, else max s_r²/w_r (Bland: first violated).
        let bland = degenerate_run > 50;
        let enter = price(lp, &st.in_basis, &s, &weight, bland);
        let Some(r) = enter else {
            if since_fresh > 0 {
                // Confirm optimality with x, y, s re-derived (no accumulated drift).
                fresh = true;
                continue;
            }
            let mut run = finish(lp, st.basis, pivots, st.fac);
            run.flips = flips;
            return run;
        };
        let o = if lp.is_free(r) && s[r] > 0.0 { -1.0 } else { 1.0 };
        lp.row(r, &mut rowbuf);
        let mut alpha: Vec<f64> = rowbuf.iter().map(|v| o * v).collect();
        st.fac.solve_t(&mut alpha);
        // Oriented violation of the entering row at the current vertex (< 0).
        let mut e = Entering {
            alpha,
            z: vec![0.0; n],
            viol: o * s[r],
            mult: 0.0,
            flipped: false,
        };
        let ctl = RatioControl {
            dtol,
            bland,
            may_refresh: since_fresh > 0,
        };
        let p = match long_step_ratio_test(lp, &mut st, &mut e, &mut y, &s, &mut weight, ctl) {
            (Ratio::Leave(p), k) => {
                flips += k;
                p
            }
            (Ratio::Refresh, _) => usize::MAX,
            (Ratio::Fail(status), _) => return LpRun::fail(status, pivots),
        };
        let Entering {
            mut alpha,
            mut z,
            viol,
            mult: entering_mult,
            flipped,
        } = e;
        if p == usize::MAX {
            fresh = true;
            continue;
        }
        let theta = y[p].max(0.0) / alpha[p];
        if theta <= 1e-14 * (1.0 + ymax) {
            degenerate_run += 1;
        } else {
            degenerate_run = 0;
        }
        // Multipliers: y_B ← y_B − θ α (for the oriented row), entering gets o Θ.
        for i in 0..n {
            y[i] -= theta * alpha[i];
        }
        y[p] = o * (entering_mult + theta);
        // The basis stores W_r itself: its coefficients are o·α.
        for a in alpha.iter_mut() {
            *a *= o;
        }
        let apq = alpha[p];
        // Primal step: τ d (d = B⁻¹ e_p) making row r tight, plus the flips' B⁻¹ z
        // (two independent solves, one pass over W for both products).
        let tau = o * viol / apq;
        let mut d = vec![0.0; n];
        d[p] = 1.0;
        if flipped {
            rayon::join(|| st.fac.solve(&mut d), || st.fac.solve(&mut z));
            lp.products2(&d, &z, &mut wd, &mut wz);
            for (xi, (di, zi)) in x.iter_mut().zip(d.iter().zip(&z)) {
                *xi += tau * di + zi;
            }
            for (si, (wi, zi)) in s.iter_mut().zip(wd.iter().zip(&wz)) {
                *si -= tau * wi + zi;
            }
        } else {
            st.fac.solve(&mut d);
            lp.products(&d, &mut wd);
            for (xi, di) in x.iter_mut().zip(&d) {
                *xi += tau * di;
            }
            for (si, wi) in s.iter_mut().zip(&wd) {
                *si -= tau * wi;
            }
        }
        // Devex reference weights (pivot-row entries W d).
        let wq = weight[r];
        for j in 0..rows {
            if !st.in_basis[j] {
                let ratio = wd[j] / apq;
                weight[j] = weight[j].max(ratio * ratio * wq);
            }
        }
        let leaving = st.basis[p];
        weight[leaving] = (wq / (apq * apq)).max(1.0);
        st.in_basis[leaving] = false;
        st.basis[p] = r;
        st.in_basis[r] = true;
        s[r] = 0.0;
        st.fac.etas.push((p, alpha));
        pivots += 1;
        since_fresh += 1;
        if pivots + flips >= max_pivots {
            return LpRun::fail(LpStatus::IterationLimit, pivots);
        }
        if st.fac.etas.len() >= REFACTOR_EVERY {
            match Factor::new(lp, &st.basis) {
                Some(f) => st.fac = f,
                None => return LpRun::fail(LpStatus::Singular, pivots),
            }
            st.cache.entries.clear();
            fresh = true;
        }
    }
}

/// Vertex and multipliers of the final basis with two steps of iterative refinement each
/// (a fresh factorisation if many updates have accumulated), then both feasibilities
/// re-checked on all rows: the certificate does not depend on the factorisation.
pub(crate) fn finish(lp: &Lp, basis: Vec<usize>, pivots: usize, fac: Factor) -> LpRun {
    let n = lp.data.nc;
    let fac = if fac.etas.len() > REFACTOR_EVERY / 2 {
        match Factor::new(lp, &basis) {
            Some(f) => f,
            None => return LpRun::fail(LpStatus::Singular, pivots),
        }
    } else {
        fac
    };
    let mut bmat = vec![0.0; n * n];
    for (i, &r) in basis.iter().enumerate() {
        lp.row(r, &mut bmat[i * n..(i + 1) * n]);
    }
    let hb: Vec<f64> = basis.iter().map(|&r| lp.rhs(r)).collect();
    let mut x = hb.clone();
    fac.solve(&mut x);
    for _ in 0..2 {
        let mut res: Vec<f64> = (0..n)
            .map(|i| hb[i] - dot(&bmat[i * n..(i + 1) * n], &x))
            .collect();
        fac.solve(&mut res);
        for (xi, d) in x.iter_mut().zip(&res) {
            *xi += d;
        }
    }
    let mut g = vec![0.0; n];
    g[n - 1] = lp.spec.goal;
    let mut y = g.clone();
    fac.solve_t(&mut y);
    for _ in 0..2 {
        // Bᵀ y = g: residual g − Bᵀ y.
        let mut res = g.clone();
        for i in 0..n {
            let yi = y[i];
            for (rj, b) in res.iter_mut().zip(&bmat[i * n..(i + 1) * n]) {
                *rj -= b * yi;
            }
        }
        fac.solve_t(&mut res);
        for (yi, d) in y.iter_mut().zip(&res) {
            *yi += d;
        }
    }
    let mut s = vec![0.0; lp.rows()];
    lp.slacks(&x, &mut s);
    let mut in_basis = vec![false; lp.rows()];
    for &r in &basis {
        in_basis[r] = true;
    }
    let primal = (0..lp.rows())
        .map(|r| {
            if in_basis[r] || lp.is_free(r) {
                s[r].abs()
            } else {
                (-s[r]).max(0.0)
            }
        })
        .fold(0.0_f64, f64::max);
    let ymax = y
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let dual = basis
        .iter()
        .zip(&y)
        .filter(|(r, _)| !lp.is_free(**r))
        .map(|(_, yi)| (-yi).max(0.0) / ymax)
        .fold(0.0_f64, f64::max);
    let boxed_bind = basis
        .iter()
        .zip(&y)
        .any(|(&r, &yi)| lp.is_box(r) && yi > 1e-8 * ymax);
    let status = if boxed_bind {
        LpStatus::Unbounded
    } else if primal <= CERT_TOL && dual <= CERT_TOL {
        LpStatus::Optimal
    } else {
        LpStatus::Failed
    };
    LpRun {
        status,
        x,
        basis,
        y,
        pivots,
        flips: 0,
        primal_residual: primal,
        dual_residual: dual,
    }
}

/// The basis of a dual-simplex run: its rows, membership, factorisation and the flip
/// cache of the long-step ratio test.
pub(crate) struct BasisState {
    pub(crate) basis: Vec<usize>,
    pub(crate) in_basis: Vec<bool>,
    pub(crate) fac: Factor,
    pub(crate) cache: FlipCache,
}

/// The entering row during the long-step ratio test: `alpha = B⁻ᵀ (o W_r)`, the flips'
/// primal displacement `z` (`Δx = B⁻¹ z`), the oriented violation of the row, the dual
/// step taken by the flips and whether any flip happened.
pub(crate) struct Entering {
    pub(crate) alpha: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) viol: f64,
    pub(crate) mult: f64,
    pub(crate) flipped: bool,
}

/// Tolerances and mode of one ratio test.
#[derive(Clone, Copy)]
pub(crate) struct RatioControl {
    /// Dual feasibility tolerance (relative to the largest multiplier).
    pub(crate) dtol: f64,
    /// Bland's rule (after a long degenerate run).
    pub(crate) bland: bool,
    /// Whether x, y, s may be re-derived instead of declaring a dual ray.
    pub(crate) may_refresh: bool,
}

/// Outcome of [`long_step_ratio_test`].
pub(crate) enum Ratio {
    /// The basis position that leaves.
    Leave(usize),
    /// No blocking row after updates: re-derive x, y, s and price again.
    Refresh,
    /// A dual ray (infeasible) or no admissible leaving row.
    Fail(LpStatus),
}

/// Sign repair of a start that is not dual feasible: every one-tight node with a
/// negative multiplier moves to its opposite face (its `u` has the other sign); `y` is
/// re-derived by the caller. Returns the flips, `None` if a node cannot be repaired.
fn sign_repair(lp: &Lp, st: &mut BasisState, y: &[f64], dtol: f64, rowbuf: &mut [f64]) -> Option<usize> {
    let n = lp.data.nc;
    let mut flips = 0;
    let neg: Vec<usize> = (0..n)
        .filter(|&i| !lp.is_free(st.basis[i]) && y[i] < -1e3 * dtol)
        .collect();
    for i in neg {
        let b = lp.opposite(st.basis[i]).filter(|&b| !st.in_basis[b])?;
        lp.row(b, rowbuf);
        let mut alpha_b = rowbuf.to_vec();
        st.fac.solve_t(&mut alpha_b);
        let amax = alpha_b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if alpha_b[i].abs() <= PIVOT_TOL * amax.max(1.0) {
            return None;
        }
        st.in_basis[st.basis[i]] = false;
        st.in_basis[b] = true;
        st.basis[i] = b;
        st.fac.etas.push((i, alpha_b));
        flips += 1;
    }
    Some(flips)
}

/// Pricing: a violated free row first, else the largest `s_r² / w_r` (Devex weights);
/// with Bland's rule the first violated row.
fn price(lp: &Lp, in_basis: &[bool], s: &[f64], weight: &[f64], bland: bool) -> Option<usize> {
    let mut enter = lp
        .spec
        .free
        .iter()
        .copied()
        .find(|&r| !in_basis[r] && s[r].abs() > PRIMAL_TOL);
    if enter.is_none() {
        let mut best = 0.0;
        for r in 0..lp.rows() {
            if in_basis[r] || lp.is_free(r) || -s[r] <= PRIMAL_TOL {
                continue;
            }
            if bland {
                enter = Some(r);
                break;
            }
            let score = s[r] * s[r] / weight[r];
            if score > best {
                best = score;
                enter = Some(r);
            }
        }
    }
    enter
}

/// The long-step ratio test of one iteration; returns the outcome and the flips made.
/// At the breakpoint of a one-tight node whose opposite row represents with
/// `α_b[p] < 0`, replacing the row by its opposite keeps the dual path feasible (the
/// node's `u` crosses zero) and raises the slope by `s_b α_p / |α_b[p]|`; the node is
/// flipped while the entering row stays violated (the analogue of bound flipping). `y`,
/// `e.alpha`, `e.z` and the basis follow each flip.
fn long_step_ratio_test(
    lp: &Lp,
    st: &mut BasisState,
    e: &mut Entering,
    y: &mut [f64],
    s: &[f64],
    weight: &mut [f64],
    ctl: RatioControl,
) -> (Ratio, usize) {
    let n = lp.data.nc;
    let (y, alpha, z) = (y, &mut e.alpha, &mut e.z);
    let mut flips = 0usize;
    loop {
        let amax = alpha.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let ptol = PIVOT_TOL * amax.max(1.0);
        let mut theta_max = f64::INFINITY;
        for i in 0..n {
            if !lp.is_free(st.basis[i]) && alpha[i] > ptol {
                theta_max = theta_max.min((y[i].max(0.0) + ctl.dtol) / alpha[i]);
            }
        }
        if !theta_max.is_finite() {
            if ctl.may_refresh && !e.flipped {
                return (Ratio::Refresh, flips); // re-derive x, y, s and price again
            }
            // Dual ray: o W_r − Σ α_i W_{B_i} = 0 with α ≤ 0 and o s_r < 0 (Farkas).
            return (Ratio::Fail(LpStatus::Infeasible), flips);
        }
        let mut p = usize::MAX;
        if ctl.bland {
            let tmin = (0..n)
                .filter(|&i| !lp.is_free(st.basis[i]) && alpha[i] > ptol)
                .map(|i| y[i].max(0.0) / alpha[i])
                .fold(f64::INFINITY, f64::min);
            let mut best_row = usize::MAX;
            for i in 0..n {
                if !lp.is_free(st.basis[i])
                    && alpha[i] > ptol
                    && y[i].max(0.0) / alpha[i] <= tmin + ctl.dtol / alpha[i]
                    && st.basis[i] < best_row
                {
                    best_row = st.basis[i];
                    p = i;
                }
            }
        } else {
            let mut best_a = 0.0;
            for i in 0..n {
                if !lp.is_free(st.basis[i])
                    && alpha[i] > ptol
                    && y[i].max(0.0) / alpha[i] <= theta_max
                    && alpha[i] > best_a
                {
                    best_a = alpha[i];
                    p = i;
                }
            }
        }
        if p == usize::MAX {
            return (Ratio::Fail(LpStatus::Failed), flips);
        }
        let a_row = st.basis[p];
        let Some(b_row) = lp.opposite(a_row).filter(|&b| !st.in_basis[b] && !lp.is_free(b)) else {
            return (Ratio::Leave(p), flips);
        };
        if ctl.bland || lp.is_free(a_row) {
            return (Ratio::Leave(p), flips);
        }
        // Further candidates: the next breakpoints' opposite rows.
        let mut next: Vec<(f64, usize)> = (0..n)
            .filter(|&i| i != p && !lp.is_free(st.basis[i]) && alpha[i] > ptol)
            .filter_map(|i| {
                let b = lp
                    .opposite(st.basis[i])
                    .filter(|&b| !st.in_basis[b] && !lp.is_free(b))?;
                Some((y[i].max(0.0) / alpha[i], b))
            })
            .collect();
        let k = next.len().min(LANES);
        if k > 0 && k < next.len() {
            next.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
        }
        next[..k].sort_by(|a, b| a.0.total_cmp(&b.0));
        let alpha_b = st.cache.get(lp, &st.fac, b_row, next[..k].iter().map(|c| c.1));
        // s_b at the current vertex x + B⁻¹ z: W_b B⁻¹ z = α_b · z.
        let sb = s[b_row] - dot(&alpha_b, z);
        if !(alpha_b[p] < -ptol && sb >= 0.0) {
            return (Ratio::Leave(p), flips);
        }
        let after = e.viol + sb * alpha[p] / (-alpha_b[p]);
        if after >= -PRIMAL_TOL {
            return (Ratio::Leave(p), flips);
        }
        // Flip: advance the dual to the breakpoint, replace row a by its opposite.
        let th = y[p].max(0.0) / alpha[p];
        for i in 0..n {
            y[i] -= th * alpha[i];
        }
        y[p] = 0.0;
        e.mult += th;
        // Primal: Δx += τ B⁻¹ e_p with τ = s_b/α_b[p]; then z ← E z for the new basis.
        z[p] += sb / alpha_b[p];
        let ez = dot(&alpha_b, z);
        z[p] = ez;
        let ap = alpha[p] / alpha_b[p];
        for i in 0..n {
            if i != p {
                alpha[i] -= alpha_b[i] * ap;
            }
        }
        alpha[p] = ap;
        st.in_basis[a_row] = false;
        st.in_basis[b_row] = true;
        st.basis[p] = b_row;
        weight[a_row] = 1.0;
        st.fac.etas.push((p, alpha_b));
        flips += 1;
        e.flipped = true;
        e.viol = after;
    }
}
