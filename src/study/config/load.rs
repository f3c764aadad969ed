//! `[[load]]`: a proportional load case or a closed load path.

use super::*;
use crate::loading::{LoadCase, Stress};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// `[[load]]`: `S(t) = p0 (s0 + λ g(t) s1)` with g cycling 0 → 1 → −1 → 1 … (proportional,
/// Eq. 41), or `S = p0 (s0 + λ d_k)` visiting the vertices `d_k` of `path` in turn
/// (non-proportional; the cycle is closed back to the first vertex). Stresses are
/// `[Sxx, Sxy, Syy]`, tension positive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadConfig {
    /// Label for tables and legends. Default `"load <index>"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Mean stress `S0` (times p0). Required; finite.
    pub s0: [f64; 3],
    /// Oscillating stress `S1` (times p0 λ g). Give exactly one of `s1` and `path`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s1: Option<[f64; 3]>,
    /// Vertices `d_k` of the oscillating part of a closed load path (≥ 2, times p0 λ).
    ///
    /// Meaning of λ for a path: the stress at vertex k is `p0 (s0 + λ d_k)`, i.e. the
    /// path is scaled by λ about its centre `s0`, the library's one rule for paths
    /// ([`crate::solver::cycle::StressPath::about`]). The program starts at
    /// `p0 s0` (the ramp's end), visits the vertices in order and closes back to the
    /// first; at λ = 0 it collapses to the constant stress `p0 s0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<Vec<[f64; 3]>>,
    /// Stress scale p0. Default 1; finite and > 0 (W scales as p0², W* not at all).
    #[serde(default = "one")]
    pub p0: f64,
}

impl LoadConfig {
    /// Label shown in tables.
    pub fn label_or(&self, index: usize) -> String {
        self.label.clone().unwrap_or_else(|| format!("load {index}"))
    }

    /// Mean stress (unscaled).
    pub fn mean(&self) -> Stress {
        Stress::new(self.s0[0], self.s0[1], self.s0[2])
    }

    /// The library's load case of this load at friction `f`: `S0`, `S1` (zero for a path,
    /// whose program carries the forces) and `p0`.
    pub fn case(&self, friction: f64) -> LoadCase {
        LoadCase {
            friction,
            s0: self.mean(),
            s1: self.amplitude().unwrap_or_default(),
            p0: self.p0,
        }
    }

    /// Oscillating stress of a proportional load (unscaled), `None` for a path.
    pub fn amplitude(&self) -> Option<Stress> {
        self.s1.map(|s| Stress::new(s[0], s[1], s[2]))
    }

    /// Vertices of the oscillating part (unscaled): `±s1` for a proportional load.
    pub fn oscillation_vertices(&self) -> Vec<Stress> {
        match (&self.s1, &self.path) {
            (Some(s), _) => vec![Stress::new(s[0], s[1], s[2]), Stress::new(-s[0], -s[1], -s[2])],
            (None, Some(p)) => p.iter().map(|s| Stress::new(s[0], s[1], s[2])).collect(),
            (None, None) => Vec::new(),
        }
    }

    pub(super) fn validate(&self, i: usize) -> Result<(), StudyError> {
        let at = |f: &str| format!("load[{i}].{f}");
        finite3(&at("s0"), &self.s0)?;
        match (&self.s1, &self.path) {
            (Some(s1), None) => finite3(&at("s1"), s1)?,
            (None, Some(p)) => {
                if p.len() < 2 {
                    return Err(StudyError::config(at("path"), "needs at least two vertices"));
                }
                for (k, v) in p.iter().enumerate() {
                    finite3(&format!("{}[{k}]", at("path")), v)?;
                }
            }
            _ => {
                return Err(StudyError::config(
                    at("s1"),
                    "give exactly one of `s1` (proportional loading) and `path` (a closed load path)",
                ));
            }
        }
        positive(&at("p0"), self.p0)
    }
}
