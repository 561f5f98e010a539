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
//!
//! Next-event estimation and the weighting of emitter hits live in `emitters`; a surface-only
//! scene's paths go through the same steps as a wavefront (`wavefront`).

use crate::accel::{Hit, Ray};
use crate::bsdf::{LobeFlags, TransportMode};
use crate::color::Rgb;
use crate::math::{Frame, Sampler};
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
    /// Clearance queries of random walks (distance to the nearest surface).
    pub clearance_queries: u64,
    /// Walk steps taken inside a clearance ball, with no ray.
    pub untraced_steps: u64,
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
        self.clearance_queries += o.clearance_queries;
        self.untraced_steps += o.untraced_steps;
    }
}

/// Whether the shading frame and the geometry agree that `wi` is a reflection of `wo` (same
/// side) or a transmission (opposite sides). Where they disagree the shading normal would send
/// light through an opaque surface: a viewer on the geometric front whose shading normal faces
/// away gets, from a two-sided BSDF, reflections below the shading plane, and those that point
/// into the object would bounce inside it (with Cook-Torrance's 4× normalization and F ≈ 1 at
/// ior 10 the throughput grew to 1e7).
pub(super) fn same_event(
    ng: Vec3,
    wo_world: Vec3,
    wi_world: Vec3,
    wo_local: Vec3,
    wi_local: Vec3,
) -> bool {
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
    pub(super) scene: &'a Scene,
    pub stats: TraceStats,
    pub observer: O,
    /// Reused buffer for the crossings of a probe chord.
    pub(super) probe_hits: Vec<Hit>,
    /// Set by a random walk that left straight from a scattering point through a smooth
    /// boundary; the next trace's emitter hit weighs itself with it.
    pub(super) walk_exit: Option<super::walk_nee::WalkExit>,
}

impl<'a> PathTracer<'a, NoObserver> {
    pub fn new(scene: &'a Scene) -> Self {
        PathTracer::with_observer(scene, NoObserver)
    }
}

/// What a scattering event hands to the next segment of the path.
pub(super) struct Continuation {
    pub(super) ray: Ray,
    pub(super) pdf: f32,
    pub(super) delta: bool,
    pub(super) eta_scale: f32,
}

/// How a path meets a translucent object's boundary.
pub(super) enum Entry {
    /// The boundary reflected it: continue outside.
    Reflected(Continuation),
    /// It went in.
    Entered(Entered),
}

/// A path that went into a translucent object: along `inside`, `frame` has the outward normal
/// at the entry, `flipped` whether that is the mesh's normal turned.
pub(super) struct Entered {
    pub(super) frame: Frame,
    pub(super) flipped: bool,
    pub(super) inside: Vec3,
}

/// The boundary of a translucent object, met from outside. The outside is where the path came
/// from, so a mesh whose normals point inwards is read consistently (the same `flipped`
/// applies at its exit). Importance transport: the 1/η² of entering and the η² of leaving
/// through the same interface cancel, so neither is applied. `geometric` meets the facet as
/// it is (the random walk's choice: a direction refracted about a shading normal can point
/// out of the facet it entered).
pub(super) fn enter(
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
    Some(Entry::Entered(Entered {
        frame,
        flipped,
        inside: dir,
    }))
}

impl<'a, O: RayObserver> PathTracer<'a, O> {
    pub fn with_observer(scene: &'a Scene, observer: O) -> Self {
        PathTracer {
            scene,
            stats: TraceStats::default(),
            observer,
            probe_hits: Vec::new(),
            walk_exit: None,
        }
    }

    pub(super) fn trace(&mut self, ray: &Ray) -> Option<Hit> {
        self.stats.closest_rays += 1;
        self.observer.closest(ray);
        self.scene.intersect(ray)
    }

    /// As `trace`, on any triangle but `skip`, however close (the walk's query).
    pub(super) fn trace_skipping(&mut self, ray: &Ray, skip: u32) -> Option<Hit> {
        self.stats.closest_rays += 1;
        self.observer.closest(ray);
        self.scene.intersect_skipping(ray, skip)
    }

    /// A ball around `p` that no surface enters, of radius at least `min_useful` and at most
    /// `max_useful`, or the triangle found nearer (see `Accel::clearance`).
    pub(super) fn clearance(
        &mut self,
        p: Vec3,
        min_useful: f32,
        max_useful: f32,
    ) -> Result<(Vec3, f32), crate::accel::NearTriangle> {
        self.stats.clearance_queries += 1;
        self.scene
            .accel
            .clearance(p, min_useful, max_useful)
            .map(|r| (p, r))
    }

    /// The BSDF at `hit` if its material is textured (None otherwise: the caller's BSDF holds).
    pub(super) fn textured_bsdf(
        &self,
        hit: &SurfaceHit,
    ) -> Option<std::borrow::Cow<'a, crate::bsdf::Bsdf>> {
        let scene: &'a crate::scene::Scene = self.scene;
        let material = &scene.materials[scene.objects[hit.object as usize].material as usize];
        material.maps.as_ref()?;
        material.bsdf_at(hit.uv)
    }

    pub(super) fn unoccluded(&mut self, ray: &Ray) -> bool {
        self.stats.shadow_rays += 1;
        self.observer.shadow(ray);
        !self.scene.occluded(ray)
    }

    /// Radiance arriving at the camera along `ray`.
    pub fn radiance(&mut self, ray: Ray, sampler: &mut Sampler) -> Rgb {
        // Emission seen directly has no competing light sample.
        self.radiance_from(ray, sampler, true, 0.0, 0)
    }

    /// Radiance arriving along `ray` from a vertex that `bounces` scattering events into a
    /// path chose it with density `prev_pdf` (solid angle), its emitter hits weighted against
    /// that vertex's light sample unless `prev_delta` (the irradiance pass of
    /// `texture_space` continues its paths this way).
    pub fn radiance_from(
        &mut self,
        mut ray: Ray,
        sampler: &mut Sampler,
        mut prev_delta: bool,
        mut prev_pdf: f32,
        mut bounces: u32,
    ) -> Rgb {
        let scene = self.scene;
        let settings = scene.integrator;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        // Product of η² over refractions: Russian roulette acts on throughput without the
        // radiance scaling of refraction (pbrt-v4 section 13.1.6).
        let mut eta_scale = 1.0f32;
        // A walk exit belongs to the path that made it: none left by a path that roulette
        // ended just after its walk may weigh this one's first hit.
        self.walk_exit = None;
        loop {
            let walk_exit = self.walk_exit.take();
            let Some(hit) = self.trace(&ray) else {
                self.add_environment(&ray, beta, prev_delta, prev_pdf, &mut l);
                break;
            };
            let si = scene.surface(&hit);
            let object = &scene.objects[si.object as usize];
            self.add_emitted(&si, &ray, walk_exit, beta, prev_delta, prev_pdf, &mut l);
            if bounces >= settings.max_depth {
                break;
            }
            let material = &scene.materials[object.material as usize];
            let bsdf = material.bsdf_at(si.uv);
            let Some(next) = (match (&material.subsurface, &material.volume) {
                (Some(ss), _) => {
                    let scatter = if ss.texture_space.is_some() {
                        Self::scatter_texture_space
                    } else {
                        Self::scatter_translucent
                    };
                    scatter(
                        self,
                        &si,
                        -ray.dir,
                        bsdf.as_deref(),
                        ss,
                        &mut beta,
                        &mut l,
                        sampler,
                    )
                }
                (None, Some(volume)) => self.scatter_volume(
                    &si,
                    -ray.dir,
                    bsdf.as_deref(),
                    volume,
                    &mut beta,
                    &mut l,
                    sampler,
                ),
                (None, None) => {
                    self.scatter_surface(&si, -ray.dir, bsdf.as_deref(), &mut beta, &mut l, sampler)
                }
            }) else {
                break;
            };
            ray = next.ray;
            prev_pdf = next.pdf;
            prev_delta = next.delta;
            eta_scale *= next.eta_scale;
            bounces += 1;
            if !self.survives(&mut beta, eta_scale, bounces, sampler) {
                break;
            }
        }
        l
    }

    /// Russian roulette after `bounces` scattering events, on the throughput without the
    /// radiance scaling of refraction (`eta_scale`); false where the path ends (also where its
    /// throughput is black or not finite).
    pub(super) fn survives(
        &self,
        beta: &mut Rgb,
        eta_scale: f32,
        bounces: u32,
        sampler: &mut Sampler,
    ) -> bool {
        let settings = self.scene.integrator;
        if settings.russian_roulette && bounces >= settings.rr_start_depth {
            let rr = (*beta * eta_scale).max_component();
            if rr < 1.0 {
                let q = (1.0 - rr).max(0.0);
                if sampler.next_1d() < q {
                    return false;
                }
                *beta /= 1.0 - q;
            }
        }
        beta.is_valid_radiance() && !beta.is_black()
    }

    /// An opaque (or clear) surface: direct light through the BSDF, then a BSDF sample.
    pub(super) fn scatter_surface(
        &mut self,
        si: &SurfaceHit,
        wo_world: Vec3,
        bsdf: Option<&crate::bsdf::Bsdf>,
        beta: &mut Rgb,
        l: &mut Rgb,
        sampler: &mut Sampler,
    ) -> Option<Continuation> {
        self.scatter_surface_with(si, wo_world, bsdf, beta, sampler, |tracer, shadow, c| {
            if tracer.unoccluded(&shadow) {
                *l += c;
            }
        })
    }

    /// As `scatter_surface`, handing the light sample's shadow ray and the contribution it
    /// carries (throughput included) to `direct`, which traces it now or later.
    pub(super) fn scatter_surface_with(
        &mut self,
        si: &SurfaceHit,
        wo_world: Vec3,
        bsdf: Option<&crate::bsdf::Bsdf>,
        beta: &mut Rgb,
        sampler: &mut Sampler,
        direct: impl FnOnce(&mut Self, Ray, Rgb),
    ) -> Option<Continuation> {
        let bsdf = bsdf?;
        let frame = Frame::from_normal(si.ns);
        let wo_local = frame.to_local(wo_world);
        if wo_local.z == 0.0 {
            return None;
        }
        if bsdf.flags().has_non_delta() {
            let ng = si.ng;
            let u_light = sampler.next_1d();
            let u_point = sampler.next_2d();
            let sample = self.light_sample(si, u_light, u_point, |wi| {
                let wi_local = frame.to_local(wi);
                same_event(ng, wo_world, wi, wo_local, wi_local).then(|| {
                    let (f, pdf) = bsdf.eval_pdf(wo_local, wi_local, TransportMode::Radiance);
                    (f * wi_local.z.abs(), pdf)
                })
            });
            if let Some((shadow, d)) = sample {
                direct(self, shadow, *beta * d);
            }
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
}
