//! Where on the object a method is wrong: its bias per channel over the whole object, over
//! 8×8-pixel blocks, and per region of the lighting (lit, terminator, far side), and a
//! false-colour image of its relative difference from the walk.
//!
//! Every figure is a bias, not an error: the noise of the method's two renders and of the
//! reference's two halves is estimated from their differences and subtracted (or shown as a
//! standard error), so a figure does not shrink or grow with the sample count.

use crate::color::Rgb;
use crate::image::Image;
use crate::math::Sampler;
use crate::scene::Scene;
use glam::Vec2;

/// A part of the object by the direct light its surface receives from the scene's dominant
/// light (the one that delivers most to the object): lit at ≥ 25% of the object's brightest,
/// the far side at ≤ 1% (facing away or shadowed), the terminator between.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Region {
    Lit,
    Terminator,
    FarSide,
}

impl Region {
    pub const ALL: [Region; 3] = [Region::Lit, Region::Terminator, Region::FarSide];
    pub fn name(self) -> &'static str {
        match self {
            Region::Lit => "lit",
            Region::Terminator => "terminator",
            Region::FarSide => "far side",
        }
    }
}

const LIT_FRACTION: f32 = 0.25;
const FAR_FRACTION: f32 = 0.01;
/// Light samples per pixel for the classification (delta lights take one).
const CLASSIFY_SAMPLES: u32 = 64;
/// The block size of the block bias.
pub const BLOCK: usize = 8;

#[derive(Clone, Debug, serde::Serialize)]
pub struct RegionBias {
    pub region: Region,
    pub pixels: usize,
    /// (mean of the method)/(mean of the walk) − 1 per channel over the region's pixels.
    pub bias: [f64; 3],
    pub stderr: [f64; 3],
}

/// A method's bias at its largest budget, from its two renders there.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MethodDetail {
    pub spp: u32,
    /// (object mean of the method)/(object mean of the walk) − 1 per channel.
    pub mean_bias: [f64; 3],
    pub mean_bias_stderr: [f64; 3],
    /// Bias-only relative RMSE of 8×8-pixel block means: √(Σ n_b(m_b − r_b)² − noise) over
    /// √(Σ n_b r_b²), over blocks b (n_b their object pixels) and channels, the noise part of
    /// the squared differences estimated from the render pairs and subtracted.
    pub block_bias: f64,
    pub regions: Vec<RegionBias>,
}

/// The region of each object pixel (None off the object), from its centre ray's first hit.
pub(super) fn classify(scene: &Scene, mask: &[bool], seed: u64) -> Vec<Option<Region>> {
    let (w, h) = (scene.film.width as usize, scene.film.height as usize);
    let lights = scene.lights.len();
    // Direct irradiance per pixel and light.
    let irradiance: Vec<Vec<f32>> = (0..w * h)
        .map(|i| {
            if !mask[i] {
                return Vec::new();
            }
            let ray = scene
                .camera
                .generate_ray(Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5));
            let Some(hit) = scene.intersect(&ray) else {
                return vec![0.0; lights];
            };
            let si = scene.surface(&hit);
            let n = if si.ns.dot(ray.dir) < 0.0 {
                si.ns
            } else {
                -si.ns
            };
            let mut rng = Sampler::for_pixel(seed, i as u64);
            (0..lights)
                .map(|l| {
                    let light = &scene.lights[l];
                    let mut sum = 0.0;
                    let mut taken = 0;
                    for _ in 0..CLASSIFY_SAMPLES {
                        taken += 1;
                        let Some(ls) = light.sample_li(si.offset_origin(n), rng.next_2d()) else {
                            continue;
                        };
                        let cos = ls.wi.dot(n);
                        if cos > 0.0 && ls.pdf > 0.0 {
                            let shadow = if ls.distance.is_finite() {
                                si.spawn_ray_to(si.p + ls.wi * ls.distance)
                            } else {
                                si.spawn_ray(ls.wi)
                            };
                            if !scene.occluded(&shadow) {
                                sum += ls.li.luminance() * cos / ls.pdf;
                            }
                        }
                        if ls.is_delta {
                            break;
                        }
                    }
                    sum / taken as f32
                })
                .collect()
        })
        .collect();
    let dominant = (0..lights).max_by(|&a, &b| {
        let total = |l: usize| irradiance.iter().filter_map(|e| e.get(l)).sum::<f32>();
        total(a).total_cmp(&total(b))
    });
    let Some(dominant) = dominant else {
        return mask.iter().map(|&m| m.then_some(Region::Lit)).collect();
    };
    let brightest = irradiance
        .iter()
        .filter_map(|e| e.get(dominant))
        .fold(0.0f32, |a, &b| a.max(b));
    irradiance
        .iter()
        .map(|e| {
            let v = *e.get(dominant)?;
            Some(if v >= LIT_FRACTION * brightest {
                Region::Lit
            } else if v <= FAR_FRACTION * brightest {
                Region::FarSide
            } else {
                Region::Terminator
            })
        })
        .collect()
}

/// Sums over `pixels` per channel: the method's mean (a + b)/2 and its variance, the
/// reference (r₁ + r₂)/2 and its variance, each variance from its pair's differences.
struct Sums {
    m: [f64; 3],
    m_var: [f64; 3],
    r: [f64; 3],
    r_var: [f64; 3],
}

fn sums(pixels: impl Iterator<Item = usize>, pair: [&Image; 2], reference: [&Image; 2]) -> Sums {
    let mut s = Sums {
        m: [0.0; 3],
        m_var: [0.0; 3],
        r: [0.0; 3],
        r_var: [0.0; 3],
    };
    for i in pixels {
        for c in 0..3 {
            let (a, b) = (pair[0].pixels[i][c] as f64, pair[1].pixels[i][c] as f64);
            let (r1, r2) = (
                reference[0].pixels[i][c] as f64,
                reference[1].pixels[i][c] as f64,
            );
            s.m[c] += 0.5 * (a + b);
            s.m_var[c] += 0.25 * (a - b) * (a - b);
            s.r[c] += 0.5 * (r1 + r2);
            s.r_var[c] += 0.25 * (r1 - r2) * (r1 - r2);
        }
    }
    s
}

/// m/r − 1 and its standard error (first order in both variances).
fn relative_bias(s: &Sums) -> ([f64; 3], [f64; 3]) {
    let mut bias = [0.0; 3];
    let mut err = [0.0; 3];
    for c in 0..3 {
        if s.r[c] > 0.0 {
            let q = s.m[c] / s.r[c];
            bias[c] = q - 1.0;
            err[c] =
                (s.m_var[c] / (s.r[c] * s.r[c]) + q * q * s.r_var[c] / (s.r[c] * s.r[c])).sqrt();
        }
    }
    (bias, err)
}

pub(super) fn detail(
    spp: u32,
    width: usize,
    regions: &[Option<Region>],
    pair: [&Image; 2],
    reference: [&Image; 2],
) -> MethodDetail {
    let object = || (0..regions.len()).filter(|&i| regions[i].is_some());
    let (mean_bias, mean_bias_stderr) = relative_bias(&sums(object(), pair, reference));
    // Block means (sums over the block's object pixels, divided by their count), so that a
    // block at the silhouette weighs by what it holds of the object.
    let height = regions.len() / width.max(1);
    let (mut bias_sq, mut norm) = (0.0, 0.0);
    for by in (0..height).step_by(BLOCK) {
        for bx in (0..width).step_by(BLOCK) {
            let block: Vec<usize> = (by..(by + BLOCK).min(height))
                .flat_map(|y| (bx..(bx + BLOCK).min(width)).map(move |x| y * width + x))
                .filter(|&i| regions[i].is_some())
                .collect();
            if block.is_empty() {
                continue;
            }
            let s = sums(block.iter().copied(), pair, reference);
            let n = block.len() as f64;
            for c in 0..3 {
                // n·(mean difference)² less its noise; n·(mean reference)².
                bias_sq += ((s.m[c] - s.r[c]).powi(2) - s.m_var[c] - s.r_var[c]) / n;
                norm += s.r[c] * s.r[c] / n;
            }
        }
    }
    let block_bias = if norm > 0.0 {
        (bias_sq / norm).max(0.0).sqrt()
    } else {
        0.0
    };
    let regions = Region::ALL
        .iter()
        .filter_map(|&region| {
            let pixels: Vec<usize> = (0..regions.len())
                .filter(|&i| regions[i] == Some(region))
                .collect();
            if pixels.is_empty() {
                return None;
            }
            let (bias, stderr) = relative_bias(&sums(pixels.iter().copied(), pair, reference));
            Some(RegionBias {
                region,
                pixels: pixels.len(),
                bias,
                stderr,
            })
        })
        .collect();
    MethodDetail {
        spp,
        mean_bias,
        mean_bias_stderr,
        block_bias,
        regions,
    }
}

/// Full scale of the difference image: ±25% relative to the walk.
pub const DIFFERENCE_FULL_SCALE: f64 = 0.25;

/// The method's relative difference from the walk per pixel, (m − r)/r of the channels'
/// mean, in a diverging map (red: brighter than the walk, blue: darker, white: equal, at
/// ±25% full scale); pixels off the object are mid grey.
pub(super) fn difference_image(
    width: usize,
    regions: &[Option<Region>],
    pair: [&Image; 2],
    reference: [&Image; 2],
) -> Image {
    let height = regions.len() / width.max(1);
    let mut out = Image::new(width, height);
    for (i, px) in out.pixels.iter_mut().enumerate() {
        if regions[i].is_none() {
            *px = Rgb::splat(0.2);
            continue;
        }
        let m = 0.5 * (pair[0].pixels[i].average() + pair[1].pixels[i].average()) as f64;
        let r = 0.5 * (reference[0].pixels[i].average() + reference[1].pixels[i].average()) as f64;
        let rel = if r > 0.0 { (m - r) / r } else { 0.0 };
        *px = crate::compare::diverging((rel / DIFFERENCE_FULL_SCALE) as f32);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_and_block_biases_are_the_planted_ones() {
        // A 16×16 object whose left half is lit and right half the far side; the method is
        // the reference times 1.1 on the lit half and 0.8 on the far side, with ± noise in its
        // two renders (and in the reference's halves) that cancels in every mean.
        let (w, h) = (16, 16);
        let regions: Vec<Option<Region>> = (0..w * h)
            .map(|i| {
                Some(if i % w < 8 {
                    Region::Lit
                } else {
                    Region::FarSide
                })
            })
            .collect();
        let mut images = [0, 1, 2, 3].map(|_| Image::new(w, h));
        for i in 0..w * h {
            let r = 1.0 + (i % 7) as f32 * 0.1;
            let f = if i % w < 8 { 1.1 } else { 0.8 };
            let e = if i % 2 == 0 { 0.05 } else { -0.05 };
            images[0].pixels[i] = Rgb::splat(r * f + e);
            images[1].pixels[i] = Rgb::splat(r * f - e);
            images[2].pixels[i] = Rgb::splat(r + e);
            images[3].pixels[i] = Rgb::splat(r - e);
        }
        let [a, b, r1, r2] = &images;
        let d = detail(64, w, &regions, [a, b], [r1, r2]);
        let lit = d.regions.iter().find(|x| x.region == Region::Lit).unwrap();
        let far = d
            .regions
            .iter()
            .find(|x| x.region == Region::FarSide)
            .unwrap();
        assert!((lit.bias[0] - 0.1).abs() < 1e-5, "{lit:?}");
        assert!((far.bias[0] + 0.2).abs() < 1e-5, "{far:?}");
        assert_eq!(lit.pixels + far.pixels, w * h);
        // Blocks are wholly lit or wholly far: the block bias is the RMS of (f − 1) weighted
        // by each block's Σ r². The ± noise cancels in each block's sum, so subtracting its
        // expected share lowers the figure, by under 2% here.
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..w * h {
            let r = 1.0 + (i % 7) as f64 * 0.1;
            let f = if i % w < 8 { 1.1 } else { 0.8 };
            num += (r * (f - 1.0)).powi(2);
            den += r * r;
        }
        let planted = (num / den).sqrt();
        assert!(
            (d.block_bias - planted).abs() < 2e-2 * planted,
            "{} against {planted}",
            d.block_bias
        );
        let mean = (0..w * h)
            .map(|i| {
                let r = 1.0 + (i % 7) as f64 * 0.1;
                r * if i % w < 8 { 1.1 } else { 0.8 }
            })
            .sum::<f64>()
            / (0..w * h).map(|i| 1.0 + (i % 7) as f64 * 0.1).sum::<f64>()
            - 1.0;
        assert!(
            (d.mean_bias[0] - mean).abs() < 1e-5,
            "{:?} against {mean}",
            d.mean_bias
        );
    }
}
