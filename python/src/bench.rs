//! The reference timing of the overhead benchmark (`examples/python/overhead.py`): the
//! work of one `cycle` call on a crack set done directly in Rust, with no Python in the
//! loop, as the CLI's `crackdamp cycle` does it: choose the method (the library's policy,
//! which reads the available memory), build the system (Eqs. 24–40) and the proportional
//! program, check its scales, run the exact solver.

use crate::cracks::{PyLoadCase, cracks_from};
use crate::errors::OrPy;
use crackdamp::material::Material;
use crackdamp::solver::NoTrace;
use crackdamp::solver::auto::{CycleInput, CycleMethod, available_bytes, resolve_cycle_method};
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, Scales, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use pyo3::prelude::*;
use std::time::Instant;

/// Seconds per call of the Rust sequence a library user writes for `cycle(cracks,
/// case=case, lambda_=lambda_)`, the best mean over `rounds` rounds of `repeats` calls.
#[pyfunction]
#[pyo3(signature = (cracks, case, lambda_, repeats = 1000, rounds = 5))]
pub fn _rust_cycle_seconds(
    py: Python<'_>,
    cracks: &Bound<'_, PyAny>,
    case: PyRef<'_, PyLoadCase>,
    lambda_: f64,
    repeats: usize,
    rounds: usize,
) -> PyResult<f64> {
    let set = cracks_from(cracks)?;
    let case = case.case;
    let mat = Material::default();
    py.detach(|| {
        let mut best = f64::INFINITY;
        for _ in 0..rounds.max(1) {
            let t = Instant::now();
            for _ in 0..repeats.max(1) {
                let input = CycleInput {
                    n: set.len(),
                    ..Default::default()
                };
                let choice = resolve_cycle_method(CycleMethod::Auto, &input, available_bytes())?;
                std::hint::black_box(choice);
                let sys = FrictionSystem::from_load_case(&set, &mat, &case, Coupling::Full)?;
                let program = LoadProgram::proportional(&sys, lambda_);
                Scales::new(&sys, &program)?;
                let res = run_cycles(&sys, &program, None, &CycleOptions::default(), &mut NoTrace);
                std::hint::black_box(res);
            }
            best = best.min(t.elapsed().as_secs_f64() / repeats.max(1) as f64);
        }
        Ok(best)
    })
    .py()
}
