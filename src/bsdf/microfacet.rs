//! Microfacet normal distributions and their masking functions, in the local frame (z up).
//!
//! Roughness convention, used by every model in lucent: **α is the RMS slope of the
//! microsurface** (Beckmann's m, Walter's α_b and α_g). Oren-Nayar's σ (in radians) and
//! Schlick's r are derived from the same α: σ = α, r = α² (see those models).

use crate::math::Distribution1D;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[inline]
fn tan2_theta(w: Vec3) -> f32 {
    let cos2 = w.z * w.z;
    (1.0 - cos2).max(0.0) / cos2
}

/// Error function, Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
pub fn erf(x: f32) -> f32 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    y.copysign(x)
}

/// Trowbridge-Reitz / GGX distribution (Walter et al. 2007, eq. 33), anisotropic after Heitz
/// 2014 ("Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2),
/// eq. 85).
#[derive(Clone, Copy, Debug)]
pub struct Ggx {
    pub alpha_x: f32,
    pub alpha_y: f32,
}

impl Ggx {
    pub fn isotropic(alpha: f32) -> Self {
        Ggx {
            alpha_x: alpha,
            alpha_y: alpha,
        }
    }

    pub fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        // D = 1/(π αx αy cos⁴θ (1 + tan²θ (cos²φ/αx² + sin²φ/αy²))²), written with the
        // components of m so that no angle is formed.
        let e = (m.x / ax).powi(2) + (m.y / ay).powi(2) + m.z * m.z;
        1.0 / (PI * ax * ay * e * e)
    }

    /// Smith's Λ (Heitz 2014, eq. 86).
    pub fn lambda(&self, w: Vec3) -> f32 {
        if w.z == 0.0 {
            return f32::INFINITY;
        }
        let alpha2_tan2 =
            ((w.x * self.alpha_x).powi(2) + (w.y * self.alpha_y).powi(2)) / (w.z * w.z);
        if !alpha2_tan2.is_finite() {
            return f32::INFINITY;
        }
        0.5 * ((1.0 + alpha2_tan2).sqrt() - 1.0)
    }

    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Samples a visible normal for `w` (either side; the normal returned faces +z): Heitz 2018,
    /// "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), listing 1.
    pub fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3 {
        let w = if w.z < 0.0 { -w } else { w };
        let vh = Vec3::new(self.alpha_x * w.x, self.alpha_y * w.y, w.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let phi = 2.0 * PI * u.y;
        let p1 = r * phi.cos();
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// The distributions of lucent's rough reflector and rough dielectric (Mitsuba 3 has the same
/// two): GGX, or Beckmann with Smith's exact or Walter's rational G1. Smith's G and the density
/// of visible normals are the same formulas for both, over their own Λ and D.
#[derive(Clone, Copy, Debug)]
pub enum Microfacet {
    Ggx(Ggx),
    Beckmann(super::beckmann::Beckmann),
}

/// What [`Microfacet::terms`] computes.
#[derive(Clone, Copy, Debug)]
pub struct MicrofacetTerms {
    /// D(m).
    pub d: f32,
    /// G(wo, wi), separable or height-correlated.
    pub g: f32,
    /// D_wo(m), the density of the normals `wo` sees.
    pub d_visible_wo: f32,
}

impl From<Ggx> for Microfacet {
    fn from(g: Ggx) -> Self {
        Microfacet::Ggx(g)
    }
}

impl Microfacet {
    /// The larger of the two roughnesses (below 1e-3 a model is effectively smooth).
    pub fn max_alpha(&self) -> f32 {
        match self {
            Microfacet::Ggx(g) => g.alpha_x.max(g.alpha_y),
            Microfacet::Beckmann(b) => b.alpha_x.max(b.alpha_y),
        }
    }

    pub fn d(&self, m: Vec3) -> f32 {
        match self {
            Microfacet::Ggx(g) => g.d(m),
            Microfacet::Beckmann(b) => b.d(m),
        }
    }

    pub fn lambda(&self, w: Vec3) -> f32 {
        match self {
            Microfacet::Ggx(g) => g.lambda(w),
            Microfacet::Beckmann(b) => b.lambda(w),
        }
    }

    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Shadowing-masking: height-correlated (Heitz 2014, eq. 99) or separable (eq. 98).
    pub fn g(&self, wo: Vec3, wi: Vec3, correlated: bool) -> f32 {
        if correlated {
            1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
        } else {
            self.g1(wo) * self.g1(wi)
        }
    }

    /// Density of visible normals D_w(m) = G1(w)·max(0, w·m)·D(m)/cos θw (Heitz 2014, eq. 38).
    /// A direction below the surface sees the normals that its negation sees, as in
    /// `sample_visible`.
    pub fn d_visible(&self, w: Vec3, m: Vec3) -> f32 {
        Self::visible(self.g1(w), w, m, self.d(m))
    }

    /// D_w(m) from G1(w) and D(m).
    fn visible(g1: f32, w: Vec3, m: Vec3, d: f32) -> f32 {
        let cos = w.z.abs();
        if cos == 0.0 {
            return 0.0;
        }
        let w_up = if w.z < 0.0 { -w } else { w };
        g1 * w_up.dot(m).max(0.0) * d / cos
    }

    /// D(m), G(wo, wi) (Heitz 2014, eq. 98 or 99) and D_wo(m) (eq. 38) together, for a
    /// model's value and density of one pair of directions: each of D, Λ(wo) and Λ(wi) is
    /// computed once, with the same operations as [`Microfacet::d`], [`Microfacet::g`] and
    /// [`Microfacet::d_visible`], so the results are theirs to the bit (a test holds them).
    pub fn terms(&self, wo: Vec3, wi: Vec3, m: Vec3, correlated: bool) -> MicrofacetTerms {
        let d = self.d(m);
        let (lambda_o, lambda_i) = (self.lambda(wo), self.lambda(wi));
        let g1_o = 1.0 / (1.0 + lambda_o);
        let g = if correlated {
            1.0 / (1.0 + lambda_o + lambda_i)
        } else {
            g1_o * (1.0 / (1.0 + lambda_i))
        };
        MicrofacetTerms {
            d,
            g,
            d_visible_wo: Self::visible(g1_o, wo, m, d),
        }
    }

    /// A visible normal for `w` (either side), facing +z.
    pub fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3 {
        match self {
            Microfacet::Ggx(g) => g.sample_visible(w, u),
            Microfacet::Beckmann(b) => b.sample_visible(w, u),
        }
    }
}

/// Beckmann distribution (Beckmann & Spizzichino 1963; normalized form of Walter et al. 2007,
/// eq. 25), with Smith's exact masking (Walter et al. 2007, eq. 26; their eq. 27, the rational
/// approximation, is in `bsdf::beckmann`).
#[derive(Clone, Copy, Debug)]
pub struct Beckmann {
    pub alpha: f32,
}

impl Beckmann {
    pub fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let cos2 = m.z * m.z;
        let a2 = self.alpha * self.alpha;
        (-tan2_theta(m) / a2).exp() / (PI * a2 * cos2 * cos2)
    }

    /// Smith's Λ for Beckmann: (erf(a) − 1)/2 + e^{−a²}/(2a√π), a = 1/(α tan θ).
    pub fn lambda(&self, w: Vec3) -> f32 {
        let tan = tan2_theta(w).sqrt();
        if tan == 0.0 {
            return 0.0;
        }
        if !tan.is_finite() {
            return f32::INFINITY;
        }
        let a = 1.0 / (self.alpha * tan);
        if a > 6.0 {
            return 0.0; // both terms are below f32 resolution of 1
        }
        0.5 * (erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * PI.sqrt())
    }

    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Samples m with density D(m)·cos θm: tan²θ = −α² ln(1 − u₁), φ = 2πu₂.
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let tan2 = -self.alpha * self.alpha * (1.0 - u.x).max(f32::MIN_POSITIVE).ln();
        let cos = 1.0 / (1.0 + tan2).sqrt();
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        Vec3::new(sin * phi.cos(), sin * phi.sin(), cos)
    }
}

/// The V-cavity shadowing-masking of Cook & Torrance 1982 (their G, after Torrance & Sparrow
/// 1967): min(1, 2(n·h)(n·wo)/(wo·h), 2(n·h)(n·wi)/(wo·h)), for wo and wi above the surface.
pub fn v_cavity_g(wo: Vec3, wi: Vec3, h: Vec3) -> f32 {
    let oh = wo.dot(h);
    if oh <= 0.0 || wi.dot(h) <= 0.0 {
        return 0.0;
    }
    (2.0 * h.z * wo.z / oh).min(2.0 * h.z * wi.z / oh).min(1.0)
}

/// Its masking term alone, min(1, 2(n·m)(n·w)/(w·m)), which satisfies the projected-area
/// identity for any D (Heitz 2014, section 5.2).
pub fn v_cavity_g1(w: Vec3, m: Vec3) -> f32 {
    let wm = w.dot(m);
    if wm <= 0.0 || w.z <= 0.0 {
        return 0.0;
    }
    (2.0 * m.z * w.z / wm).min(1.0)
}

/// The Gaussian distribution of Cook & Torrance 1982, D = c·e^{−(θ/m)²} (θ the angle of the
/// microfacet normal), with c chosen so that ∫D cos θ dω = 1. Sampled from a table over cos θ.
#[derive(Clone, Debug)]
pub struct Gaussian {
    pub m: f32,
    c: f32,
    /// Shared, so a textured material's per-hit copy does not copy the table.
    by_cos: std::sync::Arc<Distribution1D>,
}

const GAUSSIAN_BINS: usize = 8192;

impl Gaussian {
    pub fn new(m: f32) -> Self {
        // In μ = cos θ, dω = dμ dφ: ∫D cos θ dω = 2π c ∫₀¹ e^{−(acos μ/m)²} μ dμ.
        let f = |mu: f64| (-(mu.clamp(0.0, 1.0).acos() / m as f64).powi(2)).exp() * mu;
        let bins: Vec<f64> = (0..GAUSSIAN_BINS)
            .map(|i| f((i as f64 + 0.5) / GAUSSIAN_BINS as f64))
            .collect();
        // Composite Simpson on 8 times the bins for the constant.
        let n = 8 * GAUSSIAN_BINS;
        let h = 1.0 / n as f64;
        let mut s = f(0.0) + f(1.0);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let integral = s * h / 3.0;
        let c = (1.0 / (2.0 * std::f64::consts::PI * integral)) as f32;
        Gaussian {
            m,
            c,
            by_cos: std::sync::Arc::new(Distribution1D::new(&bins)),
        }
    }

    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let theta = h.z.min(1.0).acos();
        self.c * (-(theta / self.m).powi(2)).exp()
    }

    /// Samples h; returns it with its solid-angle density (the table's, which tracks D cos θ).
    pub fn sample(&self, u: Vec2) -> (Vec3, f32) {
        let (mu, pdf_mu, _) = self.by_cos.sample_continuous(u.x);
        let sin = (1.0 - mu * mu).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        (
            Vec3::new(sin * phi.cos(), sin * phi.sin(), mu),
            pdf_mu / (2.0 * PI),
        )
    }

    pub fn pdf(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        self.by_cos.pdf(h.z.min(1.0 - f32::EPSILON)) / (2.0 * PI)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// ∫ over the hemisphere of f(m) dω, by the midpoint rule in (θ, φ) on a fine grid, in f64.
    pub fn hemisphere_integral(f: impl Fn(Vec3) -> f64, n_theta: usize, n_phi: usize) -> f64 {
        let mut sum = 0.0;
        let (dt, dp) = (
            std::f64::consts::FRAC_PI_2 / n_theta as f64,
            2.0 * std::f64::consts::PI / n_phi as f64,
        );
        for i in 0..n_theta {
            let t = (i as f64 + 0.5) * dt;
            for j in 0..n_phi {
                let p = (j as f64 + 0.5) * dp;
                let m = Vec3::new(
                    (t.sin() * p.cos()) as f32,
                    (t.sin() * p.sin()) as f32,
                    t.cos() as f32,
                );
                sum += f(m) * t.sin();
            }
        }
        sum * dt * dp
    }

    #[test]
    fn erf_matches_known_values() {
        for (x, e) in [
            (0.0f32, 0.0f32),
            (0.5, 0.520_499_9),
            (1.0, 0.842_700_8),
            (2.0, 0.995_322_3),
            (-1.0, -0.842_700_8),
        ] {
            assert!((erf(x) - e).abs() < 2e-7, "erf({x})");
        }
    }

    #[test]
    fn every_distribution_is_normalized() {
        // ∫ D(m) cos θm dω = 1. The grid resolves the narrowest lobe (α = 0.05 over
        // 4000 θ steps of 3.9e-4 rad); the midpoint rule's error is then below 1e-3.
        for alpha in [0.05f32, 0.1, 0.3, 0.6, 1.0] {
            let ggx = Ggx::isotropic(alpha);
            let aniso = Ggx {
                alpha_x: alpha,
                alpha_y: 0.5 * alpha + 0.2,
            };
            let beck = Beckmann { alpha };
            let smith = super::super::beckmann::Beckmann {
                alpha_x: alpha,
                alpha_y: 0.5 * alpha + 0.2,
                g1: super::super::beckmann::SmithG1::Exact,
            };
            let gauss = Gaussian::new(alpha);
            let (nt, np) = (4000, 64);
            for (name, value) in [
                (
                    "ggx",
                    hemisphere_integral(|m| (ggx.d(m) * m.z) as f64, nt, np),
                ),
                (
                    "ggx anisotropic",
                    hemisphere_integral(|m| (aniso.d(m) * m.z) as f64, nt, 256),
                ),
                (
                    "beckmann",
                    hemisphere_integral(|m| (beck.d(m) * m.z) as f64, nt, np),
                ),
                (
                    "beckmann anisotropic",
                    hemisphere_integral(|m| (smith.d(m) * m.z) as f64, nt, 256),
                ),
                (
                    "gaussian",
                    hemisphere_integral(|m| (gauss.d(m) * m.z) as f64, nt, np),
                ),
                (
                    "gaussian sampling pdf",
                    hemisphere_integral(|m| gauss.pdf(m) as f64, nt, np),
                ),
            ] {
                assert!((value - 1.0).abs() < 2e-3, "{name} alpha {alpha}: {value}");
            }
        }
    }

    #[test]
    fn smith_projected_area_identity_holds() {
        // ∫ G1(v, m) max(0, v·m) D(m) dm = cos θv (Heitz 2014, eq. 18), for every D with the
        // masking function that belongs to it, including the V-cavity one.
        for alpha in [0.1f32, 0.4, 1.0] {
            for theta_v in [0.0f32, 0.7, 1.3, 1.55] {
                let v = Vec3::new(theta_v.sin(), 0.0, theta_v.cos());
                let ggx = Ggx {
                    alpha_x: alpha,
                    alpha_y: alpha * 0.6,
                };
                let beck = Beckmann { alpha };
                let smith = super::super::beckmann::Beckmann {
                    alpha_x: alpha,
                    alpha_y: alpha * 0.6,
                    g1: super::super::beckmann::SmithG1::Exact,
                };
                let nt = 3000;
                let cases = [
                    (
                        "ggx smith",
                        hemisphere_integral(
                            |m| (ggx.g1(v) * v.dot(m).max(0.0) * ggx.d(m)) as f64,
                            nt,
                            256,
                        ),
                    ),
                    (
                        "beckmann smith",
                        hemisphere_integral(
                            |m| (beck.g1(v) * v.dot(m).max(0.0) * beck.d(m)) as f64,
                            nt,
                            256,
                        ),
                    ),
                    (
                        "beckmann anisotropic smith",
                        hemisphere_integral(
                            |m| (smith.g1(v) * v.dot(m).max(0.0) * smith.d(m)) as f64,
                            nt,
                            256,
                        ),
                    ),
                    (
                        "beckmann v-cavity",
                        hemisphere_integral(
                            |m| (v_cavity_g1(v, m) * v.dot(m).max(0.0) * beck.d(m)) as f64,
                            nt,
                            256,
                        ),
                    ),
                ];
                for (name, value) in cases {
                    let expected = theta_v.cos() as f64;
                    // Relative 3e-3, plus the quadrature's absolute floor near grazing.
                    assert!(
                        (value - expected).abs() < 3e-3 * expected + 2e-3,
                        "{name} alpha {alpha} theta {theta_v}: {value} vs {expected}"
                    );
                }
            }
        }
    }

    /// `terms` shares Λ between G and D_wo but must give what `d`, `g` and `d_visible` give,
    /// bit for bit (the BSDFs' images depend on it), for every distribution and both G forms.
    #[test]
    fn terms_are_d_g_and_d_visible_to_the_bit() {
        use super::super::beckmann::{Beckmann as Smith, SmithG1};
        let mut s = crate::math::Sampler::for_pixel(9, 0);
        let dir = |s: &mut crate::math::Sampler| crate::math::square_to_uniform_sphere(s.next_2d());
        for g1 in [SmithG1::Exact, SmithG1::WalterRational] {
            for d in [
                Microfacet::Ggx(Ggx {
                    alpha_x: 0.2,
                    alpha_y: 0.6,
                }),
                Microfacet::Beckmann(Smith {
                    alpha_x: 0.4,
                    alpha_y: 0.1,
                    g1,
                }),
            ] {
                for _ in 0..2000 {
                    let (wo, wi) = (dir(&mut s), dir(&mut s));
                    let m = (wo + wi).normalize_or_zero();
                    for correlated in [false, true] {
                        let t = d.terms(wo, wi, m, correlated);
                        assert_eq!(t.d.to_bits(), d.d(m).to_bits());
                        assert_eq!(t.g.to_bits(), d.g(wo, wi, correlated).to_bits());
                        assert_eq!(t.d_visible_wo.to_bits(), d.d_visible(wo, m).to_bits());
                    }
                }
            }
        }
    }

    #[test]
    fn visible_normals_are_distributed_as_d_visible() {
        // The VNDF density integrates to one, and its samples' mean normal matches its
        // density's mean (a moment check; the full chi-square test runs on every BSDF).
        use super::super::beckmann::{Beckmann as Smith, SmithG1};
        let v = Vec3::new(0.6, 0.3, 0.74).normalize();
        for d in [
            Microfacet::Ggx(Ggx {
                alpha_x: 0.3,
                alpha_y: 0.7,
            }),
            Microfacet::Beckmann(Smith {
                alpha_x: 0.3,
                alpha_y: 0.7,
                g1: SmithG1::Exact,
            }),
        ] {
            let total = hemisphere_integral(|m| d.d_visible(v, m) as f64, 2000, 256);
            assert!((total - 1.0).abs() < 2e-3, "{d:?}: {total}");
            let mean_x = hemisphere_integral(|m| (d.d_visible(v, m) * m.x) as f64, 2000, 256);
            let mut s = crate::math::Sampler::for_pixel(1, 1);
            let n = 400_000;
            let sampled: f64 = (0..n)
                .map(|_| d.sample_visible(v, s.next_2d()).x as f64)
                .sum::<f64>()
                / n as f64;
            assert!(
                (sampled - mean_x).abs() < 3e-3,
                "{d:?}: {sampled} vs {mean_x}"
            );
        }
    }
}
