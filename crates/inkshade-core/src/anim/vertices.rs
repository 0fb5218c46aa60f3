//! A pose's vertices: morph targets, then skinning or the node's world transform, for every
//! vertex of every part, in parallel.
//!
//! For a vertex of a part placed by node `n` with bind-space position `p_0` and normal `n_0`:
//! morphs give `p = p_0 + Σ w_k Δp_k` (weights from node `n` at the pose); a skinned part then
//! moves it by its blended joint matrix `M` ([`SkinWeights::blend`]), any other part by
//! `world(n)`. Normals go through the inverse transpose of the same matrix's linear part, and
//! are normalised.

use glam::{Mat3, Mat4, Vec3};

use super::Rig;
use super::pose::Pose;
use super::skin::SkinWeights;
use crate::par::prelude::*;

/// Vertices per parallel task.
const CHUNK: usize = 4096;

/// The linear part of `m` for normals: its inverse transpose, or `m`'s own linear part when it
/// is singular.
fn normal_matrix(m: &Mat4) -> Mat3 {
    let l = Mat3::from_mat4(*m);
    let det = l.determinant();
    if det.abs() > 1e-30 && det.is_finite() {
        l.inverse().transpose()
    } else {
        l
    }
}

/// Writes the positions (and, when `normals` is given and the part has them, the normals) of
/// every vertex of `rig` at `pose`. `positions` and `normals` have [`Rig::vertex_count`]
/// entries; vertices of no part are left as they are.
pub fn evaluate(rig: &Rig, pose: &Pose, positions: &mut [Vec3], mut normals: Option<&mut [Vec3]>) {
    let joint_mats: Vec<Vec<Mat4>> = rig
        .skins
        .iter()
        .map(|s| s.joint_matrices(&pose.world))
        .collect();
    for part in &rig.parts {
        let n = part.positions.len();
        let range = part.first_vertex..part.first_vertex + n;
        let Some(out_p) = positions.get_mut(range.clone()) else {
            continue;
        };
        let out_n = normals
            .as_deref_mut()
            .and_then(|nr| nr.get_mut(range))
            .filter(|_| part.normals.is_some());
        let weights: &[f32] = pose.weights.get(part.node).map_or(&[], Vec::as_slice);
        let world = pose.world.get(part.node).copied().unwrap_or(Mat4::IDENTITY);
        let skin: Option<(&SkinWeights, &[Mat4])> = part
            .skin
            .as_ref()
            .and_then(|(s, w)| Some((w.as_ref(), joint_mats.get(*s)?.as_slice())));
        let world_n = normal_matrix(&world);
        let bind_p = part.positions.as_slice();
        let bind_n = part.normals.as_deref().map(Vec::as_slice);
        let targets = part.targets.as_slice();
        let vertex = |v: usize, p: &mut Vec3, nrm: Option<&mut Vec3>| {
            let mut q = bind_p[v];
            let mut m = bind_n.map(|b| b[v]);
            super::morph::apply(targets, weights, v, &mut q, m.as_mut());
            let (pm, nm) = match skin {
                Some((sw, mats)) if v < sw.len() => {
                    let b = sw.blend(v, mats);
                    (b, normal_matrix(&b))
                }
                _ => (world, world_n),
            };
            *p = pm.transform_point3(q);
            if let (Some(out), Some(m)) = (nrm, m) {
                *out = (nm * m).normalize_or_zero();
            }
        };
        match out_n {
            Some(out_n) => out_p
                .par_chunks_mut(CHUNK)
                .zip(out_n.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (ps, ns))| {
                    for (i, (p, nrm)) in ps.iter_mut().zip(ns.iter_mut()).enumerate() {
                        vertex(c * CHUNK + i, p, Some(nrm));
                    }
                }),
            None => out_p.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ps)| {
                for (i, p) in ps.iter_mut().enumerate() {
                    vertex(c * CHUNK + i, p, None);
                }
            }),
        }
    }
}
