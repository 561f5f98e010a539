//! Procedural textures for tests and demos: a checkerboard, a fractal noise between two values
//! (blotchy skin, dirt) and marble veins.

use super::noise::fbm;
use crate::color::Rgb;
use glam::Vec2;

/// Squares of unit size in st: `even` where ⌊s⌋ + ⌊t⌋ is even.
#[derive(Clone, Copy, Debug)]
pub struct Checkerboard {
    pub even: Rgb,
    pub odd: Rgb,
}

impl Checkerboard {
    #[inline]
    pub fn eval(&self, st: Vec2) -> Rgb {
        let parity = (st.x.floor() as i64 + st.y.floor() as i64).rem_euclid(2);
        if parity == 0 { self.even } else { self.odd }
    }
}

/// Fractal value noise (`octaves` octaves, lacunarity 2, gain ½) of feature size 1/`frequency`
/// in st, blending `low` (noise 0) to `high` (noise 1).
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    pub low: Rgb,
    pub high: Rgb,
    pub frequency: f32,
    pub octaves: u32,
    pub seed: u32,
}

impl Noise {
    pub fn eval(&self, st: Vec2) -> Rgb {
        let n = fbm(st * self.frequency, self.octaves, self.seed);
        self.low + (self.high - self.low) * n
    }
}

/// Marble: veins along s, `frequency` of them per unit, displaced by fractal noise of amplitude
/// `turbulence` (the classic sin(s + turbulence) construction of Perlin 1985, "An Image
/// Synthesizer", section 5). The vein weight is (1 − |sin π(f·s + a·n)|)^sharpness.
#[derive(Clone, Copy, Debug)]
pub struct Marble {
    pub base: Rgb,
    pub vein: Rgb,
    pub frequency: f32,
    pub turbulence: f32,
    pub sharpness: f32,
    pub octaves: u32,
    pub seed: u32,
}

impl Marble {
    pub fn eval(&self, st: Vec2) -> Rgb {
        let n = fbm(st * 4.0, self.octaves, self.seed);
        let phase = std::f32::consts::PI * (self.frequency * st.x + self.turbulence * n);
        let w = (1.0 - phase.sin().abs())
            .clamp(0.0, 1.0)
            .powf(self.sharpness);
        self.base + (self.vein - self.base) * w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkerboard_parity_holds_across_negative_coordinates() {
        let c = Checkerboard {
            even: Rgb::BLACK,
            odd: Rgb::WHITE,
        };
        assert_eq!(c.eval(Vec2::new(0.5, 0.5)), Rgb::BLACK);
        assert_eq!(c.eval(Vec2::new(-0.5, 0.5)), Rgb::WHITE);
        assert_eq!(c.eval(Vec2::new(-0.5, -0.5)), Rgb::BLACK);
        assert_eq!(c.eval(Vec2::new(1.5, 0.5)), Rgb::WHITE);
    }

    #[test]
    fn marble_stays_between_its_colours_and_has_veins() {
        let m = Marble {
            base: Rgb::splat(0.9),
            vein: Rgb::splat(0.3),
            frequency: 6.0,
            turbulence: 2.0,
            sharpness: 8.0,
            octaves: 5,
            seed: 7,
        };
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for j in 0..200 {
            for i in 0..200 {
                let v = m.eval(Vec2::new(i as f32 / 200.0, j as f32 / 200.0)).r;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        assert!(lo >= 0.3 - 1e-6 && hi <= 0.9 + 1e-6, "{lo} {hi}");
        assert!(
            lo < 0.4 && hi > 0.85,
            "veins and base both appear: {lo} {hi}"
        );
    }
}
