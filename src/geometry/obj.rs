//! Wavefront OBJ: reading user meshes with tobj, and writing the meshes lucent generates.

use super::Mesh;
use crate::error::{Error, Result};
use glam::{Vec2, Vec3};
use std::io::Write;
use std::path::Path;

/// Loads every model of an OBJ file into one triangulated mesh. Normals and UVs are kept when
/// the file has them for every vertex; otherwise smooth normals are computed from the winding.
/// Degenerate triangles are *not* removed here; the scene loader removes and counts them.
pub fn load_obj(path: &Path) -> Result<Mesh> {
    crate::error::check_input_file(path, "mesh file")?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| {
        Error::input(
            path,
            "OBJ contents",
            format!("tobj could not read it: {e}"),
            "re-export the mesh as a triangle or polygon OBJ",
        )
    })?;
    let mut mesh = Mesh::default();
    let mut all_have_normals = true;
    let mut all_have_uvs = true;
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let n_vertices = m.positions.len() / 3;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        all_have_normals &= m.normals.len() == m.positions.len();
        all_have_uvs &= m.texcoords.len() / 2 == n_vertices;
        if all_have_normals {
            mesh.normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero()),
            );
        }
        if all_have_uvs {
            mesh.uvs
                .extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        }
        for tri in m.indices.chunks_exact(3) {
            let idx = [tri[0], tri[1], tri[2]];
            if let Some(&bad) = idx.iter().find(|&&i| i as usize >= n_vertices) {
                return Err(Error::input(
                    path,
                    format!("object `{}`", model.name),
                    format!(
                        "a face refers to vertex {} but the object has {n_vertices}",
                        bad + 1
                    ),
                    "repair the mesh so every face index names an existing vertex",
                ));
            }
            mesh.indices.push(idx.map(|i| i + base));
        }
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::input(
            path,
            format!("vertex {}", i + 1),
            "the position is NaN or infinite",
            "repair or re-export the mesh with finite coordinates",
        ));
    }
    if mesh.indices.is_empty() {
        return Err(Error::input(
            path,
            "faces",
            "the mesh has no faces",
            "export the mesh with its faces (f lines), not only vertices",
        ));
    }
    // A normal that is missing, zero or NaN anywhere makes the per-vertex set unusable.
    let normals_usable = all_have_normals
        && mesh.normals.len() == mesh.positions.len()
        && mesh
            .normals
            .iter()
            .all(|n| n.is_finite() && *n != Vec3::ZERO);
    if !normals_usable {
        mesh.compute_smooth_normals();
    }
    if !all_have_uvs || mesh.uvs.len() != mesh.positions.len() {
        mesh.uvs.clear();
    }
    Ok(mesh)
}

/// Writes a mesh as OBJ with positions, normals and UVs where present (1-based indices).
pub fn write_obj(mesh: &Mesh, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "# written by lucent {}", env!("CARGO_PKG_VERSION"))?;
    for p in &mesh.positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for n in &mesh.normals {
        writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    for t in &mesh.uvs {
        writeln!(out, "vt {} {}", t.x, t.y)?;
    }
    let (has_n, has_t) = (!mesh.normals.is_empty(), !mesh.uvs.is_empty());
    for tri in &mesh.indices {
        write!(out, "f")?;
        for &i in tri {
            let k = i + 1;
            match (has_t, has_n) {
                (true, true) => write!(out, " {k}/{k}/{k}")?,
                (false, true) => write!(out, " {k}//{k}")?,
                (true, false) => write!(out, " {k}/{k}")?,
                (false, false) => write!(out, " {k}")?,
            }
        }
        writeln!(out)?;
    }
    Ok(())
}
