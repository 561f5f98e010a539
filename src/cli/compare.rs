//! `lucent compare`: are two renders of one scene the same image, to their noise?

use super::out;
use clap::Args;
use lucent::compare::{self, Report};
use lucent::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args)]
pub struct CompareArgs {
    a: PathBuf,
    b: PathBuf,
    /// An independent second render of A (another seed), for per-pixel variances.
    #[arg(long)]
    a2: Option<PathBuf>,
    /// An independent second render of B.
    #[arg(long)]
    b2: Option<PathBuf>,
    /// An EXR whose red channel selects the pixels compared (> 0.5).
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Block size in pixels for block RMSE and the per-block tests.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    block: u32,
    /// Significance of the test (family-wise, Šidák-corrected).
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Write difference.png and compare.json into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

/// Compares the images at the paths; the error of a size mismatch names every size.
pub fn compare_files(
    (a, a2): (&Path, Option<&Path>),
    (b, b2): (&Path, Option<&Path>),
    mask: Option<&Path>,
    block: usize,
    alpha: f64,
) -> Result<(Report, lucent::image::Image)> {
    let read = |p: &Path| lucent::image::read_exr(p);
    let (ia, ib) = (read(a)?, read(b)?);
    let ia2 = a2.map(read).transpose()?;
    let ib2 = b2.map(read).transpose()?;
    let mask = mask
        .map(|m| read(m).map(|i| (i.pixels.iter().map(|p| p.r > 0.5).collect::<Vec<bool>>(), i)))
        .transpose()?;
    let mut sized = vec![("A", &ia), ("B", &ib)];
    sized.extend(ia2.as_ref().map(|i| ("A2", i)));
    sized.extend(ib2.as_ref().map(|i| ("B2", i)));
    sized.extend(mask.as_ref().map(|m| ("the mask", &m.1)));
    let fail = |e: String| Error::input(a, "images", e, "compare renders of one film size");
    compare::check_sizes(&sized).map_err(fail)?;
    let report = compare::compare(
        (&ia, ia2.as_ref()),
        (&ib, ib2.as_ref()),
        mask.as_ref().map(|m| m.0.as_slice()),
        block,
        alpha,
    )
    .map_err(fail)?;
    let diff = compare::difference_image(&ia, ia2.as_ref(), &ib, ib2.as_ref());
    Ok((report, diff))
}

pub fn run(a: CompareArgs) -> Result<ExitCode> {
    super::check_significance(a.alpha)?;
    if let Some(dir) = &a.out {
        lucent::output::check_folder_destination(dir)?;
    }
    let (report, diff) = compare_files(
        (&a.a, a.a2.as_deref()),
        (&a.b, a.b2.as_deref()),
        a.mask.as_deref(),
        a.block as usize,
        a.alpha,
    )?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::io(dir, "could not create the folder", e))?;
        let png = dir.join("difference.png");
        let staged =
            lucent::output::Staged::new(&png, |t| lucent::image::encode_png(&diff, 0.0, t))?;
        lucent::output::commit(vec![staged])?;
        lucent::output::write_text_atomic(
            &dir.join("compare.json"),
            &serde_json::to_string_pretty(&report).expect("numbers serialize"),
        )?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&report).expect("numbers serialize")
        );
    } else {
        out!("{}", compare::to_markdown(&report).trim_end());
    }
    Ok(if report.same_expectation {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
