//! Model loaders: OBJ, PLY, STL and glTF 2.0, each into one [`Mesh`].
//!
//! Every loader returns [`LoadError`] on bad input and never panics. Errors name the file, the
//! place (line or byte offset) and what is wrong, and say what to do.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::mesh::Mesh;

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// No particular place (the whole file, or a missing file).
    None,
    /// A 1-based line number, for text formats.
    Line(usize),
    /// A 0-based byte offset, for binary formats.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::None => Ok(()),
            Location::Line(l) => write!(f, ":{l}"),
            Location::Byte(b) => write!(f, ": byte {b}"),
        }
    }
}

/// A model could not be loaded.
///
/// Displayed as `PATH[:LINE | : byte N]: MESSAGE`, where the message says what is wrong and what
/// to do about it.
#[derive(Debug, thiserror::Error)]
#[error("{}{location}: {message}", path.display())]
pub struct LoadError {
    /// The file that failed.
    pub path: PathBuf,
    /// Where in the file.
    pub location: Location,
    /// What is wrong, and what to do.
    pub message: String,
}

impl LoadError {
    /// A new error at `location` in `path`.
    pub fn new(path: impl Into<PathBuf>, location: Location, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            location,
            message: message.into(),
        }
    }

    /// An I/O error on `path`, with a hint for the common cases.
    pub fn io(path: impl Into<PathBuf>, err: &std::io::Error) -> Self {
        let hint = match err.kind() {
            std::io::ErrorKind::NotFound => {
                " (check the path; built-in models are sphere, torus, cube, knot, blob)"
            }
            std::io::ErrorKind::PermissionDenied => " (check the file's permissions)",
            _ => "",
        };
        Self::new(path, Location::None, format!("cannot read the file: {err}{hint}"))
    }
}

/// A loaded model and what the loader noticed.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The mesh.
    pub mesh: Mesh,
    /// A human-readable format name, e.g. `"PLY binary big-endian"` or `"glTF binary (.glb)"`.
    pub format: String,
    /// Warnings that did not stop the load (missing .mtl, dropped bad faces, ...).
    pub warnings: Vec<String>,
}

/// Loads the model at `path`, choosing the loader from the extension (and, where the extension
/// is missing or unknown, from the file's first bytes).
///
/// # Errors
/// [`LoadError`] for a missing or unreadable file, an unknown format, or malformed content.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    let _ = path;
    Err(LoadError::new(path, Location::None, "loaders are not wired yet"))
}
