//! Microfacet models after Walter, Marschner, Li & Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces" (EGSR), over GGX or Beckmann ([`Microfacet`]; the names
//! say GGX, the default): a rough reflector (any Fresnel: conductors, or a dielectric's
//! specular reflection alone) and a rough dielectric that reflects and transmits. Smith masking
//! separable or height-correlated, anisotropic α, and sampling of visible normals (Heitz 2018
//! for GGX, Heitz & d'Eon 2014 for Beckmann). Below α = 1e-3 both fall back to their smooth counterparts,
//! whose lobes f32 directions resolve reliably (as pbrt-v4's EffectivelySmooth).

use super::fresnel::{Fresnel, fresnel_dielectric, refract};
use super::microfacet::Microfacet;
use super::{BsdfSample, LobeFlags, TransportMode};
use crate::color::Rgb;
use crate::math::Measure;
use glam::{Vec2, Vec3};

pub const SMOOTH_ALPHA: f32 = 1e-3;

#[derive(Clone, Debug)]
pub struct GgxReflection {
    pub distribution: Microfacet,
    pub fresnel: Fresnel,
    pub correlated: bool,
}

impl GgxReflection {
    pub fn is_smooth(&self) -> bool {
        self.distribution.max_alpha() < SMOOTH_ALPHA
    }

    /// Walter 2007 eq. 20: f = F(wo·h) G D / (4 |cos θo cos θi|); wo, wi above the surface.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if self.is_smooth() || wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::BLACK;
        }
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Rgb::BLACK;
        }
        let d = self.distribution.d(h);
        let g = self.distribution.g(wo, wi, self.correlated);
        self.fresnel.eval(wo.dot(h)) * (d * g / (4.0 * wo.z * wi.z))
    }

    /// Visible-normal density over the reflection Jacobian 1/(4 wo·h) (Walter 2007 eq. 14).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.is_smooth() || wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return 0.0;
        }
        self.distribution.d_visible(wo, h) / (4.0 * wo.dot(h))
    }

    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        if self.is_smooth() {
            return super::SmoothConductor {
                fresnel: self.fresnel,
            }
            .sample(wo);
        }
        let h = self.distribution.sample_visible(wo, u);
        let wi = 2.0 * wo.dot(h) * h - wo;
        BsdfSample::reflection(
            wi,
            |wi| self.eval(wo, wi),
            |wi| self.pdf(wo, wi),
            LobeFlags::GLOSSY,
        )
    }
}

#[derive(Clone, Debug)]
pub struct GgxDielectric {
    pub distribution: Microfacet,
    /// Relative index η_inside/η_outside; +z is outside.
    pub eta: f32,
    pub correlated: bool,
}

/// The generalized half vector of Walter 2007 eq. 16 (reflection: ωo + ωi; refraction:
/// ωo + η'ωi), turned to +z; with η' the index of the side of ωi over that of ωo.
fn half_vector(wo: Vec3, wi: Vec3, eta: f32) -> Option<(Vec3, f32, bool)> {
    let reflect = wo.z * wi.z > 0.0;
    let etap = if reflect {
        1.0
    } else if wo.z > 0.0 {
        eta
    } else {
        1.0 / eta
    };
    let m = wi * etap + wo;
    if wo.z == 0.0 || wi.z == 0.0 || m.length_squared() == 0.0 {
        return None;
    }
    let m = m.normalize();
    let m = if m.z < 0.0 { -m } else { m };
    // Both directions must be on the front side of the microfacet they scatter at.
    if m.dot(wi) * wi.z < 0.0 || m.dot(wo) * wo.z < 0.0 {
        return None;
    }
    Some((m, etap, reflect))
}

impl GgxDielectric {
    /// Smooth when α is below f32's reach, or when the interface is index-matched to within
    /// 1e-3: it then reflects under 2.5e-7 and bends rays by under 0.06°, while the rough
    /// transmission Jacobian (Walter 2007, eq. 17) would divide by (1 − 1/η)² ≈ 0.
    pub fn is_smooth(&self) -> bool {
        self.distribution.max_alpha() < SMOOTH_ALPHA || (self.eta - 1.0).abs() < 1e-3
    }

    /// Walter 2007 eq. 20 (reflection) and eq. 21 (transmission); transmitted radiance is
    /// divided by η'² (their eq. 21 is for importance).
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if self.is_smooth() {
            return Rgb::BLACK;
        }
        let Some((m, etap, reflect)) = half_vector(wo, wi, self.eta) else {
            return Rgb::BLACK;
        };
        let f = fresnel_dielectric(wo.dot(m), self.eta);
        let d = self.distribution.d(m);
        let g = self.distribution.g(wo, wi, self.correlated);
        if reflect {
            return Rgb::splat(d * g * f / (4.0 * wo.z * wi.z).abs());
        }
        let denom = (wi.dot(m) + wo.dot(m) / etap).powi(2) * wi.z * wo.z;
        let mut t = d * g * (1.0 - f) * (wi.dot(m) * wo.dot(m) / denom).abs();
        if mode == TransportMode::Radiance {
            t /= etap * etap;
        }
        Rgb::splat(t)
    }

    /// Visible normals of ωo, chosen for reflection with probability F, with the Jacobians of
    /// Walter 2007 eqs. 14 and 17.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.is_smooth() {
            return 0.0;
        }
        let Some((m, etap, reflect)) = half_vector(wo, wi, self.eta) else {
            return 0.0;
        };
        let r = fresnel_dielectric(wo.dot(m), self.eta);
        let dv = self.distribution.d_visible(wo, m);
        if reflect {
            dv / (4.0 * wo.dot(m).abs()) * r
        } else {
            let denom = (wi.dot(m) + wo.dot(m) / etap).powi(2);
            dv * wi.dot(m).abs() / denom * (1.0 - r)
        }
    }

    pub fn sample(
        &self,
        wo: Vec3,
        u_lobe: f32,
        u: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        if self.is_smooth() {
            return super::SmoothDielectric { eta: self.eta }.sample(wo, u_lobe, mode);
        }
        if wo.z == 0.0 {
            return None;
        }
        let m = self.distribution.sample_visible(wo, u);
        let r = fresnel_dielectric(wo.dot(m), self.eta);
        let (wi, lobe, eta) = if u_lobe < r {
            let wi = 2.0 * wo.dot(m) * m - wo;
            if wi.z * wo.z <= 0.0 {
                return None;
            }
            (wi, LobeFlags::REFLECTION, 1.0)
        } else {
            let (wi, etap) = refract(wo, m, self.eta)?;
            if wi.z * wo.z >= 0.0 {
                return None;
            }
            (wi, LobeFlags::TRANSMISSION, etap)
        };
        let pdf = self.pdf(wo, wi);
        let f = self.eval(wo, wi, mode);
        if !(pdf > 0.0) || !f.is_finite() {
            return None;
        }
        Some(BsdfSample {
            f,
            wi_local: wi,
            pdf,
            measure: Measure::SolidAngle,
            lobe: lobe.union(LobeFlags::GLOSSY),
            eta,
        })
    }
}
