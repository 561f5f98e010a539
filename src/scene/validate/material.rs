//! Validation of one material description: its model's parameters, each error naming the
//! field and the fix.

use super::Check;
use crate::error::{Result, show};
use crate::profile::limits;
use crate::scene::desc::*;
use std::path::Path;

pub(super) fn check_alpha(c: &Check, place: &str, a: f32) -> Result<()> {
    c.finite(place, a)?;
    if !(0.0..=1.0).contains(&a) {
        return Err(c.fail(
            place,
            format!("{} is outside [0, 1]", show(a)),
            "give the RMS microfacet slope alpha in [0, 1] (0 is smooth)",
        ));
    }
    Ok(())
}

impl MaterialDesc {
    /// Checks a material given outside a scene file (`file` names where it came from).
    pub fn validate_standalone(&self, file: &Path) -> Result<()> {
        self.validate(&Check { file }, "material")
    }

    /// Checks the values of one material; `prefix` names it in messages.
    pub(super) fn validate(&self, c: &Check, prefix: &str) -> Result<()> {
        let place = |f: &str| format!("{prefix}.{f}");
        let ior_fix = "give the index of refraction inside over outside, e.g. 1.5 for glass";
        let alpha = |field: &str, a: f32| check_alpha(c, &place(field), a);
        match self {
            MaterialDesc::Lambert { albedo } => c.unit3(&place("albedo"), *albedo),
            MaterialDesc::Mirror { reflectance } => c.unit3(&place("reflectance"), *reflectance),
            MaterialDesc::Dielectric {
                ior,
                alpha: a,
                alpha_y,
                ..
            }
            | MaterialDesc::Ggx {
                ior,
                alpha: a,
                alpha_y,
                ..
            } => {
                c.positive(&place("ior"), *ior, ior_fix)?;
                alpha("alpha", *a)?;
                alpha_y.map_or(Ok(()), |ay| alpha("alpha_y", ay))
            }
            MaterialDesc::Conductor {
                metal,
                eta,
                k,
                reflectance,
                alpha: a,
                alpha_y,
                ..
            } => {
                if let Some(r) = reflectance {
                    if metal.is_some() || eta.is_some() || k.is_some() {
                        return Err(c.fail(
                            &place("reflectance"),
                            "reflectance and a metal or eta/k are both given".into(),
                            "give one of: metal; eta with k; reflectance",
                        ));
                    }
                    c.unit3(&place("reflectance"), *r)?;
                }
                match (metal, eta, k) {
                    _ if reflectance.is_some() => {}
                    (Some(m), None, None) => {
                        if crate::bsdf::metals::metal(m).is_none() {
                            return Err(c.fail(
                                &place("metal"),
                                format!("no metal is named `{m}`"),
                                &format!(
                                    "use one of {:?}, or give eta and k",
                                    crate::bsdf::metals::NAMES
                                ),
                            ));
                        }
                    }
                    (None, Some(e), Some(kk)) => {
                        c.non_negative3(&place("eta"), *e, "the real index must be positive")?;
                        if e.contains(&0.0) {
                            return Err(c.fail(
                                &place("eta"),
                                "a zero real index".into(),
                                "give eta > 0",
                            ));
                        }
                        c.non_negative3(
                            &place("k"),
                            *kk,
                            "the extinction coefficient cannot be negative",
                        )?;
                    }
                    _ => {
                        return Err(c.fail(
                            &place("metal"),
                            "a conductor needs `metal`, both `eta` and `k`, or `reflectance`".into(),
                            &format!(
                                "set metal to one of {:?}, give eta and k per channel, or a reflectance",
                                crate::bsdf::metals::NAMES
                            ),
                        ));
                    }
                }
                alpha("alpha", *a)?;
                alpha_y.map_or(Ok(()), |ay| alpha("alpha_y", ay))
            }
            MaterialDesc::OrenNayar {
                albedo, alpha: a, ..
            } => {
                c.unit3(&place("albedo"), *albedo)?;
                c.finite(&place("alpha"), *a)?;
                if !(0.0..=std::f32::consts::FRAC_PI_2).contains(a) {
                    return Err(c.fail(
                        &place("alpha"),
                        format!("{a} is outside [0, π/2]"),
                        "give the facet slope deviation σ in radians",
                    ));
                }
                Ok(())
            }
            MaterialDesc::CookTorrance {
                albedo,
                diffuse_weight,
                alpha: a,
                ior,
                ..
            } => {
                c.unit3(&place("albedo"), *albedo)?;
                c.finite(&place("diffuse_weight"), *diffuse_weight)?;
                if !(0.0..=1.0).contains(diffuse_weight) {
                    return Err(c.fail(
                        &place("diffuse_weight"),
                        format!("{diffuse_weight} is outside [0, 1]"),
                        "give d in [0, 1]; the specular weight is 1 − d",
                    ));
                }
                alpha("alpha", *a)?;
                // Below 1e-3 the Beckmann lobe is a mirror in all but name and its D overflows
                // f32 (tan²θ/m² → ∞ times 1/m⁴): 0·∞ = NaN in every sample.
                if *a < 1e-3 {
                    return Err(c.fail(
                        &place("alpha"),
                        format!("Cook-Torrance needs a rough surface: {} is below its smallest roughness, 1e-3", show(*a)),
                        "give alpha in [0.001, 1], or use a mirror or dielectric for a smooth surface",
                    ));
                }
                c.positive(&place("ior"), *ior, ior_fix)
            }
            MaterialDesc::Schlick {
                c: colour,
                alpha: a,
                isotropy,
                bottom,
            } => {
                let layer = |prefix: &str, colour: [f32; 3], a: f32, p: f32| -> Result<()> {
                    c.unit3(&format!("{prefix}c"), colour)?;
                    check_alpha(c, &format!("{prefix}alpha"), a)?;
                    c.finite(&format!("{prefix}isotropy"), p)?;
                    if !(p > 0.0 && p <= 1.0) {
                        return Err(c.fail(
                            &format!("{prefix}isotropy"),
                            format!("{p} is outside (0, 1]"),
                            "give Schlick's isotropy p in (0, 1]; 1 is isotropic",
                        ));
                    }
                    Ok(())
                };
                layer(&format!("{prefix}."), *colour, *a, *isotropy)?;
                if let Some(b) = bottom {
                    layer(&place("bottom."), b.c, b.alpha, b.isotropy)?;
                }
                Ok(())
            }
            MaterialDesc::Translucent {
                ior,
                alpha: a,
                preset,
                sigma_a,
                sigma_s_prime,
                reflectance,
                mfp_mm,
                g,
                model,
                thickness_mm,
                method,
                texels_per_mm,
                irradiance_samples,
                single_scattering,
                ..
            } => {
                use crate::scene::desc::SubsurfaceMethod;
                if *method != SubsurfaceMethod::Probe {
                    let why = if *model == crate::profile::ModelKind::RandomWalk {
                        Some((
                            "model",
                            "the random walk simulates the medium itself: it has no profile to put in a texture",
                            "choose a diffusion model, or method = \"probe\"",
                        ))
                    } else if thickness_mm.is_some() {
                        Some((
                            "thickness_mm",
                            "the texture-space methods use half-space profiles (their depth-map term carries light through thin parts)",
                            "remove thickness_mm, or use method = \"probe\" for a slab profile",
                        ))
                    } else if *single_scattering {
                        Some((
                            "single_scattering",
                            "single scattering is computed along probe paths, not in texture space",
                            "set single_scattering = false, or use method = \"probe\"",
                        ))
                    } else {
                        None
                    };
                    if let Some((field, problem, fix)) = why {
                        return Err(c.fail(
                            &place(field),
                            format!("{problem} (method = \"{}\")", method.name()),
                            fix,
                        ));
                    }
                }
                if let Some(d) = texels_per_mm {
                    c.positive(
                        &place("texels_per_mm"),
                        *d,
                        "give a positive density, e.g. texels_per_mm = 4",
                    )?;
                }
                if irradiance_samples == &Some(0) {
                    return Err(c.fail(
                        &place("irradiance_samples"),
                        "0 samples leave the irradiance texture black".into(),
                        "give at least 1 (16 is the default)",
                    ));
                }
                if let Some(ior) = ior {
                    c.positive(&place("ior"), *ior, ior_fix)?;
                    c.limit(&place("ior"), *ior, limits::check_eta)?;
                }
                alpha("alpha", *a)?;
                c.finite(&place("g"), *g)?;
                // Backward scattering (g < 0) is valid transport; |g| = 1 is a delta phase
                // function, for which σs′ = σs(1 − g) no longer defines σs.
                if !(g.abs() < 1.0) {
                    return Err(c.fail(
                        &place("g"),
                        format!("{g} is outside (-1, 1)"),
                        "give the Henyey-Greenstein mean cosine in (-1, 1)",
                    ));
                }
                // The single-scattering profile alone is a radial table for `lucent profile`:
                // as a material's multiple-scattering term its 1/r peak at the entry point
                // gives probe sampling unbounded weights (fireflies of 3e6). In a scene, single
                // scattering is the in-scene term over a diffusion model.
                if *model == crate::profile::ModelKind::Single {
                    return Err(c.fail(
                        &place("model"),
                        "\"single\" is a profile of `lucent profile`, not a material model".into(),
                        "choose a diffusion model (dipole, better-dipole, burley, ...) and set single_scattering = true",
                    ));
                }
                let media = "give exactly one of: preset; sigma_a with sigma_s_prime (mm⁻¹); reflectance with mfp_mm; layers";
                if let MaterialDesc::Translucent { layers, .. } = self {
                    if !layers.is_empty() {
                        if preset.is_some() || sigma_a.is_some() || reflectance.is_some() {
                            return Err(c.fail(
                                &place("layers"),
                                "layers and another medium are both given".into(),
                                media,
                            ));
                        }
                        if !matches!(
                            model,
                            crate::profile::ModelKind::Layered
                                | crate::profile::ModelKind::RandomWalk
                        ) {
                            return Err(c.fail(
                                &place("model"),
                                "a stack of layers needs the layered model or the random walk"
                                    .into(),
                                "set model = \"layered\" or \"random-walk\"",
                            ));
                        }
                        for (i, l) in layers.iter().enumerate() {
                            let lp = |f: &str| format!("layers[{i}].{f}");
                            c.non_negative3(
                                &place(&lp("sigma_a")),
                                l.sigma_a,
                                "absorption cannot be negative",
                            )?;
                            c.non_negative3(
                                &place(&lp("sigma_s_prime")),
                                l.sigma_s_prime,
                                "scattering cannot be negative",
                            )?;
                            c.limit3(
                                &place(&lp("sigma_a")),
                                l.sigma_a,
                                limits::check_sigma_per_mm,
                            )?;
                            c.limit3(
                                &place(&lp("sigma_s_prime")),
                                l.sigma_s_prime,
                                limits::check_sigma_per_mm,
                            )?;
                            if let Some(lg) = l.g {
                                if !(lg.abs() < 1.0) {
                                    return Err(c.fail(
                                        &place(&lp("g")),
                                        format!("{lg} is outside (-1, 1)"),
                                        "give the Henyey-Greenstein mean cosine in (-1, 1)",
                                    ));
                                }
                            }
                            match l.thickness_mm {
                                Some(t) if limits::check_thickness_mm(t as f64).is_err() => {
                                    c.limit(
                                        &place(&lp("thickness_mm")),
                                        t,
                                        limits::check_thickness_mm,
                                    )?;
                                }
                                None if i + 1 < layers.len() => {
                                    return Err(c.fail(
                                        &place(&lp("thickness_mm")),
                                        "only the last layer may be semi-infinite".into(),
                                        "give every layer but the last a thickness",
                                    ));
                                }
                                _ => {}
                            }
                        }
                        return Ok(());
                    }
                }
                match (preset, sigma_a, sigma_s_prime, reflectance, mfp_mm) {
                    (Some(name), None, None, None, None) => {
                        if !crate::profile::presets::names().contains(name) {
                            return Err(c.fail(
                                &place("preset"),
                                format!("no preset is named `{name}`"),
                                &format!(
                                    "use one of [{}]",
                                    crate::profile::presets::names().join(", ")
                                ),
                            ));
                        }
                    }
                    (None, Some(sa), Some(ss), None, None) => {
                        c.non_negative3(&place("sigma_a"), *sa, "absorption cannot be negative")?;
                        c.non_negative3(
                            &place("sigma_s_prime"),
                            *ss,
                            "scattering cannot be negative",
                        )?;
                        c.limit3(&place("sigma_a"), *sa, limits::check_sigma_per_mm)?;
                        c.limit3(&place("sigma_s_prime"), *ss, limits::check_sigma_per_mm)?;
                        if (0..3).any(|i| sa[i] + ss[i] <= 0.0) {
                            return Err(c.fail(
                                &place("sigma_s_prime"),
                                "a channel neither scatters nor absorbs".into(),
                                "give each channel a positive sigma_a or sigma_s_prime",
                            ));
                        }
                    }
                    (None, None, None, Some(rd), Some(mfp)) => {
                        c.unit3(&place("reflectance"), *rd)?;
                        c.non_negative3(
                            &place("mfp_mm"),
                            *mfp,
                            "a mean free path is a positive length",
                        )?;
                        c.limit3(&place("mfp_mm"), *mfp, |v| {
                            limits::check_length_mm(v, "a mean free path of")
                        })?;
                    }
                    _ => {
                        return Err(c.fail(
                            &place("preset"),
                            "the medium is not given, or given twice".into(),
                            media,
                        ));
                    }
                }
                if let Some(t) = thickness_mm {
                    c.limit(&place("thickness_mm"), *t, limits::check_thickness_mm)?;
                }
                if *model == crate::profile::ModelKind::Multipole && thickness_mm.is_none() {
                    return Err(c.fail(
                        &place("thickness_mm"),
                        "the multipole is for slabs".into(),
                        "give thickness_mm, or choose another model",
                    ));
                }
                Ok(())
            }
            MaterialDesc::Emitter { radiance, .. } => c.light3(&place("radiance"), *radiance, 1.0),
        }
    }
}
