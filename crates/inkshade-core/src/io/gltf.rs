//! glTF 2.0 loader (`.gltf` JSON and `.glb` binary), built on the `gltf` crate's document model.
//!
//! The crate's `import` feature is not used (it pulls in the heavy `image` crate), so buffers
//! and images are resolved here: the GLB `BIN` chunk, `data:` URIs and relative files. Accessors
//! are decoded here too, with every offset checked, because the crate's `Reader` panics on some
//! malformed files (an accessor with `count: 0`, a mismatched element type) and its errors are
//! a bare `None`.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use base64::Engine as _;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use super::{BAD_INDEX, LoadError, Loaded, Location, finish};
use crate::mesh::{Material, Mesh, Texture};

/// Most elements read from an accessor that has no buffer view (all zeros plus sparse values);
/// a larger count is surely corrupt and would only exhaust memory.
const MAX_VIEWLESS_COUNT: usize = 1 << 24;
/// Most mesh instances placed by the node hierarchy (guards against exponential DAGs).
const MAX_INSTANCES: usize = 100_000;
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
pub(super) fn load(data: &[u8], path: &Path) -> Result<Loaded, LoadError> {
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
    let dir = path.parent().unwrap_or(Path::new(""));
    let buffers = resolve_buffers(&doc, blob.as_deref(), dir, path)?;
    let mut b = Builder {
        path,
        dir,
        buffers: &buffers,
        mesh: Mesh::default(),
        warnings: Vec::new(),
        material_map: HashMap::new(),
        images: HashMap::new(),
        skipped_modes: 0,
        instances: 0,
        object_set: HashSet::new(),
    };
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
    let mut ancestors = Vec::new();
    for root in roots {
        b.node(&root, Mat4::IDENTITY, &mut ancestors)?;
    }
    if b.skipped_modes > 0 {
        b.warnings.push(format!(
            "skipped {} point or line primitive(s); only triangles are rendered",
            b.skipped_modes
        ));
    }
    if b.instances > MAX_INSTANCES {
        b.warnings.push(format!(
            "the node hierarchy places more than {MAX_INSTANCES} mesh instances; the rest were \
             skipped"
        ));
    }
    let format = if is_glb { "glTF binary (.glb)" } else { "glTF" };
    let Builder { mesh, warnings, .. } = b;
    finish(path, mesh, format.to_owned(), warnings, 0)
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

/// The bytes a URI names: a `data:` URI's payload or a file relative to `dir`.
fn uri_bytes(uri: &str, dir: &Path) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest
            .split_once(',')
            .ok_or_else(|| "the data: URI has no ',' before its payload".to_owned())?;
        return if header.ends_with(";base64") {
            base64::engine::general_purpose::STANDARD
                .decode(payload.trim())
                .map_err(|e| format!("the data: URI holds invalid base64 ({e})"))
        } else {
            Ok(percent_decode(payload))
        };
    }
    let lower = uri.to_ascii_lowercase();
    if lower.starts_with("http://") || lower.starts_with("https://") {
        return Err(format!(
            "'{uri}' is a remote URI; remote URIs are not fetched - download the file and \
             reference it locally"
        ));
    }
    let local = if let Some(p) = uri.strip_prefix("file://") {
        p
    } else if uri.contains("://") {
        return Err(format!(
            "'{uri}' uses an unsupported URI scheme; reference a local file"
        ));
    } else {
        uri
    };
    let decoded = String::from_utf8_lossy(&percent_decode(local)).into_owned();
    let file = dir.join(&decoded);
    super::read_side_file(&file).map_err(|e| {
        format!(
            "cannot read {} ({e}); put it next to the glTF file",
            file.display()
        )
    })
}

fn resolve_buffers<'b>(
    doc: &::gltf::Document,
    blob: Option<&'b [u8]>,
    dir: &Path,
    path: &Path,
) -> Result<Vec<Cow<'b, [u8]>>, LoadError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let bytes: Cow<'b, [u8]> = match buffer.source() {
            ::gltf::buffer::Source::Bin => Cow::Borrowed(blob.ok_or_else(|| {
                LoadError::new(
                    path,
                    Location::None,
                    format!(
                        "buffer {i} refers to the GLB binary chunk, but the file has none; the \
                         file is corrupt - re-export it"
                    ),
                )
            })?),
            ::gltf::buffer::Source::Uri(uri) => {
                Cow::Owned(uri_bytes(uri, dir).map_err(|e| {
                    LoadError::new(path, Location::None, format!("buffer {i}: {e}"))
                })?)
            }
        };
        if bytes.len() < buffer.length() {
            return Err(LoadError::new(
                path,
                Location::None,
                format!(
                    "buffer {i} declares {} bytes but its data has only {}; the buffer file is \
                     truncated - copy or export it again",
                    buffer.length(),
                    bytes.len()
                ),
            ));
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
                return Err(format!(
                    "accessor {name}: sparse index {target} is beyond its {count} elements"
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
fn check_count(acc: &::gltf::Accessor) -> Result<usize, String> {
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

/// Reads `acc` as floats (normalised integers mapped to `[0, 1]` or `[-1, 1]` as the spec says),
/// `ncomp` per element.
fn read_floats(acc: &::gltf::Accessor, buffers: &[Cow<'_, [u8]>]) -> Result<Vec<f32>, String> {
    let ncomp = acc.dimensions().multiplicity();
    let count = check_count(acc)?;
    let mut out = vec![0.0f32; count * ncomp];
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
    let mut out = vec![0u32; count];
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

struct Builder<'a, 'b> {
    path: &'a Path,
    dir: &'a Path,
    buffers: &'a [Cow<'b, [u8]>],
    mesh: Mesh,
    warnings: Vec<String>,
    material_map: HashMap<Option<usize>, u32>,
    images: HashMap<usize, Option<Texture>>,
    skipped_modes: usize,
    instances: usize,
    object_set: HashSet<String>,
}

/// Appends `values` to an optional per-vertex array, creating it (padded with `fill` for the
/// vertices before) when this is its first primitive, or pads with `fill` when `values` is
/// `None`.
fn append<T: Copy>(
    dst: &mut Option<Vec<T>>,
    values: Option<Vec<T>>,
    before: usize,
    added: usize,
    fill: T,
) {
    match (dst.as_mut(), values) {
        (Some(d), Some(v)) => d.extend(v),
        (None, Some(v)) => {
            let mut d = vec![fill; before];
            d.extend(v);
            *dst = Some(d);
        }
        (Some(d), None) => d.resize(before + added, fill),
        (None, None) => {}
    }
}

impl Builder<'_, '_> {
    fn error(&self, msg: String) -> LoadError {
        LoadError::new(self.path, Location::None, msg)
    }

    fn node(
        &mut self,
        node: &::gltf::Node,
        parent: Mat4,
        ancestors: &mut Vec<usize>,
    ) -> Result<(), LoadError> {
        if ancestors.contains(&node.index()) {
            self.warnings.push(format!(
                "node {} is its own ancestor (a cycle in the hierarchy); the cycle was cut",
                node.index()
            ));
            return Ok(());
        }
        if ancestors.len() >= MAX_DEPTH {
            self.warnings.push(format!(
                "the node hierarchy is deeper than {MAX_DEPTH} levels; deeper nodes were skipped"
            ));
            return Ok(());
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            self.instances += 1;
            if self.instances <= MAX_INSTANCES {
                let name = node
                    .name()
                    .or(mesh.name())
                    .map(str::to_owned)
                    .unwrap_or_else(|| format!("node {}", node.index()));
                if self.object_set.insert(name.clone()) {
                    self.mesh.objects.push(name);
                }
                for prim in mesh.primitives() {
                    self.primitive(&prim, world, mesh.index())?;
                }
            }
        }
        ancestors.push(node.index());
        for child in node.children() {
            self.node(&child, world, ancestors)?;
        }
        ancestors.pop();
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
        let bufs = self.buffers;
        let path = self.path;
        let wrap = |e: String| {
            LoadError::new(
                path,
                Location::None,
                format!("{what}: {e}; the file is corrupt - re-export it"),
            )
        };
        let raw = read_floats(&pos_acc, bufs).map_err(wrap)?;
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
                Some(read_floats(&a, bufs).map_err(wrap)?)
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
                Some(read_floats(&a, bufs).map_err(wrap)?)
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
                let v = read_floats(&a, bufs).map_err(wrap)?;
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
        append(&mut self.mesh.normals, normals, base, n, Vec3::ZERO);
        append(&mut self.mesh.uvs, uvs, base, n, Vec2::ZERO);
        append(&mut self.mesh.colors, colors, base, n, Vec4::ONE);

        let idx: Vec<u32> = match prim.indices() {
            Some(a) => read_indices(&a, bufs).map_err(wrap)?,
            None => (0..n as u32).collect(),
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
                            "material '{name}': its base colour texture uses TEXCOORD_{}, only \
                             TEXCOORD_0 is read",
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

    fn image(&mut self, image: &::gltf::Image, material: &str) -> Option<Texture> {
        if let Some(t) = self.images.get(&image.index()) {
            return t.clone();
        }
        let (bytes, source) = match image.source() {
            ::gltf::image::Source::View { view, .. } => (
                view_slice(&view, self.buffers).map(<[u8]>::to_vec),
                format!("embedded image {}", image.index()),
            ),
            ::gltf::image::Source::Uri { uri, .. } => {
                let source = if uri.starts_with("data:") {
                    format!("embedded image {}", image.index())
                } else {
                    self.dir.join(uri).display().to_string()
                };
                (uri_bytes(uri, self.dir), source)
            }
        };
        let texture = bytes.and_then(|b| super::image::decode_texture(&b, &source));
        let out = match texture {
            Ok(t) => Some(t),
            Err(e) => {
                self.warnings.push(format!(
                    "material '{material}': {e}; the material keeps its colour"
                ));
                None
            }
        };
        self.images.insert(image.index(), out.clone());
        out
    }
}
