//! Influence (stiffness) coefficients of Kachanov's first-order model, Section 3.1.
//!
//! Symbols: for a source crack `i` with mean slip `v_i` and mean opening `w_i` (Eq. 7),
//! the complex function `psi = (k/2) (psi_v v_i + psi_w w_i)` (Eq. 26) with
//! `k = 16 mu / (pi (kappa + 1))` (Eq. 34) gives the resultant force across any line
//! (Eq. 24). Evaluated at the tips `z_A, z_B` of a receiving crack `j` in crack `i`'s
//! local frame (Eq. 30) and rotated into `j`'s frame (errata to Eqs. 31–33):
//!
//! ```text
//! A_ji + i D_ji = -i (k/2) (psi_v(z_A) - psi_v(z_B)) e^{-i(phi_j - phi_i)}
//! B_ji + i C_ji = -i (k/2) (psi_w(z_A) - psi_w(z_B)) e^{-i(phi_j - phi_i)}
//! ```
//!
//! The stiffness is `K = [[A, B], [D, C]]` (rows forces `[Q; P]`, columns unknowns
//! `[v; w]`), with `A_jj = C_jj = k`, `B_jj = D_jj = 0`. The raw `K` is slightly
//! unsymmetric; the frictional system uses `Ks = (K + Kᵀ)/2`.
//!
//! `psi_v`, `psi_w` (Eqs. 27–28, errata) are rewritten with `d = z - s = a²/(z + s)`,
//! `s = sqrt(z - a) sqrt(z + a)` (principal roots, Eq. 35), so that no O(|z|/a) terms
//! cancel for distant pairs:
//!
//! ```text
//! psi_v = i d/(2a) - i (2 zb db - z db - a²) / (2a sb)
//! psi_w = -d/(2a) + (z db - a²) / (2a sb)
//! ```
//! (bars are complex conjugates). Both are homogeneous of degree 0 in `(z, a)` and are
//! evaluated at `zeta = z / a` with `a = 1`; one call per tip gives both, so a pair costs
//! four principal square roots (computed algebraically, not in polar form). Beyond a
//! distance where the leading far-field form Eq. (39) is within `1e-12 k` of the exact
//! value, Eq. (39) is used instead.
//!
//! Independent checks (tests/influence_westergaard.rs, tests/influence_properties.rs): quadrature of the classical Westergaard field
//! along the receiving crack, the far-field order, invariances, symmetry and Betti
//! reciprocity of the elliptically weighted forces.

use crate::dense::Mat;
use crate::geometry::{Crack, CrackSet};
use crate::material::Material;
use rayon::prelude::*;

type C64 = faer::c64;

/// Principal square root (branch cut on the negative real axis, `Re >= 0`, and on the cut
/// the sign of `Im` follows the sign of the zero imaginary part), computed algebraically:
/// with `t = sqrt((|x| + |z|)/2)`, `sqrt(z) = t + i y/(2t)` for `x >= 0` and
/// `|y|/(2t) + i sgn(y) t` otherwise. No cancellation in either branch, and several times
/// cheaper than the polar form (`atan2`, `sin_cos`) used by `Complex::sqrt`; agrees with
/// it to a few ulp (tested below).
#[inline]
fn csqrt(z: C64) -> C64 {
    let (x, y) = (z.re, z.im);
    if x == 0.0 && y == 0.0 {
        return C64::new(0.0, y);
    }
    let m = x.abs().max(y.abs());
    // |z| without `hypot` (a third of the assembly time) where x² + y² cannot
    // overflow or underflow; `hypot` outside that range.
    let r = if m > 1e-150 && m < 1e150 {
        (x * x + y * y).sqrt()
    } else {
        x.hypot(y)
    };
    let t = (0.5 * (x.abs() + r)).sqrt();
    if x >= 0.0 {
        C64::new(t, y / (2.0 * t))
    } else {
        C64::new(y.abs() / (2.0 * t), t.copysign(y))
    }
}

/// `psi_v`, `psi_w` at `zeta = z / a` for the unit crack `a = 1` (both are homogeneous of
/// degree 0 in `(z, a)`): `s = sqrt(zeta - 1) sqrt(zeta + 1)` with principal roots
/// (Eq. 35), `d = zeta - s = 1/(zeta + s)`, and
/// `psi_v = i [d/2 - (2 zb db - zeta db - 1)/(2 sb)]`, `psi_w = (zeta db - 1)/(2 sb) - d/2`.
#[inline]
fn psi_vw_unit(zeta: C64) -> (C64, C64) {
    let s = csqrt(zeta - 1.0) * csqrt(zeta + 1.0);
    let d = (zeta + s).inv();
    let (zb, sb, db) = (zeta.conj(), s.conj(), d.conj());
    let inv = (2.0 * sb).inv();
    let h = 0.5 * d;
    let zdb = zeta * db;
    let v = h - (2.0 * zb * db - zdb - 1.0) * inv;
    let w = (zdb - 1.0) * inv - h;
    (C64::new(-v.im, v.re), w)
}

/// `(psi_v(z), psi_w(z))` of Eqs. (27)–(28) (errata forms, rewritten with
/// `d = z - s = a²/(z + s)`; module doc), sharing the square roots and divisions.
pub fn psi_vw(z: C64, a: f64) -> (C64, C64) {
    psi_vw_unit(z / a)
}

/// `psi_v(z)` of Eq. (27) (errata form), cancellation-free for |z| >> a.
pub fn psi_v(z: C64, a: f64) -> C64 {
    psi_vw(z, a).0
}

/// `psi_w(z)` of Eq. (28) (errata form), cancellation-free for |z| >> a.
pub fn psi_w(z: C64, a: f64) -> C64 {
    psi_vw(z, a).1
}

/// A crack's centre, semi-length and unit direction `e^{i phi}`, computed once per crack
/// for assembly.
#[derive(Clone, Copy)]
struct Frame {
    z: C64,
    a: f64,
    e: C64,
}

impl Frame {
    fn new(c: &Crack) -> Self {
        Frame {
            z: C64::new(c.x, c.y),
            a: c.a,
            e: C64::from_polar(1.0, c.phi),
        }
    }
}

/// Eqs. (30)–(33) (errata) for frames `fi` (source) and `fj` (receiver): tips of j in
/// i's frame scaled by `1/a_i`, `zeta_{A,B} = ((z_j - z_i) ± a_j e^{i phi_j}) e^{-i phi_i} / a_i`,
/// rotation `e^{-i(phi_j - phi_i)} = e^{i phi_i} conj(e^{i phi_j})`.
#[inline]
fn pair_frames(fi: &Frame, fj: &Frame, k: f64) -> Pair {
    let to_i = fi.e.conj() / fi.a;
    let centre = (fj.z - fi.z) * to_i;
    let half = fj.e * (fj.a * to_i);
    let (va, wa) = psi_vw_unit(centre + half);
    let (vb, wb) = psi_vw_unit(centre - half);
    // f = -i (k/2) e^{-i(phi_j - phi_i)}
    let rot = fi.e * fj.e.conj() * (0.5 * k);
    let f = C64::new(rot.im, -rot.re);
    let ad = f * (va - vb);
    let bc = f * (wa - wb);
    Pair {
        a: ad.re,
        d: ad.im,
        b: bc.re,
        c: bc.im,
    }
}

/// The four coupling coefficients of source crack `i` on receiving crack `j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// A_ji: shear force on j per unit mean slip at i.
    pub a: f64,
    /// B_ji: shear force on j per unit mean opening at i.
    pub b: f64,
    /// D_ji: normal force on j per unit mean slip at i.
    pub d: f64,
    /// C_ji: normal force on j per unit mean opening at i.
    pub c: f64,
}

/// Exact first-order coefficients (Eqs. 24–33, errata) of `ci` (source) on `cj`
/// (receiver), for self-stiffness `k`. `ci` and `cj` must not intersect.
pub fn pair_exact(ci: &Crack, cj: &Crack, k: f64) -> Pair {
    pair_frames(&Frame::new(ci), &Frame::new(cj), k)
}

/// Leading far-field coefficients, Eq. (39) with the errata's `D_ji`:
/// with `alpha = arg(z_j - z_i)`, `r = |z_j - z_i|`, `c0 = (k/2) a_i a_j / r²`,
/// `A = -c0 cos(4α - 2φi - 2φj)`, `B = -c0 [sin(4α - 2φi - 2φj) - sin 2(α - φj)]`,
/// `D = -c0 [sin(4α - 2φi - 2φj) - sin 2(α - φi)]`,
/// `C = -c0 [cos 2(α - φi) + cos 2(α - φj) - cos(4α - 2φi - 2φj)]`.
///
/// `α` enters only as `2α`, computed as `arg((Δx + iΔy)²) = atan2(2ΔxΔy, Δx² - Δy²)`,
/// which is bitwise the same for the pair `(i, j)` and `(j, i)`; with the symmetric
/// products below this makes the far-field block exactly symmetric
/// (`A_ji = A_ij`, `C_ji = C_ij`, `B_ji = D_ij` to the last bit), as Eq. (39) is.
pub fn pair_far_field(ci: &Crack, cj: &Crack, k: f64) -> Pair {
    let (dx, dy) = (cj.x - ci.x, cj.y - ci.y);
    let r2 = dx * dx + dy * dy;
    let two_alpha = (2.0 * dx * dy).atan2(dx * dx - dy * dy);
    let c0 = 0.5 * k * (ci.a * cj.a) / r2;
    let t4 = 2.0 * two_alpha - (2.0 * ci.phi + 2.0 * cj.phi);
    let (s4, c4) = t4.sin_cos();
    let (si, ci2) = (two_alpha - 2.0 * ci.phi).sin_cos();
    let (sj, cj2) = (two_alpha - 2.0 * cj.phi).sin_cos();
    Pair {
        a: -c0 * c4,
        b: -c0 * (s4 - sj),
        d: -c0 * (s4 - si),
        c: -c0 * ((ci2 + cj2) - c4),
    }
}

/// Constant in the bound `|exact - far field| <= FAR_FIELD_C k a_i a_j (a_i² + a_j²) / r⁴`
/// on every coefficient (the next term of the multipole expansion). Checked with margin in
/// the test `far_field_error_bound_holds`.
pub const FAR_FIELD_C: f64 = 8.0;

/// Accuracy relative to `k` below which Eq. (39) replaces the exact form.
pub const FAR_FIELD_TOL: f64 = 1e-12;

/// True if Eq. (39) is within `FAR_FIELD_TOL k` of the exact coefficients for this pair.
pub fn far_field_ok(ci: &Crack, cj: &Crack) -> bool {
    let r2 = (cj.x - ci.x).powi(2) + (cj.y - ci.y).powi(2);
    FAR_FIELD_C * ci.a * cj.a * (ci.a * ci.a + cj.a * cj.a) < FAR_FIELD_TOL * r2 * r2
}

/// Coefficients used in assembly: exact, or Eq. (39) where provably within `1e-12 k`.
pub fn pair(ci: &Crack, cj: &Crack, k: f64) -> Pair {
    if far_field_ok(ci, cj) {
        pair_far_field(ci, cj, k)
    } else {
        pair_exact(ci, cj, k)
    }
}

/// A progress callback: `(done, total)` units of work, called from worker threads.
pub type Progress = dyn Fn(usize, usize) + Sync;

/// The raw 2N×2N stiffness `K = [[A, B], [D, C]]` (rows `[Q; P]`, columns `[v; w]`).
/// Columns are assembled in parallel (rayon); the result does not depend on the
/// thread count. Cost `O(N²)` pair evaluations, memory `32 N²` bytes (see
/// [`stiffness_raw_checked`] for the memory check).
pub fn stiffness_raw(set: &CrackSet, mat: &Material) -> Mat<f64> {
    stiffness_raw_with(set, mat, None)
}

/// [`stiffness_raw`] after checking its `32 N²` bytes against the available memory
/// ([`crate::numerics::check_dense`]; the error names the size and suggests the large-N
/// method), reporting assembled source cracks to `progress` as `(done, N)`.
pub fn stiffness_raw_checked(
    set: &CrackSet,
    mat: &Material,
    progress: Option<&Progress>,
) -> Result<Mat<f64>, crate::error::InputError> {
    let n = set.len();
    crate::numerics::check_dense(
        &format!("the 2N×2N stiffness (N = {n})"),
        crate::numerics::dense_matrix_bytes(2 * n, 2 * n, 1),
    )?;
    Ok(stiffness_raw_with(set, mat, progress))
}

/// [`stiffness_raw`], reporting assembled source cracks to `progress` as `(done, N)`
/// (about every 1 % of the columns). No memory check.
pub fn stiffness_raw_with(set: &CrackSet, mat: &Material, progress: Option<&Progress>) -> Mat<f64> {
    let n = set.len();
    let k = mat.k();
    // The coefficients are k times functions of ratios of lengths: dividing every length
    // by a power of two is exact, gives the same bits, and keeps squares of distances
    // finite for any length unit (a = 1e300 works).
    let inv = 1.0 / crate::geometry::length_scale(set.cracks());
    let cracks: Vec<Crack> = set
        .cracks()
        .iter()
        .map(|c| Crack::new(c.x * inv, c.y * inv, c.a * inv, c.phi))
        .collect();
    let frames: Vec<Frame> = cracks.iter().map(Frame::new).collect();
    let mut m = Mat::<f64>::zeros(2 * n, 2 * n);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let step = (n / 100).max(1);
    let (left, right) = m.as_mut().split_at_col_mut(n);
    left.par_col_iter_mut()
        .zip(right.par_col_iter_mut())
        .enumerate()
        .for_each(|(i, (col_v, col_w))| {
            let col_v = col_v
                .try_as_col_major_mut()
                .expect("contiguous column")
                .as_slice_mut();
            let col_w = col_w
                .try_as_col_major_mut()
                .expect("contiguous column")
                .as_slice_mut();
            let (ci, fi) = (&cracks[i], &frames[i]);
            for (j, (cj, fj)) in cracks.iter().zip(&frames).enumerate() {
                if i == j {
                    col_v[j] = k;
                    col_w[n + j] = k;
                    continue;
                }
                let p = if far_field_ok(ci, cj) {
                    pair_far_field(ci, cj, k)
                } else {
                    pair_frames(fi, fj, k)
                };
                col_v[j] = p.a;
                col_v[n + j] = p.d;
                col_w[j] = p.b;
                col_w[n + j] = p.c;
            }
            if let Some(report) = progress {
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if d.is_multiple_of(step) || d == n {
                    report(d, n);
                }
            }
        });
    m
}

/// Symmetric part `Ks = (K + Kᵀ)/2` (Section 3.1): the stiffness of the discrete system.
/// Exactly symmetric (each mirrored pair is written from one value) and equal to `K` on
/// the diagonal. Square matrices only. Traversed in 32×32 tiles so that the transposed
/// reads stay in cache.
pub fn symmetric_part(k: &Mat<f64>) -> Mat<f64> {
    const TILE: usize = 32;
    let n = k.nrows();
    assert_eq!(n, k.ncols(), "symmetric_part needs a square matrix");
    let mut s = k.clone();
    for jb in (0..n).step_by(TILE) {
        for ib in (jb..n).step_by(TILE) {
            for j in jb..(jb + TILE).min(n) {
                let kj = k.col_as_slice(j);
                for i in ib.max(j + 1)..(ib + TILE).min(n) {
                    let m = 0.5 * (kj[i] + k.col_as_slice(i)[j]);
                    s[(i, j)] = m;
                    s[(j, i)] = m;
                }
            }
        }
    }
    s
}

/// Skew ratio `||K - Kᵀ||_F / ||K + Kᵀ||_F`.
pub fn skew_ratio(k: &Mat<f64>) -> f64 {
    let n = k.nrows();
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            num += (k[(i, j)] - k[(j, i)]).powi(2);
            den += (k[(i, j)] + k[(j, i)]).powi(2);
        }
    }
    (num / den).sqrt()
}

/// Coupling norm `||D||_F / k` of the slip–normal block of `Ks` (Section 4.2: Melan's
/// theorem holds iff this coupling vanishes).
pub fn coupling_norm(ks: &Mat<f64>, k: f64) -> f64 {
    let n = ks.nrows() / 2;
    let d = ks.submatrix(n, 0, n, n);
    let sq: f64 = (0..n)
        .map(|j| {
            let c: Vec<f64> = d.col(j).iter().copied().collect();
            crate::dense::dot(&c, &c)
        })
        .sum();
    sq.sqrt() / k
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn close_pair(rng: &mut impl Rng, rel: f64) -> (Crack, Crack) {
        loop {
            let ai = rng.random_range(0.2..1.0);
            let aj = rng.random_range(0.2..1.0);
            let r = rel * (ai + aj);
            let th: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let ci = Crack::new(0.3, -0.2, ai, rng.random_range(0.0..std::f64::consts::PI));
            let cj = Crack::new(
                0.3 + r * th.cos(),
                -0.2 + r * th.sin(),
                aj,
                rng.random_range(0.0..std::f64::consts::PI),
            );
            if crate::geometry::segment_distance(&ci, &cj) > 1e-3 {
                return (ci, cj);
            }
        }
    }

    /// The algebraic principal root equals `Complex::sqrt` (polar form) to a few ulp,
    /// including both sides of the cut (`-x ± 0i`), the axes, and extreme magnitudes.
    #[test]
    fn csqrt_is_the_principal_root() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut zs = vec![
            C64::new(-2.0, 0.0),
            C64::new(-2.0, -0.0),
            C64::new(0.0, 3.0),
            C64::new(0.0, -3.0),
            C64::new(4.0, 0.0),
            C64::new(-1e-200, 1e-201),
            C64::new(3e200, -1e200),
            C64::new(-1e-3, 1e-300),
        ];
        for _ in 0..2000 {
            let m = 10f64.powf(rng.random_range(-8.0..8.0));
            zs.push(C64::new(
                rng.random_range(-1.0..1.0) * m,
                rng.random_range(-1.0..1.0) * m,
            ));
        }
        for z in zs {
            let (a, b) = (csqrt(z), z.sqrt());
            assert!((a - b).norm() <= 4.0 * f64::EPSILON * b.norm(), "{z}: {a} vs {b}");
            assert!(
                a.re >= 0.0 && a.im.is_sign_negative() == z.im.is_sign_negative(),
                "{z}: {a}"
            );
        }
        assert_eq!(csqrt(C64::new(0.0, 0.0)), C64::new(0.0, 0.0));
    }

    /// The far-field form agrees with the exact one with an error falling as (a/r)^4,
    /// and the bound used for switching holds with margin (so the switch costs < 1e-12 k).
    #[test]
    fn far_field_error_bound_holds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let k = 1.0;
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            let rel = 10f64.powf(rng.random_range(0.5..3.0));
            let (ci, cj) = close_pair(&mut rng, rel);
            let e = pair_exact(&ci, &cj, k);
            let f = pair_far_field(&ci, &cj, k);
            let r2 = (cj.x - ci.x).powi(2) + (cj.y - ci.y).powi(2);
            let scale = k * ci.a * cj.a * (ci.a * ci.a + cj.a * cj.a) / (r2 * r2);
            for (x, y) in [(e.a, f.a), (e.b, f.b), (e.c, f.c), (e.d, f.d)] {
                worst = worst.max((x - y).abs() / scale);
            }
        }
        assert!(worst < 0.5 * FAR_FIELD_C, "worst ratio {worst}");
    }
}
