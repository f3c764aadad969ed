//! Ctrl-C during a dense cyclic run: the library's evolver wrapped so that Python's
//! signal handlers run between load segments.

use crackdamp::dense::Col;
use crackdamp::solver::cycle::{CycleOptions, CycleResult, LoadProgram, Method, run_protocol};
use crackdamp::solver::exact::Exact;
use crackdamp::solver::incremental::Incremental;
use crackdamp::solver::{Evolver, Leg, SegmentFailure, SegmentReport, TraceSink};
use crackdamp::system::FrictionSystem;
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// How often a running solver looks for a pending Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// An evolver that, before each load segment, runs Python's signal handlers (at most
/// every [`SIGNAL_POLL`]); a raised exception (KeyboardInterrupt) stops the run, and is
/// kept to be re-raised once the GIL is held again.
struct Interruptible<'a> {
    inner: &'a mut dyn Evolver,
    last_poll: Instant,
    raised: Option<PyErr>,
}

impl<'a> Interruptible<'a> {
    fn new(inner: &'a mut dyn Evolver) -> Self {
        Interruptible {
            inner,
            last_poll: Instant::now(),
            raised: None,
        }
    }
}

impl Evolver for Interruptible<'_> {
    fn begin_leg(&mut self, leg: Leg) {
        self.inner.begin_leg(leg);
    }

    fn resolution(&self) -> f64 {
        self.inner.resolution()
    }

    fn segment(
        &mut self,
        x: &mut Col<f64>,
        fa: &Col<f64>,
        fb: &Col<f64>,
        ga: f64,
        gb: f64,
        trace: &mut dyn TraceSink,
    ) -> Result<SegmentReport, SegmentFailure> {
        if self.last_poll.elapsed() >= SIGNAL_POLL {
            self.last_poll = Instant::now();
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                self.raised = Some(e);
                return Err(SegmentFailure::InvalidInput {
                    message: "interrupted".into(),
                });
            }
        }
        self.inner.segment(x, fa, fb, ga, gb, trace)
    }
}

/// `run_cycles` of the library with the evolver wrapped in [`Interruptible`]: the exact
/// or incremental method on the dense system, its event counts copied into the result.
pub(super) fn run_dense_interruptible(
    sys: &FrictionSystem,
    program: &LoadProgram,
    v0: Option<&[f64]>,
    opts: &CycleOptions,
    trace: &mut dyn TraceSink,
) -> (CycleResult, Option<PyErr>) {
    match opts.method {
        Method::Exact => {
            let mut exact = Exact::with_options(sys, opts.exact.clone());
            let mut ev = Interruptible::new(&mut exact);
            let mut res = run_protocol(sys, program, v0, &opts.protocol(), &mut ev, trace);
            let raised = ev.raised.take();
            if res.input_error().is_none() {
                res.events = exact.events();
                res.unverified_events = exact.unverified_events();
                res.unverified = exact.unverified_nodes().to_vec();
            }
            (res, raised)
        }
        Method::Incremental(steps) => {
            let mut inc = Incremental::new(sys, steps);
            let mut ev = Interruptible::new(&mut inc);
            let res = run_protocol(sys, program, v0, &opts.protocol(), &mut ev, trace);
            let raised = ev.raised.take();
            (res, raised)
        }
    }
}
