//! The separable BSSRDF of translucent materials, after Jensen et al. 2001 and pbrt-v3
//! (section 11.4): S(po, ωo, pi, ωi) = (1 − F(cos θo))·Sp(|po − pi|)·Sw(ωi), with the radial
//! profile Sp from `profile` and the normalized Fresnel exit lobe
//! Sw(ω) = (1 − F(cos θ))/(c π), c = 1 − 2·C1(1/η) (so that ∫Sw cos dω = 1; C1 by quadrature).
//!
//! Probe sampling (King et al. 2013, "BSSRDF Importance Sampling", as in pbrt-v3): choose a
//! projection axis (shading normal with probability ½, each tangent ¼), a colour channel and
//! a radius from that channel's profile, and propose the chord of the sphere of radius r_max
//! through the disk point along the axis. The BSSRDF never touches the BVH: the integrator
//! traces the chord, and asks the BSSRDF for the combined density of whatever hit it chose.

pub mod maps;

use crate::color::Rgb;
use crate::math::Frame;
use crate::profile::Profile;
use crate::profile::boundary::{fresnel_inside, fresnel_moment_exact};
use glam::Vec3;

/// Fraction of each channel's energy inside the probe sphere; the rest (0.1%) is not sampled.
pub const CAPTURED_FRACTION: f64 = 0.999;

/// The axis probabilities: shading normal, first tangent, second tangent.
const AXIS_PROBABILITY: [f64; 3] = [0.5, 0.25, 0.25];

#[derive(Clone, Debug)]
pub struct Subsurface {
    pub profile: Profile,
    /// Relative index of the boundary (inside over outside).
    pub eta: f32,
    pub scale_mm_per_unit: f64,
    /// Radius of the probe sphere per channel, mm.
    pub r_max_mm: [f64; 3],
    /// c of the exit lobe: 1 − 2·C1(1/η), the first Fresnel moment by quadrature.
    c_exit: f64,
    /// A slab model: exits on the far side (normals opposed) use T(r) instead of R(r).
    pub slab: bool,
    /// Reduced extinction σt′ per channel (mm⁻¹) of the medium under the boundary, for the
    /// light that crosses the object without scattering.
    pub sigma_t_prime_per_mm: [f64; 3],
    /// (σs, σt, g) per channel in mm⁻¹ for the single-scattering term, when it is on.
    pub single: Option<[(f64, f64, f64); 3]>,
    /// What the profile's total is kept on (`integrator::reach`).
    pub normalization: crate::scene::desc::Normalization,
    /// The medium per channel in mm⁻¹, when it is homogeneous (for the object's calibration
    /// walks; a layer stack has none).
    pub medium_per_mm: Option<[crate::profile::Coefficients; 3]>,
    /// A textured medium's maps and profile tables (`maps`); `profile` is then unused.
    pub maps: Option<Box<maps::SubsurfaceMaps>>,
    /// Which point's medium a textured profile is (`maps`).
    pub profile_at: crate::scene::desc::ProfileAt,
    /// Set for the texture-space methods: the profile is applied by a texture made before the
    /// camera pass (`crate::texture_space`), not by probe sampling.
    pub texture_space: Option<crate::texture_space::Settings>,
}

/// The profile at one surface point: the material's one profile, or a textured medium's
/// profile there.
#[derive(Clone, Copy, Debug)]
pub enum Local {
    Uniform,
    Mapped(maps::LocalProfile),
}

/// A segment for the integrator to trace, all of whose crossings with the object are
/// candidate exit points.
#[derive(Clone, Copy, Debug)]
pub struct ProbeSegment {
    pub origin: Vec3,
    pub dir: Vec3,
    pub length: f32,
}

impl Subsurface {
    pub fn new(
        profile: Profile,
        eta: f32,
        scale_mm_per_unit: f64,
        slab: bool,
        sigma_t_prime_per_mm: [f64; 3],
    ) -> Subsurface {
        let r_max_mm = [0, 1, 2].map(|c| profile.channels[c].r_max(CAPTURED_FRACTION));
        // The exact moment, so that Sw integrates to 1: d'Eon & Irving's fit is 2e-3 off at
        // η = 1, which made every exit 0.4% too bright there.
        let c_exit = 1.0 - 2.0 * fresnel_moment_exact(1.0 / eta as f64, 1);
        Subsurface {
            profile,
            eta,
            scale_mm_per_unit,
            r_max_mm,
            c_exit,
            slab,
            sigma_t_prime_per_mm,
            single: None,
            normalization: crate::scene::desc::Normalization::Object,
            medium_per_mm: None,
            maps: None,
            profile_at: crate::scene::desc::ProfileAt::Entry,
            texture_space: None,
        }
    }

    /// The profile at a point of UV `uv` (`Local::Uniform` for an untextured medium).
    #[inline]
    pub fn at(&self, uv: glam::Vec2) -> Local {
        match &self.maps {
            None => Local::Uniform,
            Some(m) => Local::Mapped(m.at(uv)),
        }
    }

    pub fn is_mapped(&self) -> bool {
        self.maps.is_some()
    }

    /// The profile at the camera's point (the path's entry) for `propose`, `pdf_mm2` and, with
    /// `profile_at` exit or both, `profile_rgb`. Where none of them reads it (the probe draws
    /// from the widest profile alone and the profile is the light-entry point's), the maps are
    /// not read: the widest profile stands in, unread.
    pub fn at_camera(&self, uv: glam::Vec2) -> Local {
        match &self.maps {
            None => Local::Uniform,
            Some(m)
                if m.local_share == 0.0
                    && self.profile_at == crate::scene::desc::ProfileAt::Entry =>
            {
                Local::Mapped(maps::LocalProfile {
                    channels: m.widest,
                    sigma_t_prime_per_mm: m.sigma_t_prime_at(uv),
                })
            }
            Some(m) => Local::Mapped(m.at(uv)),
        }
    }

    /// The probe sphere's radius per channel, mm.
    pub fn probe_radius_mm(&self) -> [f64; 3] {
        self.maps.as_ref().map_or(self.r_max_mm, |m| m.r_max_mm)
    }

    /// Proposes a probe chord at entry point `p` (whose profile is `local`) with shading frame
    /// `frame`, from explicit random numbers: `u_axis` picks the axis (and, remapped, the
    /// channel), `u_r` the radius and `u_phi` the angle in the disk; a textured medium's
    /// `u_pick` chooses the mixture component and table row (`maps`). None if the channel
    /// reflects nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn propose(
        &self,
        local: &Local,
        p: Vec3,
        frame: &Frame,
        u_axis: f32,
        u_r: f32,
        u_phi: f32,
        u_pick: f32,
    ) -> Option<ProbeSegment> {
        let (axis, rest) = if u_axis < 0.5 {
            (0, u_axis * 2.0)
        } else if u_axis < 0.75 {
            (1, (u_axis - 0.5) * 4.0)
        } else {
            (2, (u_axis - 0.75) * 4.0)
        };
        let channel = ((rest * 3.0) as usize).min(2);
        let (vz, vx, vy) = match axis {
            0 => (frame.n, frame.s, frame.t),
            1 => (frame.s, frame.t, frame.n),
            _ => (frame.t, frame.n, frame.s),
        };
        let (r_mm, r_max_mm) = match (local, &self.maps) {
            (Local::Mapped(lp), Some(m)) => {
                let (u, w) = (u_pick as f64, m.local_share);
                let (component, u_row) = if u < w {
                    (&lp.channels[channel], u / w)
                } else {
                    (&m.widest[channel], (u - w) / (1.0 - w))
                };
                (
                    m.family.sample(component, u_row, u_r as f64)?,
                    m.r_max_mm[channel],
                )
            }
            _ => {
                let ch = &self.profile.channels[channel];
                let r_mm = ch.sample_radius(u_r as f64 * CAPTURED_FRACTION)?.r_mm;
                (r_mm, self.r_max_mm[channel])
            }
        };
        if !(r_mm < r_max_mm) {
            return None;
        }
        let to_units = 1.0 / self.scale_mm_per_unit;
        let (r, r_max) = ((r_mm * to_units) as f32, (r_max_mm * to_units) as f32);
        let phi = 2.0 * std::f32::consts::PI * u_phi;
        let half = (r_max * r_max - r * r).max(0.0).sqrt();
        let origin = p + (vx * phi.cos() + vy * phi.sin()) * r + vz * half;
        Some(ProbeSegment {
            origin,
            dir: -vz,
            length: 2.0 * half,
        })
    }

    /// The density, per mm² of surface, with which `propose` followed by a uniform choice
    /// among `hits` crossings yields the exit point `pi` with normal `ni`: the one-sample MIS
    /// combination over axes and channels, Σ P(axis)·P(channel)·p(r_axis)/(2π r_axis)·|ni·axis|,
    /// divided by the number of crossings.
    #[allow(clippy::too_many_arguments)]
    pub fn pdf_mm2(
        &self,
        local: &Local,
        po: Vec3,
        frame: &Frame,
        pi: Vec3,
        ni: Vec3,
        hits: usize,
    ) -> f64 {
        let d = frame.to_local(po - pi).as_dvec3() * self.scale_mm_per_unit;
        let n = frame.to_local(ni).as_dvec3();
        // Distance of pi from each axis line through po.
        let r_proj = [
            (d.x * d.x + d.y * d.y).sqrt(),
            (d.y * d.y + d.z * d.z).sqrt(),
            (d.z * d.z + d.x * d.x).sqrt(),
        ];
        let n_axis = [n.z.abs(), n.x.abs(), n.y.abs()];
        let r_max_mm = self.probe_radius_mm();
        let mut pdf = 0.0;
        for axis in 0..3 {
            for ch in 0..3 {
                let r = r_proj[axis];
                if r >= r_max_mm[ch] {
                    continue;
                }
                let radial = match (local, &self.maps) {
                    (Local::Mapped(lp), Some(m)) => {
                        let w = m.local_share;
                        let local = if w > 0.0 {
                            w * m.family.pdf(&lp.channels[ch], r)
                        } else {
                            0.0
                        };
                        local + (1.0 - w) * m.family.pdf(&m.widest[ch], r)
                    }
                    _ => self.profile.channels[ch].pdf_radius(r) / CAPTURED_FRACTION,
                };
                let area = if r > 0.0 {
                    radial / (2.0 * std::f64::consts::PI * r)
                } else {
                    0.0
                };
                pdf += AXIS_PROBABILITY[axis] * (1.0 / 3.0) * area * n_axis[axis];
            }
        }
        pdf / hits.max(1) as f64
    }

    /// Sp per mm² between an entry point (outward normal `n_in`) and an exit (outward normal
    /// `n_out`): R at their distance, or for slab models with the exit on the far side (normals
    /// opposed), T at their lateral distance. A textured medium's profile is that of
    /// `at_light_entry` (the maps at `pi`, where the light enters), of `at_exit` (at `po`), or
    /// their average, as `profile_at` says (`maps`).
    #[allow(clippy::too_many_arguments)]
    pub fn profile_rgb(
        &self,
        at_light_entry: &Local,
        at_exit: &Local,
        po: Vec3,
        n_in: Vec3,
        pi: Vec3,
        n_out: Vec3,
    ) -> [f64; 3] {
        let d = pi - po;
        if let (Local::Mapped(entry), Local::Mapped(exit), Some(m)) =
            (at_light_entry, at_exit, &self.maps)
        {
            use crate::scene::desc::ProfileAt;
            let d_mm = d.length() as f64 * self.scale_mm_per_unit;
            let r = |lp: &maps::LocalProfile, c: usize| m.family.reflectance(&lp.channels[c], d_mm);
            return [0, 1, 2].map(|c| match self.profile_at {
                ProfileAt::Entry => r(entry, c),
                ProfileAt::Exit => r(exit, c),
                ProfileAt::Both => 0.5 * (r(entry, c) + r(exit, c)),
            });
        }
        if self.slab && n_in.dot(n_out) < 0.0 {
            let lateral = (d - n_in * d.dot(n_in)).length() as f64 * self.scale_mm_per_unit;
            return [0, 1, 2].map(|c| self.profile.channels[c].transmittance(lateral));
        }
        let d_mm = d.length() as f64 * self.scale_mm_per_unit;
        [0, 1, 2].map(|c| self.profile.channels[c].reflectance(d_mm))
    }

    /// The exit lobe Sw(ω) for cos θ against the outward normal (zero inside).
    pub fn exit_lobe(&self, cos_theta: f32) -> f32 {
        if cos_theta <= 0.0 {
            return 0.0;
        }
        ((1.0 - fresnel_inside(cos_theta as f64, 1.0 / self.eta as f64))
            / (self.c_exit * std::f64::consts::PI)) as f32
    }

    /// The weight of a cosine-sampled continuation from the exit: Sw·cos/(cos/π) = (1 − F)/c.
    pub fn exit_weight(&self, cos_theta: f32) -> f32 {
        self.exit_lobe(cos_theta) * std::f32::consts::PI
    }

    /// Per channel, the fraction that crosses `length` (scene units) unscattered, e^{−σt′ℓ},
    /// with σt′ of the medium at the entry point.
    pub fn unscattered(&self, local: &Local, length: f32) -> [f64; 3] {
        let l = length as f64 * self.scale_mm_per_unit;
        let sigma = match local {
            Local::Mapped(lp) => lp.sigma_t_prime_per_mm,
            Local::Uniform => self.sigma_t_prime_per_mm,
        };
        sigma.map(|s| (-s * l).exp())
    }

    /// The profile's total per channel (for the planner's summary and tests).
    pub fn total_reflectance(&self) -> Rgb {
        let t = [0, 1, 2].map(|c| self.profile.channels[c].total_reflectance() as f32);
        Rgb::from_array(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ModelKind, ProfileSpec, presets};

    fn marble() -> Subsurface {
        let spec = ProfileSpec::homogeneous(presets::jensen_2001()["marble"].coefficients());
        Subsurface::new(
            spec.build(ModelKind::Dipole).unwrap(),
            1.5,
            1.0,
            false,
            [1.0; 3],
        )
    }

    #[test]
    fn exit_lobe_is_normalized() {
        // ∫ Sw cos dω = 1 (the midpoint rule's error here is below 1e-6).
        let s = marble();
        let n = 20_000;
        let integral: f64 = (0..n)
            .map(|i| {
                let mu = (i as f64 + 0.5) / n as f64;
                s.exit_lobe(mu as f32) as f64 * mu * 2.0 * std::f64::consts::PI / n as f64
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-5, "{integral}");
    }

    #[test]
    fn probe_density_over_a_plane_integrates_to_the_normal_axis_share() {
        // On a plane, only probes along the normal can meet it (|ni·tangent| = 0): the density
        // of exits integrates over the plane to P(normal axis) times the captured fraction.
        // So the normal axis's own density integrates to 1 less the 0.1% beyond r_max.
        let s = marble();
        let frame = Frame::from_normal(Vec3::Z);
        let (nr, nphi) = (4000, 16);
        let r_end = s.r_max_mm.iter().copied().fold(0.0, f64::max);
        let mut integral = 0.0;
        for i in 0..nr {
            // Geometric rings: fine near the entry point, where the density peaks.
            let (r0, r1) = (
                r_end * ((i as f64 / nr as f64) * 12.0).exp_m1() / 12f64.exp_m1(),
                r_end * (((i + 1) as f64 / nr as f64) * 12.0).exp_m1() / 12f64.exp_m1(),
            );
            let r = 0.5 * (r0 + r1);
            for j in 0..nphi {
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / nphi as f64;
                let pi = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, 0.0);
                integral += s.pdf_mm2(&Local::Uniform, Vec3::ZERO, &frame, pi, Vec3::Z, 1)
                    * r
                    * (r1 - r0)
                    * (2.0 * std::f64::consts::PI / nphi as f64);
            }
        }
        assert!((integral - 0.5).abs() < 2e-3, "{integral}");
    }
}

/// The interior of a translucent object simulated by the volumetric random walk, under the
/// material's boundary BSDF: layers by depth below the surface, top first (one for a
/// homogeneous medium), the last filling the rest. Their interfaces are copies of the mesh
/// moved inwards along its normals, index-matched.
#[derive(Clone, Debug)]
pub struct Volume {
    pub layers: Vec<VolumeLayer>,
    pub scale_mm_per_unit: f64,
    /// A textured medium: the walk simulates the medium at the point where it enters.
    pub maps: Option<std::sync::Arc<maps::MediumMaps>>,
}

/// One layer of a `Volume`, per channel in mm⁻¹; one phase function for all channels, since
/// the walk turns once for all three.
#[derive(Clone, Debug)]
pub struct VolumeLayer {
    pub sigma_a_per_mm: [f64; 3],
    pub sigma_s_per_mm: [f64; 3],
    pub g: f64,
    /// `f64::INFINITY` for the last layer.
    pub thickness_mm: f64,
}

impl VolumeLayer {
    pub fn sigma_t_per_mm(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| self.sigma_a_per_mm[c] + self.sigma_s_per_mm[c])
    }
}

impl Volume {
    /// The medium a walk entering at UV `uv` simulates: the textured medium there (one layer),
    /// or the material's layers.
    pub fn layers_at(&self, uv: glam::Vec2) -> std::borrow::Cow<'_, [VolumeLayer]> {
        match &self.maps {
            None => std::borrow::Cow::Borrowed(&self.layers),
            Some(m) => {
                let c = m.coefficients_at(uv);
                std::borrow::Cow::Owned(vec![VolumeLayer {
                    sigma_a_per_mm: c.map(|c| c.sigma_a),
                    sigma_s_per_mm: c.map(|c| c.sigma_s),
                    g: m.g,
                    thickness_mm: f64::INFINITY,
                }])
            }
        }
    }

    /// Depths of the internal interfaces below the surface, in mm.
    pub fn interface_depths_mm(&self) -> Vec<f64> {
        let mut depth = 0.0;
        let mut out = Vec::new();
        for l in &self.layers[..self.layers.len().saturating_sub(1)] {
            depth += l.thickness_mm;
            out.push(depth);
        }
        out
    }
}
