//! The transmittance of a translucent object's boundary, T(cos θ): what the irradiance
//! texture counts of the light arriving from outside (`super::build`).

use crate::bsdf::{Bsdf, LobeFlags, TransportMode};
use glam::{Vec2, Vec3};

/// The fraction of light arriving from outside at cos θ that a boundary BSDF transmits inwards,
/// T(cos θ) = ∫ f_t |cos θi| dωi, tabulated once: by a 4096-point quadrature per node (a
/// stratified lobe choice with a 2D Fibonacci lattice for the microfacet normal), exact to
/// 1/4096 for a smooth dielectric, whose T is 1 − F.
#[derive(Clone, Debug)]
pub struct BoundaryTransmittance {
    nodes: Vec<f32>,
}

impl BoundaryTransmittance {
    const NODES: usize = 65;
    const POINTS: usize = 4096;

    pub fn new(boundary: &Bsdf) -> BoundaryTransmittance {
        let golden = 0.618_034_f64;
        let nodes = (0..Self::NODES)
            .map(|k| {
                let cos = (k as f32 / (Self::NODES - 1) as f32).max(1e-4);
                let wo = Vec3::new((1.0 - cos * cos).max(0.0).sqrt(), 0.0, cos);
                let mut sum = 0.0f64;
                for i in 0..Self::POINTS {
                    let u1 = (i as f32 + 0.5) / Self::POINTS as f32;
                    // The lattice in (u2, u3) is decorrelated from u1 by a prime stride.
                    let j = (i * 1543) % Self::POINTS;
                    let u2 = Vec2::new(
                        ((j as f64 + 0.5) / Self::POINTS as f64) as f32,
                        ((j as f64 * golden).fract()) as f32,
                    );
                    if let Some(s) = boundary.sample(wo, u1, u2, TransportMode::Importance)
                        && s.lobe.contains(LobeFlags::TRANSMISSION)
                        && s.wi_local.z < 0.0
                    {
                        let w = s.weight();
                        if w.is_valid_radiance() {
                            sum += w.average() as f64;
                        }
                    }
                }
                (sum / Self::POINTS as f64) as f32
            })
            .collect();
        BoundaryTransmittance { nodes }
    }

    /// T at `cos` (linear between nodes).
    #[inline]
    pub fn at(&self, cos: f32) -> f32 {
        let x = cos.clamp(0.0, 1.0) * (Self::NODES - 1) as f32;
        let i = (x as usize).min(Self::NODES - 2);
        let f = x - i as f32;
        self.nodes[i] * (1.0 - f) + self.nodes[i + 1] * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::dielectric::SmoothDielectric;
    use crate::bsdf::fresnel::fresnel_dielectric;
    use crate::bsdf::ggx::GgxDielectric;
    use crate::bsdf::microfacet::Ggx;
    use crate::math::Sampler;

    #[test]
    fn a_smooth_boundary_transmits_one_minus_fresnel() {
        let t = BoundaryTransmittance::new(&Bsdf::SmoothDielectric(SmoothDielectric { eta: 1.5 }));
        for cos in [1.0f32, 0.8, 0.5, 0.3] {
            // Nodes are 1/64 apart in cos; between them the interpolation of 1 − F is off by
            // its curvature, below 1e-3 down to cos = 0.3.
            let expected = 1.0 - fresnel_dielectric(cos, 1.5);
            assert!(
                (t.at(cos) - expected).abs() < 1e-3,
                "{cos}: {} vs {expected}",
                t.at(cos)
            );
        }
    }

    #[test]
    fn a_rough_boundarys_transmittance_matches_random_sampling() {
        // The quadrature against plain Monte Carlo over the same BSDF (independent random
        // numbers, 200k samples: standard error below 1e-3).
        let bsdf = Bsdf::GgxDielectric(GgxDielectric {
            distribution: Ggx::isotropic(0.4).into(),
            eta: 1.4,
            correlated: true,
        });
        let t = BoundaryTransmittance::new(&bsdf);
        let mut sampler = Sampler::for_pixel(7, 0);
        for cos in [1.0f32, 0.6, 0.25] {
            let wo = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let n = 200_000;
            let mut sum = 0.0f64;
            for _ in 0..n {
                if let Some(s) = bsdf.sample(
                    wo,
                    sampler.next_1d(),
                    sampler.next_2d(),
                    TransportMode::Importance,
                ) && s.lobe.contains(LobeFlags::TRANSMISSION)
                    && s.wi_local.z < 0.0
                {
                    sum += s.weight().average() as f64;
                }
            }
            let mc = sum / n as f64;
            assert!(
                (t.at(cos) as f64 - mc).abs() < 4e-3,
                "{cos}: {} vs {mc}",
                t.at(cos)
            );
        }
    }
}
