//! The node stiffness of the higher-order model as an O(N)-memory operator: near pairs
//! exactly with all their modes, low modes farther away, modes 1 and 2 by the fast multipole
//! method beyond.
//!
//! [`GalerkinSparse`] represents the dense symmetric node stiffness `Ks` of
//! [`super::GalerkinSystem`] (`T = Σ M_j` nodes, rows `[Q; P]`, columns `[v; w]` node jumps,
//! the node order of [`ModeLayout`], Galerkin projection, full coupling) as
//!
//! ```text
//! K̃ = D + N + S⁻ᵀ (M + F − N_F) S⁻¹
//! ```
//!
//! * `D + N` (node CSR, [`GalerkinSparse::near_row`]): every crack's own node block
//!   `S⁻¹ diag(k n) S⁻¹` (diagonal `D` in [`GalerkinSparse::diag`]) and the exact node blocks
//!   of the *near* pairs, those with `a_i a_j / r² ≥ near_coupling` (the strongly coupled
//!   pairs a Gauss–Seidel sweep should see at once). They are computed with the
//!   arithmetic of the dense assembly (the pair mode blocks of [`super::pair_block`], the node
//!   transform and symmetrisation of [`super::nodes::node_stiffness`]) and equal the dense
//!   entries bit for bit (tested).
//! * `M` (mode space, *middle* pairs): the symmetrised mode blocks of modes
//!   `1..=L_i` × `1..=L_j` only (all modes where needed: still exact, to round-off, not
//!   as node couplings), with `(L_i, L_j)` chosen per pair so that every dropped
//!   mode coefficient is below `eps k a_i a_j / r²` by the coupling estimate of
//!   [`zones`] (`|K_mn| ≤ E_mn k a_i a_j / r²`: source mode `n` has no multipole moment
//!   below order `n`, receiver mode `m` is orthogonal to tractions of degree below `m − 1`,
//!   so `E_mn` falls like `(a_i/2r)^{n−1} (a_j/2r)^{m−1}` times a binomial factor).
//! * `F` (modes 1 and 2 of every crack, all pairs): each crack is three points, its centre
//!   and `z ± h e` (`h = a/2`, along the crack), and Eq. (39), the first-order far field, acts
//!   between the points of different cracks, summed by the fast multipole method of
//!   [`crate::large_n::fmm`]. Mode 1 lives at the centre (the Galerkin mode-1 force has the
//!   leading term of the first-order average traction, so Eq. (39) carries over with its
//!   normalisation); mode 2 is the difference of the two shifted points with weights
//!   `±a/(4h)` (as a source: a mode-2 jump has the first moment of two mean jumps
//!   `±c_2 a/(4h)` there; as a receiver: the mode-2 force is `a² dτ/ds`). `N_F` is the same
//!   point sum on the near and middle pairs and between each crack's own points (stored),
//!   so that those are counted once, exactly. *Far* pairs are those whose truncation keeps
//!   at most modes 1–2 of each crack and for which this point form is within
//!   `(eps/2) k a_i a_j / r²` of the Galerkin coefficients of modes 1–2
//!   ([`zones::GALERKIN_FAR_FIELD_C`]).
//!
//! `S⁻¹` is the per-crack inverse sine transform of [`super::nodes`] (mode amplitudes from
//! node jumps; node forces from mode forces, `S⁻ᵀ = S⁻¹`).
//!
//! # Error bound (the accuracy parameter `eps`)
//! With `c_ij = k a_i a_j / r_ij²`, for every pair of distinct cracks and every mode
//! coefficient (receiver mode `m` of `j`, source mode `n` of `i`, each of the four
//! slip/opening blocks) of the mode-space operator `K̃_mode = S K̃ S`:
//!
//! ```text
//! |K̃_mode − K_mode| ≤ eps · c_ij,
//! ```
//!
//! and so, node by node, `|K̃_qp − Ks_qp| ≤ eps c_ij (Σ_m |S⁻¹_qm|) (Σ_n |S⁻¹_np|)`
//! (at most `eps c_ij π²/4`). Near pairs and each crack's own block are exact. The dropped
//! higher modes of middle and far pairs are below the bound by the coupling estimate (a
//! calibrated asymptote with a factor-2 margin, [`zones`], not a proof; the tests check it
//! entry by entry against dense matrices). The modes 1–2 coefficients of a far pair carry
//! the point form's truncation (`≤ (eps/2) c_ij`) and the FMM's error (`≤ (eps/2) c_ij` for
//! mode 1 from [`crate::large_n::fmm_order`], which rests on sampling, see
//! [`crate::large_n::operator`]; for mode 2 the difference of two such errors times
//! `a/(4h) = 1/2`, the same bound up to the shifted points' distances, `r ± a`). `K̃` is
//! exactly symmetric except for the FMM part.
//!
//! Measured, the entries are within 0.1 of the bound; for results the dropped higher-mode
//! couplings dominate: open-crack mean jumps within about `5e-4` (eps 0.1) and `1.4e-4`
//! (eps 0.01) of each crack's isolated response on a set with I = 0.4, against `6e-6` and
//! `5e-7` when every pair in reach is held exactly (tests/galerkin_sparse.rs).
//!
//! # Cost
//! Building: `O(N)` pair classifications (a grid search to the far radius), `O(Q M_i M_j)`
//! per near pair for the mode blocks and `O(M_i M_j (M_i + M_j))` for the node transform,
//! `O(Q L_i L_j)` per middle pair, and the FMM tree over `3N` points. Memory: `36` bytes per
//! near node coupling (both directions), `32 L_i L_j + 24` bytes per middle pair (stored
//! once, `L ≥ min(M, 2)`), `32 min(M_i, 2) min(M_j, 2) + 24` per near crack pair (its
//! far-field block), 128 per crack for its own far-field block, and `O(N p)` for the FMM.
//! The middle zone ends where the couplings of modes 3 × 1 and 2 × 2 (about `(a/r)²` of the
//! mode-1 one) fall below the bound, a radius growing like `eps^{−1/2}`: the pair count is
//! `O(N)` once the set is much wider than that radius (at `eps = 0.1` about 10 mean
//! semi-lengths, at `0.01` about 35). One application: the near CSR, the middle pairs, one
//! FMM evaluation over `3N` points, and `O(Σ_j M_j L_j)` sine-transform work for the low
//! modes.

mod blocks;
pub mod zones;

use super::ModeLayout;
use super::nodes::inverse_jump_matrix;
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::large_n::fmm::Fmm;
use crate::large_n::node_operator::{Diagonal, add_block_rows};
use crate::large_n::{SparseOptions, fmm_order};
use crate::material::Material;
use crate::spatial::Grid;
use rayon::prelude::*;
use zones::Zone;

type C64 = faer::c64;

/// Modes of every crack carried by the far field (module doc).
pub const FAR_MODES: usize = 2;

/// Default accuracy parameter (per-coefficient bound of the module doc).
pub const DEFAULT_EPS: f64 = 0.1;

/// Default `near_coupling`: pairs closer than `5 √(a_i a_j)` are held exactly.
pub const DEFAULT_NEAR_COUPLING: f64 = 0.04;

/// Settings of [`GalerkinSparse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GalerkinSparseOptions {
    /// Per-coefficient accuracy `eps` relative to `k a_i a_j / r²` (module doc). Default
    /// [`DEFAULT_EPS`]; valid `1e-6 ≤ eps ≤ 0.5`.
    pub eps: f64,
    /// Pairs with `a_i a_j / r² ≥ near_coupling` are near: exact, all modes, as node
    /// couplings in [`GalerkinSparse::near_row`] (performance and the consumer's iteration
    /// only; the error bound does not depend on it). Default [`DEFAULT_NEAR_COUPLING`];
    /// valid `0 < near_coupling ≤ 1`.
    pub near_coupling: f64,
    /// Target number of cracks per FMM leaf (performance only). Default 32; valid 1 ..= 1024.
    pub leaf_target: usize,
}

impl Default for GalerkinSparseOptions {
    fn default() -> Self {
        GalerkinSparseOptions {
            eps: DEFAULT_EPS,
            near_coupling: DEFAULT_NEAR_COUPLING,
            leaf_target: 32,
        }
    }
}

impl GalerkinSparseOptions {
    /// Settings with this `eps` and the other defaults.
    pub fn with_eps(eps: f64) -> Self {
        GalerkinSparseOptions {
            eps,
            ..Default::default()
        }
    }

    /// Check the ranges stated on each field; errors name the field (`eps` and
    /// `leaf_target` as for the first-order operator, [`SparseOptions::validate`]).
    pub fn validate(&self) -> Result<(), InputError> {
        SparseOptions {
            eps: self.eps,
            leaf_target: self.leaf_target,
        }
        .validate()?;
        if !(self.near_coupling.is_finite() && self.near_coupling > 0.0 && self.near_coupling <= 1.0) {
            return Err(InputError::invalid(
                "near_coupling",
                format!("must satisfy 0 < near_coupling ≤ 1, got {}", self.near_coupling),
            ));
        }
        Ok(())
    }
}

/// One near or middle crack pair in mode space: receiver `j` (the row it is stored in is
/// `j`), source `i`, the modes kept and where its blocks start in the value array
/// (`[A, B, D, C]` per entry, row-major `lj × li`, the far-field point sum of modes 1–2
/// already subtracted from its corner; a near pair stores only that `−` far-field block).
#[derive(Debug, Clone, Copy)]
struct ModePair {
    i: u32,
    j: u32,
    li: u32,
    lj: u32,
    at: usize,
}

/// The node stiffness of the higher-order model as a sparse + fast multipole operator
/// (module doc).
#[derive(Debug, Clone)]
pub struct GalerkinSparse {
    layout: ModeLayout,
    k: f64,
    eps: f64,
    diag: Vec<f64>,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    near: Vec<[f64; 4]>,
    near_pairs: usize,
    pairs: Vec<ModePair>,
    pair_vals: Vec<[f64; 4]>,
    middle_pairs: usize,
    /// Low modes carried by the far part per crack (1 + the largest middle `L`), and the
    /// offsets of each crack's low modes in the low-mode vectors.
    low: Vec<u32>,
    low_off: Vec<usize>,
    /// The far-field sum's block of each crack with itself (modes ≤ [`FAR_MODES`],
    /// row-major `FAR_MODES × FAR_MODES`), subtracted after the sum.
    self_fd: Vec<[[f64; 4]; FAR_MODES * FAR_MODES]>,
    /// `S⁻¹` per mode count (index = M).
    sinv: Vec<Option<Vec<f64>>>,
    a: Vec<f64>,
    e2: Vec<C64>,
    fmm: Fmm,
}

/// Row-major `[A, B, D, C]` entries of a block.
type Entries = Vec<[f64; 4]>;

/// The pairs found from one row crack `j` (partners `i < j`): near pairs with their node
/// blocks and far-field blocks, middle pairs with the modes kept and their mode blocks.
struct RowPairs {
    near: Vec<(usize, Entries, Entries)>,
    middle: Vec<(usize, usize, usize, Entries)>,
}

impl GalerkinSparse {
    /// Build the operator of `set` with `layout` (module doc). Errors: invalid options
    /// (`eps`, `near_coupling`, `leaf_target`), a layout for another number of cracks
    /// (`modes`), or two cracks too close to project to round-off (`cracks`, naming the
    /// pair, as [`super::mode_stiffness`]).
    pub fn new(
        set: &CrackSet,
        mat: &Material,
        layout: &ModeLayout,
        opts: &GalerkinSparseOptions,
    ) -> Result<Self, InputError> {
        opts.validate()?;
        let n = set.len();
        if layout.n_cracks() != n {
            return Err(InputError::invalid(
                "modes",
                format!("the layout has {} cracks, the set {n}", layout.n_cracks()),
            ));
        }
        let (eps, nc) = (opts.eps, opts.near_coupling);
        let p = fmm_order(eps)?;
        let k = mat.k();
        let cr = set.cracks();
        let mmax = layout.all_modes().iter().copied().max().unwrap_or(1);
        let mut sinv = vec![None; mmax + 1];
        for &m in layout.all_modes() {
            if sinv[m].is_none() {
                sinv[m] = Some(inverse_jump_matrix(m));
            }
        }
        let amax = cr.iter().map(|c| c.a).fold(0.0, f64::max);
        let pts: Vec<(f64, f64)> = cr.iter().map(|c| (c.x, c.y)).collect();
        let radius: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|j| zones::far_radius(cr[j].a, layout.modes(j), amax, mmax, eps, nc))
            .collect();
        let grid = Grid::new(
            &pts,
            radius.iter().copied().fold(0.0, f64::max).max(f64::MIN_POSITIVE),
        );
        let s_of = |m: usize| {
            sinv[m]
                .as_deref()
                .expect("S⁻¹ for every mode count of the layout")
        };
        let rows: Result<Vec<RowPairs>, (usize, usize)> = (0..n)
            .into_par_iter()
            .map(|j| {
                let cj = &cr[j];
                let mj = layout.modes(j);
                let mut out = RowPairs {
                    near: Vec::new(),
                    middle: Vec::new(),
                };
                let mut err = None;
                grid.for_each_near(cj.x, cj.y, radius[j], |i| {
                    if i >= j || err.is_some() {
                        return;
                    }
                    let ci = &cr[i];
                    let mi = layout.modes(i);
                    let r2 = (ci.x - cj.x).powi(2) + (ci.y - cj.y).powi(2);
                    let r = r2.sqrt();
                    // Cheap bounds first; the exact Bernstein parameters only where they
                    // could change the zone.
                    let (xb, yb) = (
                        zones::inv_rho_bound(r - cj.a, ci.a),
                        zones::inv_rho_bound(r - ci.a, cj.a),
                    );
                    let zone = match zones::classify(xb, yb, (ci.a, cj.a), r2, (mi, mj), eps, nc) {
                        // Beyond 4 (a_i + a_j) the bounds are within about 15 % of the exact
                        // values: they decide (conservatively) without the two searches.
                        z if z == Zone::Far || r > 4.0 * (ci.a + cj.a) => z,
                        _ => {
                            let (x, y) = (zones::inv_rho(ci, cj), zones::inv_rho(cj, ci));
                            zones::classify(x, y, (ci.a, cj.a), r2, (mi, mj), eps, nc)
                        }
                    };
                    let (fi, fj) = (mi.min(FAR_MODES), mj.min(FAR_MODES));
                    let fd = blocks::fd_block(ci, cj, (fi, fj), k, false);
                    let res = match zone {
                        Zone::Far => return,
                        Zone::Near => blocks::near_node_blocks(ci, cj, (mi, mj), k, (s_of(mi), s_of(mj)))
                            .map(|b| out.near.push((i, b, fd))),
                        Zone::Middle { li, lj } => {
                            let (li, lj) = (li.max(fi), lj.max(fj));
                            blocks::middle_mode_blocks(ci, cj, (li, lj), k, (&fd, fi, fj))
                                .map(|b| out.middle.push((i, li, lj, b)))
                        }
                    };
                    if res.is_err() {
                        err = Some((i, j));
                    }
                });
                match err {
                    Some(e) => Err(e),
                    None => Ok(out),
                }
            })
            .collect();
        let rows = rows.map_err(|(i, j)| {
            InputError::invalid(
                "cracks",
                format!(
                    "cracks {i} and {j} (0-based) are too close for the higher-order model: \
                     projecting one on the other to round-off would need more than {} \
                     quadrature points",
                    super::kernel::MAX_QUAD_POINTS
                ),
            )
        })?;
        let zs: Vec<C64> = cr
            .iter()
            .flat_map(|c| blocks::fd_points(c).map(|p| C64::new(p.x, p.y)))
            .collect();
        let self_fd = (0..n)
            .map(|j| {
                let f = layout.modes(j).min(FAR_MODES);
                let b = blocks::fd_block(&cr[j], &cr[j], (f, f), k, true);
                let mut out = [[0.0; 4]; FAR_MODES * FAR_MODES];
                for m in 0..f {
                    for nn in 0..f {
                        out[m * FAR_MODES + nn] = b[m * f + nn];
                    }
                }
                out
            })
            .collect();
        let mut op = GalerkinSparse {
            layout: layout.clone(),
            k,
            eps,
            diag: Vec::new(),
            row_ptr: Vec::new(),
            col: Vec::new(),
            near: Vec::new(),
            near_pairs: 0,
            pairs: Vec::new(),
            pair_vals: Vec::new(),
            middle_pairs: 0,
            low: vec![1; n],
            self_fd,
            low_off: Vec::new(),
            sinv,
            a: cr.iter().map(|c| c.a).collect(),
            e2: cr.iter().map(|c| C64::from_polar(1.0, 2.0 * c.phi)).collect(),
            fmm: Fmm::new(&zs, p, opts.leaf_target),
        };
        op.assemble(rows);
        Ok(op)
    }

    /// The node CSR (own blocks and near pairs, both directions) and the mode-space pair
    /// list from the per-row results.
    fn assemble(&mut self, rows: Vec<RowPairs>) {
        let layout = &self.layout;
        let n = layout.n_cracks();
        let t = layout.total();
        // Near partners of every crack, both directions: (partner, pair index, transposed).
        let mut partners: Vec<Vec<(usize, usize, usize, bool)>> = vec![Vec::new(); n];
        let mut near_store: Vec<Vec<[f64; 4]>> = Vec::new();
        for (j, row) in rows.iter().enumerate() {
            for (i, _, _) in &row.near {
                let id = near_store.len();
                partners[j].push((*i, id, 0, false));
                partners[*i].push((j, id, 0, true));
                near_store.push(Vec::new());
            }
        }
        let mut id = 0;
        for row in rows.iter() {
            for (_, b, _) in &row.near {
                near_store[id] = b.clone();
                id += 1;
            }
        }
        self.near_pairs = near_store.len();
        for p in partners.iter_mut() {
            p.sort_by_key(|e| e.0);
        }
        // Node rows.
        let mut diag = vec![0.0; t];
        let mut row_ptr = Vec::with_capacity(t + 1);
        row_ptr.push(0);
        let mut col = Vec::new();
        let mut near = Vec::new();
        for (j, partners_j) in partners.iter().enumerate() {
            let mj = layout.modes(j);
            let own = blocks::self_node_block(self.k, mj, self.sinv[mj].as_deref().expect("S⁻¹"));
            let base_j = layout.range(j).start;
            for q in 0..mj {
                diag[base_j + q] = own[q * mj + q];
                // Partners below j, then j's own other nodes, then partners above: columns
                // ascend.
                let push_partner = |&(i, id, _, transposed): &(usize, usize, usize, bool),
                                    col: &mut Vec<u32>,
                                    near: &mut Vec<[f64; 4]>| {
                    let mi = layout.modes(i);
                    let b = &near_store[id];
                    let base_i = layout.range(i).start;
                    for p in 0..mi {
                        let e = if transposed {
                            // Stored for row crack i (= the partner) × column j: entry (p, q).
                            let s = b[p * mj + q];
                            [s[0], s[2], s[1], s[3]]
                        } else {
                            b[q * mi + p]
                        };
                        col.push((base_i + p) as u32);
                        near.push(e);
                    }
                };
                for e in partners_j.iter().filter(|e| e.0 < j) {
                    push_partner(e, &mut col, &mut near);
                }
                for p in 0..mj {
                    if p != q {
                        let v = own[q * mj + p];
                        col.push((base_j + p) as u32);
                        near.push([v, 0.0, 0.0, v]);
                    }
                }
                for e in partners_j.iter().filter(|e| e.0 > j) {
                    push_partner(e, &mut col, &mut near);
                }
                row_ptr.push(col.len());
            }
        }
        drop(near_store);
        // Mode-space pairs: middle blocks and the negated far-field blocks of near pairs.
        let mut pairs = Vec::new();
        let mut vals = Vec::new();
        let mut low: Vec<u32> = (0..n).map(|j| layout.modes(j).min(FAR_MODES) as u32).collect();
        let mut middle = 0;
        for (j, row) in rows.into_iter().enumerate() {
            for (i, _, fd) in row.near {
                let (fi, fj) = (layout.modes(i).min(FAR_MODES), layout.modes(j).min(FAR_MODES));
                pairs.push(ModePair {
                    i: i as u32,
                    j: j as u32,
                    li: fi as u32,
                    lj: fj as u32,
                    at: vals.len(),
                });
                vals.extend(fd.iter().map(|e| e.map(|v| -v)));
            }
            for (i, li, lj, b) in row.middle {
                pairs.push(ModePair {
                    i: i as u32,
                    j: j as u32,
                    li: li as u32,
                    lj: lj as u32,
                    at: vals.len(),
                });
                vals.extend_from_slice(&b);
                low[i] = low[i].max(li as u32);
                low[j] = low[j].max(lj as u32);
                middle += 1;
            }
        }
        let mut low_off = Vec::with_capacity(n + 1);
        low_off.push(0);
        for &l in &low {
            low_off.push(low_off.last().copied().unwrap_or(0) + l as usize);
        }
        pairs.shrink_to_fit();
        vals.shrink_to_fit();
        col.shrink_to_fit();
        near.shrink_to_fit();
        self.diag = diag;
        self.row_ptr = row_ptr;
        self.col = col;
        self.near = near;
        self.pairs = pairs;
        self.pair_vals = vals;
        self.middle_pairs = middle;
        self.low = low;
        self.low_off = low_off;
    }

    /// Number of nodes `T = Σ M_j`.
    pub fn n(&self) -> usize {
        self.layout.total()
    }

    /// The diagonal `A_jj = C_jj` of node `j` (its crack's own block; `B_jj = D_jj = 0`).
    pub fn diag(&self, j: usize) -> f64 {
        self.diag[j]
    }

    /// The off-diagonal node couplings of row `j` held exactly: the other nodes of the same
    /// crack and the nodes of near cracks (module doc), column node indices ascending, each
    /// `[∂Q_j/∂v_i, ∂Q_j/∂w_i, ∂P_j/∂v_i, ∂P_j/∂w_i]`. Row `i` holds the transposed entries
    /// of the same couplings (`A_ij = A_ji`, `C_ij = C_ji`, `B_ij = D_ji`, `D_ij = B_ji`).
    pub fn near_row(&self, j: usize) -> (&[u32], &[[f64; 4]]) {
        let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
        (&self.col[s..e], &self.near[s..e])
    }

    /// `y += D x + N x`: the diagonal and the near couplings (`x = [v; w]` node jumps,
    /// `y = [Q; P]` node forces, length `2T`).
    pub fn add_near(&self, x: &[f64], y: &mut [f64]) {
        let t = self.n();
        assert!(
            x.len() == 2 * t && y.len() == 2 * t,
            "x and y of length 2T = {}",
            2 * t
        );
        let diag = Diagonal::PerNode(&self.diag);
        add_block_rows(&self.row_ptr, &self.col, &self.near, diag, x, y, 1024);
    }

    /// Everything but [`Self::add_near`]: `S⁻ᵀ (M + F − N_F) S⁻¹ x` (module doc), the part a
    /// Gauss–Seidel sweep over the near couplings holds frozen.
    pub fn far_lagged(&self, x: &[f64]) -> Vec<f64> {
        let t = self.n();
        assert_eq!(x.len(), 2 * t, "x of length 2T = {}", 2 * t);
        let layout = &self.layout;
        let n = layout.n_cracks();
        let nl = self.low_off[n];
        // Low-mode amplitudes c = S⁻¹ Δ, modes 1..=low_j of each crack, slip then opening.
        let mut c = vec![0.0; 2 * nl];
        {
            let (cv, cw) = c.split_at_mut(nl);
            let amp = |j: usize, out_v: &mut [f64], out_w: &mut [f64]| {
                let m = layout.modes(j);
                let s = self.sinv[m].as_deref().expect("S⁻¹");
                let r = layout.range(j);
                for (l, (ov, ow)) in out_v.iter_mut().zip(out_w.iter_mut()).enumerate() {
                    let row = &s[l * m..(l + 1) * m];
                    *ov = row.iter().zip(&x[r.clone()]).map(|(a, b)| a * b).sum();
                    *ow = row
                        .iter()
                        .zip(&x[t + r.start..t + r.end])
                        .map(|(a, b)| a * b)
                        .sum();
                }
            };
            let mut rest_v: &mut [f64] = cv;
            let mut rest_w: &mut [f64] = cw;
            let mut chunks = Vec::with_capacity(n);
            for j in 0..n {
                let l = self.low[j] as usize;
                let (hv, tv) = std::mem::take(&mut rest_v).split_at_mut(l);
                let (hw, tw) = std::mem::take(&mut rest_w).split_at_mut(l);
                chunks.push((j, hv, hw));
                rest_v = tv;
                rest_w = tw;
            }
            chunks
                .into_par_iter()
                .with_min_len(256)
                .for_each(|(j, hv, hw)| amp(j, hv, hw));
        }
        // Mode forces of modes 1 and 2 over all pairs: Eq. (39) between the three points of
        // every crack (point strengths from the amplitudes by the weights of
        // `blocks::fd_weights`), summed by the FMM.
        let mut f = vec![0.0; 2 * nl];
        let mut sigma = vec![C64::new(0.0, 0.0); 3 * n];
        let mut tau = vec![0.0; 3 * n];
        for i in 0..n {
            let o = self.low_off[i];
            for nn in 0..self.layout.modes(i).min(FAR_MODES) {
                let (v, w) = (c[o + nn], c[nl + o + nn]);
                let sg = self.e2[i].conj() * C64::new(v, -w) * self.a[i];
                for (pt, wt) in blocks::fd_weights(nn + 1).iter().enumerate() {
                    sigma[3 * i + pt] += sg * *wt;
                    tau[3 * i + pt] += self.a[i] * w * wt;
                }
            }
        }
        let fields = self.fmm.evaluate(&sigma, &tau);
        let h = 0.5 * self.k;
        for j in 0..n {
            let aj = self.a[j];
            let o = self.low_off[j];
            for m in 0..self.layout.modes(j).min(FAR_MODES) {
                for (pt, wt) in blocks::fd_weights(m + 1).iter().enumerate() {
                    if *wt == 0.0 {
                        continue;
                    }
                    let fl = &fields[3 * j + pt];
                    let z = -(self.e2[j].conj() * (fl.phi4 + C64::i() * fl.psi)) * (h * aj)
                        + C64::new(0.0, h * aj * fl.phi2.im);
                    f[o + m] += wt * z.re;
                    f[nl + o + m] += wt * z.im;
                }
            }
            // Minus what the sum adds between a crack's own three points.
            let fj = self.layout.modes(j).min(FAR_MODES);
            let sb = &self.self_fd[j];
            for m in 0..fj {
                let (mut q, mut p) = (0.0, 0.0);
                for nn in 0..fj {
                    let e = &sb[m * FAR_MODES + nn];
                    let (v, w) = (c[o + nn], c[nl + o + nn]);
                    q += e[0] * v + e[1] * w;
                    p += e[2] * v + e[3] * w;
                }
                f[o + m] -= q;
                f[nl + o + m] -= p;
            }
        }
        // M − N_F on the near and middle pairs, both directions.
        for pr in &self.pairs {
            let (i, j) = (pr.i as usize, pr.j as usize);
            let (li, lj) = (pr.li as usize, pr.lj as usize);
            let (oi, oj) = (self.low_off[i], self.low_off[j]);
            let b = &self.pair_vals[pr.at..pr.at + li * lj];
            for m in 0..lj {
                let (mut q, mut p) = (0.0, 0.0);
                let (vj, wj) = (c[oj + m], c[nl + oj + m]);
                for nn in 0..li {
                    let e = &b[m * li + nn];
                    let (vi, wi) = (c[oi + nn], c[nl + oi + nn]);
                    q += e[0] * vi + e[1] * wi;
                    p += e[2] * vi + e[3] * wi;
                    // Transposed: row i mode nn from column j mode m ([A, D, B, C]).
                    f[oi + nn] += e[0] * vj + e[2] * wj;
                    f[nl + oi + nn] += e[1] * vj + e[3] * wj;
                }
                f[oj + m] += q;
                f[nl + oj + m] += p;
            }
        }
        // Node forces S⁻ᵀ F = S⁻¹ F from the low modes.
        let mut y = vec![0.0; 2 * t];
        {
            let (yq, yp) = y.split_at_mut(t);
            let mut rest_q: &mut [f64] = yq;
            let mut rest_p: &mut [f64] = yp;
            let mut chunks = Vec::with_capacity(n);
            for j in 0..n {
                let m = layout.modes(j);
                let (hq, tq) = std::mem::take(&mut rest_q).split_at_mut(m);
                let (hp, tp) = std::mem::take(&mut rest_p).split_at_mut(m);
                chunks.push((j, hq, hp));
                rest_q = tq;
                rest_p = tp;
            }
            chunks.into_par_iter().with_min_len(256).for_each(|(j, hq, hp)| {
                let m = layout.modes(j);
                let s = self.sinv[m].as_deref().expect("S⁻¹");
                let (o, l) = (self.low_off[j], self.low[j] as usize);
                for (q, (oq, op)) in hq.iter_mut().zip(hp.iter_mut()).enumerate() {
                    let row = &s[q * m..q * m + l];
                    *oq = row.iter().zip(&f[o..o + l]).map(|(a, b)| a * b).sum();
                    *op = row.iter().zip(&f[nl + o..nl + o + l]).map(|(a, b)| a * b).sum();
                }
            });
        }
        y
    }

    /// `K̃ x` (module doc).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = self.far_lagged(x);
        self.add_near(x, &mut y);
        y
    }

    /// Bytes held by the operator (node CSR, mode pairs, per-crack data, sine transforms and
    /// the FMM tree and coefficients).
    pub fn memory_bytes(&self) -> usize {
        let sinv: usize = self.sinv.iter().flatten().map(|s| s.len() * 8).sum();
        self.row_ptr.len() * 8
            + self.col.len() * 4
            + self.near.len() * 32
            + self.diag.len() * 8
            + self.pairs.len() * std::mem::size_of::<ModePair>()
            + self.pair_vals.len() * 32
            + (self.low.len() * 4 + self.low_off.len() * 8)
            + self.a.len() * (8 + 16)
            + self.self_fd.len() * std::mem::size_of::<[[f64; 4]; FAR_MODES * FAR_MODES]>()
            + self.layout.n_cracks() * 16
            + sinv
            + self.fmm.memory_bytes()
    }

    /// Number of near crack pairs (unordered pairs of distinct cracks whose node blocks are
    /// held exactly in [`Self::near_row`]; each crack's own block is not counted).
    pub fn near_pairs(&self) -> usize {
        self.near_pairs
    }

    /// Number of middle crack pairs (unordered; truncated mode blocks, module doc).
    pub fn middle_pairs(&self) -> usize {
        self.middle_pairs
    }

    /// The accuracy parameter `eps`.
    pub fn eps(&self) -> f64 {
        self.eps
    }

    /// The FMM expansion order.
    pub fn order(&self) -> usize {
        self.fmm.p
    }

    /// The layout (modes and nodes per crack).
    pub fn layout(&self) -> &ModeLayout {
        &self.layout
    }

    /// The operator as a dense `2T × 2T` matrix (column `c` = `K̃ e_c`), for validation on
    /// small sets only: `O(T²)` memory and `2T` applications.
    pub fn to_dense(&self) -> crate::dense::Mat<f64> {
        let m = 2 * self.n();
        let cols: Vec<Vec<f64>> = (0..m)
            .into_par_iter()
            .map(|c| {
                let mut e = vec![0.0; m];
                e[c] = 1.0;
                self.apply(&e)
            })
            .collect();
        crate::dense::Mat::from_fn(m, m, |r, c| cols[c][r])
    }
}
