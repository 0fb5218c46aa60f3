//! Writing files atomically: the output goes to a temporary file beside the target, which is
//! renamed into place only once everything is written and flushed. A failed or interrupted run
//! therefore never leaves a half-written file, and an older file of the same name stays intact.
//! The command-line tool and the viewer write every image, SVG, style and CSV through here.
//!
//! Around that rule:
//! - **Signals.** A process that is stopped by a signal cannot unwind, so every temporary file
//!   being written is registered here, and a signal handler calls [`abandon_pending_writes`]
//!   to delete them before the process exits. After that call no new temporary file is
//!   created and no rename happens, so a killed run never corrupts or half-writes an output.
//! - **Stale temporaries.** A run killed with `SIGKILL` (which no handler sees) leaves its
//!   `.NAME.PID.tmp` behind. The first write into a folder removes such files whose process
//!   no longer exists (checked through `/proc` where the system has it; elsewhere they stay).
//! - **What may be replaced.** An existing read-only file is refused unless
//!   [`WriteOptions::force`] is set, as `cp` refuses without `-f`; a device, FIFO or socket is
//!   always refused, because renaming over it would not write to it, and writing into it is not
//!   what an image output means.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Boxed error of a writer callback.
pub type WriteError = Box<dyn std::error::Error + Send + Sync>;

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct OutputError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What went wrong, and what to do.
    pub message: String,
}

/// How [`write_atomic_with`] treats an existing file at the target path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct WriteOptions {
    /// Replace an existing read-only file (the command line's `--force`). Off by default.
    pub force: bool,
}

impl WriteOptions {
    /// Options with [`WriteOptions::force`] set as given.
    pub fn with_force(force: bool) -> Self {
        Self { force }
    }
}

/// Temporary files being written, and whether the process is going down.
struct Pending {
    temps: Vec<PathBuf>,
    abandoned: bool,
    /// Folders already swept for stale temporaries (few: a vector is enough).
    swept: Vec<PathBuf>,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending {
    temps: Vec::new(),
    abandoned: false,
    swept: Vec::new(),
});

fn pending() -> MutexGuard<'static, Pending> {
    // A panic while the lock was held cannot leave the list inconsistent (every update is one
    // push or remove), so a poisoned lock is used as it is.
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Deletes every temporary file this process is writing, and makes later writes fail instead
/// of creating new ones. For a signal handler, just before the process exits: the targets keep
/// their previous contents (or stay absent). Returns how many files were removed.
pub fn abandon_pending_writes() -> usize {
    let mut p = pending();
    p.abandoned = true;
    let temps = std::mem::take(&mut p.temps);
    // Removed under the lock: a writer creates its file and renames it under the lock too, so
    // none can appear or be renamed in between, and once `abandoned` is set none will.
    temps
        .iter()
        .filter(|t| std::fs::remove_file(t).is_ok())
        .count()
}

const TEMP_SUFFIX: &str = ".tmp";

/// The temporary sibling of `path` used while writing it (hidden, tagged with the process id).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "inkshade".to_owned());
    path.with_file_name(format!(".{name}.{}{TEMP_SUFFIX}", std::process::id()))
}

/// The process id in a temporary file name made by [`temp_path`], or `None` for any other name.
fn temp_owner(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?.strip_suffix(TEMP_SUFFIX)?;
    let (target, pid) = rest.rsplit_once('.')?;
    if target.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Whether process `pid` is alive, or `None` where that cannot be told (no `/proc`).
fn process_alive(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// Removes the temporary files in `dir` left by runs that were killed (their process is gone).
/// Returns how many were removed.
pub fn remove_stale_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        if pid == me || process_alive(pid) != Some(false) {
            continue;
        }
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if is_file && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Refuses a target that must not be replaced: a folder, a device, FIFO or socket, and a
/// read-only file unless `force`.
fn check_target(path: &Path, force: bool) -> Result<(), String> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    if meta.is_dir() {
        return Err(
            "is a folder; give a file name (e.g. out.png), or a folder ending in / \
                    where the command writes frames"
                .into(),
        );
    }
    if !meta.is_file() {
        return Err(
            "is not a regular file (a device, FIFO or socket); outputs are written \
                    to regular files only - give a file path"
                .into(),
        );
    }
    if meta.permissions().readonly() && !force {
        return Err(
            "exists and is read-only; pass --force to replace it, or choose another \
                    name"
                .into(),
        );
    }
    Ok(())
}

/// Writes what `write` produces to `path` atomically (a buffered temporary file in the same
/// folder, flushed and renamed into place). When `write` fails nothing is left behind. An
/// existing read-only file is refused ([`write_atomic_with`] can allow it).
///
/// # Errors
/// [`OutputError`] when the folder does not exist, the target must not be replaced, the file
/// cannot be created or renamed, or `write` fails (its message is kept).
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<(), WriteError>,
) -> Result<(), OutputError> {
    write_atomic_with(path, WriteOptions::default(), write)
}

/// [`write_atomic`] with options.
///
/// # Errors
/// As [`write_atomic`]; with [`WriteOptions::force`], a read-only file is replaced.
pub fn write_atomic_with(
    path: &Path,
    options: WriteOptions,
    write: impl FnOnce(&mut dyn Write) -> Result<(), WriteError>,
) -> Result<(), OutputError> {
    let fail = |message: String| OutputError {
        path: path.to_path_buf(),
        message,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(fail(format!(
            "the folder {} does not exist; create it first",
            dir.display()
        )));
    }
    if path.file_name().is_none() {
        return Err(fail(
            "not a file name; give a path that ends in a file".into(),
        ));
    }
    check_target(path, options.force).map_err(fail)?;
    let tmp = temp_path(path);
    let interrupted = || fail("interrupted; the file was not written".into());
    let file = {
        let mut p = pending();
        if p.abandoned {
            return Err(interrupted());
        }
        if !p.swept.iter().any(|d| d == dir) {
            p.swept.push(dir.to_path_buf());
            remove_stale_temps(dir);
        }
        let file = std::fs::File::create(&tmp)
            .map_err(|e| fail(format!("cannot create {}: {e}", tmp.display())))?;
        p.temps.push(tmp.clone());
        file
    };
    let result = (|| -> Result<(), String> {
        let mut buf = std::io::BufWriter::new(file);
        write(&mut buf).map_err(|e| format!("{e:#}"))?;
        let file = buf
            .into_inner()
            .map_err(|e| format!("cannot finish {}: {}", tmp.display(), e.error()))?;
        // Best effort: some file systems refuse fsync, and the rename is what makes it atomic.
        file.sync_all().ok();
        Ok(())
    })();
    // The rename happens under the lock, so a signal handler that abandons the writes either
    // runs before it (and the target is untouched) or after it (and the file is complete).
    let mut p = pending();
    if p.abandoned {
        drop(p);
        return Err(interrupted());
    }
    p.temps.retain(|t| t != &tmp);
    let result = result.and_then(|()| {
        std::fs::rename(&tmp, path)
            .map_err(|e| format!("cannot move the finished file into place: {e}"))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    drop(p);
    result.map_err(fail)
}

/// Encodes a `width` x `height` sRGB RGBA8 image (rows from the top, straight alpha) as PNG
/// into `out`, with fast compression (encoding should not cost more than rendering).
///
/// # Errors
/// When the size does not match the pixels, or the writer fails.
#[cfg(feature = "io")]
pub fn encode_png(
    out: &mut dyn Write,
    width: u32,
    height: u32,
    rgba8: &[u8],
) -> Result<(), WriteError> {
    let want = width as usize * height as usize * 4;
    if width == 0 || height == 0 || rgba8.len() != want {
        return Err(format!(
            "a {width}x{height} image needs {want} bytes of RGBA, got {}",
            rgba8.len()
        )
        .into());
    }
    let mut enc = png::Encoder::new(out, width, height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut w = enc.write_header()?;
    w.write_image_data(rgba8)?;
    w.finish()?;
    Ok(())
}

/// Writes an RGBA8 image as a PNG file, atomically.
///
/// # Errors
/// As [`write_atomic`] and [`encode_png`].
#[cfg(feature = "io")]
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |out| encode_png(out, width, height, rgba8))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `name` in a folder of its own (tests run in parallel, and some count the files of
    /// their folder).
    fn scratch(name: &str) -> PathBuf {
        let tag = name.replace('/', "_");
        let dir = std::env::temp_dir()
            .join(format!("inkshade-output-{}", std::process::id()))
            .join(tag);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let path = scratch("keep.txt");
        write_atomic(&path, |o| Ok(o.write_all(b"old")?)).unwrap();
        let e = write_atomic(&path, |o| {
            o.write_all(b"half")?;
            Err("stopped".into())
        })
        .unwrap_err();
        assert!(e.to_string().contains("stopped"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let dir = path.parent().unwrap();
        let leftovers = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .count();
        assert_eq!(leftovers, 0);
    }

    #[test]
    #[cfg(feature = "io")]
    fn png_round_trips_and_bad_sizes_are_errors() {
        let path = scratch("px.png");
        let rgba = [255, 0, 0, 255, 0, 255, 0, 128];
        write_png(&path, 2, 1, &rgba).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (2, 1));
        assert_eq!(&buf[..8], &rgba);
        assert!(write_png(&path, 3, 1, &rgba).is_err());
        assert!(write_png(&path, 0, 0, &[]).is_err());
        let missing = scratch("no/such/folder/x.png");
        let e = write_png(&missing, 2, 1, &rgba).unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
    }

    #[test]
    fn temp_names_round_trip_and_others_are_left_alone() {
        let t = temp_path(Path::new("out/frame.png"));
        let name = t.file_name().unwrap().to_str().unwrap();
        assert_eq!(temp_owner(name), Some(std::process::id()));
        for other in [
            ".png.tmp",
            "frame.png",
            ".x.12a.tmp",
            "..12.tmp",
            ".x.12.tmpx",
            ".x..tmp",
        ] {
            assert_eq!(temp_owner(other), None, "{other}");
        }
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = scratch("stale").with_extension("d");
        std::fs::create_dir_all(&dir).unwrap();
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let _ = std::fs::remove_file(e.path());
        }
        if process_alive(1).is_none() {
            eprintln!("skipped: no /proc to tell dead processes");
            return;
        }
        // A pid above the kernel's limit (4194304) is never alive.
        let dead = dir.join(".out.png.4194999.tmp");
        let live = dir.join(format!(".out.png.{}.tmp", std::process::id()));
        let mine = dir.join("notes.tmp");
        for p in [&dead, &live, &mine] {
            std::fs::write(p, b"x").unwrap();
        }
        assert_eq!(remove_stale_temps(&dir), 1);
        assert!(!dead.exists() && live.exists() && mine.exists());
    }

    #[test]
    fn read_only_files_need_force_and_special_files_are_refused() {
        let path = scratch("ro.txt");
        let _ = std::fs::remove_file(&path);
        write_atomic(&path, |o| Ok(o.write_all(b"old")?)).unwrap();
        let mut perm = std::fs::metadata(&path).unwrap().permissions();
        perm.set_readonly(true);
        std::fs::set_permissions(&path, perm).unwrap();
        let e = write_atomic(&path, |o| Ok(o.write_all(b"new")?)).unwrap_err();
        assert!(e.to_string().contains("--force"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        write_atomic_with(&path, WriteOptions::with_force(true), |o| {
            Ok(o.write_all(b"new")?)
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        #[cfg(unix)]
        {
            let e = write_atomic(Path::new("/dev/null"), |o| Ok(o.write_all(b"x")?)).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
    }
}
