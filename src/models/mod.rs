//! The two crack models side by side: which model a run uses ([`ModelSelection`], from
//! `--model`, `--modes`, `--mode-tol`, `--compare-models`), the first-order model's error on
//! each result ([`ModelComparison`], [`relative_difference`]), the elastic result of either
//! model ([`ElasticReport`]) and the shakedown bounds of either model
//! ([`crack_model_bounds`]). It sits above [`crate::galerkin`] (the higher-order model),
//! [`crate::elastic`] and [`crate::shakedown`], which do not depend on it; the CLI, the
//! Python package and studies call it.

mod bounds;
mod compare;
mod elastic_report;

pub use bounds::*;
pub use compare::*;
pub use elastic_report::*;
