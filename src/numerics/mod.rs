//! Small numerical kernels shared across the crate: compensated summation
//! ([`neumaier_sum`], [`Neumaier`]), a fast `sin_cos` for hot loops ([`sin_cos_fast`]),
//! overflow-safe scaling of non-dimensional results back to the user's units
//! ([`to_units`]) and the memory check before a dense allocation ([`check_dense`]).
//!
//! Each kernel is O(1) per element; none allocates.

mod memory;
mod scale;
mod sum;
mod trig;

pub use memory::*;
pub use scale::*;
pub use sum::*;
pub use trig::*;
