//! `crackdamp elastic`: open-crack response to a remote stress.

use super::{CliError, CmdResult, MaterialArgs, check_scalar, flag_error, print_json, read_cracks, stress};
use crackdamp::elastic::{MatrixKind, OpenCracks, OpenCracksError};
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

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    /// Remote stress SXX,SXY,SYY (tension positive).
    #[arg(long, allow_hyphen_values = true)]
    pub stress: String,
    /// Which stiffness to solve with.
    #[arg(long, value_enum, default_value_t = MatrixArg::Symmetric)]
    pub matrix: MatrixArg,
    /// Region area A: also print the cracks' compliance contribution (Voigt εxx, εyy, 2εxy vs Sxx, Syy, Sxy).
    #[arg(long, allow_hyphen_values = true)]
    pub area: Option<f64>,
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Print JSON {"v","w","shear_traction","normal_traction"[, "compliance"]}.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    let s = stress(&a.stress, "--stress")?;
    let area = a.area.map(|x| check_scalar("--area", x, true)).transpose()?;
    let bar = super::progress::assembly_bar(set.len(), "assembling K");
    let report = bar.as_ref().map(super::progress::callback);
    let solver =
        OpenCracks::try_new(&set, &mat, a.matrix.into(), report.as_deref()).map_err(|e| match e {
            OpenCracksError::Input(e) => flag_error(e),
            e => CliError::input(e.to_string()),
        })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let r = solver.try_solve(&s).map_err(flag_error)?;
    let mut out = serde_json::to_value(&r).expect("serialisable");
    if let Some(area) = area {
        out["compliance"] = serde_json::json!(solver.compliance(area));
        out["compliance_order"] =
            serde_json::json!("rows eps_xx, eps_yy, 2 eps_xy; columns S_xx, S_yy, S_xy");
    }
    if a.json {
        print_json(&out);
    } else {
        println!(
            "{:>5} {:>14} {:>14} {:>14} {:>14}",
            "crack", "v", "w", "shear_tr", "normal_tr"
        );
        for i in 0..set.len() {
            println!(
                "{:>5} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}",
                i, r.v[i], r.w[i], r.shear_traction[i], r.normal_traction[i]
            );
        }
        if let Some(c) = out.get("compliance") {
            println!("compliance (rows eps_xx, eps_yy, 2eps_xy; cols Sxx, Syy, Sxy): {c}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
