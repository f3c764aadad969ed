//! `input`: the library work of `crackdamp uncoupled`, `info` and `generate` on one crack
//! file, case by case, with each case's time and peak memory: reading and validating the
//! CSV (parsing and the intersection check), Eq. (44) with per-crack output on the set
//! read, the interaction coefficient (Eq. 42) and the minimum centre distance from one
//! nearest-neighbour search, and (with `--generate N`) drawing, validating and writing a
//! population of N cracks to a sink. Peak memory per case is VmHWM after a reset (see
//! `machine`); the whole-process figures of the commands themselves are
//! `/usr/bin/time -f "%e %U %S %M" crackdamp …` (docs/performance.md, "Crack input: memory and per-case peaks").

use crate::machine::{CasePeak, Clock, machine, process_peak_rss_bytes};
use crate::{BenchError, BenchResult, emit};
use crackdamp::geometry::CrackSet;
use crackdamp::population::{PopulationSpec, generate, neighbour_summary};
use crackdamp::uncoupled;
use serde_json::{Value, json};

/// Time and peak memory of `f`, as `{"wall_seconds", "cpu_seconds", "memory"}`, and its
/// result.
fn case<T>(f: impl FnOnce() -> Result<T, BenchError>) -> Result<(T, Value), BenchError> {
    let peak = CasePeak::start();
    let clock = Clock::start();
    let r = f()?;
    let (w, c) = clock.read();
    Ok((
        r,
        json!({"wall_seconds": w, "cpu_seconds": c, "memory": peak.json()}),
    ))
}

/// Run the `input` benchmark.
pub fn input_bench(a: &crate::args::InputArgs) -> BenchResult {
    let ld = crate::runs::loads(&a.load)?;
    let mut out = json!({"machine": machine()});
    if let Some(path) = &a.cracks {
        out["source"] = json!(path.display().to_string());
        let (set, read) = case(|| Ok(CrackSet::read_csv(path)?))?;
        out["n"] = json!(set.len());
        out["read_validate"] = read;
        drop(set);
        let (w, mut unc) = case(|| {
            let set = CrackSet::read_csv(path)?;
            Ok(uncoupled::dissipation(&set, &ld.mat, &ld.case, ld.lambda)?.w_total)
        })?;
        unc["W"] = json!(w);
        out["uncoupled"] = unc;
        let (s, mut info) = case(|| Ok(neighbour_summary(&CrackSet::read_csv(path)?)))?;
        info["interaction"] = json!(s.interaction);
        out["info"] = info;
    }
    if let Some(n) = a.generate {
        let spec = PopulationSpec {
            n,
            mean_a: a.load.mean_a.unwrap_or(0.1),
            width: a.box_side,
            height: a.box_side,
            ..Default::default()
        };
        let (i, mut g) = case(|| {
            let pop = generate(&spec, a.load.seed)?;
            pop.write_csv_to(&mut std::io::sink(), &[])
                .map_err(|e| BenchError::input(format!("cannot format the population: {e}")))?;
            Ok(pop.interaction)
        })?;
        g["n"] = json!(n);
        g["interaction"] = json!(i);
        out["generate"] = g;
    }
    if a.cracks.is_none() && a.generate.is_none() {
        return Err(BenchError::input(
            "input: give --cracks FILE, --generate N, or both",
        ));
    }
    out["peak_rss_bytes"] = json!(process_peak_rss_bytes());
    emit(&out, a.json)
}
