//! glTF 2.0 loader (`.gltf` JSON and `.glb` binary), built on the `gltf` crate's document model.
//!
//! The crate's `import` feature is not used (it pulls in the heavy `image` crate), so buffers
//! and images are resolved here: the GLB `BIN` chunk, `data:` URIs and relative files. Accessors
//! are decoded here too, with every offset checked, because the crate's `Reader` panics on some
//! malformed files (an accessor with `count: 0`, a mismatched element type) and its errors are
//! a bare `None`.
//!
//! # Hostile files
//!
//! A glTF file is small next to what it can ask for, so the loader works in bounded steps:
//!
//! 1. Buffer and image URIs are side files, resolved through the `side` module: only files
//!    inside the model's folder (a refused buffer is an error, a refused image a warning).
//!    A buffer is read only up to the length it declares, and messages never quote more of
//!    it than that.
//! 2. The node hierarchy is walked once, counting every visited (node, path): a node reached
//!    through several parents is placed once per path, so `"children": [1, 1]` repeated 40
//!    levels deep means 2^40 placements. The walk stops with an error after
//!    [`MAX_NODE_VISITS`] visits, in well under a second.
//! 3. The expanded size (vertices and triangles over every placement, from the accessors'
//!    declared counts, checked against their data) is computed before anything is decoded and
//!    refused beyond [`LoadOptions::max_vertices`] / [`LoadOptions::max_triangles`], so 10,000
//!    nodes that place one mesh cannot exhaust memory.
//! 4. Each accessor is decoded once and shared by every placement; each image (keyed by its
//!    canonical file, its buffer view, or its index for `data:` URIs) is decoded once within
//!    the texture budget, and its pixels are shared by every material.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use base64::Engine as _;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use super::image::TextureBudget;
use super::side::{SideFiles, quote_ref};
use super::{
    BAD_INDEX, LoadError, LoadOptions, Loaded, Location, RAISE_TRIANGLES, RAISE_VERTICES,
    display_name, finish,
};
use crate::mesh::{Material, Mesh, Texture};

/// Most elements read from an accessor that has no buffer view (all zeros plus sparse values);
/// a larger count is surely corrupt and would only exhaust memory.
const MAX_VIEWLESS_COUNT: usize = 1 << 24;
/// Most (node, path) visits of the node walk: a hierarchy that expands to more placements is
/// refused (it is a DAG whose shared children multiply, not a scene anyone exported).
pub(crate) const MAX_NODE_VISITS: usize = 1_000_000;
/// Most primitive placements built (mesh instances times their primitives): each costs some
/// work even when it adds no triangles.
const MAX_PRIMITIVE_PLACEMENTS: u64 = 1 << 22;
/// Extensions a file may require that this loader handles: quantized attributes are decoded by
/// the generic accessor reader; the others only refine materials, whose base colour still
/// applies.
const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
];
/// Deepest node nesting followed.
const MAX_DEPTH: usize = 256;

/// Parses a glTF or GLB file held in `data`; `path` names it and locates external buffers and
/// images.
pub(super) fn load(data: &[u8], path: &Path, opts: &LoadOptions) -> Result<Loaded, LoadError> {
    load_parts(data, path, opts, false).map(|(loaded, _)| loaded)
}

/// As [`load`], and also the file's animations, skins and morph targets (see
/// [`super::gltf_anim`]).
pub(super) fn load_animated(
    data: &[u8],
    path: &Path,
    opts: &LoadOptions,
) -> Result<(Loaded, crate::anim::Rig), LoadError> {
    let (loaded, rig) = load_parts(data, path, opts, true)?;
    Ok((loaded, rig.unwrap_or_default()))
}

/// [`load`], and with `animated` the rig too.
fn load_parts(
    data: &[u8],
    path: &Path,
    opts: &LoadOptions,
    animated: bool,
) -> Result<(Loaded, Option<crate::anim::Rig>), LoadError> {
    let is_glb = data.starts_with(b"glTF");
    if is_glb {
        check_glb(data, path)?;
    }
    let ::gltf::Gltf { document, blob } = ::gltf::Gltf::from_slice_without_validation(data)
        .map_err(|e| parse_error(e, path, is_glb))?;
    let root = document.into_json();
    // gltf-json's validation indexes the accessor list with each POSITION index unchecked (and
    // panics on a bad one), so check those indices before validating.
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            if let Some((_, bad)) = prim
                .attributes
                .iter()
                .find(|(_, a)| a.value() >= root.accessors.len())
            {
                return Err(LoadError::new(
                    path,
                    Location::None,
                    format!(
                        "mesh {mi} primitive {pi} names accessor {}, but the file has only {}; \
                         the file is corrupt - re-export it",
                        bad.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    let doc = ::gltf::Document::from_json(root).map_err(|e| parse_error(e, path, is_glb))?;
    let unsupported: Vec<&str> = doc
        .extensions_required()
        .filter(|e| !SUPPORTED_REQUIRED.contains(e))
        .collect();
    if !unsupported.is_empty() {
        return Err(LoadError::new(
            path,
            Location::None,
            format!(
                "the file requires the glTF extension(s) {}, which inkshade does not support; \
                 re-export the model without them (e.g. without Draco or meshopt compression)",
                unsupported.join(", ")
            ),
        ));
    }
    let side = SideFiles::new(path, opts);
    let buffers = resolve_buffers(&doc, blob.as_deref(), &side, path)?;
    let roots: Vec<::gltf::Node> = if let Some(scene) = doc.default_scene() {
        scene.nodes().collect()
    } else if doc.scenes().len() > 0 {
        doc.scenes()
            .flat_map(|s| s.nodes().collect::<Vec<_>>())
            .collect()
    } else {
        let children: HashSet<usize> = doc
            .nodes()
            .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
            .collect();
        doc.nodes()
            .filter(|n| !children.contains(&n.index()))
            .collect()
    };
    let mut warnings = Vec::new();
    // Two walks: the first only counts (no placement is stored, so memory stays small however
    // far the hierarchy expands), the second builds.
    let totals = expanded_size(&doc, &roots, path, opts, &mut warnings)?;
    let mut b = Builder::new(path, &side, &buffers, warnings, opts, totals.vertices);
    b.reserve(&totals)?;
    walk(&roots, path, true, None, &mut |p| b.place(p))?;
    if b.skipped_modes > 0 {
        b.warnings.push(format!(
            "skipped {} point or line primitive(s); only triangles are rendered",
            b.skipped_modes
        ));
    }
    let format = if is_glb { "glTF binary (.glb)" } else { "glTF" };
    let Builder {
        mesh,
        mut warnings,
        parts,
        ..
    } = b;
    let rig = if animated {
        let vertices = mesh.positions.len();
        Some(super::gltf_anim::decode(
            &doc,
            &buffers,
            &parts,
            vertices,
            path,
            &mut warnings,
        )?)
    } else {
        None
    };
    finish(path, mesh, format.to_owned(), warnings, 0).map(|l| (l, rig))
}

/// Where one primitive placement's vertices are in the loaded mesh.
#[derive(Clone, Copy, Debug)]
pub(super) struct PartRecord {
    /// The placing node.
    pub node: usize,
    /// The glTF mesh.
    pub mesh: usize,
    /// The primitive within the mesh.
    pub primitive: usize,
    /// Its first vertex.
    pub first_vertex: usize,
    /// Its vertex count.
    pub count: usize,
}

/// One mesh placed by the node hierarchy.
struct Placement<'d> {
    node: ::gltf::Node<'d>,
    mesh: ::gltf::Mesh<'d>,
    world: Mat4,
}

/// Why a walk stopped early.
enum Stop {
    /// More than [`MAX_NODE_VISITS`] visits.
    TooManyVisits,
    /// The visitor failed.
    Visitor(LoadError),
}

/// The node walk's state: visits counted, what was cut.
struct Walk<'f, 'd> {
    visit: &'f mut dyn FnMut(&Placement<'d>) -> Result<(), LoadError>,
    /// Whether placements need their world transforms (the counting walk does not).
    transforms: bool,
    visits: usize,
    on_path: Vec<bool>,
    cycles: usize,
    too_deep: usize,
}

impl<'d> Walk<'_, 'd> {
    /// Visits `node` under `parent` and then its children.
    fn node(&mut self, node: ::gltf::Node<'d>, parent: Mat4, depth: usize) -> Result<(), Stop> {
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(Stop::TooManyVisits);
        }
        let i = node.index();
        if self.on_path.get(i).copied().unwrap_or(false) {
            self.cycles += 1;
            return Ok(());
        }
        if depth >= MAX_DEPTH {
            self.too_deep += 1;
            return Ok(());
        }
        let world = if self.transforms {
            parent * Mat4::from_cols_array_2d(&node.transform().matrix())
        } else {
            parent
        };
        if let Some(mesh) = node.mesh() {
            let p = Placement {
                node: node.clone(),
                mesh,
                world,
            };
            (self.visit)(&p).map_err(Stop::Visitor)?;
        }
        if i >= self.on_path.len() {
            self.on_path.resize(i + 1, false);
        }
        self.on_path[i] = true;
        let result = node
            .children()
            .try_for_each(|child| self.node(child, world, depth + 1));
        self.on_path[i] = false;
        result
    }
}

/// Walks the node hierarchy from `roots`, calling `visit` for every mesh placement in order and
/// counting every (node, path) visited against [`MAX_NODE_VISITS`]. Cycles are cut and nodes
/// deeper than [`MAX_DEPTH`] skipped, with one warning each when `warnings` is given. Without
/// `transforms` (a walk that only counts), [`Placement::world`] stays at identity.
fn walk<'d>(
    roots: &[::gltf::Node<'d>],
    path: &Path,
    transforms: bool,
    warnings: Option<&mut Vec<String>>,
    visit: &mut dyn FnMut(&Placement<'d>) -> Result<(), LoadError>,
) -> Result<(), LoadError> {
    let mut w = Walk {
        visit,
        transforms,
        visits: 0,
        on_path: Vec::new(),
        cycles: 0,
        too_deep: 0,
    };
    for root in roots {
        match w.node(root.clone(), Mat4::IDENTITY, 0) {
            Ok(()) => {}
            Err(Stop::Visitor(e)) => return Err(e),
            Err(Stop::TooManyVisits) => {
                return Err(LoadError::new(
                    path,
                    Location::None,
                    format!(
                        "the node hierarchy expands to more than {MAX_NODE_VISITS} node \
                         placements (a node listed as the child of several parents is placed \
                         once for every path to it, and here the paths multiply); the file is \
                         malformed or hostile - re-export it with its instancing flattened"
                    ),
                ));
            }
        }
    }
    if let Some(warnings) = warnings {
        if w.cycles > 0 {
            warnings.push(format!(
                "the node hierarchy has cycles (a node is its own ancestor, {} time(s)); the \
                 cycles were cut",
                w.cycles
            ));
        }
        if w.too_deep > 0 {
            warnings.push(format!(
                "the node hierarchy is deeper than {MAX_DEPTH} levels; {} deeper node \
                 placement(s) were skipped",
                w.too_deep
            ));
        }
    }
    Ok(())
}

/// What the placements expand to.
#[derive(Clone, Copy, Debug, Default)]
struct Totals {
    vertices: u64,
    triangles: u64,
    primitives: u64,
}

/// The vertices, triangles and primitives one mesh adds per placement, from its accessors'
/// declared counts (each checked against the data that holds it, so a lying count is reported
/// as corrupt rather than as large).
fn mesh_cost(mesh: &::gltf::Mesh, path: &Path) -> Result<Totals, LoadError> {
    let mut t = Totals::default();
    for prim in mesh.primitives() {
        t.primitives += 1;
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            continue;
        }
        let Some(pos) = prim.get(&Semantic::Positions) else {
            continue;
        };
        let corrupt = |e: String| {
            LoadError::new(
                path,
                Location::None,
                format!(
                    "mesh {} primitive {}: {e}; the file is corrupt - re-export it",
                    mesh.index(),
                    prim.index()
                ),
            )
        };
        let n = check_count(&pos).map_err(corrupt)? as u64;
        let k = match prim.indices() {
            Some(a) => check_count(&a).map_err(corrupt)? as u64,
            None => n,
        };
        t.vertices = t.vertices.saturating_add(n);
        t.triangles = t.triangles.saturating_add(match mode {
            Mode::Triangles => k / 3,
            _ => k.saturating_sub(2),
        });
    }
    Ok(t)
}

/// Walks the hierarchy from `roots` and sums what every placement adds (each mesh's cost
/// computed once), refused beyond the budgets, before any accessor is decoded. The walk's
/// warnings go to `warnings`.
fn expanded_size(
    doc: &::gltf::Document,
    roots: &[::gltf::Node],
    path: &Path,
    opts: &LoadOptions,
    warnings: &mut Vec<String>,
) -> Result<Totals, LoadError> {
    let mut per_mesh: Vec<Option<Totals>> = vec![None; doc.meshes().len()];
    let mut total = Totals::default();
    let mut instances = 0u64;
    walk(roots, path, false, Some(warnings), &mut |p| {
        let cost = match per_mesh.get(p.mesh.index()).copied().flatten() {
            Some(c) => c,
            None => {
                let c = mesh_cost(&p.mesh, path)?;
                if let Some(slot) = per_mesh.get_mut(p.mesh.index()) {
                    *slot = Some(c);
                }
                c
            }
        };
        instances += 1;
        total.vertices = total.vertices.saturating_add(cost.vertices);
        total.triangles = total.triangles.saturating_add(cost.triangles);
        total.primitives = total.primitives.saturating_add(cost.primitives);
        Ok(())
    })?;
    let expands = format!(
        "the node hierarchy places {instances} mesh instance(s) that expand to {} triangles and \
         {} vertices",
        total.triangles, total.vertices
    );
    let err = |msg: String| LoadError::new(path, Location::None, msg);
    if total.primitives > MAX_PRIMITIVE_PLACEMENTS {
        return Err(err(format!(
            "the node hierarchy places {instances} mesh instance(s) with {} primitives in all, \
             more than the {MAX_PRIMITIVE_PLACEMENTS} this loader builds; the file is malformed \
             or hostile - merge its primitives or flatten its instancing",
            total.primitives
        )));
    }
    if total.triangles > opts.max_triangles {
        return Err(err(format!(
            "{expands}, more than the limit of {} triangles; {RAISE_TRIANGLES}",
            opts.max_triangles
        )));
    }
    if total.vertices > opts.max_vertices {
        return Err(err(format!(
            "{expands}, more than the limit of {} vertices; {RAISE_VERTICES}",
            opts.max_vertices
        )));
    }
    Ok(total)
}

fn le32(data: &[u8], at: usize) -> Option<u32> {
    let b = data.get(at..at + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Checks the GLB container structure ourselves, so errors carry byte offsets (and the `gltf`
/// crate never sees a header whose length underflows).
fn check_glb(data: &[u8], path: &Path) -> Result<(), LoadError> {
    let err = |at: usize, msg: String| LoadError::new(path, Location::Byte(at as u64), msg);
    let truncated = "the file is truncated - download or export it again";
    let (Some(version), Some(length)) = (le32(data, 4), le32(data, 8)) else {
        return Err(err(
            data.len(),
            format!("the GLB header is incomplete; {truncated}"),
        ));
    };
    if version != 2 {
        return Err(err(
            4,
            format!(
                "GLB version {version}; only glTF 2.0 is supported - convert the file to glTF 2.0"
            ),
        ));
    }
    let length = length as usize;
    if length > data.len() {
        return Err(err(
            8,
            format!(
                "the GLB header says the file has {length} bytes but it has {}; {truncated}",
                data.len()
            ),
        ));
    }
    let Some(json_len) = le32(data, 12) else {
        return Err(err(
            12,
            format!("the GLB JSON chunk header is missing; {truncated}"),
        ));
    };
    if data.get(16..20) != Some(b"JSON") {
        return Err(err(
            16,
            "the first GLB chunk is not JSON; the file is corrupt".into(),
        ));
    }
    let json_end = 20 + json_len as usize;
    if json_end > length {
        return Err(err(
            12,
            format!(
                "the GLB JSON chunk claims {json_len} bytes, past the end of the file; {truncated}"
            ),
        ));
    }
    if json_end < length {
        let Some(bin_len) = le32(data, json_end) else {
            return Err(err(
                json_end,
                format!("a GLB chunk header is cut off; {truncated}"),
            ));
        };
        if json_end + 8 + bin_len as usize > length {
            return Err(err(
                json_end,
                format!(
                    "the GLB binary chunk claims {bin_len} bytes, past the end of the file; \
                     {truncated}"
                ),
            ));
        }
    }
    Ok(())
}

fn parse_error(e: ::gltf::Error, path: &Path, is_glb: bool) -> LoadError {
    match e {
        ::gltf::Error::Deserialize(j) => LoadError::new(
            path,
            if is_glb {
                Location::None
            } else {
                Location::Line(j.line())
            },
            format!(
                "the glTF JSON{} is invalid: {j}; the file is corrupt - re-export it",
                if is_glb { " chunk" } else { "" }
            ),
        ),
        ::gltf::Error::Validation(errs) => {
            let list: Vec<String> = errs
                .iter()
                .take(3)
                .map(|(p, e)| format!("{}: {e}", p.as_str()))
                .collect();
            LoadError::new(
                path,
                Location::None,
                format!(
                    "the glTF document breaks the glTF 2.0 rules ({}{}); re-export it with a \
                     conforming exporter",
                    list.join("; "),
                    if errs.len() > 3 { "; ..." } else { "" }
                ),
            )
        }
        other => LoadError::new(
            path,
            Location::None,
            format!("the glTF file cannot be parsed: {other}; re-export it"),
        ),
    }
}

fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && let Some(hex) = b.get(i + 1..i + 3)
            && let Some(v) = std::str::from_utf8(hex)
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

/// Where a URI's bytes are.
enum UriSource {
    /// A `data:` URI's payload.
    Data(Vec<u8>),
    /// A file, as a path decoded from the URI (percent-decoding and `file://` undone); relative
    /// to the model's folder unless absolute.
    File(String),
}

/// Decodes a URI: a `data:` payload, or the path of a local file. Remote and other schemes are
/// refused.
fn parse_uri(uri: &str) -> Result<UriSource, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest
            .split_once(',')
            .ok_or_else(|| "the data: URI has no ',' before its payload".to_owned())?;
        return if header.ends_with(";base64") {
            base64::engine::general_purpose::STANDARD
                .decode(payload.trim())
                .map(UriSource::Data)
                .map_err(|e| format!("the data: URI holds invalid base64 ({e})"))
        } else {
            Ok(UriSource::Data(percent_decode(payload)))
        };
    }
    let lower = uri.to_ascii_lowercase();
    if lower.starts_with("http://") || lower.starts_with("https://") {
        return Err(format!(
            "'{}' is a remote URI; remote URIs are not fetched - download the file and \
             reference it locally",
            display_name(uri)
        ));
    }
    let local = if lower.starts_with("file://") {
        // `file:///abs`, `file://localhost/abs`; what is left is a path like any other.
        let rest = &uri["file://".len()..];
        if rest.to_ascii_lowercase().starts_with("localhost/") {
            &rest["localhost".len()..]
        } else {
            rest
        }
    } else if uri.contains("://") {
        return Err(format!(
            "'{}' uses an unsupported URI scheme; reference a local file",
            display_name(uri)
        ));
    } else {
        uri
    };
    Ok(UriSource::File(
        String::from_utf8_lossy(&percent_decode(local)).into_owned(),
    ))
}

/// Reads every buffer's bytes: the GLB `BIN` chunk, a `data:` URI or a side file, cut to the
/// length the buffer declares.
pub(super) fn resolve_buffers<'b>(
    doc: &::gltf::Document,
    blob: Option<&'b [u8]>,
    side: &SideFiles,
    path: &Path,
) -> Result<Vec<Cow<'b, [u8]>>, LoadError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let declared = buffer.length();
        let err = |msg: String| LoadError::new(path, Location::None, format!("buffer {i}: {msg}"));
        let mut bytes: Cow<'b, [u8]> = match buffer.source() {
            ::gltf::buffer::Source::Bin => Cow::Borrowed(blob.ok_or_else(|| {
                err(
                    "it refers to the GLB binary chunk, but the file has none; the file is \
                     corrupt - re-export it"
                        .to_owned(),
                )
            })?),
            ::gltf::buffer::Source::Uri(uri) => match parse_uri(uri).map_err(&err)? {
                UriSource::Data(d) => Cow::Owned(d),
                UriSource::File(name) => {
                    let quoted = quote_ref(uri, &name);
                    let hint = "put it next to the glTF file";
                    let file = side
                        .resolve(side.root(), &name)
                        .map_err(|e| err(e.describe("buffer file", &quoted, hint)))?;
                    // Only the declared bytes are read; a longer file is never measured.
                    let limit = declared as u64;
                    if limit > side.max_file_bytes() {
                        return Err(err(format!(
                            "it declares {declared} bytes, more than the limit of {} bytes for \
                             one file (LoadOptions::max_file_bytes); split the buffer",
                            side.max_file_bytes()
                        )));
                    }
                    Cow::Owned(
                        side.read(&file, Some(limit))
                            .map_err(|e| err(e.describe("buffer file", &quoted, hint)))?,
                    )
                }
            },
        };
        if bytes.len() < declared {
            return Err(LoadError::new(
                path,
                Location::None,
                format!(
                    "buffer {i} is shorter than the {declared} bytes it declares; the buffer \
                     file is truncated - copy or export it again"
                ),
            ));
        }
        // Keep only the declared bytes: messages about offsets then quote only what the
        // model declares.
        match &mut bytes {
            Cow::Borrowed(b) => {
                let full: &'b [u8] = b;
                *b = &full[..declared];
            }
            Cow::Owned(v) => v.truncate(declared),
        }
        out.push(bytes);
    }
    Ok(out)
}

fn view_slice<'b>(
    view: &::gltf::buffer::View,
    buffers: &'b [Cow<'_, [u8]>],
) -> Result<&'b [u8], String> {
    let buf = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("buffer view {} names a missing buffer", view.index()))?;
    let start = view.offset();
    let end = start.saturating_add(view.length());
    buf.get(start..end).ok_or_else(|| {
        format!(
            "buffer view {} (bytes {start}..{end}) lies outside its buffer ({} bytes)",
            view.index(),
            buf.len()
        )
    })
}

/// Calls `f(element, component, bytes)` for every component of `acc`, dense values first, then
/// sparse substitutions. Elements of an accessor without a buffer view are left to the caller's
/// zero initialisation.
fn visit(
    acc: &::gltf::Accessor,
    buffers: &[Cow<'_, [u8]>],
    mut f: impl FnMut(usize, usize, &[u8]),
) -> Result<(), String> {
    let ncomp = acc.dimensions().multiplicity();
    let cs = acc.data_type().size();
    let elem = ncomp * cs;
    let count = acc.count();
    let name = acc.index();
    if count == 0 {
        return Ok(());
    }
    if let Some(view) = acc.view() {
        let data = view_slice(&view, buffers)?;
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(format!(
                "accessor {name} has a byte stride of {stride}, smaller than its {elem}-byte elements"
            ));
        }
        let last = (count - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(acc.offset()))
            .and_then(|x| x.checked_add(elem));
        match last {
            Some(end) if end <= data.len() => {}
            _ => {
                return Err(format!(
                    "accessor {name} reads {count} elements past the end of buffer view {} ({} \
                     bytes)",
                    view.index(),
                    data.len()
                ));
            }
        }
        for i in 0..count {
            let base = acc.offset() + i * stride;
            for c in 0..ncomp {
                f(i, c, &data[base + c * cs..base + (c + 1) * cs]);
            }
        }
    } else if acc.sparse().is_none() {
        return Err(format!(
            "accessor {name} has neither a buffer view nor sparse values"
        ));
    }
    if let Some(sparse) = acc.sparse() {
        let n = sparse.count();
        let indices = sparse.indices();
        let isz = match indices.index_type() {
            ::gltf::accessor::sparse::IndexType::U8 => 1,
            ::gltf::accessor::sparse::IndexType::U16 => 2,
            ::gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let idata = view_slice(&indices.view(), buffers)?;
        let values = sparse.values();
        let vdata = view_slice(&values.view(), buffers)?;
        for k in 0..n {
            let at = indices.offset().saturating_add(k.saturating_mul(isz));
            let ib = idata.get(at..at.saturating_add(isz)).ok_or_else(|| {
                format!("accessor {name}: sparse index {k} lies outside its buffer view")
            })?;
            let target = match *ib {
                [a] => usize::from(a),
                [a, b] => usize::from(u16::from_le_bytes([a, b])),
                [a, b, c, d] => u32::from_le_bytes([a, b, c, d]) as usize,
                _ => usize::MAX,
            };
            if target >= count {
                // The index itself is not quoted: it is buffer data, not a declaration.
                return Err(format!(
                    "accessor {name}: sparse index {k} points beyond its {count} elements"
                ));
            }
            let at = values.offset().saturating_add(k.saturating_mul(elem));
            let vb = vdata.get(at..at.saturating_add(elem)).ok_or_else(|| {
                format!("accessor {name}: sparse value {k} lies outside its buffer view")
            })?;
            for c in 0..ncomp {
                f(target, c, &vb[c * cs..(c + 1) * cs]);
            }
        }
    }
    Ok(())
}

/// The accessor's element count, refused when its data cannot hold that many elements (checked
/// before anything is allocated for them).
pub(super) fn check_count(acc: &::gltf::Accessor) -> Result<usize, String> {
    let elem = (acc.dimensions().multiplicity() * acc.data_type().size()).max(1);
    if let Some(view) = acc.view()
        && acc.count() > view.length() / elem + 1
    {
        return Err(format!(
            "accessor {} has {} elements of {elem} bytes, more than buffer view {} ({} bytes) \
             holds",
            acc.index(),
            acc.count(),
            view.index(),
            view.length()
        ));
    }
    if acc.view().is_none() && acc.count() > MAX_VIEWLESS_COUNT {
        return Err(format!(
            "accessor {} has {} elements but no data; the file is corrupt",
            acc.index(),
            acc.count()
        ));
    }
    Ok(acc.count())
}

/// `len` copies of `zero`, or a message when memory is short (the count is bounded by the
/// accessor's data or [`MAX_VIEWLESS_COUNT`], and its uses by the budgets, but the machine may
/// still have less).
fn zeroed<T: Copy>(len: usize, zero: T) -> Result<Vec<T>, String> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| format!("there is not enough memory to decode {len} values"))?;
    v.resize(len, zero);
    Ok(v)
}

/// Reads `acc` as floats (normalised integers mapped to `[0, 1]` or `[-1, 1]` as the spec says),
/// `ncomp` per element.
pub(super) fn read_floats(
    acc: &::gltf::Accessor,
    buffers: &[Cow<'_, [u8]>],
) -> Result<Vec<f32>, String> {
    let ncomp = acc.dimensions().multiplicity();
    let count = check_count(acc)?;
    let mut out = zeroed(count * ncomp, 0.0f32)?;
    let dt = acc.data_type();
    let norm = acc.normalized();
    visit(acc, buffers, |i, c, b| {
        let v = match (dt, b) {
            (DataType::F32, &[a, b2, c2, d]) => f32::from_le_bytes([a, b2, c2, d]),
            (DataType::U8, &[a]) => {
                if norm {
                    f32::from(a) / 255.0
                } else {
                    f32::from(a)
                }
            }
            (DataType::I8, &[a]) => {
                let v = f32::from(a as i8);
                if norm { (v / 127.0).max(-1.0) } else { v }
            }
            (DataType::U16, &[a, b2]) => {
                let v = f32::from(u16::from_le_bytes([a, b2]));
                if norm { v / 65535.0 } else { v }
            }
            (DataType::I16, &[a, b2]) => {
                let v = f32::from(i16::from_le_bytes([a, b2]));
                if norm { (v / 32767.0).max(-1.0) } else { v }
            }
            (DataType::U32, &[a, b2, c2, d]) => u32::from_le_bytes([a, b2, c2, d]) as f32,
            _ => f32::NAN,
        };
        if let Some(slot) = out.get_mut(i * ncomp + c) {
            *slot = v;
        }
    })?;
    Ok(out)
}

fn read_indices(acc: &::gltf::Accessor, buffers: &[Cow<'_, [u8]>]) -> Result<Vec<u32>, String> {
    if acc.dimensions() != Dimensions::Scalar
        || !matches!(
            acc.data_type(),
            DataType::U8 | DataType::U16 | DataType::U32
        )
    {
        return Err(format!(
            "index accessor {} is not unsigned scalar data (it is {:?} {:?})",
            acc.index(),
            acc.dimensions(),
            acc.data_type()
        ));
    }
    let count = check_count(acc)?;
    let mut out = zeroed(count, 0u32)?;
    visit(acc, buffers, |i, _, b| {
        let v = match *b {
            [a] => u32::from(a),
            [a, b2] => u32::from(u16::from_le_bytes([a, b2])),
            [a, b2, c, d] => u32::from_le_bytes([a, b2, c, d]),
            _ => BAD_INDEX,
        };
        if let Some(slot) = out.get_mut(i) {
            *slot = v;
        }
    })?;
    Ok(out)
}

/// Which image data a glTF image is, so that images naming the same data decode once.
#[derive(Clone, PartialEq, Eq, Hash)]
enum ImageKey {
    /// A side file, by canonical path.
    File(PathBuf),
    /// An image in a buffer view, by view index.
    View(usize),
    /// A `data:` URI, by image index.
    Data(usize),
}

struct Builder<'a, 'b> {
    path: &'a Path,
    side: &'a SideFiles,
    buffers: &'a [Cow<'b, [u8]>],
    mesh: Mesh,
    warnings: Vec<String>,
    material_map: HashMap<Option<usize>, u32>,
    /// Textures by image index.
    images: HashMap<usize, Option<Texture>>,
    /// Textures by the data they decode, shared between image indices.
    image_files: HashMap<ImageKey, Option<Texture>>,
    budget: TextureBudget,
    skipped_modes: usize,
    object_set: HashSet<String>,
    /// Decoded float accessors, shared by every placement that uses them.
    floats: HashMap<usize, Rc<Vec<f32>>>,
    /// Decoded index accessors, shared likewise.
    indices: HashMap<usize, Rc<Vec<u32>>>,
    /// Accessors decoded so far (each once).
    decoded: usize,
    /// Vertices the whole model expands to (for reserving optional attributes once).
    total_vertices: u64,
    /// Where each primitive placement's vertices went (for animation).
    parts: Vec<PartRecord>,
}

/// `Vec::try_reserve_exact`, as a message on failure.
fn try_reserve<T>(v: &mut Vec<T>, additional: u64, what: &str) -> Result<(), String> {
    usize::try_from(additional)
        .ok()
        .and_then(|n| v.try_reserve_exact(n).ok())
        .ok_or_else(|| {
            format!(
                "there is not enough memory for {additional} {what}; free memory or load a \
                 smaller model"
            )
        })
}

impl<'a, 'b> Builder<'a, 'b> {
    /// An empty builder over the file's resolved buffers; `total_vertices` is what the first
    /// pass counted.
    fn new(
        path: &'a Path,
        side: &'a SideFiles,
        buffers: &'a [Cow<'b, [u8]>],
        warnings: Vec<String>,
        opts: &LoadOptions,
        total_vertices: u64,
    ) -> Self {
        Builder {
            path,
            side,
            buffers,
            mesh: Mesh::default(),
            warnings,
            material_map: HashMap::new(),
            images: HashMap::new(),
            image_files: HashMap::new(),
            budget: TextureBudget::new(opts.max_texture_bytes),
            skipped_modes: 0,
            object_set: HashSet::new(),
            floats: HashMap::new(),
            indices: HashMap::new(),
            decoded: 0,
            total_vertices,
            parts: Vec::new(),
        }
    }

    fn error(&self, msg: String) -> LoadError {
        LoadError::new(self.path, Location::None, msg)
    }

    /// Reserves the mesh's arrays for everything the placements add, failing with an error
    /// rather than aborting when memory is short.
    fn reserve(&mut self, t: &Totals) -> Result<(), LoadError> {
        let m = &mut self.mesh;
        try_reserve(&mut m.positions, t.vertices, "vertices")
            .and_then(|()| try_reserve(&mut m.indices, t.triangles, "triangles"))
            .and_then(|()| try_reserve(&mut m.material_ids, t.triangles, "triangles"))
            .map_err(|e| self.error(e))
    }

    /// Appends `values` to an optional per-vertex array, creating it (padded with `fill` for
    /// the vertices before, and reserved for the whole model) when this is its first primitive,
    /// or pads with `fill` when `values` is `None`.
    fn append<T: Copy>(
        total: u64,
        dst: &mut Option<Vec<T>>,
        values: Option<Vec<T>>,
        before: usize,
        added: usize,
        fill: T,
    ) -> Result<(), String> {
        match (dst.as_mut(), values) {
            (Some(d), Some(v)) => d.extend(v),
            (None, Some(v)) => {
                let mut d = Vec::new();
                try_reserve(&mut d, total.max((before + v.len()) as u64), "vertices")?;
                d.resize(before, fill);
                d.extend(v);
                *dst = Some(d);
            }
            (Some(d), None) => d.resize(before + added, fill),
            (None, None) => {}
        }
        Ok(())
    }

    /// Accessor `acc` as floats, decoded on first use.
    fn floats(&mut self, acc: &::gltf::Accessor) -> Result<Rc<Vec<f32>>, String> {
        if let Some(v) = self.floats.get(&acc.index()) {
            return Ok(Rc::clone(v));
        }
        let v = Rc::new(read_floats(acc, self.buffers)?);
        self.decoded += 1;
        self.floats.insert(acc.index(), Rc::clone(&v));
        Ok(v)
    }

    /// Accessor `acc` as indices, decoded on first use.
    fn indices(&mut self, acc: &::gltf::Accessor) -> Result<Rc<Vec<u32>>, String> {
        if let Some(v) = self.indices.get(&acc.index()) {
            return Ok(Rc::clone(v));
        }
        let v = Rc::new(read_indices(acc, self.buffers)?);
        self.decoded += 1;
        self.indices.insert(acc.index(), Rc::clone(&v));
        Ok(v)
    }

    /// Adds one placement's mesh.
    fn place(&mut self, p: &Placement) -> Result<(), LoadError> {
        let name = p
            .node
            .name()
            .or(p.mesh.name())
            .map(str::to_owned)
            .unwrap_or_else(|| format!("node {}", p.node.index()));
        if !self.object_set.contains(&name) {
            self.object_set.insert(name.clone());
            self.mesh.objects.push(name);
        }
        for prim in p.mesh.primitives() {
            let first_vertex = self.mesh.positions.len();
            self.primitive(&prim, p.world, p.mesh.index())?;
            let count = self.mesh.positions.len() - first_vertex;
            if count > 0 {
                self.parts.push(PartRecord {
                    node: p.node.index(),
                    mesh: p.mesh.index(),
                    primitive: prim.index(),
                    first_vertex,
                    count,
                });
            }
        }
        Ok(())
    }

    fn primitive(
        &mut self,
        prim: &::gltf::Primitive,
        world: Mat4,
        mesh_index: usize,
    ) -> Result<(), LoadError> {
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.skipped_modes += 1;
            return Ok(());
        }
        let what = format!("mesh {mesh_index} primitive {}", prim.index());
        let Some(pos_acc) = prim.get(&Semantic::Positions) else {
            self.warnings
                .push(format!("{what} has no POSITION attribute; skipped"));
            return Ok(());
        };
        if pos_acc.dimensions() != Dimensions::Vec3 {
            return Err(self.error(format!(
                "{what}: POSITION is {:?}, not VEC3; the file is corrupt - re-export it",
                pos_acc.dimensions()
            )));
        }
        let path = self.path;
        let wrap = |e: String| {
            LoadError::new(
                path,
                Location::None,
                format!("{what}: {e}; the file is corrupt - re-export it"),
            )
        };
        let no_memory = |e: String| LoadError::new(path, Location::None, format!("{what}: {e}"));
        let raw = self.floats(&pos_acc).map_err(wrap)?;
        let n = raw.len() / 3;
        let base = self.mesh.positions.len();
        self.mesh.positions.extend(
            raw.chunks_exact(3)
                .map(|c| world.transform_point3(Vec3::new(c[0], c[1], c[2]))),
        );

        let normal_m = Mat3::from_mat4(world).inverse().transpose();
        let mut attr_warn = Vec::new();
        let normals = match prim.get(&Semantic::Normals) {
            Some(a) if a.dimensions() == Dimensions::Vec3 && a.count() == n => {
                Some(self.floats(&a).map_err(wrap)?)
            }
            Some(_) => {
                attr_warn.push("NORMAL");
                None
            }
            None => None,
        }
        .map(|v| {
            v.chunks_exact(3)
                .map(|c| (normal_m * Vec3::new(c[0], c[1], c[2])).normalize_or_zero())
                .collect::<Vec<_>>()
        });
        let uvs = match prim.get(&Semantic::TexCoords(0)) {
            Some(a) if a.dimensions() == Dimensions::Vec2 && a.count() == n => {
                Some(self.floats(&a).map_err(wrap)?)
            }
            Some(_) => {
                attr_warn.push("TEXCOORD_0");
                None
            }
            None => None,
        }
        .map(|v| {
            v.chunks_exact(2)
                .map(|c| Vec2::new(c[0], c[1]))
                .collect::<Vec<_>>()
        });
        let colors = match prim.get(&Semantic::Colors(0)) {
            Some(a)
                if matches!(a.dimensions(), Dimensions::Vec3 | Dimensions::Vec4)
                    && a.count() == n =>
            {
                let k = a.dimensions().multiplicity();
                let v = self.floats(&a).map_err(wrap)?;
                Some(
                    v.chunks_exact(k)
                        .map(|c| Vec4::new(c[0], c[1], c[2], c.get(3).copied().unwrap_or(1.0)))
                        .collect::<Vec<_>>(),
                )
            }
            Some(_) => {
                attr_warn.push("COLOR_0");
                None
            }
            None => None,
        };
        if !attr_warn.is_empty() {
            self.warnings.push(format!(
                "{what}: ignored {} (wrong type or element count)",
                attr_warn.join(", ")
            ));
        }
        let total = self.total_vertices;
        Self::append(total, &mut self.mesh.normals, normals, base, n, Vec3::ZERO)
            .map_err(no_memory)?;
        Self::append(total, &mut self.mesh.uvs, uvs, base, n, Vec2::ZERO).map_err(no_memory)?;
        Self::append(total, &mut self.mesh.colors, colors, base, n, Vec4::ONE)
            .map_err(no_memory)?;

        let idx: Rc<Vec<u32>> = match prim.indices() {
            Some(a) => self.indices(&a).map_err(wrap)?,
            None => Rc::new((0..n as u32).collect()),
        };
        let flip = world.determinant() < 0.0;
        let at = |i: u32| -> u32 {
            if (i as usize) < n {
                (base + i as usize).try_into().unwrap_or(BAD_INDEX)
            } else {
                BAD_INDEX
            }
        };
        let material = self.material(prim.material());
        let before = self.mesh.indices.len();
        let push = |a: u32, b: u32, c: u32, tris: &mut Vec<[u32; 3]>| {
            let (a, b, c) = (at(a), at(b), at(c));
            tris.push(if flip { [a, c, b] } else { [a, b, c] });
        };
        let tris = &mut self.mesh.indices;
        match mode {
            Mode::Triangles => {
                for t in idx.chunks_exact(3) {
                    push(t[0], t[1], t[2], tris);
                }
            }
            Mode::TriangleStrip => {
                for (i, w) in idx.windows(3).enumerate() {
                    // Every odd triangle swaps its last two corners to keep one winding.
                    if i % 2 == 0 {
                        push(w[0], w[1], w[2], tris);
                    } else {
                        push(w[0], w[2], w[1], tris);
                    }
                }
            }
            _ => {
                if let Some((&first, rest)) = idx.split_first() {
                    for w in rest.windows(2) {
                        push(first, w[0], w[1], tris);
                    }
                }
            }
        }
        let added = self.mesh.indices.len() - before;
        self.mesh
            .material_ids
            .extend(std::iter::repeat_n(material, added));
        Ok(())
    }

    fn material(&mut self, m: ::gltf::Material) -> u32 {
        if let Some(&i) = self.material_map.get(&m.index()) {
            return i;
        }
        let material = match m.index() {
            None => Material::default(),
            Some(index) => {
                let pbr = m.pbr_metallic_roughness();
                let name = m
                    .name()
                    .map(str::to_owned)
                    .unwrap_or_else(|| format!("material {index}"));
                let texture = pbr.base_color_texture().and_then(|info| {
                    if info.tex_coord() != 0 {
                        self.warnings.push(format!(
                            "material '{}': its base colour texture uses TEXCOORD_{}, only \
                             TEXCOORD_0 is read",
                            display_name(&name),
                            info.tex_coord()
                        ));
                    }
                    let image = info.texture().source();
                    self.image(&image, &name)
                });
                Material {
                    name,
                    base_color: Vec4::from(pbr.base_color_factor()),
                    texture,
                }
            }
        };
        self.mesh.materials.push(material);
        let i = (self.mesh.materials.len() - 1) as u32;
        self.material_map.insert(m.index(), i);
        i
    }

    /// The texture of `image`, decoded once per distinct image data within the texture budget;
    /// `None` (and one warning) when it cannot be read, is refused or does not decode.
    fn image(&mut self, image: &::gltf::Image, material: &str) -> Option<Texture> {
        if let Some(t) = self.images.get(&image.index()) {
            return t.clone();
        }
        let out = match self.decode_image(image) {
            Ok(t) => t,
            Err(e) => {
                self.warnings.push(format!(
                    "material '{}': {e}; the material keeps its colour",
                    display_name(material)
                ));
                None
            }
        };
        self.images.insert(image.index(), out.clone());
        out
    }

    /// Finds and decodes `image`'s data. `Ok(None)` for data that already failed under another
    /// image index (warned about then).
    fn decode_image(&mut self, image: &::gltf::Image) -> Result<Option<Texture>, String> {
        let embedded = format!("embedded image {}", image.index());
        let (key, bytes, source): (ImageKey, Cow<[u8]>, String) = match image.source() {
            ::gltf::image::Source::View { view, .. } => {
                let key = ImageKey::View(view.index());
                if let Some(t) = self.image_files.get(&key) {
                    return Ok(t.clone());
                }
                let bytes = view_slice(&view, self.buffers)
                    .map_err(|e| format!("texture {embedded}: {e}"))?;
                (key, Cow::Borrowed(bytes), embedded)
            }
            ::gltf::image::Source::Uri { uri, .. } => {
                match parse_uri(uri).map_err(|e| format!("texture: {e}"))? {
                    UriSource::Data(d) => (ImageKey::Data(image.index()), Cow::Owned(d), embedded),
                    UriSource::File(name) => {
                        let quoted = quote_ref(uri, &name);
                        let hint = "put it next to the glTF file";
                        let file = self
                            .side
                            .resolve(self.side.root(), &name)
                            .map_err(|e| e.describe("texture", &quoted, hint))?;
                        let key = ImageKey::File(file.real.clone());
                        if let Some(t) = self.image_files.get(&key) {
                            return Ok(t.clone());
                        }
                        match self.side.read(&file, None) {
                            Ok(b) => (key, Cow::Owned(b), quoted),
                            Err(e) => {
                                self.image_files.insert(key, None);
                                return Err(e.describe("texture", &quoted, hint));
                            }
                        }
                    }
                }
            }
        };
        let result = self.budget.decode(&bytes, &source);
        let t = result.as_ref().ok().cloned();
        self.image_files.insert(key, t.clone());
        result.map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A glTF with one triangle mesh (3 vertices, indexed) placed by `nodes` nodes.
    fn instanced(nodes: usize) -> String {
        let mut buf = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        for i in [0u16, 1, 2, 0] {
            buf.extend_from_slice(&i.to_le_bytes());
        }
        let b64 = base64::engine::general_purpose::STANDARD.encode(&buf);
        let node_list: Vec<String> = (0..nodes)
            .map(|i| format!(r#"{{"mesh":0,"translation":[{i},0,0]}}"#))
            .collect();
        let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
        format!(
            r#"{{"asset":{{"version":"2.0"}},
            "buffers":[{{"byteLength":44,"uri":"data:;base64,{b64}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                         {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "nodes":[{}],"scenes":[{{"nodes":[{}]}}],"scene":0}}"#,
            node_list.join(","),
            roots.join(",")
        )
    }

    #[test]
    fn instances_share_one_decode_per_accessor() {
        let json = instanced(5);
        let doc = ::gltf::Gltf::from_slice(json.as_bytes()).unwrap().document;
        let opts = LoadOptions::default();
        let path = Path::new("mem.gltf");
        let side = SideFiles::new(path, &opts);
        let buffers = resolve_buffers(&doc, None, &side, path).unwrap();
        let roots: Vec<_> = doc.default_scene().unwrap().nodes().collect();
        let mut warnings = Vec::new();
        let totals = expanded_size(&doc, &roots, path, &opts, &mut warnings).unwrap();
        assert_eq!((totals.vertices, totals.triangles), (15, 5));
        let mut b = Builder::new(path, &side, &buffers, warnings, &opts, totals.vertices);
        b.reserve(&totals).unwrap();
        walk(&roots, path, true, None, &mut |p| b.place(p)).unwrap();
        // POSITION and the indices, each decoded once for five placements.
        assert_eq!(b.decoded, 2);
        assert_eq!(b.mesh.positions.len(), 15);
        assert_eq!(b.mesh.positions[13], Vec3::new(5.0, 0.0, 0.0));
        assert_eq!(b.mesh.indices.len(), 5);
        assert_eq!(b.mesh.indices[4], [12, 13, 14]);
        // Nothing was reserved twice: the arrays were sized once, up front.
        assert_eq!(b.mesh.positions.capacity(), 15);
    }
}
