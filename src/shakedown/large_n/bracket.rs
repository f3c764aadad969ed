//! The certified bracket of the large-N λ2: a repaired admissible slip (lower end) and a
//! weak-duality bound from multipliers made exactly stationary (upper end).

use super::*;

/// Largest λ ≥ 0 at which the slips `v` are admissible given the full forces
/// `kv = K v` (`[Q; P]` contributions, length 2N): `None` if `v` is not admissible even
/// at λ = 0 (to 1e-9 of the force scale), `Some(∞)` if no constraint limits λ.
pub(crate) fn admissible_lambda(d: &LpData, kv: &[f64]) -> Option<f64> {
    let n = d.n;
    let mut hi = f64::INFINITY;
    let tol = 1e-9 * d.fscale();
    for j in 0..n {
        for t in 0..3 {
            let (h, gc) = d.row(j, t, Some(kv)); // gc: worst of g = ±1
            if h < -tol {
                return None;
            }
            if gc > 0.0 {
                hi = hi.min(h.max(0.0) / gc);
            }
        }
    }
    Some(hi)
}

/// The operator evaluations of the iteration and its certificates: `K x` exactly (the
/// model's direct sums) and approximately (FMM; used only between exact evaluations), and
/// the same for `Kᵀ` (the dual certificate's stationarity is `(Kᵀ u)_v = 0`).
pub(crate) struct Ops<'a> {
    pub(crate) apply: &'a dyn Fn(&[f64]) -> Vec<f64>,
    pub(crate) approx: &'a dyn Fn(&[f64]) -> Vec<f64>,
    pub(crate) apply_t: &'a dyn Fn(&[f64]) -> Vec<f64>,
    pub(crate) approx_t: &'a dyn Fn(&[f64]) -> Vec<f64>,
}

/// Jacobi sweeps per outer round of [`dual_upper_bound`] at most.
pub(crate) const DUAL_INNER_MAX: usize = 400;

/// Outer (exact-residual) rounds of [`dual_upper_bound`] at most.
pub(crate) const DUAL_OUTER_MAX: usize = 8;

/// Relative stationarity residual `‖(Kᵀ u)_v‖∞ / (k ‖u‖∞)` at which the dual is accepted as
/// exactly feasible (a few hundred ulps of the sums).
pub const DUAL_RESIDUAL_TOL: f64 = 1e-12;

/// A weak-duality upper bound of the model's λ2.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DualBound {
    pub(crate) upper: f64,
    pub(crate) residual: f64,
}

/// Upper bound of λ2 by weak duality (Eq. of the module doc, *Certified bracket*): from
/// multipliers `z ≥ 0` of the 3N node rows (any source), the nearest `y ≥ 0` with exact
/// stationarity `(Kᵀ u(y))_v = 0` is built, `u_Q,j = Σ_t c_Q,t y_jt`, `u_P,j = Σ_t c_P,t y_jt`;
/// then every admissible `(v, λ ≥ 0)` satisfies `0 ≤ Σ_r y_r (h_r − λ g_r) + (Kᵀ u)_v · v`,
/// so `λ2 ≤ Σ y h / Σ y g`. The correction `Δ_j` adds to the forward row (`Δ > 0`) or the
/// backward row (`Δ < 0`) of node `j`, so `u_Q += Δ`, `u_P += f |Δ|`; it solves
/// `(Kᵀ u(Δ))_v = 0` by defect correction: the residual with `ops.apply_t` (the model's operator,
/// direct sums), then Jacobi sweeps on the diagonal `k_jj` with `ops.approx_t` (the FMM; may be
/// `exact`). `None` when the sweeps do not reach [`DUAL_RESIDUAL_TOL`] or `Σ y g ≤ 0`.
pub(crate) fn dual_upper_bound(d: &LpData, z: &[f64], ops: &Ops) -> Option<DualBound> {
    let (yh, yg, residual) = stationary_dual_sums(d, z, None, ops)?;
    (yg > 0.0 && yh.is_finite()).then(|| DualBound {
        upper: yh / yg,
        residual,
    })
}

/// The defect correction of [`dual_upper_bound`], shared with the node LPs of λ1: `y` from
/// `z` (clamped to `y ≥ 0`, except rows 0 and 1 of node `free`, equalities of a node LP that
/// keep their sign) corrected to exact stationarity, and the weak-duality sums
/// `(Σ y h, Σ y g, residual)`. `None` when the residual does not reach [`DUAL_RESIDUAL_TOL`]
/// or a sweep is not finite.
pub(crate) fn stationary_dual_sums(
    d: &LpData,
    z: &[f64],
    free: Option<usize>,
    ops: &Ops,
) -> Option<(f64, f64, f64)> {
    let (exact, approx) = (ops.apply_t, ops.approx_t);
    let n = d.n;
    let diag: Vec<f64> = (0..n).map(|j| d.diag(j)).collect();
    let y_of = |delta: &[f64]| -> Vec<f64> {
        let mut y: Vec<f64> = z
            .iter()
            .enumerate()
            .map(|(r, v)| {
                if free == Some(r / 3) && r % 3 < 2 {
                    *v
                } else {
                    v.max(0.0)
                }
            })
            .collect();
        for (j, &dj) in delta.iter().enumerate() {
            y[3 * j] += (-dj).max(0.0);
            y[3 * j + 1] += dj.max(0.0);
        }
        y
    };
    let u_of = |y: &[f64]| d.dual_forces(y, 0..n);
    let norm = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut delta = vec![0.0; n];
    let mut residual = f64::INFINITY;
    for round in 0..=DUAL_OUTER_MAX {
        let u = u_of(&y_of(&delta));
        let scale = (d.k * norm(&u)).max(f64::MIN_POSITIVE);
        let rho = exact(&u);
        residual = norm(&rho[..n]) / scale;
        if residual <= DUAL_RESIDUAL_TOL || round == DUAL_OUTER_MAX {
            break;
        }
        // Target of the approximate operator: its value now minus the exact defect.
        let base = approx(&u);
        let target: Vec<f64> = (0..n).map(|j| base[j] - rho[j]).collect();
        let goal = 1e-3 * norm(&rho[..n]);
        let mut trial = delta.clone();
        for _ in 0..DUAL_INNER_MAX {
            let r = approx(&u_of(&y_of(&trial)));
            let mut worst = 0.0f64;
            for j in 0..n {
                let e = r[j] - target[j];
                worst = worst.max(e.abs());
                trial[j] -= e / diag[j];
            }
            if !worst.is_finite() {
                return None;
            }
            if worst <= goal {
                break;
            }
        }
        delta = trial;
    }
    if residual > DUAL_RESIDUAL_TOL {
        return None;
    }
    let y = y_of(&delta);
    let (mut yh, mut yg) = (0.0, 0.0);
    for j in 0..n {
        for t in 0..3 {
            let (h, g) = d.row(j, t, None);
            yh += y[3 * j + t] * h;
            yg += y[3 * j + t] * g;
        }
    }
    Some((yh, yg, residual))
}

/// The largest admissible λ on the segment `v_θ = θ v + (1 − θ) v_c`, `θ ∈ [0, 1]`, given
/// `kv = K v`, `kc = K v_c` (`K v_θ` is the same combination, no further operator
/// evaluation): `(λ, θ)`. The admissible set of `(v, λ)` is convex, so `λ_adm(v_θ)` is
/// concave in θ (−∞ where inadmissible, an interval containing θ = 0 when `v_c` is
/// admissible); golden-section search to 1e-12 in θ. A slip `v` whose rows are violated
/// by the far-field lag is thereby pulled towards an admissible `v_c` just enough:
/// the loss in λ is about (violation / margin of `v_c`) × λ.
pub(crate) fn admissible_on_segment(d: &LpData, kv: &[f64], kc: &[f64]) -> Option<(f64, f64)> {
    let at = |theta: f64| -> f64 {
        let kt: Vec<f64> = kv
            .iter()
            .zip(kc)
            .map(|(a, c)| theta * a + (1.0 - theta) * c)
            .collect();
        admissible_lambda(d, &kt).unwrap_or(f64::NEG_INFINITY)
    };
    let (f0, f1) = (at(0.0), at(1.0));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut y1, mut y2) = (at(x1), at(x2));
    while hi - lo > 1e-12 {
        // With −∞ on both probes the feasible interval lies left of x1.
        if y1 >= y2 {
            hi = x2;
            x2 = x1;
            y2 = y1;
            x1 = hi - g * (hi - lo);
            y1 = at(x1);
        } else {
            lo = x1;
            x1 = x2;
            y1 = y2;
            x2 = lo + g * (hi - lo);
            y2 = at(x2);
        }
    }
    [(f0, 0.0), (f1, 1.0), (y1, x1), (y2, x2)]
        .into_iter()
        .filter(|e| e.0 > f64::NEG_INFINITY)
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// Jacobi sweeps of [`repair_slip`] at most.
pub(crate) const REPAIR_SWEEPS: usize = 30;

/// Exact evaluations between the sweeps of [`repair_slip`] at most (each removes the
/// FMM error of the increments before it).
pub(crate) const REPAIR_EXACT_ROUNDS: usize = 4;

/// A friction band narrower than `−BAND_ROUNDING ×` force scale is empty; above, a
/// negative width is the rounding of the node that sets the repair's λ (its band has zero
/// width there), and the node is centred in it. A few hundred ulps of the forces.
pub(crate) const BAND_ROUNDING: f64 = 1e-12;

/// Repair of an LP slip whose rows are violated by the far-field lag: Jacobi sweeps, each
/// moving every violated node's own slip (which shifts its `Q` by `k_jj δ` and leaves its
/// `P`, `D_jj = 0`) back inside its friction band at `lambda` (lowered, per sweep, to where
/// no band is empty), with the exact operator `apply` between sweeps; the segment search
/// of [`Lower`] then finds the admissible λ. Returns `(v, K [v; 0])`.
pub(crate) fn repair_slip(d: &LpData, v: &[f64], kv: &[f64], lambda: f64, ops: &Ops) -> (Vec<f64>, Vec<f64>) {
    let (apply, approx) = (ops.apply, ops.approx);
    let n = d.n;
    let tau_max = 1e-9 * d.fscale();
    let band_tol = BAND_ROUNDING * d.fscale();
    let mut x = vec![0.0; 2 * n];
    x[..n].copy_from_slice(v);
    let mut kv = kv.to_vec();
    // Between sweeps `K x ≈ K x_ref + approx(x − x_ref)` with `x_ref` the last exact
    // evaluation (the FMM error then scales with the small correction only); one exact
    // evaluation when the sweeps stop and, if that moved the forces, a second round.
    let mut x_ref = x.clone();
    let mut kv_ref = kv.clone();
    let mut exact_rounds = 0;
    for _ in 0..REPAIR_SWEEPS {
        // Repair at the largest λ ≤ `lambda` at which every band is non-empty and every
        // node closed with the current forces (a critical node's band has zero width at
        // the LP optimum, so the lag alone can empty it at `lambda`).
        let mut lambda = lambda;
        for j in 0..n {
            let h = |t: usize| d.row(j, t, Some(&kv));
            let ((h0, g0), (h1, g1), (h2, g2)) = (h(0), h(1), h(2));
            if g0 + g1 > 0.0 {
                lambda = lambda.min((h0 + h1).max(0.0) / (g0 + g1));
            }
            if g2 > 0.0 {
                lambda = lambda.min(h2.max(0.0) / g2);
            }
        }
        let mut moved = false;
        for (j, xj) in x.iter_mut().enumerate().take(n) {
            let k = d.diag(j);
            let s: [f64; 2] = std::array::from_fn(|t| {
                let (h, g) = d.row(j, t, Some(&kv));
                h - lambda * g
            });
            let width = s[0] + s[1];
            if (s[0] >= 0.0 && s[1] >= 0.0) || width < -band_tol || k <= 0.0 {
                continue;
            }
            // Row 0 is fP − Q (falls by k δ), row 1 fP + Q (rises by k δ). A band of
            // width within rounding of zero gets the node at its centre.
            let tau = (0.5 * width).min(tau_max);
            let delta = if s[0] < tau {
                (s[0] - tau) / k
            } else {
                (tau - s[1]) / k
            };
            *xj += delta;
            moved = true;
        }
        if !moved {
            if x == x_ref || exact_rounds == REPAIR_EXACT_ROUNDS {
                break;
            }
            kv = apply(&x);
            exact_rounds += 1;
            x_ref.clone_from(&x);
            kv_ref.clone_from(&kv);
            continue;
        }
        let dx: Vec<f64> = x.iter().zip(&x_ref).map(|(a, b)| a - b).collect();
        kv = approx(&dx).iter().zip(&kv_ref).map(|(a, b)| a + b).collect();
    }
    if x != x_ref {
        kv = apply(&x);
    }
    x.truncate(n);
    (x, kv)
}

/// The best certified lower bound of λ2 so far: `λ_adm(v)` of the best slip found on the
/// segments from the previous best (initially `v = 0`) and from `v = 0` to each LP's slip.
pub(crate) struct Lower {
    pub(crate) lambda: Option<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) kv: Vec<f64>,
}

impl Lower {
    pub(crate) fn new(n: usize) -> Lower {
        Lower {
            lambda: None,
            v: vec![0.0; n],
            kv: vec![0.0; 2 * n],
        }
    }

    /// Offer the slip `v` with `kv = K [v; 0]` from an LP at `lambda`: first repaired
    /// ([`repair_slip`]), then the segments are searched.
    pub(crate) fn offer(&mut self, d: &LpData, (v, kv): (&[f64], &[f64]), lambda: f64, ops: &Ops) {
        let (vr, kvr) = repair_slip(d, v, kv, lambda, ops);
        self.update(d, &vr, &kvr);
    }

    /// Offer the slip `v` with `kv = K [v; 0]`.
    pub(crate) fn update(&mut self, d: &LpData, v: &[f64], kv: &[f64]) {
        let zero = vec![0.0; kv.len()];
        let mut best: Option<(f64, f64, bool)> = None;
        // Until a first slip is accepted the best one is v = 0: one segment suffices.
        for from_best in [true, false].into_iter().filter(|&b| !b || self.lambda.is_some()) {
            let kc = if from_best { &self.kv } else { &zero };
            if let Some((l, theta)) = admissible_on_segment(d, kv, kc)
                && best.is_none_or(|b| l > b.0)
            {
                best = Some((l, theta, from_best));
            }
        }
        let Some((l, theta, from_best)) = best else { return };
        if self.lambda.is_some_and(|b| l <= b) {
            return;
        }
        let mix = |a: &[f64], c: &[f64], keep: bool| -> Vec<f64> {
            a.iter()
                .zip(c)
                .map(|(x, y)| theta * x + if keep { (1.0 - theta) * y } else { 0.0 })
                .collect()
        };
        self.v = mix(v, &self.v, from_best);
        self.kv = mix(kv, &self.kv, from_best);
        self.lambda = Some(l);
    }
}

/// The node with the smallest normal force `min_g P_j(g)` if it is at most 1e-9 of the
/// force scale (the bound is then separation-limited).
pub(crate) fn separation_node(d: &LpData, lambda: f64, kv: &[f64]) -> Option<usize> {
    let n = d.n;
    let tol = 1e-9 * d.fscale();
    (0..n)
        .map(|j| (j, d.f0[n + j] + kv[n + j] - lambda * d.f1[n + j].abs()))
        .filter(|&(_, p)| p <= tol)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// Relative distance, in bracket widths, from the best upper end within which a new
/// lower end makes the upper end worth evaluating (module doc, *Certified bracket*).
pub const CERTIFY_WINDOW: f64 = 10.0;

/// Offer an LP's slip (with `kv = K x`) to the lower end of the bracket and, with
/// `gap > 0`, its multipliers to the upper end (the smallest bound is kept) when there is
/// none yet, when the lower end is within [`CERTIFY_WINDOW`] gaps of it (the bracket may
/// close), or when `force` (it was skipped at the previous LP: an upper end that is
/// loose by more than the window is thereby still tightened every other LP). Skipping
/// is performance only: it delays the stop by an LP at most and cannot make a bound
/// wrong. Returns whether the upper end was evaluated.
pub(crate) fn enter_bracket(
    d: &LpData,
    (sol, kv): (&LpSolution, &[f64]),
    (gap, force): (f64, bool),
    lower: &mut Lower,
    res: &mut Lambda2Result,
    ops: &Ops,
) -> bool {
    lower.offer(d, (&sol.x[..d.n], kv), sol.lambda, ops);
    let near = |u: f64| {
        lower
            .lambda
            .is_some_and(|l| l >= (1.0 - CERTIFY_WINDOW * gap) * u)
    };
    let upper = gap > 0.0 && (force || res.lambda_upper.is_none_or(near));
    if upper
        && let Some(b) = dual_upper_bound(d, &sol.z, ops)
        && res.lambda_upper.is_none_or(|u| b.upper < u)
    {
        res.lambda_upper = Some(b.upper);
        res.dual_residual = Some(b.residual);
    }
    upper
}
