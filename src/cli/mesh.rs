//! `lucent mesh`: writes a generated mesh as OBJ.

use super::out;
use clap::{Args, ValueEnum};
use lucent::geometry::{Mesh, obj::write_obj};
use lucent::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, ValueEnum)]
pub enum MeshKind {
    Sphere,
    Blob,
    Head,
    Figure,
    Box,
    Quad,
}

#[derive(Args)]
pub struct MeshArgs {
    kind: MeshKind,
    /// Icosphere subdivision level for sphere and blob: 20·4ⁿ triangles.
    #[arg(long, default_value_t = 5)]
    subdivisions: u32,
    #[arg(short, long)]
    output: PathBuf,
}

pub fn run(a: MeshArgs) -> Result<()> {
    if a.subdivisions > 9 {
        return Err(Error::input(
            Path::new("command line"),
            "--subdivisions",
            "more than 9 levels is over 5 million triangles",
            "use at most 9",
        ));
    }
    let mesh = match a.kind {
        MeshKind::Sphere => Mesh::icosphere(a.subdivisions),
        MeshKind::Blob => Mesh::blob(a.subdivisions),
        MeshKind::Head => Mesh::head(a.subdivisions),
        MeshKind::Figure => Mesh::figure(a.subdivisions),
        MeshKind::Box => Mesh::cuboid(),
        MeshKind::Quad => Mesh::quad(),
    };
    let mut text = Vec::new();
    write_obj(&mesh, &mut text).map_err(|e| Error::io(&a.output, "could not encode", e))?;
    lucent::output::write_bytes_atomic(&a.output, &text)?;
    out!(
        "lucent: wrote {} ({} triangles)",
        a.output.display(),
        mesh.triangle_count()
    );
    Ok(())
}
