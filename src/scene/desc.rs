//! The scene file format, as parsed from TOML: plain data, validated field by field before any
//! rendering structure is built. Documented in `scenes/README.md`.

use serde::Deserialize;
use std::collections::BTreeMap;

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
    /// Textures that material parameters name instead of giving numbers.
    #[serde(default)]
    pub textures: BTreeMap<String, super::textures::TextureDesc>,
    /// Which material parameters are textures (found by the parser; see `scene::textures`).
    #[serde(skip)]
    pub maps: super::textures::MaterialMaps,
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
    /// "sobol" (scrambled Sobol points for the first dimensions of every sample) or
    /// "independent" (pseudo-random numbers only).
    #[serde(default)]
    pub sampler: crate::sampler::SamplerKind,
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
    /// Random walks skip the ray of a step that stays inside a ball no surface enters; off,
    /// every step is traced (the same image, slower: for measuring what the balls save).
    #[serde(default = "default_true")]
    pub walk_clearance: bool,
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
            walk_clearance: true,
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
        /// The microfacet distribution (GGX by default).
        #[serde(default)]
        distribution: MicrofacetKind,
    },
    /// Metal with the exact conductor Fresnel: a named `metal`, explicit `eta` and `k`, or a
    /// normal-incidence `reflectance` (η = 1 and the k that reflects it); smooth for
    /// alpha = 0, GGX otherwise.
    Conductor {
        #[serde(default)]
        metal: Option<String>,
        #[serde(default)]
        eta: Option<[f32; 3]>,
        #[serde(default)]
        k: Option<[f32; 3]>,
        #[serde(default)]
        reflectance: Option<[f32; 3]>,
        #[serde(default)]
        alpha: f32,
        #[serde(default)]
        alpha_y: Option<f32>,
        #[serde(default = "default_true")]
        height_correlated: bool,
        /// The microfacet distribution (GGX by default).
        #[serde(default)]
        distribution: MicrofacetKind,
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
        /// The microfacet distribution (GGX by default).
        #[serde(default)]
        distribution: MicrofacetKind,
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
        /// What a diffusion profile's total is kept on: the object's own surface, or the
        /// half-space it was derived for.
        #[serde(default)]
        normalization: Normalization,
        /// A textured medium's profile: the medium's at the point where light enters, where it
        /// leaves, or the average of the two (`bssrdf::maps`).
        #[serde(default)]
        profile_at: ProfileAt,
        /// A stack of layers, top first (model = "layered"); the last may omit its thickness
        /// to be semi-infinite. Replaces preset and coefficients.
        #[serde(default)]
        layers: Vec<LayerDesc>,
        /// How the profile is applied: probe sampling, or a texture made before the camera
        /// pass (`texture_space`).
        #[serde(default)]
        method: SubsurfaceMethod,
        /// Texture-space methods: atlas texels per mm on the surface.
        #[serde(default)]
        texels_per_mm: Option<f32>,
        /// Texture-space methods: irradiance samples per texel.
        #[serde(default)]
        irradiance_samples: Option<u32>,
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

/// A rough reflector's or dielectric's distribution: GGX, or Beckmann with Smith's exact G1 or
/// with Walter et al.'s rational one (as Mitsuba 3 has it).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MicrofacetKind {
    #[default]
    Ggx,
    Beckmann,
    BeckmannRational,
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

/// What a diffusion profile's total is kept on (`integrator::reach`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Normalization {
    /// Kept on the object's surface and calibrated by distance against random walks inside
    /// the object (homogeneous media; a layer stack is kept on its surface only).
    #[default]
    Object,
    /// The light entering at a point leaves, summed over the object's surface, with the
    /// profile's half-space total.
    Surface,
    /// The profile as derived: on finite objects the part beyond their surface is lost.
    HalfSpace,
}

/// How a diffusion profile turns into light leaving a translucent object.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize, clap::ValueEnum,
)]
pub enum SubsurfaceMethod {
    /// Exit points found by probe rays (`bssrdf`): unbiased for the profile.
    #[default]
    #[serde(rename = "probe")]
    #[value(name = "probe")]
    Probe,
    /// Texture-space diffusion: irradiance blurred in the object's UV atlas.
    #[serde(rename = "texture-space")]
    #[value(name = "texture-space")]
    TextureSpace,
    /// The depth-map approximation alone: local light plus light through the thickness.
    #[serde(rename = "depth-map")]
    #[value(name = "depth-map")]
    DepthMap,
    /// Both: the blur plus the light through the thickness (d'Eon's modified translucent
    /// shadow maps).
    #[serde(rename = "texture-space+depth-map")]
    #[value(name = "texture-space+depth-map")]
    TextureSpaceDepthMap,
}

impl SubsurfaceMethod {
    pub fn name(self) -> &'static str {
        match self {
            SubsurfaceMethod::Probe => "probe",
            SubsurfaceMethod::TextureSpace => "texture-space",
            SubsurfaceMethod::DepthMap => "depth-map",
            SubsurfaceMethod::TextureSpaceDepthMap => "texture-space+depth-map",
        }
    }
}

/// Where a textured medium's profile is read from the maps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileAt {
    /// Where the light enters: detail blurred over the profile's width, smooth seams.
    #[default]
    Entry,
    /// Where it leaves towards the viewer: the maps' detail sharp, seams as steps.
    Exit,
    /// The average of the two profiles: reciprocal, half of each.
    Both,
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
