//! Mesh topology for line extraction: position welding, edge -> face adjacency, consistent
//! orientation, face and vertex normals, and the clean-up of degenerate and duplicated input.
//!
//! No stage is more than `O(n log n)` in how many faces share an edge or a vertex: one shared
//! by 100,000 faces (a polygon fanned over repeated corners, copies of one triangle) costs
//! what as many faces elsewhere cost (sorted buckets, a breadth-first search over manifold
//! edges only, crease splitting and hole patching with bounded work). Welding is linear too: a
//! weld cell crowded with distinct positions is welded as one cluster (see `weld.rs`).
//!
//! Welding is for adjacency only: the render mesh keeps its own vertices (seams, UV splits,
//! flat-shaded exports), and [`Topology::weld`] maps each of them to its welded vertex.
//!
//! [`prepare`] is the entry point for loaded meshes: it validates and cleans the mesh, welds it,
//! builds the adjacency, makes the winding consistent and outward, and generates vertex normals
//! where the file has none. [`Topology::build`] only computes the adjacency of a mesh as it is.

mod adjacency;
mod buckets;
pub mod caps;
pub(crate) mod normals;
mod orient;
mod prepare;
mod weld;

#[cfg(test)]
mod tests;

use glam::Vec3;

use crate::mesh::Mesh;

pub use caps::{CapRefusal, HoleCaps, MAX_HOLE_VERTICES, MAX_HOLES_PER_COMPONENT};
pub use prepare::{
    MeshError, PrepareOptions, PrepareReport, PrepareTimings, Prepared, prepare, prepare_timed,
};

/// The largest number of triangles the topology supports: half-edge ids `3 * triangle + corner`,
/// with one flag bit, must fit in 32 bits.
pub const MAX_TRIANGLES: usize = (u32::MAX / 6) as usize;

/// An identity for one state of a mesh and its [`Topology`], unique in the process.
///
/// Caches compare generations, never buffer addresses: an address can be reused by a new buffer
/// of the same length after the old one is freed, and a buffer edited in place keeps its address.
/// [`Generation::default`] is a fresh generation, like [`Generation::next`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Generation(u64);

impl Generation {
    /// A generation no other value in this process has had.
    pub fn next() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Generation(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

impl Default for Generation {
    fn default() -> Self {
        Generation::next()
    }
}

/// Edge -> faces adjacency over welded vertices.
///
/// Edges are undirected and unique. The faces of edge `e` are
/// `edge_faces[edge_face_start[e] as usize..edge_face_start[e + 1] as usize]`
/// (see [`Topology::faces_of`]): one face for a boundary edge, two for an interior manifold edge,
/// more for a non-manifold edge. Edges are sorted by their `[smaller, larger]` welded ids, and each
/// edge's faces by triangle id, so the result is deterministic.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// Which state of the mesh and its topology this is: caches built from them
    /// ([`crate::lines::LineExtractor`], [`crate::linework::Linework`]) are keyed by it. A new
    /// topology gets a new generation; **after editing the mesh or the topology in place, call
    /// [`Topology::touch`]** so that those caches rebuild.
    pub generation: Generation,
    /// For each mesh vertex, its welded vertex id.
    pub weld: Vec<u32>,
    /// Position of each welded vertex (the position of its lowest-numbered mesh vertex).
    ///
    /// Welded ids are numbered in the order their first mesh vertex appears; the welded vertices
    /// that triangles reference come first, then one id per unreferenced mesh vertex.
    pub welded_positions: Vec<Vec3>,
    /// Each edge's two welded vertex ids, smaller id first.
    pub edges: Vec<[u32; 2]>,
    /// CSR offsets into `edge_faces`, `edges.len() + 1` entries.
    pub edge_face_start: Vec<u32>,
    /// Triangle ids, grouped by edge.
    pub edge_faces: Vec<u32>,
    /// For each triangle `[a, b, c]`, the ids of its edges `(a,b)`, `(b,c)`, `(c,a)`.
    pub face_edges: Vec<[u32; 3]>,
    /// Unit normal of each triangle, after orientation (zero for a degenerate triangle).
    pub face_normals: Vec<Vec3>,
    /// Connected component of each triangle.
    ///
    /// Triangles are connected through manifold welded edges (edges with exactly two faces):
    /// winding can only be made consistent across those, and a non-manifold edge (a fin, or two
    /// parts touching along an edge) separates the parts it joins. This matches trimesh's
    /// face-adjacency components.
    pub face_component: Vec<u32>,
    /// Number of connected components.
    pub component_count: usize,
}

impl Topology {
    /// Marks the mesh or this topology as edited in place: a new [`Topology::generation`], so
    /// caches keyed by the old one rebuild.
    pub fn touch(&mut self) {
        self.generation = Generation::next();
    }

    /// Recomputes what depends on positions after `mesh`'s vertices moved with its triangles
    /// unchanged (an animation frame): the face normals, from the winding as it is, and the
    /// welded positions (each its lowest-numbered mesh vertex's); then [`Topology::touch`].
    /// The connectivity (welding, edges, components) is kept: moving vertices does not change
    /// which faces share an edge.
    pub fn refresh_positions(&mut self, mesh: &Mesh) {
        self.face_normals = normals::face_normals(&mesh.positions, &mesh.indices);
        for (v, &w) in self.weld.iter().enumerate().rev() {
            if let (Some(slot), Some(p)) = (
                self.welded_positions.get_mut(w as usize),
                mesh.positions.get(v),
            ) {
                *slot = *p;
            }
        }
        self.touch();
    }

    /// The triangles that share edge `e`.
    pub fn faces_of(&self, e: usize) -> &[u32] {
        let s = self.edge_face_start[e] as usize;
        let t = self.edge_face_start[e + 1] as usize;
        &self.edge_faces[s..t]
    }

    /// Number of boundary edges (edges used by exactly one triangle).
    pub fn boundary_edge_count(&self) -> usize {
        self.edge_face_start
            .windows(2)
            .filter(|w| w[1] - w[0] == 1)
            .count()
    }

    /// Number of non-manifold edges (edges used by more than two triangles).
    pub fn non_manifold_edge_count(&self) -> usize {
        self.edge_face_start
            .windows(2)
            .filter(|w| w[1] - w[0] > 2)
            .count()
    }

    /// Builds the topology of `mesh` as it is: welds positions closer than `weld_tolerance`
    /// times the bounding-box diagonal (`0` welds only identical positions; see
    /// [`PrepareOptions::weld_tolerance`] for the range), builds the edge adjacency and the
    /// components, and computes face normals from the winding as given. Nothing is flipped,
    /// dropped or generated; use [`prepare`] for that.
    ///
    /// The mesh should satisfy [`Mesh::validate`]. A mesh that does not still gets a topology
    /// without panicking: indices out of range all refer to one extra welded vertex at the
    /// origin, non-finite positions are not welded, and degenerate triangles (repeated welded
    /// vertices) produce self-loop edges `[a, a]` and edges that list the same face twice.
    ///
    /// # Panics
    /// If the mesh has more than [`MAX_TRIANGLES`] triangles (which [`prepare`] reports as
    /// [`MeshError::TooLarge`]).
    pub fn build(mesh: &Mesh, weld_tolerance: f32) -> Topology {
        assert!(
            mesh.indices.len() <= MAX_TRIANGLES,
            "Topology::build: {} triangles exceed the supported {MAX_TRIANGLES}",
            mesh.indices.len()
        );
        let n = mesh.positions.len();
        let mut candidate = vec![false; n];
        let mut out_of_range = false;
        for &i in mesh.indices.iter().flatten() {
            match candidate.get_mut(i as usize) {
                Some(c) => *c = true,
                None => out_of_range = true,
            }
        }
        for (c, p) in candidate.iter_mut().zip(&mesh.positions) {
            *c &= p.is_finite();
        }
        let welded = weld::weld(&mesh.positions, &candidate, weld_tolerance, &mesh.indices);
        let mut welded_positions = welded.positions;
        let phantom = welded_positions.len() as u32;
        if out_of_range {
            welded_positions.push(Vec3::ZERO);
        }
        let weld = welded.weld;
        let wf = prepare::welded_faces(&mesh.indices, &weld, phantom);
        let adj = adjacency::build(&wf, welded_positions.len());
        let orientation = orient::orient(&wf, &adj, &welded_positions, false);
        let face_normals = normals::face_normals(&mesh.positions, &mesh.indices);
        Topology::from_parts(weld, welded_positions, adj, face_normals, orientation)
    }

    /// Assembles a topology from the stages' outputs (shared by [`Topology::build`] and
    /// [`prepare`]).
    pub(crate) fn from_parts(
        weld: Vec<u32>,
        welded_positions: Vec<Vec3>,
        adj: adjacency::Adjacency,
        face_normals: Vec<Vec3>,
        orientation: orient::Orientation,
    ) -> Topology {
        Topology {
            generation: Generation::next(),
            weld,
            welded_positions,
            edges: adj.edges,
            edge_face_start: adj.edge_face_start,
            edge_faces: adj.edge_faces,
            face_edges: adj.face_edges,
            face_normals,
            face_component: orientation.face_component,
            component_count: orientation.component_count,
        }
    }
}
