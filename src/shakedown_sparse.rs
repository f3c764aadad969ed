//! Former path of the large-N λ2; the module is [`crate::shakedown::large_n`].

pub use crate::shakedown::large_n::*;
