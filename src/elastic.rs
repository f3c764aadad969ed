//! Elastic response of the first-order model for either face condition ([`Faces`]):
//! open faces (Kachanov's classic problem, Section 3) are traction-free, so
//! `[Q; P] = F^w + K x = 0`, i.e. `K x = -F^w`; closed frictionless faces have `w = 0` and
//! zero shear, so the slip block solves `A v = -Q^w` (the closed-crack compliance).
//! [`OpenCracks`] is the one solver of both (the higher-order model's counterpart is
//! `galerkin::ModeElastic`).
//!
//! The effective average crack-face tractions are `k v_i / (2 a_i)` (shear) and
//! `k w_i / (2 a_i)` (normal, opening positive); for an isolated crack they equal the
//! remote resolved tractions `σ_xy'` and `σ_yy'`.
//!
//! Compliance contribution (Voigt order `εxx, εyy, 2εxy` against `Sxx, Syy, Sxy`): from
//! the mean displacement jumps, `Δε = (1/A) Σ_i 2 a_i sym(n_i ⊗ (v_i t_i + w_i n_i))`,
//! with `t_i = (cos φ_i, sin φ_i)`, `n_i = (-sin φ_i, cos φ_i)`; column `k` is the
//! response to the unit stress in that slot. It is exact for open cracks in the
//! first-order model (the mean jump is all that the average strain needs).
//!
//! Method and cost: K is assembled in a power-of-two length unit (exact, so the same bits,
//! and no overflow for any length unit; the right-hand side is scaled the same way), its size checked against the
//! available memory first ([`crate::numerics::check_dense`]); the symmetric `Ks` is
//! factorised by faer's blocked Cholesky, the raw K (or an indefinite `Ks`) by faer's
//! blocked partial-pivoting LU, `O((2N)³/3)` flops (`O(N³/3)` for closed faces: the slip
//! block only), then each stress costs one `O((2N)²)` solve. Memory about `3 (2N)² × 8`
//! bytes.

use crate::dense::Col;
use crate::error::InputError;
use crate::geometry::{CrackSet, length_scale};
use crate::influence::{Progress, stiffness_raw_with, symmetric_part};
use crate::loading::{Stress, nodal_forces};
use crate::material::Material;
use crate::numerics::{check_dense, dense_matrix_bytes};
use faer::linalg::solvers::Solve;
use serde::{Deserialize, Serialize};

/// Which stiffness matrix to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MatrixKind {
    /// The raw, slightly unsymmetric K of Eqs. (24)–(34).
    Raw,
    /// Its symmetric part Ks (what the frictional system uses). Default.
    #[default]
    Symmetric,
}

impl std::str::FromStr for MatrixKind {
    type Err = InputError;

    /// `raw` or `symmetric`.
    fn from_str(s: &str) -> Result<Self, InputError> {
        match s {
            "raw" => Ok(MatrixKind::Raw),
            "symmetric" => Ok(MatrixKind::Symmetric),
            _ => Err(InputError::invalid(
                "matrix",
                format!("expected `raw` or `symmetric`, got `{s}`"),
            )),
        }
    }
}

/// Crack-face condition of an elastic solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Faces {
    /// Traction-free faces (Kachanov's classic problem). Default.
    #[default]
    Open,
    /// Faces in frictionless contact: no opening, free slip (the closed-crack compliance).
    Closed,
}

impl std::str::FromStr for Faces {
    type Err = InputError;

    /// `open` or `closed`.
    fn from_str(s: &str) -> Result<Self, InputError> {
        match s {
            "open" => Ok(Faces::Open),
            "closed" => Ok(Faces::Closed),
            _ => Err(InputError::invalid(
                "faces",
                format!("expected `open` or `closed`, got `{s}`"),
            )),
        }
    }
}

/// Open-crack response to one remote stress (or closed-crack, with `w = 0`).
#[derive(Debug, Clone, Serialize)]
pub struct ElasticResponse {
    /// Mean slips v_i.
    pub v: Vec<f64>,
    /// Mean openings w_i.
    pub w: Vec<f64>,
    /// Effective average shear tractions `k v_i / (2 a_i)`.
    pub shear_traction: Vec<f64>,
    /// Effective average normal tractions `k w_i / (2 a_i)` (tension positive).
    pub normal_traction: Vec<f64>,
}

/// Failure of the open-crack solve: the chosen K is singular to working precision.
#[derive(Debug, thiserror::Error)]
#[error("the stiffness matrix is singular to working precision (cracks too close for the first-order model)")]
pub struct SingularStiffness;

/// Why [`OpenCracks::try_new`] refused.
#[derive(Debug, thiserror::Error)]
pub enum OpenCracksError {
    /// The dense K does not fit in memory (the message names the size).
    #[error(transparent)]
    Input(#[from] InputError),
    /// K is singular to working precision.
    #[error(transparent)]
    Singular(#[from] SingularStiffness),
}

/// The first-order elastic solver, open or closed frictionless faces ([`Faces`]):
/// factorises K (open) or its slip block (closed) once, solves for many stresses.
pub struct OpenCracks<'a> {
    pub(crate) set: &'a CrackSet,
    pub(crate) k: f64,
    faces: Faces,
    /// The power-of-two length unit of the factorised K (module doc).
    unit: f64,
    factor: Factor,
}

/// Cholesky for a positive definite Ks (half the work of LU), LU otherwise (faer, blocked).
enum Factor {
    Cholesky(faer::linalg::solvers::Llt<f64>),
    Lu(faer::linalg::solvers::PartialPivLu<f64>),
}

/// Bytes of the dense open-crack path: raw K, Ks and the factor, `3 (2N)² × 8`.
pub fn open_cracks_bytes(n: usize) -> u64 {
    dense_matrix_bytes(2 * n, 2 * n, 3)
}

impl<'a> OpenCracks<'a> {
    /// Assemble and factorise the chosen K for open faces (see [`OpenCracks::try_new`] for
    /// the memory check and progress).
    pub fn new(set: &'a CrackSet, mat: &Material, kind: MatrixKind) -> Result<Self, SingularStiffness> {
        Self::factorise(set, mat, kind, Faces::Open, None)
    }

    /// [`OpenCracks::try_new`] for either face condition: with [`Faces::Closed`] the slip
    /// block `A` of the chosen K is factorised and every solve has `w = 0`.
    pub fn with_faces(
        set: &'a CrackSet,
        mat: &Material,
        kind: MatrixKind,
        faces: Faces,
        progress: Option<&Progress>,
    ) -> Result<Self, OpenCracksError> {
        let n = set.len();
        check_dense(
            &format!("the open-crack solve (2N×2N stiffness, N = {n})"),
            open_cracks_bytes(n),
        )?;
        Ok(Self::factorise(set, mat, kind, faces, progress)?)
    }

    /// The face condition solved for.
    pub fn faces(&self) -> Faces {
        self.faces
    }

    /// Check the dense memory ([`open_cracks_bytes`] against the available memory), then
    /// assemble (reporting assembled columns to `progress`) and factorise.
    pub fn try_new(
        set: &'a CrackSet,
        mat: &Material,
        kind: MatrixKind,
        progress: Option<&Progress>,
    ) -> Result<Self, OpenCracksError> {
        Self::with_faces(set, mat, kind, Faces::Open, progress)
    }

    fn factorise(
        set: &'a CrackSet,
        mat: &Material,
        kind: MatrixKind,
        faces: Faces,
        progress: Option<&Progress>,
    ) -> Result<Self, SingularStiffness> {
        let unit = length_scale(set.cracks());
        let raw = stiffness_raw_with(set, mat, progress);
        let m = match kind {
            MatrixKind::Raw => raw,
            MatrixKind::Symmetric => symmetric_part(&raw),
        };
        let dim = match faces {
            Faces::Open => m.nrows(),
            Faces::Closed => set.len(),
        };
        let fm = faer::Mat::<f64>::from_fn(dim, dim, |i, j| m[(i, j)]);
        drop(m);
        let k = mat.k();
        if kind == MatrixKind::Symmetric
            && let Ok(ch) = fm.llt(faer::Side::Lower)
        {
            // Positive definite; reject only if numerically singular (pivot² below 1e-12 k²).
            let l = ch.L().diagonal();
            let dmax = l.column_vector().iter().fold(0.0f64, |m, d| m.max(d.abs()));
            if l.column_vector().iter().all(|d| d.abs() > 1e-6 * dmax) {
                return Ok(OpenCracks {
                    set,
                    k,
                    faces,
                    unit,
                    factor: Factor::Cholesky(ch),
                });
            }
        }
        let lu = fm.partial_piv_lu();
        // Reject numerically singular K (pivot below 1e-12 of the largest).
        let u = lu.U().diagonal();
        let dmax = u.column_vector().iter().fold(0.0f64, |m, d| m.max(d.abs()));
        if u.column_vector()
            .iter()
            .any(|d| d.abs() <= 1e-12 * dmax || d.is_nan())
        {
            return Err(SingularStiffness);
        }
        Ok(OpenCracks {
            set,
            k,
            faces,
            unit,
            factor: Factor::Lu(lu),
        })
    }

    /// Mean slips and openings `(v, w)` for stress `s`: `K x = -F^w(S)` for open faces,
    /// `A v = -Q^w(S)`, `w = 0` for closed ones. Values outside the `f64` range come back
    /// as ±∞.
    pub fn jumps(&self, s: &Stress) -> (Vec<f64>, Vec<f64>) {
        let n = self.set.len();
        let dim = match self.faces {
            Faces::Open => 2 * n,
            Faces::Closed => n,
        };
        // Solve in the length unit of the factor: F^w and x scale with length exactly.
        let inv = 1.0 / self.unit;
        let f = nodal_forces(self.set, s);
        let mut rhs = faer::Mat::<f64>::from_fn(dim, 1, |i, _| -f[i] * inv);
        match &self.factor {
            Factor::Cholesky(ch) => ch.solve_in_place(rhs.as_mut()),
            Factor::Lu(lu) => lu.solve_in_place(rhs.as_mut()),
        }
        let x: Vec<f64> = (0..dim).map(|i| rhs[(i, 0)] * self.unit).collect();
        match self.faces {
            Faces::Open => (x[..n].to_vec(), x[n..].to_vec()),
            Faces::Closed => (x, vec![0.0; n]),
        }
    }

    /// The response to stress `s` ([`OpenCracks::jumps`] and the effective tractions).
    /// Values outside the `f64` range come back as ±∞ here; use
    /// [`OpenCracks::try_solve`] for an error instead.
    pub fn solve(&self, s: &Stress) -> ElasticResponse {
        let (v, w) = self.jumps(s);
        let cr = self.set.cracks();
        ElasticResponse {
            shear_traction: v.iter().zip(cr).map(|(v, c)| self.k * v / (2.0 * c.a)).collect(),
            normal_traction: w.iter().zip(cr).map(|(w, c)| self.k * w / (2.0 * c.a)).collect(),
            v,
            w,
        }
    }

    /// [`OpenCracks::solve`], with a slip, opening or traction outside the `f64` range
    /// reported as an error naming the crack and the stress (`stress`).
    pub fn try_solve(&self, s: &Stress) -> Result<ElasticResponse, InputError> {
        let r = self.solve(s);
        let cols = [
            ("v", &r.v),
            ("w", &r.w),
            ("shear_traction", &r.shear_traction),
            ("normal_traction", &r.normal_traction),
        ];
        for (name, col) in cols {
            if let Some(j) = col.iter().position(|x| !x.is_finite()) {
                return Err(InputError::invalid(
                    "stress",
                    format!(
                        "the output {name} of crack {j} is outside the range of f64 for this stress, \
                         material and length unit; express the input in other units"
                    ),
                ));
            }
        }
        Ok(r)
    }

    /// Cracks' contribution to the effective compliance of a region of area `area`
    /// (3×3, Voigt `εxx, εyy, 2εxy` rows against `Sxx, Syy, Sxy` columns).
    pub fn compliance(&self, area: f64) -> [[f64; 3]; 3] {
        let mut out = [[0.0; 3]; 3];
        let units = [
            Stress::new(1.0, 0.0, 0.0),
            Stress::new(0.0, 0.0, 1.0),
            Stress::new(0.0, 1.0, 0.0),
        ];
        for (col, s) in units.iter().enumerate() {
            let r = self.solve(s);
            let e = mean_strain(self.set, &r.v, &r.w, area);
            out[0][col] = e[0];
            out[1][col] = e[1];
            out[2][col] = e[2];
        }
        out
    }
}

/// Cracks' contribution to the mean strain of a region of area `area`, Voigt
/// `[εxx, εyy, 2εxy]`, from mean slips `v` and openings `w` (module doc).
/// Panics if `v` or `w` does not have one entry per crack (a caller bug).
pub fn mean_strain(set: &CrackSet, v: &[f64], w: &[f64], area: f64) -> [f64; 3] {
    assert!(
        v.len() == set.len() && w.len() == set.len(),
        "mean_strain: {} cracks but {} slips and {} openings",
        set.len(),
        v.len(),
        w.len()
    );
    let mut e = [0.0; 3];
    for (i, c) in set.cracks().iter().enumerate() {
        let (s, co) = c.phi.sin_cos();
        let (t, n) = ([co, s], [-s, co]);
        let b = [v[i] * t[0] + w[i] * n[0], v[i] * t[1] + w[i] * n[1]];
        let l = 2.0 * c.a / area;
        e[0] += l * n[0] * b[0];
        e[1] += l * n[1] * b[1];
        e[2] += l * (n[0] * b[1] + n[1] * b[0]);
    }
    e
}

/// Convenience: assemble, factorise and solve once.
pub fn elastic_response(
    set: &CrackSet,
    mat: &Material,
    s: &Stress,
    kind: MatrixKind,
) -> Result<ElasticResponse, SingularStiffness> {
    Ok(OpenCracks::new(set, mat, kind)?.solve(s))
}

/// Convenience: first-order mean jumps `(v, w)` for one stress and face condition
/// (memory checked first). Errors: `memory`, or `cracks` if the matrix is singular.
pub fn first_order_response(
    set: &CrackSet,
    mat: &Material,
    s: &Stress,
    kind: MatrixKind,
    faces: Faces,
) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    Ok(OpenCracks::with_faces(set, mat, kind, faces, None)
        .map_err(singular_input)?
        .jumps(s))
}

/// A failed first-order factorisation as an input error (`cracks` when K is singular).
pub fn singular_input(e: OpenCracksError) -> InputError {
    match e {
        OpenCracksError::Input(e) => e,
        OpenCracksError::Singular(_) => InputError::invalid(
            "cracks",
            "the stiffness matrix is singular to working precision".to_string(),
        ),
    }
}

/// `[v; w]` as one vector from a response.
pub fn response_vector(r: &ElasticResponse) -> Col<f64> {
    crate::dense::col(&r.v.iter().chain(&r.w).copied().collect::<Vec<_>>())
}
