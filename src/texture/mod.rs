//! Textures: a parameter that varies over a surface, looked up at a hit's UV.
//!
//! Conventions:
//! - A texture maps UV to linear RGB; a scalar parameter reads the red channel (a scalar image
//!   map holds its one channel in all three).
//! - Lookup coordinates are `st = uv · scale + offset`; images repeat, clamp or mirror outside
//!   [0, 1]², the procedural textures are defined everywhere.
//! - v = 0 is an image's bottom row (the OBJ and OpenGL convention), so a mesh's UVs address
//!   the map its author painted.
//! - Images are filtered bilinearly between texel centres and not prefiltered: minification
//!   is left to the pixel samples, which average a footprint's texels without bias (the
//!   measured cost in noise is in `scenes/README.md`).

pub mod atlas;
pub mod blur;
pub mod image;
pub mod noise;
pub mod procedural;
pub mod pyramid;
pub mod surface;
pub mod unwrap;

pub use image::{ImageMap, Wrap};
pub use procedural::{Checkerboard, Marble, Noise};

use crate::color::Rgb;
use glam::Vec2;
use std::sync::Arc;

/// The closed set of texture kinds, dispatched here.
#[derive(Clone, Debug)]
pub enum TextureKind {
    Constant(Rgb),
    Image(Arc<ImageMap>),
    Checkerboard(Checkerboard),
    Noise(Noise),
    Marble(Marble),
}

/// A texture with its UV transform.
#[derive(Clone, Debug)]
pub struct Texture {
    pub kind: TextureKind,
    pub uv_scale: Vec2,
    pub uv_offset: Vec2,
}

impl Texture {
    pub fn constant(value: Rgb) -> Texture {
        Texture {
            kind: TextureKind::Constant(value),
            uv_scale: Vec2::ONE,
            uv_offset: Vec2::ZERO,
        }
    }

    /// The value at a surface point's UV.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let st = uv * self.uv_scale + self.uv_offset;
        match &self.kind {
            TextureKind::Constant(c) => *c,
            TextureKind::Image(m) => m.bilinear(st),
            TextureKind::Checkerboard(c) => c.eval(st),
            TextureKind::Noise(n) => n.eval(st),
            TextureKind::Marble(m) => m.eval(st),
        }
    }

    /// Per channel, bounds that hold every value `eval` can return (exact for all kinds:
    /// bilinear weights and the procedural blends are convex).
    pub fn range(&self) -> (Rgb, Rgb) {
        match &self.kind {
            TextureKind::Constant(c) => (*c, *c),
            TextureKind::Image(m) => m.range(),
            TextureKind::Checkerboard(c) => two_value_range(c.even, c.odd),
            TextureKind::Noise(n) => two_value_range(n.low, n.high),
            TextureKind::Marble(m) => two_value_range(m.base, m.vein),
        }
    }

    /// The mean over one period of UV [0, 1]² (an area light's power): exact for constants,
    /// images and checkerboards, a 256² grid average for the noises.
    pub fn mean(&self) -> Rgb {
        match &self.kind {
            TextureKind::Constant(c) => *c,
            TextureKind::Image(m) => m.mean(),
            _ => {
                let n = 256;
                let mut sum = [0.0f64; 3];
                for j in 0..n {
                    for i in 0..n {
                        let uv =
                            Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                        let v = self.eval(uv);
                        sum[0] += v.r as f64;
                        sum[1] += v.g as f64;
                        sum[2] += v.b as f64;
                    }
                }
                let k = 1.0 / (n * n) as f64;
                Rgb::new(
                    (sum[0] * k) as f32,
                    (sum[1] * k) as f32,
                    (sum[2] * k) as f32,
                )
            }
        }
    }
}

fn two_value_range(a: Rgb, b: Rgb) -> (Rgb, Rgb) {
    (
        Rgb::new(a.r.min(b.r), a.g.min(b.g), a.b.min(b.b)),
        Rgb::new(a.r.max(b.r), a.g.max(b.g), a.b.max(b.b)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_transform_scales_then_offsets() {
        // A 2 x 1 checkerboard addressed through scale (2, 1): u < 0.5 is the even square.
        let t = Texture {
            kind: TextureKind::Checkerboard(Checkerboard {
                even: Rgb::splat(0.2),
                odd: Rgb::splat(0.8),
            }),
            uv_scale: Vec2::new(2.0, 1.0),
            uv_offset: Vec2::ZERO,
        };
        assert_eq!(t.eval(Vec2::new(0.25, 0.5)).r, 0.2);
        assert_eq!(t.eval(Vec2::new(0.75, 0.5)).r, 0.8);
        let shifted = Texture {
            uv_offset: Vec2::new(1.0, 0.0),
            ..t.clone()
        };
        assert_eq!(shifted.eval(Vec2::new(0.25, 0.5)).r, 0.8);
        assert!((t.mean().r - 0.5).abs() < 1e-6);
    }
}
