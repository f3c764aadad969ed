//! The sparse node operator of the higher-order model ([`GalerkinSparse`]) as a
//! [`NodeOperator`], and the node system without a dense stiffness that goes with it
//! ([`galerkin_sparse_system`]), so that [`super::run_galerkin_large`] runs in O(N)
//! memory.

use crate::error::InputError;
use crate::galerkin::nodes::node_forces;
use crate::galerkin::sparse::{GalerkinSparse, GalerkinSparseOptions};
use crate::galerkin::{GalerkinOptions, GalerkinSystem, Projection, choose_layout, mode_loads};
use crate::geometry::CrackSet;
use crate::large_n::{Block, NodeOperator};
use crate::loading::LoadCase;
use crate::material::Material;
use crate::system::{Coupling, FrictionSystem};

impl NodeOperator for GalerkinSparse {
    fn n(&self) -> usize {
        GalerkinSparse::n(self)
    }
    fn diag(&self, j: usize) -> f64 {
        GalerkinSparse::diag(self, j)
    }
    fn near_row(&self, j: usize) -> (&[u32], &[Block]) {
        GalerkinSparse::near_row(self, j)
    }
    fn add_near(&self, x: &[f64], y: &mut [f64]) {
        GalerkinSparse::add_near(self, x, y)
    }
    fn far_lagged(&self, x: &[f64]) -> Vec<f64> {
        GalerkinSparse::far_lagged(self, x)
    }
    fn memory_bytes(&self) -> usize {
        GalerkinSparse::memory_bytes(self)
    }
    fn fmm_order(&self) -> usize {
        self.order()
    }
    fn near_pairs(&self) -> usize {
        GalerkinSparse::near_pairs(self)
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        GalerkinSparse::apply(self, x)
    }
}

/// The higher-order node system of `set` under `case` for a sparse node operator: the
/// layout of `opts.modes`, node loads, friction and the node-to-crack map as
/// [`GalerkinSystem::from_load_case`] builds them, but **no stiffness** (its
/// `system.stiffness` is the empty 0×0 matrix: use the system only for its loads and
/// report, never as a dense system), and the sparse operator [`GalerkinSparse`] of the
/// same layout with `sparse` options. Memory O(N). Errors as the two constructors, and
/// for a projection other than [`Projection::Galerkin`] (naming `projection`).
pub fn galerkin_sparse_system(
    set: &CrackSet,
    mat: &Material,
    case: &LoadCase,
    opts: &GalerkinOptions,
    sparse: &GalerkinSparseOptions,
) -> Result<(GalerkinSystem, GalerkinSparse), InputError> {
    case.validate()?;
    opts.validate()?;
    if opts.projection != Projection::Galerkin {
        return Err(InputError::invalid(
            "projection",
            "the sparse node operator is built for the Galerkin projection only",
        ));
    }
    let layout = choose_layout(set, mat, opts.modes, Coupling::Full)?;
    let op = GalerkinSparse::new(set, mat, &layout, sparse)?;
    let t = layout.total();
    let node_crack = (0..layout.n_cracks())
        .flat_map(|j| std::iter::repeat_n(j, layout.modes(j)))
        .collect();
    let loads = |s| crate::dense::col(&node_forces(&layout, &mode_loads(set, &layout, s)));
    let system = FrictionSystem {
        stiffness: faer::Mat::zeros(0, 0),
        friction: vec![case.friction; t],
        mean_load: loads(&case.mean_stress()),
        amplitude: loads(&case.amplitude_stress()),
    };
    let gs = GalerkinSystem {
        system,
        layout,
        node_crack,
        projection: opts.projection,
        coupling: Coupling::Full,
    };
    Ok((gs, op))
}
