//! `[[initial]]` ensembles of initial slips and the `[solver]` settings.

use super::sweep::one_usize;
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// `[[initial]]`: an ensemble of initial slips `v(0)` at the mean load (Section 4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Label. Default `"ensemble <index>"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Number of starts. Default 1; 1 ≤ starts ≤ 10⁶.
    #[serde(default = "one_usize")]
    pub starts: usize,
    /// Whether start 0 is the zero slip `v = 0`. Default true. The other starts are drawn
    /// uniformly from the admissible set by hit-and-run ([`crate::solver::init`]), the
    /// same draws for every λ of a system.
    #[serde(default = "yes")]
    pub zero: bool,
    /// Hit-and-run burn-in steps. Default `20 N + 200`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub burn_in: Option<usize>,
    /// Hit-and-run steps between samples. Default `2 N + 10`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thin: Option<usize>,
}

fn yes() -> bool {
    true
}

impl Default for InitialConfig {
    fn default() -> Self {
        InitialConfig {
            label: None,
            starts: 1,
            zero: true,
            burn_in: None,
            thin: None,
        }
    }
}

impl InitialConfig {
    /// Label shown in tables.
    pub fn label_or(&self, index: usize) -> String {
        self.label.clone().unwrap_or_else(|| format!("ensemble {index}"))
    }

    /// Number of hit-and-run samples in the ensemble.
    pub fn random_starts(&self) -> usize {
        if self.zero { self.starts - 1 } else { self.starts }
    }
}

/// Solver algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MethodConfig {
    /// Exact event-driven solver. Default.
    #[default]
    Exact,
    /// Incremental LCP stepping with `steps` steps per segment.
    Incremental,
}

/// `[solver]` (see [`crate::solver::cycle`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// `"exact"` (default) or `"incremental"`.
    #[serde(default)]
    pub method: MethodConfig,
    /// Steps per half cycle for the incremental method. Default 1000; ≥ 1.
    #[serde(default = "thousand")]
    pub steps: usize,
    /// Maximum cycles per start. Default 200; ≥ 1.
    #[serde(default = "two_hundred")]
    pub max_cycles: usize,
    /// Steady-state tolerance relative to (force scale)/k. Default 1e-12 (tighter than
    /// the `cycle` command's 1e-9, so that min/max over starts are not blurred by the
    /// steady-state test; see [`crate::study::summary`] for W = 0); 0 < tol ≤ 1e-2.
    #[serde(default = "tol_default")]
    pub tol: f64,
}

fn thousand() -> usize {
    1000
}
fn two_hundred() -> usize {
    200
}
fn tol_default() -> f64 {
    1e-12
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            method: MethodConfig::Exact,
            steps: 1000,
            max_cycles: 200,
            tol: 1e-12,
        }
    }
}

/// Check the ensembles against their documented ranges (the error names the field).
pub(super) fn validate_initial(initial: &[InitialConfig]) -> Result<(), StudyError> {
    if initial.is_empty() {
        return Err(StudyError::config(
            "initial",
            "at least one [[initial]] ensemble is needed",
        ));
    }
    for (k, e) in initial.iter().enumerate() {
        if !(1..=1_000_000).contains(&e.starts) {
            return Err(StudyError::config(
                format!("initial[{k}].starts"),
                format!("must satisfy 1 ≤ starts ≤ 10⁶, got {}", e.starts),
            ));
        }
        if e.thin == Some(0) {
            return Err(StudyError::config(format!("initial[{k}].thin"), "must be ≥ 1"));
        }
    }
    Ok(())
}

impl SolverConfig {
    /// Check the settings against their documented ranges (the error names the field).
    pub(super) fn validate(&self) -> Result<(), StudyError> {
        let sv = self;
        if sv.max_cycles == 0 {
            return Err(StudyError::config("solver.max_cycles", "must be ≥ 1, got 0"));
        }
        if sv.steps == 0 {
            return Err(StudyError::config("solver.steps", "must be ≥ 1, got 0"));
        }
        if !(sv.tol > 0.0 && sv.tol <= 1e-2) {
            return Err(StudyError::config(
                "solver.tol",
                format!("must satisfy 0 < tol ≤ 1e-2, got {}", sv.tol),
            ));
        }
        Ok(())
    }
}
