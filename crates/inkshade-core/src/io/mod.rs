//! Model loaders: OBJ, PLY, STL and glTF 2.0, each into one [`Mesh`].
//!
//! Every loader returns [`LoadError`] on bad input and never panics. Errors name the file, the
//! place (line or byte offset) and what is wrong, and say what to do.
//!
//! # Hostile input
//!
//! Models come from anywhere, so the loaders treat them as hostile; [`LoadOptions`] holds the
//! limits, and [`load`] / [`load_bytes`] use its defaults.
//!
//! - **Containment.** A model may read only files inside its own folder or below it (after `..`
//!   and symbolic links are resolved); see the `side` module. Refused optional files (`.mtl`,
//!   textures) are warnings, a refused glTF buffer is an error.
//! - **The model file** must be a regular file (a FIFO would block forever, `/dev/zero` never
//!   ends) no larger than [`LoadOptions::max_file_bytes`], checked before it is read.
//! - **Memory is bounded by the input or a budget.** Counts read from a file are checked against
//!   the bytes that hold them before anything is allocated for them. Where a small file can
//!   legitimately expand (glTF instancing: one mesh placed by many nodes), the expanded size is
//!   computed from the declared counts first and refused beyond
//!   [`LoadOptions::max_triangles`] / [`LoadOptions::max_vertices`]; decoded textures are
//!   budgeted by [`LoadOptions::max_texture_bytes`] from their headers, before decoding. Each
//!   accessor and each image file is decoded once and shared.
//! - **Bounded work.** The glTF node walk counts every node it visits (a node reached through
//!   several parents once per path), so a hierarchy whose paths multiply stops with an error
//!   instead of running for ever.
//!
//! Messages quote references as the model wrote them, cut and escaped by [`display_name`], and
//! never quote a side file's bytes or its size beyond what the model itself declares.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{Material, Mesh};

pub use names::{MAX_MESSAGE_CHARS, MAX_NAME_CHARS, display_name, display_text};
pub use spec::{ModelSpec, TEXTURE_WITHOUT_UVS, catch_panic, load_spec, load_spec_animated};

#[cfg(feature = "io")]
mod gltf;
#[cfg(feature = "io")]
mod gltf_anim;
pub mod image;
mod names;
mod obj;
pub mod output;
mod ply;
mod side;
mod spec;
mod stl;

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// No particular place (the whole file, or a missing file).
    None,
    /// A 1-based line number, for text formats.
    Line(usize),
    /// A 0-based byte offset, for binary formats.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::None => Ok(()),
            Location::Line(l) => write!(f, ":{l}"),
            Location::Byte(b) => write!(f, ": byte {b}"),
        }
    }
}

/// A model could not be loaded.
///
/// Displayed as `PATH[:LINE | : byte N]: MESSAGE`, where the message says what is wrong and what
/// to do about it.
#[derive(Debug, thiserror::Error)]
#[error("{}{location}: {message}", path.display())]
pub struct LoadError {
    /// The file that failed.
    pub path: PathBuf,
    /// Where in the file.
    pub location: Location,
    /// What is wrong, and what to do.
    pub message: String,
}

impl LoadError {
    /// A new error at `location` in `path`.
    pub fn new(path: impl Into<PathBuf>, location: Location, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            location,
            message: message.into(),
        }
    }

    /// An I/O error on `path`, with a hint for the common cases.
    pub fn io(path: impl Into<PathBuf>, err: &std::io::Error) -> Self {
        let hint = match err.kind() {
            std::io::ErrorKind::NotFound => {
                " (check the path; built-in models are sphere, torus, cube, knot, blob)"
            }
            std::io::ErrorKind::PermissionDenied => " (check the file's permissions)",
            _ => "",
        };
        Self::new(
            path,
            Location::None,
            format!("cannot read the file: {err}{hint}"),
        )
    }
}

/// A loaded model and what the loader noticed.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The mesh.
    pub mesh: Mesh,
    /// A human-readable format name, e.g. `"PLY binary big-endian"` or `"glTF binary (.glb)"`.
    pub format: String,
    /// Warnings that did not stop the load (missing .mtl, dropped bad faces, ...).
    pub warnings: Vec<String>,
}

/// A model file format the loaders understand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (text), with optional `.mtl` materials.
    Obj,
    /// Stanford PLY, ASCII or binary (either byte order).
    Ply,
    /// STL, binary or ASCII.
    Stl,
    /// glTF 2.0 JSON (`.gltf`), with embedded or external buffers.
    Gltf,
    /// glTF 2.0 binary container (`.glb`).
    Glb,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive: `obj`, `ply`, `stl`, `gltf`,
    /// `glb`), or `None` for a missing or unknown extension.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            "stl" => Some(Format::Stl),
            "gltf" => Some(Format::Gltf),
            "glb" => Some(Format::Glb),
            _ => None,
        }
    }

    /// Guesses the format from a file's content, or `None` when it looks like none of them.
    ///
    /// Checks, in order: the GLB magic `glTF`, a `ply` first line, a JSON object (glTF), a binary
    /// STL whose size matches its triangle count, an ASCII STL `solid` line, and OBJ statements
    /// (`v`, `vt`, `vn`, `f`, `o`, `g`, `mtllib`, `usemtl`, `#`) at the start of the first
    /// non-blank line.
    pub fn sniff(data: &[u8]) -> Option<Format> {
        if data.starts_with(b"glTF") {
            return Some(Format::Glb);
        }
        if data.starts_with(b"ply\n") || data.starts_with(b"ply\r\n") || data == b"ply" {
            return Some(Format::Ply);
        }
        if stl::is_binary(data) {
            return Some(Format::Stl);
        }
        let text = trim_start_ascii(data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data));
        if text.starts_with(b"{") {
            return Some(Format::Gltf);
        }
        if text.starts_with(b"solid") {
            return Some(Format::Stl);
        }
        let first = text.split(|&b| b == b'\n').next().unwrap_or(&[]);
        let word = first
            .split(|b| b.is_ascii_whitespace())
            .next()
            .unwrap_or(&[]);
        let obj_words: [&[u8]; 8] = [b"v", b"vt", b"vn", b"f", b"o", b"g", b"mtllib", b"usemtl"];
        if obj_words.contains(&word) || word.starts_with(b"#") {
            return Some(Format::Obj);
        }
        None
    }

    /// A short human-readable name, e.g. `"OBJ"`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Gltf => "glTF",
            Format::Glb => "glTF binary (.glb)",
        }
    }
}

fn trim_start_ascii(data: &[u8]) -> &[u8] {
    let n = data.iter().take_while(|b| b.is_ascii_whitespace()).count();
    data.get(n..).unwrap_or(&[])
}

/// Limits and permissions for loading one model: what a model may read besides itself, and
/// how much memory it may make the loader use. [`Default`] gives the safe settings that
/// [`load`] and [`load_bytes`] use; change single fields on a default value:
///
/// ```
/// let mut opts = inkshade_core::io::LoadOptions::default();
/// opts.max_triangles = 200_000_000;
/// assert!(!opts.allow_outside_refs);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct LoadOptions {
    /// Let the model read side files (`.mtl`, `.bin`, textures) outside its own folder:
    /// absolute paths, `..`, symbolic links that lead out. Default `false`: such references
    /// are refused ("... refused: it lies outside the model's folder; pass
    /// --allow-outside-refs to read it"). Side files must be regular files either way.
    pub allow_outside_refs: bool,
    /// The largest model file, and the largest side file, read, in bytes (checked from the
    /// file's metadata before reading). Default [`LoadOptions::DEFAULT_MAX_FILE_BYTES`], 4 GiB;
    /// the CLI has no flag for it.
    pub max_file_bytes: u64,
    /// The most triangles a model may expand to (after glTF instancing, after polygons are
    /// split into triangles). Default [`LoadOptions::DEFAULT_MAX_TRIANGLES`], 40 million: more
    /// than the largest common scans (Lucy has 28 million), and about 0.7 GB of mesh. Messages
    /// that refuse a model for it name the CLI's `--max-triangles N`.
    pub max_triangles: u64,
    /// The most vertices a model may expand to (glTF after instancing; OBJ positions, texture
    /// coordinates and normals each; PLY's vertex element). Default
    /// [`LoadOptions::DEFAULT_MAX_VERTICES`], 40 million (up to about 2 GB with every
    /// attribute). Messages name the CLI's `--max-vertices N`.
    pub max_vertices: u64,
    /// The most bytes of decoded RGBA8 texture a model may use, over all its distinct images
    /// (each image counts `width * height * 4`, checked from its header before decoding).
    /// Default [`LoadOptions::DEFAULT_MAX_TEXTURE_BYTES`], 512 MiB: eight 4096x4096 textures.
    /// Messages name the CLI's `--max-texture-mb N` (which counts MiB).
    pub max_texture_bytes: u64,
}

impl LoadOptions {
    /// Default [`LoadOptions::max_file_bytes`]: 4 GiB.
    pub const DEFAULT_MAX_FILE_BYTES: u64 = 4 << 30;
    /// Default [`LoadOptions::max_triangles`]: 40 million.
    pub const DEFAULT_MAX_TRIANGLES: u64 = 40_000_000;
    /// Default [`LoadOptions::max_vertices`]: 40 million.
    pub const DEFAULT_MAX_VERTICES: u64 = 40_000_000;
    /// Default [`LoadOptions::max_texture_bytes`]: 512 MiB.
    pub const DEFAULT_MAX_TEXTURE_BYTES: u64 = 512 << 20;
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            allow_outside_refs: false,
            max_file_bytes: Self::DEFAULT_MAX_FILE_BYTES,
            max_triangles: Self::DEFAULT_MAX_TRIANGLES,
            max_vertices: Self::DEFAULT_MAX_VERTICES,
            max_texture_bytes: Self::DEFAULT_MAX_TEXTURE_BYTES,
        }
    }
}

/// The end of a message that refuses a model for its triangle count.
pub(crate) const RAISE_TRIANGLES: &str = "if the model is genuine and the machine has the memory, raise the limit with \
     --max-triangles N";
/// The end of a message that refuses a model for its vertex count.
pub(crate) const RAISE_VERTICES: &str = "if the model is genuine and the machine has the memory, raise the limit with \
     --max-vertices N";

/// Loads the model at `path` with the default [`LoadOptions`], choosing the loader from the
/// extension (and, where the extension is missing or unknown, from the file's first bytes).
///
/// Side files (`.mtl`, `.bin`, textures) are resolved relative to `path`'s directory, and must
/// lie inside it.
///
/// # Errors
/// [`LoadError`] for a missing or unreadable file, one that is not a regular file or is too
/// large, an unknown format, malformed content, or a model over a budget.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    load_with(path, &LoadOptions::default())
}

/// Loads the model at `path` with the given options; see [`load`].
///
/// # Errors
/// As [`load`], with the limits of `opts`.
pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Loaded, LoadError> {
    let data = read_model_file(path, opts.max_file_bytes)?;
    let format = match Format::from_path(path) {
        Some(f) => f,
        None => Format::sniff(&data).ok_or_else(|| {
            LoadError::new(
                path,
                Location::None,
                "unknown model format: the extension is not obj, ply, stl, gltf or glb and the \
                 content looks like none of them; convert the model to one of those formats",
            )
        })?,
    };
    load_bytes_with(&data, path, format, opts)
}

/// Loads the model at `path` as [`load_with`] does, with its animation data: for glTF its node
/// hierarchy, animations, skins and morph targets; for other formats (and a glTF without
/// them) an empty [`Rig`](crate::anim::Rig).
///
/// # Errors
/// As [`load_with`], and for animation data that is corrupt (the message names the accessor).
pub fn load_animated_with(
    path: &Path,
    opts: &LoadOptions,
) -> Result<(Loaded, crate::anim::Rig), LoadError> {
    let data = read_model_file(path, opts.max_file_bytes)?;
    let format = match Format::from_path(path) {
        Some(f) => f,
        None => Format::sniff(&data).unwrap_or(Format::Obj),
    };
    load_animated_bytes_with(&data, path, format, opts)
}

/// [`load_bytes_with`], with the animation data as [`load_animated_with`] gives it.
///
/// # Errors
/// As [`load_animated_with`].
pub fn load_animated_bytes_with(
    data: &[u8],
    path: &Path,
    format: Format,
    opts: &LoadOptions,
) -> Result<(Loaded, crate::anim::Rig), LoadError> {
    match format {
        #[cfg(feature = "io")]
        Format::Gltf | Format::Glb => gltf::load_animated(data, path, opts),
        _ => load_bytes_with(data, path, format, opts).map(|l| (l, crate::anim::Rig::default())),
    }
}

/// What kind of non-regular file `meta` describes, for messages.
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    let ft = meta.file_type();
    if ft.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    "a FIFO, device or other special file"
}

/// Reads the model file itself: a regular file (after following symbolic links) of at most
/// `max` bytes, checked from its metadata before anything is read, so a FIFO never blocks and
/// `/dev/zero` is never read.
fn read_model_file(path: &Path, max: u64) -> Result<Vec<u8>, LoadError> {
    let meta = std::fs::metadata(path).map_err(|e| LoadError::io(path, &e))?;
    let err = |msg: String| LoadError::new(path, Location::None, msg);
    if !meta.is_file() {
        return Err(err(format!(
            "not a regular file ({}); give a model file",
            file_kind(&meta)
        )));
    }
    let too_large = |len: u64| {
        err(format!(
            "the file is {len} bytes, more than the limit of {max} bytes for a model file \
             (LoadOptions::max_file_bytes); decimate or split the model"
        ))
    };
    if meta.len() > max {
        return Err(too_large(meta.len()));
    }
    match side::read_regular(path, None, max) {
        Ok(data) => Ok(data),
        Err(side::SideError::Io(e)) => Err(LoadError::io(path, &e)),
        Err(side::SideError::NotRegular | side::SideError::Outside { .. }) => Err(err(
            "not a regular file (it changed while it was opened); give a model file".into(),
        )),
        Err(side::SideError::TooLarge(_)) => Err(too_large(max.saturating_add(1))),
    }
}

/// Loads a model from `data` in the given `format`, with the default [`LoadOptions`].
///
/// `path` is used in messages and to resolve side files (`.mtl`, `.bin`, textures) relative to
/// its directory; it need not exist when the model has no side files.
///
/// # Errors
/// [`LoadError`] for malformed content, a model without triangles, a model over a budget, or a
/// missing or refused required side file (a glTF buffer). Missing or refused optional side
/// files (`.mtl`, textures) are only warnings.
pub fn load_bytes(data: &[u8], path: &Path, format: Format) -> Result<Loaded, LoadError> {
    load_bytes_with(data, path, format, &LoadOptions::default())
}

/// Loads a model from `data` in the given `format` with the given options; see [`load_bytes`].
///
/// # Errors
/// As [`load_bytes`], with the limits of `opts`.
pub fn load_bytes_with(
    data: &[u8],
    path: &Path,
    format: Format,
    opts: &LoadOptions,
) -> Result<Loaded, LoadError> {
    match format {
        Format::Obj => obj::load(data, path, opts),
        Format::Ply => ply::load(data, path, opts),
        Format::Stl => {
            check_stl_budget(data, path, opts)?;
            stl::load(data, path)
        }
        #[cfg(feature = "io")]
        Format::Gltf | Format::Glb => gltf::load(data, path, opts),
        #[cfg(not(feature = "io"))]
        Format::Gltf | Format::Glb => Err(LoadError::new(
            path,
            Location::None,
            "glTF needs inkshade-core's `io` feature, which this build leaves out; build with \
             the default features, or convert the model to OBJ, PLY or STL",
        )),
    }
}

/// Refuses a binary STL whose header declares (and whose data holds) more triangles than
/// [`LoadOptions::max_triangles`]. An ASCII STL spends well over 100 bytes per triangle, so its
/// size is bounded by the file's.
fn check_stl_budget(data: &[u8], path: &Path, opts: &LoadOptions) -> Result<(), LoadError> {
    let Some(count) = data.get(80..84) else {
        return Ok(());
    };
    let count = u64::from(u32::from_le_bytes([count[0], count[1], count[2], count[3]]));
    let holds = count.saturating_mul(50).saturating_add(84) <= data.len() as u64;
    if holds && count > opts.max_triangles && stl::is_binary(data) {
        return Err(LoadError::new(
            path,
            Location::Byte(80),
            format!(
                "the binary STL holds {count} triangles, more than the limit of {}; \
                 {RAISE_TRIANGLES}",
                opts.max_triangles
            ),
        ));
    }
    Ok(())
}

/// Index value loaders use for a reference that cannot be resolved (negative, zero in OBJ, or
/// too large); [`finish`] drops the triangles that hold it.
pub(crate) const BAD_INDEX: u32 = u32::MAX;

/// The common last step of every loader: drops triangles with out-of-range indices or
/// non-finite vertices (one warning per kind), sanitises attributes, makes sure there is a
/// material, and checks [`Mesh::validate`]. `index_base` is added to indices quoted in messages
/// (1 for OBJ, whose files count from 1).
pub(crate) fn finish(
    path: &Path,
    mut mesh: Mesh,
    format: String,
    mut warnings: Vec<String>,
    index_base: u32,
) -> Result<Loaded, LoadError> {
    let n = mesh.positions.len();
    let total = mesh.indices.len();
    if total == 0 {
        return Err(LoadError::new(
            path,
            Location::None,
            "the file contains no triangles (only points, lines or nothing); export the model \
             as a triangle or polygon mesh",
        ));
    }
    if mesh.materials.is_empty() {
        mesh.materials.push(Material::default());
    }
    if mesh.material_ids.len() != total {
        mesh.material_ids.resize(total, 0);
    }
    let n_mat = mesh.materials.len() as u32;
    let bad_pos: Vec<bool> = mesh.positions.iter().map(|p| !p.is_finite()).collect();
    let any_bad_pos = bad_pos.iter().any(|&b| b);
    let mut out_of_range = 0usize;
    let mut first_bad: Option<u32> = None;
    let mut non_finite = 0usize;
    let mut keep = 0usize;
    for t in 0..total {
        let tri = mesh.indices[t];
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
            out_of_range += 1;
            first_bad.get_or_insert(i);
            continue;
        }
        if any_bad_pos && tri.iter().any(|&i| bad_pos[i as usize]) {
            non_finite += 1;
            continue;
        }
        mesh.indices[keep] = tri;
        mesh.material_ids[keep] = mesh.material_ids[t].min(n_mat - 1);
        keep += 1;
    }
    mesh.indices.truncate(keep);
    mesh.material_ids.truncate(keep);
    let describe_range = || {
        let example = match first_bad {
            Some(BAD_INDEX) | None => "an invalid or negative index".to_owned(),
            Some(i) => format!("index {}", u64::from(i) + u64::from(index_base)),
        };
        format!(
            "{out_of_range} triangle(s) that reference vertices that do not exist (e.g. {example}; \
             the file has {n} vertices)"
        )
    };
    if keep == 0 {
        let mut why = Vec::new();
        if out_of_range > 0 {
            why.push(describe_range());
        }
        if non_finite > 0 {
            why.push(format!(
                "{non_finite} triangle(s) use vertices with NaN or infinite coordinates"
            ));
        }
        return Err(LoadError::new(
            path,
            Location::None,
            format!(
                "every triangle is bad: {}; the file is corrupt or truncated - re-export it",
                why.join(", ")
            ),
        ));
    }
    if out_of_range > 0 {
        warnings.push(format!(
            "dropped {}; the file may be corrupt or truncated - re-export it",
            describe_range()
        ));
    }
    if non_finite > 0 {
        warnings.push(format!(
            "dropped {non_finite} triangle(s) that use vertices with NaN or infinite coordinates"
        ));
    }
    if any_bad_pos {
        // Only unreferenced vertices can still be non-finite; zero them so the mesh stays valid
        // while keeping the file's vertex numbering.
        for (p, &bad) in mesh.positions.iter_mut().zip(&bad_pos) {
            if bad {
                *p = Vec3::ZERO;
            }
        }
    }
    if let Some(normals) = &mut mesh.normals {
        normals.resize(n, Vec3::ZERO);
        for v in normals.iter_mut().filter(|v| !v.is_finite()) {
            *v = Vec3::ZERO;
        }
    }
    if let Some(uvs) = &mut mesh.uvs {
        uvs.resize(n, Vec2::ZERO);
        for v in uvs.iter_mut().filter(|v| !v.is_finite()) {
            *v = Vec2::ZERO;
        }
    }
    if let Some(colors) = &mut mesh.colors {
        colors.resize(n, Vec4::ONE);
        for v in colors.iter_mut().filter(|v| !v.is_finite()) {
            *v = Vec4::ONE;
        }
    }
    mesh.validate().map_err(|e| {
        LoadError::new(
            path,
            Location::None,
            format!("internal loader bug, the mesh is inconsistent: {e}; please report it"),
        )
    })?;
    // Warnings quote names and text from the file: escape and cut them here, once, for every
    // caller that prints them.
    let warnings = warnings
        .into_iter()
        .map(|w| match display_text(&w, MAX_MESSAGE_CHARS) {
            std::borrow::Cow::Borrowed(_) => w,
            std::borrow::Cow::Owned(clean) => clean,
        })
        .collect();
    Ok(Loaded {
        mesh,
        format,
        warnings,
    })
}

/// Reads a file that the user named directly (such as the CLI's `--texture`): only a regular
/// file, so it cannot be `/dev/zero` or a FIFO, of at most
/// [`LoadOptions::DEFAULT_MAX_FILE_BYTES`]. Files that a model names go through the `side`
/// module's containment checks instead.
pub(crate) fn read_side_file(path: &Path) -> std::io::Result<Vec<u8>> {
    side::read_regular(path, None, LoadOptions::DEFAULT_MAX_FILE_BYTES).map_err(|e| match e {
        side::SideError::Io(e) => e,
        side::SideError::NotRegular | side::SideError::Outside { .. } => {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file")
        }
        side::SideError::TooLarge(max) => std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("larger than the limit of {max} bytes"),
        ),
    })
}

/// A small, fast hasher (FxHash) for the loaders' integer-keyed maps; std's SipHash is several
/// times slower there and hash-flooding is not a concern for local files.
#[derive(Default, Clone, Copy)]
pub(crate) struct FxHasher(u64);

impl std::hash::Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// A `HashMap` with [`FxHasher`].
pub(crate) type FxHashMap<K, V> =
    std::collections::HashMap<K, V, std::hash::BuildHasherDefault<FxHasher>>;
