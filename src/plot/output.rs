//! Writing a scene twice: to a PNG drawn 3× supersampled in memory and box-filtered down
//! (2× above 4 MP, 1× above 16 MP, bounding memory at ≤ 36 MP × 3 bytes), and to an SVG
//! drawn in a 4× user space with the text kept as text.
//!
//! Cost: the PNG dominates, ≈ k² × width × height pixel writes for the rasterisation and
//! the same for the box filter.

use std::path::{Path, PathBuf};

use plotters::prelude::{BitMapBackend, DrawingBackend, IntoDrawingArea, SVGBackend};

use super::canvas::{Canvas, DrawResult, err};
use super::error::PlotError;
use super::font::fonts_ready;
/// Something drawable at a fixed logical size: a figure, a panel grid or a crack map.
pub(super) trait Scene {
    /// Logical size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draw the whole scene on `c`.
    fn draw<DB: DrawingBackend>(&self, c: &Canvas<'_, DB>) -> DrawResult;
}

/// `stem` with `.ext` appended (a stem may itself contain dots).
pub(super) fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Supersampling factor for the PNG: 3 up to 4 MP, then 2 up to 16 MP, else 1 (bounded
/// memory: ≤ 36 MP × 3 bytes).
pub(super) fn supersample(w: u32, h: u32) -> u32 {
    let mp = u64::from(w) * u64::from(h);
    if mp <= 4_000_000 {
        3
    } else if mp <= 16_000_000 {
        2
    } else {
        1
    }
}

/// Box-filter a `k`-times supersampled RGB buffer down to `w × h` (rounded means).
pub(super) fn downsample(buf: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let dw = w * k;
    let mut out = vec![0u8; w * h * 3];
    let n = (k * k) as u32;
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0u32; 3];
            for sy in 0..k {
                let row = ((y * k + sy) * dw + x * k) * 3;
                for sx in 0..k {
                    let p = row + sx * 3;
                    acc[0] += u32::from(buf[p]);
                    acc[1] += u32::from(buf[p + 1]);
                    acc[2] += u32::from(buf[p + 2]);
                }
            }
            let o = (y * w + x) * 3;
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

/// Render `scene` to `stem.png` and `stem.svg`, creating the parent directory.
pub(super) fn write_outputs<S: Scene>(scene: &S, stem: &Path) -> Result<(), PlotError> {
    let png = with_ext(stem, "png");
    let svg = with_ext(stem, "svg");
    if !fonts_ready() {
        return Err(PlotError::Invalid {
            path: stem.to_path_buf(),
            message: "the embedded DejaVu Sans font could not be registered".into(),
        });
    }
    if let Some(parent) = png.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| PlotError::Io {
            path: png.clone(),
            message: format!("cannot create directory {}: {e}", parent.display()),
        })?;
    }
    let (w, h) = scene.size();
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| PlotError::Io { path, message }
    };

    // PNG: draw at k× into memory, box-filter down, encode via plotters' bitmap backend.
    let k = supersample(w, h);
    let (dw, dh) = (w * k, h * k);
    let mut buf = vec![255u8; dw as usize * dh as usize * 3];
    {
        let area = BitMapBackend::with_buffer(&mut buf, (dw, dh)).into_drawing_area();
        let c = Canvas {
            area: &area,
            k: f64::from(k),
            svg: false,
            w: f64::from(w),
            h: f64::from(h),
        };
        scene.draw(&c).map_err(io(&png))?;
        area.present().map_err(err).map_err(io(&png))?;
    }
    let small = downsample(&buf, w as usize, h as usize, k as usize);
    drop(buf);
    let mut be = BitMapBackend::new(&png, (w, h));
    be.blit_bitmap((0, 0), (w, h), &small)
        .map_err(err)
        .map_err(io(&png))?;
    be.present().map_err(err).map_err(io(&png))?;
    drop(be);

    // SVG: the same drawing with text kept as text. plotters writes integer coordinates,
    // so draw in a 4× user space and declare the real size in the header (the viewBox
    // keeps the 4× coordinates): quarter-pixel precision and fractional stroke widths.
    let mut doc = String::new();
    {
        let area = SVGBackend::with_string(&mut doc, (w * SVG_K, h * SVG_K)).into_drawing_area();
        let c = Canvas {
            area: &area,
            k: f64::from(SVG_K),
            svg: true,
            w: f64::from(w),
            h: f64::from(h),
        };
        scene.draw(&c).map_err(io(&svg))?;
        area.present().map_err(err).map_err(io(&svg))?;
    }
    let header = format!("<svg width=\"{}\" height=\"{}\"", w * SVG_K, h * SVG_K);
    let doc = doc.replacen(&header, &format!("<svg width=\"{w}\" height=\"{h}\""), 1);
    std::fs::write(&svg, doc).map_err(|e| PlotError::Io {
        path: svg.clone(),
        message: e.to_string(),
    })
}

/// SVG user units per pixel (see [`write_outputs`]).
pub(super) const SVG_K: u32 = 4;
