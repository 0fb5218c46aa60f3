//! Exact hidden-line removal for chained strokes: ray casts against a [`Bvh`], not a depth
//! buffer.
//!
//! # Method
//!
//! Every stroke segment (a mesh edge between two welded vertices) is sampled at its ends and
//! every [`VisibilityOptions::sample_px`] pixels of projected length. At each sample a ray is
//! cast toward the eye (perspective: to the eye point; orthographic: along the view direction)
//! and the occluding surfaces are counted ([`Bvh::count_layers`], [`crate::bvh::Layers::qi`]):
//! that is the sample's *quantitative invisibility* (QI, 0 = visible). Where the QI changes
//! between two samples, the crossing is refined by bisection until the projected interval is
//! shorter than [`VisibilityOptions::refine_px`] (default 0.05 px); the stroke is split there.
//! Each resulting [`VisiblePiece`] has a single QI.
//!
//! # Self-occlusion
//!
//! A ray from a point on a silhouette edge toward the eye is tangent to the surface; it would
//! "hit" the edge's own faces at `t ≈ 0` and flicker. So:
//! - the faces adjacent to the sampled edge are skipped (at a stroke vertex, the faces of both
//!   stroke edges meeting there);
//! - hits closer than `eps = ray_epsilon * scene diagonal` along the ray are ignored (default
//!   `ray_epsilon = 1e-5`, i.e. 10 µm on a 1 m model: far above f32 rounding of coordinates,
//!   about `1e-7` relative, and far below any feature a drawing shows). This removes hits on the
//!   other faces around a sampled vertex (they contain the ray's origin). Surfaces closer than
//!   `eps` in front of a line do not hide it.
//!
//! # Curves across faces
//!
//! A stroke segment may also be a piece of a curve that crosses a face (contours, ridges, ...;
//! see [`crate::lines::CurvePoint`]): it is sampled the same way, skipping the face it crosses
//! (at a point, the faces of both segments meeting there), and each sample ignores the hits
//! closer than its lift along the ray ([`RayCaster::qi_lifted`]; interpolated along the
//! segment), which is how interpolated contours stay visible over their own faces
//! ([`crate::lines::contour`]).
//!
//! # Limits
//!
//! A visibility change narrower than the sample spacing (an occluder thinner than
//! `sample_px` in projection crossing the line, or two changes within one spacing) can be
//! missed. Pieces are exact to `refine_px` elsewhere.

use crate::par::prelude::*;
use glam::Vec3;

use crate::bvh::Bvh;
use crate::lines::{FACE_SEGMENT, LineKinds, StrokeSet, Viewpoint};
use crate::topology::Topology;

/// Options of [`Visibility::split`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct VisibilityOptions {
    /// Largest projected distance between samples along an edge, in pixels (edges are also
    /// sampled at both ends). Default: `2.0`.
    pub sample_px: f32,
    /// Bisection stops when the interval around a visibility change projects shorter than this
    /// many pixels. Default: `0.05`.
    pub refine_px: f32,
    /// Ray offset as a fraction of the scene's bounding-box diagonal (see the module docs).
    /// Default: `1e-5`.
    pub ray_epsilon: f32,
    /// Count every occluding layer (`true`), or only test for any occluder (`false`, faster:
    /// hidden pieces then get `qi = 1` meaning "at least one"). Default: `true`.
    pub exact_qi: bool,
    /// Most samples per edge (bounds the work for edges that project huge, e.g. near the eye).
    /// Default: `4096`.
    pub max_samples_per_edge: u32,
}

impl Default for VisibilityOptions {
    fn default() -> Self {
        Self {
            sample_px: 2.0,
            refine_px: 0.05,
            ray_epsilon: 1e-5,
            exact_qi: true,
            max_samples_per_edge: 4096,
        }
    }
}

/// Why visibility could not be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum VisibilityError {
    /// The strokes refer to vertices or edges the topology does not have.
    #[error(
        "stroke {stroke} refers to {what}, which the topology does not have (chain the strokes \
         from this mesh's topology)"
    )]
    StrokeMismatch {
        /// Index of the offending stroke.
        stroke: usize,
        /// What is missing, e.g. `welded vertex 17`.
        what: String,
    },
    /// The widths slice does not pair with the stroke points.
    #[error(
        "{widths} stroke widths for {points} stroke points (pass one width per StrokeSet vertex, \
         or none)"
    )]
    WidthCount {
        /// Widths given.
        widths: usize,
        /// Stroke points.
        points: usize,
    },
    /// The viewpoint has a non-finite eye or a zero or non-finite view direction.
    #[error("invalid viewpoint {0} (use a finite eye position or a non-zero view direction)")]
    BadView(String),
    /// An option is out of range.
    #[error("invalid visibility option: {0}")]
    BadOption(String),
}

/// One run of a stroke with a single quantitative invisibility.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VisiblePiece {
    /// First point in [`Pieces::points`].
    pub start: u32,
    /// Number of points (at least 2).
    pub len: u32,
    /// Quantitative invisibility: the number of surface layers hiding the piece (0 = visible).
    pub qi: u32,
    /// Index into [`StrokeSet::strokes`] of the stroke it is a piece of.
    pub stroke: u32,
    /// Whether it is a whole closed stroke (the last point joins the first).
    pub closed: bool,
    /// The stroke's line class.
    pub kind: LineKinds,
}

/// Stroke pieces in flat buffers (reused by [`Visibility::split`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pieces {
    /// 3D points of all pieces, piece after piece (split points are shared: the end of one piece
    /// and the start of the next are equal).
    pub points: Vec<Vec3>,
    /// Width in pixels of every point (interpolated from the stroke widths; 0 when none given).
    pub widths: Vec<f32>,
    /// The pieces, stroke after stroke, in stroke order.
    pub pieces: Vec<VisiblePiece>,
}

impl Pieces {
    /// Empties the buffers, keeping their capacity.
    pub fn clear(&mut self) {
        self.points.clear();
        self.widths.clear();
        self.pieces.clear();
    }

    /// The points of piece `i` (empty when out of range).
    pub fn piece_points(&self, i: usize) -> &[Vec3] {
        self.pieces
            .get(i)
            .and_then(|p| {
                self.points
                    .get(p.start as usize..(p.start + p.len) as usize)
            })
            .unwrap_or(&[])
    }

    /// The widths of piece `i` (empty when out of range).
    pub fn piece_widths(&self, i: usize) -> &[f32] {
        self.pieces
            .get(i)
            .and_then(|p| {
                self.widths
                    .get(p.start as usize..(p.start + p.len) as usize)
            })
            .unwrap_or(&[])
    }
}

/// How rays are cast for one view.
#[derive(Clone, Copy, Debug)]
pub struct RayCaster<'a> {
    bvh: &'a Bvh,
    view: Viewpoint,
    /// Unit direction to the eye (orthographic).
    dir: Vec3,
    eps: f32,
    exact: bool,
}

impl<'a> RayCaster<'a> {
    /// A caster for `view` over `bvh`, with the absolute ray offset `eps` (model units; see the
    /// module docs) and exact layer counting or any-hit tests.
    ///
    /// # Errors
    /// [`VisibilityError::BadView`] for a non-finite eye or a zero/non-finite direction.
    pub fn new(
        bvh: &'a Bvh,
        view: &Viewpoint,
        eps: f32,
        exact: bool,
    ) -> Result<Self, VisibilityError> {
        let dir = match *view {
            Viewpoint::Perspective { eye } if eye.is_finite() => Vec3::ZERO,
            Viewpoint::Orthographic { dir_to_eye } => dir_to_eye
                .try_normalize()
                .ok_or_else(|| VisibilityError::BadView(format!("{view:?}")))?,
            _ => return Err(VisibilityError::BadView(format!("{view:?}"))),
        };
        let eps = if eps.is_finite() { eps.max(0.0) } else { 0.0 };
        Ok(Self {
            bvh,
            view: *view,
            dir,
            eps,
            exact,
        })
    }

    /// The quantitative invisibility of point `p` (number of layers between it and the eye),
    /// ignoring triangles in `skip`. With any-hit tests, 0 or 1.
    pub fn qi(&self, p: Vec3, skip: &[u32]) -> u32 {
        self.qi_lifted(p, skip, 0.0)
    }

    /// [`RayCaster::qi`] for a point lifted toward the eye by `lift` (model units): hits closer
    /// than `lift` along the ray are ignored (see [`crate::lines::CurvePoint::lift`]).
    pub fn qi_lifted(&self, p: Vec3, skip: &[u32], lift: f32) -> u32 {
        let t_min = if lift.is_finite() {
            self.eps.max(lift)
        } else {
            self.eps
        };
        let (dir, t_max) = match self.view {
            Viewpoint::Perspective { eye } => {
                let d = eye - p;
                let len = d.length();
                if len.is_nan() || len <= t_min {
                    return 0;
                }
                (d / len, len)
            }
            Viewpoint::Orthographic { .. } => (self.dir, f32::INFINITY),
        };
        if self.exact {
            self.bvh
                .count_layers(p, dir, t_min, t_max, skip, self.eps)
                .qi()
        } else {
            u32::from(self.bvh.any_hit(p, dir, t_min, t_max, skip))
        }
    }
}

/// The largest number of faces skipped at a sample (an edge with more faces skips the first).
const MAX_SKIP: usize = 8;

/// A small fixed set of triangle ids to skip.
#[derive(Clone, Copy, Debug, Default)]
struct Skip {
    ids: [u32; MAX_SKIP],
    n: usize,
}

impl Skip {
    fn add_edge(&mut self, topo: &Topology, e: u32) {
        if e & FACE_SEGMENT != 0 {
            let f = e & !FACE_SEGMENT;
            if self.n < MAX_SKIP && !self.ids[..self.n].contains(&f) {
                self.ids[self.n] = f;
                self.n += 1;
            }
            return;
        }
        let e = e as usize;
        let s = topo.edge_face_start.get(e).copied().unwrap_or(0) as usize;
        let t = topo.edge_face_start.get(e + 1).copied().unwrap_or(0) as usize;
        for &f in topo.edge_faces.get(s..t).unwrap_or(&[]) {
            // An edge of thousands of faces (a non-manifold fan) costs no more than a full set.
            if self.n == MAX_SKIP {
                break;
            }
            if !self.ids[..self.n].contains(&f) {
                self.ids[self.n] = f;
                self.n += 1;
            }
        }
    }
    fn as_slice(&self) -> &[u32] {
        &self.ids[..self.n]
    }
}

/// One segment to sample: flat point indices of its ends and its edge.
#[derive(Clone, Copy, Debug)]
struct Seg {
    a: u32,
    b: u32,
    edge: u32,
}

/// A visibility change inside a segment: from `t` on, the QI is `qi`.
#[derive(Clone, Copy, Debug)]
struct Change {
    seg: u32,
    t: f32,
    qi: u32,
}

/// Reusable hidden-line remover: keeps its per-point and per-segment buffers between calls.
#[derive(Debug, Default)]
pub struct Visibility {
    pos: Vec<Vec3>,
    /// Visibility lift of every point (0 for welded vertices).
    lift: Vec<f32>,
    in_out: Vec<[u32; 2]>,
    vertex_qi: Vec<u32>,
    segs: Vec<Seg>,
    changes: Vec<Change>,
}

/// No edge (stroke ends).
const NO_EDGE: u32 = u32::MAX;

impl Visibility {
    /// An empty remover; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Splits every stroke of `strokes` into pieces of constant quantitative invisibility, into
    /// `out` (replacing its contents). See the module docs for the method.
    ///
    /// - `bvh` is [`Bvh::build`] of the mesh `topo` was built from; `topo` gives the welded
    ///   positions of stroke points and the faces of each edge.
    /// - `widths`: one width per [`StrokeSet::vertices`] entry (from
    ///   [`crate::stroke::stroke_widths`]), interpolated at split points; empty for none.
    /// - `project` maps a point to `(x px, y px, depth)` (or `None` behind the camera); it sets
    ///   the sampling density only. Segments that do not project get 8 samples.
    ///
    /// Runs in parallel over stroke points and segments; the output order is deterministic
    /// (strokes in order, pieces along each stroke).
    ///
    /// # Errors
    /// [`VisibilityError::StrokeMismatch`] when a stroke names a welded vertex or edge the
    /// topology lacks, [`VisibilityError::WidthCount`] when `widths` is neither empty nor one
    /// per point, [`VisibilityError::BadView`] for an invalid viewpoint,
    /// [`VisibilityError::BadOption`] for non-positive or non-finite sampling options.
    #[allow(clippy::too_many_arguments)]
    pub fn split(
        &mut self,
        bvh: &Bvh,
        topo: &Topology,
        strokes: &StrokeSet,
        widths: &[f32],
        project: impl Fn(Vec3) -> Option<Vec3> + Sync,
        view: &Viewpoint,
        opts: &VisibilityOptions,
        out: &mut Pieces,
    ) -> Result<(), VisibilityError> {
        out.clear();
        if !(opts.sample_px > 0.0 && opts.sample_px.is_finite()) {
            return Err(VisibilityError::BadOption(format!(
                "sample_px must be a positive number of pixels, not {}",
                opts.sample_px
            )));
        }
        if !(opts.refine_px > 0.0 && opts.refine_px.is_finite()) {
            return Err(VisibilityError::BadOption(format!(
                "refine_px must be a positive number of pixels, not {}",
                opts.refine_px
            )));
        }
        if !(opts.ray_epsilon >= 0.0 && opts.ray_epsilon.is_finite()) {
            return Err(VisibilityError::BadOption(format!(
                "ray_epsilon must be a finite fraction >= 0, not {}",
                opts.ray_epsilon
            )));
        }
        let np = strokes.vertices.len();
        if !widths.is_empty() && widths.len() != np {
            return Err(VisibilityError::WidthCount {
                widths: widths.len(),
                points: np,
            });
        }
        let eps = opts.ray_epsilon * scene_diagonal(&topo.welded_positions);
        let caster = RayCaster::new(bvh, view, eps, opts.exact_qi)?;
        self.gather(topo, strokes)?;

        // Samples at the stroke points, skipping the faces of both edges meeting there.
        let (pos, in_out, lift) = (&self.pos, &self.in_out, &self.lift);
        self.vertex_qi.clear();
        self.vertex_qi.par_extend(
            (pos.par_iter(), in_out.par_iter(), lift.par_iter())
                .into_par_iter()
                .with_min_len(256)
                .map(|(&p, io, &l)| {
                    let mut skip = Skip::default();
                    for &e in io {
                        if e != NO_EDGE {
                            skip.add_edge(topo, e);
                        }
                    }
                    caster.qi_lifted(p, skip.as_slice(), l)
                }),
        );

        // Interior samples and refinement, per segment.
        let vq = &self.vertex_qi;
        let sample_px = opts.sample_px;
        let refine_px = opts.refine_px;
        let max_samples = opts.max_samples_per_edge.clamp(1, 1 << 20);
        let project = &project;
        let chunks: Vec<Vec<Change>> = self
            .segs
            .par_iter()
            .enumerate()
            .with_min_len(64)
            .fold(Vec::new, |mut acc, (si, seg)| {
                let (a, b) = (pos[seg.a as usize], pos[seg.b as usize]);
                let (la, lb) = (lift[seg.a as usize], lift[seg.b as usize]);
                let (qa, qb) = (vq[seg.a as usize], vq[seg.b as usize]);
                let mut skip = Skip::default();
                skip.add_edge(topo, seg.edge);
                let skip = skip.as_slice();
                let at = |t: f32| a + (b - a) * t;
                let lift_at = |t: f32| la + (lb - la) * t;
                let px = |t0: f32, t1: f32| -> Option<f32> {
                    let p0 = project(at(t0)).filter(|q| q.is_finite())?;
                    let p1 = project(at(t1)).filter(|q| q.is_finite())?;
                    Some(p0.truncate().distance(p1.truncate()))
                };
                let m = match px(0.0, 1.0) {
                    Some(l) => ((l / sample_px).ceil() as u32).clamp(1, max_samples),
                    None => 8,
                };
                let mut q_prev = qa;
                let mut t_prev = 0.0;
                for j in 1..=m {
                    let t = j as f32 / m as f32;
                    let q = if j == m {
                        qb
                    } else {
                        caster.qi_lifted(at(t), skip, lift_at(t))
                    };
                    if q != q_prev {
                        refine(
                            &caster, &at, &lift_at, &px, skip, refine_px, si as u32, t_prev,
                            q_prev, t, q, &mut acc,
                        );
                    }
                    q_prev = q;
                    t_prev = t;
                }
                acc
            })
            .collect();
        self.changes.clear();
        for c in chunks {
            self.changes.extend_from_slice(&c);
        }

        self.assemble(strokes, widths, out);
        Ok(())
    }

    /// Fills the per-point positions and incident edges and the segment list.
    fn gather(&mut self, topo: &Topology, strokes: &StrokeSet) -> Result<(), VisibilityError> {
        self.pos.clear();
        self.lift.clear();
        self.in_out.clear();
        self.segs.clear();
        let ne = topo.edges.len() as u32;
        let nf = topo.face_normals.len() as u32;
        let bad_segment = |e: u32| {
            if e & FACE_SEGMENT != 0 {
                e & !FACE_SEGMENT >= nf
            } else {
                e >= ne
            }
        };
        for (si, r) in strokes.strokes.iter().enumerate() {
            let pts = strokes.points(si);
            let edges = strokes.segment_edges(si);
            let n = r.len as usize;
            if pts.len() != n || n < 2 || edges.len() != r.segment_count() {
                return Err(VisibilityError::StrokeMismatch {
                    stroke: si,
                    what: format!(
                        "points {}..{} / segments {}.. of the stroke buffers",
                        r.start,
                        r.start as usize + n,
                        r.edge_start
                    ),
                });
            }
            if let Some(&e) = edges.iter().find(|&&e| bad_segment(e)) {
                return Err(VisibilityError::StrokeMismatch {
                    stroke: si,
                    what: if e & FACE_SEGMENT != 0 {
                        format!("face {}", e & !FACE_SEGMENT)
                    } else {
                        format!("edge {e}")
                    },
                });
            }
            let base = self.pos.len() as u32;
            if base != r.start {
                return Err(VisibilityError::StrokeMismatch {
                    stroke: si,
                    what: format!("point offset {} (expected {base})", r.start),
                });
            }
            for (k, &v) in pts.iter().enumerate() {
                let p = strokes.position(v, &topo.welded_positions).ok_or_else(|| {
                    VisibilityError::StrokeMismatch {
                        stroke: si,
                        what: if v & crate::lines::CURVE_POINT != 0 {
                            format!("curve point {}", v & !crate::lines::CURVE_POINT)
                        } else {
                            format!("welded vertex {v}")
                        },
                    }
                })?;
                self.pos.push(p);
                self.lift.push(strokes.lift(v));
                let incoming = if k > 0 {
                    edges[k - 1]
                } else if r.closed {
                    edges[n - 1]
                } else {
                    NO_EDGE
                };
                let outgoing = edges.get(k).copied().unwrap_or(NO_EDGE);
                self.in_out.push([incoming, outgoing]);
            }
            for (i, &e) in edges.iter().enumerate() {
                self.segs.push(Seg {
                    a: base + i as u32,
                    b: base + ((i + 1) % n) as u32,
                    edge: e,
                });
            }
        }
        if self.pos.len() != strokes.vertices.len() {
            return Err(VisibilityError::StrokeMismatch {
                stroke: strokes.strokes.len(),
                what: format!(
                    "{} stroke vertices of which strokes cover {}",
                    strokes.vertices.len(),
                    self.pos.len()
                ),
            });
        }
        Ok(())
    }

    /// Builds the pieces from the point samples and the sorted changes.
    fn assemble(&self, strokes: &StrokeSet, widths: &[f32], out: &mut Pieces) {
        let width = |k: usize| widths.get(k).copied().unwrap_or(0.0);
        let mut ci = 0usize;
        let mut seg_index = 0u32;
        for (si, r) in strokes.strokes.iter().enumerate() {
            let base = r.start as usize;
            let n = r.len as usize;
            let first_piece = out.pieces.len();
            let mut cur = Piece::begin(out, self.pos[base], width(base), self.vertex_qi[base]);
            for i in 0..r.segment_count() {
                let (ka, kb) = (base + i, base + (i + 1) % n);
                let (a, b) = (self.pos[ka], self.pos[kb]);
                let (wa, wb) = (width(ka), width(kb));
                while let Some(c) = self.changes.get(ci).filter(|c| c.seg == seg_index) {
                    let p = a + (b - a) * c.t;
                    let w = wa + (wb - wa) * c.t;
                    out.points.push(p);
                    out.widths.push(w);
                    cur.end(out, si as u32, r.kind);
                    cur = Piece::begin(out, p, w, c.qi);
                    ci += 1;
                }
                out.points.push(b);
                out.widths.push(wb);
                seg_index += 1;
            }
            cur.end(out, si as u32, r.kind);
            if r.closed {
                close_loop(out, first_piece);
            }
        }
    }
}

/// A piece being built.
struct Piece {
    start: usize,
    qi: u32,
}

impl Piece {
    fn begin(out: &mut Pieces, p: Vec3, w: f32, qi: u32) -> Piece {
        out.points.push(p);
        out.widths.push(w);
        Piece {
            start: out.points.len() - 1,
            qi,
        }
    }

    fn end(self, out: &mut Pieces, stroke: u32, kind: LineKinds) {
        out.pieces.push(VisiblePiece {
            start: self.start as u32,
            len: (out.points.len() - self.start) as u32,
            qi: self.qi,
            stroke,
            closed: false,
            kind,
        });
    }
}

/// A closed stroke was emitted as pieces from point 0 around to point 0 again: make a single
/// piece closed (dropping the repeated point), or join the last piece to the first when they
/// have the same QI (the loop wraps there).
fn close_loop(out: &mut Pieces, first: usize) {
    let count = out.pieces.len() - first;
    if count == 1 {
        let p = &mut out.pieces[first];
        if p.len > 3 {
            p.len -= 1;
            p.closed = true;
            out.points.pop();
            out.widths.pop();
        }
        return;
    }
    let (f, l) = (out.pieces[first], out.pieces[out.pieces.len() - 1]);
    if count < 2 || f.qi != l.qi {
        return;
    }
    // The last piece ends at point 0, where the first begins: append the first's points after
    // the last's (skipping the shared point), then drop the first piece.
    let (fs, fl) = (f.start as usize, f.len as usize);
    for k in fs + 1..fs + fl {
        out.points.push(out.points[k]);
        out.widths.push(out.widths[k]);
    }
    let last = out.pieces.len() - 1;
    out.pieces[last].len += f.len - 1;
    out.pieces.remove(first);
}

/// Finds the visibility changes between `t0` (QI `q0`) and `t1` (QI `q1`) by bisection and
/// appends them in order.
#[allow(clippy::too_many_arguments)]
fn refine(
    caster: &RayCaster<'_>,
    at: &impl Fn(f32) -> Vec3,
    lift_at: &impl Fn(f32) -> f32,
    px: &impl Fn(f32, f32) -> Option<f32>,
    skip: &[u32],
    refine_px: f32,
    seg: u32,
    t0: f32,
    q0: u32,
    t1: f32,
    q1: u32,
    out: &mut Vec<Change>,
) {
    let (mut a, mut qa) = (t0, q0);
    // Each round finds the first change after `a`; a few rounds cover nested changes.
    for _ in 0..8 {
        if qa == q1 {
            return;
        }
        let (mut lo, mut hi, mut qh) = (a, t1, q1);
        for _ in 0..48 {
            let small = match px(lo, hi) {
                Some(d) => d < refine_px,
                None => hi - lo < 1e-6,
            };
            if small {
                break;
            }
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let qm = caster.qi_lifted(at(mid), skip, lift_at(mid));
            if qm == qa {
                lo = mid;
            } else {
                hi = mid;
                qh = qm;
            }
        }
        out.push(Change {
            seg,
            t: 0.5 * (lo + hi),
            qi: qh,
        });
        a = hi;
        qa = qh;
    }
    if qa != q1 {
        out.push(Change { seg, t: t1, qi: q1 });
    }
}

/// Length of the bounding-box diagonal of the finite points (0 when there are none).
pub fn scene_diagonal(points: &[Vec3]) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in points.iter().filter(|p| p.is_finite()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let d = (hi - lo).length();
    if d.is_finite() { d } else { 0.0 }
}
