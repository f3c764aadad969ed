//! The crack-model keywords of every crack function (`model`, `modes`, `mode_tol`,
//! `compare_models`, the CLI's `--model`, `--modes`, `--mode-tol`, `--compare-models`) as
//! the library's [`ModelSelection`].

use crate::errors::{OrPy, error, invalid};
use crackdamp::galerkin::{CrackModel, GalerkinOptions, ModeChoice};
use crackdamp::models::{ModelSelection, parse_modes};
use pyo3::prelude::*;

/// The default of `modes` (the CLI's `--modes auto`).
pub const DEFAULT_MODES: &str = "auto";

/// `model`, `modes` (a whole number or `"auto"`), `mode_tol` and `compare_models` as a
/// validated selection; errors as the CLI's with the keyword for the option.
pub fn selection_from(
    model: &str,
    modes: &Bound<'_, PyAny>,
    mode_tol: f64,
    compare_models: bool,
) -> PyResult<ModelSelection> {
    let text = if let Ok(s) = modes.extract::<String>() {
        s
    } else if let Ok(m) = modes.extract::<i64>()
        && !modes.is_instance_of::<pyo3::types::PyBool>()
    {
        m.to_string()
    } else {
        modes.str()?.extract::<String>()?
    };
    let choice: ModeChoice = parse_modes(&text, mode_tol).ok_or_else(|| {
        error(format!(
            "modes: expected a whole number ≥ 1 or `auto`, got `{text}`"
        ))
    })?;
    let galerkin = GalerkinOptions {
        modes: choice,
        ..Default::default()
    };
    galerkin.validate().py()?;
    let model = match model {
        "first-order" => CrackModel::FirstOrder,
        "galerkin" => CrackModel::Galerkin(galerkin),
        _ => {
            return Err(invalid(
                "model",
                format!("expected \"first-order\" or \"galerkin\", got \"{model}\""),
            ));
        }
    };
    Ok(ModelSelection {
        model,
        galerkin,
        compare_models,
    })
}

/// Refuse `compare_models` on a function that has one model only (the CLI's message).
pub fn no_compare(sel: &ModelSelection, command: &str) -> PyResult<()> {
    if sel.compare_models {
        return Err(error(format!(
            "compare_models does not apply to `{command}` (it compares results of `cycle` and `shakedown`)"
        )));
    }
    Ok(())
}

/// A warning (Python's `UserWarning`) for cracks where `modes="auto"` stopped at its cap,
/// the CLI's note on stderr.
pub fn warn_capped(py: Python<'_>, capped: &[usize]) -> PyResult<()> {
    if capped.is_empty() {
        return Ok(());
    }
    let msg = format!(
        "cracks {capped:?} reached {} modes, the cap of modes=\"auto\": their truncation error may exceed mode_tol",
        crackdamp::galerkin::MAX_MODES
    );
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    PyErr::warn(py, &category, &std::ffi::CString::new(msg).expect("no NUL"), 1)
}

/// The `modes` keyword: a whole number or a text (`"auto"`), checked by
/// [`selection_from`].
pub struct ModesArg(pub Py<PyAny>);

impl ModesArg {
    /// `"auto"`, the default.
    pub fn auto() -> Self {
        ModesArg(Python::attach(|py| {
            DEFAULT_MODES
                .into_pyobject(py)
                .expect("a str converts")
                .into_any()
                .unbind()
        }))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for ModesArg {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(ModesArg(ob.to_owned().unbind()))
    }
}
