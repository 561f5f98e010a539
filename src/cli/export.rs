//! `lucent export mitsuba`: a scene for Mitsuba 3, with the conventions mapped.

use super::out;
use clap::{Args, Subcommand};
use lucent::Result;
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum ExportCommand {
    /// Write DIR/scene.xml and DIR/meshes/*.ply for Mitsuba 3.
    Mitsuba(MitsubaArgs),
}

#[derive(Args)]
pub struct MitsubaArgs {
    scene: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    /// Export what Mitsuba cannot express as its nearest model, with a warning each, instead
    /// of refusing.
    #[arg(long)]
    approximate: bool,
}

pub fn run(command: ExportCommand) -> Result<()> {
    let ExportCommand::Mitsuba(a) = command;
    let text = lucent::scene::read_scene_text(&a.scene)?;
    let desc = lucent::scene::desc::SceneDesc::parse(&text, &a.scene)?;
    let scene = lucent::scene::build::build_scene(&desc, &a.scene)?;
    let e = lucent::export::mitsuba::export(&desc, &scene, &a.scene, &a.output, a.approximate)?;
    for w in &e.warnings {
        eprintln!("lucent: warning: {w}");
    }
    out!(
        "lucent export: wrote {} ({} objects, {} integrator)",
        e.xml.display(),
        desc.objects.len(),
        if e.volumetric { "volpathmis" } else { "path" }
    );
    Ok(())
}
