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
//! 2. **Field.** With [`BandField::Vertex`] the scalars are the caller's per-vertex values,
//!    interpolated linearly (what the raster's per-vertex evaluation shows). With
//!    [`BandField::Pixel`] they are evaluated as the shader does at every point: the vertex
//!    normals interpolated barycentrically (in 3D, i.e. perspective-correct) and normalized,
//!    `v` toward the eye, `L·n` and the specular dot. That field is not linear over a
//!    triangle (on a scanned mesh the highlight is mostly small speckles whose peaks lie inside
//!    triangles), so each visible part is refined first: an edge is halved where a band edge
//!    may cross it (a threshold lies within the field's range at its ends and midpoint,
//!    widened by twice the midpoint's deviation from linear), that deviation exceeds
//!    [`BandOptions::refine_tolerance`], and it projects longer than
//!    [`BandOptions::refine_px`]. A part with one, two or three halved edges is split into
//!    two, three or four; a whole triangle with no halved edge whose centroid shows such a
//!    deviation is split at its centroid (a highlight inside one big triangle). The decision
//!    for an edge depends only on its two end vertices, so neighbours halve shared edges alike
//!    and the refined parts stay conforming.
//! 3. **Banding.** Each (refined) part is clipped at every threshold of the diffuse field,
//!    giving at most one convex piece per band; each piece is then clipped at the highlight
//!    threshold, the part above going to the highlight band (per pixel, only where `L·n > 0`
//!    unless the specular model is [`SpecularModel::Paper`], as the shader gates it). A cut
//!    crosses a polygon edge where the interpolated scalars reach the threshold
//!    ([`BandField::Vertex`]) or where the exact field does ([`BandField::Pixel`], found by
//!    regula falsi along the edge, to about `1e-6` of its length).
//! 4. **Merging.** Pieces are projected, oriented counter-clockwise on screen and grouped by
//!    (band, material). Within a group, pairs of opposite directed edges (the edge two
//!    neighbouring pieces share) cancel; the remaining edges form closed rings, walked into
//!    polygons. Fill them with `fill-rule="nonzero"`: the winding number of the rings is the
//!    number of pieces covering a point, so the fill is exactly the union of the pieces (holes
//!    come out as rings of opposite orientation).
//!
//! Midpoints, refinement decisions and iso-points on an edge are computed from its end
//! vertices in a fixed order, so neighbouring triangles produce bit-identical shared points
//! and their edges cancel. Where they do not (a vertex split by a seam, a triangle subdivided
//! for visibility next to an undivided one), both edges stay: the rings are still closed and
//! the nonzero fill is still the union, only with more rings.
//!
//! # Error of the approximation
//!
//! Clipping is exact for [`BandField::Vertex`]'s interpolated field. For
//! [`BandField::Pixel`], band edges cross every polygon edge at the exact field's root; between
//! crossings they are straight chords across parts that the refinement keeps below
//! `refine_px` (1 px) near band edges wherever the field strays from linear by more than
//! `refine_tolerance`, so the error is the chords' sagitta plus, for a part whose field is
//! within the tolerance of linear, a shift of the band edge of at most about
//! `refine_tolerance / |∇field|`. Against a CPU per-pixel reference of the shader at 512 px
//! (`tests/bands_pixel.rs`) every band, the highlight included, is within 0.15% on a coarse
//! sphere and 0.35% on the Stanford bunny, the size of pixel quantization along the band
//! edges; the per-vertex field was off by up to 34% and 19% (highlight).
//!
//! Occlusion is exact except along occlusion boundaries, where the error is confined to parts
//! smaller than `subdiv_px` (default 2 px) straddling the boundary: at most about `subdiv_px`
//! times the length of the occlusion boundary, in square pixels. An occluder or hole smaller
//! than a triangle that none of the four rays sees is missed. Triangles never overlap in the
//! output except where the mesh overlaps itself in projection at equal visibility (e.g.
//! coplanar duplicates). A highlight or band that no edge midpoint or centroid sample shows
//! (a peak narrower than the sampling inside a triangle) can be missed.

use crate::par::prelude::*;
use glam::{Vec2, Vec3};

use crate::bvh::Bvh;
use crate::illum::{SpecularModel, specular_dot};
use crate::lines::Viewpoint;
use crate::mesh::Mesh;
use crate::visibility::{RayCaster, VisibilityError, scene_diagonal};

/// The most thresholds [`band_polygons`] accepts (bounds the clipped polygon size).
pub const MAX_THRESHOLDS: usize = 8;
/// Largest vertex count of a clipped piece (3 + one per cut, with room to spare).
const MAX_POLY: usize = 16;
/// Deepest field refinement [`BandOptions::max_refine_depth`] may ask for.
const MAX_REFINE_DEPTH: u32 = 20;

/// How the band scalars vary over a triangle: which shading the polygons reproduce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BandField<'a> {
    /// Per-vertex scalars, interpolated linearly across each triangle: what the raster's
    /// per-vertex evaluation (`--evaluate vertex`, the paper's vertex colour `C_i`) shows.
    Vertex {
        /// Per mesh vertex, the diffuse scalar (typically `L·n` with the vertex normal).
        diffuse: &'a [f32],
        /// Optional highlight: per mesh vertex scalar (e.g. the Phong `R·v`) and its threshold.
        /// Where the interpolated scalar is at least the threshold, the region belongs to the
        /// highlight band, whatever its diffuse band.
        highlight: Option<(&'a [f32], f32)>,
    },
    /// Per pixel, as the raster's default evaluation (`--evaluate pixel`) computes it: at each
    /// point of a triangle the vertex normals are interpolated barycentrically and normalized
    /// (`n`), `v` is the unit vector to the eye of the [`Viewpoint`] passed to
    /// [`band_polygons`], the diffuse scalar is `L·n` and the highlight scalar
    /// [`specular_dot`]. The highlight band is where that scalar is at least the threshold and,
    /// except for [`SpecularModel::Paper`], `L·n > 0` (as the shader gates it).
    Pixel {
        /// Per mesh vertex, its normal (need not be unit length; the interpolated normal is
        /// normalized at every point).
        normals: &'a [Vec3],
        /// Unit direction toward the light, in the mesh's space (normalized here).
        light: Vec3,
        /// Optional highlight: the specular dot product and its threshold.
        highlight: Option<(SpecularModel, f32)>,
    },
}

impl BandField<'_> {
    /// Whether a highlight band is defined.
    pub fn has_highlight(&self) -> bool {
        match self {
            BandField::Vertex { highlight, .. } => highlight.is_some(),
            BandField::Pixel { highlight, .. } => highlight.is_some(),
        }
    }

    /// The highlight threshold, if any.
    pub fn highlight_threshold(&self) -> Option<f32> {
        match *self {
            BandField::Vertex { highlight, .. } => highlight.map(|(_, t)| t),
            BandField::Pixel { highlight, .. } => highlight.map(|(_, t)| t),
        }
    }
}

/// The scalar fields and thresholds that define the bands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandSpec<'a> {
    /// The diffuse and highlight scalars and how they vary inside a triangle.
    pub field: BandField<'a>,
    /// Ascending thresholds on the diffuse scalar (at most [`MAX_THRESHOLDS`]). Band `i` is
    /// where `thresholds[i-1] <= s < thresholds[i]` (with `-inf` and `+inf` at the ends), so
    /// there are `thresholds.len() + 1` diffuse bands; with one threshold, band 0 is the shadow
    /// and band 1 the lit region. The highlight, when [`BandSpec::field`] has one, is band
    /// `thresholds.len() + 1`.
    pub thresholds: &'a [f32],
}

impl BandSpec<'_> {
    /// Number of bands: `thresholds.len() + 1`, plus one with a highlight.
    pub fn band_count(&self) -> usize {
        self.thresholds.len() + 1 + usize::from(self.field.has_highlight())
    }
}

/// Options of [`band_polygons`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct BandOptions {
    /// Triangles whose visibility samples disagree are subdivided until a part projects smaller
    /// than this many pixels (its longest edge). Default: `2.0`.
    pub subdiv_px: f32,
    /// Deepest visibility subdivision (each level splits a part into 4). Default: `6`.
    pub max_depth: u32,
    /// Ray offset as a fraction of the scene diagonal (as
    /// [`crate::visibility::VisibilityOptions::ray_epsilon`]). Default: `1e-5`.
    pub ray_epsilon: f32,
    /// [`BandField::Pixel`] only: an edge near an iso-line is halved while it projects longer
    /// than this many pixels and the linear interpolation of the field along it is off by more
    /// than [`BandOptions::refine_tolerance`] (see the module docs). Default: `1.0`.
    pub refine_px: f32,
    /// [`BandField::Pixel`] only: the largest deviation of the exact field from its linear
    /// interpolation (in units of the dot products, at edge midpoints and triangle centroids)
    /// that is left unrefined. Default: `1e-4`.
    pub refine_tolerance: f32,
    /// [`BandField::Pixel`] only: deepest field refinement of one (visible part of a)
    /// triangle, at most 20. Default: `16`.
    pub max_refine_depth: u32,
}

impl Default for BandOptions {
    fn default() -> Self {
        Self {
            subdiv_px: 2.0,
            max_depth: 6,
            ray_epsilon: 1e-5,
            refine_px: 1.0,
            refine_tolerance: 1e-4,
            max_refine_depth: 16,
        }
    }
}

/// Why bands could not be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BandError {
    /// A per-vertex slice does not have one value per mesh vertex.
    #[error("{name} has {len} values for {vertices} mesh vertices (pass one per vertex)")]
    ScalarCount {
        /// Which slice (`diffuse`, `highlight` or `normals`).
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
    /// The light direction of [`BandField::Pixel`] is zero or not finite.
    #[error("light direction {0} must be finite and non-zero (e.g. [0, 0, 1])")]
    Light(String),
    /// The options or viewpoint are invalid.
    #[error(transparent)]
    View(#[from] VisibilityError),
}

/// The merged polygons of one band and material.
#[derive(Clone, Debug, PartialEq)]
pub struct BandGroup {
    /// Band index (see [`BandSpec::thresholds`]).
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

/// A polygon vertex during clipping: position, interpolated normal (not normalized; zero for
/// [`BandField::Vertex`]) and the two scalars (diffuse, highlight).
#[derive(Clone, Copy, Debug, PartialEq)]
struct V {
    p: Vec3,
    n: Vec3,
    s: [f32; 2],
}

impl V {
    const ZERO: V = V {
        p: Vec3::ZERO,
        n: Vec3::ZERO,
        s: [0.0; 2],
    };
}

/// A small convex polygon.
#[derive(Clone, Copy, Debug)]
struct Poly {
    v: [V; MAX_POLY],
    n: usize,
}

impl Poly {
    const EMPTY: Poly = Poly {
        v: [V::ZERO; MAX_POLY],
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

/// The exact per-pixel field of [`BandField::Pixel`], as the shader evaluates it.
#[derive(Clone, Copy, Debug)]
struct PixelField {
    /// Unit direction toward the light.
    light: Vec3,
    specular: Option<SpecularModel>,
    view: Viewpoint,
    /// Unit direction toward the eye (orthographic; the fallback for a point at the eye).
    to_eye: Vec3,
}

impl PixelField {
    /// The diffuse and highlight scalars at `p` with the interpolated normal `n`.
    fn eval(&self, p: Vec3, n: Vec3) -> [f32; 2] {
        let v = match self.view {
            Viewpoint::Perspective { eye } => (eye - p).try_normalize().unwrap_or(self.to_eye),
            Viewpoint::Orthographic { .. } => self.to_eye,
        };
        // A zero interpolated normal (opposite vertex normals) has no direction; the shader
        // then uses the view axis, which `v` approximates.
        let n = n.try_normalize().unwrap_or(v);
        let h = self
            .specular
            .map_or(0.0, |m| specular_dot(m, n, self.light, v));
        [self.light.dot(n), h]
    }
}

/// How the field is evaluated between vertices.
#[derive(Clone, Copy, Debug)]
enum Eval {
    /// Linear interpolation of the scalars ([`BandField::Vertex`]).
    Linear,
    /// Exact evaluation from the interpolated normal ([`BandField::Pixel`]).
    Pixel(PixelField),
}

impl Eval {
    /// The point at `t` from `a` toward `b`, with its field interpolated or evaluated.
    fn lerp(&self, a: &V, b: &V, t: f32) -> V {
        let p = a.p + (b.p - a.p) * t;
        match self {
            Eval::Linear => V {
                p,
                n: Vec3::ZERO,
                s: [
                    a.s[0] + (b.s[0] - a.s[0]) * t,
                    a.s[1] + (b.s[1] - a.s[1]) * t,
                ],
            },
            Eval::Pixel(f) => {
                let n = a.n + (b.n - a.n) * t;
                V {
                    p,
                    n,
                    s: f.eval(p, n),
                }
            }
        }
    }

    /// The midpoint of `a` and `b`, computed in a fixed vertex order so that both triangles
    /// sharing the edge (and sibling parts) get a bit-identical point.
    fn mid(&self, a: &V, b: &V) -> V {
        if before(a, b) {
            self.lerp(a, b, 0.5)
        } else {
            self.lerp(b, a, 0.5)
        }
    }
}

/// A total order on vertices so that an edge's iso-point (or midpoint) is computed the same
/// way from both sides.
fn before(a: &V, b: &V) -> bool {
    let ka = [a.p.x, a.p.y, a.p.z, a.n.x, a.n.y, a.n.z, a.s[0], a.s[1]];
    let kb = [b.p.x, b.p.y, b.p.z, b.n.x, b.n.y, b.n.z, b.s[0], b.s[1]];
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
///
/// An edge's crossing is found from its end vertices in a fixed order: by linear
/// interpolation of the scalars ([`Eval::Linear`]) or as the root of the exact field along the
/// edge ([`Eval::Pixel`]; the field is evaluated at interpolated positions and normals, which
/// is exact anywhere inside the triangle, including along earlier cuts).
fn split(poly: &Poly, eval: &Eval, k: usize, level: f32) -> (Poly, Poly) {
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
            let x = crossing(&p, &q, eval, k, level);
            lo.push(x);
            hi.push(x);
        }
    }
    (lo, hi)
}

/// The point where `s[k]` crosses `level` between `p` and `q` (on opposite sides of it).
fn crossing(p: &V, q: &V, eval: &Eval, k: usize, level: f32) -> V {
    let (mut t0, mut f0, mut t1, mut f1) = (0.0f32, p.s[k] - level, 1.0f32, q.s[k] - level);
    let mut t = x_t(t0, t1, f0, f1);
    let mut x = eval.lerp(p, q, t);
    if let Eval::Linear = eval {
        return x;
    }
    // Regula falsi with the Illinois modification: the field is smooth and nearly linear
    // along an edge, so a few steps reach f32 precision.
    let mut side = 0i8;
    for _ in 0..8 {
        let g = x.s[k] - level;
        if g.abs() <= 1e-7 {
            break;
        }
        if (g < 0.0) == (f0 < 0.0) {
            (t0, f0) = (t, g);
            if side == -1 {
                f1 *= 0.5;
            }
            side = -1;
        } else {
            (t1, f1) = (t, g);
            if side == 1 {
                f0 *= 0.5;
            }
            side = 1;
        }
        if t1 - t0 <= 1e-6 {
            break;
        }
        t = x_t(t0, t1, f0, f1);
        x = eval.lerp(p, q, t);
    }
    x
}

/// The secant estimate of the root of a function that is `f0` at `t0` and `f1` at `t1`.
fn x_t(t0: f32, t1: f32, f0: f32, f1: f32) -> f32 {
    let d = f1 - f0;
    let u = if d != 0.0 { -f0 / d } else { 0.5 };
    t0 + (t1 - t0) * u.clamp(0.0, 1.0)
}

/// The levels the band edges lie on, per field.
#[derive(Clone, Copy, Debug)]
struct Levels {
    /// Diffuse thresholds.
    diffuse: [f32; MAX_THRESHOLDS],
    count: usize,
    /// Highlight threshold and whether it is gated by `L·n > 0` (the diffuse level 0).
    highlight: Option<(f32, bool)>,
}

impl Levels {
    /// Whether a band edge may cross a part whose field samples are `samples`, given `exact`
    /// (the field at a further point) and `linear` (its linear interpolation from the
    /// samples), with `tol` the deviation left unrefined.
    ///
    /// The deviation `e = |exact - linear|` estimates how far the field strays from linear
    /// inside the part (for a quadratic field at most `4/3 e` inside a triangle whose edge
    /// midpoints deviate by `e`), so the samples' range widened by `2 e` bounds the field; a
    /// level in that range may cross. Parts whose field is linear to `tol` are clipped as
    /// they are.
    fn may_cross(&self, samples: &[[f32; 2]], exact: [f32; 2], linear: [f32; 2], tol: f32) -> bool {
        let window = |k: usize| {
            let e = (exact[k] - linear[k]).abs();
            let (lo, hi) = samples.iter().fold((exact[k], exact[k]), |(lo, hi), s| {
                (lo.min(s[k]), hi.max(s[k]))
            });
            (e, lo - 2.0 * e - tol, hi + 2.0 * e + tol)
        };
        let (e0, lo0, hi0) = window(0);
        let in0 = |t: f32| lo0 <= t && t <= hi0;
        if e0 > tol && self.diffuse[..self.count].iter().any(|&t| in0(t)) {
            return true;
        }
        let Some((level, gated)) = self.highlight else {
            return false;
        };
        let (e1, lo1, hi1) = window(1);
        if e1 > tol && lo1 <= level && level <= hi1 {
            return true;
        }
        // The highlight's edge on the terminator `L·n = 0`, where a highlight may reach it.
        gated && hi1 >= level && e0 > tol && in0(0.0)
    }
}

/// Field refinement settings (see [`BandOptions`]).
#[derive(Clone, Copy, Debug)]
struct Refine {
    px: f32,
    tol: f32,
    max_depth: u32,
}

/// A part during subdivision, with its depth.
type Part = ([V; 3], u32);

/// Splits the triangle `tri` where the exact field strays from linear near a band edge (see
/// the module docs) and calls `out` with the final parts, whose corners carry exact values.
///
/// Whether an edge is halved depends only on its two end vertices (taken in a fixed order), so
/// neighbouring triangles halve a shared edge alike and their parts meet without T-junctions:
/// a part with one, two or three halved edges is split into two, three or four.
#[allow(clippy::too_many_arguments)]
fn refine(
    tri: [V; 3],
    eval: &Eval,
    levels: &Levels,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    r: &Refine,
    stack: &mut Vec<Part>,
    out: &mut impl FnMut(&[V; 3]),
) {
    let avg2 = |a: &V, b: &V| [0.5 * (a.s[0] + b.s[0]), 0.5 * (a.s[1] + b.s[1])];
    let long = |a: &V, b: &V| match (project(a.p), project(b.p)) {
        (Some(p), Some(q)) => p.truncate().distance(q.truncate()) > r.px,
        _ => false,
    };
    stack.clear();
    stack.push((tri, 0));
    while let Some((t, depth)) = stack.pop() {
        if depth >= r.max_depth {
            out(&t);
            continue;
        }
        let mut mids = [V::ZERO; 3];
        let mut halve = [false; 3];
        for i in 0..3 {
            let (a, b) = (&t[i], &t[(i + 1) % 3]);
            // Decide from the ordered pair, so both sides of a shared edge agree bit for bit.
            let (a, b) = if before(a, b) { (a, b) } else { (b, a) };
            let m = eval.lerp(a, b, 0.5);
            mids[i] = m;
            halve[i] = levels.may_cross(&[a.s, b.s], m.s, avg2(a, b), r.tol) && long(a, b);
        }
        let d = depth + 1;
        match halve {
            [false, false, false] => {
                // No edge is halved; a band edge may still bend inside (a small highlight in a
                // big triangle): split at the centroid, which leaves the edges alone. Only the
                // whole triangle is tested: its parts keep its long edges, so testing them again
                // could split at centroids without end.
                let [a, b, c] = t;
                let g = match eval {
                    Eval::Pixel(f) if depth == 0 => {
                        let p = (a.p + b.p + c.p) / 3.0;
                        let n = (a.n + b.n + c.n) / 3.0;
                        V {
                            p,
                            n,
                            s: f.eval(p, n),
                        }
                    }
                    _ => {
                        out(&t);
                        continue;
                    }
                };
                let lin = [
                    (a.s[0] + b.s[0] + c.s[0]) / 3.0,
                    (a.s[1] + b.s[1] + c.s[1]) / 3.0,
                ];
                if levels.may_cross(&[a.s, b.s, c.s], g.s, lin, r.tol)
                    && (long(&a, &b) || long(&b, &c) || long(&c, &a))
                {
                    stack.push(([a, b, g], d));
                    stack.push(([b, c, g], d));
                    stack.push(([c, a, g], d));
                } else {
                    out(&t);
                }
            }
            [true, true, true] => {
                let [a, b, c] = t;
                let [ab, bc, ca] = mids;
                stack.push(([a, ab, ca], d));
                stack.push(([ab, b, bc], d));
                stack.push(([ca, bc, c], d));
                stack.push(([ab, bc, ca], d));
            }
            _ => {
                let count = halve.iter().filter(|&&h| h).count();
                if count == 1 {
                    // Edge i = (x, y) is halved at m; z is opposite.
                    let i = halve.iter().position(|&h| h).unwrap_or(0);
                    let (x, y, z, m) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3], mids[i]);
                    stack.push(([x, m, z], d));
                    stack.push(([m, y, z], d));
                } else {
                    // Edge i = (x, y) is kept; (y, z) and (z, x) are halved at m1 and m2.
                    let i = halve.iter().position(|&h| !h).unwrap_or(0);
                    let (x, y, z) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
                    let (m1, m2) = (mids[(i + 1) % 3], mids[(i + 2) % 3]);
                    stack.push(([m1, z, m2], d));
                    // The quad x, y, m1, m2 along its shorter diagonal.
                    if x.p.distance_squared(m1.p) <= y.p.distance_squared(m2.p) {
                        stack.push(([x, y, m1], d));
                        stack.push(([x, m1, m2], d));
                    } else {
                        stack.push(([x, y, m2], d));
                        stack.push(([y, m1, m2], d));
                    }
                }
            }
        }
    }
}

/// A projected piece of one band.
#[derive(Clone, Copy, Debug)]
struct Piece {
    group: u64,
    n: usize,
    pts: [Vec2; MAX_POLY],
}

/// Per-thread state of [`band_polygons`]: the pieces found and reusable stacks.
#[derive(Default)]
struct Acc {
    pieces: Vec<Piece>,
    visibility: Vec<Part>,
    refine: Vec<Part>,
}

/// Computes the visible band polygons of `mesh` (see the module docs), grouped by band then
/// material, in that order.
///
/// `bvh` is [`Bvh::build`] of `mesh`; `project` maps a point to `(x px, y px, depth)` or `None`
/// (pieces with a corner that does not project are dropped); `view` decides facing and the
/// rays, and is the eye of [`BandField::Pixel`]. Runs in parallel over triangles, then over
/// groups.
///
/// In steps (the module docs give the method): check the thresholds (`check_thresholds`), set
/// up the rays (`ray_offset`), evaluate the field at the vertices (`vertex_field`), gather the
/// band levels (`band_levels`) and the subdivision settings (`Subdivision`), cut every
/// front-facing triangle into projected band pieces (`band_pieces`), and merge the pieces of
/// each band and material into rings (`merge_groups`).
///
/// # Errors
/// [`BandError::ScalarCount`] when a per-vertex slice does not have one value per vertex,
/// [`BandError::Thresholds`] for bad thresholds, [`BandError::Light`] for a bad light
/// direction, [`BandError::View`] for an invalid viewpoint.
pub fn band_polygons(
    mesh: &Mesh,
    bvh: &Bvh,
    spec: &BandSpec<'_>,
    project: impl Fn(Vec3) -> Option<Vec3> + Sync,
    view: &Viewpoint,
    opts: &BandOptions,
) -> Result<Vec<BandGroup>, BandError> {
    check_thresholds(spec)?;
    let caster = RayCaster::new(bvh, view, ray_offset(mesh, opts), false)?;
    let (eval, corner) = vertex_field(mesh, spec, view)?;
    let levels = band_levels(spec);
    let sub = Subdivision::new(opts);
    let pieces = band_pieces(mesh, &caster, &eval, &corner, &levels, &sub, &project, view);
    Ok(merge_groups(pieces))
}

/// Refuses more than [`MAX_THRESHOLDS`] diffuse thresholds, non-finite ones (the highlight's
/// included) and decreasing ones: the clipping below cuts a part at each threshold in turn,
/// which needs them in order, and bounds the polygon size by their count.
fn check_thresholds(spec: &BandSpec<'_>) -> Result<(), BandError> {
    let th = spec.thresholds;
    let hl_level = spec.field.highlight_threshold();
    if th.len() > MAX_THRESHOLDS
        || th.iter().chain(hl_level.iter()).any(|t| !t.is_finite())
        || th.windows(2).any(|w| w[0] > w[1])
    {
        return Err(BandError::Thresholds(format!("{th:?}")));
    }
    Ok(())
}

/// The offset of the visibility rays from the surface: [`BandOptions::ray_epsilon`] (0 when
/// negative or not finite) times the scene diagonal, so that it scales with the model and a
/// ray does not hit the surface it starts on.
fn ray_offset(mesh: &Mesh, opts: &BandOptions) -> f32 {
    let eps = if opts.ray_epsilon.is_finite() {
        opts.ray_epsilon.max(0.0)
    } else {
        0.0
    };
    eps * scene_diagonal(&mesh.positions)
}

/// How the field is evaluated between vertices, and per vertex the normal carried into
/// interpolation (zero for [`BandField::Vertex`]) and the two scalars (diffuse, highlight) at
/// the vertex: the caller's values, or the shader's evaluation from the vertex normal.
///
/// # Errors
/// [`BandError::ScalarCount`] when a slice does not have one value per vertex,
/// [`BandError::Light`] for a zero or non-finite light direction.
#[allow(clippy::type_complexity)]
fn vertex_field(
    mesh: &Mesh,
    spec: &BandSpec<'_>,
    view: &Viewpoint,
) -> Result<(Eval, Vec<(Vec3, [f32; 2])>), BandError> {
    let nv = mesh.positions.len();
    let count = |name: &'static str, len: usize| {
        if len == nv {
            Ok(())
        } else {
            Err(BandError::ScalarCount {
                name,
                len,
                vertices: nv,
            })
        }
    };
    Ok(match spec.field {
        BandField::Vertex { diffuse, highlight } => {
            count("diffuse", diffuse.len())?;
            if let Some((h, _)) = highlight {
                count("highlight", h.len())?;
            }
            let h = highlight.map(|(h, _)| h);
            let corner = (0..nv)
                .into_par_iter()
                .map(|i| {
                    let hi = h.and_then(|h| h.get(i).copied()).unwrap_or(0.0);
                    (Vec3::ZERO, [diffuse.get(i).copied().unwrap_or(0.0), hi])
                })
                .collect();
            (Eval::Linear, corner)
        }
        BandField::Pixel {
            normals,
            light,
            highlight,
        } => {
            count("normals", normals.len())?;
            let light = light
                .try_normalize()
                .ok_or_else(|| BandError::Light(format!("{light:?}")))?;
            let to_eye = match *view {
                Viewpoint::Orthographic { dir_to_eye } => {
                    dir_to_eye.try_normalize().unwrap_or(Vec3::Z)
                }
                Viewpoint::Perspective { .. } => Vec3::Z,
            };
            let f = PixelField {
                light,
                specular: highlight.map(|(m, _)| m),
                view: *view,
                to_eye,
            };
            let corner = mesh
                .positions
                .par_iter()
                .zip(normals)
                .map(|(&p, &n)| (n, f.eval(p, n)))
                .collect();
            (Eval::Pixel(f), corner)
        }
    })
}

/// The levels band edges lie on: the diffuse thresholds and the highlight threshold, which
/// per pixel is gated by `L·n > 0` (as the shader gates it) unless the specular model is
/// [`SpecularModel::Paper`].
fn band_levels(spec: &BandSpec<'_>) -> Levels {
    let th = spec.thresholds;
    let gated = matches!(
        spec.field,
        BandField::Pixel {
            highlight: Some((m, _)),
            ..
        } if m != SpecularModel::Paper
    );
    let mut levels = Levels {
        diffuse: [0.0; MAX_THRESHOLDS],
        count: th.len(),
        highlight: spec.field.highlight_threshold().map(|t| (t, gated)),
    };
    levels.diffuse[..th.len()].copy_from_slice(th);
    levels
}

/// The subdivision settings of [`BandOptions`], with the documented defaults in place of
/// values that cannot work (zero or negative sizes and tolerances) and the depths capped.
struct Subdivision {
    /// Field refinement ([`BandField::Pixel`] only).
    refine: Refine,
    /// Parts straddling an occlusion boundary are split down to this projected size.
    subdiv_px: f32,
    /// ... or this depth.
    max_depth: u32,
}

impl Subdivision {
    fn new(opts: &BandOptions) -> Self {
        Self {
            refine: Refine {
                px: if opts.refine_px > 0.0 {
                    opts.refine_px
                } else {
                    1.0
                },
                tol: if opts.refine_tolerance >= 0.0 {
                    opts.refine_tolerance
                } else {
                    1e-4
                },
                max_depth: opts.max_refine_depth.min(MAX_REFINE_DEPTH),
            },
            subdiv_px: if opts.subdiv_px > 0.0 {
                opts.subdiv_px
            } else {
                2.0
            },
            max_depth: opts.max_depth.min(12),
        }
    }
}

/// Whether the triangle with corners `a`, `b`, `c` faces `view` (its geometric normal, from
/// the winding, toward the eye; a NaN or edge-on result counts as back-facing): only the
/// front faces of a closed surface are seen, so the others are skipped before any ray.
fn front_facing([a, b, c]: [Vec3; 3], view: &Viewpoint) -> bool {
    let n = (b - a).cross(c - a);
    let centroid = (a + b + c) / 3.0;
    let facing = match *view {
        Viewpoint::Perspective { eye } => n.dot(eye - centroid),
        Viewpoint::Orthographic { dir_to_eye } => n.dot(dir_to_eye),
    };
    !(facing.is_nan() || facing <= 0.0)
}

/// The projected band pieces of every front-facing triangle, in parallel: its visible parts
/// ([`visible_parts`]), refined where the exact field strays from linear ([`refine`], per
/// pixel only), each clipped at every diffuse threshold and then at the highlight
/// ([`band_piece`]).
#[allow(clippy::too_many_arguments)]
fn band_pieces(
    mesh: &Mesh,
    caster: &RayCaster<'_>,
    eval: &Eval,
    corner: &[(Vec3, [f32; 2])],
    levels: &Levels,
    sub: &Subdivision,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    view: &Viewpoint,
) -> Vec<Piece> {
    let th = &levels.diffuse[..levels.count];
    // The highlight level, whether it is gated, and its band (after the diffuse bands).
    let highlight = levels
        .highlight
        .map(|(t, gated)| (t, gated, (th.len() + 1) as u64));
    mesh.indices
        .par_iter()
        .enumerate()
        .with_min_len(256)
        .fold(Acc::default, |mut acc, (t, tri)| {
            let mut corners = [V::ZERO; 3];
            for (c, &i) in corners.iter_mut().zip(tri) {
                let i = i as usize;
                let (Some(&p), Some(&(n, s))) = (mesh.positions.get(i), corner.get(i)) else {
                    return acc;
                };
                *c = V { p, n, s };
            }
            if !front_facing(corners.map(|v| v.p), view) {
                return acc;
            }
            let material = mesh.material_ids.get(t).copied().unwrap_or(0);
            let skip = [t as u32];
            let Acc {
                pieces,
                visibility,
                refine: refine_stack,
            } = &mut acc;
            let mut clip = |tri: &[V; 3]| {
                let mut poly = Poly::EMPTY;
                for v in tri {
                    poly.push(*v);
                }
                let mut rest = poly;
                for (bi, &level) in th.iter().enumerate() {
                    let (lo, hi) = split(&rest, eval, 0, level);
                    band_piece(&lo, eval, bi as u64, highlight, material, project, pieces);
                    rest = hi;
                }
                band_piece(
                    &rest,
                    eval,
                    th.len() as u64,
                    highlight,
                    material,
                    project,
                    pieces,
                );
            };
            let mut emit = |tri: [V; 3]| match eval {
                Eval::Linear => clip(&tri),
                Eval::Pixel(_) => refine(
                    tri,
                    eval,
                    levels,
                    project,
                    &sub.refine,
                    refine_stack,
                    &mut clip,
                ),
            };
            visible_parts(
                caster,
                &skip,
                corners,
                eval,
                project,
                sub.subdiv_px,
                sub.max_depth,
                visibility,
                &mut emit,
            );
            acc
        })
        .map(|acc| acc.pieces)
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        })
}

/// Sorts the pieces by (band, material) and merges each group into rings ([`merge`]), the
/// groups in parallel.
fn merge_groups(mut pieces: Vec<Piece>) -> Vec<BandGroup> {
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
    ranges
        .into_par_iter()
        .map(|r| {
            let group = pieces[r.start].group;
            BandGroup {
                band: (group >> 32) as u32,
                material: group as u32,
                rings: merge(&pieces[r]),
            }
        })
        .collect()
}

/// Splits a diffuse-band piece at the highlight level and records the parts. `highlight` is
/// the level, whether it is gated by `L·n > 0` and the highlight band.
fn band_piece(
    poly: &Poly,
    eval: &Eval,
    band: u64,
    highlight: Option<(f32, bool, u64)>,
    material: u32,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    out: &mut Vec<Piece>,
) {
    if poly.n < 3 {
        return;
    }
    let Some((level, gated, hl_band)) = highlight else {
        record(poly, band, material, project, out);
        return;
    };
    let vs = poly.verts();
    if !vs.iter().any(|v| v.s[1] >= level) {
        record(poly, band, material, project, out);
        return;
    }
    let mut on = *poly;
    if gated && vs.iter().any(|v| v.s[0] <= 0.0) {
        // No highlight where the light is behind the surface (`L·n <= 0`).
        let (off, lit) = split(poly, eval, 0, 0.0);
        record(&off, band, material, project, out);
        on = lit;
    }
    let (lo, hi) = split(&on, eval, 1, level);
    record(&lo, band, material, project, out);
    record(&hi, hl_band, material, project, out);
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
#[allow(clippy::too_many_arguments)]
fn visible_parts(
    caster: &RayCaster<'_>,
    skip: &[u32],
    corners: [V; 3],
    eval: &Eval,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    subdiv_px: f32,
    max_depth: u32,
    stack: &mut Vec<Part>,
    emit: &mut impl FnMut([V; 3]),
) {
    stack.clear();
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
        let (ab, bc, ca) = (eval.mid(&a, &b), eval.mid(&b, &cc), eval.mid(&cc, &a));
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
    // Opposite directed edges cancel: sort the edges by their unordered end points and keep,
    // per edge, the net count in its dominant direction (a sort rather than a hash map: it
    // runs in parallel and streams through memory).
    let total: usize = pieces.iter().map(|p| p.n).sum();
    let mut undirected: Vec<(u64, u64, i32)> = Vec::with_capacity(total);
    for piece in pieces {
        let pts = &piece.pts[..piece.n];
        for i in 0..pts.len() {
            let (a, b) = (key(pts[i]), key(pts[(i + 1) % pts.len()]));
            match a.cmp(&b) {
                std::cmp::Ordering::Less => undirected.push((a, b, 1)),
                std::cmp::Ordering::Greater => undirected.push((b, a, -1)),
                std::cmp::Ordering::Equal => {}
            }
        }
    }
    undirected.par_sort_unstable_by_key(|&(a, b, _)| (a, b));
    let mut list: Vec<(u64, u64)> = Vec::new();
    let mut i = 0;
    while i < undirected.len() {
        let (a, b, _) = undirected[i];
        let mut net = 0i32;
        while i < undirected.len() && (undirected[i].0, undirected[i].1) == (a, b) {
            net += undirected[i].2;
            i += 1;
        }
        let e = if net > 0 { (a, b) } else { (b, a) };
        for _ in 0..net.unsigned_abs() {
            list.push(e);
        }
    }
    list.par_sort_unstable();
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
