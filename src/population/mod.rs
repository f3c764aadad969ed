//! Random crack populations (Sections 4 and 5) and the interaction coefficient of Eq. (42).
//!
//! Files: `interaction.rs` (Eq. 42), `spec.rs` (settings), `sizes.rs` (size laws),
//! `generate.rs` (placement), `rescale.rs` (Section 5.1 rescaling).
//!
//! Roles:
//! - **Measure**: [`interaction_coefficient`] computes Eq. (42),
//!   `I = (1/N) Σ_j a_j / r_j^min`, with `r_j^min` the distance from the centre of crack `j`
//!   to the nearest other centre ([`nearest_neighbour_distances`], via
//!   [`crate::spatial::Grid::nearest_distances`], expected O(N)).
//! - **Settings**: [`PopulationSpec`] (N, box, orientation law, semi-length law, centre
//!   process, gap, attempt budget, optional target I), with [`Default`] and
//!   [`PopulationSpec::validate`].
//! - **Algorithm**: [`generate`] draws a realisation by random sequential placement with
//!   rejection of intersecting cracks, from a seeded portable generator.
//! - **Result**: [`GeneratedPopulation`] (the validated [`CrackSet`](crate::geometry::CrackSet) plus seed, spec and
//!   metadata, written as `#` provenance lines in the CSV).
//! - **Rescaling** (Section 5.1): [`rescale_to_interaction`] scales the centre coordinates
//!   by `c`, which maps `I` to `I/c` exactly (every `r^min` scales by `c`, `a` does not).
//!
//! ## Randomness and reproducibility
//! One `ChaCha8Rng` seeded from a `u64` ([`rand::SeedableRng::seed_from_u64`]) with four
//! independent streams (`set_stream`): 0 semi-lengths, 1 orientations, 2 cluster parents,
//! 3 placement (centres). Generation is sequential, so the draws do not depend on the
//! thread count; ChaCha and the `[0, 1)` float conversion are platform independent, and the
//! size laws use inverse CDFs or `rand_distr`'s `StandardNormal` (ziggurat, portable).
//! The same seed and spec therefore give the same crack file bit for bit, given the same
//! `exp`/`ln`/`sin`/`cos` (the platform libm is not guaranteed correctly rounded, so a
//! last-ulp difference there could in principle change a value on another platform).
//! Because the streams are separate, changing the centre process does not change the
//! semi-lengths or orientations drawn for a seed.
//!
//! ## Placement and rejection
//! All semi-lengths and orientations are drawn first and never redrawn; only the centre of
//! a crack is redrawn when it is rejected. The accepted semi-lengths and orientations are
//! therefore an i.i.d. sample of the requested laws (rejection biases neither). Cracks are
//! placed in order of decreasing semi-length (ties by index), which makes dense
//! polydisperse populations feasible; the output keeps the draw order, so file order is
//! uncorrelated with size. A candidate is rejected if its segment comes within
//! `max(gap, TOUCH_TOL (a_i + a_j))` of an accepted one (the same test as
//! [`crate::geometry::first_close_pair`], so the result always passes [`CrackSet::new`](crate::geometry::CrackSet::new)).
//! Accepted segments are stored in a bucket grid by bounding box, so each test is O(1)
//! expected and generation is near-linear in N. If one crack cannot be placed within
//! [`PopulationSpec::max_attempts`] attempts, generation stops with an error saying that the
//! density is too high.
//!
//! The box `[0, W] × [0, H]` constrains the **centres** only (as in Section 5, "centres
//! randomly distributed in a unit square"); tips may stick out of it.

mod generate;
mod interaction;
mod rescale;
mod sizes;
mod spec;

pub use generate::*;
pub use interaction::*;
pub use rescale::*;
pub use sizes::*;
pub use spec::*;
