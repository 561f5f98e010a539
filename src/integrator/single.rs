//! Single scattering inside a translucent object (Jensen et al. 2001), marched along the
//! refracted ray and connected to the lights through the real boundary.

use super::path::*;
use crate::accel::Ray;
use crate::bssrdf::Subsurface;
use crate::color::Rgb;
use crate::math::Sampler;
use crate::scene::SurfaceHit;
use glam::Vec3;

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// Jensen et al. 2001's single-scattering term, in the scene: a point is drawn along the
    /// refracted ray inside the object (distance t from the one-sample MIS mixture of the
    /// channels' σt e^{−σt t}), a light is sampled from it, and the connection leaves through
    /// the real boundary, found with the BVH: Fresnel transmission there and attenuation
    /// e^{−σt s} over the true distance s inside. The contribution per channel is
    /// σs e^{−σt t}·p(cos)·e^{−σt s}·(1 − F)·Li/(pdf_light·pdf_t), p Henyey-Greenstein.
    pub(super) fn single_scattering(
        &mut self,
        entry: &SurfaceHit,
        dir: Vec3,
        length: f32,
        ss: &Subsurface,
        single: &[(f64, f64, f64); 3],
        sampler: &mut Sampler,
    ) -> Rgb {
        let (u_channel, u_t) = (sampler.next_1d(), sampler.next_1d());
        let channel = ((u_channel * 3.0) as usize).min(2);
        let mm = ss.scale_mm_per_unit;
        let t_mm = -(1.0 - u_t as f64).ln() / single[channel].1;
        let t = (t_mm / mm) as f32;
        // Consume the light sample's numbers whatever happens, to keep streams aligned.
        let (u_light, u_point) = (sampler.next_1d(), sampler.next_2d());
        if !(t < length) || !t.is_finite() {
            return Rgb::BLACK;
        }
        self.stats.single_scatter_samples += 1;
        let pdf_t: f64 = single
            .iter()
            .map(|(_, st, _)| st * (-st * t_mm).exp())
            .sum::<f64>()
            / 3.0;
        let x = entry.p + dir * t;
        let Some(distribution) = &self.scene.light_distribution else {
            return Rgb::BLACK;
        };
        let (light_index, pmf, _) = distribution.sample_discrete(u_light);
        let Some(ls) = self.scene.lights[light_index].sample_li(x, u_point) else {
            return Rgb::BLACK;
        };
        // Leave the object towards the light: the first crossing with the same object.
        let out = Ray::new(x, ls.wi, ls.distance);
        let Some(crossing) = self.trace(&out) else {
            return Rgb::BLACK;
        };
        let boundary = self.scene.surface(&crossing);
        if boundary.object != entry.object {
            return Rgb::BLACK;
        }
        let cos_out = boundary.ng.dot(ls.wi).abs();
        let transmit =
            1.0 - crate::profile::boundary::fresnel_inside(cos_out as f64, ss.eta as f64);
        let rest = if ls.distance.is_finite() {
            ls.distance - crossing.t
        } else {
            f32::INFINITY
        };
        let shadow = if rest.is_finite() {
            boundary.spawn_ray_to(boundary.p + ls.wi * rest)
        } else {
            boundary.spawn_ray(ls.wi)
        };
        if !self.unoccluded(&shadow) {
            return Rgb::BLACK;
        }
        let s_mm = crossing.t as f64 * mm;
        let cos_phase = ls.wi.dot(dir) as f64;
        let value = [0, 1, 2].map(|c| {
            let (sigma_s, sigma_t, g) = single[c];
            let phase = crate::profile::single::henyey_greenstein(cos_phase, g);
            sigma_s * (-sigma_t * (t_mm + s_mm)).exp() * phase * transmit / pdf_t
        });
        let pdf_light = pmf as f32 * ls.pdf;
        // σs (mm⁻¹) over a density of t in mm⁻¹: the ratio is dimensionless.
        Rgb::new(value[0] as f32, value[1] as f32, value[2] as f32) * ls.li / pdf_light
    }
}
