//! `lucent bsdf-table` and `lucent bsdf eval`: the surface models, measured.

use super::out;
use clap::{Args, Subcommand};
use lucent::{Error, Result};
use std::path::Path;

#[derive(Args)]
pub struct BsdfTableArgs {
    /// Samples per incident angle for the directional albedo.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(1..))]
    samples: u64,
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
pub enum BsdfCommand {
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
        #[arg(long, default_value_t = 200_000, value_parser = clap::value_parser!(u64).range(1..))]
        samples: u64,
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

pub fn run_table(a: BsdfTableArgs) -> Result<()> {
    let samples = a.samples as usize;
    let rows = lucent::bsdf::table::measure(samples, 2_000_000);
    if a.json {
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

pub fn run(command: BsdfCommand) -> Result<()> {
    let BsdfCommand::Eval {
        model,
        wo,
        wi,
        samples,
        params,
    } = command;
    let cli = Path::new("command line");
    let mut text = format!("type = {}\n", toml::Value::String(model.to_string()));
    for p in &params {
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
    let e = lucent::bsdf::table::evaluate(&bsdf, dir(wo), dir(wi), samples as usize);
    out!(
        "{}",
        serde_json::to_string_pretty(&e).expect("numbers serialize")
    );
    Ok(())
}
