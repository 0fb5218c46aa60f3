//! Intersection lines: the curves where surfaces of the scene cross, between objects or within
//! one, found triangle against triangle through the [`Bvh`] once per static scene.
//!
//! # Method
//!
//! For every triangle `A` (in parallel), the BVH lists the triangles `B` whose bounding boxes
//! overlap `A`'s; each unordered pair is tested once (`B > A`), and pairs that share a welded
//! vertex are skipped (neighbours meet along their shared edge or corner; that is not a
//! crossing). The pair test is Möller's interval test, in `f64`:
//!
//! 1. the signed distances of `A`'s corners to `B`'s plane, classified with a tolerance
//!    relative to the triangles' size (`|d| <= ε` is *on* the plane); `A` must have corners
//!    strictly on both sides, and so must `B` against `A`'s plane. Triangles that only touch
//!    the other's plane — coplanar contact faces, a box standing on another, an edge resting on
//!    a face — therefore give no line;
//! 2. each triangle's cut by the other's plane is a segment on the line where the planes meet,
//!    between two points, each on an edge that changes side (or at a corner on the plane);
//! 3. the two segments' overlap along that line is the intersection segment.
//!
//! Every end point is where an edge (or a corner) of one triangle pierces the other; its node
//! key names that pair, so the segment of the next pair along the curve (across the edge, in
//! the neighbouring triangle) ends at the same key, and [`super::curves`] chains the segments
//! into closed loops. A crossing point on an edge is computed from the edge's own orientation,
//! so both triangles of the edge agree on it.
//!
//! The curve lies on both surfaces, so it needs no lift for visibility: the ray offset of
//! [`crate::visibility`] ignores the hits at its own origin.

use glam::{DVec3, Vec3};

use super::chain::CurvePoint;
use super::curves::CurveSegment;
use crate::bvh::Bvh;
use crate::mesh::Mesh;
use crate::par::prelude::*;
use crate::topology::Topology;

/// Relative tolerance of the side test, times the larger triangle's longest edge.
const SIDE_EPS: f64 = 1e-9;

/// Node-key flag: the point is a corner of a triangle lying on the other's plane.
const CORNER: u64 = 1 << 63;

/// The intersection segments of the mesh, appended to `out` in triangle order. `normals` give
/// the points' normals (of the first triangle's surface).
pub fn intersection_segments(
    mesh: &Mesh,
    topo: &Topology,
    bvh: &Bvh,
    normals: &[Vec3],
    out: &mut Vec<CurveSegment>,
) {
    let faces = crate::curvature::welded_faces(mesh, topo);
    let nv = topo.welded_positions.len();
    let corners = |f: usize| -> Option<[DVec3; 3]> {
        let tri = faces.get(f)?;
        if tri.iter().any(|&v| v as usize >= nv) {
            return None;
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return None;
        }
        let p = tri.map(|v| topo.welded_positions[v as usize].as_dvec3());
        p.iter().all(|q| q.is_finite()).then_some(p)
    };
    let per_face: Vec<Vec<CurveSegment>> = (0..faces.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            let mut segs = Vec::new();
            let Some(pa) = corners(a) else {
                return segs;
            };
            let (lo, hi) = (
                pa[0].min(pa[1]).min(pa[2]).as_vec3(),
                pa[0].max(pa[1]).max(pa[2]).as_vec3(),
            );
            let mut others = Vec::new();
            bvh.for_each_in_box(lo, hi, |b| {
                if b as usize > a {
                    others.push(b);
                }
            });
            others.sort_unstable();
            for b in others {
                let b = b as usize;
                let (ta, tb) = (faces[a], faces[b]);
                if ta.iter().any(|v| tb.contains(v)) {
                    continue;
                }
                let Some(pb) = corners(b) else { continue };
                if let Some(s) = pair(topo, normals, a, &ta, &pa, b, &tb, &pb) {
                    segs.push(s);
                }
            }
            segs
        })
        .collect();
    for s in per_face {
        out.extend(s);
    }
}

/// One end of a triangle's cut by the other's plane: its position, its parameter along the
/// planes' line, and its node key.
#[derive(Clone, Copy, Debug)]
struct End {
    p: DVec3,
    s: f64,
    key: u64,
}

/// The segment where triangles `a` and `b` cross, if they do.
#[allow(clippy::too_many_arguments)]
fn pair(
    topo: &Topology,
    normals: &[Vec3],
    a: usize,
    ta: &[u32; 3],
    pa: &[DVec3; 3],
    b: usize,
    tb: &[u32; 3],
    pb: &[DVec3; 3],
) -> Option<CurveSegment> {
    let na = (pa[1] - pa[0]).cross(pa[2] - pa[0]).try_normalize()?;
    let nb = (pb[1] - pb[0]).cross(pb[2] - pb[0]).try_normalize()?;
    let size = [
        pa[1] - pa[0],
        pa[2] - pa[1],
        pa[0] - pa[2],
        pb[1] - pb[0],
        pb[2] - pb[1],
        pb[0] - pb[2],
    ]
    .iter()
    .map(|e| e.length())
    .fold(0.0, f64::max);
    let eps = SIDE_EPS * size.max(f64::MIN_POSITIVE);
    let dir = na.cross(nb);
    if dir.length() < 1e-12 {
        return None; // parallel or coplanar
    }
    let cut_a = cut(topo, a, ta, pa, nb, nb.dot(pb[0]), eps, dir, b)?;
    let cut_b = cut(topo, b, tb, pb, na, na.dot(pa[0]), eps, dir, a)?;
    // Overlap of the intervals along `dir`.
    let start = if cut_a[0].s >= cut_b[0].s {
        cut_a[0]
    } else {
        cut_b[0]
    };
    let end = if cut_a[1].s <= cut_b[1].s {
        cut_a[1]
    } else {
        cut_b[1]
    };
    if end.s <= start.s || start.key == end.key {
        return None;
    }
    let point = |e: End| {
        let p = e.p.as_vec3();
        // The normal of the first triangle's smooth surface there (from its corners).
        let w = barycentric(pa, e.p);
        let n = ta
            .iter()
            .zip(w)
            .map(|(&v, w)| normals.get(v as usize).copied().unwrap_or(Vec3::ZERO) * w as f32)
            .sum::<Vec3>()
            .normalize_or_zero();
        CurvePoint {
            position: p,
            normal: n,
            lift: 0.0,
        }
    };
    Some(CurveSegment {
        keys: [start.key, end.key],
        points: [point(start), point(end)],
        face: a as u32,
    })
}

/// The cut of triangle `f` (welded corners `t`, positions `p`) by the plane `n·x = d`: its two
/// ends sorted along `dir`, or `None` when the triangle does not have corners strictly on both
/// sides. `other` is the id of the plane's triangle (for the node keys).
#[allow(clippy::too_many_arguments)]
fn cut(
    topo: &Topology,
    f: usize,
    t: &[u32; 3],
    p: &[DVec3; 3],
    n: DVec3,
    d: f64,
    eps: f64,
    dir: DVec3,
    other: usize,
) -> Option<[End; 2]> {
    let dist = p.map(|q| n.dot(q) - d);
    let side = dist.map(|x| {
        if x > eps {
            1
        } else if x < -eps {
            -1
        } else {
            0
        }
    });
    if !(side.contains(&1) && side.contains(&-1)) {
        return None;
    }
    let fe = topo.face_edges.get(f)?;
    let mut ends = Vec::with_capacity(3);
    for k in 0..3 {
        if side[k] == 0 {
            ends.push(End {
                p: p[k],
                s: 0.0,
                key: CORNER | (u64::from(t[k]) << 32) | other as u64,
            });
        }
        let j = (k + 1) % 3;
        if side[k] * side[j] == -1 {
            // The crossing in the edge's own orientation.
            let e = fe[k];
            let [ea, eb] = *topo.edges.get(e as usize)?;
            let (qa, qb) = (
                topo.welded_positions[ea as usize].as_dvec3(),
                topo.welded_positions[eb as usize].as_dvec3(),
            );
            let (da, db) = (n.dot(qa) - d, n.dot(qb) - d);
            let s = da / (da - db);
            ends.push(End {
                p: qa + (qb - qa) * s.clamp(0.0, 1.0),
                s: 0.0,
                key: (u64::from(e) << 32) | other as u64,
            });
        }
    }
    if ends.len() != 2 {
        return None;
    }
    for e in &mut ends {
        e.s = e.p.dot(dir);
    }
    if ends[0].s > ends[1].s {
        ends.swap(0, 1);
    }
    Some([ends[0], ends[1]])
}

/// Barycentric coordinates of `q` (in the plane of `p`), clamped to the triangle.
fn barycentric(p: &[DVec3; 3], q: DVec3) -> [f64; 3] {
    let (v0, v1, v2) = (p[1] - p[0], p[2] - p[0], q - p[0]);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() < f64::MIN_POSITIVE {
        return [1.0 / 3.0; 3];
    }
    let v = ((d11 * d20 - d01 * d21) / den).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / den).clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}
