//! Textures: constant maps equal numbers, a checkerboard under a uniform sky returns each
//! square's albedo, a two-valued reflectance map on a translucent block matches each side's
//! uniform result and blends across the seam over the profile's width, samplers and energy
//! with textured parameters, and bad maps refused with one-line errors.

mod common;

use common::{assert_matches, render_with, scene_from};
use glam::{Vec2, Vec3};
use lucent::scene::Scene;
use std::path::Path;

/// Writes an 8-bit PNG of `channels` channels (1 grey, 3 RGB, 4 RGBA) from values in [0, 1].
fn write_png(path: &Path, width: u32, height: u32, channels: usize, values: &[f32]) {
    let file = std::fs::File::create(path).unwrap();
    let mut e = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    e.set_color(match channels {
        1 => png::ColorType::Grayscale,
        3 => png::ColorType::Rgb,
        _ => png::ColorType::Rgba,
    });
    e.set_depth(png::BitDepth::Eight);
    let mut w = e.write_header().unwrap();
    let bytes: Vec<u8> = values.iter().map(|v| (v * 255.0).round() as u8).collect();
    w.write_image_data(&bytes).unwrap();
}

/// The world point a pixel centre sees on the plane y = 0.
fn on_floor(scene: &Scene, x: f32, y: f32) -> Vec3 {
    let ray = scene.camera.generate_ray(Vec2::new(x, y));
    ray.origin + ray.dir * (-ray.origin.y / ray.dir.y)
}

/// A `[textures.NAME]` checkerboard of `squares` × `squares` over the UV square.
fn checkerboard(name: &str, even: [f32; 3], odd: [f32; 3], squares: f32) -> String {
    format!(
        "[textures.{name}]\ntype = \"checkerboard\"\neven = {even:?}\nodd = {odd:?}\nuv_scale = [{squares:?}, {squares:?}]\n"
    )
}

fn floor_scene(albedo: &str, textures: &str, spp: u32) -> String {
    format!(
        r#"{}
{textures}
[materials.floor]
type = "lambert"
albedo = {albedo}
[[objects]]
shape = "quad"
material = "floor"
scale = 4.0
[[lights]]
type = "environment"
radiance = [1.5, 1.5, 1.5]
"#,
        common::looking_down(40.0, 64, spp)
    )
}

#[test]
fn a_constant_texture_renders_the_image_of_the_number() {
    // The same scene with numbers and with constant textures for a surface albedo, a
    // roughness and a translucent medium's pair: the same image to float rounding.
    let scene = |albedo: &str, alpha: &str, rd: &str, mfp: &str| {
        format!(
            r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 1.5, 4.0]
target = [0.0, 0.3, 0.0]
fov_deg = 35.0
[film]
width = 48
height = 32
spp = 8
[textures.a]
type = "constant"
value = [0.3, 0.5, 0.7]
[textures.r]
type = "constant"
value = 0.25
[textures.rd]
type = "constant"
value = [0.6, 0.5, 0.4]
[textures.mfp]
type = "constant"
value = [1.5, 1.0, 0.5]
[materials.floor]
type = "lambert"
albedo = {albedo}
[materials.metal]
type = "conductor"
metal = "Au"
alpha = {alpha}
[materials.wax]
type = "translucent"
reflectance = {rd}
mfp_mm = {mfp}
model = "burley"
[[objects]]
shape = "quad"
material = "floor"
scale = 6.0
[[objects]]
shape = "sphere"
material = "metal"
translate = [-0.7, 0.5, 0.0]
scale = 0.5
[[objects]]
shape = "sphere"
material = "wax"
translate = [0.7, 0.5, 0.0]
scale = 0.5
[[lights]]
type = "point"
position = [1.0, 4.0, 3.0]
intensity = [20.0, 20.0, 20.0]
[[lights]]
type = "environment"
radiance = [0.2, 0.2, 0.2]
"#
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let plain = scene_from(
        dir.path(),
        &scene(
            "[0.3, 0.5, 0.7]",
            "0.25",
            "[0.6, 0.5, 0.4]",
            "[1.5, 1.0, 0.5]",
        ),
    );
    let mapped = scene_from(dir.path(), &scene("\"a\"", "\"r\"", "\"rd\"", "\"mfp\""));
    let (a, b) = (render_with(&plain, 8, 3, 2), render_with(&mapped, 8, 3, 2));
    let mut worst = 0.0f32;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            worst = worst.max((p[c] - q[c]).abs() / p[c].abs().max(1e-3));
        }
    }
    assert!(worst <= 1e-6, "largest relative difference {worst}");
}

#[test]
fn a_checkerboard_under_a_uniform_sky_returns_each_squares_albedo() {
    // A Lambertian plane under a sky of radiance L sees only sky: L·ρ(x) at every point, so
    // each pixel inside a square is that square's albedo times L (the squares are 0.25 scene
    // units: pixels whose corners all fall in one square are checked).
    let textures = checkerboard("checks", [0.8, 0.6, 0.2], [0.1, 0.3, 0.5], 16.0);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &floor_scene("\"checks\"", &textures, 16));
    // The quad spans [-2, 2]² with u along x and v along z (`Mesh::quad`).
    let square = |p: Vec3| {
        let (u, v) = ((p.x + 2.0) / 4.0, (p.z + 2.0) / 4.0);
        ((u * 16.0).floor() as i64 + (v * 16.0).floor() as i64).rem_euclid(2)
    };
    let mut pixels = Vec::new();
    let mut seen = [0usize; 2];
    for y in 0..64 {
        for x in 0..64 {
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .map(|(dx, dy)| square(on_floor(&scene, x as f32 + dx, y as f32 + dy)));
            if corners.iter().all(|&s| s == corners[0]) {
                let albedo = if corners[0] == 0 {
                    [0.8, 0.6, 0.2]
                } else {
                    [0.1, 0.3, 0.5]
                };
                seen[corners[0] as usize] += 1;
                pixels.push((x, y, albedo.map(|a| a * 1.5), 0.0));
            }
        }
    }
    assert!(seen[0] > 300 && seen[1] > 300, "{seen:?}");
    assert_matches(&scene, 16, &pixels, 1e-5, "checkerboard albedo");
}

#[test]
fn a_checkerboard_far_below_the_pixel_size_averages_to_its_mean() {
    // Minification is left to the pixel samples: with 64 squares per pixel footprint the
    // unfiltered lookups still average, over a pixel's samples, to the mean albedo (the
    // stated limitation is noise, not bias): one sample is 0.1 or 0.9 of a mean 0.5, a
    // relative spread of 0.4/0.5 that the tolerance carries.
    let textures = checkerboard("fine", [0.9; 3], [0.1; 3], 512.0);
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &floor_scene("\"fine\"", &textures, 64));
    let pixels: Vec<_> = (8..56)
        .flat_map(|y| (8..56).map(move |x| (x, y, [0.5 * 1.5; 3], 0.4 / 0.5)))
        .collect();
    assert_matches(&scene, 64, &pixels, 1e-5, "minified checkerboard");
}

/// Energy a radial profile puts beyond a line at distance `s` from its centre:
/// ∫_s^∞ R(r)·2r·acos(s/r) dr (the arc of each circle that lies past the line).
fn beyond_line(r_of: &dyn Fn(f64) -> f64, s: f64, r_end: f64) -> f64 {
    let n = 20_000;
    let s = s.abs();
    // r = s + t², dense near the line where acos(s/r) rises steeply.
    let t_end = (r_end - s).max(0.0).sqrt();
    (0..n)
        .map(|i| {
            let t = t_end * (i as f64 + 0.5) / n as f64;
            let r = s + t * t;
            let dr = 2.0 * t * t_end / n as f64;
            r_of(r) * 2.0 * r * (s / r).clamp(-1.0, 1.0).acos() * dr
        })
        .sum()
}

/// The seam between Rd `rd_a` (z < 0) and `rd_b` (z > 0), for each of `modes` of `profile_at`.
fn check_seam(rd_a: f64, rd_b: f64, modes: &[&str]) {
    // A translucent block 200 mm wide (its sides, lit too, are far beyond the profiles'
    // reach; normalized diffusion, index-matched so no Fresnel enters) whose top face is two
    // media: Rd_a for z < 0, Rd_b for z > 0, mean free path 1 mm. Under a
    // uniform sky of radiance L the transmitted irradiance is πL everywhere, and with the
    // profile of the point where light enters, the radiance at distance s from the seam on
    // side B is L·(Rd_B − E_B(s) + E_A(s)), E the energy each side's profile puts beyond the
    // seam: far from it each side's uniform result L·Rd, and a blend over the profiles' width
    // across it. Checked per pixel against that integral of the model's own profiles, and the
    // same for the profile read at the exit (a step) and the average of the two.
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 60.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [1.0, 0.0, 0.0]
fov_deg = 2.4
[film]
width = 96
height = 8
spp = 256
[integrator]
max_depth = 1
[textures.halves]
type = "checkerboard"
even = [RD_A, RD_A, RD_A]
odd = [RD_B, RD_B, RD_B]
uv_scale = [2.0, 1.0]
[materials.block]
type = "translucent"
ior = 1.0
reflectance = "halves"
mfp_mm = [1.0, 1.0, 1.0]
model = "burley"
normalization = "half-space"
profile_at = "PROFILE_AT"
[[objects]]
shape = "box"
material = "block"
translate = [0.0, -20.0, 0.0]
scale = [200.0, 40.0, 200.0]
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#
    .replace("RD_A", &rd_a.to_string())
    .replace("RD_B", &rd_b.to_string());
    let profile =
        |rd: f64| lucent::profile::burley::Burley::from_albedo(rd, 1.0, Default::default());
    let (a, b) = (profile(rd_a), profile(rd_b));
    let r_end = 60.0 * b.d_mm;
    let expected_at = |z: f64| {
        let (near, far, rd) = if z > 0.0 {
            (&b, &a, rd_b)
        } else {
            (&a, &b, rd_a)
        };
        rd - beyond_line(&|r| near.reflectance(r), z, r_end)
            + beyond_line(&|r| far.reflectance(r), z, r_end)
    };
    // Where light leaves (the exit's own medium): ∫R_x dA = Rd(x), a step at the seam; both:
    // the average of the two profiles, so of the two predictions.
    let step = |z: f64| if z > 0.0 { rd_b } else { rd_a };
    let both = |z: f64| 0.5 * (expected_at(z) + step(z));
    let predictions: [(&str, &dyn Fn(f64) -> f64); 3] =
        [("entry", &expected_at), ("exit", &step), ("both", &both)];
    for (at, expected_at) in predictions.into_iter().filter(|(at, _)| modes.contains(at)) {
        let scene = scene_from(dir.path(), &text.replace("PROFILE_AT", at));
        let mut pixels = Vec::new();
        for y in 0..8 {
            for x in 0..96 {
                // The pixel's mean over its footprint (8 points across, the profile varies
                // along z only).
                let e: f64 = (0..8)
                    .map(|k| {
                        let p = on_floor(&scene, x as f32 + (k as f32 + 0.5) / 8.0, y as f32 + 0.5);
                        expected_at(p.z as f64)
                    })
                    .sum::<f64>()
                    / 8.0;
                pixels.push((x, y, [e; 3], 0.0));
            }
        }
        // The seam must lie inside the view, with a few profile widths each side.
        let z0 = on_floor(&scene, 0.0, 4.0).z;
        let z1 = on_floor(&scene, 96.0, 4.0).z;
        assert!(z0.min(z1) < -8.0 && z0.max(z1) > 8.0, "{z0} {z1}");
        // Model tolerance: the captured fraction (0.1%) and the f32 profile lookups.
        assert_matches(
            &scene,
            256,
            &pixels,
            2e-3,
            &format!("seam, profile at {at}"),
        );
    }
}

#[test]
fn a_two_valued_reflectance_map_matches_each_side_and_blends_over_the_profile_width() {
    check_seam(0.2, 0.8, &["entry", "exit", "both"]);
}

#[test]
fn close_media_sampled_by_the_widest_profile_alone_blend_the_same_way() {
    // Profiles within 2x of each other in reach: the probe draws from the widest alone.
    check_seam(0.6, 0.7, &["entry"]);
}

#[test]
fn a_white_furnace_with_an_image_albedo_of_one_returns_the_sky() {
    // An image map whose texels are all 1 on a Lambertian sphere under a unit sky: every
    // path keeps its weight, so every pixel on the sphere is the sky's radiance.
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("white.png"), 4, 4, 3, &[1.0; 48]);
    let text = r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 10.0
[film]
width = 16
height = 16
spp = 16
[integrator]
max_depth = 64
russian_roulette = false
[textures.white]
type = "image"
file = "white.png"
[materials.m]
type = "lambert"
albedo = "white"
[[objects]]
shape = "sphere"
material = "m"
[[lights]]
type = "environment"
radiance = [0.7, 0.7, 0.7]
"#;
    let scene = scene_from(dir.path(), text);
    // As the analytic furnace: pixels within noise of the sky (a sample whose reflection
    // leaves below a facet's plane is lost, so the test is statistical, not exact).
    let pixels: Vec<_> = (0..16)
        .flat_map(|y| (0..16).map(move |x| (x, y, [0.7; 3], 0.0)))
        .collect();
    assert_matches(&scene, 16, &pixels, 1e-5, "furnace with an image albedo");
}

#[test]
fn samplers_of_textured_bsdfs_match_their_densities() {
    // BSDFs whose roughness comes from an image map (grey 77/255 = 0.302), taken at a UV of
    // the scene's object, against their pdfs with the shared chi-square harness.
    use lucent::bsdf::TransportMode;
    use lucent::math::{Measure, Sampler};
    use lucent::stats::{chi2_sphere, sidak_alpha};
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("rough.png"), 2, 2, 1, &[77.0 / 255.0; 4]);
    let materials = [
        (
            "conductor",
            "type = \"conductor\"\nmetal = \"Cu\"\nalpha = \"rough\"",
        ),
        (
            "beckmann",
            "type = \"conductor\"\nmetal = \"Al\"\nalpha = \"rough\"\ndistribution = \"beckmann\"",
        ),
        (
            "dielectric",
            "type = \"dielectric\"\nior = 1.5\nalpha = \"rough\"",
        ),
        (
            "oren-nayar",
            "type = \"oren-nayar\"\nalbedo = [0.5, 0.5, 0.5]\nalpha = \"rough\"",
        ),
    ];
    let alpha = sidak_alpha(0.01, materials.len());
    for (i, (name, m)) in materials.iter().enumerate() {
        let text = format!(
            "scale_mm_per_unit = 1.0\n[camera]\nposition = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 20.0\n[film]\nwidth = 4\nheight = 4\nspp = 1\n[textures.rough]\ntype = \"image\"\nfile = \"rough.png\"\n[materials.m]\n{m}\n[[objects]]\nshape = \"sphere\"\nmaterial = \"m\"\n"
        );
        let scene = scene_from(dir.path(), &text);
        let bsdf = scene.materials[0]
            .bsdf_at(Vec2::new(0.3, 0.6))
            .unwrap()
            .into_owned();
        let wo = Vec3::new(0.5, 0.1, 0.86).normalize();
        let outcome = chi2_sphere(
            |s: &mut Sampler| {
                let (ul, u) = (s.next_1d(), s.next_2d());
                bsdf.sample(wo, ul, u, TransportMode::Radiance)
                    .filter(|b| b.measure == Measure::SolidAngle)
                    .map(|b| b.wi_local)
            },
            |w| bsdf.pdf(wo, w) as f64,
            200_000,
            10,
            40 + i as u64,
        );
        assert!(outcome.passes(alpha), "{name}: {outcome:?}");
    }
}

#[test]
fn a_textured_random_walk_simulates_the_medium_of_its_entry_point() {
    // A checkerboard whose two squares hold the same medium: the walk of the textured material
    // reads it at each entry point and must render what the plain material renders (the same
    // random numbers; only the inversion of Rd differs, by its table's 1e-4).
    let scene = |rd: &str| {
        format!(
            r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 30.0]
target = [0.0, 0.0, 0.0]
fov_deg = 25.0
[film]
width = 24
height = 24
spp = 16
[integrator]
max_depth = 64
[textures.same]
type = "checkerboard"
even = [0.7, 0.5, 0.3]
odd = [0.7, 0.5, 0.3]
uv_scale = [8.0, 4.0]
[materials.m]
type = "translucent"
model = "random-walk"
ior = 1.4
reflectance = {rd}
mfp_mm = [0.5, 0.4, 0.3]
[[objects]]
shape = "sphere"
material = "m"
scale = 5.0
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let plain = scene_from(dir.path(), &scene("[0.7, 0.5, 0.3]"));
    let mapped = scene_from(dir.path(), &scene("\"same\""));
    assert!(mapped.materials[0].volume.as_ref().unwrap().maps.is_some());
    let (a, b) = (
        render_with(&plain, 16, 5, 2),
        render_with(&mapped, 16, 5, 2),
    );
    for c in 0..3 {
        let (sa, sb): (f64, f64) = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .fold((0.0, 0.0), |(x, y), (p, q)| {
                (x + p[c] as f64, y + q[c] as f64)
            });
        assert!((sa / sb - 1.0).abs() < 2e-3, "channel {c}: {sa} vs {sb}");
    }
}

#[test]
fn a_textured_emitter_is_seen_and_sampled_with_its_texture() {
    // A checkerboard emitter over a Lambertian floor: seen directly, each square's radiance;
    // lighting the floor, next-event estimation (which evaluates the texture at the sampled
    // point) and emitter hits alone (at the hit's UV) must agree.
    let text = |light_sampling: bool| {
        format!(
            r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 1.0, 3.0]
target = [0.0, 0.4, 0.0]
fov_deg = 50.0
[film]
width = 48
height = 32
spp = 64
[integrator]
max_depth = 2
light_sampling = {light_sampling}
{checks}
[materials.floor]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[materials.lamp]
type = "emitter"
radiance = "checks"
[[objects]]
shape = "quad"
material = "floor"
scale = 4.0
[[objects]]
shape = "quad"
material = "lamp"
translate = [0.0, 0.8, -0.5]
rotate_deg = [70.0, 0.0, 0.0]
scale = 1.0
"#,
            checks = checkerboard("checks", [4.0, 1.0, 0.5], [0.5, 2.0, 3.0], 2.0)
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let nee = scene_from(dir.path(), &text(true));
    let hits = scene_from(dir.path(), &text(false));
    // Floor pixels (the bottom rows), lit only by the lamp: the means of the two estimators
    // agree within 5 standard errors, each error from the spread between two seeds' renders.
    let floor: Vec<(usize, usize)> = (24..32)
        .flat_map(|y| (0..48).map(move |x| (x, y)))
        .collect();
    let mean_and_error = |scene: &Scene, spp: u32, seeds: (u64, u64), c: usize| {
        let (a, b) = (
            render_with(scene, spp, seeds.0, 2),
            render_with(scene, spp, seeds.1, 2),
        );
        let n = floor.len() as f64;
        let (mut sum, mut diff2) = (0.0, 0.0);
        for &(x, y) in &floor {
            let (p, q) = (a.get(x, y)[c] as f64, b.get(x, y)[c] as f64);
            sum += 0.5 * (p + q);
            diff2 += (p - q) * (p - q);
        }
        // Var(p − q) = 2σ²; the mean of n pixel means of two renders has variance σ²/(2n).
        (sum / n, (diff2 / n / 2.0 / (2.0 * n)).sqrt())
    };
    for c in 0..3 {
        let (ma, ea) = mean_and_error(&nee, 64, (1, 2), c);
        let (mb, eb) = mean_and_error(&hits, 256, (3, 4), c);
        assert!(
            ma > 0.0 && (ma - mb).abs() < 5.0 * (ea * ea + eb * eb).sqrt(),
            "channel {c}: {ma} ± {ea} vs {mb} ± {eb}"
        );
    }
    // Seen directly, a pixel inside a square of the lamp is that square's radiance.
    let seen = render_with(&nee, 1, 1, 2).get(24, 10);
    let values = [[4.0, 1.0, 0.5], [0.5, 2.0, 3.0]];
    assert!(
        values
            .iter()
            .any(|v| (0..3).all(|c| (seen[c] - v[c]).abs() < 1e-4)),
        "{seen:?}"
    );
}
