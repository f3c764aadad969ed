//! Former path of the sparse stiffness operator, now [`crate::large_n::operator`] (with
//! the FMM in [`crate::large_n::fmm`]); re-exported here for callers not yet moved.

pub use crate::large_n::fmm::error_bound::*;
pub use crate::large_n::operator::*;
