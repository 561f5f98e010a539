//! The measured overview table of the surface models (the columns of Montes & Ureña 2012,
//! "An Overview of BRDF Models", table 1, measured here rather than claimed) and single
//! evaluations for comparison with other renderers.

use super::fresnel::Fresnel;
use super::microfacet::{self, Beckmann, Gaussian, Ggx};
use super::*;
use crate::color::Rgb;
use crate::math::{Sampler, square_to_uniform_sphere};
use std::hint::black_box;

/// One model in the table: its representative parameters, with F = 1 and white albedos for
/// the energy column.
pub struct TableModel {
    pub name: &'static str,
    pub bsdf: Bsdf,
    /// The same model with F = 1 (or white albedo) for the white furnace.
    pub white: Bsdf,
    pub fresnel: &'static str,
    pub anisotropic: bool,
    pub sampling: &'static str,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct TableRow {
    pub model: String,
    /// Largest relative violation of (generalized) reciprocity over random direction pairs
    /// (refraction pairs at grazing microfacet incidence excluded, see the measurement).
    pub reciprocity_violation: f64,
    /// Largest directional albedo found over incident angles, white albedo or F = 1.
    pub largest_albedo: f64,
    pub largest_albedo_at_deg: f64,
    pub fresnel: String,
    pub anisotropic: bool,
    pub sampling: String,
    pub eval_ns: f64,
    pub sample_ns: f64,
    pub eval_cost_vs_lambert: f64,
    pub sample_cost_vs_lambert: f64,
}

pub fn table_models() -> Vec<TableModel> {
    let grey = Rgb::splat(0.8);
    let ggx = |a: f32| microfacet::Microfacet::Ggx(Ggx::isotropic(a));
    let (au_eta, au_k) = metals::metal("Au").expect("gold is tabulated");
    let ct = |fresnel| CookTorrance {
        diffuse: Rgb::splat(0.5),
        d: 0.0,
        distribution: CookTorranceD::Beckmann(Beckmann { alpha: 0.3 }),
        fresnel,
    };
    let schlick = |c| Schlick {
        top: SchlickLayer::new(c, 0.3, 1.0),
        bottom: None,
    };
    vec![
        TableModel {
            name: "ideal diffuse (Lambert)",
            bsdf: Bsdf::Lambert(Lambert { albedo: grey }),
            white: Bsdf::Lambert(Lambert { albedo: Rgb::WHITE }),
            fresnel: "no",
            anisotropic: false,
            sampling: "cosine (exact)",
        },
        TableModel {
            name: "ideal specular (mirror)",
            bsdf: Bsdf::Mirror(Mirror { reflectance: grey }),
            white: Bsdf::Mirror(Mirror {
                reflectance: Rgb::WHITE,
            }),
            fresnel: "no",
            anisotropic: false,
            sampling: "delta (exact)",
        },
        TableModel {
            name: "smooth dielectric",
            bsdf: Bsdf::SmoothDielectric(SmoothDielectric { eta: 1.5 }),
            white: Bsdf::SmoothDielectric(SmoothDielectric { eta: 1.5 }),
            fresnel: "exact dielectric",
            anisotropic: false,
            sampling: "delta by F (exact)",
        },
        TableModel {
            name: "smooth conductor (Au)",
            bsdf: Bsdf::SmoothConductor(SmoothConductor {
                fresnel: Fresnel::Conductor {
                    eta: au_eta,
                    k: au_k,
                },
            }),
            white: Bsdf::SmoothConductor(SmoothConductor {
                fresnel: Fresnel::One,
            }),
            fresnel: "exact conductor",
            anisotropic: false,
            sampling: "delta (exact)",
        },
        TableModel {
            name: "Oren-Nayar qualitative σ=0.5",
            bsdf: Bsdf::OrenNayar(OrenNayar {
                albedo: grey,
                sigma: 0.5,
                model: OrenNayarModel::Qualitative,
            }),
            white: Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::WHITE,
                sigma: 0.5,
                model: OrenNayarModel::Qualitative,
            }),
            fresnel: "no",
            anisotropic: false,
            sampling: "cosine",
        },
        TableModel {
            name: "Oren-Nayar full σ=0.5",
            bsdf: Bsdf::OrenNayar(OrenNayar {
                albedo: grey,
                sigma: 0.5,
                model: OrenNayarModel::Full,
            }),
            white: Bsdf::OrenNayar(OrenNayar {
                albedo: Rgb::WHITE,
                sigma: 0.5,
                model: OrenNayarModel::Full,
            }),
            fresnel: "no",
            anisotropic: false,
            sampling: "cosine",
        },
        TableModel {
            name: "Cook-Torrance Beckmann m=0.3",
            bsdf: Bsdf::CookTorrance(ct(Fresnel::Dielectric { eta: 1.5 })),
            white: Bsdf::CookTorrance(ct(Fresnel::One)),
            fresnel: "exact dielectric",
            anisotropic: false,
            sampling: "D·cos θh (exact for D)",
        },
        TableModel {
            name: "Cook-Torrance Gaussian m=0.3",
            bsdf: Bsdf::CookTorrance(CookTorrance {
                distribution: CookTorranceD::Gaussian(Gaussian::new(0.3)),
                ..ct(Fresnel::Dielectric { eta: 1.5 })
            }),
            white: Bsdf::CookTorrance(CookTorrance {
                distribution: CookTorranceD::Gaussian(Gaussian::new(0.3)),
                ..ct(Fresnel::One)
            }),
            fresnel: "exact dielectric",
            anisotropic: false,
            sampling: "tabulated D·cos θh",
        },
        TableModel {
            name: "GGX reflection α=0.3 (Au)",
            bsdf: Bsdf::GgxReflection(GgxReflection {
                distribution: ggx(0.3),
                fresnel: Fresnel::Conductor {
                    eta: au_eta,
                    k: au_k,
                },
                correlated: true,
            }),
            white: Bsdf::GgxReflection(GgxReflection {
                distribution: ggx(0.3),
                fresnel: Fresnel::One,
                correlated: true,
            }),
            fresnel: "exact conductor or dielectric",
            anisotropic: true,
            sampling: "visible normals",
        },
        TableModel {
            name: "GGX dielectric α=0.3 η=1.5",
            bsdf: Bsdf::GgxDielectric(GgxDielectric {
                distribution: ggx(0.3),
                eta: 1.5,
                correlated: true,
            }),
            white: Bsdf::GgxDielectric(GgxDielectric {
                distribution: ggx(0.3),
                eta: 1.5,
                correlated: true,
            }),
            fresnel: "exact dielectric",
            anisotropic: true,
            sampling: "visible normals, R/T by F",
        },
        TableModel {
            name: "Schlick homogeneous r=0.3",
            bsdf: Bsdf::Schlick(schlick(Rgb::splat(0.5))),
            white: Bsdf::Schlick(schlick(Rgb::WHITE)),
            fresnel: "Schlick approximation",
            anisotropic: true,
            sampling: "Z(t)·A(w) and cosine",
        },
        TableModel {
            name: "Schlick two-layer",
            bsdf: Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::splat(0.04), 0.1, 1.0),
                bottom: Some(SchlickLayer::new(Rgb::new(0.7, 0.4, 0.2), 0.8, 1.0)),
            }),
            white: Bsdf::Schlick(Schlick {
                top: SchlickLayer::new(Rgb::splat(0.04), 0.1, 1.0),
                bottom: Some(SchlickLayer::new(Rgb::WHITE, 0.8, 1.0)),
            }),
            fresnel: "Schlick approximation",
            anisotropic: true,
            sampling: "per layer, Z(t)·A(w) and cosine",
        },
    ]
}

/// Mean sample weight (delta lobes included) over `n` samples, importance transport.
pub fn directional_albedo(b: &Bsdf, wo: Vec3, n: usize, seed: u64) -> (Rgb, f64) {
    let mut s = Sampler::for_pixel(seed, 17);
    let mut sum = [0.0f64; 3];
    let mut sq = 0.0f64;
    for _ in 0..n {
        if let Some(x) = b.sample(wo, s.next_1d(), s.next_2d(), TransportMode::Importance) {
            let w = x.weight();
            for c in 0..3 {
                sum[c] += w[c] as f64;
            }
            sq += (w.average() as f64).powi(2);
        }
    }
    let mean = sum.map(|v| v / n as f64);
    let avg = (mean[0] + mean[1] + mean[2]) / 3.0;
    let err = ((sq / n as f64 - avg * avg).max(0.0) / n as f64).sqrt();
    (
        Rgb::new(mean[0] as f32, mean[1] as f32, mean[2] as f32),
        err,
    )
}

fn largest_reciprocity_violation(b: &Bsdf, pairs: usize) -> f64 {
    let mut s = Sampler::for_pixel(99, 1);
    let eta = match b {
        Bsdf::GgxDielectric(d) => d.eta,
        _ => 1.0,
    };
    let index = |w: Vec3| if w.z > 0.0 { 1.0 } else { eta };
    let mut worst = 0.0f64;
    for _ in 0..pairs {
        let (a, c) = (
            square_to_uniform_sphere(s.next_2d()),
            square_to_uniform_sphere(s.next_2d()),
        );
        if a.z * c.z < 0.0 {
            // Refraction pairs at grazing incidence on their microfacet (|ω·m| < 0.02) are left
            // out: there 1 − F is proportional to that cosine, which the f32 rounding of the
            // directions alone moves by percents.
            let m = (c * (index(c) / index(a)) + a).normalize();
            if a.dot(m).abs() < 0.02 || c.dot(m).abs() < 0.02 {
                continue;
            }
        }
        let fac = b.eval(a, c, TransportMode::Radiance) / index(a).powi(2);
        let fca = b.eval(c, a, TransportMode::Radiance) / index(c).powi(2);
        for k in 0..3 {
            let scale = fac[k].abs().max(fca[k].abs());
            if scale > 1e-6 {
                worst = worst.max(((fac[k] - fca[k]).abs() / scale) as f64);
            }
        }
    }
    worst
}

/// Measures every column for every model. `albedo_samples` per incident angle; timing over
/// `timing_iterations` calls on precomputed random directions.
pub fn measure(albedo_samples: usize, timing_iterations: usize) -> Vec<TableRow> {
    let mut s = Sampler::for_pixel(5, 5);
    let dirs: Vec<(Vec3, Vec3, f32, Vec2)> = (0..4096)
        .map(|_| {
            let mut a = square_to_uniform_sphere(s.next_2d());
            a.z = a.z.abs().max(1e-3);
            let mut b = square_to_uniform_sphere(s.next_2d());
            b.z = b.z.abs().max(1e-3);
            (a.normalize(), b.normalize(), s.next_1d(), s.next_2d())
        })
        .collect();
    let models = table_models();
    let timing = |b: &Bsdf| {
        let eval = crate::bench::time_per_call_ns(timing_iterations, |i| {
            let (a, c, _, _) = dirs[i % dirs.len()];
            b.eval(black_box(a), black_box(c), TransportMode::Radiance)
                .r as f64
        });
        let sample = crate::bench::time_per_call_ns(timing_iterations, |i| {
            let (a, _, ul, u) = dirs[i % dirs.len()];
            b.sample(black_box(a), ul, u, TransportMode::Radiance)
                .map_or(0.0, |x| x.pdf as f64)
        });
        (eval, sample)
    };
    let (lambert_eval, lambert_sample) = timing(&models[0].bsdf);
    models
        .iter()
        .map(|m| {
            let mut largest = (0.0f64, 0.0f64);
            for theta in [0.0f64, 15.0, 30.0, 45.0, 60.0, 70.0, 80.0, 85.0, 88.0] {
                let wo = Vec3::new(
                    theta.to_radians().sin() as f32,
                    0.0,
                    theta.to_radians().cos() as f32,
                );
                let (a, _) = directional_albedo(&m.white, wo, albedo_samples, 3);
                if a.average() as f64 > largest.0 {
                    largest = (a.average() as f64, theta);
                }
            }
            let (eval_ns, sample_ns) = timing(&m.bsdf);
            TableRow {
                model: m.name.to_string(),
                reciprocity_violation: largest_reciprocity_violation(&m.bsdf, 20_000),
                largest_albedo: largest.0,
                largest_albedo_at_deg: largest.1,
                fresnel: m.fresnel.to_string(),
                anisotropic: m.anisotropic,
                sampling: m.sampling.to_string(),
                eval_ns,
                sample_ns,
                eval_cost_vs_lambert: eval_ns / lambert_eval,
                sample_cost_vs_lambert: sample_ns / lambert_sample,
            }
        })
        .collect()
}

/// The table as Markdown.
pub fn to_markdown(rows: &[TableRow]) -> String {
    let mut out = String::from(
        "| model | reciprocity (largest violation) | energy (largest albedo, at θo) | Fresnel | anisotropic | importance sampling | eval ns (× Lambert) | sample ns (× Lambert) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out += &format!(
            "| {} | {:.1e} | {:.3} at {:.0}° | {} | {} | {} | {:.1} ({:.1}×) | {:.1} ({:.1}×) |\n",
            r.model,
            r.reciprocity_violation,
            r.largest_albedo,
            r.largest_albedo_at_deg,
            r.fresnel,
            if r.anisotropic { "yes" } else { "no" },
            r.sampling,
            r.eval_ns,
            r.eval_cost_vs_lambert,
            r.sample_ns,
            r.sample_cost_vs_lambert
        );
    }
    out
}

/// One evaluation for `lucent bsdf eval`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Evaluation {
    pub wo: [f32; 3],
    pub wi: [f32; 3],
    /// f(wo, wi) without the cosine factor (lucent's convention).
    pub f: [f32; 3],
    /// f·|cos θi|, Mitsuba's convention for `eval`.
    pub f_cos: [f32; 3],
    /// Solid-angle density of sampling wi from wo (non-delta lobes).
    pub pdf: f32,
    pub directional_albedo: [f32; 3],
    pub directional_albedo_stderr: f64,
    pub albedo_samples: usize,
}

pub fn evaluate(b: &Bsdf, wo: Vec3, wi: Vec3, albedo_samples: usize) -> Evaluation {
    let f = b.eval(wo, wi, TransportMode::Radiance);
    let (albedo, err) = directional_albedo(b, wo, albedo_samples, 1);
    Evaluation {
        wo: wo.to_array(),
        wi: wi.to_array(),
        f: f.to_array(),
        f_cos: (f * wi.z.abs()).to_array(),
        pdf: b.pdf(wo, wi),
        directional_albedo: albedo.to_array(),
        directional_albedo_stderr: err,
        albedo_samples,
    }
}
