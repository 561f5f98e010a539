//! Writing results safely: every output goes to a temporary file in its destination's folder
//! and is renamed into place only when complete, so a failure (or an interrupt) never leaves a
//! truncated file and never destroys an earlier one. Destinations are checked before any work
//! starts: the folder exists and is writable, the name is usable, and no output is one of the
//! run's inputs.

use crate::error::{Error, Result};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary sibling of `path`: hidden, unique to this process and call, in the same folder
/// (so the rename is atomic on one file system). Its name does not grow with the destination's,
/// so a name that fits the file system also fits its temporary file.
fn temporary_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = format!(".lucent-{}-{n}.partial", std::process::id());
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => dir.join(name),
        None => PathBuf::from(name),
    }
}

/// The path as the file system will resolve it: an existing file through its links, a new
/// one through its folder's. Used to compare outputs with inputs.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = fs::canonicalize(dir.unwrap_or(Path::new("."))).ok()?;
    Some(dir.join(name))
}

/// Checks that a file can be written at `path` before any work is done: the name ends in a
/// file name (no trailing slash), its folder exists, no folder is in the way, the folder takes
/// a new file (tried with a real temporary file, which is removed), and the name is one the
/// file system accepts.
pub fn check_file_destination(path: &Path) -> Result<()> {
    let text = path.as_os_str().to_string_lossy();
    if text.ends_with('/') || text.ends_with(std::path::MAIN_SEPARATOR) {
        return Err(Error::input(
            path,
            "output path",
            "it ends in a folder separator, so it names no file",
            "remove the trailing slash, e.g. out/image.exr",
        ));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        return Err(Error::input(
            path,
            "output path",
            "its folder does not exist",
            "create the folder first or choose another path",
        ));
    }
    if path.is_dir() {
        return Err(Error::input(
            path,
            "output path",
            "a folder of that name is in the way",
            "choose another file name",
        ));
    }
    // Most file systems take names of at most 255 bytes (NAME_MAX on Linux).
    if let Some(name) = path.file_name()
        && name.len() > 255
    {
        return Err(Error::input(
            path,
            "output path",
            format!("the file name is {} bytes long", name.len()),
            "use a file name of at most 255 bytes",
        ));
    }
    let tmp = temporary_path(path);
    match fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
    {
        Ok(_) => {
            let _ = fs::remove_file(&tmp);
            Ok(())
        }
        Err(e) => Err(Error::input(
            path,
            "output path",
            format!("its folder does not accept new files ({e})"),
            "choose a folder you can write to",
        )),
    }
}

/// Checks a folder that a command will create or fill: it is a folder or can be made as one
/// (its parent exists); nothing is created.
pub fn check_folder_destination(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::input(
            dir,
            "output folder",
            "a file of that name is in the way",
            "choose another folder name",
        ));
    }
    if !dir.exists() {
        let parent = dir.parent().filter(|d| !d.as_os_str().is_empty());
        if parent.is_some_and(|p| !p.is_dir()) {
            return Err(Error::input(
                dir,
                "output folder",
                "its parent folder does not exist",
                "create the parent folder first or choose another path",
            ));
        }
    }
    Ok(())
}

/// Refuses an output that is one of the inputs (compared after resolving `..` and links), so
/// that `-o scene.toml` or `-o mesh.obj` cannot overwrite what the render reads.
pub fn check_not_an_input(output: &Path, inputs: &[PathBuf]) -> Result<()> {
    let Some(out) = resolved(output) else {
        return Ok(());
    };
    for input in inputs {
        if resolved(input).is_some_and(|i| i == out) {
            return Err(Error::input(
                output,
                "output path",
                format!(
                    "it is the input {}, which writing would destroy",
                    input.display()
                ),
                "choose an output path that is not one of the scene's files",
            ));
        }
    }
    Ok(())
}

/// A file fully written beside its destination, waiting to be moved into place.
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
}

impl Staged {
    /// Writes a temporary sibling of `dest` with `write`, after checking `dest` as
    /// [`check_file_destination`] does; on failure nothing is left behind, and the error names
    /// `dest`, not the temporary file.
    pub fn new(dest: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<Staged> {
        check_file_destination(dest)?;
        let tmp = temporary_path(dest);
        match write(&tmp) {
            Ok(()) => Ok(Staged {
                tmp,
                dest: dest.to_path_buf(),
            }),
            Err(e) => {
                let _ = fs::remove_file(&tmp);
                Err(e.for_file(dest))
            }
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // A staged file that was never committed is removed (after a commit `tmp` is gone).
        let _ = fs::remove_file(&self.tmp);
    }
}

/// Moves staged files into place, all or none: each destination that exists is first kept as
/// a hidden backup, and if any rename fails the ones already done are rolled back, so an EXR
/// and its PNG preview are never left from different renders. (Only a crash between the
/// renames, a few system calls, can still separate them.)
pub fn commit(staged: Vec<Staged>) -> Result<()> {
    let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
    let rollback = |done: &[(PathBuf, Option<PathBuf>)]| {
        for (dest, backup) in done.iter().rev() {
            match backup {
                Some(b) => {
                    let _ = fs::rename(b, dest);
                }
                None => {
                    let _ = fs::remove_file(dest);
                }
            }
        }
    };
    for s in &staged {
        let backup = if s.dest.is_file() {
            let b = temporary_path(&s.dest);
            if let Err(e) = fs::hard_link(&s.dest, &b) {
                rollback(&done);
                return Err(Error::io(&s.dest, "could not keep the earlier file", e));
            }
            Some(b)
        } else {
            None
        };
        if let Err(e) = fs::rename(&s.tmp, &s.dest) {
            if let Some(b) = &backup {
                let _ = fs::remove_file(b);
            }
            rollback(&done);
            return Err(Error::io(
                &s.dest,
                "could not move the finished file into place (no output was changed)",
                e,
            ));
        }
        done.push((s.dest.clone(), backup));
    }
    for (_, backup) in done {
        if let Some(b) = backup {
            let _ = fs::remove_file(b);
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let staged = Staged::new(path, |tmp| {
        fs::write(tmp, bytes).map_err(|e| Error::io(path, "could not write", e))
    })?;
    commit(vec![staged])
}

/// Writes `text` to `path` atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_second_rename_restores_the_first_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.exr");
        let b = dir.path().join("b.png");
        fs::write(&a, "old a").unwrap();
        let sa = Staged::new(&a, |t| {
            fs::write(t, "new a").map_err(|e| Error::io(t, "w", e))
        })
        .unwrap();
        let sb = Staged::new(&b, |t| {
            fs::write(t, "new b").map_err(|e| Error::io(t, "w", e))
        })
        .unwrap();
        // A non-empty folder at b's destination makes its rename fail after a's succeeded.
        fs::create_dir(&b).unwrap();
        fs::write(b.join("x"), "").unwrap();
        assert!(commit(vec![sa, sb]).is_err());
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        // Nothing temporary is left behind.
        let names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn outputs_that_resolve_to_inputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scene.toml");
        fs::write(&input, "").unwrap();
        fs::create_dir(dir.path().join("sub")).unwrap();
        let via_dots = dir.path().join("sub/../scene.toml");
        assert!(check_not_an_input(&via_dots, std::slice::from_ref(&input)).is_err());
        let link = dir.path().join("link.exr");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        assert!(check_not_an_input(&link, std::slice::from_ref(&input)).is_err());
        assert!(check_not_an_input(&dir.path().join("out.exr"), &[input]).is_ok());
    }
}
