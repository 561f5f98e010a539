//! What light crossing a thin part of an object towards a light transmits: the depth-map
//! term's slab transmittance (`super::build`).

/// What light crossing a thin part of the object crosses, per channel: the bulk medium over
/// the path's length, and for a layer stack its coats (every layer but the thickest, which is
/// the bulk: a coat of paint, an epidermis) on both sides of it, where the light enters and
/// where it leaves.
#[derive(Clone, Debug)]
pub(super) struct Transit {
    coats: Vec<(crate::profile::Coefficients, f64)>,
    bulk: crate::profile::Coefficients,
}

impl Transit {
    pub(super) fn of(ss: &crate::bssrdf::Subsurface) -> Option<[Transit; 3]> {
        if let Some(c) = ss.medium_per_mm {
            return Some(c.map(|bulk| Transit {
                coats: Vec::new(),
                bulk,
            }));
        }
        let one = |c: usize| match &ss.profile.channels[c].model {
            crate::profile::Model::Layered(m) => {
                let bulk = m
                    .layers
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.thickness_mm.total_cmp(&b.1.thickness_mm))?
                    .0;
                Some(Transit {
                    coats: m.layers[..bulk]
                        .iter()
                        .map(|l| (l.coefficients, l.thickness_mm))
                        .collect(),
                    bulk: m.layers[bulk].coefficients,
                })
            }
            _ => None,
        };
        Some([one(0)?, one(1)?, one(2)?])
    }

    /// Total transmittance of coats, bulk of `d_mm`, coats in reverse: each slab's multipole
    /// totals (the boundary's index outside, matched inside), combined by adding layers at
    /// zero frequency, T₁₂ = T₁T₂/(1 − R₁R₂), R₁₂ = R₁ + T₁²R₂/(1 − R₁R₂) (Donner & Jensen
    /// 2005, eqs. 15-16).
    fn total_transmittance(&self, d_mm: f64, eta: f64) -> f64 {
        let fdr = crate::profile::boundary::FdrMethod::EganHilgeman;
        let mut slabs: Vec<(crate::profile::Coefficients, f64)> = self.coats.clone();
        slabs.push((self.bulk, d_mm));
        slabs.extend(self.coats.iter().rev().copied());
        let last = slabs.len() - 1;
        let (mut r, mut t) = (0.0, 1.0);
        for (i, (c, thickness)) in slabs.iter().enumerate() {
            let above = if i == 0 { eta } else { 1.0 };
            let below = if i == last { eta } else { 1.0 };
            let m = crate::profile::multipole::Multipole::new(c, *thickness, above, below, fdr);
            let (r2, t2) = (m.total_reflectance(), m.total_transmittance());
            let denominator = 1.0 - r * r2;
            (r, t) = (r + t * t * r2 / denominator, t * t2 / denominator);
        }
        t
    }
}

/// The light a slab of thickness d transmits of what enters it, ∫T(r)2πr dr: the multipole of
/// Donner & Jensen 2005 (their eq. 12 integrated in closed form) for the medium with the
/// boundary's index on both sides, tabulated at 128 thicknesses log-spaced from 1% of a mean
/// free path to 30 diffusion lengths (beyond, nothing crosses), its logarithm interpolated
/// linearly in d (T falls as e^{−σtr·d}). The depth-map term reads the thickness along the light's
/// direction as such a slab's: what a half-space profile's tail cannot say (it undercounts a
/// 1 mm leaf several times).
pub(super) struct SlabTransmittance {
    log_d: [f64; 2],
    log_t: Vec<[f64; 3]>,
}

impl SlabTransmittance {
    const NODES: usize = 128;

    pub(super) fn new(transit: &[Transit; 3], eta: f64) -> SlabTransmittance {
        let mfp = transit
            .iter()
            .map(|t| 1.0 / t.bulk.sigma_t_prime())
            .fold(f64::INFINITY, f64::min);
        let length = transit
            .iter()
            .map(|t| 1.0 / t.bulk.sigma_tr())
            .fold(0.0, f64::max);
        let log_d = [(0.01 * mfp).ln(), (30.0 * length.max(mfp)).ln()];
        let log_t = (0..Self::NODES)
            .map(|k| {
                let d =
                    (log_d[0] + (log_d[1] - log_d[0]) * k as f64 / (Self::NODES - 1) as f64).exp();
                [0, 1, 2].map(|ch| transit[ch].total_transmittance(d, eta).max(1e-300).ln())
            })
            .collect();
        SlabTransmittance { log_d, log_t }
    }

    pub(super) fn at(&self, d_mm: f64) -> [f64; 3] {
        let x = (d_mm.max(1e-12).ln() - self.log_d[0]) / (self.log_d[1] - self.log_d[0])
            * (Self::NODES - 1) as f64;
        if x >= (Self::NODES - 1) as f64 {
            return [0.0; 3];
        }
        let i = (x.max(0.0) as usize).min(Self::NODES - 2);
        // Linear in d within the interval: ln T is close to linear in d (an exponential
        // decay), not in ln d.
        let node = |k: usize| {
            (self.log_d[0] + (self.log_d[1] - self.log_d[0]) * k as f64 / (Self::NODES - 1) as f64)
                .exp()
        };
        let (d0, d1) = (node(i), node(i + 1));
        let f = ((d_mm - d0) / (d1 - d0)).clamp(0.0, 1.0);
        [0, 1, 2].map(|c| (self.log_t[i][c] * (1.0 - f) + self.log_t[i + 1][c] * f).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coated_slab_transmits_less_than_its_bulk() {
        // Adding a dense white coat on both sides lowers the transmittance. (Not monotonically
        // in the coat's thickness: a multipole of 1.5 mean free paths loses 22% of the light
        // that diffusion cannot follow, a thicker one less.)
        let bulk = crate::profile::Coefficients::from_reduced(0.01, 0.5, 0.0, 1.5);
        let paint = crate::profile::Coefficients::from_reduced(0.004, 30.0, 0.0, 1.5);
        let t = |coats: Vec<(crate::profile::Coefficients, f64)>| {
            Transit { coats, bulk }.total_transmittance(10.0, 1.5)
        };
        let bare = t(Vec::new());
        assert!(
            t(vec![(paint, 0.05)]) < 0.8 * bare,
            "{} vs {bare}",
            t(vec![(paint, 0.05)])
        );
    }

    #[test]
    fn the_slab_table_interpolates_the_multipole_within_two_thousandths() {
        let c =
            [0.01, 0.1, 0.5].map(|a| crate::profile::Coefficients::from_reduced(a, 2.0, 0.0, 1.3));
        let table = SlabTransmittance::new(
            &c.map(|bulk| Transit {
                coats: Vec::new(),
                bulk,
            }),
            1.3,
        );
        for d in [0.07, 0.55, 1.3, 4.1] {
            for ch in 0..3 {
                let direct = crate::profile::multipole::Multipole::new(
                    &c[ch],
                    d,
                    1.3,
                    1.3,
                    crate::profile::boundary::FdrMethod::EganHilgeman,
                )
                .total_transmittance();
                let got = table.at(d)[ch];
                assert!(
                    (got - direct).abs() <= 2e-3 * direct + 1e-9,
                    "d {d} channel {ch}: {got} vs {direct}"
                );
            }
        }
    }
}
