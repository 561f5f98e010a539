//! Making one object's textures: atlas, irradiance, blur, depth-map term (`super`).

pub use super::atlas::Failure;
use super::atlas::{ObjectAtlas, object_atlas};
pub use super::boundary::BoundaryTransmittance;
use super::transit::{SlabTransmittance, Transit};
use super::{Settings, SetupTimes, TextureSpaceMaps, dilate};
use crate::bsdf::Bsdf;
use crate::color::Rgb;
use crate::integrator::PathTracer;
use crate::math::Sampler;
use crate::profile::gaussians::GaussianSum;
use crate::scene::Scene;

use rayon::prelude::*;
use std::time::Instant;

/// Sample `s` of `n` of a texel's irradiance: the light choice stratified in 1D, the point on
/// the light and the direction each by the R2 lattice (Roberts 2018, "The Unreasonable
/// Effectiveness of Quasirandom Sequences": steps 1/φ₂ and 1/φ₂², φ₂ the plastic number), all
/// shifted by the texel's own random `rotation` (Cranley & Patterson 1976), so each texel's
/// estimate stays unbiased and texels stay independent.
fn stratified(s: u32, n: u32, rotation: [f32; 5]) -> [f32; 5] {
    const PLASTIC: f64 = 1.324_717_957_244_746;
    let k = s as f64;
    let (a1, a2) = (1.0 / PLASTIC, 1.0 / (PLASTIC * PLASTIC));
    let frac = |x: f64| (x - x.floor()) as f32;
    // The direction's lattice is offset by half a period from the light point's, so the two
    // are not the same points.
    [
        frac((k + 0.5) / n as f64 + rotation[0] as f64),
        frac(k * a1 + rotation[1] as f64),
        frac(k * a2 + rotation[2] as f64),
        frac((k + 0.5) * a1 + rotation[3] as f64),
        frac((k + 0.5) * a2 + rotation[4] as f64),
    ]
    .map(|x| x.min(1.0 - f32::EPSILON))
}

/// A profile that is a sum of Gaussians on shared variances already (the six-Gaussian skin
/// fit of d'Eon & Luebke, model = "gaussians"): used as it is, with no fit error.
fn own_gaussians(
    profile: &crate::profile::Profile,
) -> Option<[crate::profile::gaussians::GaussianFit; 3]> {
    let sum = |c: usize| match &profile.channels[c].model {
        crate::profile::Model::Gaussians(g) => Some(g.clone()),
        _ => None,
    };
    let sums = [sum(0)?, sum(1)?, sum(2)?];
    if sums
        .iter()
        .any(|g| g.variances_mm2 != sums[0].variances_mm2)
    {
        return None;
    }
    Some(sums.map(|sum| crate::profile::gaussians::GaussianFit {
        sum,
        relative_error: 0.0,
        total_error: 0.0,
    }))
}

/// Makes `object`'s textures with the scene as it is (its texture-space objects not yet
/// lit from inside), `boundary` its boundary BSDF.
pub fn build(
    scene: &Scene,
    object: u32,
    ss: &crate::bssrdf::Subsurface,
    boundary: &Bsdf,
    settings: &Settings,
    seed: u64,
) -> Result<TextureSpaceMaps, Failure> {
    let mut times = SetupTimes::default();
    let start = Instant::now();
    let ObjectAtlas {
        atlas,
        triangles,
        own_uvs,
        first_triangle,
        charts,
        density,
    } = object_atlas(scene, object, settings)?;
    // Texel samples name the object's k-th triangle: map back to the scene's.
    let texel_hit = |i: usize| {
        atlas.texels[i].map(|t| {
            scene.surface(&crate::accel::Hit {
                t: 0.0,
                triangle: triangles[t.triangle as usize],
                b1: t.bary[0],
                b2: t.bary[1],
            })
        })
    };
    times.atlas = start.elapsed().as_secs_f64();

    let transmittance = BoundaryTransmittance::new(boundary);
    let samples = settings.irradiance_samples.max(1);
    let (w, h) = (atlas.width, atlas.height);
    // Irradiance, rows in parallel, one random stream per texel.
    let start = Instant::now();
    let rows: Vec<(Vec<Rgb>, u64)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut tracer = PathTracer::new(scene);
            let row = (0..w)
                .map(|x| {
                    let i = y * w + x;
                    let Some(si) = texel_hit(i) else {
                        return Rgb::BLACK;
                    };
                    let mut sampler = Sampler::for_pixel(seed, i as u64);
                    let rotation: [f32; 5] = std::array::from_fn(|_| sampler.next_1d());
                    let mut sum = Rgb::BLACK;
                    for s in 0..samples {
                        let u = stratified(s, samples, rotation);
                        let e = tracer.texel_irradiance(&si, &transmittance, u, &mut sampler);
                        if e.is_valid_radiance() {
                            sum += e;
                        }
                    }
                    sum / samples as f32
                })
                .collect();
            (row, tracer.stats.rays())
        })
        .collect();
    let mut rays: u64 = rows.iter().map(|r| r.1).sum();
    let irradiance: Vec<Rgb> = rows.into_iter().flat_map(|r| r.0).collect();
    times.irradiance = start.elapsed().as_secs_f64();

    // The profile's Gaussians on shared variances (one blur each for all channels).
    let start = Instant::now();
    let ch = &ss.profile.channels;
    let fits = own_gaussians(&ss.profile).unwrap_or_else(|| {
        GaussianSum::fit_shared(
            [&ch[0].table, &ch[1].table, &ch[2].table],
            [
                ch[0].reflectance_scale,
                ch[1].reflectance_scale,
                ch[2].reflectance_scale,
            ],
        )
    });
    let variances = fits[0].sum.variances_mm2.clone();
    let weights = [0, 1, 2].map(|c| fits[c].sum.weights.clone());
    let mut exitance = vec![Rgb::BLACK; w * h];
    if settings.blurs() {
        // Each Gaussian from the irradiance directly, the wide ones on coarser levels.
        let pyramid = crate::texture::pyramid::Pyramid::new(
            crate::texture::blur::Grid::of(&atlas),
            irradiance.clone(),
            variances.last().copied().unwrap_or(0.0),
        );
        for (k, &v) in variances.iter().enumerate() {
            let current = pyramid.blur(v);
            let wk = Rgb::new(
                weights[0][k] as f32,
                weights[1][k] as f32,
                weights[2][k] as f32,
            );
            exitance
                .par_iter_mut()
                .zip(&current)
                .for_each(|(m, e)| *m += *e * wk);
        }
    } else {
        // The depth-map approximation alone: the light entering at a point leaves there.
        let rd = ss.total_reflectance();
        for (m, e) in exitance.iter_mut().zip(&irradiance) {
            *m = *e * rd;
        }
    }
    times.blur = start.elapsed().as_secs_f64();

    if settings.depth_map() {
        let start = Instant::now();
        let slab = Transit::of(ss).map(|t| SlabTransmittance::new(&t, ss.eta as f64));
        let tail = |d_mm: f64| -> [f64; 3] {
            match &slab {
                Some(s) => s.at(d_mm),
                // No medium to cross (a Gaussian-sum profile): its Gaussians at √(ρ² + d²)
                // integrated over the lateral offset ρ, Σₖ wₖe^{−d²/2vₖ} (d'Eon et al.'s
                // modified translucent shadow maps read their Gaussians this way).
                None => [0, 1, 2].map(|c| {
                    variances
                        .iter()
                        .zip(&weights[c])
                        .map(|(v, wk)| wk * (-d_mm * d_mm / (2.0 * v)).exp())
                        .sum()
                }),
            }
        };
        // Per row: the texels' transmitted light, the rays, and Σ luminance·d, Σ luminance.
        let rows: Vec<(Vec<Rgb>, u64, f64, f64)> = (0..h)
            .into_par_iter()
            .map(|y| {
                let mut tracer = PathTracer::new(scene);
                let (mut ld, mut l) = (0.0, 0.0);
                let row = (0..w)
                    .map(|x| {
                        let i = y * w + x;
                        let Some(si) = texel_hit(i) else {
                            return Rgb::BLACK;
                        };
                        let mut sampler = Sampler::for_pixel(seed ^ 0xd3e7, i as u64);
                        let mut sum = Rgb::BLACK;
                        for _ in 0..samples {
                            let (t, d) =
                                tracer.texel_transmission(&si, &transmittance, &tail, &mut sampler);
                            sum += t;
                            ld += t.luminance() as f64 * d;
                            l += t.luminance() as f64;
                        }
                        sum / samples as f32
                    })
                    .collect();
                (row, tracer.stats.rays(), ld, l)
            })
            .collect();
        rays += rows.iter().map(|r| r.1).sum::<u64>();
        let (ld, l) = rows.iter().fold((0.0, 0.0), |(a, b), r| (a + r.2, b + r.3));
        let transmitted: Vec<Rgb> = rows.into_iter().flat_map(|r| r.0).collect();
        // Light through a slab of thickness d spreads sideways over about d (the diffusion
        // Green's function's lateral deviation through a slab is of that order): the term is
        // blurred by a Gaussian of σ = d̄/2, d̄ the luminance-weighted mean thickness crossed,
        // which also averages the per-texel estimates' noise.
        let mean_d = if l > 0.0 { ld / l } else { 0.0 };
        let transmitted = crate::texture::pyramid::Pyramid::new(
            crate::texture::blur::Grid::of(&atlas),
            transmitted,
            0.25 * mean_d * mean_d,
        )
        .blur(0.25 * mean_d * mean_d);
        for (m, t) in exitance.iter_mut().zip(transmitted) {
            *m += t;
        }
        times.depth_map = start.elapsed().as_secs_f64();
    }

    let covered_mask: Vec<bool> = atlas.texels.iter().map(|t| t.is_some()).collect();
    let mut irradiance = irradiance;
    dilate(&mut exitance, &covered_mask, w, h, 4);
    dilate(&mut irradiance, &covered_mask, w, h, 4);
    Ok(TextureSpaceMaps {
        wrap: atlas.wrap,
        width: w,
        height: h,
        exitance,
        irradiance,
        covered: atlas.covered(),
        own_uvs,
        first_triangle,
        variances_mm2: variances.clone(),
        weights,
        fit_error: [0, 1, 2].map(|c| fits[c].relative_error),
        total_error: [0, 1, 2].map(|c| fits[c].total_error),
        charts,
        times,
        transmittance,
        rays,
        samples_per_texel: samples,
        effective_texels_per_mm: density,
    })
}
