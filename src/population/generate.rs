//! Random sequential placement with rejection (module doc of [`crate::population`]):
//! expected O(N) with a bucket grid of accepted segments.

use super::{
    Centres, Orientation, PopulationSpec, Sizes, interaction_coefficient, rescale_to_interaction_with_gap,
};
use crate::error::InputError;
use crate::geometry::{Crack, CrackSet, too_close};
use crate::numerics::{advise_huge_pages, vec_in_huge_pages};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

/// Bucket grid of accepted segments keyed by their (inflated) bounding boxes over the box
/// `[0, W] × [0, H]`; coordinates outside are clamped to the border cells (clamping is
/// monotone, so overlapping boxes always share a cell). Each cell is a singly linked
/// list in two flat arrays (`head` per cell, `entries` of `(crack, next)`), so the grid
/// costs 4 bytes per cell and 8 per (crack, cell) entry and no allocation per cell.
/// The order within a cell does not matter: a query asks whether any entry conflicts.
struct SegmentGrid {
    h: f64,
    nx: usize,
    ny: usize,
    /// First entry of each cell, [`NONE`] when empty.
    head: Vec<u32>,
    /// `(crack, next entry of the same cell)`.
    entries: Vec<(u32, u32)>,
    stamp: Vec<u64>,
    query: u64,
}

/// The end of a cell's list.
const NONE: u32 = u32::MAX;

impl SegmentGrid {
    fn new(width: f64, height: f64, cell: f64, n: usize) -> Self {
        let mut h = cell.max(f64::MIN_POSITIVE);
        let cap = 4.0 * n as f64 + 16.0;
        while (width / h).ceil() * (height / h).ceil() > cap {
            h *= 1.5;
        }
        let nx = ((width / h).ceil() as usize).max(1);
        let ny = ((height / h).ceil() as usize).max(1);
        // Huge pages for the arrays read at random (as are `placed` and `boxes`): each
        // query reads a random cell's list, its cracks and their boxes.
        let mut entries = Vec::with_capacity(2 * n);
        advise_huge_pages(&mut entries);
        SegmentGrid {
            h,
            nx,
            ny,
            head: vec_in_huge_pages(NONE, nx * ny),
            entries,
            stamp: vec_in_huge_pages(0, n),
            query: 0,
        }
    }

    fn range(&self, b: &[f64; 4]) -> (usize, usize, usize, usize) {
        let ix = |x: f64| ((x / self.h).floor().max(0.0) as usize).min(self.nx - 1);
        let iy = |y: f64| ((y / self.h).floor().max(0.0) as usize).min(self.ny - 1);
        (ix(b[0]), iy(b[1]), ix(b[2]), iy(b[3]))
    }

    fn insert(&mut self, k: usize, b: &[f64; 4]) {
        let (x0, y0, x1, y1) = self.range(b);
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let c = cy * self.nx + cx;
                let e = u32::try_from(self.entries.len()).expect("fewer than 2^32 grid entries");
                self.entries.push((k as u32, self.head[c]));
                self.head[c] = e;
            }
        }
    }

    /// True if `c` (bounding box `b`) comes within `max(gap, TOUCH_TOL (a_c + a_j))` of
    /// an accepted crack.
    fn conflicts(&mut self, c: &Crack, b: &[f64; 4], gap: f64, placed: &[Crack], boxes: &[[f64; 4]]) -> bool {
        self.query += 1;
        let q = self.query;
        let (x0, y0, x1, y1) = self.range(b);
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let mut e = self.head[cy * self.nx + cx];
                while e != NONE {
                    let (j, next) = self.entries[e as usize];
                    e = next;
                    let j = j as usize;
                    if self.stamp[j] == q {
                        continue;
                    }
                    self.stamp[j] = q;
                    let o = &boxes[j];
                    if o[0] > b[2] || b[0] > o[2] || o[1] > b[3] || b[1] > o[3] {
                        continue;
                    }
                    if too_close(c, &placed[j], gap) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Bounding box of the segment, inflated by `gap/2 + 1e-6 a`: two cracks closer than
/// `max(gap, TOUCH_TOL (a_i + a_j))` (TOUCH_TOL = 1e-9) have overlapping inflated boxes.
fn inflated_box(c: &Crack, gap: f64) -> [f64; 4] {
    let ((x1, y1), (x2, y2)) = c.tips();
    let e = 0.5 * gap + 1e-6 * c.a;
    [x1.min(x2) - e, y1.min(y2) - e, x1.max(x2) + e, y1.max(y2) + e]
}

/// A generated population with its provenance.
#[derive(Debug, Clone)]
pub struct GeneratedPopulation {
    /// The validated cracks, in draw order.
    pub set: CrackSet,
    /// The spec that produced it.
    pub spec: PopulationSpec,
    /// The seed that produced it.
    pub seed: u64,
    /// Final box width (`spec.width · rescale_factor`).
    pub width: f64,
    /// Final box height (`spec.height · rescale_factor`).
    pub height: f64,
    /// Factor `c` applied to the centres and box (1 without a target I).
    pub rescale_factor: f64,
    /// Interaction coefficient (Eq. 42) of the final set.
    pub interaction: f64,
    /// Total placement attempts (≥ N; attempts − N were rejected).
    pub attempts: u64,
    /// Cluster parents in final coordinates (empty for uniform centres).
    pub parents: Vec<(f64, f64)>,
    /// Parent index of each crack (empty for uniform centres).
    pub parent_of: Vec<usize>,
}

impl GeneratedPopulation {
    /// Provenance lines (without `#`), deterministic in (spec, seed): version, seed, the
    /// full spec as JSON, final box, rescale factor, N, sample ā, I and attempts.
    pub fn provenance(&self) -> Vec<String> {
        vec![
            format!("crackdamp {} random crack population", env!("CARGO_PKG_VERSION")),
            format!("seed: {}", self.seed),
            format!(
                "spec: {}",
                serde_json::to_string(&self.spec).expect("a validated spec always serialises")
            ),
            format!("box: [0, {}] x [0, {}]", self.width, self.height),
            format!("rescale_factor: {}", self.rescale_factor),
            format!(
                "n: {}, mean_a: {}, interaction_coefficient: {}, attempts: {}",
                self.set.len(),
                self.set.mean_a(),
                self.interaction,
                self.attempts
            ),
        ]
    }

    /// CSV text: `extra` lines (e.g. the CLI options), then [`Self::provenance`], as `#`
    /// comments, then the cracks. Round-trips with [`CrackSet::parse_csv`].
    pub fn to_csv(&self, extra: &[String]) -> String {
        self.set.to_csv(&self.comments(extra))
    }

    /// [`Self::to_csv`] written to `out` in pieces ([`CrackSet::write_csv_to`]: the same
    /// bytes, without the whole text in memory).
    pub fn write_csv_to<W: std::io::Write>(&self, out: &mut W, extra: &[String]) -> std::io::Result<()> {
        self.set.write_csv_to(out, &self.comments(extra))
    }

    fn comments(&self, extra: &[String]) -> Vec<String> {
        let mut c = extra.to_vec();
        c.extend(self.provenance());
        c
    }
}

/// Draw a random population from `spec` and `seed` (see the module doc), then, if
/// `spec.target_interaction` is set, rescale it to that I (Section 5.1).
///
/// Errors: an invalid spec ([`PopulationSpec::validate`]); a crack that cannot be placed
/// within `spec.max_attempts` attempts (density too high); an unreachable target I.
pub fn generate(spec: &PopulationSpec, seed: u64) -> Result<GeneratedPopulation, InputError> {
    spec.validate()?;
    let n = spec.n;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);

    rng.set_stream(0);
    let sizes = Sizes::new(spec.size_law, spec.mean_a);
    let a: Vec<f64> = (0..n).map(|_| sizes.sample(&mut rng)).collect();
    if let Some(bad) = a.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(InputError::invalid(
            "size_law",
            format!("produced a semi-length {bad}; use less extreme parameters"),
        ));
    }

    rng.set_stream(1);
    let phi: Vec<f64> = (0..n)
        .map(|_| match spec.orientation {
            Orientation::Uniform => PI * rng.random::<f64>(),
            Orientation::Fixed(p) => p,
        })
        .collect();

    let (w, h) = (spec.width, spec.height);
    rng.set_stream(2);
    let (k_parents, radius, thomas) = match spec.centres {
        Centres::Uniform => (0, 0.0, false),
        Centres::Thomas { parents, radius } => (parents, radius, true),
        Centres::Matern { parents, radius } => (parents, radius, false),
    };
    let parents: Vec<(f64, f64)> = (0..k_parents)
        .map(|_| (w * rng.random::<f64>(), h * rng.random::<f64>()))
        .collect();

    rng.set_stream(3);
    // Largest first, ties by index. The semi-lengths are finite and > 0, where the bit
    // patterns order as the values: one sort of (key, index) pairs.
    let mut keyed: Vec<(u64, u32)> = a
        .iter()
        .enumerate()
        .map(|(i, x)| (!x.to_bits(), i as u32))
        .collect();
    keyed.sort_unstable();
    let order: Vec<usize> = keyed.into_iter().map(|(_, i)| i as usize).collect();
    let mut grid = SegmentGrid::new(w, h, 2.0 * spec.mean_a + spec.gap, n);
    let mut placed = vec_in_huge_pages(Crack::new(0.0, 0.0, 1.0, 0.0), n);
    let mut boxes = vec_in_huge_pages([0.0; 4], n);
    let mut parent_of = vec![0usize; if k_parents > 0 { n } else { 0 }];
    let mut attempts: u64 = 0;
    for (count, &k) in order.iter().enumerate() {
        let mut ok = false;
        for _ in 0..spec.max_attempts {
            attempts += 1;
            let (x, y, p) = if k_parents == 0 {
                (w * rng.random::<f64>(), h * rng.random::<f64>(), 0)
            } else {
                let p = rng.random_range(0..k_parents as u64) as usize;
                let (dx, dy) = if thomas {
                    let zx: f64 = rng.sample(StandardNormal);
                    let zy: f64 = rng.sample(StandardNormal);
                    (radius * zx, radius * zy)
                } else {
                    // Uniform in the unit disc by rejection from the square (no trig).
                    loop {
                        let u = 2.0 * rng.random::<f64>() - 1.0;
                        let v = 2.0 * rng.random::<f64>() - 1.0;
                        if u * u + v * v <= 1.0 {
                            break (radius * u, radius * v);
                        }
                    }
                };
                let (x, y) = (parents[p].0 + dx, parents[p].1 + dy);
                if !(0.0..w).contains(&x) || !(0.0..h).contains(&y) {
                    continue; // box-edge policy: reject, do not wrap
                }
                (x, y, p)
            };
            let c = Crack::new(x, y, a[k], phi[k]);
            let b = inflated_box(&c, spec.gap);
            if grid.conflicts(&c, &b, spec.gap, &placed, &boxes) {
                continue;
            }
            placed[k] = c;
            boxes[k] = b;
            grid.insert(k, &b);
            if k_parents > 0 {
                parent_of[k] = p;
            }
            ok = true;
            break;
        }
        if !ok {
            let density = a.iter().map(|x| x * x).sum::<f64>() / (w * h);
            return Err(InputError::invalid(
                "mean_a",
                format!(
                    "could not place crack {k} (semi-length {}) after {} attempts; {count} of {n} cracks \
                     placed ({attempts} attempts in all); the density Σa²/(W H) = {density:.4} is too high \
                     for non-intersecting cracks{} — use a smaller mean semi-length (mean_a), a larger \
                     box (width, height) or fewer cracks (n){}",
                    a[k],
                    spec.max_attempts,
                    if spec.gap > 0.0 { " with this gap" } else { "" },
                    match spec.centres {
                        Centres::Uniform => "",
                        _ => ", fewer/larger clusters (parents, radius)",
                    },
                ),
            ));
        }
    }
    // The sampler's arrays are not needed for the validation and Eq. (42): free them
    // first (peak memory).
    drop((grid, boxes, order, a, phi));
    let set = CrackSet::new(placed)?;
    let (set, factor) = match spec.target_interaction {
        Some(t) => rescale_to_interaction_with_gap(&set, t, spec.gap)?,
        None => (set, 1.0),
    };
    Ok(GeneratedPopulation {
        interaction: interaction_coefficient(&set),
        set,
        spec: *spec,
        seed,
        width: w * factor,
        height: h * factor,
        rescale_factor: factor,
        attempts,
        parents: parents.iter().map(|&(x, y)| (x * factor, y * factor)).collect(),
        parent_of,
    })
}
