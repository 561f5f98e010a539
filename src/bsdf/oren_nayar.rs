//! Oren & Nayar 1994, "Generalization of Lambert's Reflectance Model" (SIGGRAPH): Lambertian
//! V-groove facets with a Gaussian slope-angle distribution of standard deviation σ (radians;
//! σ = α in lucent's roughness convention).
//!
//! - `Qualitative`: the slides' A/B form, f = ρ/π (A + B max(0, cos(φi − φr)) sin α tan β),
//!   A = 1 − 0.5σ²/(σ² + 0.57), B = 0.45σ²/(σ² + 0.09). (The paper's C1 uses 0.33 where the
//!   slides' A uses 0.57.)
//! - `Full`: the paper's direct term L1 with its coefficients C1, C2, C3 plus the
//!   interreflection term L2 (section 4.4).

use super::{BsdfSample, LobeFlags};
use crate::color::Rgb;
use crate::math::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrenNayarModel {
    Qualitative,
    Full,
}

#[derive(Clone, Debug)]
pub struct OrenNayar {
    pub albedo: Rgb,
    pub sigma: f32,
    pub model: OrenNayarModel,
}

/// (sin θ, tan θ, θ) of a direction above the surface.
fn angles(w: Vec3) -> (f32, f32, f32) {
    let cos = w.z.clamp(0.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    (
        sin,
        if cos > 0.0 { sin / cos } else { f32::INFINITY },
        cos.acos(),
    )
}

/// cos(φi − φo) from the tangent-plane projections; zero when either is along the normal
/// (every term that uses it then vanishes or is independent of it).
fn cos_delta_phi(wo: Vec3, wi: Vec3) -> f32 {
    let (a, b) = (Vec2::new(wo.x, wo.y), Vec2::new(wi.x, wi.y));
    let d = a.length() * b.length();
    if d > 0.0 {
        (a.dot(b) / d).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

impl OrenNayar {
    /// wo, wi above the surface.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::BLACK;
        }
        let s2 = self.sigma * self.sigma;
        let (sin_o, tan_o, theta_o) = angles(wo);
        let (sin_i, tan_i, theta_i) = angles(wi);
        // α = max(θi, θo), β = min(θi, θo).
        let (alpha, beta, sin_alpha, tan_beta) = if theta_i > theta_o {
            (theta_i, theta_o, sin_i, tan_o)
        } else {
            (theta_o, theta_i, sin_o, tan_i)
        };
        let cos_dphi = cos_delta_phi(wo, wi);
        match self.model {
            OrenNayarModel::Qualitative => {
                let a = 1.0 - 0.5 * s2 / (s2 + 0.57);
                let b = 0.45 * s2 / (s2 + 0.09);
                self.albedo * (FRAC_1_PI * (a + b * cos_dphi.max(0.0) * sin_alpha * tan_beta))
            }
            OrenNayarModel::Full => {
                let c1 = 1.0 - 0.5 * s2 / (s2 + 0.33);
                let two_beta_pi = 2.0 * beta / PI;
                let c2 = 0.45 * s2 / (s2 + 0.09)
                    * if cos_dphi >= 0.0 {
                        sin_alpha
                    } else {
                        sin_alpha - two_beta_pi.powi(3)
                    };
                let c3 = 0.125 * s2 / (s2 + 0.09) * (4.0 * alpha * beta / (PI * PI)).powi(2);
                // The fitted C2 term can pull L1 below zero for grazing forward scattering
                // (cos Δφ = −1 with both angles large); radiance cannot be negative, so clamp.
                let direct = (c1
                    + cos_dphi * c2 * tan_beta
                    + (1.0 - cos_dphi.abs()) * c3 * ((alpha + beta) * 0.5).tan())
                .max(0.0);
                let inter = 0.17 * s2 / (s2 + 0.13) * (1.0 - cos_dphi * two_beta_pi * two_beta_pi);
                (self.albedo * direct + self.albedo * self.albedo * inter) * FRAC_1_PI
            }
        }
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            0.0
        } else {
            cosine_hemisphere_pdf(wi.z)
        }
    }

    /// Cosine-weighted: not proportional to f, but the lobe is close to Lambert's.
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        BsdfSample::reflection(
            square_to_cosine_hemisphere(u),
            |wi| (self.eval(wo, wi), self.pdf(wo, wi)),
            LobeFlags::DIFFUSE,
        )
    }
}
