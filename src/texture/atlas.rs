//! A mesh rasterized into its UV square: which surface point each texel centre stands for, how
//! many millimetres a texel step spans there (the stretch maps of d'Eon, Luebke & Enderton
//! 2007, section 14.4.3, computed here exactly from each triangle's Jacobian instead of by
//! screen-space derivatives), and whether the UVs form a valid atlas (no texel claimed twice).
//! Texel (x, y) has its centre at UV ((x + ½)/w, 1 − (y + ½)/h), as [`super::ImageMap`] reads.

use glam::{Vec2, Vec3};

/// The surface point a texel centre maps to.
#[derive(Clone, Copy, Debug)]
pub struct TexelSample {
    pub triangle: u32,
    pub p: Vec3,
    /// Interpolated shading normal (unit).
    pub n: Vec3,
    /// Millimetres on the surface per texel step in u and in v.
    pub stretch_mm: [f32; 2],
    /// Barycentrics of the triangle's second and third vertices.
    pub bary: [f32; 2],
}

#[derive(Clone, Debug)]
pub struct Atlas {
    pub width: usize,
    pub height: usize,
    /// Row-major, top row first; None where no triangle covers the texel centre (gutters).
    pub texels: Vec<Option<TexelSample>>,
    /// Texel centres inside more than one triangle: zero for a valid atlas.
    pub overlapping: usize,
    /// Whether the atlas repeats in u and in v: UVs beyond [0, 1] there (the sphere-derived
    /// meshes' seam triangles reach u = 1.16) wrap around, as a repeating texture reads them,
    /// and so do the blurs, so light crosses such a seam as it crosses the surface.
    pub wrap: [bool; 2],
}

impl Atlas {
    /// Rasterizes triangles `indices` of `positions`/`normals`/`uvs` (scene units, with
    /// `mm_per_unit`) into a `width` × `height` atlas. Triangles degenerate in UV are skipped.
    pub fn rasterize(
        positions: &[Vec3],
        normals: &[Vec3],
        uvs: &[Vec2],
        indices: &[[u32; 3]],
        (width, height): (usize, usize),
        mm_per_unit: f64,
    ) -> Atlas {
        let mut texels: Vec<Option<TexelSample>> = vec![None; width * height];
        let mut overlapping = 0;
        let beyond = |f: fn(&Vec2) -> f32| {
            indices
                .iter()
                .flatten()
                .any(|&i| !(-1e-4..=1.0 + 1e-4).contains(&f(&uvs[i as usize])))
        };
        let wrap = [beyond(|uv| uv.x), beyond(|uv| uv.y)];
        for (t, tri) in indices.iter().enumerate() {
            let [a, b, c] = tri.map(|i| i as usize);
            // Texel coordinates of the vertices: x = u·w − ½, y = (1 − v)·h − ½.
            let to_texel = |uv: Vec2| {
                Vec2::new(
                    uv.x * width as f32 - 0.5,
                    (1.0 - uv.y) * height as f32 - 0.5,
                )
            };
            let (ta, tb, tc) = (to_texel(uvs[a]), to_texel(uvs[b]), to_texel(uvs[c]));
            let area = (tb - ta).perp_dot(tc - ta);
            if area.abs() < 1e-12 {
                continue;
            }
            // ∂P/∂u and ∂P/∂v from the triangle's edges in 3D and in UV.
            let (e1, e2) = (positions[b] - positions[a], positions[c] - positions[a]);
            let (d1, d2) = (uvs[b] - uvs[a], uvs[c] - uvs[a]);
            let det = d1.x * d2.y - d2.x * d1.y;
            let dpdu = (e1 * d2.y - e2 * d1.y) / det;
            let dpdv = (e2 * d1.x - e1 * d2.x) / det;
            let stretch_mm = [
                (dpdu.length() as f64 * mm_per_unit / width as f64) as f32,
                (dpdv.length() as f64 * mm_per_unit / height as f64) as f32,
            ];
            let (mut lo, mut hi) = (ta.min(tb).min(tc).ceil(), ta.max(tb).max(tc).floor());
            let size = Vec2::new(width as f32, height as f32);
            for k in 0..2 {
                if !wrap[k] {
                    lo[k] = lo[k].max(0.0);
                    hi[k] = hi[k].min(size[k] - 1.0);
                }
            }
            if lo.x > hi.x || lo.y > hi.y {
                continue;
            }
            for y in lo.y as i64..=hi.y as i64 {
                for x in lo.x as i64..=hi.x as i64 {
                    let q = Vec2::new(x as f32, y as f32);
                    // Barycentrics by edge functions; a texel centre on a shared edge belongs
                    // to the triangle whose inside it is by the top-left rule's tolerance.
                    let w_b = (q - ta).perp_dot(tc - ta) / area;
                    let w_c = (tb - ta).perp_dot(q - ta) / area;
                    let w_a = 1.0 - w_b - w_c;
                    let eps = -1e-6;
                    if w_a < eps || w_b < eps || w_c < eps {
                        continue;
                    }
                    let (xi, yi) = (
                        x.rem_euclid(width as i64) as usize,
                        y.rem_euclid(height as i64) as usize,
                    );
                    let slot = &mut texels[yi * width + xi];
                    if slot.is_some() {
                        // A centre exactly on a shared edge is inside both: not an overlap.
                        if w_a.min(w_b).min(w_c) > 1e-4 {
                            overlapping += 1;
                        }
                        continue;
                    }
                    let p = positions[a] * w_a + positions[b] * w_b + positions[c] * w_c;
                    let n = (normals[a] * w_a + normals[b] * w_b + normals[c] * w_c)
                        .normalize_or_zero();
                    *slot = Some(TexelSample {
                        triangle: t as u32,
                        p,
                        n,
                        stretch_mm,
                        bary: [w_b, w_c],
                    });
                }
            }
        }
        Atlas {
            width,
            height,
            texels,
            overlapping,
            wrap,
        }
    }

    /// The unit quad scaled to `side_mm` as an `n` × `n` atlas (stretch side/n both ways): the
    /// blur tests' domain.
    #[cfg(test)]
    pub fn square(n: usize, side_mm: f64) -> Atlas {
        let m = crate::geometry::Mesh::quad();
        Atlas::rasterize(
            &m.positions,
            &m.normals,
            &m.uvs,
            &m.indices,
            (n, n),
            side_mm,
        )
    }

    pub fn covered(&self) -> usize {
        self.texels.iter().filter(|t| t.is_some()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Mesh;

    fn atlas_of(m: &Mesh, size: (usize, usize), mm: f64) -> Atlas {
        Atlas::rasterize(&m.positions, &m.normals, &m.uvs, &m.indices, size, mm)
    }

    #[test]
    fn a_quad_covers_every_texel_with_its_exact_stretch() {
        let mut m = Mesh::quad();
        for p in &mut m.positions {
            *p *= 3.0; // 3 units a side
        }
        let a = atlas_of(&m, (64, 32), 10.0);
        assert_eq!(a.covered(), 64 * 32);
        assert_eq!(a.overlapping, 0);
        for t in a.texels.iter().flatten() {
            assert!(
                (t.stretch_mm[0] - 30.0 / 64.0).abs() < 1e-5,
                "{:?}",
                t.stretch_mm
            );
            assert!(
                (t.stretch_mm[1] - 30.0 / 32.0).abs() < 1e-5,
                "{:?}",
                t.stretch_mm
            );
        }
    }

    #[test]
    fn a_sphere_has_a_valid_atlas_and_its_analytic_stretch() {
        // Longitude/latitude: a step in u spans 2πR·sin θ / w, in v πR / h (θ = π·v from the
        // top). A facet's Jacobian is constant while sin θ varies across it by δ·cot θ: 6%
        // for facets of δ = 2° (subdivision 5) where sin θ ≥ ½, the band checked.
        let m = Mesh::icosphere(5);
        let (w, h, radius_mm) = (256usize, 128usize, 20.0f64);
        let a = atlas_of(&m, (w, h), radius_mm);
        assert_eq!(
            a.overlapping, 0,
            "the seam and poles are split, so no texel is claimed twice"
        );
        // Only the polar fans' wedges are uncovered.
        assert!(
            a.covered() as f64 > 0.97 * (w * h) as f64,
            "{}",
            a.covered()
        );
        let mut checked = 0;
        for (i, t) in a.texels.iter().enumerate() {
            let Some(t) = t else { continue };
            let v = 1.0 - ((i / w) as f64 + 0.5) / h as f64;
            let theta = std::f64::consts::PI * (1.0 - v);
            if theta.sin() < 0.5 {
                continue;
            }
            let su = 2.0 * std::f64::consts::PI * radius_mm * theta.sin() / w as f64;
            let sv = std::f64::consts::PI * radius_mm / h as f64;
            assert!(
                (t.stretch_mm[0] as f64 / su - 1.0).abs() < 0.06,
                "u at θ {theta}: {} vs {su}",
                t.stretch_mm[0]
            );
            assert!(
                (t.stretch_mm[1] as f64 / sv - 1.0).abs() < 0.06,
                "v at θ {theta}: {} vs {sv}",
                t.stretch_mm[1]
            );
            assert!((t.p.length() - 1.0).abs() < 2e-3 && t.n.dot(t.p.normalize()) > 0.999);
            checked += 1;
        }
        assert!(checked > w * h / 2);
    }

    #[test]
    fn overlapping_uvs_are_detected() {
        let mut m = Mesh::quad();
        let extra: Vec<[u32; 3]> = m.indices.clone();
        m.indices.extend(extra);
        let a = atlas_of(&m, (16, 16), 1.0);
        assert!(a.overlapping > 200, "{}", a.overlapping);
    }
}
