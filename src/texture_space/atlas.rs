//! The atlas of one object for the texture-space methods: the mesh's own UVs when they are
//! valid, lucent's charts otherwise, at the density the material asks (`super::build`).

use super::Settings;
use crate::scene::Scene;
use crate::texture::atlas::Atlas;
use glam::{Vec2, Vec3};

/// Triangles of `object` with what the atlas reads: unindexed positions (scene units),
/// normals and mesh UVs.
pub(super) struct ObjectMesh {
    pub(super) triangles: Vec<u32>,
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) uvs: Vec<Vec2>,
    pub(super) indices: Vec<[u32; 3]>,
}

pub(super) fn object_mesh(scene: &Scene, object: u32) -> ObjectMesh {
    let g = &scene.geometry;
    let triangles: Vec<u32> = (0..g.shading.len() as u32)
        .filter(|&t| g.shading[t as usize].object == object)
        .collect();
    let mut m = ObjectMesh {
        positions: Vec::with_capacity(3 * triangles.len()),
        normals: Vec::with_capacity(3 * triangles.len()),
        uvs: Vec::with_capacity(3 * triangles.len()),
        indices: Vec::with_capacity(triangles.len()),
        triangles,
    };
    for (k, &t) in m.triangles.iter().enumerate() {
        let s = &g.shading[t as usize];
        m.positions.extend(s.p);
        m.normals.extend(s.n);
        m.uvs.extend(s.uv);
        let b = 3 * k as u32;
        m.indices.push([b, b + 1, b + 2]);
    }
    m
}

/// Area-weighted mean of |∂P/∂u| and |∂P/∂v| in mm, and the total UV area.
pub(super) fn uv_measure(m: &ObjectMesh, mm_per_unit: f64) -> ([f64; 2], f64) {
    let (mut du, mut dv, mut area, mut uv_area) = (0.0, 0.0, 0.0, 0.0);
    for tri in &m.indices {
        let [a, b, c] = tri.map(|i| i as usize);
        let (e1, e2) = (
            m.positions[b] - m.positions[a],
            m.positions[c] - m.positions[a],
        );
        let (d1, d2) = (m.uvs[b] - m.uvs[a], m.uvs[c] - m.uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        let a3 = 0.5 * e1.cross(e2).length() as f64;
        uv_area += 0.5 * det.abs() as f64;
        if det.abs() < 1e-12 {
            continue;
        }
        let dpdu = (e1 * d2.y - e2 * d1.y) / det;
        let dpdv = (e2 * d1.x - e1 * d2.x) / det;
        du += a3 * dpdu.length() as f64;
        dv += a3 * dpdv.length() as f64;
        area += a3;
    }
    if area > 0.0 {
        ([du / area * mm_per_unit, dv / area * mm_per_unit], uv_area)
    } else {
        ([0.0; 2], uv_area)
    }
}

/// The atlas size for `density` texels per mm (the default capped at
/// [`super::DEFAULT_MAX_TEXELS`]); an error if it exceeds the memory bound.
pub(super) fn atlas_size(
    mean_mm: [f64; 2],
    settings: &Settings,
) -> Result<(usize, usize, f64), Failure> {
    let (mut w, mut h) = (mean_mm[0], mean_mm[1]);
    let density = match settings.texels_per_mm {
        Some(d) => d,
        None => {
            let d = super::DEFAULT_TEXELS_PER_MM;
            let texels = w * h * d * d;
            d * (super::DEFAULT_MAX_TEXELS as f64 / texels).sqrt().min(1.0)
        }
    };
    w *= density;
    h *= density;
    let bytes = w * h * super::BYTES_PER_TEXEL as f64;
    if !(bytes <= super::MAX_BYTES as f64) || w > 65536.0 || h > 65536.0 {
        return Err(Failure {
            problem: format!(
                "texels_per_mm = {density} makes a {w:.0}×{h:.0} atlas ({:.1} GB while it is made), more than the {} GB a texture-space object may take",
                bytes / 1e9,
                super::MAX_BYTES >> 30
            ),
            fix: "lower texels_per_mm (4 is the default; the profile's width sets what it needs)",
        });
    }
    Ok((
        (w.ceil() as usize).max(8),
        (h.ceil() as usize).max(8),
        density,
    ))
}

/// Why an object's textures cannot be made, and what to do.
#[derive(Debug)]
pub struct Failure {
    pub problem: String,
    pub fix: &'static str,
}

/// One object's atlas and how its texels map back to the scene's triangles.
pub(super) struct ObjectAtlas {
    pub(super) atlas: Atlas,
    /// The scene's triangle of each of the atlas's (texel samples name the k-th).
    pub(super) triangles: Vec<u32>,
    /// lucent's own UVs per triangle − `first_triangle`, when it charted the mesh.
    pub(super) own_uvs: Option<Vec<[Vec2; 3]>>,
    pub(super) first_triangle: u32,
    pub(super) charts: Option<usize>,
    /// Texels per mm it was made at.
    pub(super) density: f64,
}

/// The atlas of `object`: its mesh's UVs if they rasterize without overlap, else lucent's
/// charts (`crate::texture::unwrap`), else an error.
pub(super) fn object_atlas(
    scene: &Scene,
    object: u32,
    settings: &Settings,
) -> Result<ObjectAtlas, Failure> {
    let mm = scene.scale_mm_per_unit;
    let mut mesh = object_mesh(scene, object);
    if mesh.triangles.is_empty() {
        return Err(Failure {
            problem: "the object has no triangles".into(),
            fix: "give the object a mesh with triangles",
        });
    }
    let first_triangle = mesh.triangles[0];
    let (mut mean_mm, uv_area) = uv_measure(&mesh, mm);
    let mut own_uvs = None;
    let mut density = 0.0;
    let mut charts = None;
    let mut atlas = None;
    let rasterize = |mesh: &ObjectMesh, mean_mm: [f64; 2]| -> Result<(Atlas, f64), Failure> {
        let (w, h, d) = atlas_size(mean_mm, settings)?;
        let a = Atlas::rasterize(
            &mesh.positions,
            &mesh.normals,
            &mesh.uvs,
            &mesh.indices,
            (w, h),
            mm,
        );
        Ok((a, d))
    };
    if uv_area > 1e-8 && mean_mm[0] > 0.0 {
        let (a, d) = rasterize(&mesh, mean_mm)?;
        density = d;
        if a.overlapping == 0 {
            atlas = Some(a);
        }
    }
    let atlas = match atlas {
        Some(a) => a,
        None => {
            // The mesh's UVs are missing or overlap: chart it here.
            let (uvs, n) = crate::texture::unwrap::unwrap(&mesh.positions, &mesh.indices, 0.004);
            mesh.uvs = uvs.iter().flatten().copied().collect();
            mean_mm = uv_measure(&mesh, mm).0;
            let (a, d) = rasterize(&mesh, mean_mm)?;
            density = d;
            if a.overlapping > 0 {
                return Err(Failure {
                    problem: format!(
                        "its UVs are not a valid atlas and lucent's own charting folds ({} texels claimed twice)",
                        a.overlapping
                    ),
                    fix: "give the mesh a UV atlas without overlaps (Blender's Smart UV Project, or xatlas), or use method = \"probe\"",
                });
            }
            let last = *mesh.triangles.last().unwrap();
            let mut table = vec![[Vec2::ZERO; 3]; (last - first_triangle + 1) as usize];
            for (k, &t) in mesh.triangles.iter().enumerate() {
                table[(t - first_triangle) as usize] = uvs[k];
            }
            own_uvs = Some(table);
            charts = Some(n);
            a
        }
    };
    Ok(ObjectAtlas {
        atlas,
        triangles: mesh.triangles,
        own_uvs,
        first_triangle,
        charts,
        density,
    })
}
