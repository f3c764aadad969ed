//! `crackdamp stiffness`: the raw and symmetric stiffness of a crack set.

use super::{CmdResult, MaterialArgs, ModelArgs, flag_error, print_json, read_cracks};
use crackdamp::dense::Mat;
use crackdamp::galerkin::{
    CrackModel, GalerkinOptions, choose_layout, mode_stiffness_for, nodes::node_stiffness,
};
use crackdamp::geometry::CrackSet;
use crackdamp::influence::{skew_ratio, stiffness_raw_checked, symmetric_part};
use crackdamp::material::Material;
use crackdamp::system::Coupling;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON {"n","kappa","k","raw","symmetric","skew_ratio"} (rows [Q;P], columns [v;w]);
    /// with --model galerkin {"n","modes","nodes","kappa","k","projection","mode_stiffness",
    /// "node_stiffness","skew_ratio"} (mode amplitudes, and node jumps, in crack order).
    #[arg(long)]
    pub json: bool,
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// The higher-order model's mode stiffness and node stiffness (coupled cracks).
fn run_galerkin(a: &Args, set: &CrackSet, mat: &Material, opts: &GalerkinOptions) -> CmdResult {
    let layout = choose_layout(set, mat, opts.modes, Coupling::Full).map_err(flag_error)?;
    let k_mode =
        mode_stiffness_for(set, mat, &layout, opts.projection, Coupling::Full).map_err(flag_error)?;
    let k_node = node_stiffness(&layout, &k_mode);
    let t2 = k_mode.nrows();
    let rows = |m: &faer::Mat<f64>| {
        (0..t2)
            .map(|r| (0..t2).map(|c| m[(r, c)]).collect())
            .collect::<Vec<Vec<f64>>>()
    };
    let (mut skew, mut sum) = (0.0f64, 0.0f64);
    for r in 0..t2 {
        for c in 0..t2 {
            skew += (k_mode[(r, c)] - k_mode[(c, r)]).powi(2);
            sum += (k_mode[(r, c)] + k_mode[(c, r)]).powi(2);
        }
    }
    let skew = if sum > 0.0 { (skew / sum).sqrt() } else { 0.0 };
    if a.json {
        print_json(&serde_json::json!({
            "n": set.len(), "modes": layout.all_modes(), "nodes": layout.total(), "kappa": mat.kappa(),
            "k": mat.k(), "projection": opts.projection, "mode_stiffness": rows(&k_mode),
            "node_stiffness": rows(&k_node), "skew_ratio": skew,
        }));
    } else {
        println!(
            "n = {}, modes = {} in all ({} nodes), kappa = {}, k = {}",
            set.len(),
            layout.total(),
            layout.total(),
            mat.kappa(),
            mat.k()
        );
        println!("mode stiffness skew ratio ||K-K^T||_F/||K+K^T||_F = {skew:.3e}");
        println!("(use --json for the {t2}x{t2} mode and node stiffness)");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    a.model.no_compare("stiffness")?;
    if let CrackModel::Galerkin(opts) = a.model.model()? {
        return run_galerkin(a, &set, &mat, &opts);
    }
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
