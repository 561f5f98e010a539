//! Fresnel reflectance.

use crate::color::Rgb;
use glam::Vec3;

/// Exact unpolarized Fresnel reflectance of a dielectric interface (Born & Wolf, Principles of
/// Optics, section 1.5.2, eqs. 21a-b averaged over both polarizations).
/// `cos_theta_i` is signed: positive on the side the relative index `eta` = η_t/η_i is given
/// for; negative means the ray arrives from the other side, where the index is 1/eta.
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> f32 {
    let mut cos_i = cos_theta_i.clamp(-1.0, 1.0);
    let mut eta = eta;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0; // total internal reflection
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parallel * r_parallel + r_perpendicular * r_perpendicular)
}

/// Snell's law in vector form: refracts `w` (pointing away from the surface, on the side of
/// `n` when cos > 0) through an interface of relative index `eta` = η_t/η_i. Returns the
/// transmitted direction and the relative index of the crossing actually made, or None under
/// total internal reflection.
pub fn refract(w: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = n.dot(w);
    let (mut eta, mut n) = (eta, n);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((-w / eta + (cos_i / eta - cos_t) * n, eta))
}

/// Exact unpolarized Fresnel reflectance of a conductor with complex relative index
/// η + ik (Born & Wolf, section 14.2, with a complex refractive index; pbrt-v4 section 9.3.6),
/// for cos θi in [0, 1]. Computed in f64: for large k the terms nearly cancel.
pub fn fresnel_conductor(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos_i = (cos_theta_i as f64).clamp(0.0, 1.0);
    let n = Complex::new(eta as f64, k as f64);
    let sin2_i = 1.0 - cos_i * cos_i;
    let sin2_t = Complex::new(sin2_i, 0.0) / (n * n);
    let cos_t = (Complex::new(1.0, 0.0) - sin2_t).sqrt();
    let ci = Complex::new(cos_i, 0.0);
    let r_parallel = (n * ci - cos_t) / (n * ci + cos_t);
    let r_perpendicular = (ci - n * cos_t) / (ci + n * cos_t);
    (0.5 * (r_parallel.norm_sqr() + r_perpendicular.norm_sqr())) as f32
}

/// [`fresnel_conductor`] for three channels at once, in real arithmetic: with
/// a² + b² = |n² − sin²θ| and a = Re √(n² − sin²θ), R_s = (a² + b² − 2a cos θ + cos²θ) /
/// (a² + b² + 2a cos θ + cos²θ) and R_p = R_s (cos²θ (a² + b²) − 2a cos θ sin²θ + sin⁴θ) /
/// (cos²θ (a² + b²) + 2a cos θ sin²θ + sin⁴θ) (Lagarde 2013, "Memo on Fresnel equations";
/// pbrt-v3 section 8.2.1). The same reflectance as the complex form without its complex
/// divisions and square root, and in f64 lanes the three channels share the instructions.
pub fn fresnel_conductor_rgb(cos_theta_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    let cos = (cos_theta_i as f64).clamp(0.0, 1.0);
    let cos2 = cos * cos;
    let sin2 = 1.0 - cos2;
    let (eta, k) = ([eta.r, eta.g, eta.b], [k.r, k.g, k.b]);
    let mut r = [0.0f64; 3];
    for c in 0..3 {
        let (n, k) = (eta[c] as f64, k[c] as f64);
        let t0 = n * n - k * k - sin2;
        let a2b2 = (t0 * t0 + 4.0 * n * n * k * k).sqrt();
        let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
        let (t1, t2) = (a2b2 + cos2, 2.0 * a * cos);
        // t1 + t2 is 0 only for n = 1, k = 0 at grazing incidence, where R = 1 (the limit).
        let rs = if t1 + t2 > 0.0 {
            (t1 - t2) / (t1 + t2)
        } else {
            1.0
        };
        let (t3, t4) = (cos2 * a2b2 + sin2 * sin2, t2 * sin2);
        // t3 + t4 is 0 only for n = k = 0 at normal incidence, where R_p = R_s.
        let rp = if t3 + t4 > 0.0 {
            rs * (t3 - t4) / (t3 + t4)
        } else {
            rs
        };
        r[c] = 0.5 * (rs + rp);
    }
    Rgb::new(r[0] as f32, r[1] as f32, r[2] as f32)
}

/// The conductor (η = 1, k) whose normal-incidence reflectance is `r` per channel: at normal
/// incidence the conductor Fresnel is ((η − 1)² + k²)/((η + 1)² + k²) (Born & Wolf, 14.2), so
/// with η = 1 it is k²/(4 + k²) and k = 2√(r/(1 − r)) (the parametrization pbrt-v4's
/// ConductorMaterial offers). r is kept below 0.9999, where k is still finite.
pub fn conductor_for_reflectance(r: crate::color::Rgb) -> (crate::color::Rgb, crate::color::Rgb) {
    let k = r.map(|r| {
        let r = r.clamp(0.0, 0.9999);
        2.0 * (r / (1.0 - r)).sqrt()
    });
    (crate::color::Rgb::WHITE, k)
}

/// Schlick 1994, eq. 15: F(u) = f0 + (1 − f0)(1 − u)⁵, u = cos θ.
pub fn fresnel_schlick(f0: f32, cos_theta: f32) -> f32 {
    let m = (1.0 - cos_theta.clamp(0.0, 1.0)).max(0.0);
    let m2 = m * m;
    f0 + (1.0 - f0) * m2 * m2 * m
}

/// Reflectance at normal incidence of a dielectric of relative index `eta`.
pub fn dielectric_f0(eta: f32) -> f32 {
    ((eta - 1.0) / (eta + 1.0)).powi(2)
}

/// The Fresnel factor a microfacet reflection lobe uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fresnel {
    /// Exact dielectric Fresnel, relative index η (outside to inside).
    Dielectric { eta: f32 },
    /// Exact conductor Fresnel per channel.
    Conductor { eta: Rgb, k: Rgb },
    /// F = 1: the white furnace configuration.
    One,
}

impl Fresnel {
    /// F at cos θ between the direction and the microfacet normal (cos ≥ 0).
    pub fn eval(&self, cos_theta: f32) -> Rgb {
        match *self {
            Fresnel::Dielectric { eta } => Rgb::splat(fresnel_dielectric(cos_theta, eta)),
            Fresnel::Conductor { eta, k } => fresnel_conductor_rgb(cos_theta, eta, k),
            Fresnel::One => Rgb::WHITE,
        }
    }
}

/// Just the complex arithmetic the conductor Fresnel equations need.
#[derive(Clone, Copy, Debug)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    fn new(re: f64, im: f64) -> Self {
        Complex { re, im }
    }
    fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    /// Principal square root.
    fn sqrt(self) -> Complex {
        let r = self.norm_sqr().sqrt();
        let re = ((r + self.re) * 0.5).max(0.0).sqrt();
        let im = ((r - self.re) * 0.5).max(0.0).sqrt().copysign(self.im);
        Complex::new(re, im)
    }
}

impl std::ops::Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}
impl std::ops::Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}
impl std::ops::Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}
impl std::ops::Div for Complex {
    type Output = Complex;
    fn div(self, o: Complex) -> Complex {
        let d = o.norm_sqr();
        Complex::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_matches_closed_form() {
        // ((η-1)/(η+1))² at normal incidence.
        for eta in [1.0f32, 1.33, 1.5, 2.4] {
            let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
            assert!((fresnel_dielectric(1.0, eta) - r0).abs() < 1e-6);
            assert!((fresnel_dielectric(-1.0, 1.0 / eta) - r0).abs() < 1e-6);
        }
    }

    #[test]
    fn total_internal_reflection_beyond_critical_angle() {
        let eta = 1.5f32;
        let critical = (1.0 / eta).asin();
        // From inside (cos < 0 with eta given for the outside-in crossing).
        assert_eq!(fresnel_dielectric(-(critical + 0.01).cos(), eta), 1.0);
        assert!(fresnel_dielectric(-(critical - 0.01).cos(), eta) < 1.0);
    }

    #[test]
    fn dielectric_at_60_degrees_matches_hand_computed_fresnel() {
        // η = 1.5, θi = 60°: sin θt = sin 60°/1.5, so cos θt = sqrt(1 − 0.75/2.25) = sqrt(2/3);
        // r_s = (cos θi − η cos θt)/(cos θi + η cos θt), r_p = (η cos θi − cos θt)/(η cos θi + cos θt).
        let (ci, ct, eta) = (0.5f64, (2.0f64 / 3.0).sqrt(), 1.5f64);
        let rs = (ci - eta * ct) / (ci + eta * ct);
        let rp = (eta * ci - ct) / (eta * ci + ct);
        let expected = 0.5 * (rs * rs + rp * rp);
        assert!((fresnel_dielectric(0.5, 1.5) as f64 - expected).abs() < 1e-6);
        // Brewster's angle tan θB = η: the parallel term vanishes, F = r_s²/2.
        let tb = 1.5f64.atan();
        let (ci, ct) = (tb.cos(), (1.0 - tb.sin().powi(2) / 2.25).sqrt());
        let rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
        assert!((fresnel_dielectric(ci as f32, 1.5) as f64 - 0.5 * rs * rs).abs() < 1e-6);
    }

    #[test]
    fn dielectric_is_one_at_the_critical_angle_and_rises_to_it() {
        let eta = 1.0 / 1.5f32; // from glass to air
        let critical = eta.asin();
        assert_eq!(fresnel_dielectric(critical.cos() - 1e-6, eta), 1.0);
        // Just below the critical angle the closed form (computed here in f64) holds, and F
        // increases monotonically towards 1.
        let closed = |theta: f64| {
            let (eta, ci) = (1.0 / 1.5f64, theta.cos());
            let ct = (1.0 - theta.sin().powi(2) / (eta * eta)).sqrt();
            let rs = (ci - eta * ct) / (ci + eta * ct);
            let rp = (eta * ci - ct) / (eta * ci + ct);
            0.5 * (rs * rs + rp * rp)
        };
        let mut previous = 0.0;
        for delta in [1e-1f64, 1e-2, 1e-3, 1e-4] {
            let theta = critical as f64 - delta;
            let f = fresnel_dielectric(theta.cos() as f32, eta) as f64;
            assert!(
                (f - closed(theta)).abs() < 1e-3,
                "{delta}: {f} vs {}",
                closed(theta)
            );
            assert!(f > previous && f < 1.0);
            previous = f;
        }
    }

    #[test]
    fn conductor_at_normal_incidence_matches_closed_form() {
        // ((n − 1)² + k²)/((n + 1)² + k²) at normal incidence.
        for (n, k) in [(0.2f64, 3.6f64), (1.5, 7.6), (1.0, 0.0), (1.5, 0.0)] {
            let expected = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
            assert!((fresnel_conductor(1.0, n as f32, k as f32) as f64 - expected).abs() < 1e-6);
        }
        // With k = 0 a conductor is a dielectric.
        for c in [0.1f32, 0.5, 0.9] {
            assert!((fresnel_conductor(c, 1.5, 0.0) - fresnel_dielectric(c, 1.5)).abs() < 1e-5);
        }
        assert!(
            (fresnel_conductor(0.0, 0.2, 3.6) - 1.0).abs() < 1e-6,
            "grazing reflects everything"
        );
    }

    /// The real-arithmetic conductor Fresnel against the complex form, channel by channel,
    /// over metals' and dielectric-like indices and every angle: the same function, so only
    /// f64 rounding (far below f32's) separates them.
    #[test]
    fn conductor_in_real_arithmetic_is_the_complex_form() {
        let mut worst = 0.0f32;
        for i in 0..=64 {
            let cos = i as f32 / 64.0;
            for (n, k) in [
                (0.05f32, 0.0f32),
                (0.2, 3.6),
                (1.0, 0.0),
                (1.5, 7.6),
                (3.9, 0.3),
            ]
            .into_iter()
            .chain((1..8).map(|j| (0.3 * j as f32, 1.4 * j as f32)))
            {
                let f = fresnel_conductor_rgb(cos, Rgb::new(n, 1.0, n), Rgb::new(k, 0.0, 2.0 * k));
                for (got, (n, k)) in
                    [f.r, f.g, f.b]
                        .into_iter()
                        .zip([(n, k), (1.0, 0.0), (n, 2.0 * k)])
                {
                    assert!(
                        (0.0..=1.0).contains(&got),
                        "{got} at cos {cos}, n {n}, k {k}"
                    );
                    let reference = fresnel_conductor(cos, n, k);
                    // The complex form is 0/0 for an index-matched conductor at grazing.
                    if reference.is_finite() {
                        worst = worst.max((got - reference).abs());
                    }
                }
            }
        }
        assert!(worst < 1e-6, "largest difference {worst}");
    }

    #[test]
    fn schlick_matches_exact_at_the_ends() {
        let f0 = dielectric_f0(1.5);
        assert!((fresnel_schlick(f0, 1.0) - fresnel_dielectric(1.0, 1.5)).abs() < 1e-7);
        assert!((fresnel_schlick(f0, 0.0) - 1.0).abs() < 1e-7);
    }

    #[test]
    fn refraction_obeys_snell() {
        let eta = 1.5f32;
        let theta_i = 0.7f32;
        let w = Vec3::new(theta_i.sin(), 0.0, theta_i.cos());
        let (t, e) = refract(w, Vec3::Z, eta).unwrap();
        assert_eq!(e, eta);
        let sin_t = (t.x * t.x + t.y * t.y).sqrt();
        assert!((theta_i.sin() - eta * sin_t).abs() < 1e-6 && t.z < 0.0);
        assert!((t.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn conductor_for_reflectance_reflects_it_at_normal_incidence() {
        for r in [0.0f32, 0.04, 0.5, 0.9, 0.99] {
            let (eta, k) = conductor_for_reflectance(crate::color::Rgb::splat(r));
            let f = fresnel_conductor(1.0, eta.r, k.r);
            assert!((f - r).abs() < 1e-5, "{r} {f}");
        }
    }
}
