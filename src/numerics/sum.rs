//! Neumaier's compensated summation (an improved Kahan–Babuška sum): the rounding error
//! of every addition is accumulated in a second word, so the result is correct to about
//! one rounding of the exact sum, independently of N. Deterministic in slice order.

/// A running compensated sum `s + c` (sum word `s`, compensation `c`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Neumaier {
    /// Sum word.
    pub s: f64,
    /// Compensation word (the accumulated rounding errors of `s`).
    pub c: f64,
}

impl Neumaier {
    /// Add `x`: `t = s + x`, the exact error of that addition goes to `c`.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }

    /// Add another partial sum (both of its words, sum word first).
    #[inline]
    pub fn merge(&mut self, o: &Neumaier) {
        self.add(o.s);
        self.add(o.c);
    }

    /// The sum `s + c`.
    #[inline]
    pub fn value(&self) -> f64 {
        self.s + self.c
    }
}

/// Neumaier's compensated sum of `xs`, in slice order (deterministic).
pub fn neumaier_sum(xs: &[f64]) -> f64 {
    let mut acc = Neumaier::default();
    for &x in xs {
        acc.add(x);
    }
    acc.value()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `1e16 + 1 − 1e16` loses the 1 in plain summation (ulp(1e16) = 2); the
    /// compensation keeps it exactly.
    #[test]
    fn exact_on_cancellation() {
        assert_eq!(neumaier_sum(&[1e16, 1.0, -1e16]).to_bits(), 1f64.to_bits());
        let mut a = Neumaier::default();
        a.add(1e16);
        let mut b = Neumaier::default();
        b.add(1.0);
        b.add(-1e16);
        a.merge(&b);
        assert_eq!(a.value().to_bits(), 1f64.to_bits());
    }
}
