//! Curves that cross faces, as segments, and their chaining into [`StrokeSet`] strokes.
//!
//! Every face-crossing line family (contours, suggestive contours, ridges and valleys,
//! intersections) produces [`CurveSegment`]s: two end points, each with a *node key* that names
//! where it lies (for a zero set of a per-vertex field, the mesh edge it crosses; for an
//! intersection, the pair of an edge and the triangle it pierces), and the face the segment
//! crosses. Two segments that share a node key meet there. [`chain_curves`] joins them through
//! nodes where exactly two segments meet, exactly as the edge chainer does through vertices, and
//! appends the strokes to a [`StrokeSet`] with [`CURVE_POINT`] point ids and [`FACE_SEGMENT`]
//! segment ids, so that widths, projection, visibility and tessellation treat them like edges.

use super::LineKinds;
use super::chain::{CURVE_POINT, CurvePoint, FACE_SEGMENT, StrokeRange, StrokeSet};

/// One segment of a face-crossing curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveSegment {
    /// Node keys of the two ends (equal keys are the same point).
    pub keys: [u64; 2],
    /// The two end points.
    pub points: [CurvePoint; 2],
    /// The triangle the segment crosses.
    pub face: u32,
}

/// Reusable chainer of [`CurveSegment`]s (keeps its buffers between calls).
#[derive(Debug, Default)]
pub struct CurveChainer {
    /// (key, segment end = 2 * segment + side), sorted.
    ends: Vec<(u64, u32)>,
    /// Node id of every segment end.
    node_of: Vec<u32>,
    /// CSR offsets of segment ends per node (into `ends`).
    node_start: Vec<u32>,
    visited: Vec<bool>,
}

impl CurveChainer {
    /// An empty chainer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Chains `segs` into polylines of class `kind`, appended to `out`.
    ///
    /// Chains stop at nodes where 1 or 3+ segments meet; a chain that returns to its first
    /// node is closed. The output depends only on the order of `segs` (which the extractors
    /// make deterministic): open chains start from their lowest-numbered segment's free end,
    /// in segment order, then loops from their lowest-numbered segment. Segments longer than
    /// `u32` ids allow are ignored.
    pub fn chain(&mut self, segs: &[CurveSegment], kind: LineKinds, out: &mut StrokeSet) {
        if segs.is_empty() || segs.len() >= (u32::MAX / 2) as usize {
            return;
        }
        self.ends.clear();
        for (i, s) in segs.iter().enumerate() {
            self.ends.push((s.keys[0], 2 * i as u32));
            self.ends.push((s.keys[1], 2 * i as u32 + 1));
        }
        self.ends.sort_unstable();
        self.node_of.clear();
        self.node_of.resize(self.ends.len(), 0);
        self.node_start.clear();
        let mut prev = None;
        for (k, &(key, end)) in self.ends.iter().enumerate() {
            if prev != Some(key) {
                self.node_start.push(k as u32);
                prev = Some(key);
            }
            self.node_of[end as usize] = (self.node_start.len() - 1) as u32;
        }
        self.node_start.push(self.ends.len() as u32);
        self.visited.clear();
        self.visited.resize(segs.len(), false);

        // A segment whose two ends are one node is its own stroke.
        for i in 0..segs.len() {
            if self.node_of[2 * i] == self.node_of[2 * i + 1] {
                self.visited[i] = true;
                self.emit(segs, &[(i, false)], false, kind, out);
            }
        }
        let mut run: Vec<(usize, bool)> = Vec::new();
        // Open chains from nodes of degree != 2.
        for i in 0..segs.len() {
            for side in 0..2 {
                if self.visited[i] {
                    break;
                }
                let node = self.node_of[2 * i + side];
                if self.degree(node) != 2 {
                    self.walk(i, side, &mut run);
                    self.emit(segs, &run, false, kind, out);
                }
            }
        }
        // Loops.
        for i in 0..segs.len() {
            if !self.visited[i] {
                let closed = self.walk(i, 0, &mut run);
                self.emit(segs, &run, closed, kind, out);
            }
        }
    }

    fn degree(&self, node: u32) -> u32 {
        self.node_start[node as usize + 1] - self.node_start[node as usize]
    }

    /// Walks from segment `first`'s end `side` along the chain; fills `run` with
    /// (segment, reversed) and returns whether it came back to its start.
    fn walk(&mut self, first: usize, side: usize, run: &mut Vec<(usize, bool)>) -> bool {
        run.clear();
        let start = self.node_of[2 * first + side];
        let (mut seg, mut from_side) = (first, side);
        loop {
            self.visited[seg] = true;
            // Entering at `from_side`: the segment runs reversed when it enters at side 1.
            run.push((seg, from_side == 1));
            let exit = self.node_of[2 * seg + (1 - from_side)];
            if exit == start {
                return true;
            }
            if self.degree(exit) != 2 {
                return false;
            }
            let (a, b) = (
                self.node_start[exit as usize] as usize,
                self.node_start[exit as usize + 1] as usize,
            );
            let next = self.ends[a..b]
                .iter()
                .map(|&(_, e)| e as usize)
                .find(|&e| e / 2 != seg);
            match next {
                Some(e) if !self.visited[e / 2] => {
                    seg = e / 2;
                    from_side = e % 2;
                }
                _ => return false,
            }
        }
    }

    /// Appends the stroke of `run` to `out`.
    fn emit(
        &self,
        segs: &[CurveSegment],
        run: &[(usize, bool)],
        closed: bool,
        kind: LineKinds,
        out: &mut StrokeSet,
    ) {
        let Some(&(s0, r0)) = run.first() else {
            return;
        };
        let start = out.vertices.len() as u32;
        let edge_start = out.edges.len() as u32;
        let push = |p: CurvePoint, out: &mut StrokeSet| {
            out.vertices
                .push(CURVE_POINT | out.curve_points.len() as u32);
            out.curve_points.push(p);
        };
        push(segs[s0].points[usize::from(r0)], out);
        for (k, &(s, rev)) in run.iter().enumerate() {
            out.edges.push(FACE_SEGMENT | segs[s].face);
            if !(closed && k + 1 == run.len()) {
                push(segs[s].points[usize::from(!rev)], out);
            }
        }
        out.strokes.push(StrokeRange {
            start,
            len: out.vertices.len() as u32 - start,
            edge_start,
            closed,
            kind,
        });
    }
}
