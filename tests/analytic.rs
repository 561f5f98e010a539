//! Scenes with closed-form answers: a white furnace, an albedo-ρ sphere under a constant sky, a
//! Lambertian plane under a point light, a directional light, a square area light and an
//! environment map.

mod common;

use common::{assert_matches, render_sampled, scene_from};
use glam::{Vec2, Vec3};
use lucent::scene::Scene;
use std::f64::consts::PI;

/// Per pixel: x, y, expected RGB, and the relative standard deviation of one sample that comes
/// from the pixel's own footprint (the box filter's jitter), where it is known.
type Expected = Vec<(usize, usize, [f64; 3], f64)>;

/// Pixels whose four corner rays all satisfy `inside` (for convex footprints, the whole pixel).
fn pixels_where(scene: &Scene, inside: impl Fn(Vec3, Vec3) -> bool) -> Vec<(usize, usize)> {
    let (w, h) = (scene.film.width as usize, scene.film.height as usize);
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let all = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .iter()
                .all(|(dx, dy)| {
                    let ray = scene
                        .camera
                        .generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy));
                    inside(ray.origin, ray.dir)
                });
            if all {
                out.push((x, y));
            }
        }
    }
    out
}

fn hits_sphere(o: Vec3, d: Vec3, center: Vec3, r: f32) -> bool {
    let oc = o - center;
    let b = oc.dot(d);
    b * b - (oc.length_squared() - r * r) > 0.0 && b < 0.0
}

fn sphere_scene(albedo: f32, sky: f32) -> String {
    format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.3, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 35.0
[film]
width = 64
height = 64
spp = 64
[integrator]
max_depth = 32
[materials.m]
type = "lambert"
albedo = [{albedo}, {albedo}, {albedo}]
[[objects]]
shape = "sphere"
material = "m"
[[lights]]
type = "environment"
radiance = [{sky}, {sky}, {sky}]
"#
    )
}

/// A convex Lambertian body under a constant sky sees only sky: L = ρ·L_sky on it, L_sky
/// around it. The icosphere is inscribed in the unit sphere (subdivision 5: radius ≥ 0.9995),
/// so pixels are chosen inside radius 0.98 and outside radius 1.02.
fn check_sphere_in_sky(albedo: f32, sky: f32, what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &sphere_scene(albedo, sky));
    let on: Expected = pixels_where(&scene, |o, d| hits_sphere(o, d, Vec3::ZERO, 0.98))
        .into_iter()
        .map(|(x, y)| (x, y, [(albedo * sky) as f64; 3], 0.0))
        .collect();
    let off: Expected = pixels_where(&scene, |o, d| !hits_sphere(o, d, Vec3::ZERO, 1.02))
        .into_iter()
        .map(|(x, y)| (x, y, [sky as f64; 3], 0.0))
        .collect();
    assert!(on.len() > 1000 && off.len() > 1000);
    assert_matches(&scene, 64, &on, 1e-5, &format!("{what}, on the sphere"));
    // Escaping camera rays see the sky exactly: no noise, f32 rounding only.
    assert_matches(&scene, 1, &off, 1e-6, &format!("{what}, background"));
}

#[test]
fn white_furnace_sphere_returns_the_sky_radiance() {
    check_sphere_in_sky(1.0, 0.5, "furnace");
}

#[test]
fn albedo_sphere_under_constant_sky_is_albedo_times_sky() {
    check_sphere_in_sky(0.4, 2.0, "albedo 0.4");
}

const FLOOR_ALBEDO: [f64; 3] = [0.8, 0.5, 0.25];

/// A floor (albedo FLOOR_ALBEDO, y = 0) seen from the side, plus `extra` TOML.
fn plane_scene(extra: &str) -> String {
    format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.8, 3.0]
target = [0.0, 0.0, 0.0]
fov_deg = 40.0
[film]
width = 64
height = 48
spp = 64
[materials.floor]
type = "lambert"
albedo = [0.8, 0.5, 0.25]
[[objects]]
shape = "quad"
material = "floor"
scale = 40.0
{extra}
"#
    )
}

/// Expected floor pixels: ρ times the average over the pixel footprint (16×16 grid: the box
/// filter's pixel integral computed a second way) of `radiance_per_albedo` at the floor point.
/// Only pixels whose footprint lies entirely in `select` are kept.
fn floor_pixels(
    scene: &Scene,
    select: impl Fn(Vec3) -> bool,
    radiance_per_albedo: impl Fn(Vec3) -> f64,
) -> Expected {
    let floor_point = |x: f32, y: f32| {
        let ray = scene.camera.generate_ray(Vec2::new(x, y));
        let t = -ray.origin.y / ray.dir.y;
        (t > 0.0).then(|| ray.at(t))
    };
    pixels_where(scene, |o, d| {
        let t = -o.y / d.y;
        t > 0.0 && select(o + d * t)
    })
    .into_iter()
    .map(|(x, y)| {
        let n = 16;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for j in 0..n {
            for i in 0..n {
                let p = floor_point(
                    x as f32 + (i as f32 + 0.5) / n as f32,
                    y as f32 + (j as f32 + 0.5) / n as f32,
                )
                .unwrap();
                let v = radiance_per_albedo(p);
                sum += v;
                sum_sq += v * v;
            }
        }
        let l = sum / (n * n) as f64;
        let jitter_sigma = (sum_sq / (n * n) as f64 - l * l).max(0.0).sqrt() / l;
        (x, y, FLOOR_ALBEDO.map(|rho| rho * l), jitter_sigma)
    })
    .collect()
}

#[test]
fn point_light_over_lambertian_plane_is_e_rho_over_pi() {
    let (lp, intensity) = (Vec3::new(0.3, 1.0, -0.2), 2.0);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene(&format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = [{intensity}, {intensity}, {intensity}]",
            lp.x, lp.y, lp.z
        )),
    );
    // L = (ρ/π)·E with E = I·cos θ/d² = I·h/d³.
    let pixels = floor_pixels(
        &scene,
        |p| p.x.abs() < 1.5 && p.z.abs() < 1.5,
        |p| {
            let d = (lp - p).length() as f64;
            intensity * lp.y as f64 / (d * d * d) / PI
        },
    );
    // The 16×16 midpoint rule on a smooth function within a pixel: error well under 1e-4.
    assert_matches(&scene, 64, &pixels, 1e-4, "point light");
}

#[test]
fn directional_light_on_lambertian_plane_is_e_cos_rho_over_pi() {
    let (d, e) = (Vec3::new(-0.3, -1.0, -0.2), 1.5);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene(&format!(
            "[[lights]]\ntype = \"directional\"\ndirection = [{}, {}, {}]\nirradiance = [{e}, {e}, {e}]",
            d.x, d.y, d.z
        )),
    );
    let cos = (-d.normalize()).y as f64;
    let pixels = floor_pixels(
        &scene,
        |p| p.x.abs() < 1.5 && p.z.abs() < 1.5,
        |_| e * cos / PI,
    );
    // Deterministic estimator (one delta light, nothing else): f32 rounding only.
    assert_matches(&scene, 4, &pixels, 1e-5, "directional light");
}

/// View factor from a differential area to a parallel rectangle with one corner above it
/// (Howell, "A Catalog of Radiation Heat Transfer Configuration Factors", B-3), with A and B
/// the rectangle's sides over its height. Odd in A and B, so a rectangle anywhere is a signed
/// sum of four such corners.
fn corner_view_factor(a: f64, b: f64) -> f64 {
    let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
    (a / sa * (b / sa).atan() + b / sb * (a / sb).atan()) / (2.0 * PI)
}

#[test]
fn square_area_light_over_plane_matches_view_factor() {
    // Emitter: the quad [-0.5, 0.5]² at height c, facing down, radiance le (one-sided).
    let (c, half, le) = (1.0f64, 0.5f64, 3.0f64);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene(&format!(
            "[materials.lamp]\ntype = \"emitter\"\nradiance = [{le}, {le}, {le}]\n[[objects]]\nshape = \"quad\"\nmaterial = \"lamp\"\ntranslate = [0.0, {c}, 0.0]\nrotate_deg = [180.0, 0.0, 0.0]"
        )),
    );
    // Outgoing radiance per unit albedo: (1/π)·E = (1/π)·π·Le·F = Le·F.
    let radiance = |p: Vec3| {
        let (x1, x2) = ((-half - p.x as f64) / c, (half - p.x as f64) / c);
        let (z1, z2) = ((-half - p.z as f64) / c, (half - p.z as f64) / c);
        let f =
            corner_view_factor(x2, z2) - corner_view_factor(x1, z2) - corner_view_factor(x2, z1)
                + corner_view_factor(x1, z1);
        le * f
    };
    let pixels = floor_pixels(&scene, |p| p.x.abs() < 1.2 && p.z.abs() < 1.2, radiance);
    assert_matches(&scene, 128, &pixels, 1e-4, "square area light");
}

/// A floor under a 16×8 environment map with distinct texels (one bright), rotated 20°, and the
/// floor pixels' expected radiance. The map stays alive with the scene's folder.
fn environment_plane() -> (tempfile::TempDir, Scene, Expected) {
    // A 16×8 map with distinct texels; the plane's outgoing radiance is
    // (ρ/π)·Σ L_texel ∫_texel cos θ dω, with ∫ cos θ sin θ dθ dφ = Δφ·(sin²θ₁ − sin²θ₀)/2 for
    // texel rows above the horizon (8 rows put a row boundary exactly on it).
    let (w, h) = (16usize, 8usize);
    let texel = |x: usize, y: usize| {
        [0.2 + (x * 3 % 7) as f32 * 0.3, 0.5 + (y % 3) as f32, 0.3]
            .map(|v| if x == 5 && y == 1 { 3.0 } else { v })
    };
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("sky.exr");
    exr::prelude::write_rgb_file(&map, w, h, |x, y| {
        let t = texel(x, y);
        (t[0], t[1], t[2])
    })
    .unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene("[[lights]]\ntype = \"environment\"\nmap = \"sky.exr\"\nrotate_y_deg = 20.0"),
    );
    let mut irradiance = [0.0f64; 3];
    let dphi = 2.0 * PI / w as f64;
    for y in 0..h / 2 {
        let (t0, t1) = (PI * y as f64 / h as f64, PI * (y + 1) as f64 / h as f64);
        let band = dphi * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        for x in 0..w {
            let t = texel(x, y);
            for c in 0..3 {
                irradiance[c] += t[c] as f64 * band;
            }
        }
    }
    let expected: Expected = pixels_where(&scene, |o, d| {
        let t = -o.y / d.y;
        let p = o + d * t;
        t > 0.0 && p.x.abs() < 1.5 && p.z.abs() < 1.5
    })
    .into_iter()
    .map(|(x, y)| {
        (
            x,
            y,
            [0, 1, 2].map(|c| FLOOR_ALBEDO[c] * irradiance[c] / PI),
            0.0,
        )
    })
    .collect();
    (dir, scene, expected)
}

#[test]
fn environment_map_over_plane_matches_texel_integral() {
    let (_dir, scene, expected) = environment_plane();
    // Luminance-based map sampling leaves the blue channel's estimator heavy-tailed; at 256 spp
    // a pixel mean still fell 5.4σ out for one choice of streams, 1024 spp makes the means
    // Gaussian enough for the 5σ bound.
    assert_matches(&scene, 1024, &expected, 1e-5, "environment map");
}

/// The default sampler (scrambled Sobol points for the first dimensions) on the same scene:
/// unbiased, since the mean over the floor pixels (independent of each other: each pixel has
/// its own scramble) matches the texel integral within 5 standard errors of that mean, the
/// error estimated from the pixels' spread; and it must take at least half the variance away
/// from independent samples at 256 spp (measured: 11 to 100 times less per channel). With
/// several hundred pixels per channel, the variance ratio's own relative error is below 10%,
/// so 2× cannot be reached by chance.
#[test]
fn sobol_samples_are_unbiased_and_less_noisy_than_independent_ones() {
    use lucent::sampler::SamplerKind;
    let (_dir, scene, expected) = environment_plane();
    assert_eq!(
        scene.film.sampler,
        SamplerKind::Sobol,
        "the default sampler"
    );
    let spp = 256;
    let errors = |sampler, seed| -> Vec<[f64; 3]> {
        let image = render_sampled(&scene, spp, seed, 2, sampler);
        expected
            .iter()
            .map(|&(x, y, e, _)| [0, 1, 2].map(|c| image.get(x, y)[c] as f64 / e[c] - 1.0))
            .collect()
    };
    let n = expected.len() as f64;
    assert!(n > 300.0, "{n} pixels");
    let mut variance = [[0.0f64; 3]; 2];
    for (k, sampler) in [SamplerKind::Sobol, SamplerKind::Independent]
        .into_iter()
        .enumerate()
    {
        let e = errors(sampler, 7);
        for c in 0..3 {
            let mean = e.iter().map(|p| p[c]).sum::<f64>() / n;
            let var = e.iter().map(|p| (p[c] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            variance[k][c] = var;
            let se = (var / n).sqrt();
            assert!(
                mean.abs() <= 5.0 * se + 1e-5,
                "{sampler:?}, channel {c}: mean relative error {mean:.2e} against its standard error {se:.2e}"
            );
        }
    }
    for c in 0..3 {
        assert!(
            variance[0][c] * 2.0 <= variance[1][c],
            "channel {c}: Sobol variance {:.2e}, independent {:.2e}",
            variance[0][c],
            variance[1][c]
        );
    }
}

#[test]
fn camera_centre_ray_points_at_target_and_fov_is_vertical() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &plane_scene(""));
    let (w, h) = (scene.film.width as f32, scene.film.height as f32);
    let centre = scene.camera.generate_ray(Vec2::new(w / 2.0, h / 2.0));
    let to_target = (Vec3::ZERO - Vec3::new(0.0, 0.8, 3.0)).normalize();
    assert!(centre.dir.dot(to_target) > 1.0 - 1e-6);
    let top = scene.camera.generate_ray(Vec2::new(w / 2.0, 0.0));
    let bottom = scene.camera.generate_ray(Vec2::new(w / 2.0, h));
    assert!((top.dir.angle_between(bottom.dir).to_degrees() - 40.0).abs() < 1e-3);
    assert!(top.dir.y > bottom.dir.y, "row 0 is the top of the image");
}

#[test]
fn spot_light_falloff_over_plane_matches_smoothstep() {
    let (lp, intensity, cone, start) = (Vec3::new(0.0, 1.5, 0.0), 3.0f64, 30.0f64, 15.0f64);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene(&format!(
            "[[lights]]\ntype = \"spot\"\nposition = [{}, {}, {}]\ntarget = [0.0, 0.0, 0.0]\nintensity = [{intensity}, {intensity}, {intensity}]\ncone_deg = {cone}\nfalloff_start_deg = {start}",
            lp.x, lp.y, lp.z
        )),
    );
    let (cos_cone, cos_start) = (cone.to_radians().cos(), start.to_radians().cos());
    let radiance = |p: Vec3| {
        let d = (lp - p).as_dvec3();
        let dist = d.length();
        let cos_axis = d.y / dist; // the axis points straight down
        let t = ((cos_axis - cos_cone) / (cos_start - cos_cone)).clamp(0.0, 1.0);
        let falloff = t * t * (3.0 - 2.0 * t);
        intensity * falloff * (lp.y as f64 / dist) / (dist * dist) / PI
    };
    // Inside the outer cone only (outside it the expected value is zero and noise-free).
    let r = 0.95 * lp.y * (cone as f32).to_radians().tan();
    let pixels = floor_pixels(&scene, |p| p.x * p.x + p.z * p.z < r * r, radiance);
    assert_matches(&scene, 64, &pixels, 1e-4, "spot light");
}

#[test]
fn emissive_sphere_lights_plane_as_pi_l_r2_over_d2() {
    // A sphere emitter of radius R centred at height d lights a horizontal point below it
    // with E = π·L·(R/d)² (the sphere lies wholly above the horizon for d > R). The icosphere
    // is inscribed, so its projected area falls short of the sphere's by under 1e-3.
    let (d, radius, le) = (1.2f64, 0.4f64, 2.0f64);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(
        dir.path(),
        &plane_scene(&format!(
            "[materials.glow]\ntype = \"emitter\"\nradiance = [{le}, {le}, {le}]\n[[objects]]\nshape = \"sphere\"\nmaterial = \"glow\"\ntranslate = [0.0, {d}, 0.0]\nscale = {radius}"
        )),
    );
    // Off-axis points see the sphere at distance s with the centre at angle θ from the normal:
    // E = π·L·(R/s)²·cos θ while the sphere stays above the horizon.
    let centre = Vec3::new(0.0, d as f32, 0.0);
    let radiance = |p: Vec3| {
        let v = (centre - p).as_dvec3();
        let s = v.length();
        le * (radius / s).powi(2) * (v.y / s)
    };
    let visible = |p: Vec3| {
        let v = centre - p;
        p.x.abs() < 1.0
            && p.z.abs() < 1.0
            && (v.y / v.length()) > (radius as f32 / v.length()) + 0.05
    };
    let pixels: Expected = floor_pixels(&scene, visible, radiance)
        .into_iter()
        .filter(|&(x, y, _, _)| {
            // Drop pixels that see the emitter itself rather than the floor.
            let ray = scene
                .camera
                .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            !hits_sphere(ray.origin, ray.dir, centre, 1.05 * radius as f32)
        })
        .collect();
    assert_matches(&scene, 64, &pixels, 1.5e-3, "emissive sphere");
}
