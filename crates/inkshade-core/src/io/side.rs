//! Side files: the `.mtl`, `.bin` and texture files a model names, and the one rule for reading
//! them.
//!
//! A model file comes from anywhere (a download, an e-mail), so the names inside it are not
//! trusted. **A model may reference only files inside its own folder or below it.** Every loader
//! resolves every reference through [`SideFiles::resolve`], which
//!
//! 1. joins the name to the folder it is relative to (the model's folder, or an `.mtl` file's
//!    folder for its textures) and normalises `.` and `..` *lexically*, as URIs do, and refuses
//!    the result when it leaves the model's folder. This happens before the file system is
//!    touched, so a hostile model cannot even learn whether `/etc/shadow` or `../../secret`
//!    exists, or how big it is;
//! 2. canonicalises the path (following symbolic links) and refuses it when the real file lies
//!    outside the canonical model folder, so a link inside the folder cannot lead out;
//! 3. and [`SideFiles::read`] then reads only a regular file (never a FIFO, which would block,
//!    or `/dev/zero`, which never ends), at most [`LoadOptions::max_file_bytes`] of it.
//!
//! Absolute paths, `file://` URIs and percent-encoded `%2E%2E%2F` are not special cases: the
//! loaders decode a reference into a path first, and the path is then inside or it is not.
//! [`LoadOptions::allow_outside_refs`] turns steps 1 and 2 off (the CLI's
//! `--allow-outside-refs`) for a trusted model that really does share files with its
//! neighbours; step 3 always applies.
//!
//! Refusals are messages that quote the reference as the model wrote it (through
//! [`display_name`]) and say how to allow it. Messages never quote what a side file holds or how
//! big it is, only what the model itself declares, so even an allowed outside reference cannot
//! turn the loader into a way to probe other files.

use std::cell::OnceCell;
use std::io::Read as _;
use std::path::{Component, Path, PathBuf};

use super::{LoadOptions, display_name};

/// Where side files are looked for, and whether references may leave the model's folder.
pub(crate) struct SideFiles {
    /// The model's folder, absolute and lexically normalised.
    root: PathBuf,
    /// The model's folder with symbolic links resolved, computed on first use.
    real_root: OnceCell<Option<PathBuf>>,
    allow_outside: bool,
    max_file_bytes: u64,
}

/// A side file that passed the containment checks.
#[derive(Clone, Debug)]
pub(crate) struct SideFile {
    /// The path as the model names it, absolute and lexically normalised (relative references
    /// in this file, such as an `.mtl` file's textures, resolve against its parent).
    pub lexical: PathBuf,
    /// The canonical path, symbolic links resolved: what is read, and the key that makes
    /// `./a.png` and `././a.png` one file.
    pub real: PathBuf,
}

/// Why a side file was not read.
#[derive(Debug)]
pub(crate) enum SideError {
    /// The reference leaves the model's folder; `link` when only the canonical check (a
    /// symbolic link) found that.
    Outside { link: bool },
    /// The file could not be opened or read (missing, no permission, ...).
    Io(std::io::Error),
    /// The path names a FIFO, a device, a socket or a folder.
    NotRegular,
    /// The file is larger than the per-file limit, which is quoted.
    TooLarge(u64),
}

/// `path` with `.` dropped and `..` applied to the component before it (never above the root),
/// without touching the file system.
pub(crate) fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => out.push(c.as_os_str()),
            Component::CurDir => {}
            Component::ParentDir => {
                let last_is_name =
                    matches!(out.components().next_back(), Some(Component::Normal(_)));
                if last_is_name {
                    out.pop();
                } else if !out.has_root() {
                    // A relative path that climbs: keep the `..` (only for relative inputs).
                    out.push("..");
                }
            }
            Component::Normal(name) => out.push(name),
        }
    }
    out
}

impl SideFiles {
    /// The side-file rules for the model at `model_path` (which need not exist when the model
    /// names no side files).
    pub(crate) fn new(model_path: &Path, opts: &LoadOptions) -> Self {
        let dir = match model_path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        Self {
            root: normalize(&abs),
            real_root: OnceCell::new(),
            allow_outside: opts.allow_outside_refs,
            max_file_bytes: opts.max_file_bytes,
        }
    }

    /// The model's folder, absolute and lexically normalised: the base for references in the
    /// model file itself.
    pub(crate) fn root(&self) -> &Path {
        &self.root
    }

    /// The most bytes read from one side file.
    #[cfg(feature = "io")]
    pub(crate) fn max_file_bytes(&self) -> u64 {
        self.max_file_bytes
    }

    /// Resolves `name` (already decoded into a path: `%20` and `file://` undone) relative to
    /// `base`, an absolute folder ([`Self::root`], or an `.mtl` file's folder), and checks that it
    /// stays inside the model's folder (see the module docs).
    pub(crate) fn resolve(&self, base: &Path, name: &str) -> Result<SideFile, SideError> {
        let lexical = normalize(&base.join(name));
        if !self.allow_outside && !lexical.starts_with(&self.root) {
            // Refused before any system call, so nothing about the outside path is probed.
            return Err(SideError::Outside { link: false });
        }
        let real = std::fs::canonicalize(&lexical).map_err(SideError::Io)?;
        if !self.allow_outside {
            let real_root = self
                .real_root
                .get_or_init(|| std::fs::canonicalize(&self.root).ok());
            match real_root {
                Some(r) if real.starts_with(r) => {}
                _ => return Err(SideError::Outside { link: true }),
            }
        }
        Ok(SideFile { lexical, real })
    }

    /// Reads a resolved side file: only a regular file, and at most `limit` bytes (when given)
    /// and [`LoadOptions::max_file_bytes`]. With a `limit`, a longer file is cut at `limit`
    /// bytes (a glTF buffer needs only the bytes it declares); without one, a file over the
    /// per-file limit is refused.
    pub(crate) fn read(&self, file: &SideFile, limit: Option<u64>) -> Result<Vec<u8>, SideError> {
        read_regular(&file.real, limit, self.max_file_bytes)
    }
}

/// Reads `path` if it is a regular file, at most `limit` bytes (cut) and at most `max` bytes
/// (refused beyond). The type is checked before the file is opened, so a FIFO never blocks.
pub(crate) fn read_regular(
    path: &Path,
    limit: Option<u64>,
    max: u64,
) -> Result<Vec<u8>, SideError> {
    let meta = std::fs::metadata(path).map_err(SideError::Io)?;
    if !meta.is_file() {
        return Err(SideError::NotRegular);
    }
    let want = limit.map_or(meta.len(), |l| l.min(meta.len()));
    if want > max {
        return Err(SideError::TooLarge(max));
    }
    let file = std::fs::File::open(path).map_err(SideError::Io)?;
    // Checked again on the open file: the path may have been swapped since.
    if !file.metadata().map_err(SideError::Io)?.is_file() {
        return Err(SideError::NotRegular);
    }
    let mut data = Vec::new();
    let cap = usize::try_from(want).map_err(|_| SideError::TooLarge(max))?;
    data.try_reserve_exact(cap).map_err(|_| {
        SideError::Io(std::io::Error::new(
            std::io::ErrorKind::OutOfMemory,
            "not enough memory to read it",
        ))
    })?;
    let read_max = limit
        .unwrap_or(max.saturating_add(1))
        .min(max.saturating_add(1));
    file.take(read_max)
        .read_to_end(&mut data)
        .map_err(SideError::Io)?;
    if data.len() as u64 > max {
        // The file grew while it was read.
        return Err(SideError::TooLarge(max));
    }
    Ok(data)
}

/// How a reference is quoted: as the model wrote it, and as decoded when that differs.
pub(crate) fn quote_ref(written: &str, decoded: &str) -> String {
    if written == decoded {
        format!("'{}'", display_name(written))
    } else {
        format!(
            "'{}' (decoded: '{}')",
            display_name(written),
            display_name(decoded)
        )
    }
}

impl SideError {
    /// A message for `what` (e.g. `"buffer file"`, `"texture"`) named by `quoted` (from
    /// [`quote_ref`]); `hint` says where the file should be when it is missing.
    pub(crate) fn describe(&self, what: &str, quoted: &str, hint: &str) -> String {
        match self {
            SideError::Outside { link: false } => format!(
                "{what} {quoted} refused: it lies outside the model's folder; pass \
                 --allow-outside-refs to read it"
            ),
            SideError::Outside { link: true } => format!(
                "{what} {quoted} refused: it lies outside the model's folder; pass \
                 --allow-outside-refs to read it (a symbolic link leads out of the folder)"
            ),
            SideError::Io(e) => format!("cannot read {what} {quoted} ({e}); {hint}"),
            SideError::NotRegular => {
                format!("{what} {quoted} is not a regular file (a FIFO, device or folder); {hint}")
            }
            SideError::TooLarge(max) => format!(
                "{what} {quoted} is larger than the limit of {max} bytes for one file \
                 (LoadOptions::max_file_bytes); make it smaller"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_is_lexical() {
        assert_eq!(
            normalize(Path::new("/a/b/../c/./d")),
            PathBuf::from("/a/c/d")
        );
        assert_eq!(normalize(Path::new("/a/../../..")), PathBuf::from("/"));
        assert_eq!(normalize(Path::new("a/../../b")), PathBuf::from("../b"));
        assert_eq!(
            normalize(Path::new("/m/./x.png")),
            PathBuf::from("/m/x.png")
        );
    }

    #[test]
    fn outside_names_are_refused_without_touching_the_disk() {
        let opts = LoadOptions::default();
        // The folder does not exist: a refusal cannot come from the file system.
        let side = SideFiles::new(Path::new("/no/such/folder/m.gltf"), &opts);
        for name in ["../x.bin", "/etc/passwd", "a/../../x", "/no/such/x"] {
            assert!(
                matches!(
                    side.resolve(side.root(), name),
                    Err(SideError::Outside { link: false })
                ),
                "{name}"
            );
        }
        // Inside after normalising: resolved, then not found.
        for name in ["sub/../x.bin", "../folder/x.bin", "/no/such/folder/x.bin"] {
            assert!(
                matches!(side.resolve(side.root(), name), Err(SideError::Io(_))),
                "{name}"
            );
        }
        // Prefixes are compared by component: "/no/such/folderX" is not inside "/no/such/folder".
        assert!(matches!(
            side.resolve(side.root(), "../folderX/a"),
            Err(SideError::Outside { .. })
        ));
    }
}
