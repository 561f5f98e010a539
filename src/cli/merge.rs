//! `lucent merge`: films of disjoint sample ranges of one scene into one film, each weighted by
//! its sample count (see `Film::merge` for the rounding bound).

use super::out;
use clap::Args;
use lucent::render::Film;
use lucent::{Error, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct MergeArgs {
    /// EXRs that `lucent render --spp-range` wrote, whose ranges together form one range.
    #[arg(required = true, num_args = 2..)]
    inputs: Vec<PathBuf>,
    /// The merged EXR; its PNG preview goes beside it.
    #[arg(short, long)]
    output: PathBuf,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
    /// Skip the PNG preview.
    #[arg(long)]
    no_png: bool,
}

pub fn run(a: MergeArgs) -> Result<ExitCode> {
    if a.output.extension().and_then(|e| e.to_str()) != Some("exr") || !a.exposure.is_finite() {
        return Err(Error::input(
            &a.output,
            "-o/--output or --exposure",
            "the output must end in .exr and the exposure be finite",
            "name the output like merged.exr",
        ));
    }
    let png = (!a.no_png).then(|| a.output.with_extension("png"));
    for o in std::iter::once(&a.output).chain(&png) {
        lucent::output::check_file_destination(o)?;
        lucent::output::check_not_an_input(o, &a.inputs)?;
    }
    let mut films = Vec::new();
    for path in &a.inputs {
        let expected = films.first().map(|f: &Film| (f.width, f.height));
        films.push(Film::read_exr(path, expected)?);
    }
    let merged = Film::merge(films).map_err(|e| {
        Error::input(
            &a.inputs[0],
            "inputs",
            e,
            "merge renders of one scene and seed whose --spp-range parts join up, e.g. 0..32 and 32..64",
        )
    })?;
    let mut staged = vec![lucent::output::Staged::new(&a.output, |t| {
        merged.write_exr(t)
    })?];
    if let Some(png) = &png {
        let image = merged.image();
        staged.push(lucent::output::Staged::new(png, |t| {
            lucent::image::encode_png(&image, a.exposure, t)
        })?);
    }
    lucent::output::commit(staged)?;
    out!(
        "lucent merge: {} films, samples {}..{} of each pixel, {} NaN/Inf samples dropped; wrote {}",
        a.inputs.len(),
        merged.start,
        merged.end,
        merged.dropped,
        a.output.display()
    );
    Ok(ExitCode::SUCCESS)
}
