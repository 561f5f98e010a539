//! `lucent profile` and `lucent profile-bench`: diffusion profiles, evaluated and timed.

use super::out;
use clap::{Args, ValueEnum};
use lucent::output::write_text_atomic;
use lucent::profile::{FdrMethod, ModelKind, report};
use lucent::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, ValueEnum)]
pub enum FdrArg {
    EganHilgeman,
    DeonMoments,
    Exact,
}

#[derive(Args)]
pub struct ProfileArgs {
    /// A preset (apple, chicken1, ..., wholemilk, skin-3layer) or parameters such as
    /// sigma_a=[0.0021,0.0041,0.0071] sigma_s_prime=[2.19,2.62,3.0] eta=1.5, or rd=... mfp=...
    #[arg(required = true)]
    material: Vec<String>,
    /// Models to evaluate (repeat for several).
    #[arg(long = "model", value_enum, default_values_t = [ModelKind::Dipole])]
    models: Vec<ModelKind>,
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
    /// Also fit each model's profile with a non-negative sum of Gaussians of fixed variances
    /// (texture-space diffusion's blur kernels) and print the fit and its error.
    #[arg(long, conflicts_with_all = ["json", "csv"])]
    gaussian_fit: bool,
}

pub fn run(a: ProfileArgs) -> Result<()> {
    let cli = Path::new("command line");
    let fdr = match a.fdr {
        FdrArg::EganHilgeman => FdrMethod::EganHilgeman,
        FdrArg::DeonMoments => FdrMethod::DeonMoments,
        FdrArg::Exact => FdrMethod::Exact,
    };
    let mut spec = report::parse_material(&a.material, fdr)
        .map_err(|e| Error::input(cli, "material", e, "see `lucent profile --help`"))?;
    if let Some(t) = a.thickness {
        lucent::profile::limits::check_thickness_mm(t).map_err(|e| {
            Error::input(
                cli,
                "--thickness",
                e,
                "give a positive number of millimetres",
            )
        })?;
        spec.thickness_mm = Some(t);
    }
    let mut reports = Vec::new();
    for &kind in &a.models {
        reports.push(report::report(&spec, kind).map_err(|e| {
            Error::input(
                cli,
                format!("--model {}", kind.name()),
                e,
                "choose a model this material supports",
            )
        })?);
    }
    if let Some(path) = &a.plot {
        let svg = report::plot_svg(&reports, &a.material.join(" ")).map_err(|e| Error::Output {
            file: path.to_path_buf(),
            message: e,
        })?;
        write_text_atomic(path, &svg)?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&reports).expect("numbers serialize")
        );
    } else if a.csv {
        out!("{}", report::to_csv(&reports).trim_end());
    } else {
        out!("{}", report::to_text(&reports).trim_end());
    }
    if a.gaussian_fit {
        for &kind in &a.models {
            let profile = spec.build(kind).expect("built above");
            out!(
                "{} as a sum of Gaussians (variances in mm², ratio 3):",
                kind.name()
            );
            for (name, ch) in ["red", "green", "blue"].iter().zip(&profile.channels) {
                let fit = lucent::profile::gaussians::GaussianSum::fit(&ch.table);
                let terms: Vec<String> = fit
                    .sum
                    .variances_mm2
                    .iter()
                    .zip(&fit.sum.weights)
                    .filter(|(_, w)| **w > 0.0)
                    .map(|(v, w)| format!("{w:.4}@{v:.3e}"))
                    .collect();
                out!(
                    "  {name:6} {} of {} Gaussians used, radial-density error {:.2}%, total error {:+.3}%: {}",
                    terms.len(),
                    fit.sum.weights.len(),
                    100.0 * fit.relative_error,
                    100.0 * fit.total_error,
                    terms.join(" ")
                );
            }
        }
    }
    Ok(())
}

pub fn run_bench() -> Result<()> {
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
