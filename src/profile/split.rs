//! The multiple-scattering part of a profile, for materials that add the renderer's own
//! single-scattering term: so that diffusion + single scattering is the medium's total.
//!
//! Every diffusion model approximates all the light the medium returns, single scattering
//! included (normalized diffusion is even fitted to Monte Carlo totals of every order), so
//! adding Jensen et al. 2001's single-scattering term on top counts the once-scattered light
//! twice: with an index-matched marble half-space the dipole alone returns 96% of the total
//! and single scattering another 22%. Here each channel's profile keeps its model's shape but
//! is scaled so that its total is the exact total (adding-doubling, `reference::adding_doubling`,
//! a deterministic solution of the transport equation) less what the renderer computes apart
//! from it: the once-scattered light that leaves without an internal reflection (`slab_totals`)
//! and, through slabs, the light the renderer passes through unscattered. All per unit of
//! light that entered at normal incidence, the separable BSSRDF's own convention.

use super::boundary::fresnel_inside;
use super::single::henyey_greenstein;
use super::{Coefficients, Medium, ModelKind, Profile, ProfileSpec};
use crate::reference::adding_doubling::{AdLayer, stack_normal_incidence};
use std::f64::consts::PI;

/// Nodes per angular interval of the adding-doubling solution (converged to 1e-4 at 16, its
/// tests show; the split moves totals by far more).
const AD_NODES: usize = 16;

/// Once-scattered light leaving the top (R₁) and the bottom (T₁) of a slab of thickness `d_mm`
/// (`f64::INFINITY` for a half-space) after a beam entered at normal incidence, per unit that
/// entered, without internal reflections (Hanrahan & Krueger 1993, section 4, the first-order
/// term): scattered at depth z into cos μ, it crosses z/μ (or (d − z)/μ) and leaves with
/// 1 − F(μ). The depth integral is closed:
///   R₁ = 2π ∫₀¹ p(−μ) (1 − F_top(μ)) σs (1 − e^{−σt d(1 + 1/μ)}) / (σt (1 + 1/μ)) dμ,
///   T₁ = 2π ∫₀¹ p(μ) (1 − F_bot(μ)) σs e^{−σt d} (1 − e^{−σt d(1/μ − 1)}) / (σt (1/μ − 1)) dμ.
pub fn slab_totals(c: &Coefficients, d_mm: f64, eta_bottom: f64) -> (f64, f64) {
    let st = c.sigma_t();
    if !(st > 0.0) || c.sigma_s <= 0.0 {
        return (0.0, 0.0);
    }
    let tau = st * d_mm;
    let r = |mu: f64| {
        if mu <= 0.0 {
            return 0.0;
        }
        let k = 1.0 + 1.0 / mu;
        let depth = if tau.is_finite() {
            -(-tau * k).exp_m1()
        } else {
            1.0
        };
        2.0 * PI
            * henyey_greenstein(-mu, c.g)
            * (1.0 - fresnel_inside(mu, c.eta))
            * c.sigma_s
            * depth
            / (st * k)
    };
    let t = |mu: f64| {
        if mu <= 0.0 || !tau.is_finite() {
            return 0.0;
        }
        let k = 1.0 / mu - 1.0;
        // (1 − e^{−τk})/(σt k) → d as k → 0 (straight down).
        let depth = if tau * k > 1e-12 {
            -(-tau * k).exp_m1() / (st * k)
        } else {
            d_mm
        };
        2.0 * PI
            * henyey_greenstein(mu, c.g)
            * (1.0 - fresnel_inside(mu, eta_bottom))
            * c.sigma_s
            * (-tau).exp()
            * depth
    };
    (
        integrate_cosines(&r, c.eta),
        integrate_cosines(&t, eta_bottom),
    )
}

/// ∫₀¹ f(μ) dμ, split at the critical cosine of a boundary of index `eta`, where the Fresnel
/// transmittance has a kink.
fn integrate_cosines(f: &dyn Fn(f64) -> f64, eta: f64) -> f64 {
    let critical = if eta > 1.0 {
        (1.0 - 1.0 / (eta * eta)).sqrt()
    } else {
        0.0
    };
    let simpson = |a: f64, b: f64| crate::stats::adaptive_simpson(f, a, b, 1e-12, 40);
    simpson(0.0, critical) + simpson(critical, 1.0)
}

/// The exact total reflectance and transmittance per channel, per unit that entered at
/// normal incidence, of the medium `kind` models: a half-space for the semi-infinite models,
/// the slab for the multipole, the layer stack for the layered model and the Gaussian fit.
pub fn exact_totals(spec: &ProfileSpec, kind: ModelKind) -> [(f64, f64); 3] {
    [0, 1, 2].map(|ch| {
        let (layers, eta_top, eta_bottom): (Vec<(Coefficients, f64)>, f64, f64) =
            match (&spec.medium, kind) {
                (Medium::Stack(s), ModelKind::Layered | ModelKind::Gaussians) => (
                    s[ch]
                        .iter()
                        .map(|l| (l.coefficients, l.thickness_mm))
                        .collect(),
                    s[ch][0].coefficients.eta,
                    s[ch].last().map_or(1.0, |l| l.coefficients.eta),
                ),
                (_, ModelKind::Multipole | ModelKind::Layered) => {
                    let c = spec.top()[ch];
                    (
                        vec![(c, spec.thickness_mm.unwrap_or(f64::INFINITY))],
                        c.eta,
                        c.eta,
                    )
                }
                _ => {
                    let c = spec.top()[ch];
                    (vec![(c, f64::INFINITY)], c.eta, c.eta)
                }
            };
        let ad_layers: Vec<AdLayer> = layers
            .iter()
            .filter(|(_, d)| *d > 0.0)
            .map(|(c, d)| AdLayer {
                albedo: if c.sigma_t() > 0.0 {
                    c.sigma_s / c.sigma_t()
                } else {
                    0.0
                },
                optical_thickness: c.sigma_t() * d,
                g: c.g,
            })
            .collect();
        let ad = stack_normal_incidence(&ad_layers, eta_top, eta_bottom, AD_NODES);
        let entered = 1.0 - ad.specular;
        (ad.reflectance / entered, ad.transmittance / entered)
    })
}

/// What the renderer adds beside the profile, per channel (R, T per unit entered at normal
/// incidence): single scattering in the top medium (in a slab of the model's thickness, or a
/// half-space), and through a slab the light it passes through unscattered, e^{−σt′d}(1 − F(1))
/// (`Subsurface::unscattered`).
pub fn rendered_apart(spec: &ProfileSpec, kind: ModelKind) -> [(f64, f64); 3] {
    let slab = matches!(kind, ModelKind::Multipole)
        || (matches!(kind, ModelKind::Layered) && matches!(spec.medium, Medium::Homogeneous(_)));
    let d = if slab {
        spec.thickness_mm.unwrap_or(f64::INFINITY)
    } else {
        f64::INFINITY
    };
    spec.top().map(|c| {
        let (r1, t1) = slab_totals(&c, d, c.eta);
        let unscattered = if d.is_finite() {
            (-c.sigma_t_prime() * d).exp() * (1.0 - fresnel_inside(1.0, c.eta))
        } else {
            0.0
        };
        (r1, t1 + unscattered)
    })
}

impl Profile {
    /// This profile reduced to the multiple-scattering part of the medium `spec` describes
    /// (see the module documentation). Channels whose model returns nothing stay unscaled.
    pub fn multiple_scattering_only(mut self, spec: &ProfileSpec, kind: ModelKind) -> Profile {
        let exact = exact_totals(spec, kind);
        let apart = rendered_apart(spec, kind);
        for (ch, p) in self.channels.iter_mut().enumerate() {
            let (r_model, t_model) = (p.model.total_reflectance(), p.model.total_transmittance());
            if r_model > 0.0 {
                p.reflectance_scale = ((exact[ch].0 - apart[ch].0) / r_model).max(0.0);
            }
            if t_model > 0.0 {
                p.transmittance_scale = ((exact[ch].1 - apart[ch].1) / t_model).max(0.0);
            }
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_space_single_totals_match_the_tabulated_profile() {
        // The single-scattering profile's own total (a polar integral over directions,
        // including the entry transmittance T(1)) against the closed depth integral here.
        for (g, eta) in [(0.0, 1.0), (0.7, 1.5), (-0.3, 1.33)] {
            let c = Coefficients {
                sigma_a: 0.3,
                sigma_s: 2.0,
                g,
                eta,
            };
            let (r1, t1) = slab_totals(&c, f64::INFINITY, eta);
            let table = super::super::single::SingleScattering::new(&c).total_reflectance();
            let t_in = 1.0 - fresnel_inside(1.0, 1.0 / eta);
            assert!((r1 * t_in - table).abs() < 1e-7 * table, "{r1} {table}");
            assert_eq!(t1, 0.0);
        }
    }

    #[test]
    fn thin_slab_single_totals_are_first_order_in_thickness() {
        // Index-matched, isotropic: a layer of optical thickness τ ≪ 1 scatters ωτ of the beam,
        // half up and half down (Chandrasekhar 1960, the optically thin limit).
        let c = Coefficients {
            sigma_a: 0.5,
            sigma_s: 0.5,
            g: 0.0,
            eta: 1.0,
        };
        let d = 1e-4;
        let (r1, t1) = slab_totals(&c, d, 1.0);
        let expected = 0.5 * 0.5 * c.sigma_t() * d;
        assert!((r1 - expected).abs() < 1e-3 * expected, "{r1} {expected}");
        assert!((t1 - expected).abs() < 1e-3 * expected, "{t1} {expected}");
    }
}
