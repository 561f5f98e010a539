//! Gaussian blurs in texture space, measured on the surface: the convolution step of
//! texture-space diffusion (d'Eon, Luebke & Enderton 2007, section 14.4.3). A blur of variance
//! v mm² runs in u, then in v; at each texel its taps are spaced by that texel's stretch, so
//! the kernel has the same width in millimetres wherever the atlas is stretched. Only texels a
//! triangle covers take part, and the weights are renormalized over them, so gutters never pull
//! black in. Gaussians compose by adding variances (their section 14.4.2); texture-space
//! diffusion blurs each Gaussian of a profile from the irradiance directly, the wide ones on
//! coarser levels (`super::pyramid`). Seams are not crossed unless the atlas wraps: light
//! diffuses along each chart up to its edge (texels beyond a seam are elsewhere in the atlas).

use super::atlas::Atlas;
use crate::color::Rgb;

/// Taps reach this many standard deviations out: the truncated kernel keeps 99.9% of its
/// variance (a truncated normal at ±4σ has variance σ²·(1 − 8φ(4)/(2Φ(4) − 1)) = 0.9989σ²).
const REACH_SIGMAS: f64 = 4.0;

/// What a blur reads of an atlas (or of a coarser level of one, `super::pyramid`): its size,
/// whether it wraps, and the stretch of each covered texel.
#[derive(Clone, Debug)]
pub struct Grid {
    pub width: usize,
    pub height: usize,
    pub wrap: [bool; 2],
    /// Millimetres per texel step in u and v; None for gutter texels.
    pub stretch_mm: Vec<Option<[f32; 2]>>,
}

impl Grid {
    pub fn of(atlas: &Atlas) -> Grid {
        Grid {
            width: atlas.width,
            height: atlas.height,
            wrap: atlas.wrap,
            stretch_mm: atlas
                .texels
                .iter()
                .map(|t| t.map(|t| t.stretch_mm))
                .collect(),
        }
    }
}

/// `image` (one value per atlas texel) blurred by a Gaussian of variance `variance_mm2`.
pub fn blur(atlas: &Atlas, image: &[Rgb], variance_mm2: f64) -> Vec<Rgb> {
    blur_grid(&Grid::of(atlas), image, variance_mm2)
}

/// As [`blur`], on any grid.
pub fn blur_grid(grid: &Grid, image: &[Rgb], variance_mm2: f64) -> Vec<Rgb> {
    assert_eq!(image.len(), grid.width * grid.height);
    if !(variance_mm2 > 0.0) {
        return image.to_vec();
    }
    let horizontal = pass(grid, image, variance_mm2, 0);
    pass(grid, &horizontal, variance_mm2, 1)
}

/// One separable pass along u (`axis` 0, along rows) or v (1, along columns); rows of the
/// output in parallel.
fn pass(grid: &Grid, image: &[Rgb], variance_mm2: f64, axis: usize) -> Vec<Rgb> {
    use rayon::prelude::*;
    let (w, h) = (grid.width as i64, grid.height as i64);
    let sigma_mm = variance_mm2.sqrt();
    let mut out = image.to_vec();
    out.par_chunks_mut(grid.width)
        .enumerate()
        .for_each(|(y, row)| {
            let y = y as i64;
            for x in 0..w {
                let i = (y * w + x) as usize;
                let Some(stretch) = grid.stretch_mm[i] else {
                    continue;
                };
                let step_mm = stretch[axis] as f64;
                if !(step_mm > 0.0) {
                    continue;
                }
                // At most half the atlas either way, so a wrapping pass takes no texel twice.
                let reach = ((REACH_SIGMAS * sigma_mm / step_mm).ceil() as i64).min(if axis == 0 {
                    (w - 1) / 2
                } else {
                    (h - 1) / 2
                });
                let (mut sum, mut norm) = ([0.0f64; 3], 0.0f64);
                let mut add = |k: i64, weight: f64| {
                    let (mut xx, mut yy) = if axis == 0 { (x + k, y) } else { (x, y + k) };
                    if grid.wrap[0] {
                        xx = xx.rem_euclid(w);
                    }
                    if grid.wrap[1] {
                        yy = yy.rem_euclid(h);
                    }
                    if xx < 0 || yy < 0 || xx >= w || yy >= h {
                        return;
                    }
                    let j = (yy * w + xx) as usize;
                    if grid.stretch_mm[j].is_none() {
                        return;
                    }
                    let v = image[j];
                    sum[0] += weight * v.r as f64;
                    sum[1] += weight * v.g as f64;
                    sum[2] += weight * v.b as f64;
                    norm += weight;
                };
                // e^{−(k·s)²/2v} by recurrence, w(k+1) = w(k)·r(k), r(k+1) = r(k)·q, with
                // q = e^{−s²/v}: two products a tap instead of an exponential.
                let q = (-step_mm * step_mm / variance_mm2).exp();
                let (mut weight, mut ratio) =
                    (1.0f64, (-step_mm * step_mm / (2.0 * variance_mm2)).exp());
                add(0, 1.0);
                for k in 1..=reach {
                    weight *= ratio;
                    ratio *= q;
                    add(k, weight);
                    add(-k, weight);
                }
                if norm > 0.0 {
                    row[x as usize] = Rgb::new(
                        (sum[0] / norm) as f32,
                        (sum[1] / norm) as f32,
                        (sum[2] / norm) as f32,
                    );
                }
            }
        });
    out
}

/// The sum of the red channel of an `n` × `n` image and its second moments (mm²) along u and
/// v about texel (`c`, `c`), texels `step_mm` apart: what a blurred point source is checked by.
#[cfg(test)]
pub(super) fn moments(image: &[Rgb], n: usize, c: usize, step_mm: f64) -> (f64, f64, f64) {
    let (mut total, mut m2u, mut m2v) = (0.0, 0.0, 0.0);
    for y in 0..n {
        for x in 0..n {
            let v = image[y * n + x].r as f64;
            let (du, dv) = (
                (x as f64 - c as f64) * step_mm,
                (y as f64 - c as f64) * step_mm,
            );
            total += v;
            m2u += v * du * du;
            m2v += v * dv * dv;
        }
    }
    (total, m2u, m2v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Mesh;

    fn square(n: usize, side_mm: f64) -> Atlas {
        Atlas::square(n, side_mm)
    }

    #[test]
    fn a_point_blurs_into_a_unit_gaussian_of_the_variance_in_mm() {
        // 0.25 mm texels, σ = 1 mm: far from the edges the blurred delta sums to 1 and its
        // second moment along u is σ² (the ±4σ truncation keeps 0.9989 of it; sampling at 4
        // taps per σ adds nothing measurable).
        let (n, side) = (128, 32.0);
        let atlas = square(n, side);
        let mut image = vec![Rgb::BLACK; n * n];
        let c = n / 2;
        image[c * n + c] = Rgb::WHITE;
        // The blur is normalized per texel: a delta spreads as weights/Σweights, so the sum
        // over the blurred image is the centre texel's share of each tap, 1 in total.
        let out = blur(&atlas, &image, 1.0);
        let (total, m2u, m2v) = moments(&out, n, c, side / n as f64);
        assert!((total - 1.0).abs() < 1e-3, "{total}");
        assert!(
            (m2u / total - 1.0).abs() < 2e-3 && (m2v / total - 1.0).abs() < 2e-3,
            "{m2u} {m2v}"
        );
    }

    #[test]
    fn a_constant_stays_constant_up_to_the_gutters() {
        // On the sphere's atlas (uncovered polar wedges) and across the square's edges.
        let m = Mesh::icosphere(4);
        let atlas = Atlas::rasterize(
            &m.positions,
            &m.normals,
            &m.uvs,
            &m.indices,
            (128, 64),
            10.0,
        );
        let image = vec![Rgb::new(0.3, 0.6, 0.9); 128 * 64];
        let out = blur(&atlas, &image, 4.0);
        for (i, v) in out.iter().enumerate() {
            if atlas.texels[i].is_some() {
                assert!(
                    (v.r - 0.3).abs() < 1e-5 && (v.b - 0.9).abs() < 1e-5,
                    "{v:?}"
                );
            }
        }
    }

    #[test]
    fn chained_blurs_add_variances() {
        let (n, side) = (96, 24.0);
        let atlas = square(n, side);
        let image: Vec<Rgb> = (0..n * n)
            .map(|i| {
                if (i % n) * 7 % 13 == 0 && (i / n) % 5 == 0 {
                    Rgb::WHITE
                } else {
                    Rgb::BLACK
                }
            })
            .collect();
        // A blur of 0.5 mm² then one of the 1.5 mm² difference, against one of 2 mm².
        let chained = blur(&atlas, &blur(&atlas, &image, 0.5), 1.5);
        let direct = blur(&atlas, &image, 2.0);
        // Away from the edges (where truncation to covered texels differs) they agree.
        let mut worst = 0.0f32;
        for y in 24..72 {
            for x in 24..72 {
                worst = worst.max((chained[y * n + x].r - direct[y * n + x].r).abs());
            }
        }
        let scale = direct.iter().map(|v| v.r).fold(0.0f32, f32::max);
        assert!(worst < 2e-3 * scale, "{worst} of {scale}");
    }

    #[test]
    fn a_blur_conserves_the_textures_energy_away_from_borders() {
        // Σ texels × texel area before and after, for an image that is zero within 4σ of the
        // borders (where renormalization over covered texels changes the weights): 1e-4.
        let (n, side) = (160usize, 40.0);
        let atlas = Atlas::square(n, side);
        let image: Vec<Rgb> = (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                if (40..120).contains(&x) && (40..120).contains(&y) {
                    let v = ((x * 31 + y * 17) % 23) as f32 / 23.0;
                    Rgb::new(v, 1.0 - v, 0.5)
                } else {
                    Rgb::BLACK
                }
            })
            .collect();
        let texel_area = (side / n as f64).powi(2);
        let energy = |img: &[Rgb]| -> [f64; 3] {
            let mut e = [0.0; 3];
            for v in img {
                e[0] += v.r as f64 * texel_area;
                e[1] += v.g as f64 * texel_area;
                e[2] += v.b as f64 * texel_area;
            }
            e
        };
        let before = energy(&image);
        // σ = 2 mm: 4σ = 8 mm = 32 texels, inside the 40-texel margin.
        let after = energy(&blur(&atlas, &image, 4.0));
        for c in 0..3 {
            assert!(
                (after[c] / before[c] - 1.0).abs() < 1e-4,
                "{c}: {} vs {}",
                after[c],
                before[c]
            );
        }
    }
}
