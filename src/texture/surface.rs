//! Textures bound to a surface material's BSDF parameters: the material keeps one BSDF built
//! from its numbers, and a hit on a textured material gets a copy with the maps' values at
//! its UV written in.

use super::Texture;
use crate::bsdf::fresnel::{Fresnel, conductor_for_reflectance};
use crate::bsdf::microfacet::Microfacet;
use crate::bsdf::{Bsdf, CookTorranceD};
use glam::Vec2;
use std::sync::Arc;

/// The BSDF parameters a texture can drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceSlot {
    /// Lambert, Oren-Nayar and Cook-Torrance's diffuse albedo.
    Albedo,
    /// A mirror's reflectance.
    Reflectance,
    /// A conductor's normal-incidence reflectance (η = 1 and the k that reflects it).
    ConductorReflectance,
    /// Schlick 1994's reflection factor C of the top layer.
    SchlickC,
    /// α of every microfacet model (both axes), Oren-Nayar's σ, Schlick's r = α².
    Roughness,
}

impl SurfaceSlot {
    /// The slot a material field drives, by the scene file's names.
    pub fn for_field(material_type: &str, field: &str) -> Option<SurfaceSlot> {
        Some(match (material_type, field) {
            (_, "albedo") => SurfaceSlot::Albedo,
            ("mirror", "reflectance") => SurfaceSlot::Reflectance,
            ("conductor", "reflectance") => SurfaceSlot::ConductorReflectance,
            ("schlick", "c") => SurfaceSlot::SchlickC,
            (_, "alpha") => SurfaceSlot::Roughness,
            _ => return None,
        })
    }
}

/// Below this α a rough lobe is a mirror to f32 precision (pbrt-v4's threshold): a roughness
/// map's smaller values render at it, since a hit cannot switch the lobe to a delta.
pub const MIN_MAPPED_ALPHA: f32 = 1e-3;

#[derive(Clone, Debug, Default)]
pub struct SurfaceMaps {
    pub bindings: Vec<(SurfaceSlot, Arc<Texture>)>,
}

impl SurfaceMaps {
    /// Writes each bound texture's value at `uv` into `bsdf`.
    pub fn apply(&self, bsdf: &mut Bsdf, uv: Vec2) {
        for (slot, texture) in &self.bindings {
            let v = texture.eval(uv);
            match (slot, &mut *bsdf) {
                (SurfaceSlot::Albedo, Bsdf::Lambert(b)) => b.albedo = v,
                (SurfaceSlot::Albedo, Bsdf::OrenNayar(b)) => b.albedo = v,
                (SurfaceSlot::Albedo, Bsdf::CookTorrance(b)) => b.diffuse = v,
                (SurfaceSlot::Reflectance, Bsdf::Mirror(b)) => b.reflectance = v,
                (SurfaceSlot::ConductorReflectance, Bsdf::SmoothConductor(b)) => {
                    let (eta, k) = conductor_for_reflectance(v);
                    b.fresnel = Fresnel::Conductor { eta, k };
                }
                (SurfaceSlot::ConductorReflectance, Bsdf::GgxReflection(b)) => {
                    let (eta, k) = conductor_for_reflectance(v);
                    b.fresnel = Fresnel::Conductor { eta, k };
                }
                (SurfaceSlot::SchlickC, Bsdf::Schlick(b)) => b.top.c = v,
                (SurfaceSlot::Roughness, Bsdf::GgxReflection(b)) => {
                    set_alpha(&mut b.distribution, v.r)
                }
                (SurfaceSlot::Roughness, Bsdf::GgxDielectric(b)) => {
                    set_alpha(&mut b.distribution, v.r)
                }
                (SurfaceSlot::Roughness, Bsdf::OrenNayar(b)) => b.sigma = v.r,
                (SurfaceSlot::Roughness, Bsdf::Schlick(b)) => b.top.r = (v.r * v.r).clamp(0.0, 1.0),
                (SurfaceSlot::Roughness, Bsdf::CookTorrance(b)) => {
                    if let CookTorranceD::Beckmann(d) = &mut b.distribution {
                        d.alpha = v.r.max(MIN_MAPPED_ALPHA);
                    }
                }
                _ => {}
            }
        }
    }
}

fn set_alpha(m: &mut Microfacet, alpha: f32) {
    let a = alpha.clamp(MIN_MAPPED_ALPHA, 1.0);
    match m {
        Microfacet::Ggx(g) => {
            g.alpha_x = a;
            g.alpha_y = a;
        }
        Microfacet::Beckmann(b) => {
            b.alpha_x = a;
            b.alpha_y = a;
        }
    }
}
