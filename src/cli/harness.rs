//! `lucent harness mitsuba`: lucent against a real Mitsuba 3 on one scene.

use super::out;
use clap::{Args, Subcommand};
use lucent::profile::ModelKind;
use lucent::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum HarnessCommand {
    /// Export, render with Mitsuba 3 and with lucent (two seeds each), compare, print a table.
    Mitsuba(MitsubaArgs),
}

#[derive(Args)]
pub struct MitsubaArgs {
    scene: PathBuf,
    /// Samples per pixel of every render (overrides film.spp).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    #[arg(long, default_value = "scalar_rgb", value_parser = ["scalar_rgb", "llvm_ad_rgb"])]
    variant: String,
    /// Diffusion models to measure against Mitsuba besides the random walk.
    #[arg(long = "model", value_enum)]
    models: Vec<ModelKind>,
    /// The Python of a venv with Mitsuba 3 (default: $LUCENT_MITSUBA_PYTHON, then
    /// .venv-mitsuba/bin/python).
    #[arg(long)]
    python: Option<PathBuf>,
    /// Where the exported scene, the images and the difference PNGs go.
    #[arg(long, default_value = "harness")]
    out: PathBuf,
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    block: u32,
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Equal-time comparison: wall-time budgets per render, e.g. 0.5,2 (spp from the main
    /// renders' time per sample), each renderer's error against a Mitsuba reference.
    #[arg(long, value_delimiter = ',')]
    seconds: Vec<f64>,
    /// Samples per pixel of that reference.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..))]
    reference_spp: u32,
    #[arg(long)]
    json: bool,
}

/// Refuses equal-time budgets that are not positive finite seconds.
pub fn check_budgets(seconds: &[f64]) -> Result<()> {
    if seconds.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(Error::input(
            Path::new("command line"),
            "--seconds",
            format!("{seconds:?} is not a list of positive times"),
            "give budgets such as --seconds 0.5,2",
        ));
    }
    Ok(())
}

/// Exit 1 when any row's test rejects "same expectation".
pub fn run(command: HarnessCommand) -> Result<ExitCode> {
    let HarnessCommand::Mitsuba(a) = command;
    super::check_significance(a.alpha)?;
    check_budgets(&a.seconds)?;
    let options = lucent::harness::HarnessOptions {
        spp: a.spp,
        variant: a.variant.clone(),
        models: a.models.clone(),
        python: a.python.clone(),
        block: a.block as usize,
        alpha: a.alpha,
        seconds: a.seconds.clone(),
        reference_spp: a.reference_spp,
        timing_rounds: 1,
    };
    let report = super::with_spinner("rendering with Mitsuba 3 and lucent", || {
        lucent::harness::run(&a.scene, &a.out, &options)
    })?;
    let json = serde_json::to_string_pretty(&report).expect("numbers serialize");
    lucent::output::write_text_atomic(&a.out.join("harness.json"), &json)?;
    let markdown = lucent::harness::to_markdown(&report);
    lucent::output::write_text_atomic(&a.out.join("harness.md"), &markdown)?;
    if a.json {
        out!("{json}");
    } else {
        out!("{}", markdown.trim_end());
    }
    Ok(if report.rows.iter().all(|r| r.report.same_expectation) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
