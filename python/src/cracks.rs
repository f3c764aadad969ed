//! The problem's inputs: `CrackSet` (with `generate`), `Material`, `LoadCase`, and the
//! parsing of stress 3-tuples and material keywords shared by every function.

use crate::convert::{Matrix, Vector, vec_from};
use crate::errors::{OrPy, error, invalid};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use crackdamp::population::{
    Centres, DEFAULT_MAX_ATTEMPTS, DEFAULT_SEED, Orientation, PopulationSpec, SizeLaw,
};
use numpy::PyArray2;
use pyo3::prelude::*;
use std::path::PathBuf;

/// A validated set of straight cracks (centre `x, y`, semi-length `a`, angle `phi` in
/// radians); intersecting or touching cracks are refused.
#[pyclass(name = "CrackSet", module = "crackdamp", frozen)]
#[derive(Clone)]
pub struct PyCrackSet {
    /// The library's crack set.
    pub set: CrackSet,
}

#[pymethods]
impl PyCrackSet {
    /// `CrackSet(x, y, a, phi)` from four equal-length array-likes.
    #[new]
    fn py_new(x: Vector<'_>, y: Vector<'_>, a: Vector<'_>, phi: Vector<'_>) -> PyResult<Self> {
        let (x, y, a, phi) = (vec_from(&x), vec_from(&y), vec_from(&a), vec_from(&phi));
        let n = x.len();
        for (name, v) in [("y", &y), ("a", &a), ("phi", &phi)] {
            if v.len() != n {
                return Err(invalid(
                    name,
                    format!("must have the length of x ({n}), got {}", v.len()),
                ));
            }
        }
        let cracks = (0..n).map(|i| Crack::new(x[i], y[i], a[i], phi[i])).collect();
        Ok(PyCrackSet {
            set: CrackSet::new(cracks).py()?,
        })
    }

    /// Read a crack CSV (header `x,y,a,phi`; `#` comment lines), as `crackdamp cycle FILE`.
    #[staticmethod]
    fn from_csv(path: PathBuf) -> PyResult<Self> {
        Ok(PyCrackSet {
            set: CrackSet::read_csv(&path).py()?,
        })
    }

    /// `CrackSet.from_numpy(arr)` from an `(N, 4)` array of rows `x, y, a, phi`.
    #[staticmethod]
    fn from_numpy(arr: Matrix<'_>) -> PyResult<Self> {
        let rows = crate::convert::fixed_rows(&arr, 4, "arr")?;
        let cracks = rows.iter().map(|r| Crack::new(r[0], r[1], r[2], r[3])).collect();
        Ok(PyCrackSet {
            set: CrackSet::new(cracks).py()?,
        })
    }

    /// The cracks as an `(N, 4)` float64 array with columns `x, y, a, phi`.
    fn to_numpy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = self.set.cracks();
        crate::convert::rows_to_py(py, c.len(), 4, |i, j| {
            let k = &c[i];
            [k.x, k.y, k.a, k.phi][j]
        })
    }

    /// Write the cracks as a crack CSV (the format `from_csv` reads).
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        self.set.write_csv(&path, &[]).py()
    }

    /// The interaction coefficient I of Eq. (42) (0 for a single crack).
    fn interaction_coefficient(&self) -> f64 {
        crackdamp::population::interaction_coefficient(&self.set)
    }

    /// Mean semi-length ā (Eq. 43).
    #[getter]
    fn mean_a(&self) -> f64 {
        self.set.mean_a()
    }

    /// Bounding box of the centres `(xmin, ymin, xmax, ymax)`.
    fn bounding_box(&self) -> (f64, f64, f64, f64) {
        self.set.bounding_box()
    }

    fn __len__(&self) -> usize {
        self.set.len()
    }

    fn __repr__(&self) -> String {
        format!("CrackSet(n={}, mean_a={})", self.set.len(), self.set.mean_a())
    }
}

/// Linear isotropic material: shear modulus `mu`, Poisson's ratio `nu`, `plane` =
/// `"strain"` (κ = 3 − 4ν) or `"stress"` (κ = (3 − ν)/(1 + ν)).
#[pyclass(name = "Material", module = "crackdamp", frozen)]
#[derive(Clone)]
pub struct PyMaterial {
    /// The library's material.
    pub mat: Material,
}

/// `"strain"` / `"stress"` as a [`Plane`].
fn plane_from(s: &str) -> PyResult<Plane> {
    match s {
        "strain" => Ok(Plane::Strain),
        "stress" => Ok(Plane::Stress),
        _ => Err(invalid(
            "plane",
            format!("expected \"strain\" or \"stress\", got \"{s}\""),
        )),
    }
}

#[pymethods]
impl PyMaterial {
    #[new]
    #[pyo3(signature = (mu = 1.0, nu = 0.25, plane = "strain"))]
    fn py_new(mu: f64, nu: f64, plane: &str) -> PyResult<Self> {
        Ok(PyMaterial {
            mat: Material::new(mu, nu, plane_from(plane)?).py()?,
        })
    }

    /// Shear modulus μ.
    #[getter]
    fn mu(&self) -> f64 {
        self.mat.mu
    }

    /// Poisson's ratio ν.
    #[getter]
    fn nu(&self) -> f64 {
        self.mat.nu
    }

    /// `"strain"` or `"stress"`.
    #[getter]
    fn plane(&self) -> &'static str {
        match self.mat.plane {
            Plane::Strain => "strain",
            Plane::Stress => "stress",
        }
    }

    /// Kolosov constant κ.
    #[getter]
    fn kappa(&self) -> f64 {
        self.mat.kappa()
    }

    /// Self stiffness of a crack `k = 16μ/(π(κ+1))` (Eq. 21).
    #[getter]
    fn k(&self) -> f64 {
        self.mat.k()
    }

    fn __repr__(&self) -> String {
        format!(
            "Material(mu={}, nu={}, plane={:?})",
            self.mat.mu,
            self.mat.nu,
            self.plane()
        )
    }
}

/// The material of a call: a `Material` object, or the `mu`, `nu`, `plane` keywords
/// (defaults 1, 0.25, "strain"), not both.
pub fn material_from(
    material: Option<&PyMaterial>,
    mu: Option<f64>,
    nu: Option<f64>,
    plane: Option<&str>,
) -> PyResult<Material> {
    if let Some(m) = material {
        for (given, name) in [
            (mu.is_some(), "mu"),
            (nu.is_some(), "nu"),
            (plane.is_some(), "plane"),
        ] {
            if given {
                return Err(error(format!(
                    "{name} cannot be used with material: the Material already holds it"
                )));
            }
        }
        return Ok(m.mat);
    }
    Material::new(
        mu.unwrap_or(1.0),
        nu.unwrap_or(0.25),
        plane_from(plane.unwrap_or("strain"))?,
    )
    .py()
}

/// A stress 3-tuple `(sxx, sxy, syy)` (any length-3 sequence of finite numbers).
pub fn stress_from(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Stress> {
    let bad = || {
        invalid(
            name,
            "expected a stress (sxx, sxy, syy): three finite numbers".to_string(),
        )
    };
    let x: Vec<f64> = v.extract().map_err(|_| bad())?;
    if x.len() != 3 || !x.iter().all(|c| c.is_finite()) {
        return Err(bad());
    }
    Ok(Stress::new(x[0], x[1], x[2]))
}

/// A problem's loading (Eq. 41): friction coefficient `friction`, mean stress `s0` and
/// amplitude `s1` (3-tuples `(sxx, sxy, syy)`, times `p0`), stress scale `p0`.
#[pyclass(name = "LoadCase", module = "crackdamp", frozen)]
#[derive(Clone)]
pub struct PyLoadCase {
    /// The library's load case (validated).
    pub case: LoadCase,
}

#[pymethods]
impl PyLoadCase {
    #[new]
    #[pyo3(signature = (friction, s0, s1, p0 = 1.0))]
    fn py_new(friction: f64, s0: &Bound<'_, PyAny>, s1: &Bound<'_, PyAny>, p0: f64) -> PyResult<Self> {
        let case = LoadCase::new(friction, stress_from(s0, "s0")?, stress_from(s1, "s1")?).with_p0(p0);
        case.validate().py()?;
        Ok(PyLoadCase { case })
    }

    /// Friction coefficient f.
    #[getter]
    fn friction(&self) -> f64 {
        self.case.friction
    }
    /// Mean stress S0 as `(sxx, sxy, syy)`.
    #[getter]
    fn s0(&self) -> (f64, f64, f64) {
        let s = self.case.s0;
        (s.sxx, s.sxy, s.syy)
    }
    /// Amplitude S1 as `(sxx, sxy, syy)`.
    #[getter]
    fn s1(&self) -> (f64, f64, f64) {
        let s = self.case.s1;
        (s.sxx, s.sxy, s.syy)
    }
    /// Stress scale p0.
    #[getter]
    fn p0(&self) -> f64 {
        self.case.p0
    }

    fn __repr__(&self) -> String {
        format!(
            "LoadCase(friction={}, s0={:?}, s1={:?}, p0={})",
            self.case.friction,
            self.s0(),
            self.s1(),
            self.case.p0
        )
    }
}

/// The load case of a call: a `LoadCase`, or the `friction`, `s0`, `s1`, `p0` keywords.
pub fn case_from(
    case: Option<&PyLoadCase>,
    friction: Option<f64>,
    s0: Option<&Bound<'_, PyAny>>,
    s1: Option<&Bound<'_, PyAny>>,
    p0: Option<f64>,
) -> PyResult<LoadCase> {
    if let Some(c) = case {
        for (given, name) in [
            (friction.is_some(), "friction"),
            (s0.is_some(), "s0"),
            (s1.is_some(), "s1"),
            (p0.is_some(), "p0"),
        ] {
            if given {
                return Err(error(format!(
                    "{name} cannot be used with case: the LoadCase already holds it"
                )));
            }
        }
        return Ok(c.case);
    }
    let f = friction.ok_or_else(|| error("friction is required with a crack set"))?;
    let s0 = stress_from(s0.ok_or_else(|| error("s0 is required"))?, "s0")?;
    let s1 = stress_from(s1.ok_or_else(|| error("s1 is required"))?, "s1")?;
    let case = LoadCase::new(f, s0, s1).with_p0(p0.unwrap_or(1.0));
    case.validate().py()?;
    Ok(case)
}

/// An option that applies to one size law only.
fn only_for(name: &str, given: bool, law: &str, needed: &str) -> PyResult<()> {
    if given && law != needed {
        return Err(invalid(name, format!("applies only to size_law \"{needed}\"")));
    }
    Ok(())
}

/// The library's population spec from `generate`'s keywords (ranges are checked by
/// [`PopulationSpec::validate`]; this checks only which keywords go together).
#[allow(clippy::too_many_arguments)]
fn spec_from(
    n: usize,
    mean_a: f64,
    bbox: (f64, f64),
    target_i: Option<f64>,
    orientation: &Bound<'_, PyAny>,
    size_law: &str,
    sizes: [Option<f64>; 4],
    clusters: Option<usize>,
    cluster_radius: Option<f64>,
    cluster_kind: Option<&str>,
    gap: f64,
    max_attempts: u64,
) -> PyResult<PopulationSpec> {
    let [spread, cv, alpha, ratio] = sizes;
    only_for("size_spread", spread.is_some(), size_law, "uniform")?;
    only_for("size_cv", cv.is_some(), size_law, "lognormal")?;
    only_for("power_alpha", alpha.is_some(), size_law, "powerlaw")?;
    only_for("power_ratio", ratio.is_some(), size_law, "powerlaw")?;
    let size_law = match size_law {
        "fixed" => SizeLaw::Fixed,
        "uniform" => SizeLaw::Uniform {
            spread: spread.unwrap_or(0.5),
        },
        "lognormal" => SizeLaw::LogNormal {
            cv: cv.unwrap_or(0.5),
        },
        "powerlaw" => SizeLaw::PowerLaw {
            alpha: alpha.unwrap_or(2.0),
            ratio: ratio.unwrap_or(10.0),
        },
        other => {
            return Err(invalid(
                "size_law",
                format!("expected \"fixed\", \"uniform\", \"lognormal\" or \"powerlaw\", got \"{other}\""),
            ));
        }
    };
    let orientation = match orientation.extract::<String>() {
        Ok(s) if s == "uniform" => Orientation::Uniform,
        Ok(s) => {
            return Err(invalid(
                "orientation",
                format!("expected \"uniform\" or a finite angle in radians, got \"{s}\""),
            ));
        }
        Err(_) => match orientation.extract::<f64>() {
            Ok(p) if p.is_finite() => Orientation::Fixed(p),
            _ => {
                return Err(invalid(
                    "orientation",
                    "expected \"uniform\" or a finite angle in radians",
                ));
            }
        },
    };
    let centres = match (clusters, cluster_radius) {
        (None, None) => {
            if cluster_kind.is_some() {
                return Err(invalid("cluster_kind", "needs clusters K and cluster_radius R"));
            }
            Centres::Uniform
        }
        (Some(parents), Some(radius)) => match cluster_kind.unwrap_or("thomas") {
            "thomas" => Centres::Thomas { parents, radius },
            "matern" => Centres::Matern { parents, radius },
            other => {
                return Err(invalid(
                    "cluster_kind",
                    format!("expected \"thomas\" or \"matern\", got \"{other}\""),
                ));
            }
        },
        _ => {
            return Err(error(
                "invalid clustering: clusters K and cluster_radius R must be given together",
            ));
        }
    };
    let spec = PopulationSpec {
        n,
        mean_a,
        width: bbox.0,
        height: bbox.1,
        orientation,
        size_law,
        centres,
        gap,
        max_attempts,
        target_interaction: target_i,
    };
    spec.validate().py()?;
    Ok(spec)
}

// The literal defaults of `generate` (shown in its Python signature) are the library's.
const _: () = assert!(DEFAULT_SEED == 20110101 && DEFAULT_MAX_ATTEMPTS == 10000);

/// A seeded random crack population (ChaCha8; the same arguments give the same cracks as
/// `crackdamp generate`, bit for bit), as a `CrackSet`.
#[pyfunction]
#[pyo3(signature = (
    n, mean_a, *, r#box = (1.0, 1.0), seed = 20110101, target_i = None, orientation = None,
    size_law = "uniform", size_spread = None, size_cv = None, power_alpha = None, power_ratio = None,
    clusters = None, cluster_radius = None, cluster_kind = None, gap = 0.0,
    max_attempts = 10000
))]
#[allow(clippy::too_many_arguments)]
pub fn generate(
    py: Python<'_>,
    n: usize,
    mean_a: f64,
    r#box: (f64, f64),
    seed: u64,
    target_i: Option<f64>,
    orientation: Option<&Bound<'_, PyAny>>,
    size_law: &str,
    size_spread: Option<f64>,
    size_cv: Option<f64>,
    power_alpha: Option<f64>,
    power_ratio: Option<f64>,
    clusters: Option<usize>,
    cluster_radius: Option<f64>,
    cluster_kind: Option<&str>,
    gap: f64,
    max_attempts: u64,
) -> PyResult<PyCrackSet> {
    let uniform = pyo3::types::PyString::new(py, "uniform").into_any();
    let spec = spec_from(
        n,
        mean_a,
        r#box,
        target_i,
        orientation.unwrap_or(&uniform),
        size_law,
        [size_spread, size_cv, power_alpha, power_ratio],
        clusters,
        cluster_radius,
        cluster_kind,
        gap,
        max_attempts,
    )?;
    let pop = py.detach(|| crackdamp::population::generate(&spec, seed)).py()?;
    Ok(PyCrackSet { set: pop.set })
}

/// The crack set of a call: a `CrackSet`, or the path of a crack CSV (read as the CLI reads it).
pub fn cracks_from(v: &Bound<'_, PyAny>) -> PyResult<CrackSet> {
    if let Ok(c) = v.cast::<PyCrackSet>() {
        return Ok(c.get().set.clone());
    }
    if let Ok(p) = v.extract::<PathBuf>() {
        return CrackSet::read_csv(&p).py();
    }
    Err(invalid(
        "cracks",
        "expected a CrackSet or the path of a crack CSV",
    ))
}
