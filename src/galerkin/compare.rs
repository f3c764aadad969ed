//! The first-order model's error on a result: a value of the first-order model against the
//! same value of the converged higher-order model.

/// `(first − converged) / |converged|`, or `None` when it is undefined (both zero, or a
/// missing value); `Some(0)` when both are exactly equal.
pub fn relative_difference(first: Option<f64>, converged: Option<f64>) -> Option<f64> {
    let (a, b) = (first?, converged?);
    #[allow(clippy::float_cmp)]
    if a == b {
        return Some(0.0);
    }
    if b == 0.0 {
        return None;
    }
    Some((a - b) / b.abs())
}

#[cfg(test)]
mod tests {
    use super::relative_difference;

    #[test]
    fn relative_difference_cases() {
        assert_eq!(
            relative_difference(Some(1.1), Some(1.0)),
            Some(0.10000000000000009)
        );
        assert_eq!(
            relative_difference(Some(-0.9), Some(-1.0)),
            Some(0.09999999999999998)
        );
        assert_eq!(relative_difference(Some(0.0), Some(0.0)), Some(0.0));
        assert_eq!(relative_difference(Some(1.0), Some(0.0)), None);
        assert_eq!(relative_difference(None, Some(1.0)), None);
    }
}
