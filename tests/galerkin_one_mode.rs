//! What separates the higher-order model at one mode per crack (Galerkin projection) from
//! the paper's first-order model, derived independently of the crate's kernels.
//!
//! With one mode the unknowns of both models are the mean jumps and the self stiffness is
//! `k` in both; they differ only in how a neighbour's traction is reduced to a force on the
//! receiver. The first-order model averages it (`ḡ = ½ ∫ g dt`), the Galerkin projection
//! weights it with the elliptic mode shape (`g̃ = (2/π) ∫ g √(1 − t²) dt`), `g` the
//! neighbour's stress on the receiver's line per unit of the stress that would give the
//! neighbour its mean jump alone. Every coupling entry is `K_ij = −k ḡ` (first order) or
//! `−k g̃` (Galerkin), and for a symmetric pair the mean jump is `u0/(1 − g)`, so
//!
//! ```text
//! u_G/u_FO − 1 = (1 − ḡ)/(1 − g̃) − 1.
//! ```
//!
//! Here `g` comes from Westergaard's closed-form fields of an isolated crack under remote
//! stress (mode I `Z = σ z/√(z² − a²)`: `σ_xy = −y Re Z'`, `σ_yy = Re Z + y Im Z' − σ`;
//! mode II `Z = τ z/√(z² − a²)`: `σ_xy = Re Z − y Im Z' − τ`, `σ_yy = −y Re Z'`), reduced by
//! Gauss–Legendre (average) and Gauss–Chebyshev of the second kind (weighted) rules with 200
//! points: the fields are analytic on the receiver, with the nearest singularity (the
//! neighbour's tip) at Bernstein parameter ≥ 1.8, so the rules' error is below 1.8^−400.
//!
//! The two pairs of the issue (semi-length a = 1):
//! - collinear, gap 0.2a: ḡ = 0.18821 (closed form `½[√(x² − 1) − x]` from 1.2 to 3.2),
//!   g̃ = 0.16673, on the opening and (the same function) on the slip: −2.577 %;
//! - stacked at distance a, slip: ḡ = 0.003438, g̃ = 0.018092: +1.492 %. The cross terms
//!   (normal stress per slip) vanish on both pairs by the mirror symmetry `x → −x`.
//!
//! And W: both pairs under compression and cyclic shear stay closed, and with no slip–normal
//! coupling each crack is one Coulomb element of stiffness `k(1 − g)` under constant normal
//! force: `W = 4 f P (T − f P)/(k (1 − g))` (Eq. 44 with the pair's stiffness), so W differs
//! by exactly the slip compliance ratio.

use crackdamp::galerkin::{
    Faces, GalerkinOptions, GalerkinSystem, ModeChoice, ModeElastic, ModeLayout, Projection, pair_block,
};
use crackdamp::geometry::CrackSet;
use crackdamp::influence::pair_exact;
use crackdamp::loading::{LoadCase, Stress};
use crackdamp::material::Material;
use crackdamp::samples::{collinear_pair, stacked_pair};
use crackdamp::solver::NoTrace;
use crackdamp::solver::cycle::{CycleOptions, LoadProgram, run_cycles};
use crackdamp::system::{Coupling, FrictionSystem};
use std::f64::consts::PI;

mod common;
use common::westergaard::gauss_legendre;

/// `(σ_xy, σ_yy)` perturbation at `(x, y)` of an isolated crack on `[−1, 1]` under unit
/// remote stress: `.0` for slip (mode II, τ = 1), `.1` for opening (mode I, σ = 1).
fn westergaard(x: f64, y: f64) -> ((f64, f64), (f64, f64)) {
    use faer::c64 as C;
    let z = C::new(x, y);
    let r = (z - 1.0).sqrt() * (z + 1.0).sqrt();
    let zz = z / r;
    let zp = -1.0 / (r * r * r);
    let mode2 = (zz.re - y * zp.im - 1.0, -y * zp.re);
    let mode1 = (-y * zp.re, zz.re + y * zp.im - 1.0);
    (mode2, mode1)
}

/// Reductions `[[g_vv, g_vw], [g_wv, g_ww]]` (row: receiver shear, normal; column: source
/// slip, opening) of a unit-semi-length source at the origin on a receiver of the same size
/// centred at `(cx, cy)`, parallel: averaged (`weighted = false`) or mode-weighted.
fn reduction(cx: f64, cy: f64, weighted: bool) -> [[f64; 2]; 2] {
    let n = 200;
    let rule: Vec<(f64, f64)> = if weighted {
        // ∫ f √(1 − t²) dt ≈ Σ π/(n+1) sin²θ_i f(cos θ_i), times 2/π.
        (1..=n)
            .map(|i| {
                let th = i as f64 * PI / (n + 1) as f64;
                (th.cos(), 2.0 / (n + 1) as f64 * th.sin().powi(2))
            })
            .collect()
    } else {
        gauss_legendre(n).into_iter().map(|(t, w)| (t, 0.5 * w)).collect()
    };
    let mut g = [[0.0; 2]; 2];
    for (t, w) in rule {
        let ((sv, nv), (sw, nw)) = westergaard(cx + t, cy);
        g[0][0] += w * sv;
        g[1][0] += w * nv;
        g[0][1] += w * sw;
        g[1][1] += w * nw;
    }
    g
}

/// `(1 − ḡ)/(1 − g̃)`: the Galerkin one-mode over first-order ratio of a symmetric pair's
/// decoupled jump.
fn ratio(gbar: f64, gtilde: f64) -> f64 {
    (1.0 - gbar) / (1.0 - gtilde)
}

struct PairCase {
    set: CrackSet,
    /// Receiver centre relative to the source (crack 0 on crack 1).
    at: (f64, f64),
    /// The stated difference of the slip jump (and W), percent.
    slip_pct: f64,
    /// The stated difference of the opening jump, percent (None: not stated).
    opening_pct: Option<f64>,
}

fn cases() -> Vec<PairCase> {
    vec![
        PairCase {
            set: collinear_pair(1.0, 2.2),
            at: (2.2, 0.0),
            slip_pct: -2.577,
            opening_pct: Some(-2.577),
        },
        PairCase {
            set: stacked_pair(1.0, 1.0),
            at: (0.0, 1.0),
            slip_pct: 1.492,
            opening_pct: None,
        },
    ]
}

/// The stiffness entries: the first-order coefficients are `−k ḡ`, the Galerkin one-mode
/// block `−k g̃`, entry by entry (slip–slip, opening–opening, and the vanishing cross
/// terms), to `1e-11 k`: both the crate's closed forms / quadrature and the references here
/// are accurate to round-off, and the entries are O(0.5 k). Then the stated amounts follow
/// from the entries, to the three quoted decimals of a percent (±0.0005 %).
#[test]
fn one_mode_entries_are_the_weighted_and_plain_averages() {
    let mat = Material::default();
    let k = mat.k();
    for case in cases() {
        let (c0, c1) = (case.set.cracks()[0], case.set.cracks()[1]);
        let gbar = reduction(case.at.0, case.at.1, false);
        let gtil = reduction(case.at.0, case.at.1, true);
        let fo = pair_exact(&c0, &c1, k);
        let gk = pair_block(&c0, &c1, 1, 1, k, Projection::Galerkin).unwrap();
        let mo = pair_block(&c0, &c1, 1, 1, k, Projection::Moment).unwrap();
        let tol = 1e-11 * k;
        let close = |x: f64, y: f64, what: &str| assert!((x - y).abs() < tol, "{what}: {x} vs {y}");
        close(fo.a, -k * gbar[0][0], "first-order A");
        close(fo.c, -k * gbar[1][1], "first-order C");
        close(fo.d, -k * gbar[1][0], "first-order D");
        close(fo.b, -k * gbar[0][1], "first-order B");
        close(gk.a[0], -k * gtil[0][0], "Galerkin A");
        close(gk.c[0], -k * gtil[1][1], "Galerkin C");
        close(gk.d[0], -k * gtil[1][0], "Galerkin D");
        close(gk.b[0], -k * gtil[0][1], "Galerkin B");
        // The moment projection at one mode is the first-order entry.
        for (x, y) in [(mo.a[0], fo.a), (mo.b[0], fo.b), (mo.c[0], fo.c), (mo.d[0], fo.d)] {
            close(x, y, "moment vs first order");
        }
        let slip = 100.0 * (ratio(gbar[0][0], gtil[0][0]) - 1.0);
        assert!((slip - case.slip_pct).abs() < 5e-4, "slip {slip} %");
        if let Some(want) = case.opening_pct {
            let open = 100.0 * (ratio(gbar[1][1], gtil[1][1]) - 1.0);
            assert!((open - want).abs() < 5e-4, "opening {open} %");
        }
    }
}

/// The mean jumps of the two models' open-crack solutions differ by the ratio of the
/// references: `u_G/u_FO = (1 − ḡ)/(1 − g̃)` to 1e-10 relative (a 4×4 solve of
/// entries exact to round-off).
#[test]
fn one_mode_mean_jumps_differ_by_the_stated_ratio() {
    let mat = Material::default();
    for case in cases() {
        let gbar = reduction(case.at.0, case.at.1, false);
        let gtil = reduction(case.at.0, case.at.1, true);
        let solve = |p: Projection, s: &Stress| {
            ModeElastic::new(&case.set, &mat, ModeLayout::uniform(2, 1), p, Faces::Open)
                .unwrap()
                .solve(s)
                .unwrap()
        };
        let shear = Stress::new(0.0, 1.0, 0.0);
        let (g, f) = (
            solve(Projection::Galerkin, &shear),
            solve(Projection::Moment, &shear),
        );
        let want = ratio(gbar[0][0], gtil[0][0]);
        for j in 0..2 {
            assert!((g.v[j] / f.v[j] - want).abs() < 1e-10, "slip {j}");
        }
        if case.opening_pct.is_some() {
            let tension = Stress::new(0.0, 0.0, 1.0);
            let (g, f) = (
                solve(Projection::Galerkin, &tension),
                solve(Projection::Moment, &tension),
            );
            let want = ratio(gbar[1][1], gtil[1][1]);
            for j in 0..2 {
                assert!((g.w[j] / f.w[j] - want).abs() < 1e-10, "opening {j}");
            }
        }
    }
}

/// W of a frictional cycle (f = 0.6, S0 = −(1, 0, 1), S1 = (0, 1, 0), λ = 1.5 and 3: closed
/// cracks slipping as wholes) on the first-order system and the Galerkin one-mode node
/// system differs by the slip compliance ratio, and the first-order W is Eq. (44) with the
/// pair's stiffness `k(1 − ḡ)`. Tolerance 1e-10 relative: the exact solver integrates the
/// pieces exactly; only round-off of a few events separates the values.
#[test]
fn one_mode_dissipation_differs_by_the_slip_compliance_ratio() {
    let mat = Material::default();
    let k = mat.k();
    let (f, p) = (0.6, 1.0);
    let case = LoadCase::new(f, Stress::new(-1.0, 0.0, -1.0), Stress::new(0.0, 1.0, 0.0));
    let opts = GalerkinOptions {
        modes: ModeChoice::Fixed(1),
        projection: Projection::Galerkin,
    };
    for pc in cases() {
        let gbar = reduction(pc.at.0, pc.at.1, false)[0][0];
        let gtil = reduction(pc.at.0, pc.at.1, true)[0][0];
        let fo = FrictionSystem::from_load_case(&pc.set, &mat, &case, Coupling::Full).unwrap();
        let gs = GalerkinSystem::from_load_case(&pc.set, &mat, &case, &opts, Coupling::Full).unwrap();
        for lambda in [1.5, 3.0] {
            let w = |sys: &FrictionSystem| {
                let program = LoadProgram::proportional(sys, lambda);
                let r = run_cycles(sys, &program, None, &CycleOptions::default(), &mut NoTrace);
                assert!(r.converged, "{:?}", r.status);
                r.w.unwrap()
            };
            let (wf, wg) = (w(&fo), w(&gs.system));
            // Eq. (44) per crack with the pair's slip stiffness (force = traction × 2a).
            let (t, pn) = (2.0 * lambda, 2.0 * p);
            let eq44 = 2.0 * 4.0 * f * pn * (t - f * pn) / (k * (1.0 - gbar));
            assert!((wf / eq44 - 1.0).abs() < 1e-10, "first order {wf} vs {eq44}");
            let want = ratio(gbar, gtil);
            assert!(
                (wg / wf - want).abs() < 1e-10,
                "λ = {lambda}: {} vs {want}",
                wg / wf
            );
            let pct = 100.0 * (wg / wf - 1.0);
            assert!((pct - pc.slip_pct).abs() < 5e-4, "{pct} %");
        }
    }
}
