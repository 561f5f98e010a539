//! What the wavefront gains (`lucent bench --wavefront`): a surface-only scene rendered
//! alternately as a wavefront and path by path, each in one pass, in one process, so that
//! the machine's drift between minutes falls on both alike. Both give the same image, bit for
//! bit.

use crate::render::{RenderOptions, render_in_one_pass};
use crate::scene::Scene;

#[derive(Clone, Debug, serde::Serialize)]
pub struct WavefrontGain {
    pub rounds: usize,
    /// Per round, the wavefront's render time over the path-by-path render's next to it: the
    /// median and the quartiles.
    pub time_ratio_median: f64,
    pub time_ratio_quartiles: (f64, f64),
    pub wavefront_seconds_median: f64,
    pub path_by_path_seconds_median: f64,
}

/// `rounds` pairs of renders at `spp`, which of the two goes first alternating, on the
/// current rayon pool. None if the scene is not surface-only (no wavefront is traced there).
pub fn wavefront_gain(scene: &Scene, spp: u32, rounds: usize) -> Option<WavefrontGain> {
    if !scene.surface_only() {
        return None;
    }
    let options = RenderOptions {
        spp,
        seed: scene.film.seed,
        sampler: scene.film.sampler,
    };
    let seconds = |wavefront| {
        render_in_one_pass(scene, options, wavefront)
            .stats
            .wall_time
            .as_secs_f64()
    };
    let (mut w, mut p) = (Vec::new(), Vec::new());
    for round in 0..rounds.max(1) {
        if round % 2 == 0 {
            w.push(seconds(true));
            p.push(seconds(false));
        } else {
            p.push(seconds(false));
            w.push(seconds(true));
        }
    }
    let ratios: Vec<f64> = w.iter().zip(&p).map(|(w, p)| w / p).collect();
    Some(WavefrontGain {
        rounds: ratios.len(),
        time_ratio_median: crate::stats::median(ratios.clone()),
        time_ratio_quartiles: (
            crate::stats::quantile(ratios.clone(), 0.25),
            crate::stats::quantile(ratios, 0.75),
        ),
        wavefront_seconds_median: crate::stats::median(w),
        path_by_path_seconds_median: crate::stats::median(p),
    })
}
