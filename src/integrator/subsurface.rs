//! Probe-sampled subsurface scattering: at a translucent boundary the path reflects, or
//! enters and leaves again at an exit point chosen among the crossings of a probe chord the
//! BSSRDF proposes (traced through the BVH here), through the normalized Fresnel exit lobe.

use super::path::*;
use crate::accel::Ray;
use crate::bsdf::{LobeFlags, TransportMode};
use crate::bssrdf::Subsurface;
use crate::color::Rgb;
use crate::math::{Frame, Sampler, cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::scene::SurfaceHit;
use glam::Vec3;

/// What the light that entered a translucent object does first (`cross_unscattered`).
pub(super) enum Crossing {
    /// It crossed without scattering: the path goes on beyond the far side (or ends).
    Through(Option<Continuation>),
    /// It scattered: the throughput holds the scattered share.
    Scattered,
}

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// The light that crosses the object without scattering (what makes an object much
    /// smaller than a mean free path look clear rather than dark, and a back-lit leaf glow):
    /// given the refracted ray's hit on the far side, pass through with probability e^{−σt′ℓ}
    /// averaged over channels, else scatter, each branch weighted by its per-channel fraction.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn cross_unscattered(
        &mut self,
        si: &SurfaceHit,
        inside: Vec3,
        flipped: bool,
        far_hit: Option<crate::accel::Hit>,
        boundary: &crate::bsdf::Bsdf,
        ss: &Subsurface,
        local: &crate::bssrdf::Local,
        beta: &mut Rgb,
        sampler: &mut Sampler,
    ) -> Crossing {
        let length = far_hit.map_or(f32::INFINITY, |h| h.t);
        let pass = ss.unscattered(local, length);
        let p_pass = ((pass[0] + pass[1] + pass[2]) / 3.0) as f32;
        if p_pass > 0.0 && sampler.next_1d() < p_pass {
            let Some(far_hit) = far_hit else {
                return Crossing::Through(None);
            };
            let far = self.scene.surface(&far_hit);
            if far.object != si.object {
                return Crossing::Through(None);
            }
            *beta *= Rgb::new(pass[0] as f32, pass[1] as f32, pass[2] as f32) / p_pass;
            let far_frame = Frame::from_normal(if flipped { -far.ns } else { far.ns });
            let far_bsdf = self.textured_bsdf(&far);
            let boundary = far_bsdf.as_deref().unwrap_or(boundary);
            let Some(out) = boundary.sample(
                far_frame.to_local(-inside),
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Importance,
            ) else {
                return Crossing::Through(None);
            };
            if !out.lobe.contains(LobeFlags::TRANSMISSION) {
                // Reflected back inside: left to the scattered branch's share.
                return Crossing::Through(None);
            }
            *beta *= out.weight();
            let dir = far_frame.to_world(out.wi_local);
            return Crossing::Through(Some(Continuation {
                ray: far.spawn_ray(dir),
                pdf: out.pdf,
                delta: out.is_delta(),
                eta_scale: 1.0,
            }));
        }
        if p_pass > 0.0 {
            *beta *= Rgb::new(
                (1.0 - pass[0]) as f32,
                (1.0 - pass[1]) as f32,
                (1.0 - pass[2]) as f32,
            ) / (1.0 - p_pass);
        } else {
            sampler.next_1d();
        }
        Crossing::Scattered
    }

    /// A translucent surface: the boundary reflects (as any surface), or transmits into the
    /// medium, whose light leaves again at an exit point found by probe sampling.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scatter_translucent(
        &mut self,
        si: &SurfaceHit,
        wo_world: Vec3,
        boundary: Option<&crate::bsdf::Bsdf>,
        ss: &Subsurface,
        beta: &mut Rgb,
        l: &mut Rgb,
        sampler: &mut Sampler,
    ) -> Option<Continuation> {
        let boundary = boundary?;
        let Entered {
            frame,
            flipped,
            inside,
        } = match enter(si, wo_world, boundary, beta, sampler, false)? {
            Entry::Reflected(c) => return Some(c),
            Entry::Entered(e) => e,
        };
        let outward = |n: Vec3| if flipped { -n } else { n };

        // The light that crosses without scattering: trace the refracted ray to the far side.
        let inner = si.spawn_ray(inside);
        let far_hit = self.trace(&inner);
        if let Some(single) = &ss.single {
            let length = far_hit.map_or(f32::INFINITY, |h| h.t);
            let added = self.single_scattering(si, inside, length, ss, single, sampler);
            *l += *beta * added;
        }
        let local = ss.at_camera(si.uv);
        if let Crossing::Through(c) = self.cross_unscattered(
            si, inside, flipped, far_hit, boundary, ss, &local, beta, sampler,
        ) {
            return c;
        }

        // Probe for an exit point: the chord the material proposes, traced here.
        let (u_axis, u_r, u_phi) = (sampler.next_1d(), sampler.next_1d(), sampler.next_1d());
        let u_pick = if ss.is_mapped() {
            sampler.next_1d()
        } else {
            0.0
        };
        let probe = ss.propose(&local, si.p, &frame, u_axis, u_r, u_phi, u_pick)?;
        self.stats.probe_rays += 1;
        let chord = Ray::new(probe.origin, probe.dir, probe.length);
        let object = si.object;
        let geometry = &self.scene.geometry;
        let mut hits = std::mem::take(&mut self.probe_hits);
        self.scene.accel.all_hits(
            &chord,
            |t| geometry.shading[t as usize].object == object,
            &mut hits,
        );
        let chosen = if hits.is_empty() {
            None
        } else {
            Some(hits[((sampler.next_1d() * hits.len() as f32) as usize).min(hits.len() - 1)])
        };
        let count = hits.len();
        self.probe_hits = hits;
        let exit = self.scene.surface(&chosen?);
        self.stats.exits_found += 1;
        let n_out = outward(exit.ns);
        let ng_out = outward(exit.ng);
        let pdf = ss.pdf_mm2(&local, si.p, &frame, exit.p, ng_out, count);
        // The maps at the light's entry point, unless the profile is read at the exit alone.
        let at_light_entry =
            if ss.is_mapped() && ss.profile_at != crate::scene::desc::ProfileAt::Exit {
                ss.at(exit.uv)
            } else {
                local
            };
        let sp = ss.profile_rgb(&at_light_entry, &local, si.p, frame.n, exit.p, n_out);
        if !(pdf > 0.0) {
            return None;
        }
        // The profile's total kept on this object's surface (`reach`), at the point the
        // light enters.
        let factor = self.scene.reach[exit.object as usize]
            .as_ref()
            .map_or([1.0; 3], |r| {
                r.weight((exit.p, n_out), (si.p, frame.n), ss.scale_mm_per_unit)
            });
        let weight = Rgb::new(
            (sp[0] / pdf) as f32 * factor[0],
            (sp[1] / pdf) as f32 * factor[1],
            (sp[2] / pdf) as f32 * factor[2],
        );
        if !weight.is_valid_radiance() {
            return None;
        }
        *beta *= weight;

        // Leave through the exit lobe Sw: direct light, then a cosine-sampled continuation.
        let exit_frame = Frame::from_normal(n_out);
        let direct = self.direct_light(&exit, sampler, |wi| {
            let cos = wi.dot(n_out);
            ((wi.dot(ng_out) > 0.0) && cos > 0.0).then(|| {
                (
                    Rgb::splat(ss.exit_lobe(cos) * cos),
                    cosine_hemisphere_pdf(cos),
                )
            })
        });
        *l += *beta * direct;
        let wi_local = square_to_cosine_hemisphere(sampler.next_2d());
        let wi = exit_frame.to_world(wi_local);
        if wi.dot(ng_out) <= 0.0 || wi_local.z <= 0.0 {
            return None;
        }
        *beta *= ss.exit_weight(wi_local.z);
        Some(Continuation {
            ray: exit.spawn_ray(wi),
            pdf: cosine_hemisphere_pdf(wi_local.z),
            delta: false,
            eta_scale: 1.0,
        })
    }
}
