//! The film: per pixel, the f64 sums of the samples rendered so far, which samples those are
//! (one range `start..end` of every pixel's sample stream), and how many were dropped. It is the
//! exact state of a render, so an interrupted render can be continued to the same bits, and
//! renders of disjoint sample ranges can be merged.
//!
//! On disk a film is an EXR: the mean radiance as the usual f32 `R`, `G`, `B` channels, the f64
//! sums bit-exactly as pairs of u32 channels (`lucent.sum.R.hi`, `lucent.sum.R.lo`, ...), and the
//! sample range, seed, dropped count and scene identity as header attributes.

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::image::Image;
use std::path::Path;

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Row-major sums of each pixel's valid samples (dropped samples add nothing).
    pub sums: Vec<[f64; 3]>,
    /// Samples `start..end` of every pixel's stream are in the sums.
    pub start: u32,
    pub end: u32,
    /// Samples whose radiance was NaN, infinite or negative, over all pixels.
    pub dropped: u64,
    pub seed: u64,
    /// How its samples drew their random numbers (a film continues as it began).
    pub sampler: crate::sampler::SamplerKind,
    /// Identifies the scene the film belongs to (see [`scene_id`]).
    pub scene: u64,
}

/// FNV-1a over the scene file's bytes (Fowler, Noll & Vo; offset basis and prime of the 64-bit
/// variant), so a checkpoint is only continued or merged with renders of the same scene text.
/// Meshes and maps the scene names are not hashed.
pub fn scene_id(scene_text: &[u8]) -> u64 {
    scene_text.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

const CHANNELS: [&str; 3] = ["R", "G", "B"];

impl Film {
    pub fn new(width: u32, height: u32, seed: u64, scene: u64, start: u32) -> Film {
        Film {
            width,
            height,
            sums: vec![[0.0; 3]; width as usize * height as usize],
            start,
            end: start,
            dropped: 0,
            seed,
            sampler: crate::sampler::SamplerKind::default(),
            scene,
        }
    }

    /// The same film, its samples drawn as `sampler` says.
    pub fn with_sampler(mut self, sampler: crate::sampler::SamplerKind) -> Film {
        self.sampler = sampler;
        self
    }

    /// How many samples of each pixel the film holds.
    pub fn samples_per_pixel(&self) -> u32 {
        self.end - self.start
    }

    /// The estimate: each pixel's sum over its sample count (black before any sample).
    pub fn image(&self) -> Image {
        let n = self.samples_per_pixel().max(1) as f64;
        let mut image = Image::new(self.width as usize, self.height as usize);
        for (p, s) in image.pixels.iter_mut().zip(&self.sums) {
            *p = Rgb::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32);
        }
        image
    }

    /// Merges films of the same scene, size and seed whose sample ranges together form one
    /// range, weighting each by its sample count (the sums simply add). Floating-point
    /// addition is not associative, so the merged sums can differ from one render of the whole
    /// range by at most n·2⁻⁵³ of their value (n samples: the bound of recursive summation,
    /// Higham 2002, eq. 4.4, with non-negative terms), which moves an f32 mean by at most one
    /// ulp, and only where it lay that close to a rounding boundary.
    pub fn merge(mut films: Vec<Film>) -> std::result::Result<Film, String> {
        films.sort_by_key(|f| f.start);
        let mut merged = films.first().ok_or("no films to merge")?.clone();
        for f in &films[1..] {
            if (f.width, f.height) != (merged.width, merged.height) {
                return Err(format!(
                    "the films are {}x{} and {}x{} pixels",
                    merged.width, merged.height, f.width, f.height
                ));
            }
            if f.seed != merged.seed || f.scene != merged.scene || f.sampler != merged.sampler {
                return Err("the films are of different scenes, seeds or samplers".into());
            }
            if f.start != merged.end {
                return Err(format!(
                    "sample ranges {}..{} and {}..{} {}",
                    merged.start,
                    merged.end,
                    f.start,
                    f.end,
                    if f.start < merged.end {
                        "overlap"
                    } else {
                        "leave a gap"
                    }
                ));
            }
            for (a, b) in merged.sums.iter_mut().zip(&f.sums) {
                for c in 0..3 {
                    a[c] += b[c];
                }
            }
            merged.end = f.end;
            merged.dropped += f.dropped;
        }
        Ok(merged)
    }

    /// Encodes the film as an EXR at `path` (use [`crate::output`] to put it in place).
    pub fn write_exr(&self, path: &Path) -> Result<()> {
        use exr::prelude::{
            AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Layer, LayerAttributes,
            SmallVec, Text, WritableImage,
        };
        let image = self.image();
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        for (c, name) in CHANNELS.iter().enumerate() {
            let mean: Vec<f32> = image.pixels.iter().map(|p| p[c]).collect();
            channels.push(AnyChannel::new(*name, FlatSamples::F32(mean)));
            let bits: Vec<u64> = self.sums.iter().map(|s| s[c].to_bits()).collect();
            let hi = bits.iter().map(|b| (b >> 32) as u32).collect();
            let lo = bits.iter().map(|b| *b as u32).collect();
            channels.push(AnyChannel::new(
                format!("lucent.sum.{name}.hi").as_str(),
                FlatSamples::U32(hi),
            ));
            channels.push(AnyChannel::new(
                format!("lucent.sum.{name}.lo").as_str(),
                FlatSamples::U32(lo),
            ));
        }
        let mut attributes = LayerAttributes::default();
        let mut put = |k: &str, v: String| {
            attributes
                .other
                .insert(Text::from(k), AttributeValue::Text(Text::from(v.as_str())));
        };
        put("lucent.samples.start", self.start.to_string());
        put("lucent.samples.end", self.end.to_string());
        put("lucent.samples.dropped", self.dropped.to_string());
        put("lucent.seed", self.seed.to_string());
        put("lucent.sampler", self.sampler.name().to_string());
        put("lucent.scene", format!("{:016x}", self.scene));
        let layer = Layer::new(
            (self.width as usize, self.height as usize),
            attributes,
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        exr::prelude::Image::from_layer(layer)
            .write()
            .to_file(path)
            .map_err(|e| Error::Output {
                file: path.to_path_buf(),
                message: format!("could not write EXR: {e}"),
            })
    }

    /// Reads a film that lucent wrote. The header is read first, and a size other than
    /// `expected` (when given) is refused before any pixel is read.
    pub fn read_exr(path: &Path, expected: Option<(u32, u32)>) -> Result<Film> {
        use exr::prelude::{
            AttributeValue, FlatSamples, MetaData, ReadChannels, ReadLayers, Text, read,
        };
        let bad = |problem: String| {
            Error::input(
                path,
                "EXR header",
                problem,
                "give an EXR that lucent rendered (it carries the sample sums and range)",
            )
        };
        crate::error::check_input_file(path, "film EXR")?;
        let meta = MetaData::read_from_file(path, false)
            .map_err(|e| bad(format!("could not read it as an EXR: {e}")))?;
        let header = meta.headers.first().ok_or_else(|| bad("no layer".into()))?;
        let size = header.layer_size;
        if let Some((w, h)) = expected
            && (size.width(), size.height()) != (w as usize, h as usize)
        {
            return Err(bad(format!(
                "it is {}x{} pixels, the scene's film {w}x{h}",
                size.width(),
                size.height()
            )));
        }
        let text = |k: &str| -> std::result::Result<String, Error> {
            match header.own_attributes.other.get(&Text::from(k)) {
                Some(AttributeValue::Text(t)) => Ok(t.to_string()),
                _ => Err(bad(format!("the attribute `{k}` is missing"))),
            }
        };
        let number = |k: &str| -> std::result::Result<u64, Error> {
            text(k)?
                .parse()
                .map_err(|_| bad(format!("the attribute `{k}` is not a number")))
        };
        let start = u32::try_from(number("lucent.samples.start")?)
            .map_err(|_| bad("the sample range is out of bounds".into()))?;
        let end = u32::try_from(number("lucent.samples.end")?)
            .map_err(|_| bad("the sample range is out of bounds".into()))?;
        if end < start {
            return Err(bad(format!("the sample range {start}..{end} is empty")));
        }
        let dropped = number("lucent.samples.dropped")?;
        let seed = number("lucent.seed")?;
        let scene = u64::from_str_radix(&text("lucent.scene")?, 16)
            .map_err(|_| bad("the attribute `lucent.scene` is not hexadecimal".into()))?;
        // The reader's nine 4-byte channels (36), the film's f64 sums (24), and the mean
        // image a render or merge then makes from them (12), rounded up.
        crate::image::check_pixel_budget(path, size.width(), size.height(), 96)?;
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map_err(|e| bad(format!("could not read its pixels: {e}")))?;
        let layer = &image.layer_data;
        let channel = |name: &str| -> std::result::Result<&Vec<u32>, Error> {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.eq(name))
                .and_then(|c| match &c.sample_data {
                    FlatSamples::U32(v) => Some(v),
                    _ => None,
                })
                .ok_or_else(|| bad(format!("the channel `{name}` is missing or not u32")))
        };
        let mut film = Film::new(
            size.width() as u32,
            size.height() as u32,
            seed,
            scene,
            start,
        );
        film.end = end;
        film.dropped = dropped;
        // Films written before samplers were recorded drew independent samples.
        film.sampler = match text("lucent.sampler") {
            Err(_) => crate::sampler::SamplerKind::Independent,
            Ok(name) => crate::sampler::SamplerKind::from_name(&name).ok_or_else(|| {
                bad(format!(
                    "the attribute `lucent.sampler` names no sampler ({name})"
                ))
            })?,
        };
        for (c, name) in CHANNELS.iter().enumerate() {
            let hi = channel(&format!("lucent.sum.{name}.hi"))?;
            let lo = channel(&format!("lucent.sum.{name}.lo"))?;
            for (i, s) in film.sums.iter_mut().enumerate() {
                let v = f64::from_bits(((hi[i] as u64) << 32) | lo[i] as u64);
                if !(v.is_finite() && v >= 0.0) {
                    return Err(bad(format!(
                        "pixel ({}, {}) holds the sum {v}",
                        i % film.width as usize,
                        i / film.width as usize
                    )));
                }
                s[c] = v;
            }
        }
        Ok(film)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_film_survives_its_exr_bit_for_bit() {
        let mut film = Film::new(5, 3, 42, scene_id(b"scene"), 8);
        for (i, s) in film.sums.iter_mut().enumerate() {
            *s = [
                i as f64 / 3.0,
                1e-300 * i as f64,
                std::f64::consts::PI * i as f64,
            ];
        }
        film.end = 24;
        film.dropped = 7;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.exr");
        film.write_exr(&path).unwrap();
        assert_eq!(Film::read_exr(&path, Some((5, 3))).unwrap(), film);
        assert!(Film::read_exr(&path, Some((3, 5))).is_err());
        // The f32 channels hold the mean, as any EXR reader shows it.
        let mean = crate::image::read_exr(&path).unwrap();
        assert_eq!(mean.get(1, 0).b, (std::f64::consts::PI / 16.0) as f32);
    }

    #[test]
    fn merging_needs_one_contiguous_range() {
        let a = Film {
            end: 4,
            ..Film::new(2, 2, 1, 9, 0)
        };
        let b = Film {
            end: 10,
            ..Film::new(2, 2, 1, 9, 4)
        };
        let m = Film::merge(vec![b.clone(), a.clone()]).unwrap();
        assert_eq!((m.start, m.end), (0, 10));
        let gap = Film {
            end: 12,
            ..Film::new(2, 2, 1, 9, 6)
        };
        assert!(
            Film::merge(vec![a.clone(), gap])
                .unwrap_err()
                .contains("gap")
        );
        let other_seed = Film { seed: 2, ..b };
        assert!(Film::merge(vec![a, other_seed]).is_err());
    }
}
