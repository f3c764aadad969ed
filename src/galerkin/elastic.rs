//! Elastic response of cracks with open or closed frictionless faces, in mode space, and
//! the stress intensity factors of the mode amplitudes.
//!
//! Open faces (traction-free): `K c = −F^w` for all `2T` amplitudes ([`mode_stiffness`],
//! [`mode_loads`]). Closed frictionless faces (`w = 0`, slip free, zero shear): the slip–slip
//! block, `K_ss c_s = −Q^w`, openings zero. The mean jumps `v`, `w` are the mode-1
//! amplitudes; the compliance follows from them exactly ([`crate::elastic::mean_strain`]).
//! The first-order model's solver of both face conditions is [`crate::elastic::OpenCracks`]
//! ([`FirstOrderElastic`], [`Faces`] and [`first_order_response`] are its old paths here).
//!
//! Cost: assembly ([`mode_stiffness`]), one dense Cholesky (LU if not positive definite) of
//! size `2T` (open) or `T` (closed), `O(T³/3)`, then `O(T²)` per stress.

use super::{ModeLayout, Projection, mode_loads, mode_stiffness};
use crate::elastic::{MatrixKind, mean_strain};
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet};
use crate::loading::Stress;
use crate::material::Material;
use faer::linalg::solvers::Solve;
use serde::{Deserialize, Serialize};

pub use crate::elastic::{Faces, first_order_response};

/// Stress intensity factors at the two tips of one crack, stress × √length. `plus` is the
/// tip at `+a` along the crack direction, `minus` the tip at `−a`; signed so that an
/// isolated crack under resolved normal stress σ and shear τ has `K_I = σ√(πa)`,
/// `K_II = τ√(πa)` at both tips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Sif {
    /// Mode I at the tip at `+a`.
    pub KI_plus: f64,
    /// Mode II at the tip at `+a`.
    pub KII_plus: f64,
    /// Mode I at the tip at `−a`.
    pub KI_minus: f64,
    /// Mode II at the tip at `−a`.
    pub KII_minus: f64,
}

/// SIFs of crack `c` from its slip and opening amplitudes: near the tips
/// `φ_n ≈ (4/π) √(2(1 ∓ t)) U_{n−1}(±1)`, `U_{n−1}(1) = n`, `U_{n−1}(−1) = (−1)^{n−1} n`,
/// and the near-tip jump `((κ + 1)/(2μ)) K √(2r/π)` give
/// `K_± = (k/2) √(π/a) Σ_n (±1)^{n−1} n c_n` (`k` of Eq. 34). With the mode-1 amplitude
/// only this is the first-order model's average-traction estimate `K ≈ (k c_1/(2a)) √(πa)`.
pub fn sif(c: &Crack, k: f64, slip: &[f64], opening: &[f64]) -> Sif {
    let f = 0.5 * k * (std::f64::consts::PI / c.a).sqrt();
    let tip = |amp: &[f64], sign: f64| {
        let mut s = 0.0;
        let mut p = 1.0;
        for (i, x) in amp.iter().enumerate() {
            s += p * (i + 1) as f64 * x;
            p *= sign;
        }
        f * s
    };
    Sif {
        KI_plus: tip(opening, 1.0),
        KII_plus: tip(slip, 1.0),
        KI_minus: tip(opening, -1.0),
        KII_minus: tip(slip, -1.0),
    }
}

/// Elastic response in mode space to one remote stress.
#[derive(Debug, Clone, Serialize)]
pub struct ModeResponse {
    /// Mean slips (mode-1 slip amplitudes) per crack.
    pub v: Vec<f64>,
    /// Mean openings (mode-1 opening amplitudes) per crack.
    pub w: Vec<f64>,
    /// Modes per crack.
    pub modes: Vec<usize>,
    /// Slip amplitudes per crack, modes `1..=M_j`.
    pub slip: Vec<Vec<f64>>,
    /// Opening amplitudes per crack (zero for closed faces).
    pub opening: Vec<Vec<f64>>,
    /// Stress intensity factors per crack.
    pub sif: Vec<Sif>,
}

enum Factor {
    Cholesky(faer::linalg::solvers::Llt<f64>),
    Lu(faer::linalg::solvers::PartialPivLu<f64>),
}

impl Factor {
    /// Cholesky if `symmetric` and positive definite (Cholesky reads one triangle only, so
    /// an unsymmetric matrix must not reach it), else partial-pivoting LU; `None` if
    /// singular (a pivot below `1e-12` of the largest).
    fn new(m: faer::Mat<f64>, symmetric: bool) -> Option<Factor> {
        if symmetric && let Ok(ch) = m.llt(faer::Side::Lower) {
            let l = ch.L().diagonal();
            let dmax = l.column_vector().iter().fold(0.0f64, |a, d| a.max(d.abs()));
            if l.column_vector().iter().all(|d| d.abs() > 1e-6 * dmax) {
                return Some(Factor::Cholesky(ch));
            }
        }
        let lu = m.partial_piv_lu();
        let u = lu.U().diagonal();
        let dmax = u.column_vector().iter().fold(0.0f64, |a, d| a.max(d.abs()));
        if u.column_vector()
            .iter()
            .any(|d| d.is_nan() || d.abs() <= 1e-12 * dmax)
        {
            return None;
        }
        Some(Factor::Lu(lu))
    }

    fn solve(&self, rhs: &[f64]) -> Vec<f64> {
        let mut x = faer::Mat::<f64>::from_fn(rhs.len(), 1, |i, _| rhs[i]);
        match self {
            Factor::Cholesky(c) => c.solve_in_place(x.as_mut()),
            Factor::Lu(l) => l.solve_in_place(x.as_mut()),
        }
        (0..rhs.len()).map(|i| x[(i, 0)]).collect()
    }
}

fn singular() -> InputError {
    InputError::invalid(
        "cracks",
        "the mode stiffness is singular to working precision".to_string(),
    )
}

/// Mode-space elastic solver: assembles and factorises once, solves for many stresses.
pub struct ModeElastic<'a> {
    set: &'a CrackSet,
    layout: ModeLayout,
    k: f64,
    faces: Faces,
    factor: Factor,
}

impl<'a> ModeElastic<'a> {
    /// Assemble [`mode_stiffness`] for `layout` and factorise the block the face condition
    /// needs. Errors as [`mode_stiffness`], or `cracks` if the matrix is singular.
    pub fn new(
        set: &'a CrackSet,
        mat: &Material,
        layout: ModeLayout,
        projection: Projection,
        faces: Faces,
    ) -> Result<Self, InputError> {
        let km = mode_stiffness(set, mat, &layout, projection)?;
        let t = layout.total();
        let m = match faces {
            Faces::Open => km,
            Faces::Closed => km.submatrix(0, 0, t, t).to_owned(),
        };
        // The Galerkin matrix is symmetric by reciprocity; the moment projection's is not.
        let factor = Factor::new(m, projection == Projection::Galerkin).ok_or_else(singular)?;
        Ok(ModeElastic {
            set,
            layout,
            k: mat.k(),
            faces,
            factor,
        })
    }

    /// The layout in use.
    pub fn layout(&self) -> &ModeLayout {
        &self.layout
    }

    /// All amplitudes `[slip; opening]` (length `2T`) for stress `s`.
    pub fn amplitudes(&self, s: &Stress) -> Vec<f64> {
        let t = self.layout.total();
        let f = mode_loads(self.set, &self.layout, s);
        match self.faces {
            Faces::Open => self.factor.solve(&f.iter().map(|x| -x).collect::<Vec<_>>()),
            Faces::Closed => {
                let mut x = self.factor.solve(&f[..t].iter().map(|x| -x).collect::<Vec<_>>());
                x.resize(2 * t, 0.0);
                x
            }
        }
    }

    /// Mean jumps, amplitudes and SIFs for stress `s`; an output outside the range of `f64`
    /// is an error naming the crack (`stress`).
    pub fn solve(&self, s: &Stress) -> Result<ModeResponse, InputError> {
        let x = self.amplitudes(s);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(InputError::invalid(
                "stress",
                format!(
                    "the amplitude {i} is outside the range of f64 for this stress, material \
                     and length unit; express the input in other units"
                ),
            ));
        }
        Ok(self.response(&x))
    }

    fn response(&self, x: &[f64]) -> ModeResponse {
        let t = self.layout.total();
        let n = self.layout.n_cracks();
        let slip: Vec<Vec<f64>> = (0..n).map(|j| x[self.layout.range(j)].to_vec()).collect();
        let opening: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let r = self.layout.range(j);
                x[t + r.start..t + r.end].to_vec()
            })
            .collect();
        let sif = (0..n)
            .map(|j| sif(&self.set.cracks()[j], self.k, &slip[j], &opening[j]))
            .collect();
        ModeResponse {
            v: slip.iter().map(|s| s[0]).collect(),
            w: opening.iter().map(|s| s[0]).collect(),
            modes: self.layout.all_modes().to_vec(),
            slip,
            opening,
            sif,
        }
    }

    /// Cracks' contribution to the compliance of a region of area `area` (3×3, Voigt
    /// `εxx, εyy, 2εxy` rows against `Sxx, Syy, Sxy` columns), from the mean jumps.
    pub fn compliance(&self, area: f64) -> [[f64; 3]; 3] {
        compliance_from(self.set, area, |s| {
            let r = self.response(&self.amplitudes(s));
            (r.v, r.w)
        })
    }
}

/// The 3×3 compliance from a solver of mean jumps for unit stresses.
pub fn compliance_from(
    set: &CrackSet,
    area: f64,
    mut solve: impl FnMut(&Stress) -> (Vec<f64>, Vec<f64>),
) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    let units = [
        Stress::new(1.0, 0.0, 0.0),
        Stress::new(0.0, 0.0, 1.0),
        Stress::new(0.0, 1.0, 0.0),
    ];
    for (col, s) in units.iter().enumerate() {
        let (v, w) = solve(s);
        let e = mean_strain(set, &v, &w, area);
        for r in 0..3 {
            out[r][col] = e[r];
        }
    }
    out
}

/// The first-order elastic solver under its old path: [`crate::elastic::OpenCracks`] for
/// either face condition (open faces solve `K x = −F^w`, closed frictionless faces the
/// slip block `A v = −Q^w` with `w = 0`), constructed with the errors of this module.
pub struct FirstOrderElastic<'a>(crate::elastic::OpenCracks<'a>);

impl<'a> FirstOrderElastic<'a> {
    /// Assemble (memory checked first) and factorise. Errors: `memory`, or `cracks` if
    /// the matrix is singular.
    pub fn new(
        set: &'a CrackSet,
        mat: &Material,
        kind: MatrixKind,
        faces: Faces,
    ) -> Result<Self, InputError> {
        crate::elastic::OpenCracks::with_faces(set, mat, kind, faces, None)
            .map(FirstOrderElastic)
            .map_err(crate::elastic::singular_input)
    }

    /// Mean slips and openings for stress `s` ([`crate::elastic::OpenCracks::jumps`]).
    pub fn jumps(&self, s: &Stress) -> (Vec<f64>, Vec<f64>) {
        self.0.jumps(s)
    }

    /// The average-traction SIF estimate ([`crate::elastic::OpenCracks::sif_estimate`]).
    pub fn sif_estimate(&self, v: &[f64], w: &[f64]) -> Vec<Sif> {
        self.0.sif_estimate(v, w)
    }

    /// Compliance contribution ([`crate::elastic::OpenCracks::compliance`]).
    pub fn compliance(&self, area: f64) -> [[f64; 3]; 3] {
        self.0.compliance(area)
    }

    /// The solver of [`crate::elastic`] behind this one.
    pub fn inner(&self) -> &crate::elastic::OpenCracks<'a> {
        &self.0
    }
}

impl crate::elastic::OpenCracks<'_> {
    /// The first-order model's average-traction estimate of the stress intensity factors
    /// per crack, from mean jumps `v`, `w` ([`sif`] with the mode-1
    /// amplitudes only: `K ≈ (k c_1/(2a)) √(πa)`).
    pub fn sif_estimate(&self, v: &[f64], w: &[f64]) -> Vec<Sif> {
        self.set
            .cracks()
            .iter()
            .enumerate()
            .map(|(j, c)| sif(c, self.k, &v[j..j + 1], &w[j..j + 1]))
            .collect()
    }
}
