//! A UV atlas for meshes that have none (or whose UVs overlap): charts grown over
//! edge-adjacent triangles whose normals stay within 45° of the chart's first triangle,
//! each projected onto the plane across its mean normal (a height field over it, so the
//! projection is one-to-one unless the chart folds, which the rasterizer's overlap count
//! catches), packed by rows with gutters, at one scale for all charts so that texel density
//! is the same everywhere.
//!
//! xatlas is the field's standard unwrapper, but its one Rust binding (xatlas-rs 0.1.3) was
//! last published in 2019 against bindgen 0.49; lucent therefore unwraps the shapes it needs
//! (flat-faced boxes and planar or gently curved parts) itself, and asks for a UV atlas made
//! elsewhere for anything this cannot chart.

use glam::{Vec2, Vec3};
use std::collections::HashMap;

/// Charts' normals stay within this angle of their seed triangle's normal.
const CHART_COS: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// Per triangle, its three vertices' UVs in [0, 1]², with at least `gutter` (a fraction of the
/// atlas side) between charts; and the number of charts.
pub fn unwrap(positions: &[Vec3], indices: &[[u32; 3]], gutter: f32) -> (Vec<[Vec2; 3]>, usize) {
    let normal = |t: usize| {
        let [a, b, c] = indices[t].map(|i| positions[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    };
    // Edge adjacency by vertex positions (meshes repeat vertices along seams).
    let key = |p: Vec3| (p.x.to_bits(), p.y.to_bits(), p.z.to_bits());
    let mut edges: HashMap<((u32, u32, u32), (u32, u32, u32)), Vec<usize>> = HashMap::new();
    for (t, tri) in indices.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (
                key(positions[tri[e] as usize]),
                key(positions[tri[(e + 1) % 3] as usize]),
            );
            edges.entry((a.min(b), a.max(b))).or_default().push(t);
        }
    }
    let mut chart_of = vec![usize::MAX; indices.len()];
    let mut charts: Vec<Vec<usize>> = Vec::new();
    for seed in 0..indices.len() {
        if chart_of[seed] != usize::MAX {
            continue;
        }
        let id = charts.len();
        let n_seed = normal(seed);
        let mut members = vec![seed];
        chart_of[seed] = id;
        let mut i = 0;
        while i < members.len() {
            let t = members[i];
            i += 1;
            let tri = indices[t];
            for e in 0..3 {
                let (a, b) = (
                    key(positions[tri[e] as usize]),
                    key(positions[tri[(e + 1) % 3] as usize]),
                );
                for &u in &edges[&(a.min(b), a.max(b))] {
                    if chart_of[u] == usize::MAX && normal(u).dot(n_seed) > CHART_COS {
                        chart_of[u] = id;
                        members.push(u);
                    }
                }
            }
        }
        charts.push(members);
    }
    // Project each chart onto the plane across its area-weighted mean normal.
    let mut projected: Vec<Vec<[Vec2; 3]>> = Vec::with_capacity(charts.len());
    let mut boxes = Vec::with_capacity(charts.len());
    for members in &charts {
        let mean = members
            .iter()
            .map(|&t| {
                let [a, b, c] = indices[t].map(|i| positions[i as usize]);
                (b - a).cross(c - a)
            })
            .sum::<Vec3>()
            .normalize_or_zero();
        let frame =
            crate::math::Frame::from_normal(if mean == Vec3::ZERO { Vec3::Z } else { mean });
        let tris: Vec<[Vec2; 3]> = members
            .iter()
            .map(|&t| {
                indices[t].map(|i| {
                    let l = frame.to_local(positions[i as usize]);
                    Vec2::new(l.x, l.y)
                })
            })
            .collect();
        let (lo, hi) = tris.iter().flatten().fold(
            (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        projected.push(tris.iter().map(|t| t.map(|p| p - lo)).collect());
        boxes.push(hi - lo);
    }
    // Shelf packing, tallest first, into a square of side `side` (scene units) grown until
    // every chart fits; `gutter` of the side separates charts and the border.
    let area: f32 = boxes.iter().map(|b| b.x * b.y).sum();
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    order.sort_by(|&a, &b| boxes[b].y.total_cmp(&boxes[a].y));
    let mut side = area.sqrt().max(1e-6);
    let offsets = loop {
        let g = gutter * side;
        let mut offsets = vec![Vec2::ZERO; boxes.len()];
        let (mut x, mut y, mut row) = (g, g, 0.0f32);
        let mut fits = true;
        for &c in &order {
            let b = boxes[c];
            if x + b.x + g > side {
                x = g;
                y += row + g;
                row = 0.0;
            }
            if x + b.x + g > side || y + b.y + g > side {
                fits = false;
                break;
            }
            offsets[c] = Vec2::new(x, y);
            x += b.x + g;
            row = row.max(b.y);
        }
        if fits {
            break offsets;
        }
        side *= 1.05;
    };
    let mut uvs = vec![[Vec2::ZERO; 3]; indices.len()];
    for (c, members) in charts.iter().enumerate() {
        for (k, &t) in members.iter().enumerate() {
            uvs[t] = projected[c][k].map(|p| {
                let q = (p + offsets[c]) / side;
                Vec2::new(q.x, 1.0 - q.y)
            });
        }
    }
    (uvs, charts.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Mesh;

    #[test]
    fn a_box_unwraps_into_six_charts_that_rasterize_without_overlap() {
        let mut m = Mesh::cuboid();
        for p in &mut m.positions {
            *p *= Vec3::new(4.0, 3.0, 0.1);
        }
        let (uvs, charts) = unwrap(&m.positions, &m.indices, 0.01);
        assert_eq!(charts, 6);
        // As an unindexed mesh with its own UVs, rasterized: no texel twice, and the area in
        // UV of each triangle is its area in 3D over side² (one scale for every chart).
        let positions: Vec<Vec3> = m
            .indices
            .iter()
            .flat_map(|t| t.map(|i| m.positions[i as usize]))
            .collect();
        let flat_uvs: Vec<Vec2> = uvs.iter().flatten().copied().collect();
        let indices: Vec<[u32; 3]> = (0..m.indices.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        let normals = vec![Vec3::Z; positions.len()];
        let atlas = crate::texture::atlas::Atlas::rasterize(
            &positions,
            &normals,
            &flat_uvs,
            &indices,
            (256, 256),
            1.0,
        );
        assert_eq!(atlas.overlapping, 0);
        let ratio: Vec<f32> = indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                let [p, q, r] = t.map(|i| flat_uvs[i as usize]);
                (q - p).perp_dot(r - p).abs() / (b - a).cross(c - a).length()
            })
            .collect();
        for r in &ratio {
            assert!((r / ratio[0] - 1.0).abs() < 1e-3, "{ratio:?}");
        }
        // The big faces (4 × 3) fill most of the square.
        let covered = atlas.covered() as f32 / (256.0 * 256.0);
        assert!(covered > 0.5, "{covered}");
    }
}
