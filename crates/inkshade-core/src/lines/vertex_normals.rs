//! Per-vertex normals of the welded mesh, for stroke darkness.

use crate::par::prelude::*;
use glam::Vec3;

use crate::mesh::Mesh;
use crate::topology::Topology;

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
