//! Single scattering inside a translucent object (Jensen et al. 2001, section 4.1), marched
//! along the refracted camera ray and connected to the lights through a refraction at the
//! real boundary.

use super::path::*;
use crate::accel::Ray;
use crate::bsdf::fresnel::refract;
use crate::bssrdf::Subsurface;
use crate::color::Rgb;
use crate::math::Sampler;
use crate::scene::SurfaceHit;
use glam::Vec3;

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// Jensen et al. 2001's single-scattering term, in the scene: a point x is drawn along
    /// the refracted ray inside the object (distance t from the one-sample MIS mixture of the
    /// channels' σt e^{−σt t}) and lit through the boundary point y where light from the
    /// lights refracts towards it. Per channel the contribution is
    ///
    ///   σs e^{−σt (t + s′)} p(ω′l·ωc) · (1 − F(μl)) · (μl/μ′l) · Li/(η² pdf_light pdf_t),
    ///
    /// where ω′l is the light's direction ωl refracted into the medium at y, μl and μ′l their
    /// cosines with the normal there, and s′ = depth(x below y)/μ′l the refracted distance
    /// (Jensen et al. 2001, section 4.1). μl/μ′l is the refraction's solid-angle compression
    /// dω′ = dω μl/(η² μ′l) times the η² gain of radiance entering the denser medium; the
    /// 1/η² is the loss on leaving it towards the camera, which the camera path's entry (in
    /// importance mode, as the BSSRDF's entry and exit cancel these factors) did not apply.
    ///
    /// y is found in two traces: the straight line from x to the light meets the boundary at
    /// y₀, whose normal gives the refracted direction back to x; the trace along it finds y.
    /// On a plane y₀ and y share the normal and the result is the exact single-scattered
    /// radiance for any light; on a curved boundary it is Jensen's approximation, with the
    /// light sampled from the true crossing y.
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
        let (light_index, pmf) = distribution.sample_bin(u_light);
        let light = &self.scene.lights[light_index];
        let eta = ss.eta;

        // y₀: the straight line to the light; its normal refracts the direction back to x.
        let Some(guess) = light.sample_li(x, u_point) else {
            return Rgb::BLACK;
        };
        let Some((_, n0)) = self.boundary_towards(x, guess.wi, entry.object) else {
            return Rgb::BLACK;
        };
        let Some((towards_x, _)) = refract(guess.wi, n0, eta) else {
            return Rgb::BLACK; // η < 1: light this oblique cannot enter
        };
        // y: where the refracted direction really meets the boundary.
        let Some((y, n)) = self.boundary_towards(x, -towards_x, entry.object) else {
            return Rgb::BLACK;
        };
        let Some(ls) = light.sample_li(y.offset_origin(n), u_point) else {
            return Rgb::BLACK;
        };
        let mu_l = ls.wi.dot(n);
        if !(mu_l > 0.0) || ls.wi.dot(y.ng) * n.dot(y.ng) <= 0.0 {
            return Rgb::BLACK;
        }
        let Some((inward, _)) = refract(ls.wi, n, eta) else {
            return Rgb::BLACK;
        };
        let w_light_inside = -inward; // from x towards y, against the light's propagation
        let mu_l_inside = w_light_inside.dot(n);
        let depth = (y.p - x).dot(n);
        if !(mu_l_inside > 0.0) || !(depth > 0.0) {
            return Rgb::BLACK;
        }
        let shadow = if ls.distance.is_finite() {
            y.spawn_ray_to(y.p + ls.wi * ls.distance)
        } else {
            y.spawn_ray(ls.wi)
        };
        if !self.unoccluded(&shadow) {
            return Rgb::BLACK;
        }
        let s_mm = (depth / mu_l_inside) as f64 * mm;
        let transmit =
            1.0 - crate::profile::boundary::fresnel_inside(mu_l_inside as f64, eta as f64);
        let refraction = (mu_l / mu_l_inside) as f64 / (eta as f64 * eta as f64);
        // The phase function's angle is between the propagation directions, −ω′l and −ωc.
        let cos_phase = w_light_inside.dot(dir) as f64;
        let value = [0, 1, 2].map(|c| {
            let (sigma_s, sigma_t, g) = single[c];
            let phase = crate::profile::single::henyey_greenstein(cos_phase, g);
            sigma_s * (-sigma_t * (t_mm + s_mm)).exp() * phase * transmit * refraction / pdf_t
        });
        let pdf_light = pmf as f32 * ls.pdf;
        // σs (mm⁻¹) over a density of t in mm⁻¹: the ratio is dimensionless.
        Rgb::new(value[0] as f32, value[1] as f32, value[2] as f32) * ls.li / pdf_light
    }

    /// The first crossing from inside point `x` along `w` with `object`'s boundary, and the
    /// boundary's outward shading normal there (turned to `w`'s side with the geometric
    /// normal); None if the ray leaves through another object or nothing.
    fn boundary_towards(&mut self, x: Vec3, w: Vec3, object: u32) -> Option<(SurfaceHit, Vec3)> {
        let hit = self.trace(&Ray::new(x, w, f32::INFINITY))?;
        let y = self.scene.surface(&hit);
        if y.object != object {
            return None;
        }
        let n = if y.ng.dot(w) > 0.0 { y.ns } else { -y.ns };
        (n.dot(w) > 0.0).then_some((y, n))
    }
}
