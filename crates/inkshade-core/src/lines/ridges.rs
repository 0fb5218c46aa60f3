//! Ridges and valleys: the view-independent lines where a principal curvature is extremal
//! along its own direction (Ohtake et al. 2004; as drawn by rtsc).
//!
//! # Method
//!
//! With the curvature of [`crate::curvature`] (`κ1 ≥ κ2`, directions `d1`, `d2`, derivative
//! tensor `C`), a **ridge** is where `κ1 > 0` has a maximum along `d1`: the derivative
//! `e1 = ∂κ1/∂d1 = C(d1, d1, d1)` crosses zero, and `κ1` increases toward the crossing from
//! both sides. A **valley** is the same for `−κ2` along `d2` (a minimum of the negative
//! curvature). Per face, with `k`, `e` and `d` the family's curvature, derivative and
//! direction at the three corners (all corners [`Curvature::valid`] with `k > 0`):
//!
//! - `t_i = e_i d_i` points where `k` grows (the sign of `d_i` cancels);
//! - edge `ij` holds a crossing when `t_i · t_j ≤ 0` and the extremum is a maximum:
//!   `t_i · (p_j − p_i) ≥ 0` or `t_j · (p_j − p_i) ≤ 0`;
//! - the crossing is at `|e_i| / (|e_i| + |e_j|)` along the edge, computed in the edge's own
//!   orientation so that both faces of the edge agree on it; two crossings give a segment, three
//!   give three segments to the face's centre.
//!
//! Only segments whose two ends have `k` above the threshold are kept: `k · D >`
//! [`LineOptions::ridge_threshold`](super::LineOptions::ridge_threshold), with `D` the
//! diagonal of the mesh's bounding box, so the threshold is scale-free (a feature of radius
//! `D / τ` or tighter). The result depends on the mesh only, so it is computed once per mesh
//! and threshold and cached.

use glam::Vec3;

use super::chain::CurvePoint;
use super::curves::CurveSegment;
use crate::curvature::Curvature;
use crate::par::prelude::*;
use crate::topology::Topology;

/// Default [`LineOptions::ridge_threshold`](super::LineOptions::ridge_threshold): principal
/// curvature times the bounding-box diagonal; `10` keeps features with a radius of curvature
/// below a tenth of the model's size.
pub const DEFAULT_THRESHOLD: f32 = 10.0;

/// Node keys of face centres (three crossings in one face), above every edge id.
const FACE_NODE: u64 = 1 << 40;

/// The ridge (`valley = false`) or valley segments of the mesh, with `min_k` the curvature
/// threshold in inverse model units, appended to `out` in face order.
pub fn ridge_segments(
    faces: &[[u32; 3]],
    topo: &Topology,
    curv: &Curvature,
    valley: bool,
    min_k: f32,
    out: &mut Vec<CurveSegment>,
) {
    let field = |v: usize| -> Option<(f32, f32, Vec3)> {
        if !*curv.valid.get(v)? {
            return None;
        }
        Some(if valley {
            (-curv.k2[v], -curv.dcurv[v][3], curv.dir2[v])
        } else {
            (curv.k1[v], curv.dcurv[v][0], curv.dir1[v])
        })
    };
    let edge_cross = |e: u32| -> Option<(f32, f32)> {
        // (t along the edge, k there), in the edge's orientation.
        let [a, b] = *topo.edges.get(e as usize)?;
        let (ka, ea, _) = field(a as usize)?;
        let (kb, eb, _) = field(b as usize)?;
        let s = ea.abs() + eb.abs();
        let t = if s > 0.0 { ea.abs() / s } else { 0.5 };
        Some((t, ka + (kb - ka) * t))
    };
    let normals = &curv.normals;
    let segs: Vec<Vec<CurveSegment>> = faces
        .par_iter()
        .enumerate()
        .with_min_len(2048)
        .filter_map(|(f, tri)| {
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return None;
            }
            let fe = topo.face_edges.get(f)?;
            let c = [
                field(tri[0] as usize)?,
                field(tri[1] as usize)?,
                field(tri[2] as usize)?,
            ];
            if c.iter().any(|&(k, _, _)| k <= 0.0) {
                return None;
            }
            let p = tri.map(|v| topo.welded_positions[v as usize]);
            let tmax = c.map(|(_, e, d)| d * e);
            let mut crossings: Vec<(u32, f32, f32)> = Vec::with_capacity(3);
            for i in 0..3 {
                let j = (i + 1) % 3;
                let z = tmax[i].dot(tmax[j]) <= 0.0
                    && (tmax[i].dot(p[j] - p[i]) >= 0.0 || tmax[j].dot(p[j] - p[i]) <= 0.0);
                if z {
                    let (t, k) = edge_cross(fe[i])?;
                    crossings.push((fe[i], t, k));
                }
            }
            if crossings.len() < 2 || crossings.iter().any(|&(_, _, k)| k <= min_k) {
                return None;
            }
            let point =
                |(e, t, _): (u32, f32, f32)| super::contour::edge_point(topo, normals, e, t, 0.0);
            let mut v = Vec::with_capacity(3);
            if crossings.len() == 2 {
                v.push(CurveSegment {
                    keys: [u64::from(crossings[0].0), u64::from(crossings[1].0)],
                    points: [point(crossings[0]), point(crossings[1])],
                    face: f as u32,
                });
            } else {
                let pts: Vec<CurvePoint> = crossings.iter().map(|&c| point(c)).collect();
                let centre = CurvePoint {
                    position: (pts[0].position + pts[1].position + pts[2].position) / 3.0,
                    normal: (pts[0].normal + pts[1].normal + pts[2].normal).normalize_or_zero(),
                    lift: 0.0,
                };
                for (k, &(e, _, _)) in crossings.iter().enumerate() {
                    v.push(CurveSegment {
                        keys: [u64::from(e), FACE_NODE | f as u64],
                        points: [pts[k], centre],
                        face: f as u32,
                    });
                }
            }
            Some(v)
        })
        .collect();
    for s in segs {
        out.extend(s);
    }
}
