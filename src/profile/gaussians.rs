//! A sum of Gaussians, R(r) = Σ wᵢ e^{−r²/2vᵢ}/(2πvᵢ): the skin fit of d'Eon & Luebke 2007
//! ("Advanced Techniques for Realistic Real-Time Skin Rendering", GPU Gems 3, ch. 14,
//! table 14-1), for comparison with the multilayer model. Each Gaussian integrates to its
//! weight.

use std::f64::consts::PI;

#[derive(Clone, Debug)]
pub struct GaussianSum {
    pub variances_mm2: Vec<f64>,
    pub weights: Vec<f64>,
}

impl GaussianSum {
    pub fn reflectance(&self, r_mm: f64) -> f64 {
        self.variances_mm2
            .iter()
            .zip(&self.weights)
            .map(|(v, w)| w * (-r_mm * r_mm / (2.0 * v)).exp() / (2.0 * PI * v))
            .sum()
    }
    pub fn total(&self) -> f64 {
        self.weights.iter().sum()
    }
    pub fn smallest_sigma_mm(&self) -> f64 {
        self.variances_mm2
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }
}

/// A non-negative sum of Gaussians of fixed variances fitted to a radial profile (what
/// texture-space diffusion blurs with: d'Eon, Luebke & Enderton 2007 fit skin this way), and how
/// far it is from the profile.
#[derive(Clone, Debug)]
pub struct GaussianFit {
    pub sum: GaussianSum,
    /// √(∫(R − G)² r² dr / ∫R² r² dr): the relative L2 error of the radial density 2πr·R
    /// (where the energy lands; R itself may have an integrable 1/r peak, as normalized
    /// diffusion has, that no Gaussian follows and that would dominate a plain L2 norm).
    pub relative_error: f64,
    /// (Σwᵢ − ∫2πrR)/∫2πrR: the fit's error in total reflectance.
    pub total_error: f64,
}

/// Ratio between consecutive variances of the fixed set: 3, close to the spacing of d'Eon &
/// Luebke's skin fit (their table 14-1 has ratios of 2.6 to 7.6).
pub const VARIANCE_RATIO: f64 = 3.0;

/// Variances from r_lo²/64 to r_hi²/2 in ratios of [`VARIANCE_RATIO`], r_lo the smallest radius
/// holding 2% of a table's energy and r_hi the largest holding 99.5%.
fn variance_set(tables: &[&super::RadialTable]) -> Vec<f64> {
    let lo = tables
        .iter()
        .map(|t| t.radius_for_fraction(0.02))
        .fold(f64::INFINITY, f64::min);
    let hi = tables
        .iter()
        .map(|t| t.radius_for_fraction(0.995))
        .fold(0.0, f64::max);
    let (v_min, v_max) = ((lo * lo / 64.0).max(1e-12), (hi * hi / 2.0).max(1e-12));
    let count = (((v_max / v_min).ln() / VARIANCE_RATIO.ln()).ceil() as usize + 1).clamp(1, 24);
    (0..count)
        .map(|k| v_min * VARIANCE_RATIO.powi(k as i32))
        .collect()
}

impl GaussianSum {
    /// Fits a tabulated profile (its [`super::RadialTable`]'s nodes, dense near 0) with
    /// non-negative weights on variances from r_lo²/64 to r_hi²/2 in ratios of
    /// [`VARIANCE_RATIO`], r_lo and r_hi the radii holding 2% and 99.5% of its energy.
    pub fn fit(table: &super::RadialTable) -> GaussianFit {
        let variances = variance_set(&[table]);
        Self::fit_variances(&table.radii_mm, &table.values, &variances)
    }

    /// One fit per channel on one shared set of variances (spanning every channel's range),
    /// so that texture-space diffusion blurs each Gaussian once for all three channels
    /// (d'Eon, Luebke & Enderton 2007 fit skin's RGB profiles on shared variances too).
    /// `scales` multiply each channel's tabulated values (a profile's reflectance scale).
    pub fn fit_shared(tables: [&super::RadialTable; 3], scales: [f64; 3]) -> [GaussianFit; 3] {
        let variances = variance_set(&tables);
        [0, 1, 2].map(|c| {
            let values: Vec<f64> = tables[c].values.iter().map(|v| v * scales[c]).collect();
            Self::fit_variances(&tables[c].radii_mm, &values, &variances)
        })
    }

    /// The non-negative least-squares fit of the radial density 2πr·R (weight r²·dr) of
    /// `values` at `radii_mm` with Gaussians of `variances_mm2` (Lawson & Hanson's NNLS).
    pub fn fit_variances(radii_mm: &[f64], values: &[f64], variances_mm2: &[f64]) -> GaussianFit {
        let n = variances_mm2.len();
        let nodes = radii_mm.len();
        // Trapezoid weights of ∫ · dr at the nodes.
        let dr = |i: usize| {
            let left = if i > 0 {
                radii_mm[i] - radii_mm[i - 1]
            } else {
                0.0
            };
            let right = if i + 1 < nodes {
                radii_mm[i + 1] - radii_mm[i]
            } else {
                0.0
            };
            0.5 * (left + right)
        };
        let weight = |i: usize| dr(i) * radii_mm[i] * radii_mm[i];
        let g = |k: usize, r: f64| {
            let v = variances_mm2[k];
            (-r * r / (2.0 * v)).exp() / (2.0 * PI * v)
        };
        let mut gram = vec![0.0; n * n];
        let mut atb = vec![0.0; n];
        let (mut norm, mut total) = (0.0, 0.0);
        for i in 0..nodes {
            let (r, w) = (radii_mm[i], weight(i));
            let gi: Vec<f64> = (0..n).map(|k| g(k, r)).collect();
            for a in 0..n {
                atb[a] += w * gi[a] * values[i];
                for b in 0..n {
                    gram[a * n + b] += w * gi[a] * gi[b];
                }
            }
            norm += w * values[i] * values[i];
            total += 2.0 * PI * dr(i) * r * values[i];
        }
        // The total as one more equation, weighted so that a 1% error in it costs as much as
        // a 10% error of the density: a sum of Gaussians that must carry the profile's energy
        // (texture-space diffusion's, whose total is the object's reflectance) keeps it, and
        // profiles the variances fit well are unchanged.
        if total > 0.0 && norm > 0.0 {
            let lambda2 = 100.0 * norm / (total * total);
            for a in 0..n {
                atb[a] += lambda2 * total;
                for b in 0..n {
                    gram[a * n + b] += lambda2;
                }
            }
        }
        let weights = crate::math::nnls(&gram, &atb);
        let sum = GaussianSum {
            variances_mm2: variances_mm2.to_vec(),
            weights,
        };
        let residual: f64 = (0..nodes)
            .map(|i| weight(i) * (sum.reflectance(radii_mm[i]) - values[i]).powi(2))
            .sum();
        GaussianFit {
            relative_error: (residual / norm.max(1e-300)).sqrt(),
            total_error: if total > 0.0 {
                sum.total() / total - 1.0
            } else {
                0.0
            },
            sum,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ModelKind, ProfileSpec, presets};

    #[test]
    fn a_sum_of_gaussians_on_the_fixed_variances_is_recovered() {
        let variances = [0.01, 0.03, 0.09, 0.27, 0.81, 2.43];
        let truth = GaussianSum {
            variances_mm2: variances.to_vec(),
            weights: vec![0.2, 0.0, 0.3, 0.1, 0.0, 0.15],
        };
        let radii: Vec<f64> = (0..2000)
            .map(|i| 8.0 * (i as f64 / 1999.0).powi(2))
            .collect();
        let values: Vec<f64> = radii.iter().map(|&r| truth.reflectance(r)).collect();
        let fit = GaussianSum::fit_variances(&radii, &values, &variances);
        for (w, t) in fit.sum.weights.iter().zip(&truth.weights) {
            assert!((w - t).abs() < 1e-6, "{:?}", fit.sum.weights);
        }
        assert!(
            fit.relative_error < 1e-6 && fit.total_error.abs() < 1e-4,
            "{fit:?}"
        );
    }

    #[test]
    fn shared_variances_keep_each_channels_total_within_a_percent() {
        // Texture-space diffusion's requirement: ∫2πr G dr = Rd within 1% per channel, with
        // the fit error reported. Measured: marble's dipole shares 14 variances, totals within
        // 0.1%, densities within 0.5%.
        for kind in [
            ModelKind::Dipole,
            ModelKind::BetterDipole,
            ModelKind::Burley,
        ] {
            let spec = ProfileSpec::homogeneous(presets::jensen_2001()["marble"].coefficients());
            let profile = spec.build(kind).unwrap();
            let ch = &profile.channels;
            let fits =
                GaussianSum::fit_shared([&ch[0].table, &ch[1].table, &ch[2].table], [1.0; 3]);
            for (c, fit) in fits.iter().enumerate() {
                assert_eq!(fit.sum.variances_mm2, fits[0].sum.variances_mm2);
                let rd = ch[c].total_reflectance();
                assert!(
                    (fit.sum.total() / rd - 1.0).abs() < 0.01,
                    "{kind:?} channel {c}: {} vs {rd}",
                    fit.sum.total()
                );
                let bound = if kind == ModelKind::Burley {
                    0.05
                } else {
                    0.01
                };
                assert!(
                    fit.relative_error < bound,
                    "{kind:?} {c}: {}",
                    fit.relative_error
                );
            }
        }
    }

    #[test]
    fn diffusion_profiles_are_fitted_within_a_few_percent() {
        // The dipole, better dipole and normalized diffusion of marble and skin1, per channel,
        // with 11 to 15 Gaussians. Measured: the dipoles 0.1-0.4% (radial density, L2) and
        // their totals within 0.06%; normalized diffusion 3.5%, its total within 0.07%: its
        // radial density is A/2d at r = 0, where every Gaussian's is 0.
        for material in ["marble", "skin1"] {
            let spec = ProfileSpec::homogeneous(presets::jensen_2001()[material].coefficients());
            for kind in [
                ModelKind::Dipole,
                ModelKind::BetterDipole,
                ModelKind::Burley,
            ] {
                let profile = spec.build(kind).unwrap();
                for ch in &profile.channels {
                    let fit = GaussianSum::fit(&ch.table);
                    assert!(fit.sum.weights.iter().all(|w| *w >= 0.0));
                    let bound = if kind == ModelKind::Burley {
                        0.05
                    } else {
                        0.01
                    };
                    assert!(
                        fit.relative_error < bound && fit.total_error.abs() < 2e-3,
                        "{material} {kind:?}: {:.4} {:.4}",
                        fit.relative_error,
                        fit.total_error
                    );
                }
            }
        }
    }
}
