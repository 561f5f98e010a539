//! Bad textures through the `lucent` binary: a missing or unreadable image, a texture on a
//! mesh without UVs, a data map with the wrong channel count, an EXR with NaN texels, a PNG
//! header declaring more pixels than lucent reads, values outside the field's range and
//! references to nothing. Each is one line naming the file and the material, with a fix.

mod common;

use common::cli::{GOOD, assert_fails, render};
use std::path::Path;

/// The good scene of `common::cli` with its material `m` given by `material`, plus `textures`.
fn scene(material: &str, textures: &str) -> String {
    let white = "[materials.white]\ntype = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]";
    assert!(
        GOOD.contains(white),
        "test setup: the good scene's material changed"
    );
    GOOD.replace(white, &format!("{textures}\n[materials.m]\n{material}"))
        .replace("material = \"white\"", "material = \"m\"")
}

fn image_texture(file: &str) -> String {
    format!("[textures.t]\ntype = \"image\"\nfile = \"{file}\"\n")
}

const LAMBERT: &str = "type = \"lambert\"\nalbedo = \"t\"";
const ROUGH: &str = "type = \"conductor\"\nmetal = \"Au\"\nalpha = \"t\"";

fn write_png(path: &Path, width: u32, height: u32, color: png::ColorType, bytes: &[u8]) {
    let file = std::fs::File::create(path).unwrap();
    let mut e = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    e.set_color(color);
    e.set_depth(png::BitDepth::Eight);
    e.write_header().unwrap().write_image_data(bytes).unwrap();
}

#[test]
fn a_good_image_texture_renders() {
    let dir = tempfile::tempdir().unwrap();
    write_png(
        &dir.path().join("a.png"),
        2,
        1,
        png::ColorType::Rgb,
        &[200, 10, 10, 10, 200, 10],
    );
    let run = render(dir.path(), &scene(LAMBERT, &image_texture("a.png")));
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn a_missing_image_names_the_file_and_the_material() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, &image_texture("nope.png"))),
        &["nope.png", "material `m`", "texture `t`"],
    );
}

#[test]
fn an_unreadable_image_names_the_file_and_the_material() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("junk.png"), b"this is not a PNG at all").unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, &image_texture("junk.png"))),
        &["junk.png", "material `m`", "could not read it as a PNG"],
    );
    std::fs::write(dir.path().join("map.jpg"), b"\xff\xd8\xff").unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, &image_texture("map.jpg"))),
        &["map.jpg", "material `m`", ".png or .exr"],
    );
}

#[test]
fn a_texture_on_a_mesh_without_uvs_names_the_object() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let text = scene(
        LAMBERT,
        "[textures.t]\ntype = \"checkerboard\"\neven = 0.2\nodd = 0.8\n",
    )
    .replace(
        "shape = \"sphere\"\nsubdivisions = 1",
        "name = \"tri\"\nshape = \"mesh\"\nfile = \"tri.obj\"",
    );
    assert_fails(
        &render(dir.path(), &text),
        &["tri.obj", "object `tri`", "no texture coordinates"],
    );
}

#[test]
fn a_data_map_with_the_wrong_channel_count_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_png(
        &dir.path().join("rgb.png"),
        1,
        1,
        png::ColorType::Rgb,
        &[60, 60, 60],
    );
    assert_fails(
        &render(dir.path(), &scene(ROUGH, &image_texture("rgb.png"))),
        &["rgb.png", "material `m`", "one channel", "channel = \"r\""],
    );
    // Naming the channel reads it.
    let named = format!("{}channel = \"g\"\n", image_texture("rgb.png"));
    let run = render(dir.path(), &scene(ROUGH, &named));
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn an_exr_with_nan_texels_names_the_texel() {
    let dir = tempfile::tempdir().unwrap();
    let mut image = lucent::image::Image::new(3, 2);
    image
        .pixels
        .iter_mut()
        .for_each(|p| *p = lucent::Rgb::splat(0.5));
    image.pixels[4] = lucent::Rgb::new(0.5, f32::NAN, 0.5);
    lucent::image::write_outputs(&image, &dir.path().join("nan.exr"), None).unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, &image_texture("nan.exr"))),
        &["nan.exr", "material `m`", "texel (1, 1)", "NaN"],
    );
}

/// One PNG chunk: length, type, data, CRC-32 (ISO 3309, as PNG specifies).
fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut crc = 0xffff_ffffu32;
    for &b in kind.iter().chain(data) {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                0xedb8_8320 ^ (crc >> 1)
            } else {
                crc >> 1
            };
        }
    }
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    out.extend_from_slice(&(!crc).to_be_bytes());
    out
}

#[test]
fn a_png_declaring_too_many_pixels_is_refused_before_it_is_read() {
    // 100000 x 100000 RGB in a file of a few dozen bytes: refused from its header.
    let mut ihdr = 100_000u32.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    png.extend(chunk(b"IEND", &[]));
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("huge.png"), png).unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, &image_texture("huge.png"))),
        &["huge.png", "100000x100000", "downsample"],
    );
}

#[test]
fn texture_values_outside_the_fields_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let over =
        "[textures.t]\ntype = \"checkerboard\"\neven = [0.5, 0.5, 0.5]\nodd = [1.2, 0.5, 0.5]\n";
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, over)),
        &["materials.m.albedo", "texture `t`", "above 1"],
    );
    let translucent = "type = \"translucent\"\nreflectance = \"t\"\nmfp_mm = [1.0, 1.0, 1.0]";
    let too_bright =
        "[textures.t]\ntype = \"noise\"\nlow = [0.5, 0.5, 0.5]\nhigh = [1.05, 0.5, 0.5]\n";
    assert_fails(
        &render(dir.path(), &scene(translucent, too_bright)),
        &["materials.m.reflectance", "texture `t`"],
    );
}

#[test]
fn references_to_nothing_and_colours_for_numbers_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, "")),
        &["materials.m.albedo", "no texture is named `t`"],
    );
    let colours = "[textures.t]\ntype = \"checkerboard\"\neven = [0.1, 0.2, 0.3]\nodd = 0.5\n";
    assert_fails(
        &render(dir.path(), &scene(ROUGH, colours)),
        &["materials.m.alpha", "holds colours"],
    );
    let stray = "[textures.t]\ntype = \"constant\"\nvalue = 0.5\nfile = \"x.png\"\n";
    assert_fails(
        &render(dir.path(), &scene(LAMBERT, stray)),
        &["textures.t.file", "does not apply"],
    );
}
