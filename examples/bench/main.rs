//! Benchmarks of crackdamp's large-N path: reproducible timings with wall and CPU time,
//! peak memory (VmHWM) and the machine, on seeded populations.
//!
//! `cargo run --release --example bench -- <benchmark> [options]`:
//!
//! * `scale`: steady-state W at λ of one population (dense exact or large-N, chosen by
//!   `crackdamp::solver::auto` or forced), with W_uncoupled (Eq. 44) and W/W_uncoupled.
//! * `compare`: the large-N method against the dense exact solver on the same population,
//!   over lists of `eps` and steps.
//! * `uncoupled`: Eq. (44) summed over 10⁷ cracks generated on the fly, or streamed from
//!   a crack CSV.
//! * `population`: generating N non-intersecting cracks and computing I (Eq. 42).
//! * `study`: the realisation spread of W/W_uncoupled at λ for several N (Section 5.1).
//! * `lambda2`: λ2 (complete-contact shakedown LP) with the sparse model, optionally
//!   against the dense LP.
//! * `input`: reading and validating a crack CSV, Eq. (44) and Eq. (42) on it, and
//!   generating a population, case by case.
//!
//! Every benchmark reports the peak resident memory of each case it runs
//! (`memory.peak_rss_bytes`, VmHWM reset before the case, with the resident size at the
//! case's start) and of the whole process (`peak_rss_bytes`). The benchmarks run with
//! the system allocator; the `crackdamp` command uses mimalloc.
//!
//! Exit statuses as for `crackdamp`: 1 when the output cannot be written, 2 for bad
//! input, 3 when a solver result is not guaranteed.

mod args;
mod input;
mod machine;
mod runs;

use clap::Parser;
use crackdamp::error::InputError;
use serde_json::Value;
use std::path::Path;
use std::process::ExitCode;

/// Exit status when the output cannot be written.
const EXIT_OUTPUT: u8 = 1;
/// Exit status for bad input.
const EXIT_INPUT: u8 = 2;
/// Exit status for a solver result that is not guaranteed.
const EXIT_SOLVER: u8 = 3;

/// An error to report on stderr with an exit status.
#[derive(Debug)]
pub struct BenchError {
    code: u8,
    message: String,
}

impl BenchError {
    fn input(message: impl Into<String>) -> Self {
        BenchError {
            code: EXIT_INPUT,
            message: message.into(),
        }
    }

    fn output(path: &Path, e: &std::io::Error) -> Self {
        BenchError {
            code: EXIT_OUTPUT,
            message: format!("cannot write {}: {e}", path.display()),
        }
    }
}

impl From<InputError> for BenchError {
    fn from(e: InputError) -> Self {
        BenchError::input(e.to_string())
    }
}

/// The outcome of a benchmark: its exit status, or an error.
type BenchResult = Result<ExitCode, BenchError>;

/// End after a failed write to stdout: quietly for a closed pipe, else with a message and
/// status [`EXIT_OUTPUT`].
fn stdout_failed(error: &str) -> ! {
    if error.contains("os error 32") || error.contains("Broken pipe") {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to stdout: {error}");
    std::process::exit(i32::from(EXIT_OUTPUT));
}

/// Print one JSON object on stdout, or end through [`stdout_failed`].
fn print_json(v: &Value) {
    use std::io::Write;
    let text = serde_json::to_string(v).expect("JSON values always serialise");
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{text}").and_then(|_| out.flush()) {
        stdout_failed(&e.to_string());
    }
}

/// Print a benchmark's result (one JSON object with `--json`, pretty JSON otherwise).
fn emit(out: &Value, json: bool) -> BenchResult {
    if json {
        print_json(out);
    } else {
        println!("{}", serde_json::to_string_pretty(out).expect("JSON"));
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    // `println!` panics when stdout fails: report it like `print_json` does.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload().downcast_ref::<String>().map_or("", String::as_str);
        if let Some(e) = payload.strip_prefix("failed printing to stdout: ") {
            stdout_failed(e);
        }
        default_hook(info);
    }));
    let args = args::Args::parse();
    let result = runs::run(&args);
    if let Err(e) = std::io::Write::flush(&mut std::io::stdout()) {
        stdout_failed(&e.to_string());
    }
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
