//! The stored blocks of the operator: the exact node blocks of a crack with itself and of a
//! near pair, and the truncated mode blocks of a middle pair.
//!
//! Node blocks are computed with the arithmetic of the dense assembly, step for step: the
//! mode blocks of [`pair_block`] (its frames are scaled by a power of two, so the block is
//! the one [`super::super::mode_stiffness`] computes with the set's scale, bit for bit),
//! then `S⁻¹ K S⁻¹` in the order of [`super::super::nodes::node_stiffness`] (first `K S⁻¹`,
//! then `S⁻¹ (K S⁻¹)`, each entry one left-to-right sum) and its exact symmetrisation
//! `(X_ji + X_ijᵀ)/2`.

use super::super::{PairBlock, Projection, TooClose, pair_block};
use crate::geometry::Crack;

/// `S⁻¹_j K S⁻¹_i` of one `mj × mi` mode block (row-major), as the dense node transform
/// computes it: `A = K S⁻¹_i` first, then `S⁻¹_j A`.
fn node_transform(k: &[f64], si: &[f64], sj: &[f64], mi: usize, mj: usize) -> Vec<f64> {
    let mut a = vec![0.0; mj * mi];
    for c in 0..mi {
        for r in 0..mj {
            a[r * mi + c] = (0..mi).map(|l| k[r * mi + l] * si[l * mi + c]).sum();
        }
    }
    let mut out = vec![0.0; mj * mi];
    for c in 0..mi {
        for r in 0..mj {
            out[r * mi + c] = (0..mj).map(|l| sj[r * mj + l] * a[l * mi + c]).sum();
        }
    }
    out
}

/// The node self block of a crack with `m` modes: `S⁻¹ diag(k n) S⁻¹`, symmetrised as the
/// dense node stiffness is (row-major `m × m`; the same for slip and for opening, no
/// slip–opening coupling).
pub(super) fn self_node_block(k: f64, m: usize, sinv: &[f64]) -> Vec<f64> {
    let kd = super::super::self_block(k, m, Projection::Galerkin);
    let x = node_transform(&kd, sinv, sinv, m, m);
    let mut out = x.clone();
    for q in 0..m {
        for p in 0..m {
            out[q * m + p] = 0.5 * (x[q * m + p] + x[p * m + q]);
        }
    }
    out
}

/// The node blocks of a near pair for row crack `j` (`mj` nodes) and column crack `i`
/// (`mi` nodes): row-major `mj × mi` entries `[∂Q_j/∂v_i, ∂Q_j/∂w_i, ∂P_j/∂v_i,
/// ∂P_j/∂w_i]`, equal to the dense symmetric node stiffness. Row `i` holds the transposed
/// entries with the two mixed terms exchanged (`[A, D, B, C]`).
pub(super) fn near_node_blocks(
    ci: &Crack,
    cj: &Crack,
    (mi, mj): (usize, usize),
    k: f64,
    (si, sj): (&[f64], &[f64]),
) -> Result<Vec<[f64; 4]>, TooClose> {
    let kji = pair_block(ci, cj, mi, mj, k, Projection::Galerkin)?; // receiver j
    let kij = pair_block(cj, ci, mj, mi, k, Projection::Galerkin)?; // receiver i
    let xji = [&kji.a, &kji.b, &kji.d, &kji.c].map(|b| node_transform(b, si, sj, mi, mj));
    let xij = [&kij.a, &kij.b, &kij.d, &kij.c].map(|b| node_transform(b, sj, si, mj, mi));
    // Row j, column i: A ↔ A, B (Q_j ← w_i) ↔ D of the other direction (P_i ← v_j), …
    let partner = [0, 2, 1, 3];
    let mut out = vec![[0.0; 4]; mj * mi];
    for q in 0..mj {
        for p in 0..mi {
            let e = &mut out[q * mi + p];
            for (s, slot) in e.iter_mut().enumerate() {
                *slot = 0.5 * (xji[s][q * mi + p] + xij[partner[s]][p * mj + q]);
            }
        }
    }
    Ok(out)
}

/// The symmetrised mode blocks of a middle pair, receiver `j` (`lj` modes) × source `i`
/// (`li` modes), row-major, `[A, B, D, C]` per entry like the node blocks, with the
/// Eq. (39) coefficients `eq39` (mode 1 × mode 1, which the fast multipole sum adds for
/// every pair) subtracted from the first entry.
pub(super) fn middle_mode_blocks(
    ci: &Crack,
    cj: &Crack,
    (li, lj): (usize, usize),
    k: f64,
    eq39: [f64; 4],
) -> Result<Vec<[f64; 4]>, TooClose> {
    let kji: PairBlock = pair_block(ci, cj, li, lj, k, Projection::Galerkin)?;
    let kij: PairBlock = pair_block(cj, ci, lj, li, k, Projection::Galerkin)?;
    let ji = [&kji.a, &kji.b, &kji.d, &kji.c];
    let ij = [&kij.a, &kij.b, &kij.d, &kij.c];
    let partner = [0, 2, 1, 3];
    let mut out = vec![[0.0; 4]; lj * li];
    for m in 0..lj {
        for n in 0..li {
            let e = &mut out[m * li + n];
            for (s, slot) in e.iter_mut().enumerate() {
                *slot = 0.5 * (ji[s][m * li + n] + ij[partner[s]][n * lj + m]);
            }
        }
    }
    for (s, v) in out[0].iter_mut().enumerate() {
        *v -= eq39[s];
    }
    Ok(out)
}
