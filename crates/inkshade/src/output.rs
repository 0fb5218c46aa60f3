//! Writing outputs atomically: a failed or interrupted run never leaves a half-written file.
//! Thin `anyhow` wrappers of [`inkshade_core::io::output`], which the viewer shares.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use inkshade_core::io::output::{self, WriteOptions};

static FORCE: AtomicBool = AtomicBool::new(false);

/// Sets whether read-only outputs may be replaced (the global `--force`).
pub fn set_force(force: bool) {
    FORCE.store(force, Ordering::Relaxed);
}

fn options() -> WriteOptions {
    WriteOptions::with_force(FORCE.load(Ordering::Relaxed))
}

/// Writes `write`'s output to `path` through a temporary file in the same folder, renamed into
/// place only once everything is written and flushed.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    output::write_atomic_with(path, options(), |out| write(out).map_err(Into::into))?;
    Ok(())
}

/// Encodes RGBA8 pixels as PNG into `out`.
pub fn encode_png(out: &mut dyn Write, width: u32, height: u32, rgba8: &[u8]) -> Result<()> {
    output::encode_png(out, width, height, rgba8).map_err(|e| anyhow::anyhow!("PNG: {e}"))
}

/// Writes an RGBA8 image as a PNG file, atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> Result<()> {
    output::write_atomic_with(path, options(), |out| {
        output::encode_png(out, width, height, rgba8)
    })
    .with_context(|| format!("cannot write {}", path.display()))
}
