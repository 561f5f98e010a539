//! The random numbers a sample draws. A render's sample draws its first [`QMC_PAIRS`] draws
//! (a number or a pair of numbers each) from Owen-scrambled Sobol points ([`sobol`]),
//! stratified over the samples of its pixel, and the rest from a PCG stream; or, with `[film] sampler =
//! "independent"`, all from the PCG stream. Either way sample `i` of a pixel draws the same
//! numbers whichever pass, process or machine renders it, so a render split into passes or
//! sample ranges is the same render, and the image does not depend on how pixels are spread
//! over threads.

pub mod sobol;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::Deserialize;

/// How a render's samples draw their random numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Scrambled Sobol points for the first dimensions (camera jitter, the first bounces'
    /// light and BSDF samples), then pseudo-random numbers.
    #[default]
    Sobol,
    /// Pseudo-random numbers only (as Mitsuba 3's `independent` sampler).
    Independent,
}

impl SamplerKind {
    pub fn from_name(name: &str) -> Option<SamplerKind> {
        [SamplerKind::Sobol, SamplerKind::Independent]
            .into_iter()
            .find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Sobol => "sobol",
            SamplerKind::Independent => "independent",
        }
    }
}

/// Draws a Sobol sample takes from scrambled points before it continues with the
/// pseudo-random stream, one dimension pair each: a 2D draw takes both coordinates of its
/// pair, a 1D draw the first. Eight cover the camera's jitter and about two bounces' light
/// choice, light point, lobe choice and direction. Later draws gain little from
/// stratification (a path that deep has diverged) and each scrambled point costs a few hashes
/// where a PCG draw costs one multiply.
pub const QMC_PAIRS: u32 = 8;

/// A pixel's scramble seeds for each Sobol dimension pair, the same for all its samples: the
/// index shuffles', the first coordinates' and the second coordinates' (each an array over the
/// pairs, as [`sobol::sample_all`] takes them).
#[derive(Clone, Copy, Debug)]
pub struct PixelScrambles {
    seeds: [[u32; QMC_PAIRS as usize]; 3],
}

impl PixelScrambles {
    /// The pixel's scrambles if its samples are Sobol ones (`None`: independent samples).
    pub fn for_kind(kind: SamplerKind, seed: u64, pixel_index: u64) -> Option<Self> {
        (kind == SamplerKind::Sobol).then(|| PixelScrambles::new(seed, pixel_index))
    }

    pub fn new(seed: u64, pixel_index: u64) -> Self {
        let pixel = (pixel_hash(seed ^ 0x50b0_1000, pixel_index) >> 32) as u32;
        let per_pair: [[u32; 3]; QMC_PAIRS as usize] =
            std::array::from_fn(|d| sobol::dimension_seeds(sobol::hash2(pixel, d as u32)));
        PixelScrambles {
            seeds: std::array::from_fn(|k| per_pair.map(|s| s[k])),
        }
    }
}

/// The scrambled-Sobol part of a sample's stream: every pair's point for the sample, computed
/// together when the sample starts.
#[derive(Clone, Copy, Debug)]
struct Qmc {
    /// Each pair's first coordinate (also its value when drawn alone) and second.
    x: [u32; QMC_PAIRS as usize],
    y: [u32; QMC_PAIRS as usize],
    /// The next pair to draw from.
    pair: u32,
}

/// A random stream, seeded from (scene seed, pixel index[, sample index]) alone.
pub struct Sampler {
    rng: Pcg32,
    qmc: Option<Qmc>,
}

/// SplitMix64's finalizer (Steele, Lea & Flood 2014): decorrelates neighbouring seeds.
fn splitmix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn pixel_hash(seed: u64, pixel_index: u64) -> u64 {
    splitmix64(seed ^ pixel_index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

impl Sampler {
    /// A pseudo-random stream for one pixel (or any other index).
    pub fn for_pixel(seed: u64, pixel_index: u64) -> Self {
        Sampler {
            rng: Pcg32::seed_from_u64(pixel_hash(seed, pixel_index)),
            qmc: None,
        }
    }

    /// The pseudo-random stream of one sample of one pixel.
    pub fn for_sample(seed: u64, pixel_index: u64, sample_index: u32) -> Self {
        let pixel = pixel_hash(seed, pixel_index);
        Sampler {
            rng: Pcg32::seed_from_u64(splitmix64(
                pixel ^ (sample_index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03),
            )),
            qmc: None,
        }
    }

    /// The stream of one sample of one pixel of a render, drawn as `kind` says. With
    /// `Independent` it is [`Sampler::for_sample`]'s stream; with `Sobol` its first
    /// [`QMC_PAIRS`] draws come from the pixel's scrambled Sobol points and the rest from that
    /// same stream.
    pub fn for_render_sample(
        kind: SamplerKind,
        seed: u64,
        pixel_index: u64,
        sample_index: u32,
    ) -> Self {
        let scrambles = PixelScrambles::for_kind(kind, seed, pixel_index);
        Sampler::for_render_sample_with(scrambles.as_ref(), seed, pixel_index, sample_index)
    }

    /// As [`Sampler::for_render_sample`], with the pixel's scrambles computed once for all its
    /// samples (`None`: independent samples).
    pub fn for_render_sample_with(
        scrambles: Option<&PixelScrambles>,
        seed: u64,
        pixel_index: u64,
        sample_index: u32,
    ) -> Self {
        let mut s = Sampler::for_sample(seed, pixel_index, sample_index);
        s.qmc = scrambles.map(|scrambles| {
            let (x, y) = sobol::sample_all(sample_index, &scrambles.seeds);
            Qmc { x, y, pair: 0 }
        });
        s
    }

    /// The next scrambled point, while the sample has any left.
    #[inline(always)]
    fn next_point(&mut self) -> Option<(u32, u32)> {
        let q = self.qmc.as_mut()?;
        let d = q.pair as usize;
        let point = (*q.x.get(d)?, q.y[d]);
        q.pair += 1;
        Some(point)
    }

    /// Uniform in [0, 1): 24 bits, exactly representable in f32.
    pub fn next_1d(&mut self) -> f32 {
        let x = match self.next_point() {
            Some((x, _)) => x,
            None => self.rng.next_u32(),
        };
        sobol::to_unit(x)
    }

    /// Two numbers uniform in [0, 1)²; within the Sobol draws, one stratified pair.
    pub fn next_2d(&mut self) -> glam::Vec2 {
        if let Some((x, y)) = self.next_point() {
            return glam::Vec2::new(sobol::to_unit(x), sobol::to_unit(y));
        }
        let x = self.next_1d();
        glam::Vec2::new(x, self.next_1d())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampler_is_in_unit_interval_and_reproducible() {
        for kind in [SamplerKind::Sobol, SamplerKind::Independent] {
            for sample in 0..64 {
                let mut a = Sampler::for_render_sample(kind, 7, 42, sample);
                let mut b = Sampler::for_render_sample(kind, 7, 42, sample);
                for i in 0..200 {
                    let (x, y) = if i % 3 == 0 {
                        let v = a.next_2d();
                        let w = b.next_2d();
                        assert_eq!(v.y.to_bits(), w.y.to_bits());
                        (v.x, w.x)
                    } else {
                        (a.next_1d(), b.next_1d())
                    };
                    assert!((0.0..1.0).contains(&x));
                    assert_eq!(x.to_bits(), y.to_bits());
                }
            }
        }
        let mut a = Sampler::for_pixel(7, 42);
        let mut b = Sampler::for_pixel(7, 42);
        for _ in 0..10_000 {
            let x = a.next_1d();
            assert!((0.0..1.0).contains(&x));
            assert_eq!(x.to_bits(), b.next_1d().to_bits());
        }
    }

    /// Each of a Sobol sample's first [`QMC_PAIRS`] draws, 1D or 2D in any order, takes its
    /// own scrambled pair (no two draws see the same sequence): over a pixel's first 256 samples every such draw's first number
    /// falls once in each 1/256 interval, and a 2D draw's pair is a (0, 8, 2)-net's points
    /// (checked here in its 16 × 16 cells).
    #[test]
    fn every_sobol_draw_takes_a_stratified_pair_of_its_own() {
        let n = 256u32;
        let draws: Vec<bool> = (0..QMC_PAIRS).map(|k| k % 3 != 1).collect(); // true: 2D
        let mut firsts = vec![Vec::new(); draws.len()];
        let mut cells = vec![Vec::new(); draws.len()];
        for sample in 0..n {
            let mut s = Sampler::for_render_sample(SamplerKind::Sobol, 5, 77, sample);
            for (k, &two) in draws.iter().enumerate() {
                let (x, y) = if two {
                    let v = s.next_2d();
                    (v.x, Some(v.y))
                } else {
                    (s.next_1d(), None)
                };
                firsts[k].push((x * n as f32) as u32);
                if let Some(y) = y {
                    cells[k].push(((x * 16.0) as u32, (y * 16.0) as u32));
                }
            }
        }
        // Distinct pairs: no two draws see the same sequence.
        for a in 0..draws.len() {
            for b in a + 1..draws.len() {
                assert_ne!(firsts[a], firsts[b], "draws {a} and {b} share a pair");
            }
        }
        for k in 0..draws.len() {
            firsts[k].sort();
            assert_eq!(firsts[k], (0..n).collect::<Vec<_>>(), "draw {k}");
            if draws[k] {
                cells[k].sort();
                cells[k].dedup();
                assert_eq!(cells[k].len(), 256, "draw {k}: a 16 x 16 cell twice");
            }
        }
    }

    #[test]
    fn independent_render_samples_are_the_plain_stream() {
        let mut a = Sampler::for_render_sample(SamplerKind::Independent, 3, 9, 5);
        let mut b = Sampler::for_sample(3, 9, 5);
        for _ in 0..100 {
            assert_eq!(a.next_1d().to_bits(), b.next_1d().to_bits());
        }
    }
}
