//! Turning a MODEL argument (a file path or a built-in name) into a prepared mesh.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use inkshade_core::io::{LoadOptions, ModelSpec, TEXTURE_WITHOUT_UVS, catch_panic, load_spec};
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

/// The model `render`, `turntable` and `view` use when none is given.
pub const DEFAULT_MODEL: &str = "knot";

/// Loads `spec` (an existing file, or a built-in name such as `sphere` or `knot:96`; see
/// [`inkshade_core::io::load_spec`]) with `texture` for every material, and prepares it.
pub fn load_model(spec: &str, texture: Option<&Path>, opts: &PrepareOptions) -> Result<Model> {
    let start = Instant::now();
    let model = ModelSpec::new(spec).with_texture(texture.map(Path::to_path_buf));
    let loaded = load_spec(&model, &load_options())?;
    let (mut mesh, format, mut warnings) = (loaded.mesh, loaded.format, loaded.warnings);
    let load_time = start.elapsed();
    let (file_triangles, file_vertices) = (mesh.triangle_count(), mesh.vertex_count());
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
    crate::malloc::release_freed_memory();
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

impl Model {
    /// Prints the loader's warnings, `warning: SPEC: ...` each, on stderr.
    pub fn print_warnings(&self) {
        for w in &self.warnings {
            eprintln!("warning: {}: {w}", self.spec);
        }
    }

    /// Prints only the warning that `--texture` has no effect, if there is one: what the
    /// commands that do not show the loader's warnings print.
    pub fn print_texture_warning(&self) {
        if let Some(w) = self.warnings.first().filter(|w| *w == TEXTURE_WITHOUT_UVS) {
            eprintln!("warning: {}: {w}", self.spec);
        }
    }
}
