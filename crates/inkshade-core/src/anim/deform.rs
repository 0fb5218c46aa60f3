//! Writing a pose into a prepared mesh and its topology.
//!
//! [`prepare`](crate::topology::prepare) keeps the loaded mesh's vertex numbering and only
//! appends vertices (copies split at creases while generating normals), so prepared vertex
//! `i < n` is loaded vertex `i`, and each appended vertex is a bit-exact copy (position, uv,
//! colour) of one of them, found once by hashing. A frame then:
//! 1. evaluates the rig's vertices ([`super::vertices::evaluate`]);
//! 2. copies them to the prepared vertices, through the model's [`Rescale`];
//! 3. recomputes the face normals and welded positions ([`Topology::refresh_positions`]),
//!    which gives the topology a new generation;
//! 4. recomputes the vertex normals: a file's normals are skinned with the vertices; generated
//!    ones are recomputed as prepare made them, angle-weighted face normals around each
//!    vertex. A vertex that was smooth at rest (its normal the average over its whole welded
//!    vertex, across UV seams) takes the average over its welded vertex again; one split at a
//!    crease averages the faces whose corners use it.
//!
//! Every pass is parallel over vertices or faces except the scatter of the welded sums.

use glam::Vec3;

use super::Rig;
use super::pose::Pose;
use super::vertices;
use crate::io::FxHashMap;
use crate::mesh::Mesh;
use crate::par::prelude::*;
use crate::rescale::Rescale;
use crate::topology::normals::corner_angle;
use crate::topology::{Prepared, Topology};

/// A render vertex whose rest normal is within this cosine of its welded vertex's smooth
/// normal counts as smooth.
const SMOOTH_COS: f32 = 0.9995;

/// What a frame needs to update a prepared mesh from a rig, computed once.
#[derive(Clone, Debug)]
pub struct Deformer {
    /// The rig vertex of each prepared vertex.
    source: Vec<u32>,
    /// Whether the file's normals are skinned (else generated ones are recomputed).
    file_normals: bool,
    /// Render vertex -> corners (`3 * face + k`), CSR.
    corner_start: Vec<u32>,
    corners: Vec<u32>,
    /// Whether each render vertex takes its welded vertex's smooth normal.
    smooth: Vec<bool>,
    rescale: Rescale,
    scratch_p: Vec<Vec3>,
    scratch_n: Vec<Vec3>,
}

/// Bit pattern of a vertex's position, uv and colour, for finding copies.
type VertexKey = [u32; 9];

fn key(mesh: &Mesh, v: usize) -> VertexKey {
    let p = mesh.positions[v];
    let uv = mesh.uvs.as_ref().map_or(glam::Vec2::ZERO, |u| u[v]);
    let c = mesh.colors.as_ref().map_or(glam::Vec4::ZERO, |c| c[v]);
    [
        p.x.to_bits(),
        p.y.to_bits(),
        p.z.to_bits(),
        uv.x.to_bits(),
        uv.y.to_bits(),
        c.x.to_bits(),
        c.y.to_bits(),
        c.z.to_bits(),
        c.w.to_bits(),
    ]
}

impl Deformer {
    /// The deformer for `prepared`, the prepared mesh of the model `rig` animates, rendered
    /// with `rescale` (the identity unless the model's coordinates were changed).
    ///
    /// # Errors
    /// A message when the prepared mesh does not come from the rig's mesh (fewer vertices,
    /// or an appended vertex that copies none of the loaded ones).
    pub fn new(rig: &Rig, prepared: &Prepared, rescale: Rescale) -> Result<Self, String> {
        let mesh = &prepared.mesh;
        let n = rig.vertex_count;
        let total = mesh.positions.len();
        if total < n || n > u32::MAX as usize {
            return Err(format!(
                "the prepared mesh has {total} vertices, fewer than the {n} the animation moves"
            ));
        }
        let mut source: Vec<u32> = (0..n as u32).collect();
        if total > n {
            let mut first: FxHashMap<VertexKey, u32> = FxHashMap::default();
            for v in n..total {
                first.insert(key(mesh, v), u32::MAX);
            }
            for v in 0..n {
                if let Some(slot) = first.get_mut(&key(mesh, v))
                    && *slot == u32::MAX
                {
                    *slot = v as u32;
                }
            }
            for v in n..total {
                match first.get(&key(mesh, v)) {
                    Some(&s) if s != u32::MAX => source.push(s),
                    _ => {
                        return Err(format!(
                            "prepared vertex {v} copies none of the model's {n} vertices"
                        ));
                    }
                }
            }
        }
        let file_normals =
            !prepared.report.normals_generated && rig.parts.iter().all(|p| p.normals.is_some());
        // Vertex -> corner CSR.
        let mut count = vec![0u32; total + 1];
        for &i in mesh.indices.iter().flatten() {
            count[i as usize + 1] += 1;
        }
        for k in 1..count.len() {
            count[k] += count[k - 1];
        }
        let corner_start = count;
        let mut fill = corner_start.clone();
        let mut corners = vec![0u32; 3 * mesh.indices.len()];
        for (c, &i) in mesh.indices.iter().flatten().enumerate() {
            corners[fill[i as usize] as usize] = c as u32;
            fill[i as usize] += 1;
        }
        let mut d = Deformer {
            source,
            file_normals,
            corner_start,
            corners,
            smooth: Vec::new(),
            rescale,
            scratch_p: vec![Vec3::ZERO; n],
            scratch_n: vec![Vec3::ZERO; n],
        };
        if !file_normals {
            // Which vertices are smooth, judged from the rest pose as prepare left it.
            let rest = mesh.normals.as_deref().unwrap_or(&[]);
            let (own, welded) = d.normal_sums(mesh, &prepared.topology);
            d.smooth = (0..total)
                .map(|v| {
                    let w = prepared.topology.weld[v] as usize;
                    let s = welded[w].normalize_or_zero();
                    let r = rest.get(v).copied().unwrap_or(own[v].normalize_or_zero());
                    s != Vec3::ZERO && s.dot(r) >= SMOOTH_COS
                })
                .collect();
        }
        Ok(d)
    }

    /// Per render vertex, the angle-weighted sum of the face normals of its corners, and the
    /// same summed per welded vertex.
    fn normal_sums(&self, mesh: &Mesh, topo: &Topology) -> (Vec<Vec3>, Vec<Vec3>) {
        let angles: Vec<[f32; 3]> = mesh
            .indices
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                [
                    corner_angle(a, b, c),
                    corner_angle(b, c, a),
                    corner_angle(c, a, b),
                ]
            })
            .collect();
        let own: Vec<Vec3> = self
            .corner_start
            .par_windows(2)
            .map(|w| {
                self.corners[w[0] as usize..w[1] as usize]
                    .iter()
                    .map(|&c| {
                        let (f, k) = (c as usize / 3, c as usize % 3);
                        topo.face_normals[f] * angles[f][k]
                    })
                    .sum()
            })
            .collect();
        let mut welded = vec![Vec3::ZERO; topo.welded_positions.len()];
        for (v, s) in own.iter().enumerate() {
            if let Some(slot) = topo.weld.get(v).and_then(|&w| welded.get_mut(w as usize)) {
                *slot += *s;
            }
        }
        (own, welded)
    }

    /// Writes `rig` at `pose` into `mesh` and `topo` (the prepared mesh this deformer was made
    /// for): positions, face normals, welded positions and vertex normals; `topo` gets a new
    /// generation.
    pub fn apply(&mut self, rig: &Rig, pose: &Pose, mesh: &mut Mesh, topo: &mut Topology) {
        let want_n = self.file_normals;
        vertices::evaluate(
            rig,
            pose,
            &mut self.scratch_p,
            want_n.then_some(self.scratch_n.as_mut_slice()),
        );
        let (scratch_p, source) = (&self.scratch_p, &self.source);
        let Rescale { offset, scale } = self.rescale;
        let identity = self.rescale.is_identity();
        mesh.positions
            .par_iter_mut()
            .zip(source.par_iter())
            .for_each(|(p, &s)| {
                let q = scratch_p[s as usize];
                *p = if identity {
                    q
                } else {
                    ((q.as_dvec3() - offset) * scale).as_vec3()
                };
            });
        topo.refresh_positions(mesh);
        let total = mesh.positions.len();
        if want_n {
            let scratch_n = &self.scratch_n;
            let normals = mesh.normals.get_or_insert_with(|| vec![Vec3::Z; total]);
            normals
                .par_iter_mut()
                .zip(source.par_iter())
                .for_each(|(n, &s)| {
                    if let Some(u) = scratch_n[s as usize].try_normalize() {
                        *n = u;
                    }
                });
        } else if mesh.normals.is_some() {
            let (own, welded) = self.normal_sums(mesh, topo);
            let smooth = &self.smooth;
            let weld = &topo.weld;
            if let Some(normals) = mesh.normals.as_mut() {
                normals.par_iter_mut().enumerate().for_each(|(v, n)| {
                    let sum = if smooth.get(v).copied().unwrap_or(false) {
                        welded[weld[v] as usize]
                    } else {
                        own[v]
                    };
                    if let Some(u) = sum.try_normalize() {
                        *n = u;
                    }
                });
            }
        }
    }
}
