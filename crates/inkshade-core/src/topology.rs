//! Mesh topology for line extraction: position welding, edge -> face adjacency, consistent
//! orientation, face and vertex normals, and the clean-up of degenerate input.
//!
//! Welding is for adjacency only: the render mesh keeps its own vertices (seams, UV splits,
//! flat-shaded exports), and [`Topology::weld`] maps each of them to its welded vertex.

use glam::Vec3;

use crate::mesh::Mesh;

/// Edge -> faces adjacency over welded vertices.
///
/// Edges are undirected and unique. The faces of edge `e` are
/// `edge_faces[edge_face_start[e] as usize..edge_face_start[e + 1] as usize]`
/// (see [`Topology::faces_of`]): one face for a boundary edge, two for an interior manifold edge,
/// more for a non-manifold edge.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// For each mesh vertex, its welded vertex id.
    pub weld: Vec<u32>,
    /// Position of each welded vertex.
    pub welded_positions: Vec<Vec3>,
    /// Each edge's two welded vertex ids, smaller id first.
    pub edges: Vec<[u32; 2]>,
    /// CSR offsets into `edge_faces`, `edges.len() + 1` entries.
    pub edge_face_start: Vec<u32>,
    /// Triangle ids, grouped by edge.
    pub edge_faces: Vec<u32>,
    /// For each triangle `[a, b, c]`, the ids of its edges `(a,b)`, `(b,c)`, `(c,a)`.
    pub face_edges: Vec<[u32; 3]>,
    /// Unit normal of each triangle, after orientation.
    pub face_normals: Vec<Vec3>,
    /// Connected component of each triangle (connected through welded edges).
    pub face_component: Vec<u32>,
    /// Number of connected components.
    pub component_count: usize,
}

impl Topology {
    /// The triangles that share edge `e`.
    pub fn faces_of(&self, e: usize) -> &[u32] {
        let s = self.edge_face_start[e] as usize;
        let t = self.edge_face_start[e + 1] as usize;
        &self.edge_faces[s..t]
    }
}
