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
use crate::scene::desc::{MaterialDesc, SceneDesc};
use glam::Vec2;
use indicatif::ProgressBar;
use std::path::Path;

/// One way to render the translucent materials.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    pub model: ModelKind,
    pub single_scattering: bool,
}

impl Method {
    pub fn name(&self) -> String {
        let model = self.model.name();
        if self.single_scattering {
            format!("{model} + single")
        } else {
            model.to_string()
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
                out.push(Method {
                    model,
                    single_scattering,
                });
            }
        }
        out.push(Method {
            model: ModelKind::RandomWalk,
            single_scattering: false,
        });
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
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BudgetPoint {
    /// The wall-time budget this point was rendered for, if budgets are times.
    pub budget_seconds: Option<f64>,
    pub spp: u32,
    /// Wall time of one render at this budget (the mean of the two).
    pub seconds: f64,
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
    pub points: Vec<BudgetPoint>,
    /// The bias at the largest budget: the error this method cannot go below.
    pub bias_floor: f64,
    /// The first budget whose error is within 25% of the floor (where it stops improving);
    /// None while noise still dominates at every budget.
    pub stops_improving_at_spp: Option<u32>,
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
}

/// The scene with every used translucent material switched to `method`.
fn variant(desc: &SceneDesc, method: Method) -> SceneDesc {
    let plan = EffectPlan::for_scene(desc);
    let mut out = desc.clone();
    for (name, _, _) in &plan.subsurface {
        if let Some(MaterialDesc::Translucent {
            model,
            single_scattering,
            ..
        }) = out.materials.get_mut(name)
        {
            *model = method.model;
            *single_scattering = method.single_scattering;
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
    let walk = Method {
        model: ModelKind::RandomWalk,
        single_scattering: false,
    };
    let reference_scene = build_scene(&variant(desc, walk), scene_path)?;
    let mask = object_mask(&reference_scene);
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
    for &method in &options.methods {
        let scene = match build_scene(&variant(desc, method), scene_path) {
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
        for (i, &(budget_seconds, spp)) in budgets.iter().enumerate() {
            let seed = |k: u64| options.seed.wrapping_add(1000 * (i as u64 + 1) + k);
            let a = render(
                &scene,
                RenderOptions { spp, seed: seed(1) },
                &ProgressBar::hidden(),
            );
            progress.inc(1);
            let b = render(
                &scene,
                RenderOptions { spp, seed: seed(2) },
                &ProgressBar::hidden(),
            );
            progress.inc(1);
            let total_sq = masked_sum(&mask, &a.image, &reference, |x, r| (x - r).powi(2));
            let noise_sq = masked_sum(&mask, &a.image, &b.image, |x, y| (x - y).powi(2)) / 2.0;
            let bias_sq = (total_sq - noise_sq - reference_noise_sq).max(0.0);
            points.push(BudgetPoint {
                budget_seconds,
                spp,
                seconds: 0.5 * (a.stats.wall_time + b.stats.wall_time).as_secs_f64(),
                samples: a.stats.samples,
                rays: a.stats.trace.rays(),
                error: (total_sq / norm).sqrt(),
                bias: (bias_sq / norm).sqrt(),
                noise: (noise_sq / norm).sqrt(),
            });
        }
        let bias_floor = points.last().map_or(0.0, |p| p.bias);
        let stops_improving_at_spp = points
            .iter()
            .find(|p| p.error <= 1.25 * bias_floor && p.bias > p.noise)
            .map(|p| p.spp);
        curves.push(MethodCurve {
            method: method.name(),
            points,
            bias_floor,
            stops_improving_at_spp,
        });
    }
    let crossovers = crossovers(&curves);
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
    })
}

/// Time to reach `error` along a measured curve: log-log interpolation between its points;
/// beyond its largest budget a curve improves as noise does, ∝ t^(−1/2), but never below
/// `floor` (infinite time there).
fn time_to_reach(curve: &MethodCurve, floor: f64, error: f64) -> f64 {
    let p = &curve.points;
    if p.is_empty() || error <= floor {
        return f64::INFINITY;
    }
    if error >= p[0].error {
        return p[0].seconds;
    }
    for w in p.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if error <= a.error && error >= b.error && a.error > b.error {
            let s = (error.ln() - a.error.ln()) / (b.error.ln() - a.error.ln());
            return (a.seconds.ln() + s * (b.seconds.ln() - a.seconds.ln())).exp();
        }
    }
    let last = &p[p.len() - 1];
    // Extrapolate the noise part: e² = floor² + noise², noise ∝ t^(−1/2).
    let noise_now = (last.error.powi(2) - floor.powi(2)).max(1e-300).sqrt();
    let noise_needed = (error.powi(2) - floor.powi(2)).max(1e-300).sqrt();
    last.seconds * (noise_now / noise_needed).powi(2)
}

/// For each diffusion model, the largest error below which the walk needs less time.
fn crossovers(curves: &[MethodCurve]) -> Vec<Crossover> {
    let Some(walk) = curves.iter().find(|c| c.method == "random-walk") else {
        return Vec::new();
    };
    let errors: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.error))
        .filter(|e| *e > 0.0)
        .collect();
    let (measured_lo, hi) = errors.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
        (lo.min(e), hi.max(e))
    });
    // Below the smallest measured error only extrapolation reaches; a decade is enough to
    // pass every diffusion floor that a few budgets can resolve.
    let lo = measured_lo / 10.0;
    curves
        .iter()
        .filter(|c| c.method != "random-walk")
        .map(|c| {
            // Scan errors downwards on a log grid; the crossover is where the walk first wins.
            let steps = 400;
            let mut found = None;
            for i in 0..=steps {
                let e = hi * (lo / hi).powf(i as f64 / steps as f64);
                // The walk is the reference's own estimator, unbiased by construction: what its
                // curve shows as bias is the spread of the noise estimate, so it gets no floor.
                let t = time_to_reach(walk, 0.0, e);
                if t < time_to_reach(c, c.bias_floor, e) {
                    found = Some((e, t));
                    break;
                }
            }
            Crossover {
                model: c.method.clone(),
                error_below: found.map(|f| f.0),
                walk_seconds: found.map(|f| f.1),
                extrapolated: found.is_some_and(|(e, _)| e < measured_lo),
            }
        })
        .collect()
}

pub fn to_markdown(r: &AccuracyReport) -> String {
    let mut out = format!(
        "# Accuracy against time: {}\n\n{}×{} pixels, {} on translucent objects. Reference: \
         random walk, {} spp in {:.1} s (its own relative noise {:.2}%). Errors are relative \
         RMSE over the object's pixels; bias and noise from two independent renders per \
         budget.\n\n| method | spp | time (s) | error | bias | noise |\n|---|---:|---:|---:|---:|---:|\n",
        r.scene,
        r.width,
        r.height,
        r.object_pixels,
        r.reference_spp,
        r.reference_seconds,
        100.0 * r.reference_noise
    );
    for c in &r.curves {
        for p in &c.points {
            out += &format!(
                "| {} | {} | {:.3} | {:.2}% | {:.2}% | {:.2}% |\n",
                c.method,
                p.spp,
                p.seconds,
                100.0 * p.error,
                100.0 * p.bias,
                100.0 * p.noise
            );
        }
    }
    out += "\n## Bias floors\n\n";
    for c in &r.curves {
        out += &match c.stops_improving_at_spp {
            Some(spp) => format!(
                "- {}: {:.2}%, reached by {} spp\n",
                c.method,
                100.0 * c.bias_floor,
                spp
            ),
            None => format!(
                "- {}: {:.2}% (still improving at the largest budget)\n",
                c.method,
                100.0 * c.bias_floor
            ),
        };
    }
    if !r.crossovers.is_empty() {
        out += "\n## Where the random walk becomes cheaper\n\n";
        for x in &r.crossovers {
            out += &match (x.error_below, x.walk_seconds) {
                (Some(e), Some(t)) => format!(
                    "- than {}: below {:.2}% error (the walk needs {:.2} s per render there{})\n",
                    x.model,
                    100.0 * e,
                    t,
                    if x.extrapolated {
                        ", extrapolated beyond its largest budget"
                    } else {
                        ""
                    }
                ),
                _ => format!(
                    "- than {}: not down to a tenth of the smallest error measured\n",
                    x.model
                ),
            };
        }
    }
    if !r.skipped.is_empty() {
        out += "\n## Not applicable here\n\n";
        for (m, why) in &r.skipped {
            out += &format!("- {m}: {why}\n");
        }
    }
    out
}

/// Error against time on log-log axes, one line per method.
pub fn to_svg(r: &AccuracyReport) -> std::result::Result<String, String> {
    use plotters::prelude::*;
    let pts: Vec<(f64, f64)> = r
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| (p.seconds, p.error)))
        .filter(|(t, e)| *t > 0.0 && *e > 0.0)
        .collect();
    let (t0, t1, e0, e1) = pts.iter().fold(
        (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64),
        |(t0, t1, e0, e1), &(t, e)| (t0.min(t), t1.max(t), e0.min(e), e1.max(e)),
    );
    if pts.is_empty() {
        return Err("no measured points to plot".into());
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("error against time: {}", r.scene),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (t0 / 1.5..t1 * 1.5).log_scale(),
                (e0 / 1.5..e1 * 1.5).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("wall time per render (s)")
            .y_desc("relative RMSE")
            .x_label_formatter(&|x| format!("{x:.2}"))
            .y_label_formatter(&|y| format!("{:.1}%", 100.0 * y))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, c) in r.curves.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let style = ShapeStyle {
                color: colour,
                filled: false,
                stroke_width: if c.method == "random-walk" { 3 } else { 2 },
            };
            let line: Vec<(f64, f64)> = c
                .points
                .iter()
                .filter(|p| p.seconds > 0.0 && p.error > 0.0)
                .map(|p| (p.seconds, p.error))
                .collect();
            chart
                .draw_series(LineSeries::new(line.clone(), style))
                .map_err(|e| e.to_string())?
                .label(c.method.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, style.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
