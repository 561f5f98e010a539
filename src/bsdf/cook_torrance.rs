//! Cook & Torrance 1982, "A Reflectance Model for Computer Graphics" (ACM TOG 1(1)):
//! f = d·ρ/π + s·R_s with d + s = 1 and, as published,
//!
//!   R_s = (F/π)·D·G/((n·l)(n·v)),  D_Beckmann = e^{−(tan α/m)²}/(m² cos⁴α),
//!
//! G the V-cavity term and F the exact Fresnel reflectance at l·h. The paper's D is not
//! normalized (∫D cos θ dω = π), so R_s is 4× the microfacet BRDF F·D_n·G/(4(n·l)(n·v)) of
//! Walter et al. 2007 with D_n = D/π: the model is kept as published and its energy excess is
//! measured (see `lucent bsdf-table`). The Gaussian D = c·e^{−(α/m)²} gets the same
//! normalization (∫D cos θ dω = π).

use super::fresnel::Fresnel;
use super::microfacet::{Beckmann, Gaussian, v_cavity_g};
use super::{BsdfSample, LobeFlags};
use crate::color::Rgb;
use crate::math::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Debug)]
pub enum CookTorranceD {
    Beckmann(Beckmann),
    Gaussian(Gaussian),
}

impl CookTorranceD {
    /// The normalized density D_n (∫ D_n cos θ dω = 1).
    pub fn d_normalized(&self, h: Vec3) -> f32 {
        match self {
            CookTorranceD::Beckmann(b) => b.d(h),
            CookTorranceD::Gaussian(g) => g.d(h),
        }
    }

    fn sample(&self, u: Vec2) -> Vec3 {
        match self {
            CookTorranceD::Beckmann(b) => b.sample(u),
            CookTorranceD::Gaussian(g) => g.sample(u).0,
        }
    }

    /// Solid-angle density of `sample`'s half vectors.
    fn pdf_h(&self, h: Vec3) -> f32 {
        match self {
            CookTorranceD::Beckmann(b) => b.d(h) * h.z.max(0.0),
            CookTorranceD::Gaussian(g) => g.pdf(h),
        }
    }
}

#[derive(Clone, Debug)]
pub struct CookTorrance {
    /// Diffuse reflectance ρ of the body term.
    pub diffuse: Rgb,
    /// Weight d of the diffuse term; the specular weight is s = 1 − d.
    pub d: f32,
    pub distribution: CookTorranceD,
    pub fresnel: Fresnel,
}

impl CookTorrance {
    fn specular_weight(&self) -> f32 {
        1.0 - self.d
    }

    /// Probability of sampling the specular lobe: its weight against the diffuse albedo.
    fn specular_probability(&self) -> f32 {
        let s = self.specular_weight();
        let diffuse = self.d * self.diffuse.average();
        if s + diffuse > 0.0 {
            s / (s + diffuse)
        } else {
            1.0
        }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::BLACK;
        }
        let diffuse = self.diffuse * (self.d * FRAC_1_PI);
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO || self.specular_weight() == 0.0 {
            return diffuse;
        }
        // (1/π)·D_paper = D_n.
        let spec = self.fresnel.eval(wi.dot(h))
            * (self.distribution.d_normalized(h) * v_cavity_g(wo, wi, h) / (wi.z * wo.z));
        diffuse + spec * self.specular_weight()
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let ps = self.specular_probability();
        let h = (wo + wi).normalize_or_zero();
        let spec = if h == Vec3::ZERO || wo.dot(h) <= 0.0 {
            0.0
        } else {
            self.distribution.pdf_h(h) / (4.0 * wo.dot(h))
        };
        ps * spec + (1.0 - ps) * cosine_hemisphere_pdf(wi.z)
    }

    /// The specular lobe samples half vectors from D cos θh and reflects; the diffuse one is
    /// cosine-weighted.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = if u_lobe < self.specular_probability() {
            let h = self.distribution.sample(u);
            2.0 * wo.dot(h) * h - wo
        } else {
            square_to_cosine_hemisphere(u)
        };
        BsdfSample::reflection(
            wi,
            |wi| (self.eval(wo, wi), self.pdf(wo, wi)),
            LobeFlags::GLOSSY.union(LobeFlags::DIFFUSE),
        )
    }
}
