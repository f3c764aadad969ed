//! `crackdamp uncoupled`: dissipation per cycle with crack interaction ignored
//! (Appendix A, Eq. 44), and the load factors below which it vanishes.

use super::{CmdResult, MaterialArgs, ModelArgs, print_json, read_cracks, stress};
use crackdamp::galerkin::{CrackModel, choose_layout};
use crackdamp::loading::LoadCase;
use crackdamp::system::Coupling;
use crackdamp::uncoupled::dissipation;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    /// Friction coefficient f (finite, ≥ 0).
    #[arg(long, allow_hyphen_values = true)]
    pub friction: f64,
    /// Mean stress S0 = SXX,SXY,SYY (tension positive; scaled by --p0).
    #[arg(long, allow_hyphen_values = true)]
    pub s0: String,
    /// Cyclic stress amplitude S1 = SXX,SXY,SYY (scaled by --p0 and --lambda).
    #[arg(long, allow_hyphen_values = true)]
    pub s1: String,
    /// Load factor λ in S = p0 (S0 + λ g S1), g cycling between ±1 (finite, ≥ 0).
    #[arg(long, allow_hyphen_values = true)]
    pub lambda: f64,
    /// Stress scale p0 (finite, > 0).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub p0: f64,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON {"W","W_star","per_crack","branches","lambda_uncoupled","lambda_zero_dissipation"[,"notes"]};
    /// a null threshold is infinite and "notes" says why.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    let mat = a.material.material()?;
    let case = LoadCase {
        friction: a.friction,
        s0: stress(&a.s0, "--s0")?,
        s1: stress(&a.s1, "--s1")?,
        p0: a.p0,
    };
    a.model.no_compare("uncoupled")?;
    // Each crack alone under a uniform remote stress slips as a whole with any number of
    // modes (friction at points: every node reaches the cone at once, the higher modes stay
    // zero), so the higher-order model's uncoupled W_j is Eq. (44) for every M
    // (tests/galerkin_friction.rs).
    let galerkin = match a.model.model()? {
        CrackModel::Galerkin(opts) => Some(
            choose_layout(&set, &mat, opts.modes, Coupling::None)
                .map_err(super::flag_error)?
                .all_modes()
                .to_vec(),
        ),
        CrackModel::FirstOrder => None,
    };
    let r = dissipation(&set, &mat, &case, a.lambda).map_err(super::flag_error)?;
    if a.json {
        let mut out = serde_json::json!({
            "W": r.w_total,
            "W_star": r.w_star,
            "per_crack": r.per_crack,
            "branches": r.branches,
            "lambda_uncoupled": r.lambda_uncoupled,
            "lambda_zero_dissipation": r.lambda_zero_dissipation,
        });
        if !r.notes.is_empty() {
            out["notes"] = serde_json::json!(r.notes);
        }
        if let Some(modes) = &galerkin {
            out["model"] = serde_json::json!("galerkin");
            out["modes"] = serde_json::json!(modes);
        }
        print_json(&out);
    } else {
        let show = |x: Option<f64>| x.map_or_else(|| "infinite".to_string(), |v| format!("{v:.9e}"));
        println!("W = {:.9e}  (W* = {:.9e})", r.w_total, r.w_star);
        if galerkin.is_some() {
            println!(
                "model = galerkin: each crack alone slips as a whole, W_j is Eq. (44) for any number of modes"
            );
        }
        println!("lambda_uncoupled        = {}", show(r.lambda_uncoupled));
        println!("lambda_zero_dissipation = {}", show(r.lambda_zero_dissipation));
        for n in &r.notes {
            println!("note: {n}");
        }
        if set.len() <= 20 {
            println!("{:>5} {:>16} {:>18}", "crack", "W_j", "branch");
            for (j, (w, b)) in r.per_crack.iter().zip(&r.branches).enumerate() {
                println!("{:>5} {:>16.9e} {:>18}", j, w, b.name());
            }
        } else {
            println!("(use --json for the {} per-crack values)", set.len());
        }
    }
    Ok(ExitCode::SUCCESS)
}
