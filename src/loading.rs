//! Far-field stress states and the bilateral ("welded") nodal forces they induce.
//!
//! A stress state is `S = {Sxx, Sxy, Syy}` (tension positive, errata). Crack `j` feels the
//! forces `Q_j^w, P_j^w` of Eq. (40) (P compressive positive). Nodal force vectors are
//! ordered `[Q_1..Q_N, P_1..P_N]`, matching the stiffness rows.

use crate::dense::Col;
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet};
use serde::{Deserialize, Serialize};

/// A uniform in-plane stress state `{Sxx, Sxy, Syy}`, tension positive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stress {
    /// σ_xx.
    pub sxx: f64,
    /// σ_xy.
    pub sxy: f64,
    /// σ_yy.
    pub syy: f64,
}

impl Stress {
    /// `{Sxx, Sxy, Syy}`.
    pub const fn new(sxx: f64, sxy: f64, syy: f64) -> Self {
        Stress { sxx, sxy, syy }
    }

    /// Parse `"SXX,SXY,SYY"` (the CLI form), naming `option` in errors.
    pub fn parse(s: &str, option: &str) -> Result<Self, InputError> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(InputError::invalid(
                option,
                format!("expected SXX,SXY,SYY (three numbers), got `{s}`"),
            ));
        }
        let mut v = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            v[k] = p.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                InputError::invalid(
                    option,
                    format!("component {} is not a finite number: `{p}`", k + 1),
                )
            })?;
        }
        Ok(Stress::new(v[0], v[1], v[2]))
    }

    /// `self * c`.
    pub fn scaled(&self, c: f64) -> Self {
        Stress::new(self.sxx * c, self.sxy * c, self.syy * c)
    }

    /// `self + other`.
    pub fn plus(&self, o: &Stress) -> Self {
        Stress::new(self.sxx + o.sxx, self.sxy + o.sxy, self.syy + o.syy)
    }

    /// The same physical state in axes rotated by `theta` (components of the rotated
    /// tensor R σ Rᵀ, i.e. the stress the whole problem sees after rotating it by `theta`).
    pub fn rotated(&self, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        let (sxx, sxy, syy) = (self.sxx, self.sxy, self.syy);
        Stress::new(
            c * c * sxx - 2.0 * s * c * sxy + s * s * syy,
            s * c * (sxx - syy) + (c * c - s * s) * sxy,
            s * s * sxx + 2.0 * s * c * sxy + c * c * syy,
        )
    }

    /// True if every component is zero.
    pub fn is_zero(&self) -> bool {
        [self.sxx, self.sxy, self.syy].iter().all(|x| x.abs() == 0.0)
    }
}

/// Bilateral forces on one crack, Eq. (40): returns `(Q^w, P^w)`.
///
/// `Q^w = -2 Sxy a cos 2φ + (Sxx - Syy) a sin 2φ`,
/// `P^w = -(Sxx + Syy) a + (Sxx - Syy) a cos 2φ + 2 Sxy a sin 2φ`.
pub fn crack_forces(c: &Crack, s: &Stress) -> (f64, f64) {
    let (s2, c2) = (2.0 * c.phi).sin_cos();
    let q = -2.0 * s.sxy * c.a * c2 + (s.sxx - s.syy) * c.a * s2;
    let p = -(s.sxx + s.syy) * c.a + (s.sxx - s.syy) * c.a * c2 + 2.0 * s.sxy * c.a * s2;
    (q, p)
}

/// The nodal force vector `[Q^w; P^w]` (length 2N) of Eq. (40) for stress `s`.
pub fn nodal_forces(set: &CrackSet, s: &Stress) -> Col<f64> {
    let n = set.len();
    let mut f = Col::zeros(2 * n);
    for (j, c) in set.cracks().iter().enumerate() {
        let (q, p) = crack_forces(c, s);
        f[j] = q;
        f[n + j] = p;
    }
    f
}

/// Validate a friction coefficient `f ≥ 0` and a stress scale `p0 > 0` (both finite),
/// naming the fields `friction` and `p0` in the error.
pub fn check_friction_and_scale(f: f64, p0: f64) -> Result<(), InputError> {
    if !(f.is_finite() && f >= 0.0) {
        return Err(InputError::invalid(
            "friction",
            format!("must be finite and ≥ 0, got {f}"),
        ));
    }
    if !(p0.is_finite() && p0 > 0.0) {
        return Err(InputError::invalid(
            "p0",
            format!("must be finite and > 0, got {p0}"),
        ));
    }
    Ok(())
}

/// The load case of a crack set: the friction coefficient and the far-field stress
/// `S(t) = p0 (S0 + λ S1 g(t))` (Eq. 41) without the load factor λ, which every caller
/// passes on its own (it is what studies sweep and shakedown bounds solve for).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoadCase {
    /// Coulomb friction coefficient `f`, the same at every crack; finite and ≥ 0.
    pub friction: f64,
    /// Mean stress `S0` in units of `p0`.
    pub s0: Stress,
    /// Oscillating stress `S1` at λ = 1 in units of `p0`.
    pub s1: Stress,
    /// Stress scale `p0`; finite and > 0 (default 1).
    pub p0: f64,
}

impl LoadCase {
    /// A load case with `p0 = 1`.
    pub fn new(friction: f64, s0: Stress, s1: Stress) -> Self {
        LoadCase {
            friction,
            s0,
            s1,
            p0: 1.0,
        }
    }

    /// The same load case with stress scale `p0`.
    pub fn with_p0(self, p0: f64) -> Self {
        LoadCase { p0, ..self }
    }

    /// The mean stress `p0 S0`.
    pub fn mean_stress(&self) -> Stress {
        self.s0.scaled(self.p0)
    }

    /// The oscillating stress at λ = 1, `p0 S1`.
    pub fn amplitude_stress(&self) -> Stress {
        self.s1.scaled(self.p0)
    }

    /// Check `friction ≥ 0`, `p0 > 0` and that every stress component is finite; errors
    /// name the field (`friction`, `p0`, `s0`, `s1`).
    pub fn validate(&self) -> Result<(), InputError> {
        check_friction_and_scale(self.friction, self.p0)?;
        for (name, s) in [("s0", &self.s0), ("s1", &self.s1)] {
            if ![s.sxx, s.sxy, s.syy].iter().all(|x| x.is_finite()) {
                return Err(InputError::invalid(name, "every component must be finite"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Eq. (40) equals a direct rotation of the stress tensor into the crack frame,
    /// followed by Eqs. (2) and (8): `Q = -2a σ_xy'`, `P = -2a σ_yy'`.
    #[test]
    fn eq40_equals_tensor_rotation() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let s = Stress::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
            );
            let c = Crack::new(0.0, 0.0, rng.random_range(0.1..2.0), rng.random_range(-7.0..7.0));
            // Local axes: t = (cos φ, sin φ), n = (-sin φ, cos φ).
            let (sn, cs) = c.phi.sin_cos();
            let t = [cs, sn];
            let nn = [-sn, cs];
            let sig = [[s.sxx, s.sxy], [s.sxy, s.syy]];
            let proj = |u: [f64; 2], v: [f64; 2]| {
                (0..2)
                    .map(|i| (0..2).map(|j| u[i] * sig[i][j] * v[j]).sum::<f64>())
                    .sum::<f64>()
            };
            let (q, p) = crack_forces(&c, &s);
            assert_relative_eq!(q, -2.0 * c.a * proj(t, nn), epsilon = 1e-13);
            assert_relative_eq!(p, -2.0 * c.a * proj(nn, nn), epsilon = 1e-13);
        }
    }

    #[test]
    fn parse_rejects_bad_input() {
        assert!(Stress::parse("-1,0,-1", "--s0").is_ok());
        assert!(Stress::parse("1,2", "--s0").is_err());
        assert!(Stress::parse("1,nan,2", "--s0").is_err());
        assert!(Stress::parse("1,x,2", "--s0").is_err());
    }
}
