//! A brute-force volumetric random walk in a plane-parallel medium (a slab, or a half-space
//! for an infinite thickness): a pencil beam enters at the origin at normal incidence through
//! a smooth Fresnel boundary, flies exponential free paths, scatters with the Henyey-Greenstein
//! phase function, reflects or leaves at each boundary by the exact Fresnel reflectance, and
//! is ended only by Russian roulette, which keeps its estimate unbiased however many bounces a
//! walk takes. It tallies total diffuse reflectance and transmittance and the radial exitance
//! histogram, the reference the diffusion profiles are measured against.

use crate::math::Sampler;
use crate::profile::boundary::fresnel_inside;
use glam::DVec3;

/// One colour channel of a slab, in mm⁻¹ and mm.
#[derive(Clone, Copy, Debug)]
pub struct SlabMedium {
    pub sigma_a: f64,
    pub sigma_s: f64,
    pub g: f64,
    /// Relative indices of the slab over the media above and below.
    pub eta_top: f64,
    pub eta_bottom: f64,
    /// `f64::INFINITY` for a half-space.
    pub thickness_mm: f64,
}

#[derive(Clone, Debug, Default)]
pub struct WalkTally {
    pub walks: u64,
    /// Sum of weights leaving through the top (after entering) and its square.
    pub reflected: f64,
    pub reflected_sq: f64,
    pub transmitted: f64,
    pub transmitted_sq: f64,
    /// The fraction reflected specularly at entry, 1 − T(1), not part of the walk.
    pub specular: f64,
    pub bounces: u64,
    pub longest_walk: u64,
    /// Walks cut at [`MAX_WALK_STEPS`] (their weight is lost: a bias of at most their share).
    pub truncated: u64,
    /// The part of `reflected` that scattered exactly once and left without an internal
    /// reflection after it: Jensen et al. 2001's single-scattering term.
    pub single_reflected: f64,
    /// Radial histogram of reflected weight, bins of `bin_mm`.
    pub radial: Vec<f64>,
    /// The part of `radial` that is `single_reflected`.
    pub radial_single: Vec<f64>,
    pub bin_mm: f64,
}

impl WalkTally {
    /// Total diffuse reflectance of the walks (relative to the incident beam) and its
    /// standard error.
    pub fn reflectance(&self) -> (f64, f64) {
        mean_and_error(self.reflected, self.reflected_sq, self.walks)
    }
    pub fn transmittance(&self) -> (f64, f64) {
        mean_and_error(self.transmitted, self.transmitted_sq, self.walks)
    }
    /// The once-scattered share of the reflectance, per incident beam.
    pub fn single_reflectance(&self) -> f64 {
        self.single_reflected / self.walks.max(1) as f64
    }
}

fn mean_and_error(sum: f64, sq: f64, n: u64) -> (f64, f64) {
    let n = n.max(1) as f64;
    let m = sum / n;
    (m, ((sq / n - m * m).max(0.0) / n).sqrt())
}

/// Samples cos θ of the Henyey-Greenstein phase function (Henyey & Greenstein 1941, by
/// inversion of its CDF; isotropic for g = 0).
pub fn sample_hg_cos(g: f64, u: f64) -> f64 {
    if g.abs() < 1e-4 {
        return 1.0 - 2.0 * u;
    }
    let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// Turns `dir` by polar angle acos(`cos`) and azimuth φ.
pub fn scatter(dir: DVec3, cos: f64, phi: f64) -> DVec3 {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let a = if dir.x.abs() > 0.9 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let u = dir.cross(a).normalize();
    let v = dir.cross(u);
    (dir * cos + (u * phi.cos() + v * phi.sin()) * sin).normalize()
}

/// One layer of a stack, in mm⁻¹ and mm (`f64::INFINITY` thick for a semi-infinite last
/// layer).
#[derive(Clone, Copy, Debug)]
pub struct StackLayer {
    pub sigma_a: f64,
    pub sigma_s: f64,
    pub g: f64,
    pub thickness_mm: f64,
}

/// Runs `walks` walks with their own random streams (`seed`), z downwards from the surface.
pub fn simulate(m: &SlabMedium, walks: u64, seed: u64, bin_mm: f64, bins: usize) -> WalkTally {
    let layer = StackLayer {
        sigma_a: m.sigma_a,
        sigma_s: m.sigma_s,
        g: m.g,
        thickness_mm: m.thickness_mm,
    };
    simulate_stack(&[layer], m.eta_top, m.eta_bottom, walks, seed, bin_mm, bins)
}

/// As `simulate`, but a walk that goes deeper or farther out than `extent_mm` ends there
/// (only what leaves within `extent_mm` of the entry point is tallied, and it rarely comes
/// back from beyond: the tally near the edge is low by what it would have brought), and one
/// that takes more than `max_steps` events is cut (counted in `truncated`).
pub fn simulate_within(
    m: &SlabMedium,
    walks: u64,
    seed: u64,
    (bin_mm, bins): (f64, usize),
    extent_mm: f64,
    max_steps: u64,
) -> WalkTally {
    let layer = StackLayer {
        sigma_a: m.sigma_a,
        sigma_s: m.sigma_s,
        g: m.g,
        thickness_mm: m.thickness_mm,
    };
    walk_stack(
        &[layer],
        (m.eta_top, m.eta_bottom),
        walks,
        seed,
        (bin_mm, bins),
        (extent_mm, max_steps),
    )
}

/// The walk through a stack of index-matched layers, top first, between boundaries of
/// relative index `eta_top` and `eta_bottom`. At an internal interface the flight stops and a
/// new one is drawn in the next layer: free paths are memoryless, so this is exact.
/// The most scattering events one planar walk takes. A walk's length has a heavy tail in
/// media that barely absorb (in a conservative half-space its mean is infinite), so every walk
/// needs a bound; 10⁷ events is 10⁴ times the mean length in an albedo-0.999999 medium.
pub const MAX_WALK_STEPS: u64 = 10_000_000;

pub fn simulate_stack(
    layers: &[StackLayer],
    eta_top: f64,
    eta_bottom: f64,
    walks: u64,
    seed: u64,
    bin_mm: f64,
    bins: usize,
) -> WalkTally {
    walk_stack(
        layers,
        (eta_top, eta_bottom),
        walks,
        seed,
        (bin_mm, bins),
        (f64::INFINITY, MAX_WALK_STEPS),
    )
}

fn walk_stack(
    layers: &[StackLayer],
    (eta_top, eta_bottom): (f64, f64),
    walks: u64,
    seed: u64,
    (bin_mm, bins): (f64, usize),
    (extent_mm, max_steps): (f64, u64),
) -> WalkTally {
    // Depth of each layer's top, and of the stack's bottom last.
    let mut tops = vec![0.0];
    for l in layers {
        tops.push(tops.last().copied().unwrap_or(0.0) + l.thickness_mm);
    }
    let thickness = tops[layers.len()];
    let t_in = 1.0 - fresnel_inside(1.0, 1.0 / eta_top);
    let mut tally = WalkTally {
        walks,
        specular: 1.0 - t_in,
        radial: vec![0.0; bins],
        radial_single: vec![0.0; bins],
        bin_mm,
        ..Default::default()
    };
    for w in 0..walks {
        let mut s = Sampler::for_pixel(seed, w);
        let mut rnd = || s.next_1d() as f64 + (s.next_1d() as f64) * (1.0 / 16_777_216.0);
        let mut pos = DVec3::ZERO;
        let mut dir = DVec3::new(0.0, 0.0, 1.0);
        let mut weight = t_in;
        let mut steps = 0u64;
        let mut k = 0usize;
        // Scattering events so far, and whether a boundary reflected the walk since the last.
        let mut scatterings = 0u32;
        let mut reflected_since = false;
        loop {
            steps += 1;
            if steps > max_steps {
                tally.truncated += 1;
                break;
            }
            let layer = &layers[k];
            let sigma_t = layer.sigma_a + layer.sigma_s;
            let t = if sigma_t > 0.0 {
                -(1.0 - rnd()).ln() / sigma_t
            } else if dir.z != 0.0 {
                f64::INFINITY
            } else {
                break; // parallel to the faces of a clear layer: it never leaves
            };
            let next = pos + dir * t;
            // The layer's faces: the flight may end on one of them first.
            let (top, bottom) = (tops[k], tops[k + 1]);
            let face = if next.z < top {
                Some((top, true))
            } else if next.z > bottom {
                Some((bottom, false))
            } else {
                None
            };
            if let Some((z, upwards)) = face {
                pos += dir * ((z - pos.z) / dir.z);
                pos.z = z;
                let outer = if upwards { k == 0 } else { z >= thickness };
                if !outer {
                    k = if upwards { k - 1 } else { k + 1 };
                    continue;
                }
                let cos = dir.z.abs();
                let eta = if upwards { eta_top } else { eta_bottom };
                if rnd() < fresnel_inside(cos, eta) {
                    dir.z = -dir.z; // internal reflection
                    reflected_since = true;
                    continue;
                }
                if upwards {
                    let single = scatterings == 1 && !reflected_since;
                    if single {
                        tally.single_reflected += weight;
                    }
                    tally.reflected += weight;
                    tally.reflected_sq += weight * weight;
                    let r = (pos.x * pos.x + pos.y * pos.y).sqrt();
                    let bin = (r / bin_mm) as usize;
                    if bin < bins {
                        tally.radial[bin] += weight;
                        if single {
                            tally.radial_single[bin] += weight;
                        }
                    }
                } else {
                    tally.transmitted += weight;
                    tally.transmitted_sq += weight * weight;
                }
                break;
            }
            pos = next;
            if pos.z > extent_mm || pos.x.abs() > extent_mm || pos.y.abs() > extent_mm {
                break;
            }
            weight *= layer.sigma_s / sigma_t;
            scatterings = scatterings.saturating_add(1);
            reflected_since = false;
            // Russian roulette below 1/10 of the entering weight: survivors are reweighted, so
            // the expectation is unchanged however long the walk.
            if weight < 0.1 * t_in {
                let q = weight / (0.1 * t_in);
                if rnd() >= q {
                    break;
                }
                weight /= q;
            }
            dir = scatter(
                dir,
                sample_hg_cos(layer.g, rnd()),
                2.0 * std::f64::consts::PI * rnd(),
            );
        }
        tally.bounces += steps;
        tally.longest_walk = tally.longest_walk.max(steps);
    }
    tally
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hg_sampling_has_mean_cosine_g() {
        for g in [0.0, 0.5, -0.7, 0.99] {
            let n = 200_000;
            let mean: f64 = (0..n)
                .map(|i| sample_hg_cos(g, (i as f64 + 0.5) / n as f64))
                .sum::<f64>()
                / n as f64;
            assert!((mean - g).abs() < 2e-3, "g = {g}: {mean}");
        }
    }

    #[test]
    fn hg_sampling_follows_the_phase_function() {
        // The shared chi-square harness over cos θ in [−1, 1]: the sampled cosine's density is
        // 2π p(cos θ), p the normalized Henyey-Greenstein phase function.
        let gs = [0.0, 0.5, -0.5, 0.99, -0.99];
        let alpha = crate::stats::sidak_alpha(0.01, gs.len());
        for g in gs {
            let outcome = crate::stats::chi2_interval(
                |rng| Some(sample_hg_cos(g, rng.next_1d() as f64)),
                |mu| 2.0 * std::f64::consts::PI * crate::profile::single::henyey_greenstein(mu, g),
                -1.0,
                1.0,
                200_000,
                200,
                7,
            );
            assert!(outcome.passes(alpha), "g = {g}: {outcome:?}");
        }
    }
}
