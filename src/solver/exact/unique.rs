//! Uniqueness of the rates at an event.
//!
//! The rate LCP of [`super::rate`] is a direct sum of independent *blocks* (connected
//! components of the nonzero pattern of `M`). Each block's rates are proven unique by the
//! first test that applies:
//!
//! 1. the symmetric part of the block is positive definite (Cholesky): `M` is then a
//!    P-matrix and the LCP has exactly one solution (Cottle, Pang & Stone 1992, Thm 3.3.7);
//! 2. enumeration of every combination of node modes (stick/slip, or open/stick/slip±
//!    at the apex), when there are at most `2^enumerate_max` of them
//!    ([`enumerate_modes`]): all solutions found must give the same rates;
//! 3. the small-friction condition ([`Exact::small_friction_unique`]) on the whole rate
//!    problem: one Cholesky of a 2N×2N-at-most matrix, no enumeration. It proves the
//!    rates unique for every block at once; it holds when the friction coefficients are
//!    small relative to the slip–normal coupling, which covers the rate problem at the
//!    virgin state (every node at the apex, `4^N` modes) of the initial ramp.
//!
//! A block none of them settles is counted as unverified, with its nodes.
//!
//! Cost: test 1 is O(b³) for a block of b pairs; test 2 O(modes · b³); test 3
//! O(|F|² |J| + |F|³) for |F| free dofs and |J| frictional nodes, run at most once per
//! rate problem and only when a block is left undecided by 1 and 2.

use super::rate::Comp;
use super::{Exact, UnverifiedEvent};
use crate::dense::{Col, ColExt, Mat, MatExt};
use crate::solver::SegmentFailure;

/// Split the critical comps into groups (one per node) and the groups into independent
/// blocks (connected components of the nonzero pattern of `M`): the rate problem is a
/// direct sum of the blocks' LCPs, so each block's solutions can be enumerated alone.
pub(super) fn blocks(mm: &Mat<f64>, comps: &[Comp]) -> Vec<Vec<Vec<usize>>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (e, c) in comps.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if comps[g[0]].node == c.node => g.push(e),
            _ => groups.push(vec![e]),
        }
    }
    let ng = groups.len();
    let mut parent: Vec<usize> = (0..ng).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        let mut i = i;
        while p[i] != r {
            let next = p[i];
            p[i] = r;
            i = next;
        }
        r
    }
    for a in 0..ng {
        for b in (a + 1)..ng {
            let linked = groups[a]
                .iter()
                .any(|&l| groups[b].iter().any(|&e| mm[(l, e)] != 0.0 || mm[(e, l)] != 0.0));
            if linked {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
        }
    }
    let mut out: Vec<Vec<Vec<usize>>> = Vec::new();
    let mut root_of: Vec<Option<usize>> = vec![None; ng];
    for (a, grp) in groups.into_iter().enumerate() {
        let r = find(&mut parent, a);
        match root_of[r] {
            Some(k) => out[k].push(grp),
            None => {
                root_of[r] = Some(out.len());
                out.push(vec![grp]);
            }
        }
    }
    out
}

/// The shear-rate rows `Q̇_j = q_Q + M_Q z` of the rate LCP's nodes, one per comp (the
/// row of that comp's node), and which comps belong to a node with `f > 1`.
///
/// At the apex the LCP rows are `Ṗ` and `(Q̇ ± fṖ)/φ`; for `f > 1` these are
/// `Ṗ ± Q̇/f`, so `Q̇` is lost to round-off for a huge `f` (1e300). An opening apex node has
/// `Ṗ = Q̇ = 0`: [`enumerate_modes`] solves those two rows for it instead, which is the same
/// mode in exact arithmetic.
#[derive(Debug)]
pub(super) struct Shear {
    pub(super) m: Mat<f64>,
    pub(super) q: Col<f64>,
    pub(super) huge: Vec<bool>,
}

impl Default for Shear {
    fn default() -> Self {
        Shear {
            m: Mat::zeros(0, 0),
            q: Col::zeros(0),
            huge: Vec::new(),
        }
    }
}

/// All solutions of one block of the rate LCP, by enumerating node modes: a slip-boundary
/// node sticks or slips; a frictionless apex node closes or opens; an apex node opens,
/// sticks, slips forward or slips backward. Each mode fixes which rates are free and which
/// force rates vanish; the square system is solved and the signs checked. Returns `None`
/// when there are more than `2^max_log2` combinations; `lu` is the LU workspace of its small systems. Solutions are in the block's comp
/// order (concatenated groups); an opening apex node's net slip rate is in its `v̇⁺` slot
/// when it is ≥ 0, else in its `v̇⁻` slot.
pub(super) fn enumerate_modes(
    mm: &Mat<f64>,
    q: &Col<f64>,
    shear: &Shear,
    block: &[Vec<usize>],
    max_log2: usize,
    lu: &mut crate::dense::LuWork,
) -> Option<Vec<Col<f64>>> {
    let modes: Vec<usize> = block.iter().map(|g| if g.len() == 3 { 4 } else { 2 }).collect();
    let log2: f64 = modes.iter().map(|&m| (m as f64).log2()).sum();
    if log2 > max_log2 as f64 {
        return None;
    }
    let sub: Vec<usize> = block.iter().flat_map(|g| g.clone()).collect();
    let pos = |e: usize| sub.iter().position(|&s| s == e).expect("in block");
    let m = sub.len();
    // y is in force-rate units and z in displacement-rate units: one tolerance for each,
    // relative to the block's data (‖q‖ and ‖q‖/‖M‖), never one mixing the two.
    let qs = sub.iter().map(|&e| q[e].abs()).fold(0.0, f64::max);
    let ms = sub
        .iter()
        .flat_map(|&l| sub.iter().map(move |&e| (l, e)))
        .map(|(l, e)| mm[(l, e)].abs())
        .fold(0.0, f64::max);
    let tol_y = (1e-10 * qs).max(f64::MIN_POSITIVE);
    let tol_z = if ms > 0.0 { tol_y / ms } else { tol_y };
    let total: usize = modes.iter().product();
    let mut out = Vec::new();
    // Scratch of every mode (`lu` for the block's small systems).
    let (mut cols, mut rows, mut choice) = (Vec::new(), Vec::new(), Vec::with_capacity(block.len()));
    let mut z = Col::zeros(m);
    let mut y = Col::zeros(m);
    for code in 0..total {
        let mut c = code;
        cols.clear();
        rows.clear();
        choice.clear();
        for (g, &nm) in block.iter().zip(&modes) {
            let k = c % nm;
            c /= nm;
            choice.push(k);
            match (g.len(), k) {
                (1, 1) => {
                    cols.push(g[0]);
                    rows.push(g[0]);
                }
                (3, 0) => {
                    // open: ẇ and net v̇ free; Ṗ = 0 and Q̇ + fṖ = 0 (so Q̇ = 0).
                    cols.extend([g[0], g[1]]);
                    rows.extend([g[0], g[1]]);
                }
                (3, 2) => {
                    cols.push(g[1]);
                    rows.push(g[1]);
                }
                (3, 3) => {
                    cols.push(g[2]);
                    rows.push(g[2]);
                }
                _ => {}
            }
        }
        let k = cols.len();
        // Rows of an opening apex node with f > 1: Ṗ and Q̇ (see [`Shear`]).
        let from_shear = |r: usize| {
            block
                .iter()
                .zip(&choice)
                .any(|(g, &kc)| g.len() == 3 && kc == 0 && shear.huge[g[1]] && rows[r] == g[1])
        };
        z.as_mut_slice().fill(0.0);
        if k > 0 {
            let a = |r: usize, cc: usize| {
                if from_shear(r) {
                    shear.m[(rows[r], cols[cc])]
                } else {
                    mm[(rows[r], cols[cc])]
                }
            };
            // The scale is max |a_rc| over the mode's system ([`MatExt::amax`]'s order).
            let sc = (0..k)
                .map(|cc| {
                    (0..k).fold(
                        0.0,
                        |m: f64, r| if a(r, cc).abs() > m { a(r, cc).abs() } else { m },
                    )
                })
                .fold(0.0, f64::max);
            let b = |r: usize| {
                if from_shear(r) {
                    -shear.q[rows[r]]
                } else {
                    -q[rows[r]]
                }
            };
            let Some(sol) = lu.solve_checked(k, a, b, 1e-12 * sc) else {
                continue;
            };
            for (r, &e) in cols.iter().enumerate() {
                z[pos(e)] = sol[r];
            }
            for (g, &kc) in block.iter().zip(&choice) {
                if g.len() == 3 && kc == 0 && z[pos(g[1])] < 0.0 {
                    z[pos(g[2])] = -z[pos(g[1])];
                    z[pos(g[1])] = 0.0;
                }
            }
        }
        // y = M z + q restricted to the block (other blocks do not couple).
        for l in 0..m {
            y[l] = q[sub[l]] + (0..m).map(|e| mm[(sub[l], sub[e])] * z[e]).sum::<f64>();
        }
        let ok = block.iter().zip(&choice).all(|(g, &kc)| {
            let p0 = pos(g[0]);
            let (p1, p2) = if g.len() == 3 {
                (pos(g[1]), pos(g[2]))
            } else {
                (p0, p0)
            };
            let (yok, zok) = (|p: usize| y[p] >= -tol_y, |p: usize| z[p] >= -tol_z);
            match (g.len(), kc) {
                (1, 0) => yok(p0),
                (1, 1) => zok(p0),
                (3, 0) => zok(p0),
                (3, 1) => yok(p0) && yok(p1) && yok(p2),
                (3, 2) => zok(p1) && yok(p0) && yok(p2),
                (3, 3) => zok(p2) && yok(p0) && yok(p1),
                _ => false,
            }
        });
        if ok {
            out.push(z.clone());
        }
    }
    Some(out)
}

impl Exact<'_> {
    /// Prove that every solution of the rate LCP `(M, q)` over `comps` gives the rates of
    /// `z` (`net` maps an LCP solution to `ẋ` on the equality set and the critical dofs;
    /// rates closer than `rate_tol` are the same). Two solutions with different rates are
    /// [`SegmentFailure::AmbiguousRate`]; a block that no test settles is recorded in
    /// [`Exact::unverified_nodes`].
    #[allow(clippy::too_many_arguments)]
    pub(super) fn prove_unique(
        &mut self,
        mm: &Mat<f64>,
        q: &Col<f64>,
        shear: &Shear,
        comps: &[Comp],
        z: &Col<f64>,
        net: &dyn Fn(&Col<f64>) -> Vec<f64>,
        rate_tol: f64,
        g: f64,
    ) -> Result<(), SegmentFailure> {
        let base = net(z);
        let mut small_friction: Option<bool> = None;
        for block in blocks(mm, comps) {
            let sub: Vec<usize> = block.iter().flat_map(|g| g.clone()).collect();
            let block_nodes = || {
                let mut nodes: Vec<usize> = sub.iter().map(|&e| comps[e].node).collect();
                nodes.dedup();
                nodes
            };
            // A block whose symmetric part is positive definite is a P-matrix: unique. (A
            // 1×1 block is that when its entry is > 0, the test faer's Cholesky makes.)
            if let [e] = sub[..]
                && (mm[(e, e)] + mm[(e, e)]) * 0.5 > 0.0
            {
                continue;
            }
            let ms = Mat::from_fn(sub.len(), sub.len(), |i, j| {
                (mm[(sub[i], sub[j])] + mm[(sub[j], sub[i])]) * 0.5
            });
            if ms.llt(faer::Side::Lower).is_ok() {
                continue;
            }
            match enumerate_modes(mm, q, shear, &block, self.opts.enumerate_max, &mut self.modes_lu) {
                Some(sols) => {
                    for zb in sols {
                        let mut other = z.clone();
                        for (&e, v) in sub.iter().zip(zb.iter()) {
                            other[e] = *v;
                        }
                        let other = net(&other);
                        if base.iter().zip(&other).any(|(a, b)| (a - b).abs() > rate_tol) {
                            return Err(SegmentFailure::AmbiguousRate {
                                g,
                                nodes: block_nodes(),
                            });
                        }
                    }
                }
                None => {
                    let unique = *small_friction.get_or_insert_with(|| self.small_friction_unique(comps));
                    if !unique {
                        self.unverified.push(UnverifiedEvent {
                            g,
                            nodes: block_nodes(),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Sufficient condition for unique rates, by the monotonicity argument behind the
    /// small-friction uniqueness results for frictional contact (Cocu 1984; Klarbring 1990,
    /// whose examples show non-uniqueness beyond it; Andersson 2000).
    ///
    /// Let `δx = ẋ¹ − ẋ²` be the difference of two rate solutions and `δR = Ks δx` that of
    /// their force rates; `δx` vanishes off the free dofs `F` (the equality set's and the
    /// LCP's). Node by node, `δxᵀ δR` is a sum of `δv_j δQ̇_j + δw_j δṖ_j`, and:
    /// an open node of the equality set has `δQ̇ = δṖ = 0`; a frictionless one `δQ̇ = 0`;
    /// `ẇ ≥ 0 ⊥ Ṗ ≥ 0` gives `δw δṖ ≤ 0`; and for every closed or apex node with friction
    /// (slipping, on the slip boundary, or at the apex: `|Q̇| ≤ fṖ`, `Q̇ v̇ = −fṖ|v̇|`)
    /// `δv δQ̇ = −fṖ¹|v̇¹| − fṖ²|v̇²| − v̇¹Q̇² − v̇²Q̇¹ ≤ f (Ṗ² − Ṗ¹)(|v̇¹| − |v̇²|) ≤ f |δṖ| |δv|`.
    /// With `|δṖ||δv| ≤ (α δṖ² + δv²/α)/2` for any `α_j > 0`,
    ///
    /// ```text
    /// δxᵀ H δx ≤ 0,   H = Ks_FF − ½ Σ_{j∈J} f_j (α_j k_j k_jᵀ + e_{v_j} e_{v_j}ᵀ / α_j),
    /// ```
    ///
    /// `k_j` the row of `Ṗ_j` in `Ks` restricted to `F`, `J` the frictional nodes above. If
    /// `H` is positive definite then `δx = 0`: the rates are unique, whatever the number of
    /// modes. `α_j = 1/√(K_vv,jj K_ww,jj)` balances the two terms (scale-free: `H ∝ Ks`).
    /// Positive definiteness is tested by Cholesky of `H − 1e-10 max(diag H) I`, a margin far
    /// above the factorisation's backward error (≈ |F| ε ‖H‖), so a pass is a proof.
    pub(super) fn small_friction_unique(&self, comps: &[Comp]) -> bool {
        let n = self.n();
        let ks = &self.sys.stiffness;
        let mut free = vec![false; 2 * n];
        let mut open_eq = vec![false; n];
        for p in &self.eq.pairs {
            free[p.col] = true;
            if p.col >= n {
                open_eq[p.col - n] = true;
            }
        }
        for c in comps {
            free[c.dof] = true;
        }
        let fdofs: Vec<usize> = (0..2 * n).filter(|&i| free[i]).collect();
        let m = fdofs.len();
        let frictional: Vec<usize> = (0..n)
            .filter(|&j| self.sys.friction[j] > 0.0 && free[j] && !open_eq[j])
            .collect();
        let mut h = Mat::from_fn(m, m, |a, b| ks[(fdofs[a], fdofs[b])]);
        // Rows √(f α / 2) k_j, so that H −= AᵀA.
        let mut a = Mat::zeros(frictional.len(), m);
        for (r, &j) in frictional.iter().enumerate() {
            let f = self.sys.friction[j];
            let alpha = 1.0 / (ks[(j, j)] * ks[(n + j, n + j)]).sqrt();
            let c = (0.5 * f * alpha).sqrt();
            for (col, &d) in fdofs.iter().enumerate() {
                a[(r, col)] = c * ks[(n + j, d)];
            }
            let pos = fdofs.binary_search(&j).expect("slip dof is free");
            h[(pos, pos)] -= 0.5 * f / alpha;
        }
        let ata = a.transpose() * &a;
        for j in 0..m {
            for i in 0..m {
                h[(i, j)] -= ata[(i, j)];
            }
        }
        let dmax = crate::dense::diagonal(&h).amax();
        if !(dmax.is_finite() && dmax > 0.0) || h.entries().any(|v| !v.is_finite()) {
            return false;
        }
        for i in 0..m {
            h[(i, i)] -= 1e-10 * dmax;
        }
        h.llt(faer::Side::Lower).is_ok()
    }
}
