//! The Mitsuba 3 comparison harness: a lucent scene is exported, rendered by a real Mitsuba 3
//! (its Python package, run from a venv) and by lucent, twice each with independent seeds, and
//! the images are compared statistically ([`crate::compare`]). Translucent objects are
//! rendered by lucent's random walk and, if asked, by each diffusion model, against Mitsuba's
//! volumetric path tracing of the same medium.

use crate::compare::{self, Report};
use crate::error::{Error, Result};
use crate::profile::ModelKind;
use crate::render::{RenderOptions, render};
use crate::scene::desc::{MaterialDesc, SceneDesc};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The renderer script, shipped inside the binary so the harness runs from anywhere.
const SCRIPT: &str = include_str!("../scripts/mitsuba_render.py");

/// How to set Mitsuba 3 up for lucent (what every "not installed" message tells).
pub const SETUP: &str = "run scripts/setup-mitsuba from lucent's folder (it makes .venv-mitsuba: python3 -m venv .venv-mitsuba && .venv-mitsuba/bin/pip install mitsuba numpy, and installs Debian's libllvm19 for llvm_ad_rgb), or give --python";

#[derive(Clone, Debug)]
pub struct HarnessOptions {
    pub spp: u32,
    pub variant: String,
    /// Diffusion models to compare besides the random walk (translucent scenes).
    pub models: Vec<ModelKind>,
    pub python: Option<PathBuf>,
    pub block: usize,
    pub alpha: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// "path" for a surface scene; the translucent model otherwise.
    pub method: String,
    pub spp: u32,
    pub lucent_seconds_per_render: f64,
    pub mitsuba_seconds_per_render: f64,
    pub report: Report,
}

#[derive(Clone, Debug, Serialize)]
pub struct HarnessReport {
    pub scene: String,
    pub mitsuba: String,
    pub variant: String,
    pub integrator: &'static str,
    pub warnings: Vec<String>,
    pub rows: Vec<Row>,
}

/// The Python that has Mitsuba 3: `--python`, then $LUCENT_MITSUBA_PYTHON, then
/// .venv-mitsuba/bin/python in the current folder; checked by importing Mitsuba and setting
/// the variant.
pub fn find_python(explicit: Option<&Path>, variant: &str) -> Result<PathBuf> {
    let python = explicit
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os("LUCENT_MITSUBA_PYTHON").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(".venv-mitsuba/bin/python"));
    if !python.is_file() {
        return Err(Error::input(
            &python,
            "Mitsuba 3",
            "no Python with Mitsuba 3 is there",
            SETUP,
        ));
    }
    // Mitsuba runs in the export folder: the interpreter's path must not be relative. (Not
    // canonicalized: a venv's python is a link that must keep its venv path.)
    let python =
        std::path::absolute(&python).map_err(|e| Error::io(&python, "could not resolve", e))?;
    let out = mitsuba_command(&python, variant)
        .args([
            "-c",
            &format!("import mitsuba as mi; mi.set_variant('{variant}'); print(mi.__version__)"),
        ])
        .output()
        .map_err(|e| Error::io(&python, "could not run", e))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("no message");
        return Err(Error::input(
            &python,
            "Mitsuba 3",
            format!(
                "importing Mitsuba with the {variant} variant failed: {}",
                last.trim()
            ),
            SETUP,
        ));
    }
    Ok(python)
}

/// A command running `python`, with DRJIT_LIBLLVM_PATH pointed at Debian's libLLVM 19 for the
/// LLVM variants where it is not set (Mitsuba's JIT crashes with LLVM 15, which Debian 12
/// installs by default).
fn mitsuba_command(python: &Path, variant: &str) -> Command {
    let mut c = Command::new(python);
    if variant.starts_with("llvm") && std::env::var_os("DRJIT_LIBLLVM_PATH").is_none() {
        for candidate in [
            "/usr/lib/x86_64-linux-gnu/libLLVM-19.so.1",
            "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
            "/usr/lib/llvm-19/lib/libLLVM-19.so",
            "/usr/lib/aarch64-linux-gnu/libLLVM-19.so.1",
        ] {
            if Path::new(candidate).is_file() {
                c.env("DRJIT_LIBLLVM_PATH", candidate);
                break;
            }
        }
    }
    c
}

#[derive(serde::Deserialize)]
struct ScriptRender {
    seconds: f64,
    path: String,
}

#[derive(serde::Deserialize)]
struct ScriptOutput {
    mitsuba: String,
    renders: Vec<ScriptRender>,
}

/// The scene with every translucent material's model set to `model`.
fn with_model(desc: &SceneDesc, model: ModelKind) -> SceneDesc {
    let mut d = desc.clone();
    for m in d.materials.values_mut() {
        if let MaterialDesc::Translucent { model: m, .. } = m {
            *m = model;
        }
    }
    d
}

/// Runs the harness on the scene at `scene_path`, writing every image into `dir`.
pub fn run(scene_path: &Path, dir: &Path, o: &HarnessOptions) -> Result<HarnessReport> {
    crate::output::check_folder_destination(dir)?;
    let python = find_python(o.python.as_deref(), &o.variant)?;
    let text = crate::scene::read_scene_text(scene_path)?;
    let mut desc = SceneDesc::parse(&text, scene_path)?;
    desc.film.spp = o.spp;
    let translucent = desc
        .materials
        .values()
        .any(|m| matches!(m, MaterialDesc::Translucent { .. }));
    // Mitsuba renders the medium itself: the scene as the random walk sees it.
    let walk = with_model(&desc, ModelKind::RandomWalk);
    let scene = crate::scene::build::build_scene(&walk, scene_path)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "could not create the folder", e))?;
    let export_dir = dir.join("mitsuba");
    let exported = crate::export::mitsuba::export(&walk, &scene, scene_path, &export_dir, false)?;
    let script = dir.join("mitsuba_render.py");
    crate::output::write_text_atomic(&script, SCRIPT)?;
    // Mitsuba runs in the export folder.
    let script =
        std::path::absolute(&script).map_err(|e| Error::io(&script, "could not resolve", e))?;

    let seeds = [1u64, 2];
    let out = mitsuba_command(&python, &o.variant)
        .arg(&script)
        .args([
            o.variant.as_str(),
            "scene.xml",
            &o.spp.to_string(),
            "mitsuba",
        ])
        .args(seeds.map(|s| s.to_string()))
        .current_dir(&export_dir)
        .output()
        .map_err(|e| Error::io(&python, "could not run", e))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("no message");
        return Err(Error::input(
            &export_dir.join("scene.xml"),
            "Mitsuba 3 render",
            format!("Mitsuba failed: {}", last.trim()),
            "check the exported scene.xml (or report the exporter's mistake)",
        ));
    }
    let script_out: ScriptOutput = serde_json::from_slice(&out.stdout).map_err(|e| {
        Error::input(
            &script,
            "Mitsuba 3 render",
            format!("unreadable report: {e}"),
            SETUP,
        )
    })?;
    let mitsuba_images: Vec<crate::image::Image> = script_out
        .renders
        .iter()
        .map(|r| crate::image::read_exr(&export_dir.join(&r.path)))
        .collect::<Result<_>>()?;
    let mitsuba_seconds =
        script_out.renders.iter().map(|r| r.seconds).sum::<f64>() / script_out.renders.len() as f64;

    let mut methods = vec![if translucent {
        ModelKind::RandomWalk
    } else {
        ModelKind::Dipole
    }];
    if translucent {
        methods.extend(
            o.models
                .iter()
                .copied()
                .filter(|m| *m != ModelKind::RandomWalk),
        );
    }
    let mut rows = Vec::new();
    for model in methods {
        let method = if translucent {
            model.name().to_string()
        } else {
            "path".to_string()
        };
        let scene = crate::scene::build::build_scene(&with_model(&desc, model), scene_path)?;
        let mut images = Vec::new();
        let start = Instant::now();
        for seed in seeds {
            let image = render(
                &scene,
                RenderOptions { spp: o.spp, seed },
                &indicatif::ProgressBar::hidden(),
            )
            .image;
            crate::image::write_outputs(
                &image,
                &dir.join(format!("lucent-{method}-{seed}.exr")),
                None,
            )?;
            images.push(image);
        }
        let lucent_seconds = start.elapsed().as_secs_f64() / seeds.len() as f64;
        let report = compare::compare(
            (&images[0], Some(&images[1])),
            (&mitsuba_images[0], Some(&mitsuba_images[1])),
            None,
            o.block,
            o.alpha,
        )
        .map_err(|e| Error::input(scene_path, "harness", e, "render both at one film size"))?;
        let diff = compare::difference_image(
            &images[0],
            Some(&images[1]),
            &mitsuba_images[0],
            Some(&mitsuba_images[1]),
        );
        let png = dir.join(format!("difference-{method}.png"));
        crate::output::commit(vec![crate::output::Staged::new(&png, |t| {
            crate::image::encode_png(&diff, 0.0, t)
        })?])?;
        rows.push(Row {
            method,
            spp: o.spp,
            lucent_seconds_per_render: lucent_seconds,
            mitsuba_seconds_per_render: mitsuba_seconds,
            report,
        });
    }
    Ok(HarnessReport {
        scene: scene_path.display().to_string(),
        mitsuba: script_out.mitsuba,
        variant: o.variant.clone(),
        integrator: if exported.volumetric {
            "volpathmis"
        } else {
            "path"
        },
        warnings: exported.warnings,
        rows,
    })
}

pub fn to_markdown(r: &HarnessReport) -> String {
    let mut s = format!(
        "{} against Mitsuba {} ({}, {})\n\n| method | spp | lucent s/render | Mitsuba s/render | A/B − 1 (r, g, b) | ± | block RMSE | family p | same expectation |\n|---|---|---|---|---|---|---|---|---|\n",
        r.scene, r.mitsuba, r.variant, r.integrator
    );
    for row in &r.rows {
        let c = &row.report.channels;
        s += &format!(
            "| {} | {} | {:.3} | {:.3} | {:+.2}%, {:+.2}%, {:+.2}% | {:.2}% | {:.2}% | {:.3} | {} |\n",
            row.method,
            row.spp,
            row.lucent_seconds_per_render,
            row.mitsuba_seconds_per_render,
            100.0 * c[0].relative_difference,
            100.0 * c[1].relative_difference,
            100.0 * c[2].relative_difference,
            100.0
                * c.iter()
                    .map(|c| c.relative_difference_stderr)
                    .fold(0.0, f64::max),
            100.0 * c.iter().map(|c| c.block_relative_rmse).fold(0.0, f64::max),
            row.report.family_p,
            if row.report.same_expectation {
                "yes"
            } else {
                "REJECTED"
            }
        );
    }
    for w in &r.warnings {
        s += &format!("\nwarning: {w}");
    }
    s
}
