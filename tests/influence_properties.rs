//! Physical properties of the Kachanov stiffness (`src/influence.rs`): collinear cracks
//! amplify and stacked cracks shield, invariance under rigid motion, φ + π and reflection,
//! scaling with k, the skew ratio of close pairs, symmetry (exact in the far field, bounded
//! otherwise, explained by the elliptic weight's reciprocity), and assembly consistent with
//! the pair functions and independent of the thread count.
//!
//! Sign conventions (errata): `P_j = -∫ σ_y'y' ds`, `Q_j = -∫ σ_x'y' ds` in crack j's frame;
//! face pressure `p̂ = k w_i / (2 a_i)`, face shear `q̂ = k v_i / (2 a_i)` (Eq. 9).

mod common;

use common::westergaard::*;
use crackdamp::dense::{Mat, MatExt};
use crackdamp::geometry::{Crack, CrackSet};
use crackdamp::influence::{
    FAR_FIELD_C, far_field_ok, pair, pair_exact, skew_ratio, stiffness_raw, symmetric_part,
};
use crackdamp::material::{Material, Plane};
use crackdamp::samples::gap_set_in_box;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------
// 3. Physical checks: amplification and shielding.
// ---------------------------------------------------------------------------------------

fn mat() -> Material {
    Material::new(1.0, 0.25, Plane::Strain).unwrap()
}

/// Open-crack openings under unit remote tension normal to the cracks (all cracks in
/// these sets share the angle of crack 0).
fn openings(set: &CrackSet, kind: crackdamp::elastic::MatrixKind) -> Vec<f64> {
    let s = crackdamp::loading::Stress::new(0.0, 0.0, 1.0).rotated(set.cracks()[0].phi);
    crackdamp::elastic::elastic_response(set, &mat(), &s, kind)
        .unwrap()
        .w
}

/// Collinear cracks amplify each other (C_ji < 0, openings above the isolated value
/// `2 a σ / k`), stacked parallel cracks shield each other (C_ji > 0, openings below it),
/// for several spacings, sizes and orientations, with raw and symmetric K.
#[test]
fn collinear_amplify_stacked_shield() {
    use crackdamp::elastic::MatrixKind;
    let k = mat().k();
    for (ai, aj) in [(1.0, 1.0), (1.0, 0.3), (0.5, 2.0)] {
        for rel in [1.05, 1.5, 3.0] {
            for phi in [0.0, 0.8, -2.5] {
                let d = rel * (ai + aj);
                let t = C64::from_polar(d, phi);
                let n = C64::from_polar(d, phi + PI / 2.0);
                for (stacked, off) in [(false, t), (true, n)] {
                    let set = CrackSet::new(vec![
                        Crack::new(0.0, 0.0, ai, phi),
                        Crack::new(off.re, off.im, aj, phi),
                    ])
                    .unwrap();
                    let kk = stiffness_raw(&set, &mat());
                    let (c10, c01) = (kk[(3, 2)], kk[(2, 3)]);
                    for kind in [MatrixKind::Raw, MatrixKind::Symmetric] {
                        let w = openings(&set, kind);
                        let iso = [2.0 * ai / k, 2.0 * aj / k];
                        if stacked {
                            assert!(c10 > 0.0 && c01 > 0.0, "stacked C {c10} {c01}");
                            assert!(w[0] < iso[0] && w[1] < iso[1], "stacked w {w:?} vs {iso:?}");
                        } else {
                            assert!(c10 < 0.0 && c01 < 0.0, "collinear C {c10} {c01}");
                            assert!(w[0] > iso[0] && w[1] > iso[1], "collinear w {w:?} vs {iso:?}");
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// 4. Invariances.
// ---------------------------------------------------------------------------------------

fn max_abs_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).amax()
}

/// K is expressed in the cracks' local frames, so a rigid rotation + translation of the
/// whole set leaves it unchanged. Tolerance 1e-11 k: the transformed coordinates carry
/// rounding of a few ulp of |x| ≤ 20, and with gaps ≥ 0.05 the coefficients' sensitivity
/// to position is O(k / gap), giving O(1e-13 k) differences.
#[test]
fn stiffness_invariant_under_rigid_motion() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let m = mat();
    let k = m.k();
    for _ in 0..5 {
        let set = gap_set_in_box(&mut rng, 12, 3.0, 0.05);
        let kk = stiffness_raw(&set, &m);
        for (th, dx, dy) in [
            (0.7, 3.0, -2.0),
            (-2.9, -10.0, 5.5),
            (PI, 0.0, 0.0),
            (1e-3, 1e3, 1e3),
        ] {
            let moved = set.transformed(th, dx, dy).unwrap();
            let err = max_abs_diff(&kk, &stiffness_raw(&moved, &m)) / k;
            assert!(
                err < 1e-11,
                "rigid motion ({th}, {dx}, {dy}) changed K by {err:e} k"
            );
        }
    }
}

/// `phi → phi + π` describes the same crack with its local axes reversed (x_i → -x_i,
/// y_i → -y_i). The "upper" face becomes the old lower face *and* the tangent reverses, so
/// `v = [u·t]` and `w = [u·n]` are unchanged (two sign flips each), and `σ_x'y'`, `σ_y'y'`
/// are unchanged under a rotation by π: K is invariant, for any crack flipped alone or all
/// together. Tolerance 1e-12 k (rounding of `phi + π`, sensitivity O(k)).
#[test]
fn stiffness_invariant_under_phi_plus_pi() {
    let mut rng = ChaCha8Rng::seed_from_u64(78);
    let m = mat();
    let k = m.k();
    let set = gap_set_in_box(&mut rng, 10, 2.5, 0.05);
    let kk = stiffness_raw(&set, &m);
    for flip in 0..=set.len() {
        let cracks: Vec<Crack> = set
            .cracks()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if i == flip || flip == set.len() {
                    Crack::new(c.x, c.y, c.a, c.phi + PI)
                } else {
                    *c
                }
            })
            .collect();
        let err = max_abs_diff(&kk, &stiffness_raw(&CrackSet::new(cracks).unwrap(), &m)) / k;
        assert!(err < 1e-12, "flipping crack {flip} changed K by {err:e} k");
    }
}

/// Mirror image `y → -y`, `phi → -phi`: slips reverse (`v → -v`, the upper face becomes
/// the lower one but the tangent is kept) and shear forces reverse (`σ_x'y' → -σ_x'y'`),
/// while openings and normal forces are kept. Hence `A, C` are unchanged and `B, D` change
/// sign (K → S K S, S = diag(-I, I)). Tolerance as for rigid motions.
#[test]
fn stiffness_under_reflection() {
    let mut rng = ChaCha8Rng::seed_from_u64(79);
    let m = mat();
    let k = m.k();
    let set = gap_set_in_box(&mut rng, 10, 2.5, 0.05);
    let n = set.len();
    let kk = stiffness_raw(&set, &m);
    let mirrored = CrackSet::new(
        set.cracks()
            .iter()
            .map(|c| Crack::new(c.x, -c.y, c.a, -c.phi))
            .collect(),
    )
    .unwrap();
    let km = stiffness_raw(&mirrored, &m);
    let mut worst: f64 = 0.0;
    for r in 0..2 * n {
        for c in 0..2 * n {
            let sign = if (r < n) == (c < n) { 1.0 } else { -1.0 };
            worst = worst.max((km[(r, c)] - sign * kk[(r, c)]).abs() / k);
        }
    }
    assert!(worst < 1e-12, "reflection: {worst:e}");
}

/// K scales as `mu / (kappa + 1)`: K/k is the same for any material and either plane
/// state (relative 1e-14: K is k times a geometric factor, one rounding per product).
#[test]
fn stiffness_scales_with_k() {
    let mut rng = ChaCha8Rng::seed_from_u64(80);
    let set = gap_set_in_box(&mut rng, 8, 2.0, 0.05);
    let base = Material::new(1.0, 0.25, Plane::Strain).unwrap();
    let k0 = stiffness_raw(&set, &base) / base.k();
    for m in [
        Material::new(3.7, 0.1, Plane::Stress).unwrap(),
        Material::new(1e-3, -0.5, Plane::Strain).unwrap(),
        Material::new(80e9, 0.49, Plane::Stress).unwrap(),
    ] {
        // Independent k from the plane-specific kappa.
        let kappa = match m.plane {
            Plane::Strain => 3.0 - 4.0 * m.nu,
            Plane::Stress => (3.0 - m.nu) / (1.0 + m.nu),
        };
        let k = 16.0 * m.mu / (PI * (kappa + 1.0));
        assert!((m.k() - k).abs() <= 1e-15 * k);
        let km = stiffness_raw(&set, &m) / k;
        assert!(max_abs_diff(&k0, &km) < 1e-14, "{m:?}");
        for j in 0..set.len() {
            assert!((km[(j, j)] - 1.0).abs() < 1e-15 && km[(j, set.len() + j)].abs() < 1e-300);
        }
    }
}

// ---------------------------------------------------------------------------------------
// 5–6. Skew ratio and symmetry.
// ---------------------------------------------------------------------------------------

/// For a close pair (centre distance 1.2 (a_i + a_j)) the skew ratio
/// `||K - Kᵀ||_F / ||K + Kᵀ||_F` is below 1 % (errata: about 0.5 %), over random sizes and
/// orientations; equal collinear/stacked pairs are printed for reference.
#[test]
fn close_pair_skew_ratio_below_one_percent() {
    let m = mat();
    let mut rng = ChaCha8Rng::seed_from_u64(1200);
    let mut ratios = Vec::new();
    for _ in 0..400 {
        let (ci, cj) = random_pair(&mut rng, 1.2);
        let r = skew_ratio(&stiffness_raw(&CrackSet::new(vec![ci, cj]).unwrap(), &m));
        ratios.push(r);
    }
    ratios.sort_by(f64::total_cmp);
    let (min, med, max) = (ratios[0], ratios[ratios.len() / 2], ratios[ratios.len() - 1]);
    eprintln!("skew ratio at 1.2 (ai+aj), 400 random pairs: min {min:.2e}, median {med:.2e}, max {max:.2e}");
    assert!(max < 0.01, "max skew ratio {max}");
    for (name, c2) in [
        ("collinear", Crack::new(2.4, 0.0, 1.0, 0.0)),
        ("stacked", Crack::new(0.0, 2.4, 1.0, 0.0)),
        ("T", Crack::new(0.0, 2.4, 1.0, PI / 2.0)),
        ("unequal collinear", Crack::new(1.2 * 1.5, 0.0, 0.5, 0.0)),
    ] {
        let r = skew_ratio(&stiffness_raw(
            &CrackSet::new(vec![Crack::new(0.0, 0.0, 1.0, 0.0), c2]).unwrap(),
            &m,
        ));
        eprintln!("skew ratio {name}: {r:.3e}");
        assert!(r < 0.01);
    }
}

/// Symmetry of K: (a) `Ks` is exactly (bitwise) symmetric, keeps K's diagonal and is
/// `(K + Kᵀ)/2`; (b) in the far field (`far_field_ok`) K itself is exactly symmetric
/// (`A_ji = A_ij`, `C_ji = C_ij`, `B_ji = D_ij` bitwise), because Eq. (39) is; (c) for
/// r ≥ 3 (a_i + a_j) the asymmetry is bounded by twice the far-field error bound,
/// `2 C_ff k a_i a_j (a_i² + a_j²) / r⁴` (both entries lie within
/// `C_ff k a_i a_j (a_i² + a_j²) / r⁴` of the same symmetric far-field value); (d) for
/// close pairs (1.2 (a_i + a_j)) the A and C asymmetries are a small fraction of the pair's
/// coupling (bounded by 3 % of the largest off-diagonal coefficient of the pair).
#[test]
fn stiffness_symmetry() {
    let m = mat();
    let k = m.k();
    let mut rng = ChaCha8Rng::seed_from_u64(66);
    // (a) on a dense random set.
    let set = gap_set_in_box(&mut rng, 30, 4.0, 0.1);
    let n = set.len();
    let kk = stiffness_raw(&set, &m);
    let ks = symmetric_part(&kk);
    for r in 0..2 * n {
        assert_eq!(ks[(r, r)].to_bits(), kk[(r, r)].to_bits());
        for c in 0..2 * n {
            assert_eq!(ks[(r, c)].to_bits(), ks[(c, r)].to_bits());
            assert!((ks[(r, c)] - 0.5 * (kk[(r, c)] + kk[(c, r)])).abs() <= 1e-16 * k);
        }
    }
    // (b) and (c).
    let mut n_far = 0;
    for _ in 0..3000 {
        let rel = 10f64.powf(rng.random_range(0.48..4.5));
        let (ci, cj) = random_pair(&mut rng, rel);
        let (ji, ij) = (pair(&ci, &cj, k), pair(&cj, &ci, k));
        let sym = [ji.a - ij.a, ji.c - ij.c, ji.b - ij.d, ji.d - ij.b];
        if far_field_ok(&ci, &cj) {
            n_far += 1;
            assert!(
                ji.a.to_bits() == ij.a.to_bits()
                    && ji.c.to_bits() == ij.c.to_bits()
                    && ji.b.to_bits() == ij.d.to_bits()
                    && ji.d.to_bits() == ij.b.to_bits(),
                "far field not exactly symmetric: {ji:?} {ij:?}"
            );
        }
        let r2 = (cj.x - ci.x).powi(2) + (cj.y - ci.y).powi(2);
        let bound = 2.0 * FAR_FIELD_C * k * ci.a * cj.a * (ci.a * ci.a + cj.a * cj.a) / (r2 * r2);
        for x in sym {
            assert!(x.abs() <= bound, "asymmetry {x:e} above bound {bound:e}");
        }
    }
    assert!(n_far > 300);
    // (d) close pairs.
    let (mut worst_k, mut worst_rel): (f64, f64) = (0.0, 0.0);
    for _ in 0..400 {
        let (ci, cj) = random_pair(&mut rng, 1.2);
        let (ji, ij) = (pair_exact(&ci, &cj, k), pair_exact(&cj, &ci, k));
        let big = [ji.a, ji.b, ji.c, ji.d, ij.a, ij.b, ij.c, ij.d]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let asym = [ji.a - ij.a, ji.c - ij.c]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        worst_k = worst_k.max(asym / k);
        worst_rel = worst_rel.max(asym / big);
    }
    eprintln!(
        "close pairs (1.2 (ai+aj)): max |A_ji - A_ij|, |C_ji - C_ij| = {worst_k:.2e} k \
         = {worst_rel:.2e} of the pair's largest coupling"
    );
    assert!(worst_k < 0.03, "{worst_k}");
}

/// Why K is unsymmetric, proved independently: each crack's field is that of an elliptic
/// dislocation distribution in an uncracked plane, whose interaction energy is symmetric,
/// so forces computed with the *elliptic* weight `(4/π) √(1 - s²/a_j²)` (mean 1) are exactly
/// reciprocal: `Â_ji = Â_ij`, `Ĉ_ji = Ĉ_ij`, `B̂_ji = D̂_ij`. Kachanov's model uses the
/// uniform weight (mean traction) instead, which is what breaks the symmetry. Checked by
/// quadrature on close pairs (θ-substitution `s = a_j sin θ` makes the weighted integrand
/// smooth): reciprocity to 1e-11 k, while the uniform-weight K violates it by > 1e-3 k.
#[test]
fn elliptic_weighting_is_reciprocal() {
    let rule = gauss_legendre(20);
    let k = 1.0;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (mut worst, mut worst_raw): (f64, f64) = (0.0, 0.0);
    for _ in 0..100 {
        let rel = rng.random_range(1.05..1.5);
        let (ci, cj) = random_pair(&mut rng, rel);
        let (ji, ij) = (
            pair_elliptic(&ci, &cj, k, &rule),
            pair_elliptic(&cj, &ci, k, &rule),
        );
        let err = [ji.a - ij.a, ji.c - ij.c, ji.b - ij.d, ji.d - ij.b];
        worst = err.iter().fold(worst, |m, x| m.max(x.abs() / k));
        let (ji, ij) = (pair_exact(&ci, &cj, k), pair_exact(&cj, &ci, k));
        let raw = [ji.a - ij.a, ji.c - ij.c, ji.b - ij.d, ji.d - ij.b];
        worst_raw = raw.iter().fold(worst_raw, |m, x| m.max(x.abs() / k));
    }
    eprintln!(
        "elliptic-weight reciprocity error {worst:.2e} k; uniform-weight (K) asymmetry up to {worst_raw:.2e} k"
    );
    assert!(worst < 1e-11);
    assert!(worst_raw > 1e-3);
}

/// Assembly is consistent with the pair functions: every off-diagonal entry of
/// `stiffness_raw` is bitwise `pair(c_i, c_j)` (far-field or exact, as `pair` decides), the
/// diagonal is `k` with zero `B_jj, D_jj`, and the result does not depend on the number of
/// rayon threads (columns are independent). The set mixes a close cluster with cracks
/// thousands of lengths away so both branches of the switch are assembled.
#[test]
fn assembly_matches_pair_and_is_thread_independent() {
    let m = mat();
    let k = m.k();
    let mut rng = ChaCha8Rng::seed_from_u64(90);
    let mut cracks = gap_set_in_box(&mut rng, 12, 2.0, 0.05).cracks().to_vec();
    cracks.push(Crack::new(5e3, 0.0, 0.5, 0.3));
    cracks.push(Crack::new(-3e3, 4e3, 1.0, 2.0));
    cracks.push(Crack::new(1e5, 1e5, 0.7, -1.0));
    let set = CrackSet::new(cracks).unwrap();
    let n = set.len();
    let kk = stiffness_raw(&set, &m);
    let mut n_far = 0;
    for (i, ci) in set.cracks().iter().enumerate() {
        for (j, cj) in set.cracks().iter().enumerate() {
            if i == j {
                assert_eq!(kk[(j, i)].to_bits(), k.to_bits());
                assert_eq!(kk[(n + j, n + i)].to_bits(), k.to_bits());
                assert!(kk[(n + j, i)].abs() < 1e-300 && kk[(j, n + i)].abs() < 1e-300);
                continue;
            }
            n_far += usize::from(far_field_ok(ci, cj));
            let p = pair(ci, cj, k);
            assert_eq!(kk[(j, i)].to_bits(), p.a.to_bits());
            assert_eq!(kk[(j, n + i)].to_bits(), p.b.to_bits());
            assert_eq!(kk[(n + j, i)].to_bits(), p.d.to_bits());
            assert_eq!(kk[(n + j, n + i)].to_bits(), p.c.to_bits());
        }
    }
    assert!(n_far > 20);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let k1 = pool.install(|| stiffness_raw(&set, &m));
    assert!(
        kk.entries()
            .zip(k1.entries())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}
