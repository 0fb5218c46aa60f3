//! `inkshade render`: one model to one image ([`single`]), or several into a folder
//! ([`batch`]). This file holds what both share: the arguments and the checks on them.

pub mod batch;
pub mod single;

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;

use crate::render_args::RenderArgs;

/// Arguments of `inkshade render`.
#[derive(Args, Debug)]
pub struct RenderCmd {
    /// Model files (.obj, .ply, .stl, .gltf, .glb), globs (`models/*.ply`), or built-ins:
    /// sphere, torus, cube, cube-unwelded, knot, blob (`NAME:N` sets the resolution).
    /// Default: knot. Several models render in a batch into the folder given by `-o DIR/`.
    #[arg(value_name = "MODEL")]
    pub models: Vec<String>,
    /// Output image; the format follows the extension: .png (raster) or .svg (vector, with
    /// exact hidden-line removal). For a batch, a folder (ending in `/`) that receives one
    /// `NAME.png` per model.
    #[arg(
        short,
        long,
        value_name = "OUT.png|DIR/",
        default_value = "inkshade.png"
    )]
    pub output: PathBuf,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub svg: crate::svg_out::SvgArgs,
}

impl RenderCmd {
    /// Whether this is a batch: several models, a glob, or an output folder.
    pub fn is_batch(&self) -> bool {
        let out = self.output.to_string_lossy();
        let is_dir =
            out.ends_with('/') || out.ends_with(std::path::MAIN_SEPARATOR) || self.output.is_dir();
        self.models.len() > 1 || is_dir || self.models.iter().any(|m| is_glob(m))
    }
}

/// Checks that `path` has an extension this command can write.
pub fn check_output(path: &Path) -> Result<()> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png" | "svg") => Ok(()),
        Some(other) => bail!(
            "{}: cannot write .{other} files; use .png (raster) or .svg (vector)",
            path.display()
        ),
        None => bail!(
            "{}: the output needs an extension that names the format (.png or .svg)",
            path.display()
        ),
    }
}

/// Whether a MODEL argument is a glob pattern rather than a path.
pub fn is_glob(s: &str) -> bool {
    s.contains(['*', '?', '[']) && !Path::new(s).exists()
}
