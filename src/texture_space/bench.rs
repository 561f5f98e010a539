//! `lucent bench-texture-space`: what the texture-space methods cost. Set-up time per million
//! texels (atlas, irradiance, blur) at the default density and at twice it; the render's cost
//! per sample against the same scene with the object opaque (a Lambertian of the profile's
//! total reflectance); and the time each of texture-space diffusion and the probe-sampled
//! dipole (both with the half-space profile, so one profile) takes to reach its bias floor
//! against the random walk, set-up included.

use crate::bench::{TranslucentRow, best_time, make_opaque, translucent_row};
use crate::profile::ModelKind;
use crate::reference::scene_accuracy::{self, AccuracyOptions, Budgets, Method};
use crate::scene::Scene;
use crate::scene::build::build_scene;
use crate::scene::desc::{MaterialDesc, Normalization, SceneDesc, SubsurfaceMethod};
use std::path::Path;

#[derive(Clone, Debug, serde::Serialize)]
pub struct SetupRow {
    pub texels_per_mm: f64,
    pub texels: usize,
    pub covered: usize,
    pub irradiance_samples: u32,
    pub seconds: f64,
    pub seconds_per_million_texels: f64,
    pub times: super::SetupTimes,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct FloorRow {
    pub method: String,
    pub bias_floor: f64,
    /// Set-up plus render time of the first budget within 25% of the floor (None: still
    /// improving at the largest budget; then `largest_seconds` bounds it from below).
    pub seconds_to_floor: Option<f64>,
    pub largest_seconds: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct TextureSpaceBench {
    pub scene: String,
    pub setup: Vec<SetupRow>,
    pub render: TranslucentRow,
    pub floors: Vec<FloorRow>,
    /// Probe time to its floor over texture-space time to its floor (a lower bound when the
    /// probe method is still improving at its largest budget).
    pub speedup_to_floor: Option<f64>,
}

/// Every translucent material of `desc` switched to `method` with the half-space profile, and
/// texels per mm set if given.
fn with_method(desc: &SceneDesc, method: SubsurfaceMethod, density: Option<f32>) -> SceneDesc {
    let mut out = desc.clone();
    for m in out.materials.values_mut() {
        if let MaterialDesc::Translucent {
            method: t,
            normalization,
            texels_per_mm,
            ..
        } = m
        {
            *t = method;
            *normalization = Normalization::HalfSpace;
            if density.is_some() {
                *texels_per_mm = density;
            }
        }
    }
    out
}

fn setup_row(scene: &Scene, density: f64, seconds: f64) -> Option<SetupRow> {
    let maps: Vec<_> = scene.texture_space.iter().flatten().collect();
    let first = maps.first()?;
    let texels: usize = maps.iter().map(|m| m.width * m.height).sum();
    let times = maps
        .iter()
        .map(|m| m.times)
        .fold(super::SetupTimes::default(), |a, b| super::SetupTimes {
            atlas: a.atlas + b.atlas,
            irradiance: a.irradiance + b.irradiance,
            blur: a.blur + b.blur,
            depth_map: a.depth_map + b.depth_map,
        });
    Some(SetupRow {
        texels_per_mm: density,
        texels,
        covered: maps.iter().map(|m| m.covered).sum(),
        irradiance_samples: first.samples_per_texel,
        seconds,
        seconds_per_million_texels: times.total() / (texels as f64 / 1e6),
        times,
    })
}

pub fn run(
    path: &Path,
    spp: u32,
    repeats: usize,
    reference_spp: u32,
    budgets: &[u32],
) -> crate::Result<TextureSpaceBench> {
    let text = crate::scene::read_scene_text(path)?;
    let desc = SceneDesc::parse(&text, path)?;
    let mut setup = Vec::new();
    let mut tsd = None;
    for density in [None, Some(2.0 * super::DEFAULT_TEXELS_PER_MM as f32)] {
        let start = std::time::Instant::now();
        let scene = build_scene(
            &with_method(&desc, SubsurfaceMethod::TextureSpace, density),
            path,
        )?;
        let seconds = start.elapsed().as_secs_f64();
        let effective = scene
            .texture_space
            .iter()
            .flatten()
            .next()
            .map(|m| m.effective_texels_per_mm)
            .unwrap_or(0.0);
        if let Some(row) = setup_row(&scene, effective, seconds) {
            setup.push(row);
        }
        if tsd.is_none() {
            tsd = Some(scene);
        }
    }
    let tsd = tsd.expect("built above");
    if setup.is_empty() {
        return Err(crate::Error::input(
            path,
            "materials",
            "no object has a translucent material, so no textures were made",
            "benchmark a scene with a translucent object",
        ));
    }
    let mut opaque = build_scene(&with_method(&desc, SubsurfaceMethod::Probe, None), path)?;
    make_opaque(&mut opaque);
    let _ = best_time(&opaque, 1, 1); // warm-up
    let render = translucent_row(&path.display().to_string(), &tsd, &opaque, spp, repeats);

    let methods = vec![
        Method::probe(ModelKind::Dipole, false),
        Method {
            model: ModelKind::Dipole,
            single_scattering: false,
            transport: SubsurfaceMethod::TextureSpace,
        },
    ];
    let options = AccuracyOptions {
        reference_spp,
        budgets: Budgets::Spp(budgets.to_vec()),
        methods,
        seed: 7,
        normalization: Some(Normalization::HalfSpace),
    };
    let report = scene_accuracy::measure(&desc, path, &options, &indicatif::ProgressBar::hidden())?;
    let floors: Vec<FloorRow> = report
        .curves
        .iter()
        .map(|c| FloorRow {
            method: c.method.clone(),
            bias_floor: c.bias_floor,
            seconds_to_floor: c
                .stops_improving_at_spp
                .and_then(|spp| c.points.iter().find(|p| p.spp == spp))
                .map(|p| p.seconds),
            largest_seconds: c.points.last().map_or(0.0, |p| p.seconds),
        })
        .collect();
    let speedup_to_floor = match (floors.first(), floors.get(1)) {
        (Some(probe), Some(t)) => t
            .seconds_to_floor
            .map(|ts| probe.seconds_to_floor.unwrap_or(probe.largest_seconds) / ts),
        _ => None,
    };
    Ok(TextureSpaceBench {
        scene: path.display().to_string(),
        setup,
        render,
        floors,
        speedup_to_floor,
    })
}
