//! The paper's studies as presets (`crackdamp reproduce fig3|fig5|fig6`), on crackdamp's
//! own random realisations: the paper's crack coordinates are not published, so it is
//! the trends, not the numbers, that must match. `examples/fig3.toml`, `fig5.toml` and
//! `fig6.toml` are these presets written out (a test keeps them identical).
//!
//! - **fig3** (Section 5, Figs. 2–3): N = 10 cracks, ā = 0.1, centres uniform in the unit
//!   square, sizes uniform on [0.05, 0.15], orientations uniform; `S0 = p0{−1, 0, −1}`,
//!   `S1 = p0{0, 1, 0}`; W* against λ ∈ [0, 3] (61 values, plus 40 around [λ1, λ2]), min
//!   and max over 100 starts (the zero start and 99 hit-and-run samples of the admissible
//!   initial slips), β, the uncoupled Eq. (44) curve, the zoom on [λ1, λ2], the crack map,
//!   crack states (λ = 0.8 near the end of unloading; λ = 2 near the top of both legs),
//!   each crack's dissipation at λ = 2 and hysteresis loops at λ = 0.8 and 2.
//! - **fig5** (Section 5.1, Figs. 4–5): N = 100, ā = 0.01, unit square, 8 realisations,
//!   centres rescaled to I ∈ {0.05, …, 0.42}; W/W_uncoupled at λ = 5 (zero start: W is
//!   unique at this λ, Section 5) and its I² fit.
//! - **fig6**: the same realisations at I = 0.38, W/W_uncoupled for λ from 0.7 to 1000.
//!
//! **Friction coefficient.** The paper does not state f. The default is
//! [`DEFAULT_FRICTION`] = 0.6: for hydrostatic compression p0 with pure shear λ p0 an
//! isolated crack at angle φ first slips at `λ = f / |cos 2φ|` (Eq. 44), so λ1, λ2 scale
//! with f, and f = 0.6 puts them near the paper's λ1 = 0.5628, λ2 = 0.5878 (our default
//! fig3 realisation has I = 0.497, close to the paper's 0.49, and λ1, λ2 ≈ 0.60, 0.64).
//! `--friction` changes it.
//!
//! **Populations for fig5/6.** Compressing a population to a larger I brings its closest
//! pair together; generated with no gap, 100 cracks of ā = 0.01 often cannot reach
//! I = 0.38 without two cracks touching. The presets generate them with a minimum segment
//! gap of 2.5 ā (`gap = 0.025`, a quarter of the mean centre spacing), which lets each of
//! the default realisations reach I ≈ 0.47, and rescale with no gap (Section 5.1 scales
//! the coordinates only). A realisation that cannot reach a target is reported (setup
//! error in `points.csv`, exit status 3), never dropped.
//!
//! **Converged curves (fig5, fig6).** Both presets set `compare_models = true`: every
//! point also runs the higher-order model ([`crate::galerkin`]: modes per crack, friction
//! at points) with `modes = "auto"` and `mode_tol` = [`CONVERGED_MODE_TOL`] = 1e-2, and the
//! figures draw its curves and I² fit beside the first-order ones. The tolerance is a
//! measured choice (docs/performance.md, "Higher-order model in studies (fig5/fig6)"): on realisations 0–1 of fig5 at I = 0.2, 0.38, 0.42
//! it puts 1.3–3.1 N modes in all and changes W by ≤ 2.2e-4 relative from
//! `mode_tol = 1e-6` (6–6.6 N modes at I ≥ 0.38, 8–13× the CPU time), where the first-order
//! model is off by up to 7e-3, so the default runs stay at minutes of CPU on two cores.
//!
//! `--quick` shrinks every preset (fewer λ, starts, realisations and I values) to finish
//! in well under a minute on two cores.

use super::config::*;
use crate::population::DEFAULT_SEED;

/// Default friction coefficient of the presets (module doc).
pub const DEFAULT_FRICTION: f64 = 0.6;

/// `mode_tol` of the converged curves of fig5 and fig6 (module doc, "Converged curves").
pub const CONVERGED_MODE_TOL: f64 = 1e-2;

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaperFigure {
    /// Figs. 2–3.
    Fig3,
    /// Figs. 4–5.
    Fig5,
    /// Fig. 6.
    Fig6,
}

impl PaperFigure {
    /// Name (`fig3`, …).
    pub fn name(self) -> &'static str {
        match self {
            PaperFigure::Fig3 => "fig3",
            PaperFigure::Fig5 => "fig5",
            PaperFigure::Fig6 => "fig6",
        }
    }
}

fn paper_load() -> LoadConfig {
    LoadConfig {
        label: Some("S0 = p0{−1, 0, −1}, S1 = p0{0, 1, 0}".into()),
        s0: [-1.0, 0.0, -1.0],
        s1: Some([0.0, 1.0, 0.0]),
        path: None,
        p0: 1.0,
    }
}

fn population(n: usize, mean_a: f64, gap: Option<f64>) -> PopulationConfig {
    PopulationConfig {
        label: Some(format!("N = {n}, ā = {mean_a}")),
        n: Some(n),
        mean_a: Some(mean_a),
        width: Some(1.0),
        height: Some(1.0),
        orientation: Some(OrientationKind::Uniform),
        size_law: Some(SizeKind::Uniform),
        size_spread: Some(0.5),
        centres: Some(CentresKind::Uniform),
        gap,
        ..Default::default()
    }
}

/// The preset configuration of a figure (`seed`, `friction`: `None` for the defaults).
pub fn preset(fig: PaperFigure, quick: bool, seed: Option<u64>, friction: Option<f64>) -> StudyConfig {
    let f = friction.unwrap_or(DEFAULT_FRICTION);
    let name = if quick {
        format!("{}-quick", fig.name())
    } else {
        fig.name().to_string()
    };
    let base = StudyConfig {
        name,
        seed: seed.unwrap_or(DEFAULT_SEED),
        model: Default::default(),
        modes: None,
        mode_tol: None,
        compare_models: false,
        material: MaterialConfig::default(),
        population: Vec::new(),
        load: vec![paper_load()],
        sweep: SweepConfig {
            realisations: 1,
            friction: vec![f],
            lambda: Vec::new(),
            lambda_ranges: Vec::new(),
            lambda_refine: None,
            interaction: Vec::new(),
        },
        initial: vec![InitialConfig {
            label: Some("zero start".into()),
            ..Default::default()
        }],
        solver: SolverConfig::default(),
        output: OutputConfig::default(),
    };
    match fig {
        PaperFigure::Fig3 => StudyConfig {
            population: vec![population(10, 0.1, None)],
            sweep: SweepConfig {
                lambda_ranges: vec![RangeConfig {
                    from: 0.0,
                    to: 3.0,
                    count: if quick { 31 } else { 61 },
                }],
                lambda_refine: Some(RefineConfig {
                    points: if quick { 16 } else { 40 },
                    margin: 0.5,
                }),
                ..base.sweep.clone()
            },
            initial: vec![InitialConfig {
                label: Some("zero start + hit-and-run samples".into()),
                starts: if quick { 20 } else { 100 },
                ..Default::default()
            }],
            output: OutputConfig {
                figures: Some(vec![
                    FigureKind::WLambda,
                    FigureKind::Beta,
                    FigureKind::Zoom,
                    FigureKind::CrackMap,
                    FigureKind::StateMaps,
                    FigureKind::DissipationMap,
                    FigureKind::Loops,
                ]),
                panels: vec![FigureKind::WLambda, FigureKind::Beta, FigureKind::Zoom],
                state_maps: vec![
                    StateMapConfig {
                        lambda: 0.8,
                        g: -0.9,
                        leg: Leg::Down,
                    },
                    StateMapConfig {
                        lambda: 2.0,
                        g: 0.9,
                        leg: Leg::Down,
                    },
                    StateMapConfig {
                        lambda: 2.0,
                        g: 0.9,
                        leg: Leg::Up,
                    },
                ],
                loops: vec![0.8, 2.0],
                dissipation_lambda: Some(2.0),
                ..Default::default()
            },
            ..base
        },
        PaperFigure::Fig5 => StudyConfig {
            population: vec![population(100, 0.01, Some(0.025))],
            compare_models: true,
            modes: Some(ModesConfig::Name("auto".into())),
            mode_tol: Some(CONVERGED_MODE_TOL),
            sweep: SweepConfig {
                realisations: if quick { 4 } else { 8 },
                lambda: vec![5.0],
                interaction: if quick {
                    vec![0.1, 0.2, 0.3, 0.38]
                } else {
                    vec![0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.38, 0.42]
                },
                ..base.sweep.clone()
            },
            output: OutputConfig {
                figures: Some(vec![FigureKind::RatioInteraction, FigureKind::CrackMap]),
                map_interaction: Some(0.38),
                ..Default::default()
            },
            ..base
        },
        PaperFigure::Fig6 => StudyConfig {
            population: vec![population(100, 0.01, Some(0.025))],
            compare_models: true,
            modes: Some(ModesConfig::Name("auto".into())),
            mode_tol: Some(CONVERGED_MODE_TOL),
            sweep: SweepConfig {
                realisations: if quick { 2 } else { 8 },
                lambda: if quick {
                    vec![0.8, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0, 1000.0]
                } else {
                    vec![
                        0.7, 0.8, 0.9, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0,
                        30.0, 50.0, 100.0, 200.0, 500.0, 1000.0,
                    ]
                },
                interaction: vec![0.38],
                ..base.sweep.clone()
            },
            output: OutputConfig {
                figures: Some(vec![FigureKind::RatioLambda, FigureKind::CrackMap]),
                ratio_lambda_max: Some(20.0),
                ..Default::default()
            },
            ..base
        },
    }
}
