//! Appendix A, Eq. (44) (with the errata's extension) against an independent exact
//! single-node solver, and the crack-set sums and thresholds built on it.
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
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::{Material, Plane};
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

// ------------------------------------------------------------------------------------
// Crack sets
// ------------------------------------------------------------------------------------

/// `n × n` cracks on a grid of pitch 3 with `a ≤ 1.2` (never intersecting), random φ.
fn grid_set(seed: u64, n: usize) -> CrackSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            v.push(Crack::new(
                3.0 * i as f64,
                3.0 * j as f64,
                rng.random_range(0.3..1.2),
                rng.random_range(-3.2..3.2),
            ));
        }
    }
    CrackSet::new(v).unwrap()
}

fn random_stress(rng: &mut ChaCha8Rng) -> Stress {
    Stress::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
}

/// W* = W μ / ((κ+1) p0² ā²) is independent of μ, ν, plane and p0, while W itself scales
/// as p0² (κ+1)/μ; W ≥ 0 per crack; the total is the sum of Eq. (44) per crack.
#[test]
fn w_star_invariance_and_sum() {
    let set = grid_set(5, 6);
    let s0 = Stress::new(-1.0, 0.2, -0.8);
    let s1 = Stress::new(0.3, 0.9, -0.2);
    let mats = [
        Material::new(1.0, 0.25, Plane::Strain).unwrap(),
        Material::new(7.3, 0.1, Plane::Stress).unwrap(),
        Material::new(0.02, 0.45, Plane::Strain).unwrap(),
    ];
    let reference = dissipation(
        &set,
        &mats[0],
        &LoadCase {
            friction: 0.6,
            s0,
            s1,
            p0: 1.0,
        },
        0.8,
    )
    .unwrap();
    assert!(reference.w_total > 0.0);
    let slipping = reference.branches.iter().filter(|b| b.slips()).count();
    assert!(
        slipping >= 5 && slipping < set.len(),
        "want a mix, got {slipping} slipping"
    );
    for m in &mats {
        for p0 in [1.0, 3.7, 0.01] {
            let r = dissipation(
                &set,
                m,
                &LoadCase {
                    friction: 0.6,
                    s0,
                    s1,
                    p0,
                },
                0.8,
            )
            .unwrap();
            assert_relative_eq!(r.w_star, reference.w_star, max_relative = 1e-13);
            let expect =
                reference.w_total * p0 * p0 * (m.kappa() + 1.0) / m.mu / (mats[0].kappa() + 1.0) * mats[0].mu;
            assert_relative_eq!(r.w_total, expect, max_relative = 1e-13);
            assert_eq!(r.branches, reference.branches);
            // Thresholds are ratios of forces: independent of the material, and of p0 up
            // to the round-off of scaling the stresses before Eq. (40).
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-14 * a.abs().max(b.abs()),
                (None, None) => true,
                _ => false,
            };
            assert!(close(r.lambda_uncoupled, reference.lambda_uncoupled));
            assert!(close(
                r.lambda_zero_dissipation,
                reference.lambda_zero_dissipation
            ));
            assert!(r.per_crack.iter().all(|w| *w >= 0.0));
            let direct: f64 = r.per_crack.iter().sum();
            assert_relative_eq!(direct, r.w_total, max_relative = 1e-14);
        }
    }
}

/// Single crack under S0 = {−1, 0, −1}, S1 = {0, 1, 0} (pure shear amplitude).
/// Hand derivation: with normal n = (−sin φ, cos φ) and tangent t = (cos φ, sin φ),
/// S1 n = (cos φ, −sin φ), so σ_nn = −sin 2φ and σ_tn = cos 2φ; Eqs. (2), (8) give
/// P1 = −2a σ_nn = 2a sin 2φ, Q1 = −2a σ_tn = −2a cos 2φ, and S0 gives P0 = 2a. Hence
/// λ_u = min(f P0/|Q1|, P0/|P1|) = f / max(f |sin 2φ|, |cos 2φ|), and
/// λ_zd = ∞ if |cos 2φ| ≤ f |sin 2φ| (it opens before it can slip), else f / |cos 2φ|.
#[test]
fn single_crack_closed_form_thresholds() {
    let mat = Material::default();
    let f = 0.6;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut finite_zd, mut infinite_zd) = (0, 0);
    for _ in 0..300 {
        let phi = rng.random_range(-3.2..3.2);
        let a = rng.random_range(0.1..3.0);
        let set = CrackSet::new(vec![Crack::new(0.3, -0.2, a, phi)]).unwrap();
        let s0 = Stress::new(-1.0, 0.0, -1.0);
        let s1 = Stress::new(0.0, 1.0, 0.0);
        let r = dissipation(
            &set,
            &mat,
            &LoadCase {
                friction: f,
                s0,
                s1,
                p0: 1.0,
            },
            1.0,
        )
        .unwrap();
        let (s2, c2) = (2.0 * phi).sin_cos();
        let lu = f / (f * s2.abs()).max(c2.abs());
        assert_relative_eq!(r.lambda_uncoupled.unwrap(), lu, max_relative = 1e-13);
        let l = crack_loads(&set, &LoadCase::new(f, s0, s1))[0];
        assert_relative_eq!(l.p0, 2.0 * a, max_relative = 1e-14);
        assert_relative_eq!(l.p1, 2.0 * a * s2, epsilon = 1e-14 * a);
        assert_relative_eq!(l.q1, -2.0 * a * c2, epsilon = 1e-14 * a);
        // Stay away from |cos 2φ| = f |sin 2φ| where the classification is round-off.
        let margin = (c2.abs() - f * s2.abs()) / (c2.abs() + f * s2.abs());
        if margin < -1e-9 {
            assert_eq!(r.lambda_zero_dissipation, None);
            assert!(!r.notes.is_empty());
            infinite_zd += 1;
        } else if margin > 1e-9 {
            let lz = r.lambda_zero_dissipation.unwrap();
            assert_relative_eq!(lz, f / c2.abs(), max_relative = 1e-13);
            assert_relative_eq!(lz, lu, max_relative = 1e-13);
            finite_zd += 1;
        }
    }
    assert!(finite_zd > 50 && infinite_zd > 50, "{finite_zd} {infinite_zd}");
}

/// Thresholds on random crack sets and loads: W = 0 just below both, W > 0 just above
/// λ_zd, λ_zd ≥ λ_u, and just above λ_u either W > 0 or a crack has lost complete contact
/// without slipping (then λ_u < λ_zd). A scan of [0, λ_zd) finds no dissipation (the
/// closed form is the *largest* such λ, not merely a local one).
#[test]
fn thresholds_bracket_zero_dissipation() {
    let mat = Material::default();
    let mut rng = ChaCha8Rng::seed_from_u64(123);
    let (mut equal, mut strict) = (0, 0);
    for trial in 0..120 {
        let set = grid_set(1000 + trial, 3);
        let f = rng.random_range(0.1..1.2);
        // Compressive mean load (all P0 > 0) most of the time, arbitrary otherwise.
        let s0 = if trial % 4 == 0 {
            random_stress(&mut rng)
        } else {
            let c = rng.random_range(0.5..2.0);
            let d = rng.random_range(-0.3..0.3) * c;
            Stress::new(-c + d, rng.random_range(-0.2..0.2) * c, -c - d)
        };
        let s1 = random_stress(&mut rng);
        let w_at = |l: f64| {
            dissipation(
                &set,
                &mat,
                &LoadCase {
                    friction: f,
                    s0,
                    s1,
                    p0: 1.0,
                },
                l,
            )
            .unwrap()
        };
        let r = w_at(1.0);
        let lu = r.lambda_uncoupled.expect("S1 ≠ 0 loads some crack");
        match r.lambda_zero_dissipation {
            None => {
                assert!(w_at(1e3 * lu.max(1.0)).w_total == 0.0);
            }
            Some(lz) => {
                assert!(lz >= lu, "lz {lz} < lu {lu}");
                assert!(w_at(lz * (1.0 - 1e-9)).w_total == 0.0);
                let lz_up = if lz > 0.0 { lz * (1.0 + 1e-6) } else { 1e-6 };
                assert!(
                    w_at(lz_up).w_total > 0.0,
                    "trial {trial}: no dissipation above lz = {lz}"
                );
                for i in 0..50 {
                    assert!(w_at(lz * i as f64 / 50.0).w_total == 0.0);
                }
                if (lz - lu).abs() <= 1e-15 * lz {
                    equal += 1;
                }
            }
        }
        assert!(w_at(lu * (1.0 - 1e-9)).w_total == 0.0);
        let above = w_at(if lu > 0.0 { lu * (1.0 + 1e-6) } else { 1e-9 });
        if above.w_total == 0.0 {
            strict += 1;
            assert!(r.lambda_zero_dissipation.is_none_or(|lz| lz > lu));
            // Some crack lost complete contact (opens) without slipping.
            assert!(
                above
                    .branches
                    .iter()
                    .any(|b| matches!(b, Branch::StickSeparating | Branch::AlwaysOpen)),
                "{:?}",
                above.branches
            );
        } else {
            assert!(above.branches.iter().any(|b| b.slips()));
        }
    }
    eprintln!("thresholds: {equal} trials with λ_zd = λ_u, {strict} with W = 0 just above λ_u");
    assert!(equal > 20 && strict > 5, "{equal} {strict}");
}

#[test]
fn null_thresholds_have_notes() {
    let set = grid_set(3, 2);
    let mat = Material::default();
    let s0 = Stress::new(-1.0, 0.0, -1.0);
    // No amplitude: both infinite.
    let r = dissipation(
        &set,
        &mat,
        &LoadCase {
            friction: 0.5,
            s0,
            s1: Stress::default(),
            p0: 1.0,
        },
        2.0,
    )
    .unwrap();
    assert!(r.w_total == 0.0 && r.lambda_uncoupled.is_none() && r.lambda_zero_dissipation.is_none());
    assert!(r.notes.iter().any(|n| n.contains("lambda_uncoupled is infinite")));
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("lambda_zero_dissipation is infinite"))
    );
    // f = 0: no dissipation, λ_u = 0 (any shear slips), λ_zd infinite.
    let s1 = Stress::new(0.0, 1.0, 0.0);
    let r = dissipation(
        &set,
        &mat,
        &LoadCase {
            friction: 0.0,
            s0,
            s1,
            p0: 1.0,
        },
        2.0,
    )
    .unwrap();
    assert!(r.w_total == 0.0);
    assert_eq!(r.lambda_uncoupled, Some(0.0));
    assert!(r.lambda_zero_dissipation.is_none());
    assert!(r.notes.iter().any(|n| n.contains("f = 0")));
    assert!(r.notes.iter().any(|n| n.contains("lambda_uncoupled = 0: f = 0")));
    // Tensile mean load: P0 < 0 on every crack → λ_u = 0 with a note.
    let r = dissipation(
        &set,
        &mat,
        &LoadCase::new(0.5, Stress::new(1.0, 0.0, 1.0), s1),
        0.1,
    )
    .unwrap();
    assert_eq!(r.lambda_uncoupled, Some(0.0));
    assert!(r.notes.iter().any(|n| n.contains("P0 <= 0")));
    assert!(r.w_total == 0.0, "λ = 0.1 < −P0/|P1|: still always open");
    // Invalid inputs: (friction, p0, λ) each out of range or not finite.
    for (friction, p0, lambda) in [
        (-0.1, 1.0, 1.0),
        (f64::NAN, 1.0, 1.0),
        (0.5, 1.0, -1.0),
        (0.5, 1.0, f64::INFINITY),
        (0.5, 0.0, 1.0),
    ] {
        let case = LoadCase { friction, s0, s1, p0 };
        assert!(
            dissipation(&set, &mat, &case, lambda).is_err(),
            "f {friction}, p0 {p0}, λ {lambda}"
        );
    }
}

/// Per-node thresholds against the definition, node by node, including P0 ≤ 0.
#[test]
fn node_thresholds_match_definition() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..500 {
        let f = rng.random_range(0.0..1.2);
        let p0 = rng.random_range(-1.0..2.0);
        let p1 = rng.random_range(-2.0..2.0);
        let q1 = rng.random_range(-2.0..2.0);
        let lu = node_lambda_uncoupled(f, p0, p1, q1);
        let lz = node_lambda_zero_dissipation(f, p0, p1, q1);
        assert!(lz >= lu);
        let w = |l: f64| eq44(f, 1.0, p0, l * p1, l * q1);
        if lu.is_finite() && lu > 0.0 {
            let b = branch(f, p0, lu * (1.0 - 1e-9) * p1, lu * (1.0 - 1e-9) * q1);
            assert_eq!(b, Branch::ShakedownClosed, "closed and stuck below λ_u");
            let b = branch(f, p0, lu * (1.0 + 1e-6) * p1, lu * (1.0 + 1e-6) * q1);
            assert_ne!(b, Branch::ShakedownClosed, "no longer closed and stuck above λ_u");
        }
        if lz.is_finite() {
            assert!(w(lz * (1.0 - 1e-9)) == 0.0);
            let up = if lz > 0.0 { lz * (1.0 + 1e-6) } else { 1e-6 };
            assert!(w(up) > 0.0, "f {f} p0 {p0} p1 {p1} q1 {q1} lz {lz}");
        } else {
            for l in [0.5, 1.0, 10.0, 1e6] {
                assert!(w(l) == 0.0);
            }
        }
    }
}

/// The parallel sum does not depend on the number of threads (bitwise).
#[test]
fn thread_count_does_not_change_results() {
    let set = grid_set(77, 70); // 4900 cracks: above the parallel threshold
    let mat = Material::default();
    let s0 = Stress::new(-1.0, 0.1, -0.7);
    let s1 = Stress::new(0.4, 0.8, 0.1);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                dissipation(
                    &set,
                    &mat,
                    &LoadCase {
                        friction: 0.5,
                        s0,
                        s1,
                        p0: 1.0,
                    },
                    0.9,
                )
                .unwrap()
            })
    };
    let r1 = run(1);
    assert!(r1.w_total > 0.0);
    for t in [2, 3, 4] {
        let r = run(t);
        assert_eq!(r.w_total.to_bits(), r1.w_total.to_bits());
        assert!(
            r.per_crack
                .iter()
                .zip(&r1.per_crack)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(r, r1);
    }
}

// ------------------------------------------------------------------------------------
// CLI
// ------------------------------------------------------------------------------------

fn temp_csv(name: &str, body: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("crackdamp-uncoupled-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_crackdamp"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_json_shape_and_values() {
    let path = temp_csv("two.csv", "# two cracks\nx,y,a,phi\n0,0,1,0.3\n5,0,0.5,1.2\n");
    let p = path.to_str().unwrap();
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1.5",
        "--p0",
        "2",
        "--mu",
        "3",
        "--nu",
        "0.3",
        "--plane",
        "stress",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.trim().lines().count(), 1, "exactly one JSON object");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let set = CrackSet::parse_csv("x,y,a,phi\n0,0,1,0.3\n5,0,0.5,1.2\n", std::path::Path::new("x")).unwrap();
    let mat = Material::new(3.0, 0.3, Plane::Stress).unwrap();
    let case = LoadCase::new(0.5, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)).with_p0(2.0);
    let r = dissipation(&set, &mat, &case, 1.5).unwrap();
    assert!(r.w_total > 0.0);
    assert_relative_eq!(j["W"].as_f64().unwrap(), r.w_total, max_relative = 1e-15);
    assert_relative_eq!(j["W_star"].as_f64().unwrap(), r.w_star, max_relative = 1e-15);
    let pc: Vec<f64> = j["per_crack"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(pc.len(), 2);
    for (a, b) in pc.iter().zip(&r.per_crack) {
        assert_relative_eq!(*a, *b, max_relative = 1e-15);
    }
    assert_eq!(j["branches"].as_array().unwrap().len(), 2);
    assert_relative_eq!(
        j["lambda_uncoupled"].as_f64().unwrap(),
        r.lambda_uncoupled.unwrap(),
        max_relative = 1e-15
    );
    assert!(j["lambda_zero_dissipation"].is_number() || j["lambda_zero_dissipation"].is_null());
    // Null thresholds come with notes.
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,0,0",
        "--lambda",
        "1",
        "--json",
    ]);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["lambda_uncoupled"].is_null() && j["lambda_zero_dissipation"].is_null());
    assert!(j["notes"].as_array().unwrap().len() >= 2);
    assert!(j["W"].as_f64().unwrap() == 0.0);
    // Human-readable output works too.
    let out = cli(&[
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1",
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("lambda_uncoupled"));
    assert!(cli(&["uncoupled", "--help"]).status.success());
}

#[test]
fn cli_bad_inputs_exit_2() {
    let path = temp_csv("one.csv", "x,y,a,phi\n0,0,1,0.3\n");
    let p = path.to_str().unwrap();
    let base = [
        "uncoupled",
        p,
        "--friction",
        "0.5",
        "--s0",
        "-1,0,-1",
        "--s1",
        "0,1,0",
        "--lambda",
        "1",
        "--json",
    ];
    let with = |opt: &str, val: &str| -> Vec<String> {
        let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        let i = v.iter().position(|s| s == opt).unwrap();
        v[i + 1] = val.to_string();
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (with("--friction", "-0.1"), "--friction"),
        (with("--friction", "nan"), "--friction"),
        (with("--lambda", "-1"), "--lambda"),
        (with("--lambda", "inf"), "--lambda"),
        (with("--s0", "1,2"), "--s0"),
        (with("--s1", "1,x,2"), "--s1"),
        (
            [base.to_vec(), vec!["--p0", "0"]]
                .concat()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--p0",
        ),
        (
            [base.to_vec(), vec!["--mu", "-1"]]
                .concat()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--mu",
        ),
        (with(p, "/nonexistent/cracks.csv"), "nonexistent"),
    ];
    for (args, needle) in cases {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_crackdamp"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(needle),
            "{args:?}: stderr `{err}` should name {needle}"
        );
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
        assert!(!err.contains("panicked"));
    }
    // Missing required option (clap) also exits 2.
    assert_eq!(cli(&["uncoupled", p, "--friction", "0.5"]).status.code(), Some(2));
}

/// Units far outside 1e±75: p0 = 1e200 with μ = 1e250 has a representable W ≈ 1e150
/// although every force squared (1e400) overflows; W* must equal the μ = p0 = 1 value
/// (the sum is non-dimensional, so only the rounding of k and the scaled lengths differ:
/// 1e-12 relative). Before, W was inf and W* NaN. A W that is itself outside the f64 range
/// is an input error naming p0, never inf or 0.
#[test]
fn extreme_units_give_the_same_w_star_or_an_error() {
    let set = grid_set(4, 3);
    let case = LoadCase::new(0.4, Stress::new(-1.0, 0.2, -0.6), Stress::new(0.1, 1.0, 0.0));
    let base = dissipation(&set, &Material::default(), &case, 1.3).unwrap();
    assert!(base.w_star > 0.0);
    let big = Material::new(1e250, 0.25, Plane::Strain).unwrap();
    let r = dissipation(&set, &big, &case.with_p0(1e200), 1.3).unwrap();
    assert!(
        (r.w_star / base.w_star - 1.0).abs() < 1e-12,
        "{} {}",
        r.w_star,
        base.w_star
    );
    assert!(r.w_total.is_finite() && r.w_total > 1e140, "{}", r.w_total);
    assert_eq!(r.branches, base.branches);
    let e = dissipation(&set, &Material::default(), &case.with_p0(1e200), 1.3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("p0") && e.contains("outside the range"), "{e}");
    let e = dissipation(&set, &big, &case.with_p0(1e-200), 1.3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("p0"), "{e}");
}
