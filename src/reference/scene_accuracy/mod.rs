//! `lucent accuracy SCENE`: what each subsurface method costs and how wrong it is, in the
//! scene itself. The scene's translucent materials are rendered once with the random walk at a
//! high sample count (the reference), then with every method that applies, at doubling sample
//! counts. Each method and budget is rendered twice with independent seeds, which splits its
//! error against the reference into noise and bias:
//!
//! - noise² = Σ(a − b)²/2 over the object's pixels and channels (each render's variance),
//! - total² = Σ(a − ref)², and bias² = total² − noise² − (the reference's own noise)²,
//!
//! all relative to Σ ref² (relative RMSE). The reference's noise comes the same way from its
//! two halves. A method's bias floor is its bias at the largest budget; the walk's crossover
//! with a diffusion model is the error below which the walk reaches that error sooner.

use crate::plan::EffectPlan;
use crate::profile::ModelKind;
use crate::render::{RenderOptions, render};
use crate::scene::Scene;
use crate::scene::build::build_scene;
use crate::scene::desc::{MaterialDesc, SceneDesc, SubsurfaceMethod};
use glam::Vec2;
use indicatif::ProgressBar;
use std::path::Path;

/// One way to render the translucent materials.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    pub model: ModelKind,
    pub single_scattering: bool,
    /// Probe sampling, or one of the texture-space methods.
    pub transport: SubsurfaceMethod,
}

impl Method {
    pub fn name(&self) -> String {
        let mut name = self.model.name().to_string();
        if self.single_scattering {
            name += " + single";
        }
        if self.transport != SubsurfaceMethod::Probe {
            name += &format!(" ({})", self.transport.name());
        }
        name
    }

    pub fn probe(model: ModelKind, single_scattering: bool) -> Method {
        Method {
            model,
            single_scattering,
            transport: SubsurfaceMethod::Probe,
        }
    }

    /// The diffusion models (each with and without single scattering), then the walk.
    pub fn all() -> Vec<Method> {
        let mut out = Vec::new();
        for model in [
            ModelKind::Dipole,
            ModelKind::BetterDipole,
            ModelKind::Multipole,
            ModelKind::Layered,
            ModelKind::Burley,
        ] {
            for single_scattering in [false, true] {
                out.push(Method::probe(model, single_scattering));
            }
        }
        // The fast methods of the lecture, with the dipole (their profile is any model's).
        for transport in [
            SubsurfaceMethod::TextureSpace,
            SubsurfaceMethod::DepthMap,
            SubsurfaceMethod::TextureSpaceDepthMap,
        ] {
            out.push(Method {
                model: ModelKind::Dipole,
                single_scattering: false,
                transport,
            });
        }
        out.push(Method::probe(ModelKind::RandomWalk, false));
        out
    }
}

/// What each budget is: the same sample counts for every method, or wall times, which a
/// pilot render per method turns into its own sample counts (so a cheap model gets many more
/// samples than the walk in the same time, and can show where it stops improving).
#[derive(Clone, Debug)]
pub enum Budgets {
    Spp(Vec<u32>),
    Seconds(Vec<f64>),
}

impl Budgets {
    pub fn len(&self) -> usize {
        match self {
            Budgets::Spp(v) => v.len(),
            Budgets::Seconds(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[derive(Clone, Debug)]
pub struct AccuracyOptions {
    pub reference_spp: u32,
    /// Increasing budgets.
    pub budgets: Budgets,
    pub methods: Vec<Method>,
    pub seed: u64,
    /// Every diffusion material's normalization, instead of the scene's own.
    pub normalization: Option<crate::scene::desc::Normalization>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BudgetPoint {
    /// The wall-time budget this point was rendered for, if budgets are times.
    pub budget_seconds: Option<f64>,
    pub spp: u32,
    /// Wall time to one image at this budget: the set-up plus the mean of the two renders.
    pub seconds: f64,
    /// Of that, the render's (the camera pass) alone.
    pub render_seconds: f64,
    pub samples: u64,
    /// Rays traced by one render.
    pub rays: u64,
    /// Relative RMSE of one render against the reference.
    pub error: f64,
    pub bias: f64,
    pub noise: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct MethodCurve {
    pub method: String,
    /// Building the scene for this method: BVH, the probe's reach tables, the texture-space
    /// methods' atlas, irradiance and blur. Counted in every point's `seconds`.
    pub setup_seconds: f64,
    /// The texture-space methods' part of that, by step.
    pub texture_setup: Option<crate::texture_space::SetupTimes>,
    pub points: Vec<BudgetPoint>,
    /// The bias at the largest budget: the error this method cannot go below.
    pub bias_floor: f64,
    /// The first budget whose error is within 25% of the floor (where it stops improving);
    /// None while noise still dominates at every budget.
    pub stops_improving_at_spp: Option<u32>,
    /// Where the bias lies, at the largest budget.
    pub detail: Option<MethodDetail>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Crossover {
    pub model: String,
    /// Below this relative error the random walk gets there in less time; None if the walk
    /// is never cheaper down to a tenth of the smallest error measured.
    pub error_below: Option<f64>,
    /// The walk's time to reach that error, seconds per render.
    pub walk_seconds: Option<f64>,
    /// True when that error is below every error measured, so the walk's time comes from
    /// its noise falling as t^(−1/2) beyond its largest budget.
    pub extrapolated: bool,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct AccuracyReport {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    /// Pixels whose centre sees a translucent object: the ones the errors are over.
    pub object_pixels: usize,
    pub reference_spp: u32,
    pub reference_seconds: f64,
    pub reference_rays: u64,
    /// Relative noise of the reference itself (from its two halves).
    pub reference_noise: f64,
    pub curves: Vec<MethodCurve>,
    /// Methods that do not apply to this scene, with the reason.
    pub skipped: Vec<(String, String)>,
    pub crossovers: Vec<Crossover>,
    /// The normalization every diffusion material was switched to, if any.
    pub normalization: Option<String>,
    /// Object pixels per region of the lighting.
    pub region_pixels: Vec<(Region, usize)>,
    /// Per method, its relative difference from the walk at the largest budget in false
    /// colour (`regions::difference_image`).
    #[serde(skip)]
    pub difference_images: Vec<(String, crate::image::Image)>,
}

/// The scene with every used translucent material switched to `method`.
fn variant(
    desc: &SceneDesc,
    method: Method,
    normalization: Option<crate::scene::desc::Normalization>,
) -> SceneDesc {
    let plan = EffectPlan::for_scene(desc);
    let mut out = desc.clone();
    for (name, _, _) in &plan.subsurface {
        if let Some(MaterialDesc::Translucent {
            model,
            single_scattering,
            normalization: n,
            method: transport,
            ..
        }) = out.materials.get_mut(name)
        {
            *model = method.model;
            *single_scattering = method.single_scattering;
            *transport = method.transport;
            if let Some(v) = normalization {
                *n = v;
            }
        }
    }
    out
}

/// Pixels whose centre ray first meets an object with a translucent material.
fn object_mask(scene: &Scene) -> Vec<bool> {
    let (w, h) = (scene.film.width, scene.film.height);
    let mut mask = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let ray = scene
                .camera
                .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            let translucent = scene.intersect(&ray).is_some_and(|hit| {
                let object = scene.geometry.triangle_object[hit.triangle as usize];
                let m = &scene.materials[scene.objects[object as usize].material as usize];
                m.subsurface.is_some() || m.volume.is_some()
            });
            mask.push(translucent);
        }
    }
    mask
}

/// Σ over masked pixels and channels of f(a, b).
fn masked_sum(
    mask: &[bool],
    a: &crate::image::Image,
    b: &crate::image::Image,
    f: impl Fn(f64, f64) -> f64,
) -> f64 {
    let mut sum = 0.0;
    for (i, &m) in mask.iter().enumerate() {
        if m {
            for c in 0..3 {
                sum += f(a.pixels[i][c] as f64, b.pixels[i][c] as f64);
            }
        }
    }
    sum
}

/// Renders the reference and every applicable method at every budget. `progress` advances
/// by one per render.
pub fn measure(
    desc: &SceneDesc,
    scene_path: &Path,
    options: &AccuracyOptions,
    progress: &ProgressBar,
) -> crate::Result<AccuracyReport> {
    let plan = EffectPlan::for_scene(desc);
    if plan.subsurface.is_empty() {
        return Err(crate::Error::input(
            scene_path,
            "materials",
            "no object uses a translucent material, so there is nothing to measure",
            "give an object a material with type = \"translucent\"",
        ));
    }
    let walk = Method::probe(ModelKind::RandomWalk, false);
    let reference_scene = build_scene(&variant(desc, walk, options.normalization), scene_path)?;
    let mask = object_mask(&reference_scene);
    let regions = regions::classify(&reference_scene, &mask, options.seed);
    let width = reference_scene.film.width as usize;
    let object_pixels = mask.iter().filter(|&&m| m).count();
    if object_pixels == 0 {
        return Err(crate::Error::input(
            scene_path,
            "camera",
            "no pixel sees a translucent object",
            "aim the camera at the translucent objects",
        ));
    }
    // The reference: two independent halves, averaged.
    let half = (options.reference_spp / 2).max(1);
    let [r1, r2] = [1u64, 2].map(|k| {
        let out = render(
            &reference_scene,
            RenderOptions {
                spp: half,
                seed: options.seed ^ (0x5eed_0000 + k),
                sampler: reference_scene.film.sampler,
            },
            &ProgressBar::hidden(),
        );
        progress.inc(1);
        out
    });
    let mut reference = r1.image.clone();
    for (p, q) in reference.pixels.iter_mut().zip(&r2.image.pixels) {
        *p = (*p + *q) * 0.5;
    }
    let norm = masked_sum(&mask, &reference, &reference, |a, _| a * a);
    if !(norm > 0.0) {
        return Err(crate::Error::input(
            scene_path,
            "lights",
            "the translucent objects are black in the reference",
            "light the scene",
        ));
    }
    // The mean of two halves has a quarter of the summed squared half-difference as variance.
    let reference_noise_sq = masked_sum(&mask, &r1.image, &r2.image, |a, b| (a - b).powi(2)) / 4.0;
    let reference_noise = (reference_noise_sq / norm).sqrt();

    let mut curves = Vec::new();
    let mut skipped = Vec::new();
    let mut difference_images = Vec::new();
    for &method in &options.methods {
        let setup_start = std::time::Instant::now();
        let built = build_scene(&variant(desc, method, options.normalization), scene_path);
        let setup_seconds = setup_start.elapsed().as_secs_f64();
        let scene = match built {
            Ok(s) => s,
            Err(e) => {
                skipped.push((method.name(), e.to_string()));
                progress.inc(2 * options.budgets.len() as u64);
                continue;
            }
        };
        let budgets: Vec<(Option<f64>, u32)> = match &options.budgets {
            Budgets::Spp(v) => v.iter().map(|&s| (None, s)).collect(),
            Budgets::Seconds(v) => {
                // A pilot render gives this method's time per sample per pixel.
                let pilot_spp = 2;
                let pilot = render(
                    &scene,
                    RenderOptions {
                        spp: pilot_spp,
                        seed: options.seed ^ 0x9170,
                        sampler: scene.film.sampler,
                    },
                    &ProgressBar::hidden(),
                );
                let per_spp = (pilot.stats.wall_time.as_secs_f64() / pilot_spp as f64).max(1e-6);
                v.iter()
                    .map(|&t| (Some(t), ((t / per_spp).round() as u32).max(1)))
                    .collect()
            }
        };
        let mut points = Vec::new();
        let mut detail = None;
        for (i, &(budget_seconds, spp)) in budgets.iter().enumerate() {
            let seed = |k: u64| options.seed.wrapping_add(1000 * (i as u64 + 1) + k);
            let a = render(
                &scene,
                RenderOptions {
                    spp,
                    seed: seed(1),
                    sampler: scene.film.sampler,
                },
                &ProgressBar::hidden(),
            );
            progress.inc(1);
            let b = render(
                &scene,
                RenderOptions {
                    spp,
                    seed: seed(2),
                    sampler: scene.film.sampler,
                },
                &ProgressBar::hidden(),
            );
            progress.inc(1);
            let total_sq = masked_sum(&mask, &a.image, &reference, |x, r| (x - r).powi(2));
            let noise_sq = masked_sum(&mask, &a.image, &b.image, |x, y| (x - y).powi(2)) / 2.0;
            let bias_sq = (total_sq - noise_sq - reference_noise_sq).max(0.0);
            let render_seconds = 0.5 * (a.stats.wall_time + b.stats.wall_time).as_secs_f64();
            points.push(BudgetPoint {
                budget_seconds,
                spp,
                seconds: setup_seconds + render_seconds,
                render_seconds,
                samples: a.stats.samples,
                rays: a.stats.trace.rays(),
                error: (total_sq / norm).sqrt(),
                bias: (bias_sq / norm).sqrt(),
                noise: (noise_sq / norm).sqrt(),
            });
            if i + 1 == budgets.len() {
                let (pair, halves) = ([&a.image, &b.image], [&r1.image, &r2.image]);
                detail = Some(regions::detail(spp, width, &regions, pair, halves));
                difference_images.push((
                    method.name(),
                    regions::difference_image(width, &regions, pair, halves),
                ));
            }
        }
        let bias_floor = points.last().map_or(0.0, |p| p.bias);
        let stops_improving_at_spp = points
            .iter()
            .find(|p| p.error <= 1.25 * bias_floor && p.bias > p.noise)
            .map(|p| p.spp);
        let texture_setup = scene
            .texture_space
            .iter()
            .flatten()
            .map(|m| m.times)
            .reduce(|a, b| crate::texture_space::SetupTimes {
                atlas: a.atlas + b.atlas,
                irradiance: a.irradiance + b.irradiance,
                blur: a.blur + b.blur,
                depth_map: a.depth_map + b.depth_map,
            });
        curves.push(MethodCurve {
            method: method.name(),
            setup_seconds,
            texture_setup,
            points,
            bias_floor,
            stops_improving_at_spp,
            detail,
        });
    }
    let crossovers = crossover::crossovers(&curves);
    Ok(AccuracyReport {
        scene: scene_path.display().to_string(),
        width: reference_scene.film.width,
        height: reference_scene.film.height,
        object_pixels,
        reference_spp: 2 * half,
        reference_seconds: (r1.stats.wall_time + r2.stats.wall_time).as_secs_f64(),
        reference_rays: r1.stats.trace.rays() + r2.stats.trace.rays(),
        reference_noise,
        curves,
        skipped,
        crossovers,
        normalization: options.normalization.map(|n| {
            clap::ValueEnum::to_possible_value(&n)
                .map_or_else(String::new, |v| v.get_name().to_string())
        }),
        region_pixels: Region::ALL
            .iter()
            .map(|&r| (r, regions.iter().filter(|&&x| x == Some(r)).count()))
            .collect(),
        difference_images,
    })
}

mod crossover;
mod regions;
mod report;

pub use regions::{MethodDetail, Region, RegionBias};
pub use report::{to_markdown, to_svg};
