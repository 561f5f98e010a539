//! Path tracing of surface-only scenes a batch of paths at a time (a wavefront, after Laine,
//! Karras & Aila 2013, "Megakernels considered harmful: wavefront path tracing on GPUs"): every
//! live path's closest hit is found, then each is shaded, then the shadow rays of their light
//! samples are traced, then the next bounce. The searches run back to back, as do the shading
//! and the shadow rays, instead of alternating along one path.
//!
//! Each path draws from its own sampler in the order [`PathTracer::radiance`] draws, and adds
//! its contributions to its radiance in the same order (a light sample's shadow ray is traced
//! after the path has drawn its next direction, which no draw depends on), so every path's
//! radiance has the same bits as `radiance` gives it.

use super::path::{PathTracer, RayObserver};
use crate::accel::{Hit, Ray};
use crate::color::Rgb;
use crate::math::Sampler;

/// How many paths ahead the shading stage asks for a hit's shading record.
const AHEAD: usize = 4;

/// One path under way.
struct Path {
    ray: Ray,
    sampler: Sampler,
    beta: Rgb,
    l: Rgb,
    eta_scale: f32,
    prev_pdf: f32,
    prev_delta: bool,
    bounces: u32,
    /// Where its radiance goes in the batch's output.
    slot: usize,
}

/// A light sample's shadow ray and what it carries to path `path` (throughput included) if
/// nothing blocks it.
struct Shadow {
    path: usize,
    ray: Ray,
    contribution: Rgb,
}

/// The buffers of a wavefront, kept from batch to batch.
#[derive(Default)]
pub struct Wavefront {
    paths: Vec<Path>,
    hits: Vec<Option<Hit>>,
    shadows: Vec<Shadow>,
    alive: Vec<bool>,
}

impl Wavefront {
    /// The radiance along each camera ray of `starts` (with the sampler its path draws from)
    /// into `out`, in order: what `tracer.radiance` gives each, bit for bit. A scene that is
    /// not surface-only (a subsurface or volume material: [`crate::scene::Scene::surface_only`])
    /// has its paths traced one by one.
    pub fn radiance<O: RayObserver>(
        &mut self,
        tracer: &mut PathTracer<'_, O>,
        starts: impl IntoIterator<Item = (Ray, Sampler)>,
        out: &mut Vec<Rgb>,
    ) {
        out.clear();
        if !tracer.scene.surface_only() {
            out.extend(
                starts
                    .into_iter()
                    .map(|(ray, mut sampler)| tracer.radiance(ray, &mut sampler)),
            );
            return;
        }
        self.paths.clear();
        self.paths.extend(
            starts
                .into_iter()
                .enumerate()
                .map(|(slot, (ray, sampler))| Path {
                    ray,
                    sampler,
                    beta: Rgb::WHITE,
                    l: Rgb::BLACK,
                    eta_scale: 1.0,
                    prev_pdf: 0.0,
                    // Emission seen directly has no competing light sample.
                    prev_delta: true,
                    bounces: 0,
                    slot,
                }),
        );
        out.resize(self.paths.len(), Rgb::BLACK);
        while !self.paths.is_empty() {
            self.hits.clear();
            for path in &self.paths {
                self.hits.push(tracer.trace(&path.ray));
            }
            self.shadows.clear();
            self.alive.clear();
            for (index, (path, hit)) in self.paths.iter_mut().zip(&self.hits).enumerate() {
                // The shading record of the hit a few paths on, asked for ahead of its use.
                if let Some(Some(ahead)) = self.hits.get(index + AHEAD) {
                    tracer.scene.prefetch_shading(ahead.triangle);
                }
                let alive = advance(tracer, path, *hit, |ray, contribution| {
                    self.shadows.push(Shadow {
                        path: index,
                        ray,
                        contribution,
                    })
                });
                self.alive.push(alive);
            }
            for shadow in &self.shadows {
                if tracer.unoccluded(&shadow.ray) {
                    self.paths[shadow.path].l += shadow.contribution;
                }
            }
            let mut alive = self.alive.iter();
            self.paths.retain(|path| {
                let keep = *alive.next().expect("one flag per path");
                if !keep {
                    out[path.slot] = path.l;
                }
                keep
            });
        }
    }
}

/// One bounce of `path`, whose ray found `hit`: its emission and, unless the path ends there,
/// its light sample (handed to `shadow`) and next ray. False where the path ends.
fn advance<O: RayObserver>(
    tracer: &mut PathTracer<'_, O>,
    path: &mut Path,
    hit: Option<Hit>,
    shadow: impl FnOnce(Ray, Rgb),
) -> bool {
    let scene = tracer.scene;
    let Some(hit) = hit else {
        tracer.add_environment(
            &path.ray,
            path.beta,
            path.prev_delta,
            path.prev_pdf,
            &mut path.l,
        );
        return false;
    };
    let si = scene.surface(&hit);
    tracer.add_emitted(
        &si,
        &path.ray,
        None,
        path.beta,
        path.prev_delta,
        path.prev_pdf,
        &mut path.l,
    );
    if path.bounces >= scene.integrator.max_depth {
        return false;
    }
    let material = &scene.materials[scene.objects[si.object as usize].material as usize];
    let bsdf = material.bsdf_at(si.uv);
    let Some(next) = tracer.scatter_surface_with(
        &si,
        -path.ray.dir,
        bsdf.as_deref(),
        &mut path.beta,
        &mut path.sampler,
        |_, ray, contribution| shadow(ray, contribution),
    ) else {
        return false;
    };
    path.ray = next.ray;
    path.prev_pdf = next.pdf;
    path.prev_delta = next.delta;
    path.eta_scale *= next.eta_scale;
    path.bounces += 1;
    tracer.survives(
        &mut path.beta,
        path.eta_scale,
        path.bounces,
        &mut path.sampler,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn harness_scene(name: &str) -> Scene {
        let path = format!("{}/scenes/harness/{name}", env!("CARGO_MANIFEST_DIR"));
        crate::scene::load_scene(std::path::Path::new(&path)).unwrap()
    }

    /// Traces paths `0..n` (`start(i)` makes path i's camera ray and sampler; it is called
    /// twice per path, since a sampler is not cloned, so that no two paths share a stream by
    /// accident) one by one and as a batch; asserts the same bits and the same ray counts,
    /// and that more than `min_lit` paths carry light.
    fn assert_batch_is_path_by_path(
        scene: &Scene,
        n: u32,
        min_lit: usize,
        start: impl Fn(u32) -> (Ray, Sampler),
    ) {
        let mut tracer = PathTracer::new(scene);
        let expected: Vec<Rgb> = (0..n)
            .map(|i| {
                let (ray, mut sampler) = start(i);
                tracer.radiance(ray, &mut sampler)
            })
            .collect();
        let mut batch = PathTracer::new(scene);
        let mut out = Vec::new();
        Wavefront::default().radiance(&mut batch, (0..n).map(start), &mut out);
        let bits = |c: &Rgb| [c.r, c.g, c.b].map(f32::to_bits);
        assert_eq!(out.len(), expected.len());
        let lit = expected.iter().filter(|c| !c.is_black()).count();
        assert!(lit > min_lit, "only {lit} of {n} paths carry light");
        for (i, (a, b)) in out.iter().zip(&expected).enumerate() {
            assert_eq!(bits(a), bits(b), "path {i}: {a:?} against {b:?}");
        }
        assert_eq!(batch.stats, tracer.stats);
    }

    /// Every path of a batch gets the bits `radiance` gives it, on a scene with every surface
    /// model the harness uses (diffuse, rough conductor, rough dielectric), an area light and
    /// an environment, with Russian roulette.
    #[test]
    fn batch_radiance_has_the_bits_of_path_by_path_radiance() {
        let scene = harness_scene("surfaces.toml");
        assert!(scene.surface_only());
        assert_batch_is_path_by_path(&scene, 600, 300, |i| {
            let pixel = (i * 7919) as u64 % (96 * 64);
            let mut sampler = Sampler::for_pixel((i % 4) as u64, pixel);
            let film = glam::Vec2::new((pixel % 96) as f32, (pixel / 96) as f32);
            (scene.camera.generate_ray(film + sampler.next_2d()), sampler)
        });
    }

    /// A scene with a translucent object is not traced as a wavefront: its paths go one by one
    /// through `radiance`, with the same bits.
    #[test]
    fn a_translucent_scene_falls_back_to_path_by_path() {
        let scene = harness_scene("marble.toml");
        assert!(!scene.surface_only());
        assert_batch_is_path_by_path(&scene, 64, 32, |i| {
            let mut sampler = Sampler::for_pixel(9, i as u64);
            let film = glam::Vec2::new(20.0 + (i % 8) as f32, 20.0 + (i / 8) as f32);
            (scene.camera.generate_ray(film + sampler.next_2d()), sampler)
        });
    }
}
