//! Profiles that vary over a surface: one set-up table per material, from which the profile
//! at any point of a textured medium is read in O(1).
//!
//! A half-space profile of a homogeneous medium scales with its reduced extinction: with
//! k = 1/σt′ (mm), R(r) = R̂(r/k)/k², where R̂ is the profile of the same reduced albedo α′ at
//! σt′ = 1 (all coefficients scale together at fixed α′, g and η). So the dipoles need one
//! table per α′, as pbrt-v4's BSSRDFTable has (Christensen & Burley 2015 and pbrt-v4 section
//! 11.4 tabulate over albedo the same way): rows at α′ᵢ = (1 − e^{−8i/(n−1)})/(1 − e^{−8}),
//! dense near 1 where profiles change fastest, and the profile between two rows is their
//! linear blend, whose total is the blend of their totals. Normalized diffusion needs no rows:
//! its shape at d = 1 is fixed, and R(r) = A·R̂₁(r/d)/d² in closed form (Christensen & Burley
//! 2015, eq. 3).
//!
//! Sampling stays exact: a blend is a two-component mixture, so a radius is drawn from one
//! row (chosen by its weight) and its density is the weighted sum of the rows' densities.

use super::boundary::{FdrMethod, boundary_a};
use super::burley::{Burley, BurleyFit};
use super::dipole::dipole_rd;
use super::{ChannelProfile, Coefficients, Model, ModelKind};
use crate::bssrdf::CAPTURED_FRACTION;

/// Rows of the dipole tables.
pub const FAMILY_ROWS: usize = 100;
/// Nodes of the Rd(α′) inversion table.
const INVERSION_NODES: usize = 8192;

/// The α′ of row (or node) `i` of `n`.
fn albedo_node(i: usize, n: usize) -> f64 {
    (1.0 - (-8.0 * i as f64 / (n - 1) as f64).exp()) / (1.0 - (-8.0f64).exp())
}

/// The fractional index of α′ on that grid.
fn albedo_position(albedo: f64, n: usize) -> f64 {
    let a = albedo.clamp(0.0, 1.0);
    -((n - 1) as f64 / 8.0) * (1.0 - a * (1.0 - (-8.0f64).exp())).ln()
}

/// The classical dipole's total Rd(α′) (Jensen et al. 2001, eq. 6) inverted once into a table
/// uniform in Rd, so a texel's reflectance becomes a reduced albedo in O(1), as
/// `coefficients_from_reflectance` (bisection) does for untextured materials.
#[derive(Clone, Debug)]
pub struct RdInversion {
    /// α′ at Rd = i·max_rd/(n − 1).
    albedo: Vec<f64>,
    max_rd: f64,
}

impl RdInversion {
    pub fn new(eta: f64) -> RdInversion {
        let a = boundary_a(eta, FdrMethod::EganHilgeman);
        let max_rd = dipole_rd(1.0, a);
        let albedo = (0..INVERSION_NODES)
            .map(|i| {
                let rd = max_rd * i as f64 / (INVERSION_NODES - 1) as f64;
                super::dipole::albedo_prime_for_rd(rd.min(max_rd), a).unwrap_or(1.0)
            })
            .collect();
        RdInversion { albedo, max_rd }
    }

    /// The largest Rd diffusion reflects at this η (at α′ = 1).
    pub fn max_rd(&self) -> f64 {
        self.max_rd
    }

    /// α′ with Rd(α′) = `rd`, linear between nodes.
    #[inline]
    pub fn albedo_prime(&self, rd: f64) -> f64 {
        let x = (rd / self.max_rd).clamp(0.0, 1.0) * (INVERSION_NODES - 1) as f64;
        let i = (x as usize).min(INVERSION_NODES - 2);
        let t = x - i as f64;
        self.albedo[i] + t * (self.albedo[i + 1] - self.albedo[i])
    }
}

/// A row: one profile at σt′ = 1 (or, for normalized diffusion, at d = 1 and A = 1), with the
/// radius that holds the captured fraction of its energy.
#[derive(Clone, Debug)]
struct Row {
    profile: ChannelProfile,
    r_max: f64,
}

#[derive(Clone, Debug)]
enum Shape {
    /// Dipole or better dipole: rows over α′.
    Rows,
    /// Normalized diffusion with its fit of s to A.
    Burley(BurleyFit),
}

/// The set-up tables of one textured material's profiles.
#[derive(Clone, Debug)]
pub struct ProfileFamily {
    shape: Shape,
    rows: Vec<Row>,
    pub inversion: RdInversion,
    g: f64,
    a_boundary: f64,
}

/// The profile of one channel at one point: rows `row` blended by `t`, at length scale
/// `k_mm`, times `amplitude`.
#[derive(Clone, Copy, Debug)]
pub struct LocalChannel {
    row: [u16; 2],
    t: f64,
    k_mm: f64,
    amplitude: f64,
}

impl ProfileFamily {
    /// The family of `model` for a medium of mean cosine `g` under a boundary of index `eta`;
    /// only the half-space models of homogeneous media scale this way.
    pub fn new(model: ModelKind, g: f64, eta: f64) -> Result<ProfileFamily, String> {
        let row = |m: Model| {
            let profile = ChannelProfile::new(m);
            let r_max = profile.r_max(CAPTURED_FRACTION);
            Row { profile, r_max }
        };
        let (shape, rows) = match model {
            ModelKind::Dipole | ModelKind::BetterDipole => (
                Shape::Rows,
                (0..FAMILY_ROWS)
                    .map(|i| {
                        let a = albedo_node(i, FAMILY_ROWS);
                        let c = Coefficients::from_reduced(1.0 - a, a, g, eta);
                        row(if model == ModelKind::Dipole {
                            Model::Dipole(super::dipole::Dipole::new(&c, FdrMethod::EganHilgeman))
                        } else {
                            Model::BetterDipole(super::better_dipole::BetterDipole::new(&c))
                        })
                    })
                    .collect(),
            ),
            ModelKind::Burley => {
                let fit = BurleyFit::Searchlight;
                (
                    Shape::Burley(fit),
                    vec![row(Model::Burley(Burley {
                        albedo: 1.0,
                        d_mm: 1.0,
                        fit,
                    }))],
                )
            }
            other => {
                return Err(format!(
                    "textured media take the dipole, better-dipole, burley or random-walk model, not {}",
                    other.name()
                ));
            }
        };
        Ok(ProfileFamily {
            shape,
            rows,
            inversion: RdInversion::new(eta),
            g,
            a_boundary: boundary_a(eta, FdrMethod::EganHilgeman),
        })
    }

    /// The profile of a medium with reduced albedo `albedo_prime` and reduced extinction
    /// `sigma_t_prime_per_mm`; `rd` is the artist's reflectance when that is what was given
    /// (normalized diffusion then reflects it exactly, as it does untextured).
    pub fn local(
        &self,
        albedo_prime: f64,
        sigma_t_prime_per_mm: f64,
        rd: Option<f64>,
    ) -> LocalChannel {
        let k = 1.0 / sigma_t_prime_per_mm.max(1e-12);
        match self.shape {
            Shape::Rows => {
                let x =
                    albedo_position(albedo_prime, FAMILY_ROWS).clamp(0.0, (FAMILY_ROWS - 1) as f64);
                let i = (x as usize).min(FAMILY_ROWS - 2);
                LocalChannel {
                    row: [i as u16, i as u16 + 1],
                    t: (x - i as f64).clamp(0.0, 1.0),
                    k_mm: k,
                    amplitude: 1.0,
                }
            }
            Shape::Burley(fit) => {
                // As `Burley::from_coefficients`: A the classical dipole's Rd, ℓ = 1/σt (or
                // 1/σtr for the mean-free-path fit).
                let a = rd.unwrap_or_else(|| dipole_rd(albedo_prime, self.a_boundary));
                let sigma_t =
                    sigma_t_prime_per_mm * ((1.0 - albedo_prime) + albedo_prime / (1.0 - self.g));
                let ell = match fit {
                    BurleyFit::DiffuseMeanFreePath => {
                        1.0 / (sigma_t_prime_per_mm * (3.0 * (1.0 - albedo_prime)).sqrt())
                            .max(1e-300)
                    }
                    _ => 1.0 / sigma_t.max(1e-12),
                };
                LocalChannel {
                    row: [0, 0],
                    t: 0.0,
                    k_mm: ell / fit.s(a),
                    amplitude: a,
                }
            }
        }
    }

    fn weights(&self, c: &LocalChannel) -> [(usize, f64); 2] {
        [(c.row[0] as usize, 1.0 - c.t), (c.row[1] as usize, c.t)]
    }

    /// R(r) per mm².
    pub fn reflectance(&self, c: &LocalChannel, r_mm: f64) -> f64 {
        let x = r_mm / c.k_mm;
        let scale = c.amplitude / (c.k_mm * c.k_mm);
        match self.shape {
            Shape::Burley(_) => scale * self.rows[0].profile.model.reflectance(x),
            Shape::Rows => {
                scale
                    * self
                        .weights(c)
                        .iter()
                        .map(|&(i, w)| {
                            if w > 0.0 {
                                w * self.rows[i].profile.table.value(x)
                            } else {
                                0.0
                            }
                        })
                        .sum::<f64>()
            }
        }
    }

    /// The density per mm of radius with which `sample` draws `r_mm`.
    pub fn pdf(&self, c: &LocalChannel, r_mm: f64) -> f64 {
        let x = r_mm / c.k_mm;
        self.weights(c)
            .iter()
            .map(|&(i, w)| {
                let row = &self.rows[i];
                if w > 0.0 && x < row.r_max {
                    w * row.profile.pdf_radius(x) / CAPTURED_FRACTION
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            / c.k_mm
    }

    /// A radius from `u_r` in the row `u_row` picks: inside the row's captured radius.
    pub fn sample(&self, c: &LocalChannel, u_row: f64, u_r: f64) -> Option<f64> {
        let i = if u_row < 1.0 - c.t {
            c.row[0]
        } else {
            c.row[1]
        } as usize;
        let x = self.rows[i]
            .profile
            .sample_radius(u_r * CAPTURED_FRACTION)?
            .r_mm;
        (x < self.rows[i].r_max).then_some(x * c.k_mm)
    }

    /// The radius inside which every sample falls.
    pub fn r_max_mm(&self, c: &LocalChannel) -> f64 {
        self.weights(c)
            .iter()
            .filter(|(_, w)| *w > 0.0)
            .map(|&(i, _)| self.rows[i].r_max)
            .fold(0.0, f64::max)
            * c.k_mm
    }

    /// The total ∫2πr R(r) dr.
    pub fn total(&self, c: &LocalChannel) -> f64 {
        match self.shape {
            Shape::Burley(_) => c.amplitude,
            Shape::Rows => self
                .weights(c)
                .iter()
                .map(|&(i, w)| w * self.rows[i].profile.model.total_reflectance())
                .sum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{FdrMethod, ProfileSpec, coefficients_from_reflectance};

    #[test]
    fn a_point_between_rows_matches_the_directly_built_profile() {
        // Marble-like red channel: the blended rows at this α′, scaled to its σt′, against
        // the dipole built for the same coefficients.
        let (rd, mfp, eta) = (0.6, 1.2, 1.5);
        let c = coefficients_from_reflectance(rd, mfp, eta, 0.0, FdrMethod::EganHilgeman).unwrap();
        for kind in [
            ModelKind::Dipole,
            ModelKind::BetterDipole,
            ModelKind::Burley,
        ] {
            let direct = ProfileSpec::homogeneous([c; 3]).build(kind).unwrap();
            let family = ProfileFamily::new(kind, 0.0, eta).unwrap();
            let alpha = family.inversion.albedo_prime(rd);
            assert!(
                (alpha - c.albedo_prime()).abs() < 1e-4,
                "{alpha} {}",
                c.albedo_prime()
            );
            let local = family.local(alpha, c.sigma_t_prime(), Some(rd));
            let ch = &direct.channels[0];
            let total = family.total(&local);
            assert!(
                (total / ch.total_reflectance() - 1.0).abs() < 5e-3,
                "{kind:?} total {total} vs {}",
                ch.total_reflectance()
            );
            for r in [0.05, 0.3, 1.0, 3.0, 8.0] {
                let (a, b) = (family.reflectance(&local, r), ch.reflectance(r));
                assert!((a / b - 1.0).abs() < 0.02, "{kind:?} r {r}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_inversion_table_matches_bisection() {
        let inv = RdInversion::new(1.4);
        let a = boundary_a(1.4, FdrMethod::EganHilgeman);
        for i in 0..=200 {
            let rd = inv.max_rd() * (i as f64 / 200.0).sqrt() * 0.999;
            let exact = super::super::dipole::albedo_prime_for_rd(rd, a).unwrap();
            // Rd rises steeply from α′ = 0 and flattens towards α′ = 1, where α′(Rd) is
            // steepest: the table's error there stays below 1e-4 in α′.
            assert!(
                (inv.albedo_prime(rd) - exact).abs() < 1e-4,
                "{rd}: {} vs {exact}",
                inv.albedo_prime(rd)
            );
        }
    }

    #[test]
    fn sampling_density_integrates_to_one_and_matches_a_histogram() {
        let family = ProfileFamily::new(ModelKind::Dipole, 0.0, 1.3).unwrap();
        let local = family.local(0.93, 2.0, None);
        let r_max = family.r_max_mm(&local);
        // ∫ pdf dr = 1 (the captured fraction is renormalized).
        let n = 200_000;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = r_max * ((i as f64 + 0.5) / n as f64).powi(3);
                let dr = r_max * 3.0 * ((i as f64 + 0.5) / n as f64).powi(2) / n as f64;
                family.pdf(&local, r) * dr
            })
            .sum();
        assert!((integral - 1.0).abs() < 2e-3, "{integral}");
        // The mixture's samples follow its density: the shared chi-square harness over the
        // cube root of r/r_max (which spreads the peak near 0 over many cells).
        let outcome = crate::stats::chi2_interval(
            |s| {
                let r = family.sample(&local, s.next_1d() as f64, s.next_1d() as f64)?;
                Some((r / r_max).cbrt())
            },
            |x| family.pdf(&local, r_max * x * x * x) * 3.0 * r_max * x * x,
            0.0,
            1.0,
            200_000,
            50,
            11,
        );
        assert!(outcome.passes(1e-4), "{outcome:?}");
    }
}
