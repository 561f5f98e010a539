//! The single-scattering radial profile of a semi-infinite medium under normal incidence,
//! after Jensen et al. 2001, section 3 (their single-scattering term L⁽¹⁾, eq. 9, evaluated for
//! a searchlight): light enters at the origin, is scattered once at depth t (σs e^{−σt t} dt)
//! by the Henyey-Greenstein phase function towards the exit point at distance r, and leaves
//! through the boundary with its Fresnel transmittance. Per unit exit area, with
//! s = √(r² + t²) and cos θ = t/s at the exit,
//!
//!   R₁(r) = T(1) ∫₀^∞ σs e^{−σt (t + s)} p(−t/s) (1 − F(t/s)) (t/s)/s² dt.

use super::Coefficients;
use super::boundary::fresnel_inside;
use std::f64::consts::PI;

#[derive(Clone, Debug)]
pub struct SingleScattering {
    pub coefficients: Coefficients,
    radii: Vec<f64>,
    values: Vec<f64>,
    total: f64,
}

/// Henyey & Greenstein 1941 phase function, per steradian.
pub fn henyey_greenstein(cos_theta: f64, g: f64) -> f64 {
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * PI * denom * denom.sqrt())
}

const NODES: usize = 256;

impl SingleScattering {
    pub fn new(c_mm: &Coefficients) -> SingleScattering {
        // The profile is scale-free: R₁(r; σt) = σt² R₁(σt r; 1) at fixed albedo, g and η. It
        // is tabulated in optical units (σt = 1), where the quadrature's tolerances mean the
        // same for every medium, then scaled to mm; in mm a dense medium's integrand grows as
        // σt² and the absolute tolerance then drove the adaptive quadrature to its depth limit.
        let st_mm = c_mm.sigma_t();
        let c = &Coefficients {
            sigma_a: c_mm.sigma_a / st_mm,
            sigma_s: c_mm.sigma_s / st_mm,
            ..*c_mm
        };
        let st = 1.0;
        let mfp = 1.0;
        let t_in = 1.0 - fresnel_inside(1.0, 1.0 / c.eta);
        let profile = |r: f64| -> f64 {
            let f = |t: f64| {
                let s = (r * r + t * t).sqrt();
                if s == 0.0 {
                    return 0.0;
                }
                let mu = t / s;
                c.sigma_s
                    * (-st * (t + s)).exp()
                    * henyey_greenstein(-mu, c.g)
                    * (1.0 - fresnel_inside(mu, c.eta))
                    * mu
                    / (s * s)
            };
            // The integrand peaks near t ~ r and decays over a mean free path.
            let mut total = 0.0;
            let mut a = 0.0;
            let mut b = r.max(1e-3 * mfp);
            for _ in 0..60 {
                total += crate::stats::adaptive_simpson(&f, a, b, 1e-9 * c.sigma_s.max(1e-12), 30);
                a = b;
                b *= 2.0;
                if a > r + 40.0 * mfp {
                    break;
                }
            }
            t_in * total
        };
        let scale = 0.01 * mfp;
        let extent = 60.0 * mfp;
        let h = ((extent / scale) + 1.0).ln() / (NODES - 1) as f64;
        let radii: Vec<f64> = (1..=NODES)
            .map(|i| scale * ((i as f64 * h).exp() - 1.0))
            .collect();
        let values: Vec<f64> = radii.iter().map(|&r| profile(r)).collect();
        // ∫2πr R₁ dr from the same integrand in polar form, independently of the table:
        // T(1)·(σs/σt)∫ over the upper hemisphere of p e^{...}: by directions,
        // ∫₀^∞ σs e^{−σt t(1 + 1/μ)} dt = σs/(σt(1 + 1/μ)).
        let total = t_in
            * 2.0
            * PI
            * crate::stats::adaptive_simpson(
                &|mu: f64| {
                    c.sigma_s / (st * (1.0 + 1.0 / mu.max(1e-300)))
                        * henyey_greenstein(-mu, c.g)
                        * (1.0 - fresnel_inside(mu, c.eta))
                },
                0.0,
                1.0,
                1e-13,
                30,
            );
        SingleScattering {
            coefficients: *c_mm,
            radii: radii.iter().map(|r| r / st_mm).collect(),
            values: values.iter().map(|v| v * st_mm * st_mm).collect(),
            total,
        }
    }

    pub fn reflectance(&self, r_mm: f64) -> f64 {
        let last = NODES - 1;
        if !(r_mm >= 0.0) || r_mm >= self.radii[last] {
            return 0.0;
        }
        if r_mm <= self.radii[0] {
            // R₁ ~ 1/r near the entry point: keep 2πr R₁ continuous.
            return self.values[0] * self.radii[0] / r_mm.max(1e-9 * self.radii[0]);
        }
        let i = self.radii.partition_point(|&x| x <= r_mm).clamp(1, last);
        let (r0, r1) = (self.radii[i - 1], self.radii[i]);
        let t = (r_mm - r0) / (r1 - r0);
        self.values[i - 1] + t * (self.values[i] - self.values[i - 1])
    }

    pub fn total_reflectance(&self) -> f64 {
        self.total
    }
}
