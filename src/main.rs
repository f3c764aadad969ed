//! `crackdamp` command-line tool: a thin shell over the library (parse, call, print).
//!
//! Conventions for every command: `--json` prints exactly one JSON object on stdout;
//! logs and progress go to stderr; input errors exit with status 2 and a message;
//! solver results that cannot be guaranteed exit with status 3 (and still print); results
//! that cannot be written (stdout or an output file; not a closed pipe) exit with status 1.
//! Benchmarks are not part of the tool: `cargo run --release --example bench -- --help`.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// The tool allocates many small aligned matrices in the exact solver's rate problems;
/// mimalloc serves them several times faster than the system allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod commands;

#[derive(Parser)]
#[command(
    name = "crackdamp",
    version,
    about = "Frictional energy dissipation in cracked elastic solids (Kachanov first-order model)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the 2N×2N stiffness (influence coefficients) of a crack set.
    Stiffness(commands::stiffness::Args),
    /// Open-crack elastic response (Kachanov's problem) to a remote stress.
    Elastic(commands::elastic::Args),
    /// Steady-cycle frictional dissipation (exact event-driven or incremental solver).
    Cycle(commands::cycle::Args),
    /// Shakedown bounds λ1 ≤ λ2 and the uncoupled (Melan) bound; `--verify K` checks them by simulation.
    Shakedown(commands::shakedown::Args),
    /// Uncoupled dissipation per cycle (Appendix A, Eq. 44) and its load-factor thresholds.
    Uncoupled(commands::uncoupled::Args),
    /// Generate a random crack population (seeded; optional rescale to a target I, Eq. 42).
    Generate(commands::generate::Args),
    /// Summarise a crack file: N, mean a, interaction coefficient I (Eq. 42), extent.
    Info(commands::info::Args),
    /// Reproduce the paper's Figs. 2–6 (fig3, fig5, fig6): tables, provenance and figures.
    Reproduce(commands::reproduce::Args),
    /// Run a study from a TOML configuration (sweeps; parallel, resumable, shardable).
    Study(commands::study::Args),
    /// Merge the shards of a study into the outputs of a single run.
    Merge(commands::merge::Args),
}

fn main() -> ExitCode {
    // `println!` panics when stdout fails. A closed pipe (`crackdamp ... | head`) ends
    // quietly like other Unix tools; any other failure (`> /dev/full`) is reported with
    // status 1 instead of a crash or a silent success.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if let Some(e) = payload.strip_prefix("failed printing to stdout: ") {
            commands::stdout_failed(e);
        }
        if payload.starts_with("failed printing to stderr") {
            std::process::exit(i32::from(commands::EXIT_OUTPUT));
        }
        default_hook(info);
    }));
    let mut cmd = commands::command_rules(Cli::command());
    let matches = cmd.get_matches_mut();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    if let Some((name, sub)) = matches.subcommand() {
        if let Some(sc) = cmd.find_subcommand(name) {
            commands::set_known_flags(
                sc.get_arguments()
                    .filter_map(|a| a.get_long())
                    .map(String::from)
                    .collect(),
            );
        }
        if let Err(e) = commands::check_bare_system(sub) {
            eprintln!("error: {}", e.message);
            return ExitCode::from(e.code);
        }
    }
    let result = match &cli.command {
        Command::Stiffness(a) => commands::stiffness::run(a),
        Command::Elastic(a) => commands::elastic::run(a),
        Command::Cycle(a) => commands::cycle::run(a),
        Command::Shakedown(a) => commands::shakedown::run(a),
        Command::Uncoupled(a) => commands::uncoupled::run(a),
        Command::Generate(a) => commands::generate::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::Study(a) => commands::study::run(a),
        Command::Merge(a) => commands::merge::run(a),
    };
    // Results printed before an error still reach the reader, or the failure is reported.
    commands::finish_stdout();
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
