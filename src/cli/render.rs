//! `lucent render`: a scene to an EXR film and a PNG preview, progressively, with checkpoints,
//! a time limit, resumption and sample ranges for splitting one frame over processes.

use super::{out, progress_bar, thread_pool};
use clap::Args;
use lucent::render::{Control, Film, Stop, render_film};
use lucent::scene::load_scene;
use lucent::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Exit status of a render stopped by SIGINT or SIGTERM (128 + SIGINT, the shell convention).
const EXIT_INTERRUPTED: u8 = 130;

#[derive(Args)]
pub struct RenderArgs {
    scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, in the current folder). The PNG
    /// preview goes beside it with the extension .png.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (overrides the scene's film.spp).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "spp_range")]
    spp: Option<u32>,
    /// Render only samples A..B of every pixel (A included, B not), for splitting one frame
    /// over processes; `lucent merge` combines the parts.
    #[arg(long, value_parser = parse_range)]
    spp_range: Option<(u32, u32)>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of the per-pixel random streams (overrides film.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Skip the PNG preview.
    #[arg(long)]
    no_png: bool,
    /// Write the image of the passes finished so far every this many seconds.
    #[arg(long, value_parser = parse_seconds)]
    checkpoint_seconds: Option<f64>,
    /// Stop cleanly at the last pass boundary before this many seconds of rendering.
    #[arg(long, value_parser = parse_seconds)]
    time_limit: Option<f64>,
    /// Continue the render in the output EXR (a checkpoint, or a finished render given more
    /// samples) to the same bits as an uninterrupted render.
    #[arg(long)]
    resume: bool,
}

fn parse_range(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not a sample range A..B with A < B (for example 0..64)");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a >= b {
        return Err(bad());
    }
    Ok((a, b))
}

fn parse_seconds(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 && t < 1e9 => Ok(t),
        _ => Err(format!(
            "`{s}` is not a positive number of seconds below 10⁹"
        )),
    }
}

/// The outputs of a render, checked before any work is done.
struct Outputs {
    exr: PathBuf,
    png: Option<PathBuf>,
    exposure: f32,
}

impl Outputs {
    fn write(&self, film: &Film) -> Result<()> {
        use lucent::output::{Staged, commit};
        let mut staged = vec![Staged::new(&self.exr, |tmp| film.write_exr(tmp))?];
        if let Some(png) = &self.png {
            let image = film.image();
            staged.push(Staged::new(png, |tmp| {
                lucent::image::encode_png(&image, self.exposure, tmp)
            })?);
        }
        commit(staged)
    }

    fn describe(&self) -> String {
        match &self.png {
            Some(png) => format!("{} and {}", self.exr.display(), png.display()),
            None => self.exr.display().to_string(),
        }
    }
}

pub fn run(a: RenderArgs) -> Result<ExitCode> {
    let exr = a.output.clone().unwrap_or_else(|| {
        PathBuf::from(
            a.scene
                .file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "render".into()),
        )
        .with_extension("exr")
    });
    if exr.extension().and_then(|e| e.to_str()) != Some("exr") {
        return Err(Error::input(
            &exr,
            "-o/--output",
            "the output must end in .exr",
            "name the output like image.exr (the PNG preview is written beside it)",
        ));
    }
    let png = (!a.no_png).then(|| exr.with_extension("png"));
    lucent::output::check_file_destination(&exr)?;
    if let Some(png) = &png {
        lucent::output::check_file_destination(png)?;
    }
    let pool = thread_pool(a.threads)?;
    let load_start = Instant::now();
    let scene = super::with_spinner("loading (meshes, BVH, profile tables)", || {
        pool.install(|| load_scene(&a.scene))
    })?;
    let load_time = load_start.elapsed();
    for output in std::iter::once(&exr).chain(&png) {
        lucent::output::check_not_an_input(output, &scene.stats.inputs)?;
    }
    let (width, height) = (scene.film.width, scene.film.height);
    lucent::system::check_memory(
        &a.scene,
        "field `film`",
        lucent::render::memory_estimate_bytes(width, height),
    )?;
    out!("{}", scene.plan.summary());
    for line in lucent::integrator::reach::summary(&scene) {
        out!("{line}");
    }
    for n in &scene.stats.notes {
        out!("{n}");
    }
    for w in &scene.stats.warnings {
        eprintln!("lucent: warning: {w}");
    }
    let seed = a.seed.unwrap_or(scene.film.seed);
    let (first, end) = a.spp_range.unwrap_or((0, a.spp.unwrap_or(scene.film.spp)));
    let mut film = if a.resume {
        resume_film(&exr, &scene, seed, first, end)?
    } else {
        Film::new(width, height, seed, scene.stats.scene_id, first).with_sampler(scene.film.sampler)
    };
    let outputs = Outputs {
        exr,
        png,
        exposure: scene.film.exposure,
    };

    // SIGINT and SIGTERM only raise this flag: the pass under way is dropped, the finished
    // passes are written, and further signals cannot cut that write short.
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&interrupt))
            .map_err(|e| Error::io(Path::new("signal handler"), "could not install", e))?;
    }
    let control = Control {
        interrupt: Some(&interrupt),
        deadline: a
            .time_limit
            .map(|t| Instant::now() + Duration::from_secs_f64(t)),
        checkpoint_every: a.checkpoint_seconds.map(Duration::from_secs_f64),
    };
    let resumed_from = film.end;
    let progress = progress_bar(
        0,
        "{spinner} rendering [{bar:40}] {percent}% of samples, {elapsed} elapsed, eta {eta}",
    );
    let (s, stop) = pool.install(|| {
        render_film(&scene, &mut film, end, &control, &progress, |f| {
            outputs.write(f)
        })
    })?;
    progress.finish_and_clear();
    outputs.write(&film)?;

    let walks = if s.trace.walk_steps > 0 {
        format!(
            ", {} walk steps ({} without a ray, {} clearance queries; {} walks escaped a mesh, {} cut at the step bound)",
            s.trace.walk_steps,
            s.trace.untraced_steps,
            s.trace.clearance_queries,
            s.trace.walks_escaped,
            s.trace.walks_cut
        )
    } else {
        String::new()
    };
    let stopped = match stop {
        Stop::Finished => String::new(),
        Stop::Interrupted => " (interrupted: the finished passes are kept)".to_string(),
        Stop::TimeLimit => " (stopped by the time limit)".to_string(),
    };
    let resumed = if resumed_from > first {
        format!(", resumed at sample {resumed_from}")
    } else {
        String::new()
    };
    out!(
        "lucent: {width}x{height}, samples {}..{} of each pixel{resumed}{stopped}, in {:.2} s (+{:.2} s loading {} triangles): {} rays ({} probes, {} exits found, {} single-scatter samples{walks}), {:.2} Mrays/s, {} samples in {} passes, {} NaN/Inf samples dropped, {} degenerate and {} duplicate triangles skipped; wrote {}",
        film.start,
        film.end,
        s.wall_time.as_secs_f64(),
        load_time.as_secs_f64(),
        scene.stats.triangles,
        s.trace.rays(),
        s.trace.probe_rays,
        s.trace.exits_found,
        s.trace.single_scatter_samples,
        s.rays_per_second() / 1e6,
        s.samples,
        s.passes,
        s.dropped_samples,
        scene.stats.degenerate_triangles_skipped,
        scene.stats.duplicate_triangles_skipped,
        outputs.describe()
    );
    Ok(if stop == Stop::Interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

/// The checkpoint at `exr`, checked to belong to this scene, seed and sample range.
fn resume_film(
    exr: &Path,
    scene: &lucent::scene::Scene,
    seed: u64,
    first: u32,
    end: u32,
) -> Result<Film> {
    let film = Film::read_exr(exr, Some((scene.film.width, scene.film.height)))?;
    let refuse = |problem: String| {
        Error::input(
            exr,
            "--resume",
            problem,
            "resume with the scene, seed and sample range the checkpoint was rendered with, or render without --resume",
        )
    };
    if film.scene != scene.stats.scene_id {
        return Err(refuse(
            "the checkpoint is of another scene (its text differs)".into(),
        ));
    }
    if film.seed != seed {
        return Err(refuse(format!(
            "the checkpoint has seed {}, this render {seed}",
            film.seed
        )));
    }
    if film.start != first || film.end > end {
        return Err(refuse(format!(
            "the checkpoint holds samples {}..{}, which does not start this render's {first}..{end}",
            film.start, film.end
        )));
    }
    Ok(film)
}
