//! The reliability round's defects, each through the binary: exit code, one message naming the
//! file and the field or line with a fix, no panic, and no file written or changed. The scene
//! inputs live in `tests/corpus/`; what is too large to keep is written here.

mod common;

use common::{Run, lucent_in};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(120);

/// A clean refusal: non-zero exit, no panic, one line with a fix, containing every needle.
fn assert_refused(run: &Run, needles: &[&str], what: &str) {
    assert_ne!(run.code, 0, "{what}: accepted: {}", run.stdout);
    assert!(
        !run.stderr.contains("panicked"),
        "{what}: panic: {}",
        run.stderr
    );
    let message = run.stderr.trim();
    assert_eq!(
        message.lines().count(),
        1,
        "{what}: not one line: {message}"
    );
    assert!(message.starts_with("lucent: error: "), "{what}: {message}");
    assert!(message.contains("fix:"), "{what}: no fix in: {message}");
    for n in needles {
        assert!(message.contains(n), "{what}: `{n}` missing from: {message}");
    }
}

/// Every file below `dir` with its contents, to show that a refused run touched nothing.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                out.insert(p.clone(), Vec::new());
                stack.push(p);
            } else {
                out.insert(p.clone(), std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// A valid 4×4 EXR whose header then claims `size`×`size` pixels (its data and display
/// windows rewritten in place; the file stays a few hundred bytes).
fn exr_claiming(path: &Path, size: i32) {
    exr::prelude::write_rgb_file(path, 4, 4, |_, _| (0.5f32, 0.5f32, 0.5f32)).unwrap();
    let mut bytes = std::fs::read(path).unwrap();
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes
            .windows(name.len())
            .position(|w| w == name)
            .expect("the header has the window")
            + name.len()
            + 4;
        for (i, v) in [0i32, 0, size - 1, size - 1].iter().enumerate() {
            bytes[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn every_corpus_input_is_refused_without_touching_a_file() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&corpus, dir.path());
    exr_claiming(&dir.path().join("huge.exr"), 100_000);
    let mut count = 0;
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for scene in names {
        let bytes = std::fs::read(&scene).unwrap();
        let first =
            String::from_utf8_lossy(&bytes[..bytes.iter().position(|&b| b == b'\n').unwrap()])
                .into_owned();
        let needles: Vec<&str> = first
            .strip_prefix("# expect: ")
            .unwrap_or_else(|| panic!("{}: no `# expect:` line", scene.display()))
            .split(" | ")
            .collect();
        let name = scene.file_name().unwrap().to_str().unwrap();
        let before = snapshot(dir.path());
        let run = lucent_in(dir.path(), &["render", name, "-o", "out.exr"], LIMIT);
        assert_refused(&run, &needles, name);
        assert_eq!(before, snapshot(dir.path()), "{name}: files changed");
        count += 1;
    }
    assert!(count >= 15, "only {count} corpus scenes");
}

const GOOD: &str = r#"scale_mm_per_unit = 10.0
[camera]
position = [0.0, 1.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_deg = 40.0
[film]
width = 8
height = 6
spp = 2
[materials.white]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[objects]]
shape = "mesh"
file = "m.obj"
material = "white"
[[lights]]
type = "environment"
map = "sky.exr"
"#;

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    exr::prelude::write_rgb_file(d.join("sky.exr"), 4, 2, |_, _| (1.0f32, 1.0f32, 1.0f32)).unwrap();
    std::fs::write(d.join("scene.toml"), GOOD).unwrap();
    // A scene file may be named anything, .exr included.
    std::fs::write(d.join("scene.exr"), GOOD).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    std::os::unix::fs::symlink(d.join("m.obj"), d.join("mesh-link.exr")).unwrap();
    let before = snapshot(d);
    for (scene, output) in [
        ("scene.toml", "sky.exr"),
        ("scene.toml", "sub/../sky.exr"),
        ("scene.toml", "mesh-link.exr"),
        ("scene.exr", "scene.exr"),
    ] {
        let run = lucent_in(d, &["render", scene, "-o", output], LIMIT);
        assert_refused(&run, &[output, "it is the input"], output);
        assert!(run.stdout.is_empty(), "{output}: rendered: {}", run.stdout);
    }
    assert_eq!(before, snapshot(d), "an input was changed");
}

fn scene_with(material: &str) -> String {
    format!(
        "scale_mm_per_unit = 10.0\n[camera]\nposition = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 30.0\n[film]\nwidth = 16\nheight = 16\nspp = 16\n[materials.m]\n{material}\n[[objects]]\nshape = \"sphere\"\nsubdivisions = 2\nmaterial = \"m\"\n[[lights]]\ntype = \"environment\"\nradiance = [1.0, 1.0, 1.0]\n"
    )
}

#[test]
fn anisotropic_roughness_with_one_axis_at_zero_is_well_defined() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, params, arg) in [
        ("dielectric", "ior = 1.5", "ior=1.5"),
        ("ggx", "ior = 1.5", "ior=1.5"),
        ("conductor", "metal = \"Au\"", "metal=Au"),
    ] {
        for (ax, ay) in [(0.0, 0.3), (0.3, 0.0)] {
            let material = format!("type = \"{kind}\"\n{params}\nalpha = {ax:?}\nalpha_y = {ay:?}");
            std::fs::write(dir.path().join("s.toml"), scene_with(&material)).unwrap();
            let run = lucent_in(dir.path(), &["render", "s.toml", "-o", "o.exr"], LIMIT);
            assert_eq!(run.code, 0, "{kind} {ax} {ay}: {}", run.stderr);
            assert!(
                run.stdout.contains(" 0 NaN/Inf samples dropped"),
                "{kind} {ax} {ay}: {}",
                run.stdout
            );
            let image = lucent::image::read_exr(&dir.path().join("o.exr")).unwrap();
            // The centre sees the object: some light leaves it (every model reflects or
            // transmits a part of a unit sky).
            let c = image.get(8, 8);
            assert!(c.r.is_finite() && c.r > 0.01, "{kind} {ax} {ay}: {c:?}");
            let ay_arg = format!("alpha_y={ay:?}");
            let ax_arg = format!("alpha={ax:?}");
            let mut args = vec![
                "bsdf",
                "eval",
                "--model",
                kind,
                "--wo",
                "30,0",
                "--wi",
                "30,180",
                "--samples",
                "2000",
                &ax_arg,
                &ay_arg,
            ];
            args.push(arg);
            let json = common::lucent_json(&args);
            assert!(
                json["f"][0].as_f64().is_some_and(f64::is_finite),
                "{kind}: {json}"
            );
            assert!(
                json["pdf"].as_f64().is_some_and(f64::is_finite),
                "{kind}: {json}"
            );
        }
    }
}

#[test]
fn duplicated_faces_and_a_huge_polygon_build_in_near_linear_time() {
    // 100,000 copies of one triangle, and a 100,000-gon that tobj fans into triangles: obvhs's
    // PLOC builder needed minutes for these (one merge per pass); the SAH builder is
    // O(n log n). The watchdog fails the test if the build regresses to quadratic.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut dup = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    dup += &"f 1 2 3\n".repeat(100_000);
    std::fs::write(d.join("m.obj"), dup).unwrap();
    let mut poly = String::new();
    let n = 100_000;
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        poly += &format!("v {} {} 0\n", a.cos(), a.sin());
    }
    poly += "f";
    for i in 1..=n {
        poly += &format!(" {i}");
    }
    poly += "\n";
    std::fs::write(d.join("fan.obj"), poly).unwrap();
    exr::prelude::write_rgb_file(d.join("sky.exr"), 4, 2, |_, _| (1.0f32, 1.0f32, 1.0f32)).unwrap();
    std::fs::write(d.join("dup.toml"), GOOD).unwrap();
    std::fs::write(d.join("fan.toml"), GOOD.replace("m.obj", "fan.obj")).unwrap();
    let run = lucent_in(
        d,
        &["render", "dup.toml", "-o", "dup.exr"],
        Duration::from_secs(60),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("99999 duplicate triangles skipped"),
        "{}",
        run.stdout
    );
    let run = lucent_in(
        d,
        &["render", "fan.toml", "-o", "fan.exr"],
        Duration::from_secs(60),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn profile_commands_that_never_finished_now_finish_or_refuse() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |args: &[&str], needles: &[&str]| {
        let run = lucent_in(dir.path(), args, LIMIT);
        assert_refused(&run, needles, &args.join(" "));
    };
    refused(
        &[
            "profile",
            "sigma_a=0.01",
            "sigma_s_prime=1e10",
            "--model",
            "single",
        ],
        &["sigma_s_prime", "1e6"],
    );
    refused(
        &["profile", "sigma_a=1e150", "sigma_s_prime=1e150"],
        &["sigma_a", "1e6"],
    );
    refused(&["profile", "rd=0.5", "mfp=1e-300"], &["mfp", "1e-6"]);
    refused(
        &["profile", "sigma_a=0.01", "sigma_s_prime=1", "eta=1e30"],
        &["eta", "4"],
    );
    refused(
        &["accuracy", "--profile", "sigma_a=0", "sigma_s=1", "g=0.99"],
        &["albedo", "sigma_a"],
    );
    refused(
        &[
            "accuracy",
            "--profile",
            "sigma_a=0.01",
            "sigma_s_prime=1",
            "eta=1e30",
        ],
        &["eta"],
    );
    // At the edge of the computable range the single-scattering table is as cheap as anywhere
    // (it is tabulated in optical units).
    let run = lucent_in(
        dir.path(),
        &[
            "profile",
            "sigma_a=0.01",
            "sigma_s_prime=1e6",
            "--model",
            "single",
            "--json",
        ],
        LIMIT,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let rd = json[0]["channels"][0]["total_reflectance"]
        .as_f64()
        .unwrap();
    assert!(rd.is_finite() && rd > 0.0 && rd < 1.0, "{rd}");
}

#[test]
fn layered_stacks_with_a_thin_or_duplicated_layer_set_up_in_bounded_time() {
    let dir = tempfile::tempdir().unwrap();
    let paint = "  { sigma_a = [0.004, 0.004, 0.004], sigma_s_prime = [30.0, 30.0, 30.0], thickness_mm = 0.05 },\n";
    let thin = "  { sigma_a = [0.004, 0.004, 0.004], sigma_s_prime = [30.0, 30.0, 30.0], thickness_mm = 1e-6 },\n";
    let base = "  { sigma_a = [0.05, 0.004, 0.03], sigma_s_prime = [0.4, 0.4, 0.4] },\n";
    for (what, layers) in [
        ("duplicated paint", format!("{paint}{paint}{base}")),
        ("1e-6 mm layer", format!("{paint}{thin}{base}")),
    ] {
        let material = format!(
            "type = \"translucent\"\nior = 1.5\nmodel = \"layered\"\nlayers = [\n{layers}]"
        );
        std::fs::write(dir.path().join("s.toml"), scene_with(&material)).unwrap();
        // The duplicated layer took 19 s before its quadrature was bounded; now 6 s of CPU on
        // one thread here. CPU time, not wall time: the other tests share the two cores.
        let run = common::lucent_in_cpu_bounded(
            dir.path(),
            &[
                "render",
                "s.toml",
                "-o",
                "o.exr",
                "--spp",
                "1",
                "--threads",
                "1",
            ],
            Duration::from_secs(15),
        );
        assert_eq!(run.code, 0, "{what}: {}", run.stderr);
    }
}

#[test]
fn command_line_values_that_printed_null_or_had_no_cap_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        scene_with("type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]"),
    )
    .unwrap();
    for (args, needle) in [
        (&["bsdf-table", "--samples", "0"][..], "--samples"),
        (
            &[
                "bsdf",
                "eval",
                "--model",
                "lambert",
                "--wo",
                "0,0",
                "--wi",
                "0,0",
                "--samples",
                "0",
                "albedo=[0.5,0.5,0.5]",
            ][..],
            "--samples",
        ),
        (&["bench", "s.toml", "--spp", "0"][..], "--spp"),
        (&["bench", "s.toml", "--repeats", "0"][..], "--repeats"),
        (
            &["bench-translucent", "s.toml", "--repeats", "0"][..],
            "--repeats",
        ),
        (
            &["render", "s.toml", "--threads", "100000"][..],
            "--threads",
        ),
        (
            &["render", "s.toml", "--spp-range", "5..5"][..],
            "--spp-range",
        ),
        (
            &["profile", "marble", "--thickness", "0"][..],
            "--thickness",
        ),
    ] {
        let run = lucent_in(dir.path(), args, LIMIT);
        assert_refused(&run, &[needle], &args.join(" "));
        assert!(!dir.path().join("s.exr").exists(), "{args:?} rendered");
    }
}

#[test]
fn profile_and_scene_format_agree_on_g_and_thickness() {
    let dir = tempfile::tempdir().unwrap();
    // Backward scattering is valid transport in both.
    let run = lucent_in(
        dir.path(),
        &["profile", "sigma_a=0.01", "sigma_s=2", "g=-0.5"],
        LIMIT,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let translucent = "type = \"translucent\"\nsigma_a = [0.01, 0.01, 0.01]\nsigma_s_prime = [1.0, 1.0, 1.0]\ng = -0.5";
    std::fs::write(dir.path().join("g.toml"), scene_with(translucent)).unwrap();
    let run = lucent_in(
        dir.path(),
        &["render", "g.toml", "-o", "g.exr", "--spp", "1"],
        LIMIT,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    // A zero thickness is refused by both, with the same range.
    let run = lucent_in(
        dir.path(),
        &[
            "profile",
            "marble",
            "--model",
            "multipole",
            "--thickness",
            "0",
        ],
        LIMIT,
    );
    assert_refused(&run, &["[1e-6, 1e6] mm"], "profile --thickness 0");
    let slab = format!("{translucent}\nmodel = \"multipole\"\nthickness_mm = 0.0");
    std::fs::write(dir.path().join("t.toml"), scene_with(&slab)).unwrap();
    let run = lucent_in(dir.path(), &["render", "t.toml", "-o", "t.exr"], LIMIT);
    assert_refused(
        &run,
        &["thickness_mm", "[1e-6, 1e6] mm"],
        "thickness_mm = 0",
    );
}

#[test]
fn bad_output_paths_fail_before_rendering_and_name_the_output() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        scene_with("type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]"),
    )
    .unwrap();
    let long = format!("{}.exr", "a".repeat(300));
    for output in [
        "out.exr/",
        long.as_str(),
        "no-such-folder/out.exr",
        "/proc/out.exr",
    ] {
        let run = lucent_in(dir.path(), &["render", "s.toml", "-o", output], LIMIT);
        assert_refused(&run, &["output path"], output);
        assert!(
            run.stdout.is_empty(),
            "{output}: rendered first: {}",
            run.stdout
        );
        assert!(
            !run.stderr.contains(".partial"),
            "{output}: names a temporary file"
        );
    }
    // A PNG destination that cannot be written leaves the earlier EXR as it was.
    std::fs::write(dir.path().join("out.exr"), "earlier").unwrap();
    std::fs::create_dir(dir.path().join("out.png")).unwrap();
    let run = lucent_in(dir.path(), &["render", "s.toml", "-o", "out.exr"], LIMIT);
    assert_refused(&run, &["out.png", "folder"], "PNG in the way");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("out.exr")).unwrap(),
        "earlier"
    );
}

#[test]
fn a_failed_accuracy_run_leaves_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), "scale_mm_per_unit = -1.0\n").unwrap();
    let run = lucent_in(
        dir.path(),
        &["accuracy", "bad.toml", "--out", "report"],
        LIMIT,
    );
    assert_refused(&run, &["bad.toml"], "accuracy");
    assert!(!dir.path().join("report").exists());
}

#[test]
fn a_walk_behind_a_smooth_boundary_under_only_delta_lights_is_explained() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_with("type = \"translucent\"\npreset = \"marble\"\nmodel = \"random-walk\"")
        .replace(
            "type = \"environment\"\nradiance = [1.0, 1.0, 1.0]",
            "type = \"point\"\nposition = [0.0, 3.0, 3.0]\nintensity = [1.0, 1.0, 1.0]",
        );
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let run = lucent_in(
        dir.path(),
        &["render", "s.toml", "-o", "o.exr", "--spp", "1"],
        LIMIT,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.stdout.lines().next().unwrap();
    assert!(
        plan.contains("renders black") && plan.contains("alpha > 0"),
        "{plan}"
    );
}
