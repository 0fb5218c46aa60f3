//! Stanford PLY loader: ASCII, binary little-endian and binary big-endian.
//!
//! Hand-written rather than `ply-rs`: ply-rs allocates a map per element (far too slow for
//! million-face scans), reports no byte offsets, and does not read `tristrips`. Binary files
//! whose face records are `uchar` count + `int`/`uint` indices take a tight fast path.
//!
//! Header counts are never trusted for allocation: buffers are reserved for no more records
//! than the remaining bytes can hold, and a count the data cannot hold is reported as a
//! truncated file. Counts the data does hold are then held to the budgets:
//! [`LoadOptions::max_vertices`] for the vertex element and [`LoadOptions::max_triangles`] for
//! the triangles the faces make.

use std::path::Path;

use glam::{Vec2, Vec3, Vec4};

use super::{
    BAD_INDEX, LoadError, LoadOptions, Loaded, Location, RAISE_TRIANGLES, RAISE_VERTICES, finish,
};
use crate::color::srgb_to_linear;
use crate::mesh::Mesh;

/// Most entries accepted in one list (a face with more corners is surely corrupt data).
const MAX_LIST: i64 = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value that maps an integer colour channel to 1.0.
    fn color_max(self) -> f64 {
        match self {
            Scalar::I8 => 127.0,
            Scalar::U8 => 255.0,
            Scalar::I16 => 32767.0,
            Scalar::U16 => 65535.0,
            Scalar::I32 => 2147483647.0,
            Scalar::U32 => 4294967295.0,
            Scalar::F32 | Scalar::F64 => 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    line: usize,
}

impl Element {
    /// Smallest possible record size in bytes (lists counted as empty).
    fn min_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) | Kind::List(s, _) => s.size(),
            })
            .sum()
    }

    fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0, |acc, p| match p.kind {
            Kind::Scalar(s) => Some(acc + s.size()),
            Kind::List(..) => None,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Le,
    Be,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    body: usize,
    /// Line number of the first body line (ASCII error messages).
    body_line: usize,
}

fn parse_header(data: &[u8], path: &Path) -> Result<Header, LoadError> {
    let err = |line: usize, msg: String| LoadError::new(path, Location::Line(line), msg);
    let mut pos = 0usize;
    let mut lineno = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        lineno += 1;
        let Some(rest) = data.get(pos..).filter(|r| !r.is_empty()) else {
            return Err(err(
                lineno,
                "the PLY header has no 'end_header' line; the file is truncated or not a PLY file"
                    .into(),
            ));
        };
        let (raw, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], pos + i + 1),
            None => (rest, data.len()),
        };
        pos = next;
        let line = String::from_utf8_lossy(raw.strip_suffix(b"\r").unwrap_or(raw)).into_owned();
        let mut toks = line.split_whitespace();
        let key = toks.next().unwrap_or("");
        if lineno == 1 {
            if key != "ply" {
                return Err(err(
                    1,
                    "the file does not start with 'ply'; it is not a PLY file".into(),
                ));
            }
            continue;
        }
        match key {
            "" | "comment" | "obj_info" => {}
            "format" => {
                encoding = Some(match toks.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Le,
                    Some("binary_big_endian") => Encoding::Be,
                    other => {
                        return Err(err(
                            lineno,
                            format!(
                                "unknown PLY format '{}'; expected ascii, binary_little_endian \
                                 or binary_big_endian",
                                other.unwrap_or("")
                            ),
                        ));
                    }
                });
            }
            "element" => {
                let (Some(name), Some(count)) = (toks.next(), toks.next()) else {
                    return Err(err(
                        lineno,
                        "an 'element' line needs a name and a count, e.g. 'element vertex 8'"
                            .into(),
                    ));
                };
                let count = count.parse::<u64>().map_err(|_| {
                    err(
                        lineno,
                        format!(
                            "element '{name}' has count '{count}', which is not a whole number"
                        ),
                    )
                })?;
                elements.push(Element {
                    name: name.to_owned(),
                    count,
                    props: Vec::new(),
                    line: lineno,
                });
            }
            "property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(err(
                        lineno,
                        "a 'property' line comes before any 'element'".into(),
                    ));
                };
                let words: Vec<&str> = toks.collect();
                let bad_type = |t: &str| {
                    err(
                        lineno,
                        format!(
                            "unknown property type '{t}'; PLY types are char, uchar, short, \
                             ushort, int, uint, float, double (or int8 ... float64)"
                        ),
                    )
                };
                let prop = match words.as_slice() {
                    ["list", ct, it, name] => {
                        let ct = Scalar::parse(ct).ok_or_else(|| bad_type(ct))?;
                        let it = Scalar::parse(it).ok_or_else(|| bad_type(it))?;
                        if ct.is_float() {
                            return Err(err(
                                lineno,
                                format!("list '{name}' has a floating-point count type"),
                            ));
                        }
                        Property {
                            name: (*name).to_owned(),
                            kind: Kind::List(ct, it),
                        }
                    }
                    [ty, name] => Property {
                        name: (*name).to_owned(),
                        kind: Kind::Scalar(Scalar::parse(ty).ok_or_else(|| bad_type(ty))?),
                    },
                    _ => {
                        return Err(err(
                            lineno,
                            format!(
                                "malformed property line '{line}'; expected 'property TYPE NAME' \
                                 or 'property list COUNT_TYPE ITEM_TYPE NAME'"
                            ),
                        ));
                    }
                };
                el.props.push(prop);
            }
            "end_header" => break,
            other => {
                return Err(err(
                    lineno,
                    format!(
                        "unknown header keyword '{other}'; the header is corrupt - re-export the \
                         model"
                    ),
                ));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| {
        err(
            lineno,
            "the PLY header has no 'format' line; the file is corrupt".into(),
        )
    })?;
    Ok(Header {
        encoding,
        elements,
        body: pos,
        body_line: lineno + 1,
    })
}

/// What a vertex property feeds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Pos(usize),
    Normal(usize),
    Color(usize),
    Uv(usize),
    Skip,
}

fn vertex_role(name: &str) -> Role {
    match name {
        "x" => Role::Pos(0),
        "y" => Role::Pos(1),
        "z" => Role::Pos(2),
        "nx" | "normal_x" => Role::Normal(0),
        "ny" | "normal_y" => Role::Normal(1),
        "nz" | "normal_z" => Role::Normal(2),
        "red" | "r" | "diffuse_red" => Role::Color(0),
        "green" | "g" | "diffuse_green" => Role::Color(1),
        "blue" | "b" | "diffuse_blue" => Role::Color(2),
        "alpha" | "a" | "diffuse_alpha" => Role::Color(3),
        "u" | "s" | "texture_u" | "texture_s" => Role::Uv(0),
        "v" | "t" | "texture_v" | "texture_t" => Role::Uv(1),
        _ => Role::Skip,
    }
}

/// Reads the body's values one by one, for either encoding.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    encoding: Encoding,
    line: usize,
    path: &'a Path,
    /// Element name and record number, for messages.
    element: &'a str,
    record: u64,
    count: u64,
}

impl<'a> Cursor<'a> {
    fn location(&self) -> Location {
        match self.encoding {
            Encoding::Ascii => Location::Line(self.line),
            _ => Location::Byte(self.pos as u64),
        }
    }

    fn truncated(&self) -> LoadError {
        LoadError::new(
            self.path,
            self.location(),
            format!(
                "the file ends inside element '{}' record {} of {}; the file is truncated - \
                 download or export it again",
                self.element, self.record, self.count
            ),
        )
    }

    fn ascii_token(&mut self) -> Option<&'a [u8]> {
        let data = self.data;
        while let Some(&b) = data.get(self.pos) {
            if b == b'\n' {
                self.line += 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while data.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        (self.pos > start).then(|| &data[start..self.pos])
    }

    fn bytes(&mut self, n: usize) -> Result<&'a [u8], LoadError> {
        let b = self
            .data
            .get(self.pos..self.pos + n)
            .ok_or_else(|| self.truncated())?;
        self.pos += n;
        Ok(b)
    }

    fn not_a_number(&self, tok: &[u8], ty: Scalar) -> LoadError {
        LoadError::new(
            self.path,
            self.location(),
            format!(
                "'{}' in element '{}' record {} is not a valid {ty:?} value; the file is corrupt \
                 - re-export it",
                String::from_utf8_lossy(tok),
                self.element,
                self.record
            ),
        )
    }

    fn float(&mut self, ty: Scalar) -> Result<f64, LoadError> {
        if self.encoding == Encoding::Ascii {
            let tok = self.ascii_token().ok_or_else(|| self.truncated())?;
            let v = std::str::from_utf8(tok)
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| self.not_a_number(tok, ty))?;
            return Ok(v);
        }
        let be = self.encoding == Encoding::Be;
        let b = self.bytes(ty.size())?;
        Ok(decode(b, ty, be))
    }

    fn int(&mut self, ty: Scalar) -> Result<i64, LoadError> {
        if self.encoding == Encoding::Ascii {
            let tok = self.ascii_token().ok_or_else(|| self.truncated())?;
            let s = std::str::from_utf8(tok).unwrap_or("");
            if let Ok(v) = s.parse::<i64>() {
                return Ok(v);
            }
            // Some writers print integers as "3.0".
            return match s.parse::<f64>() {
                Ok(f) if f.is_finite() && f.fract() == 0.0 => Ok(f as i64),
                _ => Err(self.not_a_number(tok, ty)),
            };
        }
        let be = self.encoding == Encoding::Be;
        let b = self.bytes(ty.size())?;
        let f = decode(b, ty, be);
        Ok(if f.is_finite() { f as i64 } else { -1 })
    }
}

/// Decodes one binary scalar; `b` holds exactly `ty.size()` bytes (else 0).
fn decode(b: &[u8], ty: Scalar, be: bool) -> f64 {
    macro_rules! num {
        ($t:ty, $n:expr) => {{
            let mut a = [0u8; $n];
            if b.len() == $n {
                a.copy_from_slice(b);
            }
            if be {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    match ty {
        Scalar::I8 => f64::from(num!(i8, 1)),
        Scalar::U8 => f64::from(num!(u8, 1)),
        Scalar::I16 => f64::from(num!(i16, 2)),
        Scalar::U16 => f64::from(num!(u16, 2)),
        Scalar::I32 => f64::from(num!(i32, 4)),
        Scalar::U32 => f64::from(num!(u32, 4)),
        Scalar::F32 => f64::from(num!(f32, 4)),
        Scalar::F64 => num!(f64, 8),
    }
}

/// Converts a file index to a mesh index ([`BAD_INDEX`] when it cannot be one).
fn to_index(i: i64) -> u32 {
    if (0..i64::from(BAD_INDEX)).contains(&i) {
        i as u32
    } else {
        BAD_INDEX
    }
}

struct Vertices {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    colors: Option<Vec<Vec4>>,
    uvs: Option<Vec<Vec2>>,
}

/// The error for a vertex element over [`LoadOptions::max_vertices`].
fn too_many_vertices(cur: &Cursor, el: &Element, max: u64) -> LoadError {
    LoadError::new(
        cur.path,
        Location::Line(el.line),
        format!(
            "element 'vertex' declares {} vertices, more than the limit of {max}; \
             {RAISE_VERTICES}",
            el.count
        ),
    )
}

/// The error for faces that make more than [`LoadOptions::max_triangles`] triangles.
fn too_many_triangles(cur: &Cursor, max: u64) -> LoadError {
    LoadError::new(
        cur.path,
        cur.location(),
        format!(
            "the faces up to element '{}' record {} make more than {max} triangles, the limit; \
             {RAISE_TRIANGLES}",
            cur.element, cur.record
        ),
    )
}

fn read_vertices(cur: &mut Cursor, el: &Element, max_vertices: u64) -> Result<Vertices, LoadError> {
    let roles: Vec<Role> = el.props.iter().map(|p| vertex_role(&p.name)).collect();
    let has = |f: fn(Role) -> bool| roles.iter().any(|&r| f(r));
    let has_n = has(|r| matches!(r, Role::Normal(_)));
    let has_c = has(|r| matches!(r, Role::Color(_)));
    let has_uv = has(|r| matches!(r, Role::Uv(_)));
    for axis in ["x", "y", "z"] {
        if !el
            .props
            .iter()
            .any(|p| p.name == axis && matches!(p.kind, Kind::Scalar(_)))
        {
            return Err(LoadError::new(
                cur.path,
                Location::Line(el.line),
                format!("the vertex element has no scalar '{axis}' property; the file is corrupt"),
            ));
        }
    }
    // Reserve no more than the remaining bytes could hold, so a lying count cannot exhaust
    // memory.
    let remaining = cur.data.len().saturating_sub(cur.pos);
    let cap = (el.count as usize).min(remaining / el.min_size().max(2));
    let mut v = Vertices {
        positions: Vec::with_capacity(cap),
        normals: has_n.then(|| Vec::with_capacity(cap)),
        colors: has_c.then(|| Vec::with_capacity(cap)),
        uvs: has_uv.then(|| Vec::with_capacity(cap)),
    };
    let color_scale: Vec<f64> = el
        .props
        .iter()
        .map(|p| match p.kind {
            Kind::Scalar(s) | Kind::List(s, _) => 1.0 / s.color_max(),
        })
        .collect();
    let mut push = |vals: &[f64; 12]| {
        v.positions
            .push(Vec3::new(vals[0] as f32, vals[1] as f32, vals[2] as f32));
        if let Some(n) = &mut v.normals {
            n.push(Vec3::new(vals[3] as f32, vals[4] as f32, vals[5] as f32));
        }
        if let Some(c) = &mut v.colors {
            c.push(Vec4::new(
                srgb_to_linear(vals[6] as f32),
                srgb_to_linear(vals[7] as f32),
                srgb_to_linear(vals[8] as f32),
                (vals[9] as f32).clamp(0.0, 1.0),
            ));
        }
        if let Some(t) = &mut v.uvs {
            // PLY puts v = 0 at the bottom of the image; the mesh uses a top-left origin.
            t.push(Vec2::new(vals[10] as f32, 1.0 - vals[11] as f32));
        }
    };
    let slot = |r: Role| match r {
        Role::Pos(i) => i,
        Role::Normal(i) => 3 + i,
        Role::Color(i) => 6 + i,
        Role::Uv(i) => 10 + i,
        Role::Skip => usize::MAX,
    };
    let init = {
        let mut a = [0.0f64; 12];
        a[9] = 1.0;
        a
    };
    cur.element = "vertex";
    cur.count = el.count;
    if let (Some(stride), true) = (el.fixed_size(), cur.encoding != Encoding::Ascii) {
        // Fixed-size binary records: check the length once, then decode without a cursor.
        let be = cur.encoding == Encoding::Be;
        let need = (stride as u64).saturating_mul(el.count);
        let have = remaining as u64;
        if need > have {
            cur.record = have / stride.max(1) as u64;
            cur.pos += (cur.record as usize) * stride;
            return Err(cur.truncated());
        }
        if el.count > max_vertices {
            return Err(too_many_vertices(cur, el, max_vertices));
        }
        let mut layout = Vec::new();
        let mut off = 0;
        for (i, p) in el.props.iter().enumerate() {
            if let Kind::Scalar(s) = p.kind {
                if roles[i] != Role::Skip {
                    let scale = if matches!(roles[i], Role::Color(_)) {
                        color_scale[i]
                    } else {
                        1.0
                    };
                    layout.push((off, s, slot(roles[i]), scale));
                }
                off += s.size();
            }
        }
        let body = &cur.data[cur.pos..cur.pos + need as usize];
        let xyz_f32 = layout.len() == 3
            && layout.iter().all(|l| l.1 == Scalar::F32)
            && layout.iter().map(|l| l.2).eq(0..3);
        if xyz_f32 {
            let (ox, oy, oz) = (layout[0].0, layout[1].0, layout[2].0);
            let rd = |r: &[u8], o: usize| -> f32 {
                let a = [r[o], r[o + 1], r[o + 2], r[o + 3]];
                if be {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }
            };
            v.positions.extend(
                body.chunks_exact(stride)
                    .map(|r| Vec3::new(rd(r, ox), rd(r, oy), rd(r, oz))),
            );
        } else {
            for rec in body.chunks_exact(stride) {
                let mut vals = init;
                for &(o, s, k, scale) in &layout {
                    vals[k] = decode(&rec[o..o + s.size()], s, be) * scale;
                }
                push(&vals);
            }
        }
        cur.pos += need as usize;
        return Ok(v);
    }
    for r in 0..el.count {
        cur.record = r;
        if r >= max_vertices {
            // The data really holds this many records (the ones before were read).
            return Err(too_many_vertices(cur, el, max_vertices));
        }
        let mut vals = init;
        for (i, p) in el.props.iter().enumerate() {
            match p.kind {
                Kind::Scalar(s) => {
                    let x = cur.float(s)?;
                    let k = slot(roles[i]);
                    if let Some(dst) = vals.get_mut(k) {
                        let scale = if matches!(roles[i], Role::Color(_)) {
                            color_scale[i]
                        } else {
                            1.0
                        };
                        *dst = x * scale;
                    }
                }
                Kind::List(ct, it) => skip_list(cur, ct, it)?,
            }
        }
        push(&vals);
    }
    Ok(v)
}

fn list_len(cur: &mut Cursor, ct: Scalar) -> Result<usize, LoadError> {
    let n = cur.int(ct)?;
    if !(0..=MAX_LIST).contains(&n) {
        return Err(LoadError::new(
            cur.path,
            cur.location(),
            format!(
                "element '{}' record {} has a list of {n} entries; the file is corrupt - \
                 re-export it",
                cur.element, cur.record
            ),
        ));
    }
    Ok(n as usize)
}

fn skip_list(cur: &mut Cursor, ct: Scalar, it: Scalar) -> Result<(), LoadError> {
    let n = list_len(cur, ct)?;
    if cur.encoding == Encoding::Ascii {
        for _ in 0..n {
            cur.float(it)?;
        }
    } else {
        cur.bytes(n * it.size())?;
    }
    Ok(())
}

fn skip_element(cur: &mut Cursor, el: &Element) -> Result<(), LoadError> {
    cur.count = el.count;
    if el.props.is_empty() {
        // Records without properties occupy no bytes, however many the header declares.
        return Ok(());
    }
    if let (Some(size), true) = (el.fixed_size(), cur.encoding != Encoding::Ascii) {
        let need = (size as u64).saturating_mul(el.count);
        if need > cur.data.len().saturating_sub(cur.pos) as u64 {
            cur.record = (cur.data.len().saturating_sub(cur.pos) / size.max(1)) as u64;
            return Err(cur.truncated());
        }
        cur.pos += need as usize;
        return Ok(());
    }
    for r in 0..el.count {
        cur.record = r;
        for p in &el.props {
            match p.kind {
                Kind::Scalar(s) => {
                    cur.float(s)?;
                }
                Kind::List(ct, it) => skip_list(cur, ct, it)?,
            }
        }
    }
    Ok(())
}

/// Reads the `face` (fan-triangulating polygons) or `tristrips` element into `tris`, refusing
/// more than `max_tris` triangles in all.
fn read_faces(
    cur: &mut Cursor,
    el: &Element,
    strips: bool,
    tris: &mut Vec<[u32; 3]>,
    short: &mut usize,
    max_tris: u64,
) -> Result<(), LoadError> {
    let list = el.props.iter().position(|p| {
        matches!(p.kind, Kind::List(..)) && (p.name == "vertex_indices" || p.name == "vertex_index")
    });
    let Some(list) = list else {
        return Err(LoadError::new(
            cur.path,
            Location::Line(el.line),
            format!(
                "element '{}' has no 'vertex_indices' list property; the file is corrupt or uses \
                 an unsupported layout",
                el.name
            ),
        ));
    };
    let remaining = cur.data.len().saturating_sub(cur.pos);
    let cap = (el.count as usize)
        .min(remaining / el.min_size().max(2))
        .min(usize::try_from(max_tris).unwrap_or(usize::MAX));
    tris.reserve(cap);
    cur.count = el.count;
    cur.element = if strips { "tristrips" } else { "face" };
    // Fast path: binary, one-byte count and 4-byte indices, other properties fixed-size.
    let fast = cur.encoding != Encoding::Ascii && !strips && {
        el.props.iter().enumerate().all(|(i, p)| match p.kind {
            Kind::Scalar(_) => true,
            Kind::List(ct, it) => {
                i == list && ct.size() == 1 && matches!(it, Scalar::I32 | Scalar::U32)
            }
        })
    };
    if fast {
        let before: usize = el.props[..list]
            .iter()
            .map(|p| {
                if let Kind::Scalar(s) = p.kind {
                    s.size()
                } else {
                    0
                }
            })
            .sum();
        let after: usize = el.props[list + 1..]
            .iter()
            .map(|p| {
                if let Kind::Scalar(s) = p.kind {
                    s.size()
                } else {
                    0
                }
            })
            .sum();
        let be = cur.encoding == Encoding::Be;
        let data = cur.data;
        let mut pos = cur.pos;
        let rd = |b: &[u8]| -> u32 {
            let a = [b[0], b[1], b[2], b[3]];
            if be {
                u32::from_be_bytes(a)
            } else {
                u32::from_le_bytes(a)
            }
        };
        // int and uint share the fast path: a negative int reads as >= 2^31, which `finish`
        // reports as out of range.
        for r in 0..el.count {
            let Some(&n) = data.get(pos + before) else {
                cur.record = r;
                cur.pos = pos;
                return Err(cur.truncated());
            };
            let n = n as usize;
            let start = pos + before + 1;
            let end = start + 4 * n + after;
            let Some(rec) = data.get(start..start + 4 * n) else {
                cur.record = r;
                cur.pos = pos;
                return Err(cur.truncated());
            };
            if end > data.len() {
                cur.record = r;
                cur.pos = pos;
                return Err(cur.truncated());
            }
            if n == 3 {
                tris.push([rd(&rec[0..4]), rd(&rec[4..8]), rd(&rec[8..12])]);
            } else if n < 3 {
                *short += 1;
            } else {
                let first = rd(&rec[0..4]);
                for k in 1..n - 1 {
                    tris.push([
                        first,
                        rd(&rec[4 * k..4 * k + 4]),
                        rd(&rec[4 * k + 4..4 * k + 8]),
                    ]);
                }
            }
            if tris.len() as u64 > max_tris {
                cur.record = r;
                cur.pos = pos;
                return Err(too_many_triangles(cur, max_tris));
            }
            pos = end;
        }
        cur.pos = pos;
        return Ok(());
    }
    let mut items: Vec<i64> = Vec::new();
    for r in 0..el.count {
        cur.record = r;
        for (i, p) in el.props.iter().enumerate() {
            match p.kind {
                Kind::Scalar(s) => {
                    cur.float(s)?;
                }
                Kind::List(ct, it) if i == list => {
                    let n = list_len(cur, ct)?;
                    items.clear();
                    for _ in 0..n {
                        items.push(cur.int(it)?);
                    }
                }
                Kind::List(ct, it) => skip_list(cur, ct, it)?,
            }
        }
        if strips {
            strip_triangles(&items, tris);
        } else if items.len() < 3 {
            *short += 1;
        } else {
            let first = to_index(items[0]);
            for k in 1..items.len() - 1 {
                tris.push([first, to_index(items[k]), to_index(items[k + 1])]);
            }
        }
        if tris.len() as u64 > max_tris {
            return Err(too_many_triangles(cur, max_tris));
        }
    }
    Ok(())
}

/// Triangles of a strip list: `-1` restarts the strip, every other triangle flips its winding
/// so all face the same way.
fn strip_triangles(items: &[i64], tris: &mut Vec<[u32; 3]>) {
    for strip in items.split(|&i| i == -1) {
        for (k, w) in strip.windows(3).enumerate() {
            let [a, b, c] = [w[0], w[1], w[2]].map(to_index);
            tris.push(if k % 2 == 0 { [a, b, c] } else { [b, a, c] });
        }
    }
}

/// Parses a PLY file held in `data`; `path` names it in messages.
pub(super) fn load(data: &[u8], path: &Path, opts: &LoadOptions) -> Result<Loaded, LoadError> {
    let header = parse_header(data, path)?;
    let mut cur = Cursor {
        data,
        pos: header.body,
        encoding: header.encoding,
        line: header.body_line,
        path,
        element: "",
        record: 0,
        count: 0,
    };
    let has_face = header.elements.iter().any(|e| e.name == "face");
    let mut vertices: Option<Vertices> = None;
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut short = 0usize;
    let mut warnings = Vec::new();
    let max_tris = opts.max_triangles;
    for el in &header.elements {
        cur.element = &el.name;
        match el.name.as_str() {
            "vertex" if vertices.is_none() => {
                vertices = Some(read_vertices(&mut cur, el, opts.max_vertices)?)
            }
            "face" => read_faces(&mut cur, el, false, &mut tris, &mut short, max_tris)?,
            "tristrips" if !has_face => {
                read_faces(&mut cur, el, true, &mut tris, &mut short, max_tris)?
            }
            _ => skip_element(&mut cur, el)?,
        }
    }
    let Some(v) = vertices else {
        return Err(LoadError::new(
            path,
            Location::None,
            "the PLY file has no 'vertex' element; it holds no mesh",
        ));
    };
    if short > 0 {
        warnings.push(format!(
            "ignored {short} face(s) with fewer than 3 vertices"
        ));
    }
    let format = match header.encoding {
        Encoding::Ascii => "PLY ASCII",
        Encoding::Le => "PLY binary little-endian",
        Encoding::Be => "PLY binary big-endian",
    };
    let material_ids = vec![0; tris.len()];
    let mesh = Mesh {
        positions: v.positions,
        normals: v.normals,
        uvs: v.uvs,
        colors: v.colors,
        indices: tris,
        material_ids,
        materials: Vec::new(),
        objects: Vec::new(),
    };
    finish(path, mesh, format.to_owned(), warnings, 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_alternate_winding_and_restart() {
        let mut t = Vec::new();
        strip_triangles(&[0, 1, 2, 3, -1, 4, 5, 6], &mut t);
        assert_eq!(t, vec![[0, 1, 2], [2, 1, 3], [4, 5, 6]]);
    }

    #[test]
    fn decodes_both_byte_orders() {
        assert_eq!(decode(&1.5f32.to_be_bytes(), Scalar::F32, true), 1.5);
        assert_eq!(decode(&(-3i16).to_le_bytes(), Scalar::I16, false), -3.0);
        assert_eq!(decode(&[1, 2], Scalar::F64, false), 0.0);
    }
}
