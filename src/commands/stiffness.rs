//! `crackdamp stiffness`: the raw and symmetric stiffness of a crack set.

use super::{CmdResult, MaterialArgs, flag_error, print_json, read_cracks};
use crackdamp::dense::Mat;
use crackdamp::influence::{skew_ratio, stiffness_raw_checked, symmetric_part};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Print JSON {"n","kappa","k","raw","symmetric","skew_ratio"} (rows [Q;P], columns [v;w]).
    #[arg(long)]
    pub json: bool,
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    // K and Ks: two dense 2N×2N matrices.
    let n = set.len();
    crackdamp::numerics::check_dense(
        &format!("the raw and symmetric 2N×2N stiffness (N = {n})"),
        crackdamp::numerics::dense_matrix_bytes(2 * n, 2 * n, 2),
    )
    .map_err(flag_error)?;
    let bar = super::progress::assembly_bar(n, "assembling K");
    let report = bar.as_ref().map(super::progress::callback);
    let raw = stiffness_raw_checked(&set, &mat, report.as_deref()).map_err(flag_error)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let sym = symmetric_part(&raw);
    let skew = skew_ratio(&raw);
    if a.json {
        print_json(&serde_json::json!({
            "n": set.len(), "kappa": mat.kappa(), "k": mat.k(),
            "raw": rows(&raw), "symmetric": rows(&sym), "skew_ratio": skew,
        }));
    } else {
        println!("n = {}, kappa = {}, k = {}", set.len(), mat.kappa(), mat.k());
        println!("skew ratio ||K-K^T||_F/||K+K^T||_F = {skew:.3e}");
        if set.len() <= 6 {
            println!("raw K (rows [Q;P], columns [v;w]):");
            for r in rows(&raw) {
                let cells: Vec<String> = r.iter().map(|x| format!("{x:>12.6}")).collect();
                println!("  [{}]", cells.join(" "));
            }
        } else {
            println!(
                "(use --json for the {}x{} matrices)",
                2 * set.len(),
                2 * set.len()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
