//! The random walk in the renderer on the issue's hard cases: strongly forward and backward
//! phase functions, a thin shell, an extremely dense medium, albedo near one, and next-event
//! estimation through a rough boundary.

mod common;
use common::{render_stats, render_with, scene_from};
use lucent::geometry::Mesh;

/// A 16×16 film looking head-on at the origin from 40 mm, up to the `[integrator]` table.
const HEAD_ON: &str = "
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 40.0]
target = [0.0, 0.0, 0.0]
fov_deg = 20.0
[film]
width = 16
height = 16
spp = 1
[integrator]
";

fn furnace(object: &str, material: &str) -> String {
    format!(
        r#"{HEAD_ON}max_depth = 1000
[materials.m]
type = "translucent"
model = "random-walk"
ior = 1.5
{material}
[[objects]]
material = "m"
{object}
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#
    )
}

/// A sphere of radius `outer` with a concentric hollow of radius `inner`, the hollow's normals
/// pointing into it (out of the medium), as one mesh.
fn shell(outer: f32, inner: f32) -> Mesh {
    let mut m = Mesh::icosphere(4);
    for p in &mut m.positions {
        *p *= outer;
    }
    let hollow = Mesh::icosphere(4);
    let base = m.positions.len() as u32;
    m.positions
        .extend(hollow.positions.iter().map(|p| *p * inner));
    m.normals.extend(hollow.normals.iter().map(|n| -*n));
    m.uvs.extend_from_slice(&hollow.uvs);
    m.indices.extend(
        hollow
            .indices
            .iter()
            .map(|t| [t[0] + base, t[2] + base, t[1] + base]),
    );
    m
}

#[test]
fn conservative_walks_in_a_white_furnace_return_exactly_one() {
    // A non-absorbing object with a smooth dielectric boundary under a uniform unit sky: every
    // path that enters leaves again with its full weight (the smooth boundary's sample weights
    // are 1, scattering weights σs/σt = 1, and roulette never fires at throughput 1), so every
    // pixel is 1 up to f32 rounding. A walk lost anywhere (slipping through the shell, cut by
    // a depth limit, stuck in a dense medium) costs 1/spp of a pixel, far above the tolerance,
    // unless the renderer counted it as escaped.
    let dir = tempfile::tempdir().unwrap();
    let mut obj = Vec::new();
    lucent::geometry::obj::write_obj(&shell(6.0, 5.7), &mut obj).unwrap();
    std::fs::write(dir.path().join("shell.obj"), obj).unwrap();
    let sphere = "shape = \"sphere\"\nsubdivisions = 4\nscale = 6.0";
    let cases = [
        (
            "g = 0.99",
            sphere,
            "g = 0.99\nsigma_a = [0.0, 0.0, 0.0]\nsigma_s_prime = [0.1, 0.1, 0.1]",
        ),
        (
            "g = -0.99",
            sphere,
            "g = -0.99\nsigma_a = [0.0, 0.0, 0.0]\nsigma_s_prime = [1.0, 1.0, 1.0]",
        ),
        (
            "thin shell (0.3 mm, 3 transport mean free paths)",
            "shape = \"mesh\"\nfile = \"shell.obj\"",
            "sigma_a = [0.0, 0.0, 0.0]\nsigma_s_prime = [10.0, 10.0, 10.0]",
        ),
    ];
    for (name, object, material) in cases {
        let scene = scene_from(dir.path(), &furnace(object, material));
        let spp = 64;
        let out = render_stats(&scene, spp, 1);
        // The only loss allowed is the walks the renderer reports as escaped (rounding put
        // them outside the mesh), each costing one sample: at most 1 in 10⁴ paths.
        let paths = (16 * 16 * spp) as f64;
        let escaped = out.stats.trace.walks_escaped as f64;
        assert!(escaped * 1e4 < paths, "{name}: {escaped} walks escaped");
        let image = out.image;
        let worst_low = image
            .pixels
            .iter()
            .flat_map(|p| (0..3).map(move |c| 1.0 - p[c] as f64))
            .fold(0.0f64, f64::max);
        let worst_high = image
            .pixels
            .iter()
            .flat_map(|p| (0..3).map(move |c| p[c] as f64 - 1.0))
            .fold(0.0f64, f64::max);
        assert!(
            worst_high < 1e-3,
            "{name}: a pixel exceeds 1 by {worst_high}"
        );
        let lost_per_pixel = escaped.max(0.0) / spp as f64;
        assert!(
            worst_low < 1e-3 + lost_per_pixel,
            "{name}: a pixel is {worst_low} below 1 (one lost path of {spp} is {}; {escaped} escaped)",
            1.0 / spp as f64
        );
        let mean: f64 = image.pixels.iter().map(|p| p.average() as f64).sum::<f64>() / 256.0;
        assert!(
            (1.0 - mean) < 1e-4 + escaped / paths,
            "{name}: the image averages {mean}"
        );
    }
}

#[test]
fn a_medium_of_ten_thousand_inverse_millimetres_reflects_its_half_space_albedo() {
    // σt = 1e4 mm⁻¹ in a sphere of 6 mm radius (6·10⁴ mean free paths; free paths of 0.1 µm
    // against f32 positions near 6): seen head-on under a unit sky, index-matched, it is a
    // half-space, and its radiance is the plane albedo 1 − H(1)√(1 − ω) (Chandrasekhar 1960;
    // by reciprocity, as in tests/reference.rs). Albedo 0.9999 in one channel makes walks of
    // thousands of bounces, ended only by roulette.
    let omega = [0.5, 0.99, 0.9999];
    let sigma_t = 1e4;
    let text = format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 40.0]
target = [0.0, 0.0, 0.0]
fov_deg = 0.5
[film]
width = 8
height = 8
spp = 1
[materials.m]
type = "translucent"
model = "random-walk"
ior = 1.0
sigma_a = [{}, {}, {}]
sigma_s_prime = [{}, {}, {}]
[[objects]]
shape = "sphere"
subdivisions = 5
material = "m"
scale = 6.0
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#,
        sigma_t * (1.0 - omega[0]),
        sigma_t * (1.0 - omega[1]),
        sigma_t * (1.0 - omega[2]),
        sigma_t * omega[0],
        sigma_t * omega[1],
        sigma_t * omega[2],
    );
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &text);
    let out = render_stats(&scene, 1024, 3);
    assert_eq!(out.stats.dropped_samples, 0);
    // Walks that rounding puts outside the mesh are ended and counted; here (0.1 µm free
    // paths against ulps of 0.5 µm) about 0.1% of paths, far below the noise.
    assert!(
        out.stats.trace.walks_escaped * 200 < 64 * 1024,
        "{} walks escaped",
        out.stats.trace.walks_escaped
    );
    let steps_per_path = out.stats.trace.walk_steps as f64 / (64.0 * 1024.0);
    assert!(steps_per_path > 10.0, "{steps_per_path} steps per path");
    // The 8×8 pixels see the sphere within 0.25° of its axis: μ > 0.9999, where H(μ)
    // differs from H(1) by far less than the noise.
    common::assert_half_space_albedo(&out.image, omega);
}

#[test]
fn light_sampling_through_a_rough_boundary_changes_noise_not_the_image() {
    // With a rough (GGX) boundary the walk connects to the lights at every wall; the power
    // heuristic must then split the light between those connections and the boundary samples
    // that leave and meet the light. The same scene with light sampling switched off finds
    // the light by scattering alone, so the two converge to one image. The area light makes
    // both techniques matter; a sphere of absorbing, forward-scattering medium.
    light_sampling_changes_noise_not_the_image("alpha = 0.4");
}

#[test]
fn light_sampling_through_a_smooth_boundary_changes_noise_not_the_image() {
    // With a smooth boundary the walk's scattering points connect to the lamp through the
    // facet where the segment refracts; the balance heuristic splits the light between
    // those connections and the exits that refract out and meet the lamp by chance.
    light_sampling_changes_noise_not_the_image("");
}

/// Renders the sphere under a lamp with light sampling on and off (`boundary`: the boundary's
/// roughness line) and checks that the object's sum agrees and that light sampling cuts noise.
fn light_sampling_changes_noise_not_the_image(boundary: &str) {
    let scene_text = |light_sampling: bool| {
        format!(
            r#"{HEAD_ON}light_sampling = {light_sampling}
[materials.m]
type = "translucent"
model = "random-walk"
ior = 1.4
{boundary}
g = 0.5
sigma_a = [0.02, 0.05, 0.1]
sigma_s_prime = [0.5, 0.5, 0.5]
[materials.lamp]
type = "emitter"
radiance = [4.0, 4.0, 4.0]
two_sided = true
[[objects]]
shape = "sphere"
subdivisions = 4
material = "m"
scale = 6.0
[[objects]]
shape = "quad"
material = "lamp"
translate = [0.0, 14.0, 4.0]
scale = 10.0
"#
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let with = scene_from(dir.path(), &scene_text(true));
    let without = scene_from(dir.path(), &scene_text(false));
    let spp = 256;
    let (a1, a2) = (render_with(&with, spp, 1, 2), render_with(&with, spp, 2, 2));
    let (b1, b2) = (
        render_with(&without, spp, 3, 2),
        render_with(&without, spp, 4, 2),
    );
    // Compare the sums over the object's pixels (the centre 8×8). Pixels are independent,
    // so the variance of the mean of two renders' sum is Σ (p₁ − p₂)²/4 over the pixels (each
    // squared difference estimates twice a pixel's variance): 64 terms, a steady estimate.
    let pixels: Vec<(usize, usize)> = (4..12).flat_map(|y| (4..12).map(move |x| (x, y))).collect();
    let stats = |p: &lucent::image::Image, q: &lucent::image::Image, c: usize| {
        let mut mean = 0.0;
        let mut var = 0.0;
        for &(x, y) in &pixels {
            let (u, v) = (p.get(x, y)[c] as f64, q.get(x, y)[c] as f64);
            mean += (u + v) / 2.0;
            var += (u - v).powi(2) / 4.0;
        }
        (mean, var)
    };
    for c in 0..3 {
        let (x, var_x) = stats(&a1, &a2, c);
        let (y, var_y) = stats(&b1, &b2, c);
        assert!(x > 1.0, "channel {c}: the object is dark ({x})");
        let sigma = (var_x + var_y).sqrt();
        assert!(
            (x - y).abs() < 5.0 * sigma,
            "{boundary}: channel {c}: with light sampling {x} and without {y} (σ of the difference {sigma})"
        );
        // Light sampling is there to cut noise: it must not add any.
        assert!(
            var_x < var_y,
            "{boundary}: channel {c}: variance {var_x} with, {var_y} without"
        );
    }
}

#[test]
fn a_walk_whose_free_paths_f32_cannot_hold_is_warned_about() {
    // σt = 1e4 mm⁻¹: a 6 mm sphere (ulps of 5e-7 mm against free paths of 1e-4 mm) is fine, as
    // the half-space test shows; a 400 mm block (ulps of 1.5e-5 mm) lost 18% of its
    // reflectance when measured, and must say so before it renders.
    let dir = tempfile::tempdir().unwrap();
    let scene = |shape: &str, scale: f32| {
        scene_from(
            dir.path(),
            &format!(
                "scale_mm_per_unit = 1.0\n[camera]\nposition = [0.0, 0.0, 1000.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 10.0\n[film]\nwidth = 4\nheight = 4\nspp = 1\n[materials.m]\ntype = \"translucent\"\nmodel = \"random-walk\"\nsigma_a = [100.0, 100.0, 100.0]\nsigma_s_prime = [9900.0, 9900.0, 9900.0]\n[[objects]]\nshape = \"{shape}\"\nmaterial = \"m\"\nscale = {scale}\n"
            ),
        )
    };
    assert!(scene("sphere", 6.0).stats.warnings.is_empty());
    let warned = scene("box", 400.0).stats.warnings;
    assert_eq!(warned.len(), 1, "{warned:?}");
    assert!(warned[0].contains("material `m`") && warned[0].contains("ulps"));
}

#[test]
fn clearance_balls_change_no_bit_of_a_walk() {
    // A walk step inside a ball that no surface enters is taken without a ray; the decisions
    // are those tracing would make, so the image is the same to the bit. Marble in a sphere of
    // radius 8 mm, some 20 free paths: most steps are far from its surface.
    let dir = tempfile::tempdir().unwrap();
    let scene = |clearance: bool| {
        let text = format!(
            "{HEAD_ON}walk_clearance = {clearance}
[materials.marble]
type = \"translucent\"
model = \"random-walk\"
sigma_a = [0.002, 0.004, 0.007]
sigma_s_prime = [2.2, 2.6, 3.0]
[[objects]]
shape = \"sphere\"
material = \"marble\"
scale = 8.0
[[lights]]
type = \"environment\"
radiance = [1.0, 1.0, 1.0]
"
        );
        scene_from(dir.path(), &text)
    };
    let with = render_stats(&scene(true), 4, 5);
    let without = render_stats(&scene(false), 4, 5);
    let (a, b) = (&with.stats.trace, &without.stats.trace);
    assert_eq!(a.walk_steps, b.walk_steps);
    assert!(
        a.untraced_steps * 2 > a.walk_steps && b.untraced_steps == 0,
        "untraced steps: {} of {} with balls, {} without",
        a.untraced_steps,
        a.walk_steps,
        b.untraced_steps
    );
    assert!(a.closest_rays * 2 < b.closest_rays);
    for (p, q) in with.image.pixels.iter().zip(&without.image.pixels) {
        for c in 0..3 {
            assert_eq!(p[c].to_bits(), q[c].to_bits(), "pixel {p:?} against {q:?}");
        }
    }
}
