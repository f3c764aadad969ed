//! Command-line options of the benchmarks.

use crate::BenchError;
use crackdamp::large_n::LargeOptions;
use std::path::PathBuf;

/// Benchmarks of crackdamp's large-N path.
#[derive(clap::Parser, Debug)]
#[command(
    name = "bench",
    about = "Reproducible timings of crackdamp's large-N path (wall and CPU time, peak memory, machine)"
)]
pub struct Args {
    #[command(subcommand)]
    pub which: Which,
}

/// The benchmarks.
#[derive(clap::Subcommand, Debug)]
pub enum Which {
    /// Steady-state W of one population at λ (time, peak memory, method, W, W_uncoupled).
    Scale(ScaleArgs),
    /// Large-N against the dense exact solver on one population (lists of eps and steps).
    Compare(CompareArgs),
    /// Eq. (44) over many cracks, generated on the fly or streamed from a CSV.
    Uncoupled(UncoupledArgs),
    /// Generate N non-intersecting cracks and compute I (Eq. 42).
    Population(PopulationArgs),
    /// Realisation spread of W/W_uncoupled for several N (Section 5.1, Fig. 5 type).
    Study(StudyArgs),
    /// λ2 (complete-contact shakedown LP) with the sparse model, optionally against the dense LP.
    Lambda2(Lambda2Args),
    /// Reading and validating a crack CSV, Eq. (44) and Eq. (42) on it, generating a
    /// population: each case's time and peak memory.
    Input(InputArgs),
}

/// Options of `input`.
#[derive(clap::Args, Debug)]
pub struct InputArgs {
    /// Crack CSV to read (the read, `uncoupled` and `info` cases).
    #[arg(long)]
    pub cracks: Option<PathBuf>,
    /// Also generate a population of this many cracks (sizes uniform on [ā/2, 3ā/2],
    /// ā = --mean-a, default 0.1) in a square of side --box, validate it, compute I and
    /// write its CSV to a sink.
    #[arg(long)]
    pub generate: Option<usize>,
    /// Side of the square of the generated population.
    #[arg(long = "box", default_value_t = 1000.0)]
    pub box_side: f64,
    #[command(flatten)]
    pub load: Load,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `lambda2`.
#[derive(clap::Args, Debug)]
pub struct Lambda2Args {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 10_000)]
    pub n: usize,
    /// Sparse-operator accuracy eps.
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Also solve the dense LP (O(N²) memory; N up to about 10³) and report the error.
    #[arg(long)]
    pub dense: bool,
    /// Stop when the certified bracket of λ2 is narrower than this (relative); 0 = iterate
    /// the working-set LP to convergence.
    #[arg(long, default_value_t = 0.0)]
    pub gap: f64,
    /// Maximum LP solves of the working-set iteration.
    #[arg(long, default_value_t = 60)]
    pub max_iter: usize,
    #[command(flatten)]
    pub load: Load,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Method selection on the CLI.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// `choose_method(N, MemAvailable)`.
    Auto,
    /// The sparse operator and the incremental Gauss–Seidel method.
    LargeN,
    /// The dense stiffness and the exact event-driven solver.
    DenseExact,
}

/// The loading and population options shared by the subcommands.
#[derive(clap::Args, Debug, Clone)]
pub struct Load {
    /// Friction coefficient f ≥ 0.
    #[arg(long, default_value_t = 0.6, allow_hyphen_values = true)]
    pub friction: f64,
    /// Mean stress S0 (times p0).
    #[arg(long, default_value = "-1,0,-1", allow_hyphen_values = true)]
    pub s0: String,
    /// Cyclic stress S1 (times p0 λ g).
    #[arg(long, default_value = "0,1,0", allow_hyphen_values = true)]
    pub s1: String,
    /// Load factor λ ≥ 0.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    pub lambda: f64,
    /// Stress scale p0 > 0.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub p0: f64,
    /// Mean semi-length ā of generated populations (default 0.1/√N in the unit square,
    /// I ≈ 0.27–0.31); sizes uniform on [ā/2, 3ā/2].
    #[arg(long, allow_hyphen_values = true)]
    pub mean_a: Option<f64>,
    /// Seed of the generated population.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Large-N settings on the CLI (defaults of `LargeOptions`).
#[derive(clap::Args, Debug, Clone)]
pub struct LargeArgs {
    /// Sparse-operator accuracy eps (per-coefficient relative error bound).
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Steps per half cycle.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Steps per far-field (FMM) block.
    #[arg(long)]
    pub far_every: Option<usize>,
    /// Steady-state tolerance relative to (force scale)/k.
    #[arg(long, allow_hyphen_values = true)]
    pub ss_tol: Option<f64>,
    /// FMM leaf size (cracks per leaf on average; performance only).
    #[arg(long)]
    pub leaf_target: Option<usize>,
}

impl LargeArgs {
    /// The large-N options: the library defaults with the given overrides, validated.
    pub fn options(&self) -> Result<LargeOptions, BenchError> {
        let mut o = LargeOptions::default();
        if let Some(e) = self.eps {
            o.eps = e;
        }
        if let Some(s) = self.steps {
            o.steps = s;
        }
        if let Some(m) = self.far_every {
            o.far_every = m;
        }
        if let Some(l) = self.leaf_target {
            o.leaf_target = l;
        }
        if let Some(t) = self.ss_tol {
            o.ss_tol = t;
            o.far_tol = o.far_tol.min(t);
            o.tol = o.tol.min(o.far_tol);
        }
        o.validate()?;
        Ok(o)
    }
}

/// The options of a steady-state run shared by `scale` and `study`: the method, the
/// loading, the large-N settings and the output form.
#[derive(clap::Args, Debug)]
pub struct Solve {
    /// Method.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    #[command(flatten)]
    pub load: Load,
    #[command(flatten)]
    pub large: LargeArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `scale`.
#[derive(clap::Args, Debug)]
pub struct ScaleArgs {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 10_000)]
    pub n: usize,
    /// Use this crack CSV instead of generating a population.
    #[arg(long, conflicts_with = "n")]
    pub cracks: Option<PathBuf>,
    #[command(flatten)]
    pub solve: Solve,
}

/// Options of `compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Number of cracks of the generated population.
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// eps values to run (comma-separated; default steps).
    #[arg(long, default_value = "0.3,0.1,0.03,0.01", allow_hyphen_values = true)]
    pub eps_list: String,
    /// Steps per half cycle to run (comma-separated; default eps).
    #[arg(long, default_value = "4,8,16,32,64")]
    pub steps_list: String,
    #[command(flatten)]
    pub load: Load,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `uncoupled`.
#[derive(clap::Args, Debug)]
pub struct UncoupledArgs {
    /// Number of cracks generated on the fly (sizes uniform on [ā/2, 3ā/2], φ uniform).
    #[arg(long, default_value_t = 10_000_000)]
    pub n: usize,
    /// Stream (a, φ) from this crack CSV instead (line by line).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the generated cracks to this CSV (x = y = 0; for testing --csv), then exit.
    #[arg(long)]
    pub write_csv: Option<PathBuf>,
    #[command(flatten)]
    pub load: Load,
    /// Repetitions of the sum (≥ 1; the median time is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `population`.
#[derive(clap::Args, Debug)]
pub struct PopulationArgs {
    /// Number of cracks.
    #[arg(long, default_value_t = 1_000_000)]
    pub n: usize,
    /// Mean semi-length (default 0.1/√N).
    #[arg(long, allow_hyphen_values = true)]
    pub mean_a: Option<f64>,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `study`.
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Population sizes (comma-separated).
    #[arg(long, default_value = "100,1000,10000")]
    pub n_list: String,
    /// Realisations per size (seeds 1..=R).
    #[arg(long, default_value_t = 20)]
    pub realisations: usize,
    #[command(flatten)]
    pub solve: Solve,
}
