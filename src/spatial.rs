//! A uniform bucket grid over crack centres: neighbour queries in O(1) expected time
//! per point for populations of bounded density, so that nearest-neighbour distances
//! (Eq. 42), the sparse operator's near pairs and rejection sampling stay near-linear
//! in N.
//!
//! Layout: compressed rows. A stable counting sort of the points by cell gives each cell
//! one contiguous slot range; the coordinates are stored in slot order beside the point
//! indices, so a query reads whole rows of cells as contiguous memory. Building costs
//! two passes over the points and no allocation per cell; memory is 28 bytes per point
//! plus 4 per cell (at most 4 N + 16 cells).

/// Uniform grid of points in compressed rows: the points of cell `c` are
/// `ids[start[c]..start[c + 1]]` (ascending index), with their coordinates stored beside
/// them in the same order, so a query reads contiguous memory and building costs two
/// passes over the points and no per-cell allocation.
#[derive(Debug, Clone)]
pub struct Grid {
    x0: f64,
    y0: f64,
    h: f64,
    nx: usize,
    ny: usize,
    /// Cell `c` holds slots `start[c]..start[c + 1]`.
    start: Vec<u32>,
    /// Point index of each slot, cells in row-major order.
    ids: Vec<u32>,
    /// Coordinates of each slot.
    xy: Vec<(f64, f64)>,
    /// Slot of each point.
    slot: Vec<u32>,
}

impl Grid {
    /// Build a grid with cell size about `h` (> 0) over the bounding box of `pts`.
    /// The cell count is capped at ~4 per point so memory stays O(N).
    pub fn new(pts: &[(f64, f64)], h: f64) -> Self {
        Self::from_points(pts.len(), |k| pts[k], h)
    }

    /// [`Grid::new`] over the `n` points `point(0), …, point(n − 1)`, computed on the fly
    /// (e.g. from a crack vector) instead of collected first: the same grid, without the
    /// 16 bytes per point of a coordinate array beside the grid's own copy. `point` is
    /// called three times per point and must return the same value each time.
    pub fn from_points(n: usize, point: impl Fn(usize) -> (f64, f64), h: f64) -> Self {
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (x, y) in (0..n).map(&point) {
            xmin = xmin.min(x);
            ymin = ymin.min(y);
            xmax = xmax.max(x);
            ymax = ymax.max(y);
        }
        if n == 0 {
            (xmin, ymin, xmax, ymax) = (0.0, 0.0, 1.0, 1.0);
        }
        let w = (xmax - xmin).max(f64::MIN_POSITIVE);
        let hh = (ymax - ymin).max(f64::MIN_POSITIVE);
        let mut h = if h.is_finite() && h > 0.0 { h } else { w.max(hh) };
        // Cap the number of cells at 4 N + 16 to bound memory.
        let cap = 4.0 * n as f64 + 16.0;
        while (w / h + 1.0) * (hh / h + 1.0) > cap {
            h *= 1.5;
        }
        let nx = (w / h).floor() as usize + 1;
        let ny = (hh / h).floor() as usize + 1;
        let mut g = Grid {
            x0: xmin,
            y0: ymin,
            h,
            nx,
            ny,
            start: Vec::new(),
            ids: Vec::new(),
            xy: Vec::new(),
            slot: Vec::new(),
        };
        let cell: Vec<u32> = (0..n)
            .map(|k| {
                let (x, y) = point(k);
                let (cx, cy) = g.cell_of(x, y);
                (cy * nx + cx) as u32
            })
            .collect();
        let (start, order) = counting_sort(&cell, nx * ny);
        drop(cell);
        g.xy = order.iter().map(|&k| point(k as usize)).collect();
        let mut slot = vec![0u32; n];
        for (s, &k) in order.iter().enumerate() {
            slot[k as usize] = s as u32;
        }
        g.start = start;
        g.ids = order;
        g.slot = slot;
        g
    }

    /// Cell size actually used.
    pub fn cell_size(&self) -> f64 {
        self.h
    }

    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.x0) / self.h).floor().clamp(0.0, (self.nx - 1) as f64) as usize;
        let cy = ((y - self.y0) / self.h).floor().clamp(0.0, (self.ny - 1) as f64) as usize;
        (cx, cy)
    }

    /// The slots of cells `(cx0..=cx1, cy)`, one contiguous range (a row of cells).
    fn row_slots(&self, cy: usize, cx0: usize, cx1: usize) -> std::ops::Range<usize> {
        let base = cy * self.nx;
        self.start[base + cx0] as usize..self.start[base + cx1 + 1] as usize
    }

    /// Call `f(k)` for every point within distance `r` of `(x, y)` (possibly a few more:
    /// the caller filters by exact distance). Points come cell by cell in row-major
    /// order, ascending index within a cell.
    pub fn for_each_near(&self, x: f64, y: f64, r: f64, mut f: impl FnMut(usize)) {
        let lo = self.cell_of(x - r, y - r);
        let hi = self.cell_of(x + r, y + r);
        for cy in lo.1..=hi.1 {
            for &k in &self.ids[self.row_slots(cy, lo.0, hi.0)] {
                f(k as usize);
            }
        }
    }

    /// Index and distance of the nearest point to point `i` other than itself
    /// (`None` if there is only one point). Searches rings of cells outward until the
    /// ring's inner distance exceeds the best found.
    pub fn nearest_other(&self, i: usize) -> Option<(usize, f64)> {
        if self.ids.len() < 2 {
            return None;
        }
        let (x, y) = self.xy[self.slot[i] as usize];
        let (cx, cy) = self.cell_of(x, y);
        let mut best: Option<(usize, f64)> = None;
        let maxring = self.nx.max(self.ny);
        for ring in 0..=maxring {
            // Any point in ring `ring` is at least (ring - 1) * h away.
            if let Some((_, d)) = best
                && (ring as f64 - 1.0) * self.h > d
            {
                break;
            }
            // The ring's cells as contiguous slot ranges: its bottom and top rows whole,
            // the two side cells of the rows between.
            let (r, nx, ny) = (ring as isize, self.nx as isize, self.ny as isize);
            let (cx, cy) = (cx as isize, cy as isize);
            let (x0, x1) = ((cx - r).max(0) as usize, (cx + r).min(nx - 1) as usize);
            let mut visit = |gy: isize, lo: usize, hi: usize| {
                for s in self.row_slots(gy as usize, lo, hi) {
                    let k = self.ids[s] as usize;
                    if k == i {
                        continue;
                    }
                    let p = self.xy[s];
                    let d = ((p.0 - x).powi(2) + (p.1 - y).powi(2)).sqrt();
                    if best.is_none_or(|(bk, bd)| d < bd || (d.total_cmp(&bd).is_eq() && k < bk)) {
                        best = Some((k, d));
                    }
                }
            };
            for gy in [cy - r, cy + r] {
                if (0..ny).contains(&gy) {
                    visit(gy, x0, x1);
                }
                if r == 0 {
                    break;
                }
            }
            for gy in (cy - r + 1).max(0)..(cy + r).min(ny) {
                for gx in [cx - r, cx + r] {
                    if r > 0 && (0..nx).contains(&gx) {
                        visit(gy, gx as usize, gx as usize);
                    }
                }
            }
        }
        best
    }
}

impl Grid {
    /// Distance from every point to its nearest other point, in point order (all
    /// `+∞` for fewer than two points): the distances of [`Grid::nearest_other`], bit for
    /// bit, found for all points at once. Queries run in slot order (neighbouring
    /// queries read the same cells, so a large grid stays in cache) on all threads,
    /// compare squared distances and take one square root per point (`√` is monotone,
    /// so the nearest distance is the same). Cost O(N) expected, about 9 cells read per
    /// query at one point per cell; memory 8 bytes per point beyond the output.
    pub fn nearest_distances(&self) -> Vec<f64> {
        use rayon::prelude::*;
        let n = self.ids.len();
        if n < 2 {
            return vec![f64::INFINITY; n];
        }
        let by_slot: Vec<f64> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|s| self.nearest_sq_of_slot(s).sqrt())
            .collect();
        let mut r = vec![0.0; n];
        for (&k, d) in self.ids.iter().zip(by_slot) {
            r[k as usize] = d;
        }
        r
    }

    /// Squared distance from the point in slot `s` to the nearest other point (the grid
    /// holds at least two). Rings of cells outward, as [`Grid::nearest_other`]; a ring
    /// is skipped once its inner distance `(ring − 1) h` exceeds the best distance by a
    /// relative 1e-9 (a margin for the rounding of squares and cell coordinates).
    fn nearest_sq_of_slot(&self, s: usize) -> f64 {
        let (x, y) = self.xy[s];
        let (cx, cy) = self.cell_of(x, y);
        let mut best = f64::INFINITY;
        let maxring = self.nx.max(self.ny);
        for ring in 0..=maxring {
            let inner = (ring as f64 - 1.0) * self.h;
            if inner > 0.0 && inner * inner > best * (1.0 + 1e-9) {
                break;
            }
            let (r, nx, ny) = (ring as isize, self.nx as isize, self.ny as isize);
            let (cx, cy) = (cx as isize, cy as isize);
            let (x0, x1) = ((cx - r).max(0) as usize, (cx + r).min(nx - 1) as usize);
            let mut visit = |gy: isize, lo: usize, hi: usize| {
                let range = self.row_slots(gy as usize, lo, hi);
                let from = range.start;
                for (t, p) in self.xy[range].iter().enumerate() {
                    let d2 = (p.0 - x).powi(2) + (p.1 - y).powi(2);
                    if d2 < best && from + t != s {
                        best = d2;
                    }
                }
            };
            for gy in [cy - r, cy + r] {
                if (0..ny).contains(&gy) {
                    visit(gy, x0, x1);
                }
                if r == 0 {
                    break;
                }
            }
            if r > 0 {
                for gy in (cy - r + 1).max(0)..(cy + r).min(ny) {
                    for gx in [cx - r, cx + r] {
                        if (0..nx).contains(&gx) {
                            visit(gy, gx as usize, gx as usize);
                        }
                    }
                }
            }
        }
        best
    }
}

/// Stable counting sort of point indices by cell: returns `start` (length `ncells + 1`,
/// cell `c` holds `order[start[c]..start[c + 1]]`) and `order` (ascending index within
/// a cell). Two passes over `cell`, O(N + ncells).
pub fn counting_sort(cell: &[u32], ncells: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; ncells + 1];
    for &c in cell {
        start[c as usize + 1] += 1;
    }
    for c in 0..ncells {
        start[c + 1] += start[c];
    }
    // `start[c]` is the next free slot of cell `c` while placing; afterwards it is the
    // end of cell `c`, i.e. the start of `c + 1`: shift by one (no second array).
    let mut order = vec![0u32; cell.len()];
    for (k, &c) in cell.iter().enumerate() {
        let s = &mut start[c as usize];
        order[*s as usize] = k as u32;
        *s += 1;
    }
    start.copy_within(0..ncells, 1);
    start[0] = 0;
    (start, order)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// [`Grid::nearest_distances`] gives the bits of [`Grid::nearest_other`] for every
    /// point, for several cell sizes (one ring, many rings) and repeated points.
    #[test]
    fn nearest_distances_equal_nearest_other() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for &n in &[0usize, 1, 2, 5, 300, 5000] {
            let mut pts: Vec<(f64, f64)> = (0..n)
                .map(|_| (rng.random::<f64>() * 2.0, rng.random::<f64>()))
                .collect();
            if n > 3 {
                pts[3] = pts[1];
            }
            for h in [0.003, 0.05, 1.0] {
                let g = Grid::new(&pts, h);
                let all = g.nearest_distances();
                assert_eq!(all.len(), n);
                for (i, d) in all.iter().enumerate() {
                    let want = g.nearest_other(i).map_or(f64::INFINITY, |b| b.1);
                    assert_eq!(d.to_bits(), want.to_bits(), "n={n} h={h} i={i}");
                }
            }
        }
    }

    #[test]
    fn nearest_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &n in &[2usize, 3, 10, 200] {
            let pts: Vec<(f64, f64)> = (0..n)
                .map(|_| (rng.random::<f64>() * 3.0, rng.random::<f64>()))
                .collect();
            for h in [0.01, 0.1, 1.0] {
                let g = Grid::new(&pts, h);
                for i in 0..n {
                    let (_, d) = g.nearest_other(i).unwrap();
                    let bf = (0..n)
                        .filter(|&k| k != i)
                        .map(|k| ((pts[k].0 - pts[i].0).powi(2) + (pts[k].1 - pts[i].1).powi(2)).sqrt())
                        .fold(f64::MAX, f64::min);
                    assert_eq!(d.to_bits(), bf.to_bits(), "n={n} h={h} i={i}");
                }
            }
        }
    }
}
