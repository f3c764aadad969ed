//! # crackdamp
//!
//! Frictional energy dissipation (hysteretic damping) of a cracked elastic plate under
//! cyclic loading, after Kachanov's first-order crack interaction model as used in
//! "Frictional energy dissipation in materials containing cracks" (JMPS, 2011).
//!
//! Roles (as in russell's *System / Solver / Params / Output*):
//! - **Problem**: a [`geometry::CrackSet`] (validated cracks) and a
//!   [`material::Material`], loaded by far-field stresses ([`loading::Stress`]), define
//!   the discrete frictional system [`system::FrictionSystem`]: stiffness `Ks`
//!   ([`influence`], Eqs. 24–39), mean load `F0` and amplitude `F1` (Eq. 40); a
//!   [`solver::cycle::LoadProgram`] is the load path.
//! - **Settings**: [`solver::cycle::CycleOptions`], [`solver::exact::ExactOptions`]
//!   (each field documents its default and range; `validate()` checks them).
//! - **Algorithms**: the exact event-driven [`solver::exact::Exact`] (rate problems by
//!   [`lcp::lemke`]), the incremental [`solver::incremental::Incremental`], driven by
//!   [`solver::cycle::run_cycles`]; closed forms in [`uncoupled`] (Appendix A, Eq. 44) and
//!   [`elastic`] (open cracks).
//! - **Results**: [`solver::cycle::CycleResult`] (with a [`solver::cycle::RunStatus`]:
//!   a run that cannot guarantee its answer says so, it never returns a plausible number),
//!   [`uncoupled::UncoupledResult`], [`ensemble::EnsembleStats`].
//! - **Beyond first order**: [`galerkin`], a converging model with modes per crack and
//!   friction at points, producing a [`system::FrictionSystem`] with `Σ M_j` nodes that
//!   every solver above runs unchanged; [`models`] runs both models side by side (the
//!   model selection, the first-order model's error on each result, elastic and shakedown
//!   results of either model).
//! - **Around them**: [`population`] (random crack sets, Eq. 42), [`solver::init`]
//!   (admissible initial slips by hit-and-run), [`plot`] (figures).
//!
//! Data flows one way: cracks + material → stiffness ([`influence`], or the sparse
//! operator of [`large_n`]) → nodal system ([`system`]); stresses → nodal loads
//! ([`loading`]); system + loads + friction → evolution ([`solver`]) → dissipation →
//! studies ([`study`]) → tables and figures ([`plot`]). Method choice for `auto` is one
//! policy in [`solver::auto`].
//!
//! # Equations of the paper and where they are implemented
//!
//! | Eq. | what | function |
//! |---|---|---|
//! | 3–6, 9, 21 | single crack: displacement jump, self stiffness `k = 16μ/(π(κ+1))` | [`material::Material::k`], [`material::Material::kappa`] (plane stress κ = (3−ν)/(1+ν), errata) |
//! | 7–8, 12 | mean slip/opening, nodal forces, dissipation rate `Ẇ = −Q v̇` | [`solver::SegmentReport`] (per-node `W_j`), [`solver::exact::Exact`] |
//! | 15–20 | Coulomb laws (stick, slip, separation) | [`solver::exact::Exact`] (events and rate LCP, [`lcp::lemke`]), [`solver::incremental::Incremental`], [`large_n::node_step`] |
//! | 22–23, 31–34 | influence coefficients `A, B, D, C` (errata: factor −i, rotation `e^{−i(φ_j−φ_i)}`) | [`influence::pair_exact`], [`influence::stiffness_raw`], [`influence::symmetric_part`] |
//! | 24–28 | resultant force, `ψ`, `ψ_v`, `ψ_w` (errata: conjugate root, cancellation-free form) | [`influence::psi_v`], [`influence::psi_w`], [`influence::psi_vw`] |
//! | 29–30 | crack tips in the other crack's frame | [`influence::pair_exact`] |
//! | 35–37 | branch of `√(ζ² − a²)` (errata: principal argument) | [`influence::psi_vw`] |
//! | 38–39 | far-field coefficients (errata: the missing `D_ji`) | [`influence::pair_far_field`], [`influence::far_field_ok`]; FMM form in [`large_n::fmm`] |
//! | 40 | bilateral forces of a far-field stress | [`loading::crack_forces`], [`loading::nodal_forces`] |
//! | 41 | periodic load `S0 + λ S1 g(t)` | [`loading::LoadCase`], [`solver::cycle::LoadProgram`], [`solver::cycle::StressPath`] |
//! | 42 | interaction coefficient `I` | [`population::interaction_coefficient`] |
//! | 43, W* | mean semi-length, `W* = Wμ/((κ+1)p0²ā²)` | [`geometry::CrackSet::mean_a`], [`material::Material::w_star`] |
//! | §4.2 | shakedown bounds λ1 ≤ λ2, Melan (uncoupled) | [`shakedown::bounds`], [`shakedown::lambda2_bound`], [`shakedown::node_lambda1`], [`uncoupled::melan_node_bound`] (re-exported by `shakedown`) |
//! | §4.2 | admissible initial slips | [`solver::init`] |
//! | §5 | steady cycle, β | [`solver::cycle::run_protocol`], [`solver::cycle::run_cycles`] |
//! | 44 (App. A) | uncoupled dissipation of one crack (errata: P0 ≤ 0 extension) | [`uncoupled::eq44_detail`], [`uncoupled::SingleNode::eq44`]; sums [`uncoupled::dissipation`], [`uncoupled::dissipation_streaming`] |
//! | beyond first order | modes `φ_n = (4/π)√(1−t²)U_{n−1}(t)`, self block `k n δ_mn`, generalised forces `F_n = ∫τφ_n ds` | [`galerkin::basis`], [`galerkin::mode_loads`], [`galerkin::self_block`] |
//! | beyond first order | mode–mode interaction (resultants of mode n, Galerkin or moment projection, Bernstein-ellipse quadrature) | [`galerkin::kernel::mode_resultants`], [`galerkin::mode_stiffness`], [`galerkin::choose_modes`] |
//! | beyond first order | open / closed faces, stress intensity factors | [`galerkin::ModeElastic`], [`galerkin::sif`], [`elastic::OpenCracks::with_faces`] |
//! | beyond first order | friction at points (sine transform `S`, node forces `S⁻ᵀF`, stiffness `S⁻ᵀKS⁻¹`), per-crack report | [`galerkin::nodes`], [`galerkin::GalerkinSystem`], [`galerkin::crack_report`] |
//!
//! Conventions (see `errata.md` of the paper): unknowns `[v_1..v_N, w_1..w_N]`, forces
//! `[Q_1..Q_N, P_1..P_N]`, P compressive positive, stresses tension positive, all
//! indices 0-based.

//!
//! # Example
//!
//! ```
//! use crackdamp::geometry::{Crack, CrackSet};
//! use crackdamp::loading::{LoadCase, Stress};
//! use crackdamp::material::Material;
//! use crackdamp::solver::{NoTrace, cycle::{run_cycles, CycleOptions, LoadProgram}};
//! use crackdamp::system::{Coupling, FrictionSystem};
//!
//! // Two cracks under hydrostatic compression p0 = 1 with an oscillating shear λ p0.
//! let set = CrackSet::new(vec![Crack::new(0.0, 0.0, 0.1, 0.4), Crack::new(0.3, 0.05, 0.1, 1.1)])?;
//! let (s0, s1) = (Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
//! let sys = FrictionSystem::from_load_case(&set, &Material::default(), &LoadCase::new(0.6, s0, s1), Coupling::Full)?;
//! let res = run_cycles(&sys, &LoadProgram::proportional(&sys, 2.0), None, &CycleOptions::default(), &mut NoTrace);
//! assert!(res.converged && res.w.unwrap() > 0.0);
//! # Ok::<(), crackdamp::error::InputError>(())
//! ```

#![deny(missing_docs)]
#![deny(clippy::float_cmp)]

pub mod dense;
pub mod elastic;
pub mod ensemble;
pub mod error;
pub mod galerkin;
pub mod geometry;
pub mod influence;
pub mod large_n;
pub mod lcp;
pub mod loading;
pub mod material;
pub mod models;
pub mod numerics;
pub mod plot;
pub mod population;
pub mod samples;
pub mod shakedown;
pub mod solver;
pub mod spatial;
pub mod study;
pub mod system;
#[cfg(test)]
mod test_support;
pub mod uncoupled;
