//! Running the `lucent` binary from tests, and checking its failures.

use std::path::Path;
use std::process::Command;

/// A small scene that renders: a Lambertian sphere `white` under a uniform sky.
pub const GOOD: &str = r#"
scale_mm_per_unit = 10.0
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
shape = "sphere"
subdivisions = 1
material = "white"
[[lights]]
type = "environment"
radiance = [1.0, 1.0, 1.0]
"#;

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn lucent(args: &[&str], cwd: &Path) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_lucent"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Renders `scene_text` (written as scene.toml) into out.exr; returns the run.
pub fn render(dir: &Path, scene_text: &str) -> Run {
    std::fs::write(dir.join("scene.toml"), scene_text).unwrap();
    lucent(&["render", "scene.toml", "-o", "out.exr"], dir)
}

/// Asserts a clean failure whose single message contains every one of `needles`.
pub fn assert_fails(run: &Run, needles: &[&str]) {
    assert_ne!(run.code, 0, "expected failure, got success: {}", run.stdout);
    assert!(!run.stderr.contains("panicked"), "panic: {}", run.stderr);
    let message = run.stderr.trim();
    assert_eq!(message.lines().count(), 1, "not one line: {message}");
    assert!(message.starts_with("lucent: error: "), "{message}");
    assert!(message.contains("fix:"), "no fix in: {message}");
    for n in needles {
        assert!(message.contains(n), "`{n}` missing from: {message}");
    }
}
