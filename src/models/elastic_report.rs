//! The elastic solve of a crack set on either crack model with open or closed frictionless
//! faces, as one report (the CLI's `elastic --json` object and the Python package's
//! `elastic` result), optionally with the other model's solve and the comparison.
//!
//! - First-order model, open faces: [`OpenCracks`] (`K x = −F^w`, Eqs. 24–34; also the
//!   effective average tractions); closed faces: [`FirstOrderElastic`]. SIFs are the
//!   average-traction estimate of the mode-1 amplitudes ([`super::super::sif`]).
//! - Higher-order model: [`ModeElastic`] on the layout of [`choose_modes`]; SIFs from all
//!   mode amplitudes.
//!
//! Cost: one dense factorisation of the model's stiffness (`2N` or `2T`, `N` or `T` for
//! closed faces), `O(n³/3)`, then `O(n²)` per stress (three more for the compliance).

use super::{ElasticComparison, ModelSelection};
use crate::elastic::{MatrixKind, OpenCracks, OpenCracksError};
use crate::error::InputError;
use crate::galerkin::{
    CrackModel, Faces, FirstOrderElastic, GalerkinOptions, ModeElastic, Sif, capped_cracks, choose_modes, sif,
};
use crate::geometry::CrackSet;
use crate::influence::Progress;
use crate::loading::Stress;
use crate::material::Material;
use serde::Serialize;

/// What an elastic solve computes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElasticSettings {
    /// The model reported and whether the other one is compared.
    pub selection: ModelSelection,
    /// Open (traction-free) or closed (frictionless contact) faces.
    pub faces: Faces,
    /// Which first-order stiffness (raw K or its symmetric part Ks).
    pub matrix: MatrixKind,
    /// Region area: also compute the cracks' compliance contribution.
    pub area: Option<f64>,
}

/// The `compliance_order` of an [`ElasticReport`] with a compliance.
pub const COMPLIANCE_ORDER: &str = "rows eps_xx, eps_yy, 2 eps_xy; columns S_xx, S_yy, S_xy";

/// The response of the cracks to one remote stress in one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticReport {
    /// `first-order` or `galerkin`.
    pub model: &'static str,
    /// The face condition.
    pub faces: Faces,
    /// Mean slip per crack.
    pub v: Vec<f64>,
    /// Mean opening per crack.
    pub w: Vec<f64>,
    /// Stress intensity factors per crack.
    pub sif: Vec<Sif>,
    /// How the SIFs were obtained.
    pub sif_kind: &'static str,
    /// Modes per crack (higher-order model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<Vec<usize>>,
    /// Effective average shear traction per crack (first-order model, open faces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shear_traction: Option<Vec<f64>>,
    /// Effective average normal traction per crack (first-order model, open faces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_traction: Option<Vec<f64>>,
    /// The cracks' compliance contribution (Voigt `εxx, εyy, 2εxy` rows against `Sxx, Syy,
    /// Sxy` columns), with an area.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compliance: Option<[[f64; 3]; 3]>,
    /// [`COMPLIANCE_ORDER`] with a compliance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compliance_order: Option<&'static str>,
    /// The comparison with the other model, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<ElasticComparison>,
    /// Cracks where `modes = auto` stopped at its cap (of whichever solve used the
    /// higher-order model; not serialised).
    #[serde(skip)]
    pub modes_capped: Vec<usize>,
}

/// A non-finite jump: an input error naming the stress.
fn check_finite(v: &[f64], w: &[f64]) -> Result<(), InputError> {
    if let Some(j) = v.iter().chain(w).position(|x| !x.is_finite()) {
        return Err(InputError::invalid(
            "stress",
            format!(
                "the mean jump of crack {} is outside the range of f64 for this stress, material and length \
                 unit; express the input in other units",
                j % v.len()
            ),
        ));
    }
    Ok(())
}

/// One model's report (no comparison). `progress` sees the assembled columns of the
/// first-order open-face stiffness.
fn solve_one(
    set: &CrackSet,
    mat: &Material,
    s: &Stress,
    model: CrackModel,
    settings: &ElasticSettings,
    progress: Option<&Progress>,
) -> Result<ElasticReport, OpenCracksError> {
    let base = |v: Vec<f64>, w: Vec<f64>, sif: Vec<Sif>, compliance: Option<[[f64; 3]; 3]>| ElasticReport {
        model: model.name(),
        faces: settings.faces,
        v,
        w,
        sif,
        sif_kind: match model {
            CrackModel::FirstOrder => "first-order average-traction estimate (mode-1 amplitudes only)",
            CrackModel::Galerkin(_) => "from all mode amplitudes",
        },
        modes: None,
        shear_traction: None,
        normal_traction: None,
        compliance_order: compliance.map(|_| COMPLIANCE_ORDER),
        compliance,
        compare: None,
        modes_capped: Vec::new(),
    };
    match model {
        CrackModel::FirstOrder if settings.faces == Faces::Open => {
            let solver = OpenCracks::try_new(set, mat, settings.matrix, progress)?;
            let r = solver.try_solve(s)?;
            let k = mat.k();
            let sifs = (set.cracks().iter().enumerate())
                .map(|(j, c)| sif(c, k, &r.v[j..=j], &r.w[j..=j]))
                .collect();
            let mut out = base(r.v, r.w, sifs, settings.area.map(|a| solver.compliance(a)));
            out.shear_traction = Some(r.shear_traction);
            out.normal_traction = Some(r.normal_traction);
            Ok(out)
        }
        CrackModel::FirstOrder => {
            let fo = FirstOrderElastic::new(set, mat, settings.matrix, settings.faces)?;
            let (v, w) = fo.jumps(s);
            check_finite(&v, &w)?;
            let sifs = fo.sif_estimate(&v, &w);
            Ok(base(v, w, sifs, settings.area.map(|a| fo.compliance(a))))
        }
        CrackModel::Galerkin(GalerkinOptions { modes, projection }) => {
            let layout = choose_modes(set, mat, modes)?;
            let capped = capped_cracks(&layout, modes);
            let e = ModeElastic::new(set, mat, layout, projection, settings.faces)?;
            let r = e.solve(s)?;
            let mut out = base(r.v, r.w, r.sif, settings.area.map(|a| e.compliance(a)));
            out.modes = Some(r.modes);
            out.modes_capped = capped;
            Ok(out)
        }
    }
}

impl ElasticReport {
    /// The response of `set` (material `mat`) to remote stress `s` in the model of
    /// `settings.selection`, and with `compare_models` the other model's solve compared
    /// ([`ElasticComparison`], under `compare`). Errors: the memory of the dense matrix, a
    /// singular stiffness, a response outside the range of `f64` (`stress`), invalid mode
    /// settings (`modes`, `mode_tol`), cracks too close for the higher-order model.
    pub fn solve(
        set: &CrackSet,
        mat: &Material,
        s: &Stress,
        settings: &ElasticSettings,
        progress: Option<&Progress>,
    ) -> Result<ElasticReport, OpenCracksError> {
        let sel = settings.selection;
        let mut main = solve_one(set, mat, s, sel.model, settings, progress)?;
        if let Some(other) = sel.compared() {
            let other = solve_one(set, mat, s, other, settings, progress)?;
            let (fo, conv) = match sel.model {
                CrackModel::FirstOrder => (&main, &other),
                CrackModel::Galerkin(_) => (&other, &main),
            };
            let cmp = ElasticComparison::new(set, mat, s, fo, conv);
            if main.modes_capped.is_empty() {
                main.modes_capped = other.modes_capped.clone();
            }
            main.compare = Some(cmp);
        }
        Ok(main)
    }
}
