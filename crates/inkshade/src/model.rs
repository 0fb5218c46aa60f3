//! Turning a MODEL argument (a file path or a built-in name) into a prepared mesh.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use inkshade_core::io::{LoadOptions, ModelSpec, TEXTURE_WITHOUT_UVS, catch_panic, load_spec};
use inkshade_core::mesh::Mesh;
use inkshade_core::rescale::{self, Rescale};
use inkshade_core::shape_kind::ShapeKind;
use inkshade_core::topology::{CapRefusal, HoleCaps, PrepareOptions, Prepared, prepare};
use inkshade_core::up_axis::{self, Source, UpChoice, UpDecision};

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
    /// Whether the model looks like a CAD part (creases on by default), measured at 60°.
    pub shape: ShapeKind,
    /// The up axis `--up auto` gives this model, and why.
    pub auto_up: UpDecision,
    /// The positions of the vertices triangles use, once each: what the camera frames
    /// (unused vertices must not shrink the model).
    pub frame_points: Vec<glam::Vec3>,
}

/// The images a model without a material may mean, in its folder: `STEM.png` (or .jpg,
/// .jpeg) first, then images whose name contains `texture`, those starting with the model's
/// stem first, then by name.
pub fn texture_candidates(model: &Path) -> Vec<std::path::PathBuf> {
    let (Some(dir), Some(stem)) = (model.parent(), model.file_stem()) else {
        return Vec::new();
    };
    let stem = stem.to_string_lossy().to_lowercase();
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<(u8, String, std::path::PathBuf)> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| {
            let path = e.path();
            let ext = path.extension()?.to_str()?.to_ascii_lowercase();
            if !matches!(ext.as_str(), "png" | "jpg" | "jpeg") {
                return None;
            }
            let name = path.file_stem()?.to_string_lossy().to_lowercase();
            let prefix = stem.split(['_', '-', '.']).next().unwrap_or(&stem);
            let rank = if name == stem {
                0
            } else if name.contains("texture") && name.starts_with(prefix) {
                1
            } else if name.contains("texture") {
                2
            } else {
                return None;
            };
            Some((rank, name, path))
        })
        .collect();
    found.sort();
    found.into_iter().map(|(_, _, p)| p).collect()
}

/// An OBJ with texture coordinates but no textured material: uses an image beside it (see
/// [`texture_candidates`]) and says so, or says how to give one.
fn discover_texture(spec: &str, format: &str, mesh: &mut Mesh, warnings: &mut Vec<String>) {
    let path = Path::new(spec);
    let is_obj = format.starts_with("OBJ");
    // A material that names a texture the loader could not use (its warning says why) keeps
    // its colour: another image is not put in its place.
    let named_texture_refused = warnings.iter().any(|w| w.contains(": texture '"));
    if !is_obj
        || mesh.uvs.is_none()
        || named_texture_refused
        || mesh.materials.iter().any(|m| m.texture.is_some())
    {
        return;
    }
    for candidate in texture_candidates(path) {
        match inkshade_core::io::image::load_texture_file(&candidate) {
            Ok(tex) => {
                for m in &mut mesh.materials {
                    m.texture = Some(tex.clone());
                }
                eprintln!(
                    "note: {spec}: texture coordinates but no textured material; using {} \
                     from the same folder (--texture IMAGE picks another)",
                    candidate.display()
                );
                return;
            }
            Err(e) => warnings.push(format!(
                "{}: not used as the texture: {e}",
                candidate.display()
            )),
        }
    }
    eprintln!(
        "hint: {spec} has texture coordinates but no textured material; give --texture IMAGE \
         to colour it"
    );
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
    if texture.is_none() {
        discover_texture(spec, &format, &mut mesh, &mut warnings);
    }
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
    let auto_up = up_axis::resolve(
        UpChoice::Auto,
        Source::from_format_name(&format),
        &prepared.mesh,
    );
    let frame_points = inkshade_core::framing::used_positions(&prepared.mesh);
    let shape = ShapeKind::measure(&prepared.topology, 60.0);
    crate::malloc::release_freed_memory();
    Ok(Model {
        auto_up,
        frame_points,
        shape,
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
    /// Smooths the shading normals as `style` asks (`smooth_shading`), once, before the model
    /// is uploaded or drawn as SVG.
    ///
    /// # Errors
    /// A radius too large for this model, naming the model and what to do.
    pub fn apply_style(&mut self, style: &inkshade_core::style::Style) -> Result<()> {
        let r = style.shading.smooth_shading;
        if r > 0.0 && self.prepared.mesh.normals.is_some() {
            use inkshade_core::normal_smoothing::{SmoothingError, smooth_normals};
            match smooth_normals(&mut self.prepared.mesh, r) {
                // A radius that is too large for this many vertices (the default preset's on
                // a dense scan): shade with the model's own normals and say so.
                Err(e @ SmoothingError::TooLarge(_)) => eprintln!(
                    "warning: {}: --smooth-shading: {e}; shading with the model's own normals",
                    self.spec
                ),
                other => other.with_context(|| format!("{}: --smooth-shading", self.spec))?,
            }
        }
        Ok(())
    }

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
