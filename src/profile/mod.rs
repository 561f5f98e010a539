//! The subsurface layer's radial profiles: what fraction of the light entering at a point
//! leaves at distance r (R(r), per mm²; T(r) through slabs). Everything here is in
//! millimetres and mm⁻¹, in f64.
//!
//! Each model evaluates R(r) and its totals; a [`RadialTable`] built once per channel at
//! set-up gives fast evaluation where the model needs it, exact sampling of radii with the
//! density 2πr R(r) / ∫2πr R (piecewise linear between table nodes), and r_max.

pub mod bench;
pub mod better_dipole;
pub mod boundary;
pub mod burley;
pub mod dipole;
pub mod family;
pub mod gaussians;
pub mod hankel;
pub mod layered;
pub mod limits;
pub mod multipole;
pub mod presets;
pub mod report;
pub mod single;
pub mod split;
pub mod table;

pub use boundary::FdrMethod;
pub use table::{RadialTable, TABLE_NODES};

use crate::math::Measure;

/// Coefficients of one colour channel of a homogeneous medium, in mm⁻¹.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Coefficients {
    pub sigma_a: f64,
    /// Scattering coefficient σs (not reduced).
    pub sigma_s: f64,
    /// Henyey-Greenstein mean cosine.
    pub g: f64,
    /// Relative index of refraction, medium over outside.
    pub eta: f64,
}

impl Coefficients {
    /// From the reduced scattering coefficient σs′ = σs(1 − g).
    pub fn from_reduced(sigma_a: f64, sigma_s_prime: f64, g: f64, eta: f64) -> Self {
        Coefficients {
            sigma_a,
            sigma_s: sigma_s_prime / (1.0 - g),
            g,
            eta,
        }
    }
    pub fn sigma_s_prime(&self) -> f64 {
        self.sigma_s * (1.0 - self.g)
    }
    pub fn sigma_t_prime(&self) -> f64 {
        self.sigma_a + self.sigma_s_prime()
    }
    pub fn sigma_t(&self) -> f64 {
        self.sigma_a + self.sigma_s
    }
    /// Reduced albedo α′ = σs′/σt′.
    pub fn albedo_prime(&self) -> f64 {
        let t = self.sigma_t_prime();
        if t > 0.0 {
            self.sigma_s_prime() / t
        } else {
            0.0
        }
    }
    /// Effective transport coefficient σtr = √(3σa σt′) of classical diffusion.
    pub fn sigma_tr(&self) -> f64 {
        (3.0 * self.sigma_a * self.sigma_t_prime()).max(0.0).sqrt()
    }
    /// The reduced mean free path 1/σt′ in mm.
    pub fn mean_free_path_mm(&self) -> f64 {
        1.0 / self.sigma_t_prime()
    }
}

/// A radius drawn from a profile, with its density per mm of radius.
#[derive(Clone, Copy, Debug)]
pub struct RadiusSample {
    pub r_mm: f64,
    pub pdf_per_mm: f64,
    pub measure: Measure,
}

/// The closed set of radial models, dispatched here.
#[derive(Clone, Debug)]
pub enum Model {
    Dipole(dipole::Dipole),
    BetterDipole(better_dipole::BetterDipole),
    Multipole(multipole::Multipole),
    Layered(layered::Layered),
    Burley(burley::Burley),
    Single(single::SingleScattering),
    Gaussians(gaussians::GaussianSum),
}

impl Model {
    pub fn kind(&self) -> ModelKind {
        match self {
            Model::Dipole(_) => ModelKind::Dipole,
            Model::BetterDipole(_) => ModelKind::BetterDipole,
            Model::Multipole(_) => ModelKind::Multipole,
            Model::Layered(_) => ModelKind::Layered,
            Model::Burley(_) => ModelKind::Burley,
            Model::Single(_) => ModelKind::Single,
            Model::Gaussians(_) => ModelKind::Gaussians,
        }
    }

    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// R(r) per mm², from the model itself (tabulated models read their own table).
    pub fn reflectance(&self, r_mm: f64) -> f64 {
        match self {
            Model::Dipole(m) => m.reflectance(r_mm),
            Model::BetterDipole(m) => m.reflectance(r_mm),
            Model::Multipole(m) => m.reflectance(r_mm),
            Model::Layered(m) => m.reflectance(r_mm),
            Model::Burley(m) => m.reflectance(r_mm),
            Model::Single(m) => m.reflectance(r_mm),
            Model::Gaussians(m) => m.reflectance(r_mm),
        }
    }

    /// T(r) per mm² through the far side of a slab; zero for semi-infinite media.
    pub fn transmittance(&self, r_mm: f64) -> f64 {
        match self {
            Model::Multipole(m) => m.transmittance(r_mm),
            Model::Layered(m) => m.transmittance(r_mm),
            _ => 0.0,
        }
    }

    /// ∫2πr R(r) dr: closed form where one exists, otherwise computed at set-up.
    pub fn total_reflectance(&self) -> f64 {
        match self {
            Model::Dipole(m) => m.total_reflectance(),
            Model::BetterDipole(m) => m.total_reflectance(),
            Model::Multipole(m) => m.total_reflectance(),
            Model::Layered(m) => m.total_reflectance(),
            Model::Burley(m) => m.albedo,
            Model::Single(m) => m.total_reflectance(),
            Model::Gaussians(m) => m.total(),
        }
    }

    pub fn total_transmittance(&self) -> f64 {
        match self {
            Model::Multipole(m) => m.total_transmittance(),
            Model::Layered(m) => m.total_transmittance(),
            _ => 0.0,
        }
    }

    /// A length on which the profile varies near r = 0 (for choosing the table's radii).
    pub fn length_scale_mm(&self) -> f64 {
        match self {
            Model::Dipole(m) => m.terms.z_real,
            Model::BetterDipole(m) => m.terms.z_real,
            Model::Multipole(m) => m.length_scale_mm(),
            Model::Layered(m) => m.length_scale_mm(),
            Model::Burley(m) => m.d_mm,
            Model::Single(m) => 1.0 / m.coefficients.sigma_t(),
            Model::Gaussians(m) => m.smallest_sigma_mm(),
        }
    }
}

/// ∫ₐ^∞ 2πr f(r) dr over doubling segments from `scale`, until a segment adds less than
/// 1e-14 of the total beyond `min_extent` (adaptive Simpson per segment, f64).
pub fn integrate_radial(f: &dyn Fn(f64) -> f64, scale: f64, min_extent: f64) -> f64 {
    let g = |r: f64| 2.0 * std::f64::consts::PI * r * f(r);
    let mut total = crate::stats::adaptive_simpson(&g, 0.0, scale, 1e-15, 40);
    let mut a = scale;
    for _ in 0..200 {
        let b = 2.0 * a;
        let part = crate::stats::adaptive_simpson(&g, a, b, 1e-15, 40);
        total += part;
        a = b;
        if a > min_extent && part.abs() <= 1e-14 * total.abs().max(1e-300) {
            break;
        }
    }
    total
}

/// One channel: a model with its table.
#[derive(Clone, Debug)]
pub struct ChannelProfile {
    pub model: Model,
    pub table: RadialTable,
    /// Factors on R and T, 1 but for the multiple-scattering part of a profile
    /// (`split::Profile::multiple_scattering_only`); the table's sampling density is unchanged.
    pub reflectance_scale: f64,
    pub transmittance_scale: f64,
}

impl ChannelProfile {
    pub fn new(model: Model) -> ChannelProfile {
        let total = model.total_reflectance();
        let scale = model.length_scale_mm();
        let table = RadialTable::new(&|r| model.reflectance(r), total, scale);
        ChannelProfile {
            model,
            table,
            reflectance_scale: 1.0,
            transmittance_scale: 1.0,
        }
    }

    /// R(r) per mm²: the closed form for the dipoles and normalized diffusion, the set-up table
    /// for models whose evaluation is a sum over many terms (multipole pairs, Gaussians) or
    /// was tabulated anyway (layered, single scattering).
    pub fn reflectance(&self, r_mm: f64) -> f64 {
        self.reflectance_scale
            * match self.model {
                Model::Dipole(_) | Model::BetterDipole(_) | Model::Burley(_) => {
                    self.model.reflectance(r_mm)
                }
                _ => self.table.value(r_mm),
            }
    }
    pub fn transmittance(&self, r_mm: f64) -> f64 {
        self.transmittance_scale * self.model.transmittance(r_mm)
    }
    pub fn total_reflectance(&self) -> f64 {
        self.reflectance_scale * self.model.total_reflectance()
    }
    pub fn total_transmittance(&self) -> f64 {
        self.transmittance_scale * self.model.total_transmittance()
    }
    /// Draws a radius with density ∝ 2πr R(r) (from explicit `u` in [0, 1)).
    pub fn sample_radius(&self, u: f64) -> Option<RadiusSample> {
        self.table.sample(u)
    }
    pub fn pdf_radius(&self, r_mm: f64) -> f64 {
        self.table.pdf(r_mm)
    }
    /// The radius holding `fraction` of the energy (of the part the table covers).
    pub fn r_max(&self, fraction: f64) -> f64 {
        self.table.radius_for_fraction(fraction)
    }
}

/// Three channels (R, G, B).
#[derive(Clone, Debug)]
pub struct Profile {
    pub channels: [ChannelProfile; 3],
}

impl Profile {
    pub fn new(models: [Model; 3]) -> Profile {
        let [a, b, c] = models;
        Profile {
            channels: [
                ChannelProfile::new(a),
                ChannelProfile::new(b),
                ChannelProfile::new(c),
            ],
        }
    }
}

/// Which model to build.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    Dipole,
    BetterDipole,
    Multipole,
    Layered,
    Burley,
    Single,
    Gaussians,
    /// The brute-force volumetric random walk inside the mesh (a renderer model, not a
    /// radial profile).
    RandomWalk,
}

impl ModelKind {
    /// The spelling scene files and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Dipole => "dipole",
            ModelKind::BetterDipole => "better-dipole",
            ModelKind::Multipole => "multipole",
            ModelKind::Layered => "layered",
            ModelKind::Burley => "burley",
            ModelKind::Single => "single",
            ModelKind::Gaussians => "gaussians",
            ModelKind::RandomWalk => "random-walk",
        }
    }
}

/// What the profile is of: a homogeneous medium, or a stack of layers per channel.
#[derive(Clone, Debug)]
pub enum Medium {
    Homogeneous([Coefficients; 3]),
    Stack([Vec<layered::Layer>; 3]),
}

/// Everything a profile needs besides its model.
#[derive(Clone, Debug)]
pub struct ProfileSpec {
    pub medium: Medium,
    /// Slab thickness for `multipole` (and a one-layer `layered`), mm.
    pub thickness_mm: Option<f64>,
    pub fdr: FdrMethod,
    pub burley_fit: burley::BurleyFit,
    /// Gaussian sums for `gaussians` (only the skin preset has one).
    pub gaussians: Option<[gaussians::GaussianSum; 3]>,
}

impl ProfileSpec {
    pub fn homogeneous(c: [Coefficients; 3]) -> Self {
        ProfileSpec {
            medium: Medium::Homogeneous(c),
            thickness_mm: None,
            fdr: FdrMethod::EganHilgeman,
            burley_fit: burley::BurleyFit::Searchlight,
            gaussians: None,
        }
    }

    /// The three-layer skin preset, with its six-Gaussian fit for comparison.
    pub fn skin() -> Self {
        ProfileSpec {
            medium: Medium::Stack(presets::skin_layers()),
            thickness_mm: None,
            fdr: FdrMethod::DeonMoments,
            burley_fit: burley::BurleyFit::Searchlight,
            gaussians: Some(presets::skin_gaussians()),
        }
    }

    /// The coefficients a single-medium model uses: the medium's, or the top layer's.
    pub fn top(&self) -> [Coefficients; 3] {
        match &self.medium {
            Medium::Homogeneous(c) => *c,
            Medium::Stack(layers) => [0, 1, 2].map(|i| layers[i][0].coefficients),
        }
    }

    /// Builds the model for every channel, or says why this spec cannot have it.
    pub fn build(&self, kind: ModelKind) -> std::result::Result<Profile, String> {
        let top = self.top();
        let models: [Model; 3] = match kind {
            ModelKind::Dipole => top.map(|c| Model::Dipole(dipole::Dipole::new(&c, self.fdr))),
            ModelKind::BetterDipole => {
                top.map(|c| Model::BetterDipole(better_dipole::BetterDipole::new(&c)))
            }
            ModelKind::Burley => {
                top.map(|c| Model::Burley(burley::Burley::from_coefficients(&c, self.burley_fit)))
            }
            ModelKind::Single => top.map(|c| Model::Single(single::SingleScattering::new(&c))),
            ModelKind::Multipole => {
                let d = self
                    .thickness_mm
                    .ok_or("the multipole is for slabs: give a thickness in mm")?;
                top.map(|c| {
                    Model::Multipole(multipole::Multipole::new(&c, d, c.eta, c.eta, self.fdr))
                })
            }
            ModelKind::Layered => {
                let stacks: [Vec<layered::Layer>; 3] = match (&self.medium, self.thickness_mm) {
                    (Medium::Stack(s), _) => s.clone(),
                    (Medium::Homogeneous(c), Some(d)) => c.map(|c| vec![layered::Layer { coefficients: c, thickness_mm: d }]),
                    (Medium::Homogeneous(_), None) => return Err("a layered profile needs a layer stack (such as skin-3layer) or a thickness".into()),
                };
                stacks.map(|s| {
                    Model::Layered(layered::Layered::new(&s, 1.0, 1.0, FdrMethod::DeonMoments))
                })
            }
            ModelKind::RandomWalk => return Err("the random walk is simulated in the scene, not a radial profile; use it as a material model".into()),
            ModelKind::Gaussians => {
                let g = self
                    .gaussians
                    .clone()
                    .ok_or("only the skin preset has a Gaussian fit")?;
                g.map(Model::Gaussians)
            }
        };
        Ok(Profile::new(models))
    }
}

/// The artist's pair to coefficients: total diffuse reflectance Rd and reduced mean free path
/// 1/σt′ (mm), inverted through the dipole's closed-form Rd(α′) (Jensen et al. 2001, eq. 6).
pub fn coefficients_from_reflectance(
    rd: f64,
    mfp_mm: f64,
    eta: f64,
    g: f64,
    fdr: FdrMethod,
) -> Option<Coefficients> {
    if !(mfp_mm > 0.0 && mfp_mm.is_finite()) || !(0.0..1.0).contains(&g) {
        return None;
    }
    let alpha_prime = dipole::albedo_prime_for_rd(rd, boundary::boundary_a(eta, fdr))?;
    let st = 1.0 / mfp_mm;
    Some(Coefficients::from_reduced(
        (1.0 - alpha_prime) * st,
        alpha_prime * st,
        g,
        eta,
    ))
}

#[cfg(test)]
mod tests {
    use super::ModelKind;
    use clap::ValueEnum;

    #[test]
    fn model_names_are_the_scene_file_and_command_line_spellings() {
        for kind in ModelKind::value_variants() {
            let serde = serde_json::to_value(kind).unwrap();
            assert_eq!(serde.as_str(), Some(kind.name()));
            assert_eq!(kind.to_possible_value().unwrap().get_name(), kind.name());
        }
    }
}
