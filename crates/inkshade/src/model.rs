//! Turning a MODEL argument (a file path or a built-in name) into a prepared mesh.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use inkshade_core::Builtin;
use inkshade_core::io::LoadOptions;
use inkshade_core::rescale::{self, Rescale};
use inkshade_core::topology::{CapRefusal, HoleCaps, PrepareOptions, Prepared, prepare};

/// A model ready to render, with what loading it took and found.
pub struct Model {
    /// What the user typed.
    pub spec: String,
    /// The format name, or `built-in NAME`.
    pub format: String,
    /// Triangles and vertices as the file holds them (before clean-up).
    pub file_triangles: usize,
    /// Vertices as the file holds them.
    pub file_vertices: usize,
    /// The prepared mesh with its topology.
    pub prepared: Prepared,
    /// Warnings from the loader.
    pub warnings: Vec<String>,
    /// Time to read and parse.
    pub load_time: Duration,
    /// Time to weld, build adjacency, orient and make normals (and patch the holes).
    pub topology_time: Duration,
    /// How the file's coordinates were changed to render them (see
    /// [`inkshade_core::rescale`]); the identity for ordinary models.
    pub rescale: Rescale,
    /// For an open mesh, its hole patches (which let the renderer cull its back faces where
    /// that is exact), or why it has none; `None` for a closed mesh.
    pub caps: Option<Result<HoleCaps, CapRefusal>>,
}

/// What a model file may read and how large it may expand: flags of every command.
#[derive(clap::Args, Debug, Clone)]
#[command(next_help_heading = "Loading limits")]
pub struct LoadLimits {
    /// Let a model read side files (.mtl, .bin, textures) outside its own folder: absolute
    /// paths, `..`, symbolic links that lead out. Off by default, so that a model from
    /// elsewhere cannot read your files.
    #[arg(long, global = true)]
    pub allow_outside_refs: bool,
    /// The most triangles a model may expand to (after glTF instancing and polygon
    /// splitting); larger models are refused before memory is spent on them.
    #[arg(long, global = true, value_name = "N", default_value_t = LoadOptions::DEFAULT_MAX_TRIANGLES)]
    pub max_triangles: u64,
    /// The most vertices a model may expand to.
    #[arg(long, global = true, value_name = "N", default_value_t = LoadOptions::DEFAULT_MAX_VERTICES)]
    pub max_vertices: u64,
    /// The most decoded texture memory a model may use, over all its images, in MiB (each
    /// image counts width x height x 4 bytes, checked before it is decoded).
    #[arg(long, global = true, value_name = "MIB", default_value_t = LoadOptions::DEFAULT_MAX_TEXTURE_BYTES >> 20)]
    pub max_texture_mb: u64,
}

impl LoadLimits {
    /// The loader options these flags ask for.
    pub fn options(&self) -> LoadOptions {
        let mut o = LoadOptions::default();
        o.allow_outside_refs = self.allow_outside_refs;
        o.max_triangles = self.max_triangles;
        o.max_vertices = self.max_vertices;
        o.max_texture_bytes = self.max_texture_mb.saturating_mul(1 << 20);
        o
    }
}

static LOAD_OPTIONS: std::sync::OnceLock<LoadOptions> = std::sync::OnceLock::new();

/// Sets the loader options every model of this process is read with (once, from `main`).
pub fn set_load_options(options: LoadOptions) {
    let _ = LOAD_OPTIONS.set(options);
}

/// The loader options set by [`set_load_options`], or the defaults.
pub fn load_options() -> LoadOptions {
    LOAD_OPTIONS.get().cloned().unwrap_or_default()
}

/// The names of the built-in models, for messages.
pub fn builtin_names() -> String {
    Builtin::ALL
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Loads `spec`: an existing file wins; otherwise a built-in name such as `sphere` or `knot:96`.
pub fn load_model(spec: &str, opts: &PrepareOptions) -> Result<Model> {
    let start = Instant::now();
    let path = Path::new(spec);
    let (mesh, format, warnings) = if path.exists() {
        let options = load_options();
        let loaded = catch_panic(spec, || inkshade_core::io::load_with(path, &options))??;
        (loaded.mesh, loaded.format, loaded.warnings)
    } else if let Some(b) = Builtin::parse(spec) {
        let (b, res) = b.map_err(anyhow::Error::msg)?;
        (b.build(res), format!("built-in {}", b.name()), Vec::new())
    } else {
        // Give the loader's own message for a missing file (it names the path), plus the
        // built-ins.
        bail!(
            "{spec}: no such file, and not a built-in model (built-ins: {}; add `:N` for the \
             resolution, e.g. `sphere:128`)",
            builtin_names()
        );
    };
    let load_time = start.elapsed();
    let mut warnings = warnings;
    let (file_triangles, file_vertices) = (mesh.triangle_count(), mesh.vertex_count());
    let mut mesh = mesh;
    let rescale = rescale::fit_range(&mut mesh).unwrap_or(Rescale::IDENTITY);
    if !rescale.is_identity() {
        warnings.push(rescale.notice());
    }
    let start = Instant::now();
    let prepared = catch_panic(spec, || prepare(mesh, opts))?
        .with_context(|| format!("{spec}: the mesh cannot be used"))?;
    let caps = if prepared.report.is_closed() {
        None
    } else {
        // Only a speed-up: a panic here would be a bug, and must not lose the model.
        let build = std::panic::AssertUnwindSafe(|| HoleCaps::build(&prepared));
        Some(std::panic::catch_unwind(build).unwrap_or(Err(CapRefusal::Failed)))
    };
    Ok(Model {
        spec: spec.to_owned(),
        format,
        file_triangles,
        file_vertices,
        prepared,
        warnings,
        load_time,
        topology_time: start.elapsed(),
        rescale,
        caps,
    })
}

/// Runs `f`, turning a panic (a bug in inkshade, never the user's fault) into an error that
/// names the input, so one bad file in a batch cannot take the process down with code 101.
fn catch_panic<T>(spec: &str, f: impl FnOnce() -> T) -> Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_owned());
        anyhow::anyhow!(
            "{spec}: internal error while reading this model ({what}); this is a bug in \
             inkshade, please report it with the file"
        )
    })
}
