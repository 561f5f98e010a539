//! Every surface model is usable from a scene file, and its parameters are checked.

mod common;

use common::scene_from;
use lucent::bsdf::Bsdf;

const HEAD: &str = r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_deg = 30.0
[film]
width = 8
height = 8
spp = 1
[[lights]]
type = "point"
position = [0.0, 3.0, 3.0]
intensity = [1.0, 1.0, 1.0]
"#;

const MATERIALS: &[(&str, &str)] = &[
    ("lambert", "type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]"),
    ("mirror", "type = \"mirror\""),
    ("dielectric", "type = \"dielectric\"\nior = 1.5"),
    (
        "rough-dielectric",
        "type = \"dielectric\"\nior = 1.33\nalpha = 0.2\nalpha_y = 0.4\nheight_correlated = false",
    ),
    ("gold", "type = \"conductor\"\nmetal = \"Au\""),
    (
        "rough-copper",
        "type = \"conductor\"\nmetal = \"Cu\"\nalpha = 0.3",
    ),
    (
        "custom-metal",
        "type = \"conductor\"\neta = [0.2, 0.9, 1.1]\nk = [3.9, 2.4, 2.3]\nalpha = 0.1",
    ),
    ("ggx", "type = \"ggx\"\nalpha = 0.25"),
    (
        "oren-nayar",
        "type = \"oren-nayar\"\nalbedo = [0.7, 0.6, 0.5]\nalpha = 0.5\nmodel = \"qualitative\"",
    ),
    (
        "cook-torrance",
        "type = \"cook-torrance\"\nalbedo = [0.6, 0.2, 0.1]\ndiffuse_weight = 0.7\nalpha = 0.3\ndistribution = \"gaussian\"",
    ),
    (
        "schlick",
        "type = \"schlick\"\nc = [0.9, 0.6, 0.2]\nalpha = 0.6\nisotropy = 0.4",
    ),
    (
        "varnished-wood",
        "type = \"schlick\"\nc = [0.04, 0.04, 0.04]\nalpha = 0.1\nbottom = { c = [0.6, 0.35, 0.15], alpha = 0.9 }",
    ),
];

fn scene_with(materials: &[(&str, &str)]) -> String {
    let mut text = HEAD.to_string();
    for (i, (name, body)) in materials.iter().enumerate() {
        text += &format!(
            "[materials.{name}]\n{body}\n[[objects]]\nshape = \"sphere\"\nsubdivisions = 1\nmaterial = \"{name}\"\ntranslate = [{}, 0.0, 0.0]\n",
            i as f32 * 2.5
        );
    }
    text
}

#[test]
fn every_model_builds_from_a_scene_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(dir.path(), &scene_with(MATERIALS));
    let kind = |name: &str| {
        let m = scene.materials.iter().find(|m| m.name == name).unwrap();
        match m.bsdf.as_ref().unwrap() {
            Bsdf::Lambert(_) => "Lambert",
            Bsdf::Mirror(_) => "Mirror",
            Bsdf::SmoothDielectric(_) => "SmoothDielectric",
            Bsdf::SmoothConductor(_) => "SmoothConductor",
            Bsdf::GgxReflection(_) => "GgxReflection",
            Bsdf::GgxDielectric(_) => "GgxDielectric",
            Bsdf::OrenNayar(_) => "OrenNayar",
            Bsdf::CookTorrance(_) => "CookTorrance",
            Bsdf::Schlick(s) => {
                if s.bottom.is_some() {
                    "Schlick two-layer"
                } else {
                    "Schlick"
                }
            }
        }
    };
    for (name, expected) in [
        ("lambert", "Lambert"),
        ("mirror", "Mirror"),
        ("dielectric", "SmoothDielectric"),
        ("rough-dielectric", "GgxDielectric"),
        ("gold", "SmoothConductor"),
        ("rough-copper", "GgxReflection"),
        ("custom-metal", "GgxReflection"),
        ("ggx", "GgxReflection"),
        ("oren-nayar", "OrenNayar"),
        ("cook-torrance", "CookTorrance"),
        ("schlick", "Schlick"),
        ("varnished-wood", "Schlick two-layer"),
    ] {
        assert_eq!(kind(name), expected, "{name}");
    }
    let image = common::render_with(&scene, 2, 1, 2);
    assert!(image.pixels.iter().all(|p| p.is_valid_radiance()));
}

#[test]
fn bad_model_parameters_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (body, needle) in [
        ("type = \"ggx\"\nalpha = 1.5", "materials.bad.alpha"),
        ("type = \"dielectric\"\nior = -1.0", "materials.bad.ior"),
        (
            "type = \"conductor\"\nmetal = \"Fe\"",
            "no metal is named `Fe`",
        ),
        (
            "type = \"conductor\"\neta = [0.2, 0.9, 1.1]",
            "needs `metal`, both `eta` and `k`, or `reflectance`",
        ),
        (
            "type = \"schlick\"\nc = [0.5, 0.5, 0.5]\nalpha = 0.5\nisotropy = 0.0",
            "materials.bad.isotropy",
        ),
        (
            "type = \"schlick\"\nc = [0.5, 0.5, 0.5]\nalpha = 0.5\nbottom = { c = [2.0, 0.5, 0.5], alpha = 0.5 }",
            "materials.bad.bottom.c[0]",
        ),
        (
            "type = \"cook-torrance\"\nalpha = 0.0",
            "Cook-Torrance needs a rough surface",
        ),
        (
            "type = \"oren-nayar\"\nalbedo = [0.5, 0.5, 0.5]\nalpha = 2.0",
            "materials.bad.alpha",
        ),
    ] {
        let path = common::write(dir.path(), "scene.toml", &scene_with(&[("bad", body)]));
        let err = lucent::scene::load_scene(&path)
            .err()
            .unwrap_or_else(|| panic!("{body} was accepted"))
            .to_string();
        assert!(
            err.contains(needle) && err.contains("fix:"),
            "{body}: {err}"
        );
    }
}

#[test]
fn bsdf_eval_prints_json_that_matches_the_library() {
    let v = common::lucent_json(&[
        "bsdf",
        "eval",
        "--model",
        "ggx",
        "--wo",
        "30,0",
        "--wi",
        "30,180",
        "--samples",
        "1000",
        "alpha=0.3",
        "ior=1.5",
    ]);
    // Hand-computed: h = n, D = 1/(πα²), height-correlated G = 1/(1 + 2Λ) with
    // Λ = (√(1 + α² tan² 30°) − 1)/2, F = exact Fresnel at 30° for η = 1.5: f = D·G·F/(4 cos² 30°).
    let alpha = 0.3f64;
    let d = 1.0 / (std::f64::consts::PI * alpha * alpha);
    let lambda = ((1.0 + alpha * alpha / 3.0).sqrt() - 1.0) / 2.0;
    let g = 1.0 / (1.0 + 2.0 * lambda);
    let (ci, ct) = (30f64.to_radians().cos(), (1.0 - 0.25 / 2.25f64).sqrt());
    let rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
    let rp = (1.5 * ci - ct) / (1.5 * ci + ct);
    let f = 0.5 * (rs * rs + rp * rp);
    let expected = d * g * f / (4.0 * ci * ci);
    let got = v["f"][0].as_f64().unwrap();
    assert!(
        (got - expected).abs() < 1e-5 * expected + 1e-7,
        "{got} vs {expected}"
    );
    assert!((v["f_cos"][0].as_f64().unwrap() - expected * ci).abs() < 1e-5);
    assert!(v["pdf"].as_f64().unwrap() > 0.0);
}
