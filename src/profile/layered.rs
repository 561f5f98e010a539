//! Multilayered media after Donner & Jensen 2005, section 4: each slab's multipole profiles
//! are taken to frequency space, where convolution is a product, and combined by adding
//! layers: R12 = R1 + T1·R2·T1/(1 − R2·R1), T12 = T1·T2/(1 − R2·R1) (their eqs. 15-16, with a
//! layer's reflectance from below taken equal to that from above, as they do). The result is
//! transformed back once, at set-up, onto a radial table.
//!
//! Limitation, measured: a layer's boundaries enter only through its own diffusion boundary
//! condition, so light that crosses a nearly clear layer unscattered does not see that layer's
//! internal Fresnel reflection. A clear coat over a diffuse base therefore reflects more than
//! the bare base: 0.2 mm of varnish (σs′ = 0.2, σa = 0.05 mm⁻¹, η = 1.5) over wood
//! (σs′ = 8, σa = 0.3) gives R = 0.56 against 0.41 for the bare wood. Stacks of diffusing
//! layers (skin) are what the method is for.

use super::Coefficients;
use super::boundary::FdrMethod;
use super::hankel;
use super::multipole::Multipole;

/// One slab of a stack: coefficients (with its absolute index of refraction in `eta`) and
/// its thickness; `f64::INFINITY` makes the last layer semi-infinite.
#[derive(Clone, Copy, Debug)]
pub struct Layer {
    pub coefficients: Coefficients,
    pub thickness_mm: f64,
}

#[derive(Clone, Debug)]
pub struct Layered {
    pub layers: Vec<Layer>,
    pub total_reflectance: f64,
    /// Diffuse transmittance (the table's); the unscattered part is separate.
    pub total_transmittance: f64,
    /// Light crossing the whole stack without interacting (a delta at r = 0).
    pub unscattered_transmittance: f64,
    radii: Vec<f64>,
    r_values: Vec<f64>,
    t_values: Vec<f64>,
    length_scale: f64,
}

/// Radial nodes of the layered table.
const NODES: usize = 256;
/// Panels of the inverse Hankel quadrature at most (8 Gauss nodes each).
const MAX_PANELS: f64 = 4096.0;

impl Layered {
    /// `eta_above` and `eta_below`: absolute indices outside the stack (1 for air).
    pub fn new(layers: &[Layer], eta_above: f64, eta_below: f64, fdr: FdrMethod) -> Layered {
        // Zero-thickness layers are no layers: they reflect nothing and transmit everything.
        let layers: Vec<Layer> = layers
            .iter()
            .copied()
            .filter(|l| l.thickness_mm > 0.0)
            .collect();
        let n = layers.len();
        let multipoles: Vec<Multipole> = (0..n)
            .map(|i| {
                let c = layers[i].coefficients;
                let above = if i == 0 {
                    eta_above
                } else {
                    layers[i - 1].coefficients.eta
                };
                let below = if i + 1 == n {
                    eta_below
                } else {
                    layers[i + 1].coefficients.eta
                };
                // A semi-infinite layer is a slab so thick (10⁴ mean free paths) that its
                // transmittance is below any tolerance.
                let d = if layers[i].thickness_mm.is_finite() {
                    layers[i].thickness_mm
                } else {
                    1e4 * c.mean_free_path_mm()
                };
                Multipole::new(&c, d, c.eta / above, c.eta / below, fdr)
            })
            .collect();
        // A layer's transmittance in frequency space is its diffuse part plus its unscattered
        // part, whose transform is the constant e^{−σt′d} (a delta at r = 0).
        let combine = |k: f64| -> (f64, f64) {
            let (mut r, mut t) = (0.0, 1.0);
            for (i, m) in multipoles.iter().enumerate() {
                let (r2, t2) = m.transforms(k);
                let t2 = t2 + m.unscattered_transmittance;
                if i == 0 {
                    (r, t) = (r2, t2);
                } else {
                    let denom = 1.0 - r2 * r;
                    (r, t) = (r + t * r2 * t / denom, t * t2 / denom);
                }
            }
            (r, t)
        };
        // What crosses every layer unscattered stays a delta; the tables hold the rest.
        let unscattered: f64 = multipoles
            .iter()
            .map(|m| m.unscattered_transmittance)
            .product();
        let (total_r, total_t) = if n == 0 { (0.0, 0.0) } else { combine(0.0) };
        let total_t = (total_t - unscattered).max(0.0);
        // The smallest source depth sets how fast the transforms decay (e^{−z k}); the
        // slowest σtr sets the profile's extent.
        let z_min = multipoles
            .iter()
            .map(|m| m.length_scale_mm())
            .fold(f64::INFINITY, f64::min)
            .min(1e3);
        let extent = multipoles
            .iter()
            .map(|m| {
                if m.sigma_tr > 0.0 {
                    12.0 / m.sigma_tr
                } else {
                    1e3 * m.mean_free_path
                }
            })
            .fold(0.0f64, f64::max)
            .max(20.0 * z_min)
            .min(1e4 * z_min);
        let scale = 0.05 * z_min;
        let h = ((extent / scale) + 1.0).ln() / (NODES - 1) as f64;
        let radii: Vec<f64> = (0..NODES)
            .map(|i| scale * ((i as f64 * h).exp() - 1.0))
            .collect();
        let (r_values, t_values) = if n == 0 {
            (vec![0.0; NODES], vec![0.0; NODES])
        } else {
            // The top layer's own reflectance has the slowest-decaying transform (its source is
            // the shallowest); it is subtracted in frequency space and added back in closed
            // form, so the numerical inverse only sees what the layers below add.
            let top = &multipoles[0];
            let remainder = |k: f64| {
                let (r, t) = combine(k);
                (
                    r - if n > 1 { top.transforms(k).0 } else { 0.0 },
                    t - unscattered,
                )
            };
            // Integrate until the remainders have decayed below 1e-12 of the totals over
            // several panels, or to 25/z of the shallowest source.
            let panel = std::f64::consts::PI / extent;
            let cap = 25.0 / z_min;
            let reference = (total_r.abs() + total_t.abs()).max(1e-300);
            let mut k_max = panel;
            let mut quiet = 0;
            while k_max < cap {
                let (r, t) = remainder(k_max);
                if (r.abs() + t.abs()) * k_max.max(1.0) < 1e-12 * reference {
                    quiet += 1;
                    if quiet >= 4 {
                        break;
                    }
                } else {
                    quiet = 0;
                }
                k_max += 8.0 * panel;
            }
            // At most MAX_PANELS panels: the remainder's high frequencies come from layers
            // below the first, which that layer's thickness already blurs, and without a cap
            // a stack whose remainder never falls quiet (a duplicated thin layer) costs
            // 10⁵ panels × 256 radii of Bessel functions, 20 s of set-up.
            let (k, w) = hankel::frequency_nodes(k_max.min(cap).min(MAX_PANELS * panel), panel);
            let (rh, th): (Vec<f64>, Vec<f64>) = k.iter().map(|&kk| remainder(kk)).unzip();
            let rv = hankel::inverse(&rh, &k, &w, &radii)
                .into_iter()
                .zip(&radii)
                .map(|(v, &r)| {
                    (v + if n > 1 {
                        top.reflectance_unclamped(r)
                    } else {
                        0.0
                    })
                    .max(0.0)
                })
                .collect();
            // A stack on a semi-infinite base transmits nothing: no transform to invert.
            let tv = if total_t > 1e-12 {
                hankel::inverse(&th, &k, &w, &radii)
                    .into_iter()
                    .map(|v| v.max(0.0))
                    .collect()
            } else {
                vec![0.0; NODES]
            };
            (rv, tv)
        };
        Layered {
            layers,
            total_reflectance: total_r,
            total_transmittance: total_t,
            unscattered_transmittance: unscattered,
            radii,
            r_values,
            t_values,
            length_scale: z_min,
        }
    }

    pub fn length_scale_mm(&self) -> f64 {
        self.length_scale
    }

    fn interpolate(&self, values: &[f64], r: f64) -> f64 {
        if !(r >= 0.0) || r >= *self.radii.last().unwrap() {
            return 0.0;
        }
        let i = self.radii.partition_point(|&x| x <= r).clamp(1, NODES - 1);
        let (r0, r1) = (self.radii[i - 1], self.radii[i]);
        let t = (r - r0) / (r1 - r0);
        let (a, b) = (values[i - 1], values[i]);
        // Log-linear between positive nodes: exact for an exponential tail.
        if a > 0.0 && b > 0.0 {
            a * (b / a).powf(t)
        } else {
            a + t * (b - a)
        }
    }

    pub fn reflectance(&self, r_mm: f64) -> f64 {
        self.interpolate(&self.r_values, r_mm)
    }
    pub fn transmittance(&self, r_mm: f64) -> f64 {
        self.interpolate(&self.t_values, r_mm)
    }
    pub fn total_reflectance(&self) -> f64 {
        self.total_reflectance
    }
    pub fn total_transmittance(&self) -> f64 {
        self.total_transmittance
    }
}
