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

/// Corners per block of [`generate`]'s normal pass: the block's normals live in one reused
/// buffer (3 MiB), instead of a normal per corner of the whole mesh.
const NORMAL_BLOCK: usize = 1 << 18;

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

/// Interior angle of triangle `[a, b, c]` at `a`, in radians (0 for a degenerate corner): the
/// reference that [`face_angles`] is tested against, and what the animation's deformer uses.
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
    angle_of(u.cross(v).length(), u.dot(v))
}

/// The interior angles of triangle `[a, b, c]` at its three corners, in radians: the first
/// two between the edges at their corners (the three edges scaled once each, so the products
/// neither overflow nor underflow), the third as what the first two leave of `π` (0 for a
/// degenerate triangle).
fn face_angles(a: Vec3, b: Vec3, c: Vec3) -> [f32; 3] {
    let scaled = |e: Vec3| {
        let m = e.abs().max_element();
        if m > 0.0 && m.is_finite() {
            e / m
        } else {
            Vec3::ZERO
        }
    };
    let (ab, bc, ca) = (scaled(b - a), scaled(c - b), scaled(a - c));
    let at_a = angle_of(ab.cross(ca).length(), -ab.dot(ca));
    let at_b = angle_of(bc.cross(ab).length(), -bc.dot(ab));
    if ab == Vec3::ZERO || bc == Vec3::ZERO || ca == Vec3::ZERO {
        // A repeated corner: no angle anywhere (what `corner_angle` gives each corner).
        return [at_a, at_b, 0.0];
    }
    [at_a, at_b, (std::f32::consts::PI - at_a - at_b).max(0.0)]
}

/// `y.atan2(x)` for `y >= 0`, within `1e-5` radians: Abramowitz and Stegun's polynomial 4.4.49
/// for the arctangent on `[0, 1]`, with the octant folded in. A corner's weight needs no more
/// (a weight off by `1e-5` of a radian tilts a normal by far less than one 8-bit shade), and
/// libm's `atan2f` was the largest single cost of generating normals.
fn angle_of(y: f32, x: f32) -> f32 {
    let ax = x.abs();
    let (lo, hi) = if y <= ax { (y, ax) } else { (ax, y) };
    if hi.is_nan() || hi <= 0.0 {
        // Both zero (a degenerate corner) or NaN: no weight.
        return 0.0;
    }
    let t = lo / hi;
    let s = t * t;
    let mut r =
        t * (0.999_866 + s * (-0.330_299_5 + s * (0.180_141 + s * (-0.085_133 + s * 0.020_835_1))));
    if y > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f32::consts::PI - r;
    }
    r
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
    let mut fill: Vec<u32> = start[..nw].to_vec();
    for (c, &w) in wf.iter().flatten().enumerate() {
        let slot = &mut fill[w as usize];
        slot_corner[*slot as usize] = c as u32;
        *slot += 1;
    }
    drop(fill);

    // Corner angles, computed in face order (each corner's weight, read once per slot).
    let positions = &mesh.positions;
    let indices = &mesh.indices;
    let angles: Vec<[f32; 3]> = indices
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            face_angles(a, b, c)
        })
        .collect();
    // The face normal and angle weight of a corner.
    let corner = |c: u32| {
        let (f, k) = (c as usize / 3, c as usize % 3);
        (face_normals[f], angles[f][k])
    };

    // Classes: the first normal of a mesh vertex keeps the vertex; each further distinct normal
    // gets a new vertex, chained from the original through `next` so the search stays per vertex.
    let mut normals = vec![Vec3::Z; n];
    let mut seen = vec![false; n];
    let mut next = vec![u32::MAX; n];
    // The end of each vertex's chain, where a new normal is appended.
    let mut last: Vec<u32> = (0..n as u32).collect();
    let mut source: Vec<u32> = Vec::new();
    // The render vertex of each corner, in corner order.
    let mut assign = vec![0u32; 3 * nf];

    // Buckets go in blocks of about `NORMAL_BLOCK` corners: each block's corner normals are
    // computed in parallel into one reused buffer, then its corners are assigned to classes in
    // slot order. The result is that of computing every corner's normal first (the order of
    // the classes is the slot order either way), without a per-corner normal array.
    let mut block_normals: Vec<Vec3> = Vec::new();
    let mut block_start: Vec<u32> = Vec::new();
    let mut b0 = 0usize;
    while b0 < nw {
        let mut b1 = b0 + 1;
        while b1 < nw && ((start[b1] - start[b0]) as usize) < NORMAL_BLOCK {
            b1 += 1;
        }
        let (s0, s1) = (start[b0] as usize, start[b1] as usize);
        block_start.clear();
        block_start.extend(start[b0..=b1].iter().map(|&s| s - start[b0]));
        block_normals.clear();
        block_normals.resize(s1 - s0, Vec3::ZERO);
        let block_corners = &slot_corner[s0..s1];
        par_buckets(&block_start, &mut block_normals, |b, out| {
            let corners = &block_corners[block_start[b] as usize..block_start[b + 1] as usize];
            let sum: Vec3 = corners
                .iter()
                .map(|&c| {
                    let (nrm, w) = corner(c);
                    nrm * w
                })
                .sum();
            // Fast path for smooth vertices: if every face is within half the crease angle of
            // the average, every pair is within the crease angle (triangle inequality on
            // angles), so every corner would average all faces: the same sum, in the same
            // order.
            let smooth = sum.try_normalize().is_some_and(|avg| {
                corners
                    .iter()
                    .all(|&c| corner(c).0.dot(avg) >= cos_half_crease)
            });
            if smooth || corners.len() > MAX_SPLIT_VALENCE {
                for (o, &c) in out.iter_mut().zip(corners) {
                    *o = sum.try_normalize().unwrap_or(corner(c).0);
                }
                return;
            }
            for (i, (o, &ci)) in out.iter_mut().zip(corners).enumerate() {
                let own = corner(ci).0;
                let mut sum = Vec3::ZERO;
                for (j, &cj) in corners.iter().enumerate() {
                    let (nrm, w) = corner(cj);
                    // The own face always counts: its dot with itself may round below
                    // cos(0) = 1.
                    if j == i || nrm.dot(own) >= cos_crease {
                        sum += nrm * w;
                    }
                }
                *o = sum.try_normalize().unwrap_or(own);
            }
        });
        for (&c, &nrm) in block_corners.iter().zip(&block_normals) {
            let v = indices[c as usize / 3][c as usize % 3];
            let slot = &mut assign[c as usize];
            if !seen[v as usize] {
                seen[v as usize] = true;
                normals[v as usize] = nrm;
                *slot = v;
                continue;
            }
            let mut u = v;
            let mut tries = 0;
            loop {
                if normals[u as usize].dot(nrm) >= MERGE_COS {
                    *slot = u;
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
                    *slot = new;
                    break;
                }
                u = next[u as usize];
            }
        }
        b0 = b1;
    }
    drop(block_normals);
    drop(slot_corner);
    drop(angles);

    mesh.indices
        .par_iter_mut()
        .zip(assign.par_chunks(3))
        .for_each(|(t, a)| t.copy_from_slice(a));
    drop(assign);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_angle_is_within_1e5_of_atan2() {
        let mut worst = 0.0f32;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for i in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let a = (state >> 40) as f32 / (1u64 << 24) as f32;
            let b = (state & 0xff_ffff) as f32 / (1u64 << 24) as f32;
            // Every octant of the upper half plane, and tiny and huge magnitudes.
            let scale = [1.0, 1e-20, 1e20][i % 3];
            let (y, x) = (a * scale, (2.0 * b - 1.0) * scale);
            worst = worst.max((angle_of(y, x) - y.atan2(x)).abs());
        }
        assert!(worst < 1.2e-5, "worst error {worst}");
        assert_eq!(angle_of(0.0, 0.0), 0.0);
        assert_eq!(angle_of(0.0, 1.0), 0.0);
        assert!((angle_of(0.0, -1.0) - std::f32::consts::PI).abs() < 1e-6);
        assert!((angle_of(1.0, 0.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-5);
        assert_eq!(angle_of(f32::NAN, 1.0), 0.0);
    }

    #[test]
    fn face_angles_agree_with_corner_angles() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut unit = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        };
        for _ in 0..10_000 {
            let [a, b, c] = [0; 3].map(|_| Vec3::new(unit(), unit(), unit()));
            let want = [
                corner_angle(a, b, c),
                corner_angle(b, c, a),
                corner_angle(c, a, b),
            ];
            let got = face_angles(a, b, c);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-4, "{got:?} vs {want:?}");
            }
        }
        let p = Vec3::ONE;
        assert_eq!(face_angles(p, p, Vec3::ZERO), [0.0; 3]);
    }
}
