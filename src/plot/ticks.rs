//! Axes: "nice" tick steps (1, 2, 2.5, 5 × 10ᵏ), labels with true minus signs and a
//! common power-of-ten factor for very large or small values, the fitting of the tick
//! count to the label widths, and automatic padded ranges.

use super::font::text_width;
/// One axis: its range, tick positions and labels, and a common power of ten factored
/// out of the labels (0: none).
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
    pub(super) labels: Vec<String>,
    pub(super) exp: i32,
}

/// Nice step `m × 10^e` (m ∈ {1, 2, 2.5, 5}) giving at most `max_ticks` ticks in
/// [lo, hi]; returns (step, e, m is 2.5).
pub(super) fn nice_step(lo: f64, hi: f64, max_ticks: usize) -> Option<(f64, i32, bool)> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return None;
    }
    let raw = span / max_ticks.max(1) as f64;
    let e0 = raw.log10().floor() as i32 - 1;
    for e in e0..e0 + 4 {
        for (m, quarter) in [(1.0, false), (2.0, false), (2.5, true), (5.0, false)] {
            let step = m * 10f64.powi(e);
            let n = (hi / step + 1e-9).floor() - (lo / step - 1e-9).ceil() + 1.0;
            if n <= max_ticks as f64 {
                return Some((step, e, quarter));
            }
        }
    }
    None
}

/// `n` in superscript digits with a superscript minus (for `×10⁻³`).
pub(super) fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Format with `d` decimals, no negative zero, true minus sign.
pub(super) fn fmt_num(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    let zero = s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.');
    if zero {
        s.trim_start_matches('-').to_string()
    } else if let Some(rest) = s.strip_prefix('-') {
        format!("−{rest}")
    } else {
        s
    }
}

impl Axis {
    /// Nice ticks in [lo, hi], at most `max_ticks`, labelled with the decimals the step needs.
    pub(super) fn new(lo: f64, hi: f64, max_ticks: usize) -> Axis {
        let mut ax = Axis {
            lo,
            hi,
            ticks: Vec::new(),
            labels: Vec::new(),
            exp: 0,
        };
        let Some((step, e, quarter)) = nice_step(lo, hi, max_ticks) else {
            return ax;
        };
        let i0 = (lo / step - 1e-9).ceil() as i64;
        let i1 = (hi / step + 1e-9).floor() as i64;
        for i in i0..=i1.min(i0 + 60) {
            let v = i as f64 * step;
            ax.ticks.push(if v.abs() < 1e-9 * step { 0.0 } else { v });
        }
        let amax = ax.ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        if amax >= 1e4 || (amax > 0.0 && amax < 1e-2) {
            ax.exp = amax.log10().floor() as i32;
        }
        let scale = 10f64.powi(ax.exp);
        let es = e - ax.exp;
        let d = ((-es).max(0) + i32::from(quarter && es <= 0)) as usize;
        ax.labels = ax.ticks.iter().map(|&t| fmt_num(t / scale, d)).collect();
        ax
    }

    /// Pixel spacing between ticks on an axis `len` pixels long.
    pub(super) fn spacing(&self, len: f64) -> f64 {
        match self.ticks.as_slice() {
            [a, b, ..] => (b - a) / (self.hi - self.lo) * len,
            _ => f64::INFINITY,
        }
    }

    /// Width of the widest tick label at font size `size`.
    pub(super) fn max_label_width(&self, size: f64) -> f64 {
        self.labels
            .iter()
            .map(|l| text_width(l, size, false))
            .fold(0.0, f64::max)
    }

    /// Axis title with the common factor, e.g. `W* (×10⁻³)`.
    pub(super) fn title(&self, label: &str) -> String {
        if self.exp == 0 {
            label.to_string()
        } else if label.is_empty() {
            format!("×10{}", superscript(self.exp))
        } else {
            format!("{label} (×10{})", superscript(self.exp))
        }
    }
}

/// Horizontal axis: the most ticks (≤ 8) whose labels keep at least 1.2 font sizes (and
/// 3 sizes centre to centre) between them.
pub(super) fn fit_horizontal(lo: f64, hi: f64, len: f64, font: f64) -> Axis {
    let mut n = 8;
    loop {
        let ax = Axis::new(lo, hi, n);
        let need = (ax.max_label_width(font) + 1.2 * font).max(3.0 * font);
        if ax.spacing(len) >= need || n <= 2 {
            return ax;
        }
        n -= 1;
    }
}

/// Vertical axis: the most ticks (≤ 8) at least 2.6 font sizes apart.
pub(super) fn fit_vertical(lo: f64, hi: f64, len: f64, font: f64) -> Axis {
    let mut n = 8;
    loop {
        let ax = Axis::new(lo, hi, n);
        if ax.spacing(len) >= 2.6 * font || n <= 2 {
            return ax;
        }
        n -= 1;
    }
}

/// Running min/max of the finite values seen (`None`: none yet).
#[derive(Default)]
pub(super) struct Extent(pub(super) Option<(f64, f64)>);

impl Extent {
    /// Include `v` if it is finite.
    pub(super) fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.0 = Some(match self.0 {
                None => (v, v),
                Some((a, b)) => (a.min(v), b.max(v)),
            });
        }
    }
}

/// Padded automatic range (4 % each side); with `zero`, 0 is included when all data ≥ 0.
pub(super) fn auto_range(e: &Extent, zero: bool) -> (f64, f64) {
    let Some((mut lo, hi)) = e.0 else {
        return (0.0, 1.0);
    };
    if zero && lo >= 0.0 {
        lo = 0.0;
    }
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        if !span.is_finite() {
            return (lo, hi);
        }
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - 0.04 * span, hi + 0.04 * span)
}

/// Axis with a given tick step (used to give both crack-map axes the same step).
pub(super) fn axis_with_step(lo: f64, hi: f64, step: f64) -> Option<Axis> {
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    (2..=12)
        .map(|n| Axis::new(lo, hi, n))
        .find(|a| match a.ticks.as_slice() {
            [p, q, ..] => ((q - p) - step).abs() <= 1e-9 * step,
            _ => false,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_are_round_and_inside() {
        let ax = Axis::new(-0.03, 1.03, 6);
        assert_eq!(ax.labels, vec!["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let ax = Axis::new(-2.6, 2.6, 4);
        assert_eq!(ax.labels, vec!["−2", "0", "2"]);
        let ax = Axis::new(0.0, 0.0042, 6);
        assert_eq!(ax.exp, -3);
        assert_eq!(ax.labels.first().map(String::as_str), Some("0"));
        let ax = Axis::new(0.0, 0.3, 6);
        assert!(ax.labels.iter().all(|l| !l.contains("0000")));
    }

    #[test]
    fn quarter_steps_get_two_decimals() {
        let ax = Axis::new(0.0, 1.0, 5);
        assert_eq!(ax.labels, vec!["0.00", "0.25", "0.50", "0.75", "1.00"]);
    }
}
