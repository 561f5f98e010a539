//! Unidirectional path tracing with next-event estimation, multiple importance sampling of
//! light and BSDF samples by the power heuristic (Veach & Guibas 1995, "Optimally Combining
//! Sampling Techniques for Monte Carlo Rendering", SIGGRAPH, section 4), and Russian roulette
//! on throughput (Arvo & Kirk 1990, "Particle Transport and Image Synthesis", section 3.3).
//!
//! At a translucent surface the boundary BSDF decides between reflection and transmission;
//! transmission hands the path to the BSSRDF: a probe chord proposed by the material is
//! traced through the BVH here, an exit point is chosen among its crossings with the same
//! object, and the path leaves it through the normalized Fresnel exit lobe (direct light by
//! next-event estimation, continuation by cosine sampling).

use crate::accel::{Hit, Ray};
use crate::bsdf::{LobeFlags, TransportMode};
use crate::bssrdf::Subsurface;
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{
    Frame, Sampler, cosine_hemisphere_pdf, power_heuristic, square_to_cosine_hemisphere,
};
use crate::scene::{Scene, SurfaceHit};
use glam::Vec3;

/// Counters a path tracer keeps; summed over tiles into the render summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceStats {
    /// Closest-hit rays (camera and bounce rays).
    pub closest_rays: u64,
    /// Shadow rays of next-event estimation.
    pub shadow_rays: u64,
    /// BSSRDF probe chords traced (all-hits queries).
    pub probe_rays: u64,
    /// Probes that found an exit point.
    pub exits_found: u64,
    /// Single-scattering points marched inside translucent objects.
    pub single_scatter_samples: u64,
    /// Scattering events of volumetric random walks.
    pub walk_steps: u64,
    /// Walks ended at the step bound (`MAX_WALK_STEPS` scattering events).
    pub walks_cut: u64,
    /// Walks that found no wall ahead: rounding put them outside an open or self-touching
    /// mesh. They are ended (their light is lost), and counted so that a render can say so.
    pub walks_escaped: u64,
}

impl TraceStats {
    pub fn rays(&self) -> u64 {
        self.closest_rays + self.shadow_rays + self.probe_rays
    }
    pub fn add(&mut self, o: &TraceStats) {
        self.closest_rays += o.closest_rays;
        self.shadow_rays += o.shadow_rays;
        self.probe_rays += o.probe_rays;
        self.exits_found += o.exits_found;
        self.single_scatter_samples += o.single_scatter_samples;
        self.walk_steps += o.walk_steps;
        self.walks_cut += o.walks_cut;
        self.walks_escaped += o.walks_escaped;
    }
}

/// Whether the shading frame and the geometry agree that `wi` is a reflection of `wo` (same
/// side) or a transmission (opposite sides). Where they disagree the shading normal would send
/// light through an opaque surface: a viewer on the geometric front whose shading normal faces
/// away gets, from a two-sided BSDF, reflections below the shading plane, and those that point
/// into the object would bounce inside it (with Cook-Torrance's 4× normalization and F ≈ 1 at
/// ior 10 the throughput grew to 1e7).
fn same_event(ng: Vec3, wo_world: Vec3, wi_world: Vec3, wo_local: Vec3, wi_local: Vec3) -> bool {
    let geometric_reflection = (wo_world.dot(ng) > 0.0) == (wi_world.dot(ng) > 0.0);
    let shading_reflection = (wo_local.z > 0.0) == (wi_local.z > 0.0);
    geometric_reflection == shading_reflection
}

/// Sees every ray the integrator traces. The default does nothing and compiles away; the
/// benchmark records the renderer's own rays with it.
pub trait RayObserver {
    fn closest(&mut self, _ray: &Ray) {}
    fn shadow(&mut self, _ray: &Ray) {}
}

pub struct NoObserver;
impl RayObserver for NoObserver {}

pub struct PathTracer<'a, O: RayObserver = NoObserver> {
    scene: &'a Scene,
    pub stats: TraceStats,
    pub observer: O,
    /// Reused buffer for the crossings of a probe chord.
    probe_hits: Vec<Hit>,
}

impl<'a> PathTracer<'a, NoObserver> {
    pub fn new(scene: &'a Scene) -> Self {
        PathTracer::with_observer(scene, NoObserver)
    }
}

/// What a scattering event hands to the next segment of the path.
struct Continuation {
    ray: Ray,
    pdf: f32,
    delta: bool,
    eta_scale: f32,
}

/// How a path meets a translucent object's boundary.
enum Entry {
    /// The boundary reflected it: continue outside.
    Reflected(Continuation),
    /// It went in along `inside`; `frame` has the outward normal at the entry.
    Entered {
        frame: Frame,
        flipped: bool,
        inside: Vec3,
    },
}

/// The boundary of a translucent object, met from outside. The outside is where the path came
/// from, so a mesh whose normals point inwards is read consistently (the same `flipped`
/// applies at its exit). Importance transport: the 1/η² of entering and the η² of leaving
/// through the same interface cancel, so neither is applied. `geometric` meets the facet as
/// it is (the random walk's choice: a direction refracted about a shading normal can point
/// out of the facet it entered).
fn enter(
    si: &SurfaceHit,
    wo_world: Vec3,
    boundary: &crate::bsdf::Bsdf,
    beta: &mut Rgb,
    sampler: &mut Sampler,
    geometric: bool,
) -> Option<Entry> {
    let n = if geometric { si.ng } else { si.ns };
    let flipped = n.dot(wo_world) < 0.0;
    let frame = Frame::from_normal(if flipped { -n } else { n });
    let bs = boundary.sample(
        frame.to_local(wo_world),
        sampler.next_1d(),
        sampler.next_2d(),
        TransportMode::Importance,
    )?;
    *beta *= bs.weight();
    let dir = frame.to_world(bs.wi_local);
    if !bs.lobe.contains(LobeFlags::TRANSMISSION) {
        return Some(Entry::Reflected(Continuation {
            ray: si.spawn_ray(dir),
            pdf: bs.pdf,
            delta: bs.is_delta(),
            eta_scale: 1.0,
        }));
    }
    Some(Entry::Entered {
        frame,
        flipped,
        inside: dir,
    })
}

impl<'a, O: RayObserver> PathTracer<'a, O> {
    pub fn with_observer(scene: &'a Scene, observer: O) -> Self {
        PathTracer {
            scene,
            stats: TraceStats::default(),
            observer,
            probe_hits: Vec::new(),
        }
    }

    fn trace(&mut self, ray: &Ray) -> Option<Hit> {
        self.stats.closest_rays += 1;
        self.observer.closest(ray);
        self.scene.intersect(ray)
    }

    /// As `trace`, on any triangle but `skip`, however close (the walk's query).
    fn trace_skipping(&mut self, ray: &Ray, skip: u32) -> Option<Hit> {
        self.stats.closest_rays += 1;
        self.observer.closest(ray);
        self.scene.intersect_skipping(ray, skip)
    }

    fn unoccluded(&mut self, ray: &Ray) -> bool {
        self.stats.shadow_rays += 1;
        self.observer.shadow(ray);
        !self.scene.occluded(ray)
    }

    /// Next-event estimation at `si`: one light chosen by the scene's selection distribution,
    /// its contribution f·|cos|·Li/pdf weighted against `scatter_pdf` by the power heuristic.
    /// `f_cos` gives f·|cos θi| for a world direction, or None where the surface cannot
    /// scatter into it (wrong side, light leak between shading and geometric normals).
    fn direct_light(
        &mut self,
        si: &SurfaceHit,
        sampler: &mut Sampler,
        f_cos: impl Fn(Vec3) -> Option<Rgb>,
        scatter_pdf: impl Fn(Vec3) -> f32,
    ) -> Rgb {
        let u_light = sampler.next_1d();
        let u_point = sampler.next_2d();
        if !self.scene.integrator.light_sampling {
            return Rgb::BLACK;
        }
        let Some(distribution) = &self.scene.light_distribution else {
            return Rgb::BLACK;
        };
        let (light_index, pmf, _) = distribution.sample_discrete(u_light);
        let Some(ls) = self.scene.lights[light_index].sample_li(si.p, u_point) else {
            return Rgb::BLACK;
        };
        let Some(f) = f_cos(ls.wi) else {
            return Rgb::BLACK;
        };
        if f.is_black() {
            return Rgb::BLACK;
        }
        let shadow = if ls.distance.is_finite() {
            si.spawn_ray_to(si.p + ls.wi * ls.distance)
        } else {
            si.spawn_ray(ls.wi)
        };
        if !self.unoccluded(&shadow) {
            return Rgb::BLACK;
        }
        let pdf_light = pmf as f32 * ls.pdf;
        let w = if ls.is_delta {
            1.0
        } else {
            power_heuristic(pdf_light, scatter_pdf(ls.wi))
        };
        f * ls.li * (w / pdf_light)
    }

    /// Radiance arriving at the camera along `ray`.
    pub fn radiance(&mut self, mut ray: Ray, sampler: &mut Sampler) -> Rgb {
        let scene = self.scene;
        let settings = scene.integrator;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        // Emission seen directly or through delta lobes has no competing light sample.
        let mut prev_delta = true;
        let mut prev_pdf = 0.0f32;
        // Product of η² over refractions: Russian roulette acts on throughput without the
        // radiance scaling of refraction (pbrt-v4 section 13.1.6).
        let mut eta_scale = 1.0f32;
        let mut bounces = 0u32;
        loop {
            let Some(hit) = self.trace(&ray) else {
                if let Some((index, env)) = scene.environment() {
                    let le = env.eval(ray.dir);
                    let w = if prev_delta || !settings.light_sampling {
                        1.0
                    } else {
                        power_heuristic(prev_pdf, scene.light_pmf(index) * env.pdf(ray.dir))
                    };
                    l += beta * le * w;
                }
                break;
            };
            let si = scene.surface(&hit);
            let object = &scene.objects[si.object as usize];
            if let Some(light_index) = object.light {
                if let Light::Area(area) = &scene.lights[light_index as usize] {
                    let le = area.emitted(si.ng, -ray.dir);
                    if !le.is_black() {
                        let w = if prev_delta || !settings.light_sampling {
                            1.0
                        } else {
                            power_heuristic(
                                prev_pdf,
                                scene.light_pmf(light_index)
                                    * area.pdf_solid_angle(si.t, ray.dir, si.ng),
                            )
                        };
                        l += beta * le * w;
                    }
                }
            }
            if bounces >= settings.max_depth {
                break;
            }
            let material = &scene.materials[object.material as usize];
            let Some(next) = (match (&material.subsurface, &material.volume) {
                (Some(ss), _) => self.scatter_translucent(
                    &si,
                    -ray.dir,
                    material.bsdf.as_ref(),
                    ss,
                    &mut beta,
                    &mut l,
                    sampler,
                ),
                (None, Some(volume)) => self.scatter_volume(
                    &si,
                    -ray.dir,
                    material.bsdf.as_ref(),
                    volume,
                    &mut beta,
                    &mut l,
                    sampler,
                ),
                (None, None) => self.scatter_surface(
                    &si,
                    -ray.dir,
                    material.bsdf.as_ref(),
                    &mut beta,
                    &mut l,
                    sampler,
                ),
            }) else {
                break;
            };
            ray = next.ray;
            prev_pdf = next.pdf;
            prev_delta = next.delta;
            eta_scale *= next.eta_scale;
            bounces += 1;

            if settings.russian_roulette && bounces >= settings.rr_start_depth {
                let rr = (beta * eta_scale).max_component();
                if rr < 1.0 {
                    let q = (1.0 - rr).max(0.0);
                    if sampler.next_1d() < q {
                        break;
                    }
                    beta /= 1.0 - q;
                }
            }
            if !beta.is_valid_radiance() || beta.is_black() {
                break;
            }
        }
        l
    }

    /// An opaque (or clear) surface: direct light through the BSDF, then a BSDF sample.
    fn scatter_surface(
        &mut self,
        si: &SurfaceHit,
        wo_world: Vec3,
        bsdf: Option<&crate::bsdf::Bsdf>,
        beta: &mut Rgb,
        l: &mut Rgb,
        sampler: &mut Sampler,
    ) -> Option<Continuation> {
        let bsdf = bsdf?;
        let frame = Frame::from_normal(si.ns);
        let wo_local = frame.to_local(wo_world);
        if wo_local.z == 0.0 {
            return None;
        }
        if bsdf.flags().has_non_delta() {
            let ng = si.ng;
            let direct = self.direct_light(
                si,
                sampler,
                |wi| {
                    let wi_local = frame.to_local(wi);
                    same_event(ng, wo_world, wi, wo_local, wi_local).then(|| {
                        bsdf.eval(wo_local, wi_local, TransportMode::Radiance) * wi_local.z.abs()
                    })
                },
                |wi| bsdf.pdf(wo_local, frame.to_local(wi)),
            );
            *l += *beta * direct;
        } else {
            // Keep the random streams aligned whatever the BSDF.
            sampler.next_1d();
            sampler.next_2d();
        }
        let bs = bsdf.sample(
            wo_local,
            sampler.next_1d(),
            sampler.next_2d(),
            TransportMode::Radiance,
        )?;
        let wi_world = frame.to_world(bs.wi_local);
        if !same_event(si.ng, wo_world, wi_world, wo_local, bs.wi_local) {
            return None;
        }
        *beta *= bs.weight();
        let eta_scale = if bs.lobe.contains(LobeFlags::TRANSMISSION) {
            bs.eta * bs.eta
        } else {
            1.0
        };
        Some(Continuation {
            ray: si.spawn_ray(wi_world),
            pdf: bs.pdf,
            delta: bs.is_delta(),
            eta_scale,
        })
    }

    /// A translucent surface: the boundary reflects (as any surface), or transmits into the
    /// medium, whose light leaves again at an exit point found by probe sampling.
    #[allow(clippy::too_many_arguments)]
    fn scatter_translucent(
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
        let (frame, flipped, inside) = match enter(si, wo_world, boundary, beta, sampler, false)? {
            Entry::Reflected(c) => return Some(c),
            Entry::Entered {
                frame,
                flipped,
                inside,
            } => (frame, flipped, inside),
        };
        let outward = |n: Vec3| if flipped { -n } else { n };

        // The light that crosses the object without scattering (what makes an object much
        // smaller than a mean free path look clear rather than dark): trace the refracted ray
        // to the far side; pass through with probability e^{−σt′ℓ} averaged over channels,
        // else diffuse, each branch weighted by its own per-channel fraction.
        let inner = si.spawn_ray(inside);
        let far_hit = self.trace(&inner);
        let length = far_hit.map_or(f32::INFINITY, |h| h.t);
        if let Some(single) = &ss.single {
            let added = self.single_scattering(si, inside, length, ss, single, sampler);
            *l += *beta * added;
        }
        let pass = ss.unscattered(length);
        let p_pass = ((pass[0] + pass[1] + pass[2]) / 3.0) as f32;
        if p_pass > 0.0 && sampler.next_1d() < p_pass {
            let far = self.scene.surface(&far_hit?);
            if far.object != si.object {
                return None;
            }
            *beta *= Rgb::new(pass[0] as f32, pass[1] as f32, pass[2] as f32) / p_pass;
            let far_frame = Frame::from_normal(outward(far.ns));
            let out = boundary.sample(
                far_frame.to_local(-inside),
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Importance,
            )?;
            if !out.lobe.contains(LobeFlags::TRANSMISSION) {
                return None; // reflected back inside: left to the diffuse branch's share
            }
            *beta *= out.weight();
            let dir = far_frame.to_world(out.wi_local);
            return Some(Continuation {
                ray: far.spawn_ray(dir),
                pdf: out.pdf,
                delta: out.is_delta(),
                eta_scale: 1.0,
            });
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

        // Probe for an exit point: the chord the material proposes, traced here.
        let probe = ss.propose(
            si.p,
            &frame,
            sampler.next_1d(),
            sampler.next_1d(),
            sampler.next_1d(),
        )?;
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
        let pdf = ss.pdf_mm2(si.p, &frame, exit.p, ng_out, count);
        let sp = ss.profile_rgb(si.p, frame.n, exit.p, n_out);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = Rgb::new(
            (sp[0] / pdf) as f32,
            (sp[1] / pdf) as f32,
            (sp[2] / pdf) as f32,
        );
        if !weight.is_valid_radiance() {
            return None;
        }
        *beta *= weight;

        // Leave through the exit lobe Sw: direct light, then a cosine-sampled continuation.
        let exit_frame = Frame::from_normal(n_out);
        let direct = self.direct_light(
            &exit,
            sampler,
            |wi| {
                let cos = wi.dot(n_out);
                ((wi.dot(ng_out) > 0.0) && cos > 0.0).then(|| Rgb::splat(ss.exit_lobe(cos) * cos))
            },
            |wi| cosine_hemisphere_pdf(wi.dot(n_out)),
        );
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

    /// Jensen et al. 2001's single-scattering term, in the scene: a point is drawn along the
    /// refracted ray inside the object (distance t from the one-sample MIS mixture of the
    /// channels' σt e^{−σt t}), a light is sampled from it, and the connection leaves through
    /// the real boundary, found with the BVH: Fresnel transmission there and attenuation
    /// e^{−σt s} over the true distance s inside. The contribution per channel is
    /// σs e^{−σt t}·p(cos)·e^{−σt s}·(1 − F)·Li/(pdf_light·pdf_t), p Henyey-Greenstein.
    fn single_scattering(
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
    fn scatter_volume(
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
        let (flipped, inside) = match enter(si, wo_world, boundary, beta, sampler, true)? {
            Entry::Reflected(c) => return Some(c),
            Entry::Entered {
                flipped, inside, ..
            } => (flipped, inside),
        };
        let outward = |n: Vec3| if flipped { -n } else { n };
        let mm = volume.scale_mm_per_unit;
        // The layer the walk is in (0 just under the surface).
        let mut k = 0usize;
        let mut sigma_t = volume.layers[0].sigma_t_per_mm();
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
        loop {
            let hit = match (self.trace_skipping(&ray, skip), last_wall) {
                (Some(h), _) => h,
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
                        ray = Ray::new(wall.p, dir, f32::INFINITY);
                        skip = w.triangle;
                        retry_from = Some(wall.offset_origin(dir));
                        continue;
                    }
                    Hit { t: 0.0, ..w }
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
            let dist_mm = hit.t as f64 * mm;
            let t_mm = -(1.0 - sampler.next_1d() as f64).ln() / sigma_t[hero];
            let sh = sigma_t[hero];
            if t_mm < dist_mm {
                // A scattering event inside: the hero's density σt,h e^{−σt,h t} divides both
                // the channels' σs,c e^{−σt,c t} and their densities, as exponent differences
                // so that neither under- nor overflows alone.
                for c in 0..3 {
                    let e = (-(sigma_t[c] - sh) * t_mm).exp();
                    f[c] *= volume.layers[k].sigma_s_per_mm[c] / sh * e;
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
                let cos = crate::reference::random_walk::sample_hg_cos(
                    volume.layers[k].g,
                    sampler.next_1d() as f64,
                ) as f32;
                let phi = 2.0 * std::f32::consts::PI * sampler.next_1d();
                let f = Frame::from_normal(dir);
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                dir = f
                    .to_world(Vec3::new(sin * phi.cos(), sin * phi.sin(), cos))
                    .normalize();
                ray = Ray::new(x, dir, f32::INFINITY);
                skip = u32::MAX;
                last_wall = Some(hit);
                continue;
            }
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
                k = k.min(volume.layers.len() - 1);
                sigma_t = volume.layers[k].sigma_t_per_mm();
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
            let wo_local = wall_frame.to_local(-dir);
            if boundary.flags().has_non_delta() {
                // Next-event estimation through a rough boundary: the wall is an ordinary
                // surface vertex whose transmission lobe sees the lights outside, weighted by
                // the power heuristic against the boundary sample below (which, if it leaves,
                // carries its pdf to the emitter it meets). A smooth boundary has no such
                // connection: its refraction is a delta lobe.
                let direct = self.direct_light(
                    &wall,
                    sampler,
                    |wi| {
                        let wi_local = wall_frame.to_local(wi);
                        (wi.dot(ng_out) > 0.0 && wi_local.z > 0.0).then(|| {
                            boundary.eval(wo_local, wi_local, TransportMode::Importance)
                                * wi_local.z
                        })
                    },
                    |wi| boundary.pdf(wo_local, wall_frame.to_local(wi)),
                );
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
                return Some(Continuation {
                    ray: wall.spawn_ray(next_dir),
                    pdf: out.pdf,
                    delta: out.is_delta(),
                    eta_scale: 1.0,
                });
            }
            dir = next_dir;
            ray = Ray::new(wall.p, dir, f32::INFINITY);
            skip = wall.triangle;
            last_wall = None;
            retry_from = Some(wall.offset_origin(dir));
        }
    }
}
