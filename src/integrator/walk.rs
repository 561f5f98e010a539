//! The volumetric random walk inside a mesh: the brute-force reference of every subsurface
//! approximation.

use super::path::*;
use crate::accel::{Hit, Ray};
use crate::bsdf::{LobeFlags, TransportMode};
use crate::color::Rgb;
use crate::math::{Frame, Sampler};
use crate::scene::SurfaceHit;
use glam::Vec3;

/// The narrowest clearance ball a walk uses, and the widest it asks for, in free paths of its
/// hero channel.
const BALL_MIN_FREE_PATHS: f32 = 2.0;
const BALL_MAX_FREE_PATHS: f32 = 8.0;

/// How often a walk's scattering point connects to a lamp through a smooth boundary. Measured
/// on `scenes/harness/marble.toml` at 256 spp (variance × time, lower is better; 464 without
/// connections): 551 at every point, 243 at 1/10, 219 at 1/32, 236 at 1/100.
const REFRACTED_NEE_CHANCE: f64 = 1.0 / 32.0;

/// How far beyond a free path of length `t` (scene units) from `from` to `to` a wall must lie
/// for rounding of the new point's coordinates never to put it on the wall's far side: 64
/// ulps of the coordinates, or a thousandth of the path.
fn rounding_margin(t: f32, from: Vec3, to: Vec3) -> f32 {
    (t * 1e-3).max(64.0 * f32::EPSILON * from.abs().max(to.abs()).max_element())
}

impl<'a, O: RayObserver> PathTracer<'a, O> {
    /// The brute-force reference: a volumetric random walk inside the object. One hero
    /// channel, chosen per walk, draws every free path; each channel c is then weighted by the
    /// balance heuristic over the channels at the level of the whole walk,
    /// f_c(walk) / ((1/3)Σ_k p_k(walk)), p_k the density the walk would have had with k as
    /// hero (hero wavelength sampling, Wilkie et al. 2014, "Hero Wavelength Spectral
    /// Sampling", EGSR; pbrt-v4 section 14.2.2 tracks the same ratios). No channel is biased,
    /// and the weights stay below 3·(the channel's own analog weight) however many steps the
    /// walk takes; weighting each step by the per-step mixture instead is also unbiased, but
    /// its product over thousands of steps has a variance that grows exponentially (seen as
    /// fireflies in marble). The walk scatters by Henyey-Greenstein, meets the real boundary found with the BVH, where the
    /// boundary BSDF reflects it back or lets it out (a rough boundary also connects to the
    /// lights there), and ends only by Russian roulette.
    pub(super) fn scatter_volume(
        &mut self,
        si: &SurfaceHit,
        wo_world: Vec3,
        boundary: Option<&crate::bsdf::Bsdf>,
        volume: &crate::bssrdf::Volume,
        beta: &mut Rgb,
        l: &mut Rgb,
        sampler: &mut Sampler,
    ) -> Option<Continuation> {
        let boundary = boundary?;
        if self.scene.geometry.triangle_interface[si.triangle as usize] != 0 {
            // A layer interface met from outside the object (an offset surface that pokes
            // through a concave mesh): it is not a boundary, so the path passes it.
            return Some(Continuation {
                ray: si.spawn_ray(-wo_world),
                pdf: 0.0,
                delta: true,
                eta_scale: 1.0,
            });
        }
        let Entered {
            flipped, inside, ..
        } = match enter(si, wo_world, boundary, beta, sampler, true)? {
            Entry::Reflected(c) => return Some(c),
            Entry::Entered(e) => e,
        };
        let outward = |n: Vec3| if flipped { -n } else { n };
        let mm = volume.scale_mm_per_unit;
        let layers = volume.layers_at(si.uv);
        // The layer the walk is in (0 just under the surface).
        let mut k = 0usize;
        let mut sigma_t = layers[0].sigma_t_per_mm();
        let hero = ((sampler.next_1d() * 3.0) as usize).min(2);
        // f_c / p_hero and p_k / p_hero of the walk so far, rescaled together (their ratio is
        // what counts); the walk's throughput is beta_in·f_c / mean(r).
        let mut f = [1.0f64; 3];
        let mut r = [1.0f64; 3];
        let mut beta_in = *beta;
        let throughput = |f: &[f64; 3], r: &[f64; 3]| {
            let mean = (r[0] + r[1] + r[2]) / 3.0;
            Rgb::new(
                (f[0] / mean) as f32,
                (f[1] / mean) as f32,
                (f[2] / mean) as f32,
            )
        };
        let rescale = |f: &mut [f64; 3], r: &mut [f64; 3]| {
            let s = r[0].max(r[1]).max(r[2]);
            if s > 0.0 && s.is_finite() {
                for c in 0..3 {
                    f[c] /= s;
                    r[c] /= s;
                }
            }
        };
        // Next-event estimation through the boundary (`walk_nee`): a smooth untextured
        // boundary around one medium, in a scene with a lamp to connect to. The walk's exits
        // straight from a scattering point then weigh their lamp hits against it.
        let refracted_nee = (self.scene.integrator.light_sampling
            && layers.len() == 1
            && self.textured_bsdf(si).is_none()
            && self
                .scene
                .lights
                .iter()
                .any(|l| matches!(l, crate::light::Light::Area(_))))
        .then(|| boundary.smooth_dielectric_eta())
        .flatten();
        // Whether the current segment starts at a scattering point, the phase function's
        // density of its direction there, and the hero ratios r at that point.
        let mut from_scatter = false;
        let mut exit_phase = 0.0f64;
        let mut r_at_scatter = r;
        // The probability that the connection was tried at that point.
        let mut nee_chance = 1.0f64;
        let mut dir = inside;
        // Segments start exactly on the wall (skipping its own triangle) or at a scattering
        // point, never at an offset origin: free paths are measured from where light is.
        let mut ray = Ray::new(si.p, dir, f32::INFINITY);
        let mut skip = si.triangle;
        // The wall ahead of the segment the current scattering point was placed on.
        let mut last_wall: Option<Hit> = None;
        // For a segment that starts on a wall: the conservatively offset origin, tried if the
        // exact start finds nothing (near an edge, rounding can put the start outside the
        // neighbouring facet's plane).
        let mut retry_from = Some(si.offset_origin(dir));
        let mut steps = 0u64;
        // A ball around an earlier scattering point that no surface enters (centre, radius in
        // scene units): a free flight that starts and ends inside it meets no wall, so it
        // needs no ray (a segment between two points of a ball lies in it). Deep inside a
        // medium most steps are such; the walk makes exactly the decisions it would make by
        // tracing every step.
        let mut ball: Option<(Vec3, f32)> = None;
        // The triangle the last failed query found within the smallest useful ball.
        let mut near: Option<crate::accel::NearTriangle> = None;
        // An upper bound on the current origin's clearance (scene units): a traced step that
        // scattered short of the wall ahead is that much nearer to it than the wall's distance.
        let mut room = f32::INFINITY;
        // The current segment's free path, when drawn before its ray is traced.
        let mut drawn_t_mm: Option<f64> = None;
        loop {
            let sh = sigma_t[hero];
            let mut inside_ball = false;
            if skip == u32::MAX && self.scene.integrator.walk_clearance {
                let t_mm =
                    *drawn_t_mm.get_or_insert_with(|| -(1.0 - sampler.next_1d() as f64).ln() / sh);
                let end = ray.at((t_mm / mm) as f32);
                let covers =
                    |b: (Vec3, f32)| ray.origin.distance(b.0) < b.1 && end.distance(b.0) < b.1;
                let mfp = (1.0 / (sh * mm)) as f32;
                // Balls of 2 to 8 free paths (measured on `scenes/harness/marble.toml`,
                // single-threaded: 5.1 s tracing every step, 2.9 s with these bounds, 3.3 s
                // with 16): a narrower ball holds too few steps to repay its query, a wider
                // one costs more to prove than its extra steps save. A wall known to be
                // nearer than 2 free paths ahead skips the query; so does the triangle that
                // the last failed query found, if it is still that near: the query would fail
                // again, so there is no ball, as it would have answered (one triangle's
                // distance, where a failing query searches many: on the marble harness scene
                // 40% of the queries, 2–8% of the time).
                let min_ball = BALL_MIN_FREE_PATHS * mfp;
                if !ball.is_some_and(covers) && room >= min_ball {
                    if near.is_some_and(|n| self.scene.accel.is_within(n, ray.origin, min_ball)) {
                        ball = None;
                    } else {
                        match self.clearance(ray.origin, min_ball, BALL_MAX_FREE_PATHS * mfp) {
                            Ok(b) => {
                                ball = Some(b);
                                near = None;
                            }
                            Err(n) => {
                                ball = None;
                                near = Some(n);
                            }
                        }
                    }
                }
                inside_ball = ball.is_some_and(covers);
            }
            let hit = if inside_ball {
                self.stats.untraced_steps += 1;
                None
            } else {
                // A segment from a scattering point with no wall in rounding reach behind it
                // need only be traced as far as its free path, plus a margin: a wall beyond
                // that changes nothing now, and without one the next scattering point lies
                // that margin inside the surface, beyond rounding's reach. (A ray to infinity
                // visits every box along the whole chord.)
                let short_tmax = drawn_t_mm
                    .filter(|_| skip == u32::MAX && last_wall.is_none())
                    .map(|t_mm| {
                        let t = (t_mm / mm) as f32;
                        t + rounding_margin(t, ray.origin, ray.at(t))
                    });
                let traced = Ray {
                    tmax: short_tmax.unwrap_or(ray.tmax),
                    ..ray
                };
                let hit = match (self.trace_skipping(&traced, skip), last_wall) {
                    (Some(h), _) => Some(h),
                    (None, _) if short_tmax.is_some() => None,
                    // Inside a closed mesh every ray meets a wall. None from a scattering point
                    // means rounding put it a hair beyond the wall its segment was heading for
                    // (a free path of 0.1 µm is a few hundred ulps of the coordinates): the walk
                    // is on that wall. Heading back in, it goes on from there; else it meets the
                    // wall at distance 0.
                    (None, Some(w)) => {
                        let wall = self.scene.surface(&w);
                        let interface = self.scene.geometry.triangle_interface[w.triangle as usize];
                        last_wall = None;
                        if interface == 0 && dir.dot(outward(wall.ng)) < 0.0 {
                            from_scatter = false;
                            ray = Ray::new(wall.p, dir, f32::INFINITY);
                            skip = w.triangle;
                            retry_from = Some(wall.offset_origin(dir));
                            continue;
                        }
                        Some(Hit { t: 0.0, ..w })
                    }
                    (None, None) => {
                        if let Some(origin) = retry_from.take() {
                            ray = Ray::new(origin, dir, f32::INFINITY);
                            skip = u32::MAX;
                            continue;
                        }
                        self.stats.walks_escaped += 1;
                        return None;
                    }
                };
                retry_from = None;
                hit
            };
            let t_mm = drawn_t_mm
                .take()
                .unwrap_or_else(|| -(1.0 - sampler.next_1d() as f64).ln() / sh);
            let hit = match hit {
                Some(h) if t_mm >= h.t as f64 * mm => h,
                wall_ahead => {
                    // A scattering event inside: the hero's density σt,h e^{−σt,h t} divides both
                    // the channels' σs,c e^{−σt,c t} and their densities, as exponent differences
                    // so that neither under- nor overflows alone.
                    for c in 0..3 {
                        let e = (-(sigma_t[c] - sh) * t_mm).exp();
                        f[c] *= layers[k].sigma_s_per_mm[c] / sh * e;
                        r[c] *= sigma_t[c] / sh * e;
                    }
                    rescale(&mut f, &mut r);
                    *beta = beta_in * throughput(&f, &r);
                    self.stats.walk_steps += 1;
                    steps += 1;
                    if steps > crate::reference::random_walk::MAX_WALK_STEPS {
                        self.stats.walks_cut += 1;
                        return None;
                    }
                    let rr = beta.max_component();
                    if rr < 1.0 {
                        if sampler.next_1d() >= rr {
                            return None;
                        }
                        beta_in /= rr;
                        *beta /= rr;
                    }
                    if !beta.is_valid_radiance() {
                        return None;
                    }
                    let x = ray.origin + ray.dir * (t_mm / mm) as f32;
                    if let Some(eta) = refracted_nee {
                        // The connection costs about three rays, where a step inside a ball
                        // costs none, and the walk's successive points see the lamp alike:
                        // it is tried at one point in 32, fewer deep inside a ball (light
                        // through the boundary falls off as e^{−σt d}), and its density and
                        // the exits' weights count that chance.
                        let sigma_min = sigma_t.iter().fold(f64::INFINITY, |a, &b| a.min(b)) * mm;
                        let clear =
                            ball.map_or(0.0, |(c, radius)| (radius - x.distance(c)).max(0.0));
                        let q = (REFRACTED_NEE_CHANCE * (1.0 - sigma_min * clear as f64).exp())
                            .min(1.0);
                        nee_chance = q;
                        if q >= 1.0 || (sampler.next_1d() as f64) < q {
                            *l += self.refracted_light(
                                x,
                                dir,
                                si.object,
                                (eta, flipped, q),
                                layers[k].g,
                                (beta_in, &f, &r),
                                sigma_t.map(|s| s * mm),
                                sampler,
                            );
                        }
                    }
                    let cos = crate::reference::random_walk::sample_hg_cos(
                        layers[k].g,
                        sampler.next_1d() as f64,
                    );
                    exit_phase = crate::profile::single::henyey_greenstein(cos, layers[k].g);
                    from_scatter = true;
                    r_at_scatter = r;
                    let cos = cos as f32;
                    let phi = 2.0 * std::f32::consts::PI * sampler.next_1d();
                    let f = Frame::from_normal(dir);
                    let sin = (1.0 - cos * cos).max(0.0).sqrt();
                    dir = f
                        .to_world(Vec3::new(sin * phi.cos(), sin * phi.sin(), cos))
                        .normalize();
                    let t = (t_mm / mm) as f32;
                    room = wall_ahead.map_or(f32::INFINITY, |h| h.t - t);
                    // Kept only where rounding can put the new point beyond it.
                    let margin = rounding_margin(t, ray.origin, x);
                    last_wall = wall_ahead.filter(|h| h.t - t <= margin);
                    ray = Ray::new(x, dir, f32::INFINITY);
                    skip = u32::MAX;
                    continue;
                }
            };
            let dist_mm = hit.t as f64 * mm;
            // The boundary: weight by the probability of getting there without a collision.
            // The probability of flying that far, e^{−σt d}, likewise over the hero's.
            for c in 0..3 {
                let e = (-(sigma_t[c] - sh) * dist_mm).exp();
                f[c] *= e;
                r[c] *= e;
            }
            rescale(&mut f, &mut r);
            *beta = beta_in * throughput(&f, &r);
            let wall = self.scene.surface(&hit);
            if wall.object != si.object {
                return None; // another object inside this one: not simulated
            }
            let interface = self.scene.geometry.triangle_interface[hit.triangle as usize] as usize;
            if interface != 0 {
                // Between layers interface − 1 (on the side its normal faces) and interface:
                // index-matched, so the walk goes straight on, in the layer it enters, with a
                // fresh free path (exact: flights are memoryless).
                k = if dir.dot(outward(wall.ng)) < 0.0 {
                    interface
                } else {
                    interface - 1
                };
                k = k.min(layers.len() - 1);
                sigma_t = layers[k].sigma_t_per_mm();
                from_scatter = false;
                ray = Ray::new(wall.p, dir, f32::INFINITY);
                skip = hit.triangle;
                last_wall = None;
                retry_from = Some(wall.offset_origin(dir));
                continue;
            }
            // The walk meets the mesh as it is, facets and all: the geometric normal, so that a
            // reflection always turns back into the solid (a shading normal can send a grazing
            // total internal reflection out through the facet it came from).
            let ng_out = outward(wall.ng);
            let wall_frame = Frame::from_normal(ng_out);
            // A textured boundary (a roughness map) is evaluated where the walk meets it.
            let wall_bsdf = self.textured_bsdf(&wall);
            let boundary = wall_bsdf.as_deref().unwrap_or(boundary);
            let wo_local = wall_frame.to_local(-dir);
            if boundary.flags().has_non_delta() {
                // Next-event estimation through a rough boundary: the wall is an ordinary
                // surface vertex whose transmission lobe sees the lights outside, weighted by
                // the power heuristic against the boundary sample below (which, if it leaves,
                // carries its pdf to the emitter it meets). A smooth boundary has no such
                // connection: its refraction is a delta lobe.
                let direct = self.direct_light(&wall, sampler, |wi| {
                    let wi_local = wall_frame.to_local(wi);
                    (wi.dot(ng_out) > 0.0 && wi_local.z > 0.0).then(|| {
                        let (f, pdf) =
                            boundary.eval_pdf(wo_local, wi_local, TransportMode::Importance);
                        (f * wi_local.z, pdf)
                    })
                });
                *l += *beta * direct;
            }
            let out = boundary.sample(
                wo_local,
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Importance,
            )?;
            beta_in *= out.weight();
            *beta = beta_in * throughput(&f, &r);
            let next_dir = wall_frame.to_world(out.wi_local);
            if out.lobe.contains(LobeFlags::TRANSMISSION) {
                if let (Some(eta), true) = (refracted_nee, from_scatter) {
                    self.walk_exit = Some(super::walk_nee::WalkExit {
                        x: ray.origin,
                        object: si.object,
                        triangle: hit.triangle,
                        phase: exit_phase,
                        r: r_at_scatter,
                        chance: nee_chance,
                        sigma_t_per_unit: sigma_t.map(|s| s * mm),
                        eta,
                        flipped,
                    });
                }
                return Some(Continuation {
                    ray: wall.spawn_ray(next_dir),
                    pdf: out.pdf,
                    delta: out.is_delta(),
                    eta_scale: 1.0,
                });
            }
            dir = next_dir;
            from_scatter = false;
            ray = Ray::new(wall.p, dir, f32::INFINITY);
            skip = wall.triangle;
            last_wall = None;
            retry_from = Some(wall.offset_origin(dir));
        }
    }
}
