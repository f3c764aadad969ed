//! One module per subcommand; shared argument groups and helpers here.

use crackdamp::error::InputError;
use crackdamp::geometry::CrackSet;
use crackdamp::loading::Stress;
use crackdamp::material::{Material, Plane};
use std::path::{Path, PathBuf};

pub mod bench;
pub mod cycle;
pub mod elastic;
pub mod generate;
pub mod info;
pub mod merge;
pub mod progress;
pub mod reproduce;
pub mod shakedown;
pub mod stiffness;
pub mod study;
pub mod uncoupled;

/// Exit status for input errors.
pub const EXIT_INPUT: u8 = 2;
/// Exit status for a solver result that is not guaranteed (non-convergence, ill-posed).
pub const EXIT_SOLVER: u8 = 3;

/// An error to report on stderr with an exit status.
#[derive(Debug)]
pub struct CliError {
    pub code: u8,
    pub message: String,
}

impl From<InputError> for CliError {
    fn from(e: InputError) -> Self {
        CliError {
            code: EXIT_INPUT,
            message: e.to_string(),
        }
    }
}

/// An [`InputError`] whose `Invalid { name }` is a library field (`max_cycles`, `p0`),
/// reported with the command-line flag spelling (`--max-cycles`, `--p0`).
pub fn flag_error(e: InputError) -> CliError {
    match e {
        InputError::Invalid { name, message }
            if !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') =>
        {
            CliError::input(format!("invalid --{}: {message}", name.replace('_', "-")))
        }
        e => CliError::from(e),
    }
}

impl CliError {
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            code: EXIT_INPUT,
            message: message.into(),
        }
    }
}

pub type CmdResult = Result<std::process::ExitCode, CliError>;

/// The system of `cycle` and `shakedown`: a crack CSV with `--friction`, `--s0`, `--s1`,
/// `--p0`, or a bare `--system` JSON.
#[derive(clap::Args, Debug, Clone)]
pub struct SystemArgs {
    /// Crack CSV file (header x,y,a,phi); omit when using --system.
    #[arg(required_unless_present = "system", conflicts_with = "system")]
    pub cracks: Option<PathBuf>,
    /// A bare discrete system as JSON {"stiffness","friction","mean_load","amplitude"}.
    #[arg(long)]
    pub system: Option<PathBuf>,
    /// Friction coefficient f ≥ 0 (crack sets).
    #[arg(long, allow_hyphen_values = true)]
    pub friction: Option<f64>,
    /// Mean stress S0 = SXX,SXY,SYY (times p0).
    #[arg(long, allow_hyphen_values = true)]
    pub s0: Option<String>,
    /// Oscillating stress S1 = SXX,SXY,SYY (times p0 λ g(t)).
    #[arg(long, allow_hyphen_values = true)]
    pub s1: Option<String>,
    /// Stress scale p0 > 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub p0: f64,
}

/// `--mu`, `--nu`, `--plane`.
#[derive(clap::Args, Debug, Clone)]
pub struct MaterialArgs {
    /// Shear modulus μ (> 0).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu: f64,
    /// Poisson's ratio ν (-1 < ν < 0.5).
    #[arg(long, default_value_t = 0.25, allow_hyphen_values = true)]
    pub nu: f64,
    /// Plane strain (κ = 3 − 4ν) or plane stress (κ = (3 − ν)/(1 + ν)).
    #[arg(long, value_enum, default_value_t = PlaneArg::Strain)]
    pub plane: PlaneArg,
}

/// CLI spelling of [`Plane`].
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum PlaneArg {
    Strain,
    Stress,
}

impl MaterialArgs {
    pub fn material(&self) -> Result<Material, CliError> {
        let plane = match self.plane {
            PlaneArg::Strain => Plane::Strain,
            PlaneArg::Stress => Plane::Stress,
        };
        Material::new(self.mu, self.nu, plane).map_err(flag_error)
    }
}

/// Read and validate a crack CSV.
pub fn read_cracks(path: &Path) -> Result<CrackSet, CliError> {
    Ok(CrackSet::read_csv(path)?)
}

/// Parse a `SXX,SXY,SYY` option.
pub fn stress(s: &str, option: &str) -> Result<Stress, CliError> {
    Ok(Stress::parse(s, option)?)
}

/// Print one JSON object on stdout. A closed pipe (e.g. `| head`) ends the program
/// quietly instead of panicking.
pub fn print_json(v: &serde_json::Value) {
    use std::io::Write;
    let text = serde_json::to_string(v).expect("JSON values always serialise");
    let mut out = std::io::stdout().lock();
    if writeln!(out, "{text}").and_then(|_| out.flush()).is_err() {
        std::process::exit(0);
    }
}

/// A finite, optionally positive, scalar option.
pub fn check_scalar(name: &str, x: f64, positive: bool) -> Result<f64, CliError> {
    if !x.is_finite() || (positive && x <= 0.0) {
        let need = if positive { "finite and > 0" } else { "finite" };
        return Err(CliError::input(format!(
            "invalid {name}: must be {need}, got {x}"
        )));
    }
    Ok(x)
}

/// `--friction`, `--s0`, `--s1` of a crack-set command, all required and validated.
pub fn friction_and_loads(
    friction: Option<f64>,
    s0: Option<&str>,
    s1: Option<&str>,
) -> Result<(f64, Stress, Stress), CliError> {
    let f = friction.ok_or_else(|| CliError::input("--friction is required with a crack set"))?;
    let f = check_scalar("--friction", f, false)?;
    let s0 = stress(s0.ok_or_else(|| CliError::input("--s0 is required"))?, "--s0")?;
    let s1 = stress(s1.ok_or_else(|| CliError::input("--s1 is required"))?, "--s1")?;
    Ok((f, s0, s1))
}
