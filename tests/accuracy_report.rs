//! `lucent accuracy SCENE` end to end on a tiny scene: the numbers come from real renders,
//! and the reference method's error falls as its budget grows.

mod common;
use common::write;

/// A marble-like sphere under a uniform sky, 32×24 pixels.
const TINY: &str = r#"
scale_mm_per_unit = 1.0
[camera]
position = [0.0, 0.0, 30.0]
target = [0.0, 0.0, 0.0]
fov_deg = 25.0
[film]
width = 32
height = 24
spp = 16
[materials.m]
type = "translucent"
ior = 1.3
sigma_a = [0.05, 0.1, 0.2]
sigma_s_prime = [1.0, 1.0, 1.0]
[[objects]]
shape = "sphere"
material = "m"
scale = 5.0
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#;

/// Runs `lucent accuracy` on the tiny scene with `args`; returns its stdout, the report
/// folder and the parsed JSON report (the temporary folder lives as long as the first).
fn run_accuracy(args: &[&str]) -> (tempfile::TempDir, String, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "tiny.toml", TINY);
    let out_dir = dir.path().join("report");
    let (scene_arg, out_arg) = (scene.to_str().unwrap(), out_dir.to_str().unwrap());
    let all: Vec<&str> = [&["accuracy", scene_arg][..], args, &["--out", out_arg]].concat();
    let (code, stdout, stderr) = common::lucent(&all);
    assert_eq!(code, 0, "{stderr}");
    let report =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("accuracy.json")).unwrap())
            .unwrap();
    (dir, stdout, report)
}

#[test]
fn scene_accuracy_report_measures_real_renders_and_the_walk_converges() {
    let (dir, stdout, report) = run_accuracy(&[
        "--reference-spp",
        "256",
        "--budgets",
        "1,4,16",
        "--model",
        "dipole",
        "--model",
        "random-walk",
        "--method",
        "probe",
    ]);
    let out_dir = dir.path().join("report");
    assert!(stdout.contains("| dipole | 1 |"), "{stdout}");
    assert!(
        stdout.lines().last().unwrap().contains("Mrays/s"),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(out_dir.join("accuracy.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("random-walk"));
    let markdown = std::fs::read_to_string(out_dir.join("accuracy.md")).unwrap();
    assert!(markdown.contains("Bias floors") && markdown.contains("Where the bias is"));
    // A uniformly lit sphere is all `lit`: one region, and a difference image per method.
    assert!(markdown.contains("| dipole | 16 |"), "{markdown}");
    for m in ["dipole", "dipole-single", "random-walk"] {
        let png = std::fs::read(out_dir.join(format!("difference-{m}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "difference-{m}.png");
    }
    let detail = &report["curves"][0]["detail"];
    assert_eq!(detail["spp"], 16);
    assert_eq!(detail["regions"][0]["region"], "lit");
    assert_eq!(report["reference_spp"], 256);
    let object_pixels = report["object_pixels"].as_u64().unwrap();
    assert!(
        object_pixels > 50 && object_pixels < 32 * 24,
        "{object_pixels}"
    );
    let curves = report["curves"].as_array().unwrap();
    let names: Vec<&str> = curves
        .iter()
        .map(|c| c["method"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["dipole", "dipole + single", "random-walk"]);
    for c in curves {
        let points = c["points"].as_array().unwrap();
        assert_eq!(points.len(), 3);
        for p in points {
            // Real renders: the film's samples, rays beyond one per sample, time spent.
            let spp = p["spp"].as_u64().unwrap();
            assert_eq!(p["samples"].as_u64().unwrap(), 32 * 24 * spp);
            assert!(p["rays"].as_u64().unwrap() > 32 * 24 * spp);
            assert!(p["seconds"].as_f64().unwrap() > 0.0);
            let (e, b, n) = (
                p["error"].as_f64().unwrap(),
                p["bias"].as_f64().unwrap(),
                p["noise"].as_f64().unwrap(),
            );
            assert!(e.is_finite() && e > 0.0 && b >= 0.0 && n > 0.0, "{p}");
            // error² = bias² + noise² + the reference's noise², so neither part exceeds it.
            assert!(b <= e && n <= 1.5 * e, "{p}");
        }
        let errors: Vec<f64> = points
            .iter()
            .map(|p| p["error"].as_f64().unwrap())
            .collect();
        if c["method"] == "random-walk" {
            // Each budget has four times the samples: the unbiased walk's error must fall at
            // every step (by about half; a fall of any size is demanded).
            assert!(
                errors.windows(2).all(|w| w[1] < w[0]),
                "the reference's error does not fall: {errors:?}"
            );
        } else {
            assert!(errors[2] < errors[0], "{}: {errors:?}", c["method"]);
        }
    }
}

#[test]
fn time_budgets_give_each_method_its_own_sample_counts() {
    // With budgets in seconds, a pilot render sets each method's samples per second.
    let (_dir, _, report) = run_accuracy(&[
        "--reference-spp",
        "64",
        "--seconds",
        "0.05,0.2",
        "--model",
        "dipole",
        "--model",
        "random-walk",
        "--method",
        "probe",
    ]);
    let spp = |method: &str, i: usize| {
        let c = report["curves"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["method"] == method)
            .unwrap();
        assert_eq!(
            c["points"][i]["budget_seconds"].as_f64().unwrap(),
            [0.05, 0.2][i]
        );
        c["points"][i]["spp"].as_u64().unwrap()
    };
    // One pilot per method fixes its time per sample, so four times the budget is four
    // times the samples, up to rounding each count to a whole number. (Which method gets
    // more samples depends on the machine's load while the tests run, so it is not tested.)
    for method in ["dipole", "random-walk"] {
        let (a, b) = (spp(method, 0) as f64, spp(method, 1) as f64);
        assert!(
            b > a && (b - 4.0 * a).abs() <= 2.5,
            "{method}: {a} then {b} spp"
        );
    }
}

#[test]
fn texture_space_rows_report_their_set_up_apart_from_the_render() {
    // The texture-space methods are rows of the same report; their set-up (atlas, irradiance,
    // blur, depth map) is timed apart and counted in each point's time to an image.
    let (dir, _, report) = run_accuracy(&[
        "--reference-spp",
        "64",
        "--budgets",
        "1,4",
        "--model",
        "dipole",
        "--model",
        "random-walk",
        "--method",
        "texture-space",
        "--method",
        "texture-space+depth-map",
        "--method",
        "probe",
    ]);
    let curves = report["curves"].as_array().unwrap();
    let names: Vec<&str> = curves
        .iter()
        .map(|c| c["method"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "dipole",
            "dipole + single",
            "dipole (texture-space)",
            "dipole (texture-space+depth-map)",
            "random-walk"
        ]
    );
    for c in &curves[2..4] {
        let setup = c["setup_seconds"].as_f64().unwrap();
        let t = &c["texture_setup"];
        let parts = ["atlas", "irradiance", "blur", "depth_map"].map(|k| t[k].as_f64().unwrap());
        assert!(parts[1] > 0.0 && parts[2] > 0.0, "{t}");
        assert!(parts.iter().sum::<f64>() <= setup, "{t} within {setup}");
        for p in c["points"].as_array().unwrap() {
            let (total, render) = (
                p["seconds"].as_f64().unwrap(),
                p["render_seconds"].as_f64().unwrap(),
            );
            assert!((total - setup - render).abs() < 1e-9, "{p}");
        }
    }
    assert!(curves[3]["texture_setup"]["depth_map"].as_f64().unwrap() > 0.0);
    let markdown = std::fs::read_to_string(dir.path().join("report/accuracy.md")).unwrap();
    assert!(markdown.contains("## Texture-space set-up"), "{markdown}");
}
