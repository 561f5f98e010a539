//! `lucent texture-space SCENE --out DIR`: the textures a scene's texture-space objects are
//! rendered from, as images: per object its irradiance (the light entering through the
//! boundary) and its exitance (that light blurred by the profile, plus the light through the
//! thickness), each as EXR (linear) and PNG (with the exposure given).

use super::out;
use clap::Args;
use lucent::Result;
use lucent::image::{Image, write_outputs};
use std::path::PathBuf;

#[derive(Args)]
pub struct TextureSpaceArgs {
    scene: PathBuf,
    /// The folder the images go to (made if missing).
    #[arg(long, default_value = "texture-space")]
    out: PathBuf,
    /// Exposure of the PNG previews, in stops.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
}

pub fn run(a: TextureSpaceArgs) -> Result<()> {
    lucent::output::check_folder_destination(&a.out)?;
    let scene = lucent::scene::load_scene(&a.scene)?;
    out!("{}", scene.plan.summary());
    for note in &scene.stats.notes {
        out!("{note}");
    }
    let built: Vec<_> = scene
        .texture_space
        .iter()
        .enumerate()
        .filter_map(|(o, m)| m.as_ref().map(|m| (o, m)))
        .collect();
    if built.is_empty() {
        return Err(lucent::Error::input(
            &a.scene,
            "materials",
            "no object has a texture-space material, so there are no textures to write",
            "give a translucent material method = \"texture-space\" (or \"depth-map\")",
        ));
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| lucent::Error::io(&a.out, "could not create the output folder", e))?;
    for (o, maps) in built {
        let name: String = scene.objects[o]
            .name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        for (what, texels) in [
            ("irradiance", &maps.irradiance),
            ("exitance", &maps.exitance),
        ] {
            let mut image = Image::new(maps.width, maps.height);
            image.pixels.copy_from_slice(texels);
            let base = a.out.join(format!("{name}-{what}"));
            write_outputs(
                &image,
                &base.with_extension("exr"),
                Some((&base.with_extension("png"), a.exposure)),
            )?;
            out!(
                "wrote {}.{{exr,png}} ({}×{})",
                base.display(),
                maps.width,
                maps.height
            );
        }
    }
    Ok(())
}
