//! Progressive rendering: a render interrupted by SIGINT keeps its finished passes in a valid
//! EXR with its sample count; `--resume` reaches the same bits as an uninterrupted render;
//! renders of two sample ranges merge into one render's film within the stated rounding bound;
//! the image does not depend on how samples were grouped into passes.

mod common;

use indicatif::ProgressBar;
use lucent::render::{Control, Film, Stop, render_film};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A translucent sphere (probe-sampled dipole) under a sky: every path kind the renderer has
/// in a few microseconds per sample.
fn scene(spp: u32) -> String {
    format!(
        r#"scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.5, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 35.0
[film]
width = 40
height = 30
spp = {spp}
[materials.marble]
type = "translucent"
preset = "marble"
[materials.floor]
type = "lambert"
albedo = [0.4, 0.4, 0.4]
[[objects]]
shape = "sphere"
subdivisions = 3
material = "marble"
[[objects]]
shape = "quad"
material = "floor"
translate = [0.0, -1.0, 0.0]
scale = 10.0
[[lights]]
type = "environment"
radiance = [1.0, 0.9, 0.8]
"#
    )
}

fn run(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let r = common::lucent_in(dir, args, Duration::from_secs(300));
    (r.code, r.stdout, r.stderr)
}

fn no_temporary_files(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".partial"), "left behind: {name}");
    }
}

#[test]
fn an_interrupted_render_keeps_its_passes_and_resumes_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let spp = 4000;
    std::fs::write(d.join("s.toml"), scene(spp)).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_lucent"))
        .args([
            "render",
            "s.toml",
            "-o",
            "cut.exr",
            "--checkpoint-seconds",
            "0.2",
        ])
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once the first checkpoint is on disk, so there are finished passes to keep.
    let start = Instant::now();
    while !d.join("cut.exr").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no checkpoint appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the render ended before a checkpoint"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let checkpoint = Film::read_exr(&d.join("cut.exr"), Some((40, 30))).unwrap();
    assert!(
        checkpoint.end > 0 && checkpoint.end < spp,
        "{}",
        checkpoint.end
    );
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "{stdout}");
    assert!(stdout.contains("interrupted"), "{stdout}");
    no_temporary_files(d);
    // The kept image: a valid EXR with the sample count in its header, at least the
    // checkpoint's samples, fewer than asked.
    let cut = Film::read_exr(&d.join("cut.exr"), Some((40, 30))).unwrap();
    assert!(
        cut.end >= checkpoint.end && cut.end < spp,
        "{} samples",
        cut.end
    );
    assert_eq!(cut.start, 0);
    let mean = lucent::image::read_exr(&d.join("cut.exr")).unwrap();
    assert!(mean.pixels.iter().all(|p| p.is_valid_radiance()));

    let (code, _, err) = run(d, &["render", "s.toml", "-o", "cut.exr", "--resume"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(d, &["render", "s.toml", "-o", "whole.exr"]);
    assert_eq!(code, 0, "{err}");
    let resumed = Film::read_exr(&d.join("cut.exr"), None).unwrap();
    let whole = Film::read_exr(&d.join("whole.exr"), None).unwrap();
    assert_eq!((resumed.start, resumed.end), (0, spp));
    assert!(
        resumed == whole,
        "the resumed film differs from the uninterrupted one"
    );
    no_temporary_files(d);
}

#[test]
fn a_time_limit_stops_cleanly_at_a_pass_boundary() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), scene(1_000_000)).unwrap();
    let (code, out, err) = run(
        dir.path(),
        &["render", "s.toml", "-o", "t.exr", "--time-limit", "1"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("stopped by the time limit"), "{out}");
    let film = Film::read_exr(&dir.path().join("t.exr"), None).unwrap();
    assert!(film.end > 0 && film.end < 1_000_000, "{}", film.end);
}

#[test]
fn resume_refuses_a_checkpoint_of_another_scene_or_seed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), scene(4)).unwrap();
    assert_eq!(run(d, &["render", "s.toml", "-o", "c.exr"]).0, 0);
    let (code, _, err) = run(
        d,
        &["render", "s.toml", "-o", "c.exr", "--resume", "--seed", "9"],
    );
    assert!(
        code != 0 && err.contains("seed") && err.contains("fix:"),
        "{err}"
    );
    std::fs::write(
        d.join("s.toml"),
        scene(4).replace("0.4, 0.4, 0.4", "0.5, 0.4, 0.4"),
    )
    .unwrap();
    let (code, _, err) = run(d, &["render", "s.toml", "-o", "c.exr", "--resume"]);
    assert!(code != 0 && err.contains("another scene"), "{err}");
}

#[test]
fn two_sample_ranges_merge_into_one_render_within_the_rounding_bound() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let spp = 96;
    std::fs::write(d.join("s.toml"), scene(spp)).unwrap();
    for (range, out) in [("0..40", "a.exr"), ("40..96", "b.exr")] {
        let (code, _, err) = run(d, &["render", "s.toml", "-o", out, "--spp-range", range]);
        assert_eq!(code, 0, "{err}");
    }
    let (code, _, err) = run(d, &["render", "s.toml", "-o", "whole.exr"]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = run(d, &["merge", "b.exr", "a.exr", "-o", "merged.exr"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("samples 0..96"), "{out}");
    let merged = Film::read_exr(&d.join("merged.exr"), None).unwrap();
    let whole = Film::read_exr(&d.join("whole.exr"), None).unwrap();
    assert_eq!((merged.start, merged.end), (0, spp));
    assert_eq!(merged.dropped, whole.dropped);
    // Film::merge's bound: the two summation orders differ by at most n·2⁻⁵³ of the sum
    // (non-negative terms), so an f32 mean moves by at most one ulp.
    let n = spp as f64;
    let (mut ulp_steps, mut bit_equal) = (0, 0);
    let (mi, wi) = (merged.image(), whole.image());
    for (i, (m, w)) in merged.sums.iter().zip(&whole.sums).enumerate() {
        for c in 0..3 {
            let bound = n * f64::EPSILON / 2.0 * w[c];
            assert!(
                (m[c] - w[c]).abs() <= bound,
                "pixel {i}: {} vs {}",
                m[c],
                w[c]
            );
            let (a, b) = (mi.pixels[i][c], wi.pixels[i][c]);
            let steps = (a.to_bits() as i64 - b.to_bits() as i64).abs();
            assert!(steps <= 1, "pixel {i}: {a} vs {b}");
            ulp_steps += steps;
            bit_equal += (steps == 0) as usize;
        }
    }
    eprintln!(
        "merge: {bit_equal} of {} means bit-equal, {ulp_steps} one-ulp steps",
        3 * merged.sums.len()
    );
    // Ranges that overlap, leave a gap or come from another seed are refused.
    let (code, _, err) = run(d, &["merge", "a.exr", "whole.exr", "-o", "bad.exr"]);
    assert!(code != 0 && err.contains("overlap"), "{err}");
}

#[test]
fn pass_sizes_and_thread_counts_do_not_change_a_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_from(dir.path(), &scene(24));
    let reference = common::render_with(&scene, 24, 3, 2);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut checkpoints = 0;
    let mut film = Film::new(40, 30, 3, 0, 0);
    let control = Control {
        // A checkpoint after every pass makes every pass one sample per pixel long.
        checkpoint_every: Some(Duration::ZERO),
        ..Control::default()
    };
    let (stats, stop) = pool
        .install(|| {
            render_film(
                &scene,
                &mut film,
                24,
                &control,
                &ProgressBar::hidden(),
                |f| {
                    checkpoints += 1;
                    assert!(f.end < 24);
                    Ok(())
                },
            )
        })
        .unwrap();
    assert_eq!(stop, Stop::Finished);
    assert!(
        stats.passes >= 12 && checkpoints >= 11,
        "{} passes",
        stats.passes
    );
    assert!(film.image() == reference, "passes changed the image");
}

/// A surface-only scene's paths are traced as a wavefront; its image has the bits of the same
/// paths traced one by one, whatever the passes and threads.
#[test]
fn a_wavefront_render_has_the_bits_of_a_path_by_path_render() {
    let scene = lucent::scene::load_scene(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/harness/surfaces.toml"
    )))
    .unwrap();
    assert!(scene.surface_only());
    let options = lucent::render::RenderOptions {
        spp: 6,
        seed: 5,
        sampler: scene.film.sampler,
    };
    let pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let path_by_path =
        pool(2).install(|| lucent::render::render_in_one_pass(&scene, options, false));
    let one_pass = pool(1).install(|| lucent::render::render_in_one_pass(&scene, options, true));
    // Passes of 1 and then 5 samples per pixel.
    let passes =
        pool(2).install(|| lucent::render::render(&scene, options, &ProgressBar::hidden()));
    assert!(passes.stats.passes > 1);
    assert_eq!(path_by_path.stats.trace, one_pass.stats.trace);
    assert_eq!(path_by_path.stats.trace, passes.stats.trace);
    assert!(
        path_by_path.image == one_pass.image,
        "the wavefront changed the image"
    );
    assert!(
        path_by_path.image == passes.image,
        "passes changed the wavefront's image"
    );
}
