//! Edge -> face adjacency over welded vertices.
//!
//! Half-edges are bucketed by their smaller welded vertex with a counting sort (linear, and the
//! buckets are tiny: about three half-edges per vertex), then each bucket is sorted by
//! `(larger vertex, half-edge id)` in parallel. Equal larger vertices in a bucket form one edge, so
//! edges come out sorted by `[smaller, larger]` and each edge's faces by triangle id.

use std::sync::atomic::{AtomicU32, Ordering};

use crate::par::prelude::*;

use super::buckets::{par_buckets, prefix};

/// Edge adjacency, with the half-edge ids the orientation pass needs.
pub(crate) struct Adjacency {
    /// Each edge's welded vertex ids, smaller first.
    pub edges: Vec<[u32; 2]>,
    /// CSR offsets into `edge_faces` / `halfedges`.
    pub edge_face_start: Vec<u32>,
    /// Triangle of each CSR entry.
    pub edge_faces: Vec<u32>,
    /// Edge ids of each triangle's edges `(a,b)`, `(b,c)`, `(c,a)`.
    pub face_edges: Vec<[u32; 3]>,
    /// For each half-edge of a manifold edge: `other half-edge << 1 | same direction`, where
    /// "same direction" means both triangles traverse the edge the same way; `u32::MAX` for a
    /// boundary or non-manifold edge. Read with relaxed loads (filled in parallel).
    pub opposite: Vec<AtomicU32>,
}

/// The undirected key of edge `k` of triangle `t`: `(smaller, larger)` welded id.
pub(crate) fn edge_key(t: &[u32; 3], k: usize) -> (u32, u32) {
    let (a, b) = (t[k], t[(k + 1) % 3]);
    (a.min(b), a.max(b))
}

/// Builds the adjacency of triangles `wf` (welded ids, each `< nw`). `wf.len()` must be at most
/// [`super::MAX_TRIANGLES`].
pub(crate) fn build(wf: &[[u32; 3]], nw: usize) -> Adjacency {
    let mut count = vec![0u32; nw];
    for t in wf {
        for k in 0..3 {
            count[edge_key(t, k).0 as usize] += 1;
        }
    }
    let start = prefix(&count);
    drop(count);

    // Entry: larger vertex in the high half, half-edge id in the low half, so that sorting a
    // bucket groups its edges and orders each edge's faces.
    let mut entries = vec![0u64; 3 * wf.len()];
    let mut fill: Vec<u32> = start[..nw].to_vec();
    for (f, t) in wf.iter().enumerate() {
        for k in 0..3 {
            let (lo, hi) = edge_key(t, k);
            let slot = &mut fill[lo as usize];
            entries[*slot as usize] = ((hi as u64) << 32) | (3 * f + k) as u64;
            *slot += 1;
        }
    }
    drop(fill);
    par_buckets(&start, &mut entries, |_, bucket| bucket.sort_unstable());

    let mut edges: Vec<[u32; 2]> = Vec::with_capacity(entries.len() / 2 + 1);
    let mut edge_face_start: Vec<u32> = Vec::with_capacity(entries.len() / 2 + 2);
    let mut vertex_edge_start: Vec<u32> = Vec::with_capacity(nw + 1);
    for v in 0..nw {
        vertex_edge_start.push(edges.len() as u32);
        let (s, e) = (start[v] as usize, start[v + 1] as usize);
        let mut prev = None;
        for (i, &x) in entries[s..e].iter().enumerate() {
            let hi = (x >> 32) as u32;
            if prev != Some(hi) {
                edges.push([v as u32, hi]);
                edge_face_start.push((s + i) as u32);
                prev = Some(hi);
            }
        }
    }
    vertex_edge_start.push(edges.len() as u32);
    edge_face_start.push(entries.len() as u32);

    // Half-edge `3 * triangle + k` of each CSR entry (`k`: the edge from corner `k` to `k + 1`).
    let halfedges: Vec<u32> = entries.par_iter().map(|&x| x as u32).collect();
    drop(entries);
    let edge_faces: Vec<u32> = halfedges.par_iter().map(|&h| h / 3).collect();
    let face_edges: Vec<[u32; 3]> = wf
        .par_iter()
        .map(|t| {
            [0, 1, 2].map(|k| {
                let (lo, hi) = edge_key(t, k);
                let s = vertex_edge_start[lo as usize] as usize;
                let e = vertex_edge_start[lo as usize + 1] as usize;
                // The edge exists: this half-edge created it. Buckets hold a few edges.
                let j = edges[s..e].partition_point(|edge| edge[1] < hi);
                (s + j) as u32
            })
        })
        .collect();
    let opposite: Vec<AtomicU32> = (0..halfedges.len())
        .into_par_iter()
        .map(|_| AtomicU32::new(u32::MAX))
        .collect();
    let forward = |h: u32| {
        let t = &wf[h as usize / 3];
        let k = h as usize % 3;
        t[k] <= t[(k + 1) % 3]
    };
    edge_face_start.par_windows(2).for_each(|w| {
        if w[1] - w[0] == 2 {
            let (h0, h1) = (halfedges[w[0] as usize], halfedges[w[0] as usize + 1]);
            let same = (forward(h0) == forward(h1)) as u32;
            opposite[h0 as usize].store((h1 << 1) | same, Ordering::Relaxed);
            opposite[h1 as usize].store((h0 << 1) | same, Ordering::Relaxed);
        }
    });
    Adjacency {
        opposite,
        edges,
        edge_face_start,
        edge_faces,
        face_edges,
    }
}
