//! The paired benchmark against Mitsuba 3 (`lucent bench-mitsuba`): each harness scene rendered
//! by both renderers on this machine, time per sample and error at equal wall time side by
//! side, with lucent/Mitsuba ratios (issue 14's measure).

use super::{HarnessOptions, HarnessReport, run};
use crate::error::Result;
use serde::Serialize;
use std::path::Path;

/// One scene's pairing.
#[derive(Clone, Debug, Serialize)]
pub struct Pair {
    pub scene: String,
    /// Mitsuba's integrator: "path" or "volpathmis".
    pub integrator: &'static str,
    /// lucent's method on that scene ("path", or the random walk).
    pub method: String,
    pub pixels: u64,
    pub lucent_us_per_sample: f64,
    /// Mitsuba's time per sample once its kernels are compiled.
    pub mitsuba_us_per_sample: f64,
    /// lucent's time per sample over Mitsuba's (below 1: lucent is faster): the median over
    /// the timing rounds of each round's ratio.
    pub time_per_sample_ratio: f64,
    /// The smallest and largest round's ratio.
    pub time_per_sample_ratio_range: (f64, f64),
    /// Where the median ratio lies with at least [`crate::stats::TIMING_CONFIDENCE`] (order
    /// statistics of the rounds; None with fewer than 6 rounds): the target of at most 1.0 is
    /// shown met only if its upper end is.
    pub time_per_sample_ratio_interval: Option<crate::stats::MedianInterval>,
    pub timing_rounds: usize,
    /// Per wall-time budget: lucent's time to reach Mitsuba's error over Mitsuba's.
    pub time_to_equal_error: Vec<(f64, f64)>,
    /// Whether the two renderers' images agreed to their noise.
    pub same_expectation: bool,
    pub report: HarnessReport,
}

/// Runs the harness on every scene, into `out/<scene stem>`.
pub fn pairs(scenes: &[&Path], out: &Path, o: &HarnessOptions) -> Result<Vec<Pair>> {
    std::fs::create_dir_all(out)
        .map_err(|e| crate::error::Error::io(out, "could not create the folder", e))?;
    let mut pairs = Vec::new();
    for &scene in scenes {
        let stem = scene
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        let text = crate::scene::read_scene_text(scene)?;
        let desc = crate::scene::desc::SceneDesc::parse(&text, scene)?;
        let pixels = desc.film.width as u64 * desc.film.height as u64;
        let report = run(scene, &out.join(&stem), o)?;
        let row = &report.rows[0];
        let samples = (pixels * row.spp as u64) as f64;
        // Medians over the rounds: this machine's speed drifts between minutes, and each
        // round's two renders are seconds apart.
        let us = |f: fn(&super::TimingRound) -> f64| {
            crate::stats::median(report.timing.iter().map(|r| 1e6 * f(r) / samples).collect())
        };
        let lucent_us = us(|r| r.lucent_seconds);
        let mitsuba_us = us(|r| r.mitsuba_seconds);
        let ratios: Vec<f64> = report
            .timing
            .iter()
            .map(|r| r.lucent_seconds / r.mitsuba_seconds)
            .collect();
        let range = ratios
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
                (lo.min(r), hi.max(r))
            });
        let timing_rounds = ratios.len();
        let interval =
            crate::stats::median_interval(ratios.clone(), crate::stats::TIMING_CONFIDENCE);
        let ratio = crate::stats::median(ratios);
        pairs.push(Pair {
            scene: scene.display().to_string(),
            integrator: report.integrator,
            method: row.method.clone(),
            pixels,
            lucent_us_per_sample: lucent_us,
            mitsuba_us_per_sample: mitsuba_us,
            time_per_sample_ratio: ratio,
            time_per_sample_ratio_range: range,
            time_per_sample_ratio_interval: interval,
            timing_rounds,
            time_to_equal_error: report
                .equal_time
                .iter()
                .map(|e| (e.budget_seconds, e.time_to_equal_error))
                .collect(),
            same_expectation: report.rows.iter().all(|r| r.report.same_expectation),
            report,
        });
    }
    Ok(pairs)
}

/// The pairs as a Markdown table.
pub fn to_markdown(pairs: &[Pair]) -> String {
    let mut s = String::from(
        "| scene | lucent / Mitsuba | lucent time / sample | Mitsuba time / sample | ratio (range; where the median lies) | equal error: lucent's time / Mitsuba's (budget) | same expectation |\n|---|---|---|---|---|---|---|\n",
    );
    for p in pairs {
        let budgets: Vec<String> = p
            .time_to_equal_error
            .iter()
            .map(|(b, r)| format!("{r:.2} ({b} s)"))
            .collect();
        let mut ratio = if p.timing_rounds > 1 {
            format!(
                "{:.2} ({:.2}–{:.2}, {} rounds)",
                p.time_per_sample_ratio,
                p.time_per_sample_ratio_range.0,
                p.time_per_sample_ratio_range.1,
                p.timing_rounds
            )
        } else {
            format!("{:.2}", p.time_per_sample_ratio)
        };
        if let Some(i) = p.time_per_sample_ratio_interval {
            ratio += &format!("; median in {}", i.describe(1.0, 2, ""));
        }
        s += &format!(
            "| {} | {} / {} | {:.2} µs | {:.2} µs | {} | {} | {} |\n",
            p.scene,
            p.method,
            p.integrator,
            p.lucent_us_per_sample,
            p.mitsuba_us_per_sample,
            ratio,
            budgets.join(", "),
            if p.same_expectation {
                "yes"
            } else {
                "REJECTED"
            }
        );
    }
    s
}
