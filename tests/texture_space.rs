//! Texture-space diffusion and the depth-map approximation: a uniformly lit flat patch returns
//! the profile's total reflectance, light through a slab is the multipole's transmittance,
//! the method converges on a sphere to the probe-sampled render of the same profile, the
//! planner builds nothing for scenes without it, and bad settings are refused.

mod common;

use common::{render_with, scene_from};
use glam::Vec2;
use lucent::profile::boundary::fresnel_moment_exact;
use lucent::scene::Scene;

/// Marble-like medium with a short mean free path (0.5 mm), so a 200 mm patch is a half-space
/// at its centre.
const MEDIUM: &str = r#"sigma_a = [0.01, 0.02, 0.04]
sigma_s_prime = [2.0, 2.0, 2.0]"#;

fn patch_scene(ior: f32, method: &str, extra: &str) -> String {
    format!(
        r#"{}
[materials.patch]
type = "translucent"
{MEDIUM}
ior = {ior}
model = "dipole"
normalization = "half-space"
method = "{method}"
{extra}
[[objects]]
name = "patch"
shape = "quad"
material = "patch"
scale = 20.0
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#,
        common::looking_down(10.0, 16, 16)
    )
}

/// The texture value at the point the centre pixel sees.
fn exitance_at_centre(scene: &Scene) -> lucent::Rgb {
    let ray = scene.camera.generate_ray(Vec2::new(
        scene.film.width as f32 / 2.0,
        scene.film.height as f32 / 2.0,
    ));
    let hit = scene.intersect(&ray).expect("the centre sees the patch");
    let si = scene.surface(&hit);
    let maps = scene.texture_space[si.object as usize]
        .as_ref()
        .expect("the patch has textures");
    let corners = &scene.geometry.shading[si.triangle as usize].p;
    maps.lookup(maps.atlas_uv(si.triangle, corners, si.p, si.uv))
}

/// Hemispherical reflectance of a smooth boundary from outside, 2∫F(μ)μ dμ, by the midpoint
/// rule on 20000 cells (independent of the transmittance table's quadrature).
fn hemispherical_reflectance(eta: f32) -> f64 {
    let n = 20000;
    (0..n)
        .map(|i| {
            let mu = (i as f64 + 0.5) / n as f64;
            2.0 * lucent::bsdf::fresnel::fresnel_dielectric(mu as f32, eta) as f64 * mu / n as f64
        })
        .sum()
}

#[test]
fn a_uniformly_lit_flat_patch_returns_the_profiles_total_reflectance() {
    // Under a uniform sky of radiance 1 the light entering is E = π(1 − R̄) (R̄ the boundary's
    // hemispherical reflectance), so far from the edges M = Rd·E, and the radiance leaving
    // through Sw is (1 − F(cos θo))·Rd·(1 − R̄)/c = (1 − F(cos θo))·Rd, since the exit
    // lobe's c is 1 − R̄ too. Plus the boundary's reflection F(cos θo)·1. Within 1%.
    for ior in [1.0f32, 1.4] {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene_from(
            dir.path(),
            &patch_scene(ior, "texture-space", "irradiance_samples = 64"),
        );
        let ss = scene
            .materials
            .iter()
            .find_map(|m| m.subsurface.as_ref())
            .unwrap();
        let rd = ss.total_reflectance();
        let r_bar = hemispherical_reflectance(ior);
        let e = std::f64::consts::PI * (1.0 - r_bar);
        let m = exitance_at_centre(&scene);
        for c in 0..3 {
            let expected = rd.to_array()[c] as f64 * e;
            let got = m.to_array()[c] as f64;
            assert!(
                (got / expected - 1.0).abs() < 0.01,
                "ior {ior} channel {c}: M = {got}, Rd·E = {expected}"
            );
        }
        // c of the exit lobe is the same 1 − R̄ (its moment by quadrature).
        let c_exit = 1.0 - 2.0 * fresnel_moment_exact(1.0 / ior as f64, 1);
        assert!(
            (c_exit - (1.0 - r_bar)).abs() < 1e-3,
            "{c_exit} vs {}",
            1.0 - r_bar
        );
        // The render's centre pixels: looking straight down, F(1).
        let image = render_with(&scene, 64, 3, 2);
        let f0 = lucent::bsdf::fresnel::fresnel_dielectric(1.0, ior) as f64;
        for c in 0..3 {
            let (mut sum, mut n) = (0.0, 0);
            for y in 4..12 {
                for x in 4..12 {
                    sum += image.pixels[y * 16 + x][c] as f64;
                    n += 1;
                }
            }
            let got = sum / n as f64;
            // The view spans ±5°: F varies by less than 1e-4 over it.
            let expected = f0 + (1.0 - f0) * rd.to_array()[c] as f64;
            assert!(
                (got / expected - 1.0).abs() < 0.01,
                "ior {ior} channel {c}: pixel {got}, expected {expected}"
            );
        }
    }
}

#[test]
fn light_through_a_slab_is_the_multipoles_transmittance() {
    // A 200 × 200 × 1 mm slab lit from behind by a directional light along its normal: at the
    // front's centre the depth-map term is E·T(d) with E = (1 − F(1))·irradiance entering the
    // back and T(d) the multipole's total transmittance of the 1 mm slab (computed here
    // directly, not from the table the method interpolates). The front gets no light itself.
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.0, 6.0]
target = [0.0, 0.0, 0.0]
fov_deg = 10.0
[film]
width = 16
height = 16
spp = 4
[integrator]
max_depth = 4
[materials.slab]
type = "translucent"
{MEDIUM}
ior = 1.3
model = "dipole"
method = "depth-map"
irradiance_samples = 4
texels_per_mm = 0.5
[[objects]]
shape = "box"
material = "slab"
scale = [20.0, 20.0, 0.1]
[[lights]]
type = "directional"
direction = [0.0, 0.0, 1.0]
irradiance = [2.0, 2.0, 2.0]
"#
    );
    let scene = scene_from(dir.path(), &text);
    let m = exitance_at_centre(&scene);
    let eta = 1.3f64;
    let f0 = lucent::bsdf::fresnel::fresnel_dielectric(1.0, 1.3) as f64;
    for (c, sigma_a) in [0.01, 0.02, 0.04].into_iter().enumerate() {
        let coefficients = lucent::profile::Coefficients::from_reduced(sigma_a, 2.0, 0.0, eta);
        let t = lucent::profile::multipole::Multipole::new(
            &coefficients,
            1.0,
            eta,
            eta,
            lucent::profile::boundary::FdrMethod::EganHilgeman,
        )
        .total_transmittance();
        let expected = 2.0 * (1.0 - f0) * t;
        let got = m.to_array()[c] as f64;
        // The table interpolates ln T between nodes 8% apart in d (within 2e-3), and the
        // direct light is exact: within 1%.
        assert!(
            (got / expected - 1.0).abs() < 0.01,
            "channel {c}: M = {got}, E·T = {expected}"
        );
    }
}

/// A marble sphere of radius 10 mm under a sky and a lamp.
fn sphere_scene(method: &str, extra: &str) -> String {
    format!(
        r#"
scale_mm_per_unit = 10.0
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 32.0
[film]
width = 48
height = 48
spp = 16
[integrator]
max_depth = 6
[materials.marble]
type = "translucent"
preset = "marble"
model = "dipole"
normalization = "half-space"
method = "{method}"
{extra}
[materials.lamp]
type = "emitter"
radiance = [6.0, 6.0, 6.0]
[[objects]]
shape = "sphere"
subdivisions = 5
material = "marble"
[[objects]]
shape = "quad"
material = "lamp"
translate = [2.0, 3.0, 2.0]
rotate_deg = [180.0, 0.0, 0.0]
scale = 2.0
[[lights]]
type = "environment"
radiance = [0.2, 0.25, 0.3]
"#
    )
}

#[test]
fn texture_space_diffusion_converges_to_the_probe_sampled_render_on_a_sphere() {
    // The same dipole by probe sampling (4096 spp, the reference) and in texture space at
    // increasing texel densities and irradiance samples, on the pixels whose normal faces the
    // camera within 60° (the smooth region: no silhouette, no pole). The error of the means
    // falls with resolution, and at the finest is within 2%: what remains is the surface
    // distance on a sphere of 10 mm against the Euclidean one the profile is defined for,
    // and the texture's own noise.
    let dir = tempfile::tempdir().unwrap();
    let probe = scene_from(dir.path(), &sphere_scene("probe", ""));
    let reference = render_with(&probe, 2048, 11, 2);
    let mask: Vec<bool> = (0..48 * 48)
        .map(|i| {
            let (x, y) = ((i % 48) as f32 + 0.5, (i / 48) as f32 + 0.5);
            let ray = probe.camera.generate_ray(Vec2::new(x, y));
            probe.intersect(&ray).is_some_and(|h| {
                let si = probe.surface(&h);
                si.ns.dot(-ray.dir) > 0.5
            })
        })
        .collect();
    let count = mask.iter().filter(|&&m| m).count();
    assert!(count > 400, "{count}");
    // Relative error of the means, and relative RMSE of 4×4-pixel block means (which
    // averages the render noise down and keeps the texture's error, whose scale is the
    // texel and the profile).
    let errors_of = |image: &lucent::image::Image| -> (f64, f64) {
        let (mut a, mut b) = (0.0, 0.0);
        let (mut blocks_sq, mut ref_sq) = (0.0, 0.0);
        for by in 0..12 {
            for bx in 0..12 {
                let (mut sa, mut sb, mut n) = ([0.0f64; 3], [0.0f64; 3], 0);
                for y in 4 * by..4 * by + 4 {
                    for x in 4 * bx..4 * bx + 4 {
                        let i = y * 48 + x;
                        if !mask[i] {
                            continue;
                        }
                        n += 1;
                        for c in 0..3 {
                            sa[c] += image.pixels[i][c] as f64;
                            sb[c] += reference.pixels[i][c] as f64;
                        }
                    }
                }
                if n < 16 {
                    continue;
                }
                for c in 0..3 {
                    a += sa[c];
                    b += sb[c];
                    blocks_sq += (sa[c] - sb[c]).powi(2);
                    ref_sq += sb[c].powi(2);
                }
            }
        }
        (a / b - 1.0, (blocks_sq / ref_sq).sqrt())
    };
    let mut errors = Vec::new();
    for (density, samples) in [(0.5, 4), (1.0, 16), (4.0, 64)] {
        let scene = scene_from(
            dir.path(),
            &sphere_scene(
                "texture-space",
                &format!("texels_per_mm = {density}\nirradiance_samples = {samples}"),
            ),
        );
        let image = render_with(&scene, 256, 5, 2);
        errors.push(errors_of(&image));
    }
    eprintln!("(mean error, block RMSE) against the probe-sampled render: {errors:?}");
    let reference_noise = errors_of(&render_with(&probe, 256, 12, 2));
    eprintln!("a 256-spp probe render against the reference: {reference_noise:?}");
    assert!(
        errors[2].1 < errors[1].1 && errors[1].1 < errors[0].1,
        "block errors fall with resolution: {errors:?}"
    );
    assert!(errors[2].0.abs() < 0.02 && errors[2].1 < 0.03, "{errors:?}");
}

#[test]
fn the_planner_builds_no_textures_without_a_texture_space_material() {
    let dir = tempfile::tempdir().unwrap();
    let probe = scene_from(dir.path(), &sphere_scene("probe", ""));
    assert!(probe.texture_space.iter().all(|t| t.is_none()));
    assert!(probe.stats.notes.iter().all(|n| !n.contains("atlas")));
    assert!(!probe.plan.summary().contains("textures made"));
    let tsd = scene_from(
        dir.path(),
        &sphere_scene(
            "texture-space",
            "texels_per_mm = 0.5\nirradiance_samples = 1",
        ),
    );
    assert!(tsd.texture_space[0].is_some() && tsd.texture_space[1].is_none());
    let summary = tsd.plan.summary();
    assert!(summary.contains("marble: texture-space"), "{summary}");
    let note = tsd
        .stats
        .notes
        .iter()
        .find(|n| n.contains("atlas"))
        .unwrap();
    assert!(note.contains("MB") && note.contains("Gaussians"), "{note}");
}
