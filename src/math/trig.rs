//! Sine and cosine for the angles of sampling warps, without a call to libm: the angles there
//! are a fraction of a turn, reduced by symmetry to ±π/4, where short polynomials are exact
//! to f32.

use std::f32::consts::PI;

/// (sin x, cos x) for |x| ≤ π/4: their Taylor series to x⁹ and x¹⁰, whose remainders there
/// (x¹¹/11! ≤ 1.8e-9, x¹²/12! ≤ 1.2e-10) lie far below f32's resolution, so the result is
/// within a few ulps of the true values. No range reduction and no call: a warp's angles
/// are reduced to this range by symmetry first ([`sin_cos_turn`], the concentric disk).
#[inline(always)]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let x2 = x * x;
    let sin = x + x
        * x2
        * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0))));
    let cos = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    (sin, cos)
}

/// (sin 2πu, cos 2πu) for u in [0, 1]: the nearest quarter turn k/4 is taken out exactly
/// (u − k/4 is exact in f32 for these u), the rest, within ±π/4, goes to
/// [`sin_cos_quarter`], and the quarter turns rotate the pair.
#[inline(always)]
pub fn sin_cos_turn(u: f32) -> (f32, f32) {
    let k = (4.0 * u).round();
    let (s, c) = sin_cos_quarter((u - 0.25 * k) * (2.0 * PI));
    match k as i32 & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::square_to_concentric_disk;
    use glam::Vec2;
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

    /// The polynomial sine and cosine against f64's over their ranges, and the disk warp's
    /// points on the unit disk with the polar form's angle.
    #[test]
    fn fast_sines_and_cosines_are_within_a_few_ulps() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let u = i as f32 / 200_000.0;
            let (s, c) = sin_cos_turn(u);
            let phi = 2.0 * std::f64::consts::PI * u as f64;
            worst = worst
                .max((s as f64 - phi.sin()).abs())
                .max((c as f64 - phi.cos()).abs());
            let x = (u - 0.5) * FRAC_PI_2; // |x| ≤ π/4
            let (s, c) = sin_cos_quarter(x);
            worst = worst
                .max((s as f64 - (x as f64).sin()).abs())
                .max((c as f64 - (x as f64).cos()).abs());
        }
        // 3 ulps of 1.0 in f32 (the angle's own rounding included).
        assert!(worst < 3.0 * f32::EPSILON as f64, "largest error {worst:e}");
        for i in 0..1000 {
            let u = Vec2::new((i % 37) as f32 / 37.0 + 0.01, (i / 37) as f32 / 27.0 + 0.01);
            let d = square_to_concentric_disk(u);
            let o = 2.0 * u - Vec2::ONE;
            let (r, theta) = if o.x.abs() > o.y.abs() {
                (o.x, FRAC_PI_4 * (o.y / o.x))
            } else {
                (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
            };
            let expected = r * Vec2::new(theta.cos(), theta.sin());
            assert!((d - expected).length() < 1e-6, "{u}: {d} vs {expected}");
        }
    }
}
