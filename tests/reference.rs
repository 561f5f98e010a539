//! The random-walk reference against exact radiative transfer, and the dipole against it.

mod common;

use lucent::reference::chandrasekhar::plane_albedo;
use lucent::reference::random_walk::{SlabMedium, simulate};

fn half_space(omega: f64, g: f64, eta: f64) -> SlabMedium {
    SlabMedium {
        sigma_a: 1.0 - omega,
        sigma_s: omega,
        g,
        eta_top: eta,
        eta_bottom: eta,
        thickness_mm: f64::INFINITY,
    }
}

#[test]
fn half_space_reflectance_matches_chandrasekhar() {
    // Index-matched, isotropic, normal incidence: the plane albedo 1 − H(1)√(1 − ω) is exact.
    for (omega, walks) in [(0.5, 200_000), (0.9, 200_000), (0.99, 100_000)] {
        let tally = simulate(&half_space(omega, 0.0, 1.0), walks, 11, 0.1, 10);
        let (r, err) = tally.reflectance();
        let exact = plane_albedo(omega, 1.0);
        assert!(
            (r - exact).abs() < 4.0 * err + 1e-4,
            "ω = {omega}: walk {r} ± {err}, exact {exact}"
        );
    }
}

/// The walk's reflectance and transmittance must equal `expected` within 4 standard errors
/// plus `tolerance`, what the reference itself leaves open (half its last published digit, or
/// the adding-doubling discretization).
fn assert_walk_matches(
    m: &SlabMedium,
    walks: u64,
    expected: (f64, f64),
    tolerance: f64,
    what: &str,
) {
    let tally = simulate(m, walks, 17, 0.1, 10);
    let (r, r_err) = tally.reflectance();
    let (t, t_err) = tally.transmittance();
    let r = r + tally.specular;
    assert!(
        (r - expected.0).abs() < 4.0 * r_err + tolerance,
        "{what}: walk R = {r} ± {r_err}, reference {}",
        expected.0
    );
    assert!(
        (t - expected.1).abs() < 4.0 * t_err + tolerance,
        "{what}: walk T = {t} ± {t_err}, reference {}",
        expected.1
    );
}

#[test]
fn walk_reproduces_published_radiative_transfer_values() {
    // The MCML manual (Wang & Jacques 1992, chapter 6) collects the published references.
    // Table 6.1, van de Hulst 1980: an index-matched, forward-scattering slab, μa = 1,
    // μs = 9 mm⁻¹, g = 0.75, d = 0.2 mm: Rd = 0.09739, Tt = 0.66096.
    let matched_forward = SlabMedium {
        sigma_a: 1.0,
        sigma_s: 9.0,
        g: 0.75,
        eta_top: 1.0,
        eta_bottom: 1.0,
        thickness_mm: 0.2,
    };
    assert_walk_matches(
        &matched_forward,
        200_000,
        (0.09739, 0.66096),
        5e-6,
        "Table 6.1",
    );
    // Table 6.2, Giovanelli 1955: a mismatched (n = 1.5), isotropic half-space, a = 0.9:
    // total reflectance with the 0.04 specular 0.2600, to one unit of its last digit.
    assert_walk_matches(
        &half_space(0.9, 0.0, 1.5),
        200_000,
        (0.2600, 0.0),
        1e-4,
        "Table 6.2",
    );
}

#[test]
fn layered_walk_reproduces_the_published_three_layer_tissue() {
    // The MCML manual (Wang & Jacques 1992, chapter 6, Tables 6.6 and 6.7): three layers of
    // n = 1.37 in air, (μa, μs, g, d) = (0.1, 10, 0.9, 1), (0.1, 1, 0, 1), (0.2, 1, 0.7, 2) in
    // mm⁻¹ and mm. Rd: MCML 0.2375, Gardner 0.2381; Tt: MCML 0.0965, Gardner 0.0974. No
    // standard errors were published, so the walk must lie within 4 of its own standard errors
    // of their mean, widened by their spread.
    use lucent::reference::random_walk::{StackLayer, simulate_stack};
    let layer = |sigma_a, sigma_s, g, thickness_mm| StackLayer {
        sigma_a,
        sigma_s,
        g,
        thickness_mm,
    };
    let layers = [
        layer(0.1, 10.0, 0.9, 1.0),
        layer(0.1, 1.0, 0.0, 1.0),
        layer(0.2, 1.0, 0.7, 2.0),
    ];
    let tally = simulate_stack(&layers, 1.37, 1.37, 100_000, 23, 0.1, 10);
    let (r, r_err) = tally.reflectance();
    let (t, t_err) = tally.transmittance();
    let (r_ref, r_spread) = ((0.2375 + 0.2381) / 2.0, 0.0006);
    let (t_ref, t_spread) = ((0.0965 + 0.0974) / 2.0, 0.0009);
    assert!(
        (r - r_ref).abs() < 4.0 * r_err + r_spread,
        "Rd = {r} ± {r_err}, published {r_ref} ± {r_spread}"
    );
    assert!(
        (t - t_ref).abs() < 4.0 * t_err + t_spread,
        "Tt = {t} ± {t_err}, published {t_ref} ± {t_spread}"
    );
}

#[test]
fn walk_matches_adding_doubling_where_no_table_reaches() {
    // Mismatched and strongly forward-scattering, the combination skin and milk need: the
    // adding-doubling solution (its discretization error is below 1e-4, checked in its own
    // tests) against the walk, a slab and a half-space.
    use lucent::reference::adding_doubling::{AdSlab, normal_incidence};
    for (omega, g, eta, thickness_mm, walks) in [
        (0.95, 0.9, 1.4, 4.0, 200_000),
        (0.99, 0.8, 1.33, f64::INFINITY, 100_000),
    ] {
        let ad = normal_incidence(
            &AdSlab {
                albedo: omega,
                optical_thickness: thickness_mm,
                g,
                eta_top: eta,
                eta_bottom: eta,
            },
            24,
        );
        let m = SlabMedium {
            sigma_a: 1.0 - omega,
            sigma_s: omega,
            g,
            eta_top: eta,
            eta_bottom: eta,
            thickness_mm,
        };
        assert_walk_matches(
            &m,
            walks,
            (ad.specular + ad.reflectance, ad.transmittance),
            1e-4,
            &format!("ω = {omega}, g = {g}, η = {eta}, d = {thickness_mm} mfp"),
        );
    }
}

#[test]
fn conservative_slab_conserves_energy_through_mismatched_boundaries() {
    // No absorption: every walk leaves, through the top or the bottom, with the weight it
    // entered with, whatever the phase function and the Fresnel boundaries.
    for g in [0.0, 0.9, -0.5] {
        let m = SlabMedium {
            sigma_a: 0.0,
            sigma_s: 5.0,
            g,
            eta_top: 1.4,
            eta_bottom: 1.0,
            thickness_mm: 2.0,
        };
        let t = simulate(&m, 20_000, 3, 0.1, 10);
        let entered = 1.0 - t.specular;
        let total = t.reflectance().0 + t.transmittance().0;
        assert!(
            (total - entered).abs() < 1e-12,
            "g = {g}: R + T = {total}, entered {entered}"
        );
    }
}

#[test]
fn albedo_near_one_walks_finish_long_and_unbiased() {
    let omega = 0.9999;
    let t = simulate(&half_space(omega, 0.0, 1.0), 40_000, 5, 0.1, 10);
    let (r, err) = t.reflectance();
    let exact = plane_albedo(omega, 1.0);
    assert!(
        t.longest_walk > 10_000,
        "longest walk {} bounces",
        t.longest_walk
    );
    assert!(
        (r - exact).abs() < 4.0 * err + 1e-4,
        "walk {r} ± {err}, exact {exact}"
    );
}

#[test]
fn dipole_error_against_the_walk_grows_as_albedo_falls() {
    // Diffusion is exact only in the limit of high albedo; its relative error in the total
    // reflectance of a half-space (here normal incidence, index-matched, isotropic) grows as
    // absorption rises. The walk is the reference. The bound on the dipole's error is known
    // exactly here: Chandrasekhar's solution 1 − H(1)√(1 − ω) (1960, chapter V) is the true
    // value, so the dipole may differ from the walk by |dipole − exact| plus the walk's noise.
    // (To first order in √(1 − ω) that is (H(1) − (5/3)√3)·√(1 − ω) = 0.021√(1 − ω): H(1) =
    // 2.908 against the dipole's 2.887 of Jensen et al. 2001's Rd with A = 1.)
    let mut previous = 0.0;
    let mut report = Vec::new();
    for omega in [0.999, 0.99, 0.9, 0.7] {
        let (walk, err) =
            simulate(&half_space(omega, 0.0, 1.0), 100_000, 17, 0.1, 10).reflectance();
        let c = lucent::profile::Coefficients {
            sigma_a: 1.0 - omega,
            sigma_s: omega,
            g: 0.0,
            eta: 1.0,
        };
        let dipole = lucent::profile::dipole::Dipole::new(&c, lucent::profile::FdrMethod::Exact)
            .total_reflectance();
        let relative = (dipole - walk).abs() / walk;
        let known = (dipole - plane_albedo(omega, 1.0)).abs();
        assert!(
            (dipole - walk).abs() < known + 4.0 * err,
            "ω = {omega}: dipole {dipole} against walk {walk} ± {err}; known error {known}"
        );
        report.push(format!(
            "ω = {omega}: dipole {dipole:.4}, walk {walk:.4} ± {err:.4}, error {:.1}%",
            100.0 * relative
        ));
        assert!(relative > previous, "{}", report.join("; "));
        previous = relative;
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn random_walk_in_the_renderer_matches_chandrasekhar() {
    // An index-matched half-space (a 400 mm block, 100 mean free paths deep) under a uniform
    // sky of radiance L, seen along its normal: by reciprocity the radiance leaving along μ is
    // L times the plane albedo for incidence μ, here L·(1 − H(1)√(1 − ω)), per channel.
    let omega = [0.5, 0.9, 0.99];
    let text = format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 300.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_deg = 1.0
[film]
width = 8
height = 8
spp = 64
[integrator]
max_depth = 16
[materials.medium]
type = "translucent"
model = "random-walk"
ior = 1.0
sigma_a = [{}, {}, {}]
sigma_s_prime = [{}, {}, {}]
[[objects]]
shape = "box"
material = "medium"
translate = [0.0, -200.0, 0.0]
scale = [400.0, 400.0, 400.0]
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#,
        1.0 - omega[0],
        1.0 - omega[1],
        1.0 - omega[2],
        omega[0],
        omega[1],
        omega[2]
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let scene = lucent::scene::load_scene(&dir.path().join("s.toml")).unwrap();
    assert!(scene.materials[0].volume.is_some() && scene.materials[0].subsurface.is_none());
    let out = common::render_stats(&scene, 4096, 1);
    assert!(out.stats.trace.walk_steps > 0 && out.stats.trace.probe_rays == 0);
    // All 64 pixels see the same thing: their spread estimates the noise of their mean.
    common::assert_half_space_albedo(&out.image, omega);
}

#[test]
fn profile_accuracy_report_comes_from_real_walks() {
    // End to end through the CLI: numbers are the library's models against fresh walks; the
    // walk's Rd has the planar walk's value for the same medium, and the dipole is within the
    // few percent diffusion theory leaves at marble's albedo (0.999).
    let v = common::lucent_json(&[
        "accuracy",
        "--profile",
        "marble",
        "--walks",
        "20000",
        "--model",
        "dipole",
        "--json",
    ]);
    let spec = lucent::profile::ProfileSpec::homogeneous(
        lucent::profile::presets::jensen_2001()["marble"].coefficients(),
    );
    let dipole = spec.build(lucent::profile::ModelKind::Dipole).unwrap();
    for c in 0..3 {
        let ch = &v["models"][0]["channels"][c];
        assert!(
            (ch["model_rd"].as_f64().unwrap() - dipole.channels[c].total_reflectance()).abs()
                < 1e-12
        );
        let (walk, err) = (
            ch["walk_rd"].as_f64().unwrap(),
            ch["walk_rd_stderr"].as_f64().unwrap(),
        );
        assert!(err > 0.0 && err < 0.01, "stderr {err}");
        assert!(
            ch["rd_relative_error"].as_f64().unwrap().abs() < 0.03,
            "dipole vs walk: {ch}"
        );
        let profile_error = ch["profile_error"].as_f64().unwrap();
        assert!(
            profile_error.is_finite() && profile_error > 0.0 && profile_error < 0.5,
            "{profile_error}"
        );
        assert!(walk > 0.7 && walk < 0.9);
    }
    let (code, _, err) = common::lucent(&["accuracy", "--profile", "skin-3layer"]);
    assert!(code != 0 && err.contains("homogeneous"), "{err}");
}

#[test]
fn layered_interior_in_the_renderer_matches_the_planar_stack() {
    // Skin-like layers inside one object: a sphere of 500 mm radius (locally a half-space for
    // light that diffuses a few mm) with interfaces 1 and 2 mm below its surface, seen
    // head-on under a unit sky, must show per channel the planar walk's total reflectance
    // (reciprocity, as above), specular included. The planar stack walk is itself checked
    // against the published three-layer tissue. Channels differ in absorption, so the
    // chromatic free-path MIS crosses the interfaces too.
    use lucent::reference::random_walk::{StackLayer, simulate_stack};
    let absorption = [1.0, 2.0, 0.5];
    // (σa, σs, g, d) of each layer for absorption factor 1, mm⁻¹ and mm.
    let layers = [
        (0.1, 10.0, 0.9, 1.0),
        (0.1, 1.0, 0.0, 1.0),
        (0.2, 1.0, 0.7, f64::INFINITY),
    ];
    let eta = 1.4;
    let layer_toml: Vec<String> = layers
        .iter()
        .map(|(sa, ss, g, d)| {
            let thickness = if d.is_finite() {
                format!(", thickness_mm = {d}")
            } else {
                String::new()
            };
            format!(
                "{{ sigma_a = [{}, {}, {}], sigma_s_prime = [{s}, {s}, {s}], g = {g}{thickness} }}",
                sa * absorption[0],
                sa * absorption[1],
                sa * absorption[2],
                s = ss * (1.0 - g),
            )
        })
        .collect();
    let text = format!(
        r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 2000.0]
target = [0.0, 0.0, 0.0]
fov_deg = 0.05
[film]
width = 8
height = 8
spp = 1
[materials.skin]
type = "translucent"
model = "random-walk"
ior = {eta}
layers = [{}]
[[objects]]
shape = "sphere"
subdivisions = 5
material = "skin"
scale = 500.0
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#,
        layer_toml.join(", ")
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let scene = lucent::scene::load_scene(&dir.path().join("s.toml")).unwrap();
    let volume = scene.materials[0].volume.as_ref().unwrap();
    assert_eq!(volume.layers.len(), 3);
    let out = common::render_stats(&scene, 512, 5);
    // At coordinates of 500 (ulps of 3e-5 mm) a few walks out of 32768 round out of the
    // mesh and are ended; allow 0.1%, a tenth of the tolerance below.
    assert!(out.stats.trace.walks_escaped * 1000 < 64 * 512);
    for c in 0..3 {
        let stack: Vec<StackLayer> = layers
            .iter()
            .map(|&(sa, ss, g, d)| StackLayer {
                sigma_a: sa * absorption[c],
                sigma_s: ss,
                g,
                thickness_mm: d,
            })
            .collect();
        let tally = simulate_stack(&stack, eta, eta, 100_000, 31 + c as u64, 0.1, 10);
        let (r, r_err) = tally.reflectance();
        let expected = r + tally.specular;
        let (mean, err) = common::uniform_image_mean(&out.image, c);
        // 4 standard errors of the difference, plus 1e-3 (a tenth of a percent of a
        // reflectance near 0.4 to 0.6) for the 0.1% of walks that rounding lets escape at
        // these coordinates and for the facets' 0.03 rad kinks within a diffusion length.
        assert!(
            (mean - expected).abs() < 4.0 * (err * err + r_err * r_err).sqrt() + 1e-3,
            "channel {c}: rendered {mean} ± {err}, planar stack {expected} ± {r_err}"
        );
    }
}

#[test]
fn diffusion_plus_single_scattering_is_the_walks_total() {
    // With single scattering on, a profile is reduced to the multiple-scattering part, so
    // that its total plus the once-scattered light is the medium's total: checked against
    // the planar walk (an independent Monte Carlo solution) at three indices, for the
    // half-space models and, through a 1 mm slab, for the multipole's R and T. The walk's
    // own once-scattered tally checks the single-scattering total the split subtracts.
    use lucent::profile::split::{rendered_apart, slab_totals};
    use lucent::profile::{Coefficients, ModelKind, ProfileSpec};
    let walks = 200_000;
    for eta in [1.0, 1.33, 1.5] {
        let c = Coefficients {
            sigma_a: 0.1,
            sigma_s: 2.0,
            g: 0.3,
            eta,
        };
        for thickness_mm in [f64::INFINITY, 1.0] {
            let medium = SlabMedium {
                sigma_a: c.sigma_a,
                sigma_s: c.sigma_s,
                g: c.g,
                eta_top: eta,
                eta_bottom: eta,
                thickness_mm,
            };
            let tally = simulate(&medium, walks, 23, 0.1, 10);
            let entered = 1.0 - tally.specular;
            let (r, r_err) = tally.reflectance();
            let (t, t_err) = tally.transmittance();
            let (r, r_err, t, t_err) = (r / entered, r_err / entered, t / entered, t_err / entered);
            let (r1, _) = slab_totals(&c, thickness_mm, eta);
            let walk_r1 = tally.single_reflectance() / entered;
            // The once-scattered tally is a part of the reflected weight: its error is below
            // the whole's; 2e-4 is the adding-doubling's convergence at 16 nodes.
            assert!(
                (walk_r1 - r1).abs() < 4.0 * r_err + 2e-4,
                "η = {eta}, d = {thickness_mm}: walk R₁ {walk_r1}, closed form {r1}"
            );
            let mut spec = ProfileSpec::homogeneous([c; 3]);
            let models: &[ModelKind] = if thickness_mm.is_finite() {
                spec.thickness_mm = Some(thickness_mm);
                &[ModelKind::Multipole]
            } else {
                &[
                    ModelKind::Dipole,
                    ModelKind::BetterDipole,
                    ModelKind::Burley,
                ]
            };
            for &kind in models {
                let profile = spec
                    .build(kind)
                    .unwrap()
                    .multiple_scattering_only(&spec, kind);
                let ch = &profile.channels[0];
                let apart = rendered_apart(&spec, kind)[0];
                let total_r = ch.total_reflectance() + apart.0;
                let total_t = ch.total_transmittance() + apart.1;
                assert!(
                    (total_r - r).abs() < 4.0 * r_err + 2e-4,
                    "{kind:?}, η = {eta}, d = {thickness_mm}: diffusion + single R {total_r}, walk {r} ± {r_err}"
                );
                if thickness_mm.is_finite() {
                    assert!(
                        (total_t - t).abs() < 4.0 * t_err + 2e-4,
                        "{kind:?}, η = {eta}: diffusion + single T {total_t}, walk {t} ± {t_err}"
                    );
                }
                eprintln!(
                    "{kind:?} η = {eta} d = {thickness_mm}: R {total_r:.5} vs walk {r:.5} ± {r_err:.5}; model alone {:.5}; R1 {r1:.5} (walk {walk_r1:.5})",
                    ch.model.total_reflectance()
                );
            }
        }
    }
}
