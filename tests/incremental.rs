//! The incremental (one LCP per step) evolver against the closed form of Appendix A,
//! superposition, the discrete energy identity and self-convergence.

use crackdamp::dense::{Col, ColExt, Mat};
use crackdamp::solver::incremental::Incremental;
use crackdamp::solver::{Evolver, NoTrace, NodeState, SegmentFailure, TraceRow};
use crackdamp::system::FrictionSystem;

/// Appendix A, Eq. (44), with the errata extension (W = 0 when P0 + |P1| ≤ 0; the
/// separation branch also for −|P1| < P0 < 0): dissipation per steady cycle of one node
/// with spring k under P = P0 + P1 g, Q = Q1 g, g cycling between ±1.
fn eq44(k: f64, f: f64, p0: f64, p1: f64, q1: f64) -> f64 {
    let (p1, q1) = (p1.abs(), q1.abs());
    if p0 + p1 <= 0.0 {
        0.0
    } else if p1 < p0 {
        if q1 > f * p0 {
            4.0 * f * q1 * (q1 - f * p0) * (p0 * q1 - f * p1 * p1) / (k * (q1 * q1 - f * f * p1 * p1))
        } else {
            0.0
        }
    } else if q1 > f * p1 {
        f * q1 * (q1 - f * p1) * (p0 + p1).powi(2) / (k * p1 * (q1 + f * p1))
    } else {
        0.0
    }
}

/// One node per entry of `nodes = [(k, f, P0, P1, Q1)]`, no coupling.
fn diagonal_system(nodes: &[(f64, f64, f64, f64, f64)]) -> FrictionSystem {
    let n = nodes.len();
    let mut kd = Col::zeros(2 * n);
    let mut f0 = Col::zeros(2 * n);
    let mut f1 = Col::zeros(2 * n);
    let mut fr = Vec::new();
    for (j, &(k, f, p0, p1, q1)) in nodes.iter().enumerate() {
        kd[j] = k;
        kd[n + j] = k;
        f0[n + j] = p0;
        f1[j] = q1;
        f1[n + j] = p1;
        fr.push(f);
    }
    FrictionSystem::new(crackdamp::dense::mat_diagonal(kd.as_slice()), fr, f0, f1).unwrap()
}

struct Run {
    /// Dissipation of the last (steady) cycle.
    w: f64,
    /// Its two halves: g 1 → −1 and g −1 → 1.
    halves: (f64, f64),
    /// Cycles run after the initial 0 → 1 ramp.
    cycles: usize,
    /// Per-node active flags of the last cycle.
    active: Vec<bool>,
    stats: crackdamp::solver::incremental::LcpStats,
}

/// The protocol of Appendix A: x = 0 at g = 0, ramp g: 0 → 1, then cycles 1 → −1 → 1
/// until two successive cycles dissipate the same energy (relative 1e-12) or 30 cycles.
fn run(sys: &FrictionSystem, steps: usize) -> Run {
    let n = sys.n();
    let mut ev = Incremental::new(sys, steps);
    let force = |g: f64| &sys.mean_load + &sys.amplitude * g;
    let mut x = Col::zeros(2 * n);
    ev.segment(&mut x, &force(0.0), &force(1.0), 0.0, 1.0, &mut NoTrace)
        .unwrap();
    let mut prev = f64::NAN;
    let mut cycles = 0;
    loop {
        let a = ev
            .segment(&mut x, &force(1.0), &force(-1.0), 1.0, -1.0, &mut NoTrace)
            .unwrap();
        let b = ev
            .segment(&mut x, &force(-1.0), &force(1.0), -1.0, 1.0, &mut NoTrace)
            .unwrap();
        let w = a.dissipation + b.dissipation;
        // Active: slipped or opened in the cycle, by more than 1e-9 of the largest node
        // motion (round-off of a stuck node's slip is far below that).
        let motion: Vec<f64> = (0..n)
            .map(|j| (a.slip_variation[j] + b.slip_variation[j]).max(a.max_opening[j].max(b.max_opening[j])))
            .collect();
        let scale = motion.iter().fold(0.0f64, |m, x| m.max(*x));
        let active = motion.iter().map(|m| *m > 1e-9 * scale).collect();
        cycles += 1;
        if (w - prev).abs() <= 1e-12 * w.abs().max(1e-300) || cycles == 30 {
            return Run {
                w,
                halves: (a.dissipation, b.dissipation),
                cycles,
                active,
                stats: ev.stats(),
            };
        }
        prev = w;
    }
}

/// `[1.234e-3, ..]`.
fn sci(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", s.join(", "))
}

/// Observed order log2(e(h)/e(h/2)) from successive errors.
fn orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|e| (e[0] / e[1]).log2()).collect()
}

/// Parameter sets (k, f, P0, P1, Q1) covering the branches of Eq. (44).
const NO_SEPARATION: (f64, f64, f64, f64, f64) = (1.0, 0.5, 1.0, 0.4, 1.0);
const SEPARATION: (f64, f64, f64, f64, f64) = (2.0, 0.4, 0.5, 1.0, 1.0);
const NEGATIVE_MEAN: (f64, f64, f64, f64, f64) = (1.0, 0.3, -0.2, -0.8, -1.0);
const CONSTANT_P: (f64, f64, f64, f64, f64) = (1.5, 0.6, 1.0, 0.0, 1.2);
const SHAKEDOWN: (f64, f64, f64, f64, f64) = (1.0, 0.5, 1.0, 0.4, 0.45);

/// Appendix A, W1 (half cycle g: 1 → −1) and W2 (g: −1 → 1), no-separation branch.
fn appendix_a_halves(k: f64, f: f64, p0: f64, p1: f64, q1: f64) -> (f64, f64) {
    let c = 2.0 * f * (q1 - f * p0) * (p0 * q1 - f * p1 * p1) / k;
    (c / (q1 + f * p1), c / (q1 - f * p1))
}

#[test]
fn half_cycles_converge_at_first_order_with_the_predicted_error() {
    // The right-endpoint rule f P_{n+1} |Δv| errs by (f/2) ΔP |Δv| per slipping step
    // (the state itself is exact at step ends for one node). On the half cycle
    // g: 1 → −1 (ΔP = −P1 h) the node slips back by 2(Q1 − fP0)/k in total, so
    //   W1(h) − W1 = −f P1 (Q1 − f P0) h / k + O(h²),   h = 2 / steps,
    // and the forward half has the opposite leading error.
    let (k, f, p0, p1, q1) = NO_SEPARATION;
    let (w1, w2) = appendix_a_halves(k, f, p0, p1, q1);
    let c = -f * p1 * (q1 - f * p0) / k;
    let steps = [16, 32, 64, 128, 256, 512];
    let mut errs = Vec::new();
    for &s in &steps {
        let h = 2.0 / s as f64;
        let r = run(&diagonal_system(&[NO_SEPARATION]), s);
        let (e1, e2) = (r.halves.0 - w1, r.halves.1 - w2);
        // Leading coefficient recovered to O(h): |e/h − c| ≤ 2 |c| h covers the
        // second-order remainder (measured ≈ 0.4 |c| h).
        assert!(
            (e1 / h - c).abs() <= 2.0 * c.abs() * h,
            "steps {s}: {} vs {c}",
            e1 / h
        );
        assert!(
            (e2 / h + c).abs() <= 2.0 * c.abs() * h,
            "steps {s}: {} vs {}",
            e2 / h,
            -c
        );
        errs.push(e1.abs());
    }
    let ord = orders(&errs);
    eprintln!(
        "half cycle W1 = {w1:.6}: |errors| {}, orders {ord:.3?}",
        sci(&errs)
    );
    for o in &ord {
        assert!((o - 1.0).abs() < 0.05, "orders {ord:?}");
    }
}

#[test]
fn steady_cycle_converges_to_eq44_at_second_order() {
    // Over a steady cycle of one node the first-order errors of the two halves cancel
    // exactly: dP/dg = P1 is constant and the slips in contact in the two directions are
    // equal (v returns to its value; an open phase returns to the same v too). What is
    // left is O(h²): exactly 2 for the no-separation branch; with separation the
    // position of the grid relative to g0 = −P0/P1 and g1 makes the per-halving ratio
    // oscillate (measured orders 1.3–3.0) around an average order 2.
    let steps = [16, 32, 64, 128, 256, 512, 1024];
    let halvings = (steps.len() - 1) as f64;
    for (name, p) in [
        ("no separation", NO_SEPARATION),
        ("separation", SEPARATION),
        ("P0<0", NEGATIVE_MEAN),
    ] {
        let exact = eq44(p.0, p.1, p.2, p.3, p.4);
        assert!(exact > 0.0);
        let errs: Vec<f64> = steps
            .iter()
            .map(|&s| {
                let r = run(&diagonal_system(&[p]), s);
                // Memory is erased by slip: steady after the first cycle (second equal).
                assert!(r.cycles <= 3, "{name}: {} cycles", r.cycles);
                assert!(r.active[0]);
                (r.w - exact).abs() / exact
            })
            .collect();
        let ord = orders(&errs);
        let mean_order = (errs[0] / errs[steps.len() - 1]).log2() / halvings;
        eprintln!(
            "{name}: W = {exact:.6}, rel. errors {}, orders {ord:.3?}, mean {mean_order:.3}",
            sci(&errs)
        );
        assert!((mean_order - 2.0).abs() < 0.15, "{name}: mean order {mean_order}");
        if name == "no separation" {
            for o in &ord {
                assert!((o - 2.0).abs() < 0.01, "{name}: orders {ord:?}");
            }
        }
        assert!(
            errs[steps.len() - 1] < 2e-6,
            "{name}: finest error {}",
            errs[steps.len() - 1]
        );
    }
}

#[test]
fn single_node_is_exact_when_normal_force_is_constant() {
    // P1 = 0: P is constant, the state at step ends is exact, so the right-endpoint
    // rule integrates f P dv exactly: W agrees with Eq. (44) to round-off at any h,
    // including steps that do not resolve the onset of slip.
    let p = CONSTANT_P;
    let exact = eq44(p.0, p.1, p.2, p.3, p.4);
    for s in [3, 7, 50] {
        let r = run(&diagonal_system(&[p]), s);
        approx::assert_relative_eq!(r.w, exact, max_relative = 1e-12);
    }
    // Shakedown branch (|Q1| < f P0): no slip after the ramp, W = 0 exactly.
    let r = run(&diagonal_system(&[SHAKEDOWN]), 40);
    assert!(r.w.abs() <= 1e-15, "{}", r.w);
    assert!(!r.active[0]);
    assert_eq!(
        eq44(SHAKEDOWN.0, SHAKEDOWN.1, SHAKEDOWN.2, SHAKEDOWN.3, SHAKEDOWN.4),
        0.0
    );
}

#[test]
fn uncoupled_three_nodes_are_the_sum_of_single_nodes() {
    let nodes = [NO_SEPARATION, SEPARATION, SHAKEDOWN];
    for steps in [20, 80] {
        let all = run(&diagonal_system(&nodes), steps);
        let singles: Vec<Run> = nodes
            .iter()
            .map(|&p| run(&diagonal_system(&[p]), steps))
            .collect();
        let sum: f64 = singles.iter().map(|r| r.w).sum();
        // The 9×9 LCP is block diagonal: Lemke may pivot in another order, but the
        // solution per node is the same; only round-off differs.
        approx::assert_relative_eq!(all.w, sum, max_relative = 1e-12);
        assert_eq!(all.active, vec![true, true, false]);
        // And each agrees with Eq. (44) within its first-order error (≤ 4 % at 20 steps).
        let exact: f64 = nodes.iter().map(|p| eq44(p.0, p.1, p.2, p.3, p.4)).sum();
        approx::assert_relative_eq!(all.w, exact, max_relative = 0.8 / steps as f64);
    }
}

/// Two nodes with a small symmetric coupling (a 2-crack-like stiffness: shear–normal
/// cross terms and same-mode interaction, all 5–8 % of k).
fn coupled_pair(eps: f64) -> FrictionSystem {
    let k = 1.0;
    #[rustfmt::skip]
    let ks = crackdamp::dense::mat_from_rows(4, 4, &[
        k,        0.8 * eps, 0.0,       0.6 * eps,
        0.8 * eps, k,        -0.5 * eps, 0.0,
        0.0,      -0.5 * eps, k,        0.7 * eps,
        0.6 * eps, 0.0,       0.7 * eps, k,
    ]);
    FrictionSystem::new(
        ks,
        vec![0.5, 0.4],
        crackdamp::dense::col(&[0.1, -0.05, 0.6, 0.5]),
        crackdamp::dense::col(&[1.0, -0.9, 0.3, 0.7]),
    )
    .unwrap()
}

#[test]
fn coupled_pair_self_converges_at_first_order() {
    // With coupling, dP_j/dg depends on the other node's slip, the cancellation of the
    // uncoupled cycle is lost and W(h) = W + C h + O(h²): successive differences halve
    // (Richardson). Measured orders (ε = 0.1, steps 100…1600): 0.985, 1.012, 1.029;
    // below 100 steps the transitions are not yet resolved (orders 1.16, 1.26).
    let sys = coupled_pair(0.1);
    let steps = [100, 200, 400, 800, 1600];
    let runs: Vec<Run> = steps.iter().map(|&s| run(&sys, s)).collect();
    let ws: Vec<f64> = runs.iter().map(|r| r.w).collect();
    let diffs: Vec<f64> = ws.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
    let ord = orders(&diffs);
    eprintln!(
        "coupled pair: W(h) = {ws:.7?}, |ΔW| = {}, orders {ord:.3?}",
        sci(&diffs)
    );
    for o in &ord {
        assert!((o - 1.0).abs() < 0.1, "orders {ord:?}");
    }
    for r in &runs {
        assert_eq!(r.active, vec![true, true]);
        // 6×6 LCPs: a handful of pivots each, far below the cap 50·6 + 100.
        assert!(r.stats.max_pivots <= 6, "{:?}", r.stats);
    }
    eprintln!("coupled pair, 1600 steps: {:?}", runs[4].stats);
    // Richardson extrapolation 2 W(h/2) − W(h) against the uncoupled limit ε = 0:
    // there Eq. (44) holds (the mean shear Q0 ≠ 0 does not change W, errata), and the
    // extrapolation removes nothing (no O(h) term) so it stays within 1e-4.
    let extrap = 2.0 * ws[4] - ws[3];
    let unc = run(&coupled_pair(0.0), 1600).w;
    let p = |j: usize| (sys.mean_load[2 + j], sys.amplitude[2 + j], sys.amplitude[j]);
    let exact_unc: f64 = (0..2)
        .map(|j| eq44(1.0, sys.friction[j], p(j).0, p(j).1, p(j).2))
        .sum();
    approx::assert_relative_eq!(unc, exact_unc, max_relative = 1e-4);
    // The uncoupled limit is approached linearly in the coupling: W(ε) − W(0) = O(ε)
    // (measured with Richardson at 800/1600 steps: 0.0289, 0.0594, 0.1260 for
    // ε = 0.025, 0.05, 0.1, i.e. ratios 2.06 and 2.12 per doubling).
    let rich = |e: f64| 2.0 * run(&coupled_pair(e), 1600).w - run(&coupled_pair(e), 800).w;
    let (d1, d2) = (rich(0.025) - exact_unc, rich(0.05) - exact_unc);
    let d3 = extrap - exact_unc;
    assert!(
        (d2 / d1 - 2.0).abs() < 0.15 && (d3 / d2 - 2.0).abs() < 0.2,
        "{d1} {d2} {d3}"
    );
    eprintln!("coupled W ≈ {extrap:.6} (Richardson), uncoupled {exact_unc:.6}");
}

/// Π = ½ xᵀKs x + Fᵀx with F = forces − Ks x read back from the trace.
#[test]
fn energy_balance_per_step() {
    let sys = coupled_pair(0.1);
    let ks = &sys.stiffness;
    let mut defects = Vec::new();
    for steps in [40, 160] {
        let mut ev = Incremental::new(&sys, steps);
        let force = |g: f64| &sys.mean_load + &sys.amplitude * g;
        let mut x = Col::zeros(4);
        let mut rows: Vec<TraceRow> = Vec::new();
        let mut w_total = 0.0;
        for (ga, gb) in [(0.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] {
            w_total += ev
                .segment(&mut x, &force(ga), &force(gb), ga, gb, &mut rows)
                .unwrap()
                .dissipation;
        }
        assert_eq!(rows.len(), 5 * steps);
        approx::assert_relative_eq!(rows.last().unwrap().dissipation, w_total, max_relative = 1e-14);
        let mut prev_x = Col::zeros(4);
        let mut prev_f = force(0.0);
        let mut prev_w = 0.0;
        let (mut defect_sum, mut work_sum) = (0.0, 0.0);
        let mut seen_open = false;
        for r in &rows {
            let xn = crackdamp::dense::col(&r.x.clone());
            let rn = crackdamp::dense::col(&r.forces.clone());
            let fnew = &rn - ks * &xn;
            // The trace forces are F(g) + Ks x, F linear in g.
            assert!((&fnew - force(r.g)).amax() <= 1e-14);
            let pi = |x: &Col<f64>, f: &Col<f64>| 0.5 * x.dot(&(ks * x)) + f.dot(x);
            let d_pi = pi(&xn, &fnew) - pi(&prev_x, &prev_f);
            let dw = r.dissipation - prev_w;
            assert!(dw >= 0.0);
            let work = prev_x.dot(&(&fnew - &prev_f));
            let dx = &xn - &prev_x;
            // Exact identity (module docs): x_nᵀΔF = ΔΠ + ΔW + P_{n+1}·w_n + ½ΔxᵀKsΔx.
            let pw = rn[2] * prev_x[2] + rn[3] * prev_x[3];
            let defect = pw + 0.5 * dx.dot(&(ks * &dx));
            assert!(defect >= -1e-15);
            let lhs = work;
            let rhs = d_pi + dw + defect;
            assert!((lhs - rhs).abs() <= 1e-13, "step at g = {}: {lhs} vs {rhs}", r.g);
            defect_sum += defect;
            work_sum += work.abs();
            seen_open |= r.states.contains(&NodeState::Open);
            prev_x = xn;
            prev_f = fnew;
            prev_w = r.dissipation;
        }
        assert!(seen_open, "the test should exercise separation");
        // The defect is O(h²) per step: its total over the run is O(h).
        eprintln!("steps {steps}: total defect {defect_sum:.3e} of |work| {work_sum:.3e}, W {w_total:.4}");
        assert!(defect_sum <= 2.0 / steps as f64 * work_sum, "{defect_sum}");
        defects.push(defect_sum);
    }
    // O(h): four times the steps, a quarter of the defect (measured ratio 3.98).
    let ratio = defects[0] / defects[1];
    assert!((ratio - 4.0).abs() < 0.3, "defect ratio {ratio}");
}

#[test]
fn trace_states_and_failures() {
    // Separation branch: the node is open near g = −1 and slips forward after closing.
    let sys = diagonal_system(&[SEPARATION]);
    let mut ev = Incremental::new(&sys, 20);
    let force = |g: f64| &sys.mean_load + &sys.amplitude * g;
    let mut x = Col::zeros(2);
    let mut rows: Vec<TraceRow> = Vec::new();
    ev.segment(&mut x, &force(0.0), &force(1.0), 0.0, 1.0, &mut rows)
        .unwrap();
    ev.segment(&mut x, &force(1.0), &force(-1.0), 1.0, -1.0, &mut rows)
        .unwrap();
    ev.segment(&mut x, &force(-1.0), &force(1.0), -1.0, 1.0, &mut rows)
        .unwrap();
    let (p0, p1) = (SEPARATION.2, SEPARATION.3);
    for r in &rows {
        let p = p0 + p1 * r.g;
        // Open exactly where P0 + P1 g < 0 (grid points avoid the boundary g0 = −0.5
        // apart from g = −0.5 itself, where the node is just closed).
        assert_eq!(r.states[0] == NodeState::Open, p < -1e-12, "g = {}", r.g);
        if r.states[0] == NodeState::Open {
            assert!(r.forces[0].abs() < 1e-14 && r.forces[1].abs() < 1e-14);
        }
    }
    assert!(rows.iter().any(|r| r.states[0] == NodeState::SlipPos));
    assert!(rows.iter().any(|r| r.states[0] == NodeState::SlipNeg));
    assert!(rows.iter().any(|r| r.states[0] == NodeState::Stick));

    // Dimension errors are statuses, not panics.
    let mut bad = Col::zeros(3);
    let e = ev
        .segment(&mut bad, &force(0.0), &force(1.0), 0.0, 1.0, &mut NoTrace)
        .unwrap_err();
    assert!(matches!(e, SegmentFailure::LcpFailed { .. }));
    assert!(Incremental::try_new(&sys, 0).is_err());
}

#[test]
fn step_lcps_of_random_coupled_systems_have_lemkes_solution_only() {
    // Independent check of single steps: for random positive definite coupled Ks
    // (off-diagonals up to ±0.2 k) and f ≤ 0.5, every solution of the step LCP found by
    // enumerating complementary bases gives the same new state (w, net slip) as Lemke's,
    // including open nodes where only the net slip Δv⁺ − Δv⁻ is determined.
    use crackdamp::lcp::{LcpStatus, LemkeOptions, enumerate, lemke};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut opened = 0;
    let mut max_pivots = 0;
    for trial in 0..300 {
        let n = 1 + trial % 3;
        let mut ks = Mat::from_fn(2 * n, 2 * n, |_, _| rng.random_range(-0.2..0.2));
        ks = (&ks + ks.transpose()) * 0.5;
        for i in 0..2 * n {
            ks[(i, i)] = 1.0;
        }
        let fr: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.5)).collect();
        let sys = FrictionSystem::new(ks, fr, Col::zeros(2 * n), Col::zeros(2 * n)).unwrap();
        let m = Incremental::new(&sys, 1).lcp_matrix().clone();
        let (pt, qt): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|_| (rng.random_range(-1.0..2.0), rng.random_range(-2.0..2.0)))
            .unzip();
        let q = Col::from_fn(3 * n, |i| {
            let j = i % n;
            let f = sys.friction[j];
            [pt[j], f * pt[j] + qt[j], f * pt[j] - qt[j]][i / n]
        });
        let s = lemke(&m, &q, &LemkeOptions::default());
        assert_eq!(s.status, LcpStatus::Solved, "trial {trial}");
        max_pivots = max_pivots.max(s.pivots);
        let state = |z: &Col<f64>| Col::from_fn(2 * n, |i| if i < n { z[i] } else { z[i] - z[i + n] });
        let mine = state(&s.z);
        opened += (0..n).filter(|&j| mine[j] > 1e-9).count();
        let all = enumerate(&m, &q, 1e-10);
        assert!(!all.is_empty());
        for z in &all {
            let d = (state(z) - &mine).amax();
            assert!(d <= 1e-9, "trial {trial}: another solution differs by {d}");
        }
    }
    assert!(opened > 20, "the sample should contain open nodes ({opened})");
    assert!(max_pivots <= 3 * 3 * 2, "max pivots {max_pivots}");
}

#[test]
fn unsolvable_step_is_reported_as_no_rate_solution() {
    // One node with an indefinite (but symmetric, positive-diagonal) Ks = [[1, 2], [2, 1]]
    // and f = 0.6, trial forces Qt = 3, Pt = 1 (outside the cone). Backward slip needs
    // s (1 − f b) = Qt − f Pt > 0, impossible with f b = 1.2; forward slip needs
    // s (1 + f b) = −(Qt + f Pt) < 0; opening needs w = (b Qt − Pt)/(1 − b²) = −5/3 < 0.
    // The step LCP has no solution, so Lemke must end on a ray.
    // Built field by field: `FrictionSystem::new` refuses an indefinite stiffness, and this
    // test is about what the solver reports when it is given one anyway.
    let sys = FrictionSystem {
        stiffness: crackdamp::dense::mat_from_rows(2, 2, &[1.0, 2.0, 2.0, 1.0]),
        friction: vec![0.6],
        mean_load: crackdamp::dense::col(&[0.0, 1.0]),
        amplitude: crackdamp::dense::col(&[1.0, 0.0]),
    };
    let mut ev = Incremental::new(&sys, 1);
    let mut x = Col::zeros(2);
    let fa = crackdamp::dense::col(&[0.0, 1.0]);
    let fb = crackdamp::dense::col(&[3.0, 1.0]);
    let e = ev.segment(&mut x, &fa, &fb, 0.0, 3.0, &mut NoTrace).unwrap_err();
    assert_eq!(
        e,
        SegmentFailure::NoRateSolution {
            g: 3.0,
            nodes: vec![0]
        }
    );
    assert_eq!(x, Col::<f64>::zeros(2), "x stays at the last completed step");
    assert!(ev.stats().max_pivots <= 4);
}

#[test]
fn warm_start_saves_pivots_not_accuracy() {
    // The warm start (previous active set, verified by the residual check) must give the
    // same evolution as cold Lemke at every step: the step solutions are unique here.
    let sys = coupled_pair(0.1);
    let force = |g: f64| &sys.mean_load + &sys.amplitude * g;
    let mut traces = Vec::new();
    let mut stats = Vec::new();
    for warm in [true, false] {
        let mut ev = Incremental::new(&sys, 100).with_warm_start(warm);
        let mut x = Col::zeros(4);
        let mut rows: Vec<TraceRow> = Vec::new();
        for (ga, gb) in [(0.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] {
            ev.segment(&mut x, &force(ga), &force(gb), ga, gb, &mut rows)
                .unwrap();
        }
        traces.push(rows);
        stats.push(ev.stats());
    }
    for (a, b) in traces[0].iter().zip(&traces[1]) {
        assert_eq!(a.states, b.states, "g = {}", a.g);
        for (p, q) in a.x.iter().zip(&b.x) {
            assert!((p - q).abs() <= 1e-13, "g = {}: {p} vs {q}", a.g);
        }
        approx::assert_relative_eq!(a.dissipation, b.dissipation, max_relative = 1e-12);
    }
    eprintln!("warm {:?}\ncold {:?}", stats[0], stats[1]);
    assert!(stats[0].warm > stats[0].solves / 2);
    assert!(stats[0].pivots * 10 < stats[1].pivots);
    assert_eq!(stats[1].warm, 0);
}
