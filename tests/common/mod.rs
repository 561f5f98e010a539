//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod cli;

use indicatif::ProgressBar;
use lucent::image::Image;
use lucent::render::{RenderOptions, RenderOutput, render};
use lucent::scene::{Scene, load_scene};
use std::path::{Path, PathBuf};

/// Writes `text` as `name` in `dir` and returns its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

pub fn scene_from(dir: &Path, text: &str) -> Scene {
    let path = write(dir, "scene.toml", text);
    load_scene(&path).unwrap_or_else(|e| panic!("scene failed to load: {e}"))
}

pub fn render_with(scene: &Scene, spp: u32, seed: u64, threads: usize) -> Image {
    render_sampled(scene, spp, seed, threads, scene.film.sampler)
}

/// As `render_with`, with the samples drawn as `sampler` says whatever the scene states.
pub fn render_sampled(
    scene: &Scene,
    spp: u32,
    seed: u64,
    threads: usize,
    sampler: lucent::sampler::SamplerKind,
) -> Image {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        render(
            scene,
            RenderOptions { spp, seed, sampler },
            &ProgressBar::hidden(),
        )
        .image
    })
}

/// Compares a rendered region with expected values, at a tolerance derived from the render
/// itself: two independent renders (seeds 1 and 2) give, per pixel, a difference whose spread
/// estimates the noise of their mean. The relative noise is pooled over the pixels (the
/// estimators here have noise roughly proportional to the value), and each pixel's mean must
/// lie within 5 standard errors of the expected value; with a few thousand pixels, a Gaussian
/// tail beyond 5σ (p ≈ 6e-7 each) makes a false failure rarer than 1 in 100 runs.
/// The renders draw independent samples whatever the scene says: the per-pixel Gaussian bound
/// needs every pixel's error to be near Gaussian with the pooled spread, which scrambled Sobol
/// points do not give (their per-pixel variance differs from pixel to pixel by the integrand's
/// smoothness there, and their tails are heavier relative to it); the default sampler has its
/// own tests (`tests/analytic.rs`, the Sobol tests), against the mean over pixels.
/// Where the caller knows a pixel's own jitter spread (relative σ of one sample), that variance
/// is added to the pooled one for that pixel.
/// `model_tolerance` adds a relative allowance for what the expected value itself cannot
/// capture (stated by each caller).
pub fn assert_matches(
    scene: &Scene,
    spp: u32,
    pixels: &[(usize, usize, [f64; 3], f64)],
    model_tolerance: f64,
    what: &str,
) {
    assert!(
        pixels.len() >= 16,
        "{what}: too few pixels selected ({})",
        pixels.len()
    );
    let independent = lucent::sampler::SamplerKind::Independent;
    let a = render_sampled(scene, spp, 1, 2, independent);
    let b = render_sampled(scene, spp, 2, 2, independent);
    let mut rel_diff_sq = 0.0;
    let mut count = 0.0;
    for &(x, y, expected, _) in pixels {
        for c in 0..3 {
            let d = (a.get(x, y)[c] as f64 - b.get(x, y)[c] as f64) / expected[c];
            rel_diff_sq += d * d;
            count += 1.0;
        }
    }
    // Var(a − b) = 2σ²; the mean (a + b)/2 has σ/√2.
    let sigma_rel_of_mean = (rel_diff_sq / count / 2.0).sqrt() / 2f64.sqrt();
    let mut worst = 0.0f64;
    let mut sum_err = 0.0;
    for &(x, y, expected, jitter_sigma) in pixels {
        // Pixels where the integrand varies steeply across the footprint are noisier than the
        // pooled figure: add their own jitter variance over the 2·spp samples of the mean.
        let sigma = (sigma_rel_of_mean.powi(2) + jitter_sigma.powi(2) / (2.0 * spp as f64)).sqrt();
        let tolerance = 5.0 * sigma + model_tolerance;
        for c in 0..3 {
            let mean = 0.5 * (a.get(x, y)[c] as f64 + b.get(x, y)[c] as f64);
            let rel = (mean - expected[c]) / expected[c];
            sum_err += rel;
            worst = worst.max(rel.abs());
            assert!(
                rel.abs() <= tolerance,
                "{what}: pixel ({x}, {y}) channel {c}: {mean} against {} (relative error {rel:.2e}, tolerance {tolerance:.2e})",
                expected[c]
            );
        }
    }
    // The average error over all pixels must also vanish to within its own (much smaller)
    // standard error: this catches a small bias that single pixels would hide in their noise.
    let mean_err = sum_err / count;
    let mean_tolerance = 5.0 * sigma_rel_of_mean / count.sqrt() + model_tolerance;
    assert!(
        mean_err.abs() <= mean_tolerance,
        "{what}: mean relative error {mean_err:.2e} exceeds {mean_tolerance:.2e}"
    );
    eprintln!(
        "{what}: {} pixels, worst {worst:.2e}, mean {mean_err:.2e}, noise σ {sigma_rel_of_mean:.2e}",
        pixels.len()
    );
}

/// The mean of channel `c` over all pixels of an image whose pixels all see the same thing,
/// and the standard error of that mean (from the pixels' spread).
pub fn uniform_image_mean(image: &Image, c: usize) -> (f64, f64) {
    let values: Vec<f64> = image.pixels.iter().map(|p| p[c] as f64).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Every pixel of `image` sees a half-space of albedos `omega` (one per channel) head-on under
/// a unit sky: by reciprocity each channel's radiance is the plane albedo 1 − H(1)√(1 − ω)
/// (Chandrasekhar 1960), which the pixels' mean must match within 4 standard errors (plus
/// 1e-3 for what the geometry leaves of a true half-space).
pub fn assert_half_space_albedo(image: &Image, omega: [f64; 3]) {
    for c in 0..3 {
        let (mean, err) = uniform_image_mean(image, c);
        let exact = lucent::reference::chandrasekhar::plane_albedo(omega[c], 1.0);
        assert!(
            (mean - exact).abs() < 4.0 * err + 1e-3,
            "ω = {}: rendered {mean} ± {err}, exact {exact}",
            omega[c]
        );
    }
}

/// One render on the current thread pool, with its statistics.
pub fn render_stats(scene: &Scene, spp: u32, seed: u64) -> RenderOutput {
    render(
        scene,
        RenderOptions {
            spp,
            seed,
            sampler: scene.film.sampler,
        },
        &ProgressBar::hidden(),
    )
}

/// Runs the `lucent` binary with `args`: (exit code, stdout, stderr).
pub fn lucent(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lucent"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `lucent` with `args`, which must succeed, and parses what it prints as JSON.
pub fn lucent_json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = lucent(args);
    assert_eq!(code, 0, "lucent {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

/// What a run of the binary did.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `lucent args` in `cwd`, killing it (and failing) if it runs past `limit`: a test must
/// not hang where a command does.
/// Starts `lucent` with `args` in `cwd`, its output captured.
fn spawn_lucent(cwd: &Path, args: &[&str]) -> std::process::Child {
    use std::process::{Command, Stdio};
    Command::new(env!("CARGO_BIN_EXE_lucent"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for a started `lucent` and collects what it printed.
fn finish(child: std::process::Child) -> Run {
    let out = child.wait_with_output().unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `lucent` like [`lucent_in`], but bounds the CPU time it uses (user + system, read from
/// `/proc` while it runs), so the bound holds however busy the machine is with other tests;
/// the wall clock only guards against a hang, at ten times the bound.
pub fn lucent_in_cpu_bounded(cwd: &Path, args: &[&str], cpu_limit: std::time::Duration) -> Run {
    let mut child = spawn_lucent(cwd, args);
    // utime and stime, fields 14 and 15 of /proc/PID/stat, in USER_HZ (100 per second).
    let cpu_seconds = |pid: u32| -> Option<f64> {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        let fields: Vec<&str> = stat[stat.rfind(')')? + 2..].split(' ').collect();
        let ticks: f64 =
            fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
        Some(ticks / 100.0)
    };
    let start = std::time::Instant::now();
    let mut used = 0.0f64;
    while child.try_wait().unwrap().is_none() {
        used = cpu_seconds(child.id()).unwrap_or(used);
        if used > cpu_limit.as_secs_f64() || start.elapsed() > 10 * cpu_limit {
            let _ = child.kill();
            panic!(
                "lucent {args:?} ran past {cpu_limit:?} (CPU {used:.1} s, wall {:?})",
                start.elapsed()
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    finish(child)
}

pub fn lucent_in(cwd: &Path, args: &[&str], limit: std::time::Duration) -> Run {
    let mut child = spawn_lucent(cwd, args);
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("lucent {args:?} ran past {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    finish(child)
}

/// A scene file's opening: 10 mm per unit, a camera 4 units above the origin looking straight
/// down (image up along −z), a square film of `size` pixels, paths of at most 4 events.
pub fn looking_down(fov_deg: f32, size: u32, spp: u32) -> String {
    format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 4.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_deg = {fov_deg:?}
[film]
width = {size}
height = {size}
spp = {spp}
[integrator]
max_depth = 4
"#
    )
}
