//! Reading CSV text: whole-file UTF-8 reading with the line of the first invalid byte,
//! the general numeric-column reader ([`parse_numeric_csv`], the `csv` crate), and the
//! crack reader's fast path ([`read_cracks_fast`]).
//!
//! The fast path streams the file through a 1 MiB buffer and parses each line in
//! place: split on `,`, trim, `str::parse::<f64>` — the same operations the general
//! reader applies to each field — straight into the crack vector, so memory is the
//! cracks plus the buffer and the time is about that of the float parsing. It accepts
//! exactly the files the general reader accepts without error and no quoting: at the
//! first line it does not handle identically (a `"`, a bare carriage return, invalid
//! UTF-8) or anything that would be an error, it gives up and the caller runs the
//! general reader, whose messages (file, line, field) are the reference.

use crate::error::InputError;
use std::io::Read;
use std::path::Path;

use super::Crack;

/// The 1-based file line of each data row, stored as the rows where the numbering
/// jumps (comment or blank lines in between): `(row, line)`, ascending.
#[derive(Debug, Clone, Default)]
pub struct RowLines {
    jumps: Vec<(usize, usize)>,
}

impl RowLines {
    /// Record that data row `row` (0-based, the next one) is on `line`.
    fn push(&mut self, row: usize, line: usize) {
        match self.jumps.last() {
            Some(&(r, l)) if l + (row - r) == line => {}
            _ => self.jumps.push((row, line)),
        }
    }

    /// The file line of data row `row` (0-based).
    pub fn line(&self, row: usize) -> usize {
        let k = self.jumps.partition_point(|&(r, _)| r <= row);
        let (r, l) = self.jumps[k.saturating_sub(1)];
        l + (row - r)
    }
}

/// Where `x, y, a, phi` are in a row.
#[derive(Debug, Clone)]
struct Header {
    /// For each header column: `0..4` for `x, y, a, phi`, `u8::MAX` for another column.
    slot: Vec<u8>,
    /// Fields a row needs to reach its last wanted column.
    need: usize,
}

/// The line parser of [`read_cracks_fast`]: `None` from a step means "not handled
/// here; use the general reader".
struct FastCracks {
    header: Option<Header>,
    cracks: Vec<Crack>,
    lines: RowLines,
    size_hint: usize,
    /// Lines seen so far.
    line_no: usize,
    /// The parser of the second half of a block, kept between blocks so that its crack
    /// vector is allocated once.
    spare: Option<Box<FastCracks>>,
}

/// Commas of a line remembered by the line scan of a plain block.
const MAX_COMMAS: usize = 8;

/// The first [`MAX_COMMAS`] comma positions of a line and the count of all of them.
#[derive(Debug, Default)]
struct Commas {
    at: [usize; MAX_COMMAS],
    n: usize,
}

impl Commas {
    fn push(&mut self, p: usize) {
        if self.n < MAX_COMMAS {
            self.at[self.n] = p;
        }
        self.n += 1;
    }
}

/// Text blocks at least this long are parsed in two halves in parallel.
const PAR_BLOCK: usize = 1 << 16;

impl FastCracks {
    fn new(header: Option<Header>, size_hint: usize) -> Self {
        FastCracks {
            header,
            cracks: Vec::new(),
            lines: RowLines::default(),
            size_hint,
            line_no: 0,
            spare: None,
        }
    }

    /// Every line of `text` (the last one may lack its `\n`), numbered on from
    /// `line_no`. Once the header is known, a long block is split at a line end near
    /// its middle and the halves are parsed in parallel, the first into the crack vector
    /// itself and the second into the spare parser, whose rows are then appended (rows
    /// and line numbers as if read one by one).
    fn block(&mut self, text: &str) -> Option<()> {
        if let Some(h) = &self.header
            && text.len() >= PAR_BLOCK
        {
            let mid = text[text.len() / 2..]
                .find('\n')
                .map_or(text.len(), |p| text.len() / 2 + p + 1);
            let mut right = match self.spare.take() {
                Some(mut r) => {
                    r.cracks.clear();
                    r.lines.jumps.clear();
                    r.line_no = 0;
                    r
                }
                None => Box::new(Self::new(Some(h.clone()), 0)),
            };
            let (l, r) = rayon::join(|| self.lines_of(&text[..mid]), || right.lines_of(&text[mid..]));
            l?;
            r?;
            self.append(&right);
            self.spare = Some(right);
            return Some(());
        }
        self.lines_of(text)
    }

    /// [`FastCracks::block`] one line after the other. A text without `"` and `\r`
    /// (one search each over the whole text) skips the per-byte check for them, and its
    /// lines are split in the same pass that finds their end.
    fn lines_of(&mut self, mut text: &str) -> Option<()> {
        let plain = !text.as_bytes().contains(&b'"') && !text.as_bytes().contains(&b'\r');
        while !text.is_empty() {
            let bytes = text.as_bytes();
            // The line's end and its first MAX_COMMAS commas (`n` counts them all).
            let mut commas = Commas::default();
            let end = if plain {
                let mut p = 0;
                while p < bytes.len() && bytes[p] != b'\n' {
                    if bytes[p] == b',' {
                        commas.push(p);
                    }
                    p += 1;
                }
                p
            } else {
                bytes.iter().position(|&b| b == b'\n').unwrap_or(bytes.len())
            };
            let (line, rest) = (&text[..end], &text[(end + 1).min(text.len())..]);
            let had_header = self.header.is_some();
            self.line_no += 1;
            let split = if plain { Some(&commas) } else { None };
            self.line(self.line_no, line, split)?;
            text = rest;
            if !had_header && self.header.is_some() && text.len() >= PAR_BLOCK {
                return self.block(text);
            }
        }
        Some(())
    }

    /// Append the rows of a block parsed on its own (lines numbered from 1).
    fn append(&mut self, part: &FastCracks) {
        let (row0, line0) = (self.cracks.len(), self.line_no);
        for &(r, l) in &part.lines.jumps {
            self.lines.push(row0 + r, line0 + l);
        }
        self.cracks.extend_from_slice(&part.cracks);
        self.line_no += part.line_no;
    }

    /// One line (without its `\n`), 1-based number `k` (UTF-8: the caller checked the
    /// block). In a plain block (no `"` or `\r`) `split` holds the line's commas;
    /// otherwise a pass over the bytes finds them and looks for the bytes left to the
    /// general reader. Fields are trimmed (Unicode, as the csv crate) and parsed.
    fn line(&mut self, k: usize, line: &str, split: Option<&Commas>) -> Option<()> {
        // `str::lines` drops one trailing `\r`.
        let line = line.strip_suffix('\r').unwrap_or(line);
        let raw = line.as_bytes();
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            return Some(());
        }
        let Some(h) = &self.header else {
            // The csv crate drops a byte-order mark before the header: left to it.
            if line.starts_with('\u{feff}') {
                return None;
            }
            self.header = Some(header(line)?);
            return Some(());
        };
        // Comment and blank lines never reach the csv crate, so only here must `\r`
        // (it ends a record there) and `"` (it starts quoting) be absent. Commas are
        // ASCII, so every split point is a character boundary.
        let mut v: [&str; 4] = [""; 4];
        let (mut col, mut from) = (0usize, 0usize);
        let mut field = |p: usize| {
            if let Some(&q) = h.slot.get(col)
                && q < 4
            {
                v[q as usize] = &line[from..p];
            }
            col += 1;
            from = p + 1;
        };
        match split {
            Some(c) if c.n <= MAX_COMMAS => c.at[..c.n].iter().for_each(|&p| field(p)),
            _ => {
                for (p, &b) in raw.iter().enumerate() {
                    if b == b',' {
                        field(p);
                    } else if split.is_none() && (b == b'"' || b == b'\r') {
                        return None;
                    }
                }
            }
        }
        if col >= h.slot.len() {
            // More fields than the header: an error the general reader names.
            return None;
        }
        let q = h.slot[col];
        if q < 4 {
            v[q as usize] = &line[from..];
        }
        if col + 1 < h.need {
            // A wanted column is missing.
            return None;
        }
        let mut x = [0.0; 4];
        for (xq, f) in x.iter_mut().zip(v) {
            let f: f64 = f.trim().parse().ok()?;
            if !f.is_finite() {
                return None;
            }
            *xq = f;
        }
        if x[2] <= 0.0 {
            return None;
        }
        if self.cracks.is_empty() {
            // Rows are about this long: reserve for the whole file at once (pages that
            // are never written cost no memory), in huge pages where the system allows
            // (the intersection sweep reads the cracks in cell order, i.e. at random).
            let est = self.size_hint / raw.len().max(8) * 5 / 4 + 16;
            self.cracks.reserve(est);
            crate::numerics::advise_huge_pages(&mut self.cracks);
        }
        self.lines.push(self.cracks.len(), k);
        self.cracks.push(Crack::new(x[0], x[1], x[2], x[3]));
        Some(())
    }
}

/// The header line: fields trimmed, no name twice, `x, y, a, phi` all present.
fn header(line: &str) -> Option<Header> {
    let names: Vec<&str> = line.split(',').map(str::trim).collect();
    for (k, h) in names.iter().enumerate() {
        if names[..k].contains(h) {
            return None;
        }
    }
    let mut slot = vec![u8::MAX; names.len()];
    let mut need = 0;
    for (q, col) in ["x", "y", "a", "phi"].iter().enumerate() {
        let k = names.iter().position(|n| n == col)?;
        slot[k] = q as u8;
        need = need.max(k + 1);
    }
    Some(Header { slot, need })
}

/// The crack rows of a crack CSV read from `src` (`size_hint`: about its length in
/// bytes), with the file line of each row; `None` when the text is anything but a
/// valid, unquoted crack file (then the general reader decides and reports). Reading
/// errors also give `None`: the general reader reports them.
pub fn read_cracks_fast<R: Read>(mut src: R, size_hint: usize) -> Option<(Vec<Crack>, RowLines)> {
    let mut p = FastCracks::new(None, size_hint);
    let mut buf = vec![0u8; 1 << 20];
    let mut filled = 0usize;
    loop {
        if filled == buf.len() {
            buf.resize(2 * buf.len(), 0);
        }
        let got = match src.read(&mut buf[filled..]) {
            Ok(g) => g,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => return None,
        };
        filled += got;
        if got == 0 {
            p.block(std::str::from_utf8(&buf[..filled]).ok()?)?;
            break;
        }
        // Parse the complete lines when the buffer is full; keep the partial last one.
        if filled == buf.len()
            && let Some(last) = buf[..filled].iter().rposition(|&b| b == b'\n')
        {
            // Whole lines: a UTF-8 file gives a UTF-8 block.
            p.block(std::str::from_utf8(&buf[..=last]).ok()?)?;
            buf.copy_within(last + 1..filled, 0);
            filled -= last + 1;
        }
    }
    if p.cracks.is_empty() {
        return None;
    }
    p.cracks.shrink_to_fit();
    Some((p.cracks, p.lines))
}

/// Read a whole text file; bytes that are not UTF-8 are an error naming the 1-based line
/// (and byte column) of the first invalid byte.
pub fn read_utf8(path: &Path) -> Result<String, InputError> {
    let bytes = std::fs::read(path).map_err(|source| InputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
        let col = 1 + good.iter().rev().take_while(|&&b| b != b'\n').count();
        InputError::Field {
            path: path.to_path_buf(),
            line,
            field: "(text)".into(),
            message: format!("byte {col} of the line is not valid UTF-8; the file must be UTF-8 text"),
        }
    })
}

/// Parse a CSV of numeric columns selected by name. Returns `(line, values)` rows.
/// Shared by the crack, initial-slip and load-path readers. `#` lines are comments.
/// Errors (each naming the line): a column named twice in the header, a row with more
/// fields than the header, a missing, non-numeric or non-finite value.
pub fn parse_numeric_csv(
    text: &str,
    path: &Path,
    columns: &[&str],
) -> Result<Vec<(usize, Vec<f64>)>, InputError> {
    // Drop comment and blank lines ourselves, remembering each kept line's number in
    // the original file, so that error messages point at the right line.
    let mut kept = String::with_capacity(text.len());
    let mut line_of = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        kept.push_str(l);
        kept.push('\n');
        line_of.push(k + 1);
    }
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(kept.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| InputError::File {
            path: path.to_path_buf(),
            message: format!("cannot read the header: {e}"),
        })?
        .clone();
    let header_line = line_of.first().copied().unwrap_or(1);
    for (k, h) in headers.iter().enumerate() {
        if headers.iter().take(k).any(|o| o == h) {
            return Err(InputError::Field {
                path: path.to_path_buf(),
                line: header_line,
                field: h.into(),
                message: format!("column `{h}` appears twice in the header"),
            });
        }
    }
    let mut idx = Vec::with_capacity(columns.len());
    for &name in columns {
        match headers.iter().position(|h| h == name) {
            Some(k) => idx.push(k),
            None => {
                return Err(InputError::File {
                    path: path.to_path_buf(),
                    message: format!(
                        "missing column `{name}`: the header must name {} (found `{}`)",
                        columns.join(","),
                        headers.iter().collect::<Vec<_>>().join(",")
                    ),
                });
            }
        }
    }
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e
                .position()
                .and_then(|p| line_of.get((p.line() as usize).saturating_sub(1)).copied());
            match line {
                Some(line) => InputError::Field {
                    path: path.to_path_buf(),
                    line,
                    field: "(row)".into(),
                    message: format!("malformed CSV: {e}"),
                },
                None => InputError::File {
                    path: path.to_path_buf(),
                    message: format!("malformed CSV: {e}"),
                },
            }
        })?;
        let line = rec
            .position()
            .and_then(|p| line_of.get(p.line() as usize - 1).copied())
            .unwrap_or(0);
        if rec.len() > headers.len() {
            return Err(InputError::Field {
                path: path.to_path_buf(),
                line,
                field: "(row)".into(),
                message: format!(
                    "{} fields but the header has {} columns",
                    rec.len(),
                    headers.len()
                ),
            });
        }
        let mut vals = Vec::with_capacity(columns.len());
        for (&k, &name) in idx.iter().zip(columns) {
            let field = rec.get(k).ok_or_else(|| InputError::Field {
                path: path.to_path_buf(),
                line,
                field: name.into(),
                message: "missing value (row has too few columns)".into(),
            })?;
            let v: f64 = field.parse().map_err(|_| InputError::Field {
                path: path.to_path_buf(),
                line,
                field: name.into(),
                message: format!("not a number: `{field}`"),
            })?;
            if !v.is_finite() {
                return Err(InputError::Field {
                    path: path.to_path_buf(),
                    line,
                    field: name.into(),
                    message: format!("must be finite, got `{field}`"),
                });
            }
            vals.push(v);
        }
        rows.push((line, vals));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use crate::geometry::CrackSet;
    use std::path::Path;

    /// The fast path and the general reader agree on every input: the same cracks, or
    /// the same error message. Covers the cases the fast path takes (CRLF, comments and
    /// blank lines between rows, spaces, extra and reordered columns, a last line
    /// without newline) and those it must leave to the general reader (quotes, BOM,
    /// a bare `\r`, too many fields, bad numbers, duplicate or missing columns, empty).
    #[test]
    fn fast_path_equals_general_reader() {
        let cases = [
            "x,y,a,phi\n0,0,1,0\n5,5,1,1\n",
            "x,y,a,phi\r\n0,0,1,0\r\n5,5,1,1\r\n",
            "# c\n\n phi , a,y,x,extra\n0.5, 1 ,3,4,z\n  # mid\n\n1,2,30,40,\n7,8,9,10",
            "x,y,a,phi,\n0,0,1,0\n5,5,1,1,\n",
            "x,y,a,phi\n\"0\",0,1,0\n5,5,1,1\n",
            "\u{feff}x,y,a,phi\n0,0,1,0\n",
            "x,y,a,phi\n0,0\r,1,0\n",
            "x,y,a,phi\n0,0,1,0,9\n",
            "x,y,a,phi\n0,0,1\n",
            "x,y,a,phi\n0,0,abc,0\n",
            "x,y,a,phi\n0,0,inf,0\n",
            "x,y,a,phi\n0,0,-1,0\n",
            "x,y,a,phi\n0,0,0,0\n",
            "x,x,a,phi\n0,0,1,0\n",
            "x,y,phi\n0,0,1\n",
            "x,y,a,phi\n",
            "",
            "# only\n",
            "x,y,a,phi\n0,0,1,0\n# gap\n0.5,0,1,1.5\n",
            "x,y,a,phi\n0,0,1,0\n0,\u{a0}5,1,0\n",
            "x,y,a,phi\n1e-3,2.5E2,+1,-0.0\n",
            "# ā × comment\n\u{a0}\nx,y,a,phi\n\u{b}0,0,1,0\u{c}\n",
            "x,y,a,phi\n 0 , 0 ,1,0,\n",
            "\u{feff}note,x,x,y,a,phi\n0,0,1,0,1,1\n",
            "\u{feff}note,x,y,a,phi\n0,0,1,0,1\n",
            "x,y,a,phi\n\u{2003}0,0,1,0\u{3000}\n",
            "x,y,a,phi,n\n0,0,1,0,ā\n",
            "a,phi,y,x\n1,0\n",
            "# spec: {\"n\": 2}\r\n#\r\rx\nx,y,a,phi\n0,0,1,0\n",
        ];
        // The first four are valid, unquoted files: the fast path must take them.
        for text in &cases[..4] {
            assert!(
                super::read_cracks_fast(text.as_bytes(), text.len()).is_some(),
                "{text:?}"
            );
        }
        for text in cases {
            let path = Path::new("f.csv");
            let fast = CrackSet::parse_csv(text, path).map_err(|e| e.to_string());
            let general = CrackSet::parse_csv_general(text, path).map_err(|e| e.to_string());
            assert_eq!(fast, general, "{text:?}");
        }
    }

    /// A long file through the 1 MiB buffer (lines cut at buffer ends, a line longer
    /// than the buffer), comments between rows, and the data lines of an intersection.
    #[test]
    fn buffered_reading_keeps_rows_and_lines() {
        let mut text = String::from("x,y,a,phi,note\n");
        for k in 0..40_000 {
            if k % 997 == 0 {
                text.push_str("# between\n\n");
            }
            let note = if k == 20_000 {
                "n".repeat(3 << 20)
            } else {
                String::new()
            };
            text.push_str(&format!(
                "{},{},0.1,{},{note}\n",
                k % 200,
                k / 200,
                0.001 * k as f64
            ));
        }
        let path = Path::new("big.csv");
        let fast = CrackSet::parse_csv(&text, path).unwrap();
        assert_eq!(fast, CrackSet::parse_csv_general(&text, path).unwrap());
        text.push_str("7.05,33,0.1,0\n");
        let fast = CrackSet::parse_csv(&text, path).unwrap_err().to_string();
        let general = CrackSet::parse_csv_general(&text, path).unwrap_err().to_string();
        assert_eq!(fast, general);
        assert!(fast.contains("data lines"), "{fast}");
    }
}
