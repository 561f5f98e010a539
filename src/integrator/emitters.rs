//! Light reaching a path from the emitters: next-event estimation (a light sample and its
//! shadow ray, weighted by the power heuristic against the BSDF's density; Veach & Guibas
//! 1995, section 4) and the emission a path's ray finds, weighted against the light sample
//! of the vertex it left (or of the walk that left a translucent object through it).

use super::path::{PathTracer, RayObserver};
use crate::accel::Ray;
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{Sampler, power_heuristic};
use crate::scene::SurfaceHit;
use glam::Vec3;

impl<O: RayObserver> PathTracer<'_, O> {
    /// Next-event estimation at `si`: one light chosen by the scene's selection distribution,
    /// its contribution f·|cos|·Li/pdf weighted by the power heuristic against the density
    /// with which the surface would have scattered into it. `f_cos_pdf` gives f·|cos θi| and
    /// that density for a world direction, or None where the surface cannot scatter into it
    /// (wrong side, light leak between shading and geometric normals).
    pub(super) fn direct_light(
        &mut self,
        si: &SurfaceHit,
        sampler: &mut Sampler,
        f_cos_pdf: impl Fn(Vec3) -> Option<(Rgb, f32)>,
    ) -> Rgb {
        let u_light = sampler.next_1d();
        let u_point = sampler.next_2d();
        self.direct_light_from(si, u_light, u_point, f_cos_pdf)
    }

    /// As `direct_light`, from explicit random numbers (`u_light` picks the light, `u_point`
    /// the point on it), for callers that stratify them.
    pub(super) fn direct_light_from(
        &mut self,
        si: &SurfaceHit,
        u_light: f32,
        u_point: glam::Vec2,
        f_cos_pdf: impl Fn(Vec3) -> Option<(Rgb, f32)>,
    ) -> Rgb {
        match self.light_sample(si, u_light, u_point, f_cos_pdf) {
            Some((shadow, direct)) if self.unoccluded(&shadow) => direct,
            _ => Rgb::BLACK,
        }
    }

    /// Next-event estimation's light sample at `si` (see `direct_light`) with the shadow ray
    /// it needs, not yet traced: its contribution counts if the ray is unoccluded.
    pub(super) fn light_sample(
        &self,
        si: &SurfaceHit,
        u_light: f32,
        u_point: glam::Vec2,
        f_cos_pdf: impl Fn(Vec3) -> Option<(Rgb, f32)>,
    ) -> Option<(Ray, Rgb)> {
        if !self.scene.integrator.light_sampling {
            return None;
        }
        let distribution = self.scene.light_distribution.as_ref()?;
        let (light_index, pmf) = distribution.sample_bin(u_light);
        let ls = self.scene.lights[light_index].sample_li(si.p, u_point)?;
        let (f, scatter_pdf) = f_cos_pdf(ls.wi)?;
        if f.is_black() {
            return None;
        }
        let shadow = if ls.distance.is_finite() {
            si.spawn_ray_to(si.p + ls.wi * ls.distance)
        } else {
            si.spawn_ray(ls.wi)
        };
        let pdf_light = pmf as f32 * ls.pdf;
        let w = if ls.is_delta {
            1.0
        } else {
            power_heuristic(pdf_light, scatter_pdf)
        };
        Some((shadow, f * ls.li * (w / pdf_light)))
    }

    /// Adds to `l` what a path with throughput `beta` sees of the environment along `ray`,
    /// which left a vertex that chose it with density `prev_pdf` (unless `prev_delta`).
    pub(super) fn add_environment(
        &self,
        ray: &Ray,
        beta: Rgb,
        prev_delta: bool,
        prev_pdf: f32,
        l: &mut Rgb,
    ) {
        let scene = self.scene;
        if let Some((index, env)) = scene.environment() {
            let le = env.eval(ray.dir);
            let w = if prev_delta || !scene.integrator.light_sampling {
                1.0
            } else {
                power_heuristic(prev_pdf, scene.light_pmf(index) * env.pdf(ray.dir))
            };
            *l += beta * le * w;
        }
    }

    /// Adds to `l` the emission of the area light `ray` hit at `si`, weighted against the
    /// light sample of the vertex it left (or of the walk that left it, `walk_exit`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn add_emitted(
        &mut self,
        si: &SurfaceHit,
        ray: &Ray,
        walk_exit: Option<super::walk_nee::WalkExit>,
        beta: Rgb,
        prev_delta: bool,
        prev_pdf: f32,
        l: &mut Rgb,
    ) {
        let scene = self.scene;
        let Some(light_index) = scene.objects[si.object as usize].light else {
            return;
        };
        let Light::Area(area) = &scene.lights[light_index as usize] else {
            return;
        };
        let le = area.emitted(si.ng, -ray.dir, si.uv);
        if le.is_black() {
            return;
        }
        let w = if let Some(exit) = walk_exit {
            self.walk_exit_weight(&exit, si.p, si.ng, light_index)
        } else if prev_delta || !scene.integrator.light_sampling {
            1.0
        } else {
            power_heuristic(
                prev_pdf,
                scene.light_pmf(light_index) * area.pdf_solid_angle(si.t, ray.dir, si.ng),
            )
        };
        *l += beta * le * w;
    }
}
