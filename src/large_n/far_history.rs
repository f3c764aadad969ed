//! The first estimate of the far field at the end of a block from the last time the
//! same load segment was run ([`FarHistory`]).
//!
//! The far field over a block is found by a fixed-point iteration (module doc of
//! [`crate::large_n`]): solve the block with an estimate of the far field at its end,
//! evaluate the far field at the new state, repeat until the two agree to `far_tol`.
//! The iteration contracts strongly (the far part of the operator is weak: measured
//! factors 0.01–0.02 per iteration on I ≈ 0.27 populations), so its cost is set by the
//! first estimate. Extrapolated from the previous block it is off by 30–550 × `far_tol`
//! and every block needs three FMM evaluations. A cyclic run repeats the same segments
//! (`g: 1 → −1`, `−1 → 1`, or the edges of a stress path) every cycle, and near the steady
//! state the far field's change over a block repeats too; so the change recorded on the
//! last run of the same segment and block, added to the current block's exact start
//! value, is the estimate. It only chooses where the iteration starts: the acceptance
//! test (`far_tol` on the end value) is unchanged, so the answer keeps its tolerance
//! whatever the estimate.
//!
//! The same record holds the state `x` at the end of every step of the segment, the
//! starting iterate of that step's Gauss–Seidel iteration the next time the step is
//! solved: when a block is solved again with a corrected far field (the previous
//! iteration's state), and on the next cycle (the last cycle's state at the same point
//! of the cycle, which near the steady state is within the tolerance of the answer, so
//! that one sweep confirms it). Like the estimate, the starting iterate changes the work
//! only: the step's Gauss–Seidel iteration runs to the same `tol` from any start.
//!
//! Memory: per remembered segment, one f32 vector of length 2N per block and one per
//! step (16 steps and 5 blocks per segment by default: 168 bytes per crack and segment).
//! f32 is enough: the recorded changes are of order 1e-2 × force scale, so their
//! rounding, 6e-8 relative, is far below `far_tol`, and a rounded starting iterate is
//! within `tol` (1e-7) of the state it was recorded from. At most [`MAX_SEGMENTS`]
//! segments are kept: a stress path with more edges than that keeps none from one cycle
//! to the next and runs as without the record.

/// Segments remembered (a proportional cycle uses 2; a stress path one per edge).
pub const MAX_SEGMENTS: usize = 4;

/// Identity of a load segment: its step count, end load factors and a checksum of its
/// end forces. Two different segments that collide only give a worse first estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SegmentKey {
    steps: usize,
    g: [u64; 2],
    sums: [u64; 2],
}

impl SegmentKey {
    fn new(fa: &[f64], fb: &[f64], steps: usize, (ga, gb): (f64, f64)) -> Self {
        // A position-weighted sum: cheap, and differs for loads that are permutations of
        // each other.
        let sum = |f: &[f64]| {
            f.iter()
                .enumerate()
                .map(|(i, v)| v * (1.0 + (i % 97) as f64))
                .sum::<f64>()
                .to_bits()
        };
        SegmentKey {
            steps,
            g: [ga.to_bits(), gb.to_bits()],
            sums: [sum(fa), sum(fb)],
        }
    }
}

/// The far-field changes over each block of the last run of each recent segment.
#[derive(Debug, Default)]
pub(crate) struct FarHistory {
    /// Most recently run last.
    segments: Vec<(SegmentKey, Record)>,
}

/// What is recorded of one run of a segment.
#[derive(Debug, Default)]
struct Record {
    /// Far-field change over each block, in block order.
    far: Vec<Vec<f32>>,
    /// State `x` at the end of each step, in step order.
    states: Vec<Vec<f32>>,
}

/// The changes of the segment being run: those of its last run (to read) and this
/// run's (recorded block by block).
#[derive(Debug)]
pub(crate) struct SegmentRecord {
    key: SegmentKey,
    last: Record,
    this: Record,
}

impl FarHistory {
    /// Start a run of the segment `fa → fb` in `steps` steps between load factors
    /// `g`: takes the record of its last run out of the history.
    pub(crate) fn begin(&mut self, fa: &[f64], fb: &[f64], steps: usize, g: (f64, f64)) -> SegmentRecord {
        let key = SegmentKey::new(fa, fb, steps, g);
        let mut last = match self.segments.iter().position(|(k, _)| *k == key) {
            Some(i) => self.segments.remove(i).1,
            None => Record::default(),
        };
        // The states are read and overwritten step by step: this run takes them over.
        let states = std::mem::take(&mut last.states);
        SegmentRecord {
            key,
            last,
            this: Record {
                far: Vec::new(),
                states,
            },
        }
    }

    /// Keep the record of a segment run to the end (the oldest is dropped beyond
    /// [`MAX_SEGMENTS`]).
    pub(crate) fn finish(&mut self, rec: SegmentRecord) {
        if self.segments.len() >= MAX_SEGMENTS {
            self.segments.remove(0);
        }
        self.segments.push((rec.key, rec.this));
    }

    /// Bytes held.
    #[cfg(test)]
    pub(crate) fn bytes(&self) -> usize {
        self.segments
            .iter()
            .map(|(_, r)| r.far.iter().chain(&r.states).map(|v| v.len() * 4).sum::<usize>())
            .sum()
    }
}

impl SegmentRecord {
    /// The estimate of the far field at the end of block `block` (0-based) from its exact
    /// start value `start`, if the last run of the segment recorded that block.
    pub(crate) fn estimate(&self, block: usize, start: &[f64]) -> Option<Vec<f64>> {
        let d = self.last.far.get(block)?;
        (d.len() == start.len()).then(|| start.iter().zip(d).map(|(s, d)| s + f64::from(*d)).collect())
    }

    /// Record the accepted block `block`'s change `end − start` (blocks in order).
    pub(crate) fn record(&mut self, block: usize, start: &[f64], end: &[f64]) {
        debug_assert_eq!(block, self.this.far.len());
        // Reuse the buffer of the last run's record of this block.
        let mut d = match self.last.far.get_mut(block) {
            Some(v) => std::mem::take(v),
            None => Vec::new(),
        };
        d.clear();
        d.extend(start.iter().zip(end).map(|(s, e)| (e - s) as f32));
        self.this.far.push(d);
    }

    /// The starting iterate of step `step` (0-based within the segment): the state last
    /// recorded at its end, in this run (a block solved again) or the last one.
    pub(crate) fn state(&self, step: usize, len: usize) -> Option<&[f32]> {
        self.this
            .states
            .get(step)
            .filter(|s| s.len() == len)
            .map(|s| s.as_slice())
    }

    /// Record the state `x` at the end of step `step` (steps in order, a step of a block
    /// solved again overwriting its earlier value).
    pub(crate) fn set_state(&mut self, step: usize, x: &[f64]) {
        if step >= self.this.states.len() {
            self.this.states.resize_with(step + 1, Vec::new);
        }
        let s = &mut self.this.states[step];
        s.clear();
        s.extend(x.iter().map(|&v| v as f32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A segment's record is found again by the same segment only, and estimates are
    /// the recorded change added to the new start value.
    #[test]
    fn history_keys_and_estimates() {
        let mut h = FarHistory::default();
        let (fa, fb) = (vec![1.0, 2.0], vec![-1.0, 0.5]);
        let mut r = h.begin(&fa, &fb, 16, (1.0, -1.0));
        assert!(r.estimate(0, &[0.0, 0.0]).is_none());
        r.record(0, &[1.0, 1.0], &[1.5, 0.75]);
        h.finish(r);
        assert_eq!(h.bytes(), 8);
        // Another segment (reversed forces) has no record.
        let r2 = h.begin(&fb, &fa, 16, (-1.0, 1.0));
        assert!(r2.estimate(0, &[0.0, 0.0]).is_none());
        h.finish(r2);
        let r3 = h.begin(&fa, &fb, 16, (1.0, -1.0));
        assert_eq!(r3.estimate(0, &[2.0, 3.0]), Some(vec![2.5, 2.75]));
        assert!(r3.estimate(1, &[2.0, 3.0]).is_none());
        // A different step count is another segment.
        h.finish(r3);
        assert!(
            h.begin(&fa, &fb, 8, (1.0, -1.0))
                .estimate(0, &[0.0, 0.0])
                .is_none()
        );
    }

    /// Step states are found again (rounded to f32) in the same run and the next one.
    #[test]
    fn history_keeps_step_states() {
        let mut h = FarHistory::default();
        let mut r = h.begin(&[1.0], &[2.0], 4, (0.0, 1.0));
        assert!(r.state(0, 2).is_none());
        r.set_state(0, &[0.1, 0.2]);
        r.set_state(1, &[0.3, 0.4]);
        assert_eq!(r.state(1, 2), Some(&[0.3f32, 0.4][..]));
        r.set_state(1, &[0.5, 0.6]);
        assert_eq!(r.state(1, 2), Some(&[0.5f32, 0.6][..]));
        assert!(r.state(1, 3).is_none(), "a state of another length is not used");
        h.finish(r);
        assert_eq!(h.bytes(), 16);
        let r = h.begin(&[1.0], &[2.0], 4, (0.0, 1.0));
        assert_eq!(r.state(0, 2), Some(&[0.1f32, 0.2][..]));
    }

    /// At most MAX_SEGMENTS records are kept, the oldest dropped.
    #[test]
    fn history_is_bounded() {
        let mut h = FarHistory::default();
        for s in 0..(MAX_SEGMENTS + 3) {
            let mut r = h.begin(&[s as f64], &[0.0], 4, (0.0, 1.0));
            r.record(0, &[0.0], &[1.0]);
            h.finish(r);
        }
        assert_eq!(h.segments.len(), MAX_SEGMENTS);
        assert!(
            h.begin(&[0.0], &[0.0], 4, (0.0, 1.0))
                .estimate(0, &[0.0])
                .is_none()
        );
    }
}
