//! Model loaders: OBJ, PLY, STL and glTF 2.0, each into one [`Mesh`].
//!
//! Every loader returns [`LoadError`] on bad input and never panics. Errors name the file, the
//! place (line or byte offset) and what is wrong, and say what to do.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{Material, Mesh};

pub use names::{MAX_NAME_CHARS, display_name};

mod gltf;
pub mod image;
mod names;
mod obj;
pub mod output;
mod ply;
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

/// Loads the model at `path`, choosing the loader from the extension (and, where the extension
/// is missing or unknown, from the file's first bytes).
///
/// Side files (`.mtl`, `.bin`, textures) are resolved relative to `path`'s directory.
///
/// # Errors
/// [`LoadError`] for a missing or unreadable file, an unknown format, or malformed content.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    let data = std::fs::read(path).map_err(|e| LoadError::io(path, &e))?;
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
    load_bytes(&data, path, format)
}

/// Loads a model from `data` in the given `format`.
///
/// `path` is used in messages and to resolve side files (`.mtl`, `.bin`, textures) relative to
/// its directory; it need not exist when the model has no side files.
///
/// # Errors
/// [`LoadError`] for malformed content, a model without triangles, or a missing required side
/// file (a glTF buffer). Missing optional side files (`.mtl`, textures) are only warnings.
pub fn load_bytes(data: &[u8], path: &Path, format: Format) -> Result<Loaded, LoadError> {
    match format {
        Format::Obj => obj::load(data, path),
        Format::Ply => ply::load(data, path),
        Format::Stl => stl::load(data, path),
        Format::Gltf | Format::Glb => gltf::load(data, path),
    }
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
    Ok(Loaded {
        mesh,
        format,
        warnings,
    })
}

/// Reads a side file (`.mtl`, `.bin`, texture) named by a model: only regular files, so a
/// hostile model cannot point the loader at `/dev/zero` or a FIFO.
pub(crate) fn read_side_file(path: &Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    std::fs::read(path)
}

/// Converts one sRGB-encoded channel in `[0, 1]` to linear.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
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
