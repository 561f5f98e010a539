//! Diffusion on finite objects: a sphere of marble as large as its diffusion length returns,
//! under uniform light, what the random walk inside it returns.

mod common;

use common::{render_with, scene_from};
use glam::Vec2;
use lucent::scene::Scene;

/// Jensen et al. 2001's marble in a sphere of radius 10 mm under a uniform white sky.
fn sky_sphere(model: &str, extra: &str) -> String {
    format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.0, 4.5]
target = [0.0, 0.0, 0.0]
fov_deg = 30.0
[film]
width = 32
height = 32
spp = 64
[integrator]
max_depth = 64
[materials.marble]
type = "translucent"
preset = "marble"
model = "{model}"
{extra}
[[objects]]
shape = "sphere"
material = "marble"
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#
    )
}

/// Per channel, the mean over the pixels whose centre sees the sphere, of two renders with
/// independent seeds, and its standard error from their per-pixel differences.
fn object_mean(scene: &Scene, spp: u32) -> [(f64, f64); 3] {
    let (w, h) = (scene.film.width as usize, scene.film.height as usize);
    let mask: Vec<bool> = (0..w * h)
        .map(|i| {
            let ray = scene
                .camera
                .generate_ray(Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5));
            scene.intersect(&ray).is_some()
        })
        .collect();
    let (a, b) = (render_with(scene, spp, 1, 2), render_with(scene, spp, 2, 2));
    let n = mask.iter().filter(|&&m| m).count() as f64;
    [0, 1, 2].map(|c| {
        let (mut sum, mut var) = (0.0, 0.0);
        for i in (0..w * h).filter(|&i| mask[i]) {
            let (x, y) = (a.pixels[i][c] as f64, b.pixels[i][c] as f64);
            sum += 0.5 * (x + y);
            var += 0.25 * (x - y) * (x - y);
        }
        (sum / n, var.sqrt() / n)
    })
}

#[test]
fn a_sphere_of_marble_under_uniform_light_returns_what_the_walk_returns() {
    // The walk is the truth (it agrees with Mitsuba 3 on this sphere). The half-space dipole
    // loses about 8% here, light that a half-space absorbs deep down and a 10 mm sphere lets
    // out; kept on the object and calibrated against walks inside it, diffusion plus single
    // scattering must come within 2% per channel (plus four standard errors).
    let dir = tempfile::tempdir().unwrap();
    let walk = object_mean(&scene_from(dir.path(), &sky_sphere("random-walk", "")), 256);
    let calibrated = object_mean(
        &scene_from(
            dir.path(),
            &sky_sphere("dipole", "single_scattering = true"),
        ),
        64,
    );
    let half_space = object_mean(
        &scene_from(
            dir.path(),
            &sky_sphere(
                "dipole",
                "single_scattering = true\nnormalization = \"half-space\"",
            ),
        ),
        64,
    );
    for c in 0..3 {
        let (w, w_err) = walk[c];
        let ratio = |(m, m_err): (f64, f64)| {
            (
                m / w - 1.0,
                ((m_err / w).powi(2) + (m * w_err / (w * w)).powi(2)).sqrt(),
            )
        };
        let (bias, err) = ratio(calibrated[c]);
        eprintln!(
            "channel {c}: walk {w:.4} ± {w_err:.4}; calibrated {bias:+.4} ± {err:.4}; half-space {:+.4}",
            ratio(half_space[c]).0
        );
        assert!(
            bias.abs() < 0.02 + 4.0 * err,
            "channel {c}: calibrated diffusion {bias:+.4} ± {err:.4} against the walk"
        );
        // The effect the calibration exists for must show without it.
        let (lost, lost_err) = ratio(half_space[c]);
        assert!(
            lost < -0.04 + 4.0 * lost_err,
            "channel {c}: the half-space profile lost only {lost:+.4}"
        );
    }
}

#[test]
fn a_conservative_dense_object_calibrates_within_its_event_budget() {
    // σa = 0, σs′ = 100/mm in a 20 mm sphere: a walk takes ~(2000 free paths)² events to
    // leave, so calibration must stop at its budget (15 M events, overrun by at most one
    // chunk of 16 points × 48 walks × 20,000 events) and count the walks it cut, not walk
    // for minutes.
    let dir = tempfile::tempdir().unwrap();
    let text = sky_sphere("dipole", "").replace(
        "preset = \"marble\"",
        "sigma_a = [0.0, 0.0, 0.0]\nsigma_s_prime = [100.0, 100.0, 100.0]\nior = 1.5",
    );
    let scene = scene_from(dir.path(), &text);
    let c = scene.reach[0]
        .as_ref()
        .and_then(|r| r.calibration.as_ref())
        .expect("a small homogeneous object is calibrated");
    assert!(
        c.steps <= 15_000_000 + 16 * 48 * 20_000,
        "{} events",
        c.steps
    );
    assert!(c.dropped > 0 && c.walks < 2048 * 16 * 3, "{c:?}");
}
