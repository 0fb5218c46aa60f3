//! Wavefront OBJ loader, with `.mtl` materials (`Kd`, `d`/`Tr`, `map_Kd`).
//!
//! This is a hand-written parser rather than `tobj`: tobj's errors carry no line numbers (we
//! must say where a file is broken), it is slower on big files, and it cannot keep file vertex
//! `i` as mesh vertex `i` for position-only files.
//!
//! `mtllib` and `map_Kd` files are side files: they must lie inside the model's folder (see the
//! `side` module), and a missing or refused one is a warning, never an error. A name that does
//! not resolve is also tried as a bare file name next to the file that names it, for absolute
//! paths written on another machine. Vertices, texture coordinates, normals and the triangles
//! the faces make are counted as they are read and refused beyond
//! [`LoadOptions::max_vertices`] / [`LoadOptions::max_triangles`], so memory stays within the
//! budget whatever the file's size.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};

use super::image::TextureBudget;
use super::side::{SideError, SideFile, SideFiles, quote_ref};
use super::{
    BAD_INDEX, FxHashMap, LoadError, LoadOptions, Loaded, Location, RAISE_TRIANGLES,
    RAISE_VERTICES, display_name, finish,
};
use crate::color::srgb_to_linear_extended;
use crate::mesh::{Material, Mesh, Texture};

/// A `vt`/`vn` slot the face corner does not use.
const ABSENT: u32 = u32::MAX;
/// A `vt`/`vn` index that cannot be resolved (0, or before the first element).
const BAD_ATTR: u32 = u32::MAX - 1;

/// Statements that are valid OBJ but carry nothing a triangle mesh needs (smoothing groups,
/// lines, points, free-form geometry); ignored without a warning.
const KNOWN_IGNORED: &[&[u8]] = &[
    b"s",
    b"l",
    b"p",
    b"vp",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"mg",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"maplib",
    b"usemap",
];

/// Calls `f(line_number, line)` for every logical line: `\r` stripped, `\` continuations
/// joined (numbered by their first physical line), final line without newline included.
fn for_each_line<E>(
    data: &[u8],
    mut f: impl FnMut(usize, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    let mut joined: Vec<u8> = Vec::new();
    let mut joined_start = 0usize;
    let mut lineno = 0usize;
    for raw in data.split(|&b| b == b'\n') {
        lineno += 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        if let Some(head) = line.strip_suffix(b"\\") {
            if joined.is_empty() {
                joined_start = lineno;
            }
            joined.extend_from_slice(head);
            joined.push(b' ');
            continue;
        }
        if joined.is_empty() {
            f(lineno, line)?;
        } else {
            joined.extend_from_slice(line);
            f(joined_start, &joined)?;
            joined.clear();
        }
    }
    if !joined.is_empty() {
        f(joined_start, &joined)?;
    }
    Ok(())
}

fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.len() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.into_owned()
    }
}

fn parse_f32(tok: &[u8]) -> Option<f32> {
    std::str::from_utf8(tok).ok()?.parse::<f32>().ok()
}

/// Parses a decimal integer with an optional sign; `None` for anything else.
fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, tok.get(1..)?),
        b'+' => (false, tok.get(1..)?),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut v: i64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i64::from(d - b'0');
    }
    Some(if neg { -v } else { v })
}

/// Resolves a 1-based or negative (relative) OBJ index against `count` elements seen so far.
/// Positive indices stay absolute (forward references are checked at the end).
fn resolve(i: i64, count: usize) -> u32 {
    let r = if i > 0 {
        i - 1
    } else if i < 0 {
        count as i64 + i
    } else {
        -1
    };
    if (0..i64::from(BAD_ATTR)).contains(&r) {
        r as u32
    } else {
        BAD_INDEX
    }
}

/// A `map_Kd` reference: the name as written, and the folder of the `.mtl` file that wrote it
/// (absolute, lexical).
#[derive(Clone)]
struct MapRef {
    name: String,
    base: PathBuf,
}

/// One material of a `.mtl` library, before its texture is decoded.
struct MtlEntry {
    material: Material,
    texture: Option<MapRef>,
}

struct Parser<'p> {
    path: &'p Path,
    side: SideFiles,
    budget: TextureBudget,
    max_vertices: u64,
    max_triangles: u64,
    /// Triangles the faces read so far make.
    triangles: u64,
    positions: Vec<Vec3>,
    colors: Option<Vec<Vec4>>,
    texcoords: Vec<Vec2>,
    normals: Vec<Vec3>,
    /// Face corners as (v, vt, vn): v resolved (or [`BAD_INDEX`]), vt/vn resolved, [`ABSENT`] or
    /// [`BAD_ATTR`].
    corners: Vec<(u32, u32, u32)>,
    /// Faces as (first corner, corner count, material).
    faces: Vec<(u32, u32, u32)>,
    uses_attrs: bool,
    library: HashMap<String, MtlEntry>,
    materials: Vec<Material>,
    material_index: HashMap<String, u32>,
    current: Option<u32>,
    default_material: Option<u32>,
    /// Decoded textures by canonical path, so `./a.png` and `././a.png` decode once.
    textures: HashMap<PathBuf, Option<Texture>>,
    objects: Vec<String>,
    object_set: HashSet<String>,
    warnings: Vec<String>,
    unknown: usize,
    first_unknown: Option<(usize, String)>,
    short_faces: usize,
    missing_materials: Vec<String>,
}

impl<'p> Parser<'p> {
    fn err(&self, line: usize, msg: String) -> LoadError {
        LoadError::new(self.path, Location::Line(line), msg)
    }

    fn floats<const N: usize>(
        &self,
        line: usize,
        what: &str,
        toks: &mut dyn Iterator<Item = &[u8]>,
        required: usize,
    ) -> Result<([f32; N], usize), LoadError> {
        let mut out = [0.0f32; N];
        let mut n = 0;
        for tok in toks.take(N) {
            out[n] = parse_f32(tok).ok_or_else(|| {
                self.err(
                    line,
                    format!(
                        "'{}' is not a number in a '{what}' statement; the file is corrupt - \
                         fix the line or re-export the model",
                        show(tok)
                    ),
                )
            })?;
            n += 1;
        }
        if n < required {
            return Err(self.err(
                line,
                format!(
                    "a '{what}' statement needs at least {required} numbers but has {n}; the file \
                     is corrupt - fix the line or re-export the model"
                ),
            ));
        }
        Ok((out, n))
    }

    /// Refuses one more element when `have` already reach [`LoadOptions::max_vertices`].
    fn check_vertices(&self, line: usize, have: usize, what: &str) -> Result<(), LoadError> {
        if have as u64 >= self.max_vertices {
            return Err(self.err(
                line,
                format!(
                    "the file has more than {} {what}, the limit; {RAISE_VERTICES}",
                    self.max_vertices
                ),
            ));
        }
        Ok(())
    }

    fn statement(&mut self, lineno: usize, line: &[u8]) -> Result<(), LoadError> {
        // A `#` starts a comment anywhere on the line (some writers annotate faces).
        let line = match line.iter().position(|&b| b == b'#') {
            Some(i) => &line[..i],
            None => line,
        };
        let mut toks = tokens(line);
        let Some(key) = toks.next() else {
            return Ok(());
        };
        match key {
            b"v" => {
                self.check_vertices(lineno, self.positions.len(), "vertex positions ('v')")?;
                let (c, n) = self.floats::<7>(lineno, "v", &mut toks, 3)?;
                self.positions.push(Vec3::new(c[0], c[1], c[2]));
                if n >= 6 {
                    let rgb = Vec4::new(
                        srgb_to_linear_extended(c[3]),
                        srgb_to_linear_extended(c[4]),
                        srgb_to_linear_extended(c[5]),
                        1.0,
                    );
                    let len = self.positions.len();
                    let colors = self.colors.get_or_insert_with(Vec::new);
                    colors.resize(len - 1, Vec4::ONE);
                    colors.push(rgb);
                }
            }
            b"vt" => {
                self.check_vertices(lineno, self.texcoords.len(), "texture coordinates ('vt')")?;
                let (c, _) = self.floats::<3>(lineno, "vt", &mut toks, 1)?;
                // OBJ puts v = 0 at the bottom of the image; the mesh uses a top-left origin.
                self.texcoords.push(Vec2::new(c[0], 1.0 - c[1]));
            }
            b"vn" => {
                self.check_vertices(lineno, self.normals.len(), "normals ('vn')")?;
                let (c, _) = self.floats::<3>(lineno, "vn", &mut toks, 3)?;
                self.normals.push(Vec3::new(c[0], c[1], c[2]));
            }
            b"f" | b"fo" => self.face(lineno, toks)?,
            b"o" | b"g" => {
                let rest = rest_after_keyword(line);
                let name = String::from_utf8_lossy(rest).trim().to_owned();
                if !name.is_empty() && self.object_set.insert(name.clone()) {
                    self.objects.push(name);
                }
            }
            b"mtllib" => {
                let rest = String::from_utf8_lossy(rest_after_keyword(line))
                    .trim()
                    .to_owned();
                self.mtllib(&rest);
            }
            b"usemtl" => {
                let name = String::from_utf8_lossy(rest_after_keyword(line))
                    .trim()
                    .to_owned();
                self.usemtl(name);
            }
            k if KNOWN_IGNORED.contains(&k) => {}
            k => {
                self.unknown += 1;
                if self.first_unknown.is_none() {
                    self.first_unknown = Some((lineno, show(k)));
                }
            }
        }
        Ok(())
    }

    fn face<'a>(
        &mut self,
        lineno: usize,
        toks: impl Iterator<Item = &'a [u8]>,
    ) -> Result<(), LoadError> {
        let start = self.corners.len();
        for tok in toks {
            let mut parts = tok.split(|&b| b == b'/');
            let mut idx = [ABSENT; 3];
            let counts = [
                self.positions.len(),
                self.texcoords.len(),
                self.normals.len(),
            ];
            for (slot, part) in parts.by_ref().take(3).enumerate() {
                if part.is_empty() {
                    if slot == 0 {
                        return Err(self.err(
                            lineno,
                            format!(
                                "face corner '{}' has no vertex index; the file is corrupt - fix \
                                 the line or re-export the model",
                                show(tok)
                            ),
                        ));
                    }
                    continue;
                }
                let i = parse_i64(part).ok_or_else(|| {
                    self.err(
                        lineno,
                        format!(
                            "face corner '{}' holds '{}', which is not an integer index; the file \
                             is corrupt - fix the line or re-export the model",
                            show(tok),
                            show(part)
                        ),
                    )
                })?;
                let r = resolve(i, counts[slot]);
                idx[slot] = if r == BAD_INDEX && slot > 0 {
                    BAD_ATTR
                } else {
                    r
                };
            }
            if parts.next().is_some() {
                return Err(self.err(
                    lineno,
                    format!(
                        "face corner '{}' has more than three '/'-separated indices; the file is \
                         corrupt - fix the line or re-export the model",
                        show(tok)
                    ),
                ));
            }
            if idx[1] != ABSENT || idx[2] != ABSENT {
                self.uses_attrs = true;
            }
            self.corners.push((idx[0], idx[1], idx[2]));
        }
        let count = self.corners.len() - start;
        if count < 3 {
            self.corners.truncate(start);
            self.short_faces += 1;
            return Ok(());
        }
        self.triangles += count as u64 - 2;
        if self.triangles > self.max_triangles {
            return Err(self.err(
                lineno,
                format!(
                    "the faces up to this line make more than {} triangles, the limit; \
                     {RAISE_TRIANGLES}",
                    self.max_triangles
                ),
            ));
        }
        let material = match self.current {
            Some(m) => m,
            None => *self.default_material.get_or_insert_with(|| {
                self.materials.push(Material::default());
                (self.materials.len() - 1) as u32
            }),
        };
        self.faces.push((start as u32, count as u32, material));
        Ok(())
    }

    /// Resolves a side file `name` (as written) relative to `base`, falling back to its bare
    /// file name in `base` (for absolute paths from another machine; that file is inside).
    fn find(&self, base: &Path, name: &str) -> Result<SideFile, SideError> {
        let name = name.replace('\\', "/");
        let direct = self.side.resolve(base, &name);
        if direct.is_ok() {
            return direct;
        }
        match Path::new(&name).file_name().and_then(|b| b.to_str()) {
            Some(bare) if bare != name => self.side.resolve(base, bare).or(direct),
            _ => direct,
        }
    }

    fn mtllib(&mut self, rest: &str) {
        // A name with spaces is one file when that file exists; otherwise the statement lists
        // several files.
        let root = self.side.root().to_path_buf();
        let whole_is_file = || {
            self.side
                .resolve(&root, &rest.replace('\\', "/"))
                .is_ok_and(|f| f.real.is_file())
        };
        let files: Vec<String> = if !rest.contains(char::is_whitespace) || whole_is_file() {
            vec![rest.to_owned()]
        } else {
            rest.split_whitespace().map(str::to_owned).collect()
        };
        for file in files {
            let quoted = quote_ref(&file, &file.replace('\\', "/"));
            let read = self
                .find(&root, &file)
                .and_then(|f| self.side.read(&f, None).map(|bytes| (f, bytes)));
            match read {
                Ok((f, bytes)) => self.parse_mtl(&bytes, &f, &quoted),
                Err(e) => self.warnings.push(format!(
                    "{}; its materials use the default colour",
                    e.describe(
                        "material library",
                        &quoted,
                        "put the .mtl file next to the .obj"
                    )
                )),
            }
        }
    }

    /// Reads the materials of the `.mtl` file `mtl` (quoted in messages as `shown`).
    fn parse_mtl(&mut self, data: &[u8], mtl: &SideFile, shown: &str) {
        let mtl_dir = mtl
            .lexical
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| self.side.root().to_path_buf());
        let mut current: Option<String> = None;
        let mut warnings = Vec::new();
        let library = &mut self.library;
        let _ = for_each_line::<()>(data, |lineno, line| {
            let text = String::from_utf8_lossy(line);
            let text = text.trim();
            let mut toks = text.split_whitespace();
            let Some(key) = toks.next() else {
                return Ok(());
            };
            if key == "newmtl" {
                let name = text.get(key.len()..).unwrap_or("").trim().to_owned();
                library.insert(
                    name.clone(),
                    MtlEntry {
                        material: Material {
                            name: name.clone(),
                            ..Material::default()
                        },
                        texture: None,
                    },
                );
                current = Some(name);
                return Ok(());
            }
            let Some(entry) = current.as_ref().and_then(|n| library.get_mut(n)) else {
                return Ok(());
            };
            let nums: Vec<f32> = text
                .split_whitespace()
                .skip(1)
                .map_while(|t| t.parse::<f32>().ok())
                .collect();
            let bad = |what: &str| {
                format!(
                    "material library {shown}, line {lineno}: '{what}' needs numbers; ignored \
                     (the material keeps its default)"
                )
            };
            match key {
                "Kd" => match nums.as_slice() {
                    [r, g, b, ..] => {
                        entry.material.base_color =
                            Vec4::new(*r, *g, *b, entry.material.base_color.w)
                    }
                    [g] => {
                        entry.material.base_color =
                            Vec4::new(*g, *g, *g, entry.material.base_color.w)
                    }
                    _ => warnings.push(bad("Kd")),
                },
                "d" => match nums.first() {
                    Some(d) => entry.material.base_color.w = d.clamp(0.0, 1.0),
                    None => warnings.push(bad("d")),
                },
                "Tr" => match nums.first() {
                    Some(t) => entry.material.base_color.w = (1.0 - t).clamp(0.0, 1.0),
                    None => warnings.push(bad("Tr")),
                },
                "map_Kd" => match map_file_name(text) {
                    Some(file) => {
                        entry.texture = Some(MapRef {
                            name: file.to_owned(),
                            base: mtl_dir.clone(),
                        })
                    }
                    None => warnings.push(format!(
                        "material library {shown}, line {lineno}: 'map_Kd' has no file name; \
                         ignored"
                    )),
                },
                _ => {}
            }
            Ok(())
        });
        self.warnings.extend(warnings);
    }

    fn usemtl(&mut self, name: String) {
        if let Some(&i) = self.material_index.get(&name) {
            self.current = Some(i);
            return;
        }
        let material = match self.library.get(&name) {
            Some(entry) => {
                let mut m = entry.material.clone();
                if let Some(tex) = entry.texture.clone() {
                    m.texture = self.texture(&tex, &name);
                }
                m
            }
            None => {
                self.missing_materials.push(name.clone());
                Material {
                    name: name.clone(),
                    ..Material::default()
                }
            }
        };
        self.materials.push(material);
        let i = (self.materials.len() - 1) as u32;
        self.material_index.insert(name, i);
        self.current = Some(i);
    }

    /// The texture `map` names, decoded once per real file within the texture budget; `None`
    /// (and a warning) when it cannot be read, is refused, or does not decode.
    fn texture(&mut self, map: &MapRef, material: &str) -> Option<Texture> {
        let quoted = quote_ref(&map.name, &map.name.replace('\\', "/"));
        let warn = |this: &mut Self, e: String| {
            this.warnings.push(format!(
                "material '{}': {e}; the material keeps its colour",
                display_name(material)
            ));
        };
        let file = match self.find(&map.base, &map.name) {
            Ok(f) => f,
            Err(e) => {
                let msg = e.describe("texture", &quoted, "put it next to the .mtl file");
                warn(self, msg);
                return None;
            }
        };
        if let Some(t) = self.textures.get(&file.real) {
            return t.clone();
        }
        let decoded = self
            .side
            .read(&file, None)
            .map_err(|e| e.describe("texture", &quoted, "put it next to the .mtl file"))
            .and_then(|bytes| self.budget.decode(&bytes, &quoted));
        let t = match decoded {
            Ok(t) => Some(t),
            Err(e) => {
                warn(self, e);
                None
            }
        };
        self.textures.insert(file.real, t.clone());
        t
    }

    fn into_mesh(mut self) -> Result<Loaded, LoadError> {
        let npos = self.positions.len();
        let mut mesh = Mesh::default();
        let tri_count: usize = self.faces.iter().map(|f| f.1 as usize - 2).sum();
        mesh.indices.reserve(tri_count);
        mesh.material_ids.reserve(tri_count);
        let mut bad_attrs = 0usize;
        // Vertex id of each corner.
        let corner_vertex: Vec<u32> = if !self.uses_attrs {
            // Position-only faces: mesh vertex i is file vertex i, so counts match the file.
            mesh.positions = std::mem::take(&mut self.positions);
            if let Some(mut c) = self.colors.take() {
                c.resize(npos, Vec4::ONE);
                mesh.colors = Some(c);
            }
            self.corners.iter().map(|c| c.0).collect()
        } else {
            let has_uv = self.corners.iter().any(|c| c.1 != ABSENT);
            let has_n = self.corners.iter().any(|c| c.2 != ABSENT);
            let mut map: FxHashMap<(u32, u32, u32), u32> = FxHashMap::default();
            map.reserve(npos);
            let mut positions = Vec::with_capacity(npos);
            let mut uvs = Vec::new();
            let mut normals = Vec::new();
            let mut colors = self.colors.as_ref().map(|_| Vec::new());
            let mut ids = Vec::with_capacity(self.corners.len());
            for &key in &self.corners {
                if key.0 as usize >= npos {
                    ids.push(BAD_INDEX);
                    continue;
                }
                let next = positions.len() as u32;
                let id = *map.entry(key).or_insert(next);
                if id == next {
                    if next as u64 >= self.max_vertices {
                        return Err(LoadError::new(
                            self.path,
                            Location::None,
                            format!(
                                "the faces' distinct (v, vt, vn) corners make more than {} \
                                 vertices, the limit; {RAISE_VERTICES}",
                                self.max_vertices
                            ),
                        ));
                    }
                    positions.push(self.positions[key.0 as usize]);
                    if let (Some(out), Some(src)) = (&mut colors, &self.colors) {
                        out.push(src.get(key.0 as usize).copied().unwrap_or(Vec4::ONE));
                    }
                    if has_uv {
                        uvs.push(match self.texcoords.get(key.1 as usize) {
                            Some(&t) => t,
                            None => {
                                bad_attrs += usize::from(key.1 != ABSENT);
                                Vec2::ZERO
                            }
                        });
                    }
                    if has_n {
                        normals.push(match self.normals.get(key.2 as usize) {
                            Some(&n) => n,
                            None => {
                                bad_attrs += usize::from(key.2 != ABSENT);
                                Vec3::ZERO
                            }
                        });
                    }
                }
                ids.push(id);
            }
            mesh.positions = positions;
            mesh.uvs = has_uv.then_some(uvs);
            mesh.normals = has_n.then_some(normals);
            mesh.colors = colors;
            ids
        };
        for &(start, count, material) in &self.faces {
            let c = &corner_vertex[start as usize..(start + count) as usize];
            for k in 1..c.len() - 1 {
                mesh.indices.push([c[0], c[k], c[k + 1]]);
                mesh.material_ids.push(material);
            }
        }
        mesh.materials = self.materials;
        mesh.objects = self.objects;
        let mut warnings = self.warnings;
        if bad_attrs > 0 {
            warnings.push(format!(
                "{bad_attrs} vertices reference texture coordinates or normals that do not exist; \
                 those were set to zero - the file may be corrupt, re-export it"
            ));
        }
        if self.short_faces > 0 {
            warnings.push(format!(
                "ignored {} face(s) with fewer than 3 vertices",
                self.short_faces
            ));
        }
        if !self.missing_materials.is_empty() {
            warnings.push(format!(
                "{} material(s) are not defined in any material library ({}); they use the \
                 default colour",
                self.missing_materials.len(),
                self.missing_materials
                    .iter()
                    .map(|n| display_name(n))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        if let Some((line, key)) = self.first_unknown {
            warnings.push(format!(
                "ignored {} unknown statement(s) (the first is '{key}' on line {line})",
                self.unknown
            ));
        }
        finish(self.path, mesh, "OBJ".to_owned(), warnings, 1)
    }
}

/// The line after its first token, with the separating whitespace removed.
fn rest_after_keyword(line: &[u8]) -> &[u8] {
    let start = line
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(line.len());
    let line = &line[start..];
    let end = line
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(line.len());
    let rest = &line[end..];
    let skip = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
    &rest[skip..]
}

/// The file name of a `map_*` statement: skips options such as `-s 1 1 1` or `-clamp on`, then
/// takes the rest of the line (so names with spaces survive).
fn map_file_name(text: &str) -> Option<&str> {
    let mut rest = text.split_once(char::is_whitespace)?.1.trim_start();
    loop {
        let (tok, after) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
        let args = match tok {
            "-o" | "-s" | "-t" => 3,
            "-mm" => 2,
            "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-clamp" | "-imfchan"
            | "-texres" | "-type" => 1,
            _ => break,
        };
        rest = after.trim_start();
        for _ in 0..args {
            let (arg, after) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
            // -o/-s/-t take one to three numbers; stop at the first non-number.
            if args == 3 && arg.parse::<f32>().is_err() {
                break;
            }
            rest = after.trim_start();
        }
    }
    let name = rest.trim();
    (!name.is_empty()).then_some(name)
}

/// Parses an OBJ file held in `data`; `path` names it and locates its `.mtl` files.
pub(super) fn load(data: &[u8], path: &Path, opts: &LoadOptions) -> Result<Loaded, LoadError> {
    // Guesses from the file size, never more than the budgets allow.
    let guess = |per: usize, max: u64| (data.len() / per).min(usize::try_from(max).unwrap_or(0));
    let mut p = Parser {
        path,
        side: SideFiles::new(path, opts),
        budget: TextureBudget::new(opts.max_texture_bytes),
        max_vertices: opts.max_vertices,
        max_triangles: opts.max_triangles,
        triangles: 0,
        positions: Vec::with_capacity(guess(64, opts.max_vertices)),
        colors: None,
        texcoords: Vec::new(),
        normals: Vec::new(),
        corners: Vec::with_capacity(guess(24, opts.max_triangles.saturating_mul(3))),
        faces: Vec::with_capacity(guess(64, opts.max_triangles)),
        uses_attrs: false,
        library: HashMap::new(),
        materials: Vec::new(),
        material_index: HashMap::new(),
        current: None,
        default_material: None,
        textures: HashMap::new(),
        objects: Vec::new(),
        object_set: HashSet::new(),
        warnings: Vec::new(),
        unknown: 0,
        first_unknown: None,
        short_faces: 0,
        missing_materials: Vec::new(),
    };
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    for_each_line(data, |lineno, line| p.statement(lineno, line))?;
    p.into_mesh()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_options_are_skipped() {
        assert_eq!(
            map_file_name("map_Kd -s 1 1 1 my tex.png"),
            Some("my tex.png")
        );
        assert_eq!(
            map_file_name("map_Kd -clamp on -o 0.5 a.png"),
            Some("a.png")
        );
        assert_eq!(map_file_name("map_Kd tex.png"), Some("tex.png"));
        assert_eq!(map_file_name("map_Kd -s 2 tex.png"), Some("tex.png"));
        assert_eq!(map_file_name("map_Kd"), None);
    }

    #[test]
    fn relative_indices_resolve() {
        assert_eq!(resolve(1, 0), 0);
        assert_eq!(resolve(-1, 5), 4);
        assert_eq!(resolve(-6, 5), BAD_INDEX);
        assert_eq!(resolve(0, 5), BAD_INDEX);
    }

    #[test]
    fn continuation_lines_join() {
        let mut seen = Vec::new();
        for_each_line::<()>(b"a \\\r\nb\nc", |n, l| {
            seen.push((n, l.to_vec()));
            Ok(())
        })
        .unwrap();
        assert_eq!(seen, vec![(1, b"a  b".to_vec()), (3, b"c".to_vec())]);
    }
}
