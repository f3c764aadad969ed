//! Progress on stderr for long single runs (dense assembly of 10⁴ cracks takes a minute):
//! shown only when stderr is a terminal, so pipes and logs stay clean.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Smallest N for which a bar is worth showing.
const MIN_N: usize = 2000;

/// A bar over `n` assembled columns labelled `what`, or `None` (stderr not a terminal, or
/// a small problem).
pub fn assembly_bar(n: usize, what: &str) -> Option<ProgressBar> {
    if n < MIN_N || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} columns, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message(what.to_string());
    Some(bar)
}

/// The library callback `(done, total)` that moves `bar`.
pub fn callback(bar: &ProgressBar) -> Box<dyn Fn(usize, usize) + Sync> {
    let bar = bar.clone();
    Box::new(move |done, _total| bar.set_position(done as u64))
}
