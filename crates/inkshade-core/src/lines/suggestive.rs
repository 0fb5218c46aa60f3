//! Suggestive contours, after DeCarlo, Finkelstein, Rusinkiewicz and Santella, "Suggestive
//! Contours for Conveying Shape" (SIGGRAPH 2003).
//!
//! # Method
//!
//! At a point with unit normal `n`, let `v` be the unit vector toward the eye and
//! `w = v − (n·v) n` its projection on the tangent plane (`|w| = sin θ`, `θ` the angle between
//! `n` and `v`). The **radial curvature** is the normal curvature along `w`,
//! `κr = II(ŵ, ŵ)`. Suggestive contours are the points where `κr = 0` and its directional
//! derivative toward the eye is positive, `Dw κr > 0`: the places that would become contours
//! under a small move of the eye. With the curvature of [`crate::curvature`]
//! (`w = u d1 + s d2`, `C` the derivative tensor, `K = κ1 κ2`):
//!
//! - `κr sin²θ = κ1 u² + κ2 s²` (the same zero set; it is linear in the per-vertex data);
//! - `Dw κr = C(ŵ, ŵ, ŵ) + 2 K cot θ` (the second term is the turn of `w` along the
//!   surface).
//!
//! `κr sin²θ` is evaluated at every welded vertex (rejected where `sin θ` is tiny: `w` has no
//! direction) and cut out of each face as a segment, as contours are ([`super::contour`]). A
//! segment is kept when, at both its ends (linear interpolation along the edge), the surface
//! faces the eye (`n·v > 0`) and `Dw κr · D² >` [`LineOptions::suggestive_threshold`]
//! (`D` the bounding-box diagonal, which makes the threshold scale-free). The threshold removes
//! the zeros of noise, where `κr` barely changes sign; [`DEFAULT_THRESHOLD`] is the documented
//! default. On a convex surface `κr > 0` everywhere, so there are none.
//!
//! Visibility: like contours, suggestive contours are lifted toward the eye by one edge length
//! (see [`super::contour`]): near their ends they run into the contour, where the same
//! self-occlusion arises.
//!
//! [`LineOptions::suggestive_threshold`]: super::LineOptions::suggestive_threshold

use glam::Vec3;

use super::Viewpoint;
use super::contour::{CONTOUR_LIFT, zero_set};
use super::curves::CurveSegment;
use crate::curvature::Curvature;
use crate::par::prelude::*;
use crate::topology::Topology;

/// Default [`LineOptions::suggestive_threshold`](super::LineOptions::suggestive_threshold) on
/// `Dw κr · D²`: small against the values at real suggestive contours of a model (tens to
/// thousands), large against the noise of the estimate on smooth regions.
pub const DEFAULT_THRESHOLD: f32 = 1.0;

/// Smallest `sin θ` at which `w` has a direction.
const MIN_SIN: f32 = 1e-3;

/// Per-vertex fields of one view: `κr sin²θ`, `n·v` and `Dw κr`.
#[derive(Debug, Default)]
pub struct RadialFields {
    /// `κr sin²θ` (NaN where undefined).
    pub kr: Vec<f32>,
    /// `n·v`.
    pub ndotv: Vec<f32>,
    /// `Dw κr`.
    pub dwkr: Vec<f32>,
}

impl RadialFields {
    /// Computes the fields of every welded vertex for `view`.
    pub fn compute(&mut self, topo: &Topology, curv: &Curvature, view: &Viewpoint) {
        let n = curv.len().min(topo.welded_positions.len());
        let per: Vec<(f32, f32, f32)> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                if !curv.valid[i] {
                    return (f32::NAN, 0.0, 0.0);
                }
                let p = topo.welded_positions[i];
                let v = match *view {
                    Viewpoint::Perspective { eye } => eye - p,
                    Viewpoint::Orthographic { dir_to_eye } => dir_to_eye,
                }
                .normalize_or_zero();
                let nrm = curv.normals[i];
                let ndotv = nrm.dot(v);
                let w = v - nrm * ndotv;
                let (u, s) = (w.dot(curv.dir1[i]), w.dot(curv.dir2[i]));
                let sin2 = u * u + s * s;
                if v == Vec3::ZERO || sin2 < MIN_SIN * MIN_SIN {
                    return (f32::NAN, ndotv, 0.0);
                }
                let sin = sin2.sqrt();
                let kr = curv.k1[i] * u * u + curv.k2[i] * s * s;
                let (x, y) = (u / sin, s / sin);
                let [a, b, c, d] = curv.dcurv[i];
                let cwww =
                    a * x * x * x + 3.0 * b * x * x * y + 3.0 * c * x * y * y + d * y * y * y;
                let dwkr = cwww + 2.0 * curv.k1[i] * curv.k2[i] * ndotv / sin;
                (kr, ndotv, if dwkr.is_finite() { dwkr } else { 0.0 })
            })
            .collect();
        self.kr.clear();
        self.ndotv.clear();
        self.dwkr.clear();
        for (k, nv, d) in per {
            self.kr.push(k);
            self.ndotv.push(nv);
            self.dwkr.push(d);
        }
    }
}

/// The suggestive-contour segments for `view`, with `min_dwkr` the threshold on `Dw κr` in
/// model units (`τ / D²`), appended to `out` in face order. `fields` is scratch space.
pub fn suggestive_segments(
    faces: &[[u32; 3]],
    topo: &Topology,
    curv: &Curvature,
    view: &Viewpoint,
    min_dwkr: f32,
    fields: &mut RadialFields,
    out: &mut Vec<CurveSegment>,
) {
    fields.compute(topo, curv, view);
    let f = &*fields;
    let keep = |_: usize, cross: &[(u32, f32); 2]| {
        cross.iter().all(|&(e, t)| {
            let [a, b] = topo.edges[e as usize];
            let lerp = |x: &[f32]| x[a as usize] + (x[b as usize] - x[a as usize]) * t;
            lerp(&f.ndotv) > 0.0 && lerp(&f.dwkr) > min_dwkr
        })
    };
    zero_set(faces, topo, &curv.normals, &f.kr, CONTOUR_LIFT, keep, out);
}
