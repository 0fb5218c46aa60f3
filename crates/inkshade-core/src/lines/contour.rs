//! Smooth (interpolated) contours, after Hertzmann and Zorin, "Illustrating smooth surfaces"
//! (SIGGRAPH 2000).
//!
//! # Method
//!
//! The mesh is taken as a sampled smooth surface: its normal varies linearly over each face,
//! from the vertex normals. The contour of that surface is the zero set of
//! `g(p) = n(p) · (eye − p)` (perspective) or `g(p) = n(p) · dir_to_eye` (parallel). `g` is
//! evaluated at every welded vertex and taken as linear over each face, so its zero set in a
//! face is a straight segment between two points on the face's edges, where `g` changes sign
//! (`t = g_a / (g_a − g_b)` along edge `ab`). The point on an edge is computed once from the
//! edge's own orientation, so the two faces of the edge agree on it to the bit, and the
//! segments chain across faces through the edges they share ([`super::curves`]) into smooth
//! polylines: on a tessellated sphere a circle within the facets' sagitta of the true outline,
//! where the mesh-edge silhouette zig-zags along the edges.
//!
//! A vertex with `g = 0` counts as positive (the sign test is `g > 0`), so every face has
//! zero or two crossings and the curves are closed on a closed mesh. Faces that are degenerate
//! or touch a vertex without a normal give no segment.
//!
//! # Visibility
//!
//! An interpolated contour is where the *smooth* surface is seen edge-on; the polygonal
//! surface there is not. The contour point lies on a mesh edge up to the facets' sagitta
//! inside the smooth surface, and a ray from it toward the eye, tangent to the smooth surface,
//! runs below the polygon's front faces and leaves them about half an edge length away:
//! taken literally, a contour hides behind its own neighbourhood. Both visibility tests
//! therefore treat a contour point as *lifted* toward the eye by [`CurvePoint::lift`], the
//! longest edge of the two faces around the edge it lies on (at least twice that exit
//! distance, for margin, also on the long thin faces around a pole):
//!
//! - the raster moves the point toward the eye by its lift (plus the global depth offset)
//!   before the depth test — along the line of sight, so its projection does not move;
//! - the exact SVG visibility ([`crate::visibility`]) ignores hits closer than the lift along
//!   the ray, and skips the faces the contour crosses next to the sample.
//!
//! An occluder within one edge length in front of a contour (a thin flap lying on the surface)
//! does not hide it; anything farther does, so a torus seen from above still has the inner
//! contour cut where the near side of the tube passes in front of it.

use glam::Vec3;

use super::Viewpoint;
use super::chain::CurvePoint;
use super::curves::CurveSegment;
use crate::par::prelude::*;
use crate::topology::Topology;

/// How far a contour point is lifted toward the eye, as a multiple of the length of the edge it
/// lies on (see the module docs).
pub const CONTOUR_LIFT: f32 = 1.0;

/// The contour function `g` at every welded vertex for `view`, into `out` (NaN where the
/// vertex has no unit normal).
pub fn contour_function(topo: &Topology, normals: &[Vec3], view: &Viewpoint, out: &mut Vec<f32>) {
    out.clear();
    out.par_extend(
        topo.welded_positions
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .map(|(v, &p)| {
                let n = normals.get(v).copied().unwrap_or(Vec3::ZERO);
                if !n.is_normalized() {
                    return f32::NAN;
                }
                match *view {
                    Viewpoint::Perspective { eye } => n.dot(eye - p),
                    Viewpoint::Orthographic { dir_to_eye } => n.dot(dir_to_eye),
                }
            }),
    );
}

/// The segments of the zero set of the per-vertex field `g` over the welded faces `faces`
/// (see the module docs), appended to `out` in face order. `keep(face, t)` may veto a face
/// (e.g. suggestive contours keep only faces where a second field is positive), `lift` is the
/// [`CurvePoint::lift`] as a multiple of the edge length, and `normals` give the points'
/// normals.
pub(crate) fn zero_set(
    faces: &[[u32; 3]],
    topo: &Topology,
    normals: &[Vec3],
    g: &[f32],
    lift: f32,
    keep: impl Fn(usize, &[(u32, f32); 2]) -> bool + Sync,
    out: &mut Vec<CurveSegment>,
) {
    out.par_extend(
        faces
            .par_iter()
            .enumerate()
            .with_min_len(2048)
            .filter_map(|(f, tri)| {
                let cross = face_crossings(f, tri, topo, g)?;
                if !keep(f, &cross) {
                    return None;
                }
                let points = cross.map(|(e, t)| edge_point(topo, normals, e, t, lift));
                Some(CurveSegment {
                    keys: cross.map(|(e, _)| u64::from(e)),
                    points,
                    face: f as u32,
                })
            }),
    );
}

/// The two edges of face `f` where `g` changes sign, with the crossing parameter along each
/// edge's own orientation (`topo.edges[e]`), or `None`.
pub(crate) fn face_crossings(
    f: usize,
    tri: &[u32; 3],
    topo: &Topology,
    g: &[f32],
) -> Option<[(u32, f32); 2]> {
    if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
        return None;
    }
    if topo.face_normals.get(f).is_none_or(|n| *n == Vec3::ZERO) {
        return None;
    }
    let gv = [
        *g.get(tri[0] as usize)?,
        *g.get(tri[1] as usize)?,
        *g.get(tri[2] as usize)?,
    ];
    if gv.iter().any(|x| x.is_nan()) {
        return None;
    }
    let pos = gv.map(|x| x > 0.0);
    if pos[0] == pos[1] && pos[1] == pos[2] {
        return None;
    }
    let fe = topo.face_edges.get(f)?;
    let mut out = [(0u32, 0f32); 2];
    let mut n = 0;
    for k in 0..3 {
        if pos[k] != pos[(k + 1) % 3] {
            let e = fe[k];
            let [a, b] = *topo.edges.get(e as usize)?;
            let (ga, gb) = (*g.get(a as usize)?, *g.get(b as usize)?);
            let t = ga / (ga - gb);
            if n < 2 {
                out[n] = (
                    e,
                    if t.is_finite() {
                        t.clamp(0.0, 1.0)
                    } else {
                        0.5
                    },
                );
            }
            n += 1;
        }
    }
    (n == 2).then_some(out)
}

/// The curve point at parameter `t` along edge `e` (from `topo.edges[e][0]`).
pub(crate) fn edge_point(
    topo: &Topology,
    normals: &[Vec3],
    e: u32,
    t: f32,
    lift: f32,
) -> CurvePoint {
    let [a, b] = topo.edges[e as usize];
    let (pa, pb) = (
        topo.welded_positions[a as usize],
        topo.welded_positions[b as usize],
    );
    let na = normals.get(a as usize).copied().unwrap_or(Vec3::ZERO);
    let nb = normals.get(b as usize).copied().unwrap_or(Vec3::ZERO);
    let reach = if lift > 0.0 {
        lift * longest_edge_around(topo, e as usize).max(pa.distance(pb))
    } else {
        0.0
    };
    CurvePoint {
        position: pa + (pb - pa) * t,
        normal: na.lerp(nb, t).normalize_or_zero(),
        lift: reach,
    }
}

/// The longest edge of the faces of edge `e` (0 when it has none).
fn longest_edge_around(topo: &Topology, e: usize) -> f32 {
    let s = topo.edge_face_start.get(e).copied().unwrap_or(0) as usize;
    let t = topo.edge_face_start.get(e + 1).copied().unwrap_or(0) as usize;
    let mut best = 0.0f32;
    for &f in topo.edge_faces.get(s..t).unwrap_or(&[]).iter().take(8) {
        for &k in topo.face_edges.get(f as usize).map_or(&[][..], |x| &x[..]) {
            if let Some(&[a, b]) = topo.edges.get(k as usize) {
                let (pa, pb) = (
                    topo.welded_positions[a as usize],
                    topo.welded_positions[b as usize],
                );
                best = best.max(pa.distance(pb));
            }
        }
    }
    best
}
