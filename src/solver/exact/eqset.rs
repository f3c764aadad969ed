//! The equality set of the exact solver and its explicit inverse.
//!
//! On a piece of constant node states the rates solve one linear system: for each slip
//! node `(Q̇_j + s_j f_j Ṗ_j)/φ_j = 0` (unknown `v̇_j`; `φ_j = max(1, f_j)` keeps the row
//! at force scale for any `f_j`), for each open node `Q̇_j = Ṗ_j = 0` (unknowns `v̇_j, ẇ_j`);
//! stuck nodes have `ẋ = 0`. With `Ṙ = ΔF + Ks ẋ` this is `G u = −(row · ΔF)` with
//! `G[r][c] = row_r · Ks[:, col_c]` (m×m, m = |U| ≤ 2N).
//!
//! [`EqSet`] keeps `G⁻¹` explicitly: nodes joining the set are appended by a bordering
//! (Schur-complement) update and nodes leaving it are removed by the inverse downdate, each
//! O(m² k) for k equalities changed, instead of an O(m³) refactorisation per event. A full
//! rebuild (LU, O(m³)) happens every `max(refresh_every, m)` updates (so the rebuilds cost
//! at most about as much as the updates between them, for any m), when the set is emptied, and
//! whenever the caller sees a residual of the equalities above its tolerance.
//!
//! `G⁻¹` is kept as `S + Σ_t L_t C_tᵀ` (`lowrank`): a stored matrix `S` in one
//! column-major buffer whose column stride exceeds m, so that both updates work in place
//! without copying, plus the rank-1 terms of the updates since `S` was last written. A
//! bordering by k equalities ([`EqSet::add_prepared`], with `G⁻¹b` and `cG⁻¹` from the rate
//! problem's pass) and a downdate by k ([`EqSet::remove_node`]) each add k terms in O(mk)
//! without touching `S` (a downdate swaps the dropped slots to the end and reads their k
//! rows and columns). An event of the solver then costs one read of `S`
//! ([`EqSet::solve_and_left`]: the rate problem's solves `G⁻¹b` and left products `cG⁻¹`,
//! which the following bordering reuses) plus O(K m) per vector for the K terms; the terms
//! are written into `S` by one blocked matrix product when there are more than
//! `lowrank::max_terms(m)` of them (about every 10 events at m ≥ 1024), instead of a
//! read-write pass over `S` at every event. [`EqSet::add_then_solve`] forms `G⁻¹b` and `cG⁻¹`
//! in a read of its own when they are not known. The rates of the set are carried through
//! both updates by O(mk) corrections instead of solves. The kernels keep a fixed summation
//! order (`simd`; faer's product runs on one thread), so a run's bits depend only on its
//! input and on the kernels faer picks for the CPU (as the rebuilds' LU already did).

use super::lowrank::{LowRank, max_terms};
use super::simd::{axpy, dot, pass4};
use crate::dense::{Col, LuWork, Mat};

/// A row combination `c1 e_{i1} + c2 e_{i2}` of the force vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) i1: usize,
    pub(super) c1: f64,
    pub(super) i2: usize,
    pub(super) c2: f64,
}

impl Row {
    pub(super) fn single(i: usize) -> Self {
        Row {
            i1: i,
            c1: 1.0,
            i2: i,
            c2: 0.0,
        }
    }
    /// The slip-boundary function `(s Q_j + f P_j)/φ` of node `j` (of `n`), `φ = max(1, f)`:
    /// coefficients at most 1 in size for any `f`, so a huge `f` neither overflows `f P`
    /// nor dwarfs `Q` (for `f ≤ 1` it is `s Q + f P` exactly).
    pub(super) fn friction(j: usize, n: usize, s: f64, f: f64) -> Self {
        let phi = f.max(1.0);
        Row {
            i1: j,
            c1: s / phi,
            i2: n + j,
            c2: f / phi,
        }
    }

    /// The slip equality `(Q_j + s f P_j)/φ` of node `j` slipping in direction `s`
    /// (`φ = max(1, f)` as in [`Row::friction`]).
    pub(super) fn slip(j: usize, n: usize, s: f64, f: f64) -> Self {
        let phi = f.max(1.0);
        Row {
            i1: j,
            c1: 1.0 / phi,
            i2: n + j,
            c2: s * (f / phi),
        }
    }

    pub(super) fn dot(&self, v: &Col<f64>) -> f64 {
        self.c1 * v[self.i1] + self.c2 * v[self.i2]
    }
    pub(super) fn dot_col(&self, ks: &Mat<f64>, col: usize) -> f64 {
        self.c1 * ks[(self.i1, col)] + self.c2 * ks[(self.i2, col)]
    }
}

/// True if `ks` is square and bitwise symmetric (`ks[(i, j)]` and `ks[(j, i)]` have the same
/// bits), so that a row of it can be read as the contiguous column of the same index.
pub(super) fn bitwise_symmetric(ks: &Mat<f64>) -> bool {
    let n = ks.nrows();
    n == ks.ncols()
        && (0..n).all(|j| {
            let col = ks.col_as_slice(j);
            (0..j).all(|i| col[i].to_bits() == ks[(j, i)].to_bits())
        })
}

/// Append `row · Ks[:, p.col]` for every pair `p` to `out`, each as [`Row::dot_col`] computes
/// it (same products, same sum). For a bitwise symmetric `Ks` (`sym`) the entries
/// `Ks[i, col]` are read as `Ks[col, i]` from the two contiguous columns `i1`, `i2` instead
/// of along the rows `i1`, `i2` (one cache line per entry).
pub(super) fn row_times_cols(ks: &Mat<f64>, sym: bool, row: &Row, pairs: &[Pair], out: &mut Vec<f64>) {
    if sym {
        let (a, b) = (ks.col_as_slice(row.i1), ks.col_as_slice(row.i2));
        out.extend(pairs.iter().map(|p| row.c1 * a[p.col] + row.c2 * b[p.col]));
    } else {
        out.extend(pairs.iter().map(|p| row.dot_col(ks, p.col)));
    }
}

/// One equality of the equality set: unknown dof `col`, equation `row · Ṙ = 0`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub(super) node: usize,
    pub(super) col: usize,
    pub(super) row: Row,
}

/// The equality set with an explicit inverse of `G[r][c] = row_r · Ks[:, col_c]`.
#[derive(Debug)]
pub(super) struct EqSet {
    pub(super) pairs: Vec<Pair>,
    /// `Ks` is bitwise symmetric ([`bitwise_symmetric`]): rows are read as columns.
    sym: bool,
    /// The stored part `S` of the inverse.
    inv: Inverse,
    /// The updates not yet written into `S`: `G⁻¹ = S + Σ_t L_t C_tᵀ`.
    terms: LowRank,
    pub(super) updates: usize,
    /// Scratch of the bordering updates (grown, never shrunk).
    work: Work,
}

/// `S` (m×m) stored column-major in one buffer with column stride `ld ≥ m`, so that
/// bordering (m → m + k) and downdating (m → m − k) keep every column in place; the
/// buffer is reallocated (×1.5) only when m outgrows `ld`.
#[derive(Debug, Clone, Default)]
struct Inverse {
    data: Vec<f64>,
    ld: usize,
    m: usize,
}

impl Inverse {
    fn col(&self, j: usize) -> &[f64] {
        &self.data[j * self.ld..j * self.ld + self.m]
    }

    /// Set the size to `m`, keeping the leading block; new entries are zero.
    fn resize(&mut self, m: usize) {
        if m > self.ld {
            let ld = m.max(self.ld + self.ld / 2).max(8);
            let mut data = vec![0.0; ld * ld];
            for j in 0..self.m {
                data[j * ld..j * ld + self.m].copy_from_slice(self.col(j));
            }
            self.data = data;
            self.ld = ld;
        } else {
            let (old, ld) = (self.m, self.ld);
            for j in 0..m {
                let lo = if j < old { old.min(m) } else { 0 };
                self.data[j * ld + lo..j * ld + m].fill(0.0);
            }
        }
        self.m = m;
    }

    /// Copy a square matrix in.
    fn set(&mut self, a: &Mat<f64>) {
        self.m = 0;
        self.resize(a.nrows());
        for j in 0..a.ncols() {
            let ld = self.ld;
            self.data[j * ld..j * ld + a.nrows()].copy_from_slice(a.col_as_slice(j));
        }
    }

    /// Swap rows `a, b` and columns `a, b` (a symmetric permutation).
    fn swap_rows_and_columns(&mut self, a: usize, b: usize) {
        let (ld, m) = (self.ld, self.m);
        for j in 0..m {
            self.data.swap(j * ld + a, j * ld + b);
        }
        for i in 0..m {
            self.data.swap(a * ld + i, b * ld + i);
        }
    }
}

/// Scratch vectors of [`EqSet::add`] and [`EqSet::remove_node`], column-major.
#[derive(Debug, Default)]
struct Work {
    g: Vec<f64>,
    s: Vec<f64>,
    lu: LuWork,
    b: Vec<f64>,
    c: Vec<f64>,
    inv_b: Vec<f64>,
    c_inv: Vec<f64>,
    left: Vec<f64>,
    qcols: Vec<f64>,
    rrows: Vec<f64>,
    qt: Vec<f64>,
}

/// Resize a scratch vector to `len` zeros.
fn zeroed(v: &mut Vec<f64>, len: usize) -> &mut [f64] {
    v.clear();
    v.resize(len, 0.0);
    v
}

/// A solve requested from [`EqSet::add_then_solve`]: `rhs(row) = row · v` and the output
/// `−G⁻¹ (row_r · v)_r`.
pub(super) type Solve<'s> = (&'s dyn Fn(&Row) -> f64, &'s mut Vec<f64>);

/// Writes column `t` of `G⁻¹b` and row `t` of `cG⁻¹` for [`EqSet::add_prepared`].
pub(super) type Prepare<'p> = &'p dyn Fn(usize, &mut [f64], &mut [f64]);

/// The equality system is numerically singular.
pub(super) struct Singular;

impl EqSet {
    /// An empty set for the stiffness `ks` (checked once for bitwise symmetry).
    pub(super) fn new(ks: &Mat<f64>) -> Self {
        EqSet {
            pairs: Vec::new(),
            sym: bitwise_symmetric(ks),
            inv: Inverse::default(),
            terms: LowRank::default(),
            updates: 0,
            work: Work::default(),
        }
    }

    /// Forget every pair, keeping the buffers.
    pub(super) fn clear(&mut self) {
        self.pairs.clear();
        self.inv.m = 0;
        self.updates = 0;
        self.terms.clear();
    }

    /// Write the pending terms into the stored inverse ([`LowRank::write_into`]).
    fn flush(&mut self) {
        if self.terms.k > 0 {
            self.terms.write_into(&mut self.inv.data, self.inv.m);
        }
    }

    /// Make room for `k` more terms on a set growing to `m` equalities: the pending terms
    /// are written out first when there would be more than [`max_terms`] or when the
    /// stored inverse must be reallocated (the terms share its stride).
    fn reserve(&mut self, k: usize, m: usize) {
        if self.terms.k > 0 && (self.terms.k + k > max_terms(m) || m > self.inv.ld) {
            self.flush();
        }
    }

    /// After an update: an update larger than [`max_terms`] on its own is written out at
    /// once (the read-write pass it would have cost anyway).
    fn settle(&mut self) {
        if self.terms.k > max_terms(self.pairs.len()) {
            self.flush();
        }
    }

    /// `Ks` is bitwise symmetric.
    pub(super) fn symmetric(&self) -> bool {
        self.sym
    }

    /// A scheduled rebuild is due: `max(refresh_every, m)` updates since the last one. A
    /// rebuild costs O(m³) and an update O(m²), so counting in units of m keeps the
    /// rebuilds' share of the work bounded as the set grows.
    fn refresh_due(&self, refresh_every: usize) -> bool {
        self.updates >= refresh_every.max(self.pairs.len())
    }

    fn g(ks: &Mat<f64>, r: &Pair, c: &Pair) -> f64 {
        r.row.dot_col(ks, c.col)
    }

    pub(super) fn rebuild(&mut self, ks: &Mat<f64>) -> Result<(), Singular> {
        self.terms.clear();
        let m = self.pairs.len();
        let g = zeroed(&mut self.work.g, m * m);
        for (c, pc) in self.pairs.iter().enumerate() {
            for (r, pr) in self.pairs.iter().enumerate() {
                g[c * m + r] = Self::g(ks, pr, pc);
            }
        }
        let inv = invert(&mut self.work.lu, m, |i, j| g[j * m + i])?;
        self.inv.set(inv);
        self.terms.set_ld(self.inv.ld);
        self.updates = 0;
        Ok(())
    }

    /// Bordering update: append `new` pairs. With `G' = [[G, b], [c, d]]` and the Schur
    /// complement `S = d − c G⁻¹ b`:
    /// `G'⁻¹ = [[G⁻¹ + G⁻¹b S⁻¹ cG⁻¹, −G⁻¹b S⁻¹], [−S⁻¹ cG⁻¹, S⁻¹]]`, added as k terms.
    pub(super) fn add(&mut self, ks: &Mat<f64>, new: &[Pair], refresh_every: usize) -> Result<(), Singular> {
        self.add_then_solve(ks, new, refresh_every, None)
    }

    /// [`EqSet::add`], then `out = −G'⁻¹ (row_r · v)_r` for the new set when `solve` is
    /// `Some((rhs, out))` (`rhs(row) = row · v`), by a read of the new inverse.
    pub(super) fn add_then_solve(
        &mut self,
        ks: &Mat<f64>,
        new: &[Pair],
        refresh_every: usize,
        solve: Option<Solve<'_>>,
    ) -> Result<(), Singular> {
        let done = |eq: &mut EqSet, solve: Option<Solve<'_>>| {
            if let Some((rhs, out)) = solve {
                let mut b = std::mem::take(&mut eq.work.b);
                out.clear();
                out.resize(eq.pairs.len(), 0.0);
                eq.solve_neg_into(rhs, &mut b, out);
                eq.work.b = b;
            }
        };
        if new.is_empty() {
            done(self, solve);
            return Ok(());
        }
        let m = self.pairs.len();
        let k = new.len();
        if m == 0 || self.refresh_due(refresh_every) {
            self.pairs.extend_from_slice(new);
            self.rebuild(ks)?;
            done(self, solve);
            return Ok(());
        }
        let w = &mut self.work;
        // b (m×k) and c (k×m, stored row by row: c[t·m + j]).
        let b = zeroed(&mut w.b, m * k);
        for t in 0..k {
            for (r, p) in self.pairs.iter().enumerate() {
                b[t * m + r] = Self::g(ks, p, &new[t]);
            }
        }
        w.c.clear();
        for p in new {
            row_times_cols(ks, self.sym, &p.row, &self.pairs, &mut w.c);
        }
        let c = &w.c[..];
        // G⁻¹b (m×k) and c G⁻¹ (row t at c_inv[t·m..]) in one read of the inverse.
        let inv_b = zeroed(&mut w.inv_b, m * k);
        let c_inv = zeroed(&mut w.c_inv, k * m);
        solve_and_left(&self.inv, &self.terms, b, inv_b, c, c_inv);
        self.border(ks, new, None)?;
        done(self, solve);
        Ok(())
    }

    /// [`EqSet::add_then_solve`] with `G⁻¹b` and `cG⁻¹` of the new pairs already known
    /// (from the rate problem's pass over the same inverse, [`EqSet::solve_and_left`]):
    /// `prepared(t, inv_b_t, c_inv_t)` writes column `t` of `G⁻¹b` and row `t` of `cG⁻¹`,
    /// each length m. The update then reads nothing of the inverse, and the solve is
    /// corrected from `u0 = −G⁻¹ (row_r · v)_r` of the old set (O(mk), see
    /// [`EqSet::border`]).
    pub(super) fn add_prepared(
        &mut self,
        ks: &Mat<f64>,
        new: &[Pair],
        refresh_every: usize,
        prepared: Prepare<'_>,
        solve: Option<(Solve<'_>, &[f64])>,
    ) -> Result<(), Singular> {
        let (m, k) = (self.pairs.len(), new.len());
        if k == 0 || m == 0 || self.refresh_due(refresh_every) {
            return self.add_then_solve(ks, new, refresh_every, solve.map(|s| s.0));
        }
        let w = &mut self.work;
        w.c.clear();
        for p in new {
            row_times_cols(ks, self.sym, &p.row, &self.pairs, &mut w.c);
        }
        let inv_b = zeroed(&mut w.inv_b, m * k);
        let c_inv = zeroed(&mut w.c_inv, k * m);
        for t in 0..k {
            prepared(t, &mut inv_b[t * m..(t + 1) * m], &mut c_inv[t * m..(t + 1) * m]);
        }
        self.border(ks, new, solve)
    }

    /// The bordering update from `c`, `G⁻¹b` and `cG⁻¹` in the work buffers: the Schur
    /// complement, then k terms `L_t = [G⁻¹b S⁻¹; −S⁻¹]_t`, `C_t = [cG⁻¹, −I]_t` (O(mk)),
    /// and, given `u0 = −G⁻¹ r₁` of the old set, the rates of the new one corrected in
    /// O(mk): `y = S⁻¹ (r₂ − c u0)`, `out = [u0 − G⁻¹b y; y]`.
    fn border(
        &mut self,
        ks: &Mat<f64>,
        new: &[Pair],
        solve: Option<(Solve<'_>, &[f64])>,
    ) -> Result<(), Singular> {
        let (m, k) = (self.pairs.len(), new.len());
        let w = &mut self.work;
        let (c, inv_b, c_inv) = (&w.c[..k * m], &w.inv_b[..m * k], &w.c_inv[..k * m]);
        // S = d − c G⁻¹ b (k×k), each (c G⁻¹ b)_{ij} summed in the order of the equality set.
        let sm = zeroed(&mut w.s, k * k);
        for j in 0..k {
            for i in 0..k {
                let mut cib = 0.0;
                for r in 0..m {
                    cib += c[i * m + r] * inv_b[j * m + r];
                }
                sm[j * k + i] = Self::g(ks, &new[i], &new[j]) - cib;
            }
        }
        let s_inv = invert(&mut w.lu, k, |i, j| sm[j * k + i])?;
        // left = G⁻¹b S⁻¹ (m×k).
        let left = zeroed(&mut w.left, m * k);
        for j in 0..k {
            for t in 0..k {
                let st = s_inv[(t, j)];
                axpy(&mut left[j * m..(j + 1) * m], st, &inv_b[t * m..(t + 1) * m]);
            }
        }
        if let Some(((rhs, out), u0)) = solve {
            correct_solve(new, c, inv_b, s_inv, rhs, out, u0);
        }
        // [`EqSet::reserve`], written out on the fields (`w` borrows the work buffers).
        let grow = m + k > self.inv.ld;
        if self.terms.k > 0 && (self.terms.k + k > max_terms(m + k) || grow) {
            self.terms.write_into(&mut self.inv.data, self.inv.m);
        }
        self.inv.resize(m + k);
        self.terms.set_ld(self.inv.ld);
        for t in 0..k {
            let (l, ct) = self.terms.push();
            l[..m].copy_from_slice(&left[t * m..(t + 1) * m]);
            for r in 0..k {
                l[m + r] = -s_inv[(r, t)];
            }
            ct[..m].copy_from_slice(&c_inv[t * m..(t + 1) * m]);
            ct[m + t] = -1.0;
        }
        self.pairs.extend_from_slice(new);
        self.updates += 1;
        self.settle();
        Ok(())
    }

    /// Schur-complement downdate: drop every pair of `node`. The dropped slots are swapped
    /// to the end (rows and columns of the inverse and its terms together), then the inverse
    /// of the kept block is `P − Q T⁻¹ R` with the blocks of the old inverse, added as k
    /// terms `L_t = −(Q T⁻¹)_t`, `C_t = R_t` (O(mk) plus the k strided rows `R` of `S`).
    ///
    /// If `u` holds a solution `G⁻¹ r` of the old set, it becomes that of the kept set for
    /// the kept right-hand side, `u_keep − Q T⁻¹ u_drop` (O(mk)), and the result is `true`;
    /// `false` when the set was rebuilt instead (then `u` is stale).
    pub(super) fn remove_node(
        &mut self,
        ks: &Mat<f64>,
        node: usize,
        refresh_every: usize,
        u: Option<&mut Vec<f64>>,
    ) -> Result<bool, Singular> {
        let k = self.pairs.iter().filter(|p| p.node == node).count();
        if k == 0 {
            return Ok(true);
        }
        let m = self.pairs.len();
        if m == k || self.refresh_due(refresh_every) {
            self.pairs.retain(|p| p.node != node);
            return self.rebuild(ks).map(|()| false);
        }
        self.reserve(k, m);
        let mut u = u.filter(|u| u.len() == m);
        // Move the dropped slots to positions m-k..m.
        let mut end = m;
        let mut s = 0;
        while s < end {
            if self.pairs[s].node == node {
                end -= 1;
                if s != end {
                    self.pairs.swap(s, end);
                    self.inv.swap_rows_and_columns(s, end);
                    self.terms.swap(s, end);
                    if let Some(u) = u.as_deref_mut() {
                        u.swap(s, end);
                    }
                }
            } else {
                s += 1;
            }
        }
        let keep = m - k;
        let ld = self.inv.ld;
        // The dropped columns (Q over T) and rows (R) of the current inverse S + L C.
        let qcols = zeroed(&mut self.work.qcols, k * m);
        let rrows = zeroed(&mut self.work.rrows, k * keep);
        for t in 0..k {
            let d = keep + t;
            let q = &mut qcols[t * m..(t + 1) * m];
            q.copy_from_slice(&self.inv.data[d * ld..d * ld + m]);
            self.terms.add_column(d, q);
            let r = &mut rrows[t * keep..(t + 1) * keep];
            for (j, o) in r.iter_mut().enumerate() {
                *o = self.inv.data[j * ld + d];
            }
            self.terms.add_row(d, r);
        }
        let t_inv = invert(&mut self.work.lu, k, |i, j| qcols[j * m + keep + i])?;
        // Q T⁻¹ (keep×k).
        let qt = zeroed(&mut self.work.qt, keep * k);
        for j in 0..k {
            for t in 0..k {
                let tt = t_inv[(t, j)];
                axpy(&mut qt[j * keep..(j + 1) * keep], tt, &qcols[t * m..t * m + keep]);
            }
        }
        let tracked = match u {
            Some(u) => {
                for t in 0..k {
                    let (kept, dropped) = u.split_at_mut(keep);
                    axpy(kept, -dropped[t], &qt[t * keep..(t + 1) * keep]);
                }
                u.truncate(keep);
                true
            }
            None => false,
        };
        self.terms.truncate(keep, m);
        for t in 0..k {
            let (l, c) = self.terms.push();
            for (o, v) in l[..keep].iter_mut().zip(&qt[t * keep..(t + 1) * keep]) {
                *o = -v;
            }
            c[..keep].copy_from_slice(&rrows[t * keep..(t + 1) * keep]);
        }
        self.inv.m = keep;
        self.pairs.truncate(keep);
        self.updates += 1;
        self.settle();
        Ok(tracked)
    }

    /// `out_t = G⁻¹ b_t` for the right-hand sides `b_t` stored one after the other in `bs`
    /// (each of length m, results likewise in `outs`) and `left_out_t = l_t G⁻¹` for the
    /// rows `l_t` stored likewise in `lefts`, in one read of the inverse.
    pub(super) fn solve_and_left(
        &mut self,
        bs: &[f64],
        outs: &mut [f64],
        lefts: &[f64],
        left_outs: &mut [f64],
    ) {
        solve_and_left(&self.inv, &self.terms, bs, outs, lefts, left_outs);
    }

    /// `out = −G⁻¹ (row_r · v)_r`, with `b` as scratch.
    pub(super) fn solve_neg_into(&mut self, rhs: impl Fn(&Row) -> f64, b: &mut Vec<f64>, out: &mut [f64]) {
        b.clear();
        b.extend(self.pairs.iter().map(|p| -rhs(&p.row)));
        mat_vec(&self.inv, b, out);
        self.terms.add_solve(self.inv.m, b, out);
    }
}

/// `out_t = G⁻¹ b_t` for several right-hand sides (`bs` and `outs` hold them one after the
/// other, each of length m) and `left_out_t[j] = l_t · G⁻¹[:, j]` for several rows (`lefts`,
/// `left_outs` likewise), with `G⁻¹ = S + L C` (`a` = S, `terms` = L C): one read of the
/// columns of `S`, four at a time for all the vectors ([`pass4`]: each `out_t` gets the
/// axpys of [`mat_vec`] in the same order, each left product four lane sums per column; the
/// remaining columns by `axpy` and [`dot`]), then the terms' O(K m) corrections of each
/// vector.
fn solve_and_left(
    a: &Inverse,
    terms: &LowRank,
    bs: &[f64],
    outs: &mut [f64],
    lefts: &[f64],
    left_outs: &mut [f64],
) {
    let m = a.m;
    outs.fill(0.0);
    left_outs.fill(0.0);
    if m == 0 {
        return;
    }
    let axpy = |out: &mut [f64], bj: f64, col: &[f64]| {
        if bj != 0.0 {
            axpy(out, bj, col);
        }
    };
    let mut j = 0;
    while j + 4 <= m {
        let cols = [a.col(j), a.col(j + 1), a.col(j + 2), a.col(j + 3)];
        pass4(cols, j, bs, outs, lefts, left_outs);
        j += 4;
    }
    for j in j..m {
        let col = a.col(j);
        for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
            axpy(out, b[j], col);
        }
        for (l, out) in lefts.chunks_exact(m).zip(left_outs.chunks_exact_mut(m)) {
            out[j] = dot(col, l);
        }
    }
    for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
        terms.add_solve(m, b, out);
    }
    for (l, out) in lefts.chunks_exact(m).zip(left_outs.chunks_exact_mut(m)) {
        terms.add_left(m, l, out);
    }
}

/// `out = S b` for the stored inverse `S`, as axpys over contiguous columns (skipping
/// `b_j = 0`).
fn mat_vec(a: &Inverse, b: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (j, &bj) in b.iter().enumerate() {
        if bj != 0.0 {
            axpy(out, bj, a.col(j));
        }
    }
}

/// `G⁻¹` for the k×k matrix `G_ij = g(i, j)` by LU with partial pivoting (faer, on the
/// reused workspace `lu`); singular when a pivot is NaN or `|u_ii| ≤ 1e-13 max|G|`, or the
/// inverse is not finite.
fn invert(lu: &mut LuWork, k: usize, g: impl Fn(usize, usize) -> f64) -> Result<&Mat<f64>, Singular> {
    // max |g_ij| in the order of [`mat_amax`]: column maxima, then their maximum.
    let scale = (0..k)
        .map(|j| (0..k).fold(0.0, |m: f64, i| if g(i, j).abs() > m { g(i, j).abs() } else { m }))
        .fold(0.0, f64::max);
    let inv = lu.inverse_checked(k, g, 1e-13 * scale).ok_or(Singular)?;
    if crate::dense::mat_iter(inv).any(|v| !v.is_finite()) {
        return Err(Singular);
    }
    Ok(inv)
}

/// The rates of the bordered set corrected from `u0 = −G⁻¹ r₁` of the old one, O(mk):
/// `y = S⁻¹ (r₂ − c u0)` with `r₂ = −(row · v)` of the new pairs, `out = [u0 − G⁻¹b y; y]`.
fn correct_solve(
    new: &[Pair],
    c: &[f64],
    inv_b: &[f64],
    s_inv: &Mat<f64>,
    rhs: &dyn Fn(&Row) -> f64,
    out: &mut Vec<f64>,
    u0: &[f64],
) {
    let k = new.len();
    let m = inv_b.len() / k.max(1);
    let r2c: Vec<f64> = (0..k)
        .map(|t| {
            let cu = dot(&c[t * m..(t + 1) * m], u0);
            -rhs(&new[t].row) - cu
        })
        .collect();
    out.clear();
    out.extend_from_slice(&u0[..m]);
    out.resize(m + k, 0.0);
    for t in 0..k {
        out[m + t] = (0..k).map(|r| s_inv[(t, r)] * r2c[r]).sum();
    }
    for t in 0..k {
        let yt = out[m + t];
        axpy(&mut out[..m], -yt, &inv_b[t * m..(t + 1) * m]);
    }
}

#[cfg(test)]
#[path = "eqset_tests.rs"]
mod tests;
