//! Open- and closed-face elastic solutions of the higher-order (Galerkin mode) model against
//! closed forms, invariances and the first-order model.

use crackdamp::elastic::MatrixKind;
use crackdamp::galerkin::{
    Faces, FirstOrderElastic, ModeChoice, ModeElastic, ModeLayout, ModeResponse, Projection, choose_modes,
    first_order_response,
};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::loading::Stress;
use crackdamp::material::{Material, Plane};
use crackdamp::samples::{collinear_pair, stacked_pair};
use std::f64::consts::PI;

/// Complete elliptic integrals `(K(k), E(k))` by the arithmetic–geometric mean:
/// `K = π/(2 AGM(1, k'))`, `E = K (1 − Σ_n 2^{n−1} c_n²)`, `c_0 = k`,
/// `c_{n+1} = (a_n − b_n)/2 = c_n²/(4 a_{n+1})` (the second form, free of cancellation).
fn elliptic_ke(k: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    let mut c = k;
    let mut sum = 0.5 * k * k;
    let mut p = 0.5;
    for _ in 0..60 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
        c = c * c / (4.0 * a);
        p *= 2.0;
        sum += p * c * c;
        if c < 1e-17 * a {
            break;
        }
    }
    let kk = PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// Two equal collinear cracks on `c < |x| < b` under remote σ (Westergaard,
/// `Z = σ (z² − λ²)/√((z² − c²)(z² − b²))`, `λ² = b² E(k)/K(k)`, `k = √(1 − c²/b²)`; Tada,
/// Paris & Irwin): `K_outer = σ (b² − λ²) √(π/b)/√(b² − c²)`,
/// `K_inner = σ (λ² − c²) √(π/c)/√(b² − c²)`, mean jump `(4σ/k_s) ((b² + c²)/2 − λ²)/(b − c)`
/// (`k_s` of Eq. 34). The same for mode II with τ.
struct Collinear {
    k_outer: f64,
    k_inner: f64,
    mean: f64,
}

fn collinear_exact(a: f64, gap: f64, ks: f64) -> Collinear {
    let (c, b) = (0.5 * gap, 0.5 * gap + 2.0 * a);
    let (kf, ef) = elliptic_ke((1.0 - c * c / (b * b)).sqrt());
    let l2 = b * b * ef / kf;
    let root = (b * b - c * c).sqrt();
    Collinear {
        k_outer: (b * b - l2) * (PI / b).sqrt() / root,
        k_inner: (l2 - c * c) * (PI / c).sqrt() / root,
        mean: 4.0 / ks * (0.5 * (b * b + c * c) - l2) / (b - c),
    }
}

fn galerkin(set: &CrackSet, mat: &Material, m: usize, faces: Faces, s: &Stress) -> ModeResponse {
    ModeElastic::new(
        set,
        mat,
        ModeLayout::uniform(set.len(), m),
        Projection::Galerkin,
        faces,
    )
    .unwrap()
    .solve(s)
    .unwrap()
}

/// The AGM elliptic integrals against known values (K(1/√2) = 1.854074677301372,
/// E(1/√2) = 1.350643881047675, to 2e-15: a few ulp) and the single-crack limit of the closed form.
#[test]
fn elliptic_integrals_and_closed_form_limits() {
    let (k, e) = elliptic_ke(0.5f64.sqrt());
    assert!((k - 1.854_074_677_301_372).abs() < 2e-15 && (e - 1.350_643_881_047_675).abs() < 2e-15);
    // Legendre's relation E K' + E' K − K K' = π/2 at k = 0.6, k' = 0.8.
    let ((k1, e1), (k2, e2)) = (elliptic_ke(0.6), elliptic_ke(0.8));
    assert!((e1 * k2 + e2 * k1 - k1 * k2 - PI / 2.0).abs() < 1e-14);
    // Far apart, the pair is two isolated cracks: K → √(πa), mean → 2a/k.
    let x = collinear_exact(1.0, 1e4, 1.0);
    assert!((x.k_outer / PI.sqrt() - 1.0).abs() < 1e-7 && (x.mean / 2.0 - 1.0).abs() < 1e-7);
}

/// Independent truth (Westergaard): K_I, K_II at the inner and outer tips of both cracks and
/// the mean opening and slip, gap 0.2 a and 0.05 a. With M = 64 the mean jumps agree to
/// round-off and the SIFs (which sum n c_n, so converge a factor ρ per mode more slowly than
/// the means, ρ² per mode) to 3e-12 (gap 0.2 a) — the bound 1e-10 of σ√(πa) leaves the margin
/// of the slower gap-0.05 a case (1e-9 at M = 64 observed: we use M = 96 there).
#[test]
fn collinear_pair_matches_the_closed_form() {
    let mat = Material::default();
    let a = 1.0;
    for (gap, m) in [(0.2, 64), (0.05, 128)] {
        let set = collinear_pair(a, 2.0 * a + gap * a);
        let x = collinear_exact(a, gap * a, mat.k());
        let scale_k = (PI * a).sqrt();
        for (s, mode_one) in [
            (Stress::new(0.0, 0.0, 1.0), true),
            (Stress::new(0.0, 1.0, 0.0), false),
        ] {
            let r = galerkin(&set, &mat, m, Faces::Open, &s);
            for j in 0..2 {
                let mean = if mode_one { r.w[j] } else { r.v[j] };
                assert!(
                    (mean / x.mean - 1.0).abs() < 1e-12,
                    "gap {gap} crack {j}: {mean} vs {}",
                    x.mean
                );
                let q = r.sif[j];
                let (kp, km) = if mode_one {
                    (q.KI_plus, q.KI_minus)
                } else {
                    (q.KII_plus, q.KII_minus)
                };
                // crack 0 (left): plus tip inner; crack 1 (right): plus tip outer.
                let (want_p, want_m) = if j == 0 {
                    (x.k_inner, x.k_outer)
                } else {
                    (x.k_outer, x.k_inner)
                };
                assert!(
                    (kp - want_p).abs() < 1e-10 * scale_k,
                    "gap {gap} crack {j} plus {kp} vs {want_p}"
                );
                assert!(
                    (km - want_m).abs() < 1e-10 * scale_k,
                    "gap {gap} crack {j} minus {km} vs {want_m}"
                );
                let other = if mode_one {
                    (q.KII_plus, r.v[j])
                } else {
                    (q.KI_plus, r.w[j])
                };
                assert!(
                    other.0.abs() < 1e-13 && other.1.abs() < 1e-13,
                    "no mode coupling on a line"
                );
            }
        }
    }
}

/// Exponential convergence in M (gap 0.2 a, mean opening): errors at M = 2, 4, 8, 16 are
/// 2.5e-3, 9.6e-5, 2.3e-7, 3.2e-12 of the exact mean, a factor of about 4 per added mode
/// (theory: ρ² = 3.47 per mode, ρ = 1.2 + √0.44 the Bernstein parameter of the neighbour's
/// tip, the error being a round trip through both cracks). Asserted: each doubling gains at
/// least a factor 3 per added mode.
#[test]
fn convergence_in_modes_is_exponential() {
    let mat = Material::default();
    let set = collinear_pair(1.0, 2.2);
    let x = collinear_exact(1.0, 0.2, mat.k());
    let err = |m: usize| {
        (galerkin(&set, &mat, m, Faces::Open, &Stress::new(0.0, 0.0, 1.0)).w[0] / x.mean - 1.0).abs()
    };
    let e: Vec<f64> = [2, 4, 8, 16].iter().map(|&m| err(m)).collect();
    for (i, m) in [2i32, 4, 8].iter().enumerate() {
        assert!(
            e[i + 1] <= e[i] * 3f64.powi(-m),
            "M = {m} → {}: {} → {}",
            2 * m,
            e[i],
            e[i + 1]
        );
    }
    assert!(e[3] < 1e-11, "{e:?}");
}

/// A single crack under any uniform remote stress: the load is mode 1 only and the self
/// block diagonal, so every higher amplitude is exactly zero for every M, and the SIFs are
/// σ√(πa), τ√(πa) at both tips (1e-14: a few operations on O(1) values).
#[test]
fn single_crack_is_exact_for_every_m() {
    let mat = Material::default();
    for (phi, s) in [
        (0.0, Stress::new(0.3, -0.8, 1.7)),
        (0.7, Stress::new(-1.0, 0.4, 2.0)),
    ] {
        let set = CrackSet::new(vec![Crack::new(0.3, -0.2, 0.6, phi)]).unwrap();
        let (s2, c2) = (2.0 * phi).sin_cos();
        let sig = 0.5 * (s.sxx + s.syy) - 0.5 * (s.sxx - s.syy) * c2 - s.sxy * s2;
        let tau = -0.5 * (s.sxx - s.syy) * s2 + s.sxy * c2;
        let want = (PI * 0.6f64).sqrt();
        for m in [1, 2, 5, 12] {
            for faces in [Faces::Open, Faces::Closed] {
                let r = galerkin(&set, &mat, m, faces, &s);
                assert!(r.slip[0][1..].iter().chain(&r.opening[0][1..]).all(|&x| x == 0.0));
                let q = r.sif[0];
                let ki = if faces == Faces::Open { sig * want } else { 0.0 };
                for (got, w) in [
                    (q.KI_plus, ki),
                    (q.KI_minus, ki),
                    (q.KII_plus, tau * want),
                    (q.KII_minus, tau * want),
                ] {
                    assert!(
                        (got - w).abs() < 1e-14 * want * 3.0,
                        "M {m} {faces:?}: {got} vs {w}"
                    );
                }
            }
        }
    }
}

fn random_set(n: usize, target: f64, seed: u64) -> CrackSet {
    use crackdamp::population::{PopulationSpec, generate};
    let spec = PopulationSpec {
        n,
        mean_a: 0.05,
        target_interaction: Some(target),
        // segments at least 0.04 ā apart, so no pair is near-touching
        gap: 0.002,
        ..Default::default()
    };
    (seed..seed + 500)
        .find_map(|s| generate(&spec, s).ok())
        .expect("a set at this density")
        .set
}

fn asymmetry(c: &[[f64; 3]; 3]) -> f64 {
    let m = c.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    let w = (0..9)
        .map(|k| (c[k / 3][k % 3] - c[k % 3][k / 3]).abs())
        .fold(0.0, f64::max);
    w / m
}

/// Reciprocity: the cracks' compliance is symmetric for open and closed faces (the Galerkin
/// stiffness is symmetric to 1e-13 k, so the compliance to about 1e-12 of its largest entry
/// after the solve, which amplifies by the condition number, about 10 here).
#[test]
fn compliance_is_reciprocal() {
    let mat = Material::default();
    let set = random_set(10, 0.5, 11);
    let layout = choose_modes(&set, &mat, ModeChoice::Auto { tol: 1e-8 }).unwrap();
    for faces in [Faces::Open, Faces::Closed] {
        let e = ModeElastic::new(&set, &mat, layout.clone(), Projection::Galerkin, faces).unwrap();
        let c = e.compliance(1.0);
        assert!(asymmetry(&c) < 1e-12, "{faces:?}: {c:?}");
    }
}

/// Rotating the whole problem (cracks and stress) leaves every mean jump and SIF unchanged;
/// scaling lengths by L and μ by G scales jumps by L·(stress)/G and SIFs by √L, the mode
/// counts unchanged (1e-12 relative: the assembly and solve in another frame differ by
/// round-off amplified by the condition number).
#[test]
fn rotation_and_scaling_invariance() {
    let mat = Material::default();
    let set = random_set(8, 0.5, 5);
    let s = Stress::new(0.3, 0.7, -0.5);
    let layout = choose_modes(&set, &mat, ModeChoice::default()).unwrap();
    let base = ModeElastic::new(&set, &mat, layout.clone(), Projection::Galerkin, Faces::Open)
        .unwrap()
        .solve(&s)
        .unwrap();
    let iso = |j: usize| 2.0 * set.cracks()[j].a / mat.k();
    let th = 0.83;
    let rot = set.transformed(th, 0.4, -1.1).unwrap();
    assert_eq!(choose_modes(&rot, &mat, ModeChoice::default()).unwrap(), layout);
    let r = ModeElastic::new(&rot, &mat, layout.clone(), Projection::Galerkin, Faces::Open)
        .unwrap()
        .solve(&s.rotated(th))
        .unwrap();
    let (l, g) = (1e3, 7.0);
    let big: Vec<Crack> = set
        .cracks()
        .iter()
        .map(|c| Crack::new(c.x * l, c.y * l, c.a * l, c.phi))
        .collect();
    let big = CrackSet::new(big).unwrap();
    let mat2 = Material::new(g * mat.mu, mat.nu, Plane::Strain).unwrap();
    assert_eq!(choose_modes(&big, &mat2, ModeChoice::default()).unwrap(), layout);
    let sc = ModeElastic::new(&big, &mat2, layout, Projection::Galerkin, Faces::Open)
        .unwrap()
        .solve(&s)
        .unwrap();
    for j in 0..set.len() {
        for (x, y, z) in [(base.v[j], r.v[j], sc.v[j]), (base.w[j], r.w[j], sc.w[j])] {
            assert!((x - y).abs() < 1e-12 * iso(j), "rotation, crack {j}: {x} vs {y}");
            assert!(
                (x - z * g / l).abs() < 1e-12 * iso(j),
                "scaling, crack {j}: {x} vs {}",
                z * g / l
            );
        }
        let kj = (PI * set.cracks()[j].a).sqrt();
        let (p, q, u) = (base.sif[j], r.sif[j], sc.sif[j]);
        for (x, y, z) in [
            (p.KI_plus, q.KI_plus, u.KI_plus),
            (p.KII_minus, q.KII_minus, u.KII_minus),
        ] {
            assert!(
                (x - y).abs() < 1e-11 * kj && (x - z / l.sqrt()).abs() < 1e-11 * kj,
                "SIF crack {j}"
            );
        }
    }
}

/// The first-order model's error on the mean jumps, against the converged model (M = 64),
/// as quoted for the higher-order model: crack semi-length a,
/// - collinear pair, gap 0.2 a between the inner tips, mean opening under σ_yy: +1.75 %;
/// - stacked pair (parallel, one above the other at distance a), mean slip under σ_xy: −4.7 %;
/// - collinear pair, gap 0.05 a, mean opening: +3.7 %.
///
/// Asserted to the quoted digits (rounding bands), on the symmetric first-order K (the one
/// the frictional system uses; equal to the raw K for these symmetric pairs).
#[test]
fn first_order_error_on_the_quoted_pairs() {
    let mat = Material::default();
    let cases = [
        (
            collinear_pair(1.0, 2.2),
            Stress::new(0.0, 0.0, 1.0),
            true,
            1.745,
            1.755,
        ),
        (
            stacked_pair(1.0, 1.0),
            Stress::new(0.0, 1.0, 0.0),
            false,
            -4.75,
            -4.65,
        ),
        (
            collinear_pair(1.0, 2.05),
            Stress::new(0.0, 0.0, 1.0),
            true,
            3.65,
            3.75,
        ),
    ];
    for (set, s, opening, lo, hi) in cases {
        let r = galerkin(&set, &mat, 64, Faces::Open, &s);
        let (v, w) = first_order_response(&set, &mat, &s, MatrixKind::Symmetric, Faces::Open).unwrap();
        let (fo, conv) = if opening { (w[0], r.w[0]) } else { (v[0], r.v[0]) };
        let pct = 100.0 * (fo / conv - 1.0);
        assert!(pct > lo && pct < hi, "{pct} % not in ({lo}, {hi})");
    }
}

/// Galerkin M = 1 is not the first-order model: it weights the neighbour's traction by the
/// elliptic mode shape instead of averaging it. Measured differences of the mean jump,
/// Galerkin(M = 1)/first-order − 1: collinear gap 0.2 a (opening) −2.58 %, stacked at a (slip)
/// +1.49 %; asserted to ±0.01 %. And the moment projection with M = 1 is the first-order
/// model (closed and open faces, 1e-12 relative: the same matrix to 1e-12 k).
#[test]
fn galerkin_one_mode_versus_first_order() {
    let mat = Material::default();
    let cases = [
        (collinear_pair(1.0, 2.2), Stress::new(0.0, 0.0, 1.0), true, -2.58),
        (stacked_pair(1.0, 1.0), Stress::new(0.0, 1.0, 0.0), false, 1.492),
    ];
    for (set, s, opening, want) in cases {
        let r = galerkin(&set, &mat, 1, Faces::Open, &s);
        let (v, w) = first_order_response(&set, &mat, &s, MatrixKind::Raw, Faces::Open).unwrap();
        let (fo, g1) = if opening { (w[0], r.w[0]) } else { (v[0], r.v[0]) };
        let pct = 100.0 * (g1 / fo - 1.0);
        assert!((pct - want).abs() < 0.01, "{pct} % vs {want} %");
        for faces in [Faces::Open, Faces::Closed] {
            let m = ModeElastic::new(&set, &mat, ModeLayout::uniform(2, 1), Projection::Moment, faces)
                .unwrap()
                .solve(&s)
                .unwrap();
            let (v, w) = first_order_response(&set, &mat, &s, MatrixKind::Raw, faces).unwrap();
            for j in 0..2 {
                assert!(
                    (m.v[j] - v[j]).abs() < 1e-12 * 2.0 / mat.k()
                        && (m.w[j] - w[j]).abs() < 1e-12 * 2.0 / mat.k()
                );
            }
        }
    }
}

/// Closed frictionless faces: no opening, and on a collinear pair the slip is the open pair's
/// mode II solution (slip and opening decouple on a line), for either model; a single
/// closed crack has v = 2aτ/k whatever the normal stress.
#[test]
fn closed_faces() {
    let mat = Material::default();
    let set = collinear_pair(1.0, 2.2);
    let x = collinear_exact(1.0, 0.2, mat.k());
    let s = Stress::new(-0.4, 1.0, -2.0);
    let r = galerkin(&set, &mat, 64, Faces::Closed, &s);
    assert!(r.w.iter().all(|&w| w == 0.0));
    assert!((r.v[1] / x.mean - 1.0).abs() < 1e-12);
    let fo = FirstOrderElastic::new(&set, &mat, MatrixKind::Symmetric, Faces::Closed).unwrap();
    let (v, w) = fo.jumps(&s);
    let (vo, _) = first_order_response(
        &set,
        &mat,
        &Stress::new(0.0, 1.0, 0.0),
        MatrixKind::Symmetric,
        Faces::Open,
    )
    .unwrap();
    assert!(w.iter().all(|&w| w == 0.0) && (v[0] - vo[0]).abs() < 1e-14 * vo[0].abs());
    let one = CrackSet::new(vec![Crack::new(0.0, 0.0, 0.5, 0.0)]).unwrap();
    let (v, _) = first_order_response(&one, &mat, &s, MatrixKind::Symmetric, Faces::Closed).unwrap();
    assert!((v[0] - 2.0 * 0.5 * 1.0 / mat.k()).abs() < 1e-15);
}

/// `--modes auto` meets its target: on random sets with I = 0.2, 0.4, 0.6 (N = 12), the auto
/// layout's mean jumps differ from a reference with M_j + 6 modes on every crack by at most
/// tol × the crack's isolated response (2 a_j |S|/k, |S| the largest principal stress
/// magnitude), for tol = 1e-6 and 1e-4.
#[test]
fn auto_modes_meet_the_tolerance() {
    let mat = Material::default();
    let s = Stress::new(0.3, 0.7, -0.5);
    let smax = {
        let (c, r) = (
            0.5 * (s.sxx + s.syy),
            (0.25 * (s.sxx - s.syy).powi(2) + s.sxy * s.sxy).sqrt(),
        );
        (c + r).abs().max((c - r).abs())
    };
    for (target, seed) in [(0.2, 1u64), (0.4, 2), (0.6, 3), (0.6, 40)] {
        let set = random_set(12, target, seed);
        for tol in [1e-6, 1e-4] {
            let lay = choose_modes(&set, &mat, ModeChoice::Auto { tol }).unwrap();
            let reference = ModeLayout::new(lay.all_modes().iter().map(|m| m + 6).collect());
            let r1 = ModeElastic::new(&set, &mat, lay.clone(), Projection::Galerkin, Faces::Open)
                .unwrap()
                .solve(&s)
                .unwrap();
            let r2 = ModeElastic::new(&set, &mat, reference, Projection::Galerkin, Faces::Open)
                .unwrap()
                .solve(&s)
                .unwrap();
            for j in 0..set.len() {
                let iso = 2.0 * set.cracks()[j].a * smax / mat.k();
                let e = (r1.v[j] - r2.v[j]).abs().max((r1.w[j] - r2.w[j]).abs()) / iso;
                assert!(
                    e <= tol,
                    "I {target} tol {tol} crack {j}: {e:e} with modes {:?}",
                    lay.all_modes()
                );
            }
        }
    }
}

/// A small crack near the tip of a large one: the auto counts against the empirically
/// minimal counts (the fewest modes on one crack, the other at 60, for which every mean jump
/// is within 1e-6 of its isolated response of the 60/60 solution). Measured: it is the
/// LARGE crack that needs more modes — it must resolve, on its own scale a_L, the response
/// localised at its tip within the gap g ≪ a_L (Bernstein parameter 1 + √(2g/a_L)-ish of the
/// small crack in its frame), while the small crack sees the large one's tip at distance
/// g/a_s. The auto choice must be sufficient (≥ the empirical count) and not wasteful
/// (≤ empirical + 5: the 100× safety factor of the estimate costs `ln 100/(2 ln ρ)`, 2–4 modes
/// at these ρ), and give the large crack more modes than the small one.
#[test]
fn small_crack_beside_a_large_one() {
    let mat = Material::default();
    let s = Stress::new(0.3, 0.7, -0.5);
    for (asml, gap) in [(0.2, 0.05), (0.1, 0.05), (0.3, 0.1)] {
        let set = CrackSet::new(vec![
            Crack::new(0.0, 0.0, 1.0, 0.0),
            Crack::new(1.0 + gap + asml, 0.0, asml, 0.3),
        ])
        .unwrap();
        let auto = choose_modes(&set, &mat, ModeChoice::Auto { tol: 1e-6 }).unwrap();
        let solve = |m: Vec<usize>| {
            ModeElastic::new(&set, &mat, ModeLayout::new(m), Projection::Galerkin, Faces::Open)
                .unwrap()
                .solve(&s)
                .unwrap()
        };
        let reference = solve(vec![60, 60]);
        let mut need = [0usize; 2];
        for (c, nd) in need.iter_mut().enumerate() {
            *nd = (1..60)
                .find(|&m| {
                    let mut v = vec![60, 60];
                    v[c] = m;
                    let r = solve(v);
                    (0..2).all(|j| {
                        let iso = 2.0 * set.cracks()[j].a / mat.k();
                        (r.v[j] - reference.v[j])
                            .abs()
                            .max((r.w[j] - reference.w[j]).abs())
                            < 1e-6 * iso
                    })
                })
                .unwrap();
        }
        let m = auto.all_modes();
        for c in 0..2 {
            assert!(
                m[c] >= need[c] && m[c] <= need[c] + 5,
                "a_s {asml}: auto {m:?}, needed {need:?}"
            );
        }
        assert!(m[0] > m[1], "a_s {asml}: auto {m:?}");
    }
}

/// One first-order solver for both face conditions (`elastic::OpenCracks`), and an
/// unsymmetric matrix is never given to a Cholesky factorisation (which reads one triangle):
/// on a random set (unequal cracks, so the raw K is unsymmetric) the raw-K solutions of
/// open and closed faces satisfy `K x = −F^w` (open) and `A v = −Q^w` (closed) with the full
/// raw matrix to 1e-12 of `‖F‖∞` (a backward-stable LU of a matrix of condition about 10),
/// and the moment projection with one mode, an unsymmetric mode stiffness, gives the same
/// jumps to 1e-12 relative. (The closed raw solve and the moment solve tried a Cholesky
/// factorisation first, which reads the lower triangle as if the matrix were symmetric.)
#[test]
fn raw_first_order_and_moment_solves_use_the_whole_matrix() {
    use crackdamp::elastic::OpenCracks;
    use crackdamp::influence::stiffness_raw;
    use crackdamp::loading::nodal_forces;
    let mat = Material::default();
    let set = random_set(8, 0.4, 3);
    let n = set.len();
    let k = stiffness_raw(&set, &mat);
    let s = Stress::new(0.3, 0.7, -0.5);
    let f = nodal_forces(&set, &s);
    let fmax = f.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for faces in [Faces::Open, Faces::Closed] {
        let solver = OpenCracks::with_faces(&set, &mat, MatrixKind::Raw, faces, None).unwrap();
        let (v, w) = solver.jumps(&s);
        let x: Vec<f64> = v.iter().chain(&w).copied().collect();
        let rows = if faces == Faces::Open { 2 * n } else { n };
        for r in 0..rows {
            let res: f64 = f[r] + (0..2 * n).map(|c| k[(r, c)] * x[c]).sum::<f64>();
            assert!(res.abs() < 1e-12 * fmax, "{faces:?} row {r}: {res}");
        }
        let old = FirstOrderElastic::new(&set, &mat, MatrixKind::Raw, faces).unwrap();
        assert_eq!(old.jumps(&s), (v.clone(), w.clone()));
        let m = ModeElastic::new(&set, &mat, ModeLayout::uniform(n, 1), Projection::Moment, faces)
            .unwrap()
            .solve(&s)
            .unwrap();
        let scale = x.iter().fold(0.0f64, |a, y| a.max(y.abs()));
        for j in 0..n {
            assert!((m.v[j] - v[j]).abs() < 1e-12 * scale && (m.w[j] - w[j]).abs() < 1e-12 * scale);
        }
    }
}
