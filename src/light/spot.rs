//! Spot light: a point light restricted to a cone, with the smoothstep falloff of pbrt-v4
//! (section 12.1.2).

use super::LightSample;
use crate::color::Rgb;
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis of the cone, pointing away from the light.
    pub axis: Vec3,
    pub intensity: Rgb,
    pub cos_cone: f32,
    pub cos_falloff_start: f32,
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl SpotLight {
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        smoothstep(self.cos_cone, self.cos_falloff_start, cos_theta)
    }

    pub fn sample_li(&self, p: Vec3) -> Option<LightSample> {
        let d = self.position - p;
        let dist2 = d.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let distance = dist2.sqrt();
        let wi = d / distance;
        let falloff = self.falloff((-wi).dot(self.axis));
        if falloff == 0.0 {
            return None;
        }
        Some(LightSample {
            li: self.intensity * (falloff / dist2),
            wi,
            distance,
            pdf: 1.0,
            is_delta: true,
            n_light: Vec3::ZERO,
        })
    }

    /// ∫ I·falloff dω: full intensity inside the inner cone, half on average across the
    /// falloff band (pbrt-v4 SpotLight::Phi).
    pub fn power(&self) -> f64 {
        let two_pi = 2.0 * std::f64::consts::PI;
        self.intensity.luminance() as f64
            * two_pi
            * ((1.0 - self.cos_falloff_start) + 0.5 * (self.cos_falloff_start - self.cos_cone))
                as f64
    }
}
