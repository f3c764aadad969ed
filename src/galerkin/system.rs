//! The higher-order model as a discrete elastic Coulomb system: friction at the nodes of
//! [`super::nodes`], so every solver of [`crate::solver`] and [`crate::shakedown`] runs on
//! it unchanged.
//!
//! With `M_j` modes on crack `j` (`T = Σ M_j`) the mode problem `[Q; P] = F^w + K c` (the
//! mode stiffness `K`, `2T × 2T`, and the mode loads of [`super::mode_loads`]) becomes, through
//! the node transform `Δ = S c`, `f = S⁻ᵀ F`,
//!
//! ```text
//! [Q; P]_node = S⁻ᵀ F^w + (S⁻ᵀ K S⁻¹) [Δ_v; Δ_w]
//! ```
//!
//! a [`FrictionSystem`] with `T` nodes, friction `f` at every node, on which the laws
//! (15)–(20) hold node by node. Node `i` belongs to crack [`GalerkinSystem::node_crack`]`[i]`,
//! in the order of [`ModeLayout`] (crack 0's nodes `q = 1..M_0`, then crack 1's, …).
//!
//! Cost: the mode stiffness, then `O(T² M)` for the node stiffness; two dense `2T × 2T`
//! matrices are held while it is built.

use super::nodes::{mode_amplitudes, node_forces, node_stiffness};
use super::{GalerkinOptions, ModeChoice, ModeLayout, Projection, mode_loads, self_stiffness_diagonal};
use crate::dense::Col;
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::loading::{LoadCase, Stress};
use crate::material::Material;
use crate::solver::cycle::{LoadProgram, StressPath};
use crate::system::{Coupling, FrictionSystem};

/// The node system of the higher-order model and the map back to the crack model.
#[derive(Debug, Clone)]
pub struct GalerkinSystem {
    /// The discrete system on the `T = Σ M_j` nodes.
    pub system: FrictionSystem,
    /// Modes (and nodes) per crack.
    pub layout: ModeLayout,
    /// The crack of every node (length `T`).
    pub node_crack: Vec<usize>,
    /// The projection the mode stiffness was built with.
    pub projection: Projection,
    /// The crack interaction kept.
    pub coupling: Coupling,
}

impl GalerkinSystem {
    /// The node system of crack set `set` under `case` (`S(t) = p0 (S0 + λ S1 g(t))`):
    /// modes per crack by `opts.modes`, mode stiffness by `opts.projection` (only its
    /// diagonal self blocks with [`Coupling::None`]), mean load and amplitude the node
    /// loads of `p0 S0` and `p0 S1`. Errors name the field (`friction`, `s0`, `modes`,
    /// `mode_tol`, …) or the memory that a dense `2T × 2T` matrix would need.
    pub fn from_load_case(
        set: &CrackSet,
        mat: &Material,
        case: &LoadCase,
        opts: &GalerkinOptions,
        coupling: Coupling,
    ) -> Result<Self, InputError> {
        case.validate()?;
        opts.validate()?;
        let layout = choose_layout(set, mat, opts.modes, coupling)?;
        let t = layout.total();
        crate::numerics::check_dense(
            &format!("the dense 2T×2T node stiffness for T = {t} nodes"),
            crate::numerics::dense_matrix_bytes(2 * t, 2 * t, 3),
        )?;
        let k_mode = mode_stiffness_for(set, mat, &layout, opts.projection, coupling)?;
        let k_node = node_stiffness(&layout, &k_mode);
        drop(k_mode);
        let node_crack = (0..layout.n_cracks())
            .flat_map(|j| std::iter::repeat_n(j, layout.modes(j)))
            .collect();
        let mean = crate::dense::col(&node_forces(
            &layout,
            &mode_loads(set, &layout, &case.mean_stress()),
        ));
        let amplitude = crate::dense::col(&node_forces(
            &layout,
            &mode_loads(set, &layout, &case.amplitude_stress()),
        ));
        // The node stiffness is congruent to the (symmetric positive definite) mode
        // stiffness and exactly symmetric: the system is built directly, as the
        // first-order one is, without a second O(T³) test.
        let system = FrictionSystem {
            stiffness: k_node,
            friction: vec![case.friction; t],
            mean_load: mean,
            amplitude,
        };
        Ok(GalerkinSystem {
            system,
            layout,
            node_crack,
            projection: opts.projection,
            coupling,
        })
    }

    /// Number of nodes `T = Σ M_j`.
    pub fn n_nodes(&self) -> usize {
        self.layout.total()
    }

    /// The node loads `S⁻ᵀ F^w(s)` of a remote stress `s` (absolute, not in units of `p0`).
    pub fn stress_forces(&self, set: &CrackSet, s: &Stress) -> Col<f64> {
        crate::dense::col(&node_forces(&self.layout, &mode_loads(set, &self.layout, s)))
    }

    /// A closed stress path at load factor `lambda` in node forces: the program of
    /// [`LoadProgram::stress_path`] with every vertex through [`Self::stress_forces`].
    pub fn stress_path(
        &self,
        set: &CrackSet,
        path: &StressPath,
        lambda: f64,
    ) -> Result<LoadProgram, InputError> {
        LoadProgram::stress_path_with(path, lambda, &|s| self.stress_forces(set, s))
    }

    /// Mode amplitudes `[c_v; c_w]` (length `2T`) of a node state `x = [Δ_v; Δ_w]`.
    pub fn amplitudes(&self, x: &[f64]) -> Vec<f64> {
        mode_amplitudes(&self.layout, x)
    }

    /// Mean slip and mean opening of every crack (the amplitudes of mode 1, the
    /// first-order model's unknowns `v`, `w`) of a node state `x`.
    pub fn mean_jumps(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let c = self.amplitudes(x);
        let t = self.layout.total();
        let n = self.layout.n_cracks();
        let v = (0..n).map(|j| c[self.layout.index(j, 1)]).collect();
        let w = (0..n).map(|j| c[t + self.layout.index(j, 1)]).collect();
        (v, w)
    }

    /// Sum of a per-node quantity over the nodes of each crack (e.g. the per-node
    /// dissipation of a cycle gives the per-crack `W_j`).
    pub fn per_crack_sum(&self, per_node: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.layout.n_cracks()];
        for (i, x) in per_node.iter().enumerate() {
            out[self.node_crack[i]] += x;
        }
        out
    }
}

/// The modes per crack of `choice`: `M` on every crack for [`ModeChoice::Fixed`]; for
/// [`ModeChoice::Auto`] one mode per crack when the cracks do not interact (a single
/// crack, or [`Coupling::None`]: a uniform remote stress loads mode 1 only and the self
/// stiffness is diagonal, so the higher modes stay zero), otherwise
/// [`super::choose_modes`] (from the neighbours' distance and size).
pub fn choose_layout(
    set: &CrackSet,
    mat: &Material,
    choice: ModeChoice,
    coupling: Coupling,
) -> Result<ModeLayout, InputError> {
    match choice {
        ModeChoice::Auto { .. } if set.len() <= 1 || coupling == Coupling::None => {
            Ok(ModeLayout::uniform(set.len(), 1))
        }
        _ => super::choose_modes(set, mat, choice),
    }
}

/// The mode stiffness `K` (`2T × 2T`, `[Q; P] = F^w + K c`) for `layout`: with
/// [`Coupling::None`] the self blocks only, `k n δ_mn` ([`self_stiffness_diagonal`], the
/// Galerkin self block; each crack alone); with [`Coupling::Full`]
/// [`super::mode_stiffness`]. The moment projection's matrix is not symmetric (nor is the
/// first-order raw stiffness it reduces to with one mode); the node stiffness keeps its
/// symmetric part, as the first-order system does ([`node_stiffness`] symmetrises, and
/// `S⁻¹` being symmetric, `sym(S⁻¹ K S⁻¹) = S⁻¹ sym(K) S⁻¹`).
pub fn mode_stiffness_for(
    set: &CrackSet,
    mat: &Material,
    layout: &ModeLayout,
    projection: Projection,
    coupling: Coupling,
) -> Result<faer::Mat<f64>, InputError> {
    let t2 = 2 * layout.total();
    match coupling {
        Coupling::None => {
            let d = self_stiffness_diagonal(mat, layout);
            Ok(faer::Mat::from_fn(t2, t2, |i, j| if i == j { d[i] } else { 0.0 }))
        }
        Coupling::Full => super::mode_stiffness(set, mat, layout, projection),
    }
}
