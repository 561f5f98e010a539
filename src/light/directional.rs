//! Directional light: parallel light from infinitely far away.

use super::LightSample;
use crate::color::Rgb;
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit direction the light travels in.
    pub direction: Vec3,
    /// W/m² on a surface facing the light.
    pub irradiance: Rgb,
}

impl DirectionalLight {
    pub fn sample_li(&self) -> Option<LightSample> {
        Some(LightSample {
            li: self.irradiance,
            wi: -self.direction,
            distance: f32::INFINITY,
            pdf: 1.0,
            is_delta: true,
            n_light: Vec3::ZERO,
        })
    }

    pub fn power(&self, scene_radius: f32) -> f64 {
        let r = scene_radius as f64;
        std::f64::consts::PI * r * r * self.irradiance.luminance() as f64
    }
}
