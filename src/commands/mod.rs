//! One module per subcommand; the shared argument groups, the exit statuses, the mapping
//! of library errors to messages that name options, and the one path to stdout.
//!
//! Exit statuses: 0 success; [`EXIT_OUTPUT`] = 1 when results could not be written
//! (stdout or an output file); [`EXIT_INPUT`] = 2 for bad input; [`EXIT_SOLVER`] = 3 when
//! a result is printed but the solver cannot guarantee it.

use clap::parser::ValueSource;
use clap::{ArgMatches, Command};
use crackdamp::error::InputError;
use crackdamp::geometry::CrackSet;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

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

/// Exit status when results could not be written (a full disk, a failed output file);
/// a closed pipe (`| head`) is not an error.
pub const EXIT_OUTPUT: u8 = 1;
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
    /// Library errors name struct fields (`max_cycles`); the message names the option
    /// (`--max-cycles`) through [`flag_for`].
    fn from(e: InputError) -> Self {
        let message = match e {
            InputError::Invalid { name, message } => format!("invalid {}: {message}", flag_for(&name)),
            InputError::Conflict { name, other, reason } => {
                format!(
                    "{} cannot be used with {}: {reason}",
                    flag_for(&name),
                    flag_for(&other)
                )
            }
            InputError::Overflow { name, value } => InputError::Overflow {
                name: flag_for(&name),
                value,
            }
            .to_string(),
            e => e.to_string(),
        };
        CliError {
            code: EXIT_INPUT,
            message,
        }
    }
}

/// An [`InputError`] whose `Invalid { name }` is a library field (`max_cycles`, `p0`),
/// reported with the command-line flag spelling (`--max-cycles`, `--p0`).
pub fn flag_error(e: InputError) -> CliError {
    CliError::from(e)
}

impl CliError {
    /// An input error (exit status [`EXIT_INPUT`]).
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            code: EXIT_INPUT,
            message: message.into(),
        }
    }

    /// A failed write of an output file (exit status [`EXIT_OUTPUT`]), naming the file.
    #[allow(dead_code)] // for the subcommands' output files
    pub fn output(path: &Path, e: &std::io::Error) -> Self {
        CliError {
            code: EXIT_OUTPUT,
            message: format!("cannot write {}: {e}", path.display()),
        }
    }
}

pub type CmdResult = Result<std::process::ExitCode, CliError>;

// ---------------------------------------------------------------------------------------
// Library field names → command-line options
// ---------------------------------------------------------------------------------------

/// The long options of the subcommand being run (set once by `main`).
static FLAGS: OnceLock<Vec<String>> = OnceLock::new();

/// Field names whose option is not `--` + the name with `_` → `-`.
const FIELD_FLAGS: &[(&str, &str)] = &[("f", "--friction"), ("steps_per_segment", "--steps")];

/// Record the long options (without `--`) of the subcommand being run, so that
/// [`flag_for`] names only options that exist.
pub fn set_known_flags(flags: Vec<String>) {
    // Set once per process; a second call (never made) would keep the first list.
    let _ = FLAGS.set(flags);
}

/// The option that sets library field `name`: the explicit table [`FIELD_FLAGS`] first,
/// then the rule `--` + `name` with `_` → `-` when the subcommand has that option (or
/// when the options are not known). Names that are not a snake_case identifier (already
/// an option like `--init random`, or a phrase) and fields of input files that no option
/// sets (`stiffness`, `cracks`) are returned unchanged.
pub fn flag_for(name: &str) -> String {
    if let Some((_, flag)) = FIELD_FLAGS.iter().find(|(f, _)| *f == name) {
        return (*flag).to_string();
    }
    let identifier = name.starts_with(|c: char| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !identifier {
        return name.to_string();
    }
    let long = name.replace('_', "-");
    match FLAGS.get() {
        Some(flags) if !flags.contains(&long) => name.to_string(),
        _ => format!("--{long}"),
    }
}

// ---------------------------------------------------------------------------------------
// Rules for every subcommand
// ---------------------------------------------------------------------------------------

/// The parsing rules shared by every subcommand (applied to the whole tree by `main`):
/// a numeric option takes any value starting with `-` (`--tol -1`, `--lambda -1e-3`, so
/// that the value is validated and refused with its range instead of being taken for an
/// unknown option), and every other option taking a value accepts a negative number.
pub fn command_rules(cmd: Command) -> Command {
    cmd.mut_args(arg_rules).mut_subcommands(command_rules)
}

fn arg_rules(a: clap::Arg) -> clap::Arg {
    use std::any::TypeId;
    if !a.get_action().takes_values() {
        return a;
    }
    let t = a.get_value_parser().type_id();
    let numeric = [
        TypeId::of::<f64>(),
        TypeId::of::<f32>(),
        TypeId::of::<i64>(),
        TypeId::of::<i32>(),
        TypeId::of::<u64>(),
        TypeId::of::<u32>(),
        TypeId::of::<usize>(),
        TypeId::of::<u16>(),
        TypeId::of::<u8>(),
    ]
    .into_iter()
    .any(|id| t == id);
    if numeric {
        a.allow_hyphen_values(true)
    } else {
        a.allow_negative_numbers(true)
    }
}

/// Options that a bare `--system` does not use, with the reason (the JSON holds them).
const NOT_WITH_SYSTEM: &[(&str, &str)] = &[
    ("mu", "a bare system's stiffness already holds the material"),
    ("nu", "a bare system's stiffness already holds the material"),
    ("plane", "a bare system's stiffness already holds the material"),
    ("coupling", "a bare system's stiffness is used as given"),
    ("p0", "the system JSON holds the loads in its own units"),
    ("friction", "the system JSON holds the friction coefficients"),
    ("s0", "the system JSON holds the mean load"),
    ("s1", "the system JSON holds the load amplitude"),
];

/// Refuse options that a bare `--system` would silently ignore (material, coupling,
/// loads): exit status 2 naming both options. Called by `main` on the matches of every
/// subcommand, so `cycle` and `shakedown` (the commands with `--system`) need not.
pub fn check_bare_system(m: &ArgMatches) -> Result<(), CliError> {
    let given = |id: &str| {
        m.try_contains_id(id).unwrap_or(false) && m.value_source(id) == Some(ValueSource::CommandLine)
    };
    if !given("system") {
        return Ok(());
    }
    match NOT_WITH_SYSTEM.iter().find(|(id, _)| given(id)) {
        Some((id, why)) => Err(CliError::input(format!(
            "--{} cannot be used with --system: {why}",
            id.replace('_', "-")
        ))),
        None => Ok(()),
    }
}

// ---------------------------------------------------------------------------------------
// Argument groups
// ---------------------------------------------------------------------------------------

/// The system of `cycle` and `shakedown`: a crack CSV with `--friction`, `--s0`, `--s1`,
/// `--p0`, or a bare `--system` JSON.
#[derive(clap::Args, Debug, Clone)]
pub struct SystemArgs {
    /// Crack CSV file (header x,y,a,phi); omit when using --system.
    #[arg(required_unless_present = "system", conflicts_with = "system")]
    pub cracks: Option<PathBuf>,
    /// A bare discrete system as JSON {"stiffness","friction","mean_load","amplitude"}
    /// (symmetric positive definite stiffness); takes no --mu/--nu/--plane/--coupling/
    /// --p0/--friction/--s0/--s1.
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

impl SystemArgs {
    /// The load case of a crack set (`--friction`, `--s0`, `--s1` required, `--p0`),
    /// validated by [`LoadCase::validate`].
    #[allow(dead_code)] // for `cycle` and `shakedown`
    pub fn load_case(&self) -> Result<LoadCase, CliError> {
        let (friction, s0, s1) = friction_and_loads(self.friction, self.s0.as_deref(), self.s1.as_deref())?;
        let p0 = check_scalar("--p0", self.p0, true)?;
        let case = LoadCase::new(friction, s0, s1).with_p0(p0);
        case.validate()?;
        Ok(case)
    }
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

// ---------------------------------------------------------------------------------------
// Input helpers
// ---------------------------------------------------------------------------------------

/// Crack interaction (the CLI form of [`crackdamp::system::Coupling`]).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CouplingArg {
    /// The full first-order stiffness Ks.
    Full,
    /// Only the diagonal (each crack alone).
    None,
}

impl From<CouplingArg> for crackdamp::system::Coupling {
    fn from(c: CouplingArg) -> Self {
        match c {
            CouplingArg::Full => crackdamp::system::Coupling::Full,
            CouplingArg::None => crackdamp::system::Coupling::None,
        }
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

// ---------------------------------------------------------------------------------------
// Output: the one path to stdout
// ---------------------------------------------------------------------------------------

/// Print one JSON object on stdout, through [`write_stdout`].
pub fn print_json(v: &serde_json::Value) {
    let text = serde_json::to_string(v).expect("JSON values always serialise");
    write_stdout(&format!("{text}\n"));
}

/// Write `text` to stdout and flush. A closed pipe (`| head`) ends the program quietly
/// with status 0, like other Unix tools; any other failure (a full disk, `> /dev/full`)
/// ends it with a message and status [`EXIT_OUTPUT`] (see [`stdout_failed`]).
pub fn write_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        stdout_failed(&e.to_string());
    }
}

/// Flush stdout at the end of a command (`println!` leaves a last line without a newline
/// in the buffer, and the runtime's own flush at exit ignores errors).
pub fn finish_stdout() {
    use std::io::Write;
    if let Err(e) = std::io::stdout().flush() {
        stdout_failed(&e.to_string());
    }
}

/// End the program after a failed write to stdout, described by `error` (an
/// `std::io::Error` as text, e.g. from `println!`'s panic message): quietly with status 0
/// for a closed pipe, otherwise with `error: cannot write to stdout: …` and status
/// [`EXIT_OUTPUT`].
pub fn stdout_failed(error: &str) -> ! {
    let broken_pipe = std::io::Error::from(std::io::ErrorKind::BrokenPipe).to_string();
    if error.contains("Broken pipe") || error.contains("os error 32") || error.contains(&broken_pipe) {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to stdout: {error}");
    std::process::exit(i32::from(EXIT_OUTPUT));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_become_options() {
        // No option list set in unit tests: the generic rule applies.
        assert_eq!(flag_for("max_cycles"), "--max-cycles");
        assert_eq!(flag_for("friction"), "--friction");
        assert_eq!(flag_for("f"), "--friction");
        assert_eq!(flag_for("steps_per_segment"), "--steps");
        // `model` is the crack model (`--model`); the shakedown bounds' stiffness model is
        // mapped to `--method` by that command.
        assert_eq!(flag_for("model"), "--model");
        assert_eq!(flag_for("--init random"), "--init random");
        assert_eq!(flag_for("max attempts"), "max attempts");
        let e: CliError = InputError::invalid("max_cycles", "must be ≥ 1, got 0").into();
        assert_eq!(e.message, "invalid --max-cycles: must be ≥ 1, got 0");
        assert_eq!(e.code, EXIT_INPUT);
        let e: CliError = InputError::Conflict {
            name: "steps".into(),
            other: "method".into(),
            reason: "the exact solver has no steps".into(),
        }
        .into();
        assert_eq!(
            e.message,
            "--steps cannot be used with --method: the exact solver has no steps"
        );
    }
}

/// `--model`, `--modes`, `--mode-tol`, `--compare-models`: the crack model of a crack command.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// Crack model: the paper's first-order model, or the converging higher-order
    /// (Galerkin modes, friction at points) model.
    #[arg(long, value_enum, default_value_t = ModelArg::FirstOrder)]
    pub model: ModelArg,
    /// Modes per crack for `--model galerkin`: a number M ≥ 1, or `auto` (per crack, from
    /// its neighbours, converged to --mode-tol).
    #[arg(long, default_value = "auto")]
    pub modes: String,
    /// Convergence target of `--modes auto`, relative to each crack's isolated response.
    #[arg(long, default_value_t = crackdamp::galerkin::DEFAULT_MODE_TOL, allow_hyphen_values = true)]
    pub mode_tol: f64,
    /// Also compute the other model and report both values and their relative difference.
    #[arg(long)]
    pub compare_models: bool,
}

/// CLI spelling of [`crackdamp::galerkin::CrackModel`].
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelArg {
    /// Kachanov's first-order model (the paper's).
    FirstOrder,
    /// Modes per crack, friction at points.
    Galerkin,
}

impl ModelArgs {
    /// The model these options select (validated).
    pub fn model(&self) -> Result<crackdamp::galerkin::CrackModel, CliError> {
        use crackdamp::galerkin::CrackModel;
        let opts = self.galerkin_options()?;
        match self.model {
            ModelArg::FirstOrder => Ok(CrackModel::FirstOrder),
            ModelArg::Galerkin => Ok(CrackModel::Galerkin(opts)),
        }
    }

    /// The model reported, the compared one, and the higher-order settings (validated).
    pub fn selection(&self) -> Result<crackdamp::models::ModelSelection, CliError> {
        Ok(crackdamp::models::ModelSelection {
            model: self.model()?,
            galerkin: self.galerkin_options()?,
            compare_models: self.compare_models,
        })
    }

    /// True if the higher-order model runs (`--model galerkin`, or `--compare-models`).
    pub fn needs_galerkin(&self) -> bool {
        self.model == ModelArg::Galerkin || self.compare_models
    }

    /// Refuse `--compare-models` on a command that has one model only (exit 2).
    pub fn no_compare(&self, command: &str) -> Result<(), CliError> {
        if self.compare_models {
            return Err(CliError::input(format!(
                "--compare-models does not apply to `{command}` (it compares results of `cycle` and `shakedown`)"
            )));
        }
        Ok(())
    }

    /// The settings of the higher-order model from `--modes` and `--mode-tol` (validated;
    /// also for `--compare-models` with `--model first-order`).
    pub fn galerkin_options(&self) -> Result<crackdamp::galerkin::GalerkinOptions, CliError> {
        use crackdamp::galerkin::GalerkinOptions;
        let modes = crackdamp::models::parse_modes(&self.modes, self.mode_tol).ok_or_else(|| {
            CliError::input(format!(
                "--modes: expected a whole number ≥ 1 or `auto`, got `{}`",
                self.modes
            ))
        })?;
        let opts = GalerkinOptions {
            modes,
            ..Default::default()
        };
        opts.validate()?;
        Ok(opts)
    }
}
