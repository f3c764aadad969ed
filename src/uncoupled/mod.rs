//! The uncoupled solution: every crack is a single frictional node with its own spring
//! `k = C_jj` (Appendix A), its dissipation per cycle in closed form (Eq. 44, with the
//! errata's extension to `P0 ≤ 0`), the sums over a crack set, and an exact single-node
//! quasi-static solver that proves Eq. (44) independently.
//!
//! # One node (Appendix A)
//! With the project's sign conventions (errata; laws (15)–(20)) a node has slip `v`,
//! opening `w` and forces
//!
//! ```text
//! Q = Q0 + Q1 g + k v,   P = P0 + P1 g + k w,   g cycling  0 → 1 → −1 → 1 → …
//! ```
//!
//! `Q0 + Q1 g`, `P0 + P1 g` are the bilateral forces (`Q^w`, `P^w` of Eq. 40; P
//! compressive positive), `k` the self-stiffness (`A_jj = C_jj`, Eq. 34), `f` the
//! friction coefficient. Symbols: `p0, p1, q1, q0` in code are `P0, P1, Q1, Q0`; `f` is
//! the paper's `f`; `w` (the energy) is the paper's `W`. A mean shear `Q0` only shifts
//! the slip `v` by `−Q0/k` once the node has slipped or opened, so it does not change
//! the dissipation per cycle. Eq. (44), written with `|P1|`, `|Q1|` (the paper derives
//! it for `P1, Q1 > 0` and extends it by symmetry `g → −g`, `v → −v`):
//!
//! ```text
//! W = 0                                                   P0 + |P1| ≤ 0            (always open)
//!   = 0                                                   |P1| < P0, |Q1| ≤ f P0   (shakedown)
//!   = 4f|Q1|(|Q1| − fP0)(P0|Q1| − fP1²) / (k(Q1² − f²P1²)) |P1| < P0, |Q1| > f P0   (slip, closed)
//!   = 0                                                   |P1| ≥ P0, |Q1| ≤ f|P1|  (opens, sticks)
//!   = f|Q1|(|Q1| − f|P1|)(P0 + |P1|)² / (k|P1|(|Q1| + f|P1|)) |P1| ≥ P0, |Q1| > f|P1|  (opens, slips)
//! ```
//!
//! (the separation branches hold for `−|P1| < P0 ≤ |P1|`, errata). At `|P1| = P0` the
//! two slip formulas agree, so the choice of branch on that line does not matter.
//!
//! # Crack sets
//! Crack `j` under `S(t) = p0 (S0 + λ g(t) S1)` has `P0_j = P^w_j(p0 S0)`,
//! `P1_j = λ P^w_j(p0 S1)`, `Q1_j = λ Q^w_j(p0 S1)` (Eq. 40) and `k = C_jj = mat.k()`;
//! ignoring crack interaction (`B = 0`, and also `A`, `C` off-diagonal) the total is
//! `W = Σ_j W_j` and `W* = W μ / ((κ + 1) p0² ā²)` (Eq. 43, errata).
//!
//! # Units
//! The sums work in non-dimensional form: lengths divided by a reference length (ā for a
//! crack set, the first crack's `a` for a stream), stresses by `p0`, the spring by `k`.
//! Eq. (44) is homogeneous of degree 2 in the forces and −1 in `k`, so the dimensional
//! `W_j = W_j^nd (p0 a_ref)² / k` and `W* = (π/16) Σ W_j^nd / (ā/a_ref)²` (because
//! `μ / ((κ + 1) k) = π/16`, Eq. 34). Any consistent units therefore give the same `W*`,
//! thresholds and branches up to the rounding of the scaling; a total `W` outside the
//! `f64` range is an input error naming `p0` ([`crate::numerics::to_units`]).
//!
//! # Roles and files
//! *Problem*: [`SingleNode`] (one node) or a crack set + material + [`LoadCase`]
//! ([`dissipation`]). *Closed form*: [`SingleNode::eq44`] (`eq44.rs`). *Algorithm*:
//! [`single_node`] (`single_node.rs`, event-driven, exact up to round-off), settings
//! [`SingleNodeSettings`]. *Results*: [`SingleNodeResult`] (with a [`SingleNodeStatus`]
//! and a trace of [`NodeEvent`]s), [`UncoupledResult`] (`set.rs`). *At scale*:
//! [`dissipation_sum`], [`dissipation_streaming`], [`csv_stream`] (`stream.rs`: 10⁷
//! cracks in O(1) memory beyond the input, about 10 ns per crack per thread).
//!
//! [`LoadCase`]: crate::loading::LoadCase

mod eq44;
mod node_bound;
mod set;
mod single_node;
mod stream;

pub use eq44::*;
pub use node_bound::*;
pub use set::*;
pub use single_node::*;
pub use stream::*;

/// The fast `sin_cos` of the streaming sum, now in [`crate::numerics`]; re-exported here
/// so that `crate::uncoupled::sin_cos_fast` keeps working.
pub use crate::numerics::sin_cos_fast;
