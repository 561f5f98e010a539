//! Schlick 1994, "An Inexpensive BRDF Model for Physically-based Rendering" (Computer
//! Graphics Forum 13(3)). A layer has a reflection factor C, a roughness r in [0, 1] (0:
//! perfectly specular, 1: perfectly diffuse; r = α² in lucent's roughness convention, since
//! Schlick's Z(t)/π is then GGX's D) and an isotropy p in (0, 1] (1: isotropic). With
//! t = n·h, u = wi·h, v = n·wo, v' = n·wi and w = cos of the azimuth of h from the tangent x:
//!
//! - spectral factor S(u) = C + (1 − C)(1 − u)⁵ (eq. 24);
//! - Z(t) = r/(1 + rt² − t²)², A(w) = √(p/(p² − p²w² + w²)), G(v) = v/(r − rv + v);
//! - directional factor D = a/π + b·B + c·δ, B = G(v)G(v')Z(t)A(w)/(4πvv') +
//!   (1 − G(v)G(v'))/π (the light the microfacets shadow is re-emitted diffusely), with
//!   b = 4r(1 − r), and a = 0, c = 1 − b for r < ½, a = 1 − b, c = 0 otherwise;
//! - homogeneous material: R = S(u)·D; heterogeneous (two layers):
//!   R = S(u)·D + (1 − S(u))·S'(u)·D' (the light the top layer does not reflect reaches the
//!   bottom one).

use super::{BsdfSample, LobeFlags, reflect_z};
use crate::color::Rgb;
use crate::math::{Distribution1D, Measure, cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

#[derive(Clone, Debug)]
pub struct SchlickLayer {
    pub c: Rgb,
    pub r: f32,
    pub p: f32,
    /// Azimuth sampling table ∝ A(cos φ) over [0, 2π).
    azimuth: std::sync::Arc<Distribution1D>,
}

const AZIMUTH_BINS: usize = 2048;

impl SchlickLayer {
    pub fn new(c: Rgb, r: f32, p: f32) -> Self {
        let p = p.clamp(1e-4, 1.0);
        let a = |phi: f64| {
            let w = phi.cos();
            let p = p as f64;
            (p / (p * p - p * p * w * w + w * w)).sqrt()
        };
        let bins: Vec<f64> = (0..AZIMUTH_BINS)
            .map(|i| a((i as f64 + 0.5) / AZIMUTH_BINS as f64 * std::f64::consts::TAU))
            .collect();
        SchlickLayer {
            c,
            r: r.clamp(0.0, 1.0),
            p,
            azimuth: std::sync::Arc::new(Distribution1D::new(&bins)),
        }
    }

    fn weights(&self) -> (f32, f32, f32) {
        let b = 4.0 * self.r * (1.0 - self.r);
        if self.r < 0.5 {
            (0.0, b, 1.0 - b)
        } else {
            (1.0 - b, b, 0.0)
        }
    }

    pub fn s(&self, u: f32) -> Rgb {
        let m = (1.0 - u.clamp(0.0, 1.0)).powi(5);
        self.c + (Rgb::WHITE - self.c) * m
    }

    fn z(&self, t: f32) -> f32 {
        let x = 1.0 + self.r * t * t - t * t;
        if x <= 0.0 { 0.0 } else { self.r / (x * x) }
    }

    fn a(&self, h: Vec3) -> f32 {
        let len = (h.x * h.x + h.y * h.y).sqrt();
        let w = if len > 0.0 { h.x / len } else { 1.0 };
        let p = self.p;
        (p / (p * p - p * p * w * w + w * w)).sqrt()
    }

    fn g(&self, v: f32) -> f32 {
        v / (self.r - self.r * v + v)
    }

    /// D without its delta part.
    fn d(&self, wo: Vec3, wi: Vec3, h: Vec3) -> f32 {
        let (a, b, _) = self.weights();
        let (v, v2) = (wo.z, wi.z);
        let gg = self.g(v) * self.g(v2);
        let glossy = gg * self.z(h.z) * self.a(h) / (4.0 * PI * v * v2) + (1.0 - gg) * FRAC_1_PI;
        a * FRAC_1_PI + b * glossy
    }

    /// Density of the glossy half-vector sampler: t from 2Z(t)t, φ from the A table.
    fn pdf_h(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let phi = h.y.atan2(h.x).rem_euclid(std::f32::consts::TAU);
        2.0 * self.z(h.z) * h.z * self.azimuth.pdf(phi / std::f32::consts::TAU)
            / std::f32::consts::TAU
    }

    /// Inverts the t marginal in closed form: t² = u/(r(1 − u) + u).
    fn sample_h(&self, u: Vec2) -> Vec3 {
        let t2 = u.x / (self.r * (1.0 - u.x) + u.x);
        let t = t2.clamp(0.0, 1.0).sqrt();
        let sin = (1.0 - t * t).max(0.0).sqrt();
        let (x, _, _) = self.azimuth.sample_continuous(u.y);
        let phi = x * std::f32::consts::TAU;
        Vec3::new(sin * phi.cos(), sin * phi.sin(), t)
    }

    /// Probabilities of its lobes: cosine (a and the re-emitted half of b), glossy, delta.
    fn lobe_probabilities(&self) -> (f32, f32, f32) {
        let (a, b, c) = self.weights();
        (a + 0.5 * b, 0.5 * b, c)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, h: Vec3) -> f32 {
        let (p_cos, p_glossy, _) = self.lobe_probabilities();
        let glossy = if wo.dot(h) > 0.0 {
            self.pdf_h(h) / (4.0 * wo.dot(h))
        } else {
            0.0
        };
        p_cos * cosine_hemisphere_pdf(wi.z) + p_glossy * glossy
    }
}

#[derive(Clone, Debug)]
pub struct Schlick {
    pub top: SchlickLayer,
    /// The bottom layer of a heterogeneous material.
    pub bottom: Option<SchlickLayer>,
}

impl Schlick {
    /// Probability of choosing the top layer's lobes (else the bottom's), from the layers'
    /// spectral factors at u = cos θo.
    fn top_probability(&self, wo: Vec3) -> f32 {
        match &self.bottom {
            None => 1.0,
            Some(bottom) => {
                let s = self.top.s(wo.z);
                let top = s.average();
                let under = ((Rgb::WHITE - s) * bottom.s(wo.z)).average();
                if top + under > 0.0 {
                    top / (top + under)
                } else {
                    1.0
                }
            }
        }
    }

    pub fn has_delta(&self) -> bool {
        self.top.weights().2 > 0.0 || self.bottom.as_ref().is_some_and(|b| b.weights().2 > 0.0)
    }

    pub fn has_non_delta(&self) -> bool {
        self.top.weights().2 < 1.0 || self.bottom.as_ref().is_some_and(|b| b.weights().2 < 1.0)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::BLACK;
        }
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Rgb::BLACK;
        }
        let u = wi.dot(h);
        let s = self.top.s(u);
        let mut f = s * self.top.d(wo, wi, h);
        if let Some(bottom) = &self.bottom {
            f += (Rgb::WHITE - s) * bottom.s(u) * bottom.d(wo, wi, h);
        }
        f
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return 0.0;
        }
        let pt = self.top_probability(wo);
        let mut pdf = pt * self.top.pdf(wo, wi, h);
        if let Some(bottom) = &self.bottom {
            pdf += (1.0 - pt) * bottom.pdf(wo, wi, h);
        }
        pdf
    }

    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let pt = self.top_probability(wo);
        let (layer, u_lobe) = match &self.bottom {
            Some(bottom) if u_lobe >= pt => (bottom, (u_lobe - pt) / (1.0 - pt)),
            _ => (&self.top, if pt > 0.0 { u_lobe / pt } else { 0.0 }),
        };
        let (p_cos, p_glossy, _) = layer.lobe_probabilities();
        if u_lobe >= p_cos + p_glossy {
            // The mirror direction: the delta parts of both layers (h = n, so u = cos θo).
            let wi = reflect_z(wo);
            let s = self.top.s(wo.z);
            let mut value = s * self.top.weights().2;
            if let Some(bottom) = &self.bottom {
                value += (Rgb::WHITE - s) * bottom.s(wo.z) * bottom.weights().2;
            }
            let mut pdf = pt * self.top.weights().2;
            if let Some(bottom) = &self.bottom {
                pdf += (1.0 - pt) * bottom.weights().2;
            }
            return Some(BsdfSample {
                f: value / wi.z,
                wi_local: wi,
                pdf,
                measure: Measure::Discrete,
                lobe: LobeFlags::REFLECTION.union(LobeFlags::SPECULAR),
                eta: 1.0,
            });
        }
        let wi = if u_lobe < p_cos {
            square_to_cosine_hemisphere(u)
        } else {
            let h = layer.sample_h(u);
            2.0 * wo.dot(h) * h - wo
        };
        BsdfSample::reflection(
            wi,
            |wi| (self.eval(wo, wi), self.pdf(wo, wi)),
            LobeFlags::GLOSSY.union(LobeFlags::DIFFUSE),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ Z(t)·A(w)/π · cos θh dω over the hemisphere (midpoint rule in θ, φ).
    fn d_integral(layer: &SchlickLayer) -> f64 {
        crate::bsdf::microfacet::tests::hemisphere_integral(
            |h| (layer.z(h.z) * layer.a(h) * h.z) as f64 / std::f64::consts::PI,
            4000,
            512,
        )
    }

    #[test]
    fn schlicks_distribution_is_normalized_when_isotropic() {
        // Z(t)/π is GGX's D with α² = r, so it integrates to one; his azimuthal factor A has a
        // mean below one for p < 1 (0.9163 at p = 0.3 by quadrature of A alone), which is the
        // energy his anisotropic model loses.
        for r in [0.05f32, 0.3, 0.8] {
            let iso = d_integral(&SchlickLayer::new(Rgb::WHITE, r, 1.0));
            assert!((iso - 1.0).abs() < 2e-3, "r = {r}: {iso}");
            let aniso = d_integral(&SchlickLayer::new(Rgb::WHITE, r, 0.3));
            assert!((aniso - 0.9163).abs() < 3e-3, "r = {r}, p = 0.3: {aniso}");
        }
    }
}
