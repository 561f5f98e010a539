//! The one error type of lucent. Every input error names the file, the place in it, what is
//! wrong and what would fix it, in one line.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input (scene, mesh, map, command-line values).
    #[error("{}: {place}: {problem}; fix: {fix}", file.display())]
    Input {
        file: PathBuf,
        place: String,
        problem: String,
        fix: String,
    },
    /// The operating system refused a read or write.
    #[error("{}: {action}: {source}", file.display())]
    Io {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// An image could not be encoded or written.
    #[error("{}: {message}", file.display())]
    Output { file: PathBuf, message: String },
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn input(
        file: &Path,
        place: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        Error::Input {
            file: file.to_path_buf(),
            place: place.into(),
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    /// The same error, about `file` (a write to a temporary file is reported as a write to
    /// its destination).
    pub fn for_file(self, file: &Path) -> Self {
        let file = file.to_path_buf();
        match self {
            Error::Input {
                place,
                problem,
                fix,
                ..
            } => Error::Input {
                file,
                place,
                problem,
                fix,
            },
            Error::Io { action, source, .. } => Error::Io {
                file,
                action,
                source,
            },
            Error::Output { message, .. } => Error::Output { file, message },
        }
    }

    /// The same input error with its place and fix rewritten (other kinds unchanged).
    pub fn reworded(
        self,
        place: impl FnOnce(String) -> String,
        fix: impl FnOnce(String) -> String,
    ) -> Self {
        match self {
            Error::Input {
                file,
                place: p,
                problem,
                fix: f,
            } => Error::Input {
                file,
                place: place(p),
                problem,
                fix: fix(f),
            },
            e => e,
        }
    }

    pub fn io(file: &Path, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            file: file.to_path_buf(),
            action,
            source,
        }
    }
}

/// Refuses a path that is missing, a folder, or not a file, naming which.
pub fn check_input_file(path: &Path, what: &str) -> Result<()> {
    let fix = "check the path; paths in a scene are relative to the scene file";
    match std::fs::metadata(path) {
        Err(_) => Err(Error::input(path, what, "the file does not exist", fix)),
        Ok(m) if m.is_dir() => Err(Error::input(
            path,
            what,
            "this is a folder, not a file",
            "name the file inside it",
        )),
        Ok(m) if !m.is_file() => Err(Error::input(path, what, "this is not a regular file", fix)),
        Ok(_) => Ok(()),
    }
}

/// A number as a person reads it: plain in [1e-4, 1e6), in exponent form beyond, and in its
/// own precision (an f32 prints as the f32 it is).
pub fn show<T>(v: T) -> String
where
    T: Into<f64> + Copy + std::fmt::Display + std::fmt::LowerExp,
{
    let x: f64 = v.into();
    if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
