//! The per-frame extraction, [`LineExtractor`].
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
//! the same edge set, in the same order, as the plain rule
//! ([`brute_force_silhouettes`](super::brute_force_silhouettes)); [`LineExtractor::stats`] tells
//! how much was skipped.

use crate::par::prelude::*;

use super::clusters;
use super::creases::static_kinds;
use super::reference::crease_cos;
use super::{
    LineEdge, LineKinds, LineOptions, LinesError, Viewpoint, check_topology, face_plane,
    facing_code, is_silhouette, view_vector,
};
use crate::mesh::Mesh;
use crate::topology::{Generation, Topology};

/// What the clusters were built from, a mismatch triggers a rebuild: the topology's
/// generation (see [`Topology::generation`]), and the buffers' lengths as a cheap guard against
/// a mesh paired with another mesh's topology.
#[derive(Clone, Copy, Debug, PartialEq)]
struct GeometryKey {
    generation: Generation,
    positions: usize,
    indices: usize,
    edges: usize,
}

impl GeometryKey {
    fn new(mesh: &Mesh, topo: &Topology) -> Self {
        Self {
            generation: topo.generation,
            positions: mesh.positions.len(),
            indices: mesh.indices.len(),
            edges: topo.edges.len(),
        }
    }
}

/// What the view-independent lines were built from; a mismatch triggers a rebuild.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StaticKey {
    geometry: GeometryKey,
    materials: usize,
    crease_angle_bits: u32,
    mask: LineKinds,
}

impl StaticKey {
    fn new(mesh: &Mesh, topo: &Topology, opts: &LineOptions) -> Self {
        Self {
            geometry: GeometryKey::new(mesh, topo),
            materials: mesh.material_ids.len(),
            crease_angle_bits: opts.crease_angle_deg.to_bits(),
            mask: opts.types.mask().intersection(LineKinds::EDGE_TYPES),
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
/// tested face by face, with exactly the per-face rule of the [`lines`](super) docs. The result is
/// therefore identical to testing every face and every edge
/// ([`brute_force_silhouettes`](super::brute_force_silhouettes)).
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
/// computed by [`LineExtractor::prepare_static`], called automatically when the topology's
/// [`generation`](Topology::generation) or the options change (a change of options alone keeps
/// the clusters). **After editing positions or topology in place** (e.g. a deforming mesh), call
/// [`Topology::touch`] or this method yourself.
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
        let static_mask = LineKinds(mask.0 & LineKinds::EDGE_TYPES.0 & !LineKinds::SILHOUETTE.0);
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
    /// [`brute_force_silhouettes`](super::brute_force_silhouettes) merged with the view-independent
    /// lines.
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
