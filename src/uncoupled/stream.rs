//! Eq. (44) summed over very large populations (10⁷ cracks and more) given only by their
//! semi-lengths and angles `(a_j, φ_j)` — the only crack data Eq. (44) depends on: from a
//! slice, a stream, or a CSV file read line by line.
//!
//! Method: fixed chunks of [`SUM_CHUNK`] cracks are evaluated in parallel (Eq. 40 with one
//! [`sin_cos_fast`] per crack and the branch-free Eq. 44 kernel), each into a Neumaier
//! partial sum, and the partial sums are merged in chunk order, so the result has the same
//! bits for any thread count and between the slice and the stream. Lengths are divided by
//! the first crack's semi-length, stresses by `p0` and the spring by `k` (module doc of
//! [`crate::uncoupled`]). Cost about 10 ns per crack per thread; memory O(1) beyond the
//! input for a slice, O(64 chunks) for a stream.

use super::eq44::eq44_unchecked;
use super::set::check_load;
use crate::error::InputError;
use crate::loading::{LoadCase, Stress};
use crate::material::Material;
use crate::numerics::{Neumaier, sin_cos_fast, to_units};
use rayon::prelude::*;
use serde::Serialize;

/// Cracks per chunk of the scale sums: chunk boundaries are fixed in crack order, so the
/// reduction (Neumaier within a chunk, then Neumaier over chunk sums in order) gives the
/// same bits for any number of threads.
pub const SUM_CHUNK: usize = 1 << 14;

/// Chunks evaluated in parallel per batch of a stream.
const SUM_BATCH_CHUNKS: usize = 64;

/// The uncoupled dissipation of a large crack population, without per-crack output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UncoupledSum {
    /// Number of cracks.
    pub n: u64,
    /// `W = Σ_j W_j` (Eq. 44), compensated, deterministic.
    pub w_total: f64,
    /// Mean semi-length `ā` (Eq. 43).
    pub mean_a: f64,
    /// `W* = W μ / ((κ + 1) p0² ā²)`.
    pub w_star: f64,
    /// Cracks with `W_j > 0`.
    pub slipping: u64,
}

/// Partial sums of a chunk, in non-dimensional form.
#[derive(Debug, Clone, Copy, Default)]
struct Partial {
    /// Σ W_j^nd.
    w: Neumaier,
    /// Σ a_j / a_ref.
    a: Neumaier,
    n: u64,
    slipping: u64,
}

impl Partial {
    fn merge(&mut self, o: &Partial) {
        self.w.merge(&o.w);
        self.a.merge(&o.a);
        self.n += o.n;
        self.slipping += o.slipping;
    }
}

/// Per-crack evaluator: `S0`, `S1` (units of p0), `λ`, `f` and the reference length fixed.
#[derive(Debug, Clone, Copy)]
struct Evaluator {
    m: Stress,
    s: Stress,
    lambda: f64,
    f: f64,
    /// The reference length `a_ref` and `1 / a_ref`.
    a_ref: f64,
    inv_ref: f64,
}

impl Evaluator {
    fn new(case: &LoadCase, lambda: f64, a_ref: f64) -> Self {
        Evaluator {
            m: case.s0,
            s: case.s1,
            lambda,
            f: case.friction,
            a_ref,
            inv_ref: 1.0 / a_ref,
        }
    }

    /// `W_j^nd` (Eq. 44 with `k = 1`) of a crack with semi-length `a`, angle `phi`:
    /// Eq. (40) for the mean and the amplitude with one [`sin_cos_fast`] (otherwise the
    /// same expressions as [`crate::loading::crack_forces`]).
    #[inline]
    fn w(&self, a: f64, phi: f64) -> f64 {
        let (s2, c2) = sin_cos_fast(2.0 * phi);
        let (m, s) = (&self.m, &self.s);
        let p0 = -(m.sxx + m.syy) * a + (m.sxx - m.syy) * a * c2 + 2.0 * m.sxy * a * s2;
        let q1 = -2.0 * s.sxy * a * c2 + (s.sxx - s.syy) * a * s2;
        let p1 = -(s.sxx + s.syy) * a + (s.sxx - s.syy) * a * c2 + 2.0 * s.sxy * a * s2;
        eq44_unchecked(self.f, 1.0, p0, self.lambda * p1, self.lambda * q1)
    }

    fn chunk(&self, cracks: &[(f64, f64)]) -> Partial {
        let mut p = Partial::default();
        // Σ a in plain arithmetic within a chunk (relative error ≤ 2^14 ε, used only for ā).
        let mut sa = 0.0;
        for &(a, phi) in cracks {
            let a = a * self.inv_ref;
            let w = self.w(a, phi);
            p.w.add(w);
            sa += a;
            p.slipping += u64::from(w > 0.0);
        }
        p.a = Neumaier { s: sa, c: 0.0 };
        p.n = cracks.len() as u64;
        p
    }
}

/// `W`, `ā`, `W*` in the user's units from non-dimensional partial sums.
fn finish(p: Partial, mat: &Material, case: &LoadCase, a_ref: f64) -> Result<UncoupledSum, InputError> {
    if p.n == 0 {
        return Err(InputError::invalid("cracks", "no cracks to sum over"));
    }
    let w_nd = p.w.value();
    if !w_nd.is_finite() {
        return Err(InputError::invalid("cracks", "a crack has a non-finite value"));
    }
    let mean_nd = p.a.value() / p.n as f64;
    let len_force = case.p0 * a_ref;
    // W = W^nd (p0 a_ref)² / k;  W* = (π/16) W^nd / (ā/a_ref)²  (μ/((κ+1)k) = π/16).
    let w_total = to_units("dissipation W", "p0", w_nd, &[len_force / mat.k(), len_force])?;
    Ok(UncoupledSum {
        n: p.n,
        w_total,
        mean_a: to_units("mean semi-length", "cracks", mean_nd, &[a_ref])?,
        w_star: w_nd * (std::f64::consts::PI / 16.0) / (mean_nd * mean_nd),
        slipping: p.slipping,
    })
}

/// The first `(a, φ)` that is not finite with `a > 0`, as an error naming crack `index`.
fn check_pair(index: u64, (a, phi): (f64, f64)) -> Result<(), InputError> {
    if a.is_finite() && a > 0.0 && phi.is_finite() {
        Ok(())
    } else {
        Err(InputError::invalid(
            "cracks",
            format!("crack {index}: need finite a > 0 and finite phi, got ({a}, {phi})"),
        ))
    }
}

/// Uncoupled dissipation (Eq. 44 summed, as [`super::dissipation`]) of cracks given by
/// their semi-lengths and angles `(a_j, φ_j)`. Parallel over fixed chunks of
/// [`SUM_CHUNK`] cracks with a deterministic reduction (identical bits for any thread
/// count); memory O(1) beyond the input.
///
/// Errors: as [`super::dissipation`]; an empty input; non-finite or non-positive `a`,
/// non-finite `φ` (first offending index named).
pub fn dissipation_sum(
    cracks: &[(f64, f64)],
    mat: &Material,
    case: &LoadCase,
    lambda: f64,
) -> Result<UncoupledSum, InputError> {
    check_load(case, lambda)?;
    for (j, &c) in cracks.iter().enumerate() {
        check_pair(j as u64, c)?;
    }
    let a_ref = cracks.first().map_or(1.0, |c| c.0);
    let ev = Evaluator::new(case, lambda, a_ref);
    let parts: Vec<Partial> = cracks.par_chunks(SUM_CHUNK).map(|c| ev.chunk(c)).collect();
    let mut total = Partial::default();
    for p in &parts {
        total.merge(p);
    }
    finish(total, mat, case, a_ref)
}

/// [`dissipation_sum`] over a stream of `(a_j, φ_j)` (e.g. a file read line by line):
/// batches of 64 chunks are buffered and evaluated in parallel, so memory stays
/// O(batch); the result equals [`dissipation_sum`] of the collected stream bit for bit.
/// The first stream error is returned as is.
pub fn dissipation_streaming<I>(
    stream: I,
    mat: &Material,
    case: &LoadCase,
    lambda: f64,
) -> Result<UncoupledSum, InputError>
where
    I: IntoIterator<Item = Result<(f64, f64), InputError>>,
{
    check_load(case, lambda)?;
    let mut it = stream.into_iter();
    let mut total = Partial::default();
    let mut buf: Vec<(f64, f64)> = Vec::with_capacity(SUM_CHUNK * SUM_BATCH_CHUNKS);
    let mut seen: u64 = 0;
    let mut ev: Option<Evaluator> = None;
    loop {
        buf.clear();
        for item in it.by_ref() {
            let pair = item?;
            check_pair(seen + buf.len() as u64, pair)?;
            buf.push(pair);
            if buf.len() == SUM_CHUNK * SUM_BATCH_CHUNKS {
                break;
            }
        }
        if buf.is_empty() {
            break;
        }
        seen += buf.len() as u64;
        let e = *ev.get_or_insert_with(|| Evaluator::new(case, lambda, buf[0].0));
        let parts: Vec<Partial> = buf.par_chunks(SUM_CHUNK).map(|c| e.chunk(c)).collect();
        for p in &parts {
            total.merge(p);
        }
        if buf.len() < SUM_CHUNK * SUM_BATCH_CHUNKS {
            break;
        }
    }
    let a_ref = ev.map_or(1.0, |e| e.a_ref);
    finish(total, mat, case, a_ref)
}

/// Stream `(a, φ)` from a crack CSV (header naming at least `a` and `phi`, any order,
/// `#` comment and blank lines skipped), line by line without loading the file. Errors
/// name the file, line and field. Intersections are not checked (Eq. 44 does not
/// depend on positions).
pub fn csv_stream(
    path: &std::path::Path,
) -> Result<impl Iterator<Item = Result<(f64, f64), InputError>>, InputError> {
    use std::io::BufRead;
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut lines = std::io::BufReader::with_capacity(1 << 20, file)
        .lines()
        .enumerate();
    let mut header: Option<(usize, usize, usize)> = None;
    for (k, line) in lines.by_ref() {
        let line = line.map_err(io)?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let names: Vec<&str> = t.split(',').map(str::trim).collect();
        let find = |c: &str| names.iter().position(|n| *n == c);
        match (find("a"), find("phi")) {
            (Some(ia), Some(ip)) => header = Some((ia, ip, names.len())),
            _ => {
                return Err(InputError::Field {
                    path: path.to_path_buf(),
                    line: k + 1,
                    field: "(header)".into(),
                    message: format!("the header must name columns `a` and `phi`, got `{t}`"),
                });
            }
        }
        break;
    }
    let (ia, ip, _) = header.ok_or_else(|| InputError::File {
        path: path.to_path_buf(),
        message: "no header line (expected columns x,y,a,phi)".into(),
    })?;
    let path = path.to_path_buf();
    Ok(lines.filter_map(move |(k, line)| {
        let line = match line {
            Ok(l) => l,
            Err(source) => {
                return Some(Err(InputError::Io {
                    path: path.clone(),
                    source,
                }));
            }
        };
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            return None;
        }
        let mut a = None;
        let mut phi = None;
        for (c, field) in t.split(',').enumerate() {
            if c == ia {
                a = Some(field.trim());
            } else if c == ip {
                phi = Some(field.trim());
            }
        }
        let parse = |v: Option<&str>, name: &str| -> Result<f64, InputError> {
            let v = v.ok_or_else(|| InputError::Field {
                path: path.clone(),
                line: k + 1,
                field: name.into(),
                message: "missing value".into(),
            })?;
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| InputError::Field {
                    path: path.clone(),
                    line: k + 1,
                    field: name.into(),
                    message: format!("not a finite number: `{v}`"),
                })
        };
        Some(parse(a, "a").and_then(|a| {
            if a <= 0.0 {
                Err(InputError::Field {
                    path: path.clone(),
                    line: k + 1,
                    field: "a".into(),
                    message: format!("semi-length must be > 0, got {a}"),
                })
            } else {
                Ok((a, parse(phi, "phi")?))
            }
        }))
    }))
}

/// `n` random `(a, φ)` pairs generated in parallel: `a` uniform on
/// `[ā (1 − spread), ā (1 + spread)]`, `φ` uniform on `[0, π)` (the laws of
/// [`crate::population::SizeLaw::Uniform`] and [`crate::population::Orientation::Uniform`];
/// positions are not drawn, as Eq. (44) does not depend on them). Chunk `c` of
/// [`SUM_CHUNK`] pairs uses stream `c` of `ChaCha8Rng::seed_from_u64(seed)`, so the
/// result does not depend on the thread count. Errors: `ā` not finite and > 0,
/// `spread` outside `[0, 1)`.
pub fn random_sizes_angles(
    n: usize,
    mean_a: f64,
    spread: f64,
    seed: u64,
) -> Result<Vec<(f64, f64)>, InputError> {
    use rand::{Rng, SeedableRng};
    if !(mean_a.is_finite() && mean_a > 0.0) {
        return Err(InputError::invalid(
            "mean_a",
            format!("must be finite and > 0, got {mean_a}"),
        ));
    }
    if !(spread.is_finite() && (0.0..1.0).contains(&spread)) {
        return Err(InputError::invalid(
            "spread",
            format!("must satisfy 0 ≤ spread < 1, got {spread}"),
        ));
    }
    let mut out = vec![(0.0, 0.0); n];
    let (lo, width) = (mean_a * (1.0 - spread), 2.0 * mean_a * spread);
    out.par_chunks_mut(SUM_CHUNK).enumerate().for_each(|(c, chunk)| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(c as u64);
        for x in chunk {
            let a = lo + width * rng.random::<f64>();
            let phi = std::f64::consts::PI * rng.random::<f64>();
            *x = (a, phi);
        }
    });
    Ok(out)
}
