//! The path tracer's part of texture-space diffusion and the depth-map approximation
//! (`crate::texture_space`): the irradiance entering a texel's surface point, the light
//! carried through the object to it from the far side, and the camera hit that reads the
//! finished texture.

use super::path::*;
use super::subsurface::Crossing;
use crate::bssrdf::Subsurface;
use crate::color::Rgb;
use crate::math::{Frame, Sampler, cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::scene::SurfaceHit;
use crate::texture_space::build::BoundaryTransmittance;

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// A camera (or bounce) hit on a texture-space object. The boundary reflects (the path
    /// goes on) or transmits; what it transmits crosses unscattered (as in the probe-sampled
    /// method) or scatters, and the scattered light's return is the texture's:
    /// L = Sw(cos θo)·M(x). It is added on the scattered branch with weight 1/T(cos θo), T the
    /// boundary's transmittance (whose expectation the transmitted branch's throughput is),
    /// so that in expectation it is Sw·M·(1 − e^{−σt′ℓ}), the probe method's split between
    /// unscattered and diffuse light, and no ray is traced for it. While the textures are
    /// being made, M is not there yet: only the reflection and the unscattered light count.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scatter_texture_space(
        &mut self,
        si: &SurfaceHit,
        wo_world: glam::Vec3,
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
        let far_hit = self.trace(&si.spawn_ray(inside));
        let local = crate::bssrdf::Local::Uniform;
        if let Crossing::Through(c) = self.cross_unscattered(
            si, inside, flipped, far_hit, boundary, ss, &local, beta, sampler,
        ) {
            return c;
        }
        let maps = self.scene.texture_space.get(si.object as usize)?.as_ref()?;
        let cos_o = wo_world.dot(frame.n);
        let t = maps.transmittance.at(cos_o);
        if cos_o > 0.0 && t > 0.0 {
            let corners = &self.scene.geometry.shading[si.triangle as usize].p;
            let uv = maps.atlas_uv(si.triangle, corners, si.p, si.uv);
            let added = *beta * maps.lookup(uv) * (ss.exit_lobe(cos_o) / t);
            if added.is_valid_radiance() {
                *l += added;
            }
        }
        None
    }

    /// One sample of the irradiance that enters the boundary at `si` (outside on the side of
    /// its shading normal): E = ∫T(θ)L(ω)cos θ dω with T the boundary's transmittance, by
    /// next-event estimation and a cosine-sampled path (the light it finds at emitters
    /// weighted against the light sample by the power heuristic), so every light and the
    /// light reflected by the rest of the scene are counted. `u` holds the light choice, the
    /// point on the light and the direction's random numbers (stratified over a texel's
    /// samples by the caller); the path beyond draws from `sampler`.
    pub fn texel_irradiance(
        &mut self,
        si: &SurfaceHit,
        transmittance: &BoundaryTransmittance,
        u: [f32; 5],
        sampler: &mut Sampler,
    ) -> Rgb {
        let (n, ng) = (si.ns, si.ng);
        let direct = self.direct_light_from(si, u[0], glam::Vec2::new(u[1], u[2]), |wi| {
            let cos = wi.dot(n);
            (cos > 0.0 && wi.dot(ng) > 0.0).then(|| {
                (
                    Rgb::splat(transmittance.at(cos) * cos),
                    cosine_hemisphere_pdf(cos),
                )
            })
        });
        let frame = Frame::from_normal(n);
        let wi_local = square_to_cosine_hemisphere(glam::Vec2::new(u[3], u[4]));
        let wi = frame.to_world(wi_local);
        if wi_local.z <= 0.0 || wi.dot(ng) <= 0.0 || self.scene.integrator.max_depth < 1 {
            return direct;
        }
        let li = self.radiance_from(
            si.spawn_ray(wi),
            sampler,
            false,
            cosine_hemisphere_pdf(wi_local.z),
            1,
        );
        // T·L·cos/pdf with pdf = cos/π.
        direct + li * (transmittance.at(wi_local.z) * std::f32::consts::PI)
    }

    /// One sample of the depth-map term at `si`: a light and a point on it are chosen as for
    /// next-event estimation; if the light is behind the surface, the ray towards it crosses
    /// the object to the lit side at y, d = |y − x|, and y's irradiance from that light (a
    /// second light sample there, with its visibility) times `tail(d)` = ∫R(√(ρ² + d²))dA
    /// per channel is what arrives, with d. Zero where the light is in front (diffusion along
    /// the surface carries that) or the ray leaves through another object.
    pub fn texel_transmission(
        &mut self,
        si: &SurfaceHit,
        transmittance: &BoundaryTransmittance,
        tail: &dyn Fn(f64) -> [f64; 3],
        sampler: &mut Sampler,
    ) -> (Rgb, f64) {
        let scene = self.scene;
        let (u_light, u_point, u_far) = (sampler.next_1d(), sampler.next_2d(), sampler.next_2d());
        let Some(distribution) = &scene.light_distribution else {
            return (Rgb::BLACK, 0.0);
        };
        let (light, pmf) = distribution.sample_bin(u_light);
        let Some(towards) = scene.lights[light].sample_li(si.p, u_point) else {
            return (Rgb::BLACK, 0.0);
        };
        if towards.wi.dot(si.ns) >= 0.0 || towards.wi.dot(si.ng) >= 0.0 {
            return (Rgb::BLACK, 0.0);
        }
        let Some(hit) = self.trace(&si.spawn_ray(towards.wi)) else {
            return (Rgb::BLACK, 0.0);
        };
        let y = scene.surface(&hit);
        if y.object != si.object {
            return (Rgb::BLACK, 0.0);
        }
        let d_mm = (y.p - si.p).length() as f64 * scene.scale_mm_per_unit;
        let Some(ls) = scene.lights[light].sample_li(y.p, u_far) else {
            return (Rgb::BLACK, 0.0);
        };
        let cos = ls.wi.dot(y.ns);
        if cos <= 0.0 || ls.wi.dot(y.ng) <= 0.0 || !(ls.pdf > 0.0) {
            return (Rgb::BLACK, 0.0);
        }
        let shadow = if ls.distance.is_finite() {
            y.spawn_ray_to(y.p + ls.wi * ls.distance)
        } else {
            y.spawn_ray(ls.wi)
        };
        if !self.unoccluded(&shadow) {
            return (Rgb::BLACK, 0.0);
        }
        let e = ls.li * (transmittance.at(cos) * cos / (ls.pdf * pmf as f32));
        let t = tail(d_mm);
        let out = Rgb::new(e.r * t[0] as f32, e.g * t[1] as f32, e.b * t[2] as f32);
        if out.is_valid_radiance() {
            (out, d_mm)
        } else {
            (Rgb::BLACK, 0.0)
        }
    }
}
