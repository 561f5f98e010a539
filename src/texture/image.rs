//! Image textures: PNG (8 or 16 bits, sRGB-decoded for colours, linear for data) and EXR
//! (linear f32), read once per file and use, with the declared size checked before any
//! pixel buffer is allocated; bilinear lookup with a wrap mode.

use crate::color::Rgb;
use crate::error::{Error, Result};
use glam::Vec2;
use std::path::Path;

/// What happens outside [0, 1]².
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Wrap {
    #[default]
    Repeat,
    Clamp,
    Mirror,
}

impl Wrap {
    /// The texel index for integer coordinate `i` of an axis of `n` texels.
    #[inline]
    fn index(self, i: i64, n: i64) -> usize {
        if (0..n).contains(&i) {
            return i as usize; // inside the image: no modulo (the common case)
        }
        (match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let k = i.rem_euclid(2 * n);
                if k < n { k } else { 2 * n - 1 - k }
            }
        }) as usize
    }
}

/// A decoded image map: linear values, three per texel (a scalar map repeats its channel).
#[derive(Clone, Debug)]
pub struct ImageMap {
    pub width: usize,
    pub height: usize,
    /// Row-major, top row first.
    pub texels: Vec<Rgb>,
    pub wrap: Wrap,
    min: Rgb,
    max: Rgb,
    mean: Rgb,
}

impl ImageMap {
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>, wrap: Wrap) -> ImageMap {
        assert_eq!(texels.len(), width * height);
        let (mut min, mut max) = (Rgb::splat(f32::MAX), Rgb::splat(f32::MIN));
        let mut sum = [0.0f64; 3];
        for t in &texels {
            min = Rgb::new(min.r.min(t.r), min.g.min(t.g), min.b.min(t.b));
            max = Rgb::new(max.r.max(t.r), max.g.max(t.g), max.b.max(t.b));
            sum[0] += t.r as f64;
            sum[1] += t.g as f64;
            sum[2] += t.b as f64;
        }
        let k = 1.0 / texels.len().max(1) as f64;
        ImageMap {
            width,
            height,
            texels,
            wrap,
            min,
            max,
            mean: Rgb::new(
                (sum[0] * k) as f32,
                (sum[1] * k) as f32,
                (sum[2] * k) as f32,
            ),
        }
    }

    pub fn range(&self) -> (Rgb, Rgb) {
        (self.min, self.max)
    }
    pub fn mean(&self) -> Rgb {
        self.mean
    }

    /// Bilinear interpolation between texel centres at ((i + ½)/w, 1 − (j + ½)/h).
    #[inline]
    pub fn bilinear(&self, st: Vec2) -> Rgb {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = st.x * self.width as f32 - 0.5;
        let y = (1.0 - st.y) * self.height as f32 - 0.5;
        if !(x.is_finite() && y.is_finite()) {
            return self.texels[0];
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i0, j0) = (x0 as i64, y0 as i64);
        let (xa, xb) = (self.wrap.index(i0, w), self.wrap.index(i0 + 1, w));
        let (ya, yb) = (self.wrap.index(j0, h), self.wrap.index(j0 + 1, h));
        let at = |x: usize, y: usize| self.texels[y * self.width + x];
        let top = at(xa, ya) * (1.0 - fx) + at(xb, ya) * fx;
        let bottom = at(xa, yb) * (1.0 - fx) + at(xb, yb) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// An image as read, before it is decoded for a use: `channels` values per texel, row-major
/// from the top, in [0, 1] for PNG (still encoded) and linear for EXR.
#[derive(Clone, Debug)]
pub struct RawImage {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub values: Vec<f32>,
    /// True for PNG, whose values are encoded (sRGB for colour maps); EXR is linear.
    pub encoded: bool,
}

/// Reads a PNG or EXR file by its extension.
pub fn read_raw(path: &Path) -> Result<RawImage> {
    crate::error::check_input_file(path, "texture image")?;
    let raw = match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => read_png(path),
        Some("exr") => read_exr(path),
        _ => Err(Error::input(
            path,
            "file name",
            "a texture image must be a .png or .exr file",
            "convert the map to PNG (8 or 16 bits) or OpenEXR",
        )),
    }?;
    if raw.width == 0 || raw.height == 0 {
        return Err(Error::input(
            path,
            "image size",
            format!("the image is {}x{} texels", raw.width, raw.height),
            "give the map at least one texel",
        ));
    }
    Ok(raw)
}

fn read_png(path: &Path) -> Result<RawImage> {
    let unreadable = |e: String| {
        Error::input(
            path,
            "PNG contents",
            format!("could not read it as a PNG: {e}"),
            "save the map as a PNG file",
        )
    };
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "could not open", e))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    // Palettes and low bit depths become 8-bit samples; 16-bit samples stay 16-bit.
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(|e| unreadable(e.to_string()))?;
    let (width, height) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    // The decoded buffer (at most 8 bytes per texel) plus the f32 values (16).
    crate::image::check_pixel_budget(path, width, height, 24)?;
    let (color, depth) = reader.output_color_type();
    let channels = color.samples();
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| unreadable("its size overflows".into()))?;
    let mut buf = vec![0u8; size];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| unreadable(e.to_string()))?;
    let n = width * height * channels;
    let values: Vec<f32> = match depth {
        png::BitDepth::Sixteen => buf[..frame.buffer_size()]
            .chunks_exact(2)
            .take(n)
            .map(|b| u16::from_be_bytes([b[0], b[1]]) as f32 / 65535.0)
            .collect(),
        _ => buf[..frame.buffer_size()]
            .iter()
            .take(n)
            .map(|&b| b as f32 / 255.0)
            .collect(),
    };
    if values.len() != n {
        return Err(unreadable(
            "its pixel data is shorter than its header says".into(),
        ));
    }
    Ok(RawImage {
        width,
        height,
        channels,
        values,
        encoded: true,
    })
}

fn read_exr(path: &Path) -> Result<RawImage> {
    let image = crate::image::read_exr(path)?;
    if let Some(i) = image.pixels.iter().position(|p| !p.is_finite()) {
        return Err(Error::input(
            path,
            format!("texel ({}, {})", i % image.width, i / image.width),
            "the map holds a NaN or infinite value",
            "repair or re-export the map with finite values",
        ));
    }
    Ok(RawImage {
        width: image.width,
        height: image.height,
        channels: 3,
        values: image.pixels.iter().flat_map(|p| p.to_array()).collect(),
        encoded: false,
    })
}

/// The sRGB decoding curve (IEC 61966-2-1:1999), the inverse of [`crate::image::srgb_encode`].
pub fn srgb_decode(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(wrap: Wrap) -> ImageMap {
        // Texel (i, j) holds i + 10 j: bilinear lookup reproduces a linear function exactly.
        let (w, h) = (4, 3);
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| Rgb::splat(i as f32 + 10.0 * j as f32)))
            .collect();
        ImageMap::new(w, h, texels, wrap)
    }

    #[test]
    fn bilinear_is_exact_on_a_linear_ramp_between_texel_centres() {
        let m = ramp(Wrap::Clamp);
        for (x, y) in [(0.5, 0.5), (1.25, 0.75), (2.9, 1.6), (1.0, 1.0)] {
            // Texel coordinates (x, y) from the top-left corner; texel centres at +½.
            let st = Vec2::new(x / 4.0, 1.0 - y / 3.0);
            let expected = (x - 0.5) + 10.0 * (y - 0.5);
            assert!((m.bilinear(st).r - expected).abs() < 1e-4, "{x} {y}");
        }
    }

    #[test]
    fn wrap_modes_address_the_expected_texels() {
        assert_eq!(Wrap::Repeat.index(-1, 4), 3);
        assert_eq!(Wrap::Repeat.index(5, 4), 1);
        assert_eq!(Wrap::Clamp.index(-3, 4), 0);
        assert_eq!(Wrap::Clamp.index(9, 4), 3);
        assert_eq!(Wrap::Mirror.index(-1, 4), 0);
        assert_eq!(Wrap::Mirror.index(4, 4), 3);
        assert_eq!(Wrap::Mirror.index(8, 4), 0);
        // Repeat blends the last texel with the first across the edge.
        let m = ramp(Wrap::Repeat);
        let v = m.bilinear(Vec2::new(1.0, 1.0 - 0.5 / 3.0)).r;
        assert!((v - 1.5).abs() < 1e-5, "{v}");
    }

    #[test]
    fn srgb_decode_inverts_the_encoding() {
        for i in 0..=100 {
            let v = i as f32 / 100.0;
            assert!((srgb_decode(crate::image::srgb_encode(v)) - v).abs() < 1e-5);
        }
    }
}
