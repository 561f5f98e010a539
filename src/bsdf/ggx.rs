//! Microfacet models after Walter, Marschner, Li & Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces" (EGSR), over GGX or Beckmann ([`Microfacet`]; the names
//! say GGX, the default): a rough reflector (any Fresnel: conductors, or a dielectric's
//! specular reflection alone) and a rough dielectric that reflects and transmits. Smith masking
//! separable or height-correlated, anisotropic α, and sampling of visible normals (Heitz 2018
//! for GGX, Heitz & d'Eon 2014 for Beckmann). Below α = 1e-3 both fall back to their smooth counterparts,
//! whose lobes f32 directions resolve reliably (as pbrt-v4's EffectivelySmooth).

use super::fresnel::{Fresnel, fresnel_dielectric, refract};
use super::microfacet::{Microfacet, MicrofacetTerms};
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

    /// The half vector of a reflection above the surface and the microfacet terms there;
    /// None where the model has no glossy lobe for the pair.
    fn geometry(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, MicrofacetTerms)> {
        if self.is_smooth() || wo.z <= 0.0 || wi.z <= 0.0 {
            return None;
        }
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return None;
        }
        Some((h, self.distribution.terms(wo, wi, h, self.correlated)))
    }

    /// Walter 2007 eq. 20: f = F(wo·h) G D / (4 |cos θo cos θi|); wo, wi above the surface.
    fn value(&self, wo: Vec3, wi: Vec3, h: Vec3, t: &MicrofacetTerms) -> Rgb {
        self.fresnel.eval(wo.dot(h)) * (t.d * t.g / (4.0 * wo.z * wi.z))
    }

    /// Visible-normal density over the reflection Jacobian 1/(4 wo·h) (Walter 2007 eq. 14).
    fn density(wo: Vec3, h: Vec3, t: &MicrofacetTerms) -> f32 {
        t.d_visible_wo / (4.0 * wo.dot(h))
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        self.geometry(wo, wi)
            .map_or(Rgb::BLACK, |(h, t)| self.value(wo, wi, h, &t))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.geometry(wo, wi)
            .map_or(0.0, |(h, t)| Self::density(wo, h, &t))
    }

    /// `eval` and `pdf` together, sharing the half vector and the microfacet terms.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        self.geometry(wo, wi).map_or((Rgb::BLACK, 0.0), |(h, t)| {
            (self.value(wo, wi, h, &t), Self::density(wo, h, &t))
        })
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
        // The value and density at the sampled normal itself: the half vector of (wo, wi)
        // is h again, up to rounding, so it is not formed a second time.
        BsdfSample::reflection(
            wi,
            |wi| {
                let t = self.distribution.terms(wo, wi, h, self.correlated);
                (self.value(wo, wi, h, &t), Self::density(wo, h, &t))
            },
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

/// What a rough dielectric's value and density of one pair of directions share.
struct DielectricGeometry {
    m: Vec3,
    etap: f32,
    reflect: bool,
    fresnel: f32,
    terms: MicrofacetTerms,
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
    faces_both(m, wo, wi).then_some((m, etap, reflect))
}

/// Whether both directions lie on the front side of the microfacet `m` they scatter at
/// (each on the same side of m as of the macrosurface).
fn faces_both(m: Vec3, wo: Vec3, wi: Vec3) -> bool {
    m.dot(wi) * wi.z >= 0.0 && m.dot(wo) * wo.z >= 0.0
}

impl GgxDielectric {
    /// Smooth when α is below f32's reach, or when the interface is index-matched to within
    /// 1e-3: it then reflects under 2.5e-7 and bends rays by under 0.06°, while the rough
    /// transmission Jacobian (Walter 2007, eq. 17) would divide by (1 − 1/η)² ≈ 0.
    pub fn is_smooth(&self) -> bool {
        self.distribution.max_alpha() < SMOOTH_ALPHA || (self.eta - 1.0).abs() < 1e-3
    }

    /// The generalized half vector of the pair, η', whether it is a reflection, the Fresnel
    /// reflectance there and the microfacet terms; None where the model has no lobe for it.
    fn geometry(&self, wo: Vec3, wi: Vec3) -> Option<DielectricGeometry> {
        if self.is_smooth() {
            return None;
        }
        let (m, etap, reflect) = half_vector(wo, wi, self.eta)?;
        Some(DielectricGeometry {
            m,
            etap,
            reflect,
            fresnel: fresnel_dielectric(wo.dot(m), self.eta),
            terms: self.distribution.terms(wo, wi, m, self.correlated),
        })
    }

    /// Walter 2007 eq. 20 (reflection) and eq. 21 (transmission); transmitted radiance is
    /// divided by η'² (their eq. 21 is for importance).
    fn value(wo: Vec3, wi: Vec3, mode: TransportMode, k: &DielectricGeometry) -> Rgb {
        let (m, etap, f) = (k.m, k.etap, k.fresnel);
        let (d, g) = (k.terms.d, k.terms.g);
        if k.reflect {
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
    fn density(wo: Vec3, wi: Vec3, k: &DielectricGeometry) -> f32 {
        let (m, etap, r, dv) = (k.m, k.etap, k.fresnel, k.terms.d_visible_wo);
        if k.reflect {
            dv / (4.0 * wo.dot(m).abs()) * r
        } else {
            let denom = (wi.dot(m) + wo.dot(m) / etap).powi(2);
            dv * wi.dot(m).abs() / denom * (1.0 - r)
        }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        self.geometry(wo, wi)
            .map_or(Rgb::BLACK, |k| Self::value(wo, wi, mode, &k))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.geometry(wo, wi)
            .map_or(0.0, |k| Self::density(wo, wi, &k))
    }

    /// `eval` and `pdf` together, sharing the half vector, the Fresnel term and the
    /// microfacet terms.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        self.geometry(wo, wi).map_or((Rgb::BLACK, 0.0), |k| {
            (Self::value(wo, wi, mode, &k), Self::density(wo, wi, &k))
        })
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
        let (wi, lobe, etap) = if u_lobe < r {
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
            // The crossing's η_t/η_i is `half_vector`'s η' (wi's side over wo's).
            (wi, LobeFlags::TRANSMISSION, etap)
        };
        if !faces_both(m, wo, wi) {
            return None;
        }
        // The value and density at the sampled normal and its Fresnel term: the generalized
        // half vector of (wo, wi) is m again, up to rounding, so neither is formed twice.
        let k = DielectricGeometry {
            m,
            etap,
            reflect: !lobe.contains(LobeFlags::TRANSMISSION),
            fresnel: r,
            terms: self.distribution.terms(wo, wi, m, self.correlated),
        };
        let (f, pdf) = (Self::value(wo, wi, mode, &k), Self::density(wo, wi, &k));
        if !(pdf > 0.0) || !f.is_finite() {
            return None;
        }
        Some(BsdfSample {
            f,
            wi_local: wi,
            pdf,
            measure: Measure::SolidAngle,
            lobe: lobe.union(LobeFlags::GLOSSY),
            eta: etap,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::microfacet::Ggx;

    /// A sample's value and density, formed at the sampled normal, are `eval` and `pdf` of
    /// the pair it returns (which form the half vector from the pair), to rounding: over
    /// reflection and refraction, from outside and inside, conductor and dielectric.
    #[test]
    fn samples_carry_the_value_and_density_of_their_pair() {
        let distribution = Microfacet::Ggx(Ggx {
            alpha_x: 0.35,
            alpha_y: 0.2,
        });
        let dielectrics = [1.5f32, 1.0 / 1.33].map(|eta| GgxDielectric {
            distribution,
            eta,
            correlated: true,
        });
        let conductor = GgxReflection {
            distribution,
            fresnel: Fresnel::Conductor {
                eta: Rgb::new(0.2, 0.9, 1.1),
                k: Rgb::new(3.6, 2.6, 2.3),
            },
            correlated: false,
        };
        // The pair's half vector, formed again from wi, differs from the sampled normal by a
        // few ulps; D, G and the refraction Jacobian's squared denominator amplify that by at
        // most some hundreds near grazing angles: 1e-4 relative.
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * a.abs().max(b.abs()) + 1e-7;
        let (mut reflected, mut refracted) = (0, 0);
        for i in 0..4000u32 {
            let u = Vec2::new(
                (i % 63) as f32 / 63.0 + 0.005,
                (i / 63) as f32 / 64.0 + 0.004,
            );
            let u_lobe = ((i * 2654435761u32) >> 8) as f32 / 16_777_216.0;
            let theta = 0.05 + 1.4 * ((i * 40503) % 997) as f32 / 997.0;
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let wo = Vec3::new(theta.sin() * 0.6, theta.sin() * 0.8, side * theta.cos());
            for d in &dielectrics {
                let Some(s) = d.sample(wo, u_lobe, u, TransportMode::Radiance) else {
                    continue;
                };
                let (f, pdf) = d.eval_pdf(wo, s.wi_local, TransportMode::Radiance);
                assert!(
                    close(s.pdf, pdf),
                    "{wo} -> {}: pdf {} vs {pdf}",
                    s.wi_local,
                    s.pdf
                );
                assert!(
                    close(s.f.r, f.r),
                    "{wo} -> {}: f {} vs {}",
                    s.wi_local,
                    s.f.r,
                    f.r
                );
                if s.wi_local.z * wo.z > 0.0 {
                    reflected += 1;
                } else {
                    refracted += 1;
                }
            }
            if let Some(s) = conductor.sample(wo, u) {
                let (f, pdf) = conductor.eval_pdf(wo, s.wi_local);
                assert!(close(s.pdf, pdf) && close(s.f.g, f.g) && close(s.f.b, f.b));
            }
        }
        assert!(
            reflected > 500 && refracted > 2000,
            "{reflected} {refracted}"
        );
    }
}
