//! Appendix A, Eq. (44) (with the errata's extension) against an independent exact
//! single-node solver: every branch, its boundaries and degenerate inputs, continuity, a
//! third fine-step return-mapping integration, the solver's event positions, independence
//! of the steady state from the history, and input errors.
//!
//! Tolerance of the Eq. (44) ↔ solver comparison: both are exact rational computations
//! (the solver finds each state change as the zero of a linear function and integrates
//! `−∫Q dv = −Q(mid) Δv` exactly on each linear piece; Eq. 44 is a closed-form rational
//! function). They differ only by round-off, a few ulps per operation times the
//! conditioning `E / W`, where `E = f F² / k` is the natural energy scale: with branches
//! sampled at least 1e-3 (relative) away from their boundaries, `E/W ≲ 1e4`, so the
//! expected difference is ≲ 1e-12 and 1e-10 relative leaves a wide margin while still
//! failing on any wrong term (a wrong branch or factor is an O(1) difference). For the
//! zero branches Eq. (44) is exactly 0 and the solver must give ≤ 1e-14 E.

use approx::assert_relative_eq;
use crackdamp::solver::NodeState;
use crackdamp::uncoupled::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

#[derive(Debug, Clone, Copy)]
struct Case {
    f: f64,
    k: f64,
    q0: f64,
    p0: f64,
    p1: f64,
    q1: f64,
    v0: f64,
}

impl Case {
    fn node(&self) -> SingleNode {
        SingleNode {
            k: self.k,
            f: self.f,
            q0: self.q0,
            q1: self.q1,
            p0: self.p0,
            p1: self.p1,
            v0: self.v0,
        }
    }
    fn eq44(&self) -> Eq44 {
        eq44_detail(self.f, self.k, self.p0, self.p1, self.q1).unwrap()
    }
    fn solve(&self) -> SingleNodeResult {
        let r = single_node(&self.node(), &SingleNodeSettings::default()).unwrap();
        assert_eq!(r.status, SingleNodeStatus::Converged, "{self:?}: {r:?}");
        r
    }
    /// Natural energy scale `f F² / k` (F the largest force amplitude).
    fn energy_scale(&self) -> f64 {
        let fmax = self.p0.abs().max(self.p1.abs()).max(self.q1.abs());
        self.f.max(1e-300) * fmax * fmax / self.k
    }
}

fn sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random_bool(0.5) { 1.0 } else { -1.0 }
}

/// Mean shear (zero half of the time) and initial slip (zero, admissible, or arbitrary and
/// usually inadmissible so that the ramp is exercised).
fn add_history(rng: &mut ChaCha8Rng, c: &mut Case, scale: f64) {
    c.q0 = if rng.random_bool(0.5) {
        0.0
    } else {
        rng.random_range(-3.0..3.0) * scale
    };
    c.v0 = match rng.random_range(0..3) {
        0 => 0.0,
        1 if c.p0 >= 0.0 => {
            // admissible: |Q0 + k v0| ≤ f P0
            let lim = c.f * c.p0;
            (rng.random_range(-1.0..=1.0) * lim - c.q0) / c.k
        }
        _ => rng.random_range(-5.0..5.0) * scale / c.k,
    };
}

/// A case strictly inside `target` (at least 1e-3 relative from its boundaries).
fn sample_in(rng: &mut ChaCha8Rng, target: Branch) -> Case {
    let f = rng.random_range(0.05..1.5);
    let k = 10f64.powf(rng.random_range(-1.0..1.0));
    let scale = 10f64.powf(rng.random_range(-1.0..1.0));
    let (p0, b, a) = match target {
        Branch::ShakedownClosed | Branch::SlipClosed => {
            let p0 = scale;
            let b = p0 * rng.random_range(0.0..0.999);
            let a = if target == Branch::ShakedownClosed {
                f * p0 * rng.random_range(0.0..0.999)
            } else {
                f * p0 * rng.random_range(1.001..4.0)
            };
            (p0, b, a)
        }
        Branch::StickSeparating | Branch::SlipSeparating => {
            let b = scale;
            let p0 = b * rng.random_range(-0.999..0.999);
            let a = if target == Branch::StickSeparating {
                f * b * rng.random_range(0.0..0.999)
            } else {
                f * b * rng.random_range(1.001..4.0)
            };
            (p0, b, a)
        }
        Branch::AlwaysOpen => {
            let b = scale * rng.random_range(0.0..1.0);
            (
                -b - scale * rng.random_range(0.0..1.0),
                b,
                scale * rng.random_range(0.0..3.0),
            )
        }
    };
    let mut c = Case {
        f,
        k,
        q0: 0.0,
        p0,
        p1: sign(rng) * b,
        q1: sign(rng) * a,
        v0: 0.0,
    };
    add_history(rng, &mut c, scale);
    assert_eq!(c.eq44().branch, target, "{c:?}");
    c
}

/// Eq. (44) equals the exact solver in all four branches and the always-open case:
/// 300 cases per branch (1500 in all), with and without Q0 and v0, both signs of P1, Q1.
#[test]
fn eq44_equals_exact_solver_in_every_branch() {
    let mut rng = ChaCha8Rng::seed_from_u64(44);
    let mut max_rel: HashMap<Branch, f64> = HashMap::new();
    let mut max_zero = 0.0f64;
    let (mut ramps, mut with_q0, mut with_v0, mut neg_p1, mut neg_q1) = (0, 0, 0, 0, 0);
    for target in Branch::ALL {
        for _ in 0..300 {
            let c = sample_in(&mut rng, target);
            let e = c.eq44();
            let r = c.solve();
            ramps += usize::from(r.ramp_used);
            with_q0 += usize::from(c.q0 != 0.0);
            with_v0 += usize::from(c.v0 != 0.0 && !r.ramp_used);
            neg_p1 += usize::from(c.p1 < 0.0);
            neg_q1 += usize::from(c.q1 < 0.0);
            assert!(r.w_cycle >= 0.0, "{c:?}: {}", r.w_cycle);
            if target.slips() {
                assert!(e.w > 0.0, "{c:?}");
                let rel = (r.w_cycle - e.w).abs() / e.w;
                assert!(
                    rel <= 1e-10,
                    "{target:?} {c:?}: eq44 {} solver {} rel {rel:e}",
                    e.w,
                    r.w_cycle
                );
                let m = max_rel.entry(target).or_insert(0.0);
                *m = m.max(rel);
            } else {
                assert!(e.w == 0.0);
                let z = r.w_cycle / c.energy_scale();
                assert!(
                    z <= 1e-14,
                    "{target:?} {c:?}: solver {} (E-relative {z:e})",
                    r.w_cycle
                );
                max_zero = max_zero.max(z);
            }
        }
    }
    eprintln!(
        "eq44 vs solver: max rel diff {max_rel:?}; zero branches max W/E {max_zero:e}; ramps {ramps}, \
         Q0≠0 {with_q0}, admissible v0≠0 {with_v0}, P1<0 {neg_p1}, Q1<0 {neg_q1} (of 1500)"
    );
    assert!(ramps > 100 && with_q0 > 500 && with_v0 > 100 && neg_p1 > 500 && neg_q1 > 500);
}

/// Unbiased uniform sampling (no margins from the boundaries): every branch is hit a good
/// number of times, W ≥ 0, and Eq. (44) still matches the solver with an error budget
/// `1e-10 W + 1e-13 E` (the absolute part covers draws close to a boundary, where W is a
/// small difference of O(E) terms).
#[test]
fn unbiased_sample_hits_every_branch_and_agrees() {
    let mut rng = ChaCha8Rng::seed_from_u64(2011);
    let mut hits: HashMap<Branch, usize> = HashMap::new();
    let mut max_rel = 0.0f64;
    for _ in 0..2000 {
        let mut c = Case {
            f: rng.random_range(0.0..1.2),
            k: 10f64.powf(rng.random_range(-1.0..1.0)),
            q0: 0.0,
            p0: rng.random_range(-1.5..2.0),
            p1: rng.random_range(-2.0..2.0),
            q1: rng.random_range(-2.0..2.0),
            v0: 0.0,
        };
        add_history(&mut rng, &mut c, 1.0);
        let e = c.eq44();
        *hits.entry(e.branch).or_insert(0) += 1;
        assert!(e.w >= 0.0 && e.w.is_finite());
        let r = c.solve();
        let err = (r.w_cycle - e.w).abs();
        assert!(
            err <= 1e-10 * e.w + 1e-13 * c.energy_scale(),
            "{c:?}: eq44 {} solver {}",
            e.w,
            r.w_cycle
        );
        if e.w > 1e-6 * c.energy_scale() {
            max_rel = max_rel.max(err / e.w);
        }
    }
    eprintln!("unbiased branch hits {hits:?}; max rel diff (W > 1e-6 E) {max_rel:e}");
    for b in Branch::ALL {
        assert!(
            hits.get(&b).copied().unwrap_or(0) >= 100,
            "branch {b:?} hit only {:?} times",
            hits.get(&b)
        );
    }
}

/// Exact boundaries and degenerate inputs: no NaN, the named branch, and agreement with the
/// solver (which knows nothing of the branches).
#[test]
fn boundaries_and_degenerate_inputs() {
    // (f, p0, p1, q1, expected branch); all values are exactly representable so the
    // equalities hold exactly.
    let cases = [
        (0.5, 2.0, 1.5, 1.0, Branch::ShakedownClosed), // |Q1| = f P0
        (0.5, 2.0, -1.5, -1.0, Branch::ShakedownClosed),
        (0.5, 1.0, 1.0, 0.8, Branch::SlipSeparating), // |P1| = P0, slips
        (0.5, 1.0, -1.0, 0.5, Branch::StickSeparating), // |P1| = P0 and |Q1| = f|P1|
        (0.5, 0.5, 2.0, 1.0, Branch::StickSeparating), // |Q1| = f|P1| > f P0
        (0.5, -1.0, 1.0, 3.0, Branch::AlwaysOpen),    // P0 + |P1| = 0
        (0.5, 0.0, 0.0, 3.0, Branch::AlwaysOpen),     // P ≡ 0
        (0.5, 0.0, 1.0, 3.0, Branch::SlipSeparating), // P0 = 0
        (0.5, 0.0, -1.0, 0.25, Branch::StickSeparating),
        (0.5, 1.0, 0.0, 3.0, Branch::SlipClosed),      // P1 = 0
        (0.5, 1.0, 0.0, 0.0, Branch::ShakedownClosed), // P1 = Q1 = 0
        (0.5, 1.0, 0.5, 0.0, Branch::ShakedownClosed), // Q1 = 0
        (0.5, 0.5, 1.0, 0.0, Branch::StickSeparating), // Q1 = 0, opens
        (0.0, 1.0, 0.5, 1.0, Branch::SlipClosed),      // f = 0
        (0.0, 0.5, 1.0, 1.0, Branch::SlipSeparating),
        (0.0, 1.0, 0.5, 0.0, Branch::ShakedownClosed),
        (0.0, -2.0, 1.0, 1.0, Branch::AlwaysOpen),
    ];
    for (f, p0, p1, q1, want) in cases {
        for (q0, v0) in [(0.0, 0.0), (0.7, -0.3), (-1.3, 5.0)] {
            let c = Case {
                f,
                k: 1.7,
                q0,
                p0,
                p1,
                q1,
                v0,
            };
            let e = c.eq44();
            assert_eq!(e.branch, want, "{c:?}");
            assert!(e.w.is_finite() && e.w >= 0.0, "{c:?}: {}", e.w);
            let r = c.solve();
            assert!(r.w_cycle.is_finite());
            let err = (r.w_cycle - e.w).abs();
            assert!(
                err <= 1e-12 * e.w.max(c.energy_scale()),
                "{c:?}: eq44 {} solver {}",
                e.w,
                r.w_cycle
            );
        }
    }
    // f = 0: no dissipation at all.
    assert!(eq44(0.0, 1.0, 1.0, 0.5, 2.0) == 0.0);
    // All zero.
    assert!(eq44(0.3, 1.0, 0.0, 0.0, 0.0) == 0.0);
}

/// W is continuous across every branch boundary (and vanishes where a zero branch begins).
#[test]
fn continuity_across_branch_boundaries() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let eps = 1e-9;
    for _ in 0..200 {
        let f = rng.random_range(0.05..1.5);
        let k = rng.random_range(0.3..3.0);
        let p0 = rng.random_range(0.2..3.0);
        let s = sign(&mut rng);
        let e_scale = f * 16.0 * p0 * p0 / k;
        // |Q1| = f P0 with |P1| < P0: W(1 − ε) = 0, W(1 + ε) = O(ε E).
        let b = s * p0 * rng.random_range(0.0..0.99);
        let a = f * p0;
        assert!(eq44(f, k, p0, b, a * (1.0 - eps)) == 0.0);
        let up = eq44(f, k, p0, b, a * (1.0 + eps));
        assert!(up > 0.0 && up <= 100.0 * eps * e_scale, "{up}");
        // |P1| = P0 with |Q1| > f P0: the closed and separating formulas meet.
        let a = f * p0 * rng.random_range(1.01..4.0);
        let below = eq44_detail(f, k, p0, s * p0 * (1.0 - eps), a).unwrap();
        let above = eq44_detail(f, k, p0, s * p0 * (1.0 + eps), a).unwrap();
        assert_eq!(below.branch, Branch::SlipClosed);
        assert_eq!(above.branch, Branch::SlipSeparating);
        assert_relative_eq!(below.w, above.w, max_relative = 1e-7);
        // |Q1| = f |P1| with |P1| > P0: W(1 − ε) = 0, W(1 + ε) = O(ε E).
        let b = p0 * rng.random_range(1.01..4.0);
        let a = f * b;
        assert!(eq44(f, k, p0, s * b, a * (1.0 - eps)) == 0.0);
        let up = eq44(f, k, p0, s * b, a * (1.0 + eps));
        let e_sep = f * 16.0 * b * b / k;
        assert!(up > 0.0 && up <= 100.0 * eps * e_sep, "{up}");
        // P0 crossing 0 inside the separating slip branch (errata extension).
        let a = f * b * rng.random_range(1.01..4.0);
        let wp = eq44(f, k, eps * b, s * b, a);
        let wm = eq44(f, k, -eps * b, s * b, a);
        assert_relative_eq!(wp, wm, max_relative = 1e-7);
        // P0 + |P1| → 0+: W ∝ (P0 + |P1|)² → 0; at and beyond, always open.
        let w_edge = eq44(f, k, -b * (1.0 - eps), s * b, a);
        assert!(w_edge <= 100.0 * eps * eps * e_sep, "{w_edge}");
        assert!(eq44(f, k, -b * (1.0 + eps), s * b, a) == 0.0);
    }
    // f → 0: W → 0 linearly.
    let w = eq44(1e-9, 1.0, 1.0, 0.5, 1.0);
    assert!(w > 0.0 && w < 1e-8);
}

/// Third, independent check of the solver itself: a fine-step return-mapping integration
/// (stick predictor, projection onto the friction cone, open if P ≤ 0) with trapezoidal
/// dissipation. Its only error is in the few steps that contain a state change, O(h²)
/// each, so with h = 1e-4 it agrees to ~1e-7 relative.
#[test]
fn solver_agrees_with_fine_step_return_mapping() {
    fn return_mapping(c: &Case, steps: usize) -> f64 {
        let (k, f) = (c.k, c.f);
        // State update at load g: returns (v, Q).
        let update = |v: f64, g: f64| -> (f64, f64) {
            let p = c.p0 + c.p1 * g;
            let qe = c.q0 + c.q1 * g;
            if p <= 0.0 {
                return (-qe / k, 0.0);
            }
            let q = qe + k * v;
            if q.abs() <= f * p {
                (v, q)
            } else {
                let qs = q.signum() * f * p;
                ((qs - qe) / k, qs)
            }
        };
        // Start from v = 0 via the first loading 0 → 1 (history is erased by slip/opening
        // in every slipping case), then two cycles; return the last.
        let mut v = 0.0;
        let mut q = update(0.0, 0.0).1;
        let mut w = 0.0;
        let path = |i: usize| -> f64 {
            // i in 0..=5 steps: 0→1 then 1→−1→1→−1→1
            let x = i as f64 / steps as f64;
            let seg = x.floor() as usize;
            let r = x - seg as f64;
            let knots = [0.0, 1.0, -1.0, 1.0, -1.0, 1.0];
            if seg >= 5 {
                1.0
            } else {
                knots[seg] + (knots[seg + 1] - knots[seg]) * r
            }
        };
        for i in 1..=5 * steps {
            let (vn, qn) = update(v, path(i));
            if i > 3 * steps {
                w += -0.5 * (q + qn) * (vn - v);
            }
            v = vn;
            q = qn;
        }
        w
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut max_rel = 0.0f64;
    for target in [Branch::SlipClosed, Branch::SlipSeparating] {
        for _ in 0..15 {
            let mut c = sample_in(&mut rng, target);
            c.v0 = 0.0;
            let exact = c.solve().w_cycle;
            let rm = return_mapping(&c, 10_000);
            let rel = (rm - exact).abs() / exact;
            max_rel = max_rel.max(rel);
            assert!(rel < 1e-5, "{c:?}: solver {exact} return mapping {rm}");
        }
    }
    eprintln!("solver vs return mapping (h = 1e-4): max rel diff {max_rel:e}");
}

/// The solver's event positions are the paper's: reverse slip starts at
/// `g1 = (|Q1| − 2fP0 − f|P1|)/(|Q1| + f|P1|)` on the way down (for Q1, P1 > 0), and the
/// node separates at `g0 = −P0/P1`. Checked on the steady cycle's trace.
#[test]
fn trace_events_match_appendix_a() {
    let (f, k, p0, p1, q1) = (0.4, 2.0, 1.0, 0.5, 1.2);
    let r = single_node(
        &SingleNode {
            k,
            f,
            q0: 0.3,
            q1,
            p0,
            p1,
            v0: 0.0,
        },
        &SingleNodeSettings::default(),
    )
    .unwrap();
    let last = r.trace.iter().filter(|e| e.phase == Phase::Cycle(r.cycles));
    // Our Q = Q0 + Q1 g + k v is the paper's with v → −v (its spring opposes slip), so its
    // "backward slip" from g = 1 downwards is our slip+ (Q = −fP) and starts at g1; the
    // "exactly parallel" forward slip from g = −1 upwards (P1 → −P1, g → −g) is our
    // slip− (Q = +fP) and starts at g2 = −(Q1 − 2fP0 + fP1)/(Q1 − fP1).
    let g1 = (q1 - 2.0 * f * p0 - f * p1) / (q1 + f * p1);
    let g2 = -(q1 - 2.0 * f * p0 + f * p1) / (q1 - f * p1);
    let last: Vec<&NodeEvent> = last.collect();
    let pos: Vec<f64> = last
        .iter()
        .filter(|e| e.state == NodeState::SlipPos)
        .map(|e| e.g)
        .collect();
    let neg: Vec<f64> = last
        .iter()
        .filter(|e| e.state == NodeState::SlipNeg)
        .map(|e| e.g)
        .collect();
    assert_eq!(pos.len(), 1, "{last:?}");
    assert_eq!(neg.len(), 1, "{last:?}");
    assert_relative_eq!(pos[0], g1, epsilon = 1e-14);
    assert_relative_eq!(neg[0], g2, epsilon = 1e-14);
    // Separation at g0 = −P0/P1.
    let (p0, p1, q1) = (0.5, 1.0, 1.0);
    let r = single_node(
        &SingleNode {
            k,
            f,
            q0: 0.0,
            q1,
            p0,
            p1,
            v0: 0.0,
        },
        &SingleNodeSettings::default(),
    )
    .unwrap();
    let opens: Vec<f64> = r
        .trace
        .iter()
        .filter(|e| e.state == NodeState::Open && e.g > -1.0)
        .map(|e| e.g)
        .collect();
    assert!(!opens.is_empty());
    for g in opens {
        assert_relative_eq!(g, -p0 / p1, epsilon = 1e-15);
    }
    // Dissipation never decreases along the trace.
    for w in r.trace.windows(2) {
        assert!(w[1].dissipation >= w[0].dissipation - 1e-15);
    }
}

/// The steady dissipation does not depend on the initial slip or the mean shear (the
/// single-node consequence of Melan's theorem and memory erasure), although the first
/// cycles do.
#[test]
fn steady_state_independent_of_history() {
    let base = SingleNode {
        k: 1.3,
        f: 0.6,
        q0: 0.0,
        q1: 1.5,
        p0: 1.0,
        p1: 0.4,
        v0: 0.0,
    };
    let w_ref = eq44(base.f, base.k, base.p0, base.p1, base.q1);
    for (q0, v0) in [(0.0, 0.0), (2.0, -1.2), (-0.5, 0.8), (0.0, 0.45), (10.0, 0.0)] {
        let r = single_node(&SingleNode { q0, v0, ..base }, &SingleNodeSettings::default()).unwrap();
        assert_relative_eq!(r.w_cycle, w_ref, max_relative = 1e-12);
        // v0 = 0.45 is admissible (|0 + 1.3·0.45| ≤ 0.6); (10, 0) and (2, −1.2) are not.
        assert_eq!(r.ramp_used, (q0 + base.k * v0).abs() > base.f * base.p0);
    }
    // Shakedown from an initial slip at the edge of the cone: slips in the first cycle,
    // then never again.
    let sd = SingleNode {
        q1: 0.5,
        v0: 0.6 / 1.3,
        ..base
    };
    let r = single_node(&sd, &SingleNodeSettings::default()).unwrap();
    assert!(r.w_cycle == 0.0);
    assert!(
        r.trace.last().unwrap().dissipation > 0.0,
        "the first loading slipped"
    );
    assert!(!r.ramp_used);
}

#[test]
fn invalid_inputs_are_errors() {
    assert!(eq44_detail(-0.1, 1.0, 1.0, 0.0, 0.0).is_err());
    assert!(eq44_detail(f64::NAN, 1.0, 1.0, 0.0, 0.0).is_err());
    assert!(eq44_detail(0.1, 0.0, 1.0, 0.0, 0.0).is_err());
    assert!(eq44_detail(0.1, 1.0, f64::INFINITY, 0.0, 0.0).is_err());
    assert!(eq44_detail(0.1, 1.0, 1.0, f64::NAN, 0.0).is_err());
    let ok = SingleNode {
        k: 1.0,
        f: 0.5,
        q0: 0.0,
        q1: 1.0,
        p0: 1.0,
        p1: 0.0,
        v0: 0.0,
    };
    let s = SingleNodeSettings::default();
    assert!(single_node(&ok, &s).is_ok());
    assert!(single_node(&SingleNode { k: -1.0, ..ok }, &s).is_err());
    assert!(single_node(&SingleNode { f: -1.0, ..ok }, &s).is_err());
    assert!(single_node(&SingleNode { v0: f64::NAN, ..ok }, &s).is_err());
    assert!(
        single_node(
            &SingleNode {
                q0: f64::INFINITY,
                ..ok
            },
            &s
        )
        .is_err()
    );
    assert!(single_node(&ok, &SingleNodeSettings { max_cycles: 0, ..s }).is_err());
    assert!(single_node(&ok, &SingleNodeSettings { tol: -1.0, ..s }).is_err());
}
