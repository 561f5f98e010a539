//! `lucent accuracy`: each subsurface method against the random-walk reference.

use super::{out, progress_bar, thread_pool};
use clap::Args;
use lucent::output::write_text_atomic;
use lucent::profile::ModelKind;
use lucent::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct AccuracyArgs {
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
    models: Vec<ModelKind>,
    /// Scene mode: how the profiles are applied (probe sampling, texture-space diffusion, the
    /// depth-map approximation, or both of the last); every method by default. The random
    /// walk counts as a probe method here.
    #[arg(long = "method", value_enum)]
    methods: Vec<lucent::scene::desc::SubsurfaceMethod>,
    /// Scene mode: what every diffusion profile's total is kept on, instead of each
    /// material's own `normalization` (object: calibrated by walks inside the object;
    /// surface: the half-space total over the object's surface; half-space: as derived).
    #[arg(long, value_enum)]
    normalization: Option<lucent::scene::desc::Normalization>,
    /// Walks per channel.
    #[arg(long, default_value_t = 200_000)]
    walks: u64,
    #[arg(long)]
    json: bool,
}

pub fn run(a: AccuracyArgs) -> Result<()> {
    match &a.scene {
        Some(scene) => run_scene(scene, &a),
        None => run_profile(&a),
    }
}

fn run_scene(scene_path: &Path, a: &AccuracyArgs) -> Result<()> {
    use lucent::reference::scene_accuracy::{self, AccuracyOptions, Budgets, Method};
    let cli = Path::new("command line");
    let (budgets, reference_spp) = (&a.budgets, a.reference_spp);
    if let Some(s) = &a.seconds {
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
    if a.seconds.is_none() && reference_spp < 2 * budgets[budgets.len() - 1] {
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
    // The folder is checked now and made only when the report is written, so a failed run
    // leaves no empty folder behind.
    lucent::output::check_folder_destination(&a.out)?;
    let text = lucent::scene::read_scene_text(scene_path)?;
    let desc = lucent::scene::desc::SceneDesc::parse(&text, scene_path)?;
    let methods: Vec<Method> = Method::all()
        .into_iter()
        .filter(|m| a.models.is_empty() || a.models.contains(&m.model))
        .filter(|m| a.methods.is_empty() || a.methods.contains(&m.transport))
        .collect();
    let options = AccuracyOptions {
        reference_spp,
        budgets: match &a.seconds {
            Some(s) => Budgets::Seconds(s.to_vec()),
            None => Budgets::Spp(budgets.to_vec()),
        },
        methods,
        seed: 7,
        normalization: a.normalization,
    };
    // The reference's two halves, then two renders per method and budget.
    let renders = 2 + 2 * options.budgets.len() * options.methods.len();
    let progress = progress_bar(
        renders as u64,
        "{spinner} measuring [{bar:40}] {pos}/{len} renders, {elapsed} elapsed, eta {eta}",
    );
    let pool = thread_pool(a.threads)?;
    let start = std::time::Instant::now();
    let report =
        pool.install(|| scene_accuracy::measure(&desc, scene_path, &options, &progress))?;
    progress.finish_and_clear();
    let markdown = scene_accuracy::to_markdown(&report);
    let out_dir = &a.out;
    let svg = scene_accuracy::to_svg(&report).map_err(|e| Error::Output {
        file: out_dir.join("accuracy.svg"),
        message: e,
    })?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(out_dir, "could not create the output folder", e))?;
    write_text_atomic(&out_dir.join("accuracy.md"), &markdown)?;
    write_text_atomic(
        &out_dir.join("accuracy.json"),
        &serde_json::to_string_pretty(&report).expect("numbers serialize"),
    )?;
    write_text_atomic(&out_dir.join("accuracy.svg"), &svg)?;
    let mut staged = Vec::new();
    for (method, image) in &report.difference_images {
        let png = out_dir.join(format!("difference-{}.png", file_stem(method)));
        staged.push(lucent::output::Staged::new(&png, |t| {
            lucent::image::encode_png(image, 0.0, t)
        })?);
    }
    lucent::output::commit(staged)?;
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
        out_dir
            .join("accuracy.{md,json,svg} and difference-*.png")
            .display()
    );
    Ok(())
}

/// A method's name as a file name: "better-dipole + single" → "better-dipole-single".
fn file_stem(method: &str) -> String {
    method.replace(" + ", "-").replace(' ', "-")
}

fn run_profile(a: &AccuracyArgs) -> Result<()> {
    let cli = Path::new("command line");
    let default_models = [
        ModelKind::Dipole,
        ModelKind::BetterDipole,
        ModelKind::Burley,
    ];
    let models = if a.models.is_empty() {
        &default_models[..]
    } else {
        &a.models[..]
    };
    let spec = lucent::profile::report::parse_material(
        &a.profile,
        lucent::profile::FdrMethod::EganHilgeman,
    )
    .map_err(|e| Error::input(cli, "--profile", e, "see `lucent profile --help`"))?;
    if matches!(spec.medium, lucent::profile::Medium::Stack(_)) {
        return Err(Error::input(
            cli,
            "--profile",
            "the radial comparison is for homogeneous media (a stack's walk is measured in a scene)",
            "choose a homogeneous preset or coefficients, or run `lucent accuracy SCENE`",
        ));
    }
    if let lucent::profile::Medium::Homogeneous(c) = &spec.medium {
        // A half-space that does not absorb spreads light without bound: the diffusion length
        // 1/σtr is infinite, and walks last arbitrarily long (their mean length is infinite).
        if let Some(ch) = c.iter().position(|c| c.sigma_a < 1e-6 * c.sigma_t()) {
            return Err(Error::input(
                cli,
                "--profile",
                format!(
                    "channel {ch} has albedo {:.7}, at or above 1 − 10⁻⁶: a half-space that does not absorb has no finite radial profile to compare",
                    c[ch].sigma_s / c[ch].sigma_t()
                ),
                "give sigma_a at least a millionth of sigma_t (compare conservative media in a scene with `lucent accuracy SCENE`)",
            ));
        }
    }
    if a.walks == 0 {
        return Err(Error::input(
            cli,
            "--walks",
            "0 walks measure nothing",
            "give at least 1000",
        ));
    }
    let r = lucent::reference::profile_accuracy::compare(&spec, models, a.walks, 1)
        .map_err(|e| Error::input(cli, "--model", e, "choose radial models"))?;
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&r).expect("numbers serialize")
        );
    } else {
        out!(
            "{}",
            lucent::reference::profile_accuracy::to_markdown(&r).trim_end()
        );
        out!(
            "\n{} walks per channel, pencil beam at normal incidence on a half-space; errors relative to the walk.",
            a.walks
        );
    }
    Ok(())
}
