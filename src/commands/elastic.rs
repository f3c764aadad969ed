//! `crackdamp elastic`: response to a remote stress of open or closed frictionless cracks,
//! in the first-order model or the higher-order (Galerkin mode) model.

use super::{
    CliError, CmdResult, MaterialArgs, ModelArgs, check_scalar, flag_error, print_json, read_cracks, stress,
};
use crackdamp::elastic::{MatrixKind, OpenCracks, OpenCracksError};
use crackdamp::galerkin::{
    CrackModel, Faces, FirstOrderElastic, GalerkinOptions, ModeElastic, Sif, choose_modes, sif,
};
use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::Material;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

/// CLI spelling of [`MatrixKind`].
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum MatrixArg {
    /// The raw, slightly unsymmetric K of Eqs. (24)–(34).
    Raw,
    /// Its symmetric part Ks (what the frictional system uses).
    Symmetric,
}

impl From<MatrixArg> for MatrixKind {
    fn from(m: MatrixArg) -> Self {
        match m {
            MatrixArg::Raw => MatrixKind::Raw,
            MatrixArg::Symmetric => MatrixKind::Symmetric,
        }
    }
}

/// CLI spelling of [`Faces`].
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FacesArg {
    /// Traction-free faces.
    Open,
    /// Faces in frictionless contact: no opening, free slip.
    Closed,
}

impl From<FacesArg> for Faces {
    fn from(f: FacesArg) -> Self {
        match f {
            FacesArg::Open => Faces::Open,
            FacesArg::Closed => Faces::Closed,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    /// Remote stress SXX,SXY,SYY (tension positive).
    #[arg(long, allow_hyphen_values = true)]
    pub stress: String,
    /// Which first-order stiffness to solve with.
    #[arg(long, value_enum, default_value_t = MatrixArg::Symmetric)]
    pub matrix: MatrixArg,
    /// Crack faces: open (traction-free) or closed (frictionless contact, w = 0).
    #[arg(long, value_enum, default_value_t = FacesArg::Open)]
    pub faces: FacesArg,
    /// Region area A: also print the cracks' compliance contribution (Voigt εxx, εyy, 2εxy vs Sxx, Syy, Sxy).
    #[arg(long, allow_hyphen_values = true)]
    pub area: Option<f64>,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON {"model","v","w","sif"[, "modes"][, "shear_traction","normal_traction"
    /// (first-order, open)][, "compliance"][, "compare"]}.
    #[arg(long)]
    pub json: bool,
}

/// Mean jumps, SIFs and (optionally) compliance of one model.
struct Solved {
    v: Vec<f64>,
    w: Vec<f64>,
    sif: Vec<Sif>,
    modes: Option<Vec<usize>>,
    compliance: Option<[[f64; 3]; 3]>,
    extra: Value,
}

fn first_order(
    set: &CrackSet,
    mat: &Material,
    a: &Args,
    s: &Stress,
    area: Option<f64>,
) -> Result<Solved, CliError> {
    let kind: MatrixKind = a.matrix.into();
    let faces: Faces = a.faces.into();
    if faces == Faces::Open {
        // The open first-order solve of `crackdamp::elastic` (unchanged output).
        let bar = super::progress::assembly_bar(set.len(), "assembling K");
        let report = bar.as_ref().map(super::progress::callback);
        let solver = OpenCracks::try_new(set, mat, kind, report.as_deref()).map_err(|e| match e {
            OpenCracksError::Input(e) => flag_error(e),
            e => CliError::input(e.to_string()),
        })?;
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        let r = solver.try_solve(s).map_err(flag_error)?;
        let k = mat.k();
        return Ok(Solved {
            sif: (set.cracks().iter().enumerate())
                .map(|(j, c)| sif(c, k, &r.v[j..=j], &r.w[j..=j]))
                .collect(),
            extra: json!({"shear_traction": r.shear_traction, "normal_traction": r.normal_traction}),
            v: r.v,
            w: r.w,
            modes: None,
            compliance: area.map(|x| solver.compliance(x)),
        });
    }
    let fo = FirstOrderElastic::new(set, mat, kind, faces).map_err(flag_error)?;
    let (v, w) = fo.jumps(s);
    check_finite(&v, &w)?;
    Ok(Solved {
        sif: fo.sif_estimate(&v, &w),
        v,
        w,
        modes: None,
        compliance: area.map(|x| fo.compliance(x)),
        extra: json!({}),
    })
}

fn galerkin(
    set: &CrackSet,
    mat: &Material,
    opts: GalerkinOptions,
    faces: Faces,
    s: &Stress,
    area: Option<f64>,
) -> Result<Solved, CliError> {
    let layout = choose_modes(set, mat, opts.modes).map_err(flag_error)?;
    let capped = crackdamp::galerkin::capped_cracks(&layout, opts.modes);
    if !capped.is_empty() {
        eprintln!(
            "note: cracks {capped:?} reached {} modes, the cap of --modes auto: their truncation error may exceed --mode-tol",
            crackdamp::galerkin::MAX_MODES
        );
    }
    let e = ModeElastic::new(set, mat, layout, opts.projection, faces).map_err(flag_error)?;
    let r = e.solve(s).map_err(flag_error)?;
    Ok(Solved {
        compliance: area.map(|x| e.compliance(x)),
        v: r.v,
        w: r.w,
        sif: r.sif,
        modes: Some(r.modes),
        extra: json!({}),
    })
}

fn check_finite(v: &[f64], w: &[f64]) -> Result<(), CliError> {
    if let Some(j) = v.iter().chain(w).position(|x| !x.is_finite()) {
        return Err(CliError::input(format!(
            "--stress: the mean jump of crack {} is outside the range of f64 for this stress, \
             material and length unit; express the input in other units",
            j % v.len()
        )));
    }
    Ok(())
}

/// The largest principal stress magnitude of `s`.
fn stress_scale(s: &Stress) -> f64 {
    let c = 0.5 * (s.sxx + s.syy);
    let r = (0.25 * (s.sxx - s.syy).powi(2) + s.sxy * s.sxy).sqrt();
    (c + r).abs().max((c - r).abs())
}

/// `{"first_order", "converged", "diff"}` of the mean jumps (difference relative to each
/// crack's isolated response `2 a_j |S| / k`) and of the compliance (relative to the
/// converged compliance's largest entry).
fn compare(set: &CrackSet, mat: &Material, s: &Stress, fo: &Solved, conv: &Solved) -> Value {
    let scale = stress_scale(s);
    let iso: Vec<f64> = set.cracks().iter().map(|c| 2.0 * c.a * scale / mat.k()).collect();
    let diff = |x: &[f64], y: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(y)
            .zip(&iso)
            .map(|((a, b), i)| if *i > 0.0 { (a - b) / i } else { 0.0 })
            .collect()
    };
    let mut out = json!({
        "v": {"first_order": fo.v, "converged": conv.v, "diff_over_isolated": diff(&fo.v, &conv.v)},
        "w": {"first_order": fo.w, "converged": conv.w, "diff_over_isolated": diff(&fo.w, &conv.w)},
        "modes": conv.modes,
    });
    if let (Some(a), Some(b)) = (fo.compliance, conv.compliance) {
        let m = b.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut d = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                d[i][j] = if m > 0.0 { (a[i][j] - b[i][j]) / m } else { 0.0 };
            }
        }
        out["compliance"] = json!({"first_order": a, "converged": b, "rel_diff": d});
    }
    out
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    let s = stress(&a.stress, "--stress")?;
    let area = a.area.map(|x| check_scalar("--area", x, true)).transpose()?;
    let model = a.model.model()?;
    let faces: Faces = a.faces.into();
    let galerkin_opts = match model {
        CrackModel::Galerkin(o) => o,
        // --compare-models with the first-order model: the converged model from --modes.
        CrackModel::FirstOrder => {
            let mut g = a.model.clone();
            g.model = super::ModelArg::Galerkin;
            match g.model()? {
                CrackModel::Galerkin(o) => o,
                CrackModel::FirstOrder => unreachable!("model set to galerkin above"),
            }
        }
    };
    let main = match model {
        CrackModel::FirstOrder => first_order(&set, &mat, a, &s, area)?,
        CrackModel::Galerkin(o) => galerkin(&set, &mat, o, faces, &s, area)?,
    };
    let mut out = json!({"model": model.name(), "faces": faces, "v": main.v, "w": main.w, "sif": main.sif});
    out["sif_kind"] = json!(match model {
        CrackModel::FirstOrder => "first-order average-traction estimate (mode-1 amplitudes only)",
        CrackModel::Galerkin(_) => "from all mode amplitudes",
    });
    if let Some(m) = &main.modes {
        out["modes"] = json!(m);
    }
    if let Value::Object(extra) = &main.extra {
        for (k, v) in extra {
            out[k] = v.clone();
        }
    }
    if let Some(c) = main.compliance {
        out["compliance"] = json!(c);
        out["compliance_order"] = json!("rows eps_xx, eps_yy, 2 eps_xy; columns S_xx, S_yy, S_xy");
    }
    if a.model.compare_models {
        let (fo, conv) = match model {
            CrackModel::FirstOrder => (main, galerkin(&set, &mat, galerkin_opts, faces, &s, area)?),
            CrackModel::Galerkin(_) => (first_order(&set, &mat, a, &s, area)?, main),
        };
        out["compare"] = compare(&set, &mat, &s, &fo, &conv);
    }
    if a.json {
        print_json(&out);
    } else {
        print_table(&set, &out);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_table(set: &CrackSet, out: &Value) {
    let col = |k: &str, i: usize| out[k][i].as_f64().unwrap_or(f64::NAN);
    println!(
        "model {} ({} faces)",
        out["model"].as_str().unwrap_or(""),
        out["faces"].as_str().unwrap_or("")
    );
    println!(
        "{:>5} {:>14} {:>14} {:>6} {:>12} {:>12} {:>12} {:>12}",
        "crack", "v", "w", "modes", "KI_plus", "KII_plus", "KI_minus", "KII_minus"
    );
    for i in 0..set.len() {
        let q = &out["sif"][i];
        let f = |k: &str| q[k].as_f64().unwrap_or(f64::NAN);
        let m = out["modes"][i]
            .as_u64()
            .map_or("1".to_string(), |m| m.to_string());
        let tr = match (
            out["shear_traction"][i].as_f64(),
            out["normal_traction"][i].as_f64(),
        ) {
            (Some(t), Some(n)) => format!(" shear_tr {t:.6e} normal_tr {n:.6e}"),
            _ => String::new(),
        };
        println!(
            "{:>5} {:>14.6e} {:>14.6e} {:>6} {:>12.5e} {:>12.5e} {:>12.5e} {:>12.5e}{tr}",
            i,
            col("v", i),
            col("w", i),
            m,
            f("KI_plus"),
            f("KII_plus"),
            f("KI_minus"),
            f("KII_minus")
        );
    }
    println!("sif: {}", out["sif_kind"].as_str().unwrap_or(""));
    if let Some(c) = out.get("compliance") {
        println!("compliance (rows eps_xx, eps_yy, 2eps_xy; cols Sxx, Syy, Sxy): {c}");
    }
    if let Some(c) = out.get("compare") {
        println!("compare (first-order vs converged; jumps relative to the isolated response): {c}");
    }
}
