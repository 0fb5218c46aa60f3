//! Object-space feature lines (paper Section III.B, Eq. 6) and their chaining into strokes.
//!
//! [`LineExtractor`] finds, every frame, the mesh edges that are silhouettes for a
//! [`Viewpoint`], and merges them with the view-independent lines (boundaries, creases, material
//! borders) it computes once per mesh. [`Chainer`] joins the extracted edges into long polylines
//! ([`StrokeSet`]) over welded vertices, ready for stylization ([`crate::stroke`]).
//!
//! # Facing and the `= 0` case of Eq. 6
//!
//! The paper marks an edge as a silhouette when `(N1·E)(N2·E) <= 0`. Taken literally, a face with
//! `N·E = 0` would make every edge around it a silhouette, so a grazing strip of such faces would
//! yield two contours (one on each side of the strip). Instead each face is classified once:
//!
//! - **front** when `d = N_f · (eye - p_f) > 0` (perspective, `p_f` any point of the face's plane,
//!   which makes the test exact for a planar triangle) or `d = N_f · dir_to_eye > 0`
//!   (orthographic), evaluated in `f32` from the face plane `(N_f, -N_f·p_f)` with `p_f` the
//!   face's first corner, in one fixed order of operations ([`brute_force_silhouettes`] spells
//!   it out);
//! - **back** when `d <= 0`, so a face seen exactly edge-on belongs to the back side;
//! - **neither** when the face is degenerate (zero normal) or `d` is NaN (a non-finite view).
//!
//! An edge is a silhouette iff its faces include at least one front and one back face. For a
//! two-face edge that is Eq. 6 with the `= 0` case resolved consistently: a grazing strip of
//! `d = 0` faces yields exactly one contour (on its border with the front faces), never two, and
//! never none. A non-manifold edge (3+ faces) is a silhouette when any pair of its faces
//! disagrees. Degenerate faces never create a silhouette.
//!
//! # Hysteresis on the facing test
//!
//! On a slowly turning model, faces seen almost edge-on flip between front and back from one
//! frame to the next, and the silhouette jumps between neighbouring edges (flicker). With
//! [`LineOptions::facing_hysteresis_deg`] = `h > 0`, a face whose plane is within about `h` of
//! the line of sight through its centroid — `|d| < sin(h) |N| |eye - c|` — keeps the facing it had
//! in the previous frame; a face changes side only once it is clearly on the other side. The
//! silhouette then lags the exact one by at most a band of faces within `h` of grazing, and is
//! still closed (it is the exact silhouette of a consistent front/back labelling). The first
//! frame, and the first after [`LineExtractor::reset_history`], is plain Eq. 6.
//! [`brute_force_silhouettes_with_history`] is the reference implementation; the clustered
//! extractor widens each cluster's margin by `sin(h) |N|max (|eye - centre| + radius)` so that
//! it decides a cluster whole only when none of its faces can be grazing, and returns the same
//! edges.
//!
//! # Line types
//!
//! - *boundary*: an edge with exactly one face, or a non-manifold edge (3+ faces) — both are
//!   places where the surface is not a closed 2-manifold;
//! - *crease*: two of the edge's faces meet at a dihedral angle (angle between their unit
//!   normals) above [`LineOptions::crease_angle_deg`];
//! - *material*: two of the edge's faces have different [`Mesh::material_ids`].
//!
//! An edge may have several types at once ([`LineKinds`] is a bit set).
//!
//! # Files
//!
//! - `extract.rs`: [`LineExtractor`], the per-frame extraction; `clusters.rs`, the face
//!   clusters that let it skip most faces; `creases.rs`, the creases and material borders of
//!   edges with many faces in `O(k log k)`, exactly as the pair loop finds them (the proof is
//!   in that file);
//! - `reference.rs`: the brute-force passes ([`brute_force_silhouettes`],
//!   [`brute_force_silhouettes_with_history`], [`brute_force_static_kinds`]), the plain rule
//!   the fast paths are tested against;
//! - `chain.rs`: [`Chainer`], edges into [`StrokeSet`] polylines;
//! - `vertex_normals.rs`: [`welded_vertex_normals`], where stroke darkness is sampled;
//! - the face-crossing families, curves rather than edges, found by [`CurveExtractor`]
//!   (`shape.rs`) from the vertex normals and the curvature ([`crate::curvature`]):
//!   [`contour`] (smooth contours), [`suggestive`] (suggestive contours), [`ridges`] (ridges
//!   and valleys) and [`intersection`] (surfaces crossing), as [`CurveSegment`]s chained by
//!   [`CurveChainer`] (`curves.rs`) into the same [`StrokeSet`] as the edges, with free
//!   points ([`CurvePoint`]) and the faces their segments cross.
//!
//! This file holds the shared types and the per-face facing rule every pass applies.

use glam::{Vec3, Vec4};

use crate::mesh::Mesh;
use crate::topology::Topology;

mod chain;
mod clusters;
pub mod contour;
mod creases;
pub mod curves;
mod extract;
pub mod intersection;
mod reference;
pub mod ridges;
mod shape;
pub mod suggestive;
mod vertex_normals;

pub use chain::{CURVE_POINT, Chainer, CurvePoint, FACE_SEGMENT, StrokeRange, StrokeSet};
pub use curves::{CurveChainer, CurveSegment};
pub use extract::{ExtractStats, LineExtractor};
pub use reference::{
    brute_force_silhouettes, brute_force_silhouettes_with_history, brute_force_static_kinds,
};
pub use shape::{CurveExtractor, CurveStats};
pub use vertex_normals::welded_vertex_normals;

/// Where the viewer is, in the mesh's (object or world) space, independent of any camera type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viewpoint {
    /// A pinhole camera at `eye`.
    Perspective {
        /// Eye position.
        eye: Vec3,
    },
    /// A parallel projection looking along `-dir_to_eye`.
    Orthographic {
        /// Direction from the scene towards the viewer (need not be unit length).
        dir_to_eye: Vec3,
    },
}

/// A set of line types, as bits (an edge can be a silhouette and a crease at once).
///
/// The first four are mesh edges ([`LineExtractor`]); the others are curves that cross faces
/// found by [`CurveExtractor`] (the `contour`, `suggestive`, `ridges` and `intersection`
/// modules). [`LineKinds::NAMES`] and [`LineKinds::from_name`] are the one table of their names,
/// as the command line (`--line-types`) and style files spell them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LineKinds(u16);

impl LineKinds {
    /// No type.
    pub const NONE: Self = Self(0);
    /// A silhouette: the edge separates a front face from a back face (Eq. 6).
    pub const SILHOUETTE: Self = Self(1);
    /// A boundary: an edge with one face, or a non-manifold edge.
    pub const BOUNDARY: Self = Self(2);
    /// A crease: the dihedral angle across the edge exceeds the crease angle.
    pub const CREASE: Self = Self(4);
    /// A material border: the edge's faces have different materials.
    pub const MATERIAL: Self = Self(8);
    /// A smooth (interpolated) contour: the zero set of `n·(eye − p)` with `n` interpolated
    /// from the vertex normals (Hertzmann and Zorin 2000).
    pub const CONTOUR: Self = Self(16);
    /// A suggestive contour: a zero of the radial curvature whose derivative toward the eye is
    /// positive (DeCarlo et al. 2003).
    pub const SUGGESTIVE: Self = Self(32);
    /// A ridge: a maximum of the largest principal curvature along its direction.
    pub const RIDGE: Self = Self(64);
    /// A valley: a minimum of the smallest principal curvature along its direction.
    pub const VALLEY: Self = Self(128);
    /// An intersection: where two surfaces of the scene cross.
    pub const INTERSECTION: Self = Self(256);

    /// The mesh-edge types (found by [`LineExtractor`]).
    pub const EDGE_TYPES: Self = Self(0x0f);
    /// The face-crossing curve types.
    pub const CURVE_TYPES: Self = Self(0x1f0);

    /// Every type with its name, in bit order: `silhouette`, `boundary`, `crease`, `material`,
    /// `contour`, `suggestive`, `ridge`, `valley`, `intersection`.
    pub const NAMES: &'static [(&'static str, LineKinds)] = &[
        ("silhouette", Self::SILHOUETTE),
        ("boundary", Self::BOUNDARY),
        ("crease", Self::CREASE),
        ("material", Self::MATERIAL),
        ("contour", Self::CONTOUR),
        ("suggestive", Self::SUGGESTIVE),
        ("ridge", Self::RIDGE),
        ("valley", Self::VALLEY),
        ("intersection", Self::INTERSECTION),
    ];

    /// The type named `name` (as in [`LineKinds::NAMES`]; case-insensitive, surrounding spaces
    /// ignored), or [`LineKinds::EDGE_TYPES`] for `all`; `None` for any other name.
    pub fn from_name(name: &str) -> Option<LineKinds> {
        let name = name.trim();
        if name.eq_ignore_ascii_case("all") {
            return Some(Self::EDGE_TYPES);
        }
        Self::NAMES
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|&(_, k)| k)
    }

    /// The names of all types, comma-separated (for error messages and help).
    pub fn name_list() -> String {
        Self::NAMES
            .iter()
            .map(|&(n, _)| n)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The name of a single type (`None` for an empty or multi-type set).
    pub fn name(self) -> Option<&'static str> {
        Self::NAMES
            .iter()
            .find(|(_, k)| *k == self)
            .map(|&(n, _)| n)
    }

    /// The raw bits (`SILHOUETTE = 1`, `BOUNDARY = 2`, `CREASE = 4`, `MATERIAL = 8`,
    /// `CONTOUR = 16`, ... `INTERSECTION = 256`).
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// Builds a set from raw bits; bits above `INTERSECTION` are dropped.
    pub const fn from_bits_truncate(bits: u16) -> Self {
        Self(bits & 0x1ff)
    }

    /// Whether every type in `other` is in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Every type in [`LineKinds::NAMES`].
    pub fn all() -> Self {
        Self::NAMES.iter().fold(Self::NONE, |a, &(_, k)| a | k)
    }

    /// The known names and `all`, comma-separated, for error messages.
    pub fn valid_names() -> String {
        format!("{} (or all: the four edge types)", Self::name_list())
    }

    /// The names of the types in the set, in [`LineKinds::NAMES`] order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .iter()
            .filter(move |&&(_, k)| self.contains(k))
            .map(|&(n, _)| n)
    }

    /// The types in both sets.
    pub const fn intersection(self, other: Self) -> Self {
        Self(self.0 & other.0)
    }

    /// The highest-priority single type in the set, in bit order (silhouette, boundary, crease,
    /// material, contour, ...; [`LineKinds::NONE`] for an empty set). Chaining groups edges by
    /// this class.
    pub const fn primary(self) -> Self {
        // The lowest set bit is the highest priority.
        Self(self.0 & self.0.wrapping_neg())
    }
}

impl std::ops::BitOr for LineKinds {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for LineKinds {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// Which line types to extract.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub struct LineTypes {
    /// View-dependent silhouettes (Eq. 6). Default: `true`.
    pub silhouette: bool,
    /// Open borders and non-manifold edges. Default: `true`.
    pub boundary: bool,
    /// Sharp edges (see [`LineOptions::crease_angle_deg`]). Default: `false`.
    pub crease: bool,
    /// Borders between materials. Default: `false`.
    pub material: bool,
    /// Smooth (interpolated) contours ([`contour`](crate::lines::contour)). Default: `false`.
    pub contour: bool,
    /// Suggestive contours ([`suggestive`](crate::lines::suggestive)). Default: `false`.
    pub suggestive: bool,
    /// Ridges ([`ridges`](crate::lines::ridges)). Default: `false`.
    pub ridge: bool,
    /// Valleys ([`ridges`](crate::lines::ridges)). Default: `false`.
    pub valley: bool,
    /// Intersections of surfaces ([`intersection`](crate::lines::intersection)). Default:
    /// `false`.
    pub intersection: bool,
}

impl Default for LineTypes {
    fn default() -> Self {
        Self {
            silhouette: true,
            boundary: true,
            ..Self::none()
        }
    }
}

impl LineTypes {
    /// No line type: enable the ones wanted by setting their fields.
    pub const fn none() -> Self {
        LineTypes {
            silhouette: false,
            boundary: false,
            crease: false,
            material: false,
            contour: false,
            suggestive: false,
            ridge: false,
            valley: false,
            intersection: false,
        }
    }

    /// The types of a [`LineKinds`] mask.
    pub fn from_mask(mask: LineKinds) -> Self {
        let on = |k| mask.contains(k);
        LineTypes {
            silhouette: on(LineKinds::SILHOUETTE),
            boundary: on(LineKinds::BOUNDARY),
            crease: on(LineKinds::CREASE),
            material: on(LineKinds::MATERIAL),
            contour: on(LineKinds::CONTOUR),
            suggestive: on(LineKinds::SUGGESTIVE),
            ridge: on(LineKinds::RIDGE),
            valley: on(LineKinds::VALLEY),
            intersection: on(LineKinds::INTERSECTION),
        }
    }

    /// The enabled types as a [`LineKinds`] mask.
    pub fn mask(&self) -> LineKinds {
        let mut k = LineKinds::NONE;
        for (on, bit) in [
            (self.silhouette, LineKinds::SILHOUETTE),
            (self.boundary, LineKinds::BOUNDARY),
            (self.crease, LineKinds::CREASE),
            (self.material, LineKinds::MATERIAL),
            (self.contour, LineKinds::CONTOUR),
            (self.suggestive, LineKinds::SUGGESTIVE),
            (self.ridge, LineKinds::RIDGE),
            (self.valley, LineKinds::VALLEY),
            (self.intersection, LineKinds::INTERSECTION),
        ] {
            if on {
                k |= bit;
            }
        }
        k
    }
}

/// Options of [`LineExtractor::extract`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct LineOptions {
    /// Which line types to extract. Default: [`LineTypes::default`] (silhouettes and boundaries).
    pub types: LineTypes,
    /// An edge is a crease when the angle between its faces' unit normals is strictly above this
    /// many degrees (0..180; a cube's edges are 90°, a flat quad's diagonal 0°). Default: `60`.
    pub crease_angle_deg: f32,
    /// Hysteresis on the facing test, in degrees (clamped to 0..=45): a face seen within this
    /// angle of edge-on keeps the facing it had in the previous [`LineExtractor::extract`]
    /// call, so silhouettes on nearly grazing faces do not flicker from frame to frame (see the
    /// module docs). Default: `0` (off: every frame is exactly Eq. 6 for its own camera).
    pub facing_hysteresis_deg: f32,
    /// Suggestive contours are kept where the derivative of the radial curvature toward the eye,
    /// made scale-free, exceeds this (see [`suggestive`](crate::lines::suggestive)). Default:
    /// [`suggestive::DEFAULT_THRESHOLD`].
    pub suggestive_threshold: f32,
    /// Ridges and valleys are kept where the principal curvature's magnitude, made scale-free,
    /// exceeds this (see [`ridges`](crate::lines::ridges)). Default:
    /// [`ridges::DEFAULT_THRESHOLD`].
    pub ridge_threshold: f32,
}

impl Default for LineOptions {
    fn default() -> Self {
        Self {
            types: LineTypes::default(),
            crease_angle_deg: 60.0,
            facing_hysteresis_deg: 0.0,
            suggestive_threshold: suggestive::DEFAULT_THRESHOLD,
            ridge_threshold: ridges::DEFAULT_THRESHOLD,
        }
    }
}

impl LineOptions {
    /// The sine of the hysteresis angle (0 when off or not finite).
    pub fn hysteresis_sin(&self) -> f32 {
        let deg = self.facing_hysteresis_deg;
        if deg.is_finite() && deg > 0.0 {
            deg.min(45.0).to_radians().sin()
        } else {
            0.0
        }
    }
}

/// One extracted line edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LineEdge {
    /// Index into [`Topology::edges`].
    pub edge: u32,
    /// Its types (never empty), restricted to the enabled [`LineOptions::types`].
    pub kinds: LineKinds,
}

/// Why lines could not be extracted or chained: the topology does not match the mesh, or the
/// input refers to edges that do not exist.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinesError {
    /// The topology was built for another mesh, or is internally inconsistent.
    #[error(
        "topology does not match the mesh: {0} (rebuild it with Topology::build for this mesh)"
    )]
    TopologyMismatch(String),
    /// A line edge names an edge id that the topology does not have.
    #[error(
        "line edge {index} refers to edge {edge}, but the topology has {count} edges (pass lines \
         extracted from this topology)"
    )]
    EdgeOutOfRange {
        /// Position of the offending entry in the input slice.
        index: usize,
        /// The edge id it names.
        edge: u32,
        /// How many edges the topology has.
        count: usize,
    },
}

/// 2-bit facing codes, 32 faces per `u64` word: OR-ing the codes of an edge's faces gives
/// `FRONT | BACK` exactly for a silhouette (0 is "neither": degenerate, or the missing face of a
/// boundary edge). Packing keeps the randomly accessed facing array in cache (a quarter of a
/// byte per face).
const FRONT: u64 = 1;
const BACK: u64 = 2;

/// The plane `(N, -N·p)` of face `f` (`p` its first corner), with `w` NaN for a degenerate or
/// non-finite face so that its facing is "neither".
fn face_plane(mesh: &Mesh, topo: &Topology, f: usize) -> Vec4 {
    let n = topo.face_normals.get(f).copied().unwrap_or(Vec3::ZERO);
    let p = mesh
        .indices
        .get(f)
        .and_then(|tri| mesh.positions.get(tri[0] as usize))
        .copied();
    match p {
        Some(p) if n != Vec3::ZERO && n.is_finite() && p.is_finite() => n.extend(-n.dot(p)),
        _ => Vec4::new(0.0, 0.0, 0.0, f32::NAN),
    }
}

/// The facing value `d = P · (v, s)` of face plane `P` for the view `q = (v, s)`, rounded as
/// `(P.x v.x + P.z v.z) + (P.y v.y + P.w s)` in `f32` on every platform (the order of glam's
/// SSE2 `Vec4::dot`, so the same as the four-faces-at-a-time test of the clusters).
pub(crate) fn plane_distance(p: Vec4, q: Vec4) -> f32 {
    (p.x * q.x + p.z * q.z) + (p.y * q.y + p.w * q.w)
}

/// The grazing threshold of the facing hysteresis for a face with `|N| = normal_len` and
/// centroid `centroid` under the view `q = (v, s)`: `sin_h |N| |eye - centroid|` for a pinhole
/// view (`s > 0`), `sin_h |N| |dir_to_eye|` for a parallel one (the distance computed in `f64`
/// and rounded to `f32`, the products in `f32` in that order). A face
/// is grazing when `|d| <` this, i.e. when its plane is within about `asin(sin_h)` of the
/// line of sight through its centroid.
pub(crate) fn grazing_threshold(sin_h: f32, normal_len: f32, centroid: Vec3, q: Vec4) -> f32 {
    // The distance in f64, so that far eyes (|v| up to f32::MAX) do not overflow its square.
    let v = q.truncate().as_dvec3();
    let dist = if q.w > 0.0 {
        (v - centroid.as_dvec3()).length()
    } else {
        v.length()
    };
    sin_h * normal_len * dist as f32
}

/// The facing code of a face plane: [`FRONT`] when `d > 0`, [`BACK`] when `d <= 0`, 0 when `d`
/// is NaN (see [`plane_distance`]).
fn facing_code(plane: Vec4, q: Vec4) -> u64 {
    let d = plane_distance(plane, q);
    (u64::from(d > 0.0) * FRONT) | (u64::from(d <= 0.0) * BACK)
}

/// The view as the 4-vector of the facing test: `(eye, 1)` or `(dir_to_eye, 0)`.
fn view_vector(view: &Viewpoint) -> Vec4 {
    match *view {
        Viewpoint::Perspective { eye } => eye.extend(1.0),
        Viewpoint::Orthographic { dir_to_eye } => dir_to_eye.extend(0.0),
    }
}

/// Whether edge `e` is a silhouette under the per-face facing `codes`: it has two or more
/// faces, and they include a front and a back one.
fn is_silhouette(topo: &Topology, codes: &[u64], e: usize) -> bool {
    let faces = faces_of(topo, e);
    faces.len() >= 2
        && faces
            .iter()
            .fold(0, |m, &f| m | codes.get(f as usize).copied().unwrap_or(0))
            == FRONT | BACK
}

/// The centroid of face `f`, `(a + b + c) / 3` in `f32` (NaN when a corner is missing).
pub(crate) fn face_centroid(mesh: &Mesh, f: usize) -> Vec3 {
    let p = mesh
        .indices
        .get(f)
        .map(|tri| tri.map(|i| mesh.positions.get(i as usize).copied()));
    match p {
        Some([Some(a), Some(b), Some(c)]) => (a + b + c) / 3.0,
        _ => Vec3::NAN,
    }
}

/// The faces of edge `e`, empty when the CSR offsets are out of range (never panics).
fn faces_of(topo: &Topology, e: usize) -> &[u32] {
    let s = topo.edge_face_start.get(e).copied().unwrap_or(0) as usize;
    let t = topo.edge_face_start.get(e + 1).copied().unwrap_or(0) as usize;
    topo.edge_faces.get(s..t).unwrap_or(&[])
}

/// Checks the parts of `topo` that extraction indexes.
fn check_topology(mesh: &Mesh, topo: &Topology) -> Result<(), LinesError> {
    let nf = mesh.indices.len();
    let mismatch = |m: String| Err(LinesError::TopologyMismatch(m));
    if topo.face_normals.len() != nf {
        return mismatch(format!(
            "{} face normals for {nf} triangles",
            topo.face_normals.len()
        ));
    }
    if topo.edge_face_start.len() != topo.edges.len() + 1 {
        return mismatch(format!(
            "{} edge offsets for {} edges (expected edges + 1)",
            topo.edge_face_start.len(),
            topo.edges.len()
        ));
    }
    if topo.edge_face_start.first().copied().unwrap_or(0) != 0
        || topo.edge_face_start.windows(2).any(|w| w[0] > w[1])
        || topo.edge_face_start.last().map(|&l| l as usize) != Some(topo.edge_faces.len())
    {
        return mismatch("edge offsets are not a valid CSR over edge_faces".to_owned());
    }
    if let Some(f) = topo.edge_faces.iter().find(|&&f| f as usize >= nf) {
        return mismatch(format!("edge_faces names face {f}, but the mesh has {nf}"));
    }
    Ok(())
}
