//! The `lucent` command line: a thin layer over the library.

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use lucent::geometry::{Mesh, obj::write_obj};
use lucent::render::{RenderOptions, render};
use lucent::scene::load_scene;
use lucent::{Error, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "lucent",
    version,
    about = "A physically based renderer for translucent materials"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a linear float32 EXR and an sRGB PNG preview.
    Render {
        scene: PathBuf,
        /// Output EXR (default: the scene's name with .exr, in the current folder). The PNG
        /// preview goes beside it with the extension .png.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Samples per pixel (overrides the scene's film.spp).
        #[arg(long)]
        spp: Option<u32>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Seed of the per-pixel random streams (overrides film.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Skip the PNG preview.
        #[arg(long)]
        no_png: bool,
    },
    /// Write a generated mesh as OBJ (the meshes lucent ships are made this way).
    Mesh {
        kind: MeshKind,
        /// Icosphere subdivision level for sphere and blob: 20·4ⁿ triangles.
        #[arg(long, default_value_t = 5)]
        subdivisions: u32,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print the measured overview table of the surface models (Montes & Ureña 2012 columns).
    BsdfTable {
        /// Samples per incident angle for the directional albedo.
        #[arg(long, default_value_t = 100_000)]
        samples: usize,
        #[arg(long)]
        json: bool,
    },
    /// Evaluate one surface model.
    Bsdf {
        #[command(subcommand)]
        command: BsdfCommand,
    },
    /// Evaluate diffusion profiles: Rd, Td, mean free path, r_max, a radial table, a plot.
    Profile {
        /// A preset (apple, chicken1, ..., wholemilk, skin-3layer) or parameters such as
        /// sigma_a=[0.0021,0.0041,0.0071] sigma_s_prime=[2.19,2.62,3.0] eta=1.5, or rd=... mfp=...
        #[arg(required = true)]
        material: Vec<String>,
        /// Models to evaluate (repeat for several).
        #[arg(long = "model", value_enum, default_values_t = [lucent::profile::ModelKind::Dipole])]
        models: Vec<lucent::profile::ModelKind>,
        /// Slab thickness in mm (multipole, one-layer layered).
        #[arg(long)]
        thickness: Option<f64>,
        /// How the dipoles' boundary term A gets its diffuse Fresnel reflectance.
        #[arg(long, value_enum, default_value_t = FdrArg::EganHilgeman)]
        fdr: FdrArg,
        #[arg(long, conflicts_with = "csv")]
        json: bool,
        #[arg(long)]
        csv: bool,
        /// Write an SVG plot of R(r)·r on log axes.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Time profile evaluation, radius sampling and set-up per model.
    ProfileBench,
    /// Measure approximations against the random-walk reference. With --profile: each radial
    /// model's R(r) and Rd against the walk's radial exitance on a half-space, per channel.
    /// How far each subsurface method is from the random-walk reference, and what it costs:
    /// in a scene (error against time per method, with bias floors and the crossover), or for
    /// a profile alone (`--profile`: R(r) against the walk's radial exitance).
    Accuracy {
        /// A scene with translucent materials.
        #[arg(required_unless_present = "profile", conflicts_with = "profile")]
        scene: Option<PathBuf>,
        /// A homogeneous preset (apple ... wholemilk) or parameters, as for `lucent profile`.
        #[arg(long, num_args = 1..)]
        profile: Vec<String>,
        /// Scene mode: samples per pixel of the random-walk reference.
        #[arg(long, default_value_t = 256)]
        reference_spp: u32,
        /// Scene mode: the budgets, in samples per pixel.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 4, 8, 16])]
        budgets: Vec<u32>,
        /// Scene mode: budgets in seconds of wall time per render instead; each method's
        /// sample counts then come from a pilot render.
        #[arg(long, value_delimiter = ',', conflicts_with = "budgets")]
        seconds: Option<Vec<f64>>,
        /// Scene mode: where accuracy.md, accuracy.json and accuracy.svg go.
        #[arg(long, default_value = "accuracy")]
        out: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        /// The models to compare (profile mode: dipole, better-dipole, burley by default; scene
        /// mode: every applicable model, each with and without single scattering, and the walk).
        #[arg(long = "model", value_enum)]
        models: Vec<lucent::profile::ModelKind>,
        /// Walks per channel.
        #[arg(long, default_value_t = 200_000)]
        walks: u64,
        #[arg(long)]
        json: bool,
    },
    /// Time per sample of translucent scenes against the same objects opaque.
    BenchTranslucent {
        #[arg(default_values_t = ["scenes/marble.toml".to_string(), "scenes/milk.toml".to_string(), "scenes/skin.toml".to_string(), "scenes/leaf.toml".to_string(), "scenes/jade-front.toml".to_string(), "scenes/jade-back.toml".to_string()])]
        scenes: Vec<String>,
        #[arg(long, default_value_t = 16)]
        spp: u32,
        #[arg(long, default_value_t = 2)]
        repeats: usize,
    },
    /// Measure BVH build time, bare BVH throughput on the renderer's rays, and renderer speed.
    Bench {
        #[arg(default_value = "scenes/bench.toml")]
        scene: PathBuf,
        #[arg(long, default_value_t = 2)]
        spp: u32,
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        #[arg(long)]
        threads: Option<usize>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum BsdfCommand {
    /// Print f, pdf and the directional albedo as JSON.
    Eval {
        /// A material type of the scene format: lambert, mirror, dielectric, conductor, ggx,
        /// oren-nayar, cook-torrance, schlick.
        #[arg(long)]
        model: String,
        /// Outgoing (viewer) direction as θ,φ in degrees.
        #[arg(long, value_parser = parse_angles, allow_hyphen_values = true)]
        wo: (f32, f32),
        /// Incident (light) direction as θ,φ in degrees.
        #[arg(long, value_parser = parse_angles, allow_hyphen_values = true)]
        wi: (f32, f32),
        /// Samples for the directional albedo.
        #[arg(long, default_value_t = 200_000)]
        samples: usize,
        /// The model's parameters as in a scene file, e.g. alpha=0.3 ior=1.5 albedo=[0.8,0.8,0.8].
        params: Vec<String>,
    },
}

fn parse_angles(s: &str) -> std::result::Result<(f32, f32), String> {
    let parts: Vec<&str> = s.split(',').collect();
    let bad = || format!("`{s}` is not θ,φ in degrees (for example 30,0)");
    if parts.len() != 2 {
        return Err(bad());
    }
    let theta: f32 = parts[0].trim().parse().map_err(|_| bad())?;
    let phi: f32 = parts[1].trim().parse().map_err(|_| bad())?;
    if !theta.is_finite() || !phi.is_finite() || !(0.0..=180.0).contains(&theta) {
        return Err(format!(
            "θ must be a finite angle in [0, 180] degrees, got `{s}`"
        ));
    }
    Ok((theta, phi))
}

#[derive(Clone, Copy, ValueEnum)]
enum FdrArg {
    EganHilgeman,
    DeonMoments,
    Exact,
}

#[derive(Clone, Copy, ValueEnum)]
enum MeshKind {
    Sphere,
    Blob,
    Head,
    Figure,
    Box,
    Quad,
}

/// Prints to standard output, ignoring a closed pipe (`lucent ... | head` must not panic).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(Error::input(
                Path::new("command line"),
                "--threads",
                "0 threads cannot render",
                "give at least 1 thread",
            ));
        }
        builder = builder.num_threads(n);
    }
    builder.build().map_err(|e| {
        Error::input(
            Path::new("command line"),
            "--threads",
            format!("could not start threads: {e}"),
            "give fewer threads",
        )
    })
}

fn run_render(
    scene_path: &Path,
    output: Option<PathBuf>,
    spp: Option<u32>,
    threads: Option<usize>,
    seed: Option<u64>,
    no_png: bool,
) -> Result<()> {
    let cli = Path::new("command line");
    if spp == Some(0) {
        return Err(Error::input(
            cli,
            "--spp",
            "0 samples per pixel renders nothing",
            "give at least 1",
        ));
    }
    let exr_path = output.unwrap_or_else(|| {
        PathBuf::from(
            scene_path
                .file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "render".into()),
        )
        .with_extension("exr")
    });
    if exr_path.extension().and_then(|e| e.to_str()) != Some("exr") {
        return Err(Error::input(
            &exr_path,
            "-o/--output",
            "the output must end in .exr",
            "name the output like image.exr (the PNG preview is written beside it)",
        ));
    }
    let png_path = exr_path.with_extension("png");
    lucent::image::check_destination(&exr_path)?;
    if !no_png {
        lucent::image::check_destination(&png_path)?;
    }
    let load_start = std::time::Instant::now();
    let scene = load_scene(scene_path)?;
    let load_time = load_start.elapsed();
    out!("{}", scene.plan.summary());
    for w in &scene.stats.warnings {
        eprintln!("lucent: warning: {w}");
    }
    let mut options = RenderOptions::from_scene(&scene);
    options.spp = spp.unwrap_or(options.spp);
    options.seed = seed.unwrap_or(options.seed);
    let pool = thread_pool(threads)?;

    let progress = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} tiles, {elapsed} elapsed, eta {eta}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let out = pool.install(|| render(&scene, options, &progress));
    progress.finish_and_clear();

    lucent::image::write_outputs(
        &out.image,
        &exr_path,
        (!no_png).then_some((png_path.as_path(), scene.film.exposure)),
    )?;
    let s = &out.stats;
    let written = if no_png {
        exr_path.display().to_string()
    } else {
        format!("{} and {}", exr_path.display(), png_path.display())
    };
    // Only scenes with a random walk have walk figures to report.
    let walks = if s.trace.walk_steps > 0 {
        format!(
            ", {} walk steps ({} walks escaped a mesh)",
            s.trace.walk_steps, s.trace.walks_escaped
        )
    } else {
        String::new()
    };
    out!(
        "lucent: {}x{} at {} spp in {:.2} s (+{:.2} s loading {} triangles): {} rays ({} probes, {} exits found, {} single-scatter samples{walks}), {:.2} Mrays/s, {} samples, {} NaN/Inf samples dropped, {} degenerate triangles skipped; wrote {}",
        scene.film.width,
        scene.film.height,
        options.spp,
        s.wall_time.as_secs_f64(),
        load_time.as_secs_f64(),
        scene.stats.triangles,
        s.trace.rays(),
        s.trace.probe_rays,
        s.trace.exits_found,
        s.trace.single_scatter_samples,
        s.rays_per_second() / 1e6,
        s.samples,
        s.dropped_samples,
        scene.stats.degenerate_triangles_skipped,
        written
    );
    Ok(())
}

fn run_mesh(kind: MeshKind, subdivisions: u32, output: &Path) -> Result<()> {
    if subdivisions > 9 {
        return Err(Error::input(
            Path::new("command line"),
            "--subdivisions",
            "more than 9 levels is over 5 million triangles",
            "use at most 9",
        ));
    }
    let mesh = match kind {
        MeshKind::Sphere => Mesh::icosphere(subdivisions),
        MeshKind::Blob => Mesh::blob(subdivisions),
        MeshKind::Head => Mesh::head(subdivisions),
        MeshKind::Figure => Mesh::figure(subdivisions),
        MeshKind::Box => Mesh::cuboid(),
        MeshKind::Quad => Mesh::quad(),
    };
    let mut text = Vec::new();
    write_obj(&mesh, &mut text).map_err(|e| Error::io(output, "could not encode", e))?;
    let tmp = output.with_extension("obj.partial");
    std::fs::write(&tmp, &text).map_err(|e| Error::io(&tmp, "could not write", e))?;
    std::fs::rename(&tmp, output).map_err(|e| Error::io(output, "could not move into place", e))?;
    out!(
        "lucent: wrote {} ({} triangles)",
        output.display(),
        mesh.triangle_count()
    );
    Ok(())
}

fn run_bench(
    scene_path: &Path,
    spp: u32,
    repeats: usize,
    threads: Option<usize>,
    json: bool,
) -> Result<()> {
    let scene = load_scene(scene_path)?;
    let pool = thread_pool(threads)?;
    let r = pool.install(|| lucent::bench::run(&scene, spp, repeats));
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&r).expect("a report of numbers serializes")
        );
        return Ok(());
    }
    out!(
        "scene                  {} ({} triangles, {} threads)",
        scene_path.display(),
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
        "renderer               {:.2} Mrays/s ({} rays, {} spp, {:.3} s)",
        r.render_rays_per_second / 1e6,
        r.render_rays,
        r.spp,
        r.render_seconds
    );
    out!(
        "renderer / bare        {:.0}% (target at least 60%)",
        100.0 * r.renderer_share_of_bare
    );
    out!(
        "Bvh2 instead of CwBvh  build {:.1} ms, closest hit {:.2} Mrays/s on the same rays",
        r.bvh2_build_ms,
        r.bvh2_closest_rays_per_second / 1e6
    );
    Ok(())
}

fn run_bsdf_table(samples: usize, json: bool) -> Result<()> {
    let rows = lucent::bsdf::table::measure(samples, 2_000_000);
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&rows).expect("a table of numbers serializes")
        );
    } else {
        out!("{}", lucent::bsdf::table::to_markdown(&rows).trim_end());
        out!(
            "\nReciprocity: largest relative |f(a,b) − f(b,a)| over 20,000 random pairs (generalized with η² for transmission). Energy: largest directional albedo over θo with F = 1 or white albedo, {samples} samples per angle. Costs measured on this machine, single thread."
        );
    }
    Ok(())
}

fn run_bsdf_eval(
    model: &str,
    wo: (f32, f32),
    wi: (f32, f32),
    samples: usize,
    params: &[String],
) -> Result<()> {
    let cli = Path::new("command line");
    let mut text = format!("type = {}\n", toml::Value::String(model.to_string()));
    for p in params {
        let Some((key, value)) = p.split_once('=') else {
            return Err(Error::input(
                cli,
                format!("parameter `{p}`"),
                "is not key=value",
                "write parameters like alpha=0.3 or albedo=[0.8,0.8,0.8]",
            ));
        };
        // A value that is not a TOML literal (metal=Au) is taken as a string.
        let literal = toml::from_str::<toml::Table>(&format!("v = {value}")).is_ok();
        let value = if literal {
            value.to_string()
        } else {
            toml::Value::String(value.to_string()).to_string()
        };
        text += &format!("{} = {value}\n", key.trim());
    }
    let desc: lucent::scene::desc::MaterialDesc = toml::from_str(&text).map_err(|e| {
        Error::input(
            cli,
            "--model and parameters",
            e.message().trim().replace('\n', " "),
            "see scenes/README.md for each model's parameters",
        )
    })?;
    desc.validate_standalone(cli)?;
    let bsdf = lucent::scene::build::bsdf_from_desc(&desc).ok_or_else(|| {
        Error::input(
            cli,
            "--model",
            "an emitter has no BSDF",
            "choose a scattering model",
        )
    })?;
    let dir = |(theta, phi): (f32, f32)| {
        let (t, p) = (theta.to_radians(), phi.to_radians());
        glam::Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    };
    let e = lucent::bsdf::table::evaluate(&bsdf, dir(wo), dir(wi), samples);
    out!(
        "{}",
        serde_json::to_string_pretty(&e).expect("numbers serialize")
    );
    Ok(())
}

fn run_profile(
    material: &[String],
    models: &[lucent::profile::ModelKind],
    thickness: Option<f64>,
    fdr: FdrArg,
    json: bool,
    csv: bool,
    plot: Option<&Path>,
) -> Result<()> {
    use lucent::profile::{FdrMethod, report};
    let cli = Path::new("command line");
    let fdr = match fdr {
        FdrArg::EganHilgeman => FdrMethod::EganHilgeman,
        FdrArg::DeonMoments => FdrMethod::DeonMoments,
        FdrArg::Exact => FdrMethod::Exact,
    };
    let mut spec = report::parse_material(material, fdr)
        .map_err(|e| Error::input(cli, "material", e, "see `lucent profile --help`"))?;
    if let Some(t) = thickness {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Error::input(
                cli,
                "--thickness",
                format!("{t} is not a thickness"),
                "give a non-negative number of millimetres",
            ));
        }
        spec.thickness_mm = Some(t);
    }
    let mut reports = Vec::new();
    for &kind in models {
        reports.push(report::report(&spec, kind).map_err(|e| {
            Error::input(
                cli,
                format!("--model {kind:?}"),
                e,
                "choose a model this material supports",
            )
        })?);
    }
    if let Some(path) = plot {
        let svg = report::plot_svg(&reports, &material.join(" ")).map_err(|e| Error::Output {
            file: path.to_path_buf(),
            message: e,
        })?;
        write_text_atomic(path, &svg)?;
    }
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&reports).expect("numbers serialize")
        );
    } else if csv {
        out!("{}", report::to_csv(&reports).trim_end());
    } else {
        out!("{}", report::to_text(&reports).trim_end());
    }
    Ok(())
}

fn run_bench_translucent(scenes: &[String], spp: u32, repeats: usize) -> Result<()> {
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
    for path in scenes {
        let translucent = load_scene(Path::new(path))?;
        let mut opaque = load_scene(Path::new(path))?;
        lucent::bench::make_opaque(&mut opaque);
        let r = lucent::bench::translucent_row(path, &translucent, &opaque, spp, repeats);
        let walk = match lucent::bench::random_walk_timing(Path::new(path), spp)? {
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

/// Writes `text` to `path` through a temporary sibling and a rename, so a failure never leaves
/// a truncated file or replaces a good one.
fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension(format!(
        "{}.partial",
        path.extension().and_then(|e| e.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, "could not write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "could not move into place", e))
}

fn run_accuracy_scene(
    scene_path: &Path,
    reference_spp: u32,
    budgets: &[u32],
    models: &[lucent::profile::ModelKind],
    seconds: Option<&[f64]>,
    out_dir: &Path,
    threads: Option<usize>,
) -> Result<()> {
    use lucent::reference::scene_accuracy::{self, AccuracyOptions, Budgets, Method};
    let cli = Path::new("command line");
    if let Some(s) = seconds {
        if s.is_empty()
            || s.iter().any(|t| !(*t > 0.0 && t.is_finite()))
            || s.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(Error::input(
                cli,
                "--seconds",
                format!("{s:?} is not an increasing list of positive times"),
                "give e.g. --seconds 0.1,0.3,1,3",
            ));
        }
    }
    if budgets.is_empty() || budgets.contains(&0) || budgets.windows(2).any(|w| w[0] >= w[1]) {
        return Err(Error::input(
            cli,
            "--budgets",
            format!("{budgets:?} is not an increasing list of positive sample counts"),
            "give e.g. --budgets 1,2,4,8,16",
        ));
    }
    if seconds.is_none() && reference_spp < 2 * budgets[budgets.len() - 1] {
        return Err(Error::input(
            cli,
            "--reference-spp",
            format!(
                "{reference_spp} spp is no reference for budgets up to {}",
                budgets[budgets.len() - 1]
            ),
            "give the reference at least twice the largest budget (16x is better)",
        ));
    }
    let text = std::fs::read_to_string(scene_path)
        .map_err(|e| Error::io(scene_path, "could not read the scene", e))?;
    let desc = lucent::scene::desc::SceneDesc::parse(&text, scene_path)?;
    let methods: Vec<Method> = Method::all()
        .into_iter()
        .filter(|m| models.is_empty() || models.contains(&m.model))
        .collect();
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(out_dir, "could not create the output folder", e))?;
    let options = AccuracyOptions {
        reference_spp,
        budgets: match seconds {
            Some(s) => Budgets::Seconds(s.to_vec()),
            None => Budgets::Spp(budgets.to_vec()),
        },
        methods,
        seed: 7,
    };
    // The reference's two halves, then two renders per method and budget.
    let renders = 2 + 2 * options.budgets.len() * options.methods.len();
    let progress = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(renders as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} measuring [{bar:40}] {pos}/{len} renders, {elapsed} elapsed, eta {eta}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let pool = thread_pool(threads)?;
    let start = std::time::Instant::now();
    let report =
        pool.install(|| scene_accuracy::measure(&desc, scene_path, &options, &progress))?;
    progress.finish_and_clear();
    let markdown = scene_accuracy::to_markdown(&report);
    let svg = scene_accuracy::to_svg(&report).map_err(|e| Error::Output {
        file: out_dir.join("accuracy.svg"),
        message: e,
    })?;
    write_text_atomic(&out_dir.join("accuracy.md"), &markdown)?;
    write_text_atomic(
        &out_dir.join("accuracy.json"),
        &serde_json::to_string_pretty(&report).expect("numbers serialize"),
    )?;
    write_text_atomic(&out_dir.join("accuracy.svg"), &svg)?;
    out!("{}", markdown.trim_end());
    let points = || report.curves.iter().flat_map(|c| c.points.iter());
    let samples: u64 = points().map(|p| 2 * p.samples).sum::<u64>()
        + u64::from(report.reference_spp) * u64::from(report.width * report.height);
    let rays: u64 = points().map(|p| 2 * p.rays).sum::<u64>() + report.reference_rays;
    let seconds = start.elapsed().as_secs_f64();
    out!(
        "lucent accuracy: {} renders in {:.1} s, {} samples, {} rays, {:.2} Mrays/s; wrote {}",
        renders,
        seconds,
        samples,
        rays,
        rays as f64 / seconds / 1e6,
        out_dir.join("accuracy.{md,json,svg}").display()
    );
    Ok(())
}

fn run_accuracy_profile(
    material: &[String],
    models: &[lucent::profile::ModelKind],
    walks: u64,
    json: bool,
) -> Result<()> {
    use lucent::profile::ModelKind;
    let cli = Path::new("command line");
    let default_models = [
        ModelKind::Dipole,
        ModelKind::BetterDipole,
        ModelKind::Burley,
    ];
    let models = if models.is_empty() {
        &default_models[..]
    } else {
        models
    };
    let spec =
        lucent::profile::report::parse_material(material, lucent::profile::FdrMethod::EganHilgeman)
            .map_err(|e| Error::input(cli, "--profile", e, "see `lucent profile --help`"))?;
    if matches!(spec.medium, lucent::profile::Medium::Stack(_)) {
        return Err(Error::input(
            cli,
            "--profile",
            "the radial comparison is for homogeneous media (a stack's walk is measured in a scene)",
            "choose a homogeneous preset or coefficients, or run `lucent accuracy SCENE`",
        ));
    }
    if walks == 0 {
        return Err(Error::input(
            cli,
            "--walks",
            "0 walks measure nothing",
            "give at least 1000",
        ));
    }
    let a = lucent::reference::profile_accuracy::compare(&spec, models, walks, 1)
        .map_err(|e| Error::input(cli, "--model", e, "choose radial models"))?;
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&a).expect("numbers serialize")
        );
    } else {
        out!(
            "{}",
            lucent::reference::profile_accuracy::to_markdown(&a).trim_end()
        );
        out!(
            "\n{walks} walks per channel, pencil beam at normal incidence on a half-space; errors relative to the walk."
        );
    }
    Ok(())
}

fn run_profile_bench() -> Result<()> {
    for row in lucent::profile::bench::run() {
        out!(
            "{:28} set-up {:9.3} ms   eval {:7.1} ns   sample {:7.1} ns",
            row.name,
            row.setup_ms,
            row.eval_ns,
            row.sample_ns
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Profile {
            material,
            models,
            thickness,
            fdr,
            json,
            csv,
            plot,
        } => run_profile(
            &material,
            &models,
            thickness,
            fdr,
            json,
            csv,
            plot.as_deref(),
        ),
        Command::ProfileBench => run_profile_bench(),
        Command::Accuracy {
            scene: Some(scene),
            reference_spp,
            budgets,
            seconds,
            out,
            threads,
            models,
            ..
        } => run_accuracy_scene(
            &scene,
            reference_spp,
            &budgets,
            &models,
            seconds.as_deref(),
            &out,
            threads,
        ),
        Command::Accuracy {
            profile,
            models,
            walks,
            json,
            ..
        } => run_accuracy_profile(&profile, &models, walks, json),
        Command::BenchTranslucent {
            scenes,
            spp,
            repeats,
        } => run_bench_translucent(&scenes, spp, repeats),
        Command::BsdfTable { samples, json } => run_bsdf_table(samples, json),
        Command::Bsdf {
            command:
                BsdfCommand::Eval {
                    model,
                    wo,
                    wi,
                    samples,
                    params,
                },
        } => run_bsdf_eval(&model, wo, wi, samples, &params),
        Command::Render {
            scene,
            output,
            spp,
            threads,
            seed,
            no_png,
        } => run_render(&scene, output, spp, threads, seed, no_png),
        Command::Mesh {
            kind,
            subdivisions,
            output,
        } => run_mesh(kind, subdivisions, &output),
        Command::Bench {
            scene,
            spp,
            repeats,
            threads,
            json,
        } => run_bench(&scene, spp, repeats, threads, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lucent: error: {e}");
            ExitCode::FAILURE
        }
    }
}
