//! Conversion of non-dimensional results back to the user's units.
//!
//! Solvers that square forces or lengths work on non-dimensional data (lengths divided
//! by a reference length, stresses by `p0`, stiffness by `k`) so that any consistent
//! units give the same bits up to the rounding of the scaling itself. Only the output is
//! multiplied back; a value that leaves the `f64` range there is reported as an input
//! error naming the quantity, never returned as `inf`, `0` or NaN.

use crate::error::InputError;

/// `x_nd · Π factors`, multiplied in the given order, for an output quantity `name`.
///
/// Errors when the product is not finite, or when a non-zero `x_nd` underflows to a
/// subnormal or zero (the quantity is not representable in these units); the message
/// names `name` and the non-dimensional value, and `field` is the input field the user
/// should rescale (e.g. `p0`).
pub fn to_units(name: &str, field: &str, x_nd: f64, factors: &[f64]) -> Result<f64, InputError> {
    let x = factors.iter().fold(x_nd, |acc, f| acc * f);
    let bad = !x.is_finite() || (x_nd != 0.0 && x.abs() < f64::MIN_POSITIVE);
    if bad {
        return Err(InputError::invalid(
            field,
            format!(
                "the output {name} = {x_nd:e} × {factors:?} is outside the range of f64 \
                 (|x| between {:e} and {:e}); express the input in other units",
                f64::MIN_POSITIVE,
                f64::MAX
            ),
        ));
    }
    Ok(x)
}

/// The power of two `2^e` with `2^e ≤ x < 2^(e+1)` for finite `x > 0`, clamped to
/// `[2^-1022, 2^1023]`; 1 for any other `x`. Dividing lengths by it is exact (no rounding
/// unless a result leaves the normal range), so a computation done on the scaled data
/// gives the same bits as on the original wherever the original does not overflow.
pub fn pow2_scale(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = (((x.to_bits() >> 52) & 0x7ff) as i64).max(1);
    f64::from_bits((e as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow2_scale_brackets() {
        let bits = |x: f64| x.to_bits();
        assert_eq!(bits(pow2_scale(3.0)), bits(2.0));
        assert_eq!(bits(pow2_scale(1.0)), bits(1.0));
        assert_eq!(bits(pow2_scale(0.3)), bits(0.25));
        assert!(pow2_scale(1e300) <= 1e300 && pow2_scale(1e300) * 2.0 > 1e300);
        assert_eq!(bits(pow2_scale(0.0)), bits(1.0));
        assert_eq!(bits(pow2_scale(f64::INFINITY)), bits(1.0));
    }

    #[test]
    fn overflow_and_underflow_are_errors() {
        assert_eq!(
            to_units("W", "p0", 2.0, &[3.0, 4.0]).unwrap().to_bits(),
            24f64.to_bits()
        );
        assert_eq!(
            to_units("W", "p0", 0.0, &[1e300, 1e300]).unwrap().to_bits(),
            0f64.to_bits()
        );
        let e = to_units("W", "p0", 1.0, &[1e200, 1e200]).unwrap_err().to_string();
        assert!(e.contains("p0") && e.contains("W ="), "{e}");
        assert!(to_units("W", "p0", 1.0, &[1e-200, 1e-200]).is_err());
    }
}
