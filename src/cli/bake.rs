//! `lucent bake`: evaluates a texture of a scene file over its UV square and writes it as an
//! 8-bit PNG (how the bundled maps were made from procedural textures).

use super::out;
use clap::Args;
use lucent::scene::desc::SceneDesc;
use lucent::scene::texture_load::TextureLoader;
use lucent::scene::textures::FieldKind;
use lucent::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct BakeArgs {
    /// The scene file whose `[textures]` table defines the texture.
    scene: PathBuf,
    /// The texture's name.
    texture: String,
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=8192))]
    width: u32,
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=8192))]
    height: u32,
    /// Store values linearly (a data map) instead of sRGB-encoded (a colour map).
    #[arg(long)]
    linear: bool,
    /// Store value / MAX, so values up to MAX fit 8 bits (read back with `scale = MAX`).
    #[arg(long, default_value_t = 1.0)]
    max: f32,
}

pub fn run(a: BakeArgs) -> Result<()> {
    if !(a.max.is_finite() && a.max > 0.0) {
        return Err(Error::input(
            Path::new("command line"),
            "--max",
            format!("{} is not a positive number", a.max),
            "give the largest value the map stores, e.g. --max 4",
        ));
    }
    let text = lucent::scene::read_scene_text(&a.scene)?;
    let desc = SceneDesc::parse(&text, &a.scene)?;
    let mut loader = TextureLoader::new(&desc, &a.scene);
    let kind = if a.linear {
        FieldKind::Scalar
    } else {
        FieldKind::Colour
    };
    let texture = loader.named(&a.texture, kind)?;
    let (w, h) = (a.width as usize, a.height as usize);
    let mut bytes = Vec::with_capacity(w * h * 3);
    let mut clipped = 0usize;
    for y in 0..h {
        for x in 0..w {
            // Texel centres; the top row is v = 1 (`texture` module conventions).
            let uv = glam::Vec2::new(
                (x as f32 + 0.5) / w as f32,
                1.0 - (y as f32 + 0.5) / h as f32,
            );
            let v = texture.eval(uv).to_array();
            for c in v {
                let stored = c / a.max;
                clipped += usize::from(!(0.0..=1.0).contains(&stored));
                let stored = stored.clamp(0.0, 1.0);
                let encoded = if a.linear {
                    stored
                } else {
                    lucent::image::srgb_encode(stored)
                };
                bytes.push((encoded * 255.0).round() as u8);
            }
        }
    }
    let mut png = Vec::new();
    {
        let mut e = png::Encoder::new(&mut png, a.width, a.height);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let encode = |e: png::EncodingError| Error::Output {
            file: a.output.clone(),
            message: e.to_string(),
        };
        e.write_header()
            .map_err(encode)?
            .write_image_data(&bytes)
            .map_err(encode)?;
    }
    lucent::output::write_bytes_atomic(&a.output, &png)?;
    out!(
        "lucent: wrote {} ({}x{}, {}{}{})",
        a.output.display(),
        w,
        h,
        if a.linear { "linear" } else { "sRGB" },
        if a.max != 1.0 {
            format!(", values / {} (read with scale = {})", a.max, a.max)
        } else {
            String::new()
        },
        if clipped > 0 {
            format!(", {clipped} values clipped to the stored range")
        } else {
            String::new()
        }
    );
    Ok(())
}
