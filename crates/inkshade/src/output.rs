//! Writing outputs atomically: a failed or interrupted run never leaves a half-written file.
//! Thin `anyhow` wrappers of [`inkshade_core::io::output`], which the viewer shares.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use inkshade_core::io::output;

/// Writes `write`'s output to `path` through a temporary file in the same folder, renamed into
/// place only once everything is written and flushed.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    output::write_atomic(path, |out| write(out).map_err(Into::into))?;
    Ok(())
}

/// Encodes RGBA8 pixels as PNG into `out`.
pub fn encode_png(out: &mut dyn Write, width: u32, height: u32, rgba8: &[u8]) -> Result<()> {
    output::encode_png(out, width, height, rgba8).map_err(|e| anyhow::anyhow!("PNG: {e}"))
}

/// Writes an RGBA8 image as a PNG file, atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> Result<()> {
    output::write_png(path, width, height, rgba8)
        .with_context(|| format!("cannot write {}", path.display()))
}
