//! `--modes auto`: modes per crack from its neighbours' distances and sizes.
//!
//! Error model (a priori, from the structure of [`super::mode_stiffness`]): mode `m` of
//! crack `j` is excited by its neighbours' fields, `c_{j,m} ≈ −Σ_l K_{(j,m),(l,1)} u_l/(k m)`
//! (`u_l = 2 a_l σ/k` the isolated mean jump of `l`), and acts back on a neighbour `i`'s mean
//! through `K_{(i,1),(j,m)} = K_{(j,m),(i,1)}` (reciprocity). With
//! `B_ij(m) = max |K_{(i,1),(j,m)}|/k` over the four slip/opening combinations, dropping
//! modes `m > M` of crack `j` changes the mean jump of `i` by about
//!
//! ```text
//! e_i ≈ Σ_{m>M} B_ij(m) S_j(m) / m,   S_j(m) = Σ_l B_lj(m) a_l     (in units 2σ/k),
//! ```
//!
//! and, one interaction later, the mean of `j` itself by `B_ij(1) e_i`. The Chebyshev
//! coefficients of `j`'s mode fields on `i` decay like `ρ_ij^{−m}`, `ρ_ij` the Bernstein
//! parameter of `i`'s nearest point in `j`'s frame (source mode `m` carries `dᵐ`, `|d| = 1/ρ`),
//! so the error falls like `ρ^{−2M}`. `B_ij(m)` is computed for `m ≤ 8` (one projection of `j`'s
//! first 8 modes on `i`'s mean, [`super::pair_block`]) and continued geometrically with
//! `ρ_ij^{−1}` per mode beyond. `M_j` is the smallest `M` for which every neighbour's and
//! `j`'s own relative error (`e_i/a_i`, `B_ij(1) e_i/a_j`) summed over neighbours is below
//! `tol/100` (for the neglected multiple reflections, which amplify the error between close
//! neighbours).
//!
//! Neighbours within `(a_j + a_max) max(3, tol^{−1/6})` of `j`'s centre (the dipole–quadrupole
//! coupling of a pair at that distance is below `√tol`) are found with the bucket grid of
//! [`crate::spatial`]: cost `O(N)` for a bounded density.

use super::{MAX_MODES, ModeChoice, ModeLayout, Projection, pair_block};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::material::Material;
use crate::spatial::Grid;
use rayon::prelude::*;

/// Fraction of `tol` the single-reflection estimate must meet: multiple reflections between
/// close neighbours amplify the truncation error (by up to about 30 on the tested sets with
/// I = 0.6 at `tol = 1e-4`).
const SAFETY: f64 = 0.01;

/// Source modes projected exactly per neighbour pair before geometric continuation.
const PROBE_MODES: usize = 8;

/// One neighbour `i` of crack `j`: its size, Bernstein parameter in `j`'s frame and the
/// probed couplings `B_ij(m)`, `m = 1..=PROBE_MODES`.
struct Neighbour {
    a: f64,
    rho: f64,
    b: [f64; PROBE_MODES],
}

impl Neighbour {
    /// `B_ij(m)`, continued geometrically beyond the probe.
    fn coupling(&self, m: usize) -> f64 {
        if m <= PROBE_MODES {
            return self.b[m - 1];
        }
        let last = self.b[PROBE_MODES - 1].max(self.b[PROBE_MODES - 2] / self.rho);
        last * self.rho.powi(-((m - PROBE_MODES) as i32))
    }
}

/// Modes per crack: [`ModeChoice::Fixed`] gives the same `M` everywhere,
/// [`ModeChoice::Auto`] the per-crack counts of the module doc. Errors: the choice out of
/// range (`modes`, `mode_tol`), or two cracks too close to project (`cracks`).
pub fn choose_modes(set: &CrackSet, mat: &Material, choice: ModeChoice) -> Result<ModeLayout, InputError> {
    super::GalerkinOptions {
        modes: choice,
        projection: Projection::Galerkin,
    }
    .validate()?;
    let n = set.len();
    let tol = match choice {
        ModeChoice::Fixed(m) => return Ok(ModeLayout::uniform(n, m)),
        ModeChoice::Auto { tol } => tol,
    };
    let _ = mat; // the couplings are k times functions of the geometry: k cancels.
    let cr = set.cracks();
    let amax = cr.iter().fold(0.0f64, |m, c| m.max(c.a));
    let pts: Vec<(f64, f64)> = cr.iter().map(|c| (c.x, c.y)).collect();
    let reach = 3f64.max(tol.powf(-1.0 / 6.0));
    let grid = Grid::new(&pts, 2.0 * amax * reach);
    let modes: Result<Vec<usize>, (usize, usize)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let cj = &cr[j];
            let r = (cj.a + amax) * reach;
            let mut nbrs = Vec::new();
            let mut err = None;
            grid.for_each_near(cj.x, cj.y, r, |i| {
                if i == j || err.is_some() {
                    return;
                }
                let ci = &cr[i];
                if (ci.x - cj.x).hypot(ci.y - cj.y) > r {
                    return;
                }
                // Source j (PROBE_MODES modes) on receiver i's mean (1 mode), k = 1.
                match pair_block(cj, ci, PROBE_MODES, 1, 1.0, Projection::Galerkin) {
                    Ok(blk) => {
                        let mut b = [0.0; PROBE_MODES];
                        for (m, bm) in b.iter_mut().enumerate() {
                            *bm = blk.a[m]
                                .abs()
                                .max(blk.b[m].abs())
                                .max(blk.c[m].abs())
                                .max(blk.d[m].abs());
                        }
                        nbrs.push(Neighbour {
                            a: ci.a,
                            rho: rho_in_frame(cj, ci),
                            b,
                        });
                    }
                    Err(_) => err = Some((j.min(i), j.max(i))),
                }
            });
            if let Some(e) = err {
                return Err(e);
            }
            Ok(modes_for(cj.a, &nbrs, SAFETY * tol))
        })
        .collect();
    match modes {
        Ok(m) => Ok(ModeLayout::new(m)),
        Err((i, j)) => Err(InputError::invalid(
            "cracks",
            format!("cracks {i} and {j} (0-based) are too close for the higher-order model"),
        )),
    }
}

/// The cracks of an automatic layout that reached [`MAX_MODES`]: their estimated
/// truncation error may exceed the requested `mode_tol` (empty for a fixed `M`).
pub fn capped_cracks(layout: &ModeLayout, choice: ModeChoice) -> Vec<usize> {
    match choice {
        ModeChoice::Fixed(_) => vec![],
        ModeChoice::Auto { .. } => (0..layout.n_cracks())
            .filter(|&j| layout.modes(j) >= MAX_MODES)
            .collect(),
    }
}

/// Bernstein parameter of crack `ci`'s nearest point in crack `cj`'s scaled frame.
fn rho_in_frame(cj: &crate::geometry::Crack, ci: &crate::geometry::Crack) -> f64 {
    use faer::c64;
    let ej = c64::new(cj.phi.cos(), cj.phi.sin());
    let ei = c64::new(ci.phi.cos(), ci.phi.sin());
    let to_j = ej.conj() / cj.a;
    let zi = c64::new(ci.x - cj.x, ci.y - cj.y);
    super::kernel::bernstein_rho((zi + ei * ci.a) * to_j, (zi - ei * ci.a) * to_j)
}

/// Smallest `M` whose estimated truncation error (module doc) is below `target`.
fn modes_for(aj: f64, nbrs: &[Neighbour], target: f64) -> usize {
    for m_keep in 1..MAX_MODES {
        let m = m_keep + 1; // first dropped mode
        let s: f64 = nbrs.iter().map(|l| l.coupling(m) * l.a).sum();
        let mut worst_own = 0.0;
        let mut ok = true;
        for i in nbrs {
            let tail = 1.0 / (1.0 - i.rho.powi(-2)).max(1e-6);
            let e = i.coupling(m) * s / m as f64 * tail;
            if e / i.a > target {
                ok = false;
                break;
            }
            worst_own += i.b[0] * e / aj;
        }
        if ok && worst_own <= target {
            return m_keep;
        }
    }
    MAX_MODES
}
