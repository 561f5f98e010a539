//! Making one object's textures: atlas, irradiance, blur, depth-map term (`super`).

use super::{Settings, SetupTimes, TextureSpaceMaps, dilate};
use crate::bsdf::{Bsdf, LobeFlags, TransportMode};
use crate::color::Rgb;
use crate::integrator::PathTracer;
use crate::math::Sampler;
use crate::profile::gaussians::GaussianSum;
use crate::scene::Scene;
use crate::texture::atlas::Atlas;
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::time::Instant;

/// The fraction of light arriving from outside at cos θ that a boundary BSDF transmits inwards,
/// T(cos θ) = ∫ f_t |cos θi| dωi, tabulated once: by a 4096-point quadrature per node (a
/// stratified lobe choice with a 2D Fibonacci lattice for the microfacet normal), exact to
/// 1/4096 for a smooth dielectric, whose T is 1 − F.
#[derive(Clone, Debug)]
pub struct BoundaryTransmittance {
    nodes: Vec<f32>,
}

impl BoundaryTransmittance {
    const NODES: usize = 65;
    const POINTS: usize = 4096;

    pub fn new(boundary: &Bsdf) -> BoundaryTransmittance {
        let golden = 0.618_034_f64;
        let nodes = (0..Self::NODES)
            .map(|k| {
                let cos = (k as f32 / (Self::NODES - 1) as f32).max(1e-4);
                let wo = Vec3::new((1.0 - cos * cos).max(0.0).sqrt(), 0.0, cos);
                let mut sum = 0.0f64;
                for i in 0..Self::POINTS {
                    let u1 = (i as f32 + 0.5) / Self::POINTS as f32;
                    // The lattice in (u2, u3) is decorrelated from u1 by a prime stride.
                    let j = (i * 1543) % Self::POINTS;
                    let u2 = Vec2::new(
                        ((j as f64 + 0.5) / Self::POINTS as f64) as f32,
                        ((j as f64 * golden).fract()) as f32,
                    );
                    if let Some(s) = boundary.sample(wo, u1, u2, TransportMode::Importance)
                        && s.lobe.contains(LobeFlags::TRANSMISSION)
                        && s.wi_local.z < 0.0
                    {
                        let w = s.weight();
                        if w.is_valid_radiance() {
                            sum += w.average() as f64;
                        }
                    }
                }
                (sum / Self::POINTS as f64) as f32
            })
            .collect();
        BoundaryTransmittance { nodes }
    }

    /// T at `cos` (linear between nodes).
    #[inline]
    pub fn at(&self, cos: f32) -> f32 {
        let x = cos.clamp(0.0, 1.0) * (Self::NODES - 1) as f32;
        let i = (x as usize).min(Self::NODES - 2);
        let f = x - i as f32;
        self.nodes[i] * (1.0 - f) + self.nodes[i + 1] * f
    }
}

/// The light a slab of thickness d transmits of what enters it, ∫T(r)2πr dr: the multipole of
/// Donner & Jensen 2005 (their eq. 12 integrated in closed form) for the medium with the
/// boundary's index on both sides, tabulated at 128 thicknesses log-spaced from 1% of a mean
/// free path to 30 diffusion lengths (beyond, nothing crosses), its logarithm interpolated
/// linearly in d (T falls as e^{−σtr·d}). The depth-map term reads the thickness along the light's
/// direction as such a slab's: what a half-space profile's tail cannot say (it undercounts a
/// 1 mm leaf several times).
struct SlabTransmittance {
    log_d: [f64; 2],
    log_t: Vec<[f64; 3]>,
}

impl SlabTransmittance {
    const NODES: usize = 128;

    fn new(transit: &[Transit; 3], eta: f64) -> SlabTransmittance {
        let mfp = transit
            .iter()
            .map(|t| 1.0 / t.bulk.sigma_t_prime())
            .fold(f64::INFINITY, f64::min);
        let length = transit
            .iter()
            .map(|t| 1.0 / t.bulk.sigma_tr())
            .fold(0.0, f64::max);
        let log_d = [(0.01 * mfp).ln(), (30.0 * length.max(mfp)).ln()];
        let log_t = (0..Self::NODES)
            .map(|k| {
                let d =
                    (log_d[0] + (log_d[1] - log_d[0]) * k as f64 / (Self::NODES - 1) as f64).exp();
                [0, 1, 2].map(|ch| transit[ch].total_transmittance(d, eta).max(1e-300).ln())
            })
            .collect();
        SlabTransmittance { log_d, log_t }
    }

    fn at(&self, d_mm: f64) -> [f64; 3] {
        let x = (d_mm.max(1e-12).ln() - self.log_d[0]) / (self.log_d[1] - self.log_d[0])
            * (Self::NODES - 1) as f64;
        if x >= (Self::NODES - 1) as f64 {
            return [0.0; 3];
        }
        let i = (x.max(0.0) as usize).min(Self::NODES - 2);
        // Linear in d within the interval: ln T is close to linear in d (an exponential
        // decay), not in ln d.
        let node = |k: usize| {
            (self.log_d[0] + (self.log_d[1] - self.log_d[0]) * k as f64 / (Self::NODES - 1) as f64)
                .exp()
        };
        let (d0, d1) = (node(i), node(i + 1));
        let f = ((d_mm - d0) / (d1 - d0)).clamp(0.0, 1.0);
        [0, 1, 2].map(|c| (self.log_t[i][c] * (1.0 - f) + self.log_t[i + 1][c] * f).exp())
    }
}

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

/// What light crossing a thin part of the object crosses, per channel: the bulk medium over
/// the path's length, and for a layer stack its coats (every layer but the thickest, which is
/// the bulk: a coat of paint, an epidermis) on both sides of it, where the light enters and
/// where it leaves.
#[derive(Clone, Debug)]
struct Transit {
    coats: Vec<(crate::profile::Coefficients, f64)>,
    bulk: crate::profile::Coefficients,
}

impl Transit {
    fn of(ss: &crate::bssrdf::Subsurface) -> Option<[Transit; 3]> {
        if let Some(c) = ss.medium_per_mm {
            return Some(c.map(|bulk| Transit {
                coats: Vec::new(),
                bulk,
            }));
        }
        let one = |c: usize| match &ss.profile.channels[c].model {
            crate::profile::Model::Layered(m) => {
                let bulk = m
                    .layers
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.thickness_mm.total_cmp(&b.1.thickness_mm))?
                    .0;
                Some(Transit {
                    coats: m.layers[..bulk]
                        .iter()
                        .map(|l| (l.coefficients, l.thickness_mm))
                        .collect(),
                    bulk: m.layers[bulk].coefficients,
                })
            }
            _ => None,
        };
        Some([one(0)?, one(1)?, one(2)?])
    }

    /// Total transmittance of coats, bulk of `d_mm`, coats in reverse: each slab's multipole
    /// totals (the boundary's index outside, matched inside), combined by adding layers at
    /// zero frequency, T₁₂ = T₁T₂/(1 − R₁R₂), R₁₂ = R₁ + T₁²R₂/(1 − R₁R₂) (Donner & Jensen
    /// 2005, eqs. 15-16).
    fn total_transmittance(&self, d_mm: f64, eta: f64) -> f64 {
        let fdr = crate::profile::boundary::FdrMethod::EganHilgeman;
        let mut slabs: Vec<(crate::profile::Coefficients, f64)> = self.coats.clone();
        slabs.push((self.bulk, d_mm));
        slabs.extend(self.coats.iter().rev().copied());
        let last = slabs.len() - 1;
        let (mut r, mut t) = (0.0, 1.0);
        for (i, (c, thickness)) in slabs.iter().enumerate() {
            let above = if i == 0 { eta } else { 1.0 };
            let below = if i == last { eta } else { 1.0 };
            let m = crate::profile::multipole::Multipole::new(c, *thickness, above, below, fdr);
            let (r2, t2) = (m.total_reflectance(), m.total_transmittance());
            let denominator = 1.0 - r * r2;
            (r, t) = (r + t * t * r2 / denominator, t * t2 / denominator);
        }
        t
    }
}

/// Triangles of `object` with what the atlas reads: unindexed positions (scene units),
/// normals and mesh UVs.
struct ObjectMesh {
    triangles: Vec<u32>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<[u32; 3]>,
}

fn object_mesh(scene: &Scene, object: u32) -> ObjectMesh {
    let g = &scene.geometry;
    let triangles: Vec<u32> = (0..g.shading.len() as u32)
        .filter(|&t| g.shading[t as usize].object == object)
        .collect();
    let mut m = ObjectMesh {
        positions: Vec::with_capacity(3 * triangles.len()),
        normals: Vec::with_capacity(3 * triangles.len()),
        uvs: Vec::with_capacity(3 * triangles.len()),
        indices: Vec::with_capacity(triangles.len()),
        triangles,
    };
    for (k, &t) in m.triangles.iter().enumerate() {
        let s = &g.shading[t as usize];
        m.positions.extend(s.p);
        m.normals.extend(s.n);
        m.uvs.extend(s.uv);
        let b = 3 * k as u32;
        m.indices.push([b, b + 1, b + 2]);
    }
    m
}

/// Area-weighted mean of |∂P/∂u| and |∂P/∂v| in mm, and the total UV area.
fn uv_measure(m: &ObjectMesh, mm_per_unit: f64) -> ([f64; 2], f64) {
    let (mut du, mut dv, mut area, mut uv_area) = (0.0, 0.0, 0.0, 0.0);
    for tri in &m.indices {
        let [a, b, c] = tri.map(|i| i as usize);
        let (e1, e2) = (
            m.positions[b] - m.positions[a],
            m.positions[c] - m.positions[a],
        );
        let (d1, d2) = (m.uvs[b] - m.uvs[a], m.uvs[c] - m.uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        let a3 = 0.5 * e1.cross(e2).length() as f64;
        uv_area += 0.5 * det.abs() as f64;
        if det.abs() < 1e-12 {
            continue;
        }
        let dpdu = (e1 * d2.y - e2 * d1.y) / det;
        let dpdv = (e2 * d1.x - e1 * d2.x) / det;
        du += a3 * dpdu.length() as f64;
        dv += a3 * dpdv.length() as f64;
        area += a3;
    }
    if area > 0.0 {
        ([du / area * mm_per_unit, dv / area * mm_per_unit], uv_area)
    } else {
        ([0.0; 2], uv_area)
    }
}

/// The atlas size for `density` texels per mm (the default capped at
/// [`super::DEFAULT_MAX_TEXELS`]); an error if it exceeds the memory bound.
fn atlas_size(mean_mm: [f64; 2], settings: &Settings) -> Result<(usize, usize, f64), Failure> {
    let (mut w, mut h) = (mean_mm[0], mean_mm[1]);
    let density = match settings.texels_per_mm {
        Some(d) => d,
        None => {
            let d = super::DEFAULT_TEXELS_PER_MM;
            let texels = w * h * d * d;
            d * (super::DEFAULT_MAX_TEXELS as f64 / texels).sqrt().min(1.0)
        }
    };
    w *= density;
    h *= density;
    let bytes = w * h * super::BYTES_PER_TEXEL as f64;
    if !(bytes <= super::MAX_BYTES as f64) || w > 65536.0 || h > 65536.0 {
        return Err(Failure {
            problem: format!(
                "texels_per_mm = {density} makes a {w:.0}×{h:.0} atlas ({:.1} GB while it is made), more than the {} GB a texture-space object may take",
                bytes / 1e9,
                super::MAX_BYTES >> 30
            ),
            fix: "lower texels_per_mm (4 is the default; the profile's width sets what it needs)",
        });
    }
    Ok((
        (w.ceil() as usize).max(8),
        (h.ceil() as usize).max(8),
        density,
    ))
}

/// Why an object's textures cannot be made, and what to do.
#[derive(Debug)]
pub struct Failure {
    pub problem: String,
    pub fix: &'static str,
}

/// Makes `object`'s textures with the scene as it is (its texture-space objects not yet
/// lit from inside), `boundary` its boundary BSDF and `fits` the profile's shared Gaussians.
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
    let mm = scene.scale_mm_per_unit;
    let mut mesh = object_mesh(scene, object);
    if mesh.triangles.is_empty() {
        return Err(Failure {
            problem: "the object has no triangles".into(),
            fix: "give the object a mesh with triangles",
        });
    }
    let first_triangle = mesh.triangles[0];
    let (mut mean_mm, uv_area) = uv_measure(&mesh, mm);
    let mut own_uvs = None;
    let mut density = 0.0;
    let mut charts = None;
    let mut atlas = None;
    if uv_area > 1e-8 && mean_mm[0] > 0.0 {
        let (w, h, d) = atlas_size(mean_mm, settings)?;
        density = d;
        let a = Atlas::rasterize(
            &mesh.positions,
            &mesh.normals,
            &mesh.uvs,
            &mesh.indices,
            (w, h),
            mm,
        );
        if a.overlapping == 0 {
            atlas = Some(a);
        }
    }
    let atlas = match atlas {
        Some(a) => a,
        None => {
            // The mesh's UVs are missing or overlap: chart it here.
            let (uvs, n) = crate::texture::unwrap::unwrap(&mesh.positions, &mesh.indices, 0.004);
            mesh.uvs = uvs.iter().flatten().copied().collect();
            let measured = uv_measure(&mesh, mm);
            mean_mm = measured.0;
            let (w, h, d) = atlas_size(mean_mm, settings)?;
            density = d;
            let a = Atlas::rasterize(
                &mesh.positions,
                &mesh.normals,
                &mesh.uvs,
                &mesh.indices,
                (w, h),
                mm,
            );
            if a.overlapping > 0 {
                return Err(Failure {
                    problem: format!(
                        "its UVs are not a valid atlas and lucent's own charting folds ({} texels claimed twice)",
                        a.overlapping
                    ),
                    fix: "give the mesh a UV atlas without overlaps (Blender's Smart UV Project, or xatlas), or use method = \"probe\"",
                });
            }
            let last = *mesh.triangles.last().unwrap();
            let mut table = vec![[Vec2::ZERO; 3]; (last - first_triangle + 1) as usize];
            for (k, &t) in mesh.triangles.iter().enumerate() {
                table[(t - first_triangle) as usize] = uvs[k];
            }
            own_uvs = Some(table);
            charts = Some(n);
            a
        }
    };
    // Texel samples name the object's k-th triangle: map back to the scene's.
    let texel_hit = |i: usize| {
        atlas.texels[i].map(|t| {
            scene.surface(&crate::accel::Hit {
                t: 0.0,
                triangle: mesh.triangles[t.triangle as usize],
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::dielectric::SmoothDielectric;
    use crate::bsdf::fresnel::fresnel_dielectric;
    use crate::bsdf::ggx::GgxDielectric;
    use crate::bsdf::microfacet::Ggx;

    #[test]
    fn a_smooth_boundary_transmits_one_minus_fresnel() {
        let t = BoundaryTransmittance::new(&Bsdf::SmoothDielectric(SmoothDielectric { eta: 1.5 }));
        for cos in [1.0f32, 0.8, 0.5, 0.3] {
            // Nodes are 1/64 apart in cos; between them the interpolation of 1 − F is off by
            // its curvature, below 1e-3 down to cos = 0.3.
            let expected = 1.0 - fresnel_dielectric(cos, 1.5);
            assert!(
                (t.at(cos) - expected).abs() < 1e-3,
                "{cos}: {} vs {expected}",
                t.at(cos)
            );
        }
    }

    #[test]
    fn a_rough_boundarys_transmittance_matches_random_sampling() {
        // The quadrature against plain Monte Carlo over the same BSDF (independent random
        // numbers, 200k samples: standard error below 1e-3).
        let bsdf = Bsdf::GgxDielectric(GgxDielectric {
            distribution: Ggx::isotropic(0.4).into(),
            eta: 1.4,
            correlated: true,
        });
        let t = BoundaryTransmittance::new(&bsdf);
        let mut sampler = Sampler::for_pixel(7, 0);
        for cos in [1.0f32, 0.6, 0.25] {
            let wo = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let n = 200_000;
            let mut sum = 0.0f64;
            for _ in 0..n {
                if let Some(s) = bsdf.sample(
                    wo,
                    sampler.next_1d(),
                    sampler.next_2d(),
                    TransportMode::Importance,
                ) && s.lobe.contains(LobeFlags::TRANSMISSION)
                    && s.wi_local.z < 0.0
                {
                    sum += s.weight().average() as f64;
                }
            }
            let mc = sum / n as f64;
            assert!(
                (t.at(cos) as f64 - mc).abs() < 4e-3,
                "{cos}: {} vs {mc}",
                t.at(cos)
            );
        }
    }

    #[test]
    fn a_coated_slab_transmits_less_than_its_bulk() {
        // Adding a dense white coat on both sides lowers the transmittance. (Not monotonically
        // in the coat's thickness: a multipole of 1.5 mean free paths loses 22% of the light
        // that diffusion cannot follow, a thicker one less.)
        let bulk = crate::profile::Coefficients::from_reduced(0.01, 0.5, 0.0, 1.5);
        let paint = crate::profile::Coefficients::from_reduced(0.004, 30.0, 0.0, 1.5);
        let t = |coats: Vec<(crate::profile::Coefficients, f64)>| {
            Transit { coats, bulk }.total_transmittance(10.0, 1.5)
        };
        let bare = t(Vec::new());
        assert!(
            t(vec![(paint, 0.05)]) < 0.8 * bare,
            "{} vs {bare}",
            t(vec![(paint, 0.05)])
        );
    }

    #[test]
    fn the_slab_table_interpolates_the_multipole_within_two_thousandths() {
        let c =
            [0.01, 0.1, 0.5].map(|a| crate::profile::Coefficients::from_reduced(a, 2.0, 0.0, 1.3));
        let table = SlabTransmittance::new(
            &c.map(|bulk| Transit {
                coats: Vec::new(),
                bulk,
            }),
            1.3,
        );
        for d in [0.07, 0.55, 1.3, 4.1] {
            for ch in 0..3 {
                let direct = crate::profile::multipole::Multipole::new(
                    &c[ch],
                    d,
                    1.3,
                    1.3,
                    crate::profile::boundary::FdrMethod::EganHilgeman,
                )
                .total_transmittance();
                let got = table.at(d)[ch];
                assert!(
                    (got - direct).abs() <= 2e-3 * direct + 1e-9,
                    "d {d} channel {ch}: {got} vs {direct}"
                );
            }
        }
    }
}
