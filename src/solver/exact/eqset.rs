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
//! `G⁻¹` is stored in one column-major buffer whose column stride exceeds m, so both
//! updates work in place without copying. An event of the solver costs one read-write pass
//! over it: the bordering of the nodes joining the set ([`EqSet::add_prepared`], with
//! `G⁻¹b` and `cG⁻¹` from the rate problem's pass) and the downdate of the nodes leaving it
//! ([`EqSet::remove_node`]) are both deferred (`deferred`) and applied column by column
//! inside the next rate problem's pass ([`EqSet::solve_and_left`]), which also forms the
//! products `G⁻¹b` and `cG⁻¹` that the following bordering needs. A downdate with a
//! bordering pending permutes the bordering's factors with the set and applies it only to
//! the columns it drops. [`EqSet::add_then_solve`] borders at once, in a pass of its own,
//! when `G⁻¹b` and `cG⁻¹` are not known. The rates of the set are carried through both
//! updates by O(mk) corrections instead of solves. Every kernel keeps a fixed summation
//! order (`simd`), and a deferred update is the same axpys in the same order as the
//! immediate one, so when an update is applied does not change a bit.

use super::deferred::{Border, update_column};
use super::simd::{axpy, axpy_terms, dot, dot4};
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
    inv: Inverse,
    pub(super) updates: usize,
    /// Scratch of the bordering updates (grown, never shrunk).
    work: Work,
    /// Size k of a downdate whose column updates are deferred to the next pass over the
    /// inverse (0: none): columns `0..m` still need `col[..m] −= Σ_t col[m + t] · qt_t`, with
    /// `qt = Q T⁻¹` in `work.qt` and the rows `m..m + k` of each column holding `R`.
    pending: usize,
    /// A bordering update whose column updates are deferred to the next pass over the
    /// inverse (see [`Border`]); applied to a column before a pending downdate.
    border: Border,
}

/// `G⁻¹` (m×m) stored column-major in one buffer with column stride `ld ≥ m`, so that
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
    rhs: Vec<f64>,
    g: Vec<f64>,
    s: Vec<f64>,
    lu: LuWork,
    b: Vec<f64>,
    c: Vec<f64>,
    inv_b: Vec<f64>,
    c_inv: Vec<f64>,
    left: Vec<f64>,
    bottom: Vec<f64>,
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
            border: Border::default(),
            inv: Inverse::default(),
            updates: 0,
            work: Work::default(),
            pending: 0,
        }
    }

    /// Forget every pair, keeping the buffers.
    pub(super) fn clear(&mut self) {
        self.pairs.clear();
        self.inv.m = 0;
        self.updates = 0;
        self.pending = 0;
        self.border.k = 0;
    }

    /// Apply a deferred bordering and downdate (see [`EqSet::remove_node`], [`Border`]).
    fn flush(&mut self) {
        let k = std::mem::take(&mut self.pending);
        let border = (self.border.k > 0).then_some(&self.border);
        if k == 0 && border.is_none() {
            return;
        }
        let (keep, ld) = (self.inv.m, self.inv.ld);
        for j in 0..keep {
            let col = &mut self.inv.data[j * ld..j * ld + keep + k];
            update_column(col, j, keep, border, (k > 0).then_some(&self.work.qt[..]));
        }
        self.border.k = 0;
    }

    /// A scheduled rebuild is due: `max(refresh_every, m)` updates since the last one. A
    /// rebuild costs O(m³) and an update O(m²), so counting in units of m keeps the
    /// rebuilds' share of the work bounded as the set grows.
    /// `Ks` is bitwise symmetric.
    pub(super) fn symmetric(&self) -> bool {
        self.sym
    }

    fn refresh_due(&self, refresh_every: usize) -> bool {
        self.updates >= refresh_every.max(self.pairs.len())
    }

    fn g(ks: &Mat<f64>, r: &Pair, c: &Pair) -> f64 {
        r.row.dot_col(ks, c.col)
    }

    pub(super) fn rebuild(&mut self, ks: &Mat<f64>) -> Result<(), Singular> {
        self.pending = 0;
        self.border.k = 0;
        let m = self.pairs.len();
        let g = zeroed(&mut self.work.g, m * m);
        for (c, pc) in self.pairs.iter().enumerate() {
            for (r, pr) in self.pairs.iter().enumerate() {
                g[c * m + r] = Self::g(ks, pr, pc);
            }
        }
        let inv = invert(&mut self.work.lu, m, |i, j| g[j * m + i])?;
        self.inv.set(inv);
        self.updates = 0;
        Ok(())
    }

    /// Bordering update: append `new` pairs. With `G' = [[G, b], [c, d]]` and the Schur
    /// complement `S = d − c G⁻¹ b`:
    /// `G'⁻¹ = [[G⁻¹ + G⁻¹b S⁻¹ cG⁻¹, −G⁻¹b S⁻¹], [−S⁻¹ cG⁻¹, S⁻¹]]`, O(m² k) in place.
    pub(super) fn add(&mut self, ks: &Mat<f64>, new: &[Pair], refresh_every: usize) -> Result<(), Singular> {
        self.add_then_solve(ks, new, refresh_every, None)
    }

    /// [`EqSet::add`], then `out = −G'⁻¹ (row_r · v)_r` for the new set when `solve` is
    /// `Some((rhs, out))` (`rhs(row) = row · v`). After a bordering update the solve is done
    /// in the update's own pass over the inverse: each column is added into `out` as soon
    /// as it is final, in column order and skipping zero coefficients, i.e. exactly the
    /// axpys of [`EqSet::solve_neg_into`].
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
        self.flush();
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
        // G⁻¹b (m×k) and c G⁻¹ (row t at c_inv[t·m..]) in one pass over the columns of G⁻¹.
        let inv_b = zeroed(&mut w.inv_b, m * k);
        let c_inv = zeroed(&mut w.c_inv, k * m);
        solve_and_left(&mut self.inv, None, None, b, inv_b, c, c_inv);
        self.border(ks, new, solve, None)
    }

    /// [`EqSet::add_then_solve`] with `G⁻¹b` and `cG⁻¹` of the new pairs already known
    /// (from the rate problem's pass over the same inverse, [`EqSet::solve_and_left`]):
    /// `prepared(t, inv_b_t, c_inv_t)` writes column `t` of `G⁻¹b` and row `t` of `cG⁻¹`,
    /// each length m. The update then reads `G⁻¹` once (read-write) instead of twice, and
    /// the solve is not accumulated in it but corrected from `u0 = −G⁻¹ (row_r · v)_r` of the
    /// old set (O(mk), see [`EqSet::border`]).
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
        self.flush();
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
        match solve {
            Some((solve, u0)) => self.border(ks, new, Some(solve), Some(u0)),
            None => self.border(ks, new, None, None),
        }
    }

    /// The bordering update from `c`, `G⁻¹b` and `cG⁻¹` in the work buffers: the Schur
    /// complement, then one read-write pass over `G⁻¹` (rank-k update, border, and the
    /// optional solve: accumulated in that pass, or, given `u0 = −G⁻¹ r₁` of the old set,
    /// corrected in O(mk): `y = S⁻¹ (r₂ − c u0)`, `out = [u0 − G⁻¹b y; y]`).
    fn border(
        &mut self,
        ks: &Mat<f64>,
        new: &[Pair],
        solve: Option<Solve<'_>>,
        u0: Option<&[f64]>,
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
        // left = G⁻¹b S⁻¹ (m×k), bottom = S⁻¹ cG⁻¹ (k×m, row t at bottom[t·m..]).
        let left = zeroed(&mut w.left, m * k);
        for j in 0..k {
            for t in 0..k {
                let st = s_inv[(t, j)];
                axpy(&mut left[j * m..(j + 1) * m], st, &inv_b[t * m..(t + 1) * m]);
            }
        }
        let solve = match (solve, u0) {
            (Some((rhs, out)), Some(u0)) => {
                // Nothing to accumulate in a pass: the update is deferred to the next pass
                // ([`Border`]), and the rates are corrected from `u0`.
                let size = m + k;
                let b = &mut self.border;
                b.k = k;
                b.size = size;
                b.l.clear();
                b.l.resize(size * k, 0.0);
                b.c.clear();
                b.c.resize(size * k, 0.0);
                for t in 0..k {
                    b.l[t * size..t * size + m].copy_from_slice(&left[t * m..(t + 1) * m]);
                    for r in 0..k {
                        b.l[t * size + m + r] = -s_inv[(r, t)];
                    }
                    for j in 0..m {
                        b.c[j * k + t] = c_inv[t * m + j];
                    }
                    b.c[(m + t) * k + t] = -1.0;
                }
                correct_solve(new, c, inv_b, s_inv, rhs, out, u0);
                self.inv.resize(m + k);
                self.pairs.extend_from_slice(new);
                self.updates += 1;
                return Ok(());
            }
            (solve, _) => solve,
        };
        let bottom = zeroed(&mut w.bottom, k * m);
        for j in 0..m {
            for t in 0..k {
                let ct = c_inv[t * m + j];
                for r in 0..k {
                    bottom[r * m + j] += s_inv[(r, t)] * ct;
                }
            }
        }
        // The solve for the new set (pairs, then new), if wanted: corrected from `u0` here,
        // or accumulated in the pass below.
        let (rhs_b, mut out) = match solve {
            Some((rhs, out)) => {
                w.rhs.clear();
                w.rhs.extend(self.pairs.iter().chain(new).map(|p| -rhs(&p.row)));
                out.clear();
                out.resize(m + k, 0.0);
                (Some(&w.rhs), Some(out))
            }
            None => (None, None),
        };
        let mut accumulate = |j: usize, col: &[f64]| {
            if let (Some(b), Some(out)) = (rhs_b, out.as_deref_mut()) {
                let bj = b[j];
                if bj != 0.0 {
                    axpy(out, bj, col);
                }
            }
        };
        // G⁻¹ += Σ_t left_t (cG⁻¹)_t, then grow in place and write the border.
        self.inv.resize(m + k);
        let ld = self.inv.ld;
        let data = &mut self.inv.data;
        for j in 0..m {
            let col = &mut data[j * ld..j * ld + m + k];
            let terms = (0..k).map(|t| (c_inv[t * m + j], &left[t * m..(t + 1) * m]));
            axpy_terms(&mut col[..m], terms);
            for t in 0..k {
                col[m + t] = -bottom[t * m + j];
            }
            accumulate(j, col);
        }
        for t in 0..k {
            let col = &mut data[(m + t) * ld..(m + t) * ld + m + k];
            for (o, v) in col[..m].iter_mut().zip(&left[t * m..(t + 1) * m]) {
                *o = -v;
            }
            col[m..].copy_from_slice(s_inv.col_as_slice(t));
            accumulate(m + t, col);
        }
        self.pairs.extend_from_slice(new);
        self.updates += 1;
        Ok(())
    }

    /// Schur-complement downdate: drop every pair of `node`. The dropped slots are swapped
    /// to the end (rows and columns of the inverse together), then the inverse of the kept
    /// block is `P − Q T⁻¹ R` with the blocks of the old inverse, O(m² k) in place.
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
        if self.pending > 0 {
            self.flush();
        }
        let m = self.pairs.len();
        if m == k || self.refresh_due(refresh_every) {
            self.pairs.retain(|p| p.node != node);
            return self.rebuild(ks).map(|()| false);
        }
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
                    if self.border.k > 0 {
                        self.border.swap(s, end);
                    }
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
        if self.border.k > 0 {
            // The dropped columns are read now (T and Q): apply the deferred bordering to
            // them; the kept columns get it in the next pass, before the downdate.
            let kb = self.border.k;
            for j in keep..m {
                self.border.apply(j, &mut self.inv.data[j * ld..j * ld + m]);
                self.border.c[j * kb..(j + 1) * kb].fill(0.0);
            }
        }
        let data = &self.inv.data;
        let t_inv = invert(&mut self.work.lu, k, |i, j| data[(keep + j) * ld + keep + i])?;
        // Q T⁻¹ (keep×k), Q = the old inverse's rows 0..keep of columns keep..m.
        let qt = zeroed(&mut self.work.qt, keep * k);
        for j in 0..k {
            for t in 0..k {
                let tt = t_inv[(t, j)];
                let q = &self.inv.data[(keep + t) * ld..(keep + t) * ld + keep];
                axpy(&mut qt[j * keep..(j + 1) * keep], tt, q);
            }
        }
        // P −= (Q T⁻¹) R column by column (R = rows keep..m of columns 0..keep, which the
        // update of rows 0..keep does not touch), deferred to the next pass over the
        // inverse, which applies it to each column just before reading it.
        self.pending = k;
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
        self.inv.m = keep;
        self.pairs.truncate(keep);
        self.updates += 1;
        Ok(tracked)
    }

    /// `out_t = G⁻¹ b_t` for the right-hand sides `b_t` stored one after the other in `bs`
    /// (each of length m, results likewise in `outs`) and `left_out_t = l_t G⁻¹` for the
    /// rows `l_t` stored likewise in `lefts`, in one pass over `G⁻¹`.
    pub(super) fn solve_and_left(
        &mut self,
        bs: &[f64],
        outs: &mut [f64],
        lefts: &[f64],
        left_outs: &mut [f64],
    ) {
        let k = std::mem::take(&mut self.pending);
        let pending = (k > 0).then_some((k, &self.work.qt[..]));
        let border = (self.border.k > 0).then_some(&self.border);
        solve_and_left(&mut self.inv, pending, border, bs, outs, lefts, left_outs);
        self.border.k = 0;
    }

    /// `out = −G⁻¹ (row_r · v)_r`, with `b` as scratch.
    pub(super) fn solve_neg_into(&mut self, rhs: impl Fn(&Row) -> f64, b: &mut Vec<f64>, out: &mut [f64]) {
        self.flush();
        b.clear();
        b.extend(self.pairs.iter().map(|p| -rhs(&p.row)));
        mat_vec(&self.inv, b, out);
    }
}

/// `out_t = A b_t` for several right-hand sides (`bs` and `outs` hold them one after the
/// other, each of length m) and `left_out_t[j] = l_t · A[:, j]` for several rows (`lefts`,
/// `left_outs` likewise), in one pass over the columns of `A`. Each `out_t` receives
/// exactly the axpys of [`mat_vec`], in the same order; the left products are taken four
/// columns at a time ([`dot4`]; the remaining columns by [`dot`]).
///
/// `pending = Some((k, qt))`: a deferred downdate ([`EqSet::remove_node`]) is applied to
/// each column just before the column is read; `border`, a deferred bordering, before that.
fn solve_and_left(
    a: &mut Inverse,
    pending: Option<(usize, &[f64])>,
    border: Option<&Border>,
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
    let ld = a.ld;
    // Apply the deferred downdate to columns lo..hi, just before they are read.
    let k = pending.map_or(0, |p| p.0);
    let downdate = |a: &mut Inverse, lo: usize, hi: usize| {
        for j in lo..hi {
            let col = &mut a.data[j * ld..j * ld + m + k];
            update_column(col, j, m, border, pending.map(|p| p.1));
        }
    };
    let axpy = |out: &mut [f64], bj: f64, col: &[f64]| {
        if bj != 0.0 {
            axpy(out, bj, col);
        }
    };
    let mut j = 0;
    while j + 4 <= m {
        downdate(a, j, j + 4);
        let cols = [a.col(j), a.col(j + 1), a.col(j + 2), a.col(j + 3)];
        for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
            axpy_terms(out, (0..4).map(|d| (b[j + d], cols[d])).filter(|t| t.0 != 0.0));
        }
        for (l, out) in lefts.chunks_exact(m).zip(left_outs.chunks_exact_mut(m)) {
            out[j..j + 4].copy_from_slice(&dot4(cols, l));
        }
        j += 4;
    }
    for j in j..m {
        downdate(a, j, j + 1);
        let col = a.col(j);
        for (b, out) in bs.chunks_exact(m).zip(outs.chunks_exact_mut(m)) {
            axpy(out, b[j], col);
        }
        for (l, out) in lefts.chunks_exact(m).zip(left_outs.chunks_exact_mut(m)) {
            out[j] = dot(col, l);
        }
    }
}

/// `out = A b` for the inverse `A`, as axpys over contiguous columns (skipping `b_j = 0`).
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
