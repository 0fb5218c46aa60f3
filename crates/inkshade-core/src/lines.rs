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
//! # Creases and material borders on many faces
//!
//! The rule compares every pair of an edge's faces ([`brute_force_static_kinds`]): `k(k-1)/2`
//! pairs, 800 million for the 40,000 faces that a fanned polygon repeating its corners puts on
//! one edge. [`LineExtractor`] finds exactly the same kinds in `O(k log k)`:
//!
//! - *material*: two ids differ iff one differs from the first (equality is transitive);
//! - *crease*, `k <= 16`: the pair loop itself;
//! - *crease*, `k > 16`: a search for a pair of non-zero normals with `f32` dot product
//!   (glam's `Vec3::dot`) below `c = cos(crease angle)`, as follows.
//!
//! Normals with a NaN component are dropped (their dot products are NaN, never below `c`), and
//! so are zero ones (the rule skips them). The rest are sorted by their bits: two equal normals
//! form a pair whose dot product is the normal's own square, checked once per run, and every
//! other pair's result depends only on the two values, so one normal of each run is kept. Over
//! the distinct normals, a k-d tree (median splits along the widest axis, leaves of at most 8)
//! with `f64` bounding boxes; the search takes pairs of nodes `(A, B)`, starting from
//! `(root, root)`, and covers every pair of distinct normals exactly once (`(A, A)` covers the
//! pairs inside `A`: its children's with themselves and with each other).
//!
//! *Proof that the search answers as the loop does.* For `x` in `A`'s box and `y` in `B`'s,
//! `x·y = Σ x_i y_i` is a sum of per-axis bilinear terms, each extreme at a corner of its two
//! intervals, so `x·y ∈ [lo, hi]` with `lo` (`hi`) the sum of the per-axis smallest (largest)
//! corner products, and `Σ |x_i y_i| <= M`, the sum of the per-axis largest corner magnitudes.
//! The `f32` dot product of three terms differs from `x·y` by at most `γ₃ Σ |x_i y_i|` plus
//! `3 * 2⁻¹⁵⁰` for products that underflow (Higham's bound, `γ₃ = 3u/(1 - 3u) < 2e-7`,
//! `u = 2⁻²⁴`, whatever the order of the sums). In `f64` the corner products of `f32` bounds
//! are exact and each sum of three is within `2⁻⁵² M`. With `err = (2e-7 + 1e-15) M + 1e-44`:
//! - if `lo - err >= c`, every pair of the block has an `f32` dot product `>= c`: none is a
//!   crease, and the block is skipped;
//! - if `hi + err < c` (and the block holds a pair), every pair's `f32` dot product is below
//!   `c`: the edge is a crease;
//! - otherwise the larger node is split, and two leaves compare their pairs in `f32`, as the
//!   loop does.
//!
//! So every pair is either computed as the loop computes it or decided by a bound that the
//! loop's own `f32` result provably satisfies: the answer is the loop's, bit for bit (the
//! tests check it against [`brute_force_static_kinds`]). The bound needs components of at most
//! `2³²` (products then cannot overflow); an edge with a larger or infinite component, which no
//! topology of this crate has (its normals are unit or zero), takes the pair loop.
//!
//! *Cost.* Sorting and the tree take `O(k log k)`. The search splits only node pairs whose dot
//! range straddles `c ± err`. Every face of an edge contains the edge, so its normal lies on
//! the great circle perpendicular to it (up to welding): for points along a curve, a node has
//! a bounded number of straddling partners of its size at each depth, and the search visits
//! `O(k)` node pairs. Only distinct normals whose pairs are within rounding (`4e-7`) of the
//! threshold must all be compared, which takes a crafted topology.
//!
//! # Speed
//!
//! Testing every face and every edge each frame streams the whole mesh through memory (about
//! 40 MB a frame for 1.4M triangles). [`LineExtractor`] instead groups the faces once per mesh
//! into clusters of up to 128 nearby faces with similar normals, with conservative bounds of
//! their planes, and each frame skips the clusters its bounds prove to face entirely towards or
//! away from the eye (with a margin above the `f32` rounding of the per-face test), tests the
//! rest face by face from compact 16-bit planes (falling back to the full plane when those
//! leave the sign open), and compares only the edges whose faces may disagree. The output is
//! the same edge set, in the same order, as the plain rule ([`brute_force_silhouettes`]);
//! [`LineExtractor::stats`] tells how much was skipped.

use glam::{Vec3, Vec4};
use rayon::prelude::*;

use crate::mesh::Mesh;
use crate::topology::Topology;

mod clusters;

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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LineKinds(u8);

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

    /// The raw bits (`SILHOUETTE = 1`, `BOUNDARY = 2`, `CREASE = 4`, `MATERIAL = 8`).
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Builds a set from raw bits; bits above `MATERIAL` are dropped.
    pub const fn from_bits_truncate(bits: u8) -> Self {
        Self(bits & 0x0f)
    }

    /// Whether every type in `other` is in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The highest-priority single type in the set, in the order silhouette, boundary, crease,
    /// material ([`LineKinds::NONE`] for an empty set). Chaining groups edges by this class.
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
pub struct LineTypes {
    /// View-dependent silhouettes (Eq. 6). Default: `true`.
    pub silhouette: bool,
    /// Open borders and non-manifold edges. Default: `true`.
    pub boundary: bool,
    /// Sharp edges (see [`LineOptions::crease_angle_deg`]). Default: `false`.
    pub crease: bool,
    /// Borders between materials. Default: `false`.
    pub material: bool,
}

impl Default for LineTypes {
    fn default() -> Self {
        Self {
            silhouette: true,
            boundary: true,
            crease: false,
            material: false,
        }
    }
}

impl LineTypes {
    /// The enabled types as a [`LineKinds`] mask.
    pub fn mask(&self) -> LineKinds {
        let mut k = LineKinds::NONE;
        for (on, bit) in [
            (self.silhouette, LineKinds::SILHOUETTE),
            (self.boundary, LineKinds::BOUNDARY),
            (self.crease, LineKinds::CREASE),
            (self.material, LineKinds::MATERIAL),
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
}

impl Default for LineOptions {
    fn default() -> Self {
        Self {
            types: LineTypes::default(),
            crease_angle_deg: 60.0,
            facing_hysteresis_deg: 0.0,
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

/// Identity of a buffer: its address and length.
fn buffer_id<T>(v: &[T]) -> (usize, usize) {
    (v.as_ptr() as usize, v.len())
}

/// What the clusters were built from; a mismatch triggers a rebuild.
#[derive(Clone, Copy, Debug, PartialEq)]
struct GeometryKey {
    positions: (usize, usize),
    indices: (usize, usize),
    normals: (usize, usize),
    edges: (usize, usize),
    edge_face_start: (usize, usize),
    edge_faces: (usize, usize),
}

impl GeometryKey {
    fn new(mesh: &Mesh, topo: &Topology) -> Self {
        Self {
            positions: buffer_id(&mesh.positions),
            indices: buffer_id(&mesh.indices),
            normals: buffer_id(&topo.face_normals),
            edges: buffer_id(&topo.edges),
            edge_face_start: buffer_id(&topo.edge_face_start),
            edge_faces: buffer_id(&topo.edge_faces),
        }
    }
}

/// What the view-independent lines were built from; a mismatch triggers a rebuild.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StaticKey {
    geometry: GeometryKey,
    materials: (usize, usize),
    crease_angle_bits: u32,
    mask: LineKinds,
}

impl StaticKey {
    fn new(mesh: &Mesh, topo: &Topology, opts: &LineOptions) -> Self {
        Self {
            geometry: GeometryKey::new(mesh, topo),
            materials: buffer_id(&mesh.material_ids),
            crease_angle_bits: opts.crease_angle_deg.to_bits(),
            mask: opts.types.mask(),
        }
    }
}

/// How much work the last [`LineExtractor::extract`] did: how many face clusters were proven
/// all front or all back, and how many faces and edges still took the exact per-face test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExtractStats {
    /// Face clusters of the mesh (each up to 128 spatially close faces).
    pub clusters: usize,
    /// Clusters proven entirely front-facing (no per-face test).
    pub front_clusters: usize,
    /// Clusters proven entirely back-facing (no per-face test).
    pub back_clusters: usize,
    /// Clusters that may mix front and back faces (tested face by face).
    pub mixed_clusters: usize,
    /// Faces whose facing was computed one by one (the faces of the mixed clusters).
    pub faces_tested: usize,
    /// Of those, faces whose compact (16-bit) plane left the sign open, so that their facing
    /// was computed from the full `f32` plane.
    pub faces_exact: usize,
    /// Edges whose faces' facing codes were compared.
    pub edges_tested: usize,
}

/// Reusable per-frame silhouette extractor (and cache of the view-independent lines).
///
/// After the first frame on a mesh, [`LineExtractor::extract`] allocates nothing: it keeps its
/// facing and bit buffers, per-task buffers and output vector.
///
/// # Face clusters
///
/// Per mesh, the faces are grouped into spatially coherent clusters of up to 128 faces, each
/// with conservative bounds of its face planes (a centre, a normal axis with the range of the
/// normals along it and their spread across it, and the range of the planes' offsets from the
/// centre). Every frame a cluster whose bounds prove — with a margin above the `f32` rounding of
/// the per-face test — that all its faces are front (or all back) skips the per-face test;
/// edges inside such a cluster, and edges between two such clusters of the same side, cannot be
/// silhouettes and are skipped as well. Only "mixed" clusters and the edges that touch them are
/// tested face by face, with exactly the per-face rule of the module docs. The result is
/// therefore identical to testing every face and every edge ([`brute_force_silhouettes`]).
///
/// # The first frame
///
/// The first frame on a mesh (without hysteresis) is extracted by one plain parallel pass over
/// all faces and edges, and the clusters are built at the second: a single image (a still, an
/// SVG) never pays for them. [`LineExtractor::prepare_static`] builds them at once.
///
/// # Caching
///
/// The clusters and the view-independent data (boundaries, creases, material borders) are
/// computed by [`LineExtractor::prepare_static`], called automatically when the mesh or
/// topology buffers (their addresses and lengths) or the options change (a change of options
/// alone keeps the clusters). **Call it yourself after editing positions or topology in place**
/// (e.g. a deforming mesh), which the automatic check cannot see.
#[derive(Debug, Default)]
pub struct LineExtractor {
    key: Option<StaticKey>,
    /// What `clusters` was built from.
    geometry: Option<GeometryKey>,
    /// The geometry whose first frame was extracted without clusters (see the type's docs).
    plain_for: Option<GeometryKey>,
    /// Facing codes of that plain frame.
    plain_codes: Vec<u64>,
    clusters: clusters::Clusters,
    /// View-independent lines, sorted by edge id.
    static_lines: Vec<LineEdge>,
    /// This frame's silhouettes, sorted.
    silhouettes: Vec<u32>,
    out: Vec<LineEdge>,
    stats: ExtractStats,
}

impl LineExtractor {
    /// An empty extractor; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Computes the face clusters and the view-independent lines for `mesh`/`topo` under
    /// `opts` (see the type's docs). Takes about as long as a few frames of brute-force
    /// extraction (parallel).
    ///
    /// # Errors
    /// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh` (face counts differ,
    /// CSR offsets are inconsistent, or a face id is out of range).
    pub fn prepare_static(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        opts: &LineOptions,
    ) -> Result<(), LinesError> {
        self.geometry = None;
        self.prepare_lines(mesh, topo, opts)?;
        self.prepare_clusters(mesh, topo);
        Ok(())
    }

    /// Rebuilds the clusters (the topology has been checked).
    fn prepare_clusters(&mut self, mesh: &Mesh, topo: &Topology) {
        self.clusters.build(mesh, topo);
        self.geometry = Some(GeometryKey::new(mesh, topo));
    }

    /// Checks the topology and rebuilds the view-independent lines.
    fn prepare_lines(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        opts: &LineOptions,
    ) -> Result<(), LinesError> {
        self.key = None;
        let nf = mesh.indices.len();
        check_topology(mesh, topo)?;
        if u32::try_from(nf).map_or(true, |f| f >= u32::MAX - 1) {
            return Err(LinesError::TopologyMismatch(format!(
                "{nf} triangles is too many"
            )));
        }
        let mask = opts.types.mask();
        let cos_crease = crease_cos(opts);
        let ne = topo.edges.len();
        let static_mask = LineKinds(mask.0 & !LineKinds::SILHOUETTE.0);
        self.static_lines.clear();
        if !static_mask.is_empty() {
            self.static_lines
                .par_extend((0..ne).into_par_iter().filter_map(|e| {
                    let kinds =
                        LineKinds(static_kinds(mesh, topo, e, cos_crease).0 & static_mask.0);
                    (!kinds.is_empty()).then_some(LineEdge {
                        edge: e as u32,
                        kinds,
                    })
                }));
        }
        self.key = Some(StaticKey::new(mesh, topo, opts));
        Ok(())
    }

    /// Extracts this frame's lines: the silhouettes for `view` (if enabled) merged with the
    /// cached view-independent lines, sorted by edge id, each edge once.
    ///
    /// Runs in parallel over face clusters (see the type's docs); the silhouettes are gathered
    /// in edge order, so the output is deterministic and identical to
    /// [`brute_force_silhouettes`] merged with the view-independent lines.
    ///
    /// # Errors
    /// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
    pub fn extract(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        view: &Viewpoint,
        opts: &LineOptions,
    ) -> Result<&[LineEdge], LinesError> {
        if self.key != Some(StaticKey::new(mesh, topo, opts)) {
            self.prepare_lines(mesh, topo, opts)?;
        }
        self.out.clear();
        if !opts.types.silhouette {
            self.stats = ExtractStats::default();
            self.out.extend_from_slice(&self.static_lines);
            return Ok(&self.out);
        }
        let geometry = GeometryKey::new(mesh, topo);
        if self.geometry != Some(geometry)
            && opts.hysteresis_sin() == 0.0
            && self.plain_for != Some(geometry)
        {
            // The first frame on a mesh: one plain parallel pass costs a fraction of building
            // the clusters, which a single image never pays back.
            self.plain_for = Some(geometry);
            plain_silhouettes(
                mesh,
                topo,
                view,
                &mut self.plain_codes,
                &mut self.silhouettes,
            );
            self.stats = ExtractStats {
                faces_tested: mesh.indices.len(),
                faces_exact: mesh.indices.len(),
                edges_tested: topo.edges.len(),
                ..ExtractStats::default()
            };
        } else {
            if self.geometry != Some(geometry) {
                self.prepare_clusters(mesh, topo);
            }
            self.clusters
                .silhouettes(view, opts.hysteresis_sin(), &mut self.silhouettes);
            let work = self.clusters.work();
            self.stats = ExtractStats {
                clusters: work.front + work.back + work.mixed,
                front_clusters: work.front,
                back_clusters: work.back,
                mixed_clusters: work.mixed,
                faces_tested: work.faces,
                faces_exact: work.exact,
                edges_tested: work.edges,
            };
        }

        // Merge the sorted silhouettes with the sorted static lines.
        let mut st = self.static_lines.iter().peekable();
        for &e in &self.silhouettes {
            while let Some(s) = st.next_if(|s| s.edge < e) {
                self.out.push(*s);
            }
            let mut kinds = LineKinds::SILHOUETTE;
            if let Some(s) = st.next_if(|s| s.edge == e) {
                kinds |= s.kinds;
            }
            self.out.push(LineEdge { edge: e, kinds });
        }
        self.out.extend(st);
        Ok(&self.out)
    }

    /// Forgets the previous frame's facing, so that the next [`LineExtractor::extract`] with
    /// [`LineOptions::facing_hysteresis_deg`] starts afresh (exactly Eq. 6). Call it when the
    /// camera jumps (a new shot, another model); a rebuild of the clusters does it as well.
    pub fn reset_history(&mut self) {
        self.clusters.reset_history();
    }

    /// The lines of the last [`LineExtractor::extract`] call (empty before the first).
    pub fn lines(&self) -> &[LineEdge] {
        &self.out
    }

    /// The work of the last [`LineExtractor::extract`] call (all zero before the first, or
    /// when silhouettes were disabled).
    pub fn stats(&self) -> ExtractStats {
        self.stats
    }
}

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

/// The silhouette edges for `view` (sorted edge ids), by the plain rule: the facing of every
/// face, then every edge's faces compared (see the module docs). Sequential and allocating;
/// [`LineExtractor::extract`] returns exactly these edges (as [`LineKinds::SILHOUETTE`]) much
/// faster. Meant as a reference for tests and benchmarks.
///
/// Face `f` with normal `N = topo.face_normals[f]` and first corner `p` has the plane
/// `(N, w)`, `w = -N·p` (`f32`, `N·p` summed x, y, z in order); it is "neither" when `N` is
/// zero or not finite, or `p` is not finite. For the view `(v, s)` — `(eye, 1)` or
/// `(dir_to_eye, 0)` — its facing value is `d = (N.x v.x + N.z v.z) + (N.y v.y + w s)`, rounded
/// in `f32` in exactly that order (that of glam's SSE2 `Vec4::dot`, which the extraction used
/// before it was clustered): front when `d > 0`, back when `d <= 0`, neither when NaN.
///
/// # Errors
/// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
pub fn brute_force_silhouettes(
    mesh: &Mesh,
    topo: &Topology,
    view: &Viewpoint,
) -> Result<Vec<u32>, LinesError> {
    check_topology(mesh, topo)?;
    let q = view_vector(view);
    let codes: Vec<u64> = (0..mesh.indices.len())
        .map(|f| facing_code(face_plane(mesh, topo, f), q))
        .collect();
    Ok((0..topo.edges.len())
        .filter(|&e| is_silhouette(topo, &codes, e))
        .map(|e| e as u32)
        .collect())
}

/// [`brute_force_silhouettes`] with the facing hysteresis of
/// [`LineOptions::facing_hysteresis_deg`] (given as its sine, [`LineOptions::hysteresis_sin`]):
/// `history` holds each face's facing code from the previous call (1 front, 2 back, 0 none;
/// empty or of the wrong length means no previous frame) and is replaced by this call's codes.
///
/// A face is *grazing* when `|d| < sin_h |N| |eye - c|` (`c` the face centroid, the mean of its
/// corners in `f32`; `|dir_to_eye|` instead of `|eye - c|` for a parallel view); a grazing face
/// keeps its previous code when it had one, every other face takes the plain code. Sequential
/// and allocating; [`LineExtractor::extract`] with the same sequence of views returns exactly
/// these edges. Meant as a reference for tests.
///
/// # Errors
/// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
pub fn brute_force_silhouettes_with_history(
    mesh: &Mesh,
    topo: &Topology,
    view: &Viewpoint,
    sin_h: f32,
    history: &mut Vec<u8>,
) -> Result<Vec<u32>, LinesError> {
    check_topology(mesh, topo)?;
    let q = view_vector(view);
    let nf = mesh.indices.len();
    let had = history.len() == nf && sin_h > 0.0;
    let codes: Vec<u64> = (0..nf)
        .map(|f| {
            let plane = face_plane(mesh, topo, f);
            let fresh = facing_code(plane, q);
            if !had {
                return fresh;
            }
            let c = face_centroid(mesh, f);
            let d = plane_distance(plane, q);
            let old = u64::from(history.get(f).copied().unwrap_or(0));
            if d.abs() < grazing_threshold(sin_h, plane.truncate().length(), c, q) && old != 0 {
                old
            } else {
                fresh
            }
        })
        .collect();
    history.clear();
    history.extend(codes.iter().map(|&c| c as u8));
    Ok((0..topo.edges.len())
        .filter(|&e| is_silhouette(topo, &codes, e))
        .map(|e| e as u32)
        .collect())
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

/// The silhouettes for `view` by the plain rule, in parallel, into `out` (sorted); `codes`
/// is scratch space for the facing codes.
fn plain_silhouettes(
    mesh: &Mesh,
    topo: &Topology,
    view: &Viewpoint,
    codes: &mut Vec<u64>,
    out: &mut Vec<u32>,
) {
    let q = view_vector(view);
    codes.clear();
    codes.par_extend(
        (0..mesh.indices.len())
            .into_par_iter()
            .map(|f| facing_code(face_plane(mesh, topo, f), q)),
    );
    let codes = &*codes;
    out.clear();
    out.par_extend(
        (0..topo.edges.len())
            .into_par_iter()
            .filter(|&e| is_silhouette(topo, codes, e))
            .map(|e| e as u32),
    );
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

/// The view-independent kinds of edge `e` (before masking): [`brute_force_static_kinds`]'s
/// answer, found in `O(k log k)` for an edge of `k` faces (see the module docs).
fn static_kinds(mesh: &Mesh, topo: &Topology, e: usize, cos_crease: f32) -> LineKinds {
    let f = faces_of(topo, e);
    let (normal, material) = face_lookups(mesh, topo);
    if f.len() <= PAIR_LOOP_MAX {
        return pair_kinds(f, normal, material, cos_crease);
    }
    let mut k = LineKinds::BOUNDARY;
    // Two of the materials differ iff one differs from the first.
    if f.iter().any(|&b| material(b) != material(f[0])) {
        k |= LineKinds::MATERIAL;
    }
    if crease_among(f.iter().map(|&a| normal(a)).collect(), cos_crease) {
        k |= LineKinds::CREASE;
    }
    k
}

/// The view-independent kinds of edge `e` by the plain rule, every pair of its faces compared:
/// [`LineKinds::BOUNDARY`] for one face or more than two, [`LineKinds::CREASE`] when two
/// non-zero face normals have an `f32` dot product (glam's `Vec3::dot`) below the cosine of
/// [`LineOptions::crease_angle_deg`] (clamped to 0..=180), [`LineKinds::MATERIAL`] when two
/// [`Mesh::material_ids`] differ (a missing id differs from every present one). Not masked by
/// [`LineOptions::types`]; an edge out of range or with inconsistent offsets has no faces.
///
/// Quadratic in the faces of the edge; [`LineExtractor`] finds exactly the same kinds in
/// `O(k log k)` (see the module docs). Meant as a reference for tests.
pub fn brute_force_static_kinds(
    mesh: &Mesh,
    topo: &Topology,
    e: usize,
    opts: &LineOptions,
) -> LineKinds {
    let cos_crease = crease_cos(opts);
    let (normal, material) = face_lookups(mesh, topo);
    pair_kinds(faces_of(topo, e), normal, material, cos_crease)
}

/// Face `a`'s normal (zero when missing) and material id (`None` when missing), as the static
/// kinds read them.
fn face_lookups<'m>(
    mesh: &'m Mesh,
    topo: &'m Topology,
) -> (
    impl Fn(u32) -> Vec3 + 'm,
    impl Fn(u32) -> Option<&'m u32> + 'm,
) {
    let normal = move |a: u32| {
        topo.face_normals
            .get(a as usize)
            .copied()
            .unwrap_or(Vec3::ZERO)
    };
    let material = move |a: u32| mesh.material_ids.get(a as usize);
    (normal, material)
}

/// The cosine of the crease angle, as extraction compares it.
fn crease_cos(opts: &LineOptions) -> f32 {
    opts.crease_angle_deg.clamp(0.0, 180.0).to_radians().cos()
}

/// The static kinds of the faces `f` by the pair loop.
fn pair_kinds<'m>(
    f: &[u32],
    normal: impl Fn(u32) -> Vec3,
    material: impl Fn(u32) -> Option<&'m u32>,
    cos_crease: f32,
) -> LineKinds {
    let mut k = LineKinds::NONE;
    if f.len() == 1 || f.len() > 2 {
        k |= LineKinds::BOUNDARY;
    }
    for (i, &a) in f.iter().enumerate() {
        for &b in &f[i + 1..] {
            let (na, nb) = (normal(a), normal(b));
            if na != Vec3::ZERO && nb != Vec3::ZERO && na.dot(nb) < cos_crease {
                k |= LineKinds::CREASE;
            }
            if material(a) != material(b) {
                k |= LineKinds::MATERIAL;
            }
        }
    }
    k
}

/// Edges with at most this many faces are classified by the pair loop (at most 120 pairs);
/// larger ones by [`crease_among`].
const PAIR_LOOP_MAX: usize = 16;

/// Members of a leaf of [`crease_among`]'s tree.
const CREASE_LEAF: usize = 8;

/// Components beyond this magnitude (and infinite ones) keep the rounding bound of the module
/// docs from holding; normals with one are compared by the pair loop.
const CREASE_RANGE: f32 = 4_294_967_296.0; // 2^32

/// Bound on the relative rounding of an `f32` dot product of three terms: `γ₃ = 3u / (1 - 3u)`
/// with `u = 2⁻²⁴` is `1.79e-7`.
const DOT_REL: f64 = 2e-7;

/// Bound on the rounding of the `f64` interval sums (relative to the same magnitude), and on
/// the absolute error of three `f32` products that underflow (`3 * 2⁻¹⁵⁰`, with room).
const SUM_REL: f64 = 1e-15;
const DOT_ABS: f64 = 1e-44;

/// Whether two of `normals` (zero ones ignored, a pair being two positions of the list) have an
/// `f32` dot product below `c`: the pair loop's crease rule, decided by a search over a k-d
/// tree of the distinct normals that prunes, with a certified rounding bound, the blocks of
/// pairs whose dot products all lie on one side of `c` (see the module docs for the proof).
fn crease_among(mut n: Vec<Vec3>, c: f32) -> bool {
    if c.is_nan() {
        return false;
    }
    // A NaN component makes every dot product NaN, which is never below `c`.
    n.retain(|v| *v != Vec3::ZERO && !v.is_nan());
    let key = |v: &Vec3| [v.x, v.y, v.z].map(f32::to_bits);
    n.sort_unstable_by_key(key);
    // Two faces with the same normal: the pair's dot product is that normal's square.
    if n.windows(2)
        .any(|w| key(&w[0]) == key(&w[1]) && w[0].dot(w[0]) < c)
    {
        return true;
    }
    n.dedup_by_key(|v| key(v));
    if n.len() <= PAIR_LOOP_MAX
        || n.iter()
            .any(|v| !v.is_finite() || v.abs().max_element() > CREASE_RANGE)
    {
        return pairs_below(&n, &n, c, true);
    }
    let mut nodes = Vec::with_capacity(2 * n.len().div_ceil(CREASE_LEAF));
    kd_build(&mut n, 0, &mut nodes);
    let c64 = f64::from(c);
    let mut stack = vec![(0u32, 0u32)];
    while let Some((a, b)) = stack.pop() {
        let (na, nb) = (&nodes[a as usize], &nodes[b as usize]);
        let (lo, hi, mag) = dot_range(na, nb);
        let err = (DOT_REL + SUM_REL) * mag + DOT_ABS;
        if lo - err >= c64 {
            continue;
        }
        if hi + err < c64 && (a != b || na.len() > 1) {
            return true;
        }
        if a == b {
            match na.children {
                Some([l, r]) => stack.extend([(l, l), (r, r), (l, r)]),
                None if pairs_below(na.members(&n), na.members(&n), c, true) => return true,
                None => {}
            }
            continue;
        }
        let split_a = match (na.children, nb.children) {
            (None, None) => {
                if pairs_below(na.members(&n), nb.members(&n), c, false) {
                    return true;
                }
                continue;
            }
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (Some(_), Some(_)) => na.len() >= nb.len(),
        };
        match (split_a, na.children, nb.children) {
            (true, Some([l, r]), _) => stack.extend([(l, b), (r, b)]),
            (false, _, Some([l, r])) => stack.extend([(a, l), (a, r)]),
            _ => {}
        }
    }
    false
}

/// Whether a pair of `a` × `b` (`i < j` within one list when `same`) has a dot product below
/// `c`.
fn pairs_below(a: &[Vec3], b: &[Vec3], c: f32, same: bool) -> bool {
    a.iter().enumerate().any(|(i, x)| {
        let b = if same { &b[i + 1..] } else { b };
        b.iter().any(|y| x.dot(*y) < c)
    })
}

/// A node of [`crease_among`]'s k-d tree: the bounding box of its members (a range of the
/// reordered normals) and its children.
struct KdNode {
    lo: [f64; 3],
    hi: [f64; 3],
    start: u32,
    end: u32,
    children: Option<[u32; 2]>,
}

impl KdNode {
    fn len(&self) -> usize {
        (self.end - self.start) as usize
    }
    fn members<'a>(&self, n: &'a [Vec3]) -> &'a [Vec3] {
        &n[self.start as usize..self.end as usize]
    }
}

/// Builds the subtree over `pts` (which start at `offset` in the whole list), reordering them:
/// median splits along the widest axis, leaves of at most [`CREASE_LEAF`]. Returns its root.
fn kd_build(pts: &mut [Vec3], offset: usize, nodes: &mut Vec<KdNode>) -> u32 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pts.iter() {
        for (i, x) in p.to_array().into_iter().enumerate() {
            lo[i] = lo[i].min(f64::from(x));
            hi[i] = hi[i].max(f64::from(x));
        }
    }
    let me = nodes.len() as u32;
    nodes.push(KdNode {
        lo,
        hi,
        start: offset as u32,
        end: (offset + pts.len()) as u32,
        children: None,
    });
    if pts.len() > CREASE_LEAF {
        let axis = (0..3)
            .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
            .unwrap_or(0);
        let mid = pts.len() / 2;
        pts.select_nth_unstable_by(mid, |p, q| p[axis].total_cmp(&q[axis]));
        let (l, r) = pts.split_at_mut(mid);
        let left = kd_build(l, offset, nodes);
        let right = kd_build(r, offset + mid, nodes);
        nodes[me as usize].children = Some([left, right]);
    }
    me
}

/// The range `[lo, hi]` of the exact dot products `x·y`, `x` in `a`'s box and `y` in `b`'s
/// (computed in `f64`: each product of `f32` bounds is exact, each sum of three is within
/// [`SUM_REL`] of the magnitude), and that magnitude `Σ max |x_i y_i|`.
fn dot_range(a: &KdNode, b: &KdNode) -> (f64, f64, f64) {
    let (mut lo, mut hi, mut mag) = (0.0, 0.0, 0.0);
    for i in 0..3 {
        let p = [
            a.lo[i] * b.lo[i],
            a.lo[i] * b.hi[i],
            a.hi[i] * b.lo[i],
            a.hi[i] * b.hi[i],
        ];
        lo += p.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        hi += p.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        mag += p.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    }
    (lo, hi, mag)
}

/// Area-weighted average of the face normals around each welded vertex (unit length, zero for a
/// vertex without non-degenerate faces): the normal at which stroke darkness is sampled.
///
/// `out` is resized to `topo.welded_positions.len()`. Vertices that `topo.weld` or the mesh
/// index out of range are skipped.
pub fn welded_vertex_normals(mesh: &Mesh, topo: &Topology, out: &mut Vec<Vec3>) {
    let nv = topo.welded_positions.len();
    // Faces in a fixed number of chunks (not one per thread, so the sums, and the result, do
    // not depend on the thread count), each summed into its own array, then added in order.
    const CHUNKS: usize = 4;
    let chunk = mesh.indices.len().div_ceil(CHUNKS).max(1);
    let accumulate = |(k, tris): (usize, &[[u32; 3]])| {
        let mut acc = vec![Vec3::ZERO; nv];
        for (j, tri) in tris.iter().enumerate() {
            let Some(&n) = topo.face_normals.get(k * chunk + j) else {
                continue;
            };
            let w = tri.map(|i| topo.weld.get(i as usize).copied());
            let p = tri.map(|i| mesh.positions.get(i as usize).copied());
            let (Some(a), Some(b), Some(c)) = (p[0], p[1], p[2]) else {
                continue;
            };
            let area = (b - a).cross(c - a).length();
            for id in w.into_iter().flatten() {
                if let Some(o) = acc.get_mut(id as usize) {
                    *o += n * area;
                }
            }
        }
        acc
    };
    let partial: Vec<Vec<Vec3>> = if mesh.indices.len() < 1 << 16 {
        mesh.indices
            .chunks(chunk)
            .enumerate()
            .map(accumulate)
            .collect()
    } else {
        mesh.indices
            .par_chunks(chunk)
            .enumerate()
            .map(accumulate)
            .collect()
    };
    out.clear();
    out.resize(nv, Vec3::ZERO);
    out.par_iter_mut().enumerate().for_each(|(v, o)| {
        let sum = partial.iter().fold(Vec3::ZERO, |s, p| {
            s + p.get(v).copied().unwrap_or(Vec3::ZERO)
        });
        *o = sum.normalize_or_zero();
    });
}

/// One stroke of a [`StrokeSet`]: a run of welded vertex ids and of the edges between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StrokeRange {
    /// First point, an index into [`StrokeSet::vertices`].
    pub start: u32,
    /// Number of points (at least 2; a closed stroke does not repeat its first point).
    pub len: u32,
    /// First segment, an index into [`StrokeSet::edges`]; there are `len - 1` segments for an
    /// open stroke and `len` for a closed one (the last joins the last point to the first).
    pub edge_start: u32,
    /// Whether the stroke returns to its first point.
    pub closed: bool,
    /// The chaining class: the [`LineKinds::primary`] type shared by all its edges.
    pub kind: LineKinds,
}

impl StrokeRange {
    /// Number of segments (`len - 1` when open, `len` when closed).
    pub fn segment_count(&self) -> usize {
        if self.closed {
            self.len as usize
        } else {
            (self.len as usize).saturating_sub(1)
        }
    }
}

/// Chained strokes in flat buffers (reused by [`Chainer::chain`]).
///
/// 3D positions of a stroke's points are `topo.welded_positions[v]` for each `v` of
/// [`StrokeSet::points`]; [`StrokeSet::segment_edges`] gives the topology edge of each segment,
/// so a later pass can split strokes at visibility changes along edges.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StrokeSet {
    /// Welded vertex ids of all strokes, stroke after stroke.
    pub vertices: Vec<u32>,
    /// Topology edge id of every segment, stroke after stroke.
    pub edges: Vec<u32>,
    /// The strokes.
    pub strokes: Vec<StrokeRange>,
}

impl StrokeSet {
    /// Empties the set, keeping its capacity.
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.edges.clear();
        self.strokes.clear();
    }

    /// The welded vertex ids of stroke `s` (empty when `s` is out of range).
    pub fn points(&self, s: usize) -> &[u32] {
        self.strokes
            .get(s)
            .and_then(|r| {
                self.vertices
                    .get(r.start as usize..r.start as usize + r.len as usize)
            })
            .unwrap_or(&[])
    }

    /// The topology edge ids of stroke `s`'s segments (empty when `s` is out of range).
    pub fn segment_edges(&self, s: usize) -> &[u32] {
        self.strokes
            .get(s)
            .and_then(|r| {
                let a = r.edge_start as usize;
                self.edges.get(a..a + r.segment_count())
            })
            .unwrap_or(&[])
    }
}

/// Reusable chainer: joins line edges into polylines through vertices where exactly two edges of
/// the same class ([`LineKinds::primary`]) meet.
///
/// Chains stop at vertices where 1 or 3+ edges of their class meet; a chain that comes back to
/// its start is closed. Grouping by class lets a silhouette run straight through a vertex where a
/// crease ends. The output depends only on the set of input edges (not their order): open chains
/// start, in increasing edge id order, from their smallest-id edge's end vertex; the remaining
/// loops start at their smallest edge id's first vertex.
///
/// Linear in the number of line edges, however many of them meet at one vertex (class degrees
/// are counted once; a vertex is passed through at most twice per class).
#[derive(Debug, Default)]
pub struct Chainer {
    /// Welded vertex → local vertex id (`u32::MAX` when unused); reset after each call.
    local: Vec<u32>,
    /// Welded ids of local vertices.
    touched: Vec<u32>,
    /// CSR offsets of incident line edges per local vertex.
    offsets: Vec<u32>,
    /// Incident line-edge slots (indices into `order`), grouped by local vertex.
    adj: Vec<u32>,
    /// Local endpoints per slot.
    ends: Vec<[u32; 2]>,
    /// Per local vertex, its incident line edges by class ([`class_index`]), so that a
    /// vertex's class degree costs O(1) however many edges meet there.
    class_count: Vec<[u32; CLASSES]>,
    /// Input indices sorted by edge id, deduplicated.
    order: Vec<(u32, LineKinds)>,
    visited: Vec<bool>,
}

impl Chainer {
    /// An empty chainer; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Chains `lines` (edges of `topo`) into `out`, replacing its contents.
    ///
    /// Every distinct input edge ends up in exactly one stroke; duplicates in `lines` are merged
    /// (their kinds OR-ed). An edge whose two welded ends coincide becomes its own open stroke.
    ///
    /// # Errors
    /// [`LinesError::EdgeOutOfRange`] when an entry names an edge the topology does not have;
    /// `out` is then left empty.
    pub fn chain(
        &mut self,
        lines: &[LineEdge],
        topo: &Topology,
        out: &mut StrokeSet,
    ) -> Result<(), LinesError> {
        out.clear();
        self.order.clear();
        for (index, l) in lines.iter().enumerate() {
            if l.edge as usize >= topo.edges.len() {
                return Err(LinesError::EdgeOutOfRange {
                    index,
                    edge: l.edge,
                    count: topo.edges.len(),
                });
            }
            self.order.push((l.edge, l.kinds));
        }
        self.order.sort_unstable_by_key(|&(e, _)| e);
        self.order.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.1 |= b.1;
                true
            } else {
                false
            }
        });

        // Local vertex ids and CSR adjacency.
        self.touched.clear();
        self.ends.clear();
        for &(e, _) in &self.order {
            let [a, b] = topo.edges[e as usize];
            let mut loc = |v: u32| {
                let v = v as usize;
                if v >= self.local.len() {
                    self.local.resize(v + 1, u32::MAX);
                }
                if self.local[v] == u32::MAX {
                    self.local[v] = self.touched.len() as u32;
                    self.touched.push(v as u32);
                }
                self.local[v]
            };
            let la = loc(a);
            let lb = loc(b);
            self.ends.push([la, lb]);
        }
        let nv = self.touched.len();
        self.offsets.clear();
        self.offsets.resize(nv + 1, 0);
        self.class_count.clear();
        self.class_count.resize(nv, [0; CLASSES]);
        for (&[a, b], &(_, kinds)) in self.ends.iter().zip(&self.order) {
            if a != b {
                self.offsets[a as usize + 1] += 1;
                self.offsets[b as usize + 1] += 1;
                let k = class_index(kinds.primary());
                self.class_count[a as usize][k] += 1;
                self.class_count[b as usize][k] += 1;
            }
        }
        for i in 0..nv {
            self.offsets[i + 1] += self.offsets[i];
        }
        self.adj.clear();
        self.adj.resize(self.offsets[nv] as usize, 0);
        // Fill using offsets[v] as a cursor, then shift back.
        for (slot, &[a, b]) in self.ends.iter().enumerate() {
            if a != b {
                for v in [a, b] {
                    let c = &mut self.offsets[v as usize];
                    self.adj[*c as usize] = slot as u32;
                    *c += 1;
                }
            }
        }
        for i in (1..=nv).rev() {
            self.offsets[i] = self.offsets[i - 1];
        }
        self.offsets[0] = 0;

        self.visited.clear();
        self.visited.resize(self.order.len(), false);

        // Self-loop edges: their own strokes.
        for slot in 0..self.order.len() {
            let [a, b] = self.ends[slot];
            if a == b {
                self.visited[slot] = true;
                let w = self.touched[a as usize];
                push_stroke(out, &[w, w], &[self.order[slot].0], false, self.class(slot));
            }
        }
        // Open chains from vertices whose class degree is not 2.
        for slot in 0..self.order.len() {
            if self.visited[slot] {
                continue;
            }
            let class = self.class(slot);
            for v in self.ends[slot] {
                if !self.visited[slot] && self.class_degree(v, class) != 2 {
                    self.walk(v, slot, out);
                }
            }
        }
        // What is left are loops through degree-2 vertices.
        for slot in 0..self.order.len() {
            if !self.visited[slot] {
                self.walk(self.ends[slot][0], slot, out);
            }
        }

        for &w in &self.touched {
            self.local[w as usize] = u32::MAX;
        }
        Ok(())
    }

    fn class(&self, slot: usize) -> LineKinds {
        self.order[slot].1.primary()
    }

    fn incident(&self, v: u32) -> &[u32] {
        &self.adj[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    fn class_degree(&self, v: u32, class: LineKinds) -> usize {
        self.class_count[v as usize][class_index(class)] as usize
    }

    /// Walks from local vertex `start` along `slot`, appending one stroke.
    fn walk(&mut self, start: u32, first: usize, out: &mut StrokeSet) {
        let class = self.class(first);
        let start_idx = out.vertices.len() as u32;
        let edge_start = out.edges.len() as u32;
        out.vertices.push(self.touched[start as usize]);
        let (mut cur, mut slot) = (start, first);
        let mut closed = false;
        loop {
            self.visited[slot] = true;
            out.edges.push(self.order[slot].0);
            let [a, b] = self.ends[slot];
            let next = if a == cur { b } else { a };
            if next == start {
                closed = true;
                break;
            }
            out.vertices.push(self.touched[next as usize]);
            if self.class_degree(next, class) != 2 {
                break;
            }
            let other = self
                .incident(next)
                .iter()
                .copied()
                .find(|&s| s as usize != slot && self.class(s as usize) == class);
            match other {
                Some(s) if !self.visited[s as usize] => {
                    cur = next;
                    slot = s as usize;
                }
                _ => break,
            }
        }
        out.strokes.push(StrokeRange {
            start: start_idx,
            len: out.vertices.len() as u32 - start_idx,
            edge_start,
            closed,
            kind: class,
        });
    }
}

/// Chaining classes: the four single types and the empty set.
const CLASSES: usize = 5;

/// The index of a chaining class ([`LineKinds::primary`]) in `0..CLASSES`.
fn class_index(class: LineKinds) -> usize {
    (class.0.trailing_zeros() as usize).min(CLASSES - 1)
}

fn push_stroke(out: &mut StrokeSet, pts: &[u32], edges: &[u32], closed: bool, kind: LineKinds) {
    let start = out.vertices.len() as u32;
    let edge_start = out.edges.len() as u32;
    out.vertices.extend_from_slice(pts);
    out.edges.extend_from_slice(edges);
    out.strokes.push(StrokeRange {
        start,
        len: pts.len() as u32,
        edge_start,
        closed,
        kind,
    });
}
