//! The exact evolution of one node over an implicit step in a linear environment
//! ([`node_step`]), the building block of the large-N Gauss–Seidel sweeps (module doc of
//! [`crate::large_n`]). Cost O(1) per call.

/// A node's own law: diagonal stiffness `k` (`A_jj = C_jj = k`, Eq. 34) and friction `f ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeLaw {
    /// Diagonal stiffness `k > 0`.
    pub k: f64,
    /// Friction coefficient `f ≥ 0`.
    pub friction: f64,
}

/// The environment of a node over a step: `q̃, p̃` (the node's forces without its own
/// diagonal term) at the step start and end, taken linear in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeEnv {
    /// `q̃` at the start and the end of the step.
    pub q: [f64; 2],
    /// `p̃` at the start and the end of the step.
    pub p: [f64; 2],
}

/// What [`node_step`] did over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeStep {
    /// Slip at the step end.
    pub v: f64,
    /// Opening at the step end.
    pub w: f64,
    /// Frictional dissipation `∫ f P |dv|` of the step (Eq. 12).
    pub dissipation: f64,
    /// Slip total variation `∫ |dv|` of the step.
    pub slip_variation: f64,
    /// True if the node is open (`p̃ < 0`) somewhere in the step.
    pub opened: bool,
}

/// The exact evolution of one node over a step with a linear environment (module doc).
///
/// Node forces `Q = q̃(t) + k v`, `P = p̃(t) + k w`, `t ∈ [0, 1]`, with
/// `q̃(t) = qa + t (qb − qa)`, `p̃(t) = pa + t (pb − pa)` (`env`), slip `va` at `t = 0`,
/// laws (15)–(20). A start state slightly outside the friction cone (round-off, solver
/// tolerance) is projected onto it first without dissipation (that projection counts in
/// the slip variation). A friction coefficient so large that `f P` overflows means
/// "always stick".
pub fn node_step(law: NodeLaw, va: f64, env: NodeEnv) -> NodeStep {
    let (k, f) = (law.k, law.friction);
    let ([qa, qb], [pa, pb]) = (env.q, env.p);
    let (dq, dp) = (qb - qa, pb - pa);
    let q_at = |t: f64| qa + t * dq;
    let p_at = |t: f64| pa + t * dp;
    // Pieces of constant sign of p̃.
    let mut cuts = [0.0, 1.0, 1.0];
    let mut np = 1;
    if (pa > 0.0 && pb < 0.0) || (pa < 0.0 && pb > 0.0) {
        cuts[1] = (pa / (pa - pb)).clamp(0.0, 1.0);
        np = 2;
    }
    let mut v = va;
    let mut diss = 0.0;
    let mut tv = 0.0;
    let mut opened = false;
    for piece in 0..np {
        let (t1, t2) = (cuts[piece], cuts[piece + 1]);
        if t2 <= t1 {
            continue; // empty piece (p̃ changes sign exactly at an end)
        }
        if p_at(0.5 * (t1 + t2)) < 0.0 {
            // Open: Q = 0.
            opened = true;
            let v2 = -q_at(t2) / k;
            tv += (v2 - v).abs();
            v = v2;
            continue;
        }
        if f == 0.0 {
            let v2 = -q_at(t2) / k;
            tv += (v2 - v).abs();
            v = v2;
            continue;
        }
        let p1 = p_at(t1).max(0.0);
        let q1 = q_at(t1) + k * v;
        // φ+ = Q + fP ≥ 0 (forward slip when 0), φ− = fP − Q ≥ 0 (backward slip).
        if !(f * pa.abs().max(pb.abs())).is_finite() {
            continue; // f P overflows: the node sticks through the piece
        }
        let cone = f * p1;
        let (mut fp1, mut fm1) = (q1 + cone, cone - q1);
        if fp1 < 0.0 {
            let v1 = (-cone - q_at(t1)) / k;
            tv += (v1 - v).abs();
            v = v1;
            fp1 = 0.0;
            fm1 = 2.0 * cone;
        } else if fm1 < 0.0 {
            let v1 = (cone - q_at(t1)) / k;
            tv += (v1 - v).abs();
            v = v1;
            fm1 = 0.0;
            fp1 = 2.0 * cone;
        }
        let (sp, sm) = (dq + f * dp, f * dp - dq);
        // Earliest t* in [t1, t2) where a cone side is reached while moving outwards.
        let hit = |phi: f64, slope: f64| -> Option<f64> {
            if slope < 0.0 {
                let t = t1 + phi / -slope;
                (t < t2).then_some(t)
            } else {
                None
            }
        };
        let (hp, hm) = (hit(fp1, sp), hit(fm1, sm));
        let (ts, forward) = match (hp, hm) {
            (Some(a), Some(b)) => {
                if a <= b {
                    (a, true)
                } else {
                    (b, false)
                }
            }
            (Some(a), None) => (a, true),
            (None, Some(b)) => (b, false),
            (None, None) => continue, // stick through the piece
        };
        let p_s = p_at(ts).max(0.0);
        let p_2 = p_at(t2).max(0.0);
        let v2 = if forward {
            (-f * p_2 - q_at(t2)) / k
        } else {
            (f * p_2 - q_at(t2)) / k
        };
        diss += f * (v2 - v).abs() * 0.5 * (p_s + p_2);
        tv += (v2 - v).abs();
        v = v2;
    }
    NodeStep {
        v,
        w: (-pb / k).max(0.0),
        dissipation: diss,
        slip_variation: tv,
        opened,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Return mapping with many tiny backward-Euler steps: the reference evolution of one
    /// node in a linear environment (first-order accurate in the substep).
    #[allow(clippy::too_many_arguments)]
    fn fine(k: f64, f: f64, va: f64, qa: f64, pa: f64, qb: f64, pb: f64, m: usize) -> (f64, f64) {
        let (mut v, mut diss) = (va, 0.0);
        let mut p_prev = (pa + k * (-pa / k).max(0.0)).max(0.0);
        for s in 1..=m {
            let t = s as f64 / m as f64;
            let (q, p) = (qa + t * (qb - qa), pa + t * (pb - pa));
            let pp = p.max(0.0);
            let qt = q + k * v;
            let v_new = if qt.abs() <= f * pp {
                v
            } else {
                v - (qt - (f * pp).copysign(qt)) / k
            };
            diss += f * 0.5 * (p_prev + pp) * (v_new - v).abs();
            v = v_new;
            p_prev = pp;
        }
        (v, diss)
    }

    /// The closed-form single-node step equals a fine return-mapping integration, and is
    /// exactly additive: two half steps of the same linear environment give the same
    /// state and dissipation as one step.
    #[test]
    fn node_step_is_exact_and_additive() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let k = 1.3;
        for case in 0..3000 {
            let f = if case % 10 == 0 {
                0.0
            } else {
                rng.random_range(0.05..1.0)
            };
            let (pa, pb): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let (qa, qb): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            // A start state inside the cone (or open).
            let pa_c = pa.max(0.0);
            let va = if pa < 0.0 {
                -qa / k
            } else {
                (rng.random_range(-1.0..1.0) * f * pa_c - qa) / k
            };
            let law = NodeLaw { k, friction: f };
            let step = |va: f64, q: [f64; 2], p: [f64; 2]| {
                let s = node_step(law, va, NodeEnv { q, p });
                (s.v, s.w, s.dissipation, s.slip_variation)
            };
            let (v1, w1, d1, tv1) = step(va, [qa, qb], [pa, pb]);
            let (qm, pm) = (0.5 * (qa + qb), 0.5 * (pa + pb));
            let (vh, _, dh, tvh) = step(va, [qa, qm], [pa, pm]);
            let (v2, w2, d2, tv2) = step(vh, [qm, qb], [pm, pb]);
            assert!(
                (tv1 - (tvh + tv2)).abs() < 1e-12,
                "case {case}: slip variation not additive"
            );
            assert!(tv1 >= (v1 - va).abs() - 1e-15);
            assert!((v1 - v2).abs() < 1e-12, "case {case}: {v1} vs {v2}");
            assert!(
                (w1 - w2).abs() < 1e-15 && (d1 - (dh + d2)).abs() < 1e-12,
                "case {case}"
            );
            let (vf, df) = fine(k, f, va, qa, pa, qb, pb, 20_000);
            assert!((v1 - vf).abs() < 2e-4, "case {case}: {v1} vs fine {vf}");
            assert!((d1 - df).abs() < 2e-4, "case {case}: {d1} vs fine {df}");
            assert!(d1 >= 0.0 && (w1 - (-pb / k).max(0.0)).abs() < 1e-15);
        }
    }
}
