//! The mode stiffness `K` (`2T × 2T`): `[Q; P] = F^w + K c` for the mode amplitudes `c`
//! (slip then opening, [`ModeLayout`] order) and the generalised forces of
//! [`super::basis`], with the sign conventions of [`crate::influence`].
//!
//! Method: self blocks in closed form (Galerkin: `k n δ_mn`, [`super::basis`]; moment:
//! `(k n/2) ∫ U_{n−1} P_{m−1} dt`, exact Gauss–Legendre). A pair (source `i`, receiver `j`)
//! evaluates the mode resultants of [`super::kernel`] for all source modes at the `Q`
//! quadrature points of the receiver (one pair of square roots per point, powers of `d` by
//! recurrence) and projects them on the receiver's modes with a Chebyshev (Galerkin) or
//! Legendre (moment) recurrence: `O(Q M_i M_j)` per pair with `Q` from the Bernstein bound
//! of [`super::kernel::quadrature_points`] (distant pairs `Q ≥ M_j + 1`, a gap of `0.05 a`
//! 96 points). Source cracks are assembled in parallel (rayon, one block of columns each; the
//! result does not depend on the thread count). Memory `(2T)² × 8` bytes, checked first.
//!
//! The Galerkin matrix is symmetric by reciprocity (Betti) without symmetrisation, to the
//! accuracy of the quadrature (tested). With one mode per crack the moment projection is
//! the first-order raw stiffness (Eqs. 30–33), the Galerkin projection is not.

use super::kernel::{
    bernstein_rho, chebyshev_rule, gauss_legendre, legendre_rule, mode_resultants, quadrature_points,
};
use super::{ModeLayout, Projection};
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet};
use crate::material::Material;
use faer::c64;
use rayon::prelude::*;

/// A crack's centre, semi-length and direction in the assembly's length unit.
#[derive(Clone, Copy)]
struct Frame {
    z: c64,
    a: f64,
    e: c64,
}

impl Frame {
    fn new(c: &Crack, inv: f64) -> Self {
        Frame {
            z: c64::new(c.x * inv, c.y * inv),
            a: c.a * inv,
            e: c64::new(c.phi.cos(), c.phi.sin()),
        }
    }
}

/// The four blocks of one pair, receiver modes × source modes, row-major (`m * M_i + n`):
/// shear and normal forces per unit slip (`a`, `d`) and per unit opening (`b`, `c`),
/// named as the first-order [`crate::influence::Pair`].
#[derive(Debug, Clone, Default)]
pub struct PairBlock {
    /// Receiver modes `M_j`.
    pub mj: usize,
    /// Source modes `M_i`.
    pub mi: usize,
    /// Shear force on receiver mode m per unit slip amplitude of source mode n.
    pub a: Vec<f64>,
    /// Shear force per unit opening amplitude.
    pub b: Vec<f64>,
    /// Normal force per unit opening amplitude.
    pub c: Vec<f64>,
    /// Normal force per unit slip amplitude.
    pub d: Vec<f64>,
    /// Quadrature points used.
    pub points: usize,
}

/// Why a pair block could not be computed: the cracks are so close that the quadrature
/// bound asks for more than [`super::kernel::MAX_QUAD_POINTS`] points.
#[derive(Debug, Clone, Copy)]
pub struct TooClose {
    /// Bernstein parameter of the source's nearest point in the receiver's frame.
    pub rho: f64,
}

/// The interaction block of source crack `ci` (`mi` modes) on receiver `cj` (`mj` modes),
/// for self-stiffness `k` (module doc). The cracks must not intersect.
pub fn pair_block(
    ci: &Crack,
    cj: &Crack,
    mi: usize,
    mj: usize,
    k: f64,
    projection: Projection,
) -> Result<PairBlock, TooClose> {
    pair_block_refined(ci, cj, mi, mj, k, projection, 0)
}

/// [`pair_block`] with a rule `refine` table sizes larger than the bound asks for (each two
/// steps double the points; for convergence checks).
pub fn pair_block_refined(
    ci: &Crack,
    cj: &Crack,
    mi: usize,
    mj: usize,
    k: f64,
    projection: Projection,
    refine: usize,
) -> Result<PairBlock, TooClose> {
    let inv = 1.0 / crate::geometry::length_scale(&[*ci, *cj]);
    pair_frames(
        &Frame::new(ci, inv),
        &Frame::new(cj, inv),
        mi,
        mj,
        k,
        projection,
        refine,
    )
}

fn pair_frames(
    fi: &Frame,
    fj: &Frame,
    mi: usize,
    mj: usize,
    k: f64,
    projection: Projection,
    refine: usize,
) -> Result<PairBlock, TooClose> {
    // Receiver point t in the source's scaled frame: ζ(t) = centre + half t.
    let to_i = fi.e.conj() / fi.a;
    let centre = (fj.z - fi.z) * to_i;
    let half = fj.e * (fj.a * to_i);
    // Source tips in the receiver's scaled frame, for the Bernstein bound.
    let to_j = fj.e.conj() / fj.a;
    let p = (fi.z + fi.e * fi.a - fj.z) * to_j;
    let q = (fi.z - fi.e * fi.a - fj.z) * to_j;
    let rho = bernstein_rho(p, q);
    let (_, idx) = quadrature_points(mj, rho).ok_or(TooClose { rho })?;
    let idx = idx + refine;
    let points = super::kernel::table_size(idx).ok_or(TooClose { rho })?;
    // Resultant = −i (k/2) e^{−i(φj − φi)} Ψ: real part shear, imaginary part normal.
    let rot = fi.e * fj.e.conj() * (0.5 * k);
    let f = c64::new(rot.im, -rot.re);
    let mut blk = PairBlock {
        mj,
        mi,
        a: vec![0.0; mj * mi],
        b: vec![0.0; mj * mi],
        c: vec![0.0; mj * mi],
        d: vec![0.0; mj * mi],
        points,
    };
    let mut psi = vec![(c64::new(0.0, 0.0), c64::new(0.0, 0.0)); mi];
    let mut wm = vec![0.0; mj];
    let add = |blk: &mut PairBlock, psi: &[(c64, c64)], wm: &[f64]| {
        for (m, &w) in wm.iter().enumerate() {
            if w == 0.0 {
                continue;
            }
            for (n, &(pv, pw)) in psi.iter().enumerate() {
                let (rv, rw) = (f * pv, f * pw);
                let at = m * mi + n;
                blk.a[at] += w * rv.re;
                blk.d[at] += w * rv.im;
                blk.b[at] += w * rw.re;
                blk.c[at] += w * rw.im;
            }
        }
    };
    match projection {
        Projection::Galerkin => {
            // F_m = (4m/Q) Σ_q R(t_q) T_m(t_q).
            let rule = chebyshev_rule(idx);
            let scale = 4.0 / points as f64;
            for &t in &rule.t {
                mode_resultants(centre + half * t, &mut psi);
                let (mut t0, mut t1) = (1.0, t);
                for (m, w) in wm.iter_mut().enumerate() {
                    *w = scale * (m + 1) as f64 * t1;
                    let t2 = 2.0 * t * t1 - t0;
                    t0 = t1;
                    t1 = t2;
                }
                add(&mut blk, &psi, &wm);
            }
        }
        Projection::Moment => {
            // F_m = R(1) − (−1)^{m−1} R(−1) − Σ_q w_q R(t_q) P'_{m−1}(t_q).
            for (end, sign) in [(1.0, 1.0), (-1.0, -1.0)] {
                mode_resultants(centre + half * end, &mut psi);
                let mut s = 1.0;
                for w in wm.iter_mut() {
                    // tip t = 1: +1 for every m; tip t = −1: −(−1)^{m−1}.
                    *w = if sign > 0.0 { 1.0 } else { -s };
                    s = -s;
                }
                add(&mut blk, &psi, &wm);
            }
            if mj > 1 {
                let rule = legendre_rule(idx);
                for (&t, &wq) in rule.t.iter().zip(&rule.w) {
                    mode_resultants(centre + half * t, &mut psi);
                    // (P_{l−1}, P_l) and (P'_{l−1}, P'_l) from l = 0 (P_{−1} = P'_{−1} = 0):
                    // P_{l+1} = ((2l + 1) t P_l − l P_{l−1})/(l + 1), P'_{l+1} = P'_{l−1} + (2l + 1) P_l.
                    let (mut pm, mut pl) = (0.0, 1.0);
                    let (mut dm, mut dl) = (0.0, 0.0);
                    for (l, w) in wm.iter_mut().enumerate() {
                        *w = -wq * dl;
                        let lf = l as f64;
                        let pn = ((2.0 * lf + 1.0) * t * pl - lf * pm) / (lf + 1.0);
                        let dn = dm + (2.0 * lf + 1.0) * pl;
                        (pm, pl, dm, dl) = (pl, pn, dl, dn);
                    }
                    add(&mut blk, &psi, &wm);
                }
            }
        }
    }
    Ok(blk)
}

/// The self block of a crack with `m` modes (receiver mode × source mode, row-major), the
/// same for slip and opening; no slip–opening coupling. Galerkin: `k n δ_mn`
/// ([`super::basis::self_stiffness`]); moment: `(k n/2) ∫ U_{n−1} P_{m−1} dt` (Gauss–Legendre
/// with `m + 1` points, exact for these polynomials).
pub fn self_block(k: f64, m: usize, projection: Projection) -> Vec<f64> {
    let mut out = vec![0.0; m * m];
    match projection {
        Projection::Galerkin => {
            for n in 1..=m {
                out[(n - 1) * m + n - 1] = super::basis::self_stiffness(k, n);
            }
        }
        Projection::Moment => {
            let rule = gauss_legendre(m + 1);
            for (&t, &w) in rule.t.iter().zip(&rule.w) {
                let (mut p0, mut p1) = (1.0, t); // P_{r}, P_{r+1}
                for r in 0..m {
                    let (mut u0, mut u1) = (1.0, 2.0 * t); // U_{n−1}, U_n
                    for n in 1..=m {
                        out[r * m + n - 1] += 0.5 * k * n as f64 * w * u0 * p0;
                        let u2 = 2.0 * t * u1 - u0;
                        u0 = u1;
                        u1 = u2;
                    }
                    let l = (r + 1) as f64;
                    let p2 = ((2.0 * l + 1.0) * t * p1 - l * p0) / (l + 1.0);
                    p0 = p1;
                    p1 = p2;
                }
            }
        }
    }
    out
}

/// The mode stiffness `K` (`2T × 2T`, rows `[Q; P]` generalised forces, columns `[slip;
/// opening]` amplitudes in [`ModeLayout`] order) such that `[Q; P] = F^w + K c` with
/// `F^w =` [`super::mode_loads`]. The `(2T)² × 8` bytes are checked against the available
/// memory first ([`crate::numerics::check_dense`]).
///
/// Errors: a layout for another number of cracks (`modes`), too little memory (`memory`), or
/// two cracks so close that the projection cannot be made accurate to round-off with
/// [`super::kernel::MAX_QUAD_POINTS`] points (`cracks`, naming the pair).
pub fn mode_stiffness(
    set: &CrackSet,
    mat: &Material,
    layout: &ModeLayout,
    projection: Projection,
) -> Result<faer::Mat<f64>, InputError> {
    let n = set.len();
    if layout.n_cracks() != n {
        return Err(InputError::invalid(
            "modes",
            format!("the layout has {} cracks, the set {n}", layout.n_cracks()),
        ));
    }
    let t = layout.total();
    crate::numerics::check_dense(
        &format!("the 2T×2T mode stiffness (T = {t} modes on N = {n} cracks)"),
        crate::numerics::dense_matrix_bytes(2 * t, 2 * t, 1),
    )?;
    let k = mat.k();
    let inv = 1.0 / crate::geometry::length_scale(set.cracks());
    let frames: Vec<Frame> = set.cracks().iter().map(|c| Frame::new(c, inv)).collect();
    let mut kmat = faer::Mat::<f64>::zeros(2 * t, 2 * t);
    // One block of slip columns and one of opening columns per source crack.
    let mut cols = Vec::with_capacity(n);
    {
        let (mut slip, mut open) = kmat.as_mut().split_at_col_mut(t);
        for i in 0..n {
            let mi = layout.modes(i);
            let (s0, s1) = slip.split_at_col_mut(mi);
            let (o0, o1) = open.split_at_col_mut(mi);
            cols.push((i, s0, o0));
            slip = s1;
            open = o1;
        }
        let failed: Vec<(usize, usize)> = cols
            .into_par_iter()
            .filter_map(|(i, mut cs, mut co)| {
                let mi = layout.modes(i);
                let sb = self_block(k, mi, projection);
                for (j, fj) in frames.iter().enumerate() {
                    let mj = layout.modes(j);
                    let r0 = layout.index(j, 1);
                    if i == j {
                        for m in 0..mj {
                            for nn in 0..mi {
                                cs[(r0 + m, nn)] = sb[m * mi + nn];
                                co[(t + r0 + m, nn)] = sb[m * mi + nn];
                            }
                        }
                        continue;
                    }
                    let blk = match pair_frames(&frames[i], fj, mi, mj, k, projection, 0) {
                        Ok(b) => b,
                        Err(_) => return Some((i, j)),
                    };
                    for m in 0..mj {
                        for nn in 0..mi {
                            let at = m * mi + nn;
                            cs[(r0 + m, nn)] = blk.a[at];
                            cs[(t + r0 + m, nn)] = blk.d[at];
                            co[(r0 + m, nn)] = blk.b[at];
                            co[(t + r0 + m, nn)] = blk.c[at];
                        }
                    }
                }
                None
            })
            .collect();
        if let Some(&(i, j)) = failed.iter().min() {
            return Err(InputError::invalid(
                "cracks",
                format!(
                    "cracks {i} and {j} (0-based) are too close for the higher-order model: \
                     projecting one on the other to round-off would need more than {} \
                     quadrature points",
                    super::kernel::MAX_QUAD_POINTS
                ),
            ));
        }
    }
    Ok(kmat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::rejection_set;

    fn mixed_layout(n: usize) -> ModeLayout {
        ModeLayout::new((0..n).map(|j| 1 + (3 * j) % 5).collect())
    }

    /// Moment projection with one mode per crack is the first-order raw stiffness: the same
    /// tip differences of ψ_v, ψ_w (rearranged, a few ulp) except where influence.rs uses
    /// the far-field form, which it guarantees within 1e-12 k; so 2e-12 k.
    #[test]
    fn moment_projection_with_one_mode_is_first_order() {
        let mat = Material::default();
        let set = rejection_set(30, 0.08, 3);
        let km = mode_stiffness(&set, &mat, &ModeLayout::uniform(30, 1), Projection::Moment).unwrap();
        let kr = crate::influence::stiffness_raw(&set, &mat);
        let mut worst: f64 = 0.0;
        for i in 0..60 {
            for j in 0..60 {
                worst = worst.max((km[(i, j)] - kr[(i, j)]).abs());
            }
        }
        assert!(worst < 2e-12 * mat.k(), "worst {worst}");
    }

    /// The Galerkin stiffness is symmetric by reciprocity without symmetrisation: the two
    /// halves are computed by different quadratures on different cracks, each accurate to
    /// about 1e-16 of its scale (module doc), so 1e-13 k allows for summation round-off.
    #[test]
    fn galerkin_stiffness_is_symmetric() {
        let mat = Material::default();
        let set = rejection_set(25, 0.1, 8);
        let layout = mixed_layout(25);
        let km = mode_stiffness(&set, &mat, &layout, Projection::Galerkin).unwrap();
        let d = km.nrows();
        let mut worst: f64 = 0.0;
        for i in 0..d {
            for j in 0..d {
                worst = worst.max((km[(i, j)] - km[(j, i)]).abs());
            }
        }
        assert!(worst < 1e-13 * mat.k(), "worst asymmetry {worst}");
    }

    /// The moment self block: U_{n−1} = Σ P_l terms, ∫ U_0 P_0 = 2, ∫ U_1 P_1 = 2·(2/3),
    /// ∫ U_{n−1} P_{m−1} = 0 for m > n (degree) and for m − n odd (parity).
    #[test]
    fn moment_self_block_closed_form() {
        let sb = self_block(1.0, 4, Projection::Moment);
        assert!((sb[0] - 1.0).abs() < 1e-14);
        assert!((sb[4 + 1] - 0.5 * 2.0 * 4.0 / 3.0).abs() < 1e-14);
        for (m, n) in [(1, 0), (2, 0), (2, 1), (3, 2), (3, 0), (0, 1), (1, 2)] {
            assert!(sb[m * 4 + n].abs() < 1e-14, "({m},{n}) = {}", sb[m * 4 + n]);
        }
    }
}
