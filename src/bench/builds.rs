//! Build time against traversal speed (`lucent bench --builds`).

use super::scaling::sphere_rays;
use super::{record_rays, time_parallel};
use crate::accel::{Accel, BuildMethod, TraversalCounts};
use crate::render::RenderOptions;
use crate::scene::Scene;

/// One tree of `lucent bench --builds`, measured on one set of rays.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BuildRow {
    pub method: String,
    /// The rays: the scene's recorded ones, or the sphere's rays inside.
    pub rays: String,
    pub triangles: usize,
    /// Median over the rounds.
    pub build_ms: f64,
    /// Best over the rounds.
    pub closest_rays_per_second: f64,
    pub shadow_rays_per_second: Option<f64>,
    /// Per closest-hit ray (exact counts, the same on every run).
    pub nodes_per_ray: f64,
    pub triangles_per_ray: f64,
}

/// The trees `lucent bench --builds` compares: lucent's default, its builder without and with
/// more reinsertion or smaller leaves, and obvhs's PLOC presets.
pub fn build_methods() -> Vec<(&'static str, BuildMethod)> {
    let sah = |reinsertion_batch_ratio, max_leaf_triangles| BuildMethod::BinnedSah {
        reinsertion_batch_ratio,
        max_leaf_triangles,
    };
    use obvhs::BvhBuildParams as P;
    vec![
        (
            "binned SAH, reinsertion 0.05 (default)",
            BuildMethod::DEFAULT,
        ),
        ("binned SAH, no reinsertion", sah(0.0, 3)),
        ("binned SAH, reinsertion 0.2", sah(0.2, 3)),
        ("binned SAH, reinsertion 1.0", sah(1.0, 3)),
        ("binned SAH, reinsertion 0.05, leaves <= 2", sah(0.05, 2)),
        ("PLOC fast", BuildMethod::Ploc(P::fast_build())),
        ("PLOC medium", BuildMethod::Ploc(P::medium_build())),
        ("PLOC slow (pre-split)", BuildMethod::Ploc(P::slow_build())),
        (
            "PLOC very slow (pre-split)",
            BuildMethod::Ploc(P::very_slow_build()),
        ),
    ]
}

/// Build time against traversal speed (issue 14: "build quality, measured traversal gain
/// against build time"): every tree of [`build_methods`] over `scene`'s triangles on the
/// renderer's recorded rays (`spp` samples), and over an icosphere of `sphere_subdivisions`
/// on rays inside it, traced by lucent's traversal. The trees take turns in each of `rounds`
/// rounds, so that the machine's drift falls on all alike.
pub fn builds(scene: &Scene, spp: u32, sphere_subdivisions: u32, rounds: usize) -> Vec<BuildRow> {
    let options = RenderOptions {
        spp,
        seed: scene.film.seed,
        sampler: scene.film.sampler,
    };
    let (closest, shadow) = record_rays(scene, options);
    let sphere = crate::geometry::Mesh::icosphere(sphere_subdivisions);
    let (_, inner) = sphere_rays(&Accel::build(&sphere.positions, &sphere.indices), 1 << 17);
    let sets = [
        (
            "scene",
            &scene.geometry.positions,
            &scene.geometry.indices,
            closest,
            shadow,
        ),
        (
            "sphere inside",
            &sphere.positions,
            &sphere.indices,
            inner,
            Vec::new(),
        ),
    ];
    let methods = build_methods();
    let mut rows = Vec::new();
    for (set, positions, indices, closest, shadow) in &sets {
        let mut builds = vec![Vec::new(); methods.len()];
        let mut best = vec![(f64::INFINITY, f64::INFINITY); methods.len()];
        let mut counts = vec![TraversalCounts::default(); methods.len()];
        for round in 0..rounds.max(1) {
            for (m, (_, method)) in methods.iter().enumerate() {
                let accel = Accel::build_with(positions, indices, *method);
                builds[m].push(accel.build_time.as_secs_f64() * 1e3);
                let (t, _) = time_parallel(closest, |r| accel.intersect(r).is_some());
                best[m].0 = best[m].0.min(t.as_secs_f64());
                if !shadow.is_empty() {
                    let (t, _) = time_parallel(shadow, |r| accel.occluded(r));
                    best[m].1 = best[m].1.min(t.as_secs_f64());
                }
                if round == 0 {
                    for r in closest {
                        accel.intersect_counted(r, &mut counts[m]);
                    }
                }
            }
        }
        for (m, (name, _)) in methods.iter().enumerate() {
            let n = closest.len().max(1) as f64;
            rows.push(BuildRow {
                method: name.to_string(),
                rays: set.to_string(),
                triangles: indices.len(),
                build_ms: crate::stats::median(std::mem::take(&mut builds[m])),
                closest_rays_per_second: closest.len() as f64 / best[m].0,
                shadow_rays_per_second: (!shadow.is_empty())
                    .then(|| shadow.len() as f64 / best[m].1),
                nodes_per_ray: counts[m].nodes as f64 / n,
                triangles_per_ray: counts[m].triangles as f64 / n,
            });
        }
    }
    rows
}
