//! A bounded, deterministic fuzzer over the scene parser, validator, builder and renderer, and
//! over `lucent profile`'s parameter parser: mutants of every bundled scene (numbers replaced by
//! extreme values, strings by other names, lines deleted, repeated and swapped, bytes flipped,
//! files cut short) must each load or be refused with an error; none may panic. Each mutant that
//! loads is rendered at 4×3 pixels, 1 sample, so validation gaps that only show in rendering
//! (NaN, overflow, an empty distribution) panic here too. `LUCENT_FUZZ_MUTANTS` sets how many
//! mutants per scene (default 100).

use lucent::math::Sampler;
use lucent::render::{RenderOptions, render};
use lucent::scene::{build::build_scene, desc::SceneDesc};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e-45",
    "1e-300",
    "3.4e38",
    "1e38",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "65536",
    "4294967295",
    "1e10",
    "0.999999",
    "1e-7",
    "2",
    "-0.5",
    "1e12",
    "1e13",
    "0.5",
    "1.0000001",
    "100000",
    "[]",
    "[1.0]",
    "\"x\"",
];
const STRINGS: &[&str] = &[
    "",
    "beckmann",
    "beckmann-rational",
    "gaussian",
    "dielectric",
    "conductor",
    "single",
    "random-walk",
    "layered",
    "multipole",
    "burley",
    "better-dipole",
    "gaussians",
    "mesh",
    "sphere",
    "quad",
    "box",
    "meshes",
    "../..",
    "x.exr",
    "marble",
    "skin-3layer",
    "Au",
    "emitter",
    "translucent",
    "ggx",
    "environment",
    "point",
    "spot",
    "object",
    "surface",
    "half-space",
];

struct Rng(Sampler);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        ((self.0.next_1d() as f64 * n as f64) as usize).min(n - 1)
    }
}

/// Byte ranges of number-like tokens and of quoted strings' contents.
fn tokens(text: &str) -> (Vec<(usize, usize)>, Vec<(usize, usize)>) {
    let b = text.as_bytes();
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'#' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'"' {
            let start = i + 1;
            i += 1;
            while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                i += 1;
            }
            strings.push((start, i));
            i += 1;
        } else if b[i].is_ascii_digit()
            || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-.".contains(&b[i])) {
                i += 1;
            }
            numbers.push((start, i));
        } else {
            i += 1;
        }
    }
    (numbers, strings)
}

fn mutate(text: &str, rng: &mut Rng) -> Vec<u8> {
    let mut text = text.to_string();
    for _ in 0..1 + rng.below(4) {
        let (numbers, strings) = tokens(&text);
        match rng.below(7) {
            0 | 1 if !numbers.is_empty() => {
                let (a, b) = numbers[rng.below(numbers.len())];
                text.replace_range(a..b, NUMBERS[rng.below(NUMBERS.len())]);
            }
            2 if !strings.is_empty() => {
                let (a, b) = strings[rng.below(strings.len())];
                text.replace_range(a..b, STRINGS[rng.below(STRINGS.len())]);
            }
            3 | 4 => {
                let mut lines: Vec<&str> = text.lines().collect();
                let i = rng.below(lines.len());
                match rng.below(3) {
                    0 => {
                        lines.remove(i);
                    }
                    1 => lines.insert(i, lines[i]),
                    _ => {
                        let j = rng.below(lines.len());
                        lines.swap(i, j);
                    }
                }
                text = lines.join("\n");
            }
            5 => {
                let mut bytes = text.into_bytes();
                let i = rng.below(bytes.len());
                bytes[i] = (rng.below(256)) as u8;
                return bytes;
            }
            _ => {
                let cut = rng.below(text.len());
                let mut bytes = text.into_bytes();
                bytes.truncate(cut);
                return bytes;
            }
        }
    }
    text.into_bytes()
}

/// Parses, validates, builds and renders a mutant small; Ok(false) if it was refused.
fn exercise(path: &Path, bytes: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return false;
    };
    let Ok(mut desc) = SceneDesc::parse(text, path) else {
        return false;
    };
    // Rendering cost is not under test: keep every mutant small.
    desc.film.width = desc.film.width.min(4);
    desc.film.height = desc.film.height.min(3);
    desc.integrator.max_depth = desc.integrator.max_depth.min(6);
    for o in &mut desc.objects {
        o.subdivisions = o.subdivisions.map(|s| s.min(3));
    }
    let Ok(scene) = build_scene(&desc, path) else {
        return false;
    };
    let out = render(
        &scene,
        RenderOptions {
            spp: 1,
            seed: 1,
            sampler: scene.film.sampler,
        },
        &indicatif::ProgressBar::hidden(),
    );
    assert!(out.image.pixels.iter().all(|p| p.is_valid_radiance()));
    true
}

#[test]
fn mutated_scenes_never_panic() {
    let per_scene: usize = std::env::var("LUCENT_FUZZ_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    let dir = tempfile::tempdir().unwrap();
    // The bundled meshes, replaced by an octahedron under the same names, so that loading a
    // mutant costs microseconds.
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    let octahedron = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nf 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
    for m in ["blob", "head", "figure"] {
        std::fs::write(dir.path().join(format!("meshes/{m}.obj")), octahedron).unwrap();
    }
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut names: Vec<_> = std::fs::read_dir(&scenes)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let (mut loaded, mut refused, mut panics) = (0, 0, Vec::new());
    for (k, scene) in names.iter().enumerate() {
        let text = std::fs::read_to_string(scene).unwrap();
        let mut rng = Rng(Sampler::for_pixel(0xf022, k as u64));
        let path = dir.path().join("mutant.toml");
        for _ in 0..per_scene {
            let bytes = mutate(&text, &mut rng);
            match catch_unwind(AssertUnwindSafe(|| exercise(&path, &bytes))) {
                Ok(true) => loaded += 1,
                Ok(false) => refused += 1,
                Err(_) => panics.push(String::from_utf8_lossy(&bytes).into_owned()),
            }
        }
    }
    std::panic::set_hook(previous_hook);
    eprintln!(
        "fuzz: {loaded} mutants rendered, {refused} refused, {} panicked",
        panics.len()
    );
    assert!(
        panics.is_empty(),
        "{} mutants panicked; the first:\n{}",
        panics.len(),
        panics[0]
    );
    // The mutants must exercise both paths, or the fuzzer tests nothing.
    assert!(
        loaded > 50 && refused > 50,
        "{loaded} loaded, {refused} refused"
    );
}

#[test]
fn mutated_profile_parameters_never_panic() {
    use lucent::profile::{FdrMethod, ModelKind, report};
    let keys = [
        "sigma_a",
        "sigma_s_prime",
        "sigma_s",
        "g",
        "eta",
        "rd",
        "mfp",
        "bogus",
    ];
    let models = [
        ModelKind::Dipole,
        ModelKind::BetterDipole,
        ModelKind::Burley,
        ModelKind::Single,
        ModelKind::Multipole,
        ModelKind::Gaussians,
    ];
    let mut rng = Rng(Sampler::for_pixel(0xf023, 0));
    let (mut computed, mut panics) = (0, Vec::new());
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for _ in 0..200 {
        // A valid medium with one or two of its values (or keys) replaced.
        let bases: [&[&str]; 3] = [
            &["sigma_a=0.01", "sigma_s_prime=1.0"],
            &["rd=0.5", "mfp=1.0", "eta=1.3"],
            &["sigma_a=0.02", "sigma_s=3.0", "g=0.5"],
        ];
        let mut args: Vec<String> = bases[rng.below(3)].iter().map(|a| a.to_string()).collect();
        for _ in 0..1 + rng.below(2) {
            let i = rng.below(args.len() + 1);
            let (key, value) = (
                keys[rng.below(keys.len())],
                NUMBERS[rng.below(NUMBERS.len())],
            );
            if i == args.len() {
                args.push(format!("{key}={value}"));
            } else {
                let old_key = args[i].split('=').next().unwrap().to_string();
                args[i] = format!("{old_key}={value}");
            }
        }
        let model = models[rng.below(models.len())];
        let thickness = [None, Some(0.5), Some(1e-6), Some(1e6)][rng.below(4)];
        let result = catch_unwind(AssertUnwindSafe(|| {
            let Ok(mut spec) = report::parse_material(&args, FdrMethod::EganHilgeman) else {
                return false;
            };
            spec.thickness_mm = thickness;
            report::report(&spec, model)
                .is_ok_and(|r| r.channels.iter().all(|c| c.total_reflectance.is_finite()))
        }));
        match result {
            Ok(ok) => computed += ok as usize,
            Err(_) => panics.push(format!("{args:?} {model:?} {thickness:?}")),
        }
    }
    std::panic::set_hook(previous_hook);
    assert!(panics.is_empty(), "panicked: {panics:?}");
    assert!(computed > 0, "no parameter set was computed");
}
