//! Crack geometry: a single plane crack and a validated set of them, with CSV I/O.
//!
//! Conventions (errata): crack `i` has centre `(x, y)`, semi-length `a > 0` and angle
//! `phi` (radians, counter-clockwise from the global x axis). Its local axes are `x_i`
//! along the crack and `y_i` normal to it; the tips are `z ± a e^{i phi}` (Eq. 29).
//!
//! File format: UTF-8 CSV with a header naming at least the columns `x,y,a,phi` (any
//! order, extra columns ignored, no column named twice), `#` comment lines allowed
//! anywhere; a data row may not have more fields than the header. Every error names the
//! file and the 1-based line. Writing uses Rust's shortest round-trip float formatting, so
//! read ∘ write is the identity bit for bit.
//!
//! Touching rule (one rule everywhere, [`too_close`]): two cracks intersect or touch when
//! the distance between their segments is at most `TOUCH_TOL (a_i + a_j)` (or an optional
//! absolute gap, when larger). It is relative to the crack lengths, so it does not depend
//! on the units or on the position of the pair; the distance itself is computed in
//! coordinates scaled by `1/(a_i + a_j)` about one crack's centre.
//!
//! Parts: the CSV readers (`csv_io`: a streaming fast path for crack files, the general
//! `csv`-crate reader whose messages are the reference) and the intersection check
//! (`intersect`: a counting-sorted grid, O(N) expected); both re-exported here. Reading
//! and validating 10⁶ cracks takes about 0.3 s and 40 MB (docs/performance.md, "Crack input at file speed").

mod csv_io;
mod intersect;
pub use csv_io::*;
pub use intersect::*;

use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One plane crack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crack {
    /// Centre x coordinate.
    pub x: f64,
    /// Centre y coordinate.
    pub y: f64,
    /// Semi-length (> 0).
    pub a: f64,
    /// Orientation in radians, counter-clockwise from the global x axis.
    pub phi: f64,
}

impl Crack {
    /// A crack from its centre, semi-length and angle (not validated; see [`CrackSet::new`]).
    pub fn new(x: f64, y: f64, a: f64, phi: f64) -> Self {
        Crack { x, y, a, phi }
    }

    /// Centre as a complex number `z_i = x + i y`.
    pub fn centre(&self) -> (f64, f64) {
        (self.x, self.y)
    }

    /// The two tips `(A, B) = z ± a e^{i phi}` (Eq. 29).
    pub fn tips(&self) -> ((f64, f64), (f64, f64)) {
        let (s, c) = self.phi.sin_cos();
        (
            (self.x + self.a * c, self.y + self.a * s),
            (self.x - self.a * c, self.y - self.a * s),
        )
    }
}

/// The largest of `|x|`, `|y|` and `a` over a set of cracks, as
/// [`crate::numerics::pow2_scale`]: the length unit in which every coordinate is at most 2
/// in magnitude.
pub fn length_scale(cracks: &[Crack]) -> f64 {
    let m = cracks
        .iter()
        .fold(0.0f64, |m, c| m.max(c.x.abs()).max(c.y.abs()).max(c.a));
    crate::numerics::pow2_scale(m)
}

/// Smallest distance between the segments of two cracks (0 if they cross or touch).
///
/// Computed in coordinates relative to `p`'s centre and scaled by `L = a_p + a_q`, then
/// multiplied by `L`, so squares of lengths never overflow or underflow (any
/// `a ≤ 1e300` works) and the result is relative to the crack sizes.
pub fn segment_distance(p: &Crack, q: &Crack) -> f64 {
    let l = p.a + q.a;
    let inv = 1.0 / l;
    let tips = |c: &Crack, dx: f64, dy: f64| {
        let (s, co) = c.phi.sin_cos();
        let (ex, ey) = (c.a * inv * co, c.a * inv * s);
        ((dx + ex, dy + ey), (dx - ex, dy - ey))
    };
    let (p1, p2) = tips(p, 0.0, 0.0);
    let (q1, q2) = tips(q, (q.x - p.x) * inv, (q.y - p.y) * inv);
    if segments_cross(p1, p2, q1, q2) {
        return 0.0;
    }
    let d = point_segment(p1, q1, q2)
        .min(point_segment(p2, q1, q2))
        .min(point_segment(q1, p1, p2))
        .min(point_segment(q2, p1, p2));
    d * l
}

/// The touching rule: true if the segments of `p` and `q` are within
/// `max(gap, TOUCH_TOL (a_p + a_q))` of each other (module doc).
pub fn too_close(p: &Crack, q: &Crack, gap: f64) -> bool {
    segment_distance(p, q) <= touch_distance(p, q, gap)
}

/// The distance below which [`too_close`] holds: `max(gap, TOUCH_TOL (a_p + a_q))`.
pub fn touch_distance(p: &Crack, q: &Crack, gap: f64) -> f64 {
    gap.max(TOUCH_TOL * (p.a + q.a))
}

fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

fn segments_cross(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

fn point_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + t * dx - p.0).powi(2) + (a.1 + t * dy - p.1).powi(2)).sqrt()
}

/// A non-empty set of valid, pairwise non-intersecting cracks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackSet {
    cracks: Vec<Crack>,
}

/// Relative tolerance under which two segments count as touching: a gap of at most
/// `TOUCH_TOL * (a_i + a_j)` is treated as an intersection (the influence coefficients
/// are singular there); see [`too_close`].
pub const TOUCH_TOL: f64 = 1e-9;

impl CrackSet {
    /// Validate and build. Errors: empty set, non-finite values, `a <= 0`, and any
    /// intersecting or touching pair (named, 0-based). Cost O(N) expected (grid).
    pub fn new(cracks: Vec<Crack>) -> Result<Self, InputError> {
        Self::with_context(cracks, None)
    }

    fn with_context(cracks: Vec<Crack>, path: Option<&Path>) -> Result<Self, InputError> {
        let src = path
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("<cracks>"));
        if cracks.is_empty() {
            return Err(InputError::File {
                path: src,
                message: "the crack set is empty".into(),
            });
        }
        for (i, c) in cracks.iter().enumerate() {
            for (name, v) in [("x", c.x), ("y", c.y), ("a", c.a), ("phi", c.phi)] {
                if !v.is_finite() {
                    return Err(InputError::Field {
                        path: src.clone(),
                        line: i + 1,
                        field: name.into(),
                        message: format!("crack {i}: must be finite, got {v}"),
                    });
                }
            }
            if c.a <= 0.0 {
                return Err(InputError::Field {
                    path: src.clone(),
                    line: i + 1,
                    field: "a".into(),
                    message: format!("crack {i}: semi-length must be > 0, got {}", c.a),
                });
            }
        }
        if let Some((i, j)) = first_close_pair(&cracks, 0.0) {
            let context = path.map(|p| format!("{}: ", p.display())).unwrap_or_default();
            return Err(InputError::Intersecting { context, i, j });
        }
        Ok(CrackSet { cracks })
    }

    /// The cracks.
    pub fn cracks(&self) -> &[Crack] {
        &self.cracks
    }

    /// Number of cracks N.
    pub fn len(&self) -> usize {
        self.cracks.len()
    }

    /// Always false (a `CrackSet` is non-empty by construction).
    pub fn is_empty(&self) -> bool {
        self.cracks.is_empty()
    }

    /// Mean semi-length ā (Eq. 43): `Σ a / N`, or `Σ (a / N)` where the plain sum would
    /// overflow (semi-lengths near `f64::MAX`).
    pub fn mean_a(&self) -> f64 {
        let n = self.len() as f64;
        let s = self.cracks.iter().map(|c| c.a).sum::<f64>();
        if s.is_finite() {
            s / n
        } else {
            self.cracks.iter().map(|c| c.a / n).sum::<f64>()
        }
    }

    /// Bounding box of the centres `(xmin, ymin, xmax, ymax)`.
    pub fn bounding_box(&self) -> (f64, f64, f64, f64) {
        let mut b = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for c in &self.cracks {
            b = (b.0.min(c.x), b.1.min(c.y), b.2.max(c.x), b.3.max(c.y));
        }
        b
    }

    /// The same set rigidly rotated by `theta` about the origin and translated by `(dx, dy)`.
    pub fn transformed(&self, theta: f64, dx: f64, dy: f64) -> Result<Self, InputError> {
        let (s, c) = theta.sin_cos();
        CrackSet::new(
            self.cracks
                .iter()
                .map(|k| Crack::new(c * k.x - s * k.y + dx, s * k.x + c * k.y + dy, k.a, k.phi + theta))
                .collect(),
        )
    }

    /// Read a crack CSV file (see the module doc for the format). The file is streamed
    /// ([`read_cracks_fast`]): memory is the cracks plus a 1 MiB buffer. A file the fast
    /// path does not take (quoting, or any error) is read whole by the general reader,
    /// which reports the error.
    pub fn read_csv(path: &Path) -> Result<Self, InputError> {
        if let Ok(file) = std::fs::File::open(path) {
            let size = file.metadata().map_or(0, |m| m.len() as usize);
            if let Some((cracks, lines)) = read_cracks_fast(file, size) {
                return Self::with_lines(cracks, path, |r| lines.line(r));
            }
        }
        let text = read_utf8(path)?;
        Self::parse_csv_general(&text, path)
    }

    /// Parse crack CSV text; `path` is used only in error messages.
    pub fn parse_csv(text: &str, path: &Path) -> Result<Self, InputError> {
        match read_cracks_fast(text.as_bytes(), text.len()) {
            Some((cracks, lines)) => Self::with_lines(cracks, path, |r| lines.line(r)),
            None => Self::parse_csv_general(text, path),
        }
    }

    /// Validate cracks read from `path`, naming an intersecting pair by its data lines
    /// (`line_of(row)`, 1-based) as well as its 0-based indices.
    fn with_lines(
        cracks: Vec<Crack>,
        path: &Path,
        line_of: impl Fn(usize) -> usize,
    ) -> Result<Self, InputError> {
        CrackSet::with_context(cracks, Some(path)).map_err(|e| match e {
            InputError::Intersecting { context, i, j } => InputError::Intersecting {
                context: format!("{context}(data lines {} and {}) ", line_of(i), line_of(j)),
                i,
                j,
            },
            e => e,
        })
    }

    /// [`CrackSet::parse_csv`] by the general reader ([`parse_numeric_csv`]): any CSV
    /// the `csv` crate reads, with its error messages.
    fn parse_csv_general(text: &str, path: &Path) -> Result<Self, InputError> {
        let rows = parse_numeric_csv(text, path, &["x", "y", "a", "phi"])?;
        let mut cracks = Vec::with_capacity(rows.len());
        for (line, v) in &rows {
            let c = Crack::new(v[0], v[1], v[2], v[3]);
            if c.a <= 0.0 {
                return Err(InputError::Field {
                    path: path.to_path_buf(),
                    line: *line,
                    field: "a".into(),
                    message: format!("semi-length must be > 0, got {}", c.a),
                });
            }
            cracks.push(c);
        }
        if cracks.is_empty() {
            return Err(InputError::File {
                path: path.to_path_buf(),
                message: "no cracks (the file has a header but no data rows)".into(),
            });
        }
        Self::with_lines(cracks, path, |r| rows[r].0)
    }

    /// CSV text with header `x,y,a,phi`, preceded by `comments` as `#` lines.
    pub fn to_csv(&self, comments: &[String]) -> String {
        let mut s = csv_head(comments);
        // About 75 bytes a row; `write!` into the string: no allocation per row.
        s.reserve(self.cracks.len() * 80);
        push_rows(&mut s, &self.cracks);
        s
    }

    /// [`CrackSet::to_csv`] written to `out`, the same bytes: rows are formatted in
    /// chunks of `CSV_CHUNK` on all threads and written in order, so memory is a few
    /// chunks of text instead of the whole file.
    pub fn write_csv_to<W: std::io::Write>(&self, out: &mut W, comments: &[String]) -> std::io::Result<()> {
        use rayon::prelude::*;
        out.write_all(csv_head(comments).as_bytes())?;
        let batch = CSV_CHUNK * 2 * rayon::current_num_threads().max(1);
        for group in self.cracks.chunks(batch) {
            let parts: Vec<String> = group
                .par_chunks(CSV_CHUNK)
                .map(|c| {
                    let mut s = String::with_capacity(c.len() * 80);
                    push_rows(&mut s, c);
                    s
                })
                .collect();
            for p in &parts {
                out.write_all(p.as_bytes())?;
            }
        }
        Ok(())
    }

    /// Write [`CrackSet::to_csv`] to a file ([`CrackSet::write_csv_to`]).
    pub fn write_csv(&self, path: &Path, comments: &[String]) -> Result<(), InputError> {
        let io = |source| InputError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        self.write_csv_to(&mut w, comments)
            .and_then(|()| std::io::Write::flush(&mut w))
            .map_err(io)
    }
}

/// Rows per chunk of [`CrackSet::write_csv_to`].
const CSV_CHUNK: usize = 1 << 14;

/// The `#` comment lines and the header of a crack CSV.
fn csv_head(comments: &[String]) -> String {
    let mut s = String::new();
    for c in comments {
        for l in c.lines() {
            s.push_str("# ");
            s.push_str(l);
            s.push('\n');
        }
    }
    s.push_str("x,y,a,phi\n");
    s
}

/// One CSV row per crack, Rust's shortest round-trip float formatting.
fn push_rows(s: &mut String, cracks: &[Crack]) {
    use std::fmt::Write;
    for c in cracks {
        writeln!(s, "{},{},{},{}", c.x, c.y, c.a, c.phi).expect("writing to a String cannot fail");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_is_exact() {
        let set = CrackSet::new(vec![
            Crack::new(0.1, 0.2, 0.05, 1.0 / 3.0),
            Crack::new(-1e-17, 3.5e10, 1e-3, -std::f64::consts::PI),
        ])
        .unwrap();
        let text = set.to_csv(&["seed 1".into()]);
        let back = CrackSet::parse_csv(&text, Path::new("t.csv")).unwrap();
        assert_eq!(set, back);
        assert_eq!(text, back.to_csv(&["seed 1".into()]));
    }

    /// The chunked, parallel writer gives the bytes of `to_csv` (sizes around the chunk
    /// and batch boundaries, multi-line comments).
    #[test]
    fn write_csv_to_equals_to_csv() {
        for n in [1, CSV_CHUNK - 1, CSV_CHUNK + 1, 5 * CSV_CHUNK + 3] {
            let cracks = (0..n)
                .map(|k| {
                    Crack::new(
                        k as f64 * 3.0,
                        0.1 / (k + 1) as f64,
                        0.5 + k as f64 * 1e-9,
                        1.0 / 3.0,
                    )
                })
                .collect();
            let set = CrackSet { cracks };
            let comments = ["a\nb".to_string(), "c".to_string()];
            let mut out = Vec::new();
            set.write_csv_to(&mut out, &comments).unwrap();
            assert_eq!(String::from_utf8(out).unwrap(), set.to_csv(&comments), "n = {n}");
        }
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = CrackSet::parse_csv("x,y,a,phi\n0,0,1,0\n# c\n5,5,abc,0\n", Path::new("f.csv"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("f.csv") && e.contains("line 4") && e.contains("`a`"),
            "{e}"
        );
        let e = CrackSet::parse_csv("x,y,a,phi\n0,0,-1,0\n", Path::new("f.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("> 0"), "{e}");
        let e = CrackSet::parse_csv("x,y,a,phi\n0,0,1,0\n0.5,0,1,1.5\n", Path::new("f.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cracks 0 and 1"), "{e}");
    }

    #[test]
    fn touching_and_collinear_overlap_are_intersections() {
        // T-junction: the tip of crack 1 lies on crack 0.
        let c = vec![
            Crack::new(0.0, 0.0, 1.0, 0.0),
            Crack::new(0.0, 0.5, 0.5, std::f64::consts::FRAC_PI_2),
        ];
        assert!(CrackSet::new(c).is_err());
        // Collinear overlapping.
        let c = vec![Crack::new(0.0, 0.0, 1.0, 0.0), Crack::new(1.5, 0.0, 1.0, 0.0)];
        assert!(CrackSet::new(c).is_err());
        // Collinear with a gap is fine.
        let c = vec![Crack::new(0.0, 0.0, 1.0, 0.0), Crack::new(2.5, 0.0, 1.0, 0.0)];
        assert!(CrackSet::new(c).is_ok());
    }

    /// Duplicate columns, rows with more fields than the header and non-UTF-8 bytes are
    /// errors naming the line.
    #[test]
    fn malformed_csv_names_the_line() {
        let e = CrackSet::parse_csv("# c\nx,y,a,phi,a\n0,0,1,0,2\n", Path::new("f.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("twice"), "{e}");
        let e = CrackSet::parse_csv("x,y,a,phi\n0,0,1,0\n5,5,1,0,7\n", Path::new("f.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("5 fields"), "{e}");
        let dir = std::env::temp_dir().join(format!("crackdamp-geom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.csv");
        std::fs::write(&path, b"x,y,a,phi\n0,0,1,0\n5,\xff,1,0\n").unwrap();
        let e = CrackSet::read_csv(&path).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("UTF-8"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// One relative rule: a gap of 1e-12 (≤ 1e-9 (a + a′)) is touching whether the pair
    /// is stacked or collinear, and at any scale of the pair; 1e-6 (a + a′) is apart.
    #[test]
    fn touching_rule_is_relative_and_orientation_free() {
        for s in [1e-200, 1e-6, 1.0, 1e8, 1e290] {
            let gap = 1e-12 * s;
            let stacked = vec![Crack::new(0.0, 0.0, s, 0.0), Crack::new(0.0, gap, s, 0.0)];
            let collinear = vec![
                Crack::new(0.0, 0.0, s, 0.0),
                Crack::new(2.0 * s + gap, 0.0, s, 0.0),
            ];
            assert!(CrackSet::new(stacked).is_err(), "{s}");
            assert!(CrackSet::new(collinear).is_err(), "{s}");
            let apart = vec![
                Crack::new(0.0, 0.0, s, 0.0),
                Crack::new(2.0 * s * (1.0 + 1e-6), 0.0, s, 0.0),
            ];
            assert!(CrackSet::new(apart).is_ok(), "{s}");
        }
        let e = CrackSet::new(vec![
            Crack::new(0.0, 0.0, 1.0, 0.0),
            Crack::new(2.0 + 1e-15, 0.0, 1.0, 0.0),
        ])
        .unwrap_err()
        .to_string();
        assert!(e.contains("1e-9 (a_i + a_j)"), "{e}");
    }
}
