//! Face normals, and vertex normals generated around welded vertices with crease splitting.

use crate::par::prelude::*;
use glam::Vec3;

use super::buckets::{par_buckets, prefix};
use crate::mesh::Mesh;

/// A welded vertex with more incident faces than this is shaded smooth (no crease split): the
/// split compares every pair of its faces, which must stay bounded for huge fans.
const MAX_SPLIT_VALENCE: usize = 1024;

/// Corners of one mesh vertex whose normals agree within this cosine (about 1 degree) share one
/// render vertex; finer differences are invisible and not worth a duplicate vertex.
const MERGE_COS: f32 = 0.999_85;

/// A corner's normal is compared with at most this many of its mesh vertex's earlier normals
/// before it gets a vertex of its own: a vertex whose corners have more distinct normals (a
/// fan of thousands of faces whose normals cancel out, so that each corner keeps its face's)
/// then costs `O(corners)` instead of `O(corners²)`, at the price of a few unmerged copies.
const MAX_MERGE_TRIES: usize = 32;

/// Unit normal of each triangle from its winding (zero for a degenerate triangle or one that
/// references a vertex out of range).
pub(crate) fn face_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    indices
        .par_iter()
        .map(|t| {
            match (
                positions.get(t[0] as usize),
                positions.get(t[1] as usize),
                positions.get(t[2] as usize),
            ) {
                // f64: the cross product of f32 edges overflows or underflows for coordinates
                // beyond about 1e19 or below 1e-19.
                (Some(&a), Some(&b), Some(&c)) => {
                    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
                    (b - a).cross(c - a).normalize_or_zero().as_vec3()
                }
                _ => Vec3::ZERO,
            }
        })
        .collect()
}

/// Interior angle of triangle `[a, b, c]` at `a`, in radians (0 for a degenerate corner).
pub(crate) fn corner_angle(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    // Scale each edge by its largest component first: the angle does not change, and the f32
    // products then neither overflow nor underflow at any model scale.
    let scaled = |e: Vec3| {
        let m = e.abs().max_element();
        if m > 0.0 && m.is_finite() {
            e / m
        } else {
            Vec3::ZERO
        }
    };
    let (u, v) = (scaled(b - a), scaled(c - a));
    u.cross(v).length().atan2(u.dot(v))
}

/// Generates angle-weighted vertex normals for a valid `mesh` (all indices in range) whose faces
/// have unit `face_normals` and welded corners `wf` (ids `< nw`), split at `crease_deg`; appends
/// duplicated vertices to the mesh (copying uv and colour) and to `weld`. Returns the number of
/// vertices added.
///
/// Each triangle corner averages the normals of the faces around its welded vertex that are within
/// the crease angle of its own face, weighted by their angle at that vertex (so the result does not
/// depend on how a surface is triangulated). Corners of one mesh vertex whose normals differ get
/// separate render vertices.
pub(crate) fn generate(
    mesh: &mut Mesh,
    weld: &mut Vec<u32>,
    wf: &[[u32; 3]],
    nw: usize,
    face_normals: &[Vec3],
    crease_deg: f32,
) -> usize {
    let nf = mesh.indices.len();
    let n = mesh.positions.len();
    let crease = if crease_deg.is_nan() {
        0.0
    } else {
        crease_deg.clamp(0.0, 180.0)
    };
    let cos_crease = crease.to_radians().cos();
    let cos_half_crease = (crease / 2.0).to_radians().cos();

    // Vertex -> corner CSR over welded vertices; corners of a bucket are in triangle order.
    let mut count = vec![0u32; nw];
    for &w in wf.iter().flatten() {
        count[w as usize] += 1;
    }
    let start = prefix(&count);
    drop(count);
    let mut slot_corner = vec![0u32; 3 * nf];
    let mut slot_of_corner = vec![0u32; 3 * nf];
    let mut fill: Vec<u32> = start[..nw].to_vec();
    for (c, &w) in wf.iter().flatten().enumerate() {
        let slot = &mut fill[w as usize];
        slot_corner[*slot as usize] = c as u32;
        slot_of_corner[c] = *slot;
        *slot += 1;
    }
    drop(fill);

    // Per slot: (face normal, angle weight) gathered once, so the pairwise pass reads contiguously.
    let positions = &mesh.positions;
    let indices = &mesh.indices;
    // Face data packed per face (normal and corner angles, computed in face order) so each slot
    // needs one random read.
    let faces: Vec<(Vec3, [f32; 3])> = indices
        .par_iter()
        .zip(face_normals.par_iter())
        .map(|(t, &nrm)| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (
                nrm,
                [
                    corner_angle(a, b, c),
                    corner_angle(b, c, a),
                    corner_angle(c, a, b),
                ],
            )
        })
        .collect();
    let gathered: Vec<(Vec3, f32)> = slot_corner
        .par_iter()
        .map(|&c| {
            let (nrm, angles) = &faces[c as usize / 3];
            (*nrm, angles[c as usize % 3])
        })
        .collect();
    drop(faces);
    let mut slot_normal = vec![Vec3::ZERO; 3 * nf];
    par_buckets(&start, &mut slot_normal, |b, out| {
        let g = &gathered[start[b] as usize..start[b + 1] as usize];
        let sum: Vec3 = g.iter().map(|&(nrm, w)| nrm * w).sum();
        // Fast path for smooth vertices: if every face is within half the crease angle of the
        // average, every pair is within the crease angle (triangle inequality on angles), so every
        // corner would average all faces: the same sum, in the same order.
        let smooth = sum
            .try_normalize()
            .is_some_and(|avg| g.iter().all(|&(nrm, _)| nrm.dot(avg) >= cos_half_crease));
        if smooth || g.len() > MAX_SPLIT_VALENCE {
            for (o, &(own, _)) in out.iter_mut().zip(g) {
                *o = sum.try_normalize().unwrap_or(own);
            }
            return;
        }
        for (i, (o, &(own, _))) in out.iter_mut().zip(g).enumerate() {
            let mut sum = Vec3::ZERO;
            for (j, &(nrm, w)) in g.iter().enumerate() {
                // The own face always counts: its dot with itself may round below cos(0) = 1.
                if j == i || nrm.dot(own) >= cos_crease {
                    sum += nrm * w;
                }
            }
            *o = sum.try_normalize().unwrap_or(own);
        }
    });
    drop(gathered);

    // Classes: the first normal of a mesh vertex keeps the vertex; each further distinct normal
    // gets a new vertex, chained from the original through `next` so the search stays per vertex.
    let mut normals = vec![Vec3::Z; n];
    let mut seen = vec![false; n];
    let mut next = vec![u32::MAX; n];
    // The end of each vertex's chain, where a new normal is appended.
    let mut last: Vec<u32> = (0..n as u32).collect();
    let mut source: Vec<u32> = Vec::new();
    let mut assign = vec![0u32; 3 * nf];
    for (i, &c) in slot_corner.iter().enumerate() {
        let v = mesh.indices[c as usize / 3][c as usize % 3];
        let nrm = slot_normal[i];
        if !seen[v as usize] {
            seen[v as usize] = true;
            normals[v as usize] = nrm;
            assign[i] = v;
            continue;
        }
        let mut u = v;
        let mut tries = 0;
        loop {
            if normals[u as usize].dot(nrm) >= MERGE_COS {
                assign[i] = u;
                break;
            }
            tries += 1;
            if next[u as usize] == u32::MAX || tries >= MAX_MERGE_TRIES {
                let new = normals.len() as u32;
                normals.push(nrm);
                next.push(u32::MAX);
                source.push(v);
                let end = &mut last[v as usize];
                next[*end as usize] = new;
                *end = new;
                assign[i] = new;
                break;
            }
            u = next[u as usize];
        }
    }
    drop(slot_normal);
    drop(slot_corner);

    mesh.indices.par_iter_mut().enumerate().for_each(|(f, t)| {
        for (k, i) in t.iter_mut().enumerate() {
            *i = assign[slot_of_corner[3 * f + k] as usize];
        }
    });
    let added = source.len();
    append_copies(&mut mesh.positions, &source);
    if let Some(uvs) = mesh.uvs.as_mut() {
        append_copies(uvs, &source);
    }
    if let Some(colors) = mesh.colors.as_mut() {
        append_copies(colors, &source);
    }
    append_copies(weld, &source);
    mesh.normals = Some(normals);
    added
}

/// Appends a copy of `items[v]` for each `v` in `source`.
fn append_copies<T: Copy>(items: &mut Vec<T>, source: &[u32]) {
    items.reserve(source.len());
    for &v in source {
        let x = items[v as usize];
        items.push(x);
    }
}

/// Normalises file normals in place; a normal that is not finite or has (almost) zero length is
/// replaced by the normal of the first face that uses its vertex (or +Z for an unused vertex).
/// Returns the number replaced.
pub(crate) fn repair(mesh: &mut Mesh, face_normals: &[Vec3]) -> usize {
    let Some(normals) = mesh.normals.as_mut() else {
        return 0;
    };
    let mut bad: Vec<usize> = normals
        .par_iter_mut()
        .enumerate()
        .filter_map(|(v, nrm)| match nrm.try_normalize() {
            Some(u) => {
                *nrm = u;
                None
            }
            None => Some(v),
        })
        .collect();
    if bad.is_empty() {
        return 0;
    }
    bad.sort_unstable();
    for &v in &bad {
        normals[v] = Vec3::Z;
    }
    let mut fixed = vec![false; normals.len()];
    for (f, t) in mesh.indices.iter().enumerate() {
        for &i in t {
            let i = i as usize;
            if !fixed[i] && bad.binary_search(&i).is_ok() {
                fixed[i] = true;
                if let Some(fnrm) = face_normals.get(f).and_then(|n| n.try_normalize()) {
                    normals[i] = fnrm;
                }
            }
        }
    }
    bad.len()
}
