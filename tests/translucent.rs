//! Translucent rendering: energy on a semi-infinite slab, the effect planner, and hard cases.

mod common;

use common::{assert_matches, render_stats, scene_from, write};
use glam::{Vec2, Vec3};
use lucent::bssrdf::Local;

const SIGMA_A: [f64; 3] = [0.002, 0.01, 0.04];
const SIGMA_S_PRIME: [f64; 3] = [2.0, 2.5, 3.0];
const ETA: f64 = 1.3;

/// A 400 × 100 × 400 mm block of a chromatic medium under a constant sky, seen from above.
fn slab_scene(sky: f32) -> String {
    format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 300.0, 0.5]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_deg = 8.0
[film]
width = 24
height = 24
spp = 64
[integrator]
max_depth = 6
[materials.medium]
type = "translucent"
ior = {ETA}
sigma_a = [{}, {}, {}]
sigma_s_prime = [{}, {}, {}]
[[objects]]
shape = "box"
material = "medium"
translate = [0.0, -50.0, 0.0]
scale = [400.0, 100.0, 400.0]
[[lights]]
type = "environment"
radiance = [{sky}, {sky}, {sky}]
"#,
        SIGMA_A[0], SIGMA_A[1], SIGMA_A[2], SIGMA_S_PRIME[0], SIGMA_S_PRIME[1], SIGMA_S_PRIME[2]
    )
}

#[test]
fn semi_infinite_slab_under_uniform_light_returns_rd_times_boundary_transmission() {
    // With the separable BSSRDF S = (1 − F(θo))·Sp·Sw and ∫Sw cos dω = 1, a uniformly lit
    // semi-infinite medium returns L·[F(θo) + (1 − F(θo))·Rd·(1 − F_dr,ext)/c] at every
    // pixel: the boundary's reflection plus the profile's total Rd times the transmission
    // terms, where c = 1 − 2·C1(1/η) from the moment fit and 1 − F_dr,ext its exact value.
    let sky = 1.0f32;
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &slab_scene(sky));
    let ss = scene
        .materials
        .iter()
        .find_map(|m| m.subsurface.as_ref())
        .expect("the medium is translucent");
    let rd = ss.total_reflectance();
    let c_fit = 1.0 - 2.0 * lucent::profile::boundary::fresnel_moment1_fit(1.0 / ETA);
    let c_exact = 1.0 - 2.0 * lucent::profile::boundary::fresnel_moment_exact(1.0 / ETA, 1);
    let mut pixels = Vec::new();
    for y in 4..20 {
        for x in 4..20 {
            let ray = scene
                .camera
                .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            let f =
                lucent::bsdf::fresnel::fresnel_dielectric(ray.dir.dot(-Vec3::Y), ETA as f32) as f64;
            let expected =
                [0, 1, 2].map(|c| sky as f64 * (f + (1.0 - f) * rd[c] as f64 * c_exact / c_fit));
            pixels.push((x, y, expected, 0.0));
        }
    }
    // Model terms beyond noise: 0.1% of each profile's energy lies outside the probe sphere,
    // and the slab is finite (its sides are 200 mm, over 10 probe radii, away).
    assert_matches(&scene, 256, &pixels, 0.02, "translucent slab");
}

#[test]
fn surface_only_scene_builds_and_traces_no_subsurface_machinery() {
    let scene = lucent::scene::load_scene(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/cornell.toml"
    )))
    .unwrap();
    assert!(!scene.plan.needs_subsurface());
    assert_eq!(scene.plan.summary(), "plan: surface lighting only");
    assert!(scene.materials.iter().all(|m| m.subsurface.is_none()));
    let out = render_stats(&scene, 1, 3);
    assert_eq!(out.stats.trace.probe_rays, 0);
}

#[test]
fn unused_translucent_materials_are_not_built_and_used_ones_probe() {
    let dir = tempfile::tempdir().unwrap();
    let text = slab_scene(1.0).replace("[[objects]]", "[materials.spare]\ntype = \"translucent\"\npreset = \"skin-3layer\"\nmodel = \"layered\"\n[[objects]]");
    let scene = scene_from(dir.path(), &text);
    assert_eq!(scene.plan.subsurface.len(), 1);
    assert!(
        scene
            .materials
            .iter()
            .find(|m| m.name == "spare")
            .unwrap()
            .subsurface
            .is_none()
    );
    let out = render_stats(&scene, 2, 3);
    assert!(out.stats.trace.probe_rays > 0 && out.stats.trace.exits_found > 0);
    assert!(out.stats.trace.exits_found <= out.stats.trace.probe_rays);
}

/// A small scene with one translucent object; returns the mean of its pixels over the
/// object's silhouette (centre pixels) and the render stats.
fn check_object(
    dir: &std::path::Path,
    object: &str,
    material: &str,
    light: &str,
) -> (f64, lucent::render::RenderStats) {
    let text = format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 40.0]
target = [0.0, 0.0, 0.0]
fov_deg = 25.0
[film]
width = 32
height = 32
spp = 16
[materials.m]
{material}
{object}
{light}
"#
    );
    let scene = scene_from(dir, &text);
    let out = render_stats(&scene, 16, 3);
    let mut sum = 0.0;
    for y in 12..20 {
        for x in 12..20 {
            sum += out.image.get(x, y).average() as f64;
        }
    }
    (sum / 64.0, out.stats)
}

#[test]
fn hard_cases_render_finite_and_never_black() {
    let dir = tempfile::tempdir().unwrap();
    let marble = "type = \"translucent\"\npreset = \"marble\"";
    let sky = "[[lights]]\ntype = \"environment\"\nradiance = [1.0, 1.0, 1.0]";
    let sphere = "[[objects]]\nshape = \"sphere\"\nsubdivisions = 3\nmaterial = \"m\"\nscale = 6.0";
    // A sphere whose normals and winding point inwards.
    let mut inside_out = lucent::geometry::Mesh::icosphere(3);
    for n in &mut inside_out.normals {
        *n = -*n;
    }
    for t in &mut inside_out.indices {
        t.swap(1, 2);
    }
    let mut text = Vec::new();
    lucent::geometry::obj::write_obj(&inside_out, &mut text).unwrap();
    std::fs::write(dir.path().join("inside_out.obj"), text).unwrap();
    // A sphere with a hole: a cap of triangles removed.
    let mut holed = lucent::geometry::Mesh::icosphere(3);
    let keep: Vec<[u32; 3]> = holed
        .indices
        .iter()
        .copied()
        .filter(|t| holed.positions[t[0] as usize].z < 0.8)
        .collect();
    holed.indices = keep;
    let mut text = Vec::new();
    lucent::geometry::obj::write_obj(&holed, &mut text).unwrap();
    std::fs::write(dir.path().join("holed.obj"), text).unwrap();
    write(dir.path(), "unused", "");
    let cases: Vec<(&str, String, String, String)> = vec![
        ("marble sphere", sphere.into(), marble.into(), sky.into()),
        ("flipped normals", "[[objects]]\nshape = \"mesh\"\nfile = \"inside_out.obj\"\nmaterial = \"m\"\nscale = 6.0".into(), marble.into(), sky.into()),
        ("mesh with a hole", "[[objects]]\nshape = \"mesh\"\nfile = \"holed.obj\"\nmaterial = \"m\"\nscale = 6.0".into(), marble.into(), sky.into()),
        ("concave blob", "[[objects]]\nshape = \"mesh\"\nfile = \"../blob.obj\"\nmaterial = \"m\"\nscale = 6.0".into(), marble.into(), sky.into()),
        ("slab thinner than a mean free path", "[[objects]]\nshape = \"box\"\nmaterial = \"m\"\nscale = [14.0, 14.0, 0.2]".into(), "type = \"translucent\"\nsigma_a = [0.01, 0.02, 0.05]\nsigma_s_prime = [1.0, 1.0, 1.0]".into(), sky.into()),
        ("grazing light", sphere.into(), marble.into(), "[[lights]]\ntype = \"directional\"\ndirection = [1.0, -0.01, 0.0]\nirradiance = [3.0, 3.0, 3.0]".into()),
        ("albedo near one", sphere.into(), "type = \"translucent\"\nsigma_a = [1e-7, 1e-7, 1e-7]\nsigma_s_prime = [1.0, 1.0, 1.0]".into(), sky.into()),
        ("object much smaller than a mean free path", "[[objects]]\nshape = \"sphere\"\nsubdivisions = 3\nmaterial = \"m\"\nscale = 6.0".into(), "type = \"translucent\"\nsigma_a = [0.0001, 0.0001, 0.0001]\nsigma_s_prime = [0.001, 0.001, 0.001]".into(), sky.into()),
    ];
    // The blob mesh the bundled scenes use.
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/meshes/blob.obj"),
        dir.path().join("blob.obj"),
    )
    .unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for f in ["inside_out.obj", "holed.obj"] {
        std::fs::copy(dir.path().join(f), sub.join(f)).unwrap();
    }
    for (name, object, material, light) in cases {
        let (mean, stats) = check_object(&sub, &object, &material, &light);
        assert_eq!(stats.dropped_samples, 0, "{name}: NaN/Inf samples");
        // What a black interior would show. Under the unit sky, the smooth boundary alone
        // reflects F(θ) of it: ((η−1)/(η+1))² = 0.04 at η = 1.5, under 0.042 for the near-normal
        // centre pixels (θ < 21°), so demanding twice that demands light from inside. A delta
        // light reflects off a smooth boundary towards no pixel, so there a black interior
        // shows 0 and any light is subsurface.
        let sky_lit = light.contains("environment");
        let floor = if sky_lit { 2.0 * 0.042 } else { 0.02 };
        assert!(
            mean.is_finite() && mean > floor,
            "{name}: the object is black (mean {mean}, floor {floor})"
        );
    }
}

/// A 400 × 200 × 400 mm block of the translucent material whose fields are `medium`, under
/// a directional light travelling along `direction`, seen straight down.
fn block_under_directional_light(medium: &str, direction: [f64; 3]) -> String {
    let [x, y, z] = direction;
    format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 300.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_deg = 2.0
[film]
width = 16
height = 16
spp = 64
[integrator]
max_depth = 4
[materials.medium]
type = "translucent"
{medium}
[[objects]]
shape = "box"
material = "medium"
translate = [0.0, -100.0, 0.0]
scale = [400.0, 200.0, 400.0]
[[lights]]
type = "directional"
direction = [{x}, {y}, {z}]
irradiance = [2.0, 2.0, 2.0]
"#
    )
}

/// An index-matched, isotropically scattering block under a light straight down.
fn single_scatter_scene(single: bool) -> String {
    block_under_directional_light(
        &format!(
            "ior = 1.0\nsigma_a = [0.5, 0.5, 0.5]\nsigma_s_prime = [0.5, 0.5, 0.5]\nsingle_scattering = {single}"
        ),
        [0.0, -1.0, 0.0],
    )
}

#[test]
fn single_scattering_adds_its_closed_form_and_is_only_sampled_when_asked() {
    // Diffusion: E·Rd·Sw(0) = E·Rd/(cπ). Single scattering, light and view along the normal,
    // η = 1: ∫₀^∞ σs e^{−2σt t} p(−1) E dt = α·E·p/2 = α·E/(8π) for isotropic p = 1/4π.
    let dir = tempfile::tempdir().unwrap();
    let off = scene_from(dir.path(), &single_scatter_scene(false));
    let out = render_stats(&off, 2, 3);
    assert_eq!(out.stats.trace.single_scatter_samples, 0);
    assert!(off.plan.single_scattering.is_empty());
    let on = scene_from(dir.path(), &single_scatter_scene(true));
    assert_eq!(on.plan.single_scattering, vec!["medium".to_string()]);
    assert!(on.plan.summary().contains("single scattering (medium)"));
    let ss = on
        .materials
        .iter()
        .find_map(|m| m.subsurface.as_ref())
        .unwrap();
    let rd = ss.total_reflectance()[0] as f64;
    let c = 1.0 - 2.0 * lucent::profile::boundary::fresnel_moment1_fit(1.0);
    let (e, alpha) = (2.0, 0.5);
    let expected = e * rd / (c * std::f64::consts::PI) + alpha * e / (8.0 * std::f64::consts::PI);
    let pixels: Vec<_> = (2..14)
        .flat_map(|y| (2..14).map(move |x| (x, y, [expected; 3], 0.0)))
        .collect();
    assert_matches(&on, 256, &pixels, 0.02, "diffusion plus single scattering");
    assert!(render_stats(&on, 2, 3).stats.trace.single_scatter_samples > 0);
}

#[test]
fn probe_estimator_is_finite_and_non_negative_over_a_curved_mesh() {
    // Entry points all over an icosphere of radius 5 mm (marble, whose probe radius exceeds
    // it): every exit's weight Sp/pdf is finite and non-negative, and some probes find exits.
    let spec = lucent::profile::ProfileSpec::homogeneous(
        lucent::profile::presets::jensen_2001()["marble"].coefficients(),
    );
    let ss = lucent::bssrdf::Subsurface::new(
        spec.build(lucent::profile::ModelKind::BetterDipole)
            .unwrap(),
        1.5,
        1.0,
        false,
        [2.2, 2.6, 3.0],
    );
    let mut mesh = lucent::geometry::Mesh::icosphere(3);
    for p in &mut mesh.positions {
        *p *= 5.0;
    }
    let accel = lucent::accel::Accel::build(&mesh.positions, &mesh.indices);
    let mut s = lucent::math::Sampler::for_pixel(1, 9);
    let (mut found, mut hits) = (0, Vec::new());
    for _ in 0..20_000 {
        let n = lucent::math::square_to_uniform_sphere(s.next_2d());
        let entry = n * 4.99;
        let frame = lucent::math::Frame::from_normal(n);
        let Some(probe) = ss.propose(
            &Local::Uniform,
            entry,
            &frame,
            s.next_1d(),
            s.next_1d(),
            s.next_1d(),
            0.0,
        ) else {
            continue;
        };
        accel.all_hits(
            &lucent::accel::Ray::new(probe.origin, probe.dir, probe.length),
            |_| true,
            &mut hits,
        );
        for h in &hits {
            let [a, b, c] = mesh.indices[h.triangle as usize].map(|k| mesh.positions[k as usize]);
            let p = a * (1.0 - h.b1 - h.b2) + b * h.b1 + c * h.b2;
            let ng = (b - a).cross(c - a).normalize();
            let pdf = ss.pdf_mm2(&Local::Uniform, entry, &frame, p, ng, hits.len());
            let sp = ss.profile_rgb(&Local::Uniform, &Local::Uniform, entry, n, p, p.normalize());
            for v in sp {
                let w = v / pdf;
                assert!(
                    w.is_finite() && w >= 0.0 && pdf > 0.0,
                    "weight {w} (Sp {v}, pdf {pdf})"
                );
            }
            found += 1;
        }
    }
    assert!(found > 10_000, "{found} exits");
}

/// A forward-scattering block behind a smooth boundary of index `eta`, under a light
/// `theta_deg` off the normal.
fn refracting_single_scatter_scene(eta: f64, theta_deg: f64) -> String {
    let (s, c) = theta_deg.to_radians().sin_cos();
    block_under_directional_light(
        &format!(
            "ior = {eta}\nsigma_a = [0.2, 0.4, 0.8]\nsigma_s_prime = [0.6, 0.6, 0.6]\ng = 0.4\nsingle_scattering = true"
        ),
        [s, -c, 0.0],
    )
}

#[test]
fn single_scattering_through_a_refracting_boundary_matches_the_exact_slab_integral() {
    // View along the normal (μc = μ′c = 1), light at μl outside, μ′l after refraction. Light
    // scattered once at depth z, summed over z (Hanrahan & Krueger 1993; Jensen et al. 2001,
    // eq. 9 with the refracted distance z/μ′l), leaves with
    //   L₁ = T(μc)·T(μl)·σs·p(−ω′l·ωc)·E·μl / (η²·σt·(μ′l + μ′c)),
    // the η² being radiance's loss on leaving the denser medium. Diffusion adds
    // T(μc)·R·Sw(μl)·μl·E from the separable BSSRDF.
    let dir = tempfile::tempdir().unwrap();
    for eta in [1.5, 1.33] {
        for theta_deg in [0.0f64, 50.0] {
            let scene = scene_from(dir.path(), &refracting_single_scatter_scene(eta, theta_deg));
            let ss = scene
                .materials
                .iter()
                .find_map(|m| m.subsurface.as_ref())
                .unwrap();
            let single = ss.single.expect("single scattering is on");
            let fresnel = lucent::profile::boundary::fresnel_inside;
            let mu_l = theta_deg.to_radians().cos();
            let mu_l_in = (1.0 - (1.0 - mu_l * mu_l) / (eta * eta)).sqrt();
            // Transmission from outside equals transmission from inside at the refracted angle.
            let (t_c, t_l) = (1.0 - fresnel(1.0, eta), 1.0 - fresnel(mu_l_in, eta));
            // Propagation directions: in along −ω′l, out along +z; their cosine is −μ′l.
            let cos_phase = -mu_l_in;
            let e = 2.0;
            let expected: [f64; 3] = [0, 1, 2].map(|c| {
                let (sigma_s, sigma_t, g) = single[c];
                let p = lucent::profile::single::henyey_greenstein(cos_phase, g);
                let l1 =
                    t_c * t_l * sigma_s * p * e * mu_l / (eta * eta * sigma_t * (mu_l_in + 1.0));
                let diffusion = t_c
                    * ss.total_reflectance().to_array()[c] as f64
                    * ss.exit_lobe(mu_l as f32) as f64
                    * mu_l
                    * e;
                l1 + diffusion
            });
            let pixels: Vec<_> = (2..14)
                .flat_map(|y| (2..14).map(move |x| (x, y, expected, 0.0)))
                .collect();
            assert_matches(
                &scene,
                256,
                &pixels,
                // The expectation uses the material's own R and Sw, so what remains is the
                // 0.1% of the profile beyond the probe radius and the block's finite size.
                0.005,
                &format!("single scattering at η = {eta}, light {theta_deg}° off the normal"),
            );
        }
    }
}
