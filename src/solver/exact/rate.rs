//! The rate problem at an event.
//!
//! At an event the *critical* nodes (on a boundary of their law) are taken out of the
//! equality set and their rates are found from a linear complementarity problem, with the
//! slip/open nodes of the equality set condensed out (`ẋ_U = u0 + Σ_e u_e z_e`):
//!
//! - a node on the slip boundary in direction `s` (closed, `sQ + fP = 0`; also a node at
//!   `P ≈ 0` that still carries shear, `s = −sign Q`, which cannot open before shedding
//!   it) has `z = s v̇ ≥ 0 ⊥ (s Q̇ + f Ṗ)/φ ≥ 0`;
//! - a node at the apex (`P = Q = w = 0`) has `(ẇ, v̇⁺, v̇⁻) ≥ 0 ⊥ (Ṗ, (Q̇ + fṖ)/φ, (fṖ − Q̇)/φ) ≥ 0`;
//! - a frictionless node at the apex keeps `Q̇ = 0` as an equality and has `ẇ ≥ 0 ⊥ Ṗ ≥ 0`,
//!
//! with `φ = max(1, f)` (rows at force scale for any `f`). The LCP `y = q + M z` is
//! solved by Lemke ([`crate::lcp::lemke`]); Lemke is complete only for some classes of
//! `M`, so a ray termination is settled by enumerating the node modes of each independent
//! block when they are few enough (a solution found, or a proof that none exists). If no
//! solution exists with the slipping nodes held in their slip equalities, they join the
//! rate problem as slip-boundary nodes (they may stop) and it is solved once more before
//! [`SegmentFailure::NoRateSolution`] is declared. The uniqueness of the resulting rates
//! is proven by [`super::unique`], the node states are read off `z`, and every other node
//! is checked against its laws with the new rates; violators join the critical set and
//! the problem is solved again. Cost: O(|C| |U|²) to condense |C| critical nodes, plus
//! the LCP (O(|C|³) per Lemke pivot sequence in practice; the enumeration only after a
//! ray termination, at most `2^enumerate_max` small solves per block).

use super::eqset::{Pair, Row, Singular, row_times_cols};
use super::unique::{Shear, blocks, enumerate_modes};
use super::{Exact, Tols};
use crate::dense::{Col, ColExt, Mat, col};
use crate::lcp::{LcpStatus, LemkeOptions, lemke_into};
use crate::solver::{NodeState, SegmentFailure};

/// Scratch vectors of the rate computations, kept by [`Exact`] between events.
pub(super) struct Buffers {
    /// Right-hand side of an equality-set solve.
    pub(super) b: Vec<f64>,
    /// Equality-set rates.
    pub(super) u: Vec<f64>,
    /// The last rate LCP `(M, q)` and its shear rows.
    pub(super) lcp: (Mat<f64>, Col<f64>, Shear),
    /// `u` already holds the rates `−G⁻¹ (row · ΔF)` of the current equality set.
    pub(super) u_ready: bool,
    /// `u` holds the rates `−G⁻¹ (row · ΔF)` of the current equality set, kept through
    /// its downdates and updates by O(mk) corrections (the rate LCP then needs no solve
    /// for them); stale after a rebuild or an update without a solve.
    pub(super) u_current: bool,
    /// The last rate LCP's pass over `G⁻¹`, reused by the bordering update that follows it.
    pub(super) prep: Prepared,
}

/// What the rate LCP's pass over `G⁻¹` computed for its comps `e`: `ue_e = G⁻¹ b_e`
/// (`b_e = −sign_e (row_p · Ks[:, dof_e])_p`) and the left products
/// `left_l = (row_l · Ks[:, col_p])_p G⁻¹` of a set of rows `l`. A new pair whose column is
/// a comp's dof has `G⁻¹b = −sign_e ue_e`, and its `cG⁻¹` is its row's left product, so its
/// bordering update needs no pass of its own ([`super::eqset::EqSet::add_prepared`]).
///
/// The rows are the comps' rows, except at an apex node: its three comps (`ẇ`, `v̇⁺`,
/// `v̇⁻`) have the dofs `w_j`, `v_j`, `v_j` (so `ue` of `v̇⁻` is `−ue` of `v̇⁺`, exactly)
/// and the rows `P_j`, `(±Q_j + f P_j)/φ`, while the node joins the set with rows that
/// combine `Q_j` and `P_j` (open: `Q_j` and `P_j`; slipping: `(Q_j ± f P_j)/φ`). For an
/// apex node the pass forms the left products of `P_j` and `Q_j`, and a joining pair's
/// `cG⁻¹` is its row's combination of the two.
#[derive(Default)]
pub(super) struct Prepared {
    comps: Vec<Comp>,
    /// Left row of each comp whose own row was formed (`None` for an apex node's `v̇±`).
    left_of: Vec<Option<usize>>,
    /// `(node, first comp, left row of Q_j)` of each apex node.
    apex: Vec<(usize, usize, usize)>,
    ue: Vec<f64>,
    left: Vec<f64>,
    /// `u0 = −G⁻¹ (row · ΔF)` of the set the pass ran on.
    u0: Vec<f64>,
    /// The equality set is still the one the pass ran on.
    valid: bool,
}

/// Where the pass left `G⁻¹b` and `cG⁻¹` of a joining pair: `G⁻¹b = −ue_sign · ue[ue]`,
/// `cG⁻¹ = Σ coef · left[row]` over `left` (one or two terms).
#[derive(Debug, Clone, Copy)]
struct Source {
    ue: usize,
    ue_sign: f64,
    left: [(usize, f64); 2],
    terms: usize,
}

impl Prepared {
    /// Where `G⁻¹b` and `cG⁻¹` of pair `p` are: a comp whose dof and signed row are those
    /// of `p`, or any pair of an apex node (see [`Prepared`]).
    fn source_of(&self, p: &Pair) -> Option<Source> {
        if let Some(&(_, c0, q_row)) = self.apex.iter().find(|a| a.0 == p.node) {
            let e = (c0..c0 + 2).find(|&e| self.comps[e].dof == p.col)?;
            let basis = |i: usize| {
                if i == p.node {
                    Some(q_row)
                } else if i == self.comps[c0].dof {
                    self.left_of[c0]
                } else {
                    None
                }
            };
            let first = (basis(p.row.i1)?, p.row.c1);
            let single = p.row.i2 == p.row.i1 && p.row.c2 == 0.0;
            let second = if single {
                (0, 0.0)
            } else {
                (basis(p.row.i2)?, p.row.c2)
            };
            return Some(Source {
                ue: e,
                ue_sign: self.comps[e].sign,
                left: [first, second],
                terms: if single { 1 } else { 2 },
            });
        }
        let e = self.comps.iter().position(|c| {
            c.node == p.node
                && c.dof == p.col
                && c.row.i1 == p.row.i1
                && c.row.i2 == p.row.i2
                && (c.sign * c.row.c1).to_bits() == p.row.c1.to_bits()
                && (c.sign * c.row.c2).to_bits() == p.row.c2.to_bits()
        })?;
        let sign = self.comps[e].sign;
        Some(Source {
            ue: e,
            ue_sign: sign,
            left: [(self.left_of[e]?, sign), (0, 0.0)],
            terms: 1,
        })
    }

    /// `cG⁻¹` of the pair at `s` into `out` (length `n_eq`).
    fn left_into(&self, s: &Source, n_eq: usize, out: &mut [f64]) {
        let row = |l: usize| &self.left[l * n_eq..(l + 1) * n_eq];
        let (a, ca) = s.left[0];
        if s.terms == 1 {
            for (o, v) in out.iter_mut().zip(row(a)) {
                *o = ca * v;
            }
        } else {
            let (b, cb) = s.left[1];
            for ((o, va), vb) in out.iter_mut().zip(row(a)).zip(row(b)) {
                *o = ca * va + cb * vb;
            }
        }
    }
}

impl Default for Buffers {
    fn default() -> Self {
        Buffers {
            b: Vec::new(),
            u: Vec::new(),
            lcp: (Mat::zeros(0, 0), Col::zeros(0), Shear::default()),
            u_ready: false,
            u_current: false,
            prep: Prepared::default(),
        }
    }
}

/// Resize `mm` to m×m and `q` to m and fill them: `q_l = q_of(l)`, `M_le = m_of(l, e)`.
fn fill(
    mm: &mut Mat<f64>,
    q: &mut Col<f64>,
    m: usize,
    q_of: impl Fn(usize) -> f64,
    m_of: impl Fn(usize, usize) -> f64,
) {
    q.resize_with(m, |_| 0.0);
    for (l, v) in q.as_mut_slice().iter_mut().enumerate() {
        *v = q_of(l);
    }
    mm.resize_with(m, m, |_, _| 0.0);
    for e in 0..m {
        for (l, v) in mm.col_as_slice_mut(e).iter_mut().enumerate() {
            *v = m_of(l, e);
        }
    }
}

/// Critical-node kinds in a rate problem.
#[derive(Debug, Clone, Copy)]
pub(super) enum Kind {
    /// Closed, at the slip boundary in direction `s`: `z = s v̇ ⊥ (s Q̇ + f Ṗ)/φ`.
    SlipBoundary(f64),
    /// At the apex with friction: `(ẇ, v̇⁺, v̇⁻) ⊥ (Ṗ, (Q̇ + fṖ)/φ, (fṖ − Q̇)/φ)`.
    Apex,
    /// At the apex, frictionless (shear stays in the equality set): `ẇ ⊥ Ṗ`.
    ApexNormal,
}

/// One LCP column / row pair: unknown `sign · ẋ[dof]`, complementary `row · Ṙ`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Comp {
    pub(super) node: usize,
    pub(super) dof: usize,
    pub(super) sign: f64,
    pub(super) row: Row,
}

/// The critical set sorted by what each node is.
#[derive(Default)]
struct Critical {
    /// LCP pairs, grouped by node.
    comps: Vec<Comp>,
    /// `(node, kind, first comp)` of every node in the LCP.
    kinds: Vec<(usize, Kind, usize)>,
    /// Temporary equalities (frictionless shear) while the LCP is solved.
    extra_eq: Vec<Pair>,
    /// Critical nodes whose state follows from the forces alone.
    fixed: Vec<(usize, NodeState)>,
}

/// Rate tolerances: force rates `1e-9 ‖ΔF‖∞`, displacement rates that over `k`.
#[derive(Debug, Clone, Copy)]
struct RateTols {
    scale: f64,
    rate: f64,
    vrate: f64,
}

impl Exact<'_> {
    /// Sort the critical nodes from the current forces.
    fn critical(&self, crit: &[usize], x: &Col<f64>, r: &Col<f64>, tol: Tols) -> Critical {
        let n = self.n();
        let mut c = Critical::default();
        for &j in crit {
            let f = self.sys.friction[j];
            let (p, w) = (r[n + j], x[n + j]);
            if w > tol.x {
                c.fixed.push((j, NodeState::Open));
                continue;
            }
            if f == 0.0 {
                // Frictionless: the shear is always an equality (Q = 0).
                c.extra_eq.push(self.pairs_of(j, NodeState::SlipPos)[0]);
                if p <= tol.f {
                    c.kinds.push((j, Kind::ApexNormal, c.comps.len()));
                    c.comps.push(Comp {
                        node: j,
                        dof: n + j,
                        sign: 1.0,
                        row: Row::single(n + j),
                    });
                } else {
                    c.fixed.push((j, NodeState::SlipPos));
                }
                continue;
            }
            let (gp, gm) = self.friction_gaps(j, r);
            let q = r[j];
            // The apex is the cone's vertex, `P = Q = 0`. A node at `P ≈ 0` that carries
            // shear (possible only for f > 1: on the cone `|Q| ≤ fP`) cannot open before
            // its shear is released: it is on the slip boundary `sQ + fP = 0`, s = −sign Q.
            if p <= tol.f && q.abs() <= 2.0 * tol.f {
                c.kinds.push((j, Kind::Apex, c.comps.len()));
                c.comps.push(Comp {
                    node: j,
                    dof: n + j,
                    sign: 1.0,
                    row: Row::single(n + j),
                });
                for s in [1.0, -1.0] {
                    c.comps.push(Comp {
                        node: j,
                        dof: j,
                        sign: s,
                        row: Row::friction(j, n, s, f),
                    });
                }
            } else if gp <= tol.f || gm <= tol.f || p <= tol.f {
                // On the slip boundary `sQ + fP = 0` with P ≥ 0, sQ ≤ 0: the sign of Q is
                // the direction when Q is resolved (for a huge f the two gaps differ by
                // 2Q/f, below their round-off).
                let s = if q.abs() > tol.f {
                    -q.signum()
                } else if gp <= gm {
                    1.0
                } else {
                    -1.0
                };
                c.kinds.push((j, Kind::SlipBoundary(s), c.comps.len()));
                c.comps.push(Comp {
                    node: j,
                    dof: j,
                    sign: s,
                    row: Row::friction(j, n, s, f),
                });
            } else {
                c.fixed.push((j, NodeState::Stick));
            }
        }
        c
    }

    /// Solve the rate problem for `crit` (plus any node found inconsistent), update the
    /// states and the equality set, and return `(ẋ, Ṙ)`.
    pub(super) fn resolve(
        &mut self,
        mut crit: Vec<usize>,
        df: &Col<f64>,
        x: &Col<f64>,
        r: &Col<f64>,
        tol: Tols,
        g: f64,
    ) -> Result<(Col<f64>, Col<f64>), SegmentFailure> {
        let n = self.n();
        let ks = &self.sys.stiffness;
        let scale = df.amax().max(f64::MIN_POSITIVE);
        let rt = RateTols {
            scale,
            rate: 1e-9 * scale,
            vrate: 1e-9 * scale / self.k,
        };
        let every = self.opts.refresh_every;
        let mut in_crit = vec![false; n];
        let mut widened = false;
        loop {
            crit.sort_unstable();
            crit.dedup();
            for &j in &crit {
                in_crit[j] = true;
                let u = self.buf.u_current.then_some(&mut self.buf.u);
                match self.eq.remove_node(ks, j, every, u) {
                    Ok(tracked) => self.buf.u_current &= tracked,
                    Err(Singular) => return Err(self.singular(g, vec![j])),
                }
            }
            let mut c = self.critical(&crit, x, r, tol);
            if !c.extra_eq.is_empty() {
                self.buf.u_current = false;
            }
            if self.eq.add(ks, &c.extra_eq, every).is_err() {
                return Err(self.singular(g, crit.clone()));
            }
            let z = if c.comps.is_empty() {
                Ok(Col::zeros(0))
            } else {
                self.solve_rate_lcp(&c.comps, &c.kinds, df, g)
            };
            // Remove the temporary frictionless shear pairs, then install the new states.
            if !c.extra_eq.is_empty() || c.comps.is_empty() {
                self.buf.prep.valid = false;
            }
            for p in &c.extra_eq {
                if self.eq.remove_node(ks, p.node, every, None).is_err() {
                    return Err(self.singular(g, vec![p.node]));
                }
            }
            let z = match z {
                Err(e @ SegmentFailure::NoRateSolution { .. }) if !widened => {
                    // The slipping nodes were held in their slip equalities, which forbids
                    // them to stop. Every one of them is on its slip boundary, so the rate
                    // problem with them as boundary nodes (slip on, or stick) is the full
                    // one: solve that before declaring that no rates exist.
                    widened = true;
                    let slipping: Vec<usize> = (0..n)
                        .filter(|&j| {
                            !in_crit[j]
                                && self.sys.friction[j] > 0.0
                                && matches!(self.states[j], NodeState::SlipPos | NodeState::SlipNeg)
                        })
                        .collect();
                    if slipping.is_empty() {
                        return Err(e);
                    }
                    crit.extend(slipping);
                    continue;
                }
                other => other?,
            };
            let ztol = 1e-9 * scale / self.k;
            for &(j, kind, c0) in &c.kinds {
                c.fixed.push((j, state_from(kind, &z, c0, ztol)));
            }
            let mut new_pairs = Vec::new();
            for &(j, st) in &c.fixed {
                // Frictionless closed nodes carry their shear equality in the SlipPos pair.
                let st_eff = if self.sys.friction[j] == 0.0 && st == NodeState::Stick {
                    NodeState::SlipPos
                } else {
                    st
                };
                self.states[j] = st_eff;
                new_pairs.extend(self.pairs_of(j, st_eff));
            }
            // The rates of the new set are solved in the bordering update's own pass.
            let mut u = std::mem::take(&mut self.buf.u);
            let rhs = |r: &Row| r.dot(df);
            let prep = std::mem::take(&mut self.buf.prep);
            let from_lcp: Option<Vec<Source>> = if prep.valid {
                new_pairs.iter().map(|p| prep.source_of(p)).collect()
            } else {
                None
            };
            let added = match from_lcp {
                // Nothing joins the set and `u` holds its rates, tracked through the downdates.
                _ if new_pairs.is_empty() && self.buf.u_current && u.len() == self.eq.pairs.len() => Ok(()),
                Some(es) => {
                    let n_eq = self.eq.pairs.len();
                    let fill = |t: usize, inv_b: &mut [f64], c_inv: &mut [f64]| {
                        let s = es[t];
                        for (o, v) in inv_b.iter_mut().zip(&prep.ue[s.ue * n_eq..(s.ue + 1) * n_eq]) {
                            *o = -(s.ue_sign * v);
                        }
                        prep.left_into(&s, n_eq, c_inv);
                    };
                    self.eq
                        .add_prepared(ks, &new_pairs, every, &fill, Some(((&rhs, &mut u), &prep.u0)))
                }
                None => self
                    .eq
                    .add_then_solve(ks, &new_pairs, every, Some((&rhs, &mut u))),
            };
            self.buf.prep = Prepared { valid: false, ..prep };
            if added.is_err() {
                return Err(self.singular(g, crit.clone()));
            }
            self.buf.u = u;
            self.buf.u_ready = true;
            self.buf.u_current = true;
            let (xdot, rdot) = self.checked_rates(df, rt, g, &crit)?;
            let violators = self.violators(&in_crit, x, r, (&xdot, &rdot), tol, rt);
            if violators.is_empty() {
                let mut xdot = xdot;
                // Clean round-off: stuck nodes have exactly zero rates.
                for j in 0..n {
                    if self.states[j] == NodeState::Stick {
                        xdot[j] = 0.0;
                        xdot[n + j] = 0.0;
                    }
                }
                return Ok((xdot, rdot));
            }
            crit.extend(violators);
        }
    }

    /// Rates `ẋ` from the equality set (stuck nodes fixed).
    fn rates(&mut self, df: &Col<f64>) -> Col<f64> {
        let (mut b, mut u) = (std::mem::take(&mut self.buf.b), std::mem::take(&mut self.buf.u));
        if !std::mem::take(&mut self.buf.u_ready) {
            u.clear();
            u.resize(self.eq.pairs.len(), 0.0);
            self.eq.solve_neg_into(|r| r.dot(df), &mut b, &mut u);
        }
        let mut xdot = Col::zeros(2 * self.n());
        for (p, val) in self.eq.pairs.iter().zip(u.iter()) {
            xdot[p.col] = *val;
        }
        (self.buf.b, self.buf.u) = (b, u);
        xdot
    }

    /// `Ṙ = df + Ks ẋ` using the sparsity of `ẋ`.
    fn force_rates(&self, df: &Col<f64>, xdot: &Col<f64>) -> Col<f64> {
        let mut r = df.clone();
        let ks = &self.sys.stiffness;
        let terms = xdot.iter().enumerate().map(|(c, &xd)| (xd, ks.col_as_slice(c)));
        super::simd::axpy_terms(r.as_mut_slice(), terms.filter(|t| t.0 != 0.0));
        r
    }

    /// Rates of the new equality set. The inverse is updated, not refactorised: check the
    /// equalities it solves and rebuild it from scratch if round-off has drifted (rarely
    /// needed); frictionless nodes get their slip direction as a label.
    fn checked_rates(
        &mut self,
        df: &Col<f64>,
        rt: RateTols,
        g: f64,
        crit: &[usize],
    ) -> Result<(Col<f64>, Col<f64>), SegmentFailure> {
        let n = self.n();
        let mut xdot = self.rates(df);
        let mut rdot = self.force_rates(df, &xdot);
        let residual = |eq: &super::eqset::EqSet, rdot: &Col<f64>| {
            eq.pairs.iter().map(|p| p.row.dot(rdot).abs()).fold(0.0, f64::max)
        };
        let drifted = |res: f64| res > 1e-10 * rt.scale || res.is_nan();
        if drifted(residual(&self.eq, &rdot)) {
            // The rates are corrections of earlier ones: solve them afresh first.
            xdot = self.rates(df);
            rdot = self.force_rates(df, &xdot);
        }
        if drifted(residual(&self.eq, &rdot)) {
            if self.eq.rebuild(&self.sys.stiffness).is_err() {
                return Err(self.singular(g, crit.to_vec()));
            }
            self.rebuilds += 1;
            xdot = self.rates(df);
            rdot = self.force_rates(df, &xdot);
        }
        for j in 0..n {
            if self.sys.friction[j] == 0.0 && self.states[j] != NodeState::Open {
                self.states[j] = if xdot[j] < 0.0 {
                    NodeState::SlipNeg
                } else {
                    NodeState::SlipPos
                };
            }
        }
        Ok((xdot, rdot))
    }

    /// Nodes outside the critical set whose laws the new rates violate: a stuck node on a
    /// slip boundary moving outwards, a slipping node whose slip would reverse or that is
    /// at `P = 0` with `Ṗ < 0`, an open node at `w = 0` closing.
    fn violators(
        &self,
        in_crit: &[bool],
        x: &Col<f64>,
        r: &Col<f64>,
        rates: (&Col<f64>, &Col<f64>),
        tol: Tols,
        rt: RateTols,
    ) -> Vec<usize> {
        let n = self.n();
        let (xdot, rdot) = rates;
        let mut out = Vec::new();
        for j in 0..n {
            if in_crit[j] {
                continue;
            }
            let f = self.sys.friction[j];
            let (p, w) = (r[n + j], x[n + j]);
            let (pd, vd, wd) = (rdot[n + j], xdot[j], xdot[n + j]);
            let bad = match self.states[j] {
                NodeState::Stick => {
                    let (gp, gm) = self.friction_gaps(j, r);
                    let (dp, dm) = self.friction_gaps(j, rdot);
                    (gp <= tol.f && dp < -rt.rate) || (gm <= tol.f && dm < -rt.rate)
                }
                NodeState::SlipPos | NodeState::SlipNeg if f == 0.0 => p <= tol.f && pd < -rt.rate,
                NodeState::SlipPos | NodeState::SlipNeg => {
                    let s = if self.states[j] == NodeState::SlipPos {
                        1.0
                    } else {
                        -1.0
                    };
                    let (a, ad) = (self.apex_gap(j, s, r), self.apex_gap(j, s, rdot));
                    s * vd < -rt.vrate || (a <= tol.f && ad < -rt.rate)
                }
                NodeState::Open => w <= tol.x && wd < -rt.vrate,
            };
            if bad {
                out.push(j);
            }
        }
        out
    }

    /// Build and solve the condensed rate LCP for `comps`; prove uniqueness of the
    /// resulting rates ([`Exact::prove_unique`]).
    fn solve_rate_lcp(
        &mut self,
        comps: &[Comp],
        kinds: &[(usize, Kind, usize)],
        df: &Col<f64>,
        g: f64,
    ) -> Result<Col<f64>, SegmentFailure> {
        let ks = &self.sys.stiffness;
        let m = comps.len();
        let n_eq = self.eq.pairs.len();
        // lk[l·n_eq + p] = row_l · Ks[:, col_p] for the equality pairs p.
        let sym = self.eq.symmetric();
        let couple = |pairs: &[Pair], rows: &mut dyn Iterator<Item = Row>| -> Vec<f64> {
            let mut out = Vec::new();
            for l in rows {
                row_times_cols(ks, sym, &l, pairs, &mut out);
            }
            out
        };
        // The shear rows `Q_j` of the comps' nodes (for [`Shear`]).
        let shear_rows: Vec<Row> = comps.iter().map(|c| Row::single(c.node)).collect();
        let lq = couple(&self.eq.pairs, &mut shear_rows.iter().copied());
        let lk = couple(&self.eq.pairs, &mut comps.iter().map(|c| c.row));
        // The rows and right-hand sides of the pass (see [`Prepared`]): every comp's own,
        // except an apex node's `v̇±` (`b` of `v̇⁻` is `−b` of `v̇⁺`; their rows combine
        // `Q_j` and `P_j`), whose node contributes the row `Q_j` instead.
        let mut prep = std::mem::take(&mut self.buf.prep);
        let mut twin = vec![false; m];
        prep.apex.clear();
        for &(j, kind, c0) in kinds {
            if matches!(kind, Kind::Apex) {
                twin[c0 + 1] = true;
                twin[c0 + 2] = true;
                prep.apex.push((j, c0, 0));
            }
        }
        let mut lefts = std::mem::take(&mut prep.left);
        lefts.clear();
        prep.left_of.clear();
        let mut rows = 0;
        for e in 0..m {
            if twin[e] {
                prep.left_of.push(None);
            } else {
                lefts.extend_from_slice(&lk[e * n_eq..(e + 1) * n_eq]);
                prep.left_of.push(Some(rows));
                rows += 1;
            }
        }
        for a in &mut prep.apex {
            lefts.extend_from_slice(&lq[a.1 * n_eq..(a.1 + 1) * n_eq]);
            a.2 = rows;
            rows += 1;
        }
        // u0 = −G⁻¹ (row · ΔF), per comp e ue[e·n_eq + p], the equality-set rates per unit
        // of comp e's unknown, and the left products that a bordering update by the comps'
        // nodes needs ([`Prepared`]), all in one pass over G⁻¹.
        // u0 is known when the rates of the set have been tracked since its last solve.
        let known = self.buf.u_current && self.buf.u.len() == n_eq;
        let mut b = std::mem::take(&mut self.buf.b);
        b.clear();
        if !known {
            b.extend(self.eq.pairs.iter().map(|p| -p.row.dot(df)));
        }
        // The v̇⁻ comp of an apex node is solved as its v̇⁺ comp (slot `e − 1`), negated.
        let solved = |e: usize| !(twin[e] && e > 0 && twin[e - 1] && comps[e - 1].node == comps[e].node);
        for (e, c) in comps.iter().enumerate() {
            if solved(e) {
                b.extend(self.eq.pairs.iter().map(|p| -(c.sign * p.row.dot_col(ks, c.dof))));
            }
        }
        let mut all = vec![0.0; b.len()];
        let mut left_out = vec![0.0; lefts.len()];
        self.eq.solve_and_left(&b, &mut all, &lefts, &mut left_out);
        prep.left = left_out;
        self.buf.b = b;
        let (u0, solves) = if known {
            (self.buf.u.clone(), all)
        } else {
            let ue = all.split_off(n_eq);
            (all, ue)
        };
        let mut ue = std::mem::take(&mut prep.ue);
        ue.clear();
        let mut slot = 0;
        for e in 0..m {
            if solved(e) {
                ue.extend_from_slice(&solves[slot * n_eq..(slot + 1) * n_eq]);
                slot += 1;
            } else {
                let prev = (e - 1) * n_eq;
                for p in 0..n_eq {
                    let v = -ue[prev + p];
                    ue.push(v);
                }
            }
        }
        let ue_of = |e: usize| &ue[e * n_eq..(e + 1) * n_eq];
        let dotv = super::simd::dot;
        fn row_of(v: &[f64], l: usize, n: usize) -> &[f64] {
            &v[l * n..(l + 1) * n]
        }
        // The LCP `(M, q)` and its shear rows, in matrices kept between events.
        let (mut mm, mut q, mut shear) = std::mem::replace(
            &mut self.buf.lcp,
            (Mat::zeros(0, 0), Col::zeros(0), Shear::default()),
        );
        fill(
            &mut mm,
            &mut q,
            m,
            |l| comps[l].row.dot(df) + dotv(row_of(&lk, l, n_eq), &u0),
            |l, e| {
                dotv(row_of(&lk, l, n_eq), ue_of(e)) + comps[e].sign * comps[l].row.dot_col(ks, comps[e].dof)
            },
        );
        // Shear-rate rows of the comps' nodes, for the apex modes of f > 1 (see [`Shear`]).
        {
            let rows = &shear_rows;
            fill(
                &mut shear.m,
                &mut shear.q,
                m,
                |l| rows[l].dot(df) + dotv(row_of(&lq, l, n_eq), &u0),
                |l, e| {
                    dotv(row_of(&lq, l, n_eq), ue_of(e)) + comps[e].sign * rows[l].dot_col(ks, comps[e].dof)
                },
            );
            shear.huge.clear();
            shear
                .huge
                .extend(comps.iter().map(|c| self.sys.friction[c.node] > 1.0));
        }
        self.lcp_solves += 1;
        self.max_lcp = self.max_lcp.max(m);
        let nodes = || {
            let mut v: Vec<usize> = comps.iter().map(|c| c.node).collect();
            v.dedup();
            v
        };
        let sol = lemke_into(&mut self.lemke_work, &mm, &q, &LemkeOptions::default());
        let z = match sol.status {
            LcpStatus::Solved => col(self.lemke_work.z()),
            // Lemke is complete only for classes of M (P, copositive-plus, …) that a rate
            // problem with an apex node need not belong to: its ray termination is no proof
            // that no rates exist. Enumerate the blocks' modes when they are few enough.
            LcpStatus::RayTermination => match self.solve_by_modes(&mm, &q, &shear, comps) {
                Some(z) => z,
                None => return Err(SegmentFailure::NoRateSolution { g, nodes: nodes() }),
            },
            other => {
                return Err(SegmentFailure::LcpFailed {
                    g,
                    message: format!("Lemke on the rate problem of nodes {:?}: {other:?}", nodes()),
                });
            }
        };
        // Net rate map: z ↦ ẋ on U and on the critical dofs.
        let net = |z: &Col<f64>| -> Vec<f64> {
            let mut out: Vec<f64> = (0..n_eq)
                .map(|p| (0..m).map(|e| ue[e * n_eq + p] * z[e]).sum())
                .collect();
            let mut crit_dofs: Vec<(usize, f64)> = Vec::new();
            for (e, c) in comps.iter().enumerate() {
                match crit_dofs.iter_mut().find(|(d, _)| *d == c.dof) {
                    Some((_, v)) => *v += c.sign * z[e],
                    None => crit_dofs.push((c.dof, c.sign * z[e])),
                }
            }
            out.extend(crit_dofs.into_iter().map(|(_, v)| v));
            out
        };
        let rate_tol = 1e-7 * (df.amax() / self.k).max(f64::MIN_POSITIVE);
        let proof = self.prove_unique(&mm, &q, &shear, comps, &z, &net, rate_tol, g);
        self.buf.lcp = (mm, q, shear);
        prep.comps.clear();
        prep.comps.extend_from_slice(comps);
        prep.ue = ue;
        prep.u0 = u0;
        prep.valid = true;
        self.buf.prep = prep;
        proof.map(|()| z)
    }

    /// A solution of the rate LCP `(M, q)` found by enumerating each independent block's
    /// node modes ([`enumerate_modes`]), or `None` when a block has no solution (then none
    /// exists) or more than `2^enumerate_max` modes (then the question stays open).
    fn solve_by_modes(
        &mut self,
        mm: &Mat<f64>,
        q: &Col<f64>,
        shear: &Shear,
        comps: &[Comp],
    ) -> Option<Col<f64>> {
        let mut z = Col::zeros(comps.len());
        for block in blocks(mm, comps) {
            let sols = enumerate_modes(mm, q, shear, &block, self.opts.enumerate_max, &mut self.modes_lu)?;
            let zb = sols.into_iter().next()?;
            for (&e, v) in block.iter().flatten().zip(zb.iter()) {
                z[e] = *v;
            }
        }
        Some(z)
    }
}

/// State of a critical node read off its LCP unknowns (`ztol` in rate units).
fn state_from(kind: Kind, z: &Col<f64>, c0: usize, ztol: f64) -> NodeState {
    match kind {
        Kind::SlipBoundary(s) => {
            if z[c0] > ztol {
                if s > 0.0 {
                    NodeState::SlipPos
                } else {
                    NodeState::SlipNeg
                }
            } else {
                NodeState::Stick
            }
        }
        Kind::Apex => {
            let net = z[c0 + 1] - z[c0 + 2];
            if z[c0] > ztol {
                NodeState::Open
            } else if net > ztol {
                NodeState::SlipPos
            } else if net < -ztol {
                NodeState::SlipNeg
            } else {
                NodeState::Stick
            }
        }
        Kind::ApexNormal => {
            if z[c0] > ztol {
                NodeState::Open
            } else {
                NodeState::SlipPos
            }
        }
    }
}
