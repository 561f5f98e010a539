//! Value noise on the integer lattice: a hashed value in [0, 1] at each lattice point,
//! blended by the quintic fade 6t⁵ − 15t⁴ + 10t³ (Perlin 2002, "Improving Noise"), so the
//! noise is C² and stays in [0, 1] (a convex blend of lattice values).

use glam::Vec2;

/// A 32-bit integer hash (the "lowbias32" finalizer of Wellons' hash prospector) of a lattice
/// point and seed, mapped to [0, 1].
#[inline]
fn lattice(x: i32, y: i32, seed: u32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 * (1.0 / 16_777_215.0)
}

#[inline]
fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// Value noise in [0, 1].
pub fn value_noise(p: Vec2, seed: u32) -> f32 {
    let (x0, y0) = (p.x.floor(), p.y.floor());
    let (fx, fy) = (fade(p.x - x0), fade(p.y - y0));
    let (i, j) = (x0 as i32, y0 as i32);
    let a = lattice(i, j, seed) + (lattice(i + 1, j, seed) - lattice(i, j, seed)) * fx;
    let b = lattice(i, j + 1, seed) + (lattice(i + 1, j + 1, seed) - lattice(i, j + 1, seed)) * fx;
    (a + (b - a) * fy).clamp(0.0, 1.0)
}

/// Fractal sum of `octaves` value noises, each twice the frequency and half the amplitude of
/// the last, normalized by the amplitudes' sum so it stays in [0, 1].
pub fn fbm(p: Vec2, octaves: u32, seed: u32) -> f32 {
    let (mut sum, mut norm, mut amplitude, mut q) = (0.0, 0.0, 1.0, p);
    for o in 0..octaves.max(1) {
        sum += amplitude * value_noise(q, seed.wrapping_add(o.wrapping_mul(0x9e37_79b9)));
        norm += amplitude;
        amplitude *= 0.5;
        q *= 2.0;
    }
    sum / norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_in_range_continuous_and_not_constant() {
        let (mut lo, mut hi) = (1.0f32, 0.0f32);
        let mut max_jump = 0.0f32;
        let mut prev = value_noise(Vec2::new(0.0, 0.37), 3);
        for i in 1..20_000 {
            let p = Vec2::new(i as f32 * 1e-3, 0.37);
            let v = value_noise(p, 3);
            lo = lo.min(v);
            hi = hi.max(v);
            max_jump = max_jump.max((v - prev).abs());
            prev = v;
        }
        assert!((0.0..=1.0).contains(&lo) && hi <= 1.0);
        assert!(hi - lo > 0.5, "{lo} {hi}");
        // Slope of a quintic blend of values in [0, 1] is at most 15/8 per unit.
        assert!(max_jump <= 1.875e-3 + 1e-6, "{max_jump}");
        let f = fbm(Vec2::new(0.3, 0.7), 6, 1);
        assert!((0.0..=1.0).contains(&f));
    }
}
