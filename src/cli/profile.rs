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
