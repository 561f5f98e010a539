//! Renders a scene onto a [`Film`]: in passes of whole samples per pixel, tiles spread over
//! rayon's threads, each sample drawing from its own random stream (so the image is
//! bit-identical for a seed whatever the thread count, pass sizes or sample ranges), and a
//! guard that keeps NaN, Inf and negative samples off the film and counts them.
//!
//! A pass is committed whole or not at all: an interrupt, or a time limit that a pass overruns,
//! discards the pass under way, so the film always holds the same number of samples in every
//! pixel and can be continued exactly (`--resume`).

pub mod film;

pub use film::Film;

use crate::image::Image;
use crate::integrator::{PathTracer, RayObserver, TraceStats, Wavefront};
use crate::math::Sampler;
use crate::scene::Scene;
use glam::Vec2;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub const TILE_SIZE: u32 = 16;

/// Paths traced together in a surface-only scene's wavefront (whole pixels' samples: at least
/// one pixel's).
const WAVEFRONT_PATHS: usize = 256;

/// A pass aims at this long, so an interrupt loses at most about this much work and the
/// progress of checkpoints and time limits is fine-grained; shorter when checkpoints are more
/// frequent. Pass sizes change no pixel (each sample has its own stream).
const PASS_SECONDS: f64 = 2.0;

/// A pass has at most this many times the samples per pixel of the one before. The first
/// pass is one sample per pixel, to measure the time per sample; a pass's end waits for its
/// slowest tile, so fewer passes idle the threads less (a 256-spp render of the surface
/// harness scene: 4 passes instead of 9 with a growth of 2, 0.973 of the time on two threads
/// over 24 alternating rounds), while the cap keeps one short pass's noisy timing from
/// overshooting [`PASS_SECONDS`] by much.
const PASS_GROWTH: u32 = 8;

#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    pub spp: u32,
    pub seed: u64,
    /// How samples draw their random numbers (the scene's `film.sampler`, unless a caller
    /// needs the other: a test whose tolerance assumes independent samples).
    pub sampler: crate::sampler::SamplerKind,
}

impl RenderOptions {
    pub fn from_scene(scene: &Scene) -> Self {
        RenderOptions {
            spp: scene.film.spp,
            seed: scene.film.seed,
            sampler: scene.film.sampler,
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    pub trace: TraceStats,
    /// Samples committed to the film by this run.
    pub samples: u64,
    /// Samples whose radiance was NaN, infinite or negative, and so were not added.
    pub dropped_samples: u64,
    /// Passes committed.
    pub passes: u32,
    pub wall_time: Duration,
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        self.trace.rays() as f64 / self.wall_time.as_secs_f64().max(1e-9)
    }
    fn add(&mut self, other: &RenderStats) {
        self.trace.add(&other.trace);
        self.samples += other.samples;
        self.dropped_samples += other.dropped_samples;
    }
}

pub struct RenderOutput {
    pub image: Image,
    pub stats: RenderStats,
}

/// When a render should stop before its last sample.
#[derive(Clone, Copy, Default)]
pub struct Control<'a> {
    /// Set from outside (a signal handler) to stop at once; the pass under way is discarded.
    pub interrupt: Option<&'a AtomicBool>,
    /// Stop at the last pass boundary before this instant.
    pub deadline: Option<Instant>,
    /// Call the checkpoint callback after a pass when this long has passed since the last.
    pub checkpoint_every: Option<Duration>,
}

impl Control<'_> {
    fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }
    fn should_stop(&self) -> bool {
        self.interrupted() || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// Why [`render_film`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    Finished,
    Interrupted,
    TimeLimit,
}

/// Bytes a render of `width` × `height` needs, per pixel: the film's f64 sums (24), the pass
/// under way (24), the f32 image (12), the EXR's channels (36) and its encoder's copy (36),
/// the PNG's bytes (3).
pub fn memory_estimate_bytes(width: u32, height: u32) -> u64 {
    width as u64 * height as u64 * (24 + 24 + 12 + 36 + 36 + 3)
}

struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

fn tiles(width: u32, height: u32) -> Vec<Tile> {
    let mut out = Vec::new();
    for y0 in (0..height).step_by(TILE_SIZE as usize) {
        for x0 in (0..width).step_by(TILE_SIZE as usize) {
            out.push(Tile {
                x0,
                y0,
                x1: (x0 + TILE_SIZE).min(width),
                y1: (y0 + TILE_SIZE).min(height),
            });
        }
    }
    out
}

/// What a pass gives, per tile in tile order: the new sums, the observer and how long the
/// tile took (the next pass's order); and the pass's statistics.
struct PassResult<O> {
    sums: Vec<Vec<[f64; 3]>>,
    stats: RenderStats,
    observers: Vec<O>,
    tile_seconds: Vec<f64>,
}
/// One tile's new sums, statistics and observer; None if the pass was stopped.
type TileResult<O> = Option<(Vec<[f64; 3]>, RenderStats, O)>;

/// The tiles dearest first, by their time in the last pass: the threads take tiles in this
/// order as each finishes one, so a pass ends on a cheap tile rather than waiting for a dear
/// one (the longest-processing-time rule, Graham 1969, "Bounds on multiprocessing timing
/// anomalies").
fn dearest_first(tile_seconds: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..tile_seconds.len()).collect();
    order.sort_by(|&a, &b| tile_seconds[b].total_cmp(&tile_seconds[a]));
    order
}

/// One pass: samples `first..last` of every pixel, added to the film's sums in sample order.
/// Returns each tile's new sums, or None if `stop` fired (nothing is then changed). The threads
/// take the tiles in `order` (indices into `tiles`), each the next one left as it finishes one.
/// `wavefront` traces the paths of a surface-only scene as a [`Wavefront`] (the same bits as
/// path by path, faster).
#[allow(clippy::too_many_arguments)]
fn render_pass<O: RayObserver + Send>(
    scene: &Scene,
    film: &Film,
    tiles: &[Tile],
    order: &[usize],
    (first, last): (u32, u32),
    stop: &(dyn Fn() -> bool + Sync),
    progress: &ProgressBar,
    make_observer: &(dyn Fn() -> O + Sync),
    wavefront: bool,
) -> Option<PassResult<O>> {
    let width = film.width;
    let as_wavefront = wavefront && scene.surface_only();
    let render_tile = |tile: &Tile| -> TileResult<O> {
        let mut tracer = PathTracer::with_observer(scene, make_observer());
        let mut stats = RenderStats::default();
        let mut sums = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
        let pixels = (tile.y0..tile.y1).flat_map(|y| {
            (tile.x0..tile.x1).map(move |x| (x, y, y as u64 * width as u64 + x as u64))
        });
        // A pixel's samples of the pass: each one's camera ray and the sampler its path
        // goes on drawing from.
        let samples_of = |(x, y, pixel_index): (u32, u32, u64)| {
            let scrambles =
                crate::sampler::PixelScrambles::for_kind(film.sampler, film.seed, pixel_index);
            (first..last).map(move |s| {
                let mut sampler =
                    Sampler::for_render_sample_with(scrambles.as_ref(), film.seed, pixel_index, s);
                let jitter = sampler.next_2d();
                let film_point = Vec2::new(x as f32, y as f32) + jitter;
                (scene.camera.generate_ray(film_point), sampler)
            })
        };
        if as_wavefront {
            // Batches of whole pixels' samples, traced as a wavefront; each pixel's
            // samples are summed in order, as below.
            let pixels: Vec<_> = pixels.collect();
            let per_pixel = (last - first) as usize;
            let pixels_per_batch = (WAVEFRONT_PATHS / per_pixel).max(1);
            let mut wavefront = Wavefront::default();
            let mut radiance = Vec::new();
            for batch in pixels.chunks(pixels_per_batch) {
                if stop() {
                    return None;
                }
                let starts = batch.iter().flat_map(|&pixel| samples_of(pixel));
                wavefront.radiance(&mut tracer, starts, &mut radiance);
                for (&(_, _, pixel_index), samples) in batch.iter().zip(radiance.chunks(per_pixel))
                {
                    let mut sum = film.sums[pixel_index as usize];
                    for &l in samples {
                        accumulate(&mut sum, l, &mut stats);
                    }
                    sums.push(sum);
                }
            }
        } else {
            for pixel in pixels {
                if stop() {
                    return None;
                }
                let mut sum = film.sums[pixel.2 as usize];
                for (ray, mut sampler) in samples_of(pixel) {
                    let l = tracer.radiance(ray, &mut sampler);
                    accumulate(&mut sum, l, &mut stats);
                }
                sums.push(sum);
            }
        }
        stats.trace = tracer.stats;
        progress.inc(sums.len() as u64 * (last - first) as u64);
        Some((sums, stats, tracer.observer))
    };
    // One worker per thread, each taking the next tile of `order` until none is left.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: Vec<Vec<(usize, TileResult<O>, f64)>> = (0..rayon::current_num_threads())
        .into_par_iter()
        .map(|_| {
            let mut done = Vec::new();
            while let Some(&index) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                let start = Instant::now();
                let result = render_tile(&tiles[index]);
                let stopped = result.is_none();
                done.push((index, result, start.elapsed().as_secs_f64()));
                if stopped {
                    break;
                }
            }
            done
        })
        .collect();
    let mut done: Vec<_> = done.into_iter().flatten().collect();
    if done.len() < tiles.len() {
        return None; // stopped before every tile was taken
    }
    done.sort_unstable_by_key(|d| d.0);
    let mut pass = PassResult {
        sums: Vec::with_capacity(tiles.len()),
        stats: RenderStats::default(),
        observers: Vec::with_capacity(tiles.len()),
        tile_seconds: Vec::with_capacity(tiles.len()),
    };
    for (_, tile, seconds) in done {
        let (sums, tile_stats, observer) = tile?;
        pass.stats.add(&tile_stats);
        pass.sums.push(sums);
        pass.observers.push(observer);
        pass.tile_seconds.push(seconds);
    }
    Some(pass)
}

/// Adds a sample's radiance to its pixel's sum, or counts it dropped if it is not a finite,
/// non-negative radiance.
fn accumulate(sum: &mut [f64; 3], l: crate::color::Rgb, stats: &mut RenderStats) {
    stats.samples += 1;
    if l.is_valid_radiance() {
        sum[0] += l.r as f64;
        sum[1] += l.g as f64;
        sum[2] += l.b as f64;
    } else {
        stats.dropped_samples += 1;
    }
}

fn commit_pass(film: &mut Film, tiles: &[Tile], sums: Vec<Vec<[f64; 3]>>, last: u32) {
    for (tile, tile_sums) in tiles.iter().zip(sums) {
        let tile_width = (tile.x1 - tile.x0) as usize;
        for (i, s) in tile_sums.into_iter().enumerate() {
            let (x, y) = (
                tile.x0 as usize + i % tile_width,
                tile.y0 as usize + i / tile_width,
            );
            film.sums[y * film.width as usize + x] = s;
        }
    }
    film.end = last;
}

/// Renders samples `film.end..end` onto `film`, pass by pass, until done or `control` stops
/// it; `checkpoint` is called with the film after passes as `control.checkpoint_every` asks.
/// `progress` counts pixel samples.
pub fn render_film(
    scene: &Scene,
    film: &mut Film,
    end: u32,
    control: &Control,
    progress: &ProgressBar,
    mut checkpoint: impl FnMut(&Film) -> crate::Result<()>,
) -> crate::Result<(RenderStats, Stop)> {
    let start = Instant::now();
    let tiles = tiles(film.width, film.height);
    let pixels = film.width as u64 * film.height as u64;
    progress.set_length(pixels * end.saturating_sub(film.end) as u64);
    let stop = || control.should_stop();
    let target = control
        .checkpoint_every
        .map_or(PASS_SECONDS, |c| c.as_secs_f64().min(PASS_SECONDS));
    let mut stats = RenderStats::default();
    let mut pass_spp: u32 = 1;
    let mut seconds_per_spp: Option<f64> = None;
    let mut last_checkpoint = Instant::now();
    // The first pass takes the tiles in order; each later one dearest first.
    let mut tile_seconds = vec![0.0; tiles.len()];
    let outcome = loop {
        if film.end >= end {
            break Stop::Finished;
        }
        let mut n = pass_spp.min(end - film.end);
        if let (Some(deadline), Some(t)) = (control.deadline, seconds_per_spp) {
            let left = deadline
                .saturating_duration_since(Instant::now())
                .as_secs_f64();
            n = n.min((left / t) as u32);
            if n == 0 {
                break Stop::TimeLimit;
            }
        }
        let pass_start = Instant::now();
        let last = film.end + n;
        let order = dearest_first(&tile_seconds);
        let Some(pass) = render_pass(
            scene,
            film,
            &tiles,
            &order,
            (film.end, last),
            &stop,
            progress,
            &|| crate::integrator::NoObserver,
            true,
        ) else {
            break if control.interrupted() {
                Stop::Interrupted
            } else {
                Stop::TimeLimit
            };
        };
        commit_pass(film, &tiles, pass.sums, last);
        film.dropped += pass.stats.dropped_samples;
        stats.add(&pass.stats);
        tile_seconds = pass.tile_seconds;
        stats.passes += 1;
        let t = pass_start.elapsed().as_secs_f64().max(1e-6) / n as f64;
        seconds_per_spp = Some(t);
        pass_spp = ((target / t) as u32).clamp(1, n.saturating_mul(PASS_GROWTH));
        if control
            .checkpoint_every
            .is_some_and(|every| last_checkpoint.elapsed() >= every)
            && film.end < end
        {
            checkpoint(film)?;
            last_checkpoint = Instant::now();
        }
    };
    stats.wall_time = start.elapsed();
    Ok((stats, outcome))
}

/// Renders samples `0..options.spp` on the current rayon pool (wrap the call in
/// `ThreadPool::install` to choose the thread count). `progress` counts pixel samples.
pub fn render(scene: &Scene, options: RenderOptions, progress: &ProgressBar) -> RenderOutput {
    let mut film = Film::new(scene.film.width, scene.film.height, options.seed, 0, 0)
        .with_sampler(options.sampler);
    let (stats, _) = render_film(
        scene,
        &mut film,
        options.spp,
        &Control::default(),
        progress,
        |_| Ok(()),
    )
    .expect("a render without checkpoints cannot fail");
    RenderOutput {
        image: film.image(),
        stats,
    }
}

/// As [`render`] in one pass, as a wavefront where the scene is surface-only if `wavefront`,
/// path by path otherwise (the same image, bit for bit): what the wavefront gains is measured
/// with it (`lucent bench --wavefront`).
pub fn render_in_one_pass(scene: &Scene, options: RenderOptions, wavefront: bool) -> RenderOutput {
    one_pass(
        scene,
        options,
        &ProgressBar::hidden(),
        || crate::integrator::NoObserver,
        wavefront,
    )
    .0
}

/// As [`render`] in one pass, with a ray observer per tile; returns the observers in tile
/// order.
pub fn render_observed<O: RayObserver + Send>(
    scene: &Scene,
    options: RenderOptions,
    progress: &ProgressBar,
    make_observer: impl Fn() -> O + Sync,
) -> (RenderOutput, Vec<O>) {
    one_pass(scene, options, progress, make_observer, true)
}

/// Samples `0..options.spp` in one pass, as a wavefront where the scene allows it and
/// `wavefront` asks (see [`render_pass`]).
fn one_pass<O: RayObserver + Send>(
    scene: &Scene,
    options: RenderOptions,
    progress: &ProgressBar,
    make_observer: impl Fn() -> O + Sync,
    wavefront: bool,
) -> (RenderOutput, Vec<O>) {
    let start = Instant::now();
    let mut film = Film::new(scene.film.width, scene.film.height, options.seed, 0, 0)
        .with_sampler(options.sampler);
    let tiles = tiles(film.width, film.height);
    let order: Vec<usize> = (0..tiles.len()).collect();
    let pass = render_pass(
        scene,
        &film,
        &tiles,
        &order,
        (0, options.spp),
        &|| false,
        progress,
        &make_observer,
        wavefront,
    )
    .expect("a pass that is never stopped completes");
    commit_pass(&mut film, &tiles, pass.sums, options.spp);
    let (mut stats, observers) = (pass.stats, pass.observers);
    stats.passes = 1;
    stats.wall_time = start.elapsed();
    (
        RenderOutput {
            image: film.image(),
            stats,
        },
        observers,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiles go dearest first, every tile once, and equal times (the first pass's zeros) keep
    /// the tiles' own order.
    #[test]
    fn tiles_are_taken_dearest_first() {
        assert_eq!(dearest_first(&[0.0; 5]), vec![0, 1, 2, 3, 4]);
        let seconds = [0.2, 1.5, 0.2, 0.9, 3.0, 0.0];
        assert_eq!(dearest_first(&seconds), vec![4, 1, 3, 0, 2, 5]);
    }
}
