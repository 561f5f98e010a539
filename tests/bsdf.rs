//! The surface layer: every sampler against its pdf (chi-square), energy (white furnace),
//! reciprocity, positivity, Fresnel closed forms and the hard cases.

use glam::{Vec2, Vec3};
use lucent::Rgb;
use lucent::bsdf::beckmann::SmithG1;
use lucent::bsdf::fresnel::{Fresnel, dielectric_f0, fresnel_dielectric, fresnel_schlick};
use lucent::bsdf::microfacet::{Beckmann, Gaussian, Ggx, Microfacet};
use lucent::bsdf::*;
use lucent::math::{Measure, Sampler};
use lucent::stats::{chi2_sphere, sidak_alpha};
use std::f64::consts::PI;

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

fn ggx(ax: f32, ay: f32) -> Microfacet {
    Microfacet::Ggx(Ggx {
        alpha_x: ax,
        alpha_y: ay,
    })
}

fn beckmann(ax: f32, ay: f32, g1: SmithG1) -> Microfacet {
    Microfacet::Beckmann(lucent::bsdf::beckmann::Beckmann {
        alpha_x: ax,
        alpha_y: ay,
        g1,
    })
}

/// Every sampled model, at roughness from 0.05 to 1 and indices above and below 1.
fn sampled_models() -> Vec<(String, Bsdf)> {
    let mut out: Vec<(String, Bsdf)> = Vec::new();
    let grey = Rgb::new(0.8, 0.6, 0.4);
    out.push(("lambert".into(), Bsdf::Lambert(Lambert { albedo: grey })));
    for sigma in [0.3f32, 1.0] {
        out.push((
            format!("oren-nayar qualitative σ={sigma}"),
            Bsdf::OrenNayar(OrenNayar {
                albedo: grey,
                sigma,
                model: OrenNayarModel::Qualitative,
            }),
        ));
        out.push((
            format!("oren-nayar full σ={sigma}"),
            Bsdf::OrenNayar(OrenNayar {
                albedo: grey,
                sigma,
                model: OrenNayarModel::Full,
            }),
        ));
    }
    for m in [0.05f32, 0.3, 1.0] {
        out.push((
            format!("cook-torrance beckmann m={m}"),
            Bsdf::CookTorrance(CookTorrance {
                diffuse: grey,
                d: 0.3,
                distribution: CookTorranceD::Beckmann(Beckmann { alpha: m }),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
            }),
        ));
    }
    for m in [0.1f32, 0.5] {
        out.push((
            format!("cook-torrance gaussian m={m}"),
            Bsdf::CookTorrance(CookTorrance {
                diffuse: grey,
                d: 0.0,
                distribution: CookTorranceD::Gaussian(Gaussian::new(m)),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
            }),
        ));
    }
    let (au_eta, au_k) = metals::metal("Au").unwrap();
    for (ax, ay) in [(0.05f32, 0.05f32), (0.3, 0.3), (1.0, 1.0), (0.1, 0.5)] {
        out.push((
            format!("ggx conductor α=({ax},{ay})"),
            Bsdf::GgxReflection(GgxReflection {
                distribution: ggx(ax, ay),
                fresnel: Fresnel::Conductor {
                    eta: au_eta,
                    k: au_k,
                },
                correlated: true,
            }),
        ));
    }
    for (alpha, eta, correlated) in [
        (0.05f32, 1.5f32, true),
        (0.3, 1.5, true),
        (1.0, 1.5, false),
        (0.3, 1.0 / 1.5, true),
        (0.5, 1.33, false),
    ] {
        out.push((
            format!("ggx dielectric α={alpha} η={eta:.3} correlated={correlated}"),
            Bsdf::GgxDielectric(GgxDielectric {
                distribution: ggx(alpha, alpha),
                eta,
                correlated,
            }),
        ));
    }
    for (ax, ay, g1) in [
        (0.05f32, 0.05f32, SmithG1::Exact),
        (0.3, 0.3, SmithG1::WalterRational),
        (1.0, 1.0, SmithG1::Exact),
        (0.1, 0.5, SmithG1::Exact),
    ] {
        out.push((
            format!("beckmann conductor α=({ax},{ay}) {g1:?}"),
            Bsdf::GgxReflection(GgxReflection {
                distribution: beckmann(ax, ay, g1),
                fresnel: Fresnel::Conductor {
                    eta: au_eta,
                    k: au_k,
                },
                correlated: true,
            }),
        ));
    }
    for (alpha, eta, correlated, g1) in [
        (0.05f32, 1.5f32, true, SmithG1::Exact),
        (0.3, 1.0 / 1.5, false, SmithG1::WalterRational),
        (0.6, 1.33, true, SmithG1::Exact),
    ] {
        out.push((
            format!("beckmann dielectric α={alpha} η={eta:.3} correlated={correlated} {g1:?}"),
            Bsdf::GgxDielectric(GgxDielectric {
                distribution: beckmann(alpha, alpha, g1),
                eta,
                correlated,
            }),
        ));
    }
    out.push((
        "ggx dielectric anisotropic".into(),
        Bsdf::GgxDielectric(GgxDielectric {
            distribution: ggx(0.1, 0.4),
            eta: 1.5,
            correlated: true,
        }),
    ));
    let c = Rgb::new(0.9, 0.5, 0.2);
    for (r, p) in [(0.09f32, 1.0f32), (0.25, 0.3), (0.64, 1.0), (0.8, 0.6)] {
        out.push((
            format!("schlick r={r} p={p}"),
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(c, r, p),
                bottom: None,
            }),
        ));
    }
    out.push((
        "schlick two-layer".into(),
        Bsdf::Schlick(Schlick {
            top: SchlickLayer::new(Rgb::splat(0.05), 0.04, 1.0),
            bottom: Some(SchlickLayer::new(c, 0.81, 1.0)),
        }),
    ));
    out
}

/// Incident directions: near normal, 60°, grazing; from below too for the transmissive ones.
fn incident_directions(bsdf: &Bsdf) -> Vec<(String, Vec3)> {
    let mut v = vec![
        ("near normal".to_string(), dir(0.1, 0.3)),
        ("60°".to_string(), dir(60f32.to_radians(), 0.3)),
        ("grazing 85°".to_string(), dir(85f32.to_radians(), 0.3)),
    ];
    if bsdf.flags().contains(LobeFlags::TRANSMISSION) {
        v.push(("from below 40°".to_string(), -dir(40f32.to_radians(), 1.1)));
        v.push(("from below 75°".to_string(), -dir(75f32.to_radians(), 1.1)));
    }
    v
}

fn all_cases() -> Vec<(String, Bsdf, Vec3)> {
    sampled_models()
        .into_iter()
        .flat_map(|(name, b)| {
            incident_directions(&b)
                .into_iter()
                .map(move |(d, wo)| (format!("{name}, {d}"), b.clone(), wo))
        })
        .collect()
}

fn chi2_cases(filter: impl Fn(&str) -> bool) {
    let cases = all_cases();
    // Šidák over every chi-square case of the suite: a family-wise false-failure rate of 1%.
    let alpha = sidak_alpha(0.01, cases.len());
    let mut failures = Vec::new();
    for (i, (name, bsdf, wo)) in cases.iter().enumerate().filter(|(_, c)| filter(&c.0)) {
        let outcome = chi2_sphere(
            |s: &mut Sampler| {
                let (ul, u) = (s.next_1d(), s.next_2d());
                bsdf.sample(*wo, ul, u, TransportMode::Radiance)
                    .filter(|b| b.measure == Measure::SolidAngle)
                    .map(|b| b.wi_local)
            },
            |w| bsdf.pdf(*wo, w) as f64,
            200_000,
            10,
            i as u64,
        );
        if !outcome.passes(alpha) {
            failures.push(format!(
                "{name}: p = {:.3e} (α = {alpha:.1e}), χ² = {:.1}, dof = {}",
                outcome.p_value, outcome.statistic, outcome.degrees_of_freedom
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "samplers disagree with their pdfs:\n{}",
        failures.join("\n")
    );
}

#[test]
fn chi2_diffuse_models() {
    chi2_cases(|n| n.starts_with("lambert") || n.starts_with("oren"));
}

#[test]
fn chi2_beckmann_conductor_and_dielectric() {
    chi2_cases(|n| n.starts_with("beckmann"));
}

#[test]
fn chi2_cook_torrance() {
    chi2_cases(|n| n.starts_with("cook"));
}

#[test]
fn chi2_ggx_conductor() {
    chi2_cases(|n| n.starts_with("ggx conductor"));
}

#[test]
fn chi2_ggx_dielectric() {
    chi2_cases(|n| n.starts_with("ggx dielectric"));
}

#[test]
fn chi2_schlick() {
    chi2_cases(|n| n.starts_with("schlick"));
}

/// Directional albedo by sampling: the mean weight f·|cos|/pdf (delta lobes included), in
/// importance mode (no 1/η² on refraction), with its standard error.
fn albedo_mc(b: &Bsdf, wo: Vec3, n: usize, seed: u64) -> (f64, f64) {
    let (total, err, _) = albedo_mc_split(b, wo, n, seed);
    (total, err)
}

/// As `albedo_mc`, also returning the part carried by delta lobes, which quadrature of `eval`
/// cannot see.
fn albedo_mc_split(b: &Bsdf, wo: Vec3, n: usize, seed: u64) -> (f64, f64, f64) {
    let mut s = Sampler::for_pixel(seed, 2);
    let (mut sum, mut sq, mut delta) = (0.0, 0.0, 0.0);
    for _ in 0..n {
        if let Some(x) = b.sample(wo, s.next_1d(), s.next_2d(), TransportMode::Importance) {
            let w = x.weight().average() as f64;
            sum += w;
            sq += w * w;
            if x.is_delta() {
                delta += w;
            }
        }
    }
    let m = sum / n as f64;
    (
        m,
        ((sq / n as f64 - m * m).max(0.0) / n as f64).sqrt(),
        delta / n as f64,
    )
}

/// Directional albedo by quadrature of eval·|cos θi| over the sphere (midpoint rule in θ, φ).
fn albedo_quadrature(b: &Bsdf, wo: Vec3, n_theta: usize) -> f64 {
    let n_phi = 2 * n_theta;
    let (dt, dp) = (PI / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut sum = 0.0;
    for i in 0..n_theta {
        let t = (i as f64 + 0.5) * dt;
        for j in 0..n_phi {
            let wi = dir(t as f32, ((j as f64 + 0.5) * dp) as f32);
            sum +=
                (b.eval(wo, wi, TransportMode::Importance).average() * wi.z.abs()) as f64 * t.sin();
        }
    }
    sum * dt * dp
}

/// The models that conserve energy as measured (`lucent bsdf-table`), with F = 1 or a white
/// albedo. Oren-Nayar, Cook-Torrance and Schlick do not, and are measured below instead.
fn white_models() -> Vec<(String, Bsdf, bool)> {
    let mut v: Vec<(String, Bsdf, bool)> = vec![(
        "lambert".into(),
        Bsdf::Lambert(Lambert { albedo: Rgb::WHITE }),
        true,
    )];
    for alpha in [0.2f32, 0.5, 1.0] {
        for correlated in [true, false] {
            v.push((
                format!("ggx F=1 α={alpha} correlated={correlated}"),
                Bsdf::GgxReflection(GgxReflection {
                    distribution: ggx(alpha, alpha),
                    fresnel: Fresnel::One,
                    correlated,
                }),
                true,
            ));
        }
        for eta in [1.5f32, 1.0 / 1.5] {
            v.push((
                format!("ggx dielectric α={alpha} η={eta:.3}"),
                Bsdf::GgxDielectric(GgxDielectric {
                    distribution: ggx(alpha, alpha),
                    eta,
                    correlated: true,
                }),
                true,
            ));
        }
    }
    v.push((
        "ggx F=1 anisotropic".into(),
        Bsdf::GgxReflection(GgxReflection {
            distribution: ggx(0.2, 0.8),
            fresnel: Fresnel::One,
            correlated: true,
        }),
        true,
    ));
    v
}

#[test]
fn white_furnace_energy_conserving_models_never_exceed_one() {
    let mut report = Vec::new();
    for (name, b, conserving) in white_models() {
        assert!(conserving);
        for theta in [0.0f32, 30.0, 60.0, 75.0, 85.0, 89.0] {
            let wo = dir(theta.to_radians(), 0.4);
            let (a, err) = albedo_mc(&b, wo, 100_000, 3);
            // 5 standard errors of slack for the estimate itself.
            assert!(
                a <= 1.0 + 5.0 * err + 1e-6,
                "{name} at {theta}°: albedo {a} ± {err}"
            );
            report.push(format!("{name} {theta}° {a:.4}"));
        }
    }
    // Lambert's weights are exactly ρ: its albedo is exactly 1 with ρ = 1.
    let (a, err) = albedo_mc(
        &Bsdf::Lambert(Lambert { albedo: Rgb::WHITE }),
        dir(0.7, 0.0),
        10_000,
        1,
    );
    assert!((a - 1.0).abs() < 1e-6 && err < 1e-6, "{a}");
    let (a, _) = albedo_mc(
        &Bsdf::Lambert(Lambert {
            albedo: Rgb::splat(0.37),
        }),
        dir(1.2, 0.0),
        10_000,
        1,
    );
    assert!((a - 0.37).abs() < 1e-6, "{a}");
}

#[test]
fn sampling_and_evaluation_agree_on_the_albedo() {
    // The mean sample weight and the quadrature of f·cos are two independent computations of
    // the same integral; lobes wide enough for a 400×800 grid to resolve.
    let (au_eta, au_k) = metals::metal("Cu").unwrap();
    let models: Vec<(&str, Bsdf)> = vec![
        (
            "oren-nayar full",
            Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::splat(0.9),
                sigma: 0.6,
                model: OrenNayarModel::Full,
            }),
        ),
        (
            "ggx copper",
            Bsdf::GgxReflection(GgxReflection {
                distribution: ggx(0.4, 0.25),
                fresnel: Fresnel::Conductor {
                    eta: au_eta,
                    k: au_k,
                },
                correlated: false,
            }),
        ),
        (
            "ggx dielectric",
            Bsdf::GgxDielectric(GgxDielectric {
                distribution: ggx(0.5, 0.5),
                eta: 1.5,
                correlated: true,
            }),
        ),
        (
            "ggx dielectric inside",
            Bsdf::GgxDielectric(GgxDielectric {
                distribution: ggx(0.4, 0.4),
                eta: 1.0 / 1.33,
                correlated: false,
            }),
        ),
        (
            "cook-torrance",
            Bsdf::CookTorrance(CookTorrance {
                diffuse: Rgb::splat(0.5),
                d: 0.4,
                distribution: CookTorranceD::Beckmann(Beckmann { alpha: 0.4 }),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
            }),
        ),
        (
            "cook-torrance gaussian",
            Bsdf::CookTorrance(CookTorrance {
                diffuse: Rgb::splat(0.5),
                d: 0.0,
                distribution: CookTorranceD::Gaussian(Gaussian::new(0.5)),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
            }),
        ),
        (
            "schlick",
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::splat(0.6), 0.6, 0.5),
                bottom: None,
            }),
        ),
        (
            "schlick two-layer",
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::splat(0.1), 0.5, 1.0),
                bottom: Some(SchlickLayer::new(Rgb::new(0.8, 0.3, 0.1), 0.9, 1.0)),
            }),
        ),
    ];
    for (name, b) in &models {
        for theta in [10.0f32, 50.0, 80.0] {
            let wo = dir(theta.to_radians(), 0.4);
            let (mc, err) = albedo_mc(b, wo, 200_000, 9);
            let quad = albedo_quadrature(b, wo, 400);
            // MC noise (5σ) plus the midpoint rule's error on these lobes (under 0.5%).
            assert!(
                (mc - quad).abs() <= 5.0 * err + 5e-3 * quad,
                "{name} at {theta}°: sampled {mc} ± {err}, quadrature {quad}"
            );
        }
    }
}

#[test]
fn cook_torrance_exceeds_one_by_its_normalization_factor_of_four() {
    // As published, R_s = (F/π)·D·G/((n·l)(n·v)) with ∫D cos θ dω = π: four times the
    // microfacet BRDF F·D_n·G/(4(n·l)(n·v)). With F = 1 its albedo must be 4× the integral of
    // that BRDF, which this test computes independently, from Beckmann's D and the V-cavity G
    // written out here; and it exceeds 1 at every angle, approaching 4 at normal incidence
    // for a smooth surface (where G → 1 and the corrected BRDF reflects everything).
    let mut worst = (0.0f64, 0.0f32, 0.0f32);
    for m in [0.05f32, 0.25, 0.5] {
        let ct = Bsdf::CookTorrance(CookTorrance {
            diffuse: Rgb::BLACK,
            d: 0.0,
            distribution: CookTorranceD::Beckmann(Beckmann { alpha: m }),
            fresnel: Fresnel::One,
        });
        for theta in [0.0f32, 40.0, 70.0, 85.0] {
            let wo = dir(theta.to_radians(), 0.0);
            let (a, err) = albedo_mc(&ct, wo, 200_000, 5);
            let corrected = corrected_microfacet_albedo(m, wo);
            assert!(
                (a - 4.0 * corrected).abs() <= 5.0 * err + 1e-2 * a,
                "m={m} θ={theta}: {a} ± {err} vs 4 × {corrected}"
            );
            assert!(a > 1.0, "m={m} θ={theta}: {a}");
            if a > worst.0 {
                worst = (a, m, theta);
            }
        }
    }
    let (a, _) = albedo_mc(
        &Bsdf::CookTorrance(CookTorrance {
            diffuse: Rgb::BLACK,
            d: 0.0,
            distribution: CookTorranceD::Beckmann(Beckmann { alpha: 0.02 }),
            fresnel: Fresnel::One,
        }),
        Vec3::Z,
        50_000,
        1,
    );
    assert!(
        (a - 4.0).abs() < 4e-3,
        "smooth limit at normal incidence: {a}"
    );
    eprintln!(
        "Cook-Torrance largest albedo {:.3} at m = {}, θo = {}°",
        worst.0, worst.1, worst.2
    );
}

/// ∫ D_n(h)·G_vcavity·1/(4 cos θo cos θi)·cos θi dωi over the hemisphere, written out from
/// Beckmann's normalized D and Torrance-Sparrow's G, by quadrature over half vectors
/// (dωi = 4|wo·h| dωh).
fn corrected_microfacet_albedo(m: f32, wo: Vec3) -> f64 {
    let (n_theta, n_phi) = (2000usize, 256usize);
    let (dt, dp) = (0.5 * PI / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut sum = 0.0;
    for i in 0..n_theta {
        let t = (i as f64 + 0.5) * dt;
        for j in 0..n_phi {
            let h = dir(t as f32, ((j as f64 + 0.5) * dp) as f32);
            let oh = wo.dot(h) as f64;
            if oh <= 0.0 {
                continue;
            }
            let wi = 2.0 * wo.dot(h) * h - wo;
            if wi.z <= 0.0 {
                continue;
            }
            let tan2 = (t.tan()).powi(2);
            let d =
                (-tan2 / (m as f64).powi(2)).exp() / (PI * (m as f64).powi(2) * t.cos().powi(4));
            let g = (2.0 * h.z as f64 * wo.z as f64 / oh)
                .min(2.0 * h.z as f64 * wi.z as f64 / oh)
                .min(1.0);
            let f = d * g / (4.0 * wo.z.max(1e-6) as f64 * wi.z as f64);
            sum += f * wi.z as f64 * 4.0 * oh * t.sin();
        }
    }
    sum * dt * dp
}

#[test]
fn reciprocity_of_every_reflection_model_and_generalized_for_transmission() {
    let mut s = Sampler::for_pixel(21, 0);
    let models = sampled_models();
    for _ in 0..2000 {
        let a = lucent::math::square_to_uniform_sphere(s.next_2d());
        let b = lucent::math::square_to_uniform_sphere(s.next_2d());
        for (name, m) in &models {
            let fab = m.eval(a, b, TransportMode::Radiance);
            let fba = m.eval(b, a, TransportMode::Radiance);
            let transmission = a.z * b.z < 0.0;
            // f32 evaluation: the transmission Jacobian (Walter 2007, eq. 17) squares a sum that
            // cancels for grazing pairs, amplifying rounding to about 1e-3.
            let tolerance = if transmission { 1e-3 } else { 2e-4 };
            let (lhs, rhs) = if transmission {
                // Veach 1997, eq. 5.14: f(ωo→ωi)/η_i² ... in lucent's terms, with η_a the index
                // on a's side: f(a, b)/η_a² = f(b, a)/η_b².
                let eta = match m {
                    Bsdf::GgxDielectric(d) => d.eta,
                    _ => continue,
                };
                let index = |w: Vec3| if w.z > 0.0 { 1.0 } else { eta };
                // At grazing incidence on the microfacet (|ω·m| → 0), 1 − F is proportional to
                // that cosine, which the f32 rounding of the directions already moves by
                // 0.4% at |ω·m| = 0.003: such pairs test rounding, not the model.
                let m = (b * (index(b) / index(a)) + a).normalize();
                if a.dot(m).abs() < 0.02 || b.dot(m).abs() < 0.02 {
                    continue;
                }
                (fab / index(a).powi(2), fba / index(b).powi(2))
            } else {
                (fab, fba)
            };
            for c in 0..3 {
                let scale = lhs[c].abs().max(rhs[c].abs());
                assert!(
                    (lhs[c] - rhs[c]).abs() <= tolerance * scale + 1e-7,
                    "{name}: f({a}, {b}) = {} but reversed {}",
                    lhs[c],
                    rhs[c]
                );
            }
        }
    }
}

#[test]
fn oren_nayar_with_zero_roughness_is_lambert() {
    let lambert = Bsdf::Lambert(Lambert {
        albedo: Rgb::new(0.7, 0.5, 0.3),
    });
    let mut s = Sampler::for_pixel(2, 2);
    for model in [OrenNayarModel::Qualitative, OrenNayarModel::Full] {
        let on = Bsdf::OrenNayar(OrenNayar {
            albedo: Rgb::new(0.7, 0.5, 0.3),
            sigma: 0.0,
            model,
        });
        for _ in 0..1000 {
            let wo = lucent::math::square_to_cosine_hemisphere(s.next_2d());
            let wi = lucent::math::square_to_cosine_hemisphere(s.next_2d());
            let (a, b) = (
                on.eval(wo, wi, TransportMode::Radiance),
                lambert.eval(wo, wi, TransportMode::Radiance),
            );
            assert!(
                (a - b).max_component().abs() < 1e-6,
                "{model:?}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn schlick_fresnel_error_matches_its_published_bound() {
    // Chapman (forwardscattering.org, post 65) reports the largest relative error of
    // Schlick's approximation against the exact Fresnel reflectance as 23.2% for η = 1.5.
    // (His 32.5% for η = 1.333 does not reproduce: the same definition gives 22.7% there.)
    for (eta, published) in [(1.5f32, 0.232f64)] {
        let f0 = dielectric_f0(eta);
        let worst = (0..=100_000)
            .map(|i| {
                let c = i as f32 / 100_000.0;
                let exact = fresnel_dielectric(c, eta) as f64;
                ((fresnel_schlick(f0, c) as f64 - exact) / exact).abs()
            })
            .fold(0.0f64, f64::max);
        assert!(
            (worst - published).abs() < 2e-3,
            "η = {eta}: largest relative error {worst}, published {published}"
        );
    }
}

#[test]
fn hard_cases_stay_finite_and_non_negative() {
    let mut models: Vec<(String, Bsdf)> = Vec::new();
    for alpha in [1e-4f32, 1e-3, 0.01, 0.5, 1.0] {
        for eta in [1.0f32, 1.0 + 1e-4, 1.0 - 1e-4, 1.0 + 2e-3, 1.5, 1.0 / 1.5] {
            models.push((
                format!("ggx dielectric α={alpha} η={eta}"),
                Bsdf::GgxDielectric(GgxDielectric {
                    distribution: ggx(alpha, alpha),
                    eta,
                    correlated: true,
                }),
            ));
        }
        models.push((
            format!("ggx reflection α={alpha}"),
            Bsdf::GgxReflection(GgxReflection {
                distribution: ggx(alpha, 0.5 * alpha),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
                correlated: false,
            }),
        ));
        models.push((
            format!("cook-torrance α={alpha}"),
            Bsdf::CookTorrance(CookTorrance {
                diffuse: Rgb::splat(0.5),
                d: 0.5,
                distribution: CookTorranceD::Beckmann(Beckmann { alpha }),
                fresnel: Fresnel::Dielectric { eta: 1.5 },
            }),
        ));
        models.push((
            format!("cook-torrance gaussian α={alpha}"),
            Bsdf::CookTorrance(CookTorrance {
                diffuse: Rgb::splat(0.5),
                d: 0.0,
                distribution: CookTorranceD::Gaussian(Gaussian::new(alpha)),
                fresnel: Fresnel::One,
            }),
        ));
        models.push((
            format!("oren-nayar α={alpha}"),
            Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::WHITE,
                sigma: alpha,
                model: OrenNayarModel::Full,
            }),
        ));
        models.push((
            format!("schlick α={alpha}"),
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::splat(0.5), alpha * alpha, 0.01 + alpha.min(0.99)),
                bottom: Some(SchlickLayer::new(Rgb::WHITE, 1.0 - alpha * alpha, 1.0)),
            }),
        ));
    }
    for eta in [1.0f32, 1.0 + 1e-4, 1.0 - 1e-4, 1.5] {
        models.push((
            format!("smooth dielectric η={eta}"),
            Bsdf::SmoothDielectric(SmoothDielectric { eta }),
        ));
    }
    let cosines = [1.0f32, 0.7, 0.1, 1e-3, 1e-6, -1e-6, -0.3, -1.0];
    let dirs: Vec<Vec3> = cosines
        .iter()
        .flat_map(|&c| {
            [0.0f32, 0.9, 2.5, 4.0].map(move |phi| {
                let s = (1.0 - c * c).max(0.0).sqrt();
                Vec3::new(s * phi.cos(), s * phi.sin(), c)
            })
        })
        .collect();
    let mut s = Sampler::for_pixel(8, 8);
    for (name, m) in &models {
        for &wo in &dirs {
            for &wi in &dirs {
                for mode in [TransportMode::Radiance, TransportMode::Importance] {
                    let f = m.eval(wo, wi, mode);
                    assert!(f.is_valid_radiance(), "{name}: eval({wo}, {wi}) = {f:?}");
                }
                let p = m.pdf(wo, wi);
                assert!(p.is_finite() && p >= 0.0, "{name}: pdf({wo}, {wi}) = {p}");
            }
            for _ in 0..64 {
                if let Some(b) = m.sample(wo, s.next_1d(), s.next_2d(), TransportMode::Radiance) {
                    let w = b.weight();
                    assert!(
                        b.pdf > 0.0
                            && b.pdf.is_finite()
                            && w.is_valid_radiance()
                            && b.wi_local.is_finite(),
                        "{name}: sample from {wo}: {b:?}"
                    );
                }
            }
        }
    }
    // The edge of the unit square (u = 1 − ε) and u = 0 exactly.
    for (name, m) in &models {
        for u in [
            Vec2::ZERO,
            Vec2::splat(1.0 - f32::EPSILON),
            Vec2::new(0.0, 1.0 - f32::EPSILON),
        ] {
            if let Some(b) = m.sample(dir(0.5, 0.1), 0.999_999, u, TransportMode::Radiance) {
                assert!(b.weight().is_valid_radiance(), "{name}: {b:?}");
            }
        }
    }
}

#[test]
fn energy_excess_of_oren_nayar_and_schlick_is_measured_two_ways() {
    // With a white albedo these models reflect more than they receive at grazing angles: the
    // largest directional albedo over θo, by sampling and by quadrature, must agree, and it
    // exceeds 1 (the figure `lucent bsdf-table` reports).
    let models: Vec<(&str, Bsdf)> = vec![
        (
            "oren-nayar qualitative σ=0.5",
            Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::WHITE,
                sigma: 0.5,
                model: OrenNayarModel::Qualitative,
            }),
        ),
        (
            "oren-nayar full σ=0.3",
            Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::WHITE,
                sigma: 0.3,
                model: OrenNayarModel::Full,
            }),
        ),
        (
            "schlick r=0.25",
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::WHITE, 0.25, 1.0),
                bottom: None,
            }),
        ),
        (
            "schlick r=0.64",
            Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::WHITE, 0.64, 1.0),
                bottom: None,
            }),
        ),
    ];
    for (name, b) in &models {
        let mut largest = (0.0f64, 0.0f64, 0.0f32);
        for theta in [0.0f32, 45.0, 70.0, 80.0, 85.0, 88.0] {
            let wo = dir(theta.to_radians(), 0.2);
            let (mc, err, delta) = albedo_mc_split(b, wo, 200_000, 13);
            // Quadrature sees the non-delta lobes; the delta lobe's share comes from sampling.
            let quad = albedo_quadrature(b, wo, 400) + delta;
            assert!(
                (mc - quad).abs() <= 5.0 * err + 1e-2 * quad,
                "{name} at {theta}°: sampled {mc} ± {err}, quadrature {quad}"
            );
            if quad > largest.0 {
                largest = (quad, mc, theta);
            }
        }
        assert!(
            largest.0 > 1.0 && largest.1 > 1.0,
            "{name}: largest albedo {largest:?} does not exceed 1"
        );
        eprintln!(
            "{name}: largest albedo {:.3} at θo = {}°",
            largest.0, largest.2
        );
    }
}
