//! The adding-doubling method for a plane-parallel slab (van de Hulst 1980, "Multiple Light
//! Scattering", vol. 1, chapter 4; Prahl 1995, "The Adding-Doubling Method", in Welch & van
//! Gemert (eds.), "Optical-Thermal Response of Laser-Irradiated Tissue", chapter 5): total
//! reflectance and transmittance of a slab with Henyey-Greenstein scattering and smooth Fresnel
//! boundaries, for a collimated beam at normal incidence. A deterministic solution of the
//! radiative transfer equation, independent of any Monte Carlo, against which the random walk
//! is checked where no closed form exists (mismatched boundaries, forward scattering).
//!
//! Azimuthally averaged radiance is represented on quadrature nodes in cos θ, and every
//! operator maps the flux arriving in each node to the flux leaving in each node ("flux
//! representation": radiance operators conjugated by diag(μᵢwᵢ)), so layers compose by plain
//! matrix algebra and a zero-weight node at μ = 1 can carry the collimated beam: scattered
//! light never enters it, and its column is the slab's response to the beam.

use crate::profile::boundary::fresnel_inside;
use crate::profile::single::henyey_greenstein;
use crate::reference::chandrasekhar::gauss_legendre_unit;
use std::f64::consts::PI;

/// One channel of a slab, in optical units.
#[derive(Clone, Copy, Debug)]
pub struct AdSlab {
    /// Single-scattering albedo σs/σt.
    pub albedo: f64,
    /// Optical thickness σt·d (`f64::INFINITY` for a half-space).
    pub optical_thickness: f64,
    pub g: f64,
    /// Relative indices of the slab over the media above and below.
    pub eta_top: f64,
    pub eta_bottom: f64,
}

/// Fractions of a collimated beam at normal incidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdResult {
    /// Reflected at the top surface without entering.
    pub specular: f64,
    /// Everything else leaving the top (scattered, and the unscattered beam reflected by the
    /// bottom boundary): what a walk tallies as reflectance.
    pub reflectance: f64,
    /// Everything leaving the bottom, unscattered included.
    pub transmittance: f64,
}

/// A dense square matrix, row-major.
#[derive(Clone, Debug)]
struct Mat {
    n: usize,
    a: Vec<f64>,
}

impl Mat {
    fn zeros(n: usize) -> Mat {
        Mat {
            n,
            a: vec![0.0; n * n],
        }
    }
    fn identity(n: usize) -> Mat {
        Mat::diagonal(&vec![1.0; n])
    }
    fn diagonal(d: &[f64]) -> Mat {
        let mut m = Mat::zeros(d.len());
        for (i, v) in d.iter().enumerate() {
            m.a[i * d.len() + i] = *v;
        }
        m
    }
    fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }
    fn mul(&self, o: &Mat) -> Mat {
        let n = self.n;
        let mut out = Mat::zeros(n);
        for i in 0..n {
            for k in 0..n {
                let x = self.a[i * n + k];
                if x != 0.0 {
                    for j in 0..n {
                        out.a[i * n + j] += x * o.a[k * n + j];
                    }
                }
            }
        }
        out
    }
    fn add(&self, o: &Mat) -> Mat {
        Mat {
            n: self.n,
            a: self.a.iter().zip(&o.a).map(|(x, y)| x + y).collect(),
        }
    }
    fn sub(&self, o: &Mat) -> Mat {
        Mat {
            n: self.n,
            a: self.a.iter().zip(&o.a).map(|(x, y)| x - y).collect(),
        }
    }
    /// (I − self)⁻¹·b by Gaussian elimination with partial pivoting.
    fn solve_one_minus(&self, b: &Mat) -> Mat {
        let n = self.n;
        let mut m = Mat::identity(n).sub(self);
        let mut x = b.clone();
        for col in 0..n {
            let pivot = (col..n)
                .max_by(|&p, &q| m.at(p, col).abs().total_cmp(&m.at(q, col).abs()))
                .unwrap_or(col);
            if pivot != col {
                for j in 0..n {
                    m.a.swap(col * n + j, pivot * n + j);
                    x.a.swap(col * n + j, pivot * n + j);
                }
            }
            let d = m.at(col, col);
            for row in 0..n {
                if row == col {
                    continue;
                }
                let f = m.at(row, col) / d;
                if f == 0.0 {
                    continue;
                }
                for j in 0..n {
                    m.a[row * n + j] -= f * m.a[col * n + j];
                    x.a[row * n + j] -= f * x.a[col * n + j];
                }
            }
        }
        for row in 0..n {
            let d = m.at(row, row);
            for j in 0..n {
                x.a[row * n + j] /= d;
            }
        }
        x
    }
}

/// Quadrature in μ inside the slab: Gauss-Legendre on each interval between the critical
/// angles of the two boundaries (the Fresnel reflectance has a kink there, which a single
/// Gauss rule would smear), then the zero-weight node μ = 1 for the beam, last.
fn nodes(slab: &AdSlab, per_interval: usize) -> (Vec<f64>, Vec<f64>) {
    let mut cuts = vec![0.0, 1.0];
    for eta in [slab.eta_top, slab.eta_bottom] {
        if eta > 1.0 {
            cuts.push((1.0 - 1.0 / (eta * eta)).sqrt());
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let (x, w) = gauss_legendre_unit(per_interval);
    let (mut mu, mut weight) = (Vec::new(), Vec::new());
    for pair in cuts.windows(2) {
        let (lo, hi) = (pair[0], pair[1]);
        for (xi, wi) in x.iter().zip(&w) {
            mu.push(lo + (hi - lo) * xi);
            weight.push((hi - lo) * wi);
        }
    }
    mu.push(1.0);
    weight.push(0.0);
    (mu, weight)
}

/// 2π times the azimuthal average of the phase function between directions at cosines μ and
/// μ′ (same hemisphere if `same`, else opposite), by the trapezoid rule over φ, which
/// converges geometrically for this smooth periodic integrand.
fn redistribution(mu: f64, mu2: f64, same: bool, g: f64) -> f64 {
    let steps = 720;
    let (s, s2) = (
        (1.0 - mu * mu).max(0.0).sqrt(),
        (1.0 - mu2 * mu2).max(0.0).sqrt(),
    );
    let along = if same { mu * mu2 } else { -mu * mu2 };
    let mut sum = 0.0;
    for k in 0..steps {
        let phi = PI * (k as f64 + 0.5) / steps as f64;
        sum += henyey_greenstein((along + s * s2 * phi.cos()).clamp(-1.0, 1.0), g);
    }
    // (1/2π)∫₀^{2π} p dφ = (1/π)∫₀^π p dφ, times 2π.
    2.0 * PI * sum / steps as f64
}

/// Reflection and transmission of a homogeneous layer (the same from either side) in the
/// flux representation.
struct Layer {
    r: Mat,
    t: Mat,
}

/// The quadrature and what one scattering does on it, the same for every thin layer of a
/// slab: `back` and `fwd` hold w_i·P(μi, μj) into the opposite and the same hemisphere, with
/// P renormalized per column j so that the discrete phase function scatters exactly what it
/// removes (Wiscombe 1976's remedy for peaked phase functions on few nodes).
struct Grid {
    mu: Vec<f64>,
    back: Mat,
    fwd: Mat,
}

fn grid(slab: &AdSlab, per_interval: usize) -> Grid {
    let (mu, w) = nodes(slab, per_interval);
    let n = mu.len();
    let (mut back, mut fwd) = (Mat::zeros(n), Mat::zeros(n));
    for j in 0..n {
        for i in 0..n {
            back.a[i * n + j] = w[i] * redistribution(mu[i], mu[j], false, slab.g);
            fwd.a[i * n + j] = w[i] * redistribution(mu[i], mu[j], true, slab.g);
        }
        let norm: f64 = (0..n).map(|i| back.at(i, j) + fwd.at(i, j)).sum();
        for i in 0..n {
            back.a[i * n + j] /= norm;
            fwd.a[i * n + j] /= norm;
        }
    }
    Grid { mu, back, fwd }
}

/// A layer of optical thickness `dtau` ≪ μ, by the infinitesimal generator (Prahl 1995,
/// section 5.4): single scattering to first order, exact attenuation of the direct beam.
/// Scattered flux into node i from the flux in node j is ω·Δτ/μj times the grid's w_i·P.
fn thin_layer(grid: &Grid, albedo: f64, dtau: f64) -> Layer {
    let n = grid.mu.len();
    let mut r = Mat::zeros(n);
    let mut t = Mat::zeros(n);
    for j in 0..n {
        let k = albedo * dtau / grid.mu[j];
        for i in 0..n {
            r.a[i * n + j] = k * grid.back.at(i, j);
            t.a[i * n + j] = k * grid.fwd.at(i, j);
        }
        t.a[j * n + j] += (-dtau / grid.mu[j]).exp();
    }
    Layer { r, t }
}

/// Two copies of a layer on top of each other (van de Hulst 1980, section 4.3):
/// R₂ = R + T(I − RR)⁻¹RT, T₂ = T(I − RR)⁻¹T.
fn double(l: &Layer) -> Layer {
    let gt = l.r.mul(&l.r).solve_one_minus(&l.t);
    Layer {
        r: l.r.add(&l.t.mul(&l.r).mul(&gt)),
        t: l.t.mul(&gt),
    }
}

/// The layer of optical thickness `tau` by doubling from 2⁻ᵏτ. A half-space is doubled until
/// its reflection stops changing.
fn slab_layer(grid: &Grid, albedo: f64, tau: f64, dtau_max: f64) -> Layer {
    if tau.is_infinite() {
        let mut layer = thin_layer(grid, albedo, dtau_max);
        for _ in 0..80 {
            let next = double(&layer);
            let change = next
                .r
                .a
                .iter()
                .zip(&layer.r.a)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            layer = next;
            if change < 1e-13 {
                break;
            }
        }
        return layer;
    }
    let k = (tau / dtau_max).log2().ceil().max(0.0) as i32;
    let mut layer = thin_layer(grid, albedo, tau / 2f64.powi(k));
    for _ in 0..k {
        layer = double(&layer);
    }
    layer
}

/// One homogeneous layer of a stack, in optical units.
#[derive(Clone, Copy, Debug)]
pub struct AdLayer {
    pub albedo: f64,
    /// σt·d (`f64::INFINITY` for a semi-infinite last layer).
    pub optical_thickness: f64,
    pub g: f64,
}

/// One solution at a given starting thickness: the layers between the two Fresnel
/// interfaces (index-matched to each other), combined by the adding equations (Prahl 1995,
/// section 5.5) from the bottom up.
fn solve(
    layers: &[AdLayer],
    eta_top: f64,
    eta_bottom: f64,
    grids: &[Grid],
    dtau_max: f64,
) -> AdResult {
    let mu = &grids[0].mu;
    let n = mu.len();
    let beam = n - 1;
    let f_top: Vec<f64> = mu.iter().map(|&m| fresnel_inside(m, eta_top)).collect();
    let f_bottom: Vec<f64> = mu.iter().map(|&m| fresnel_inside(m, eta_bottom)).collect();
    let r_top = Mat::diagonal(&f_top);
    // What lies below the current top, seen from above: its reflection, and the flux leaving
    // the bottom per unit down-going flux in each node. First the bottom interface alone.
    let mut r_below = Mat::diagonal(&f_bottom);
    let mut t_out: Vec<f64> = f_bottom.iter().map(|f| 1.0 - f).collect();
    for (l, grid) in layers.iter().zip(grids).rev() {
        let layer = slab_layer(grid, l.albedo, l.optical_thickness, dtau_max);
        // Down-going flux at the layer's bottom per unit entering its top, with every
        // reflection between the layer and what is below.
        let down = layer.r.mul(&r_below).solve_one_minus(&layer.t);
        let r_new = layer.r.add(&layer.t.mul(&r_below).mul(&down));
        t_out = (0..n)
            .map(|k| (0..n).map(|i| t_out[i] * down.at(i, k)).sum::<f64>())
            .collect();
        r_below = r_new;
    }
    // The beam enters through the top with 1 − F(1), then bounces between the top interface
    // and the rest: up-going flux u = (I − R_below R_top)⁻¹ R_below s.
    let specular = fresnel_inside(1.0, 1.0 / eta_top);
    let mut s = Mat::zeros(n);
    s.a[beam * n] = 1.0 - specular;
    let u = r_below.mul(&r_top).solve_one_minus(&r_below.mul(&s));
    let reflectance: f64 = (0..n).map(|i| (1.0 - f_top[i]) * u.at(i, 0)).sum();
    // Down-going flux at the top: the beam plus what the top interface reflects back.
    let d = s.add(&r_top.mul(&u));
    let transmittance: f64 = (0..n).map(|k| t_out[k] * d.at(k, 0)).sum();
    AdResult {
        specular,
        reflectance,
        transmittance,
    }
}

/// Total reflectance and transmittance of `slab` for a collimated beam at normal incidence.
pub fn normal_incidence(slab: &AdSlab, per_interval: usize) -> AdResult {
    let layer = AdLayer {
        albedo: slab.albedo,
        optical_thickness: slab.optical_thickness,
        g: slab.g,
    };
    stack_normal_incidence(&[layer], slab.eta_top, slab.eta_bottom, per_interval)
}

/// Total reflectance and transmittance of a stack of index-matched layers (top first) between
/// interfaces of relative index `eta_top` and `eta_bottom`, for a collimated beam at normal
/// incidence. The thin-layer start is first order in its thickness, so the result is
/// extrapolated from two starting thicknesses (Richardson): 2·x(Δτ/2) − x(Δτ).
pub fn stack_normal_incidence(
    layers: &[AdLayer],
    eta_top: f64,
    eta_bottom: f64,
    per_interval: usize,
) -> AdResult {
    let probe = AdSlab {
        albedo: 0.0,
        optical_thickness: 1.0,
        g: 0.0,
        eta_top,
        eta_bottom,
    };
    let grids: Vec<Grid> = layers
        .iter()
        .map(|l| grid(&AdSlab { g: l.g, ..probe }, per_interval))
        .collect();
    let mu_min = grids[0].mu.iter().copied().fold(1.0, f64::min);
    let dtau = 1e-4 * mu_min;
    let coarse = solve(layers, eta_top, eta_bottom, &grids, dtau);
    let fine = solve(layers, eta_top, eta_bottom, &grids, dtau / 2.0);
    AdResult {
        specular: fine.specular,
        reflectance: 2.0 * fine.reflectance - coarse.reflectance,
        transmittance: 2.0 * fine.transmittance - coarse.transmittance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::chandrasekhar::plane_albedo;

    fn slab(albedo: f64, tau: f64, g: f64, eta: f64) -> AdSlab {
        AdSlab {
            albedo,
            optical_thickness: tau,
            g,
            eta_top: eta,
            eta_bottom: eta,
        }
    }

    #[test]
    fn half_space_matches_chandrasekhar() {
        // Index-matched isotropic half-space: the exact plane albedo 1 − H(1)√(1 − ω).
        for omega in [0.5, 0.9, 0.99] {
            let ad = normal_incidence(&slab(omega, f64::INFINITY, 0.0, 1.0), 16);
            let exact = plane_albedo(omega, 1.0);
            assert!(
                (ad.reflectance - exact).abs() < 2e-5,
                "ω = {omega}: {} against {exact}",
                ad.reflectance
            );
            assert!(ad.transmittance.abs() < 1e-12);
        }
    }

    #[test]
    fn a_conservative_slab_conserves_energy_and_a_clear_one_transmits_by_beer() {
        for (g, eta) in [(0.0, 1.0), (0.8, 1.4), (-0.5, 1.33)] {
            let ad = normal_incidence(&slab(1.0, 2.0, g, eta), 12);
            let total = ad.specular + ad.reflectance + ad.transmittance;
            // What the extrapolation leaves of the first-order start: O(Δτ²) per layer.
            assert!((total - 1.0).abs() < 1e-7, "g = {g}, η = {eta}: {total}");
        }
        // No scattering, index-matched: only the beam, attenuated by e^{−τ}, here the thin
        // layer's exact e^{−Δτ} squared 2²⁴ times, each squaring doubling the rounding error.
        let ad = normal_incidence(&slab(0.0, 1.5, 0.0, 1.0), 8);
        assert!((ad.transmittance - (-1.5f64).exp()).abs() < 1e-8);
        assert!(ad.reflectance.abs() < 1e-15);
    }

    #[test]
    fn reproduces_published_slab_values() {
        // The MCML manual (Wang & Jacques 1992, "Monte Carlo Modeling of Light Transport in
        // Multi-layered Tissues in Standard C", chapter 6), Table 6.1: van de Hulst 1980's
        // index-matched slab, a = 0.9, τ = 2 (μa = 10, μs = 90 cm⁻¹, d = 0.02 cm), g = 0.75:
        // Rd = 0.09739, Tt = 0.66096; half a unit of their last digit is the tolerance.
        let v1 = normal_incidence(&slab(0.9, 2.0, 0.75, 1.0), 16);
        assert!((v1.reflectance - 0.09739).abs() < 5e-6 + 1e-5, "{v1:?}");
        assert!((v1.transmittance - 0.66096).abs() < 5e-6 + 1e-5, "{v1:?}");
        // Table 6.2: a semi-infinite medium, n = 1.5, a = 0.9, g = 0: total reflectance,
        // specular included, 0.2600 (Giovanelli 1955). Only four digits were published; with
        // 8 to 48 nodes this solution converges to 0.25992, so the bound is one unit of the
        // last digit.
        let v2 = normal_incidence(&slab(0.9, f64::INFINITY, 0.0, 1.5), 16);
        assert!(
            (v2.specular + v2.reflectance - 0.2600).abs() < 1e-4,
            "{v2:?}"
        );
    }

    #[test]
    fn a_slab_cut_into_layers_is_the_same_slab() {
        // Adding two halves (and a half-space under a slab of its own medium) must give what
        // doubling gives for the whole: two routes through the adding equations.
        let half = AdLayer {
            albedo: 0.95,
            optical_thickness: 1.0,
            g: 0.6,
        };
        let whole = normal_incidence(&slab(0.95, 2.0, 0.6, 1.4), 12);
        let cut = stack_normal_incidence(&[half, half], 1.4, 1.4, 12);
        assert!(
            (whole.reflectance - cut.reflectance).abs() < 1e-7,
            "{whole:?} {cut:?}"
        );
        assert!((whole.transmittance - cut.transmittance).abs() < 1e-7);
        let deep = AdLayer {
            optical_thickness: f64::INFINITY,
            ..half
        };
        let a = normal_incidence(&slab(0.95, f64::INFINITY, 0.6, 1.4), 12);
        let b = stack_normal_incidence(&[half, deep], 1.4, 1.0, 12);
        assert!((a.reflectance - b.reflectance).abs() < 1e-7, "{a:?} {b:?}");
    }

    #[test]
    fn converges_as_the_quadrature_grows() {
        // The answer must not depend on the discretization: doubling the nodes per interval
        // moves forward-scattering, mismatched results by less than 1e-4, a tenth of the
        // Monte Carlo error the walk is checked at.
        for (g, eta, tau) in [(0.9, 1.4, 4.0), (0.0, 1.5, 1.0)] {
            let a = normal_incidence(&slab(0.95, tau, g, eta), 16);
            let b = normal_incidence(&slab(0.95, tau, g, eta), 32);
            assert!(
                (a.reflectance - b.reflectance).abs() < 1e-4
                    && (a.transmittance - b.transmittance).abs() < 1e-4,
                "g = {g}: {a:?} against {b:?}"
            );
        }
    }
}
