//! What translucency, the random walk and textures cost per sample (`lucent
//! bench-translucent`, `lucent bench-textures`).

use crate::render::{RenderOptions, render};
use crate::scene::Scene;
use indicatif::ProgressBar;

/// One row of `lucent bench-translucent`: a scene rendered as it is and with every
/// translucent material replaced by an opaque Lambertian of the same total reflectance.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TranslucentRow {
    pub scene: String,
    pub translucent_ns_per_sample: f64,
    pub opaque_ns_per_sample: f64,
    pub ratio: f64,
    pub translucent_rays_per_second: f64,
    pub opaque_rays_per_second: f64,
}

/// Replaces the subsurface term of every translucent material with a Lambertian of albedo
/// equal to the profile's total reflectance (clamped to 1).
pub fn make_opaque(scene: &mut Scene) {
    for m in &mut scene.materials {
        if let Some(ss) = m.subsurface.take() {
            let rd = ss.total_reflectance().map(|v| v.clamp(0.0, 1.0));
            m.bsdf = Some(crate::bsdf::Bsdf::Lambert(crate::bsdf::Lambert {
                albedo: rd,
            }));
        }
    }
}

/// The fastest of `repeats` renders of `scene` at `spp`: (seconds, rays per second).
pub fn best_time(scene: &Scene, spp: u32, repeats: usize) -> (f64, f64) {
    let hidden = ProgressBar::hidden();
    let mut best = (f64::INFINITY, 0.0);
    for _ in 0..repeats.max(1) {
        let out = render(
            scene,
            RenderOptions {
                spp,
                seed: scene.film.seed,
                sampler: scene.film.sampler,
            },
            &hidden,
        );
        let t = out.stats.wall_time.as_secs_f64();
        if t < best.0 {
            best = (t, out.stats.rays_per_second());
        }
    }
    best
}

/// The scene at `path` as written, and the same scene with every texture replaced by its mean
/// (folded into the materials' numbers, so no lookup is left): what textures cost per sample.
pub fn textured_and_constant(path: &std::path::Path) -> crate::Result<(Scene, Scene)> {
    use crate::scene::desc::SceneDesc;
    let text = crate::scene::read_scene_text(path)?;
    let desc = SceneDesc::parse(&text, path)?;
    let mut constant = desc.clone();
    let mut loader = crate::scene::texture_load::TextureLoader::new(&desc, path);
    for (material, fields) in &desc.maps {
        for field in fields.keys() {
            if let Some(t) = loader.bound(material, field)? {
                let m = constant
                    .materials
                    .get_mut(material)
                    .expect("a mapped material");
                m.set_param(field, t.mean());
            }
        }
    }
    constant.maps.clear();
    Ok((
        crate::scene::build::build_scene(&desc, path)?,
        crate::scene::build::build_scene(&constant, path)?,
    ))
}

pub fn translucent_row(
    name: &str,
    translucent: &Scene,
    opaque: &Scene,
    spp: u32,
    repeats: usize,
) -> TranslucentRow {
    let time = |scene: &Scene| best_time(scene, spp, repeats);
    let samples = (translucent.film.width * translucent.film.height) as f64 * spp as f64;
    let (tt, tr) = time(translucent);
    let (to, or) = time(opaque);
    TranslucentRow {
        scene: name.to_string(),
        translucent_ns_per_sample: tt * 1e9 / samples,
        opaque_ns_per_sample: to * 1e9 / samples,
        ratio: tt / to,
        translucent_rays_per_second: tr,
        opaque_rays_per_second: or,
    }
}

/// The random walk on a translucent scene: every translucent material switched to
/// `model = "random-walk"` (homogeneous or layered interiors). Returns (ns per sample, walk steps per
/// second), or None if a material cannot be walked.
pub fn random_walk_timing(path: &std::path::Path, spp: u32) -> crate::Result<Option<(f64, f64)>> {
    use crate::scene::desc::{MaterialDesc, SceneDesc};
    let text = std::fs::read_to_string(path)
        .map_err(|e| crate::Error::io(path, "could not read the scene", e))?;
    let mut desc = SceneDesc::parse(&text, path)?;
    for m in desc.materials.values_mut() {
        if let MaterialDesc::Translucent { model, .. } = m {
            *model = crate::profile::ModelKind::RandomWalk;
        }
    }
    let scene = match crate::scene::build::build_scene(&desc, path) {
        Ok(s) => s,
        Err(_) => return Ok(None),
    };
    let out = render(
        &scene,
        RenderOptions {
            spp,
            seed: scene.film.seed,
            sampler: scene.film.sampler,
        },
        &ProgressBar::hidden(),
    );
    let samples = (scene.film.width * scene.film.height) as f64 * spp as f64;
    let t = out.stats.wall_time.as_secs_f64();
    Ok(Some((
        t * 1e9 / samples,
        out.stats.trace.walk_steps as f64 / t,
    )))
}
