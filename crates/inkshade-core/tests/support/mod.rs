//! Test-only helpers shared by the line tests and benches: a small adjacency builder (exact
//! position welding, HashMap over welded edges) so the line code can be tested independently of
//! the topology stage, and small hand-made meshes.
#![allow(dead_code)]

use std::collections::HashMap;

use glam::Vec3;
use inkshade_core::mesh::{Material, Mesh};
use inkshade_core::topology::Topology;

/// Builds a [`Topology`] by welding positions equal after rounding to 1e-5 (the procedural
/// seams differ by float rounding); face normals follow the mesh's winding (the test meshes are
/// consistently oriented).
pub fn build_topology(mesh: &Mesh) -> Topology {
    let mut weld_map: HashMap<[i32; 3], u32> = HashMap::new();
    let mut topo = Topology::default();
    for p in &mesh.positions {
        let key = p.to_array().map(|c| (c * 1e5).round() as i32);
        let next = weld_map.len() as u32;
        let id = *weld_map.entry(key).or_insert_with(|| {
            topo.welded_positions.push(*p);
            next
        });
        topo.weld.push(id);
    }
    let mut edge_map: HashMap<(u32, u32), u32> = HashMap::new();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for (t, tri) in mesh.indices.iter().enumerate() {
        let w = tri.map(|i| topo.weld[i as usize]);
        let mut fe = [0u32; 3];
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let next = edge_map.len() as u32;
            let e = *edge_map.entry(key).or_insert_with(|| {
                topo.edges.push([key.0, key.1]);
                next
            });
            fe[k] = e;
            pairs.push((e, t as u32));
        }
        topo.face_edges.push(fe);
        let [a, b, c] = w.map(|i| topo.welded_positions[i as usize]);
        topo.face_normals
            .push((b - a).cross(c - a).normalize_or_zero());
        topo.face_component.push(0);
    }
    pairs.sort_unstable();
    pairs.dedup();
    topo.edge_face_start = vec![0; topo.edges.len() + 1];
    for &(e, _) in &pairs {
        topo.edge_face_start[e as usize + 1] += 1;
    }
    for i in 0..topo.edges.len() {
        topo.edge_face_start[i + 1] += topo.edge_face_start[i];
    }
    topo.edge_faces = pairs.iter().map(|&(_, f)| f).collect();
    topo.component_count = 1;
    topo
}

/// A mesh from positions and triangles with one material.
pub fn mesh_from(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        material_ids: vec![0; indices.len()],
        positions,
        indices,
        materials: vec![Material::default()],
        ..Mesh::default()
    }
}

/// An `n x n` quad grid on `[0, n]²` in the z = 0 plane, facing +Z.
pub fn grid(n: u32) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            positions.push(Vec3::new(j as f32, i as f32, 0.0));
        }
    }
    let w = n + 1;
    let mut indices = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * w + j;
            indices.push([a, a + 1, a + w + 1]);
            indices.push([a, a + w + 1, a + w]);
        }
    }
    mesh_from(positions, indices)
}

/// The length of the mesh's longest triangle edge.
pub fn max_edge_length(mesh: &Mesh) -> f32 {
    mesh.indices
        .iter()
        .flat_map(|t| {
            let p = t.map(|i| mesh.positions[i as usize]);
            [
                p[0].distance(p[1]),
                p[1].distance(p[2]),
                p[2].distance(p[0]),
            ]
        })
        .fold(0.0, f32::max)
}
