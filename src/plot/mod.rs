//! Publication figures: line/point plots with shaded bands and labelled vertical markers,
//! multi-panel figures, crack maps and hysteresis loops, each written as a PNG **and** an
//! SVG next to each other (`stem.png`, `stem.svg`).
//!
//! Roles: the *description* is a plain value ([`Figure`] with [`Series`], [`Band`] and
//! [`VLine`]; or the crack list plus a [`CrackColour`]); the *renderer* is this module's
//! private layout code on top of `plotters`; the *result* is the two files or a
//! [`PlotError`] naming the file. Numerics never print; nothing here prints either.
//!
//! Design choices (what makes the figures paper-ready):
//! - **Text** uses DejaVu Sans embedded in the binary (crate `dejavu`), registered once
//!   with `plotters` under the family name `sans-serif`; no system font is needed. Every
//!   label is checked against the font's character map before drawing
//!   ([`missing_glyphs`]), so a figure never contains "tofu" boxes: a label with a
//!   character DejaVu Sans lacks is a [`PlotError::Glyph`]. Greek (λ, β, η, μ, …), `W*`,
//!   sub/superscript digits (λ₁, 10⁻³), `−`, `×`, `≤` are covered; the mathematical script
//!   letters (𝓘, U+1D4D8) are **not**: write `I`.
//! - **Sizes** (fonts, lines, margins) are fixed in pixels, chosen for printing at
//!   ≈ 257 dpi: a 900 × 600 figure is 3.5 × 2.3 in (one journal column), where tick
//!   labels (28 px) are ≈ 6.7 pt and axis labels (31 px) ≈ 7.4 pt. A larger `size` gives
//!   a physically larger figure, not larger text; panels keep the same text size, so a
//!   row of three 600 × 500 panels fits the full page width. Titles and axis labels that
//!   are too long for their space are shrunk (to at most 60 %).
//! - **PNG** is rendered 3× supersampled and box-filtered down (anti-aliased lines);
//!   **SVG** keeps the text as text (font family `sans-serif`; viewers without DejaVu Sans
//!   substitute a similar sans-serif) and uses a 4× user space (quarter-pixel geometry).
//! - **Colours**: the Okabe–Ito colour-blind-safe palette ([`OKABE_ITO`]) for series, a
//!   reversed, truncated viridis scale for continuous crack values.
//! - **Ranges**: automatic with a 4 % margin; a y range includes 0 when all data are ≥ 0
//!   (also the colour scale of a crack map); non-finite points are skipped (a line is
//!   broken there), empty series are allowed; explicit ranges clip the data.
//! - **Ticks** are "nice" numbers (1, 2, 2.5, 5 × 10ᵏ) thinned until their labels do not
//!   overlap; very large or small axes get a common factor in the axis label
//!   (`W* (×10⁻³)`); minus signs are true minus signs (U+2212).
//! - **Legend**: placed automatically inside the plot where it covers no line, marker,
//!   band or marker label (corners first, then stations along the edges); failing that,
//!   the least-covering inside spot if it hides ≤ 5 % of the data, else outside on the
//!   right (unless the plot would keep < 40 % of the width). See [`LegendPos`].
//!
//! Files, in the order a figure passes through them: [`figure`](Figure) and
//! [`crack_map`] hold the public descriptions and entry points; `validate` checks them
//! (sizes, lengths, ranges, glyphs) before anything is drawn; `layout` computes the plot
//! rectangle, axes (`ticks`) and the clipped pixel geometry (`clip`); `legend` builds,
//! places and draws the legend; `draw` paints a figure or a grid of panels on a `canvas`
//! (logical-pixel drawing over either `plotters` backend); `output` renders each scene
//! twice, to the supersampled PNG and to the SVG; `font` and `colour` are shared.
//!
//! Cost: layout is linear in the number of data points (the automatic legend placement
//! samples every line every 3 px for each of 27 candidate spots); rendering is dominated
//! by the 3× supersampled rasterisation and the box filter, ≈ 9 × width × height pixel
//! writes. A 1024-crack map is written in well under a second.

mod canvas;
mod clip;
mod colour;
mod crack_map;
mod draw;
mod error;
mod figure;
mod font;
mod layout;
mod legend;
mod output;
mod ticks;
mod validate;

pub use colour::*;
pub use crack_map::*;
pub use error::*;
pub use figure::*;
pub use font::*;
pub use validate::*;
