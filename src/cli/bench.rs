//! `lucent bench` and `lucent bench-translucent`: measured speed.

use super::{out, out_json, thread_pool};
use clap::Args;
use lucent::Result;
use lucent::scene::load_scene;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct BenchArgs {
    #[arg(default_value = "scenes/bench.toml")]
    scene: PathBuf,
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..))]
    repeats: u64,
    #[arg(long)]
    threads: Option<usize>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Measure instead how the per-ray cost grows with the mesh: icospheres from 5,120 to
    /// 1,310,720 triangles, the same coherent and incoherent rays on each, then the renderer
    /// itself on a rough glass sphere and a walked marble sphere of those sizes.
    #[arg(long)]
    scaling: bool,
    /// Measure instead build time against traversal speed: lucent's builder with more or
    /// less reinsertion and smaller leaves, and obvhs's PLOC presets, on the scene's recorded
    /// rays and on rays inside a 327,680-triangle icosphere (`--repeats` rounds, trees in
    /// turn).
    #[arg(long, conflicts_with = "scaling")]
    builds: bool,
    /// Measure instead what tracing a surface-only scene's paths as a wavefront gains: the
    /// scene rendered `--repeats` times each way, alternating, wavefront and path by path
    /// (the same image, bit for bit).
    #[arg(long, conflicts_with_all = ["scaling", "builds"])]
    wavefront: bool,
}

#[derive(Args)]
pub struct BenchTranslucentArgs {
    #[arg(default_values_t = ["scenes/marble.toml".to_string(), "scenes/milk.toml".to_string(), "scenes/skin.toml".to_string(), "scenes/leaf.toml".to_string(), "scenes/jade-front.toml".to_string(), "scenes/jade-back.toml".to_string()])]
    scenes: Vec<String>,
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..))]
    repeats: u64,
}

pub fn run(a: BenchArgs) -> Result<()> {
    if a.scaling {
        return run_scaling(&a);
    }
    if a.builds {
        return run_builds(&a);
    }
    if a.wavefront {
        return run_wavefront(&a);
    }
    let scene = load_scene(&a.scene)?;
    let pool = thread_pool(a.threads)?;
    let r = pool.install(|| lucent::bench::run(&scene, a.spp, a.repeats as usize));
    if a.json {
        out_json(&r);
        return Ok(());
    }
    out!(
        "scene                  {} ({} triangles, {} threads)",
        a.scene.display(),
        r.triangles,
        r.threads
    );
    out!("BVH build (CwBvh)      {:.1} ms (median)", r.bvh_build_ms);
    out!(
        "bare closest hit       {:.2} Mrays/s on {} recorded rays",
        r.bare_closest_rays_per_second / 1e6,
        r.recorded_closest_rays
    );
    out!(
        "bare shadow            {:.2} Mrays/s on {} recorded rays",
        r.bare_shadow_rays_per_second / 1e6,
        r.recorded_shadow_rays
    );
    out!(
        "bare mixed             {:.2} Mrays/s",
        r.bare_mixed_rays_per_second / 1e6
    );
    out!(
        "obvhs's traversal      closest hit {:.2}, shadow {:.2}, mixed {:.2} Mrays/s (same tree, rays and triangle test)",
        r.obvhs_closest_rays_per_second / 1e6,
        r.obvhs_shadow_rays_per_second / 1e6,
        r.obvhs_mixed_rays_per_second / 1e6
    );
    out!(
        "renderer               {:.2} Mrays/s ({} rays, {} spp, {:.3} s)",
        r.render_rays_per_second / 1e6,
        r.render_rays,
        r.spp,
        r.render_seconds
    );
    out!(
        "renderer / bare        {:.0}% (the share of lucent's own bare searches' throughput)",
        100.0 * r.renderer_share_of_bare
    );
    out!(
        "renderer / bare obvhs  {:.0}% (of obvhs's own traversal's; issue 14's target: at least 75%)",
        100.0 * r.renderer_share_of_bare_obvhs
    );
    let interval = r
        .renderer_share_of_bare_obvhs_interval
        .map_or(String::new(), |i| {
            format!(", the median within {}", i.describe(100.0, 0, "%"))
        });
    out!(
        "  repeat by repeat     median {:.0}% over {} repeats{interval}",
        100.0 * r.renderer_share_of_bare_obvhs_median,
        a.repeats
    );
    out!(
        "obvhs PLOC CwBvh       build {:.1} ms, closest hit {:.2} Mrays/s on the same rays (lucent builds with binned SAH)",
        r.ploc_build_ms,
        r.ploc_closest_rays_per_second / 1e6
    );
    Ok(())
}

fn run_wavefront(a: &BenchArgs) -> Result<()> {
    let scene = load_scene(&a.scene)?;
    let pool = thread_pool(a.threads)?;
    let Some(g) = pool.install(|| lucent::bench::wavefront_gain(&scene, a.spp, a.repeats as usize))
    else {
        return Err(lucent::Error::input(
            &a.scene,
            "materials",
            "the scene has a translucent or volume material, so its paths are traced one by one and no wavefront is measured",
            "give --wavefront a scene whose materials are all surfaces (e.g. scenes/harness/surfaces.toml)",
        ));
    };
    if a.json {
        out_json(&g);
        return Ok(());
    }
    out!(
        "{}, {} spp, {} rounds: wavefront {:.3} s, path by path {:.3} s (medians); wavefront / path by path {:.3} (quartiles {:.3}-{:.3})",
        a.scene.display(),
        a.spp,
        g.rounds,
        g.wavefront_seconds_median,
        g.path_by_path_seconds_median,
        g.time_ratio_median,
        g.time_ratio_quartiles.0,
        g.time_ratio_quartiles.1
    );
    Ok(())
}

fn run_builds(a: &BenchArgs) -> Result<()> {
    let scene = load_scene(&a.scene)?;
    let pool = thread_pool(a.threads)?;
    let rows = pool.install(|| lucent::bench::builds(&scene, a.spp, 7, a.repeats as usize));
    if a.json {
        out_json(&rows);
        return Ok(());
    }
    let mut set = "";
    for r in &rows {
        if r.rays != set {
            set = &r.rays;
            out!(
                "{} ({} triangles):\n{:<42} {:>10} {:>14} {:>14} {:>10} {:>10}",
                if set == "scene" {
                    format!("{}, recorded rays", a.scene.display())
                } else {
                    "icosphere, rays inside".to_string()
                },
                r.triangles,
                "tree",
                "build ms",
                "closest Mr/s",
                "shadow Mr/s",
                "nodes/ray",
                "tris/ray"
            );
        }
        out!(
            "{:<42} {:>10.1} {:>14.2} {:>14} {:>10.2} {:>10.2}",
            r.method,
            r.build_ms,
            r.closest_rays_per_second / 1e6,
            r.shadow_rays_per_second
                .map_or("-".to_string(), |s| format!("{:.2}", s / 1e6)),
            r.nodes_per_ray,
            r.triangles_per_ray
        );
    }
    out!(
        "(build: median of {0} rounds; rays per second: best of {0}; nodes and triangles tested per closest-hit ray: exact)",
        a.repeats
    );
    Ok(())
}

fn run_scaling(a: &BenchArgs) -> Result<()> {
    let pool = thread_pool(a.threads)?;
    let levels = [4, 5, 6, 7, 8];
    let rows = pool.install(|| lucent::bench::scaling(&levels, 1 << 18, a.repeats as usize));
    let rendered = pool.install(|| lucent::bench::renderer_scaling(&levels, a.repeats as usize))?;
    if a.json {
        let report = serde_json::json!({ "searches": rows, "renderer": rendered });
        out_json(&report);
        return Ok(());
    }
    out!(
        "{:>10} {:>10} {:>14} {:>8} {:>12} {:>14} {:>8} {:>12}",
        "triangles",
        "build ms",
        "camera ns/ray",
        "× first",
        "nodes, tris",
        "inner ns/ray",
        "× first",
        "nodes, tris"
    );
    let first = &rows[0];
    for r in &rows {
        out!(
            "{:>10} {:>10.1} {:>14.1} {:>8.2} {:>12} {:>14.1} {:>8.2} {:>12}",
            r.triangles,
            r.build_ms,
            r.primary_ns_per_ray,
            r.primary_ns_per_ray / first.primary_ns_per_ray,
            format!(
                "{:.1}, {:.1}",
                r.primary_counts_per_ray.0, r.primary_counts_per_ray.1
            ),
            r.inner_ns_per_ray,
            r.inner_ns_per_ray / first.inner_ns_per_ray,
            format!(
                "{:.1}, {:.1}",
                r.inner_counts_per_ray.0, r.inner_counts_per_ray.1
            )
        );
    }
    out!(
        "(ns per ray per thread: wall time × threads / rays; best of {} passes; nodes and triangles tested per ray: exact)",
        a.repeats
    );
    out!("");
    out!(
        "{:26} {:>10} {:>10} {:>8} {:>12} {:>8}",
        "renderer",
        "triangles",
        "ns/ray",
        "× first",
        "µs/sample",
        "× first"
    );
    for scene in rendered.chunk_by(|a, b| a.scene == b.scene) {
        let first = &scene[0];
        for r in scene {
            out!(
                "{:26} {:>10} {:>10.1} {:>8.2} {:>12.2} {:>8.2}",
                r.scene,
                r.triangles,
                r.ns_per_ray,
                r.ns_per_ray / first.ns_per_ray,
                r.us_per_sample,
                r.us_per_sample / first.us_per_sample
            );
        }
    }
    out!(
        "(the fastest of {} renders of each; wall time × threads over the render's rays and samples)",
        a.repeats
    );
    Ok(())
}

pub fn run_translucent(a: BenchTranslucentArgs) -> Result<()> {
    out!(
        "{:24} {:>14} {:>14} {:>8} {:>12} {:>12} {:>14} {:>14}",
        "scene",
        "translucent",
        "opaque",
        "ratio",
        "Mrays/s tr.",
        "Mrays/s op.",
        "random walk",
        "Msteps/s"
    );
    for path in &a.scenes {
        let translucent = load_scene(Path::new(path))?;
        let mut opaque = load_scene(Path::new(path))?;
        lucent::bench::make_opaque(&mut opaque);
        let r =
            lucent::bench::translucent_row(path, &translucent, &opaque, a.spp, a.repeats as usize);
        let walk = match lucent::bench::random_walk_timing(Path::new(path), a.spp)? {
            Some((ns, steps)) => (format!("{ns:.0} ns"), format!("{:.2}", steps / 1e6)),
            None => ("n/a".to_string(), "-".to_string()),
        };
        out!(
            "{:24} {:>11.0} ns {:>11.0} ns {:>7.2}x {:>12.2} {:>12.2} {:>14} {:>14}",
            r.scene,
            r.translucent_ns_per_sample,
            r.opaque_ns_per_sample,
            r.ratio,
            r.translucent_rays_per_second / 1e6,
            r.opaque_rays_per_second / 1e6,
            walk.0,
            walk.1
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct BenchTexturesArgs {
    #[arg(default_values_t = ["scenes/skin-textured.toml".to_string(), "scenes/marble-veined.toml".to_string()])]
    scenes: Vec<String>,
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..))]
    repeats: u64,
}

/// Time per sample of textured scenes against the same scenes with each map's mean.
pub fn run_textures(a: BenchTexturesArgs) -> Result<()> {
    out!(
        "{:28} {:>14} {:>14} {:>8}",
        "scene",
        "textured",
        "constants",
        "ratio"
    );
    for path in &a.scenes {
        let (textured, constant) = lucent::bench::textured_and_constant(Path::new(path))?;
        let samples = (textured.film.width * textured.film.height) as f64 * a.spp as f64;
        // Alternate the two, so a change in the machine's speed touches both alike.
        let (mut t, mut c) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..a.repeats {
            t = t.min(lucent::bench::best_time(&textured, a.spp, 1).0);
            c = c.min(lucent::bench::best_time(&constant, a.spp, 1).0);
        }
        out!(
            "{:28} {:>11.0} ns {:>11.0} ns {:>7.3}x",
            path,
            t * 1e9 / samples,
            c * 1e9 / samples,
            t / c
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct BenchTextureSpaceArgs {
    #[arg(default_value = "scenes/accuracy.toml")]
    scene: PathBuf,
    /// Samples per pixel of the render-cost comparison.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..))]
    repeats: u64,
    /// Samples per pixel of the random-walk reference the bias floors are measured against.
    #[arg(long, default_value_t = 1024)]
    reference_spp: u32,
    /// Budgets (spp) of the time-to-floor comparison.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 4, 8, 16, 32, 64, 128, 256])]
    budgets: Vec<u32>,
    #[arg(long)]
    json: bool,
}

pub fn run_texture_space(a: BenchTextureSpaceArgs) -> Result<()> {
    let r = lucent::texture_space::bench::run(
        &a.scene,
        a.spp,
        a.repeats as usize,
        a.reference_spp,
        &a.budgets,
    )?;
    if a.json {
        out_json(&r);
        return Ok(());
    }
    out!("scene {}", r.scene);
    for s in &r.setup {
        out!(
            "set-up at {:.2} texels/mm: {} texels ({} covered), {} samples/texel: {:.3} s = {:.2} s per million texels (atlas {:.3}, irradiance {:.3}, blur {:.3})",
            s.texels_per_mm,
            s.texels,
            s.covered,
            s.irradiance_samples,
            s.seconds,
            s.seconds_per_million_texels,
            s.times.atlas,
            s.times.irradiance,
            s.times.blur
        );
    }
    out!(
        "render: texture-space {:.0} ns/sample, opaque {:.0} ns/sample: {:.3}x",
        r.render.translucent_ns_per_sample,
        r.render.opaque_ns_per_sample,
        r.render.ratio
    );
    for f in &r.floors {
        out!(
            "{:28} bias floor {:.2}%, reached in {}",
            f.method,
            100.0 * f.bias_floor,
            match f.seconds_to_floor {
                Some(t) => format!("{t:.3} s"),
                None => format!("more than {:.3} s (still improving)", f.largest_seconds),
            }
        );
    }
    if let Some(s) = r.speedup_to_floor {
        let bound = r
            .floors
            .first()
            .is_some_and(|f| f.seconds_to_floor.is_none());
        out!(
            "texture-space reaches its floor {s:.1}x sooner{}",
            if bound {
                " (at least: the probe method was still improving)"
            } else {
                ""
            }
        );
    }
    Ok(())
}
