//! Textured media: the subsurface parameters read from maps at a surface point.
//!
//! Which point's medium the profile between a light-entry point y (found by the probe) and
//! the exit x towards the camera is, the material's `profile_at` chooses:
//! - `entry` (the default): y's, where the light starts to diffuse. The exit radiance across a
//!   seam between two media is then a smooth blend over the profile's width, as diffusion in a
//!   real medium is, and fine detail in the maps is blurred by the same width.
//! - `exit`: x's. The maps' detail stays sharp (veins in marble, whose diffusion length is
//!   centimetres, vanish otherwise), and a seam is a step.
//! - `both`: the average of the two profiles, reciprocal and half of each.
//!
//! `entry` and `exit` are not reciprocal: S(y → x) uses one point's medium and S(x → y) the
//! other's, so the BSSRDF is reciprocal only where the maps are constant within a profile
//! radius (the swap's error is the maps' variation over that radius). The probe radius is
//! drawn from the widest profile the maps hold (so every point's profile lies inside the probe
//! sphere and the estimator stays consistent whichever point is read) or, where the maps'
//! profiles differ in reach by more than 2×, from a mixture of that and the profile at the
//! camera's point, half each; the density is the mixture's.
//!
//! The random walk of a textured material simulates the homogeneous medium of the point where
//! it enters (a spatially varying walk is not simulated).

use crate::color::Rgb;
use crate::profile::Coefficients;
use crate::profile::family::{LocalChannel, ProfileFamily, RdInversion};
use crate::texture::Texture;
use glam::Vec2;
use std::sync::Arc;

/// The maps a textured medium is given by: the artist's pair, or the coefficients (mm⁻¹).
#[derive(Clone, Debug)]
pub enum MediumParams {
    ReflectanceMfp {
        rd: Arc<Texture>,
        mfp_mm: Arc<Texture>,
    },
    Coefficients {
        sigma_a_per_mm: Arc<Texture>,
        sigma_s_prime_per_mm: Arc<Texture>,
    },
}

/// A medium whose coefficients vary over the surface.
#[derive(Clone, Debug)]
pub struct MediumMaps {
    pub params: MediumParams,
    pub g: f64,
    pub eta: f64,
    inversion: RdInversion,
}

/// One channel of the medium at a point, reduced: (α′, σt′ in mm⁻¹, the artist's Rd if given).
#[derive(Clone, Copy, Debug)]
pub struct Reduced {
    pub albedo_prime: f64,
    pub sigma_t_prime_per_mm: f64,
    pub rd: Option<f64>,
}

impl MediumMaps {
    pub fn new(params: MediumParams, g: f64, eta: f64) -> MediumMaps {
        MediumMaps {
            params,
            g,
            eta,
            inversion: RdInversion::new(eta),
        }
    }

    /// The largest reflectance the maps may hold (diffusion's at α′ = 1).
    pub fn max_rd(&self) -> f64 {
        self.inversion.max_rd()
    }

    fn reduced_from(&self, a: Rgb, b: Rgb) -> [Reduced; 3] {
        let (a, b) = (a.to_array(), b.to_array());
        [0, 1, 2].map(|c| {
            let (a, b) = (a[c] as f64, b[c] as f64);
            match self.params {
                MediumParams::ReflectanceMfp { .. } => Reduced {
                    albedo_prime: self.inversion.albedo_prime(a),
                    sigma_t_prime_per_mm: 1.0 / b.max(1e-9),
                    rd: Some(a),
                },
                MediumParams::Coefficients { .. } => {
                    let t = (a + b).max(1e-12);
                    Reduced {
                        albedo_prime: b / t,
                        sigma_t_prime_per_mm: t,
                        rd: None,
                    }
                }
            }
        })
    }

    /// The medium at UV `uv`, per channel.
    pub fn reduced_at(&self, uv: Vec2) -> [Reduced; 3] {
        let (a, b) = match &self.params {
            MediumParams::ReflectanceMfp { rd, mfp_mm } => (rd.eval(uv), mfp_mm.eval(uv)),
            MediumParams::Coefficients {
                sigma_a_per_mm,
                sigma_s_prime_per_mm,
            } => (sigma_a_per_mm.eval(uv), sigma_s_prime_per_mm.eval(uv)),
        };
        self.reduced_from(a, b)
    }

    /// The medium at `uv` as coefficients per channel (for the random walk).
    pub fn coefficients_at(&self, uv: Vec2) -> [Coefficients; 3] {
        self.reduced_at(uv).map(|r| {
            let st = r.sigma_t_prime_per_mm;
            Coefficients::from_reduced(
                (1.0 - r.albedo_prime) * st,
                r.albedo_prime * st,
                self.g,
                self.eta,
            )
        })
    }

    /// Media spanning the maps' ranges per channel: a grid over the two parameters' bounds.
    fn span(&self) -> Vec<[Reduced; 3]> {
        let (ta, tb) = match &self.params {
            MediumParams::ReflectanceMfp { rd, mfp_mm } => (rd, mfp_mm),
            MediumParams::Coefficients {
                sigma_a_per_mm,
                sigma_s_prime_per_mm,
            } => (sigma_a_per_mm, sigma_s_prime_per_mm),
        };
        let ((a0, a1), (b0, b1)) = (ta.range(), tb.range());
        let n = 17;
        let mut out = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let (s, t) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
                out.push(self.reduced_from(a0 + (a1 - a0) * s, b0 + (b1 - b0) * t));
            }
        }
        out
    }
}

/// A textured translucent material's profiles: its maps, the family of profiles they select
/// from, and per channel the widest profile they hold.
#[derive(Clone, Debug)]
pub struct SubsurfaceMaps {
    pub medium: MediumMaps,
    pub family: ProfileFamily,
    pub widest: [LocalChannel; 3],
    /// The probe sphere's radius per channel: the widest profile's reach.
    pub r_max_mm: [f64; 3],
    /// The share of probe radii drawn from the camera point's own profile (the rest from the
    /// widest): ½ where the maps' profiles differ in reach by more than 2×, else 0 (the widest
    /// then samples every point's profile well, at the cost of one density instead of two).
    pub local_share: f64,
    /// The largest ratio, over channels, of the widest profile's reach to the narrowest's.
    pub reach_spread: f64,
}

impl SubsurfaceMaps {
    pub fn new(medium: MediumMaps, family: ProfileFamily) -> SubsurfaceMaps {
        let span = medium.span();
        let widest = [0, 1, 2].map(|c| {
            span.iter()
                .map(|m| family.local(m[c].albedo_prime, m[c].sigma_t_prime_per_mm, m[c].rd))
                .max_by(|a, b| family.r_max_mm(a).total_cmp(&family.r_max_mm(b)))
                .expect("a non-empty span")
        });
        let r_max_mm = widest.map(|w| family.r_max_mm(&w));
        let narrowest = [0, 1, 2].map(|c| {
            span.iter()
                .map(|m| {
                    let l = family.local(m[c].albedo_prime, m[c].sigma_t_prime_per_mm, m[c].rd);
                    family.r_max_mm(&l)
                })
                .filter(|r| *r > 0.0)
                .fold(f64::INFINITY, f64::min)
        });
        let spread = (0..3)
            .map(|c| r_max_mm[c] / narrowest[c])
            .fold(1.0, f64::max);
        SubsurfaceMaps {
            medium,
            family,
            widest,
            r_max_mm,
            local_share: if spread > 2.0 { 0.5 } else { 0.0 },
            reach_spread: spread,
        }
    }

    /// Reduced extinction per channel at UV `uv` (one map read for the artist's pair).
    pub fn sigma_t_prime_at(&self, uv: Vec2) -> [f64; 3] {
        match &self.medium.params {
            MediumParams::ReflectanceMfp { mfp_mm, .. } => mfp_mm
                .eval(uv)
                .to_array()
                .map(|m| 1.0 / (m as f64).max(1e-9)),
            MediumParams::Coefficients { .. } => {
                self.medium.reduced_at(uv).map(|r| r.sigma_t_prime_per_mm)
            }
        }
    }

    /// The profile at UV `uv`.
    pub fn at(&self, uv: Vec2) -> LocalProfile {
        let m = self.medium.reduced_at(uv);
        LocalProfile {
            channels: m.map(|r| {
                self.family
                    .local(r.albedo_prime, r.sigma_t_prime_per_mm, r.rd)
            }),
            sigma_t_prime_per_mm: m.map(|r| r.sigma_t_prime_per_mm),
        }
    }
}

/// The profile of a textured medium at one point.
#[derive(Clone, Copy, Debug)]
pub struct LocalProfile {
    pub channels: [LocalChannel; 3],
    pub sigma_t_prime_per_mm: [f64; 3],
}
