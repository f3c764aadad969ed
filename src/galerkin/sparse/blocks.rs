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
/// far-field block `fd` (`fj × fi` modes, `fi ≤ li`, `fj ≤ lj`: what the fast multipole sum
/// adds for every pair, [`fd_block`]) subtracted from its corner.
pub(super) fn middle_mode_blocks(
    ci: &Crack,
    cj: &Crack,
    (li, lj): (usize, usize),
    k: f64,
    (fd, fi, fj): (&[[f64; 4]], usize, usize),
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
    for m in 0..fj {
        for n in 0..fi {
            for (v, f) in out[m * li + n].iter_mut().zip(&fd[m * fi + n]) {
                *v -= f;
            }
        }
    }
    Ok(out)
}

/// Offset of the two extra points of a crack that carry mode 2 in the far field:
/// `z ± h e` with `h = FD_SHIFT a`.
pub(super) const FD_SHIFT: f64 = 0.5;

/// The three far-field points of a crack (centre, `+h e`, `−h e`) as point cracks of the
/// same size and direction (Eq. 39 reads only centre, size and direction).
pub(super) fn fd_points(c: &Crack) -> [Crack; 3] {
    let h = FD_SHIFT * c.a;
    let (ex, ey) = (h * c.phi.cos(), h * c.phi.sin());
    [
        *c,
        Crack::new(c.x + ex, c.y + ey, c.a, c.phi),
        Crack::new(c.x - ex, c.y - ey, c.a, c.phi),
    ]
}

/// Weights of the three points: mode 1 lives at the centre (weight 1); mode 2 as the
/// difference of the two shifted points, weight `±a/(4h)` (source: a mode-2 jump has the
/// first moment `c_2 a²` of two mean jumps `±c_2 a/(4h)` at `±h`; receiver: the mode-2
/// force `a² dτ/ds ≈ a (F(+h) − F(−h))/(4h)` from the mode-1 forces `F = 2aτ` there).
pub(super) fn fd_weights(n: usize) -> [f64; 3] {
    let w = 1.0 / (4.0 * FD_SHIFT);
    if n == 1 { [1.0, 0.0, 0.0] } else { [0.0, w, -w] }
}

/// The mode-space block (receiver `j` modes `m ≤ mj`, source `i` modes `n ≤ mi`, both ≤ 2,
/// row-major `[A, B, D, C]`) that the far-field sum over the three points of each crack
/// produces for this pair: `Σ_{t,s} w_m(t) w_n(s) Eq39(point s of i → point t of j)`. With
/// `same`, the pair is a crack with itself and coincident points are skipped (as the
/// direct sum skips a target's own source).
pub(super) fn fd_block(
    ci: &Crack,
    cj: &Crack,
    (mi, mj): (usize, usize),
    k: f64,
    same: bool,
) -> Vec<[f64; 4]> {
    let (pi, pj) = (fd_points(ci), fd_points(cj));
    let mut out = vec![[0.0; 4]; mi * mj];
    for (t, ptj) in pj.iter().enumerate() {
        for (s, psi) in pi.iter().enumerate() {
            if same && s == t {
                continue;
            }
            let f = crate::influence::pair_far_field(psi, ptj, k);
            let e = [f.a, f.b, f.d, f.c];
            for m in 0..mj {
                let wt = fd_weights(m + 1)[t];
                if wt == 0.0 {
                    continue;
                }
                for n in 0..mi {
                    let ws = fd_weights(n + 1)[s];
                    if ws == 0.0 {
                        continue;
                    }
                    for (o, v) in out[m * mi + n].iter_mut().zip(&e) {
                        *o += wt * ws * v;
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The far-field point form of modes 1–2 against the Galerkin pair blocks, for
    /// `r ≥ 2 (a_i + a_j)`: `|K_mn − fd_mn| ≤ C_G k a_i a_j (a_i² + a_j²) / r⁴` (the zones'
    /// constant; a wrong mode-2 weight would leave an `O(a/r)` relative error and break it
    /// at large distances). Prints the largest ratio per distance band (seed 5 calibrated
    /// the constant: 1.87 for 1 × 1, 0.51 for 1 × 2 and 2 × 1, 0.16 for 2 × 2).
    #[test]
    fn far_field_point_form_within_its_constant() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let mut worst = vec![[0.0f64; 4]; 8];
        for _ in 0..1000 {
            let ai: f64 = rng.random_range(0.2..2.0);
            let aj: f64 = rng.random_range(0.2..2.0);
            let s: f64 = rng.random_range(2f64.ln()..200f64.ln()).exp();
            let th: f64 = rng.random_range(0.0..6.3);
            let r = s * (ai + aj);
            let ci = Crack::new(0.0, 0.0, ai, rng.random_range(0.0..3.2));
            let cj = Crack::new(r * th.cos(), r * th.sin(), aj, rng.random_range(0.0..3.2));
            let blk = pair_block(&ci, &cj, 2, 2, 1.0, Projection::Galerkin).unwrap();
            let fd = fd_block(&ci, &cj, (2, 2), 1.0, false);
            let sc = ai * aj * (ai * ai + aj * aj) / r.powi(4);
            let b = ((s / 2.0).ln() / 100f64.ln() * 7.99) as usize;
            for at in 0..4 {
                let ex = [blk.a[at], blk.b[at], blk.d[at], blk.c[at]];
                let d = (0..4).map(|q| (ex[q] - fd[at][q]).abs()).fold(0.0, f64::max);
                assert!(
                    d <= super::super::zones::GALERKIN_FAR_FIELD_C * sc,
                    "s {s} entry {at}: {d} vs {sc}"
                );
                worst[b][at] = worst[b][at].max(d / sc);
            }
        }
        println!("(1,1) (1,2) (2,1) (2,2) by band: {worst:?}");
    }
}
