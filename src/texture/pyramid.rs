//! Wide blurs on coarser copies of an atlas: a blur of σ spans 8σ/step taps, so the profile's
//! widest Gaussians (marble's reach 30 mm, at 0.25 mm texels) would cost hundreds of taps per
//! texel. Each Gaussian is instead blurred at the coarsest level whose texel is at most half
//! of σ (at most 33 taps a pass), from a box-filtered copy of the irradiance, and brought back
//! by bilinear interpolation; the variance the two filters add (a box of s − s₀: (s² − s₀²)/12
//! per axis; the bilinear tent of s: s²/6) is taken off the blur's, so the result has the
//! Gaussian's variance. Both filters keep the sum over texels (the box averages, the tent's
//! samples sum to the level's factor), so energy stays as the fine blur keeps it.
//!
//! Coverage follows the fine atlas: a coarse texel is covered if any of its children is, holds
//! the mean of the covered ones, and the upsampling renormalizes over covered neighbours.

use super::blur::{Grid, blur_grid};
use crate::color::Rgb;
use rayon::prelude::*;

/// Blurs are done at the coarsest level whose texel is at most σ/this. The filters then add at
/// most σ²/16 (taken off); measured, the coarse blur matches the full-resolution one to 0.7%
/// of the image's range (`the_coarse_blur_matches_the_fine_one`).
const TEXELS_PER_SIGMA: f64 = 2.0;

pub struct Pyramid {
    /// Level 0 is the atlas; level k has 2^k-texel blocks of it (sizes rounded up).
    pub grids: Vec<Grid>,
    /// Each level's image of the irradiance (box means over covered texels).
    pub images: Vec<Vec<Rgb>>,
    /// Mean texel step of level 0 over covered texels, mm.
    pub step_mm: f64,
}

impl Pyramid {
    /// The levels of `image` on `grid`, down to blocks no finer than needed for a blur of
    /// variance `max_variance_mm2`.
    pub fn new(grid: Grid, image: Vec<Rgb>, max_variance_mm2: f64) -> Pyramid {
        let (sum, n) = grid
            .stretch_mm
            .iter()
            .flatten()
            .fold((0.0f64, 0usize), |(s, n), st| {
                (s + 0.5 * (st[0] + st[1]) as f64, n + 1)
            });
        let step_mm = if n > 0 { sum / n as f64 } else { 1.0 };
        let wanted = level_for(max_variance_mm2, step_mm);
        let mut grids = vec![grid];
        let mut images = vec![image];
        while grids.len() <= wanted {
            let g = grids.last().unwrap();
            if g.width < 8 || g.height < 8 {
                break;
            }
            let (coarse, img) = halve(g, images.last().unwrap());
            grids.push(coarse);
            images.push(img);
        }
        Pyramid {
            grids,
            images,
            step_mm,
        }
    }

    /// The irradiance blurred by a Gaussian of `variance_mm2`, on level 0.
    pub fn blur(&self, variance_mm2: f64) -> Vec<Rgb> {
        let level = level_for(variance_mm2, self.step_mm).min(self.grids.len() - 1);
        if level == 0 {
            return blur_grid(&self.grids[0], &self.images[0], variance_mm2);
        }
        let s0 = self.step_mm;
        let s = s0 * (1u64 << level) as f64;
        let added = (s * s - s0 * s0) / 12.0 + s * s / 6.0;
        let coarse = blur_grid(
            &self.grids[level],
            &self.images[level],
            (variance_mm2 - added).max(0.0),
        );
        upsample(&self.grids[0], &self.grids[level], &coarse, level)
    }
}

/// The level whose texel (2^k·step) is at most σ/[`TEXELS_PER_SIGMA`].
fn level_for(variance_mm2: f64, step_mm: f64) -> usize {
    let ratio = variance_mm2.max(0.0).sqrt() / (TEXELS_PER_SIGMA * step_mm);
    if ratio < 2.0 {
        0
    } else {
        ratio.log2().floor() as usize
    }
}

/// The next level: 2×2 blocks, covered if any child is, holding the covered children's mean
/// value and twice their mean stretch.
fn halve(g: &Grid, image: &[Rgb]) -> (Grid, Vec<Rgb>) {
    let (w, h) = (g.width.div_ceil(2), g.height.div_ceil(2));
    let cells: Vec<(Option<[f32; 2]>, Rgb)> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let (cx, cy) = (i % w, i / w);
            let (mut st, mut v, mut n) = ([0.0f32; 2], Rgb::BLACK, 0);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (x, y) = (2 * cx + dx, 2 * cy + dy);
                if x >= g.width || y >= g.height {
                    continue;
                }
                let j = y * g.width + x;
                if let Some(s) = g.stretch_mm[j] {
                    st[0] += s[0];
                    st[1] += s[1];
                    v += image[j];
                    n += 1;
                }
            }
            if n == 0 {
                (None, Rgb::BLACK)
            } else {
                let k = n as f32;
                (Some([2.0 * st[0] / k, 2.0 * st[1] / k]), v / k)
            }
        })
        .collect();
    let (stretch_mm, values) = cells.into_iter().unzip();
    (
        Grid {
            width: w,
            height: h,
            wrap: g.wrap,
            stretch_mm,
        },
        values,
    )
}

/// Level `level`'s `coarse` image bilinearly onto the covered texels of `fine` (level 0),
/// over covered coarse neighbours only.
fn upsample(fine: &Grid, coarse_grid: &Grid, coarse: &[Rgb], level: usize) -> Vec<Rgb> {
    let factor = (1usize << level) as f32;
    let (cw, ch) = (coarse_grid.width as i64, coarse_grid.height as i64);
    let mut out = vec![Rgb::BLACK; fine.width * fine.height];
    out.par_chunks_mut(fine.width)
        .enumerate()
        .for_each(|(y, row)| {
            let fy = (y as f32 + 0.5) / factor - 0.5;
            for (x, o) in row.iter_mut().enumerate() {
                if fine.stretch_mm[y * fine.width + x].is_none() {
                    continue;
                }
                let fx = (x as f32 + 0.5) / factor - 0.5;
                let (x0, y0) = (fx.floor(), fy.floor());
                let (tx, ty) = (fx - x0, fy - y0);
                let (mut sum, mut norm) = (Rgb::BLACK, 0.0f32);
                for (dx, dy, w) in [
                    (0, 0, (1.0 - tx) * (1.0 - ty)),
                    (1, 0, tx * (1.0 - ty)),
                    (0, 1, (1.0 - tx) * ty),
                    (1, 1, tx * ty),
                ] {
                    let (mut cx, mut cy) = (x0 as i64 + dx, y0 as i64 + dy);
                    if coarse_grid.wrap[0] {
                        cx = cx.rem_euclid(cw);
                    }
                    if coarse_grid.wrap[1] {
                        cy = cy.rem_euclid(ch);
                    }
                    if cx < 0 || cy < 0 || cx >= cw || cy >= ch || w <= 0.0 {
                        continue;
                    }
                    let j = (cy * cw + cx) as usize;
                    if coarse_grid.stretch_mm[j].is_some() {
                        sum += coarse[j] * w;
                        norm += w;
                    }
                }
                if norm > 0.0 {
                    *o = sum / norm;
                }
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::atlas::Atlas;

    fn square(n: usize, side_mm: f64) -> Grid {
        Grid::of(&Atlas::square(n, side_mm))
    }

    #[test]
    fn a_wide_blur_on_a_coarse_level_has_the_gaussians_variance_and_energy() {
        // 0.125 mm texels, σ = 3 mm: blurred on level 2 (0.5 mm texels). A point
        // source's blurred image sums to 1 and has second moment σ² along each axis, within
        // 2% (the filters' variance is taken off; what is left is the box's discreteness).
        let (n, side) = (512, 64.0);
        let grid = square(n, side);
        let mut image = vec![Rgb::BLACK; n * n];
        let c = n / 2;
        image[c * n + c] = Rgb::WHITE;
        let pyramid = Pyramid::new(grid, image, 9.0);
        assert!(pyramid.grids.len() >= 3, "{}", pyramid.grids.len());
        let out = pyramid.blur(9.0);
        let (total, m2u, m2v) = crate::texture::blur::moments(&out, n, c, side / n as f64);
        assert!((total - 1.0).abs() < 1e-3, "{total}");
        assert!(
            (m2u / total / 9.0 - 1.0).abs() < 0.02 && (m2v / total / 9.0 - 1.0).abs() < 0.02,
            "{} {}",
            m2u / total,
            m2v / total
        );
    }

    #[test]
    fn the_coarse_blur_matches_the_fine_one() {
        // A smooth but uneven image: the pyramid's blur and the full-resolution one agree to
        // 1% of the image's range away from the borders (measured: 0.7%, at the disc's edge).
        let (n, side) = (256, 32.0);
        let grid = square(n, side);
        let image: Vec<Rgb> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32 / n as f32, (i / n) as f32 / n as f32);
                let v = if (x - 0.4).powi(2) + (y - 0.55).powi(2) < 0.04 {
                    1.0
                } else {
                    0.1
                };
                Rgb::splat(v)
            })
            .collect();
        let fine = blur_grid(&grid, &image, 4.0);
        let pyramid = Pyramid::new(grid, image, 4.0);
        let coarse = pyramid.blur(4.0);
        let mut worst = 0.0f32;
        for y in 64..192 {
            for x in 64..192 {
                worst = worst.max((fine[y * n + x].r - coarse[y * n + x].r).abs());
            }
        }
        assert!(worst < 0.01, "{worst}");
    }
}
