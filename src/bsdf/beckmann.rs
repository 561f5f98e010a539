//! The Beckmann distribution for the rough reflector and the rough dielectric (Walter et al.
//! 2007, eq. 25, anisotropic as in Heitz 2014, eq. 82), with Smith's masking either exact
//! (Λ from Heitz 2014, eq. 83) or Walter et al.'s rational approximation of G1 (their eq. 27,
//! which Mitsuba 3 uses), and sampled by its visible normals after Heitz & d'Eon 2014
//! ("Importance Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals",
//! EGSR, section 4 and appendix: the marginal slope CDF inverted numerically).

use glam::{Vec2, Vec3};
use std::f64::consts::PI;

/// Which Smith G1 the distribution uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SmithG1 {
    /// Λ(a) = (erf(a) − 1)/2 + e^{−a²}/(2a√π), a = 1/(α tan θ).
    Exact,
    /// G1 ≈ (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²) for a < 1.6, else 1 (within about 0.3%
    /// of the exact one).
    WalterRational,
}

#[derive(Clone, Copy, Debug)]
pub struct Beckmann {
    pub alpha_x: f32,
    pub alpha_y: f32,
    pub g1: SmithG1,
}

impl Beckmann {
    /// D(m) = exp(−tan²θ (cos²φ/αx² + sin²φ/αy²)) / (π αx αy cos⁴θ), from m's components.
    pub fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x as f64, self.alpha_y as f64);
        let (x, y, z) = (m.x as f64, m.y as f64, m.z as f64);
        let cos2 = z * z;
        let exponent = ((x / ax).powi(2) + (y / ay).powi(2)) / cos2;
        ((-exponent).exp() / (PI * ax * ay * cos2 * cos2)) as f32
    }

    /// a = 1/(α_w tan θ), α_w the roughness projected on w's azimuth; None for w normal.
    fn a(&self, w: Vec3) -> Option<f64> {
        let (x, y, z) = (w.x as f64, w.y as f64, w.z as f64);
        let projected =
            ((x * self.alpha_x as f64).powi(2) + (y * self.alpha_y as f64).powi(2)).sqrt();
        (projected > 0.0).then(|| z.abs() / projected)
    }

    /// Smith's Λ: the exact form, or 1/G1 − 1 of the rational G1.
    pub fn lambda(&self, w: Vec3) -> f32 {
        if w.z == 0.0 {
            return f32::INFINITY;
        }
        let Some(a) = self.a(w) else { return 0.0 };
        (match self.g1 {
            SmithG1::Exact => {
                if a > 8.0 {
                    0.0 // erf(a) = 1 and e^{−a²} under 1e-28
                } else {
                    0.5 * (libm::erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * PI.sqrt())
                }
            }
            SmithG1::WalterRational => {
                if a >= 1.6 {
                    0.0
                } else {
                    let g1 = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
                    1.0 / g1 - 1.0
                }
            }
        }) as f32
    }

    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Samples a visible normal for `w` (either side; the normal faces +z): stretch w to unit
    /// roughness, sample the visible slopes there in w's azimuthal frame, rotate, unstretch.
    pub fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3 {
        let w = if w.z < 0.0 { -w } else { w };
        let (ax, ay) = (self.alpha_x as f64, self.alpha_y as f64);
        let stretched = glam::DVec3::new(ax * w.x as f64, ay * w.y as f64, w.z as f64).normalize();
        let (sx, sy) = sample_unit_slopes(stretched.z.clamp(1e-7, 1.0), u.x as f64, u.y as f64);
        let phi = stretched.y.atan2(stretched.x);
        let (c, s) = (phi.cos(), phi.sin());
        let (x, y) = ((c * sx - s * sy) * ax, (s * sx + c * sy) * ay);
        glam::DVec3::new(-x, -y, 1.0).normalize().as_vec3()
    }
}

/// Slopes (x̃, ỹ) of the unit-roughness Beckmann surface's visible normals for a direction at
/// cos θ in the x–z plane. x̃ has CDF ∝ 1 + erf(x̃) + tan θ e^{−x̃²}/√π on (−∞, cot θ]
/// (Heitz & d'Eon 2014, appendix A), inverted by Newton steps kept inside a bisection bracket;
/// ỹ is the slope's Gaussian, e^{−ỹ²}/√π.
fn sample_unit_slopes(cos_theta: f64, u1: f64, u2: f64) -> (f64, f64) {
    let y = erf_inv(2.0 * u2.clamp(1e-12, 1.0 - 1e-12) - 1.0);
    if cos_theta > 0.999_999 {
        // At normal incidence the visible slopes are the slopes: a radially symmetric Gaussian.
        let r = (-(1.0 - u1).max(1e-300).ln()).sqrt();
        let phi = 2.0 * PI * u2;
        return (r * phi.cos(), r * phi.sin());
    }
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let tan = sin_theta / cos_theta;
    let inv_sqrt_pi = 1.0 / PI.sqrt();
    let unnormalized = |x: f64| 1.0 + libm::erf(x) + tan * inv_sqrt_pi * (-x * x).exp();
    let (mut lo, mut hi) = (-8.0f64, (cos_theta / sin_theta).min(8.0));
    let norm = unnormalized(hi);
    let target = u1.clamp(1e-12, 1.0 - 1e-12) * norm;
    let mut x = 0.5 * (lo + hi);
    for _ in 0..64 {
        let f = unnormalized(x) - target;
        if f.abs() < 1e-12 * norm {
            break;
        }
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        // F′(x) = (2/√π) e^{−x²} (1 − x tan θ) ≥ 0 on the domain.
        let derivative = 2.0 * inv_sqrt_pi * (-x * x).exp() * (1.0 - x * tan);
        let newton = x - f / derivative;
        x = if derivative > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    (x, y)
}

/// erf⁻¹ on (−1, 1): Winitzki's 2008 closed form (a = 0.147, within 2e-3) refined by Newton
/// steps on libm's erf.
fn erf_inv(z: f64) -> f64 {
    let a = 0.147;
    let ln = (1.0 - z * z).ln();
    let t = 2.0 / (PI * a) + 0.5 * ln;
    let mut x = ((t * t - ln / a).sqrt() - t).sqrt().copysign(z);
    for _ in 0..4 {
        let e = libm::erf(x) - z;
        x -= e / (2.0 / PI.sqrt() * (-x * x).exp());
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_inv_inverts_erf() {
        for z in [-0.999_999, -0.9, -0.3, 0.0, 0.2, 0.75, 0.999_999_9] {
            assert!((libm::erf(erf_inv(z)) - z).abs() < 1e-12, "{z}");
        }
    }

    #[test]
    fn rational_g1_is_within_its_stated_error_of_the_exact_one() {
        let exact = Beckmann {
            alpha_x: 0.4,
            alpha_y: 0.4,
            g1: SmithG1::Exact,
        };
        let rational = Beckmann {
            g1: SmithG1::WalterRational,
            ..exact
        };
        let mut worst = 0.0f32;
        for i in 1..90 {
            let t = (i as f32).to_radians();
            let w = Vec3::new(t.sin(), 0.0, t.cos());
            worst = worst.max((rational.g1(w) - exact.g1(w)).abs() / exact.g1(w));
        }
        // Walter et al. quote the rational form as close to the exact one; measured here:
        assert!(worst < 4e-3, "{worst}");
    }
}
