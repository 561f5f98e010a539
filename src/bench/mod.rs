//! `lucent bench`: BVH build time, the bare closest-hit and shadow throughput of the BVH on the
//! renderer's own rays (recorded during a render), and the full renderer's rays per second;
//! and the other measurements, one module each: the per-ray cost against mesh size
//! (`scaling`), build quality against build time (`builds`), what translucency and
//! textures cost (`translucent`), and what tracing surface paths as a wavefront gains
//! (`wavefront`).

mod builds;
mod scaling;
mod translucent;
mod wavefront;

pub use builds::{BuildRow, build_methods, builds};
pub use scaling::{RendererScalingRow, ScalingRow, renderer_scaling, scaling};
pub use translucent::{
    TranslucentRow, best_time, make_opaque, random_walk_timing, textured_and_constant,
    translucent_row,
};
pub use wavefront::{WavefrontGain, wavefront_gain};

use crate::accel::{Accel, BuildMethod, Ray};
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
    /// Each repeat's render over its own bare obvhs searches (a render and the searches it is
    /// set against seconds apart, where this machine's speed drifts between minutes): their
    /// median, and the interval that holds it with at least 95% (from 6 repeats on).
    pub renderer_share_of_bare_obvhs_median: f64,
    pub renderer_share_of_bare_obvhs_interval: Option<crate::stats::MedianInterval>,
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
pub fn record_rays(scene: &Scene, options: RenderOptions) -> (Vec<Ray>, Vec<Ray>) {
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
    // Mixed throughput: both recorded ray sets over the time of both searches.
    let mixed = |closest_seconds: f64, shadow_seconds: f64| {
        (closest.len() + shadow.len()) as f64 / (closest_seconds + shadow_seconds)
    };
    let mut shares = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let out = render(scene, options, &hidden);
        let render_seconds = out.stats.wall_time.as_secs_f64();
        best_render = best_render.min(render_seconds);
        render_rays = out.stats.trace.rays();
        let (t, _) = time_parallel(&closest, |r| scene.accel.intersect(r).is_some());
        best_closest = best_closest.min(t.as_secs_f64());
        let (t, _) = time_parallel(&shadow, |r| scene.accel.occluded(r));
        best_shadow = best_shadow.min(t.as_secs_f64());
        let (t, _) = time_parallel(&closest, |r| scene.accel.intersect_by_obvhs(r).is_some());
        obvhs_closest = obvhs_closest.min(t.as_secs_f64());
        let (t_shadow, _) = time_parallel(&shadow, |r| scene.accel.occluded_by_obvhs(r));
        obvhs_shadow = obvhs_shadow.min(t_shadow.as_secs_f64());
        // Rays per second of the render over those of this repeat's obvhs searches.
        shares.push(
            render_rays as f64 / render_seconds / mixed(t.as_secs_f64(), t_shadow.as_secs_f64()),
        );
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
    let bare_mixed = mixed(best_closest, best_shadow);
    let obvhs_mixed = mixed(obvhs_closest, obvhs_shadow);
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
        renderer_share_of_bare_obvhs_interval: crate::stats::median_interval(
            shares.clone(),
            crate::stats::TIMING_CONFIDENCE,
        ),
        renderer_share_of_bare_obvhs_median: crate::stats::median(shares),
        ploc_build_ms: ploc_build * 1e3,
        ploc_closest_rays_per_second: closest.len() as f64 / ploc_trace,
    }
}
