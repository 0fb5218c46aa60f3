//! Stroke stylization and geometry: widths that thicken towards dark regions (paper Section
//! III.B), projection to screen polylines, anti-aliased triangle tessellation for the GPU and
//! filled outlines for SVG.
//!
//! # Pipeline
//!
//! 1. [`stroke_widths`]: one width per point of a [`StrokeSet`],
//!    `w = width_min + (width_max - width_min) * darkness(n)`.
//! 2. [`project_strokes`]: screen-space polylines ([`ScreenStrokes`]); points the projection
//!    rejects (behind the camera) split strokes.
//! 3. [`StrokeTessellator`]: triangles into a [`StrokeSink`] (e.g. [`StrokeMesh`]), or
//!    [`stroke_outline`]: filled outline rings for SVG. Both share the same point clean-up,
//!    taper, width floor and round join/cap arcs, so raster and vector strokes agree.
//!
//! # Geometry and anti-aliasing
//!
//! A stroke is the union of the capsules around its segments: every point within the half
//! width of a segment (the half width is interpolated from one end's to the other's), which
//! gives round joins and round caps, and a disc for a single point. The outline for SVG ([`stroke_outline`]) is the same
//! shape as a polygon, with its arcs within `ARC_TOLERANCE_PX` (0.1 px).
//!
//! The triangles are two per segment: a quad around the segment, extended at each end, and on
//! both sides there, by that end's half width plus [`StrokeStyle::aa_px`]. Every vertex carries the
//! signed distance from the centre line ([`StrokeVertex::dist`]), the distance along the
//! segment ([`StrokeVertex::along`]) and the segment's length ([`StrokeVertex::len`]), all
//! exact under linear interpolation, so a fragment shader gets its distance to the segment as
//! `hypot(dist, max(0, -along, along - len))` and computes the coverage of
//! [`StrokeVertex::coverage`]: 50% exactly on the stroke's true edge, over a one-pixel ramp.
//! Triangles are emitted without a consistent winding: **draw them with culling off**.
//!
//! A segment's triangles cover its joins and caps, where the quads of neighbouring
//! segments overlap. A software rasterizer pays per triangle on one thread: the bunny's strokes
//! took about 20,800 triangles as quads plus fans of join wedges and caps, and take about 7,400
//! this way.
//!
//! # No darkening at joins
//!
//! Pieces overlap where they meet (every join, and more on the inner side of turns). To keep transparent
//! colours even, the GPU pass must not add coverage up: `inkshade-gpu` renders each stroke's
//! premultiplied colour times its coverage with **max blending** (`BlendOperation::Max`) into
//! an `Rgba16Float` layer cleared to 0, then composites the layer over the image with
//! premultiplied "over". Any overlap — within a stroke or between strokes — then counts once. Where strokes need separate
//! treatment, [`StrokeVertex::stroke_id`] identifies the stroke of every vertex (e.g. for a
//! per-stroke stencil reference). The SVG outline is filled with `fill-rule="nonzero"`, which
//! likewise fills overlaps once.

use crate::par::prelude::*;
use glam::{Vec2, Vec3, Vec4};

use crate::lines::StrokeSet;

/// Points closer than this many pixels are merged before tessellation.
const MERGE_EPS_PX: f32 = 1e-3;
/// Smallest half width ever used, whatever the style says (keeps triangles non-degenerate).
const MIN_HALF_PX: f32 = 0.005;
/// Largest half width (keeps coordinates finite for absurd widths).
const MAX_HALF_PX: f32 = 4096.0;
/// Maximum distance between a round arc and its polygon, in pixels.
const ARC_TOLERANCE_PX: f32 = 0.1;
/// Turns smaller than this (radians) get no join wedge: the gap is far below a pixel.
const MIN_JOIN_RAD: f32 = 1e-4;

/// How strokes look.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct StrokeStyle {
    /// Width in pixels where the surface is fully lit (`darkness = 0`). Default: `1.0`.
    pub width_min: f32,
    /// Width in pixels where the surface is fully dark (`darkness = 1`). Default: `3.0`.
    pub width_max: f32,
    /// Length in pixels over which open strokes taper to the width floor at both ends; `0` for
    /// no taper. Default: `0.0`.
    pub taper_px: f32,
    /// Constant width (the CLI's `--no-line-style`): every point gets `width_max`, whatever the
    /// darkness. Default: `false`.
    pub constant: bool,
    /// Linear RGBA stroke colour. Default: opaque black.
    pub color: Vec4,
    /// Floor on the width in pixels after tapering (thinner lines would vanish). Default: `0.5`.
    pub min_width_px: f32,
    /// Anti-aliasing fringe: how far, in pixels, the geometry extends beyond the half width.
    /// Coverage ([`StrokeVertex::coverage`]) ramps over one pixel centred on the stroke's edge,
    /// so it is zero from half a pixel beyond the half width: `0.5`, the default, is the
    /// smallest fringe that loses no covered pixel, and anything more only adds fragments of
    /// zero coverage (on a software rasterizer, with the few-pixel segments of fine meshes, a
    /// fringe of `1.0` drew about half again as many). Default: `0.5`.
    pub aa_px: f32,
    /// Length in pixels over which a width change is spread along the stroke
    /// ([`blend_widths`]): where the band-driven width steps at a tone boundary, the width
    /// ramps over about this many pixels instead. `0` keeps the steps. Default: `0.0`.
    pub width_blend_px: f32,
}

impl Default for StrokeStyle {
    fn default() -> Self {
        Self {
            width_min: 1.0,
            width_max: 3.0,
            taper_px: 0.0,
            constant: false,
            color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            min_width_px: 0.5,
            aa_px: 0.5,
            width_blend_px: 0.0,
        }
    }
}

impl StrokeStyle {
    /// The stroke width in pixels for a darkness in `[0, 1]` (clamped; NaN counts as 0):
    /// `width_min + (width_max - width_min) * darkness`, or `width_max` when
    /// [`StrokeStyle::constant`].
    pub fn width(&self, darkness: f32) -> f32 {
        if self.constant {
            return self.width_max;
        }
        let d = if darkness.is_nan() {
            0.0
        } else {
            darkness.clamp(0.0, 1.0)
        };
        self.width_min + (self.width_max - self.width_min) * d
    }
}

/// Per-point widths for `set`: `out[i]` is the width in pixels of point `set.vertices[i]`, from
/// `darkness(n)` (expected in `[0, 1]`, clamped) through [`StrokeStyle::width`], with `n` the
/// point's normal: `welded_normals[v]` for a welded vertex, the interpolated normal of a curve
/// point ([`StrokeSet::normal`]).
///
/// A vertex without a normal in `welded_normals` gets `darkness(Vec3::ZERO)`. Typical darkness
/// functions: the toon band (`1` where unlit, else `0`) or the smooth `1 - max(L·n, 0)`.
pub fn stroke_widths(
    set: &StrokeSet,
    welded_normals: &[Vec3],
    darkness: impl Fn(Vec3) -> f32 + Sync,
    style: &StrokeStyle,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.resize(set.vertices.len(), 0.0);
    out.par_iter_mut()
        .zip(set.vertices.par_iter())
        .with_min_len(4096)
        .for_each(|(w, &v)| {
            let n = set.normal(v, welded_normals).unwrap_or(Vec3::ZERO);
            *w = style.width(darkness(n));
        });
}

/// One point of a screen-space stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenPoint {
    /// Position in pixels.
    pub pos: Vec2,
    /// Depth as the projection returned it (e.g. NDC z in `[0, 1]`).
    pub depth: f32,
    /// Width in pixels.
    pub width: f32,
    /// Index into [`StrokeSet::vertices`] of the point it came from (for hidden-line passes).
    pub source: u32,
}

/// One screen-space stroke: a run of [`ScreenStrokes::points`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScreenStroke {
    /// First point.
    pub start: u32,
    /// Number of points (at least 1).
    pub len: u32,
    /// Whether the last point joins the first.
    pub closed: bool,
    /// Index into [`StrokeSet::strokes`] of the stroke it is (a piece of).
    pub stroke: u32,
}

/// Screen-space strokes in flat buffers, reused by [`project_strokes`].
#[derive(Clone, Debug, Default)]
pub struct ScreenStrokes {
    /// All points, stroke after stroke.
    pub points: Vec<ScreenPoint>,
    /// The strokes.
    pub strokes: Vec<ScreenStroke>,
    scratch: Vec<Option<ScreenPoint>>,
}

impl ScreenStrokes {
    /// The points of stroke `s` (empty when out of range).
    pub fn stroke_points(&self, s: usize) -> &[ScreenPoint] {
        self.strokes
            .get(s)
            .and_then(|r| {
                self.points
                    .get(r.start as usize..r.start as usize + r.len as usize)
            })
            .unwrap_or(&[])
    }
}

/// Projects `set` to screen space into `out` (replacing its contents).
///
/// `project` maps a welded position to `(x px, y px, depth)`, or `None` for a point that cannot
/// be drawn (behind the camera); a non-finite result counts as `None`. Such points are dropped and
/// split their stroke; a closed stroke with a gap becomes one open piece starting after the gap.
/// Pieces of fewer than 2 points are dropped. `widths` are per point of `set` (see
/// [`stroke_widths`]); missing entries count as 0 (the tessellator's floor applies). Points whose
/// welded id has no position are treated as rejected.
pub fn project_strokes(
    set: &StrokeSet,
    welded_positions: &[Vec3],
    widths: &[f32],
    project: impl Fn(Vec3) -> Option<Vec3>,
    out: &mut ScreenStrokes,
) {
    project_strokes_lifted(set, welded_positions, widths, |p, _| project(p), out);
}

/// [`project_strokes`] with each point's visibility lift ([`crate::lines::CurvePoint::lift`],
/// 0 for welded vertices) passed to `project` beside its position, so that the projection can
/// move the point toward the eye by it before the depth test.
pub fn project_strokes_lifted(
    set: &StrokeSet,
    welded_positions: &[Vec3],
    widths: &[f32],
    project: impl Fn(Vec3, f32) -> Option<Vec3>,
    out: &mut ScreenStrokes,
) {
    out.points.clear();
    out.strokes.clear();
    for (si, r) in set.strokes.iter().enumerate() {
        let start = r.start as usize;
        let Some(ids) = set.vertices.get(start..start + r.len as usize) else {
            continue;
        };
        out.scratch.clear();
        out.scratch.extend(ids.iter().enumerate().map(|(k, &v)| {
            let p = set.position(v, welded_positions)?;
            let q = project(p, set.lift(v)).filter(|q| q.is_finite())?;
            Some(ScreenPoint {
                pos: q.truncate(),
                depth: q.z,
                width: widths.get(start + k).copied().unwrap_or(0.0),
                source: (start + k) as u32,
            })
        }));
        let n = out.scratch.len();
        let first_gap = out.scratch.iter().position(Option::is_none);
        let (begin, closed) = match first_gap {
            None => (0, r.closed),
            Some(g) if r.closed => (g + 1, false),
            Some(_) => (0, false),
        };
        let count = if first_gap.is_some() && r.closed {
            n - 1
        } else {
            n
        };
        let mut piece_start = out.points.len();
        for k in 0..=count {
            let p = if k < count {
                out.scratch[(begin + k) % n]
            } else {
                None
            };
            match p {
                Some(p) => out.points.push(p),
                None => {
                    let len = out.points.len() - piece_start;
                    if len >= 2 || (len == 1 && first_gap.is_none()) {
                        out.strokes.push(ScreenStroke {
                            start: piece_start as u32,
                            len: len as u32,
                            closed,
                            stroke: si as u32,
                        });
                    } else {
                        out.points.truncate(piece_start);
                    }
                    piece_start = out.points.len();
                }
            }
        }
    }
}

/// Spreads width changes along each stroke of `strokes` over `blend_px` pixels: every point's
/// width becomes the mean of the stroke's width over the `blend_px` of arc length centred on
/// it. The width along a stroke is piecewise linear in arc length (the tessellator
/// interpolates it per segment), so the mean is exact: the difference of its running integral
/// at the window's ends, divided by the window. A step between two close points (a tone
/// boundary) becomes a ramp about `blend_px` long; a constant width stays exactly constant, and
/// the mean never leaves the range of the widths it averages. Closed strokes wrap around; open
/// ones use the part of the window that lies on the stroke. `blend_px <= 0` or non-finite
/// changes nothing.
pub fn blend_widths(strokes: &mut ScreenStrokes, blend_px: f32) {
    if !(blend_px.is_finite() && blend_px > 0.0) {
        return;
    }
    let half = 0.5 * f64::from(blend_px);
    let mut s = Vec::new();
    let mut w = Vec::new();
    let mut integral = Vec::new();
    for r in &strokes.strokes {
        let range = r.start as usize..r.start as usize + r.len as usize;
        let Some(pts) = strokes.points.get_mut(range) else {
            continue;
        };
        if pts.len() < 2 {
            continue;
        }
        // Arc length, widths and the running integral, with the closing segment for a loop.
        s.clear();
        w.clear();
        integral.clear();
        let mut acc = 0.0f64;
        for (k, p) in pts.iter().enumerate() {
            if k > 0 {
                acc += f64::from(p.pos.distance(pts[k - 1].pos));
            }
            s.push(acc);
            w.push(f64::from(p.width));
        }
        if r.closed {
            acc += f64::from(pts[pts.len() - 1].pos.distance(pts[0].pos));
            s.push(acc);
            w.push(f64::from(pts[0].width));
        }
        let total = acc;
        if !(total.is_finite() && total > 0.0) {
            continue;
        }
        integral.push(0.0);
        for k in 1..s.len() {
            let prev = integral[k - 1];
            integral.push(prev + 0.5 * (w[k] + w[k - 1]) * (s[k] - s[k - 1]));
        }
        // The integral from 0 to `x` in [0, total].
        let at = |x: f64| -> f64 {
            let x = x.clamp(0.0, total);
            let k = s.partition_point(|&v| v <= x).clamp(1, s.len() - 1);
            let (s0, s1) = (s[k - 1], s[k]);
            let len = s1 - s0;
            let t = if len > 0.0 { (x - s0) / len } else { 0.0 };
            let wx = w[k - 1] + (w[k] - w[k - 1]) * t;
            integral[k - 1] + 0.5 * (w[k - 1] + wx) * (x - s0)
        };
        let full = integral[integral.len() - 1];
        let mean = |a: f64, b: f64| -> f64 {
            if r.closed {
                // Periodic: whole turns plus the remainders.
                let wrap = |x: f64| {
                    let turns = (x / total).floor();
                    turns * full + at(x - turns * total)
                };
                (wrap(b) - wrap(a)) / (b - a)
            } else {
                let (a, b) = (a.max(0.0), b.min(total));
                if b > a {
                    (at(b) - at(a)) / (b - a)
                } else {
                    w[0]
                }
            }
        };
        let window = half.min(if r.closed { 0.5 * total } else { total });
        for (k, p) in pts.iter_mut().enumerate() {
            let m = mean(s[k] - window, s[k] + window);
            if m.is_finite() {
                p.width = m as f32;
            }
        }
    }
}

/// One vertex of tessellated stroke geometry (`#[repr(C)]`, 56 bytes, no padding: ready to
/// copy into a GPU vertex buffer).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StrokeVertex {
    /// Position in pixels.
    pub pos: Vec2,
    /// Depth of the stroke's centre line here.
    pub depth: f32,
    /// Signed distance from the centre line in pixels (0 on it, `±(half_width + aa_px)` on the
    /// geometry's rim).
    pub dist: f32,
    /// Half the stroke width here, in pixels.
    pub half_width: f32,
    /// Linear RGBA colour.
    pub color: [f32; 4],
    /// Which stroke the vertex belongs to (as passed to the tessellator).
    pub stroke_id: u32,
    /// The centre-line point this vertex was offset from, in pixels. Interpolated across a
    /// triangle it gives each fragment its stroke's centre point, where the GPU tests the
    /// stroke's visibility (so a silhouette keeps its full width on both sides).
    pub center: Vec2,
    /// Signed distance along the segment from its start, in pixels: negative before the start,
    /// above [`StrokeVertex::len`] past the end.
    pub along: f32,
    /// Length of the vertex's segment in pixels (the same at its four vertices; 0 for a dot).
    pub len: f32,
}

impl StrokeVertex {
    /// The stroke's coverage at a point where `dist`, `along`, `half_width` and `len` have the
    /// values interpolated from the vertices: the distance to the segment is
    /// `hypot(dist, max(0, -along, along - len))`, and coverage ramps from 1 to 0 over one
    /// pixel across the stroke's edge (50% exactly on it). The fragment shader computes the same.
    pub fn coverage(&self) -> f32 {
        let over = (-self.along).max(self.along - self.len).max(0.0);
        let d = self.dist.hypot(over);
        (self.half_width + 0.5 - d).clamp(0.0, 1.0)
    }
}

/// Where a [`StrokeTessellator`] writes its triangles.
pub trait StrokeSink {
    /// Adds a vertex and returns its index.
    fn vertex(&mut self, v: StrokeVertex) -> u32;
    /// Adds a triangle of three indices returned by [`StrokeSink::vertex`].
    fn triangle(&mut self, a: u32, b: u32, c: u32);
}

/// A [`StrokeSink`] backed by vectors: an indexed triangle list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StrokeMesh {
    /// Vertices.
    pub vertices: Vec<StrokeVertex>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl StrokeMesh {
    /// Empties the mesh, keeping its capacity.
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.indices.clear();
    }
}

impl StrokeSink for StrokeMesh {
    fn vertex(&mut self, v: StrokeVertex) -> u32 {
        self.vertices.push(v);
        (self.vertices.len() - 1) as u32
    }

    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }
}

/// A cleaned-up stroke point: finite, distinct from its neighbour, with its final half width.
#[derive(Clone, Copy, Debug)]
struct Pt {
    pos: Vec2,
    depth: f32,
    half: f32,
}

/// Cleans `input` into `out` and returns whether the result is closed: drops non-finite
/// positions, merges points closer than [`MERGE_EPS_PX`], applies the taper (open strokes) and
/// the width floor. A closed stroke needs 3+ distinct points, else it is treated as open.
fn prepare(
    input: impl Iterator<Item = (Vec2, f32, f32)>,
    closed: bool,
    style: &StrokeStyle,
    out: &mut Vec<Pt>,
) -> bool {
    out.clear();
    for (pos, depth, width) in input {
        if !pos.is_finite() {
            continue;
        }
        let depth = if depth.is_finite() { depth } else { 0.0 };
        let half = if width.is_finite() { width * 0.5 } else { 0.0 };
        match out.last_mut() {
            Some(last) if last.pos.distance(pos) < MERGE_EPS_PX => {
                last.half = last.half.max(half);
            }
            _ => out.push(Pt { pos, depth, half }),
        }
    }
    let mut closed = closed;
    if closed
        && out.len() > 1
        && let (Some(f), Some(l)) = (out.first().copied(), out.last().copied())
        && f.pos.distance(l.pos) < MERGE_EPS_PX
    {
        out.pop();
        if let Some(f) = out.first_mut() {
            f.half = f.half.max(l.half);
        }
    }
    if out.len() < 3 {
        closed = false;
    }
    let floor = if style.min_width_px.is_finite() {
        (style.min_width_px * 0.5).clamp(MIN_HALF_PX, MAX_HALF_PX)
    } else {
        MIN_HALF_PX
    };
    let taper = style.taper_px;
    if !closed && taper > 0.0 && taper.is_finite() && out.len() > 1 {
        let total: f32 = out.windows(2).map(|w| w[0].pos.distance(w[1].pos)).sum();
        let mut s = 0.0;
        let mut prev = out[0].pos;
        for p in out.iter_mut() {
            s += prev.distance(p.pos);
            prev = p.pos;
            let t = (s.min(total - s) / taper).clamp(0.0, 1.0);
            p.half *= t;
        }
    }
    for p in out.iter_mut() {
        p.half = p.half.clamp(floor, MAX_HALF_PX);
    }
    closed
}

/// Left unit normal of the segment `a -> b` (which [`prepare`] keeps non-degenerate).
fn left_normal(a: Vec2, b: Vec2) -> Vec2 {
    let d = (b - a).normalize_or_zero();
    Vec2::new(-d.y, d.x)
}

/// Calls `f` with the `steps + 1` unit directions of the arc that starts at unit direction
/// `from` and turns by `sweep` radians (positive: counter-clockwise in a y-up frame), for a
/// circle of radius `r`; the step count keeps the chord error under [`ARC_TOLERANCE_PX`].
fn arc(from: Vec2, sweep: f32, r: f32, mut f: impl FnMut(Vec2)) {
    let max_step = if r > ARC_TOLERANCE_PX {
        2.0 * (1.0 - ARC_TOLERANCE_PX / r).acos()
    } else {
        std::f32::consts::FRAC_PI_4
    }
    .clamp(std::f32::consts::PI / 64.0, std::f32::consts::FRAC_PI_4);
    let steps = ((sweep.abs() / max_step).ceil() as usize).max(1);
    let step = sweep / steps as f32;
    let a0 = from.y.atan2(from.x);
    for k in 0..=steps {
        let (s, c) = (a0 + step * k as f32).sin_cos();
        f(Vec2::new(c, s));
    }
}

/// The join at a point between segments with left normals `n0` (incoming) and `n1`
/// (outgoing): `(outer side, arc start direction, sweep)`, or `None` for a straight
/// continuation. The outer side is `+1.0` (left) for a right turn or an exact reversal, `-1.0`
/// (right) for a left turn; the arc turns around the point through the incoming direction.
fn join(n0: Vec2, n1: Vec2) -> Option<(f32, Vec2, f32)> {
    let cross = n0.perp_dot(n1);
    let angle = cross.abs().atan2(n0.dot(n1));
    if angle < MIN_JOIN_RAD {
        return None;
    }
    if cross > 0.0 {
        // Left turn: outer side is the right one, from -n0 counter-clockwise to -n1.
        Some((-1.0, -n0, angle))
    } else {
        Some((1.0, n0, -angle))
    }
}

/// Reusable tessellator of screen-space strokes into anti-aliased triangles (see the module
/// docs for the geometry and how to blend it).
#[derive(Debug, Default)]
pub struct StrokeTessellator {
    pts: Vec<Pt>,
}

impl StrokeTessellator {
    /// An empty tessellator; its buffer grows on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Tessellates all strokes of `strokes`; the stroke id of each is its index in
    /// `strokes.strokes`.
    pub fn tessellate_all<S: StrokeSink + ?Sized>(
        &mut self,
        strokes: &ScreenStrokes,
        style: &StrokeStyle,
        sink: &mut S,
    ) {
        for (i, s) in strokes.strokes.iter().enumerate() {
            self.tessellate(strokes.stroke_points(i), s.closed, i as u32, style, sink);
        }
    }

    /// Tessellates one polyline (points in pixels, widths per point) into `sink`.
    ///
    /// Never panics and never emits NaN or zero-area triangles: non-finite points are dropped,
    /// coincident points merged, widths floored at [`StrokeStyle::min_width_px`] (and a tiny
    /// internal minimum). A single point becomes a dot. Nothing is emitted for an empty input.
    pub fn tessellate<S: StrokeSink + ?Sized>(
        &mut self,
        points: &[ScreenPoint],
        closed: bool,
        stroke_id: u32,
        style: &StrokeStyle,
        sink: &mut S,
    ) {
        let closed = prepare(
            points.iter().map(|p| (p.pos, p.depth, p.width)),
            closed,
            style,
            &mut self.pts,
        );
        let aa = if style.aa_px.is_finite() {
            style.aa_px.clamp(0.0, 64.0)
        } else {
            0.5
        };
        let color = style
            .color
            .to_array()
            .map(|c| if c.is_finite() { c } else { 0.0 });
        let pts = &self.pts;
        let n = pts.len();
        // Each segment is a quad around it, extended by each end's radius (half width plus the
        // fringe): with `along` and `len` the coverage is that of the capsule around the
        // segment, so the quads of consecutive segments make round joins and caps where they
        // overlap (max blending counts the overlap once), without wedges.
        let mut segment = |a: &Pt, b: &Pt| {
            let d = b.pos - a.pos;
            let len = d.length();
            let (dir, nrm) = if len > 0.0 && len.is_finite() {
                let dir = d / len;
                (dir, Vec2::new(-dir.y, dir.x))
            } else {
                (Vec2::X, Vec2::Y)
            };
            let len = if len.is_finite() { len } else { 0.0 };
            let (ra, rb) = (a.half + aa, b.half + aa);
            let vert = |sink: &mut S, p: &Pt, r: f32, along: f32, side: f32| {
                let end = if along < 0.0 { -r } else { r };
                sink.vertex(StrokeVertex {
                    pos: p.pos + dir * end + nrm * (side * r),
                    depth: p.depth,
                    dist: side * r,
                    half_width: p.half,
                    color,
                    stroke_id,
                    center: p.pos,
                    along,
                    len,
                })
            };
            let la = vert(sink, a, ra, -ra, 1.0);
            let ra_ = vert(sink, a, ra, -ra, -1.0);
            let lb = vert(sink, b, rb, len + rb, 1.0);
            let rb_ = vert(sink, b, rb, len + rb, -1.0);
            sink.triangle(la, ra_, rb_);
            sink.triangle(la, rb_, lb);
        };
        match n {
            0 => {}
            // A dot: the capsule of a zero-length segment is a disc.
            1 => segment(&pts[0], &pts[0]),
            _ => {
                let segs = if closed { n } else { n - 1 };
                for i in 0..segs {
                    segment(&pts[i], &pts[(i + 1) % n]);
                }
            }
        }
    }
}

/// The filled outline of a variable-width stroke, as closed rings for an SVG path (fill with
/// `fill-rule="nonzero"`), appended to `out` (which is cleared first).
///
/// Uses the same clean-up, taper, width floor and arcs as [`StrokeTessellator`] (without the
/// anti-aliasing fringe), so vector and raster strokes agree. An open stroke gives one ring: the
/// left side forward, the end cap, the right side backwards, the start cap. A closed stroke gives
/// two rings (left side forward, right side backwards). A single point gives a circle. `widths`
/// pairs with `points`; missing widths count as 0.
pub fn stroke_outline(
    points: &[Vec2],
    widths: &[f32],
    closed: bool,
    style: &StrokeStyle,
    out: &mut Vec<Vec<Vec2>>,
) {
    out.clear();
    let mut pts = Vec::with_capacity(points.len());
    let closed = prepare(
        points
            .iter()
            .enumerate()
            .map(|(i, &p)| (p, 0.0, widths.get(i).copied().unwrap_or(0.0))),
        closed,
        style,
        &mut pts,
    );
    let n = pts.len();
    if n == 0 {
        return;
    }
    if n == 1 {
        let p = pts[0];
        let mut ring = Vec::new();
        arc(Vec2::X, std::f32::consts::TAU, p.half, |d| {
            ring.push(p.pos + d * p.half)
        });
        ring.pop();
        out.push(ring);
        return;
    }
    let normal = |i: usize| left_normal(pts[i % n].pos, pts[(i + 1) % n].pos);
    // One side (`side` = +1 left, -1 right) walked forward, with round joins where it is the
    // outer side; the right side is reversed afterwards.
    let side_points = |side: f32, ring: &mut Vec<Vec2>| {
        let segs = if closed { n } else { n - 1 };
        for i in 0..segs {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            let nrm = normal(i) * side;
            ring.push(a.pos + nrm * a.half);
            ring.push(b.pos + nrm * b.half);
            if closed || i + 1 < segs {
                let (n0, n1) = (normal(i), normal(i + 1));
                if let Some((outer, from, sweep)) = join(n0, n1)
                    && outer == side
                {
                    arc(from, sweep, b.half, |d| ring.push(b.pos + d * b.half));
                }
            }
        }
    };
    if closed {
        let mut left = Vec::new();
        side_points(1.0, &mut left);
        let mut right = Vec::new();
        side_points(-1.0, &mut right);
        right.reverse();
        out.push(left);
        out.push(right);
        return;
    }
    let mut ring = Vec::new();
    side_points(1.0, &mut ring);
    let (l, nl) = (pts[n - 1], normal(n - 2));
    arc(nl, -std::f32::consts::PI, l.half, |d| {
        ring.push(l.pos + d * l.half)
    });
    let mut right = Vec::new();
    side_points(-1.0, &mut right);
    ring.extend(right.iter().rev());
    let (f, n0) = (pts[0], normal(0));
    arc(-n0, -std::f32::consts::PI, f.half, |d| {
        ring.push(f.pos + d * f.half)
    });
    out.push(ring);
}

#[cfg(test)]
mod blend_tests {
    use super::*;

    fn line(widths: &[f32], closed: bool) -> ScreenStrokes {
        let mut s = ScreenStrokes::default();
        let n = widths.len();
        for (k, &width) in widths.iter().enumerate() {
            let pos = if closed {
                let a = k as f32 / n as f32 * std::f32::consts::TAU;
                Vec2::new(a.cos(), a.sin()) * (n as f32 / std::f32::consts::TAU)
            } else {
                Vec2::new(k as f32, 0.0)
            };
            s.points.push(ScreenPoint {
                pos,
                depth: 0.5,
                width,
                source: k as u32,
            });
        }
        s.strokes.push(ScreenStroke {
            start: 0,
            len: n as u32,
            closed,
            stroke: 0,
        });
        s
    }

    #[test]
    fn a_width_step_becomes_a_ramp() {
        let widths: Vec<f32> = (0..21).map(|k| if k < 10 { 1.0 } else { 4.0 }).collect();
        let mut s = line(&widths, false);
        blend_widths(&mut s, 4.0);
        let w: Vec<f32> = s.points.iter().map(|p| p.width).collect();
        // Unchanged far from the step, monotone across it, and no jump above the step over the
        // window (3 px of width over 4 px of length, plus the one-pixel sampling).
        assert_eq!(w[0], 1.0);
        assert_eq!(w[20], 4.0);
        for k in 1..w.len() {
            assert!(w[k] >= w[k - 1] - 1e-6, "{w:?}");
            assert!(w[k] - w[k - 1] <= 0.8, "{w:?}");
        }
        assert!(w.iter().all(|&x| (1.0..=4.0).contains(&x)));
        // More than two points now lie strictly between the tones: a ramp, not a step.
        assert!(
            w.iter().filter(|&&x| x > 1.01 && x < 3.99).count() >= 3,
            "{w:?}"
        );
        // Off: unchanged.
        let mut s = line(&widths, false);
        blend_widths(&mut s, 0.0);
        assert!(s.points.iter().zip(&widths).all(|(p, w)| p.width == *w));
    }

    #[test]
    fn constant_widths_and_loops_stay_exact() {
        for closed in [false, true] {
            let mut s = line(&[2.5; 40], closed);
            blend_widths(&mut s, 6.0);
            assert!(
                s.points.iter().all(|p| (p.width - 2.5).abs() < 1e-5),
                "{closed}"
            );
        }
        // A loop with one thick half: the ramp wraps around the join (point 0).
        let widths: Vec<f32> = (0..40).map(|k| if k < 20 { 1.0 } else { 3.0 }).collect();
        let mut s = line(&widths, true);
        blend_widths(&mut s, 4.0);
        let (first, last) = (s.points[0].width, s.points[39].width);
        assert!(first > 1.0 && last < 3.0, "{first} {last}");
        // Degenerate strokes are left alone.
        let mut s = line(&[1.0], false);
        blend_widths(&mut s, 4.0);
        assert_eq!(s.points[0].width, 1.0);
    }
}
