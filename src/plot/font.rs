//! The embedded font: DejaVu Sans (crate `dejavu`) registered with `plotters` for drawing,
//! its character map and vertical metrics read with `ttf-parser`, and text widths from
//! ab_glyph's layout (the same advances and kerning the bitmap backend draws with).
//!
//! Cost: the face is parsed once (table directory only, microseconds); a glyph lookup is
//! a binary search in the `cmap` subtable; a width is one ab_glyph layout of the string.

use std::sync::OnceLock;

use plotters::style::{FontDesc, FontFamily, FontStyle};
use ttf_parser::Face;

/// The characters of `text` (in order, without repeats) that the embedded DejaVu Sans
/// font has no glyph for. Use it to check labels before building a figure.
pub fn missing_glyphs(text: &str) -> Vec<char> {
    let mut out: Vec<char> = Vec::new();
    for ch in text.chars() {
        if !has_glyph(ch) && !out.contains(&ch) {
            out.push(ch);
        }
    }
    out
}

/// Family name under which DejaVu Sans is registered; also the SVG `font-family`.
pub(super) const FAMILY: &str = "sans-serif";

/// Register the regular and bold faces with `plotters` under [`FAMILY`] (once per
/// process); `false` if registration failed.
pub(super) fn fonts_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        let regular = plotters::style::register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular());
        let bold = plotters::style::register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold());
        regular.is_ok() && bold.is_ok()
    })
}

/// The parsed regular face of the embedded font (its character map and metrics), read
/// once with `ttf-parser`. `None` only if the embedded file failed to parse; then every
/// character counts as missing, so any label is a [`PlotError::Glyph`](super::PlotError).
pub(super) fn face() -> Option<&'static Face<'static>> {
    static FACE: OnceLock<Option<Face<'static>>> = OnceLock::new();
    FACE.get_or_init(|| Face::parse(dejavu::sans::regular(), 0).ok())
        .as_ref()
}

/// Whether the embedded font maps `ch` to a real glyph (glyph 0 is `.notdef`, the
/// "tofu" box). The lookup tries the Unicode `cmap` subtables in file order.
fn has_glyph(ch: char) -> bool {
    face().and_then(|f| f.glyph_index(ch)).is_some_and(|g| g.0 != 0)
}

/// Fraction of the ab_glyph pixel size that is one em: `unitsPerEm / (ascender −
/// descender)` from the `head` and `hhea` tables. ab_glyph scales glyphs so that the hhea
/// height (ascender − descender) equals the requested pixel size; for DejaVu Sans this is
/// 2048 / (1901 + 483) = 0.859.
pub(super) fn em_frac() -> f64 {
    face()
        .map(|f| {
            let hhea = f.tables().hhea;
            f64::from(f.units_per_em()) / (f64::from(hhea.ascender) - f64::from(hhea.descender))
        })
        .filter(|e| e.is_finite() && *e > 0.0)
        .unwrap_or(0.859)
}

/// Cap height of DejaVu Sans as a fraction of the pixel size (1493 / 2384 units).
pub(super) const CAP: f64 = 0.626;
/// Ascender and descender as fractions of the pixel size (1901 / 2384, 483 / 2384).
pub(super) const ASC: f64 = 0.797;
/// Descender as a fraction of the pixel size.
pub(super) const DESC: f64 = 0.203;

/// Width in pixels of `text` at pixel size `size` (ab_glyph advances and kerning).
pub(super) fn text_width(text: &str, size: f64, bold: bool) -> f64 {
    if text.is_empty() {
        return 0.0;
    }
    let style = if bold { FontStyle::Bold } else { FontStyle::Normal };
    // Measure at 100 px so the integer layout box costs < 1 % precision.
    FontDesc::new(FontFamily::SansSerif, 100.0, style)
        .box_size(text)
        .map(|(w, _)| f64::from(w) * size / 100.0)
        .unwrap_or(0.6 * size * text.chars().count() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Height of the hhea line box (ascender − descender) in font units.
    fn line_units(f: &Face<'_>) -> f64 {
        let hhea = f.tables().hhea;
        f64::from(hhea.ascender) - f64::from(hhea.descender)
    }

    #[test]
    fn font_metrics_match_dejavu() {
        // DejaVu Sans: unitsPerEm 2048, hhea ascender 1901, descender −483 (values of the
        // font file, independent of the parser).
        let f = face().expect("font parses");
        assert_eq!(f.units_per_em(), 2048);
        assert_eq!(
            (f.tables().hhea.ascender, f.tables().hhea.descender),
            (1901, -483)
        );
        // The quotient of the same two integers in the same order: exact.
        assert_eq!(
            em_frac().to_bits(),
            (2048.0f64 / 2384.0).to_bits(),
            "{}",
            em_frac()
        );
    }

    #[test]
    fn rounded_layout_constants_match_the_font() {
        // CAP, ASC and DESC are the font's cap height (top of 'H'), ascender and
        // descender over the hhea line box, written to 3 decimals: they must agree to
        // half a unit in the last place (5e-4).
        let f = face().expect("font parses");
        let line = line_units(f);
        let h = f.glyph_index('H').expect("H is mapped");
        let cap = f64::from(f.glyph_bounding_box(h).expect("H has an outline").y_max);
        let hhea = f.tables().hhea;
        for (name, constant, exact) in [
            ("CAP", CAP, cap / line),
            ("ASC", ASC, f64::from(hhea.ascender) / line),
            ("DESC", DESC, -f64::from(hhea.descender) / line),
        ] {
            assert!(
                (constant - exact).abs() <= 5e-4,
                "{name} = {constant}, font gives {exact}"
            );
        }
    }

    #[test]
    fn bold_face_has_the_same_character_map() {
        // Labels are checked against the regular face only; the bold face (panel letters)
        // must draw the same characters. Compare the two maps over the ranges we use.
        let bold = Face::parse(dejavu::sans::bold(), 0).expect("bold parses");
        for ch in ('\u{20}'..='\u{7E}')
            .chain('\u{391}'..='\u{3C9}')
            .chain("−×≤≥⁰¹²³⁴⁵⁶⁷⁸⁹⁻₀₁₂₃".chars())
        {
            let regular = has_glyph(ch);
            let in_bold = bold.glyph_index(ch).is_some_and(|g| g.0 != 0);
            assert!(!regular || in_bold, "bold face lacks {ch:?}");
        }
    }
}
