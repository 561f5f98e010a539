//! Indexed triangle meshes and the generators for every mesh lucent ships.

use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::f32::consts::PI;

/// An indexed triangle mesh. `normals` and `uvs` are either empty or one per position.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Twice the area of triangle `i`; zero (or not finite) marks a degenerate triangle.
    pub fn double_area(&self, i: usize) -> f32 {
        let [a, b, c] = self.indices[i].map(|k| self.positions[k as usize]);
        (b - a).cross(c - a).length()
    }

    /// Removes triangles of zero area (or non-finite area); returns how many were removed.
    pub fn remove_degenerate_triangles(&mut self) -> usize {
        let before = self.indices.len();
        let keep: Vec<[u32; 3]> = (0..before)
            .filter(|&i| {
                let a = self.double_area(i);
                a.is_finite() && a > 0.0
            })
            .map(|i| self.indices[i])
            .collect();
        self.indices = keep;
        before - self.indices.len()
    }

    /// Removes triangles that repeat another's three vertex positions (in any order or
    /// winding) and returns how many. Real meshes carry duplicated faces; they add nothing to
    /// an image but cost every ray that meets them.
    pub fn remove_duplicate_triangles(&mut self) -> usize {
        let before = self.indices.len();
        let mut seen = std::collections::HashSet::with_capacity(before);
        let positions = &self.positions;
        self.indices.retain(|t| {
            let mut key = t.map(|k| positions[k as usize].to_array().map(f32::to_bits));
            key.sort_unstable();
            seen.insert(key)
        });
        before - self.indices.len()
    }

    /// The largest coordinate magnitude of any vertex, and that vertex.
    pub fn largest_coordinate(&self) -> Option<(f32, usize)> {
        self.positions
            .iter()
            .enumerate()
            .map(|(i, p)| (p.abs().max_element(), i))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Area-weighted vertex normals from the triangle winding (counter-clockwise is front).
    pub fn compute_smooth_normals(&mut self) {
        let mut normals = vec![Vec3::ZERO; self.positions.len()];
        for tri in &self.indices {
            let [a, b, c] = tri.map(|k| self.positions[k as usize]);
            // The unnormalized cross product weights each face by its area.
            let n = (b - a).cross(c - a);
            for &k in tri {
                normals[k as usize] += n;
            }
        }
        self.normals = normals.into_iter().map(|n| n.normalize_or_zero()).collect();
    }

    /// Unit icosphere (radius 1) with `subdivisions` levels of 4:1 splitting: 20·4^n triangles.
    /// Normals are the exact sphere normals; UVs are longitude/latitude, with the vertices on
    /// the seam and at the poles split so no triangle's UVs wrap (`split_uv_seam`).
    pub fn icosphere(subdivisions: u32) -> Mesh {
        let mut mesh = Mesh::icosphere_welded(subdivisions);
        mesh.split_uv_seam();
        mesh
    }

    /// Gives the longitude/latitude UVs of a sphere-derived mesh an atlas without wrapping:
    /// a triangle that spans the seam (u jumps by more than ½) gets copies of its vertices
    /// with u + 1 on the low side, and a pole vertex (where u is undefined) gets per triangle a
    /// copy with the mean u of the other two. Positions and normals are copied, so shading is
    /// unchanged; call it after normals are final.
    pub fn split_uv_seam(&mut self) {
        let mut copies: HashMap<(u32, u32), u32> = HashMap::new();
        let mut copy = |mesh: &mut Mesh, i: u32, uv: Vec2| -> u32 {
            *copies.entry((i, uv.x.to_bits())).or_insert_with(|| {
                mesh.positions.push(mesh.positions[i as usize]);
                if !mesh.normals.is_empty() {
                    mesh.normals.push(mesh.normals[i as usize]);
                }
                mesh.uvs.push(uv);
                (mesh.positions.len() - 1) as u32
            })
        };
        for t in 0..self.indices.len() {
            let tri = self.indices[t];
            let uv = tri.map(|i| self.uvs[i as usize]);
            let max_u = uv.iter().map(|v| v.x).fold(f32::MIN, f32::max);
            // On the axis, where longitude is undefined (the UV's v is off 0 or 1 by f32
            // rounding, so the position decides).
            let pos = tri.map(|i| self.positions[i as usize]);
            let on_axis = |k: usize| {
                let p = pos[k];
                Vec2::new(p.x, p.z).length() <= 1e-5 * p.length()
            };
            let mut new = tri;
            let mut u = uv.map(|v| v.x);
            if max_u - uv.iter().map(|v| v.x).fold(f32::MAX, f32::min) > 0.5 {
                for k in 0..3 {
                    if !on_axis(k) && uv[k].x < 0.5 {
                        u[k] = uv[k].x + 1.0;
                        new[k] = copy(self, tri[k], Vec2::new(u[k], uv[k].y));
                    }
                }
            }
            for k in 0..3 {
                if on_axis(k) {
                    let mean = 0.5 * (u[(k + 1) % 3] + u[(k + 2) % 3]);
                    new[k] = copy(self, tri[k], Vec2::new(mean, uv[k].y));
                }
            }
            self.indices[t] = new;
        }
    }

    /// The icosphere with one vertex per position (its UVs wrap at the seam).
    fn icosphere_welded(subdivisions: u32) -> Mesh {
        let t = (1.0 + 5.0f32.sqrt()) / 2.0;
        let mut positions: Vec<Vec3> = [
            [-1.0, t, 0.0],
            [1.0, t, 0.0],
            [-1.0, -t, 0.0],
            [1.0, -t, 0.0],
            [0.0, -1.0, t],
            [0.0, 1.0, t],
            [0.0, -1.0, -t],
            [0.0, 1.0, -t],
            [t, 0.0, -1.0],
            [t, 0.0, 1.0],
            [-t, 0.0, -1.0],
            [-t, 0.0, 1.0],
        ]
        .iter()
        .map(|p| Vec3::from_array(*p).normalize())
        .collect();
        let mut indices: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions {
            let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
            let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
                let key = (a.min(b), a.max(b));
                *midpoints.entry(key).or_insert_with(|| {
                    positions
                        .push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                    (positions.len() - 1) as u32
                })
            };
            let mut next = Vec::with_capacity(indices.len() * 4);
            for [a, b, c] in indices {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            indices = next;
        }
        let uvs = positions
            .iter()
            .map(|p| {
                Vec2::new(
                    0.5 + p.z.atan2(p.x) / (2.0 * PI),
                    p.y.clamp(-1.0, 1.0).acos() / PI,
                )
            })
            .collect();
        Mesh {
            normals: positions.clone(),
            positions,
            uvs,
            indices,
        }
    }

    /// Unit square [-0.5, 0.5]² in the xz plane, facing +y.
    pub fn quad() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(-0.5, 0.0, -0.5),
                Vec3::new(-0.5, 0.0, 0.5),
                Vec3::new(0.5, 0.0, 0.5),
                Vec3::new(0.5, 0.0, -0.5),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    /// Unit cube [-0.5, 0.5]³ with flat outward normals (four vertices per face).
    pub fn cuboid() -> Mesh {
        let mut mesh = Mesh::default();
        let faces = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        for n in faces {
            // u ⟂ n and v = n × u give u × v = n, so the winding faces outwards.
            let u = if n.x != 0.0 {
                Vec3::Y
            } else if n.y != 0.0 {
                Vec3::Z
            } else {
                Vec3::X
            };
            let v = n.cross(u);
            let base = mesh.positions.len() as u32;
            for (su, sv) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                mesh.positions.push(n * 0.5 + u * su + v * sv);
                mesh.normals.push(n);
                mesh.uvs.push(Vec2::new(su + 0.5, sv + 0.5));
            }
            mesh.indices
                .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
        }
        mesh
    }

    /// A head-like closed mesh: an egg-shaped skull (taller than wide, deeper at the back),
    /// with a nose, brow ridge and cheeks as smooth bumps facing +z. Stands in for a scanned
    /// head in the skin scene.
    pub fn head(subdivisions: u32) -> Mesh {
        let mut mesh = Mesh::icosphere_welded(subdivisions);
        let bump = |p: Vec3, centre: Vec3, width: f32, height: f32| {
            height * (-(p - centre).length_squared() / (width * width)).exp()
        };
        for p in &mut mesh.positions {
            let d = *p;
            // Egg: narrower at the chin, fuller at the crown and back.
            let mut q = Vec3::new(
                d.x * 0.78,
                d.y * (1.0 + 0.08 * d.y),
                d.z * (0.9 + 0.08 * (-d.z).max(0.0)),
            );
            q.x *= 1.0 - 0.18 * (-d.y).max(0.0);
            let r = bump(d, Vec3::new(0.0, 0.0, 1.0), 0.16, 0.22) // nose
                + bump(d, Vec3::new(0.0, 0.32, 0.95), 0.35, 0.05) // brow
                + bump(d, Vec3::new(0.35, -0.15, 0.9), 0.25, 0.04) // cheeks
                + bump(d, Vec3::new(-0.35, -0.15, 0.9), 0.25, 0.04)
                - bump(d, Vec3::new(0.3, 0.15, 0.95), 0.14, 0.05) // eye sockets
                - bump(d, Vec3::new(-0.3, 0.15, 0.95), 0.14, 0.05);
            *p = q * (1.0 + r);
        }
        mesh.compute_smooth_normals();
        mesh.split_uv_seam();
        mesh
    }

    /// A seated-figure-like closed mesh (a stand-in for the slides' buddha statuette): a broad
    /// base, a rounded body and a head, blended as one smooth surface by a radial profile of
    /// the height.
    pub fn figure(subdivisions: u32) -> Mesh {
        let mut mesh = Mesh::icosphere_welded(subdivisions);
        for p in &mut mesh.positions {
            let y = p.y; // −1 (base) to 1 (crown)
            let h = 1.5 * y;
            // Radius as a function of height: base, waist, shoulders, neck, head.
            let g = |c: f32, w: f32| (-(h - c) * (h - c) / (w * w)).exp();
            let radius = 0.62 * g(-1.2, 0.55)
                + 0.55 * g(-0.35, 0.5)
                + 0.38 * g(0.45, 0.35)
                + 0.33 * g(1.05, 0.32)
                + 0.12;
            let xz = glam::Vec2::new(p.x, p.z);
            let len = xz.length().max(1e-6);
            let r = radius * len;
            *p = Vec3::new(p.x / len * r, h, p.z / len * r * 0.85);
        }
        mesh.compute_smooth_normals();
        mesh.split_uv_seam();
        mesh
    }

    /// A smooth closed blob: an icosphere displaced along its normal by a few low-frequency
    /// waves. It stands in for a scanned figure in the bundled scenes.
    pub fn blob(subdivisions: u32) -> Mesh {
        let mut mesh = Mesh::icosphere_welded(subdivisions);
        for p in &mut mesh.positions {
            let d = 0.18 * (3.0 * p.x + 1.0).sin() * (2.0 * p.y).cos()
                + 0.12 * (4.0 * p.z + 2.0 * p.y).sin()
                + 0.06 * (7.0 * p.x * p.y).sin();
            *p *= 1.0 + d;
        }
        mesh.compute_smooth_normals();
        mesh.split_uv_seam();
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signed_volume(m: &Mesh) -> f32 {
        m.indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| m.positions[k as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn sphere_uvs_never_wrap_within_a_triangle() {
        // After the split, every triangle's UVs span less than a quarter turn and cover the
        // sphere's [0, 1] x [0, 1] chart once: their areas in UV sum to 1 less the poles'
        // wedges.
        for m in [Mesh::icosphere(4), Mesh::head(4), Mesh::blob(3)] {
            let mut area = 0.0f64;
            for t in &m.indices {
                let [a, b, c] = t.map(|i| m.uvs[i as usize]);
                let span = [a.x, b.x, c.x].iter().fold(f32::MIN, |x, &y| x.max(y))
                    - [a.x, b.x, c.x].iter().fold(f32::MAX, |x, &y| x.min(y));
                assert!(span < 0.25, "{a} {b} {c}");
                area += 0.5 * ((b - a).perp_dot(c - a)).abs() as f64;
            }
            // Each pole's triangle fan leaves at most the polar strip down to the first ring.
            let ring = |top: bool| {
                m.positions
                    .iter()
                    .zip(&m.uvs)
                    .filter(|(p, _)| Vec2::new(p.x, p.z).length() > 1e-5 * p.length())
                    .map(|(_, uv)| if top { uv.y } else { 1.0 - uv.y })
                    .fold(f32::MAX, f32::min) as f64
            };
            let strips = ring(true) + ring(false);
            assert!(
                area <= 1.0 + 1e-4 && area >= 1.0 - strips - 1e-3,
                "UV area {area}, strips {strips}"
            );
        }
    }

    #[test]
    fn icosphere_counts_and_volume() {
        let m = Mesh::icosphere(4);
        assert_eq!(m.triangle_count(), 20 * 4usize.pow(4));
        // Inscribed polyhedron: volume just under 4π/3, positive (outward winding).
        let v = signed_volume(&m);
        assert!(
            v > 0.99 * 4.0 * PI / 3.0 && v < 4.0 * PI / 3.0,
            "volume {v}"
        );
    }

    #[test]
    fn cuboid_is_closed_with_outward_winding() {
        let m = Mesh::cuboid();
        assert_eq!(m.triangle_count(), 12);
        assert!((signed_volume(&m) - 1.0).abs() < 1e-6);
        for t in &m.indices {
            let [a, b, c] = t.map(|k| m.positions[k as usize]);
            let n = (b - a).cross(c - a).normalize();
            assert!((n - m.normals[t[0] as usize]).length() < 1e-6);
        }
    }

    #[test]
    fn quad_faces_up_and_has_unit_area() {
        let m = Mesh::quad();
        let area: f32 = (0..2).map(|i| 0.5 * m.double_area(i)).sum();
        assert!((area - 1.0).abs() < 1e-6);
        let [a, b, c] = m.indices[0].map(|k| m.positions[k as usize]);
        assert!((b - a).cross(c - a).normalize().dot(Vec3::Y) > 0.999);
    }

    #[test]
    fn degenerate_triangles_are_removed() {
        let mut m = Mesh::quad();
        m.indices.push([0, 0, 1]);
        m.positions.push(Vec3::new(0.0, 0.0, -0.5)); // on the edge from vertex 0 to vertex 3
        m.indices.push([0, 4, 3]);
        let removed = m.remove_degenerate_triangles();
        assert_eq!(removed, 2);
        assert_eq!(m.triangle_count(), 2);
    }

    #[test]
    fn smooth_normals_of_blob_point_outwards() {
        let m = Mesh::blob(3);
        let outward = m
            .positions
            .iter()
            .zip(&m.normals)
            .filter(|(p, n)| p.dot(**n) > 0.0)
            .count();
        assert_eq!(outward, m.positions.len());
    }
}
