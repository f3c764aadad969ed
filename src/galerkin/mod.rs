//! A converging higher-order crack model (Galerkin modes per crack, friction at points).
//!
//! The first-order model ([`crate::influence`]) gives each crack one mean slip and one mean
//! opening and lets cracks interact through their average tractions. Here crack `j` carries
//! `M_j` slip and `M_j` opening amplitudes on the modes of [`basis`]
//! (`(4/π) √(1 − t²) U_{n−1}(t)`, `t ∈ [−1, 1]` along the crack; mode 1 is the elliptic
//! profile, normalised so that its amplitude is the mean jump, the first-order unknown).
//! Mode–mode interactions are the Galerkin (work-conjugate) projections of the traction of
//! one mode on the other, so the stiffness is symmetric by reciprocity.
//!
//! Parts: [`basis`] (modes, closed-form self stiffness), [`kernel`] (resultant functions of
//! mode n and the quadrature rules with their Bernstein-ellipse point counts), the mode
//! stiffness [`mode_stiffness`] (`[Q; P] = F^w + K c`, [`mode_loads`]), the elastic solves
//! with open or closed frictionless faces and the stress intensity factors
//! ([`ModeElastic`], [`sif`]; the first-order model's is [`crate::elastic::OpenCracks`]), and the
//! per-crack mode counts of `--modes auto` ([`choose_modes`]).
//!
//! Friction acts at `M_j` points per crack, so the frictional problem is again a discrete
//! elastic Coulomb system ([`crate::system::FrictionSystem`]) with `Σ M_j` nodes, on which
//! every solver of [`crate::solver`] and [`crate::shakedown`] runs unchanged.

mod auto;
pub mod basis;
mod elastic;
pub mod kernel;
mod large_n;
mod layout;
pub mod nodes;
mod options;
mod report;
pub mod sparse;
mod stiffness;
mod system;

pub use auto::*;
pub use elastic::*;
pub use large_n::*;
pub use layout::*;
pub use options::*;
pub use report::*;
pub use sparse::{GalerkinSparse, GalerkinSparseOptions};
pub use stiffness::*;
pub use system::*;
