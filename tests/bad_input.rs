//! Bad input through the `lucent` binary: every case exits non-zero with one message that
//! names the file, the field or line, and a fix; nothing panics; no earlier output is touched.

mod common;

use common::cli::{GOOD, Run, assert_fails, lucent, render};
use std::path::{Path, PathBuf};

fn with(replace: &str, by: &str) -> String {
    assert!(
        GOOD.contains(replace),
        "test setup: `{replace}` not in the scene"
    );
    GOOD.replacen(replace, by, 1)
}

#[test]
fn good_scene_renders() {
    let dir = tempfile::tempdir().unwrap();
    let run = render(dir.path(), GOOD);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("0 NaN/Inf samples dropped"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout.contains("rays") && run.stdout.contains("Mrays/s"),
        "{}",
        run.stdout
    );
    assert!(dir.path().join("out.exr").is_file() && dir.path().join("out.png").is_file());
}

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &lucent(&["render", "nope.toml"], dir.path()),
        &["nope.toml", "does not exist"],
    );
}

#[test]
fn toml_syntax_error_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &with("fov_deg = 40.0", "fov_deg = = 40.0")),
        &["scene.toml", "line 6"],
    );
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &with("albedo = [", "albdo = [")),
        &["scene.toml", "line 11", "unknown field `albdo`", "albedo"],
    );
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &with("width = 8", "width = \"eight\"")),
        &["scene.toml", "line 8", "invalid type"],
    );
}

#[test]
fn unknown_material_type_lists_the_known_ones() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &with("type = \"lambert\"", "type = \"lamber\"")),
        &["scene.toml", "lamber", "lambert"],
    );
}

#[test]
fn unknown_material_name() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(
            dir.path(),
            &with("material = \"white\"", "material = \"chalk\""),
        ),
        &["scene.toml", "objects[0].material", "chalk", "white"],
    );
}

#[test]
fn missing_mesh_names_the_mesh_path() {
    let dir = tempfile::tempdir().unwrap();
    let scene = with(
        "shape = \"sphere\"\nsubdivisions = 1",
        "shape = \"mesh\"\nfile = \"meshes/gone.obj\"",
    );
    assert_fails(
        &render(dir.path(), &scene),
        &["meshes/gone.obj", "does not exist"],
    );
}

#[test]
fn nan_value_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(
            dir.path(),
            &with("albedo = [0.5, 0.5, 0.5]", "albedo = [0.5, nan, 0.5]"),
        ),
        &["scene.toml", "materials.white.albedo[1]", "finite"],
    );
}

#[test]
fn negative_value_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(
            dir.path(),
            &with("radiance = [1.0, 1.0, 1.0]", "radiance = [1.0, -2.0, 1.0]"),
        ),
        &["scene.toml", "lights[0].radiance[1]", "negative"],
    );
    assert_fails(
        &render(
            dir.path(),
            &with("albedo = [0.5, 0.5, 0.5]", "albedo = [1.5, 0.5, 0.5]"),
        ),
        &["materials.white.albedo[0]", "above 1"],
    );
}

#[test]
fn zero_size_film_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &with("width = 8", "width = 0")),
        &["scene.toml", "field `film`", "0x6"],
    );
    assert_fails(
        &render(dir.path(), &with("spp = 2", "spp = 0")),
        &["film.spp"],
    );
}

#[test]
fn bad_units_and_camera_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(
            dir.path(),
            &with("scale_mm_per_unit = 10.0", "scale_mm_per_unit = -1.0"),
        ),
        &["scale_mm_per_unit"],
    );
    assert_fails(
        &render(dir.path(), &GOOD.replace("scale_mm_per_unit = 10.0\n", "")),
        &["scale_mm_per_unit", "missing field"],
    );
    assert_fails(
        &render(dir.path(), &with("fov_deg = 40.0", "fov_deg = 180.0")),
        &["camera.fov_deg"],
    );
    assert_fails(
        &render(
            dir.path(),
            &with("target = [0.0, 0.0, 0.0]", "target = [0.0, 1.0, 4.0]"),
        ),
        &["camera.target"],
    );
}

fn mesh_scene(dir: &Path, obj: &str) -> Run {
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    render(
        dir,
        &with(
            "shape = \"sphere\"\nsubdivisions = 1",
            "shape = \"mesh\"\nfile = \"m.obj\"",
        ),
    )
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    // One good triangle, one with a repeated vertex, one with collinear vertices.
    let run = mesh_scene(
        dir.path(),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\nf 1 2 4\n",
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("2 degenerate and 0 duplicate triangles skipped"),
        "{}",
        run.stdout
    );
}

#[test]
fn mesh_with_no_faces_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &mesh_scene(dir.path(), "v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        &["m.obj", "no faces"],
    );
}

#[test]
fn mesh_of_only_degenerate_triangles_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &mesh_scene(dir.path(), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        &["m.obj", "degenerate"],
    );
}

#[test]
fn malformed_mesh_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &mesh_scene(dir.path(), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        &["m.obj"],
    );
    assert_fails(
        &mesh_scene(dir.path(), "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"),
        &["m.obj", "vertex 2"],
    );
}

#[test]
fn bad_environment_map_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = |name: &str| with("radiance = [1.0, 1.0, 1.0]", &format!("map = \"{name}\""));
    assert_fails(
        &render(dir.path(), &map("sky.exr")),
        &["sky.exr", "does not exist"],
    );
    std::fs::write(dir.path().join("junk.exr"), b"not an exr").unwrap();
    assert_fails(&render(dir.path(), &map("junk.exr")), &["junk.exr", "EXR"]);
    exr::prelude::write_rgb_file(dir.path().join("nan.exr"), 4, 2, |x, _| {
        (if x == 3 { f32::NAN } else { 1.0 }, 1.0, 1.0)
    })
    .unwrap();
    assert_fails(
        &render(dir.path(), &map("nan.exr")),
        &["nan.exr", "pixel (3, 0)"],
    );
}

#[test]
fn bad_command_line_values_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), GOOD).unwrap();
    assert_fails(
        &lucent(&["render", "scene.toml", "--spp", "0"], dir.path()),
        &["--spp"],
    );
    assert_fails(
        &lucent(&["render", "scene.toml", "--threads", "0"], dir.path()),
        &["--threads"],
    );
    assert_fails(
        &lucent(&["render", "scene.toml", "-o", "out.png"], dir.path()),
        &["out.png", ".exr"],
    );
    assert_fails(
        &lucent(
            &["render", "scene.toml", "-o", "nowhere/out.exr"],
            dir.path(),
        ),
        &["nowhere/out.exr", "folder"],
    );
}

#[test]
fn failed_render_keeps_the_earlier_output() {
    let dir = tempfile::tempdir().unwrap();
    let exr: PathBuf = dir.path().join("out.exr");
    std::fs::write(&exr, b"earlier").unwrap();
    std::fs::write(dir.path().join("out.png"), b"earlier png").unwrap();
    assert_fails(
        &render(dir.path(), &with("width = 8", "width = -8")),
        &["scene.toml"],
    );
    assert_eq!(std::fs::read(&exr).unwrap(), b"earlier");
    assert_eq!(
        std::fs::read(dir.path().join("out.png")).unwrap(),
        b"earlier png"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        3,
        "something was left behind"
    );
}
