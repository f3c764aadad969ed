//! The intersection check of a crack set: the first pair `(i, j)`, `i < j`, that is
//! [`too_close`] (touching counts), in O(N) expected time with a small constant.
//!
//! Method. The cell size `h` of a uniform grid over the centres comes from the size
//! distribution, not from the largest crack: a threshold `s` is taken from a histogram
//! of the binary exponents of the semi-lengths so that at most N/32 cracks are larger
//! (then raised to what the cell-count cap `N + 16` allows), and `h` is just more than the
//! largest reach `2 s + touch` of two "small" cracks (`a ≤ s`). Small pairs can then only
//! touch within one cell or two adjacent ones; they are swept once each with a half
//! stencil (the cell itself and 4 of its 8 neighbours) in row-major cell order, which
//! keeps the working set to about three rows of cells (from 2^15 cracks on, as two
//! bands of rows on two threads); the cracks of the row above are prefetched a few cells
//! ahead, since their first read, in cell order over a vector in file order, is a cache
//! miss. Each "large" crack scans the
//! cells within its own reach `a + a_max + touch` instead. No allocation per pair or per
//! cell: a counting sort gives every cell its contiguous range of crack indices.
//!
//! Every candidate pair passes the same axis-aligned reach test and then [`too_close`]
//! with the lower index first (the test is computed about the first crack's centre),
//! and the smallest pair in `(i, j)` order is kept, so the answer is exactly the
//! lexicographically first touching pair whatever the sweep order.
//! Cost: two passes over the cracks for the grid, then about (points per cell × 4.5)
//! reach tests per crack; memory two `u32` per crack plus one per cell.

use super::{Crack, TOUCH_TOL, too_close, touch_distance};
use crate::spatial::counting_sort;

/// Sets at least this large sweep their small pairs on two threads.
const PAR_MIN_CRACKS: usize = 1 << 15;

/// Cells ahead, in the row above, whose cracks the sweep asks the processor to fetch
/// while it works on the current cell (the first read of each crack is a cache miss: the
/// sweep is in cell order, the cracks in file order).
const PREFETCH_CELLS: usize = 8;

/// Ask the processor to bring `c` into the cache (a hint; no effect on results).
#[inline(always)]
fn prefetch(c: &Crack) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `_mm_prefetch` only hints the cache hierarchy; it neither reads into the
    // program nor faults, for any address, and the address is a live reference. It is
    // `unsafe` only as a `target_feature` function: SSE is part of the x86-64 baseline.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((c as *const Crack).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = c;
}

/// Relative margin on the cell size and the large-crack reach: covers the rounding of
/// the cell coordinates `(x − x0) / h` (relative error ~1e-16 per cell, with at most
/// ~N cells along a side), so a pair within reach is never in non-adjacent cells.
const CELL_MARGIN: f64 = 1e-6;

/// First pair (i < j) that is [`too_close`] for `gap` (touching counts), or `None`.
/// Expected O(N) with a grid keyed on centres whose cell size comes from the size
/// distribution (module doc).
pub fn first_close_pair(cracks: &[Crack], gap: f64) -> Option<(usize, usize)> {
    close_pair_sweep(cracks, gap, PAR_MIN_CRACKS)
}

/// [`first_close_pair`], on two threads from `par_min` cracks on.
fn close_pair_sweep(cracks: &[Crack], gap: f64, par_min: usize) -> Option<(usize, usize)> {
    let n = cracks.len();
    if n < 2 {
        return None;
    }
    let amax = cracks.iter().map(|c| c.a).fold(0.0, f64::max);
    let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for c in cracks {
        xmin = xmin.min(c.x);
        ymin = ymin.min(c.y);
        xmax = xmax.max(c.x);
        ymax = ymax.max(c.y);
    }
    let w = (xmax - xmin).max(f64::MIN_POSITIVE);
    let hh = (ymax - ymin).max(f64::MIN_POSITIVE);
    // The largest reach a_i + a_j + max(gap, TOUCH_TOL (a_i + a_j)) of two cracks ≤ s.
    let reach_of = |s: f64| (2.0 * s + gap.max(2.0 * TOUCH_TOL * s)) * (1.0 + CELL_MARGIN);
    let s0 = size_threshold(cracks, amax);
    // At most about N cells: the cell may not be smaller than the area per crack allows.
    let mut h = reach_of(s0)
        .max((w * hh / n as f64).sqrt())
        .max(w.max(hh) / n as f64);
    if !(h.is_finite() && h > 0.0) {
        h = w.max(hh);
    }
    while (w / h + 1.0) * (hh / h + 1.0) > n as f64 + 16.0 {
        h *= 1.5;
    }
    // The largest s the cell size allows (≥ s0): fewer cracks need their own scan.
    let s = if reach_of(amax) <= h {
        amax
    } else {
        let mut s = s0;
        while s < amax && reach_of(s * 1.25) <= h {
            s *= 1.25;
        }
        s
    };
    let nx = (w / h).floor() as usize + 1;
    let ny = (hh / h).floor() as usize + 1;
    let cell_of = |x: f64, y: f64| -> (usize, usize) {
        let cx = ((x - xmin) / h).floor().clamp(0.0, (nx - 1) as f64) as usize;
        let cy = ((y - ymin) / h).floor().clamp(0.0, (ny - 1) as f64) as usize;
        (cx, cy)
    };
    let cell: Vec<u32> = cracks
        .iter()
        .map(|c| {
            let (cx, cy) = cell_of(c.x, c.y);
            (cy * nx + cx) as u32
        })
        .collect();
    let (start, order) = counting_sort(&cell, nx * ny);
    drop(cell);
    let range = |cx: usize, cy: usize| {
        let c = cy * nx + cx;
        &order[start[c] as usize..start[c + 1] as usize]
    };
    // `best` becomes (i, j), i < j, if that pair touches and is before the current best.
    let test = |best: &mut Option<(usize, usize)>, i: usize, j: usize| {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        if best.is_some_and(|b| b <= (i, j)) {
            return;
        }
        let (c, d) = (&cracks[i], &cracks[j]);
        // Centres farther apart than a_i + a_j + the touch distance cannot touch.
        let reach = c.a + d.a + touch_distance(c, d, gap);
        if (d.x - c.x).abs() > reach || (d.y - c.y).abs() > reach {
            return;
        }
        if too_close(c, d, gap) {
            *best = Some((i, j));
        }
    };
    // Small pairs: the cell itself (later slots) and the forward half of the stencil,
    // rows `rows` of cells (the stencil reads one row beyond).
    let sweep = |rows: std::ops::Range<usize>| {
        let mut best = None;
        for cy in rows {
            for cx in 0..nx {
                // The row above is first read `PREFETCH_CELLS` cells from here.
                if cy + 1 < ny && cx + PREFETCH_CELLS < nx {
                    for &j in range(cx + PREFETCH_CELLS, cy + 1) {
                        prefetch(&cracks[j as usize]);
                    }
                }
                let own = range(cx, cy);
                if own.is_empty() {
                    continue;
                }
                let right: &[u32] = if cx + 1 < nx { range(cx + 1, cy) } else { &[] };
                let above: &[u32] = if cy + 1 < ny {
                    let (lo, hi) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
                    let c = (cy + 1) * nx;
                    &order[start[c + lo] as usize..start[c + hi + 1] as usize]
                } else {
                    &[]
                };
                for (p, &i) in own.iter().enumerate() {
                    let i = i as usize;
                    if cracks[i].a > s {
                        continue;
                    }
                    for &j in own[p + 1..].iter().chain(right).chain(above) {
                        let j = j as usize;
                        if cracks[j].a <= s {
                            test(&mut best, i, j);
                        }
                    }
                }
            }
        }
        best
    };
    // Two bands of rows on two threads for large sets: the pairs examined, and so the
    // first touching pair, are the same as one sweep's.
    let mut best = if n >= par_min && ny >= 2 {
        let (lo, hi) = rayon::join(|| sweep(0..ny / 2), || sweep(ny / 2..ny));
        match (lo, hi) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    } else {
        sweep(0..ny)
    };
    // Large cracks: every other crack within a + a_max + touch, each pair once.
    for (l, c) in cracks.iter().enumerate() {
        if c.a <= s {
            continue;
        }
        let r = (c.a + amax + gap.max(TOUCH_TOL * (c.a + amax))) * (1.0 + CELL_MARGIN);
        let lo = cell_of(c.x - r, c.y - r);
        let hi = cell_of(c.x + r, c.y + r);
        for cy in lo.1..=hi.1 {
            let row = cy * nx;
            for &j in &order[start[row + lo.0] as usize..start[row + hi.0 + 1] as usize] {
                let j = j as usize;
                if j != l && (cracks[j].a <= s || j > l) {
                    test(&mut best, l, j);
                }
            }
        }
    }
    best
}

/// A semi-length `s ≤ a_max` exceeded by at most N/32 cracks, from a histogram of the
/// binary exponents (a power of two, or `a_max`). O(N), no sort.
fn size_threshold(cracks: &[Crack], amax: f64) -> f64 {
    let mut hist = [0u32; 2048];
    for c in cracks {
        hist[((c.a.to_bits() >> 52) & 0x7ff) as usize] += 1;
    }
    let allowed = cracks.len() / 32;
    let mut above = 0usize;
    for e in (0..2048).rev() {
        // Cracks with exponent e lie in [2^(e-1023), 2^(e-1022)).
        if above + hist[e] as usize > allowed {
            let top = f64::from_bits(((e as u64 + 1).min(2046)) << 52);
            return top.min(amax);
        }
        above += hist[e] as usize;
    }
    amax
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// All pairs, the same reach test and [`too_close`] with the lower index first: the
    /// independent truth the grid must reproduce exactly.
    fn brute_force(cracks: &[Crack], gap: f64) -> Option<(usize, usize)> {
        for (i, c) in cracks.iter().enumerate() {
            for (j, d) in cracks.iter().enumerate().skip(i + 1) {
                let reach = c.a + d.a + touch_distance(c, d, gap);
                if (d.x - c.x).abs() > reach || (d.y - c.y).abs() > reach {
                    continue;
                }
                if too_close(c, d, gap) {
                    return Some((i, j));
                }
            }
        }
        None
    }

    /// Random sets: `n` centres in a `w × w` box, semi-lengths `a_lo · ratio^u`
    /// (heavy-tailed for a large ratio), uniform angles; everything scaled by `unit`.
    fn random_set(seed: u64, n: usize, w: f64, a_lo: f64, ratio: f64, unit: f64) -> Vec<Crack> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let a = a_lo * ratio.powf(rng.random::<f64>().powi(4));
                Crack::new(
                    unit * w * rng.random::<f64>(),
                    unit * w * rng.random::<f64>(),
                    unit * a,
                    std::f64::consts::PI * rng.random::<f64>(),
                )
            })
            .collect()
    }

    /// The grid finds exactly the brute-force pair (or none) on sets that intersect and
    /// sets that do not, with equal sizes, heavy-tailed sizes (a few cracks take the
    /// large-crack path), a gap, and in tiny and huge units. Exact equality: both sides
    /// run the same floating-point test on the same pairs, so nothing may differ.
    #[test]
    fn matches_brute_force() {
        let mut seen = (0, 0);
        for seed in 0..40u64 {
            let n = 50 + 40 * (seed as usize % 7);
            let ratio = [1.0, 3.0, 100.0, 1e4][seed as usize % 4];
            let w = [3.0, 10.0, 40.0][seed as usize % 3];
            for unit in [1e-150, 1.0, 1e150] {
                let c = random_set(seed, n, w, 0.02, ratio, unit);
                for gap in [0.0, 0.05 * unit] {
                    let want = brute_force(&c, gap);
                    assert_eq!(
                        first_close_pair(&c, gap),
                        want,
                        "seed {seed} unit {unit} gap {gap}"
                    );
                    if want.is_some() {
                        seen.0 += 1;
                    } else {
                        seen.1 += 1;
                    }
                    // Without the first pair's crack the next pair must be found too.
                    if let Some((i, _)) = want {
                        let mut d = c.clone();
                        d.remove(i);
                        assert_eq!(first_close_pair(&d, gap), brute_force(&d, gap), "seed {seed}");
                    }
                }
            }
        }
        assert!(seen.0 > 20 && seen.1 > 20, "both outcomes exercised: {seen:?}");
    }

    /// Collinear centres (a zero-height box) and repeated centres.
    #[test]
    fn degenerate_layouts() {
        let line: Vec<Crack> = (0..200).map(|k| Crack::new(k as f64, 0.0, 0.3, 1.0)).collect();
        assert_eq!(first_close_pair(&line, 0.0), None);
        assert_eq!(first_close_pair(&line, 0.5), brute_force(&line, 0.5));
        let mut dup = line.clone();
        dup.push(line[150]);
        assert_eq!(first_close_pair(&dup, 0.0), Some((150, 200)));
        assert_eq!(first_close_pair(&line[..1], 0.0), None);
    }
}
