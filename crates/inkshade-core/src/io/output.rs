//! Writing files atomically: the output goes to a temporary file beside the target, which is
//! renamed into place only once everything is written and flushed. A failed or interrupted run
//! therefore never leaves a half-written file, and an older file of the same name stays intact.
//! The command-line tool and the viewer write every image, SVG, style and CSV through here.

use std::io::Write;
use std::path::{Path, PathBuf};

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

/// The temporary sibling of `path` used while writing it (hidden, tagged with the process id).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "inkshade".to_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes what `write` produces to `path` atomically (a buffered temporary file in the same
/// folder, flushed and renamed into place). When `write` fails nothing is left behind.
///
/// # Errors
/// [`OutputError`] when the folder does not exist, the file cannot be created or renamed, or
/// `write` fails (its message is kept).
pub fn write_atomic(
    path: &Path,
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
    let tmp = temp_path(path);
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&tmp)
            .map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
        let mut buf = std::io::BufWriter::new(file);
        write(&mut buf).map_err(|e| format!("{e:#}"))?;
        let file = buf
            .into_inner()
            .map_err(|e| format!("cannot finish {}: {}", tmp.display(), e.error()))?;
        // Best effort: some file systems refuse fsync, and the rename is what makes it atomic.
        file.sync_all().ok();
        std::fs::rename(&tmp, path)
            .map_err(|e| format!("cannot move the finished file into place: {e}"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(fail)
}

/// Encodes a `width` x `height` sRGB RGBA8 image (rows from the top, straight alpha) as PNG
/// into `out`, with fast compression (encoding should not cost more than rendering).
///
/// # Errors
/// When the size does not match the pixels, or the writer fails.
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
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |out| encode_png(out, width, height, rgba8))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("inkshade-output-{}", std::process::id()));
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
}
