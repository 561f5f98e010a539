//! Isotropic point light: E = I cos θ / d² (inverse-square law).

use super::LightSample;
use crate::color::Rgb;
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3,
    /// W/sr.
    pub intensity: Rgb,
}

impl PointLight {
    pub fn sample_li(&self, p: Vec3) -> Option<LightSample> {
        let d = self.position - p;
        let dist2 = d.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let distance = dist2.sqrt();
        Some(LightSample {
            li: self.intensity / dist2,
            wi: d / distance,
            distance,
            pdf: 1.0,
            is_delta: true,
            n_light: Vec3::ZERO,
        })
    }

    pub fn power(&self) -> f64 {
        4.0 * std::f64::consts::PI * self.intensity.luminance() as f64
    }
}
