//! Images: linear float32 EXR, the sRGB PNG preview, and reading EXR maps with their declared
//! size checked first. Writes go through [`crate::output`], so a failed write never leaves a
//! corrupt file and never destroys an earlier image.

use crate::color::Rgb;
use crate::error::{Error, Result};
use std::fs;
use std::path::Path;

#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    /// Row-major, top row first.
    pub pixels: Vec<Rgb>,
}

impl Image {
    pub fn new(width: usize, height: usize) -> Self {
        Image {
            width,
            height,
            pixels: vec![Rgb::BLACK; width * height],
        }
    }
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }
}

/// The sRGB transfer function (IEC 61966-2-1:1999, eq. for V_sRGB), on a clamped value.
pub fn srgb_encode(linear: f32) -> f32 {
    let v = linear.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The PNG preview's tone mapping: scale by 2^exposure, clip to [0, 1], sRGB-encode, and round
/// to 8 bits. No curve compresses highlights, so preview values map back to radiance exactly
/// below clipping.
pub fn tone_map(c: Rgb, exposure: f32) -> [u8; 3] {
    let scale = exposure.exp2();
    (c * scale)
        .to_array()
        .map(|v| (srgb_encode(v) * 255.0 + 0.5) as u8)
}

fn encode_exr(image: &Image, path: &Path) -> Result<()> {
    exr::prelude::write_rgb_file(path, image.width, image.height, |x, y| {
        let c = image.get(x, y);
        (c.r, c.g, c.b)
    })
    .map_err(|e| Error::Output {
        file: path.to_path_buf(),
        message: format!("could not write EXR: {e}"),
    })
}

pub fn encode_png(image: &Image, exposure: f32, path: &Path) -> Result<()> {
    let file = fs::File::create(path).map_err(|e| Error::io(path, "could not create", e))?;
    let mut encoder = png::Encoder::new(
        std::io::BufWriter::new(file),
        image.width as u32,
        image.height as u32,
    );
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let png_err = |e: png::EncodingError| Error::Output {
        file: path.to_path_buf(),
        message: format!("could not write PNG: {e}"),
    };
    let mut writer = encoder.write_header().map_err(png_err)?;
    let bytes: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|c| tone_map(*c, exposure))
        .collect();
    writer.write_image_data(&bytes).map_err(png_err)?;
    writer.finish().map_err(png_err)
}

/// The most pixels lucent reads from one image file: 2²⁷ (a 16384 × 8192 environment map).
/// A header can declare any size; this and the machine's memory are checked before a pixel is
/// read, so a tiny file that claims 10¹⁰ pixels is refused instead of exhausting memory.
pub const MAX_READ_PIXELS: u64 = 1 << 27;

/// Refuses a `width` × `height` image over [`MAX_READ_PIXELS`], or one whose pixels at
/// `bytes_per_pixel` would not fit in the memory the machine has free.
pub fn check_pixel_budget(
    path: &Path,
    width: usize,
    height: usize,
    bytes_per_pixel: u64,
) -> Result<()> {
    let pixels = width as u64 * height as u64;
    if pixels > MAX_READ_PIXELS {
        return Err(Error::input(
            path,
            "image size",
            format!(
                "the header declares {width}x{height} pixels, over lucent's limit of {MAX_READ_PIXELS} (16384x8192)"
            ),
            "downsample the image",
        ));
    }
    crate::system::check_memory(path, "reading the image", pixels * bytes_per_pixel)
}

/// Writes the EXR and (if given) the PNG preview of an image, all or neither (see
/// [`crate::output::commit`]).
pub fn write_outputs(image: &Image, exr_path: &Path, png: Option<(&Path, f32)>) -> Result<()> {
    let mut staged = vec![crate::output::Staged::new(exr_path, |tmp| {
        encode_exr(image, tmp)
    })?];
    if let Some((png_path, exposure)) = png {
        staged.push(crate::output::Staged::new(png_path, |tmp| {
            encode_png(image, exposure, tmp)
        })?);
    }
    crate::output::commit(staged)
}

/// Reads the first RGB(A) layer of an EXR file as linear RGB; the declared size is checked
/// before the pixels are read.
pub fn read_exr(path: &Path) -> Result<Image> {
    crate::error::check_input_file(path, "image file")?;
    let unreadable = |e: String| {
        Error::input(
            path,
            "EXR contents",
            format!("could not read it as an RGB EXR: {e}"),
            "save the map as an RGB OpenEXR file",
        )
    };
    let meta =
        exr::meta::MetaData::read_from_file(path, false).map_err(|e| unreadable(e.to_string()))?;
    let size = meta
        .headers
        .first()
        .map(|h| h.layer_size)
        .ok_or_else(|| unreadable("it has no layer".into()))?;
    // The image itself plus the reader's RGBA f32 buffer per pixel.
    check_pixel_budget(path, size.width(), size.height(), 12 + 16)?;
    let read = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| Image::new(resolution.width(), resolution.height()),
        |img: &mut Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[pos.y() * w + pos.x()] = crate::color::Rgb::new(r, g, b);
        },
    )
    .map_err(|e| unreadable(e.to_string()))?;
    Ok(read.layer_data.channel_data.pixels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_endpoints_and_continuity() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // The two pieces meet at the breakpoint (to the precision of the standard's constants).
        let lo = 12.92 * 0.003_130_8f32;
        let hi = 1.055 * 0.003_130_8f32.powf(1.0 / 2.4) - 0.055;
        assert!((lo - hi).abs() < 1e-4);
        assert_eq!(tone_map(Rgb::new(0.5, 2.0, -1.0), 1.0), [255, 255, 0]);
    }
}
