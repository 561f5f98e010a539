//! Light from infinitely far away in every direction: a constant radiance, or an
//! equirectangular map importance-sampled by luminance·sin θ (pbrt-v3 section 14.2.4).
//!
//! Mapping (world y is up): θ = acos(y) from +y, φ = atan2(z, x) − rotation, u = φ/2π,
//! v = θ/π; texel (0, 0) is the top-left of the image, at u = 0, v = 0.

use super::LightSample;
use crate::color::Rgb;
use crate::math::{Distribution2D, UNIFORM_SPHERE_PDF, square_to_uniform_sphere};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Rgb>,
    distribution: Distribution2D,
    /// Average radiance luminance over the sphere, for light selection.
    mean_luminance: f32,
}

impl EnvironmentMap {
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>) -> Self {
        assert_eq!(texels.len(), width * height);
        let mut func = Vec::with_capacity(texels.len());
        for y in 0..height {
            let sin_theta = (PI * (y as f32 + 0.5) / height as f32).sin() as f64;
            func.extend(
                texels[y * width..(y + 1) * width]
                    .iter()
                    .map(|t| t.luminance().max(0.0) as f64 * sin_theta),
            );
        }
        let distribution = Distribution2D::new(&func, width, height);
        // ∫ L dω / 4π with dω = 2π² sin θ du dv.
        let integral: f64 = func.iter().sum::<f64>() / (width * height) as f64;
        let mean_luminance = (integral * 2.0 * (PI as f64).powi(2) / (4.0 * PI as f64)) as f32;
        EnvironmentMap {
            width,
            height,
            texels,
            distribution,
            mean_luminance,
        }
    }

    fn lookup(&self, uv: Vec2) -> Rgb {
        let x = ((uv.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((uv.y * self.height as f32) as usize).min(self.height - 1);
        self.texels[y * self.width + x]
    }
}

#[derive(Clone, Debug)]
pub enum Emission {
    Constant(Rgb),
    Map(EnvironmentMap),
}

#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    pub emission: Emission,
    pub scale: f32,
    /// Rotation about +y, radians.
    pub rotation: f32,
}

impl EnvironmentLight {
    pub fn direction_to_uv(&self, w: Vec3) -> Vec2 {
        let theta = w.y.clamp(-1.0, 1.0).acos();
        let phi = (w.z.atan2(w.x) - self.rotation).rem_euclid(2.0 * PI);
        Vec2::new(
            (phi / (2.0 * PI)).min(1.0 - f32::EPSILON),
            (theta / PI).min(1.0 - f32::EPSILON),
        )
    }

    pub fn uv_to_direction(&self, uv: Vec2) -> Vec3 {
        let theta = uv.y * PI;
        let phi = uv.x * 2.0 * PI + self.rotation;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    }

    /// Radiance arriving from direction `w` (pointing away from the scene).
    pub fn eval(&self, w: Vec3) -> Rgb {
        match &self.emission {
            Emission::Constant(l) => *l * self.scale,
            Emission::Map(m) => m.lookup(self.direction_to_uv(w)) * self.scale,
        }
    }

    pub fn pdf(&self, w: Vec3) -> f32 {
        match &self.emission {
            Emission::Constant(_) => UNIFORM_SPHERE_PDF,
            Emission::Map(m) => {
                let uv = self.direction_to_uv(w);
                let sin_theta = (uv.y * PI).sin();
                if sin_theta <= 0.0 {
                    return 0.0;
                }
                m.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta)
            }
        }
    }

    pub fn sample_li(&self, u: Vec2) -> Option<LightSample> {
        let (wi, pdf) = match &self.emission {
            Emission::Constant(_) => (square_to_uniform_sphere(u), UNIFORM_SPHERE_PDF),
            Emission::Map(m) => {
                let (uv, pdf_uv) = m.distribution.sample(u);
                let sin_theta = (uv.y * PI).sin();
                if sin_theta <= 0.0 || pdf_uv == 0.0 {
                    return None;
                }
                (
                    self.uv_to_direction(uv),
                    pdf_uv / (2.0 * PI * PI * sin_theta),
                )
            }
        };
        let li = self.eval(wi);
        if li.is_black() {
            return None;
        }
        Some(LightSample {
            li,
            wi,
            distance: f32::INFINITY,
            pdf,
            is_delta: false,
            n_light: Vec3::ZERO,
        })
    }

    pub fn power(&self, scene_radius: f32) -> f64 {
        let mean = match &self.emission {
            Emission::Constant(l) => l.luminance(),
            Emission::Map(m) => m.mean_luminance,
        };
        let r = scene_radius as f64;
        std::f64::consts::PI * r * r * mean as f64 * self.scale as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    fn test_map() -> EnvironmentLight {
        let (w, h) = (16, 8);
        let texels = (0..w * h)
            .map(|i| Rgb::splat(((i * 7) % 5) as f32 + if i == 37 { 50.0 } else { 0.1 }))
            .collect();
        EnvironmentLight {
            emission: Emission::Map(EnvironmentMap::new(w, h, texels)),
            scale: 1.0,
            rotation: 0.7,
        }
    }

    #[test]
    fn uv_and_direction_round_trip() {
        let env = test_map();
        let mut s = Sampler::for_pixel(3, 4);
        for _ in 0..1000 {
            let uv = s.next_2d() * 0.98 + Vec2::splat(0.01);
            let back = env.direction_to_uv(env.uv_to_direction(uv));
            assert!((back - uv).length() < 1e-4, "{uv} -> {back}");
        }
    }

    #[test]
    fn map_pdf_integrates_to_one_over_the_sphere() {
        // Riemann sum over directions on a fine (θ, φ) grid: ∫ pdf dω = 1.
        let env = test_map();
        let (nt, np) = (400, 800);
        let mut sum = 0.0f64;
        for i in 0..nt {
            let theta = PI * (i as f32 + 0.5) / nt as f32;
            for j in 0..np {
                let phi = 2.0 * PI * (j as f32 + 0.5) / np as f32;
                let w = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                sum += (env.pdf(w) * theta.sin()) as f64;
            }
        }
        let integral = sum * (PI as f64 / nt as f64) * (2.0 * PI as f64 / np as f64);
        assert!((integral - 1.0).abs() < 5e-3, "integral {integral}");
    }

    #[test]
    fn sampled_pdf_matches_pdf_function() {
        let env = test_map();
        let mut s = Sampler::for_pixel(5, 6);
        for _ in 0..1000 {
            if let Some(ls) = env.sample_li(s.next_2d()) {
                let p = env.pdf(ls.wi);
                assert!(
                    (ls.pdf - p).abs() <= 1e-3 * p.max(1.0),
                    "{} vs {}",
                    ls.pdf,
                    p
                );
            }
        }
    }
}
