//! `lucent bench`: BVH build time, the bare closest-hit and shadow throughput of the BVH on the
//! renderer's own rays (recorded during a render), and the full renderer's rays per second.

use crate::accel::{Accel, BuildMethod, Ray, TraversalCounts};
use crate::integrator::RayObserver;
use crate::render::{RenderOptions, render, render_observed};
use crate::scene::Scene;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::time::{Duration, Instant};

#[derive(Default)]
struct RayRecorder {
    closest: Vec<Ray>,
    shadow: Vec<Ray>,
}

impl RayObserver for RayRecorder {
    fn closest(&mut self, ray: &Ray) {
        self.closest.push(*ray);
    }
    fn shadow(&mut self, ray: &Ray) {
        self.shadow.push(*ray);
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub triangles: usize,
    pub threads: usize,
    /// Median over the build repeats.
    pub bvh_build_ms: f64,
    pub spp: u32,
    pub render_seconds: f64,
    pub render_rays: u64,
    pub render_rays_per_second: f64,
    pub recorded_closest_rays: usize,
    pub recorded_shadow_rays: usize,
    pub bare_closest_rays_per_second: f64,
    pub bare_shadow_rays_per_second: f64,
    /// The recorded mix of closest and shadow rays traced with nothing else done.
    pub bare_mixed_rays_per_second: f64,
    /// Renderer throughput over bare throughput on the same mix (issue 14: ≥ 0.75).
    pub renderer_share_of_bare: f64,
    /// The same rays through obvhs's own traversal (`ray_traverse`, `ray_traverse_miss`) of
    /// the same tree, with the same triangle test: what lucent's traversal gains.
    pub obvhs_closest_rays_per_second: f64,
    pub obvhs_shadow_rays_per_second: f64,
    pub obvhs_mixed_rays_per_second: f64,
    pub renderer_share_of_bare_obvhs: f64,
    /// The alternative: obvhs's own (PLOC-built) CwBvh on the same closest-hit rays.
    pub ploc_build_ms: f64,
    pub ploc_closest_rays_per_second: f64,
}

/// Nanoseconds per call of `f` over `iterations` calls, its results kept alive so the work is
/// not optimized away.
pub fn time_per_call_ns(iterations: usize, mut f: impl FnMut(usize) -> f64) -> f64 {
    let start = Instant::now();
    let mut acc = 0.0;
    for i in 0..iterations {
        acc += f(i);
    }
    std::hint::black_box(acc);
    start.elapsed().as_secs_f64() * 1e9 / iterations as f64
}

fn time_parallel(rays: &[Ray], f: impl Fn(&Ray) -> bool + Sync) -> (Duration, usize) {
    let start = Instant::now();
    let hits = rays
        .par_chunks(4096)
        .map(|c| c.iter().filter(|r| f(r)).count())
        .sum();
    (start.elapsed(), hits)
}

/// The renderer's own closest-hit and shadow rays of one render.
fn record_rays(scene: &Scene, options: RenderOptions) -> (Vec<Ray>, Vec<Ray>) {
    let (_, recorders) =
        render_observed(scene, options, &ProgressBar::hidden(), RayRecorder::default);
    let closest = recorders
        .iter()
        .flat_map(|r| r.closest.iter().copied())
        .collect();
    let shadow = recorders
        .iter()
        .flat_map(|r| r.shadow.iter().copied())
        .collect();
    (closest, shadow)
}

/// Runs the benchmark on the current rayon pool. `repeats` timed passes of each measurement;
/// the best pass counts (the least disturbed by the rest of the machine).
pub fn run(scene: &Scene, spp: u32, repeats: usize) -> BenchReport {
    let repeats = repeats.max(1);
    let builds: Vec<f64> = (0..repeats.max(3))
        .map(|_| {
            Accel::build(&scene.geometry.positions, &scene.geometry.indices)
                .build_time
                .as_secs_f64()
                * 1e3
        })
        .collect();
    let options = RenderOptions {
        spp,
        seed: scene.film.seed,
        sampler: scene.film.sampler,
    };
    let hidden = ProgressBar::hidden();

    let (closest, shadow) = record_rays(scene, options);

    let mut best_render = f64::INFINITY;
    let mut render_rays = 0;
    let (mut best_closest, mut best_shadow) = (f64::INFINITY, f64::INFINITY);
    let (mut obvhs_closest, mut obvhs_shadow) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats {
        let out = render(scene, options, &hidden);
        best_render = best_render.min(out.stats.wall_time.as_secs_f64());
        render_rays = out.stats.trace.rays();
        let (t, _) = time_parallel(&closest, |r| scene.accel.intersect(r).is_some());
        best_closest = best_closest.min(t.as_secs_f64());
        let (t, _) = time_parallel(&shadow, |r| scene.accel.occluded(r));
        best_shadow = best_shadow.min(t.as_secs_f64());
        let (t, _) = time_parallel(&closest, |r| scene.accel.intersect_by_obvhs(r).is_some());
        obvhs_closest = obvhs_closest.min(t.as_secs_f64());
        let (t, _) = time_parallel(&shadow, |r| scene.accel.occluded_by_obvhs(r));
        obvhs_shadow = obvhs_shadow.min(t.as_secs_f64());
    }
    let (mut ploc_build, mut ploc_trace) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats {
        let ploc = Accel::build_with(
            &scene.geometry.positions,
            &scene.geometry.indices,
            BuildMethod::Ploc(obvhs::BvhBuildParams::medium_build()),
        );
        ploc_build = ploc_build.min(ploc.build_time.as_secs_f64());
        let (t, _) = time_parallel(&closest, |r| ploc.intersect_by_obvhs(r).is_some());
        ploc_trace = ploc_trace.min(t.as_secs_f64());
    }
    let render_rps = render_rays as f64 / best_render;
    let bare_mixed = (closest.len() + shadow.len()) as f64 / (best_closest + best_shadow);
    let obvhs_mixed = (closest.len() + shadow.len()) as f64 / (obvhs_closest + obvhs_shadow);
    BenchReport {
        triangles: scene.accel.triangle_count(),
        threads: rayon::current_num_threads(),
        bvh_build_ms: crate::stats::median(builds),
        spp,
        render_seconds: best_render,
        render_rays,
        render_rays_per_second: render_rps,
        recorded_closest_rays: closest.len(),
        recorded_shadow_rays: shadow.len(),
        bare_closest_rays_per_second: closest.len() as f64 / best_closest,
        bare_shadow_rays_per_second: shadow.len() as f64 / best_shadow,
        bare_mixed_rays_per_second: bare_mixed,
        renderer_share_of_bare: render_rps / bare_mixed,
        obvhs_closest_rays_per_second: closest.len() as f64 / obvhs_closest,
        obvhs_shadow_rays_per_second: shadow.len() as f64 / obvhs_shadow,
        obvhs_mixed_rays_per_second: obvhs_mixed,
        renderer_share_of_bare_obvhs: render_rps / obvhs_mixed,
        ploc_build_ms: ploc_build * 1e3,
        ploc_closest_rays_per_second: closest.len() as f64 / ploc_trace,
    }
}

/// One row of `lucent bench-translucent`: a scene rendered as it is and with every
/// translucent material replaced by an opaque Lambertian of the same total reflectance.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TranslucentRow {
    pub scene: String,
    pub translucent_ns_per_sample: f64,
    pub opaque_ns_per_sample: f64,
    pub ratio: f64,
    pub translucent_rays_per_second: f64,
    pub opaque_rays_per_second: f64,
}

/// Replaces the subsurface term of every translucent material with a Lambertian of albedo
/// equal to the profile's total reflectance (clamped to 1).
pub fn make_opaque(scene: &mut Scene) {
    for m in &mut scene.materials {
        if let Some(ss) = m.subsurface.take() {
            let rd = ss.total_reflectance().map(|v| v.clamp(0.0, 1.0));
            m.bsdf = Some(crate::bsdf::Bsdf::Lambert(crate::bsdf::Lambert {
                albedo: rd,
            }));
        }
    }
}

/// The fastest of `repeats` renders of `scene` at `spp`: (seconds, rays per second).
pub fn best_time(scene: &Scene, spp: u32, repeats: usize) -> (f64, f64) {
    let hidden = ProgressBar::hidden();
    let mut best = (f64::INFINITY, 0.0);
    for _ in 0..repeats.max(1) {
        let out = render(
            scene,
            RenderOptions {
                spp,
                seed: scene.film.seed,
                sampler: scene.film.sampler,
            },
            &hidden,
        );
        let t = out.stats.wall_time.as_secs_f64();
        if t < best.0 {
            best = (t, out.stats.rays_per_second());
        }
    }
    best
}

/// The scene at `path` as written, and the same scene with every texture replaced by its mean
/// (folded into the materials' numbers, so no lookup is left): what textures cost per sample.
pub fn textured_and_constant(path: &std::path::Path) -> crate::Result<(Scene, Scene)> {
    use crate::scene::desc::SceneDesc;
    let text = crate::scene::read_scene_text(path)?;
    let desc = SceneDesc::parse(&text, path)?;
    let mut constant = desc.clone();
    let mut loader = crate::scene::texture_load::TextureLoader::new(&desc, path);
    for (material, fields) in &desc.maps {
        for field in fields.keys() {
            if let Some(t) = loader.bound(material, field)? {
                let m = constant
                    .materials
                    .get_mut(material)
                    .expect("a mapped material");
                m.set_param(field, t.mean());
            }
        }
    }
    constant.maps.clear();
    Ok((
        crate::scene::build::build_scene(&desc, path)?,
        crate::scene::build::build_scene(&constant, path)?,
    ))
}

pub fn translucent_row(
    name: &str,
    translucent: &Scene,
    opaque: &Scene,
    spp: u32,
    repeats: usize,
) -> TranslucentRow {
    let time = |scene: &Scene| best_time(scene, spp, repeats);
    let samples = (translucent.film.width * translucent.film.height) as f64 * spp as f64;
    let (tt, tr) = time(translucent);
    let (to, or) = time(opaque);
    TranslucentRow {
        scene: name.to_string(),
        translucent_ns_per_sample: tt * 1e9 / samples,
        opaque_ns_per_sample: to * 1e9 / samples,
        ratio: tt / to,
        translucent_rays_per_second: tr,
        opaque_rays_per_second: or,
    }
}

/// The random walk on a translucent scene: every translucent material switched to
/// `model = "random-walk"` (homogeneous or layered interiors). Returns (ns per sample, walk steps per
/// second), or None if a material cannot be walked.
pub fn random_walk_timing(path: &std::path::Path, spp: u32) -> crate::Result<Option<(f64, f64)>> {
    use crate::scene::desc::{MaterialDesc, SceneDesc};
    let text = std::fs::read_to_string(path)
        .map_err(|e| crate::Error::io(path, "could not read the scene", e))?;
    let mut desc = SceneDesc::parse(&text, path)?;
    for m in desc.materials.values_mut() {
        if let MaterialDesc::Translucent { model, .. } = m {
            *model = crate::profile::ModelKind::RandomWalk;
        }
    }
    let scene = match crate::scene::build::build_scene(&desc, path) {
        Ok(s) => s,
        Err(_) => return Ok(None),
    };
    let out = render(
        &scene,
        RenderOptions {
            spp,
            seed: scene.film.seed,
            sampler: scene.film.sampler,
        },
        &ProgressBar::hidden(),
    );
    let samples = (scene.film.width * scene.film.height) as f64 * spp as f64;
    let t = out.stats.wall_time.as_secs_f64();
    Ok(Some((
        t * 1e9 / samples,
        out.stats.trace.walk_steps as f64 / t,
    )))
}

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
fn sphere_rays(accel: &Accel, rays: usize) -> (Vec<Ray>, Vec<Ray>) {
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

/// One tree of `lucent bench --builds`, measured on one set of rays.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BuildRow {
    pub method: String,
    /// The rays: the scene's recorded ones, or the sphere's rays inside.
    pub rays: String,
    pub triangles: usize,
    /// Median over the rounds.
    pub build_ms: f64,
    /// Best over the rounds.
    pub closest_rays_per_second: f64,
    pub shadow_rays_per_second: Option<f64>,
    /// Per closest-hit ray (exact counts, the same on every run).
    pub nodes_per_ray: f64,
    pub triangles_per_ray: f64,
}

/// The trees `lucent bench --builds` compares: lucent's default, its builder without and with
/// more reinsertion or smaller leaves, and obvhs's PLOC presets.
pub fn build_methods() -> Vec<(&'static str, BuildMethod)> {
    let sah = |reinsertion_batch_ratio, max_leaf_triangles| BuildMethod::BinnedSah {
        reinsertion_batch_ratio,
        max_leaf_triangles,
    };
    use obvhs::BvhBuildParams as P;
    vec![
        (
            "binned SAH, reinsertion 0.05 (default)",
            BuildMethod::DEFAULT,
        ),
        ("binned SAH, no reinsertion", sah(0.0, 3)),
        ("binned SAH, reinsertion 0.2", sah(0.2, 3)),
        ("binned SAH, reinsertion 1.0", sah(1.0, 3)),
        ("binned SAH, reinsertion 0.05, leaves <= 2", sah(0.05, 2)),
        ("PLOC fast", BuildMethod::Ploc(P::fast_build())),
        ("PLOC medium", BuildMethod::Ploc(P::medium_build())),
        ("PLOC slow (pre-split)", BuildMethod::Ploc(P::slow_build())),
        (
            "PLOC very slow (pre-split)",
            BuildMethod::Ploc(P::very_slow_build()),
        ),
    ]
}

/// Build time against traversal speed (issue 14: "build quality, measured traversal gain
/// against build time"): every tree of [`build_methods`] over `scene`'s triangles on the
/// renderer's recorded rays (`spp` samples), and over an icosphere of `sphere_subdivisions`
/// on rays inside it, traced by lucent's traversal. The trees take turns in each of `rounds`
/// rounds, so that the machine's drift falls on all alike.
pub fn builds(scene: &Scene, spp: u32, sphere_subdivisions: u32, rounds: usize) -> Vec<BuildRow> {
    let options = RenderOptions {
        spp,
        seed: scene.film.seed,
        sampler: scene.film.sampler,
    };
    let (closest, shadow) = record_rays(scene, options);
    let sphere = crate::geometry::Mesh::icosphere(sphere_subdivisions);
    let (_, inner) = sphere_rays(&Accel::build(&sphere.positions, &sphere.indices), 1 << 17);
    let sets = [
        (
            "scene",
            &scene.geometry.positions,
            &scene.geometry.indices,
            closest,
            shadow,
        ),
        (
            "sphere inside",
            &sphere.positions,
            &sphere.indices,
            inner,
            Vec::new(),
        ),
    ];
    let methods = build_methods();
    let mut rows = Vec::new();
    for (set, positions, indices, closest, shadow) in &sets {
        let mut builds = vec![Vec::new(); methods.len()];
        let mut best = vec![(f64::INFINITY, f64::INFINITY); methods.len()];
        let mut counts = vec![TraversalCounts::default(); methods.len()];
        for round in 0..rounds.max(1) {
            for (m, (_, method)) in methods.iter().enumerate() {
                let accel = Accel::build_with(positions, indices, *method);
                builds[m].push(accel.build_time.as_secs_f64() * 1e3);
                let (t, _) = time_parallel(closest, |r| accel.intersect(r).is_some());
                best[m].0 = best[m].0.min(t.as_secs_f64());
                if !shadow.is_empty() {
                    let (t, _) = time_parallel(shadow, |r| accel.occluded(r));
                    best[m].1 = best[m].1.min(t.as_secs_f64());
                }
                if round == 0 {
                    for r in closest {
                        accel.intersect_counted(r, &mut counts[m]);
                    }
                }
            }
        }
        for (m, (name, _)) in methods.iter().enumerate() {
            let n = closest.len().max(1) as f64;
            rows.push(BuildRow {
                method: name.to_string(),
                rays: set.to_string(),
                triangles: indices.len(),
                build_ms: crate::stats::median(std::mem::take(&mut builds[m])),
                closest_rays_per_second: closest.len() as f64 / best[m].0,
                shadow_rays_per_second: (!shadow.is_empty())
                    .then(|| shadow.len() as f64 / best[m].1),
                nodes_per_ray: counts[m].nodes as f64 / n,
                triangles_per_ray: counts[m].triangles as f64 / n,
            });
        }
    }
    rows
}
