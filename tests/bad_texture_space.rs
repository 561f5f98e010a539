//! Bad texture-space settings through the `lucent` binary: zero texel density, a density whose
//! atlas would not fit in memory, a mesh that neither its UVs nor lucent's charting can make an
//! atlas of, and methods that do not go with the material. Each is one line naming the
//! material (and object), with a fix; nothing is written.

mod common;

use common::cli::{GOOD, assert_fails, render};

/// The good scene with its sphere in a texture-space marble material given `extra` fields.
fn scene(extra: &str, object: &str) -> String {
    let white = "[materials.white]\ntype = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]";
    let sphere = "shape = \"sphere\"\nsubdivisions = 1\nmaterial = \"white\"";
    assert!(
        GOOD.contains(white) && GOOD.contains(sphere),
        "test setup: the good scene changed"
    );
    GOOD.replace(
        white,
        &format!(
            "[materials.m]\ntype = \"translucent\"\npreset = \"marble\"\nmodel = \"dipole\"\nmethod = \"texture-space\"\n{extra}"
        ),
    )
    .replace(sphere, object)
}

const SPHERE: &str = "name = \"ball\"\nshape = \"sphere\"\nsubdivisions = 2\nmaterial = \"m\"";

#[test]
fn a_texture_space_material_renders() {
    let dir = tempfile::tempdir().unwrap();
    let run = render(
        dir.path(),
        &scene("texels_per_mm = 0.5\nirradiance_samples = 2", SPHERE),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.contains("texture-space built"), "{}", run.stdout);
    assert!(dir.path().join("out.exr").exists());
}

#[test]
fn zero_texel_density_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = render(dir.path(), &scene("texels_per_mm = 0.0", SPHERE));
    assert_fails(&run, &["materials.m.texels_per_mm", "greater than zero"]);
    assert!(!dir.path().join("out.exr").exists());
}

#[test]
fn an_atlas_larger_than_memory_allows_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = render(dir.path(), &scene("texels_per_mm = 2000.0", SPHERE));
    assert_fails(
        &run,
        &["object `ball`", "materials.m", "GB", "lower texels_per_mm"],
    );
}

#[test]
fn zero_irradiance_samples_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = render(dir.path(), &scene("irradiance_samples = 0", SPHERE));
    assert_fails(&run, &["materials.m.irradiance_samples"]);
}

#[test]
fn a_mesh_that_folds_under_any_chart_is_refused() {
    // Two triangles sharing an edge, the second folded back over the first with its winding
    // reversed, so both face +z: no UVs, and every planar chart of them overlaps itself.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("fold.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.2 0.5 0.05\nf 1 2 3\nf 2 3 4\n",
    )
    .unwrap();
    let object = "name = \"fold\"\nshape = \"mesh\"\nfile = \"fold.obj\"\nmaterial = \"m\"";
    let run = render(dir.path(), &scene("", object));
    assert_fails(&run, &["object `fold`", "not a valid atlas", "UV atlas"]);
}

#[test]
fn methods_that_do_not_go_with_the_material_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, field) in [
        ("thickness_mm = 2.0", "materials.m.thickness_mm"),
        ("single_scattering = true", "materials.m.single_scattering"),
    ] {
        let run = render(dir.path(), &scene(extra, SPHERE));
        assert_fails(&run, &[field, "texture-space"]);
    }
    let walk = scene("", SPHERE).replace("model = \"dipole\"", "model = \"random-walk\"");
    assert_fails(
        &render(dir.path(), &walk),
        &["materials.m.model", "random walk"],
    );
    let textured = scene("", SPHERE)
        .replace("preset = \"marble\"", "reflectance = \"t\"\nmfp_mm = [2.0, 1.0, 0.5]")
        .replace("[materials.m]", "[textures.t]\ntype = \"checkerboard\"\neven = [0.5, 0.5, 0.5]\nodd = [0.3, 0.3, 0.3]\n[materials.m]");
    assert_fails(
        &render(dir.path(), &textured),
        &["materials.m", "texture-space"],
    );
}
