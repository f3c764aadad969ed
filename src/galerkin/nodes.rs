//! Friction at points: the nodes of a crack and the transform between mode amplitudes and
//! node jumps.
//!
//! Crack `j` with `M` modes carries `M` friction nodes at `t_q = cos θ_q`,
//! `θ_q = qπ/(M+1)`, `q = 1..M`. The node jumps are the mode sum at the nodes,
//!
//! ```text
//! Δ_q = Σ_n c_n φ_n(t_q) = (4/π) Σ_n sin(nθ_q) c_n,   Δ = S c,
//! ```
//!
//! a discrete sine transform (DST-I). Its matrix `D_{qn} = sin(qnπ/(M+1))` is symmetric
//! with `D² = ((M+1)/2) I` (DST-I orthogonality), so `S = (4/π) D` is inverted in closed form,
//! `S⁻¹ = (π / (2(M+1))) D`, itself symmetric (`S⁻ᵀ = S⁻¹`).
//!
//! Node forces are the work conjugates of the node jumps: `F · dc = f · dΔ` for every `dc`
//! gives `f = S⁻ᵀ F = S⁻¹ F`. A uniform traction `τ` (only `F_1 = 2aτ`, see
//! [`super::basis`]) gives `f_q = τ a π sin θ_q / (M+1)`: `τ` times the node's tributary
//! length ([`tributary_length`]), so `f_q / ℓ_q` is the same for every node and a uniform
//! traction loads all nodes of a crack in the same proportion.
//!
//! The node stiffness `K_node = S⁻ᵀ K_mode S⁻¹` ([`node_stiffness`]) is congruent to the
//! mode stiffness (symmetric positive definite with it), and the work of the loads
//! `Σ f dΔ = Σ F dc` is the same in both descriptions, so the dissipation of a node system
//! is the dissipation of the crack model. `S` is block diagonal (one `M_j × M_j` block per
//! crack and per slip/opening half), so every transform is applied per block: `O(T M)` for
//! a vector and `O(T² M)` for the stiffness (`T = Σ M_j`, `M` the largest `M_j`), not `O(T³)`.

use super::ModeLayout;
use std::f64::consts::PI;

/// The node angles `θ_q = qπ/(M+1)`, `q = 1..=m` (node `q` at `t = cos θ_q`).
pub fn node_angles(m: usize) -> Vec<f64> {
    (1..=m).map(|q| q as f64 * PI / (m + 1) as f64).collect()
}

/// Tributary length of node `q` (1-based) of a crack of half-length `a` with `m` nodes:
/// `a π sin θ_q / (m+1)`; they sum to `≈ 2a` (the quadrature weights of
/// `∫ √(1 − t²) … dt` after division by `√(1 − t_q²)`).
pub fn tributary_length(a: f64, m: usize, q: usize) -> f64 {
    a * PI * (q as f64 * PI / (m + 1) as f64).sin() / (m + 1) as f64
}

/// The jump matrix `S` (`m × m`, row-major, `S[q][n] = (4/π) sin((q+1)(n+1)π/(m+1))`):
/// node jumps from mode amplitudes, `Δ = S c`.
pub fn jump_matrix(m: usize) -> Vec<f64> {
    dst_matrix(m, 4.0 / PI)
}

/// The inverse `S⁻¹ = (π/(2(m+1))) D` of [`jump_matrix`] (row-major, symmetric), from
/// DST-I orthogonality: mode amplitudes from node jumps `c = S⁻¹ Δ`, and node forces from
/// mode forces `f = S⁻ᵀ F = S⁻¹ F`.
pub fn inverse_jump_matrix(m: usize) -> Vec<f64> {
    dst_matrix(m, PI / (2.0 * (m + 1) as f64))
}

/// `c · sin(qnπ/(m+1))` for `q, n = 1..=m`, row-major.
fn dst_matrix(m: usize, c: f64) -> Vec<f64> {
    let h = PI / (m + 1) as f64;
    let mut d = vec![0.0; m * m];
    for q in 1..=m {
        for n in 1..=m {
            // sin(qnh) with the product reduced modulo 2(m+1) first: the same value for
            // (q, n) and (n, q) bit for bit, so the matrix is exactly symmetric.
            let r = (q * n) % (2 * (m + 1));
            d[(q - 1) * m + n - 1] = c * (r as f64 * h).sin();
        }
    }
    d
}

/// The per-crack blocks of a block-diagonal transform (one matrix per distinct mode count).
struct Blocks {
    mats: Vec<Option<Vec<f64>>>,
}

impl Blocks {
    fn new(layout: &ModeLayout, make: fn(usize) -> Vec<f64>) -> Self {
        let largest = layout.all_modes().iter().copied().max().unwrap_or(0);
        let mut mats = vec![None; largest + 1];
        for &m in layout.all_modes() {
            if mats[m].is_none() {
                mats[m] = Some(make(m));
            }
        }
        Blocks { mats }
    }

    fn get(&self, m: usize) -> &[f64] {
        self.mats[m]
            .as_deref()
            .expect("a block for every mode count of the layout")
    }

    /// `y = B x` for the block-diagonal `B` over both halves of a `2T` vector.
    fn apply(&self, layout: &ModeLayout, x: &[f64]) -> Vec<f64> {
        let t = layout.total();
        assert_eq!(x.len(), 2 * t, "a vector of 2T = {} values", 2 * t);
        let mut y = vec![0.0; 2 * t];
        for half in [0, t] {
            for j in 0..layout.n_cracks() {
                let m = layout.modes(j);
                let b = self.get(m);
                let o = half + layout.range(j).start;
                for r in 0..m {
                    y[o + r] = (0..m).map(|c| b[r * m + c] * x[o + c]).sum();
                }
            }
        }
        y
    }
}

/// Node jumps `[Δ_v; Δ_w]` from mode amplitudes `[c_v; c_w]` (both length `2T`): `S c` per
/// crack block.
pub fn node_jumps(layout: &ModeLayout, amplitudes: &[f64]) -> Vec<f64> {
    Blocks::new(layout, jump_matrix).apply(layout, amplitudes)
}

/// Mode amplitudes from node jumps (both length `2T`): `S⁻¹ Δ` per crack block.
pub fn mode_amplitudes(layout: &ModeLayout, node_jumps: &[f64]) -> Vec<f64> {
    Blocks::new(layout, inverse_jump_matrix).apply(layout, node_jumps)
}

/// Node forces from generalised mode forces (both length `2T`): `S⁻ᵀ F` per crack block,
/// the work conjugates of the node jumps.
pub fn node_forces(layout: &ModeLayout, mode_forces: &[f64]) -> Vec<f64> {
    Blocks::new(layout, inverse_jump_matrix).apply(layout, mode_forces)
}

/// The node stiffness `S⁻ᵀ K S⁻¹` of a mode stiffness `K` (`2T × 2T`, ordered by `layout`),
/// applied per crack block: `O(T² M)` for `M` the largest mode count. The result is
/// symmetrised exactly (`(A + Aᵀ)/2`; the two triangles differ by round-off only).
pub fn node_stiffness(layout: &ModeLayout, k_mode: &faer::Mat<f64>) -> faer::Mat<f64> {
    let t2 = 2 * layout.total();
    assert!(
        k_mode.nrows() == t2 && k_mode.ncols() == t2,
        "a 2T × 2T mode stiffness"
    );
    let blocks = Blocks::new(layout, inverse_jump_matrix);
    // Every block start (both halves) with its size.
    let t = layout.total();
    let spans: Vec<(usize, usize)> = [0, t]
        .iter()
        .flat_map(|&half| (0..layout.n_cracks()).map(move |j| (half, j)))
        .map(|(half, j)| (half + layout.range(j).start, layout.modes(j)))
        .collect();
    // A = K S⁻¹ (right multiplication, column blocks), then S⁻ᵀ A (row blocks).
    let mut a = faer::Mat::<f64>::zeros(t2, t2);
    for &(o, m) in &spans {
        let b = blocks.get(m);
        for c in 0..m {
            for r in 0..t2 {
                a[(r, o + c)] = (0..m).map(|i| k_mode[(r, o + i)] * b[i * m + c]).sum();
            }
        }
    }
    let mut out = faer::Mat::<f64>::zeros(t2, t2);
    for &(o, m) in &spans {
        let b = blocks.get(m);
        for col in 0..t2 {
            for r in 0..m {
                out[(o + r, col)] = (0..m).map(|i| b[r * m + i] * a[(o + i, col)]).sum();
            }
        }
    }
    for i in 0..t2 {
        for j in (i + 1)..t2 {
            let s = 0.5 * (out[(i, j)] + out[(j, i)]);
            out[(i, j)] = s;
            out[(j, i)] = s;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `S S⁻¹ = I` from the closed-form inverse: DST-I orthogonality is exact, so the only
    /// error is the round-off of an `m`-term sum of O(1) products (tolerance 1e-13 for
    /// m ≤ 64).
    #[test]
    fn closed_form_inverse() {
        for m in [1, 2, 3, 5, 8, 17, 64] {
            let s = jump_matrix(m);
            let si = inverse_jump_matrix(m);
            for r in 0..m {
                for c in 0..m {
                    let p: f64 = (0..m).map(|i| s[r * m + i] * si[i * m + c]).sum();
                    let want = if r == c { 1.0 } else { 0.0 };
                    assert!((p - want).abs() < 1e-13, "m = {m}: [{r}][{c}] = {p}");
                }
            }
            // Symmetric bit for bit.
            for r in 0..m {
                for c in 0..m {
                    assert_eq!(si[r * m + c].to_bits(), si[c * m + r].to_bits());
                }
            }
        }
    }

    /// A uniform traction τ (F_1 = 2aτ only) gives node forces τ × tributary length
    /// (relative 1e-14: one product of closed-form factors per node).
    #[test]
    fn uniform_traction_gives_tributary_forces() {
        let (a, tau) = (0.7, 1.3);
        for m in 1..=9 {
            let layout = ModeLayout::uniform(1, m);
            let mut f = vec![0.0; 2 * m];
            f[0] = super::super::basis::uniform_traction_force(a, tau, 1);
            let fq = node_forces(&layout, &f);
            for q in 1..=m {
                let want = tau * tributary_length(a, m, q);
                assert!((fq[q - 1] / want - 1.0).abs() < 1e-14, "m = {m}, q = {q}");
                assert!(fq[m + q - 1].abs() < f64::MIN_POSITIVE);
            }
        }
    }

    /// Work invariance `F·c = f·Δ` and the round trip `S⁻¹ S c = c` on a mixed layout
    /// (relative 1e-13: sums of a few O(1) terms).
    #[test]
    fn work_is_invariant_and_round_trip() {
        let layout = ModeLayout::new(vec![1, 3, 6, 2]);
        let t2 = 2 * layout.total();
        let c: Vec<f64> = (0..t2).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
        let f: Vec<f64> = (0..t2).map(|i| ((i * 5 + 1) % 13) as f64 - 6.0).collect();
        let d = node_jumps(&layout, &c);
        let fq = node_forces(&layout, &f);
        let w_mode: f64 = f.iter().zip(&c).map(|(a, b)| a * b).sum();
        let w_node: f64 = fq.iter().zip(&d).map(|(a, b)| a * b).sum();
        assert!((w_mode - w_node).abs() < 1e-13 * w_mode.abs().max(1.0));
        let back = mode_amplitudes(&layout, &d);
        for (x, y) in back.iter().zip(&c) {
            assert!((x - y).abs() < 1e-13 * 6.0);
        }
    }
}
