//! Atomic PNG and text output: write a temporary file beside the target, then rename it, so a
//! reader never sees half a file and a failed write leaves any old file intact.

use std::path::Path;

use inkshade_core::io::output;

use crate::error::ViewerError;

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
///
/// # Errors
/// A message naming the file and the I/O error.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    output::write_atomic(path, |out| Ok(out.write_all(bytes)?)).map_err(|e| e.to_string())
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
    output::write_png(path, width, height, rgba8).map_err(|e| ViewerError::Png {
        path: path.to_path_buf(),
        message: e.message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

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
        let tmp = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with(".rt.png."));
        assert!(!tmp, "no temporary file is left");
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
