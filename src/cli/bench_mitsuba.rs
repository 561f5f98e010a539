//! `lucent bench-mitsuba`: lucent and Mitsuba 3 on the harness scenes, side by side.

use super::out;
use clap::Args;
use lucent::Result;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct BenchMitsubaArgs {
    #[arg(default_values_t = ["scenes/harness/surfaces.toml".to_string(), "scenes/harness/marble.toml".to_string()])]
    scenes: Vec<String>,
    /// Samples per pixel of the paired renders that time a sample.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value = "llvm_ad_rgb", value_parser = ["scalar_rgb", "llvm_ad_rgb"])]
    variant: String,
    /// Wall-time budgets of the equal-time comparison.
    #[arg(long, value_delimiter = ',', default_value = "2")]
    seconds: Vec<f64>,
    /// Samples per pixel of the Mitsuba reference that the equal-time errors are measured
    /// against.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..))]
    reference_spp: u32,
    /// Rounds of the time-per-sample measurement: each times one more Mitsuba and one more
    /// lucent render back to back; the ratio printed is the median round's, with the
    /// interval that holds the median ratio at 95% or more (from 6 rounds on).
    #[arg(long, default_value_t = 11, value_parser = clap::value_parser!(u32).range(1..))]
    rounds: u32,
    /// The Python of a venv with Mitsuba 3 (default: $LUCENT_MITSUBA_PYTHON, then
    /// .venv-mitsuba/bin/python).
    #[arg(long)]
    python: Option<PathBuf>,
    /// Where each scene's harness folder and the table (bench-mitsuba.md, .json) go.
    #[arg(long, default_value = "bench-mitsuba")]
    out: PathBuf,
    #[arg(long)]
    json: bool,
    /// Compare instead the BVH searches alone: the renderer's closest-hit and shadow rays of a
    /// `--search-spp` render of each scene, recorded, then traced by lucent and by Mitsuba 3's
    /// acceleration structure (Embree) over the exported scene, the hits of both counted
    /// (`--rounds` passes each).
    #[arg(long)]
    searches: bool,
    /// With --searches: samples per pixel of the render whose rays are recorded.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..))]
    search_spp: u32,
    /// With --searches: how many times over each pass traces the recorded rays.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    copies: u32,
}

pub fn run(a: BenchMitsubaArgs) -> Result<()> {
    if a.searches {
        return run_searches(&a);
    }
    super::harness::check_budgets(&a.seconds)?;
    let options = lucent::harness::HarnessOptions {
        spp: a.spp,
        variant: a.variant.clone(),
        models: Vec::new(),
        python: a.python.clone(),
        block: 8,
        alpha: 0.01,
        seconds: a.seconds.clone(),
        reference_spp: a.reference_spp,
        timing_rounds: a.rounds,
    };
    let scenes: Vec<&Path> = a.scenes.iter().map(Path::new).collect();
    let pairs = super::with_spinner("rendering each scene with Mitsuba 3 and lucent", || {
        lucent::harness::paired::pairs(&scenes, &a.out, &options)
    })?;
    let heading = format!(
        "lucent against Mitsuba 3 ({}), {} spp per timed render; equal-error ratios against a {}-spp Mitsuba reference",
        a.variant, a.spp, a.reference_spp
    );
    let markdown = lucent::harness::paired::to_markdown(&pairs);
    report(&a, "bench-mitsuba", &pairs, &markdown, &heading)
}

/// Writes the table as `OUT/NAME.json` and `OUT/NAME.md`, and prints the JSON (`--json`) or
/// the heading and the Markdown.
fn report(
    a: &BenchMitsubaArgs,
    name: &str,
    rows: &impl serde::Serialize,
    markdown: &str,
    heading: &str,
) -> Result<()> {
    let json = serde_json::to_string_pretty(rows).expect("numbers serialize");
    lucent::output::write_text_atomic(&a.out.join(format!("{name}.json")), &json)?;
    lucent::output::write_text_atomic(&a.out.join(format!("{name}.md")), markdown)?;
    if a.json {
        out!("{json}");
    } else {
        out!("{heading}");
        out!("{}", markdown.trim_end());
    }
    Ok(())
}

fn run_searches(a: &BenchMitsubaArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out)
        .map_err(|e| lucent::Error::io(&a.out, "could not create the folder", e))?;
    let mut pairs = Vec::new();
    for scene in &a.scenes {
        let scene = Path::new(scene);
        let stem = scene
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        pairs.extend(super::with_spinner(
            "tracing the renderer's rays with lucent and with Mitsuba 3",
            || {
                lucent::harness::searches::compare(
                    scene,
                    &a.out.join(format!("searches-{stem}")),
                    a.python.as_deref(),
                    &a.variant,
                    a.search_spp,
                    a.copies as usize,
                    a.rounds as usize,
                )
            },
        )?);
    }
    let heading = format!(
        "lucent's BVH searches against Mitsuba 3's ({}) on the renderer's recorded rays; fastest of {} passes, wall time per ray on all threads",
        a.variant, a.rounds
    );
    let markdown = lucent::harness::searches::to_markdown(&pairs);
    report(a, "searches", &pairs, &markdown, &heading)
}
