//! Shakedown load bounds `λ1 ≤ λ2` of the coupled discrete frictional system and the
//! uncoupled (Melan, crack-by-crack) bound (Section 4.2; Ahn, Bertocchi & Barber 2008).
//!
//! # Setting
//!
//! Complete contact (`w = 0`), periodic load `g(t) ∈ [−1, 1]`:
//!
//! ```text
//! Q(v, g) = Q0 + λ g Q1 + A v,      P(v, g) = P0 + λ g P1 + D v,
//! ```
//!
//! with `Ks = [[A, B], [D, C]]` ([`FrictionSystem::stiffness`], symmetric so `B = Dᵀ`),
//! `[Q0; P0]` = [`FrictionSystem::mean_load`], `[Q1; P1]` = [`FrictionSystem::amplitude`].
//! A constant slip vector `v` is *safe* at load factor `λ` if every node sticks over the
//! whole cycle: `±Q_j(v, g) − f_j P_j(v, g) ≤ 0` and `P_j(v, g) ≥ 0` for all `g ∈ [−1, 1]`.
//! The forces are affine in `g`, so only `g = ±1` matter (4N friction rows). `S(λ)` is the
//! set of safe `v` (the *safe region*; [`admissible_slip_polytope`] returns it as
//! `G v ≤ h`, [`safe_slip`] a central point of it).
//!
//! Paper symbols in the code: `lambda1`, `lambda2` (λ1, λ2), `q0, p0, q1, p1` (Q0, P0,
//! Q1, P1 of one node), `f` (friction coefficient), `k` (self-stiffness `A_jj`), `a`, `d`
//! (the blocks `A`, `D` of `Ks`).
//!
//! # Only 2N rows matter (exact for λ ≥ 0)
//!
//! Row `(s, j)` (`s = ±1`: forward / backward limit) reads
//! `(s A_j − f_j D_j)·v + λ g (s Q1_j − f_j P1_j) ≤ f_j P0_j − s Q0_j`. For `λ ≥ 0` the
//! larger left side is at `g_s = sgn(s Q1_j − f_j P1_j)` — the *more restrictive extreme* —
//! and `max_g λ g c = λ |c|`, so the pair of `g`-rows collapses exactly to
//!
//! ```text
//! (s A_j − f_j D_j)·v + λ c^s_j ≤ h^s_j,   c^±_j = |Q1_j ∓ f_j P1_j|,  h^±_j = f_j P0_j ∓ Q0_j.
//! ```
//!
//! `P_j ≥ 0` is implied when `f_j > 0` (half the sum of the two rows is `−f_j P_j ≤ 0`), so
//! contact rows `−D_j·v + λ|P1_j| ≤ P0_j` are kept only for frictionless nodes. `S(λ)` is
//! decreasing in `λ` (all `c ≥ 0`), hence `{λ ≥ 0 : S(λ) ≠ ∅} = [0, λ2]`.
//!
//! # Uncoupled bound (each node alone, Melan)
//!
//! One node with its own self-stiffness `k` and `D_jj = 0`: with `u = Q0 + k v` free (the
//! slip absorbs any mean shear), the two rows are `u ≤ f P0 − λ|Q1 − f P1|` and
//! `−u ≤ f P0 − λ|Q1 + f P1|`; a `u` exists iff their sum holds, and
//! `|a − b| + |a + b| = 2 max(|a|, |b|)` gives
//!
//! ```text
//! λ_u = f P0 / max(|Q1|, f |P1|) = min(f P0/|Q1|, P0/|P1|),
//! ```
//!
//! independent of `Q0` and `k` ([`melan_node_bound`]). It is *not* `f P0/(|Q1| + f|P1|)`:
//! that is the first-slip (elastic) limit from the state with zero mean shear, before the
//! slip has shifted the mean. The crack case reproduces Appendix A, Eq. (44): no slip for
//! `|P1| < P0, |Q1| < f P0`, i.e. `λ < λ_u`. When `f|P1| ≥ |Q1|` the bound is `P0/|P1|`:
//! the node reaches `P = 0` (it would open just above) and the bound is reported as
//! *separation-limited* — Eq. (44) then gives `W = 0` on the separation branch as well, so
//! it is not a dissipation threshold. `lambda_uncoupled = min_j λ_u,j`
//! ([`lambda_uncoupled`]).
//!
//! # λ2: the largest λ with a safe state
//!
//! `λ2 = max λ` subject to the 2N rows (jointly linear in `(v, λ)`); above `λ2` no safe
//! state exists, so the system cannot shake down from any initial condition. Its dual is
//! `min hᵀy` s.t. `Σ_r y_r [M_r, c_r] = [0, 1]`, `y ≥ 0`. With `t = y⁺ + y⁻`,
//! `u = y⁺ − y⁻` per node this is `A u = Dᵀ F t`, i.e. `u = G t` with `G = A⁻¹ Dᵀ F`.
//! For `D = 0` the dual forces `u = 0` and `λ2 = min_j λ_u,j` (Melan's theorem, Klarbring
//! et al. 2007).
//!
//! # λ1: the extremal-constraint criterion used here
//!
//! Generalising Ahn, Bertocchi & Barber (2008): cyclic slip becomes possible from *some*
//! initial condition once `S(λ)` contains a point where node `j` is at its forward limit
//! at its more restrictive extreme `g⁺_j` **and** at its backward limit at `g⁻_j`. We
//! compute `λ1^(j) = min λ` s.t. `v ∈ S(λ)`, rows `(+, j)` and `(−, j)` tight, `λ ≥ 0`, and
//! `λ1 = min_j λ1^(j)` (node `lambda1_node`, 0-based).
//!
//! *Why one combination of extremes suffices.* Of the four `(g_a, g_b) ∈ {±1}²`, a
//! combination with the less restrictive `g` tight forces the more restrictive row, which
//! exceeds it by `2λ|c|`, to be `≤ 0`: only `λ|c| = 0` is possible. Those combinations
//! therefore describe only the unloaded state `λ = 0` (or a node whose `c = 0`, where both
//! extremes coincide) and are not cyclic slip; the restrictive pair is the compressed rows.
//!
//! *Facts.* Both rows tight ⇔ the node's width `2(f P0_j − λβ_j + f (Dv)_j)` vanishes
//! (`β_j = max(|Q1_j|, f|P1_j|)`). With `D = 0` this fixes `λ = λ_u,j`, feasible only if
//! `λ_u,j ≤ λ2`, so `λ1 = λ2 = min_j λ_u,j` (Melan). In general `λ1 ≤ λ2`: the LP for λ2
//! is optimal at a vertex with N+1 independent tight rows among the 2N, so some node has
//! both rows tight (pigeonhole; frictional nodes only). Frictionless nodes cannot dissipate
//! (`Q ≡ 0`) and are excluded from λ1.
//!
//! *What it does not prove.* The criterion is of necessary type: it locates the first `λ`
//! at which a safe state puts a node on both slip limits. It does **not** prove that every
//! initial condition shakes down for `λ < λ1` (a periodic slip orbit need not pass through
//! a safe state — orbits can be born at finite amplitude), nor that some initial condition
//! fails to shake down for `λ1 < λ < λ2` (the slip of node `j` redistributes forces and may
//! still lead to a safe state). Only `λ > λ2 ⇒ no shakedown` is a theorem here. Check
//! against simulation before relying on λ1.
//!
//! # Separation
//!
//! A bound is *separation-limited* (status [`ShakedownStatus::SeparationLimited`], with the
//! node) when its optimum needs `P_j = 0` at some `g`: for `f_j > 0` that is exactly a node
//! with both rows tight at the *same* extreme (`f|P1| > |Q1|`). The number returned is the
//! complete-contact bound, never `None`. What it means: above a separation-limited λ2 no
//! state *in complete contact* is safe, but the node named can open and reclose without
//! slipping, so a start may still shake down above it (with that crack opening in every
//! cycle); the theorem "above λ2 no start shakes down" holds only for states that stay in
//! contact. No node can reach `P = 0` before `λ2` at the safe slip: `v ∈ S(λ)` implies
//! `P ≥ 0` (see above).
//!
//! # Units
//!
//! The LPs are solved in non-dimensional form: slips by `F/k` (`k` the mean diagonal of
//! `Ks`, `F` the largest mean or amplitude force), forces by `F`, every row normalised to
//! unit length. Every tolerance below is relative to those scales, so λ1, λ2, the nodes
//! and the statuses do not depend on the units of μ, p0 and the lengths (tested over
//! scalings from 1e-9 to 1e12). A λ below `ZERO_LAMBDA_REL` = 1e-12 times the problem's
//! own λ scale (`max h / max c` over the rows) is round-off and reported as 0.
//!
//! # Methods and cost
//!
//! Two independent LP methods ([`LpMethod`]):
//! - [`LpMethod::Simplex`] (default): a dense dual simplex written for this structure
//!   (`simplex`), returning the optimal *vertex* with its own certificate. It factors one
//!   dense `(N+1)²` basis (faer's blocked LU) and changes it by product-form updates, O(N²)
//!   each, refactorising every `REFACTOR_EVERY` updates; Devex pricing; a long-step ratio
//!   test that moves a node to its opposite face instead of pivoting when the entering row
//!   stays violated (the analogue of bound flipping). Its start (`crash`) is, for λ2 with
//!   N ≥ `IPM_MIN` and no frictionless node, the basis of a dense primal–dual interior
//!   point in `z = A v` coordinates (`ipm`, O(N³) per iteration, 10–15 iterations), which
//!   the simplex then only certifies; otherwise a dual-feasible basis from the fixed point
//!   `t = ±e_s + |G t|`, `G = A⁻¹ Dᵀ F` (for λ2 at N ≥ `MULTI_SOURCE_MIN` first from a
//!   reduced LP of the weakest 3N/5 nodes), and if none exists (`A` not positive definite,
//!   `G` not contracting) an artificial box (exact, O(N) more pivots). The final vertex is
//!   re-solved with two steps of iterative refinement and both feasibilities are re-checked
//!   on all rows ([`LpCertificate`]); above `CERT_TOL` the LP is `SolverFailed`, never a
//!   plausible number.
//! - [`LpMethod::InteriorPoint`]: clarabel at gap/feasibility tolerance 1e-10 (`clarabel`),
//!   polished to a vertex by the dual simplex from the `N + 1` rows with the largest duals
//!   where that basis is dual feasible; otherwise its value is returned with its residuals
//!   (λ good to about 1e-10 relative), unless clarabel only reached `AlmostSolved`. Its KKT
//!   system is dense (the coupling decays as `1/r²`): an independent check for small N.
//!
//! λ1 needs one LP per node. Nodes are excluded first by a rigorous a-priori bound
//! ([`a_priori_bounds`], an enclosure of `S(0)`), then by the weak-duality bound of the
//! node's own fixed-point dual, and only the remaining candidates are solved (a few at
//! N = 1000), in order of increasing bound, in rounds of 1, 2, 4, … 16 node LPs solved in
//! parallel against the best value at the round's start (so the result and every count are
//! the same whatever the number of threads). The pruning is exact: a node is skipped only
//! if its lower bound exceeds the best value found.
//!
//! Memory of the dense model about `DENSE_BYTES_PER_N2 · N²` bytes ([`dense_bytes`]);
//! time about O(N³) for λ2 (G and the interior point) plus O(N²) per simplex pivot. For
//! more cracks the sparse operator's λ2 and λ1 ([`large_n`]) are used; `bounds` chooses by
//! [`crate::solver::auto::choose_bounds_model`]. Measurements and the approaches tried are
//! in `docs/performance.md` (shakedown section).
//!
//! # Files
//!
//! `melan` (one node alone), `polytope` (the safe region), `enclosure` (LP-free
//! bounds), `model` (the compressed rows), `simplex` (LU/eta file and dual simplex),
//! `crash`, `ipm`, `clarabel`, `lp` (one LP by either method), `lambda2`,
//! `lambda1`, `bounds` (all bounds, the one result type), [`large_n`].

#![allow(clippy::needless_range_loop)] // dense kernels index several arrays by one index

use crate::dense::{Col, ColExt, Mat, MatExt};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::LoadCase;
use crate::material::Material;
use crate::solver::auto::{BoundsChoice, BoundsModel};
use crate::system::{Coupling, FrictionSystem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

mod bounds;
mod clarabel;
mod crash;
mod enclosure;
mod ipm;
mod lambda1;
mod lambda2;
pub mod large_n;
mod lp;
mod melan;
mod model;
mod options;
mod polytope;
mod simplex;
mod status;
#[cfg(test)]
mod tests;
mod verify;

pub use bounds::*;
pub use enclosure::*;
pub use lambda1::*;
pub use lambda2::*;
pub use melan::*;
pub use options::*;
pub use polytope::*;
pub use status::*;
pub use verify::*;

use self::clarabel::*;
use crash::*;
use lp::*;
use model::*;
use simplex::factor::*;
use simplex::*;

/// Tolerances. Rows are normalised to unit length in scaled units (slip `v̂ = v k/F`,
/// forces / F), so slacks are distances relative to the force scale.
pub(crate) const PRIMAL_TOL: f64 = 1e-9;
/// Relative tolerance on multipliers.
pub(crate) const DUAL_TOL: f64 = 1e-11;
/// Relative pivot tolerance of the ratio test.
pub(crate) const PIVOT_TOL: f64 = 1e-9;
/// Residuals above this are not accepted as an answer.
pub(crate) const CERT_TOL: f64 = 1e-8;
/// Smallest N for which λ2 starts from the multi-source crash (of a reduced LP).
pub(crate) const MULTI_SOURCE_MIN: usize = 300;
/// Smallest N for which λ2 first tries the interior-point crash (`ipm`).
pub(crate) const IPM_MIN: usize = 100;
/// Product-form updates between refactorisations of the basis.
pub(crate) const REFACTOR_EVERY: usize = 256;
/// Artificial box `|x_i| ≤ BOX` (scaled units) of the fallback start.
pub(crate) const BOX: f64 = 1e5;
/// Relative tolerance for "tight" rows and `P = 0` when reporting (exact vertices).
pub(crate) const TIGHT_TOL: f64 = 1e-9;
/// The same for interior-point answers that could not be polished.
pub(crate) const TIGHT_TOL_IPM: f64 = 1e-6;
/// A bound below this times the problem's λ scale (`max |h| / max c` of the normalised
/// rows) is zero to round-off and reported as 0: a vertex solved with iterative
/// refinement has an error of a few ulps times the basis condition number relative to
/// that scale (measured ≤ 1e-14 on the test systems), so 1e-12 leaves a margin of 100.
pub(crate) const ZERO_LAMBDA_REL: f64 = 1e-12;
/// A normal force below this times the force scale is zero to round-off (when the node
/// at `P = 0` of a separation-limited bound is named).
pub(crate) const ZERO_FORCE_REL: f64 = 1e-12;
