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
    /// `NAME.png` per model. Default: `MODEL_NAME.png` in the current folder (e.g.
    /// `bunny.png` for `models/bunny.obj`; for a batch, one such file per model).
    #[arg(short, long, value_name = "OUT.png|DIR/")]
    pub output: Option<PathBuf>,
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
        let is_dir = self.output.as_ref().is_some_and(|o| {
            let out = o.to_string_lossy();
            out.ends_with('/') || out.ends_with(std::path::MAIN_SEPARATOR) || o.is_dir()
        });
        self.models.len() > 1 || is_dir || self.models.iter().any(|m| is_glob(m))
    }

    /// The output of a single render: `-o`, or `MODEL_NAME.png` in the current folder.
    pub fn single_output(&self, spec: &str) -> PathBuf {
        self.output
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{}.png", output_stem(spec))))
    }
}

/// The file name a model's picture gets without `-o`: the file's stem, or the built-in's name
/// with `:` made `_` (`sphere:64` gives `sphere_64`).
pub fn output_stem(spec: &str) -> String {
    let stem = Path::new(spec)
        .file_stem()
        .map_or_else(|| spec.to_owned(), |s| s.to_string_lossy().into_owned());
    let clean: String = stem
        .chars()
        .map(|c| {
            if matches!(c, ':' | '/' | '\\') || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if clean.is_empty() || clean == "." || clean == ".." {
        "model".to_owned()
    } else {
        clean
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

/// Warns, once each, about the flags that change nothing in this render: an SVG always has
/// lines, a PNG ignores the SVG flags.
pub fn warn_unused(cmd: &RenderCmd, style: &inkshade_core::style::Style, svg: bool) {
    let mut warnings = Vec::new();
    if svg {
        let mut lines_on = style.clone();
        lines_on.lines.enabled = true;
        if cmd.render.no_lines {
            warnings.push("--no-lines has no effect on SVG output, which is its lines".to_owned());
        }
        warnings.extend(cmd.render.unused(&lines_on, false));
    } else {
        warnings.extend(cmd.render.unused(style, false));
        warnings.extend(crate::svg_out::unused_for_raster(&cmd.svg, "PNG"));
    }
    crate::render_args::warn_once(warnings);
}

/// Whether a MODEL argument is a glob pattern rather than a path.
pub fn is_glob(s: &str) -> bool {
    s.contains(['*', '?', '[']) && !Path::new(s).exists()
}
