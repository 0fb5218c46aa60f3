//! Chaining: line edges joined into polylines ([`StrokeSet`]) through welded vertices.

use glam::Vec3;

use super::{LineEdge, LineKinds, LinesError};
use crate::topology::Topology;

/// One stroke of a [`StrokeSet`]: a run of welded vertex ids and of the edges between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StrokeRange {
    /// First point, an index into [`StrokeSet::vertices`].
    pub start: u32,
    /// Number of points (at least 2; a closed stroke does not repeat its first point).
    pub len: u32,
    /// First segment, an index into [`StrokeSet::edges`]; there are `len - 1` segments for an
    /// open stroke and `len` for a closed one (the last joins the last point to the first).
    pub edge_start: u32,
    /// Whether the stroke returns to its first point.
    pub closed: bool,
    /// The chaining class: the [`LineKinds::primary`] type shared by all its edges.
    pub kind: LineKinds,
}

impl StrokeRange {
    /// Number of segments (`len - 1` when open, `len` when closed).
    pub fn segment_count(&self) -> usize {
        if self.closed {
            self.len as usize
        } else {
            (self.len as usize).saturating_sub(1)
        }
    }
}

/// Chained strokes in flat buffers (reused by [`Chainer::chain`]).
///
/// A point id `v` of [`StrokeSet::points`] is either a welded vertex (3D position
/// `topo.welded_positions[v]`) or, with the [`CURVE_POINT`] bit set, a free point
/// `curve_points[v & !CURVE_POINT]` of a curve that crosses faces (contours, ridges, ...).
/// Likewise a segment id of [`StrokeSet::segment_edges`] is a topology edge, or, with the
/// [`FACE_SEGMENT`] bit, the triangle the segment crosses: a later pass splits strokes at
/// visibility changes and skips those faces. [`StrokeSet::position`] and
/// [`StrokeSet::normal`] resolve either kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StrokeSet {
    /// Point ids of all strokes, stroke after stroke (welded vertex ids, or curve points).
    pub vertices: Vec<u32>,
    /// Topology edge id (or tagged face id) of every segment, stroke after stroke.
    pub edges: Vec<u32>,
    /// The strokes.
    pub strokes: Vec<StrokeRange>,
    /// The free points that tagged point ids name.
    pub curve_points: Vec<CurvePoint>,
}

/// The bit of a [`StrokeSet`] point id that names a [`CurvePoint`] rather than a welded vertex.
pub const CURVE_POINT: u32 = 1 << 31;
/// The bit of a [`StrokeSet`] segment id that names a triangle rather than a topology edge.
pub const FACE_SEGMENT: u32 = 1 << 31;

/// A point of a curve that crosses faces: on a mesh edge (or inside a face), with its
/// interpolated normal and how far it may lie behind the polygonal surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Position.
    pub position: Vec3,
    /// Unit normal interpolated from the vertex normals (where stroke darkness is sampled).
    pub normal: Vec3,
    /// Visibility tolerance in model units: hits on the surface closer than this toward the eye
    /// do not hide the point (see [`crate::lines::contour`] for why interpolated curves need
    /// one). `0` for points on the surface itself.
    pub lift: f32,
}

impl StrokeSet {
    /// Empties the set, keeping its capacity.
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.edges.clear();
        self.strokes.clear();
        self.curve_points.clear();
    }

    /// The position of point id `v` (a welded vertex or a curve point), `None` when it names
    /// nothing.
    pub fn position(&self, v: u32, welded_positions: &[Vec3]) -> Option<Vec3> {
        if v & CURVE_POINT != 0 {
            self.curve_points
                .get((v & !CURVE_POINT) as usize)
                .map(|c| c.position)
        } else {
            welded_positions.get(v as usize).copied()
        }
    }

    /// The normal of point id `v`: a welded vertex's from `welded_normals`, a curve point's
    /// own; `None` when it names nothing.
    pub fn normal(&self, v: u32, welded_normals: &[Vec3]) -> Option<Vec3> {
        if v & CURVE_POINT != 0 {
            self.curve_points
                .get((v & !CURVE_POINT) as usize)
                .map(|c| c.normal)
        } else {
            welded_normals.get(v as usize).copied()
        }
    }

    /// The visibility tolerance of point id `v` ([`CurvePoint::lift`]; 0 for welded vertices).
    pub fn lift(&self, v: u32) -> f32 {
        if v & CURVE_POINT != 0 {
            self.curve_points
                .get((v & !CURVE_POINT) as usize)
                .map_or(0.0, |c| c.lift)
        } else {
            0.0
        }
    }

    /// The welded vertex ids of stroke `s` (empty when `s` is out of range).
    pub fn points(&self, s: usize) -> &[u32] {
        self.strokes
            .get(s)
            .and_then(|r| {
                self.vertices
                    .get(r.start as usize..r.start as usize + r.len as usize)
            })
            .unwrap_or(&[])
    }

    /// The topology edge ids of stroke `s`'s segments (empty when `s` is out of range).
    pub fn segment_edges(&self, s: usize) -> &[u32] {
        self.strokes
            .get(s)
            .and_then(|r| {
                let a = r.edge_start as usize;
                self.edges.get(a..a + r.segment_count())
            })
            .unwrap_or(&[])
    }
}

/// Reusable chainer: joins line edges into polylines through vertices where exactly two edges of
/// the same class ([`LineKinds::primary`]) meet.
///
/// Chains stop at vertices where 1 or 3+ edges of their class meet; a chain that comes back to
/// its start is closed. Grouping by class lets a silhouette run straight through a vertex where a
/// crease ends. The output depends only on the set of input edges (not their order): open chains
/// start, in increasing edge id order, from their smallest-id edge's end vertex; the remaining
/// loops start at their smallest edge id's first vertex.
///
/// Linear in the number of line edges, however many of them meet at one vertex (class degrees
/// are counted once; a vertex is passed through at most twice per class).
#[derive(Debug, Default)]
pub struct Chainer {
    /// Welded vertex → local vertex id (`u32::MAX` when unused); reset after each call.
    local: Vec<u32>,
    /// Welded ids of local vertices.
    touched: Vec<u32>,
    /// CSR offsets of incident line edges per local vertex.
    offsets: Vec<u32>,
    /// Incident line-edge slots (indices into `order`), grouped by local vertex.
    adj: Vec<u32>,
    /// Local endpoints per slot.
    ends: Vec<[u32; 2]>,
    /// Per local vertex, its incident line edges by class ([`class_index`]), so that a
    /// vertex's class degree costs O(1) however many edges meet there.
    class_count: Vec<[u32; CLASSES]>,
    /// Input indices sorted by edge id, deduplicated.
    order: Vec<(u32, LineKinds)>,
    visited: Vec<bool>,
}

impl Chainer {
    /// An empty chainer; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Chains `lines` (edges of `topo`) into `out`, replacing its contents.
    ///
    /// Every distinct input edge ends up in exactly one stroke; duplicates in `lines` are merged
    /// (their kinds OR-ed). An edge whose two welded ends coincide becomes its own open stroke.
    ///
    /// # Errors
    /// [`LinesError::EdgeOutOfRange`] when an entry names an edge the topology does not have;
    /// `out` is then left empty.
    pub fn chain(
        &mut self,
        lines: &[LineEdge],
        topo: &Topology,
        out: &mut StrokeSet,
    ) -> Result<(), LinesError> {
        out.clear();
        self.order.clear();
        for (index, l) in lines.iter().enumerate() {
            if l.edge as usize >= topo.edges.len() {
                return Err(LinesError::EdgeOutOfRange {
                    index,
                    edge: l.edge,
                    count: topo.edges.len(),
                });
            }
            self.order.push((l.edge, l.kinds));
        }
        self.order.sort_unstable_by_key(|&(e, _)| e);
        self.order.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.1 |= b.1;
                true
            } else {
                false
            }
        });

        // Local vertex ids and CSR adjacency.
        self.touched.clear();
        self.ends.clear();
        for &(e, _) in &self.order {
            let [a, b] = topo.edges[e as usize];
            let mut loc = |v: u32| {
                let v = v as usize;
                if v >= self.local.len() {
                    self.local.resize(v + 1, u32::MAX);
                }
                if self.local[v] == u32::MAX {
                    self.local[v] = self.touched.len() as u32;
                    self.touched.push(v as u32);
                }
                self.local[v]
            };
            let la = loc(a);
            let lb = loc(b);
            self.ends.push([la, lb]);
        }
        let nv = self.touched.len();
        self.offsets.clear();
        self.offsets.resize(nv + 1, 0);
        self.class_count.clear();
        self.class_count.resize(nv, [0; CLASSES]);
        for (&[a, b], &(_, kinds)) in self.ends.iter().zip(&self.order) {
            if a != b {
                self.offsets[a as usize + 1] += 1;
                self.offsets[b as usize + 1] += 1;
                let k = class_index(kinds.primary());
                self.class_count[a as usize][k] += 1;
                self.class_count[b as usize][k] += 1;
            }
        }
        for i in 0..nv {
            self.offsets[i + 1] += self.offsets[i];
        }
        self.adj.clear();
        self.adj.resize(self.offsets[nv] as usize, 0);
        // Fill using offsets[v] as a cursor, then shift back.
        for (slot, &[a, b]) in self.ends.iter().enumerate() {
            if a != b {
                for v in [a, b] {
                    let c = &mut self.offsets[v as usize];
                    self.adj[*c as usize] = slot as u32;
                    *c += 1;
                }
            }
        }
        for i in (1..=nv).rev() {
            self.offsets[i] = self.offsets[i - 1];
        }
        self.offsets[0] = 0;

        self.visited.clear();
        self.visited.resize(self.order.len(), false);

        // Self-loop edges: their own strokes.
        for slot in 0..self.order.len() {
            let [a, b] = self.ends[slot];
            if a == b {
                self.visited[slot] = true;
                let w = self.touched[a as usize];
                push_stroke(out, &[w, w], &[self.order[slot].0], false, self.class(slot));
            }
        }
        // Open chains from vertices whose class degree is not 2.
        for slot in 0..self.order.len() {
            if self.visited[slot] {
                continue;
            }
            let class = self.class(slot);
            for v in self.ends[slot] {
                if !self.visited[slot] && self.class_degree(v, class) != 2 {
                    self.walk(v, slot, out);
                }
            }
        }
        // What is left are loops through degree-2 vertices.
        for slot in 0..self.order.len() {
            if !self.visited[slot] {
                self.walk(self.ends[slot][0], slot, out);
            }
        }

        for &w in &self.touched {
            self.local[w as usize] = u32::MAX;
        }
        Ok(())
    }

    fn class(&self, slot: usize) -> LineKinds {
        self.order[slot].1.primary()
    }

    fn incident(&self, v: u32) -> &[u32] {
        &self.adj[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    fn class_degree(&self, v: u32, class: LineKinds) -> usize {
        self.class_count[v as usize][class_index(class)] as usize
    }

    /// Walks from local vertex `start` along `slot`, appending one stroke.
    fn walk(&mut self, start: u32, first: usize, out: &mut StrokeSet) {
        let class = self.class(first);
        let start_idx = out.vertices.len() as u32;
        let edge_start = out.edges.len() as u32;
        out.vertices.push(self.touched[start as usize]);
        let (mut cur, mut slot) = (start, first);
        let mut closed = false;
        loop {
            self.visited[slot] = true;
            out.edges.push(self.order[slot].0);
            let [a, b] = self.ends[slot];
            let next = if a == cur { b } else { a };
            if next == start {
                closed = true;
                break;
            }
            out.vertices.push(self.touched[next as usize]);
            if self.class_degree(next, class) != 2 {
                break;
            }
            let other = self
                .incident(next)
                .iter()
                .copied()
                .find(|&s| s as usize != slot && self.class(s as usize) == class);
            match other {
                Some(s) if !self.visited[s as usize] => {
                    cur = next;
                    slot = s as usize;
                }
                _ => break,
            }
        }
        out.strokes.push(StrokeRange {
            start: start_idx,
            len: out.vertices.len() as u32 - start_idx,
            edge_start,
            closed,
            kind: class,
        });
    }
}

/// Chaining classes: the four single types and the empty set.
const CLASSES: usize = 5;

/// The index of a chaining class ([`LineKinds::primary`]) in `0..CLASSES`.
fn class_index(class: LineKinds) -> usize {
    (class.0.trailing_zeros() as usize).min(CLASSES - 1)
}

fn push_stroke(out: &mut StrokeSet, pts: &[u32], edges: &[u32], closed: bool, kind: LineKinds) {
    let start = out.vertices.len() as u32;
    let edge_start = out.edges.len() as u32;
    out.vertices.extend_from_slice(pts);
    out.edges.extend_from_slice(edges);
    out.strokes.push(StrokeRange {
        start,
        len: pts.len() as u32,
        edge_start,
        closed,
        kind,
    });
}
