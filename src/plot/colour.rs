//! Colours: the Okabe–Ito palette for series and the viridis samples behind the
//! continuous crack-map scale.

/// An sRGB colour `(r, g, b)`.
pub type Rgb = (u8, u8, u8);

/// The Okabe–Ito palette (Okabe & Ito 2008, "Color Universal Design"), in the order used
/// for series: blue, vermillion, bluish green, reddish purple, orange, sky blue, black,
/// yellow. Distinguishable under the common colour-vision deficiencies.
pub const OKABE_ITO: [Rgb; 8] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (0, 0, 0),
    (240, 228, 66),
];

/// Viridis (matplotlib, van der Walt & Smith) sampled at t = 0, 1/8, …, 1.
const VIRIDIS: [Rgb; 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Colour of a value at relative position `t ∈ [0, 1]`: viridis reversed and truncated to
/// [0, 0.85] so the smallest values stay visible on white and the largest are darkest.
pub(super) fn value_colour(t: f64) -> Rgb {
    let u = (0.85 * (1.0 - t.clamp(0.0, 1.0))) * 8.0;
    let i = (u.floor() as usize).min(7);
    let f = u - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + f * (f64::from(y) - f64::from(x))).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}
