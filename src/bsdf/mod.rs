//! The surface layer: BSDFs in a local shading frame whose z axis is the shading normal.
//!
//! Conventions, kept by every model:
//! - Directions point away from the surface: `wo_local` towards the viewer (or the previous
//!   vertex), `wi_local` towards the light (or the next vertex).
//! - **Cosine convention: `eval` returns f(wo, wi) alone, without the |cos θi| factor.** The
//!   integrator multiplies by |cos θi|. `sample` returns the same f, so the path weight is
//!   f·|cos θi|/pdf (see [`BsdfSample::weight`]); delta lobes return f = F/|cos θi| with a
//!   discrete pdf, so that weight is exact.
//! - `pdf` is per unit solid angle for non-delta lobes; `eval` and `pdf` are zero for delta
//!   lobes, which only `sample` can produce.

pub mod beckmann;
pub mod conductor;
pub mod cook_torrance;
pub mod dielectric;
pub mod fresnel;
pub mod ggx;
pub mod lambert;
pub mod metals;
pub mod microfacet;
pub mod mirror;
pub mod oren_nayar;
pub mod schlick;
pub mod table;

pub use conductor::SmoothConductor;
pub use cook_torrance::{CookTorrance, CookTorranceD};
pub use dielectric::SmoothDielectric;
pub use ggx::{GgxDielectric, GgxReflection};
pub use lambert::Lambert;
pub use mirror::Mirror;
pub use oren_nayar::{OrenNayar, OrenNayarModel};
pub use schlick::{Schlick, SchlickLayer};

use crate::color::Rgb;
use crate::math::Measure;
use glam::{Vec2, Vec3};

/// Which quantity a path carries: refraction scales radiance by 1/η² but not importance
/// (Veach 1997, thesis section 5.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// The kinds of lobe a BSDF has or a sample came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct LobeFlags(u8);

impl LobeFlags {
    pub const REFLECTION: LobeFlags = LobeFlags(1);
    pub const TRANSMISSION: LobeFlags = LobeFlags(2);
    pub const DIFFUSE: LobeFlags = LobeFlags(4);
    pub const GLOSSY: LobeFlags = LobeFlags(8);
    /// A Dirac delta lobe.
    pub const SPECULAR: LobeFlags = LobeFlags(16);

    pub const fn union(self, o: LobeFlags) -> LobeFlags {
        LobeFlags(self.0 | o.0)
    }
    pub const fn contains(self, o: LobeFlags) -> bool {
        self.0 & o.0 == o.0
    }
    pub fn is_delta(self) -> bool {
        self.contains(LobeFlags::SPECULAR)
    }
    /// True if some lobe can be evaluated (is not a delta).
    pub fn has_non_delta(self) -> bool {
        self.0 & (LobeFlags::DIFFUSE.0 | LobeFlags::GLOSSY.0) != 0
    }
}

/// A sampled direction with its BSDF value and density.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub f: Rgb,
    pub wi_local: Vec3,
    pub pdf: f32,
    pub measure: Measure,
    pub lobe: LobeFlags,
    /// Relative index η_t/η_i of the crossing for transmission; 1 for reflection.
    pub eta: f32,
}

impl BsdfSample {
    /// A sampled reflection above the surface, with the model's own f and pdf for it (`f_pdf`
    /// gives both); None if it fell below the horizon or where the pdf vanishes.
    pub fn reflection(
        wi_local: Vec3,
        f_pdf: impl FnOnce(Vec3) -> (Rgb, f32),
        lobe: LobeFlags,
    ) -> Option<BsdfSample> {
        if wi_local.z <= 0.0 {
            return None;
        }
        let (f, pdf) = f_pdf(wi_local);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample {
            f,
            wi_local,
            pdf,
            measure: Measure::SolidAngle,
            lobe: LobeFlags::REFLECTION.union(lobe),
            eta: 1.0,
        })
    }

    /// f·|cos θi|/pdf: the factor by which the path throughput is multiplied.
    pub fn weight(&self) -> Rgb {
        self.f * (self.wi_local.z.abs() / self.pdf)
    }
    pub fn is_delta(&self) -> bool {
        self.measure == Measure::Discrete
    }
}

/// The closed set of surface models, dispatched here and nowhere else.
///
/// Reflection-only models are written for directions above the surface; this dispatch makes
/// them two-sided by mirroring queries from below (z → −z), so a flipped normal never turns
/// an object black. The dielectrics are genuinely two-sided (inside and outside differ).
#[derive(Clone, Debug)]
pub enum Bsdf {
    Lambert(Lambert),
    Mirror(Mirror),
    SmoothDielectric(SmoothDielectric),
    SmoothConductor(SmoothConductor),
    GgxReflection(GgxReflection),
    GgxDielectric(GgxDielectric),
    OrenNayar(OrenNayar),
    CookTorrance(CookTorrance),
    Schlick(Schlick),
}

/// Mirrors a pair of local directions into the upper hemisphere; None if they are on
/// opposite sides (a reflection-only model is zero there) or on the horizon.
fn upper_pair(wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
    if wo.z * wi.z <= 0.0 {
        return None;
    }
    Some(if wo.z < 0.0 {
        (flip_z(wo), flip_z(wi))
    } else {
        (wo, wi)
    })
}

#[inline]
fn flip_z(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.y, -w.z)
}

/// The mirror direction about the local normal.
#[inline]
pub fn reflect_z(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

impl Bsdf {
    /// The relative index η_inside/η_outside of a smooth dielectric (a GGX dielectric below
    /// the smooth threshold included; 1 when index-matched, which passes light straight).
    pub fn smooth_dielectric_eta(&self) -> Option<f32> {
        let eta = match self {
            Bsdf::SmoothDielectric(b) => b.eta,
            Bsdf::GgxDielectric(b) if b.is_smooth() => b.eta,
            _ => return None,
        };
        Some(if (eta - 1.0).abs() < 1e-3 { 1.0 } else { eta })
    }

    pub fn flags(&self) -> LobeFlags {
        let r = LobeFlags::REFLECTION;
        let delta = LobeFlags::SPECULAR;
        match self {
            Bsdf::Lambert(_) | Bsdf::OrenNayar(_) => r.union(LobeFlags::DIFFUSE),
            Bsdf::Mirror(_) | Bsdf::SmoothConductor(_) => r.union(delta),
            Bsdf::SmoothDielectric(_) => r.union(LobeFlags::TRANSMISSION).union(delta),
            Bsdf::GgxReflection(b) => r.union(if b.is_smooth() {
                delta
            } else {
                LobeFlags::GLOSSY
            }),
            Bsdf::GgxDielectric(b) => r.union(LobeFlags::TRANSMISSION).union(if b.is_smooth() {
                delta
            } else {
                LobeFlags::GLOSSY
            }),
            Bsdf::CookTorrance(_) => r.union(LobeFlags::GLOSSY).union(LobeFlags::DIFFUSE),
            Bsdf::Schlick(b) => {
                let mut f = r;
                if b.has_delta() {
                    f = f.union(delta);
                }
                if b.has_non_delta() {
                    f = f.union(LobeFlags::GLOSSY).union(LobeFlags::DIFFUSE);
                }
                f
            }
        }
    }

    /// f(wo, wi), without the cosine (see the module documentation); delta lobes excluded.
    pub fn eval(&self, wo_local: Vec3, wi_local: Vec3, mode: TransportMode) -> Rgb {
        let reflection = |f: &dyn Fn(Vec3, Vec3) -> Rgb| {
            upper_pair(wo_local, wi_local).map_or(Rgb::BLACK, |(o, i)| f(o, i))
        };
        match self {
            Bsdf::Lambert(b) => b.eval(wo_local, wi_local),
            Bsdf::Mirror(_) | Bsdf::SmoothDielectric(_) | Bsdf::SmoothConductor(_) => Rgb::BLACK,
            Bsdf::GgxReflection(b) => reflection(&|o, i| b.eval(o, i)),
            Bsdf::GgxDielectric(b) => b.eval(wo_local, wi_local, mode),
            Bsdf::OrenNayar(b) => reflection(&|o, i| b.eval(o, i)),
            Bsdf::CookTorrance(b) => reflection(&|o, i| b.eval(o, i)),
            Bsdf::Schlick(b) => reflection(&|o, i| b.eval(o, i)),
        }
    }

    /// `eval` and `pdf` of one pair of directions together, for next-event estimation, which
    /// needs both: the microfacet models share their half vector and terms between the two.
    pub fn eval_pdf(&self, wo_local: Vec3, wi_local: Vec3, mode: TransportMode) -> (Rgb, f32) {
        match self {
            Bsdf::GgxReflection(b) => {
                upper_pair(wo_local, wi_local).map_or((Rgb::BLACK, 0.0), |(o, i)| b.eval_pdf(o, i))
            }
            Bsdf::GgxDielectric(b) => b.eval_pdf(wo_local, wi_local, mode),
            _ => (
                self.eval(wo_local, wi_local, mode),
                self.pdf(wo_local, wi_local),
            ),
        }
    }

    /// Solid-angle density with which `sample` returns `wi_local` from its non-delta lobes
    /// (delta lobes are excluded, so this integrates to one minus their probability).
    pub fn pdf(&self, wo_local: Vec3, wi_local: Vec3) -> f32 {
        let reflection = |f: &dyn Fn(Vec3, Vec3) -> f32| {
            upper_pair(wo_local, wi_local).map_or(0.0, |(o, i)| f(o, i))
        };
        match self {
            Bsdf::Lambert(b) => b.pdf(wo_local, wi_local),
            Bsdf::Mirror(_) | Bsdf::SmoothDielectric(_) | Bsdf::SmoothConductor(_) => 0.0,
            Bsdf::GgxReflection(b) => reflection(&|o, i| b.pdf(o, i)),
            Bsdf::GgxDielectric(b) => b.pdf(wo_local, wi_local),
            Bsdf::OrenNayar(b) => reflection(&|o, i| b.pdf(o, i)),
            Bsdf::CookTorrance(b) => reflection(&|o, i| b.pdf(o, i)),
            Bsdf::Schlick(b) => reflection(&|o, i| b.pdf(o, i)),
        }
    }

    /// Samples wi from explicit random inputs: `u_lobe` picks a lobe, `u` the direction.
    pub fn sample(
        &self,
        wo_local: Vec3,
        u_lobe: f32,
        u: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        if wo_local.z == 0.0 || !wo_local.is_finite() {
            return None;
        }
        let below = wo_local.z < 0.0;
        let wo_up = if below { flip_z(wo_local) } else { wo_local };
        let reflected = |s: Option<BsdfSample>| {
            s.map(|mut s| {
                if below {
                    s.wi_local = flip_z(s.wi_local);
                }
                s
            })
        };
        let sample = match self {
            Bsdf::Lambert(b) => b.sample(wo_local, u),
            Bsdf::SmoothDielectric(b) => b.sample(wo_local, u_lobe, mode),
            Bsdf::GgxDielectric(b) => b.sample(wo_local, u_lobe, u, mode),
            Bsdf::Mirror(b) => reflected(b.sample(wo_up)),
            Bsdf::SmoothConductor(b) => reflected(b.sample(wo_up)),
            Bsdf::GgxReflection(b) => reflected(b.sample(wo_up, u)),
            Bsdf::OrenNayar(b) => reflected(b.sample(wo_up, u)),
            Bsdf::CookTorrance(b) => reflected(b.sample(wo_up, u_lobe, u)),
            Bsdf::Schlick(b) => reflected(b.sample(wo_up, u_lobe, u)),
        }?;
        (sample.pdf > 0.0
            && sample.pdf.is_finite()
            && sample.f.is_valid_radiance()
            && sample.wi_local.is_finite())
        .then_some(sample)
    }
}

#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
