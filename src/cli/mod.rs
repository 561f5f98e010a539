//! The command line, one module per subcommand; each is a thin call into the library.

pub mod accuracy;
pub mod bake;
pub mod bench;
pub mod bench_mitsuba;
pub mod bsdf;
pub mod compare;
pub mod export;
pub mod harness;
pub mod merge;
pub mod mesh;
pub mod profile;
pub mod render;
pub mod texture_space;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use lucent::{Error, Result};
use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "lucent",
    version,
    about = "A physically based renderer for translucent materials"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene file to a linear float32 EXR and an sRGB PNG preview.
    Render(render::RenderArgs),
    /// Combine renders of disjoint sample ranges of one scene into one image.
    Merge(merge::MergeArgs),
    /// Test whether two renders of one scene have the same expectation (exit 1 if not).
    Compare(compare::CompareArgs),
    /// Compare lucent with another renderer on one scene (Mitsuba 3).
    Harness {
        #[command(subcommand)]
        command: harness::HarnessCommand,
    },
    /// Write the scene for another renderer (Mitsuba 3), every convention mapped.
    Export {
        #[command(subcommand)]
        command: export::ExportCommand,
    },
    /// Write a generated mesh as OBJ (the meshes lucent ships are made this way).
    Mesh(mesh::MeshArgs),
    /// Evaluate a scene file's texture over UV and write it as a PNG (the bundled maps).
    Bake(bake::BakeArgs),
    /// Print the measured overview table of the surface models (Montes & Ureña 2012 columns).
    BsdfTable(bsdf::BsdfTableArgs),
    /// Evaluate one surface model.
    Bsdf {
        #[command(subcommand)]
        command: bsdf::BsdfCommand,
    },
    /// Evaluate diffusion profiles: Rd, Td, mean free path, r_max, a radial table, a plot.
    Profile(profile::ProfileArgs),
    /// Time profile evaluation, radius sampling and set-up per model.
    ProfileBench,
    /// How far each subsurface method is from the random-walk reference, and what it costs:
    /// in a scene (error against time per method, with bias floors and the crossover), or for
    /// a profile alone (`--profile`: R(r) against the walk's radial exitance).
    Accuracy(accuracy::AccuracyArgs),
    /// Time per sample of translucent scenes against the same objects opaque.
    BenchTranslucent(bench::BenchTranslucentArgs),
    /// Time per sample of textured scenes against the same scenes with each map's mean.
    BenchTextures(bench::BenchTexturesArgs),
    /// What texture-space diffusion costs: set-up per million texels, render cost against the
    /// opaque object, and time to its bias floor against the probe-sampled dipole's.
    BenchTextureSpace(bench::BenchTextureSpaceArgs),
    /// Write a scene's texture-space textures (irradiance, exitance) as images.
    TextureSpace(texture_space::TextureSpaceArgs),
    /// Measure BVH build time, bare BVH throughput on the renderer's rays, and renderer speed.
    Bench(bench::BenchArgs),
    /// lucent against Mitsuba 3 on the harness scenes: time per sample and time to equal
    /// error, with the lucent/Mitsuba ratios.
    BenchMitsuba(bench_mitsuba::BenchMitsubaArgs),
}

impl Command {
    /// Runs the command; the exit code is success unless a render was interrupted.
    pub fn run(self) -> Result<ExitCode> {
        match self {
            Command::Render(a) => return render::run(a),
            Command::Merge(a) => return merge::run(a),
            Command::Compare(a) => return compare::run(a),
            Command::Harness { command } => return harness::run(command),
            Command::Mesh(a) => mesh::run(a),
            Command::Bake(a) => bake::run(a),
            Command::Export { command } => export::run(command),
            Command::BsdfTable(a) => bsdf::run_table(a),
            Command::Bsdf { command } => bsdf::run(command),
            Command::Profile(a) => profile::run(a),
            Command::ProfileBench => profile::run_bench(),
            Command::Accuracy(a) => accuracy::run(a),
            Command::BenchTranslucent(a) => bench::run_translucent(a),
            Command::BenchTextures(a) => bench::run_textures(a),
            Command::BenchTextureSpace(a) => bench::run_texture_space(a),
            Command::TextureSpace(a) => texture_space::run(a),
            Command::Bench(a) => bench::run(a),
            Command::BenchMitsuba(a) => bench_mitsuba::run(a),
        }?;
        Ok(ExitCode::SUCCESS)
    }
}

/// Prints to standard output, ignoring a closed pipe (`lucent ... | head` must not panic).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
pub(crate) use out;

/// Prints a report of numbers as pretty JSON on stdout (`--json`).
pub(crate) fn out_json(report: &impl serde::Serialize) {
    out!(
        "{}",
        serde_json::to_string_pretty(report).expect("a report of numbers serializes")
    );
}

/// The most worker threads lucent starts: far above any core count it is measured on, and
/// low enough that a typo (`--threads 100000`) cannot exhaust the process's memory for stacks.
pub const MAX_THREADS: usize = 1024;

pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 || n > MAX_THREADS {
            return Err(Error::input(
                Path::new("command line"),
                "--threads",
                format!("{n} threads is outside 1..={MAX_THREADS}"),
                "give between 1 and 1024 threads (default: one per core)",
            ));
        }
        builder = builder.num_threads(n);
    }
    builder.build().map_err(|e| {
        Error::input(
            Path::new("command line"),
            "--threads",
            format!("could not start threads: {e}"),
            "give fewer threads",
        )
    })
}

/// A progress bar on a terminal, hidden otherwise; `what` fills the template's message.
pub fn progress_bar(len: u64, template: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("the templates are fixed strings")
            .progress_chars("=> "),
    );
    bar
}

/// Runs `work` with a spinner and its elapsed time on a terminal, for set-up whose length the
/// input decides (large meshes, layered profile tables).
pub fn with_spinner<T>(what: &str, work: impl FnOnce() -> T) -> T {
    let bar = progress_bar(0, "{spinner} {msg}, {elapsed}");
    bar.set_message(what.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let out = work();
    bar.finish_and_clear();
    out
}

/// `--alpha` of the statistical tests: a significance level in (0, 1).
pub fn check_significance(alpha: f64) -> Result<()> {
    if alpha > 0.0 && alpha < 1.0 {
        return Ok(());
    }
    Err(Error::input(
        Path::new("command line"),
        "--alpha",
        format!("{alpha} is not a significance level"),
        "give a level in (0, 1), e.g. 0.01",
    ))
}
