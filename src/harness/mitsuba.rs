//! The Mitsuba 3 side of the harness: finding a Python that has it, and running the renderer
//! script on an exported scene in a process of its own.

use super::SETUP;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The renderer script, shipped inside the binary so the harness runs from anywhere.
pub(super) const SCRIPT: &str = include_str!("../../scripts/mitsuba_render.py");
/// The script that traces recorded rays through Mitsuba's acceleration structure.
pub(super) const RAYS_SCRIPT: &str = include_str!("../../scripts/mitsuba_rays.py");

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
        let last = last_line(&out.stderr);
        return Err(Error::input(
            &python,
            "Mitsuba 3",
            format!(
                "importing Mitsuba with the {variant} variant failed: {}",
                last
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

/// The last non-empty line a failed Python process wrote (its exception).
fn last_line(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    text.lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("no message")
        .trim()
        .to_string()
}

/// What the ray script reports: its fastest pass and the hits of one copy of the rays.
#[derive(serde::Deserialize)]
pub(super) struct TracedRays {
    pub mitsuba: String,
    pub seconds: f64,
    pub hits: usize,
    pub rays: usize,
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

/// One Mitsuba 3 process: the renderer script run on an exported scene.
pub(super) struct MitsubaRunner<'a> {
    pub python: &'a Path,
    pub variant: &'a str,
    pub script: &'a Path,
    pub export_dir: &'a Path,
}

impl MitsubaRunner<'_> {
    /// Renders the exported scene at `spp` once per seed in one process; returns the images,
    /// each render's seconds and Mitsuba's version.
    pub(super) fn render(
        &self,
        spp: u32,
        prefix: &str,
        seeds: &[u64],
    ) -> Result<(Vec<crate::image::Image>, Vec<f64>, String)> {
        let (python, export_dir, script) = (self.python, self.export_dir, self.script);
        let out = mitsuba_command(python, self.variant)
            .arg(script)
            .args([self.variant, "scene.xml", &spp.to_string(), prefix])
            .args(seeds.iter().map(|s| s.to_string()))
            .current_dir(export_dir)
            .output()
            .map_err(|e| Error::io(python, "could not run", e))?;
        if !out.status.success() {
            let last = last_line(&out.stderr);
            return Err(Error::input(
                &export_dir.join("scene.xml"),
                "Mitsuba 3 render",
                format!("Mitsuba failed: {}", last),
                "check the exported scene.xml (or report the exporter's mistake)",
            ));
        }
        let report: ScriptOutput = serde_json::from_slice(&out.stdout).map_err(|e| {
            Error::input(
                script,
                "Mitsuba 3 render",
                format!("unreadable report: {e}"),
                SETUP,
            )
        })?;
        let images = report
            .renders
            .iter()
            .map(|r| crate::image::read_exr(&export_dir.join(&r.path)))
            .collect::<Result<Vec<_>>>()?;
        Ok((
            images,
            report.renders.iter().map(|r| r.seconds).collect(),
            report.mitsuba,
        ))
    }

    /// Traces the rays in `rays_file` (`kind` "closest" or "shadow") with the ray script,
    /// `copies` times over in one wavefront, `repeats` times.
    pub(super) fn trace(
        &self,
        rays_file: &Path,
        kind: &str,
        copies: usize,
        repeats: usize,
    ) -> Result<TracedRays> {
        let (python, export_dir, script) = (self.python, self.export_dir, self.script);
        let out = mitsuba_command(python, self.variant)
            .arg(script)
            .arg(self.variant)
            .arg("scene.xml")
            .arg(rays_file)
            .args([kind, &copies.to_string(), &repeats.to_string()])
            .current_dir(export_dir)
            .output()
            .map_err(|e| Error::io(python, "could not run", e))?;
        if !out.status.success() {
            return Err(Error::input(
                &export_dir.join("scene.xml"),
                "Mitsuba 3 ray tracing",
                format!("Mitsuba failed: {}", last_line(&out.stderr)),
                "check the exported scene.xml (or report the exporter's mistake)",
            ));
        }
        serde_json::from_slice(&out.stdout).map_err(|e| {
            Error::input(
                script,
                "Mitsuba 3 ray tracing",
                format!("unreadable report: {e}"),
                SETUP,
            )
        })
    }
}
