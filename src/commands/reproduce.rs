//! `crackdamp reproduce fig3|fig5|fig6`: the paper's studies in one command each, on
//! crackdamp's own random realisations (see `crackdamp::study::reproduce`).

use super::study::{Bar, RunArgs, command_line, report};
use super::{CmdResult, check_scalar, write_stdout};
use crackdamp::study::reproduce::{DEFAULT_FRICTION, PaperFigure, preset};
use crackdamp::study::{self};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum FigureArg {
    /// Figs. 2–3: N = 10, W* against λ, min/max over initial conditions, β, λ1, λ2.
    Fig3,
    /// Figs. 4–5: N = 100, W/W_uncoupled against I at λ = 5, with the I² fit.
    Fig5,
    /// Fig. 6: N = 100, W/W_uncoupled against λ at I = 0.38.
    Fig6,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which figure.
    #[arg(value_enum)]
    pub figure: FigureArg,
    /// A smaller version that finishes in under a minute on two cores.
    #[arg(long)]
    pub quick: bool,
    /// Master seed (realisation r uses seed + r).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Friction coefficient f (the paper does not state it; default 0.6).
    #[arg(long, allow_hyphen_values = true)]
    pub friction: Option<f64>,
    /// Print the study configuration (TOML) and exit, e.g. to run it with `crackdamp study`.
    #[arg(long, conflicts_with = "json")]
    pub print_config: bool,
    #[command(flatten)]
    pub run: RunArgs,
}

pub fn run(a: &Args) -> CmdResult {
    let fig = match a.figure {
        FigureArg::Fig3 => PaperFigure::Fig3,
        FigureArg::Fig5 => PaperFigure::Fig5,
        FigureArg::Fig6 => PaperFigure::Fig6,
    };
    if let Some(f) = a.friction {
        check_scalar("--friction", f, false)?;
        if f < 0.0 {
            return Err(super::CliError::input(format!(
                "invalid --friction: must be ≥ 0, got {f}"
            )));
        }
    }
    let config = a.run.apply(preset(fig, a.quick, a.seed, a.friction));
    config.validate()?;
    if a.print_config {
        write_stdout(&config.to_toml());
        return Ok(ExitCode::SUCCESS);
    }
    let opts = a.run.options()?;
    let out = a.run.out.clone().unwrap_or_else(|| PathBuf::from(&config.name));
    if !a.run.quiet && !a.run.json {
        eprintln!(
            "crackdamp: reproducing {} (f = {}{}) into {}",
            fig.name(),
            a.friction.unwrap_or(DEFAULT_FRICTION),
            if a.quick { ", quick" } else { "" },
            out.display()
        );
    }
    let bar = Bar::new(a.run.quiet);
    let run = study::run_study(&config, &out, &opts, &bar, &command_line())?;
    report(&run, &out, a.run.json)
}
