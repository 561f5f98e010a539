//! Light sources. Delta lights (point, spot, directional) can only be sampled; area and
//! environment lights can also be hit by BSDF-sampled rays, and so are combined with BSDF
//! sampling by multiple importance sampling.

pub mod area;
pub mod directional;
pub mod environment;
pub mod point;
pub mod selection;
pub mod spot;

pub use area::AreaLight;
pub use directional::DirectionalLight;
pub use environment::EnvironmentLight;
pub use point::PointLight;
pub use spot::SpotLight;

use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// A direction towards a light with the radiance arriving along it.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Incident radiance (delta lights: intensity over distance², or irradiance).
    pub li: Rgb,
    /// Unit direction from the shaded point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled light point; infinite for lights at infinity.
    pub distance: f32,
    /// Solid-angle density, or 1 for delta lights (see `is_delta`).
    pub pdf: f32,
    pub is_delta: bool,
    /// Normal at the sampled light point (zero for lights without a surface).
    pub n_light: Vec3,
}

#[derive(Clone, Debug)]
pub enum Light {
    Point(PointLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
    Area(AreaLight),
    Environment(EnvironmentLight),
}

impl Light {
    /// Samples a direction from `p` towards the light.
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point(l) => l.sample_li(p),
            Light::Spot(l) => l.sample_li(p),
            Light::Directional(l) => l.sample_li(),
            Light::Area(l) => l.sample_li(p, u),
            Light::Environment(l) => l.sample_li(u),
        }
    }

    /// Whether the light lies at infinity (reached by directions, not points).
    pub fn is_at_infinity(&self) -> bool {
        matches!(self, Light::Directional(_) | Light::Environment(_))
    }

    /// Emitted power (luminance-weighted watts) for choosing among lights; lights at infinity
    /// are measured over a disk of the scene's bounding radius, as in pbrt-v3 section 12.4.
    /// Emitted power in f64: a scene of 1e12 units lit by radiance 1e30 overflows f32.
    pub fn power(&self, scene_radius: f32) -> f64 {
        match self {
            Light::Point(l) => l.power(),
            Light::Spot(l) => l.power(),
            Light::Directional(l) => l.power(scene_radius),
            Light::Area(l) => l.power(),
            Light::Environment(l) => l.power(scene_radius),
        }
    }
}
