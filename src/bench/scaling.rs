//! Per-ray cost against mesh size (`lucent bench --scaling`): bare searches on icospheres from
//! 5,120 to 1.3 million triangles, and the renderer itself on scenes of those spheres.

use super::time_parallel;
use crate::accel::{Accel, Ray, TraversalCounts};
use crate::render::{RenderOptions, render};
use indicatif::ProgressBar;

/// One mesh size of `lucent bench --scaling`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScalingRow {
    pub triangles: usize,
    pub build_ms: f64,
    /// Camera rays framing the sphere (coherent).
    pub primary_ns_per_ray: f64,
    /// Rays from those hits in uniform random directions into the sphere (incoherent, as a
    /// random walk's or a refraction's).
    pub inner_ns_per_ray: f64,
    /// Nodes and triangles tested per ray (exact counts), camera rays and rays inside.
    pub primary_counts_per_ray: (f64, f64),
    pub inner_counts_per_ray: (f64, f64),
}

/// Per-ray cost against mesh size (issue 14's target: at most 2× from 10k to 1M triangles):
/// icospheres of each subdivision level, `rays` rays of each kind for every size, the best of
/// `repeats` passes, on the current rayon pool.
pub fn scaling(subdivisions: &[u32], rays: usize, repeats: usize) -> Vec<ScalingRow> {
    subdivisions
        .iter()
        .map(|&s| {
            let mesh = crate::geometry::Mesh::icosphere(s);
            let accel = Accel::build(&mesh.positions, &mesh.indices);
            let (primary, inner) = sphere_rays(&accel, rays);
            let best = |rays: &[Ray]| {
                (0..repeats.max(1))
                    .map(|_| time_parallel(rays, |r| accel.intersect(r).is_some()).0)
                    .min()
                    .unwrap_or_default()
                    .as_secs_f64()
                    * 1e9
                    / rays.len().max(1) as f64
                    * rayon::current_num_threads() as f64
            };
            let per_ray = |rays: &[Ray]| {
                let mut counts = TraversalCounts::default();
                for r in rays {
                    accel.intersect_counted(r, &mut counts);
                }
                let n = rays.len().max(1) as f64;
                (counts.nodes as f64 / n, counts.triangles as f64 / n)
            };
            ScalingRow {
                triangles: accel.triangle_count(),
                build_ms: accel.build_time.as_secs_f64() * 1e3,
                primary_ns_per_ray: best(&primary),
                inner_ns_per_ray: best(&inner),
                primary_counts_per_ray: per_ray(&primary),
                inner_counts_per_ray: per_ray(&inner),
            }
        })
        .collect()
}

/// About `rays` camera rays framing the unit sphere that `accel` holds (coherent), and from
/// their hits rays in uniform random directions into it (incoherent, as a random walk's or a
/// refraction's).
pub(super) fn sphere_rays(accel: &Accel, rays: usize) -> (Vec<Ray>, Vec<Ray>) {
    use crate::math::Sampler;
    use glam::Vec3;
    let side = (rays as f64).sqrt().ceil() as usize;
    let eye = Vec3::new(0.0, 0.0, 3.0);
    let primary: Vec<Ray> = (0..side * side)
        .map(|i| {
            let (x, y) = ((i % side) as f32, (i / side) as f32);
            let u = 2.4 * ((x + 0.5) / side as f32 - 0.5);
            let v = 2.4 * ((y + 0.5) / side as f32 - 0.5);
            Ray::new(eye, (Vec3::new(u, v, 0.0) - eye).normalize(), f32::INFINITY)
        })
        .collect();
    let inner = primary
        .iter()
        .enumerate()
        .filter_map(|(i, ray)| {
            let hit = accel.intersect(ray)?;
            let p = ray.at(hit.t);
            let n = p.normalize();
            let mut sampler = Sampler::for_pixel(7, i as u64);
            let z = 2.0 * sampler.next_1d() - 1.0;
            let phi = std::f32::consts::TAU * sampler.next_1d();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let mut d = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            if d.dot(n) > 0.0 {
                d = -d;
            }
            Some(Ray::new(p - n * 1e-4, d, f32::INFINITY))
        })
        .collect();
    (primary, inner)
}

/// The renderer's own cost on one scene at one tessellation of its sphere.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RendererScalingRow {
    pub scene: &'static str,
    pub triangles: usize,
    pub samples: u64,
    /// Rays the render traced (closest-hit and shadow; a walk's steps without a ray are not
    /// rays).
    pub rays: u64,
    /// Wall time × threads / rays, of the fastest of the passes.
    pub ns_per_ray: f64,
    /// Wall time × threads / samples, of the same pass.
    pub us_per_sample: f64,
}

/// The scenes the renderer is timed on, with `SUBDIVISIONS` for the sphere's level: a rough
/// glass sphere under a sky, path traced (camera rays, refractions into and out of the sphere,
/// rays inside it, shadow rays: what a render of a large mesh traces), and the harness's
/// marble sphere, walked.
fn renderer_scenes() -> [(&'static str, String); 2] {
    const GLASS: &str = r#"
scale_mm_per_unit = 100.0
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 30.0
[film]
width = 96
height = 96
spp = 8
[integrator]
max_depth = 8
[materials.glass]
type = "dielectric"
ior = 1.5
alpha = 0.2
[[objects]]
shape = "sphere"
material = "glass"
subdivisions = SUBDIVISIONS
[[lights]]
type = "environment"
radiance = [0.5, 0.5, 0.5]
"#;
    const MARBLE: &str = include_str!("../../scenes/harness/marble.toml");
    let marble = MARBLE.replacen(
        "material = \"marble\"\n",
        "material = \"marble\"\nsubdivisions = SUBDIVISIONS\n",
        1,
    );
    [
        ("rough glass, path traced", GLASS.to_string()),
        ("marble, random walk", marble),
    ]
}

/// Samples per pixel of each timed render.
const RENDERER_SPP: u32 = 8;

/// The renderer's per-ray and per-sample cost against the sphere's size, on each of
/// [`renderer_scenes`] at each subdivision level: the fastest of `repeats` renders, on the
/// current rayon pool. The bare rows of [`scaling`] are the searches' worst case (all rays
/// cold in cache, chords in random directions); these are what a render of the mesh costs.
pub fn renderer_scaling(
    subdivisions: &[u32],
    repeats: usize,
) -> crate::Result<Vec<RendererScalingRow>> {
    let mut rows = Vec::new();
    for (name, text) in renderer_scenes() {
        for &s in subdivisions {
            let text = text.replace("SUBDIVISIONS", &s.to_string());
            let path = std::path::Path::new("(lucent bench --scaling)");
            let desc = crate::scene::desc::SceneDesc::parse(&text, path)?;
            let scene = crate::scene::build::build_scene(&desc, path)?;
            let options = RenderOptions {
                spp: RENDERER_SPP,
                seed: scene.film.seed,
                sampler: scene.film.sampler,
            };
            let best = (0..repeats.max(1))
                .map(|_| render(&scene, options, &ProgressBar::hidden()).stats)
                .min_by(|a, b| a.wall_time.cmp(&b.wall_time))
                .expect("at least one render");
            let cpu_seconds = best.wall_time.as_secs_f64() * rayon::current_num_threads() as f64;
            let rays = best.trace.rays();
            rows.push(RendererScalingRow {
                scene: name,
                triangles: scene.accel.triangle_count(),
                samples: best.samples,
                rays,
                ns_per_ray: cpu_seconds * 1e9 / rays.max(1) as f64,
                us_per_sample: cpu_seconds * 1e6 / best.samples.max(1) as f64,
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The benchmark's scene texts stay valid scenes, and each render draws every sample of
    /// its film (96² and 48² pixels at 8 spp) on a sphere of 20·4ⁿ triangles (the marble scene,
    /// the harness's with the sphere's level written in, has its lamp's two more).
    #[test]
    fn renderer_scaling_renders_every_sample_of_each_scene() {
        let rows = renderer_scaling(&[1], 1).unwrap();
        let got: Vec<_> = rows.iter().map(|r| (r.triangles, r.samples)).collect();
        assert_eq!(got, [(80, 96 * 96 * 8), (82, 48 * 48 * 8)]);
        assert!(
            rows.iter()
                .all(|r| r.rays >= r.samples && r.ns_per_ray > 0.0)
        );
    }
}
