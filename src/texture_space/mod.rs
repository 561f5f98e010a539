//! The two fast subsurface methods of the lecture, as textures made before the camera pass:
//!
//! - **Texture-space diffusion** (d'Eon, Luebke & Enderton 2007, "Efficient Rendering of Human
//!   Skin", EGSR; GPU Gems 3 ch. 14): the irradiance that enters through the boundary is
//!   stored per texel of a UV atlas, blurred on the surface by each Gaussian of the profile's
//!   sum-of-Gaussians fit (in mm, through the stretch of each texel) and summed with the fit's
//!   weights per channel: the radiant exitance M(x) = ∫R(|x − y|)E(y)dA(y).
//! - **The depth-map approximation** (translucent shadow maps: Dachsbacher & Stamminger 2003,
//!   "Translucent Shadow Maps", EGSR; Green 2004, GPU Gems 1 ch. 16): light that enters on the
//!   lit side at y and leaves at x on the far side, a distance d through the object towards
//!   the light, contributes E(y)·∫R(√(ρ² + d²))2πρ dρ = E(y)·Σₖ wₖe^{−d²/2vₖ} (the irradiance
//!   taken uniform near y, the lit surface taken across the line x–y). Ray-traced here: d is
//!   found with the BVH per texel and light sample, not read from a rasterized depth map.
//!
//! A camera hit then reads M bilinearly and leaves through the same Fresnel exit lobe Sw the
//! probe-sampled method uses, L = Sw(cos θo)·M, beside the boundary's own reflection.
//!
//! What these methods leave out, by construction: light crossing chart seams (the blur
//! renormalizes over the chart's side, which takes the irradiance as mirrored across the seam:
//! exact for a constant, wrong by the irradiance's gradient times the blur width otherwise);
//! surface distance in place of the Euclidean distance the profile is defined for (equal on a
//! plane, longer on curved parts); the stretch taken constant across each kernel; and, for the
//! depth-map term, light that also reaches x along the surface (counted twice where the
//! object is thin at a silhouette towards the light).

mod atlas;
pub mod bench;
mod boundary;
pub mod build;
mod transit;

use crate::color::Rgb;
use crate::scene::desc::SubsurfaceMethod;
use glam::{Vec2, Vec3};

/// Texels per mm when a material does not say, lowered so that an object's atlas has at most
/// [`DEFAULT_MAX_TEXELS`] texels.
pub const DEFAULT_TEXELS_PER_MM: f64 = 4.0;
pub const DEFAULT_MAX_TEXELS: usize = 1 << 20;
/// Irradiance samples per texel when a material does not say.
pub const DEFAULT_IRRADIANCE_SAMPLES: u32 = 16;
/// Bytes per texel while the textures are made (atlas sample, irradiance, blur, exitance).
pub const BYTES_PER_TEXEL: usize =
    std::mem::size_of::<Option<crate::texture::atlas::TexelSample>>() + 4 * 12;
/// The most memory one object's textures may take.
pub const MAX_BYTES: usize = 4 << 30;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub method: SubsurfaceMethod,
    /// None: [`DEFAULT_TEXELS_PER_MM`], capped at [`DEFAULT_MAX_TEXELS`].
    pub texels_per_mm: Option<f64>,
    pub irradiance_samples: u32,
}

impl Settings {
    pub fn blurs(&self) -> bool {
        matches!(
            self.method,
            SubsurfaceMethod::TextureSpace | SubsurfaceMethod::TextureSpaceDepthMap
        )
    }
    pub fn depth_map(&self) -> bool {
        matches!(
            self.method,
            SubsurfaceMethod::DepthMap | SubsurfaceMethod::TextureSpaceDepthMap
        )
    }
}

/// Seconds each part of the set-up took.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct SetupTimes {
    pub atlas: f64,
    pub irradiance: f64,
    pub blur: f64,
    pub depth_map: f64,
}

impl SetupTimes {
    pub fn total(&self) -> f64 {
        self.atlas + self.irradiance + self.blur + self.depth_map
    }
}

/// One object's textures: what a camera hit reads.
#[derive(Clone, Debug)]
pub struct TextureSpaceMaps {
    /// Whether the atlas repeats in u and in v (`Atlas::wrap`).
    pub wrap: [bool; 2],
    pub width: usize,
    pub height: usize,
    /// Radiant exitance M per texel (the same radiometric unit as irradiance), dilated into
    /// the gutters so that bilinear lookups at chart borders see no black.
    pub exitance: Vec<Rgb>,
    /// The irradiance entering through the boundary per texel (for pictures and tests).
    pub irradiance: Vec<Rgb>,
    /// Texels a triangle covers.
    pub covered: usize,
    /// The atlas's own UVs per triangle, when the mesh's were not a valid atlas: indexed by
    /// triangle − `first_triangle`.
    pub own_uvs: Option<Vec<[Vec2; 3]>>,
    pub first_triangle: u32,
    /// The Gaussian fit: variances (shared) and per channel weights, relative L2 error of the
    /// radial density and error of the total.
    pub variances_mm2: Vec<f64>,
    pub weights: [Vec<f64>; 3],
    pub fit_error: [f64; 3],
    pub total_error: [f64; 3],
    pub charts: Option<usize>,
    pub times: SetupTimes,
    /// The boundary's transmittance from outside, T(cos θ) (for the camera hit's weight).
    pub transmittance: build::BoundaryTransmittance,
    /// Rays traced while the textures were made.
    pub rays: u64,
    pub samples_per_texel: u32,
    /// The density the atlas was made at (the default is capped by texel count).
    pub effective_texels_per_mm: f64,
}

impl TextureSpaceMaps {
    /// Bytes the textures keep for the render.
    pub fn memory_bytes(&self) -> usize {
        (self.exitance.len() + self.irradiance.len()) * std::mem::size_of::<Rgb>()
            + self.own_uvs.as_ref().map_or(0, |u| u.len() * 24)
    }

    /// The atlas UV of a point `p` on `triangle` whose mesh UV is `uv`.
    #[inline]
    pub fn atlas_uv(&self, triangle: u32, corners: &[Vec3; 3], p: Vec3, uv: Vec2) -> Vec2 {
        let Some(own) = &self.own_uvs else { return uv };
        let Some(t) = own.get((triangle - self.first_triangle) as usize) else {
            return uv;
        };
        let [a, b, c] = *corners;
        let (e1, e2, d) = (b - a, c - a, p - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (d1, d2) = (d.dot(e1), d.dot(e2));
        let det = d11 * d22 - d12 * d12;
        if det <= 0.0 {
            return t[0];
        }
        let b1 = (d22 * d1 - d12 * d2) / det;
        let b2 = (d11 * d2 - d12 * d1) / det;
        t[0] * (1.0 - b1 - b2) + t[1] * b1 + t[2] * b2
    }

    /// M at `uv`, bilinear between texel centres (texel (x, y) centred at ((x + ½)/w,
    /// 1 − (y + ½)/h)), clamped at the atlas's edges.
    pub fn lookup(&self, uv: Vec2) -> Rgb {
        bilinear(&self.exitance, self.width, self.height, self.wrap, uv)
    }
}

/// Bilinear between texel centres; a wrapping axis repeats, any other clamps at the edges.
pub(crate) fn bilinear(
    image: &[Rgb],
    width: usize,
    height: usize,
    wrap: [bool; 2],
    uv: Vec2,
) -> Rgb {
    let fx = uv.x * width as f32 - 0.5;
    let fy = (1.0 - uv.y) * height as f32 - 0.5;
    if !(fx.is_finite() && fy.is_finite()) {
        return Rgb::BLACK;
    }
    let axis = |f: f32, n: usize, wrap: bool| -> (usize, usize, f32) {
        if wrap {
            let f0 = f.floor();
            let i0 = (f0 as i64).rem_euclid(n as i64) as usize;
            (i0, (i0 + 1) % n, f - f0)
        } else {
            let f = f.clamp(0.0, n as f32 - 1.0);
            let i0 = f as usize;
            (i0, (i0 + 1).min(n - 1), f - i0 as f32)
        }
    };
    let (x0, x1, fx) = axis(fx, width, wrap[0]);
    let (y0, y1, fy) = axis(fy, height, wrap[1]);
    let at = |x: usize, y: usize| image[y * width + x];
    (at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx) * (1.0 - fy)
        + (at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx) * fy
}

/// Fills gutter texels (`covered` false) within `rings` texels of a covered one with the mean
/// of their filled neighbours, ring by ring, so that bilinear lookups near a chart's border
/// blend with the border's values instead of black.
pub fn dilate(image: &mut [Rgb], covered: &[bool], width: usize, height: usize, rings: usize) {
    let mut filled = covered.to_vec();
    for _ in 0..rings {
        let mut next = Vec::new();
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                if filled[i] {
                    continue;
                }
                let (mut sum, mut count) = (Rgb::BLACK, 0);
                for (dx, dy) in [
                    (-1i64, -1i64),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx < 0 || yy < 0 || xx >= width as i64 || yy >= height as i64 {
                        continue;
                    }
                    let j = yy as usize * width + xx as usize;
                    if filled[j] {
                        sum += image[j];
                        count += 1;
                    }
                }
                if count > 0 {
                    next.push((i, sum / count as f32));
                }
            }
        }
        if next.is_empty() {
            break;
        }
        for (i, v) in next {
            image[i] = v;
            filled[i] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilation_extends_borders_and_leaves_covered_texels() {
        let (w, h) = (8, 8);
        let mut image = vec![Rgb::BLACK; w * h];
        let mut covered = vec![false; w * h];
        for y in 0..4 {
            for x in 0..4 {
                image[y * w + x] = Rgb::splat(2.0);
                covered[y * w + x] = true;
            }
        }
        dilate(&mut image, &covered, w, h, 2);
        assert_eq!(image[3 * w + 3], Rgb::splat(2.0));
        assert_eq!(image[5 * w + 5], Rgb::splat(2.0), "two rings out");
        assert_eq!(image[6 * w + 6], Rgb::BLACK, "three rings out");
    }

    #[test]
    fn bilinear_lookup_is_exact_at_texel_centres_and_linear_between() {
        let (w, h) = (4, 2);
        let image: Vec<Rgb> = (0..w * h).map(|i| Rgb::splat(i as f32)).collect();
        // Texel (1, 0): centre u = 1.5/4, v = 1 − 0.5/2.
        let at = |x: f32, y: f32| {
            bilinear(
                &image,
                w,
                h,
                [false; 2],
                Vec2::new((x + 0.5) / 4.0, 1.0 - (y + 0.5) / 2.0),
            )
            .r
        };
        assert!((at(1.0, 0.0) - 1.0).abs() < 1e-6);
        assert!((at(1.5, 0.0) - 1.5).abs() < 1e-5);
        assert!((at(1.0, 0.5) - 3.0).abs() < 1e-5);
    }
}
