//! STL loader, binary and ASCII.
//!
//! Hand-written (the format is small): we need byte offsets in errors and the exact size check
//! that tells binary from ASCII files whose 80-byte header happens to start with `solid`.
//! Facets stay unwelded (3 vertices each); facet normals are not stored because many writers
//! leave them zero or stale, and the winding already defines the orientation.

use std::path::Path;

use glam::Vec3;

use super::{LoadError, Loaded, Location, finish};
use crate::mesh::Mesh;

/// Whether `data` is a binary STL: 84 header bytes plus 50 bytes per declared triangle.
pub(crate) fn is_binary(data: &[u8]) -> bool {
    match data.get(80..84) {
        Some(&[a, b, c, d]) => {
            let count = u64::from(u32::from_le_bytes([a, b, c, d]));
            84 + 50 * count == data.len() as u64
        }
        _ => false,
    }
}

/// Parses an STL file held in `data`; `path` names it in messages.
pub(super) fn load(data: &[u8], path: &Path) -> Result<Loaded, LoadError> {
    if is_binary(data) {
        return load_binary(data, path, 0);
    }
    let text = data
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .and_then(|i| data.get(i..))
        .unwrap_or(&[]);
    if text
        .get(..5)
        .is_some_and(|t| t.eq_ignore_ascii_case(b"solid"))
    {
        // A binary file whose header starts with "solid" but whose size is off (truncated)
        // fails as ASCII; NUL bytes tell it apart, and then the size error is the useful one.
        match load_ascii(data, path) {
            Err(e) if data.len() < 84 || !data.contains(&0) => return Err(e),
            Err(_) => {}
            ok => return ok,
        }
    }
    match data.get(80..84) {
        Some(&[a, b, c, d]) => {
            let count = u64::from(u32::from_le_bytes([a, b, c, d]));
            let need = 84 + 50 * count;
            if need < data.len() as u64 && count > 0 {
                // Some exporters append bytes after the last triangle; other readers load the
                // declared triangles, and so do we. (Four ASCII bytes read as a count exceed
                // 151 million triangles, so an ASCII file never gets here by accident.)
                return load_binary(data, path, count as usize);
            }
            Err(LoadError::new(
                path,
                Location::Byte(80),
                format!(
                    "binary STL declares {count} triangles, so it should be {} bytes, but the file \
                     is {} bytes; it is truncated or not an STL file - export it again",
                    84 + 50 * count,
                    data.len()
                ),
            ))
        }
        _ => Err(LoadError::new(
            path,
            Location::Byte(data.len() as u64),
            format!(
                "the file is {} bytes, too short for a binary STL (at least 84) and it does not \
                 start with 'solid'; it is truncated or not an STL file",
                data.len()
            ),
        )),
    }
}

/// Reads a binary STL's triangles: all the file holds when `declared` is 0, otherwise the
/// `declared` ones, with a warning about the bytes after them.
fn load_binary(data: &[u8], path: &Path, declared: usize) -> Result<Loaded, LoadError> {
    let mut warnings = Vec::new();
    let mut facets = data.get(84..).unwrap_or(&[]);
    if declared > 0 {
        let end = declared.saturating_mul(50).min(facets.len());
        let extra = facets.len() - end;
        facets = &facets[..end];
        warnings.push(format!(
            "the file is {extra} bytes longer than its {declared} declared triangles need; the \
             extra bytes after the last triangle were ignored"
        ));
    }
    let count = facets.len() / 50;
    let mut positions = Vec::with_capacity(count * 3);
    let f = |b: &[u8], o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    for rec in facets.chunks_exact(50) {
        // Bytes 0..12 are the facet normal, 48..50 the attribute word: both unused.
        for v in 0..3 {
            let o = 12 + 12 * v;
            positions.push(Vec3::new(f(rec, o), f(rec, o + 4), f(rec, o + 8)));
        }
    }
    let indices: Vec<[u32; 3]> = (0..count as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let mesh = Mesh {
        positions,
        material_ids: vec![0; indices.len()],
        indices,
        ..Mesh::default()
    };
    finish(path, mesh, "STL binary".to_owned(), warnings, 0)
}

fn load_ascii(data: &[u8], path: &Path) -> Result<Loaded, LoadError> {
    let mut positions: Vec<Vec3> = Vec::new();
    let mut indices: Vec<[u32; 3]> = Vec::new();
    let mut names = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    let mut short = 0usize;
    let mut close = |poly: &mut Vec<u32>, indices: &mut Vec<[u32; 3]>| {
        if poly.len() >= 3 {
            for k in 1..poly.len() - 1 {
                indices.push([poly[0], poly[k], poly[k + 1]]);
            }
        } else if !poly.is_empty() {
            short += 1;
        }
        poly.clear();
    };
    for (i, raw) in data.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        let text = String::from_utf8_lossy(raw);
        let mut toks = text.split_whitespace();
        // Keywords are matched case-insensitively: some CAD writers use upper case.
        let key = toks.next().map(str::to_ascii_lowercase);
        match key.as_deref() {
            Some("vertex") => {
                let mut c = [0.0f32; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let tok = toks.next().unwrap_or("");
                    *slot = tok.parse::<f32>().map_err(|_| {
                        LoadError::new(
                            path,
                            Location::Line(line),
                            format!(
                                "vertex coordinate {} is '{tok}', not a number; the file is \
                                 corrupt - fix the line or export the STL again",
                                k + 1
                            ),
                        )
                    })?;
                }
                poly.push(positions.len() as u32);
                positions.push(Vec3::from(c));
            }
            Some("endloop" | "endfacet" | "facet" | "endsolid") => close(&mut poly, &mut indices),
            Some("solid") => {
                close(&mut poly, &mut indices);
                let name = text.trim().get(5..).unwrap_or("").trim();
                if !name.is_empty() {
                    names.push(name.to_owned());
                }
            }
            Some("outer" | "loop") | None => {}
            Some(other) => {
                return Err(LoadError::new(
                    path,
                    Location::Line(line),
                    format!(
                        "unexpected '{}' in an ASCII STL (expected solid, facet, outer loop, \
                         vertex, endloop, endfacet or endsolid); the file is corrupt or not an STL",
                        other.chars().take(40).collect::<String>()
                    ),
                ));
            }
        }
    }
    close(&mut poly, &mut indices);
    let mut warnings = Vec::new();
    if short > 0 {
        warnings.push(format!(
            "ignored {short} facet(s) with fewer than 3 vertices"
        ));
    }
    let mesh = Mesh {
        positions,
        material_ids: vec![0; indices.len()],
        indices,
        objects: names,
        ..Mesh::default()
    };
    finish(path, mesh, "STL ASCII".to_owned(), warnings, 0)
}
