//! Connected components and consistent, outward winding.
//!
//! A breadth-first search over manifold edges (exactly two faces) visits each component once.
//! Two faces agree when they traverse their shared edge in opposite directions; each newly reached
//! face gets the flip that makes it agree with the face it was reached from. A face that is reached
//! again with a conflicting flip marks the component non-orientable (a Möbius strip): it keeps its
//! first assignment, so the search still visits each face once and ends.
//!
//! Which of a component's two consistent orientations is kept: a closed component (every edge has
//! exactly two faces) faces outward, i.e. has a positive signed volume; any other one keeps the
//! orientation the majority of its faces had.

use std::sync::atomic::Ordering;

use crate::par::prelude::*;
use glam::{DVec3, Vec3};

use super::adjacency::Adjacency;

/// The result of [`orient`].
pub(crate) struct Orientation {
    /// Component of each face.
    pub face_component: Vec<u32>,
    /// Number of components.
    pub component_count: usize,
    /// Whether each face must be flipped (all `false` unless asked to fix the orientation).
    pub flip: Vec<bool>,
    /// Number of faces to flip.
    pub flipped: usize,
    /// Number of components whose winding cannot be made consistent.
    pub non_orientable: usize,
}

/// Computes components of the triangles `wf` (welded ids into `positions`) and, when `fix`, the
/// flips that make each component consistently and outward wound.
pub(crate) fn orient(
    wf: &[[u32; 3]],
    adj: &Adjacency,
    positions: &[Vec3],
    fix: bool,
) -> Orientation {
    let nf = wf.len();
    // Per face: `component << 1 | flip`, or `u32::MAX` before the search reaches it. One array
    // keeps the search's random accesses to one cache line per neighbour.
    let mut state = vec![u32::MAX; nf];
    let mut queue: Vec<u32> = Vec::new();
    let mut component_count = 0usize;
    let mut flipped = 0usize;
    let mut non_orientable = 0usize;
    for seed in 0..nf {
        if state[seed] != u32::MAX {
            continue;
        }
        let c = component_count as u32;
        component_count += 1;
        state[seed] = c << 1;
        queue.clear();
        queue.push(seed as u32);
        let mut head = 0;
        let mut closed = true;
        let mut orientable = true;
        while head < queue.len() {
            let f = queue[head] as usize;
            head += 1;
            let flip_f = state[f] & 1;
            for k in 0..3 {
                let o = adj.opposite[3 * f + k].load(Ordering::Relaxed);
                if o == u32::MAX {
                    closed = false;
                    continue;
                }
                let g = ((o >> 1) / 3) as usize;
                // Agreement after flips: f and g traverse the edge in opposite directions, so g
                // needs f's flip if they run the same way now, and the other one if not.
                let want = (c << 1) | (flip_f ^ (o & 1));
                if state[g] == u32::MAX {
                    state[g] = want;
                    queue.push(g as u32);
                } else if state[g] != want {
                    orientable = false;
                }
            }
        }
        if !orientable {
            non_orientable += 1;
        }
        if !fix {
            continue;
        }
        let members = &queue[..];
        let n_flip = members
            .iter()
            .filter(|&&f| state[f as usize] & 1 == 1)
            .count();
        let invert = if closed && orientable {
            let volume = signed_volume(members, wf, &state, positions);
            if volume != 0.0 {
                volume < 0.0
            } else {
                2 * n_flip > members.len()
            }
        } else {
            2 * n_flip > members.len()
        };
        if invert {
            for &f in members {
                state[f as usize] ^= 1;
            }
            flipped += members.len() - n_flip;
        } else {
            flipped += n_flip;
        }
    }
    let flip = if fix {
        state.par_iter().map(|s| s & 1 == 1).collect()
    } else {
        vec![false; nf]
    };
    let face_component = state.into_par_iter().map(|s| s >> 1).collect();
    Orientation {
        face_component,
        component_count,
        flip,
        flipped,
        non_orientable,
    }
}

/// Six times the signed volume enclosed by `members` with their flips applied, relative to the first
/// member's first vertex (which keeps the sum's rounding error small).
fn signed_volume(members: &[u32], wf: &[[u32; 3]], state: &[u32], positions: &[Vec3]) -> f64 {
    let pos = |i: u32| {
        positions
            .get(i as usize)
            .copied()
            .unwrap_or(Vec3::ZERO)
            .as_dvec3()
    };
    let origin = members
        .first()
        .map(|&f| pos(wf[f as usize][0]))
        .unwrap_or(DVec3::ZERO);
    members
        .iter()
        .map(|&f| {
            let [a, b, c] = wf[f as usize].map(|i| pos(i) - origin);
            let v = a.dot(b.cross(c));
            if state[f as usize] & 1 == 1 { -v } else { v }
        })
        .sum()
}
