//! The modes of one crack and what is known about them in closed form.
//!
//! Crack `j` (centre `c_j`, half-length `a_j`, direction `φ_j`) has the local coordinate
//! `t = s / a_j ∈ [−1, 1]` along it. Mode `n ≥ 1` of the slip (or opening) jump is
//!
//! ```text
//! φ_n(t) = (4/π) √(1 − t²) U_{n−1}(t) = (4/π) sin(nθ),   t = cos θ,
//! ```
//!
//! so a jump `Δ(t) = Σ_n c_n φ_n(t)` has mean `c_1` (`∫ φ_n dt = 2 δ_{n1}`): the amplitude
//! of mode 1 is the first-order model's unknown (mean slip `v`, mean opening `w`).
//! The generalised force conjugate to `c_n` is `F_n = ∫_{−a}^{a} τ(s) φ_n(s/a) ds` for the
//! crack-face traction `τ` (shear for slip, normal pressure for opening, the first-order
//! model's sign conventions), so a uniform traction gives `F_1 = 2aτ` (the first-order
//! force, Eq. 40) and `F_n = 0` for `n ≥ 2`.
//!
//! Self stiffness (a crack alone): the traction on the crack of mode `n` is
//! `(k c_n / (2a)) n U_{n−1}(t)` (finite Hilbert transform of `T_n / √(1 − t²)`), so with
//! `∫ √(1 − t²) U_{m−1} U_{n−1} dt = (π/2) δ_{mn}` the self block is diagonal,
//! `K_{mn} = k n δ_{mn}` for slip and for opening alike, `k = 16μ/(π(κ+1))` (Eq. 34), with
//! no slip–opening coupling.

/// Mode `n ≥ 1` at `t = cos θ`: `(4/π) sin(nθ)`.
pub fn mode_at_angle(n: usize, theta: f64) -> f64 {
    4.0 / std::f64::consts::PI * (n as f64 * theta).sin()
}

/// Diagonal self stiffness of mode `n ≥ 1`: `k n`.
pub fn self_stiffness(k: f64, n: usize) -> f64 {
    k * n as f64
}

/// Generalised force of mode `n ≥ 1` under a uniform face traction `tau` on a crack of
/// half-length `a`: `2 a tau` for `n = 1`, zero otherwise.
pub fn uniform_traction_force(a: f64, tau: f64, n: usize) -> f64 {
    if n == 1 { 2.0 * a * tau } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of mode n over t ∈ [−1, 1] is δ_{n1}: Gauss–Chebyshev (second kind)
    /// quadrature with 64 points is exact for these polynomial integrands, so the only
    /// error is round-off (tolerance 1e-14).
    #[test]
    fn mode_one_amplitude_is_the_mean_jump() {
        let q = 64;
        for n in 1..=8 {
            let mut mean = 0.0;
            for i in 1..=q {
                let th = i as f64 * std::f64::consts::PI / (q + 1) as f64;
                // ∫ f(t) dt = ∫ f(cos θ) sin θ dθ; mode = (4/π) sin nθ.
                mean += mode_at_angle(n, th) * th.sin() * std::f64::consts::PI / (q + 1) as f64;
            }
            mean *= 0.5;
            let want = if n == 1 { 1.0 } else { 0.0 };
            assert!((mean - want).abs() < 1e-14, "n = {n}: mean {mean}");
        }
    }
}
