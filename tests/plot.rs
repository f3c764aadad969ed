//! Figures are written as PNG + SVG, at the requested size, with the labels present, and
//! bad data never panic. Set `CRACKDAMP_PLOT_SAMPLES=<dir>` to also keep the sample
//! figures there for inspection.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crackdamp::geometry::Crack;
use crackdamp::plot::{
    Band, CrackColour, Figure, LegendPos, Marker, PlotError, Series, Style, VLine, crack_map, loop_figure,
    missing_glyphs, save_panels,
};
use crackdamp::solver::NodeState;

/// A fresh, unique temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("crackdamp-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn stem(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn keep_sample(stem: &Path, name: &str) {
    if let Ok(dir) = std::env::var("CRACKDAMP_PLOT_SAMPLES") {
        for ext in ["png", "svg"] {
            let from = PathBuf::from(format!("{}.{ext}", stem.display()));
            let to = Path::new(&dir).join(format!("{name}.{ext}"));
            std::fs::copy(from, to).unwrap();
        }
    }
}

/// Width and height from the PNG signature + IHDR chunk (bytes 16..24, big-endian).
fn png_size(stem: &Path) -> (u32, u32) {
    let bytes = std::fs::read(format!("{}.png", stem.display())).unwrap();
    assert!(
        bytes.len() > 1000,
        "PNG suspiciously small: {} bytes",
        bytes.len()
    );
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    (be(16), be(20))
}

fn svg_text(stem: &Path) -> String {
    let s = std::fs::read_to_string(format!("{}.svg", stem.display())).unwrap();
    assert!(
        s.starts_with("<svg") && s.trim_end().ends_with("</svg>"),
        "SVG document"
    );
    s
}

/// W* against λ as in the paper's Fig. 3: zero below λ₁, growing after it; a band of
/// population scatter, the uncoupled closed form dashed, solver points as triangles.
fn sample_w_lambda() -> Figure {
    let (l1, l2) = (0.32, 0.81);
    let lam: Vec<f64> = (0..=60).map(|i| 1.5 * f64::from(i) / 60.0).collect();
    let w = |l: f64, c: f64| {
        if l <= l1 {
            0.0
        } else {
            c * (l - l1).powi(2) * (1.0 + 0.8 * (l - l1))
        }
    };
    let mean: Vec<f64> = lam.iter().map(|&l| w(l, 1.0)).collect();
    let unc: Vec<f64> = lam.iter().map(|&l| w(l, 0.8)).collect();
    let lo: Vec<f64> = lam.iter().map(|&l| w(l, 0.85)).collect();
    let hi: Vec<f64> = lam.iter().map(|&l| w(l, 1.18)).collect();
    let px: Vec<f64> = (0..=10).map(|i| 0.15 * f64::from(i)).collect();
    let py: Vec<f64> = px.iter().map(|&l| w(l, 1.0)).collect();
    Figure {
        series: vec![
            Series::line("coupled, mean of 20 sets", lam.clone(), mean),
            Series::line("uncoupled, Eq. (44)", lam.clone(), unc).with_style(Style::Dashed),
            Series::points("exact solver", px, py, Marker::Triangle),
        ],
        bands: vec![Band {
            label: "min–max over 20 sets".into(),
            x: lam,
            lo,
            hi,
            colour: None,
        }],
        vlines: vec![
            VLine {
                label: "λ₁".into(),
                x: l1,
            },
            VLine {
                label: "λ₂".into(),
                x: l2,
            },
        ],
        ..Figure::new(
            "Dissipation per cycle, N = 100, f = 0.5",
            "load amplitude λ",
            "W* = W / (π a² σ²/E)",
        )
    }
}

/// `n × n` cracks on a jittered unit grid with pseudo-random angles: half-length 0.3 and
/// jitter ≤ 0.08 keep neighbours ≥ 0.84 apart, so no two cracks intersect.
fn grid_cracks(n: usize) -> Vec<Crack> {
    let mut v = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let k = (i * n + j) as f64;
            let jx = 0.08 * (k * 12.9898).sin();
            let jy = 0.08 * (k * 78.233).cos();
            let phi = (k * 2.399_963).rem_euclid(std::f64::consts::PI);
            v.push(Crack {
                x: i as f64 + jx,
                y: j as f64 + jy,
                a: 0.3,
                phi,
            });
        }
    }
    v
}

fn states_for(cracks: &[Crack]) -> Vec<NodeState> {
    cracks
        .iter()
        .map(|c| {
            // Orientation-dependent, as under a uniaxial compression.
            let d = (c.phi - std::f64::consts::FRAC_PI_4).abs();
            if d < 0.25 {
                NodeState::SlipPos
            } else if (c.phi - 3.0 * std::f64::consts::FRAC_PI_4).abs() < 0.25 {
                NodeState::SlipNeg
            } else if c.phi < 0.12 || c.phi > 3.02 {
                NodeState::Open
            } else {
                NodeState::Stick
            }
        })
        .collect()
}

#[test]
fn figure_writes_png_and_svg_with_labels() {
    let dir = TempDir::new("figure");
    let stem = dir.stem("w_lambda");
    let fig = sample_w_lambda();
    fig.save(&stem).unwrap();
    assert_eq!(png_size(&stem), (900, 600));
    let svg = svg_text(&stem);
    assert!(svg.starts_with(r#"<svg width="900" height="600" viewBox="0 0 3600 2400""#));
    for text in [
        "load amplitude λ",
        "W* = W / (π a² σ²/E)",
        "Dissipation per cycle",
        "coupled, mean of 20 sets",
        "uncoupled, Eq. (44)",
        "exact solver",
        "min–max over 20 sets",
        "λ₁",
        "λ₂",
    ] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    // Series colours: Okabe–Ito blue and vermillion strokes.
    assert!(svg.contains("#0072B2") && svg.contains("#D55E00"));
    keep_sample(&stem, "sample_w_lambda");
}

#[test]
fn custom_size_and_legend_positions() {
    let dir = TempDir::new("sizes");
    for (i, pos) in [
        LegendPos::Auto,
        LegendPos::UpperLeft,
        LegendPos::LowerRight,
        LegendPos::Outside,
        LegendPos::Hidden,
    ]
    .into_iter()
    .enumerate()
    {
        let stem = dir.stem(&format!("f{i}"));
        let fig = Figure {
            size: (640, 480),
            legend: pos,
            ..sample_w_lambda()
        };
        fig.save(&stem).unwrap();
        assert_eq!(png_size(&stem), (640, 480));
        let svg = svg_text(&stem);
        // The legend label appears iff the legend is shown.
        assert_eq!(svg.contains("exact solver"), pos != LegendPos::Hidden, "{pos:?}");
    }
}

#[test]
fn non_finite_and_empty_data_do_not_panic() {
    let dir = TempDir::new("nan");
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let fig = Figure {
        series: vec![
            Series::line(
                "gaps",
                vec![0.0, 1.0, nan, 3.0, 4.0, inf],
                vec![1.0, nan, 2.0, 3.0, -inf, 5.0],
            ),
            Series::line("empty", vec![], vec![]),
            Series::points("all NaN", vec![nan; 4], vec![nan; 4], Marker::Circle),
            Series::line("huge", vec![0.0, 1e300, 2.0], vec![0.0, 1.0, -1e300])
                .with_style(Style::LinePoints(Marker::Cross)),
        ],
        bands: vec![Band {
            label: "band".into(),
            x: vec![0.0, 1.0, 2.0, nan, 4.0],
            lo: vec![0.0, nan, 1.0, 1.0, 2.0],
            hi: vec![1.0, 2.0, 0.5, 3.0, inf],
            colour: Some((120, 120, 120)),
        }],
        vlines: vec![
            VLine {
                label: "nan".into(),
                x: nan,
            },
            VLine {
                label: "x = 2".into(),
                x: 2.0,
            },
        ],
        ..Figure::new("bad data", "x", "y")
    };
    fig.save(&dir.stem("bad")).unwrap();
    assert_eq!(png_size(&dir.stem("bad")), (900, 600));
    // An explicit range clips everything outside it.
    let clipped = Figure {
        x_range: Some((0.5, 1.5)),
        y_range: Some((-1.0, 1.0)),
        ..fig.clone()
    };
    clipped.save(&dir.stem("clipped")).unwrap();
    // Nothing at all, and a constant series (zero span).
    Figure::default().save(&dir.stem("empty")).unwrap();
    let flat = Figure {
        series: vec![Series::line("flat", vec![1.0, 1.0], vec![2.0, 2.0])],
        ..Figure::default()
    };
    flat.save(&dir.stem("flat")).unwrap();
    assert!(svg_text(&dir.stem("flat")).contains("flat"));
}

#[test]
fn tiny_and_huge_values_get_a_common_factor() {
    let dir = TempDir::new("exp");
    let x: Vec<f64> = (0..20).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|v| 3e-4 * v).collect();
    let fig = Figure {
        series: vec![Series::line("", x.clone(), y)],
        ..Figure::new("", "g", "W*")
    };
    let stem = dir.stem("small");
    fig.save(&stem).unwrap();
    assert!(svg_text(&stem).contains("W* (×10⁻³)"));
    let big = Figure {
        series: vec![Series::line("", x.iter().map(|v| v * 1e5).collect(), x)],
        ..Figure::new("", "N", "y")
    };
    let stem = dir.stem("big");
    big.save(&stem).unwrap();
    assert!(svg_text(&stem).contains("N (×10⁶)"));
}

#[test]
fn invalid_input_is_an_error_naming_the_file() {
    let dir = TempDir::new("errors");
    let stem = dir.stem("bad_fig");
    let mismatch = Figure {
        series: vec![Series::line("s", vec![0.0, 1.0], vec![0.0])],
        ..Figure::default()
    };
    let e = mismatch.save(&stem).unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::Length {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("bad_fig"), "{e}");
    // The message names the field, as a path into the figure description.
    assert!(e.to_string().contains("series[0].y"), "{e}");

    let band = Figure {
        bands: vec![Band {
            x: vec![0.0, 1.0],
            lo: vec![0.0, 1.0],
            hi: vec![1.0],
            ..Band::default()
        }],
        ..Figure::default()
    };
    let e = band.save(&stem).unwrap_err();
    assert!(matches!(e, PlotError::Length { .. }), "{e}");
    assert!(e.to_string().contains("bands[0]."), "{e}");

    let range = Figure {
        y_range: Some((1.0, 1.0)),
        ..Figure::default()
    };
    assert!(matches!(
        range.save(&stem),
        Err(PlotError::Range { axis: "y", .. })
    ));
    let range = Figure {
        x_range: Some((0.0, f64::NAN)),
        ..Figure::default()
    };
    let e = range.save(&stem).unwrap_err();
    assert!(matches!(e, PlotError::Range { axis: "x", .. }), "{e}");
    assert!(e.to_string().contains("x_range"), "{e}");

    let glyph = Figure::new("", "", "𝓘 (mathematical script I)");
    let e = glyph.save(&stem).unwrap_err();
    assert!(matches!(e, PlotError::Glyph { ch: '𝓘', .. }), "{e}");
    assert!(e.to_string().contains("U+1D4D8"), "{e}");

    let small = Figure {
        size: (200, 600),
        ..Figure::default()
    };
    assert!(matches!(
        small.save(&stem),
        Err(PlotError::Size { width: 200, .. })
    ));

    assert!(matches!(
        save_panels(&[], 2, &stem),
        Err(PlotError::Invalid { .. })
    ));
    let e = save_panels(&[Figure::default()], 0, &stem).unwrap_err();
    assert!(matches!(e, PlotError::Invalid { .. }), "{e}");
    assert!(e.to_string().contains("cols"), "{e}");

    let cracks = grid_cracks(3);
    let e = crack_map(&cracks, CrackColour::State(vec![NodeState::Stick; 8]), "", &stem).unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::Length {
                expected: 9,
                got: 8,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("colour states"), "{e}");
    let e = crack_map(
        &cracks,
        CrackColour::Value {
            values: vec![1.0; 10],
            label: "W".into(),
        },
        "",
        &stem,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::Length {
                expected: 9,
                got: 10,
                ..
            }
        ),
        "{e}"
    );
    // Nothing was written by the failed calls.
    assert!(!dir.stem("bad_fig.png").exists() && !dir.stem("bad_fig.svg").exists());

    // A file that cannot be created (its "directory" is a regular file) is an Io error.
    std::fs::write(dir.stem("plain_file"), b"x").unwrap();
    let e = Figure::default()
        .save(&dir.stem("plain_file").join("fig"))
        .unwrap_err();
    assert!(matches!(e, PlotError::Io { .. }), "{e}");
    assert!(e.to_string().contains("plain_file"), "{e}");
}

#[test]
fn font_covers_the_symbols_we_use() {
    // Greek, W*, sub/superscripts, operators used in labels and tick labels.
    assert_eq!(
        missing_glyphs("λβηγμνσφπΔΣ W* I λ₁λ₂ 10⁻³⁴⁵⁶⁷⁸⁹⁰¹² −×·≤≥–°"),
        Vec::<char>::new()
    );
    assert_eq!(missing_glyphs("𝓘x𝓘"), vec!['𝓘']);
    assert_eq!(missing_glyphs("中"), vec!['中']);
}

#[test]
fn panels_side_by_side() {
    let dir = TempDir::new("panels");
    let stem = dir.stem("fig3");
    let a = sample_w_lambda();
    let b = Figure {
        title: "uncoupled only".into(),
        series: vec![a.series[1].clone()],
        bands: vec![],
        ..a.clone()
    };
    let g: Vec<f64> = (0..=200)
        .map(|i| (f64::from(i) / 200.0 * 2.0 * std::f64::consts::PI).sin())
        .collect();
    let y: Vec<f64> = g
        .iter()
        .enumerate()
        .map(|(i, &v)| 0.8 * v + 0.2 * (i as f64 / 30.0).cos())
        .collect();
    let c = loop_figure(&g, &y, "hysteresis loop", "mean strain ε");
    let figs = [
        Figure {
            size: (600, 500),
            ..a
        },
        Figure {
            size: (600, 500),
            ..b
        },
        Figure {
            size: (600, 500),
            ..c
        },
    ];
    save_panels(&figs, 3, &stem).unwrap();
    assert_eq!(png_size(&stem), (1800, 500));
    let svg = svg_text(&stem);
    for t in [
        "(a)",
        "(b)",
        "(c)",
        "uncoupled only",
        "hysteresis loop",
        "mean strain ε",
    ] {
        assert!(svg.contains(t), "SVG lacks {t:?}");
    }
    keep_sample(&stem, "sample_panels");
    // Two columns: 3 panels in 2 rows.
    save_panels(&figs, 2, &stem).unwrap();
    assert_eq!(png_size(&stem), (1200, 1000));
}

#[test]
fn loop_figure_is_a_single_line() {
    let dir = TempDir::new("loop");
    let g = [0.0, 1.0, 0.0, -1.0, 0.0];
    let y = [0.0, 1.0, 0.3, -1.0, -0.3];
    let fig = loop_figure(&g, &y, "loop", "v / a");
    assert_eq!(fig.series.len(), 1);
    assert_eq!(fig.series[0].style, Style::Line);
    assert_eq!(fig.x_label, "g");
    let stem = dir.stem("loop");
    fig.save(&stem).unwrap();
    let svg = svg_text(&stem);
    assert!(svg.contains(">\ng\n</text>"), "x label g");
    assert!(svg.contains("v / a"));
    keep_sample(&stem, "sample_loop");
}

#[test]
fn crack_map_by_state_1000_cracks_is_fast() {
    let dir = TempDir::new("cracks");
    let cracks = grid_cracks(32);
    assert_eq!(cracks.len(), 1024);
    let states = states_for(&cracks);
    let stem = dir.stem("states");
    let t = Instant::now();
    crack_map(
        &cracks,
        CrackColour::State(states.clone()),
        "Node states at λ = 0.8",
        &stem,
    )
    .unwrap();
    let dt = t.elapsed().as_secs_f64();
    assert!(dt < 1.0, "1024-crack map took {dt:.3} s");
    assert_eq!(png_size(&stem), (900, 720));
    let svg = svg_text(&stem);
    let n_stick = states.iter().filter(|&&s| s == NodeState::Stick).count();
    assert!(svg.contains(&format!("stick ({n_stick})")), "legend with counts");
    assert!(svg.contains("slip −") && svg.contains("slip +") && svg.contains("open"));
    keep_sample(&stem, "sample_crack_states");
}

#[test]
fn crack_map_by_value_and_plain() {
    let dir = TempDir::new("values");
    let cracks = grid_cracks(12);
    let mut values: Vec<f64> = cracks
        .iter()
        .map(|c| 2e-3 * (2.0 * c.phi).sin().powi(2) * (1.0 + 0.1 * c.x))
        .collect();
    values[5] = f64::NAN;
    let stem = dir.stem("values");
    crack_map(
        &cracks,
        CrackColour::Value {
            values,
            label: "dissipation per crack W_j".into(),
        },
        "Dissipation map",
        &stem,
    )
    .unwrap();
    assert_eq!(png_size(&stem), (900, 720));
    assert!(svg_text(&stem).contains("dissipation per crack W_j (×10⁻³)"));
    keep_sample(&stem, "sample_crack_values");

    let stem = dir.stem("plain");
    crack_map(&cracks[..1], CrackColour::Plain, "", &stem).unwrap();
    crack_map(&[], CrackColour::Plain, "no cracks", &stem).unwrap();
    let bad = vec![Crack {
        x: f64::NAN,
        y: 0.0,
        a: 1.0,
        phi: 0.0,
    }];
    crack_map(&bad, CrackColour::Plain, "", &stem).unwrap();
    assert_eq!(png_size(&stem), (900, 720));
}
