//! Tests of the exact solver's trust properties: proven uniqueness on the initial ramp,
//! invariance under units, and exact per-node segment records.

use super::Exact;
use crate::dense::Col;
use crate::geometry::{Crack, CrackSet};
use crate::loading::{LoadCase, Stress};
use crate::material::Material;
use crate::solver::cycle::{CycleOptions, CycleResult, LoadProgram, run_cycles};
use crate::solver::{Evolver, NoTrace};
use crate::system::{Coupling, FrictionSystem};
use crate::test_support::rejection_set;

fn run(sys: &FrictionSystem, lambda: f64) -> CycleResult {
    let program = LoadProgram::proportional(sys, lambda);
    run_cycles(sys, &program, None, &CycleOptions::default(), &mut NoTrace)
}

fn system(set: &CrackSet, mat: &Material, case: &LoadCase) -> FrictionSystem {
    FrictionSystem::from_load_case(set, mat, case, Coupling::Full).unwrap()
}

/// The start `S0 = (−1, 0.6, −0.5)` is not admissible from `v = 0` (shear above friction),
/// so every run begins with the ramp from the virgin state, whose rate problem has all N
/// nodes at the apex (4^N modes, beyond enumeration for N ≥ 7). The small-friction test
/// must prove it unique: no unverified event, for every N.
#[test]
fn ramp_from_the_virgin_state_is_proven_unique() {
    let case = LoadCase::new(0.4, Stress::new(-1.0, 0.6, -0.5), Stress::new(0.0, 1.0, 0.0));
    for (n, seed) in [(7, 1), (12, 3), (30, 2), (80, 5)] {
        let sys = system(&rejection_set(n, seed), &Material::default(), &case);
        let res = run(&sys, 0.8);
        assert!(res.initial_ramp_used, "N = {n}");
        assert!(res.converged, "N = {n}: {:?}", res.failure);
        assert_eq!(res.unverified_events, 0, "N = {n}");
    }
}

/// The same set with every length times `l`, in a material with shear modulus `mu`,
/// loaded with stress scale `p0`.
fn scaled_run(
    set: &CrackSet,
    case: &LoadCase,
    lambda: f64,
    (mu, p0, l): (f64, f64, f64),
) -> (CycleResult, f64) {
    let cracks: Vec<Crack> = set
        .cracks()
        .iter()
        .map(|c| Crack::new(c.x * l, c.y * l, c.a * l, c.phi))
        .collect();
    let set = CrackSet::new(cracks).unwrap();
    let mat = Material {
        mu,
        ..Material::default()
    };
    let sys = system(&set, &mat, &case.with_p0(p0));
    let res = run(&sys, lambda);
    let w_star = res.w.map_or(f64::NAN, |w| mat.w_star(w, p0, set.mean_a()));
    (res, w_star)
}

/// Units: (μ, p0, all lengths) scaled independently by 1e-9 … 1e12 give the same W* (to
/// 1e-9 relative: the scalings are not powers of two, so each product rounds differently,
/// ~1e-16 per operation over a few hundred events), and identical β, status and event
/// counts (every decision uses a tolerance relative to the problem's own scales).
#[test]
fn results_do_not_depend_on_units() {
    let cases = [
        (
            LoadCase::new(0.6, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0)),
            1.5,
        ),
        (
            LoadCase::new(0.4, Stress::new(-1.0, 0.6, -0.5), Stress::new(0.0, 1.0, 0.0)),
            0.8,
        ),
        (
            LoadCase::new(0.3, Stress::new(-1.0, 0.2, -0.4), Stress::new(0.3, 0.8, -0.2)),
            1.0,
        ),
    ];
    let scales = [
        (3e10, 1e8, 1e-3),
        (1e12, 1e-9, 1.0),
        (1e-9, 1e12, 1e12),
        (1e6, 1.0, 1e-9),
        (1.0, 1e-9, 1e-9),
    ];
    for (k, (case, lambda)) in cases.iter().enumerate() {
        let set = rejection_set(10 + 4 * k, 40 + k as u64);
        let (base, w_base) = scaled_run(&set, case, *lambda, (1.0, 1.0, 1.0));
        assert!(base.converged, "case {k}: {:?}", base.failure);
        for s in scales {
            let (res, w) = scaled_run(&set, case, *lambda, s);
            assert_eq!(
                res.status, base.status,
                "case {k}, scales {s:?}: {:?}",
                res.failure
            );
            assert_eq!(res.events, base.events, "case {k}, scales {s:?}");
            assert_eq!(res.cycles, base.cycles, "case {k}, scales {s:?}");
            assert_eq!(
                res.active_last_cycle, base.active_last_cycle,
                "case {k}, scales {s:?}"
            );
            assert_eq!(res.unverified_events, 0);
            assert!(
                (w - w_base).abs() <= 1e-9 * w_base.abs().max(1e-300),
                "case {k}, {s:?}: {w} vs {w_base}"
            );
        }
    }
}

/// The per-node records of a segment are exact sums over its pieces: the node
/// dissipations add up to the segment's, the slip variation bounds the net slip change,
/// and the largest opening bounds the opening at both ends.
#[test]
fn segment_records_per_node() {
    let case = LoadCase::new(0.4, Stress::new(-1.0, 0.6, -0.5), Stress::new(0.0, 1.0, 0.0));
    let sys = system(&rejection_set(20, 9), &Material::default(), &case);
    let n = sys.n();
    let mut ev = Exact::new(&sys);
    let mut x = Col::zeros(2 * n);
    let zero = Col::zeros(2 * n);
    let up = &sys.mean_load + &sys.amplitude * 0.8;
    ev.segment(&mut x, &zero, &sys.mean_load, 0.0, 0.0, &mut NoTrace)
        .unwrap();
    let x0 = x.clone();
    let rep = ev
        .segment(&mut x, &sys.mean_load, &up, 0.0, 1.0, &mut NoTrace)
        .unwrap();
    assert!(rep.events > 0);
    let sum: f64 = rep.node_dissipation.iter().sum();
    // Same terms summed in another order: round-off of a few hundred terms.
    assert!((sum - rep.dissipation).abs() <= 1e-12 * rep.dissipation.abs().max(1e-300));
    for j in 0..n {
        assert!(rep.slip_variation[j] >= (x[j] - x0[j]).abs() * (1.0 - 1e-12));
        assert!(rep.max_opening[j] >= x[n + j] && rep.max_opening[j] >= x0[n + j]);
        assert!(rep.node_dissipation[j] >= -1e-12 * rep.dissipation.abs());
    }
    assert!(
        rep.max_opening.iter().any(|&w| w > 0.0),
        "the leg opens some crack"
    );
}

/// The AVX2 copies of the kernels give the bits of plain scalar loops in the same order
/// (same rounded products and sums), on lengths around the vector widths and on values of
/// mixed signs and magnitudes, with zeros, subnormals and huge values among them.
#[test]
fn simd_matches_scalar() {
    use super::simd::{axpy, axpy_terms, dot, dot_ref};
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
        match seed % 17 {
            0 => 0.0,
            1 => 5e-324,
            2 => 1e300,
            _ => (u - 0.5) * 10f64.powi((seed % 40) as i32 - 20),
        }
    };
    for len in [0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 64, 97, 300] {
        for _ in 0..20 {
            let x: Vec<f64> = (0..len).map(|_| next()).collect();
            let mut out: Vec<f64> = (0..len).map(|_| next()).collect();
            let a = next();
            let mut want = out.clone();
            for (o, v) in want.iter_mut().zip(&x) {
                *o += a * v;
            }
            axpy(&mut out, a, &x);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out), bits(&want), "axpy, length {len}");
            let cols: Vec<Vec<f64>> = (0..9).map(|_| (0..len).map(|_| next()).collect()).collect();
            if len >= 4 {
                pass4_matches(&cols, &mut next);
            }
            // Several columns into one vector, four at a time: the bits of one axpy each.
            for terms in 1..=cols.len() {
                let coef: Vec<f64> = (0..terms).map(|_| next()).collect();
                let mut want = out.clone();
                for (c, col) in coef.iter().zip(&cols) {
                    axpy(&mut want, *c, col);
                }
                let mut got = out.clone();
                axpy_terms(&mut got, coef.iter().zip(&cols).map(|(c, col)| (*c, &col[..])));
                assert_eq!(bits(&got), bits(&want), "axpy_terms, {terms} terms, length {len}");
            }
            let d = dot(&cols[0], &x);
            assert_eq!(
                d.to_bits(),
                dot_ref(&cols[0], &x, 8).to_bits(),
                "dot, length {len}"
            );
        }
    }
}

/// [`pass4`](super::simd::pass4) (AVX2 when the CPU has it) and its plain copy against
/// one `axpy` per column for each right-hand side and [`dot_ref`](super::simd::dot_ref)
/// (4 lanes) for each left row, bit for bit, for 0–3 right-hand sides and 0–5 rows.
fn pass4_matches(cols: &[Vec<f64>], next: &mut impl FnMut() -> f64) {
    use super::simd::{axpy, dot_ref, pass4, pass4_body};
    let m = cols[0].len();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for j in [0, m / 2 - m / 2 % 4, m - 4] {
        let four = [
            &cols[j % 9][..],
            &cols[(j + 1) % 9],
            &cols[(j + 2) % 9],
            &cols[(j + 3) % 9],
        ];
        for (nb, nl) in [(0, 1), (1, 0), (1, 1), (2, 2), (3, 5), (0, 3)] {
            let bs: Vec<f64> = (0..nb * m).map(|_| next()).collect();
            let ys: Vec<f64> = (0..nl * m).map(|_| next()).collect();
            let outs0: Vec<f64> = (0..nb * m).map(|_| next()).collect();
            let mut want = outs0.clone();
            for v in 0..nb {
                for (d, col) in four.iter().enumerate() {
                    axpy(&mut want[v * m..(v + 1) * m], bs[v * m + j + d], col);
                }
            }
            let mut want_left = vec![0.0; nl * m];
            for l in 0..nl {
                for (d, col) in four.iter().enumerate() {
                    want_left[l * m + j + d] = dot_ref(col, &ys[l * m..(l + 1) * m], 4);
                }
            }
            for fast in [true, false] {
                let (mut outs, mut left) = (outs0.clone(), vec![0.0; nl * m]);
                if fast {
                    pass4(four, j, &bs, &mut outs, &ys, &mut left);
                } else {
                    pass4_body(four, j, &bs, &mut outs, &ys, &mut left);
                }
                assert_eq!(
                    bits(&outs),
                    bits(&want),
                    "pass4 solves, m {m}, {nb} rhs, fast {fast}"
                );
                assert_eq!(
                    bits(&left),
                    bits(&want_left),
                    "pass4 lefts, m {m}, {nl} rows, fast {fast}"
                );
            }
        }
    }
}
