//! The description of an x–y figure ([`Figure`] with [`Series`], [`Band`], [`VLine`]) and
//! the entry points that write it alone ([`Figure::save`]) or in a panel grid
//! ([`save_panels`]).

use std::path::Path;

use super::colour::Rgb;
use super::draw::{FigureScene, PanelScene};
use super::error::PlotError;
use super::output::write_outputs;
use super::validate::{check_size, validate_figure};

/// Point marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled upward triangle.
    Triangle,
    /// Diagonal cross (×).
    Cross,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Solid line through the points (broken at non-finite points).
    #[default]
    Line,
    /// Dashed line.
    Dashed,
    /// Markers only.
    Points(Marker),
    /// Solid line with markers.
    LinePoints(Marker),
}

/// One data series `(x_i, y_i)`. Points with a non-finite coordinate are skipped.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend label; empty: not in the legend.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Line / marker style.
    pub style: Style,
    /// Colour; `None`: the next Okabe–Ito colour (by series index).
    pub colour: Option<Rgb>,
}

impl Series {
    /// A solid-line series.
    pub fn line(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.to_string(),
            x,
            y,
            style: Style::Line,
            colour: None,
        }
    }

    /// A markers-only series.
    pub fn points(label: &str, x: Vec<f64>, y: Vec<f64>, marker: Marker) -> Self {
        Series {
            label: label.to_string(),
            x,
            y,
            style: Style::Points(marker),
            colour: None,
        }
    }

    /// The same series with another style.
    pub fn with_style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The same series with a fixed colour.
    pub fn with_colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// A shaded band between `lo(x)` and `hi(x)` (e.g. min/max over realisations), drawn
/// beneath the series. Samples with a non-finite value break the band.
#[derive(Debug, Clone, Default)]
pub struct Band {
    /// Legend label; empty: not in the legend.
    pub label: String,
    /// Abscissae (increasing).
    pub x: Vec<f64>,
    /// Lower edge (same length as `x`).
    pub lo: Vec<f64>,
    /// Upper edge (same length as `x`).
    pub hi: Vec<f64>,
    /// Fill colour (drawn at 25 % opacity); `None`: Okabe–Ito colour of the band's index,
    /// i.e. band `i` matches series `i`.
    pub colour: Option<Rgb>,
}

/// A labelled vertical dashed line at `x` (e.g. the thresholds λ₁, λ₂). The label is
/// written at the top of the plot beside the line; labels that would collide are stacked.
#[derive(Debug, Clone, Default)]
pub struct VLine {
    /// Label (may be empty).
    pub label: String,
    /// Position; a non-finite value is skipped.
    pub x: f64,
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// Inside where it covers no data (corners first), else outside on the right or the
    /// least-covering inside spot (see the module doc).
    #[default]
    Auto,
    /// Inside, upper left.
    UpperLeft,
    /// Inside, upper right.
    UpperRight,
    /// Inside, lower left.
    LowerLeft,
    /// Inside, lower right.
    LowerRight,
    /// Outside the plot, right of it.
    Outside,
    /// No legend.
    Hidden,
}

/// A single x–y plot. Build with [`Figure::new`] and struct update syntax, then
/// [`Figure::save`].
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title above the plot (may be empty).
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Data series, drawn in order on top of the bands.
    pub series: Vec<Series>,
    /// Shaded bands.
    pub bands: Vec<Band>,
    /// Vertical marker lines.
    pub vlines: Vec<VLine>,
    /// Explicit x range (data outside is clipped); `None`: automatic.
    pub x_range: Option<(f64, f64)>,
    /// Explicit y range; `None`: automatic, including 0 when all data are ≥ 0.
    pub y_range: Option<(f64, f64)>,
    /// Image size in pixels, default 900 × 600 (each side in `MIN_SIDE..=MAX_SIDE`).
    pub size: (u32, u32),
    /// Legend placement, default [`LegendPos::Auto`].
    pub legend: LegendPos,
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            bands: Vec::new(),
            vlines: Vec::new(),
            x_range: None,
            y_range: None,
            size: (900, 600),
            legend: LegendPos::Auto,
        }
    }
}

impl Figure {
    /// An empty 900 × 600 figure with a title and axis labels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Figure {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            ..Figure::default()
        }
    }

    /// Write `stem.png` and `stem.svg` (parent directories are created).
    pub fn save(&self, stem: &Path) -> Result<(), PlotError> {
        check_size(self.size, stem)?;
        validate_figure(self, stem)?;
        write_outputs(&FigureScene { fig: self }, stem)
    }
}

/// Several figures in a grid of `cols` columns (row-major), each in a cell the size of the
/// largest figure, labelled (a), (b), … at the top left. Writes `stem.png` and `stem.svg`.
pub fn save_panels(figs: &[Figure], cols: usize, stem: &Path) -> Result<(), PlotError> {
    if figs.is_empty() {
        return Err(PlotError::Invalid {
            path: stem.to_path_buf(),
            message: "figs is empty: no panels to draw".into(),
        });
    }
    if cols == 0 {
        return Err(PlotError::Invalid {
            path: stem.to_path_buf(),
            message: "cols (number of panel columns) must be ≥ 1, got 0".into(),
        });
    }
    let cols = cols.min(figs.len());
    let rows = figs.len().div_ceil(cols);
    let cell = figs
        .iter()
        .fold((0u32, 0u32), |(w, h), f| (w.max(f.size.0), h.max(f.size.1)));
    for f in figs {
        check_size(f.size, stem)?;
        validate_figure(f, stem)?;
    }
    let total = (
        (cell.0 as u64 * cols as u64).min(u32::MAX as u64) as u32,
        (cell.1 as u64 * rows as u64).min(u32::MAX as u64) as u32,
    );
    check_size(total, stem)?;
    write_outputs(
        &PanelScene {
            figs,
            cols,
            rows,
            cell,
        },
        stem,
    )
}

/// A hysteresis loop `y(g)` over the load-path coordinate `g`: one solid line (no legend),
/// x label `g`. Adjust the returned figure freely before saving.
pub fn loop_figure(g: &[f64], y: &[f64], title: &str, y_label: &str) -> Figure {
    Figure {
        title: title.to_string(),
        x_label: "g".to_string(),
        y_label: y_label.to_string(),
        series: vec![Series::line("", g.to_vec(), y.to_vec())],
        legend: LegendPos::Hidden,
        ..Figure::default()
    }
}
