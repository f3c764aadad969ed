//! `CycleResult`: the result object of `cycle`, its fields as attributes.

use crate::convert::{json_to_py, slice_to_py, trace_to_py};
use crackdamp::galerkin::CrackLevelCycle;
use crackdamp::models::ModelComparison;
use crackdamp::solver::TraceRow;
use crackdamp::solver::cycle::{CycleResult, PROTOCOL};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The result of `cycle`: W, W*, β, status and per-crack arrays, as the CLI's JSON
/// (`crackdamp cycle --json`), plus the event trace when asked for.
#[pyclass(name = "CycleResult", module = "crackdamp", frozen)]
pub struct PyCycleResult {
    /// The library's result.
    pub(super) res: CycleResult,
    /// Number of nodes N.
    pub(super) n: usize,
    /// `W* / W` of a crack set (None for a bare system).
    pub(super) w_star_factor: Option<f64>,
    /// The method label.
    pub(super) method: String,
    /// Why `auto` chose the method.
    pub(super) method_reason: Option<String>,
    /// The event trace, when asked for.
    pub(super) trace: Option<Vec<TraceRow>>,
    /// The large-N settings of a large-N run.
    pub(super) large_n: Option<serde_json::Value>,
    /// The crack-level report of a run on the higher-order model.
    pub(super) crack_level: Option<CrackLevelCycle>,
    /// The comparison with the other model (`compare_models=True`).
    pub(super) compare_models: Option<ModelComparison>,
}

impl PyCycleResult {
    /// A serialisable field as Python objects (`None` when absent).
    fn field<'py, T: serde::Serialize>(py: Python<'py>, v: Option<&T>) -> PyResult<Bound<'py, PyAny>> {
        match v {
            Some(v) => json_to_py(py, &serde_json::to_value(v).expect("serialisable")),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// `{"v": .., "w": ..}` as NumPy arrays.
    fn jumps<'py>(py: Python<'py>, v: &[f64], w: &[f64]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("v", slice_to_py(py, v))?;
        d.set_item("w", slice_to_py(py, w))?;
        Ok(d)
    }
}

#[pymethods]
impl PyCycleResult {
    /// "converged", "max_cycles" or "failed": only "converged" (with no unverified
    /// events) is a guaranteed answer (the CLI's exit status 0; otherwise 3).
    #[getter]
    fn status(&self) -> String {
        serde_json::to_value(self.res.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
    /// True when the answer is guaranteed: converged with no unverified rate problem
    /// (and, with `compare_models=True`, the same for the compared model's run).
    #[getter]
    fn guaranteed(&self) -> bool {
        self.res.converged
            && self.res.unverified_events == 0
            && self
                .compare_models
                .as_ref()
                .is_none_or(ModelComparison::compared_guaranteed)
    }
    /// Dissipation of the last full cycle W (None if none completed).
    #[getter(W)]
    fn w(&self) -> Option<f64> {
        self.res.w
    }
    /// `W* = W μ / ((κ+1) p0² ā²)` (None for a bare system).
    #[getter(W_star)]
    fn w_star(&self) -> Option<f64> {
        match (self.res.w, self.w_star_factor) {
            (Some(w), Some(c)) => Some(w * c),
            _ => None,
        }
    }
    /// Fraction β of cracks active in the last cycle (on the higher-order model: cracks
    /// with an active node).
    #[getter]
    fn beta(&self) -> f64 {
        self.crack_level.as_ref().map_or(self.res.beta, |c| c.beta)
    }
    /// Completed cycles.
    #[getter]
    fn cycles(&self) -> usize {
        self.res.cycles
    }
    /// True iff status is "converged".
    #[getter]
    fn converged(&self) -> bool {
        self.res.converged
    }
    /// Whether the initial slips were inadmissible and the start was reached by a ramp.
    #[getter]
    fn initial_ramp_used(&self) -> bool {
        self.res.initial_ramp_used
    }
    /// Dissipation of every completed cycle.
    #[getter(W_per_cycle)]
    fn w_per_cycle<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        slice_to_py(py, &self.res.w_per_cycle)
    }
    /// Dissipation of the initial ramp and first leg.
    #[getter(W_initial)]
    fn w_initial(&self) -> f64 {
        self.res.w_initial
    }
    /// `{"v": (N,), "w": (N,)}` at the first vertex (g = 1) at the end (on the
    /// higher-order model the cracks' mean jumps; the node jumps are `node_state_at_g1`).
    #[getter]
    fn state_at_g1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if let Some(c) = &self.crack_level {
            return Self::jumps(py, &c.state_at_g1.v, &c.state_at_g1.w);
        }
        let split = self.n.min(self.res.state_at_g1.len());
        Self::jumps(py, &self.res.state_at_g1[..split], &self.res.state_at_g1[split..])
    }
    /// Per crack (0-based) over the last cycle: `W` (W_j, not normalised, summing to W),
    /// `slip_variation`, `max_opening`, `active` (bool). On the higher-order model `W`
    /// (summed over the crack's nodes) and `active` (any node active); the node values are
    /// `per_node`.
    #[getter]
    fn per_crack<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(c) = &self.crack_level {
            d.set_item("W", slice_to_py(py, &c.per_crack.w))?;
            d.set_item("active", slice_to_py(py, &c.per_crack.active))?;
            return Ok(d);
        }
        d.set_item("W", slice_to_py(py, &self.res.node_dissipation))?;
        d.set_item("slip_variation", slice_to_py(py, &self.res.slip_variation))?;
        d.set_item("max_opening", slice_to_py(py, &self.res.max_opening))?;
        d.set_item("active", slice_to_py(py, &self.res.active_last_cycle))?;
        Ok(d)
    }
    /// The activity margin used for β, in the units of v and w.
    #[getter]
    fn active_margin(&self) -> f64 {
        self.res.active_margin
    }
    /// Events (exact) or steps (incremental, large-N) in all.
    #[getter]
    fn events(&self) -> usize {
        self.res.events
    }
    /// Rate problems whose uniqueness could not be proven.
    #[getter]
    fn unverified_events(&self) -> usize {
        self.res.unverified_events
    }
    /// Each unverified rate problem: `{"g", "nodes"}`.
    #[getter]
    fn unverified<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(
            py,
            &serde_json::to_value(&self.res.unverified).expect("serialisable"),
        )
    }
    /// The failure (`{"kind", "g", ...}`) or None.
    #[getter]
    fn failure<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(
            py,
            &serde_json::to_value(&self.res.failure).expect("serialisable"),
        )
    }
    /// Converged with |W| of the last cycle at most `w_tol`.
    #[getter]
    fn shakes_down(&self) -> bool {
        self.res.shakes_down
    }
    /// The run's "W = 0" threshold: max(1e-12 Fs²/k, the solver's force resolution × Fs ×
    /// the slip travelled in the last cycle), in the units of W.
    #[getter]
    fn w_tol(&self) -> f64 {
        self.res.w_tol
    }
    /// The method that ran ("exact", "incremental (S steps per segment)", "large-n (...)").
    #[getter]
    fn method(&self) -> String {
        self.method.clone()
    }
    /// Why `method="auto"` chose it (None for an explicit method).
    #[getter]
    fn method_reason(&self) -> Option<String> {
        self.method_reason.clone()
    }
    /// The evolution protocol's description.
    #[getter]
    fn protocol(&self) -> &'static str {
        PROTOCOL
    }
    /// The large-N settings used (None for the dense methods).
    #[getter]
    fn large_n<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.large_n.as_ref().map(|v| json_to_py(py, v)).transpose()
    }
    /// The crack model: "first-order" or "galerkin".
    #[getter]
    fn model(&self) -> &'static str {
        self.crack_level.as_ref().map_or("first-order", |c| c.model)
    }
    /// Modes (and nodes) per crack of the higher-order model (None on the first-order model).
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.crack_level.as_ref().map(|c| &c.modes))
    }
    /// Number of nodes Σ M_j of the higher-order model (None on the first-order model).
    #[getter]
    fn nodes(&self) -> Option<usize> {
        self.crack_level.as_ref().map(|c| c.nodes)
    }
    /// The projection of the mode stiffness ("galerkin" or "moment"; None on the
    /// first-order model).
    #[getter]
    fn projection<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.crack_level.as_ref().map(|c| &c.projection))
    }
    /// Cracks where `modes="auto"` stopped at its cap (None on the first-order model).
    #[getter]
    fn modes_capped<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.crack_level.as_ref().map(|c| &c.modes_capped))
    }
    /// Per node of the higher-order model: `W`, `slip_variation`, `max_opening`, `active`,
    /// `crack` (None on the first-order model).
    #[getter]
    fn per_node<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = &self.crack_level else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("W", slice_to_py(py, &c.per_node.w))?;
        d.set_item("slip_variation", slice_to_py(py, &c.per_node.slip_variation))?;
        d.set_item("max_opening", slice_to_py(py, &c.per_node.max_opening))?;
        d.set_item("active", slice_to_py(py, &c.per_node.active))?;
        d.set_item("crack", slice_to_py(py, &c.per_node.crack))?;
        Ok(Some(d))
    }
    /// The node jumps `{"v", "w"}` at the first vertex (None on the first-order model).
    #[getter]
    fn node_state_at_g1<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.crack_level
            .as_ref()
            .map(|c| Self::jumps(py, &c.node_state_at_g1.v, &c.node_state_at_g1.w))
            .transpose()
    }
    /// Fraction of active nodes (None on the first-order model).
    #[getter]
    fn nodes_active_fraction(&self) -> Option<f64> {
        self.crack_level.as_ref().map(|c| c.nodes_active_fraction)
    }
    /// Cracks with partial slip in the steady cycle, `[{"crack", "fraction"}]` (None on
    /// the first-order model).
    #[getter]
    fn partial_slip_cracks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.crack_level.as_ref().map(|c| &c.partial_slip_cracks))
    }
    /// Cracks partly open and partly closed in the steady cycle (None on the first-order model).
    #[getter]
    fn partial_contact_cracks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.crack_level.as_ref().map(|c| &c.partial_contact_cracks))
    }
    /// Whether the steady cycle was replayed for partial slip and contact (None on the
    /// first-order model).
    #[getter]
    fn steady_cycle_replayed(&self) -> Option<bool> {
        self.crack_level.as_ref().map(|c| c.steady_cycle_replayed)
    }
    /// With `compare_models=True`: `first_order`, `galerkin`, `relative_difference` (W,
    /// W_star, beta), `definition` and `note` (the compared run not guaranteed); else None.
    #[getter]
    fn compare_models<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(py, self.compare_models.as_ref())
    }
    /// With `trace=True`: per event `g`, `dissipation` (E,) and `v`, `w`, `Q`, `P`,
    /// `state` (E, N); otherwise None.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.trace
            .as_ref()
            .map(|rows| trace_to_py(py, rows, self.n))
            .transpose()
    }

    /// Every field of the CLI's `--json` object as a dict.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let d = PyDict::new(py);
        for name in [
            "status",
            "W",
            "W_star",
            "beta",
            "cycles",
            "converged",
            "initial_ramp_used",
            "W_per_cycle",
            "W_initial",
            "state_at_g1",
            "per_crack",
            "active_margin",
            "events",
            "unverified_events",
            "unverified",
            "failure",
            "method",
            "method_reason",
            "protocol",
        ] {
            d.set_item(name, slf.getattr(name)?)?;
        }
        let r = slf.get();
        if r.crack_level.is_some() {
            for name in [
                "model",
                "projection",
                "modes",
                "nodes",
                "modes_capped",
                "per_node",
                "node_state_at_g1",
                "nodes_active_fraction",
                "partial_slip_cracks",
                "partial_contact_cracks",
                "steady_cycle_replayed",
            ] {
                d.set_item(name, slf.getattr(name)?)?;
            }
        }
        if r.compare_models.is_some() {
            d.set_item("compare_models", slf.getattr("compare_models")?)?;
        }
        if r.large_n.is_some() {
            d.set_item("large_n", slf.getattr("large_n")?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "CycleResult(status={:?}, W={}, W_star={}, beta={}, cycles={}, events={}, method={:?}, model={:?})",
            self.status(),
            show(self.res.w),
            show(self.w_star()),
            self.beta(),
            self.res.cycles,
            self.res.events,
            self.method,
            self.model()
        )
    }
}

/// `None` as Python shows it.
fn show(x: Option<f64>) -> String {
    x.map_or_else(|| "None".to_string(), |v| v.to_string())
}
