//! Toon bands as vector regions (`--svg-fill bands`): the visible parts of the lit, shadow and
//! highlight regions (paper Eq. 1-5) as closed fillable polygons.
//!
//! # Method
//!
//! 1. **Visibility.** Each front-facing triangle is tested with four rays toward the eye (at its
//!    centroid and at points 80% of the way from the centroid to each corner; the triangle itself
//!    is skipped and hits closer than the ray offset ignored, as in [`crate::visibility`]). If all
//!    four agree, the triangle is kept or dropped whole. If they disagree, it is split into four
//!    at its edge midpoints and each part is tested again, until a part projects smaller than
//!    [`BandOptions::subdiv_px`] or [`BandOptions::max_depth`] is reached; such a part is kept
//!    when its centroid is visible.
//! 2. **Banding.** Each kept (part of a) triangle is clipped at the iso-lines of the scalar
//!    field (`L·n`, interpolated linearly from the per-vertex values the caller passes) at every
//!    threshold, giving at most one convex piece per band; each piece is then clipped at the
//!    highlight field's threshold, the part above going to the highlight band.
//! 3. **Merging.** Pieces are projected, oriented counter-clockwise on screen and grouped by
//!    (band, material). Within a group, pairs of opposite directed edges (the edge two
//!    neighbouring pieces share) cancel; the remaining edges form closed rings, walked into
//!    polygons. Fill them with `fill-rule="nonzero"`: the winding number of the rings is the
//!    number of pieces covering a point, so the fill is exactly the union of the pieces (holes
//!    come out as rings of opposite orientation).
//!
//! Iso-points on an edge are computed from its end vertices in a fixed order, so neighbouring
//! triangles produce bit-identical shared points and their edges cancel. Where they do not
//! (a vertex split by a seam, a subdivided triangle next to an undivided one), both edges stay:
//! the rings are still closed and the nonzero fill is still the union, only with more rings.
//!
//! # Error of the approximation
//!
//! Clipping is exact for the interpolated field. Occlusion is exact except along occlusion
//! boundaries, where the error is confined to parts smaller than `subdiv_px` (default 2 px)
//! straddling the boundary: at most about `subdiv_px` times the length of the occlusion
//! boundary, in square pixels. An occluder or hole smaller than a triangle that none of the four
//! rays sees is missed. Triangles never overlap in the output except where the mesh overlaps
//! itself in projection at equal visibility (e.g. coplanar duplicates).

use std::collections::HashMap;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::bvh::Bvh;
use crate::lines::Viewpoint;
use crate::mesh::Mesh;
use crate::visibility::{RayCaster, VisibilityError, scene_diagonal};

/// The most thresholds [`band_polygons`] accepts (bounds the clipped polygon size).
pub const MAX_THRESHOLDS: usize = 8;
/// Largest vertex count of a clipped piece (3 + one per cut, with room to spare).
const MAX_POLY: usize = 16;

/// The scalar fields and thresholds that define the bands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandSpec<'a> {
    /// Per mesh vertex, the diffuse scalar (typically `L·n` with the vertex normal).
    pub diffuse: &'a [f32],
    /// Ascending thresholds on `diffuse` (at most [`MAX_THRESHOLDS`]). Band `i` is where
    /// `thresholds[i-1] <= s < thresholds[i]` (with `-inf` and `+inf` at the ends), so there are
    /// `thresholds.len() + 1` diffuse bands; with one threshold, band 0 is the shadow and band 1
    /// the lit region.
    pub thresholds: &'a [f32],
    /// Optional highlight: per mesh vertex scalar (e.g. `N·H`) and its threshold. Where the
    /// scalar is at least the threshold, the region belongs to band `thresholds.len() + 1`,
    /// whatever its diffuse band.
    pub highlight: Option<(&'a [f32], f32)>,
}

impl BandSpec<'_> {
    /// Number of bands: `thresholds.len() + 1`, plus one with a highlight.
    pub fn band_count(&self) -> usize {
        self.thresholds.len() + 1 + usize::from(self.highlight.is_some())
    }
}

/// Options of [`band_polygons`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandOptions {
    /// Triangles whose visibility samples disagree are subdivided until a part projects smaller
    /// than this many pixels (its longest edge). Default: `2.0`.
    pub subdiv_px: f32,
    /// Deepest subdivision (each level splits a part into 4). Default: `6`.
    pub max_depth: u32,
    /// Ray offset as a fraction of the scene diagonal (as
    /// [`crate::visibility::VisibilityOptions::ray_epsilon`]). Default: `1e-5`.
    pub ray_epsilon: f32,
}

impl Default for BandOptions {
    fn default() -> Self {
        Self {
            subdiv_px: 2.0,
            max_depth: 6,
            ray_epsilon: 1e-5,
        }
    }
}

/// Why bands could not be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BandError {
    /// A per-vertex scalar slice does not have one value per mesh vertex.
    #[error("{name} has {len} values for {vertices} mesh vertices (pass one per vertex)")]
    ScalarCount {
        /// Which field (`diffuse` or `highlight`).
        name: &'static str,
        /// Values given.
        len: usize,
        /// Mesh vertices.
        vertices: usize,
    },
    /// The thresholds are too many, not finite, or not ascending.
    #[error(
        "band thresholds {0} must be at most 8 finite values in ascending order (e.g. [0.2, 0.6])"
    )]
    Thresholds(String),
    /// The options or viewpoint are invalid.
    #[error(transparent)]
    View(#[from] VisibilityError),
}

/// The merged polygons of one band and material.
#[derive(Clone, Debug, PartialEq)]
pub struct BandGroup {
    /// Band index (see [`BandSpec::thresholds`] and [`BandSpec::highlight`]).
    pub band: u32,
    /// Material index of the triangles ([`Mesh::material_ids`]).
    pub material: u32,
    /// Closed rings in pixels (the last point joins the first, not repeated); fill with
    /// `fill-rule="nonzero"`.
    pub rings: Vec<Vec<Vec2>>,
}

impl BandGroup {
    /// The covered area in square pixels: the sum of the rings' signed areas (counter-clockwise
    /// positive, in a y-up sense; pieces never overlap, so this is the union's area).
    pub fn area(&self) -> f64 {
        self.rings.iter().map(|r| signed_area(r)).sum()
    }
}

/// Signed area (shoelace) of a closed ring, positive for counter-clockwise in a y-up frame.
pub fn signed_area(ring: &[Vec2]) -> f64 {
    let n = ring.len();
    let mut a = 0.0f64;
    for i in 0..n {
        let (p, q) = (ring[i], ring[(i + 1) % n]);
        a += f64::from(p.x) * f64::from(q.y) - f64::from(q.x) * f64::from(p.y);
    }
    0.5 * a
}

/// A polygon vertex during clipping: position and the two scalars.
#[derive(Clone, Copy, Debug, PartialEq)]
struct V {
    p: Vec3,
    s: [f32; 2],
}

/// A small convex polygon.
#[derive(Clone, Copy, Debug)]
struct Poly {
    v: [V; MAX_POLY],
    n: usize,
}

impl Poly {
    const EMPTY: Poly = Poly {
        v: [V {
            p: Vec3::ZERO,
            s: [0.0; 2],
        }; MAX_POLY],
        n: 0,
    };
    fn push(&mut self, v: V) {
        if self.n < MAX_POLY {
            self.v[self.n] = v;
            self.n += 1;
        }
    }
    fn verts(&self) -> &[V] {
        &self.v[..self.n]
    }
}

/// A total order on vertices so that an edge's iso-point is computed the same way from both
/// sides.
fn before(a: &V, b: &V) -> bool {
    let ka = [a.p.x, a.p.y, a.p.z, a.s[0], a.s[1]];
    let kb = [b.p.x, b.p.y, b.p.z, b.s[0], b.s[1]];
    for (x, y) in ka.iter().zip(&kb) {
        match x.total_cmp(y) {
            std::cmp::Ordering::Less => return true,
            std::cmp::Ordering::Greater => return false,
            std::cmp::Ordering::Equal => {}
        }
    }
    false
}

/// Splits `poly` at `s[k] = level` into the part below and the part at or above.
fn split(poly: &Poly, k: usize, level: f32) -> (Poly, Poly) {
    let (mut lo, mut hi) = (Poly::EMPTY, Poly::EMPTY);
    let vs = poly.verts();
    let n = vs.len();
    for i in 0..n {
        let (a, b) = (vs[i], vs[(i + 1) % n]);
        let a_hi = a.s[k] >= level;
        if a_hi {
            hi.push(a);
        } else {
            lo.push(a);
        }
        if a_hi != (b.s[k] >= level) {
            let (p, q) = if before(&a, &b) { (a, b) } else { (b, a) };
            let t = ((level - p.s[k]) / (q.s[k] - p.s[k])).clamp(0.0, 1.0);
            let x = V {
                p: p.p + (q.p - p.p) * t,
                s: [
                    p.s[0] + (q.s[0] - p.s[0]) * t,
                    p.s[1] + (q.s[1] - p.s[1]) * t,
                ],
            };
            lo.push(x);
            hi.push(x);
        }
    }
    (lo, hi)
}

/// A projected piece of one band.
#[derive(Clone, Copy, Debug)]
struct Piece {
    group: u64,
    n: usize,
    pts: [Vec2; MAX_POLY],
}

/// Computes the visible band polygons of `mesh` (see the module docs), grouped by band then
/// material, in that order.
///
/// `bvh` is [`Bvh::build`] of `mesh`; `project` maps a point to `(x px, y px, depth)` or `None`
/// (pieces with a corner that does not project are dropped); `view` decides facing and the
/// rays. Runs in parallel over triangles, then over groups.
///
/// # Errors
/// [`BandError::ScalarCount`] when a scalar slice does not have one value per vertex,
/// [`BandError::Thresholds`] for bad thresholds, [`BandError::View`] for an invalid viewpoint.
pub fn band_polygons(
    mesh: &Mesh,
    bvh: &Bvh,
    spec: &BandSpec<'_>,
    project: impl Fn(Vec3) -> Option<Vec3> + Sync,
    view: &Viewpoint,
    opts: &BandOptions,
) -> Result<Vec<BandGroup>, BandError> {
    let nv = mesh.positions.len();
    if spec.diffuse.len() != nv {
        return Err(BandError::ScalarCount {
            name: "diffuse",
            len: spec.diffuse.len(),
            vertices: nv,
        });
    }
    if let Some((h, _)) = spec.highlight
        && h.len() != nv
    {
        return Err(BandError::ScalarCount {
            name: "highlight",
            len: h.len(),
            vertices: nv,
        });
    }
    let th = spec.thresholds;
    let hl_level = spec.highlight.map(|(_, t)| t);
    if th.len() > MAX_THRESHOLDS
        || th.iter().chain(hl_level.iter()).any(|t| !t.is_finite())
        || th.windows(2).any(|w| w[0] > w[1])
    {
        return Err(BandError::Thresholds(format!("{th:?}")));
    }
    let eps = if opts.ray_epsilon.is_finite() {
        opts.ray_epsilon.max(0.0)
    } else {
        0.0
    } * scene_diagonal(&mesh.positions);
    let caster = RayCaster::new(bvh, view, eps, false)?;
    let subdiv_px = if opts.subdiv_px > 0.0 {
        opts.subdiv_px
    } else {
        2.0
    };
    let max_depth = opts.max_depth.min(12);
    let highlight_band = (th.len() + 1) as u64;
    let project = &project;

    let pieces: Vec<Piece> = mesh
        .indices
        .par_iter()
        .enumerate()
        .with_min_len(256)
        .fold(Vec::new, |mut acc, (t, tri)| {
            let mut corners = [V {
                p: Vec3::ZERO,
                s: [0.0; 2],
            }; 3];
            for (c, &i) in corners.iter_mut().zip(tri) {
                let i = i as usize;
                let (Some(&p), Some(&d)) = (mesh.positions.get(i), spec.diffuse.get(i)) else {
                    return acc;
                };
                let h = spec.highlight.and_then(|(h, _)| h.get(i).copied());
                *c = V {
                    p,
                    s: [d, h.unwrap_or(0.0)],
                };
            }
            let [a, b, c] = corners.map(|v| v.p);
            let n = (b - a).cross(c - a);
            let centroid = (a + b + c) / 3.0;
            let facing = match *view {
                Viewpoint::Perspective { eye } => n.dot(eye - centroid),
                Viewpoint::Orthographic { dir_to_eye } => n.dot(dir_to_eye),
            };
            if facing.is_nan() || facing <= 0.0 {
                return acc;
            }
            let material = mesh.material_ids.get(t).copied().unwrap_or(0);
            let skip = [t as u32];
            let mut emit = |tri: [V; 3]| {
                let mut poly = Poly::EMPTY;
                for v in tri {
                    poly.push(v);
                }
                let mut rest = poly;
                for (bi, &level) in th.iter().enumerate() {
                    let (lo, hi) = split(&rest, 0, level);
                    band_piece(
                        &lo,
                        bi as u64,
                        hl_level,
                        highlight_band,
                        material,
                        project,
                        &mut acc,
                    );
                    rest = hi;
                }
                band_piece(
                    &rest,
                    th.len() as u64,
                    hl_level,
                    highlight_band,
                    material,
                    project,
                    &mut acc,
                );
            };
            visible_parts(
                &caster, &skip, corners, project, subdiv_px, max_depth, &mut emit,
            );
            acc
        })
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        });

    // Group (band, material), then merge each group in parallel.
    let mut pieces = pieces;
    pieces.par_sort_unstable_by_key(|p| p.group);
    let mut ranges = Vec::new();
    let mut s = 0;
    while s < pieces.len() {
        let g = pieces[s].group;
        let mut e = s;
        while e < pieces.len() && pieces[e].group == g {
            e += 1;
        }
        ranges.push(s..e);
        s = e;
    }
    Ok(ranges
        .into_par_iter()
        .map(|r| {
            let group = pieces[r.start].group;
            BandGroup {
                band: (group >> 32) as u32,
                material: group as u32,
                rings: merge(&pieces[r]),
            }
        })
        .collect())
}

/// Splits a diffuse-band piece at the highlight level and records the parts.
fn band_piece(
    poly: &Poly,
    band: u64,
    hl_level: Option<f32>,
    highlight_band: u64,
    material: u32,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    out: &mut Vec<Piece>,
) {
    if poly.n < 3 {
        return;
    }
    match hl_level {
        Some(level) => {
            let (lo, hi) = split(poly, 1, level);
            record(&lo, band, material, project, out);
            record(&hi, highlight_band, material, project, out);
        }
        None => record(poly, band, material, project, out),
    }
}

/// Projects a piece, orients it counter-clockwise and appends it (dropping degenerate ones).
fn record(
    poly: &Poly,
    band: u64,
    material: u32,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    out: &mut Vec<Piece>,
) {
    if poly.n < 3 {
        return;
    }
    let mut piece = Piece {
        group: (band << 32) | u64::from(material),
        n: 0,
        pts: [Vec2::ZERO; MAX_POLY],
    };
    for v in poly.verts() {
        let Some(q) = project(v.p).filter(|q| q.is_finite()) else {
            return;
        };
        let q = q.truncate();
        // Clipping can repeat a vertex (a corner exactly on an iso-line): keep one.
        if piece.n > 0 && piece.pts[piece.n - 1] == q {
            continue;
        }
        piece.pts[piece.n] = q;
        piece.n += 1;
    }
    while piece.n > 1 && piece.pts[0] == piece.pts[piece.n - 1] {
        piece.n -= 1;
    }
    if piece.n < 3 {
        return;
    }
    let a = signed_area(&piece.pts[..piece.n]);
    if a.is_nan() || a.abs() <= 1e-12 {
        return;
    }
    if a < 0.0 {
        piece.pts[..piece.n].reverse();
    }
    out.push(piece);
}

/// Calls `emit` with the visible parts of the triangle `corners` (see the module docs).
fn visible_parts(
    caster: &RayCaster<'_>,
    skip: &[u32],
    corners: [V; 3],
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    subdiv_px: f32,
    max_depth: u32,
    emit: &mut impl FnMut([V; 3]),
) {
    let lerp = |a: &V, b: &V, t: f32| V {
        p: a.p + (b.p - a.p) * t,
        s: [
            a.s[0] + (b.s[0] - a.s[0]) * t,
            a.s[1] + (b.s[1] - a.s[1]) * t,
        ],
    };
    // Midpoints computed in a fixed vertex order, so siblings share bit-identical points.
    let mid = |a: &V, b: &V| {
        if before(a, b) {
            lerp(a, b, 0.5)
        } else {
            lerp(b, a, 0.5)
        }
    };
    let mut stack: Vec<([V; 3], u32)> = Vec::new();
    let mut cur = Some((corners, 0u32));
    while let Some((tri, depth)) = cur.take().or_else(|| stack.pop()) {
        let c = (tri[0].p + tri[1].p + tri[2].p) / 3.0;
        let vis_c = caster.qi(c, skip) == 0;
        let mut agree = true;
        for v in &tri {
            let q = c + (v.p - c) * 0.8;
            if (caster.qi(q, skip) == 0) != vis_c {
                agree = false;
                break;
            }
        }
        if agree {
            if vis_c {
                emit(tri);
            }
            continue;
        }
        let size = projected_size(&tri, project);
        if depth >= max_depth || size.is_none_or(|s| s < subdiv_px) {
            if vis_c {
                emit(tri);
            }
            continue;
        }
        let [a, b, cc] = tri;
        let (ab, bc, ca) = (mid(&a, &b), mid(&b, &cc), mid(&cc, &a));
        stack.push(([a, ab, ca], depth + 1));
        stack.push(([ab, b, bc], depth + 1));
        stack.push(([ca, bc, cc], depth + 1));
        stack.push(([ab, bc, ca], depth + 1));
    }
}

/// Longest projected edge of a triangle in pixels (`None` when a corner does not project).
fn projected_size(tri: &[V; 3], project: &impl Fn(Vec3) -> Option<Vec3>) -> Option<f32> {
    let q = [
        project(tri[0].p)?.truncate(),
        project(tri[1].p)?.truncate(),
        project(tri[2].p)?.truncate(),
    ];
    let s = q[0]
        .distance(q[1])
        .max(q[1].distance(q[2]))
        .max(q[2].distance(q[0]));
    s.is_finite().then_some(s)
}

/// Cancels shared edges of a group's pieces and walks the rest into closed rings.
fn merge(pieces: &[Piece]) -> Vec<Vec<Vec2>> {
    let key = |p: Vec2| (u64::from(p.x.to_bits()) << 32) | u64::from(p.y.to_bits());
    // Directed edge -> multiplicity (positive: a→b remains; opposite edges cancel).
    let mut edges: HashMap<(u64, u64), i32> = HashMap::new();
    for piece in pieces {
        let pts = &piece.pts[..piece.n];
        for i in 0..pts.len() {
            let (a, b) = (key(pts[i]), key(pts[(i + 1) % pts.len()]));
            if a == b {
                continue;
            }
            if let Some(c) = edges.get_mut(&(b, a))
                && *c > 0
            {
                *c -= 1;
                continue;
            }
            *edges.entry((a, b)).or_insert(0) += 1;
        }
    }
    let mut list: Vec<(u64, u64)> = Vec::new();
    for (&(a, b), &c) in &edges {
        for _ in 0..c.max(0) {
            list.push((a, b));
        }
    }
    list.sort_unstable();
    let mut used = vec![false; list.len()];
    // Cursor per start vertex: the first unused edge from it (edges are sorted by start).
    let first_from = |list: &[(u64, u64)], v: u64| list.partition_point(|e| e.0 < v);
    let point = |k: u64| Vec2::new(f32::from_bits((k >> 32) as u32), f32::from_bits(k as u32));
    let mut rings = Vec::new();
    for s in 0..list.len() {
        if used[s] {
            continue;
        }
        let start = list[s].0;
        let mut ring = vec![point(start)];
        let mut e = s;
        // The graph is balanced (every ring is closed), so this walk returns to `start`.
        for _ in 0..list.len() {
            used[e] = true;
            let to = list[e].1;
            if to == start {
                break;
            }
            ring.push(point(to));
            let mut k = first_from(&list, to);
            while k < list.len() && list[k].0 == to && used[k] {
                k += 1;
            }
            if k >= list.len() || list[k].0 != to {
                break;
            }
            e = k;
        }
        if ring.len() >= 3 {
            rings.push(ring);
        }
    }
    rings
}
