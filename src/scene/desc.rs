//! The scene file format, as parsed from TOML: plain data, validated field by field before any
//! rendering structure is built. Documented in `scenes/README.md`.

use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// How many millimetres one scene unit is. Required: units are never implicit.
    pub scale_mm_per_unit: f64,
    pub camera: CameraDesc,
    pub film: FilmDesc,
    #[serde(default)]
    pub integrator: IntegratorDesc,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    #[serde(default)]
    pub seed: u64,
    /// Exposure of the PNG preview in stops (the EXR is never scaled).
    #[serde(default)]
    pub exposure: f32,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorDesc {
    /// Largest number of scattering events on a path.
    #[serde(default = "default_max_depth")]
    pub max_depth: u32,
    /// Russian roulette is applied from this many bounces on.
    #[serde(default = "default_rr_start")]
    pub rr_start_depth: u32,
    #[serde(default = "default_true")]
    pub russian_roulette: bool,
    /// Next-event estimation (light sampling); off, paths find lights only by scattering.
    #[serde(default = "default_true")]
    pub light_sampling: bool,
}

fn default_max_depth() -> u32 {
    16
}
fn default_rr_start() -> u32 {
    3
}
fn default_true() -> bool {
    true
}

impl Default for IntegratorDesc {
    fn default() -> Self {
        IntegratorDesc {
            max_depth: default_max_depth(),
            rr_start_depth: default_rr_start(),
            russian_roulette: true,
            light_sampling: true,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MaterialDesc {
    /// Ideal diffuse reflector.
    Lambert { albedo: [f32; 3] },
    /// Ideal specular reflector with a constant reflectance.
    Mirror {
        #[serde(default = "default_white")]
        reflectance: [f32; 3],
    },
    /// Glass-like interface: smooth for alpha = 0, GGX (Walter 2007) otherwise; `ior` is
    /// inside over outside.
    Dielectric {
        ior: f32,
        #[serde(default)]
        alpha: f32,
        #[serde(default)]
        alpha_y: Option<f32>,
        #[serde(default = "default_true")]
        height_correlated: bool,
    },
    /// Metal with the exact conductor Fresnel: a named `metal` or explicit `eta` and `k`;
    /// smooth for alpha = 0, GGX otherwise.
    Conductor {
        #[serde(default)]
        metal: Option<String>,
        #[serde(default)]
        eta: Option<[f32; 3]>,
        #[serde(default)]
        k: Option<[f32; 3]>,
        #[serde(default)]
        alpha: f32,
        #[serde(default)]
        alpha_y: Option<f32>,
        #[serde(default = "default_true")]
        height_correlated: bool,
    },
    /// The GGX reflection lobe alone with a dielectric's Fresnel ("specular only").
    Ggx {
        #[serde(default = "default_ior")]
        ior: f32,
        alpha: f32,
        #[serde(default)]
        alpha_y: Option<f32>,
        #[serde(default = "default_true")]
        height_correlated: bool,
    },
    /// Oren & Nayar 1994 with σ = alpha (radians).
    OrenNayar {
        albedo: [f32; 3],
        alpha: f32,
        #[serde(default)]
        model: OrenNayarKind,
    },
    /// Cook & Torrance 1982 as published: d·albedo/π + (1 − d)·F/π·D·G/((n·l)(n·v)).
    CookTorrance {
        #[serde(default = "default_black")]
        albedo: [f32; 3],
        #[serde(default)]
        diffuse_weight: f32,
        /// Beckmann m (or the Gaussian's m).
        alpha: f32,
        #[serde(default)]
        distribution: CookTorranceKind,
        #[serde(default = "default_ior")]
        ior: f32,
    },
    /// Schlick 1994: reflection factor `c`, roughness r = alpha², `isotropy` p; with a
    /// `bottom` layer it is his heterogeneous (two-layer) model.
    Schlick {
        c: [f32; 3],
        alpha: f32,
        #[serde(default = "default_one")]
        isotropy: f32,
        #[serde(default)]
        bottom: Option<SchlickLayerDesc>,
    },
    /// A translucent object: a dielectric boundary (smooth, or GGX for alpha > 0) over a
    /// subsurface profile. The medium is a `preset` (profiles/), coefficients in mm⁻¹
    /// (`sigma_a` with `sigma_s_prime`), or an artist's `reflectance` with `mfp_mm`.
    Translucent {
        #[serde(default)]
        ior: Option<f32>,
        #[serde(default)]
        alpha: f32,
        #[serde(default)]
        preset: Option<String>,
        #[serde(default)]
        sigma_a: Option<[f32; 3]>,
        #[serde(default)]
        sigma_s_prime: Option<[f32; 3]>,
        #[serde(default)]
        reflectance: Option<[f32; 3]>,
        #[serde(default)]
        mfp_mm: Option<[f32; 3]>,
        #[serde(default)]
        g: f32,
        #[serde(default = "default_profile_model")]
        model: crate::profile::ModelKind,
        #[serde(default)]
        thickness_mm: Option<f32>,
        /// Add Jensen et al. 2001's single-scattering term, computed in the scene.
        #[serde(default)]
        single_scattering: bool,
        /// A stack of layers, top first (model = "layered"); the last may omit its thickness
        /// to be semi-infinite. Replaces preset and coefficients.
        #[serde(default)]
        layers: Vec<LayerDesc>,
    },
    /// A black body that emits radiance (W·m⁻²·sr⁻¹ in scene units): area lights are
    /// objects with this material.
    Emitter {
        radiance: [f32; 3],
        #[serde(default)]
        two_sided: bool,
    },
}

/// One layer of a translucent stack, coefficients in mm⁻¹.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerDesc {
    pub sigma_a: [f32; 3],
    pub sigma_s_prime: [f32; 3],
    #[serde(default)]
    pub thickness_mm: Option<f32>,
    /// This layer's Henyey-Greenstein mean cosine (the material's `g` if absent).
    #[serde(default)]
    pub g: Option<f32>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum OrenNayarKind {
    Qualitative,
    #[default]
    Full,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CookTorranceKind {
    #[default]
    Beckmann,
    Gaussian,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SchlickLayerDesc {
    pub c: [f32; 3],
    pub alpha: f32,
    #[serde(default = "default_one")]
    pub isotropy: f32,
}

fn default_profile_model() -> crate::profile::ModelKind {
    crate::profile::ModelKind::Dipole
}

fn default_ior() -> f32 {
    1.5
}
fn default_black() -> [f32; 3] {
    [0.0; 3]
}

fn default_white() -> [f32; 3] {
    [1.0; 3]
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    Mesh,
    Sphere,
    Quad,
    Box,
}

/// Uniform (one number) or per-axis (three numbers) scale.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f32),
    PerAxis([f32; 3]),
}

impl ScaleDesc {
    pub fn to_array(self) -> [f32; 3] {
        match self {
            ScaleDesc::Uniform(s) => [s; 3],
            ScaleDesc::PerAxis(s) => s,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// Optional label used in messages.
    #[serde(default)]
    pub name: Option<String>,
    pub shape: ShapeKind,
    /// OBJ file, relative to the scene file (shape = "mesh" only).
    #[serde(default)]
    pub file: Option<String>,
    /// Icosphere subdivision level (shape = "sphere" only): 20·4ⁿ triangles.
    #[serde(default)]
    pub subdivisions: Option<u32>,
    pub material: String,
    #[serde(default)]
    pub translate: [f32; 3],
    #[serde(default)]
    pub rotate_deg: [f32; 3],
    #[serde(default = "default_scale")]
    pub scale: ScaleDesc,
}

fn default_scale() -> ScaleDesc {
    ScaleDesc::Uniform(1.0)
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LightDesc {
    /// Isotropic point light; intensity in W/sr.
    Point {
        position: [f32; 3],
        intensity: [f32; 3],
    },
    /// Light arriving from infinitely far; `direction` is the way the light travels;
    /// irradiance on a surface facing it, in W/m².
    Directional {
        direction: [f32; 3],
        irradiance: [f32; 3],
    },
    /// Spot light with a smooth falloff from `falloff_start_deg` to `cone_deg` (half-angles).
    Spot {
        position: [f32; 3],
        target: [f32; 3],
        intensity: [f32; 3],
        cone_deg: f32,
        #[serde(default)]
        falloff_start_deg: Option<f32>,
    },
    /// Light from every direction at infinity: a constant `radiance`, or an equirectangular
    /// EXR `map` (relative to the scene file) times `scale`.
    Environment {
        #[serde(default)]
        radiance: Option<[f32; 3]>,
        #[serde(default)]
        map: Option<String>,
        #[serde(default = "default_one")]
        scale: f32,
        #[serde(default)]
        rotate_y_deg: f32,
    },
}

fn default_one() -> f32 {
    1.0
}

/// Field-by-field checks, each error naming the field and the fix.
struct Check<'a> {
    file: &'a Path,
}

impl Check<'_> {
    fn fail(&self, place: &str, problem: String, fix: &str) -> Error {
        Error::input(self.file, format!("field `{place}`"), problem, fix)
    }

    fn finite(&self, place: &str, v: f32) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.fail(
                place,
                format!("{v} is not a finite number"),
                "give a finite number",
            ))
        }
    }

    fn finite3(&self, place: &str, v: [f32; 3]) -> Result<()> {
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{place}[{i}]"), *x)?;
        }
        Ok(())
    }

    fn positive(&self, place: &str, v: f32, fix: &str) -> Result<()> {
        self.finite(place, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(place, format!("{v} must be greater than zero"), fix))
        }
    }

    fn non_negative3(&self, place: &str, v: [f32; 3], fix: &str) -> Result<()> {
        self.finite3(place, v)?;
        for (i, x) in v.iter().enumerate() {
            if *x < 0.0 {
                return Err(self.fail(&format!("{place}[{i}]"), format!("{x} is negative"), fix));
            }
        }
        Ok(())
    }

    fn unit3(&self, place: &str, v: [f32; 3]) -> Result<()> {
        let fix = "a reflectance is a fraction: give each channel in [0, 1]";
        self.non_negative3(place, v, fix)?;
        for (i, x) in v.iter().enumerate() {
            if *x > 1.0 {
                return Err(self.fail(
                    &format!("{place}[{i}]"),
                    format!("{x} is above 1, which creates energy"),
                    fix,
                ));
            }
        }
        Ok(())
    }

    fn nonzero_vector(&self, place: &str, v: [f32; 3]) -> Result<()> {
        self.finite3(place, v)?;
        if v.iter().all(|x| *x == 0.0) {
            return Err(self.fail(
                place,
                "the vector is zero".into(),
                "give a direction with a non-zero component",
            ));
        }
        Ok(())
    }
}

fn check_alpha(c: &Check, place: &str, a: f32) -> Result<()> {
    c.finite(place, a)?;
    if !(0.0..=1.0).contains(&a) {
        return Err(c.fail(
            place,
            format!("{a} is outside [0, 1]"),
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
    fn validate(&self, c: &Check, prefix: &str) -> Result<()> {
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
                alpha: a,
                alpha_y,
                ..
            } => {
                match (metal, eta, k) {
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
                            "a conductor needs `metal`, or both `eta` and `k`".into(),
                            &format!(
                                "set metal to one of {:?}, or give eta and k per channel",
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
                if *a == 0.0 {
                    return Err(c.fail(
                        &place("alpha"),
                        "Cook-Torrance needs a rough surface".into(),
                        "give alpha > 0, or use a mirror or dielectric",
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
                ..
            } => {
                if let Some(ior) = ior {
                    c.positive(&place("ior"), *ior, ior_fix)?;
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
                                Some(t) if !(t.is_finite() && t > 0.0) => {
                                    return Err(c.fail(
                                        &place(&lp("thickness_mm")),
                                        format!("{t} is not a thickness"),
                                        "give a positive thickness in mm",
                                    ));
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
                        if mfp.contains(&0.0) {
                            return Err(c.fail(
                                &place("mfp_mm"),
                                "a zero mean free path".into(),
                                "give each channel a positive mean free path in mm",
                            ));
                        }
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
                    c.finite(&place("thickness_mm"), *t)?;
                    if *t <= 0.0 {
                        return Err(c.fail(
                            &place("thickness_mm"),
                            format!("{t} is not a thickness"),
                            "give a positive slab thickness in mm",
                        ));
                    }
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
            MaterialDesc::Emitter { radiance, .. } => c.non_negative3(
                &place("radiance"),
                *radiance,
                "emitted radiance cannot be negative",
            ),
        }
    }
}

impl SceneDesc {
    /// Parses TOML; syntax, unknown fields and wrong types are reported with line and column.
    pub fn parse(text: &str, file: &Path) -> Result<SceneDesc> {
        let desc: SceneDesc = toml::from_str(text).map_err(|e| {
            let place = match e.span() {
                Some(span) => {
                    let before = &text[..span.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                    format!("line {line}, column {column}")
                }
                None => "document".to_string(),
            };
            Error::input(
                file,
                place,
                e.message().trim().replace('\n', " "),
                "correct the TOML there (the format is documented in scenes/README.md)",
            )
        })?;
        desc.validate(file)?;
        Ok(desc)
    }

    /// Checks every value that the types alone do not rule out.
    pub fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        if !(self.scale_mm_per_unit.is_finite() && self.scale_mm_per_unit > 0.0) {
            return Err(c.fail(
                "scale_mm_per_unit",
                format!(
                    "{} must be a finite number above zero",
                    self.scale_mm_per_unit
                ),
                "state how many millimetres one scene unit is, e.g. 10.0",
            ));
        }
        let cam = &self.camera;
        c.finite3("camera.position", cam.position)?;
        c.finite3("camera.target", cam.target)?;
        c.nonzero_vector("camera.up", cam.up)?;
        c.finite("camera.fov_deg", cam.fov_deg)?;
        if !(cam.fov_deg > 0.0 && cam.fov_deg < 180.0) {
            return Err(c.fail(
                "camera.fov_deg",
                format!("{} is outside (0, 180)", cam.fov_deg),
                "give a vertical field of view between 0 and 180 degrees",
            ));
        }
        let view = glam::Vec3::from(cam.target) - glam::Vec3::from(cam.position);
        if view.length_squared() == 0.0 {
            return Err(c.fail(
                "camera.target",
                "the target equals the position".into(),
                "move the target away from the camera position",
            ));
        }
        if view
            .normalize()
            .cross(glam::Vec3::from(cam.up).normalize())
            .length()
            < 1e-4
        {
            return Err(c.fail(
                "camera.up",
                "up is parallel to the viewing direction".into(),
                "choose an up vector that is not along target - position",
            ));
        }
        let film = &self.film;
        if film.width == 0 || film.height == 0 {
            return Err(c.fail(
                "film",
                format!("the film is {}x{} pixels", film.width, film.height),
                "give a width and height of at least 1 pixel",
            ));
        }
        if film.width > 1 << 15 || film.height > 1 << 15 {
            return Err(c.fail(
                "film",
                format!("the film is {}x{} pixels", film.width, film.height),
                "keep width and height at most 32768",
            ));
        }
        if film.spp == 0 {
            return Err(c.fail(
                "film.spp",
                "0 samples per pixel renders nothing".into(),
                "give at least 1 sample per pixel",
            ));
        }
        c.finite("film.exposure", film.exposure)?;
        if self.integrator.max_depth == 0 {
            return Err(c.fail(
                "integrator.max_depth",
                "0 bounces shows only light sources".into(),
                "give max_depth of at least 1",
            ));
        }
        for (name, m) in &self.materials {
            m.validate(&c, &format!("materials.{name}"))?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            let place = |f: &str| format!("objects[{i}].{f}");
            if !self.materials.contains_key(&o.material) {
                let known: Vec<&str> = self.materials.keys().map(String::as_str).collect();
                return Err(c.fail(
                    &place("material"),
                    format!("no material is named `{}`", o.material),
                    &format!(
                        "use one of [{}] or define [materials.{}]",
                        known.join(", "),
                        o.material
                    ),
                ));
            }
            match (o.shape, &o.file) {
                (ShapeKind::Mesh, None) => {
                    return Err(c.fail(
                        &place("file"),
                        "a mesh object needs a file".into(),
                        "add file = \"path/to/mesh.obj\"",
                    ));
                }
                (ShapeKind::Mesh, Some(_)) => {}
                (_, Some(_)) => {
                    return Err(c.fail(
                        &place("file"),
                        "only shape = \"mesh\" reads a file".into(),
                        "remove `file` or set shape = \"mesh\"",
                    ));
                }
                (_, None) => {}
            }
            if o.subdivisions.is_some() && o.shape != ShapeKind::Sphere {
                return Err(c.fail(
                    &place("subdivisions"),
                    "only spheres are subdivided".into(),
                    "remove `subdivisions`",
                ));
            }
            if o.subdivisions.is_some_and(|s| s > 9) {
                return Err(c.fail(
                    &place("subdivisions"),
                    "more than 9 levels is over 5 million triangles".into(),
                    "use at most 9 subdivisions",
                ));
            }
            c.finite3(&place("translate"), o.translate)?;
            c.finite3(&place("rotate_deg"), o.rotate_deg)?;
            let s = o.scale.to_array();
            c.finite3(&place("scale"), s)?;
            if s.contains(&0.0) {
                return Err(c.fail(
                    &place("scale"),
                    "a zero scale flattens the object".into(),
                    "give non-zero scale factors",
                ));
            }
        }
        let mut environments = 0;
        for (i, l) in self.lights.iter().enumerate() {
            let place = |f: &str| format!("lights[{i}].{f}");
            let fix = "light quantities cannot be negative";
            match l {
                LightDesc::Point {
                    position,
                    intensity,
                } => {
                    c.finite3(&place("position"), *position)?;
                    c.non_negative3(&place("intensity"), *intensity, fix)?;
                }
                LightDesc::Directional {
                    direction,
                    irradiance,
                } => {
                    c.nonzero_vector(&place("direction"), *direction)?;
                    c.non_negative3(&place("irradiance"), *irradiance, fix)?;
                }
                LightDesc::Spot {
                    position,
                    target,
                    intensity,
                    cone_deg,
                    falloff_start_deg,
                } => {
                    c.finite3(&place("position"), *position)?;
                    c.finite3(&place("target"), *target)?;
                    if position == target {
                        return Err(c.fail(
                            &place("target"),
                            "the target equals the position".into(),
                            "aim the spot at a different point",
                        ));
                    }
                    c.non_negative3(&place("intensity"), *intensity, fix)?;
                    c.finite(&place("cone_deg"), *cone_deg)?;
                    if !(*cone_deg > 0.0 && *cone_deg <= 90.0) {
                        return Err(c.fail(
                            &place("cone_deg"),
                            format!("{cone_deg} is outside (0, 90]"),
                            "give the cone's half-angle in degrees",
                        ));
                    }
                    if let Some(f) = falloff_start_deg {
                        c.finite(&place("falloff_start_deg"), *f)?;
                        if !(*f >= 0.0 && f <= cone_deg) {
                            return Err(c.fail(
                                &place("falloff_start_deg"),
                                format!("{f} is outside [0, cone_deg]"),
                                "start the falloff inside the cone",
                            ));
                        }
                    }
                }
                LightDesc::Environment {
                    radiance,
                    map,
                    scale,
                    rotate_y_deg,
                } => {
                    environments += 1;
                    match (radiance, map) {
                        (Some(r), None) => c.non_negative3(&place("radiance"), *r, fix)?,
                        (None, Some(_)) => {}
                        _ => {
                            return Err(c.fail(
                                &place("radiance"),
                                "an environment needs exactly one of `radiance` and `map`".into(),
                                "give either a constant radiance or an EXR map",
                            ));
                        }
                    }
                    c.finite(&place("scale"), *scale)?;
                    if *scale < 0.0 {
                        return Err(c.fail(
                            &place("scale"),
                            format!("{scale} is negative"),
                            "give a non-negative scale",
                        ));
                    }
                    c.finite(&place("rotate_y_deg"), *rotate_y_deg)?;
                }
            }
        }
        if environments > 1 {
            return Err(c.fail(
                "lights",
                format!("{environments} environment lights"),
                "keep one environment light",
            ));
        }
        Ok(())
    }
}
