//! Uniqueness of the rates at an event.
//!
//! The rate LCP of [`super::rate`] is a direct sum of independent *blocks* (connected
//! components of the nonzero pattern of `M`). Each block's rates are proven unique by the
//! first test that applies:
//!
//! 1. the symmetric part of the block is positive definite (Cholesky): `M` is then a
//!    P-matrix and the LCP has exactly one solution (Cottle, Pang & Stone 1992, Thm 3.3.7);
//!    or the block is diagonally dominant after a positive column scaling
//!    ([`scaled_dominance`], an H-matrix with positive diagonal), again a P-matrix;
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
//! Cost: test 1 is O(b³) for a block of b pairs (each of its two parts); test 2 O(modes · b³); test 3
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

/// The tolerances of a block's sign checks: `y` is in force-rate units and `z` in
/// displacement-rate units, so one tolerance for each, relative to the block's data
/// (`1e-10 ‖q‖` and that over `‖M‖`, max norms over the block `sub`), never one mixing the two.
fn block_tolerances(mm: &Mat<f64>, q: &Col<f64>, sub: &[usize]) -> (f64, f64) {
    let qs = sub.iter().map(|&e| q[e].abs()).fold(0.0, f64::max);
    let ms = sub
        .iter()
        .flat_map(|&l| sub.iter().map(move |&e| (l, e)))
        .map(|(l, e)| mm[(l, e)].abs())
        .fold(0.0, f64::max);
    let tol_y = (1e-10 * qs).max(f64::MIN_POSITIVE);
    let tol_z = if ms > 0.0 { tol_y / ms } else { tol_y };
    (tol_y, tol_z)
}

/// The columns and rows that mode `k` of an apex node `g = [ẇ, v̇⁺, v̇⁻]` frees: 0 open
/// (ẇ and net v̇ free; Ṗ = 0 and Q̇ + fṖ = 0, so Q̇ = 0), 1 stuck (none), 2 slipping
/// forward (v̇⁺), 3 slipping backward (v̇⁻).
fn push_apex_mode(g: &[usize], k: usize, cols: &mut Vec<usize>, rows: &mut Vec<usize>) {
    match k {
        0 => {
            cols.extend([g[0], g[1]]);
            rows.extend([g[0], g[1]]);
        }
        2 => {
            cols.push(g[1]);
            rows.push(g[1]);
        }
        3 => {
            cols.push(g[2]);
            rows.push(g[2]);
        }
        _ => {}
    }
}

/// An opening apex node's net slip rate, solved in its `v̇⁺` slot `plus`, moves to its `v̇⁻`
/// slot `minus` when negative (the solutions' convention).
fn net_slip_to_its_slot(z: &mut Col<f64>, plus: usize, minus: usize) {
    if z[plus] < 0.0 {
        z[minus] = -z[plus];
        z[plus] = 0.0;
    }
}

/// The sign conditions of mode `kc` of an apex node at block positions `p = [ẇ, v̇⁺, v̇⁻]`
/// (`yok`: force rate ≥ −tol, `zok`: rate ≥ −tol; modes as in [`push_apex_mode`]).
fn apex_mode_signs_hold(
    kc: usize,
    p: [usize; 3],
    yok: impl Fn(usize) -> bool,
    zok: impl Fn(usize) -> bool,
) -> bool {
    let [p0, p1, p2] = p;
    match kc {
        0 => zok(p0),
        1 => yok(p0) && yok(p1) && yok(p2),
        2 => zok(p1) && yok(p0) && yok(p2),
        _ => zok(p2) && yok(p0) && yok(p1),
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
    let (tol_y, tol_z) = block_tolerances(mm, q, &sub);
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
                (3, k) => push_apex_mode(g, k, &mut cols, &mut rows),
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
                if g.len() == 3 && kc == 0 {
                    net_slip_to_its_slot(&mut z, pos(g[1]), pos(g[2]));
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
                (3, kc) => apex_mode_signs_hold(kc, [p0, p1, p2], yok, zok),
                _ => false,
            }
        });
        if ok {
            out.push(z.clone());
        }
    }
    Some(out)
}

/// Sufficient condition for a P-matrix that needs no symmetry: the square `B` has a positive diagonal and a positive `u` with `b_ii u_i > Σ_{j≠i} |b_ij| u_j` for every
/// row (`B` is an H-matrix with positive diagonal; Berman & Plemmons 1994, Thm 6.2.3, and
/// Cottle, Pang & Stone 1992, §3.3: such a matrix is a P-matrix, so the LCP of the block has
/// exactly one solution for every `q`). Proof in one line: every principal submatrix of
/// `B diag(u)` is strictly row diagonally dominant with a positive diagonal, so by
/// Gershgorin its eigenvalues have positive real parts and its determinant is positive;
/// scaling columns by `u > 0` keeps the signs of the principal minors.
///
/// The candidate `u` solves `⟨B⟩ u = 1` (`⟨B⟩` the comparison matrix, `|b_ii|` on the
/// diagonal and `−|b_ij|` off it). It is only a candidate: the inequality is then checked
/// directly, each row with a margin of `4 m ε Σ_j |b_ij| u_j` over the round-off of its
/// sums (`m` the block size), so a pass is a proof. This settles blocks of slip-boundary
/// nodes with an unsymmetric `M` (friction rows) that test 1 cannot; an apex node never
/// passes (its `v̇⁺`, `v̇⁻` columns are opposite, so its 2×2 minor vanishes). Cost `O(m³)`.
pub(super) fn scaled_dominance(bm: &Mat<f64>) -> bool {
    let m = bm.nrows();
    let b = |i: usize, j: usize| bm[(i, j)];
    if (0..m).any(|i| !(b(i, i) > 0.0 && b(i, i).is_finite())) {
        return false;
    }
    let cmp = Mat::from_fn(m, m, |i, j| if i == j { b(i, i) } else { -b(i, j).abs() });
    let Some(u) = crate::dense::solve_checked(&cmp, &vec![1.0; m], 1e-12 * cmp.amax()) else {
        return false;
    };
    if u.iter().any(|&x| !(x > 0.0 && x.is_finite())) {
        return false;
    }
    let eps = 4.0 * m as f64 * f64::EPSILON;
    (0..m).all(|i| {
        let (mut off, mut abs) = (0.0, 0.0);
        for j in 0..m {
            let t = b(i, j).abs() * u[j];
            abs += t;
            if j != i {
                off += t;
            }
        }
        b(i, i) * u[i] - off > eps * abs
    })
}

/// All solutions of one block of the rate LCP when its apex nodes are few and its
/// slip-boundary nodes many: the apex nodes' modes are enumerated (open, stick, slip±, as in
/// [`enumerate_modes`]), and for each the slip-boundary nodes solve the LCP that remains
/// once the apex node's mode equalities are eliminated,
///
/// ```text
/// y_S = q_S − M_SC X⁻¹ q_R + (M_SS − M_SC X⁻¹ M_RS) z_S,   X = M_RC
/// ```
///
/// (`C`, `R` the apex columns and rows the mode frees and zeroes, `S` the slip-boundary
/// comps). If that Schur complement passes [`scaled_dominance`] it is a P-matrix, so the
/// remaining LCP has exactly one solution, found by Lemke's method (complete for
/// P-matrices); the mode's sign conditions are then checked on the whole block as in
/// [`enumerate_modes`]. Every solution of the block has its apex nodes in some mode and
/// is therefore found. Returns `None` (undecided) when there are more than `2^max_log2`
/// apex modes, a node has `f > 1` (the [`Shear`] rows), a mode's `X` is singular, a Schur
/// complement fails the test, or Lemke does not solve it. Cost `4^A` times
/// `O(|S|³)` for `A` apex nodes.
pub(super) fn enumerate_apex_modes(
    mm: &Mat<f64>,
    q: &Col<f64>,
    shear: &Shear,
    block: &[Vec<usize>],
    max_log2: usize,
) -> Option<Vec<Col<f64>>> {
    let apex: Vec<&Vec<usize>> = block.iter().filter(|g| g.len() == 3).collect();
    if 2 * apex.len() > max_log2 || apex.iter().any(|g| g.iter().any(|&e| shear.huge[e])) {
        return None;
    }
    let sub: Vec<usize> = block.iter().flat_map(|g| g.clone()).collect();
    let pos = |e: usize| sub.iter().position(|&s| s == e).expect("in block");
    let slip: Vec<usize> = block.iter().filter(|g| g.len() == 1).map(|g| g[0]).collect();
    let m = sub.len();
    let (tol_y, tol_z) = block_tolerances(mm, q, &sub);
    let mut out = Vec::new();
    for code in 0..4usize.pow(apex.len() as u32) {
        let (mut c, mut cols, mut rows, mut choice) = (code, Vec::new(), Vec::new(), Vec::new());
        for g in &apex {
            let k = c % 4;
            c /= 4;
            choice.push(k);
            push_apex_mode(g, k, &mut cols, &mut rows);
        }
        let (k, ns) = (cols.len(), slip.len());
        // z_C = −X⁻¹ (q_R + M_RS z_S): the columns [q_R, M_RS] solved at once.
        let elim = if k > 0 {
            let x = Mat::from_fn(k, k, |r, cc| mm[(rows[r], cols[cc])]);
            let lu = crate::dense::lu_checked(&x, 1e-12 * x.amax())?;
            let rhs = Mat::from_fn(k, ns + 1, |r, j| {
                if j == 0 {
                    q[rows[r]]
                } else {
                    mm[(rows[r], slip[j - 1])]
                }
            });
            use faer::linalg::solvers::Solve;
            lu.solve(&rhs)
        } else {
            Mat::zeros(0, ns + 1)
        };
        let mr = Mat::from_fn(ns, ns, |i, j| {
            mm[(slip[i], slip[j])]
                - (0..k)
                    .map(|r| mm[(slip[i], cols[r])] * elim[(r, j + 1)])
                    .sum::<f64>()
        });
        if !scaled_dominance(&mr) {
            return None;
        }
        let qr = Col::from_fn(ns, |i| {
            q[slip[i]] - (0..k).map(|r| mm[(slip[i], cols[r])] * elim[(r, 0)]).sum::<f64>()
        });
        let sol = crate::lcp::lemke(&mr, &qr, &crate::lcp::LemkeOptions::default());
        if sol.status != crate::lcp::LcpStatus::Solved {
            return None;
        }
        let mut z = Col::zeros(m);
        for (i, &e) in slip.iter().enumerate() {
            z[pos(e)] = sol.z[i].max(0.0);
        }
        for r in 0..k {
            z[pos(cols[r])] =
                -elim[(r, 0)] - (0..ns).map(|j| elim[(r, j + 1)] * z[pos(slip[j])]).sum::<f64>();
        }
        for (g, &kc) in apex.iter().zip(&choice) {
            if kc == 0 {
                net_slip_to_its_slot(&mut z, pos(g[1]), pos(g[2]));
            }
        }
        let y = Col::from_fn(m, |l| {
            q[sub[l]] + (0..m).map(|e| mm[(sub[l], sub[e])] * z[e]).sum::<f64>()
        });
        let (yok, zok) = (|p: usize| y[p] >= -tol_y, |p: usize| z[p] >= -tol_z);
        let slip_ok = slip.iter().all(|&e| {
            let p = pos(e);
            yok(p) && zok(p)
        });
        let apex_ok = apex
            .iter()
            .zip(&choice)
            .all(|(g, &kc)| apex_mode_signs_hold(kc, [pos(g[0]), pos(g[1]), pos(g[2])], yok, zok));
        if slip_ok && apex_ok {
            out.push(z);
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
            if self.llt_work.is_positive_definite(sub.len(), |i, j| {
                (mm[(sub[i], sub[j])] + mm[(sub[j], sub[i])]) * 0.5
            }) {
                continue;
            }
            // Enumerable blocks are decided by enumeration (cheap at their size); larger ones
            // by scaled diagonal dominance, then by enumerating their apex modes only.
            let mut sols = enumerate_modes(mm, q, shear, &block, self.opts.enumerate_max, &mut self.modes_lu);
            if sols.is_none() {
                let mb = Mat::from_fn(sub.len(), sub.len(), |i, j| mm[(sub[i], sub[j])]);
                if scaled_dominance(&mb) {
                    continue;
                }
                sols = enumerate_apex_modes(mm, q, shear, &block, self.opts.enumerate_max);
            }
            match sols {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The scaled dominance test passes an unsymmetric P-matrix whose symmetric part is
    /// indefinite, and refuses a singular principal minor (the apex's opposite slip columns)
    /// and a matrix with a negative determinant.
    #[test]
    fn scaled_dominance_cases() {
        let m = |r: [[f64; 2]; 2]| Mat::from_fn(2, 2, |i, j| r[i][j]);
        let p = m([[1.0, 3.0], [-0.1, 1.0]]);
        let sym = Mat::from_fn(2, 2, |i, j| 0.5 * (p[(i, j)] + p[(j, i)]));
        assert!(sym.llt(faer::Side::Lower).is_err());
        assert!(scaled_dominance(&p));
        assert!(!scaled_dominance(&m([[1.0, -1.0], [-1.0, 1.0]])));
        assert!(!scaled_dominance(&m([[1.0, 2.0], [2.0, 1.0]])));
        assert!(!scaled_dominance(&m([[0.0, 0.0], [0.0, 1.0]])));
    }

    /// Rate LCP blocks built as the rate problem builds them (six slip-boundary nodes and one
    /// apex node of a random stiffness `K = D + E`, `E` symmetric with entries up to 0.15 of
    /// the diagonal, friction 0.3–0.9, random `q`): the apex-mode enumeration with the
    /// Schur-complement test finds the same set of rates as the enumeration of all
    /// `2⁶ · 4` node modes (the reference), to 1e-9 (both solve the same small systems).
    #[test]
    fn apex_enumeration_finds_every_solution() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let ns = 6;
        let nodes = ns + 1;
        let (mut decided, mut solved) = (0, 0);
        for case in 0..40 {
            let f = [0.3, 0.6, 0.9][case % 3];
            let dim = 2 * nodes;
            let mut k = Mat::zeros(dim, dim);
            for i in 0..dim {
                k[(i, i)] = 1.0 + rng.random::<f64>();
                for j in 0..i {
                    let e = 0.15 * (rng.random::<f64>() - 0.5) * 2.0 / nodes as f64;
                    k[(i, j)] = e;
                    k[(j, i)] = e;
                }
            }
            // Node j: slip dof j, normal dof nodes + j; the apex node is the last.
            let mut rows: Vec<Vec<f64>> = Vec::new();
            let mut cols: Vec<Vec<f64>> = Vec::new();
            let krow = |d: usize| (0..dim).map(|c| k[(d, c)]).collect::<Vec<f64>>();
            let unit = |d: usize, s: f64| {
                (0..dim)
                    .map(|c| if c == d { s } else { 0.0 })
                    .collect::<Vec<f64>>()
            };
            for j in 0..ns {
                let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
                let (kv, kw) = (krow(j), krow(nodes + j));
                rows.push(kv.iter().zip(&kw).map(|(a, b)| s * a + f * b).collect());
                cols.push(unit(j, s));
            }
            let a = ns;
            let (kv, kw) = (krow(a), krow(nodes + a));
            rows.push(kw.clone());
            rows.push(kv.iter().zip(&kw).map(|(x, y)| x + f * y).collect());
            rows.push(kv.iter().zip(&kw).map(|(x, y)| f * y - x).collect());
            cols.push(unit(nodes + a, 1.0));
            cols.push(unit(a, 1.0));
            cols.push(unit(a, -1.0));
            let m = rows.len();
            let mm = Mat::from_fn(m, m, |r, c| {
                rows[r].iter().zip(&cols[c]).map(|(x, y)| x * y).sum()
            });
            let q = Col::from_fn(m, |_| rng.random::<f64>() - 0.4);
            let shear = Shear {
                m: Mat::zeros(m, m),
                q: Col::zeros(m),
                huge: vec![false; m],
            };
            let mut block: Vec<Vec<usize>> = (0..ns).map(|j| vec![j]).collect();
            block.push(vec![ns, ns + 1, ns + 2]);
            let rates = |z: &Col<f64>| {
                let mut r: Vec<f64> = (0..ns).map(|j| z[j]).collect();
                r.extend([z[ns], z[ns + 1] - z[ns + 2]]);
                r
            };
            let full: Vec<Vec<f64>> =
                enumerate_modes(&mm, &q, &shear, &block, 16, &mut crate::dense::LuWork::default())
                    .unwrap()
                    .iter()
                    .map(rates)
                    .collect();
            let Some(apex) = enumerate_apex_modes(&mm, &q, &shear, &block, 16) else {
                continue;
            };
            decided += 1;
            let apex: Vec<Vec<f64>> = apex.iter().map(rates).collect();
            let same = |x: &Vec<f64>, y: &Vec<f64>| x.iter().zip(y).all(|(a, b)| (a - b).abs() < 1e-9);
            // (Random data may admit no solution: then neither finds one.)
            solved += usize::from(!full.is_empty());
            for x in &full {
                assert!(apex.iter().any(|y| same(x, y)), "case {case}: {x:?} missed");
            }
            for y in &apex {
                assert!(
                    full.iter().any(|x| same(x, y)),
                    "case {case}: {y:?} is no solution"
                );
            }
        }
        assert!(
            decided >= 30 && solved >= 10,
            "{decided} of 40 blocks decided, {solved} solvable"
        );
    }
}
