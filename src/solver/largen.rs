//! Former path of the large-N method, now [`crate::large_n`]; re-exported here for
//! callers not yet moved.

pub use crate::large_n::*;
