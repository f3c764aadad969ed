//! The `crackdamp` Python package: PyO3 bindings over the crackdamp library, the same
//! library the command-line tool uses (no second implementation: each function parses
//! its arguments, calls the library and converts the result).
//!
//! Keyword arguments carry the CLI's option names (`--max-cycles` → `max_cycles`,
//! `--lambda` → `lambda_`) and defaults. Invalid input raises `CrackdampError` (a
//! `ValueError`); a result the solver cannot guarantee is returned with its `status`.
//! Long calls release the GIL; the dense cyclic solvers honour Ctrl-C between load
//! segments. All conversions to and from NumPy are in [`convert`].

mod analysis;
mod bench;
pub mod convert;
mod cracks;
mod cycle;
pub mod errors;
mod model;
mod record;
mod shakedown;
mod study;
mod system;

use pyo3::prelude::*;

/// The compiled part of the `crackdamp` package (re-exported by `crackdamp/__init__.py`).
#[pymodule]
fn _crackdamp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CrackdampError", m.py().get_type::<errors::CrackdampError>())?;
    m.add("DEFAULT_SEED", cycle::DEFAULT_SEED)?;
    m.add("DEFAULT_MODE_TOL", crackdamp::galerkin::DEFAULT_MODE_TOL)?;
    m.add_class::<cracks::PyCrackSet>()?;
    m.add_class::<cracks::PyMaterial>()?;
    m.add_class::<cracks::PyLoadCase>()?;
    m.add_class::<system::PySystem>()?;
    m.add_class::<cycle::PyCycleResult>()?;
    m.add_class::<record::Record>()?;
    m.add_function(wrap_pyfunction!(cracks::generate, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::elastic, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::uncoupled, m)?)?;
    m.add_function(wrap_pyfunction!(shakedown::shakedown, m)?)?;
    m.add_function(wrap_pyfunction!(cycle::cycle, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_rust_cycle_seconds, m)?)?;
    Ok(())
}
