//! # crackdamp
//!
//! Frictional energy dissipation (hysteretic damping) of a cracked elastic plate under
//! cyclic loading, after Kachanov's first-order crack interaction model as used in
//! "Frictional energy dissipation in materials containing cracks" (JMPS, 2011).
//!
//! Roles:
//! - **Problem**: a [`geometry::CrackSet`] (validated cracks) and a
//!   [`material::Material`], loaded by far-field stresses ([`loading::Stress`]), define
//!   the discrete frictional system [`system::FrictionSystem`]: stiffness `Ks`
//!   ([`influence`]), mean load `F0` and amplitude `F1` (Eq. 40).
//! - **Closed forms**: [`uncoupled`] (Appendix A, Eq. 44) and the open-crack response
//!   [`elastic`].
//! - **Populations**: [`population`] (random crack sets, Eq. 42's interaction coefficient).
//!
//! Data flows one way: cracks + material → stiffness; stresses → nodal loads;
//! stiffness + loads + friction → evolution → dissipation.
//!
//! Conventions (see `errata.md` of the paper): unknowns `[v_1..v_N, w_1..w_N]`, forces
//! `[Q_1..Q_N, P_1..P_N]`, P compressive positive, stresses tension positive, all
//! indices 0-based.

#![deny(missing_docs)]
#![deny(clippy::float_cmp)]

pub mod elastic;
pub mod error;
pub mod geometry;
pub mod influence;
pub mod lcp;
pub mod loading;
pub mod material;
pub mod population;
pub mod shakedown_sparse;
pub mod solver;
pub mod sparse;
pub mod spatial;
pub mod system;
pub mod uncoupled;
