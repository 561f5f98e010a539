//! Next-event estimation from inside a medium through its smooth dielectric boundary.
//!
//! A smooth boundary refracts, so a lamp reaches a scattering point x only through the point
//! p of a facet where Snell's law bends x→p into p→y. On a planar facet that point lies in
//! the plane of incidence and is the root of a monotone function of its distance along the
//! facet (Walter, Zhao, Jensen & Bala 2009, "Single Scattering in Refractive Media with
//! Triangle Mesh Boundaries", SIGGRAPH, section 4, write it as a quartic; a safeguarded
//! Newton iteration finds the same root). The facet is found by iteration from the one the
//! straight line x→y crosses. The density conversion is the refracted pencil's: its
//! sagittal and tangential spreads through a plane.
//!
//! The connection competes with the walk's own exits, which refract out and hit the lamp by
//! chance: both are weighted by the balance heuristic over the three hero channels and both
//! strategies. An exit the solver would not have found (another facet's solution, a
//! reflection in between) keeps its full weight, so the sum stays exact.

use super::path::*;
use crate::accel::Ray;
use crate::bsdf::fresnel::fresnel_dielectric;
use crate::color::Rgb;
use crate::light::Light;
use crate::math::Sampler;
use crate::scene::SurfaceHit;
use glam::Vec3;

/// Most facets the connection search visits before giving up.
const MAX_FACETS: usize = 4;

/// The point of the plane through `a` with unit normal `n` (pointing to the side of `y`)
/// where a ray from `x` (on the other side) refracts towards `y`, for the relative index
/// `eta` = η_x's side / η_y's side. None if `x` and `y` are not on opposite sides.
pub fn refraction_point(x: Vec3, y: Vec3, a: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let (x, y, a, n) = (x.as_dvec3(), y.as_dvec3(), a.as_dvec3(), n.as_dvec3());
    let h1 = (a - x).dot(n);
    let h2 = (y - a).dot(n);
    if !(h1 > 0.0 && h2 > 0.0) {
        return None;
    }
    let x_plane = x + n * h1;
    let along = (y - n * h2) - x_plane;
    let l = along.length();
    if l <= 1e-12 * (h1 + h2) {
        return Some(x_plane.as_vec3()); // normal incidence
    }
    let u = along / l;
    let eta = eta as f64;
    // Snell in the plane of incidence, s the distance of p from x's foot:
    // f(s) = η sin θ1 − sin θ2, increasing from f(0) < 0 to f(l) > 0.
    let f = |s: f64| {
        eta * s / (s * s + h1 * h1).sqrt() - (l - s) / ((l - s) * (l - s) + h2 * h2).sqrt()
    };
    let df = |s: f64| {
        let q1 = s * s + h1 * h1;
        let q2 = (l - s) * (l - s) + h2 * h2;
        eta * h1 * h1 / (q1 * q1.sqrt()) + h2 * h2 / (q2 * q2.sqrt())
    };
    let (mut lo, mut hi) = (0.0, l);
    let mut s = l * h1 / (h1 + h2); // where the straight line crosses
    for _ in 0..60 {
        let fs = f(s);
        if fs > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        let mut next = s - fs / df(s);
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let done = (next - s).abs() <= 1e-13 * l;
        s = next;
        if done {
            break;
        }
    }
    Some((x_plane + u * s).as_vec3())
}

/// Solid angle at the inner point per unit area at the outer point for the refracted
/// connection x → p → y: |cos θ_y| / (m_s·m_t), the refracted pencil's spreads at y per unit
/// angle at x. Sagittally (out of the plane of incidence) m_s = d1 + η·d2; tangentially
/// m_t = d1·cos θ2/cos θ1 + η·d2·cos θ1/cos θ2 (differentiating Snell's law
/// η sin θ1 = sin θ2: cos θ2 dθ2 = η cos θ1 dθ1). With η = 1 both are d1 + d2, the straight
/// line's 1/d².
pub fn refracted_jacobian(d1: f32, d2: f32, cos1: f32, cos2: f32, eta: f32, cos_y: f32) -> f32 {
    let m_s = d1 + eta * d2;
    let m_t = d1 * cos2 / cos1 + eta * d2 * cos1 / cos2;
    cos_y.abs() / (m_s * m_t)
}

/// A scattering point's connection to a point outside through one facet.
pub(super) struct Refraction {
    /// Where the connection leaves, on its facet.
    pub wall: SurfaceHit,
    /// Unit direction from the scattering point to the facet.
    pub wi: Vec3,
    /// Unit direction from the facet to the outer point.
    pub wo: Vec3,
    /// Lengths inside and outside (scene units).
    pub d1: f32,
    pub d2: f32,
    /// cos θ of the inner and outer segments with the facet's outward normal.
    pub cos1: f32,
    pub cos2: f32,
    pub eta: f32,
    /// 1 − F at the facet.
    pub transmittance: f32,
}

impl Refraction {
    /// Solid angle at the scattering point per unit area of a lamp of normal `n_light` at the
    /// outer point ([`refracted_jacobian`]).
    pub fn jacobian(&self, n_light: Vec3) -> f32 {
        refracted_jacobian(
            self.d1,
            self.d2,
            self.cos1,
            self.cos2,
            self.eta,
            n_light.dot(self.wo),
        )
    }
}

/// What a walk's exit carries to its emitter hit, to weigh it against the connection that
/// would have found it: the walk left from scattering point `x` straight through the facet.
#[derive(Clone, Copy, Debug)]
pub(super) struct WalkExit {
    pub x: Vec3,
    pub object: u32,
    pub triangle: u32,
    /// The phase function's density of the direction the walk left in.
    pub phase: f64,
    /// The hero ratios p_k / p_hero of the walk up to x.
    pub r: [f64; 3],
    /// The probability that the connection was tried at x.
    pub chance: f64,
    pub sigma_t_per_unit: [f64; 3],
    pub eta: f32,
    pub flipped: bool,
}

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// The refracted connection from `x` inside the object to `y` outside, through the facet
    /// that the search converges to; None if it finds none (the ray to the facet meets
    /// another surface first, or the facets' solutions lie outside them). Deterministic in
    /// (x, y), so the walk's exits can ask whether it would have found them.
    pub(super) fn refracted_connection(
        &mut self,
        x: Vec3,
        y: Vec3,
        object: u32,
        eta: f32,
        flipped: bool,
    ) -> Option<Refraction> {
        let outward = |n: Vec3| if flipped { -n } else { n };
        let mut dir = (y - x).normalize();
        let mut facet = self.trace_skipping(&Ray::new(x, dir, f32::INFINITY), u32::MAX)?;
        for _ in 0..MAX_FACETS {
            let wall = self.scene.surface(&facet);
            if wall.object != object
                || self.scene.geometry.triangle_interface[facet.triangle as usize] != 0
            {
                return None;
            }
            let n = outward(wall.ng);
            let p = refraction_point(x, y, wall.p, n, eta)?;
            dir = (p - x).normalize();
            let h = self.trace_skipping(&Ray::new(x, dir, f32::INFINITY), u32::MAX)?;
            if h.triangle != facet.triangle {
                facet = h;
                continue;
            }
            let wall = self.scene.surface(&h);
            let to_y = y - wall.p;
            let d2 = to_y.length();
            let wo = to_y / d2;
            let cos1 = dir.dot(n);
            let cos2 = wo.dot(n);
            if !(cos1 > 0.0 && cos2 > 0.0 && d2 > 0.0) {
                return None;
            }
            // An index-matched boundary passes light whole (as its BSDF does).
            let transmittance = if eta == 1.0 {
                1.0
            } else {
                1.0 - fresnel_dielectric(-cos1, eta)
            };
            return Some(Refraction {
                wi: dir,
                wo,
                d1: h.t,
                d2,
                cos1,
                cos2,
                eta,
                transmittance,
                wall,
            });
        }
        None
    }

    /// The lamp's light at scattering point `x` through the smooth boundary (relative index
    /// `eta`), arriving from `dir` at x, MIS-weighted against the walk's own exits. `beta_in`
    /// and the hero ratios `f`, `r` are the walk's state at x (its throughput is
    /// beta_in·f_c/mean(r)); `g` the phase function's asymmetry; σt per scene unit.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn refracted_light(
        &mut self,
        x: Vec3,
        dir: Vec3,
        object: u32,
        (eta, flipped, chance): (f32, bool, f64),
        g: f64,
        (beta_in, f, r): (Rgb, &[f64; 3], &[f64; 3]),
        sigma_t_per_unit: [f64; 3],
        sampler: &mut Sampler,
    ) -> Rgb {
        let u_light = sampler.next_1d();
        let u_point = sampler.next_2d();
        let Some(distribution) = &self.scene.light_distribution else {
            return Rgb::BLACK;
        };
        let (light_index, pmf) = distribution.sample_bin(u_light);
        let Light::Area(area) = &self.scene.lights[light_index] else {
            return Rgb::BLACK; // the walk's exits find the others with weight 1
        };
        let Some(ls) = area.sample_li(x, u_point) else {
            return Rgb::BLACK;
        };
        let y = x + ls.wi * ls.distance;
        let Some(c) = self.refracted_connection(x, y, object, eta, flipped) else {
            return Rgb::BLACK;
        };
        // The lamp's side as seen along the refracted segment must be the side the straight
        // line saw (the sample's radiance is for that side); else the walk's exit keeps it.
        if ls.n_light.dot(c.wo) * ls.n_light.dot(ls.wi) <= 0.0 {
            return Rgb::BLACK;
        }
        let jacobian = c.jacobian(ls.n_light);
        let shadow = c.wall.spawn_ray_to(y);
        if !self.unoccluded(&shadow) {
            return Rgb::BLACK;
        }
        let phase = crate::profile::single::henyey_greenstein(dir.dot(c.wi) as f64, g);
        // Tried with probability `chance`: its density is chance·p_light, in its weight as
        // in the walk exits' (the balance heuristic then needs no 1/chance).
        let p_light = chance * pmf / area.area() as f64;
        let a = phase * c.transmittance as f64 * jacobian as f64;
        let e: [f64; 3] = sigma_t_per_unit.map(|s| (-s * c.d1 as f64).exp());
        let denominator: f64 = (0..3).map(|k| r[k] * (p_light + a * e[k])).sum::<f64>() / 3.0;
        if !(denominator > 0.0 && denominator.is_finite()) {
            return Rgb::BLACK;
        }
        let value = |ch: usize| (beta_in[ch] as f64 * f[ch] * a * e[ch] / denominator) as f32;
        Rgb::new(value(0), value(1), value(2)) * ls.li
    }

    /// The balance-heuristic weight of a walk exit that met lamp `light_index` at `y` (normal
    /// `n_light`): 1 unless the connection from its last scattering point would have found
    /// the same path.
    pub(super) fn walk_exit_weight(
        &mut self,
        exit: &WalkExit,
        y: Vec3,
        n_light: Vec3,
        light_index: u32,
    ) -> f32 {
        let Light::Area(area) = &self.scene.lights[light_index as usize] else {
            return 1.0;
        };
        let area_size = area.area();
        let pmf = self.scene.light_pmf(light_index) as f64;
        let Some(c) = self.refracted_connection(exit.x, y, exit.object, exit.eta, exit.flipped)
        else {
            return 1.0;
        };
        if c.wall.triangle != exit.triangle || n_light.dot(c.wo) * n_light.dot(y - exit.x) <= 0.0 {
            return 1.0;
        }
        let jacobian = c.jacobian(n_light);
        let p_light = exit.chance * pmf / area_size as f64;
        let a = exit.phase * c.transmittance as f64 * jacobian as f64;
        let mut walk = 0.0;
        let mut both = 0.0;
        for k in 0..3 {
            let ak = a * (-exit.sigma_t_per_unit[k] * c.d1 as f64).exp();
            walk += exit.r[k] * ak;
            both += exit.r[k] * (p_light + ak);
        }
        if both > 0.0 && both.is_finite() {
            (walk / both) as f32
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Refracts `w` (travelling from the side opposite `n` into `n`'s side) by Snell's law.
    fn refract_out(w: Vec3, n: Vec3, eta: f32) -> Vec3 {
        crate::bsdf::fresnel::refract(-w, n, eta).unwrap().0
    }

    #[test]
    fn the_refraction_point_satisfies_snells_law() {
        let mut sampler = Sampler::for_pixel(3, 0);
        let n = Vec3::new(0.3, -0.2, 1.0).normalize();
        let a = Vec3::new(0.1, 0.2, 0.0);
        for _ in 0..200 {
            let r = |s: &mut Sampler| Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - 2.0;
            let x = r(&mut sampler) - n * 2.5;
            let y = r(&mut sampler) + n * 2.5;
            let eta = 1.0 + sampler.next_1d();
            let p = refraction_point(x, y, a, n, eta).unwrap();
            assert!((p - a).dot(n).abs() < 1e-4, "p off the plane");
            let wi = (p - x).normalize();
            let wo = (y - p).normalize();
            let sin1 = wi.cross(n).length();
            let sin2 = wo.cross(n).length();
            assert!(
                (eta * sin1 - sin2).abs() < 1e-4,
                "Snell: {} against {}",
                eta * sin1,
                sin2
            );
            // Coplanar with the normal, and on the side of refraction that Snell picks.
            assert!(wi.cross(n).dot(wo.cross(n)) > 0.0 || sin1 < 1e-4);
            assert!(wo.dot(refract_out(wi, n, eta)) > 1.0 - 1e-4);
        }
    }

    #[test]
    fn the_refracted_jacobian_matches_finite_differences() {
        // Map a direction at x (two small tangent offsets) through the refracting plane z = 0
        // onto a lamp plane; the area that a patch of directions covers, against the closed
        // form.
        let eta = 1.5f32;
        let n = Vec3::Z;
        let x = Vec3::new(-0.7, 0.2, -1.3);
        let y = Vec3::new(1.1, -0.4, 2.0);
        let lamp_n = Vec3::new(0.2, 0.1, -1.0).normalize();
        let p = refraction_point(x, y, Vec3::ZERO, n, eta).unwrap();
        let wi = (p - x).normalize();
        let frame = crate::math::Frame::from_normal(wi);
        let land = |a: f64, b: f64| -> glam::DVec3 {
            let w = (wi.as_dvec3()
                + frame.to_world(Vec3::X).as_dvec3() * a
                + frame.to_world(Vec3::Y).as_dvec3() * b)
                .normalize();
            let xd = x.as_dvec3();
            let t = -xd.z / w.z;
            let pd = xd + w * t;
            let wo = refract_out(w.as_vec3(), n, eta).as_dvec3();
            let ln = lamp_n.as_dvec3();
            let s = (y.as_dvec3() - pd).dot(ln) / wo.dot(ln);
            pd + wo * s
        };
        let h = 1e-4;
        let du = (land(h, 0.0) - land(-h, 0.0)) / (2.0 * h);
        let dv = (land(0.0, h) - land(0.0, -h)) / (2.0 * h);
        let numeric = 1.0 / du.cross(dv).length();
        let wo = (y - p).normalize();
        let exact = refracted_jacobian(
            x.distance(p),
            p.distance(y),
            wi.dot(n),
            wo.dot(n),
            eta,
            lamp_n.dot(wo),
        ) as f64;
        assert!(
            (numeric / exact - 1.0).abs() < 1e-3,
            "finite differences {numeric}, closed form {exact}"
        );
    }
}
