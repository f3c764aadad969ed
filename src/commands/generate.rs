//! `crackdamp generate`: a seeded random crack population written as a crack CSV with
//! provenance comments (Sections 4, 5; optional rescale to a target I of Eq. 42, Section 5.1).

use super::{CliError, CmdResult, print_json};
use crackdamp::population::{
    Centres, DEFAULT_MAX_ATTEMPTS, DEFAULT_SEED, Orientation, PopulationSpec, SizeLaw, generate,
};
use crackdamp::study::config::{CentresKind, OrientationKind, PopulationConfig, SizeKind};
use std::path::PathBuf;
use std::process::ExitCode;

/// Semi-length law (every law has mean `--mean-a`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeLawArg {
    /// a = ā for every crack.
    Fixed,
    /// a uniform on [ā(1−w), ā(1+w)], w = --size-spread (default 0.5, 0 ≤ w < 1).
    Uniform,
    /// Log-normal with mean ā and coefficient of variation --size-cv (default 0.5, 0 < cv ≤ 100).
    Lognormal,
    /// p(a) ∝ a^(−α) on [a_lo, R a_lo], α = --power-alpha (default 2, −10..10),
    /// R = --power-ratio (default 10, 1 < R ≤ 1e12), a_lo set so the mean is ā.
    Powerlaw,
}

/// Cluster process of the centres.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClusterKind {
    /// Gaussian offsets about the parent, standard deviation --cluster-radius.
    Thomas,
    /// Offsets uniform in the disc of radius --cluster-radius about the parent.
    Matern,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of cracks N (≥ 1).
    #[arg(long)]
    pub n: usize,
    /// Mean semi-length ā (Eq. 43; > 0): the mean of every size law.
    #[arg(long, allow_hyphen_values = true)]
    pub mean_a: f64,
    /// Box W,H for the centres, [0,W]×[0,H] (W, H > 0).
    #[arg(long = "box", default_value = "1,1", allow_hyphen_values = true)]
    pub box_size: String,
    /// Seed of the ChaCha8 generator (same seed and options ⇒ same file bit for bit).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Rescale centres and box so the interaction coefficient I (Eq. 42) equals this (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub target_i: Option<f64>,
    /// `uniform` (phi uniform on [0, π)) or a fixed angle in radians.
    #[arg(long, default_value = "uniform", allow_hyphen_values = true)]
    pub orientation: String,
    /// Semi-length law.
    #[arg(long, value_enum, default_value_t = SizeLawArg::Uniform)]
    pub size_law: SizeLawArg,
    /// Relative half-width w of the uniform law (0 ≤ w < 1; default 0.5).
    #[arg(long, allow_hyphen_values = true)]
    pub size_spread: Option<f64>,
    /// Coefficient of variation of the log-normal law (0 < cv ≤ 100; default 0.5).
    #[arg(long, allow_hyphen_values = true)]
    pub size_cv: Option<f64>,
    /// Exponent α of the power law p(a) ∝ a^(−α) (−10 ≤ α ≤ 10; default 2).
    #[arg(long, allow_hyphen_values = true)]
    pub power_alpha: Option<f64>,
    /// Bounds ratio a_hi/a_lo of the power law (1 < R ≤ 1e12; default 10).
    #[arg(long, allow_hyphen_values = true)]
    pub power_ratio: Option<f64>,
    /// Number of cluster parents K (≥ 1): clustered centres (needs --cluster-radius).
    #[arg(long)]
    pub clusters: Option<usize>,
    /// Cluster radius (> 0): Thomas standard deviation or Matérn disc radius.
    #[arg(long, allow_hyphen_values = true)]
    pub cluster_radius: Option<f64>,
    /// Cluster process (default thomas). Offspring outside the box are redrawn.
    #[arg(long, value_enum)]
    pub cluster_kind: Option<ClusterKind>,
    /// Minimum distance between crack segments (≥ 0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub gap: f64,
    /// Placement attempts per crack before reporting that the density is too high (≥ 1).
    #[arg(long, default_value_t = DEFAULT_MAX_ATTEMPTS)]
    pub max_attempts: u64,
    /// Output crack CSV file.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Print JSON {"n","mean_a","I","box","seed","file","rescale_factor"} on stdout.
    #[arg(long)]
    pub json: bool,
}

fn parse_box(s: &str) -> Result<(f64, f64), CliError> {
    let bad = || {
        CliError::input(format!(
            "invalid --box: expected W,H with finite W > 0 and H > 0 (e.g. 1,1), got `{s}`"
        ))
    };
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(bad());
    }
    let w: f64 = parts[0].parse().map_err(|_| bad())?;
    let h: f64 = parts[1].parse().map_err(|_| bad())?;
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
        return Err(bad());
    }
    Ok((w, h))
}

/// `uniform` or a finite fixed angle (radians), as the config's orientation fields.
fn parse_orientation(s: &str) -> Result<(OrientationKind, Option<f64>), CliError> {
    if s.trim().eq_ignore_ascii_case("uniform") {
        return Ok((OrientationKind::Uniform, None));
    }
    match s.trim().parse::<f64>() {
        Ok(p) if p.is_finite() => Ok((OrientationKind::Fixed, Some(p))),
        _ => Err(CliError::input(format!(
            "invalid --orientation: expected `uniform` or a finite angle in radians, got `{s}`"
        ))),
    }
}

/// A [`PopulationSpec`] field named in a library error, as this command's flag.
fn field_to_flag(e: crackdamp::error::InputError) -> CliError {
    use crackdamp::error::InputError;
    let flag = |name: &str| match name {
        "width" | "height" => Some("--box"),
        "spread" | "size_spread" => Some("--size-spread"),
        "cv" | "size_cv" => Some("--size-cv"),
        "alpha" | "size_alpha" => Some("--power-alpha"),
        "ratio" | "size_ratio" => Some("--power-ratio"),
        "parents" | "cluster_parents" => Some("--clusters"),
        "radius" | "cluster_radius" => Some("--cluster-radius"),
        "angle" => Some("--orientation"),
        "target_interaction" => Some("--target-i"),
        _ => None,
    };
    match e {
        InputError::Invalid { name, message } => {
            // The library names the size law as its field value; say it as the flag.
            let message = [
                ("fixed", "fixed"),
                ("uniform", "uniform"),
                ("lognormal", "lognormal"),
                ("power_law", "powerlaw"),
            ]
            .iter()
            .fold(message, |m, (field, flag)| {
                m.replace(&format!("size_law = \"{field}\""), &format!("--size-law {flag}"))
            });
            let msg = match flag(&name) {
                Some(f) => format!("invalid {f} ({name}): {message}"),
                None => format!("invalid --{}: {message}", name.replace('_', "-")),
            };
            CliError::input(msg)
        }
        e => CliError::from(e),
    }
}

/// The library spec from the options: this command maps its flags to the population
/// options of the library ([`PopulationConfig`]), which fills the defaults and checks the
/// options against each other ([`PopulationConfig::generator_spec`]) and their ranges
/// ([`PopulationSpec::validate`]). Only the grouping of the cluster flags is this
/// command's own rule.
pub fn spec(a: &Args) -> Result<PopulationSpec, CliError> {
    let (width, height) = parse_box(&a.box_size)?;
    let (orientation, angle) = parse_orientation(&a.orientation)?;
    let centres = match (a.clusters, a.cluster_radius) {
        (None, None) => {
            if a.cluster_kind.is_some() {
                return Err(CliError::input(
                    "invalid --cluster-kind: needs --clusters K and --cluster-radius R",
                ));
            }
            None
        }
        (Some(_), Some(_)) => Some(match a.cluster_kind.unwrap_or(ClusterKind::Thomas) {
            ClusterKind::Thomas => CentresKind::Thomas,
            ClusterKind::Matern => CentresKind::Matern,
        }),
        _ => {
            return Err(CliError::input(
                "invalid clustering: --clusters K and --cluster-radius R must be given together",
            ));
        }
    };
    let options = PopulationConfig {
        n: Some(a.n),
        mean_a: Some(a.mean_a),
        width: Some(width),
        height: Some(height),
        orientation: Some(orientation),
        angle,
        size_law: Some(match a.size_law {
            SizeLawArg::Fixed => SizeKind::Fixed,
            SizeLawArg::Uniform => SizeKind::Uniform,
            SizeLawArg::Lognormal => SizeKind::Lognormal,
            SizeLawArg::Powerlaw => SizeKind::PowerLaw,
        }),
        size_spread: a.size_spread,
        size_cv: a.size_cv,
        size_alpha: a.power_alpha,
        size_ratio: a.power_ratio,
        centres,
        cluster_parents: a.clusters,
        cluster_radius: a.cluster_radius,
        gap: Some(a.gap),
        max_attempts: Some(a.max_attempts),
        ..PopulationConfig::default()
    };
    let mut s = options.generator_spec().map_err(field_to_flag)?;
    s.target_interaction = a.target_i;
    s.validate().map_err(field_to_flag)?;
    Ok(s)
}

/// The resolved options (defaults included, output path and `--json` excluded, so that the
/// file depends only on what determines its content), as a re-runnable argument list.
fn canonical_options(s: &PopulationSpec, seed: u64) -> String {
    let mut o = format!(
        "--n {} --mean-a {} --box {},{} --seed {seed} --orientation {}",
        s.n,
        s.mean_a,
        s.width,
        s.height,
        match s.orientation {
            Orientation::Uniform => "uniform".to_string(),
            Orientation::Fixed(p) => p.to_string(),
        }
    );
    match s.size_law {
        SizeLaw::Fixed => o.push_str(" --size-law fixed"),
        SizeLaw::Uniform { spread } => o.push_str(&format!(" --size-law uniform --size-spread {spread}")),
        SizeLaw::LogNormal { cv } => o.push_str(&format!(" --size-law lognormal --size-cv {cv}")),
        SizeLaw::PowerLaw { alpha, ratio } => o.push_str(&format!(
            " --size-law powerlaw --power-alpha {alpha} --power-ratio {ratio}"
        )),
    }
    match s.centres {
        Centres::Uniform => {}
        Centres::Thomas { parents, radius } => o.push_str(&format!(
            " --clusters {parents} --cluster-radius {radius} --cluster-kind thomas"
        )),
        Centres::Matern { parents, radius } => o.push_str(&format!(
            " --clusters {parents} --cluster-radius {radius} --cluster-kind matern"
        )),
    }
    if let Some(t) = s.target_interaction {
        o.push_str(&format!(" --target-i {t}"));
    }
    o.push_str(&format!(" --gap {} --max-attempts {}", s.gap, s.max_attempts));
    o
}

pub fn run(a: &Args) -> CmdResult {
    let s = spec(a)?;
    let pop = generate(&s, a.seed).map_err(field_to_flag)?;
    let options = format!("options: crackdamp generate {}", canonical_options(&s, a.seed));
    // Streamed: the rows are formatted in chunks, never the whole file in memory.
    let cannot = |e: std::io::Error| CliError::input(format!("cannot write {}: {e}", a.output.display()));
    let mut out = std::io::BufWriter::new(std::fs::File::create(&a.output).map_err(cannot)?);
    pop.write_csv_to(&mut out, &[options])
        .and_then(|()| std::io::Write::flush(&mut out))
        .map_err(cannot)?;
    let mean_a = pop.set.mean_a();
    if a.json {
        print_json(&serde_json::json!({
            "n": pop.set.len(),
            "mean_a": mean_a,
            "I": pop.interaction,
            "box": [pop.width, pop.height],
            "seed": a.seed,
            "file": a.output.display().to_string(),
            "rescale_factor": pop.rescale_factor,
        }));
    } else {
        eprintln!(
            "generated {} cracks: mean a = {mean_a:.6e}, I = {:.6}, box {}×{}, seed {}, rescale factor {} → {}",
            pop.set.len(),
            pop.interaction,
            pop.width,
            pop.height,
            a.seed,
            pop.rescale_factor,
            a.output.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
