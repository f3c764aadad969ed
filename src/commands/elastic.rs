//! `crackdamp elastic`: response to a remote stress of open or closed frictionless cracks,
//! in the first-order model or the higher-order (Galerkin mode) model. The library's
//! [`ElasticReport`] solves (and compares the models); this module parses and prints.

use super::{
    CliError, CmdResult, MaterialArgs, ModelArgs, check_scalar, flag_error, print_json, read_cracks, stress,
};
use crackdamp::elastic::{MatrixKind, OpenCracksError};
use crackdamp::galerkin::{CrackModel, Faces};
use crackdamp::geometry::CrackSet;
use crackdamp::models::{ElasticReport, ElasticSettings};
use serde_json::Value;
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

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    let s = stress(&a.stress, "--stress")?;
    let area = a.area.map(|x| check_scalar("--area", x, true)).transpose()?;
    let settings = ElasticSettings {
        selection: a.model.selection()?,
        faces: a.faces.into(),
        matrix: a.matrix.into(),
        area,
    };
    let bar = match settings.selection.model {
        CrackModel::FirstOrder if settings.faces == Faces::Open => {
            super::progress::assembly_bar(set.len(), "assembling K")
        }
        _ => None,
    };
    let report = bar.as_ref().map(super::progress::callback);
    let r = ElasticReport::solve(&set, &mat, &s, &settings, report.as_deref()).map_err(|e| match e {
        OpenCracksError::Input(e) => flag_error(e),
        e => CliError::input(e.to_string()),
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !r.modes_capped.is_empty() {
        eprintln!(
            "note: cracks {:?} reached {} modes, the cap of --modes auto: their truncation error may exceed --mode-tol",
            r.modes_capped,
            crackdamp::galerkin::MAX_MODES
        );
    }
    let out = serde_json::to_value(&r).expect("serialisable");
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
