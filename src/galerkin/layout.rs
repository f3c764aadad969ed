//! How many modes each crack carries, and the order of the unknowns.
//!
//! The unknowns of a set with `M_j` modes on crack `j` (`T = Σ M_j`) are ordered like the
//! first-order model's `[v; w]`: first the `T` slip amplitudes (crack 0 modes `1..=M_0`, then
//! crack 1, …), then the `T` opening amplitudes in the same order; the generalised forces
//! `[Q; P]` (see [`super::basis`]) follow the same order.

use crate::geometry::CrackSet;
use crate::loading::{Stress, crack_forces};
use crate::material::Material;

/// Modes per crack and where each crack's amplitudes start.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModeLayout {
    modes: Vec<usize>,
    offsets: Vec<usize>,
}

impl ModeLayout {
    /// A layout from the modes of each crack (each `≥ 1`).
    ///
    /// # Panics
    /// If a count is zero (a programming error: [`super::GalerkinOptions::validate`] refuses
    /// such input).
    pub fn new(modes: Vec<usize>) -> Self {
        assert!(
            modes.iter().all(|&m| m >= 1),
            "every crack carries at least one mode"
        );
        let mut offsets = Vec::with_capacity(modes.len() + 1);
        let mut total = 0;
        offsets.push(0);
        for &m in &modes {
            total += m;
            offsets.push(total);
        }
        ModeLayout { modes, offsets }
    }

    /// `m` modes on each of `n` cracks.
    pub fn uniform(n: usize, m: usize) -> Self {
        Self::new(vec![m; n])
    }

    /// Number of cracks.
    pub fn n_cracks(&self) -> usize {
        self.modes.len()
    }

    /// `T = Σ M_j`, the number of slip (and of opening) amplitudes.
    pub fn total(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }

    /// Modes of crack `j`.
    pub fn modes(&self, j: usize) -> usize {
        self.modes[j]
    }

    /// Modes of every crack.
    pub fn all_modes(&self) -> &[usize] {
        &self.modes
    }

    /// Index of crack `j`'s mode `n ≥ 1` among the slip amplitudes (add [`Self::total`]
    /// for its opening amplitude).
    pub fn index(&self, j: usize, n: usize) -> usize {
        debug_assert!(n >= 1 && n <= self.modes[j]);
        self.offsets[j] + n - 1
    }

    /// The slip-amplitude indices of crack `j`.
    pub fn range(&self, j: usize) -> std::ops::Range<usize> {
        self.offsets[j]..self.offsets[j + 1]
    }
}

/// Generalised forces `F^w = [Q; P]` (length `2T`) of a remote stress on the open, unslipped
/// cracks: the face tractions are uniform, so only mode 1 is loaded, with the first-order
/// force of Eq. 40 ([`crack_forces`], [`super::basis::uniform_traction_force`]).
pub fn mode_loads(set: &CrackSet, layout: &ModeLayout, s: &Stress) -> Vec<f64> {
    let t = layout.total();
    let mut f = vec![0.0; 2 * t];
    for (j, c) in set.cracks().iter().enumerate() {
        // `crack_forces` is 2a × the resolved uniform traction: F_1 of [`uniform_traction_force`];
        // the higher modes of a uniform traction are unloaded.
        let (q, p) = crack_forces(c, s);
        f[layout.index(j, 1)] = q;
        f[t + layout.index(j, 1)] = p;
    }
    f
}

/// The diagonal of the self-only (uncoupled) mode stiffness, `k n` for every mode of every
/// crack, slip then opening (see [`super::basis::self_stiffness`]).
pub fn self_stiffness_diagonal(mat: &Material, layout: &ModeLayout) -> Vec<f64> {
    let t = layout.total();
    let mut d = vec![0.0; 2 * t];
    for j in 0..layout.n_cracks() {
        for n in 1..=layout.modes(j) {
            let kn = super::basis::self_stiffness(mat.k(), n);
            d[layout.index(j, n)] = kn;
            d[t + layout.index(j, n)] = kn;
        }
    }
    d
}
