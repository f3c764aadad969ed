//! The discrete elastic Coulomb-friction system (Sections 2.2, 4.1): N nodes, each with a
//! slip `v_j` and an opening `w_j`, forces
//!
//! ```text
//! [Q; P] = F0 + λ g F1 + Ks [v; w]
//! ```
//!
//! with `Ks` (2N×2N, symmetric) ordered like [`crate::influence`], friction coefficients
//! `f_j ≥ 0`, the mean load `F0` (forces at g = 0) and the amplitude `F1` (change per
//! unit g at λ = 1). The crack model produces one ([`FrictionSystem::from_load_case`]); a
//! user can also give one directly as JSON ([`FrictionSystem::from_json`]), e.g. from a
//! finite-element model: the laws (15)–(20) are the same.

use crate::dense::{Col, ColExt, Mat, amax, col, mat_amax, mat_iter, mat_vec};
use crate::error::InputError;
use crate::geometry::CrackSet;
use crate::influence::{stiffness_raw, symmetric_part};
use crate::loading::nodal_forces;
use crate::material::Material;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Whether crack interaction is kept.
///
/// Spelled `full` / `none` in JSON, TOML and on the command line ([`FromStr`](std::str::FromStr),
/// [`Display`](std::fmt::Display)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    /// The full first-order stiffness Ks. Default.
    #[default]
    Full,
    /// Only the diagonal (each crack alone: the "uncoupled" model of Appendix A).
    None,
}

impl Coupling {
    /// Every value, in the order of the documentation.
    pub const ALL: [Coupling; 2] = [Coupling::Full, Coupling::None];

    /// The lowercase name (`full`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Full => "full",
            Coupling::None => "none",
        }
    }
}

impl std::fmt::Display for Coupling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Coupling {
    type Err = InputError;

    /// Parse `full` or `none` (case-insensitive); the error names the field `coupling`.
    fn from_str(s: &str) -> Result<Self, InputError> {
        Coupling::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| InputError::invalid("coupling", format!("expected `full` or `none`, got `{s}`")))
    }
}

/// Relative asymmetry `max|K - Kᵀ| / max|K|` accepted for a user-given stiffness.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// The discrete frictional system.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionSystem {
    /// Symmetric stiffness Ks, 2N×2N, rows `[Q; P]`, columns `[v; w]`.
    pub stiffness: Mat<f64>,
    /// Friction coefficient of each node (length N, each ≥ 0).
    pub friction: Vec<f64>,
    /// Forces at g = 0: `[Q0; P0]` (length 2N).
    pub mean_load: Col<f64>,
    /// Change of the forces per unit g at λ = 1: `[Q1; P1]` (length 2N).
    pub amplitude: Col<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SystemJson {
    stiffness: Vec<Vec<f64>>,
    friction: FrictionJson,
    mean_load: Vec<f64>,
    amplitude: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FrictionJson {
    One(f64),
    Many(Vec<f64>),
}

impl FrictionSystem {
    /// Validate and build: square 2N×2N, finite, symmetric to [`SYMMETRY_TOL`]
    /// (then symmetrised exactly), positive diagonal, positive definite
    /// ([`check_positive_definite`]), `f ≥ 0`, lengths agree.
    ///
    /// Every test is relative to the matrix's own scale `max|K|`, so a stiffness in any
    /// units (`c K` for any `c > 0`) is accepted or refused alike.
    pub fn new(
        stiffness: Mat<f64>,
        friction: Vec<f64>,
        mean_load: Col<f64>,
        amplitude: Col<f64>,
    ) -> Result<Self, InputError> {
        let m = stiffness.nrows();
        if m == 0 || m != stiffness.ncols() || !m.is_multiple_of(2) {
            return Err(InputError::invalid(
                "stiffness",
                format!("must be square 2N×2N with N ≥ 1, got {}×{}", m, stiffness.ncols()),
            ));
        }
        let n = m / 2;
        if let Some((idx, _)) = mat_iter(&stiffness).enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(InputError::invalid(
                "stiffness",
                format!("entry [{}][{}] is not finite", idx % m, idx / m),
            ));
        }
        let scale = mat_amax(&stiffness);
        for j in 0..m {
            if stiffness[(j, j)] <= 0.0 {
                return Err(InputError::invalid(
                    "stiffness",
                    format!("diagonal entry [{j}][{j}] must be > 0"),
                ));
            }
            for i in (j + 1)..m {
                if (stiffness[(i, j)] - stiffness[(j, i)]).abs() > SYMMETRY_TOL * scale {
                    return Err(InputError::invalid(
                        "stiffness",
                        format!(
                            "not symmetric: [{i}][{j}] = {} but [{j}][{i}] = {} (tolerance {SYMMETRY_TOL} × max|K|)",
                            stiffness[(i, j)],
                            stiffness[(j, i)]
                        ),
                    ));
                }
            }
        }
        if friction.len() != n {
            return Err(InputError::invalid(
                "friction",
                format!("expected {n} values (one per node), got {}", friction.len()),
            ));
        }
        if let Some((j, f)) = friction
            .iter()
            .enumerate()
            .find(|(_, f)| !(f.is_finite() && **f >= 0.0))
        {
            return Err(InputError::invalid(
                "friction",
                format!("node {j}: must be finite and ≥ 0, got {f}"),
            ));
        }
        for (name, v) in [("mean_load", &mean_load), ("amplitude", &amplitude)] {
            if v.nrows() != m {
                return Err(InputError::invalid(
                    name,
                    format!("expected {m} values [Q_1..Q_N, P_1..P_N], got {}", v.nrows()),
                ));
            }
            if let Some((j, x)) = v.as_slice().iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(InputError::invalid(
                    name,
                    format!("entry {j} is not finite ({x})"),
                ));
            }
        }
        let stiffness = symmetric_part(&stiffness);
        check_positive_definite(&stiffness)?;
        Ok(FrictionSystem {
            stiffness,
            friction,
            mean_load,
            amplitude,
        })
    }

    /// The system of a crack set under a [`LoadCase`](crate::loading::LoadCase),
    /// `S(t) = p0 (S0 + λ S1 g(t))`: `F0 = F^w(p0 S0)`, `F1 = F^w(p0 S1)` (Eq. 40), `Ks` from
    /// [`crate::influence`] (or only its diagonal with [`Coupling::None`]).
    pub fn from_load_case(
        set: &CrackSet,
        mat: &Material,
        case: &crate::loading::LoadCase,
        coupling: Coupling,
    ) -> Result<Self, InputError> {
        case.validate()?;
        let n = set.len();
        if coupling == Coupling::Full {
            // The raw K and its symmetric part: two dense 2N×2N matrices.
            crate::numerics::check_dense(
                &format!("the dense 2N×2N stiffness for N = {n}"),
                crate::numerics::dense_matrix_bytes(2 * n, 2 * n, 2),
            )?;
        }
        let stiffness = match coupling {
            Coupling::Full => symmetric_part(&stiffness_raw(set, mat)),
            Coupling::None => crate::dense::mat_diagonal(&vec![mat.k(); 2 * n]),
        };
        Ok(FrictionSystem {
            stiffness,
            friction: vec![case.friction; n],
            mean_load: nodal_forces(set, &case.mean_stress()),
            amplitude: nodal_forces(set, &case.amplitude_stress()),
        })
    }

    /// Parse the JSON form
    /// `{"stiffness": [[..]], "friction": f | [..], "mean_load": [..], "amplitude": [..]}`.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, InputError> {
        let j: SystemJson = serde_json::from_str(text).map_err(|e| InputError::Field {
            path: path.to_path_buf(),
            line: e.line(),
            field: "(json)".into(),
            message: e.to_string(),
        })?;
        let m = j.stiffness.len();
        if let Some((r, row)) = j.stiffness.iter().enumerate().find(|(_, r)| r.len() != m) {
            return Err(InputError::File {
                path: path.to_path_buf(),
                message: format!(
                    "stiffness row {r} has {} entries, expected {m} (square matrix)",
                    row.len()
                ),
            });
        }
        let stiffness = Mat::from_fn(m, m, |r, c| j.stiffness[r][c]);
        let friction = match j.friction {
            FrictionJson::One(f) => vec![f; m / 2],
            FrictionJson::Many(v) => v,
        };
        FrictionSystem::new(stiffness, friction, col(&j.mean_load), col(&j.amplitude)).map_err(|e| {
            InputError::File {
                path: path.to_path_buf(),
                message: e.to_string(),
            }
        })
    }

    /// Read [`FrictionSystem::from_json`] from a file.
    pub fn read_json(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|source| InputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, path)
    }

    /// JSON form (round-trips through [`FrictionSystem::from_json`]).
    pub fn to_json(&self) -> serde_json::Value {
        let m = self.stiffness.nrows();
        serde_json::json!({
            "stiffness": (0..m).map(|r| (0..m).map(|c| self.stiffness[(r, c)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "friction": self.friction,
            "mean_load": self.mean_load.as_slice(),
            "amplitude": self.amplitude.as_slice(),
        })
    }

    /// Number of nodes N.
    pub fn n(&self) -> usize {
        self.friction.len()
    }

    /// Forces `F0 + λ g F1 + Ks x` at state `x = [v; w]`.
    pub fn forces(&self, lambda: f64, g: f64, x: &Col<f64>) -> Col<f64> {
        let kx = mat_vec(self.stiffness.as_ref(), x.as_slice());
        let s = lambda * g;
        Col::from_fn(self.mean_load.nrows(), |i| {
            self.mean_load[i] + self.amplitude[i] * s + kx[i]
        })
    }

    /// Mean diagonal stiffness (the `k` used to scale tolerances).
    pub fn k_scale(&self) -> f64 {
        let m = self.stiffness.nrows();
        (0..m).map(|i| self.stiffness[(i, i)]).sum::<f64>() / m as f64
    }

    /// Force scale `max(|F0|_∞, λ |F1|_∞)` (positive; 1 if both vanish).
    pub fn force_scale(&self, lambda: f64) -> f64 {
        let s = amax(self.mean_load.as_slice()).max(lambda.abs() * amax(self.amplitude.as_slice()));
        if s > 0.0 { s } else { 1.0 }
    }
}

/// Check that a symmetric stiffness is positive definite: the Cholesky factorisation
/// `K / max|K| = L Lᵀ` exists (every pivot positive in floating point).
///
/// Dividing by `max|K|` first makes the test independent of the units of `K` and keeps
/// the factorisation far from overflow or underflow. The elastic energy `½ xᵀ K x` of
/// Sections 2.2 and 4.1 is positive only for such a `K`; for an indefinite one the
/// frictional laws have no unique response and the shakedown bounds mean nothing. On
/// failure the error is [`InputError::NotPositiveDefinite`] with the smallest eigenvalue
/// (in the units of `K`). Cost: one dense Cholesky, `m³/3` flops for `m = 2N`, plus a
/// symmetric eigenvalue solve only when the factorisation fails.
pub fn check_positive_definite(k: &Mat<f64>) -> Result<(), InputError> {
    let m = k.nrows();
    let scale = mat_amax(k);
    if m == 0 || !(scale.is_finite() && scale > 0.0) {
        return Err(InputError::invalid(
            "stiffness",
            format!("must be a non-zero finite {m}×{m} matrix"),
        ));
    }
    let a = faer::Mat::<f64>::from_fn(m, m, |i, j| k[(i, j)] / scale);
    if a.llt(faer::Side::Lower).is_ok() {
        return Ok(());
    }
    let min_eigenvalue = a
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .ok()
        .and_then(|e| e.first().copied())
        .map_or(f64::NAN, |e| e * scale);
    Err(InputError::NotPositiveDefinite {
        name: "stiffness".into(),
        min_eigenvalue,
        scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_and_validation() {
        let s = FrictionSystem::new(
            crate::dense::mat_from_rows(2, 2, &[2.0, 0.3, 0.3, 2.0]),
            vec![0.5],
            col(&[0.1, 1.0]),
            col(&[1.0, 0.2]),
        )
        .unwrap();
        let text = s.to_json().to_string();
        let back = FrictionSystem::from_json(&text, Path::new("s.json")).unwrap();
        assert_eq!(s, back);
        let bad =
            r#"{"stiffness": [[2, 0.5],[0.3, 2]], "friction": 0.5, "mean_load": [0,1], "amplitude": [1,0]}"#;
        assert!(
            FrictionSystem::from_json(bad, Path::new("s.json"))
                .unwrap_err()
                .to_string()
                .contains("symmetric")
        );
        let bad =
            r#"{"stiffness": [[2, 0.3],[0.3, 2]], "friction": -1, "mean_load": [0,1], "amplitude": [1,0]}"#;
        assert!(FrictionSystem::from_json(bad, Path::new("s.json")).is_err());
        let bad = r#"{"stiffness": [[2, 0.3],[0.3, 2]], "friction": 0.5, "mean_load": [0,1,3], "amplitude": [1,0]}"#;
        assert!(FrictionSystem::from_json(bad, Path::new("s.json")).is_err());
    }

    /// Positive definiteness is decided relative to max|K|: the same matrices in units
    /// scaled by 1e-9 … 1e12 are accepted or refused alike, and the reported smallest
    /// eigenvalue scales with them (relative 1e-12: a 4×4 symmetric eigenvalue solve is
    /// accurate to a few ε of max|K|, and this eigenvalue is of the order of max|K|).
    #[test]
    fn positive_definite_in_any_units() {
        let spd = [
            2.0, 0.1, 0.0, 0.05, 0.1, 2.0, 0.05, 0.0, 0.0, 0.05, 2.0, 0.2, 0.05, 0.0, 0.2, 2.0,
        ];
        // The block [[2, 2.5], [2.5, 2]] of nodes 0 and 3 has eigenvalue −0.5; the whole
        // matrix's smallest eigenvalue is computed below as the reference by the general
        // (unsymmetric, Hessenberg QR) eigenvalue solver, not the symmetric one under test.
        let mut indefinite = spd;
        indefinite[3] = 2.5;
        indefinite[12] = 2.5;
        let reference = crate::dense::mat_from_rows(4, 4, &indefinite)
            .eigenvalues()
            .unwrap()
            .iter()
            .map(|z| z.re)
            .fold(f64::INFINITY, f64::min);
        assert!(reference < -0.4);
        for c in [1e-9, 1e-6, 1e-3, 1.0, 1e3, 1e6, 1e9, 1e12] {
            let scaled = |m: &[f64; 16]| crate::dense::mat_from_rows(4, 4, &m.map(|x| x * c));
            let sys = FrictionSystem::new(
                scaled(&spd),
                vec![0.5, 0.5],
                col(&[0.0, 0.0, c, c]),
                col(&[c, 0.0, 0.0, 0.0]),
            );
            assert!(sys.is_ok(), "scale {c}: {:?}", sys.err());
            match check_positive_definite(&scaled(&indefinite)) {
                Err(InputError::NotPositiveDefinite {
                    min_eigenvalue,
                    scale,
                    ..
                }) => {
                    assert!(
                        (min_eigenvalue / (reference * c) - 1.0).abs() < 1e-12,
                        "scale {c}: {min_eigenvalue}"
                    );
                    assert!((scale / (2.5 * c) - 1.0).abs() < 1e-15);
                }
                other => panic!("scale {c}: expected NotPositiveDefinite, got {other:?}"),
            }
        }
        // Positive semi-definite but singular (x = [1, -1] has zero energy): refused.
        let singular = crate::dense::mat_from_rows(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(check_positive_definite(&singular).is_err());
    }

    #[test]
    fn coupling_parses_its_names() {
        for c in Coupling::ALL {
            assert_eq!(c.to_string().parse::<Coupling>().unwrap(), c);
        }
        assert_eq!("NONE".parse::<Coupling>().unwrap(), Coupling::None);
        let e = "partial".parse::<Coupling>().unwrap_err().to_string();
        assert!(e.contains("coupling") && e.contains("partial"), "{e}");
    }
}
