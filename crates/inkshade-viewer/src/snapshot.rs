//! Atomic PNG and text output: write a temporary file beside the target, then rename it, so a
//! reader never sees half a file and a failed write leaves any old file intact.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::ViewerError;

/// The temporary sibling of `path` used while writing it.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "inkshade".to_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
///
/// # Errors
/// A message naming the file and the I/O error.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}

/// Encodes a `width` × `height` sRGB RGBA8 image (rows from the top, straight alpha) as PNG and
/// writes it to `path` atomically: a temporary file beside it, then a rename.
///
/// # Errors
/// [`ViewerError::Png`] when the size does not match the pixels, or encoding or writing fails.
pub fn write_png_atomic(
    path: &Path,
    width: u32,
    height: u32,
    rgba8: &[u8],
) -> Result<(), ViewerError> {
    let err = |message: String| ViewerError::Png {
        path: path.to_path_buf(),
        message,
    };
    let want = width as usize * height as usize * 4;
    if width == 0 || height == 0 || rgba8.len() != want {
        return Err(err(format!(
            "{width}x{height} needs {want} bytes of RGBA, got {}",
            rgba8.len()
        )));
    }
    let mut encoded = Vec::with_capacity(want / 4 + 1024);
    {
        let mut enc = png::Encoder::new(&mut encoded, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        // Fast compression: a screenshot should not stall the viewer.
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().map_err(|e| err(e.to_string()))?;
        w.write_image_data(rgba8).map_err(|e| err(e.to_string()))?;
        w.finish().map_err(|e| err(e.to_string()))?;
    }
    write_atomic(path, &encoded).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("inkshade-viewer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn png_round_trips_and_leaves_no_temp_file() {
        let path = scratch("rt.png");
        let (w, h) = (3u32, 2u32);
        let px: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 % 256) as u8).collect();
        write_png_atomic(&path, w, h, &px).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(&buf[..info.buffer_size()], &px[..]);
        assert!(!temp_path(&path).exists());
    }

    #[test]
    fn wrong_size_is_refused_and_old_file_kept() {
        let path = scratch("keep.png");
        std::fs::write(&path, b"old").unwrap();
        let e = write_png_atomic(&path, 4, 4, &[0; 10]).unwrap_err();
        assert!(e.to_string().contains("keep.png"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        // A folder that does not exist: the error names the file, nothing is left behind.
        let bad = scratch("no/such/dir/x.png");
        let e = write_png_atomic(&bad, 1, 1, &[0; 4]).unwrap_err();
        assert!(e.to_string().contains("x.png"), "{e}");
    }
}
