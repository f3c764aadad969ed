//! Derived quantities: per-point statistics over the starts, what "W = 0" means, the
//! empirical shakedown range of a λ grid, and the I² fit of Section 5.1.
//!
//! # W = 0
//! W counts as zero when `W ≤ W_tol`, the start's own threshold
//! [`crate::solver::cycle::CycleResult::w_tol`] (`max(W_ZERO_REL F²/k, resolution × F ×
//! Σ_j ∫|dv_j|)`, [`crate::solver::cycle::W_ZERO_REL`] = 1e-12, F the force scale of the
//! load program, k the mean self-stiffness: the library's rule, also behind
//! [`crate::solver::cycle::CycleResult::shakes_down`]; a negative W is round-off of a zero
//! W). The point's `W_tol` column is the first term. It relies on the
//! protocol cycling on while W still decays geometrically (an asymptotic approach to
//! shakedown otherwise stops at the state tolerance with a residual W proportional to
//! `tol`: measured on the fig3 realisation before that change, the largest W* of 20
//! starts below λ1 was 1.5e-9 at tol = 1e-9 and 1.4e-12 at tol = 1e-12), while a
//! dissipating steady cycle just above λ1 already has W* ≈ 1e-2.

use super::plan::{Group, Plan};
use super::point::{PointRecord, StartStatus};
use serde::Serialize;

/// Zero-dissipation tolerance `W_ZERO_REL F²/k` (module doc).
pub fn w_zero_tolerance(force_scale: f64, k: f64) -> f64 {
    crate::solver::cycle::W_ZERO_REL * force_scale * force_scale / k
}

/// Statistics of one point over its starts. W and β extremes are over converged starts;
/// the counts say how many did not converge, so none is silently dropped.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PointSummary {
    /// Starts run.
    pub starts: usize,
    /// Starts requested (the ensemble size).
    pub requested: usize,
    /// Converged starts.
    pub converged: usize,
    /// Starts that hit `max_cycles`.
    pub max_cycles: usize,
    /// Failed starts.
    pub failed: usize,
    /// Minimum W over converged starts.
    pub w_min: Option<f64>,
    /// Maximum W over converged starts.
    pub w_max: Option<f64>,
    /// W of the zero start (if it converged).
    pub w_zero_start: Option<f64>,
    /// Minimum β over converged starts.
    pub beta_min: Option<f64>,
    /// Maximum β over converged starts.
    pub beta_max: Option<f64>,
    /// Converged starts with W ≤ their own threshold (at least `w_tol`; module doc).
    pub zero_count: usize,
    /// The zero tolerance `W_ZERO_REL F²/k` of the point (module doc).
    pub w_tol: f64,
    /// Rate problems whose uniqueness was not proven (all starts).
    pub unverified_events: usize,
}

impl PointSummary {
    /// Summarise a record.
    pub fn of(plan: &Plan, rec: &PointRecord) -> Self {
        let w_tol = w_zero_tolerance(rec.force_scale, rec.k);
        let mut s = PointSummary {
            starts: rec.starts.len(),
            requested: plan.config.initial[rec.ensemble].starts,
            w_tol,
            ..Default::default()
        };
        let mut ws = Vec::new();
        let mut bs = Vec::new();
        for st in &rec.starts {
            s.unverified_events += st.unverified_events;
            match st.status {
                StartStatus::Converged => s.converged += 1,
                StartStatus::MaxCycles => s.max_cycles += 1,
                StartStatus::Failed => s.failed += 1,
            }
            if st.status == StartStatus::Converged
                && let Some(w) = st.w
            {
                ws.push(w);
                bs.push(st.beta);
                if w <= st.w_tol.map_or(w_tol, |t| t.max(w_tol)) {
                    s.zero_count += 1;
                }
                if st.zero {
                    s.w_zero_start = Some(w);
                }
            }
        }
        let min = |v: &[f64]| v.iter().copied().reduce(f64::min);
        let max = |v: &[f64]| v.iter().copied().reduce(f64::max);
        s.w_min = min(&ws);
        s.w_max = max(&ws);
        s.beta_min = min(&bs);
        s.beta_max = max(&bs);
        s
    }

    /// All requested starts ran and converged.
    pub fn complete(&self) -> bool {
        self.converged == self.requested
    }

    /// Every requested start converged with W = 0.
    pub fn all_zero(&self) -> bool {
        self.complete() && self.zero_count == self.converged
    }

    /// Every requested start converged with W > 0.
    pub fn none_zero(&self) -> bool {
        self.complete() && self.zero_count == 0
    }

    /// The steady dissipation is the same for every start: `W_max − W_min ≤ max(W_tol,
    /// 1e-9 W_max)`. Round-off leaves ~5e-16 relative where W is unique (fig3, λ ≥ 1.25)
    /// and the steady-state test ~`tol`; genuine dependence on the initial conditions
    /// fades continuously (fig3: 3e-4 relative at λ = 1.05, 8e-6 at λ = 1.2), so 1e-9
    /// sits well between the two.
    pub fn unique(&self) -> Option<bool> {
        match (self.w_min, self.w_max) {
            (Some(a), Some(b)) if self.complete() => Some(b - a <= self.w_tol.max(1e-9 * b.abs())),
            _ => None,
        }
    }
}

/// The shakedown range seen on a λ grid (one group and ensemble, points sorted by λ).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct EmpiricalBounds {
    /// Largest grid λ such that at it and at every smaller grid λ every start gave W = 0
    /// (a lower estimate of λ1 when the ensemble explores the initial conditions).
    pub lambda1: Option<f64>,
    /// Smallest grid λ such that at it and at every larger grid λ every start gave W > 0
    /// (an upper estimate of λ2).
    pub lambda2: Option<f64>,
    /// Smallest grid λ from which on W is the same for every start.
    pub lambda_unique: Option<f64>,
}

/// [`EmpiricalBounds`] of a λ-sorted list of point summaries `(λ, summary)`.
pub fn empirical_bounds(points: &[(f64, PointSummary)]) -> EmpiricalBounds {
    let mut e = EmpiricalBounds::default();
    for (l, s) in points {
        if s.all_zero() {
            e.lambda1 = Some(*l);
        } else {
            break;
        }
    }
    for (l, s) in points.iter().rev() {
        if s.none_zero() {
            e.lambda2 = Some(*l);
        } else {
            break;
        }
    }
    for (l, s) in points.iter().rev() {
        if s.unique() == Some(true) && s.none_zero() {
            e.lambda_unique = Some(*l);
        } else {
            break;
        }
    }
    e
}

/// Least-squares fit of `ρ − 1 = c I²` through the origin (Section 5.1: "the
/// proportional change is approximately proportional to I²"):
/// `c = Σ I² (ρ − 1) / Σ I⁴`, with the RMS residual. `None` without data.
pub fn fit_i2(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(i, r)| i.is_finite() && r.is_finite())
        .collect();
    if pts.is_empty() {
        return None;
    }
    let s4: f64 = pts.iter().map(|(i, _)| i.powi(4)).sum();
    if s4 <= 0.0 {
        return None;
    }
    let c = pts.iter().map(|(i, r)| i * i * (r - 1.0)).sum::<f64>() / s4;
    let rms = (pts
        .iter()
        .map(|(i, r)| (r - 1.0 - c * i * i).powi(2))
        .sum::<f64>()
        / pts.len() as f64)
        .sqrt();
    Some((c, rms))
}

/// Mean and sample standard deviation (n − 1); `None` for no data, std 0 for one value.
pub fn mean_std(x: &[f64]) -> Option<(f64, f64)> {
    if x.is_empty() {
        return None;
    }
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = if x.len() > 1 {
        x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((m, v.sqrt()))
}

/// The points of one group and ensemble with their summaries, sorted by λ.
pub fn lambda_series<'a>(
    plan: &Plan,
    records: &'a [PointRecord],
    group: usize,
    ensemble: usize,
) -> Vec<(&'a PointRecord, PointSummary)> {
    let mut v: Vec<(&PointRecord, PointSummary)> = records
        .iter()
        .filter(|r| r.group == group && r.ensemble == ensemble)
        .map(|r| (r, PointSummary::of(plan, r)))
        .collect();
    v.sort_by(|a, b| a.0.lambda.total_cmp(&b.0.lambda));
    v
}

/// W / W_uncoupled of a W value (`None` when the uncoupled W is zero to tolerance).
pub fn ratio(w: Option<f64>, rec: &PointRecord, s: &PointSummary) -> Option<f64> {
    match (w, rec.w_uncoupled) {
        (Some(w), Some(u)) if u > s.w_tol => Some(w / u),
        _ => None,
    }
}

/// The parts of a curve's description, `(axis, text)`, for the axes along which the
/// study varies (population, realisation, target I, load, friction, ensemble); texts are
/// shortened to 24 characters.
pub fn label_parts(plan: &Plan, g: &Group, ensemble: usize) -> Vec<(&'static str, String)> {
    let short = |t: String| {
        if t.chars().count() > 24 {
            let mut s: String = t.chars().take(23).collect();
            s.push('…');
            s
        } else {
            t
        }
    };
    let c = &plan.config;
    let real = plan.realisation_of(g);
    let mut parts = Vec::new();
    if c.population.len() > 1 {
        parts.push((
            "population",
            short(c.population[real.population].label_or(real.population)),
        ));
    }
    if c.sweep.realisations > 1 {
        parts.push(("realisation", format!("realisation {}", real.realisation)));
    }
    if let Some(t) = real.interaction_target
        && c.sweep.interaction.len() > 1
    {
        parts.push(("interaction", format!("I = {t}")));
    }
    if c.load.len() > 1 {
        parts.push(("load", short(c.load[g.load].label_or(g.load))));
    }
    if c.sweep.friction.len() > 1 {
        parts.push(("friction", format!("f = {}", g.friction)));
    }
    if c.initial.len() > 1 {
        parts.push(("ensemble", short(c.initial[ensemble].label_or(ensemble))));
    }
    parts
}

/// Description of a group (all varying axes but the ensemble), e.g. `realisation 2, f = 0.6`.
pub fn group_label(plan: &Plan, g: &Group) -> String {
    let parts: Vec<String> = label_parts(plan, g, 0)
        .into_iter()
        .filter(|(k, _)| *k != "ensemble")
        .map(|(_, t)| t)
        .collect();
    parts.join(", ")
}

/// Description of a group and ensemble.
pub fn curve_label(plan: &Plan, g: &Group, ensemble: usize) -> String {
    let parts: Vec<String> = label_parts(plan, g, ensemble)
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    parts.join(", ")
}

/// Labels for several curves `(group, ensemble)` that keep only the parts that differ
/// between them; the parts they share are returned separately (for a title).
pub fn distinct_labels(plan: &Plan, curves: &[(usize, usize)]) -> (Vec<String>, String) {
    let parts: Vec<Vec<(&'static str, String)>> = curves
        .iter()
        .map(|&(g, e)| label_parts(plan, &plan.groups[g], e))
        .collect();
    let varies = |k: &str| {
        let vals: Vec<&String> = parts
            .iter()
            .filter_map(|p| p.iter().find(|(kk, _)| *kk == k).map(|(_, t)| t))
            .collect();
        vals.windows(2).any(|w| w[0] != w[1])
    };
    let labels = parts
        .iter()
        .map(|p| {
            p.iter()
                .filter(|(k, _)| varies(k))
                .map(|(_, t)| t.clone())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    let shared = parts
        .first()
        .map(|p| {
            p.iter()
                .filter(|(k, _)| !varies(k))
                .map(|(_, t)| t.clone())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default();
    (labels, shared)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn i2_fit_recovers_a_quadratic() {
        let pts: Vec<(f64, f64)> = [0.1, 0.2, 0.3].iter().map(|i| (*i, 1.0 + 0.5 * i * i)).collect();
        let (c, rms) = fit_i2(&pts).unwrap();
        assert!((c - 0.5).abs() < 1e-12 && rms < 1e-14, "{c} {rms}");
        assert!(fit_i2(&[]).is_none());
        let (m, s) = mean_std(&[1.0, 3.0]).unwrap();
        assert!((m - 2.0).abs() < 1e-15 && (s - 2f64.sqrt()).abs() < 1e-15);
    }
}
