//! A bounding-volume hierarchy over a mesh's triangles, for exact ray-cast visibility
//! ([`crate::visibility`], [`crate::bands`]).
//!
//! # Build
//!
//! 1. **Curve order.** The triangles are sorted along a Morton (Z-order) curve by the cell of
//!    their first corner on a cubic grid over the vertex bounds (about 12 bits more than the
//!    triangle count needs, at most 21 per axis), with a parallel 11-bit LSD radix sort
//!    ([`crate::spatial_sort`]) that carries the vertex indices along, so the triangles are
//!    then read in curve order with good locality. They are stored in that order and never move again.
//! 2. **Chunks.** The sorted list is cut into chunks of about `CHUNK` (8), at most 16,
//!    consecutive triangles that never straddle a grid cell of the level where cells hold
//!    about 8 triangles (the curve jumps between cells).
//! 3. **Levels above the chunks.** Top-down SAH (surface-area heuristic) over the chunks: [`BINS`]
//!    bins on the longest axis of the chunk centroids' bounds, an in-place partition of the
//!    32-byte chunk records, child bounds from the bins; at most 16 chunks are sorted along the
//!    axis and swept exactly. Below depth `MAX_DEPTH - 32` splits are medians by count, so no
//!    input makes the tree deeper than `MAX_DEPTH` (80).
//! 4. **Inside a chunk.** The exact SAH sweep over every split position of its (at most 16)
//!    triangles in curve order; a node becomes a leaf when it has at most 2 triangles, or at
//!    most [`MAX_LEAF`] and the SAH finds no cheaper split. A leaf never spans two chunks, so
//!    its triangles are contiguous.
//!
//! The levels with at least [`PAR_MIN`] triangles are split in parallel (`rayon::join`, with
//! parallel binning of big nodes); the subtrees below are independent tasks, each building
//! straight into its own room of the final node array (room for the largest subtree it could
//! make, `2 m - 1` nodes for `m` triangles, in one zeroed allocation whose unused slack is
//! never touched or reached). The result is a flat array of 32-byte nodes in depth-first
//! order: the left child directly follows its parent, the right child's offset is stored
//! relative to the parent.
//!
//! Degenerate triangles (zero area), triangles with a non-finite corner and triangles whose
//! indices are out of range cannot hide anything: they are left out, or kept as placeholders
//! that nothing hits, with empty bounds (not counted in [`Bvh::triangle_count`]).
//!
//! # Ray test
//!
//! Möller–Trumbore with a relative tolerance: barycentric coordinates are accepted down to
//! `-BARY_EPS` (a scale-free relative tolerance), so a ray through a shared edge hits at least
//! one (usually both) of the triangles and no ray leaks through a closed mesh; rays closer to
//! parallel than `PARALLEL_EPS` (relative to the triangle's area and the direction's length)
//! miss. Every box is padded by that tolerance (and a few float steps of the coordinates), so
//! the traversal finds exactly the hits a test of every triangle finds. [`Bvh::count_layers`]
//! merges hits of the same facing at nearly equal distances, so a ray through an edge counts
//! one surface, not two.

use crate::par::prelude::*;
use glam::Vec3;

use crate::mesh::Mesh;
use crate::spatial_sort::{morton3, radix_sort};

/// Number of SAH bins of a split between chunks (along the longest axis of the centroids).
pub const BINS: usize = 16;
/// A node with at most this many triangles becomes a leaf when splitting does not pay (SAH).
pub const MAX_LEAF: usize = 4;
/// Subtrees with fewer triangles than this are built sequentially, each as one parallel task;
/// the levels above are planned in parallel (`rayon::join`).
pub const PAR_MIN: usize = 16 * 1024;
/// Most triangles of a chunk; a chunk is split by an exact SAH sweep over its positions.
const SWEEP_MAX: usize = 2 * CHUNK;
/// Triangles per chunk, about (at most twice): the levels above the chunks partition an
/// eighth of the items.
const CHUNK: usize = 8;
/// Barycentric tolerance of the triangle test (relative: barycentrics are scale-free).
const BARY_EPS: f32 = 1e-5;
/// A ray whose direction is closer to the triangle's plane than this (sine of the angle) misses.
const PARALLEL_EPS: f32 = 1e-7;
/// Traversal stack depth; the build never exceeds it (depth is capped at `MAX_DEPTH`).
const STACK: usize = 96;
/// Deepest node level the build creates (see `BALANCE_DEPTH`).
const MAX_DEPTH: u32 = 80;

/// One node of the flat hierarchy (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct Node {
    min: Vec3,
    /// Leaf: first triangle in [`Bvh::tris`]; inner: offset of the right child from this node.
    a: u32,
    max: Vec3,
    /// Leaf: triangle count (> 0); inner: 0 (the left child is the next node).
    b: u32,
}

/// A triangle prepared for the ray test: a corner and two edges.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// `PARALLEL_EPS * |e1 × e2|`: the determinant threshold for a unit direction.
    par_eps: f32,
    /// Original triangle id in the mesh.
    id: u32,
}

impl Tri {
    /// A triangle nothing hits (zero edges fail the parallel test).
    const NONE: Tri = Tri {
        v0: Vec3::ZERO,
        e1: Vec3::ZERO,
        e2: Vec3::ZERO,
        par_eps: f32::INFINITY,
        id: u32::MAX,
    };
}

/// A ray hit: distance along the ray and facing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (distance in units of the direction's length).
    pub t: f32,
    /// Whether the triangle's normal (from its counter-clockwise winding) points against the
    /// ray: `n · dir < 0`. For a ray cast toward the eye this is a back face.
    pub against: bool,
    /// The triangle's id in the mesh.
    pub triangle: u32,
}

/// Occluding layers along a ray, from [`Bvh::count_layers`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Layers {
    /// Surfaces whose normal points along the ray (`n · dir > 0`): seen from the ray's end (the
    /// eye), their front side.
    pub front: u32,
    /// Surfaces whose normal points against the ray (`n · dir < 0`).
    pub back: u32,
}

impl Layers {
    /// Quantitative invisibility: the number of occluding layers, each closed shell counted once
    /// (`max(front, back)`: a closed object in front of a point is crossed once through each
    /// side; an open sheet is one layer whichever side faces the eye).
    pub fn qi(&self) -> u32 {
        self.front.max(self.back)
    }
}

/// A bounding-volume hierarchy over the triangles of one mesh (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The nodes' storage as words (see [`Bvh::nodes`]): allocated zeroed, so the slack the
    /// parallel build leaves between subtrees costs address space, not memory.
    store: Vec<u32>,
    /// Nodes the tree uses (the slack is not counted).
    used: usize,
    /// Usable triangles ([`Tri::NONE`] placeholders in `tris` are not counted).
    usable: usize,
    /// The triangles in Morton order; unusable ones are [`Tri::NONE`], which nothing hits.
    tris: Vec<Tri>,
}

#[derive(Clone, Copy, Debug)]
struct Bounds {
    min: Vec3,
    max: Vec3,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, o: &Bounds) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
    fn grow_point(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    /// Half the surface area (enough for SAH ratios); 0 for an empty box.
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// A chunk during the build: a run of consecutive triangles of the Morton-sorted list (within
/// one grid cell, at most `2 * CHUNK`), with its bounds. The levels above the chunks partition
/// these (32 bytes each) instead of the triangles.
#[derive(Clone, Copy, Debug)]
struct Chunk {
    min: Vec3,
    /// First triangle in [`Bvh::tris`].
    start: u32,
    max: Vec3,
    /// Triangles in it (at least 1).
    count: u32,
}

impl Chunk {
    /// Twice the centre of the bounds.
    #[inline]
    fn c2(&self) -> Vec3 {
        self.min + self.max
    }
}

/// Bounds, doubled-centroid bounds and triangle count of a set of chunks.
#[derive(Clone, Copy, Debug)]
struct Extent {
    b: Bounds,
    c: Bounds,
    n: usize,
}

impl Extent {
    const EMPTY: Extent = Extent {
        b: Bounds::EMPTY,
        c: Bounds::EMPTY,
        n: 0,
    };

    #[inline]
    fn add(&mut self, ch: &Chunk) {
        self.b.min = self.b.min.min(ch.min);
        self.b.max = self.b.max.max(ch.max);
        // A chunk of unusable triangles has empty (infinite) bounds and a NaN centre, which
        // `min`/`max` ignore.
        self.c.grow_point(ch.c2());
        self.n += ch.count as usize;
    }

    fn merge(&mut self, o: &Extent) {
        self.b.grow(&o.b);
        self.c.grow(&o.c);
        self.n += o.n;
    }

    /// The extent of `chunks` (in parallel when there are many).
    fn of(chunks: &[Chunk]) -> Extent {
        let scan = |cs: &[Chunk]| {
            let mut e = Extent::EMPTY;
            for ch in cs {
                e.add(ch);
            }
            e
        };
        if chunks.len() < PAR_SCAN {
            return scan(chunks);
        }
        chunks.par_chunks(PAR_SCAN / 4).map(scan).reduce(
            || Extent::EMPTY,
            |mut a, b| {
                a.merge(&b);
                a
            },
        )
    }
}

/// Above this many chunks, a node's bins and bounds are computed in parallel.
const PAR_SCAN: usize = 1 << 15;

impl Bvh {
    /// Builds the hierarchy over `mesh`'s triangles (in parallel; see the module docs).
    ///
    /// Never panics: triangles that cannot occlude (degenerate, non-finite, out-of-range
    /// indices) are skipped, and an empty mesh gives an empty hierarchy that nothing hits.
    pub fn build(mesh: &Mesh) -> Bvh {
        // Triangle ids are `u32`: a mesh cannot hold more (4G triangles are 48 GB of indices).
        let indices = mesh
            .indices
            .get(..u32::MAX as usize)
            .unwrap_or(&mesh.indices);
        let n = indices.len();
        if n == 0 {
            return Bvh::default();
        }
        // Morton keys: the code of the triangle's first corner on a cubic grid over the
        // bounds of the finite vertices, above the triangle's index (`u64::MAX`: unusable).
        let vb = mesh
            .positions
            .par_iter()
            .with_min_len(1 << 14)
            .fold(
                || Bounds::EMPTY,
                |mut b, &p| {
                    if p.is_finite() {
                        b.grow_point(p);
                    }
                    b
                },
            )
            .reduce(
                || Bounds::EMPTY,
                |mut a, b| {
                    a.grow(&b);
                    a
                },
            );
        let idx_bits = u64::BITS - ((n - 1) as u64).leading_zeros();
        // At most 63 bits in all, so no key of a usable triangle is `u64::MAX`; about 12 bits
        // more than the index needs (a few triangles per cell at most), for fewer sort passes.
        let axis_bits = ((u64::BITS - 1 - idx_bits) / 3)
            .min(21)
            .min(idx_bits / 3 + 4)
            .max(2);
        // The last cell per axis is left out, so no code has every bit set either (a key that
        // ties with `u64::MAX` in the sorted bits could sort among the unusable ones).
        let top = ((1u64 << axis_bits) - 2) as f32;
        let ext = (vb.max - vb.min).max_element();
        // One scale for all axes: cubic cells, so a flat model spends no bits on its thin axis.
        let scale = if ext.is_finite() && ext > 0.0 {
            top / ext
        } else {
            0.0
        };
        // A triangle is placed on the curve by its first corner: one random read per
        // triangle (of an 8-byte code per vertex) instead of three positions. Non-finite
        // vertices get `u64::MAX`, which marks their triangles unusable.
        let vcode: Vec<u64> = mesh
            .positions
            .par_iter()
            .with_min_len(1 << 12)
            .map(|&p| {
                if !p.is_finite() {
                    return u64::MAX;
                }
                let q = ((p - vb.min) * scale).clamp(Vec3::ZERO, Vec3::splat(top));
                // `as` saturates and maps NaN to 0: no input can push a cell off the grid.
                morton3(q.x as u32, q.y as u32, q.z as u32)
            })
            .collect();
        let mut keys: Vec<Keyed> = indices
            .par_iter()
            .enumerate()
            .with_min_len(1 << 12)
            .map(|(t, &tri)| Keyed {
                key: match vcode.get(tri[0] as usize) {
                    Some(&c) if c != u64::MAX => (c << idx_bits) | t as u64,
                    _ => u64::MAX,
                },
                tri,
            })
            .collect();
        drop(vcode);
        radix_sort(
            &mut keys,
            &mut Vec::new(),
            |k| k.key,
            idx_bits..idx_bits + 3 * axis_bits,
        );
        // Unusable triangles sort last (their key has every bit set).
        let valid = keys.partition_point(|k| k.key != u64::MAX);
        keys.truncate(valid);
        let mask = (1u64 << idx_bits) - 1;
        let tris: Vec<Tri> = keys
            .par_iter()
            .with_min_len(1 << 12)
            .map(|k| triangle(mesh, &k.tri, (k.key & mask) as usize).unwrap_or(Tri::NONE))
            .collect();
        if tris.is_empty() {
            return Bvh::default();
        }
        let (mut chunks, usable) = make_chunks(&tris, &keys, idx_bits);
        drop(keys);
        let root = Extent::of(&chunks);
        // The top levels are planned in parallel; the subtrees below `PAR_MIN` are built as
        // independent tasks.
        let plan = plan(&mut chunks, root, 0);
        // Each job gets room for its largest possible subtree (2 m - 1 nodes for m triangles)
        // in one zeroed allocation, laid out depth first with the plan's nodes; what a job
        // leaves unused is never touched (the pages stay unmapped) nor reached.
        let room = plan.room();
        let mut store = vec![0u32; room * NODE_WORDS];
        let nodes: &mut [Node] = bytemuck::try_cast_slice_mut(&mut store).unwrap_or_default();
        let mut tasks = Vec::new();
        plan.place(nodes, &mut chunks, &mut tasks);
        let used: usize = tasks
            .into_par_iter()
            .map(|(job, slots, items)| {
                let mut out = Out {
                    nodes: slots,
                    len: 0,
                };
                build_chunks(&tris, items, job.extent, job.depth, &mut out);
                out.len
            })
            .sum::<usize>()
            + plan.inner_count();
        Bvh {
            store,
            used,
            usable,
            tris,
        }
    }

    /// The nodes (with the build's slack, which no link reaches).
    fn nodes(&self) -> &[Node] {
        bytemuck::try_cast_slice(&self.store).unwrap_or_default()
    }

    /// Surface-area-heuristic cost of the tree (a quality measure of the build, lower is
    /// better): the expected number of node visits plus triangle tests of a random ray that
    /// hits the root box, `sum(area(inner)) + sum(area(leaf) * count)`, over the root's area.
    /// 0 for an empty hierarchy.
    pub fn sah_cost(&self) -> f64 {
        let nodes = self.nodes();
        let Some(root) = nodes.first() else {
            return 0.0;
        };
        let area = |n: &Node| {
            let b = Bounds {
                min: n.min,
                max: n.max,
            };
            f64::from(b.half_area())
        };
        let ra = area(root);
        if !(ra > 0.0 && ra.is_finite()) {
            return 0.0;
        }
        let mut sum = 0.0;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let Some(n) = nodes.get(i) else {
                continue;
            };
            if n.b > 0 {
                sum += area(n) * f64::from(n.b);
            } else {
                sum += area(n);
                stack.push(i + 1);
                stack.push(i + n.a as usize);
            }
        }
        sum / ra
    }

    /// Number of triangles in the hierarchy (degenerate ones are not).
    pub fn triangle_count(&self) -> usize {
        self.usable
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.used
    }

    /// Calls `f` for every hit of the ray `origin + t * dir` with `t_min < t < t_max`, skipping
    /// triangles whose mesh id is in `skip`; stops early when `f` returns `false`. Returns
    /// whether it stopped early.
    ///
    /// `dir` need not be unit length (`t` is in units of its length); a zero or non-finite ray
    /// hits nothing.
    pub fn for_each_hit(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        t_max: f32,
        skip: &[u32],
        mut f: impl FnMut(Hit) -> bool,
    ) -> bool {
        let nodes = self.nodes();
        if nodes.is_empty()
            || !origin.is_finite()
            || !dir.is_finite()
            || dir == Vec3::ZERO
            || t_min.is_nan()
            || t_max.is_nan()
        {
            return false;
        }
        let inv = dir.recip();
        let dir_len = dir.length();
        let mut stack = [0u32; STACK];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let i = stack[sp] as usize;
            let Some(node) = nodes.get(i) else {
                continue;
            };
            if !slab(node.min, node.max, origin, inv, t_min, t_max) {
                continue;
            }
            if node.b > 0 {
                let s = node.a as usize;
                let Some(tris) = self.tris.get(s..s + node.b as usize) else {
                    continue;
                };
                for tri in tris {
                    if skip.contains(&tri.id) {
                        continue;
                    }
                    if let Some(hit) = intersect(tri, origin, dir, dir_len)
                        && hit.t > t_min
                        && hit.t < t_max
                        && !f(hit)
                    {
                        return true;
                    }
                }
            } else if sp + 2 <= STACK {
                stack[sp] = (i + node.a as usize) as u32;
                stack[sp + 1] = (i + 1) as u32;
                sp += 2;
            }
        }
        false
    }

    /// Calls `f` with the mesh id of every usable triangle whose bounding box overlaps the box
    /// `[min, max]` (closed intervals), in tree order. A non-finite box finds nothing.
    pub fn for_each_in_box(&self, min: Vec3, max: Vec3, mut f: impl FnMut(u32)) {
        let nodes = self.nodes();
        if nodes.is_empty() || !min.is_finite() || !max.is_finite() {
            return;
        }
        let overlaps = |lo: Vec3, hi: Vec3| lo.cmple(max).all() && hi.cmpge(min).all();
        let mut stack = [0u32; STACK];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let i = stack[sp] as usize;
            let Some(node) = nodes.get(i) else {
                continue;
            };
            if !overlaps(node.min, node.max) {
                continue;
            }
            if node.b > 0 {
                let s = node.a as usize;
                let Some(tris) = self.tris.get(s..s + node.b as usize) else {
                    continue;
                };
                for tri in tris {
                    if tri.id == u32::MAX {
                        continue;
                    }
                    let (a, b, c) = (tri.v0, tri.v0 + tri.e1, tri.v0 + tri.e2);
                    if overlaps(a.min(b).min(c), a.max(b).max(c)) {
                        f(tri.id);
                    }
                }
            } else if sp + 2 <= STACK {
                stack[sp] = (i + node.a as usize) as u32;
                stack[sp + 1] = (i + 1) as u32;
                sp += 2;
            }
        }
    }

    /// Whether the ray `origin + t * dir`, `t_min < t < t_max`, hits any triangle not in `skip`.
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, skip: &[u32]) -> bool {
        self.for_each_hit(origin, dir, t_min, t_max, skip, |_| false)
    }

    /// Counts the surfaces the ray crosses for `t_min < t < t_max` (skipping `skip`), by facing.
    ///
    /// Hits of the same facing closer than `merge_t` along the ray count once: a ray through a
    /// shared edge or vertex hits every triangle there at the same distance, which is one surface.
    pub fn count_layers(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        t_max: f32,
        skip: &[u32],
        merge_t: f32,
    ) -> Layers {
        // Hits go to a fixed buffer; a ray through a vertex of very high valence (or many
        // layers) spills into a vector, so the count stays exact.
        const CAP: usize = 64;
        let mut buf = [(0.0f32, false); CAP];
        let mut n = 0usize;
        let mut spill: Vec<(f32, bool)> = Vec::new();
        self.for_each_hit(origin, dir, t_min, t_max, skip, |h| {
            if let Some(slot) = buf.get_mut(n) {
                *slot = (h.t, h.against);
                n += 1;
            } else {
                spill.push((h.t, h.against));
            }
            true
        });
        let hits: &mut [(f32, bool)] = if spill.is_empty() {
            &mut buf[..n]
        } else {
            spill.extend_from_slice(&buf[..n]);
            &mut spill
        };
        hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut layers = Layers::default();
        let mut last = [f32::NEG_INFINITY; 2];
        for &(t, against) in hits.iter() {
            let k = usize::from(against);
            if t - last[k] > merge_t {
                if against {
                    layers.back += 1;
                } else {
                    layers.front += 1;
                }
            }
            last[k] = t;
        }
        layers
    }
}

/// Ray–box slab test on `(t_min, t_max)`; NaN from `0 * inf` is ignored by `min`/`max`.
#[inline]
fn slab(min: Vec3, max: Vec3, o: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> bool {
    let t0 = (min - o) * inv;
    let t1 = (max - o) * inv;
    let lo = t0.min(t1);
    let hi = t0.max(t1);
    let enter = lo.x.max(lo.y).max(lo.z).max(t_min);
    let exit = hi.x.min(hi.y).min(hi.z).min(t_max);
    enter <= exit
}

/// Möller–Trumbore with relative tolerances (see the module docs).
#[inline]
fn intersect(tri: &Tri, o: Vec3, d: Vec3, d_len: f32) -> Option<Hit> {
    let p = d.cross(tri.e2);
    let det = tri.e1.dot(p);
    // |det| = |d| * |e1 x e2| * |sin(angle between d and the plane)|.
    if det.abs() <= tri.par_eps * d_len || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri.v0;
    let u = s.dot(p) * inv;
    if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = d.dot(q) * inv;
    if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    // det = e1 · (d × e2) = -d · (e1 × e2) = -d · n: det > 0 means n points against the ray.
    Some(Hit {
        t,
        against: det > 0.0,
        triangle: tri.id,
    })
}

/// A triangle's bounds (empty for [`Tri::NONE`]), padded so that they hold every hit the ray
/// test accepts: by the barycentric tolerance (`BARY_EPS` of an edge, twice over) and a few
/// float steps of the coordinates, so traversal finds exactly the hits a test of every
/// triangle finds.
#[inline]
fn tri_bounds(t: &Tri) -> Bounds {
    if t.id == Tri::NONE.id {
        return Bounds::EMPTY;
    }
    let (b, c) = (t.v0 + t.e1, t.v0 + t.e2);
    let (min, max) = (t.v0.min(b).min(c), t.v0.max(b).max(c));
    let pad = 4.0 * BARY_EPS * (max - min).max_element()
        + 4.0 * f32::EPSILON * min.abs().max(max.abs()).max_element();
    Bounds {
        min: min - Vec3::splat(pad),
        max: max + Vec3::splat(pad),
    }
}

/// Triangle `t` of `mesh` prepared for the ray test, or `None` when it cannot occlude
/// (an index out of range, a non-finite corner, zero or non-finite area).
#[inline]
fn triangle(mesh: &Mesh, tri: &[u32; 3], t: usize) -> Option<Tri> {
    let a = *mesh.positions.get(tri[0] as usize)?;
    let b = *mesh.positions.get(tri[1] as usize)?;
    let c = *mesh.positions.get(tri[2] as usize)?;
    if !(a.is_finite() && b.is_finite() && c.is_finite()) {
        return None;
    }
    let (e1, e2) = (b - a, c - a);
    let n = e1.cross(e2);
    (n.length_squared() > 0.0 && n.is_finite()).then_some(Tri {
        v0: a,
        e1,
        e2,
        par_eps: PARALLEL_EPS * n.length(),
        id: t as u32,
    })
}

/// A sort key with its triangle's vertex indices, which travel with it so that the triangles
/// can be read in curve order without a random read of the index buffer.
#[derive(Clone, Copy, Debug, Default)]
struct Keyed {
    /// Morton code above the triangle index; `u64::MAX` for an unusable triangle.
    key: u64,
    tri: [u32; 3],
}

/// Nodes of at most this many chunks are split by sorting them along the axis and sweeping.
const SORT_MAX: usize = 16;
/// Below this depth, chunk-level splits are medians by count, so the depth stays bounded
/// (`BALANCE_DEPTH + 32` levels reach single chunks even for 4G chunks) whatever the input.
const BALANCE_DEPTH: u32 = MAX_DEPTH - 32;

/// Splits `items` (at least 2 chunks with extent `e`) by the SAH on the longest axis of the
/// centroid bounds, reordering them in place; returns the size of the left part and both
/// children's extents. Never leaves a side empty.
fn split_chunks(items: &mut [Chunk], e: &Extent, depth: u32) -> (usize, Extent, Extent) {
    let n = items.len();
    let median = |items: &mut [Chunk]| {
        let mid = n / 2;
        (mid, Extent::of(&items[..mid]), Extent::of(&items[mid..]))
    };
    let ext = e.c.max - e.c.min;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let (lo, w) = (e.c.min[axis], ext[axis]);
    if depth >= BALANCE_DEPTH || !(w > 0.0 && w.is_finite()) {
        // Too deep, or every centroid in one plane across this axis (then in one point): no
        // plane separates them; split by count.
        return median(items);
    }
    if n <= SORT_MAX {
        items.sort_unstable_by(|a, b| a.c2()[axis].total_cmp(&b.c2()[axis]));
        let mut right = [(0.0f32, 0usize); SORT_MAX];
        let mut acc = Extent::EMPTY;
        for i in (1..n).rev() {
            acc.add(&items[i]);
            right[i] = (acc.b.half_area(), acc.n);
        }
        let mut best = (f32::INFINITY, n / 2);
        let mut acc = Extent::EMPTY;
        for i in 1..n {
            acc.add(&items[i - 1]);
            let cost = acc.b.half_area() * acc.n as f32 + right[i].0 * right[i].1 as f32;
            if cost < best.0 {
                best = (cost, i);
            }
        }
        let mid = best.1;
        return (mid, Extent::of(&items[..mid]), Extent::of(&items[mid..]));
    }
    let scale = BINS as f32 / w;
    let bin_of = |c: &Chunk| (((c.c2()[axis] - lo) * scale) as usize).min(BINS - 1);
    let bin = |cs: &[Chunk]| {
        let mut bins = [Extent::EMPTY; BINS];
        for c in cs {
            bins[bin_of(c)].add(c);
        }
        bins
    };
    let bins = if n < PAR_SCAN {
        bin(items)
    } else {
        items.par_chunks(PAR_SCAN / 4).map(bin).reduce(
            || [Extent::EMPTY; BINS],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(&b) {
                    x.merge(y);
                }
                a
            },
        )
    };
    // Sweep from the right for suffix areas, then from the left for the cost.
    let mut right = [(0.0f32, 0usize); BINS];
    let mut acc = Extent::EMPTY;
    for i in (1..BINS).rev() {
        acc.merge(&bins[i]);
        right[i] = (acc.b.half_area(), acc.n);
    }
    let mut best = (f32::INFINITY, 0usize);
    let mut acc = Extent::EMPTY;
    for i in 1..BINS {
        acc.merge(&bins[i - 1]);
        if acc.n == 0 || right[i].1 == 0 {
            continue;
        }
        let cost = acc.b.half_area() * acc.n as f32 + right[i].0 * right[i].1 as f32;
        if cost < best.0 {
            best = (cost, i);
        }
    }
    let k = best.1;
    if k == 0 {
        // Every cost overflowed (huge coordinates): split by count.
        return median(items);
    }
    // In-place partition: bins below `k` go left.
    let (mut i, mut j) = (0, n);
    while i < j {
        if bin_of(&items[i]) < k {
            i += 1;
        } else {
            j -= 1;
            items.swap(i, j);
        }
    }
    if i == 0 || i == n {
        return median(items);
    }
    let (mut left, mut right) = (Extent::EMPTY, Extent::EMPTY);
    for b in &bins[..k] {
        left.merge(b);
    }
    for b in &bins[k..] {
        right.merge(b);
    }
    (i, left, right)
}

/// Whether a node of `count` triangles and bounds `nb` is cheaper as a leaf than split at SAH
/// cost `split` (traversal of an inner node ~ one triangle test per unit area).
fn leaf_pays(nb: &Bounds, count: usize, split: f32) -> bool {
    count <= MAX_LEAF && nb.half_area() + split >= nb.half_area() * count as f32
}

/// Chooses how to split `n` (2..=[`SWEEP_MAX`]) triangles in order, with bounds `bounds_at(i)`
/// (union `nb`): the exact SAH over every position, or `None` for a leaf.
fn sweep(
    n: usize,
    bounds_at: impl Fn(usize) -> Bounds,
    nb: &Bounds,
) -> Option<(usize, Bounds, Bounds)> {
    if !(2..=SWEEP_MAX).contains(&n) {
        return None;
    }
    // suffix[i]: area of the bounds of triangles i.. .
    let mut suffix = [0.0f32; SWEEP_MAX];
    let mut acc = Bounds::EMPTY;
    for i in (1..n).rev() {
        acc.grow(&bounds_at(i));
        suffix[i] = acc.half_area();
    }
    let mut best = (f32::INFINITY, 0usize);
    let mut left = Bounds::EMPTY;
    for (i, &right) in suffix.iter().enumerate().take(n).skip(1) {
        left.grow(&bounds_at(i - 1));
        let cost = left.half_area() * i as f32 + right * (n - i) as f32;
        if cost < best.0 {
            best = (cost, i);
        }
    }
    if leaf_pays(nb, n, best.0) {
        return None;
    }
    // best.1 == 0: every cost overflowed (huge coordinates); split in the middle.
    let mid = if best.1 == 0 { n / 2 } else { best.1 };
    let (mut left, mut right) = (Bounds::EMPTY, Bounds::EMPTY);
    for i in 0..n {
        let b = bounds_at(i);
        if i < mid {
            left.grow(&b);
        } else {
            right.grow(&b);
        }
    }
    Some((mid, left, right))
}

/// Cuts the triangles (in Morton order) into chunks that never straddle a cell of the Morton
/// grid at the level where cells hold about [`CHUNK`] triangles (the curve jumps between
/// cells, and a chunk across a jump would have a big, mostly empty box), nor exceed
/// `2 * CHUNK` triangles. Returns the chunks and the number of usable triangles.
fn make_chunks(tris: &[Tri], keys: &[Keyed], idx_bits: u32) -> (Vec<Chunk>, usize) {
    // hist[b]: neighbours whose codes first differ at bit b; cells at level s (codes equal
    // above bit s) number 1 + the neighbours differing at or above s.
    let code = |k: &Keyed| k.key >> idx_bits;
    const BLOCK: usize = 1 << 16;
    let count = |h: &mut [usize; 65], a: &Keyed, b: &Keyed| {
        h[(u64::BITS - (code(a) ^ code(b)).leading_zeros()) as usize] += 1;
    };
    let mut hist = keys
        .par_chunks(BLOCK)
        .map(|block| {
            let mut h = [0usize; 65];
            for w in block.windows(2) {
                count(&mut h, &w[0], &w[1]);
            }
            h
        })
        .reduce(
            || [0usize; 65],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        );
    // The pairs across block seams.
    for s in (BLOCK..keys.len()).step_by(BLOCK) {
        count(&mut hist, &keys[s - 1], &keys[s]);
    }
    let want = tris.len() / CHUNK;
    // The finest level (smallest `shift`) with at most `want` cells.
    let mut cells = 1usize;
    let mut shift = 64u32;
    for b in (1..=64).rev() {
        if cells + hist[b] > want {
            break;
        }
        cells += hist[b];
        shift = (b - 1) as u32;
    }
    let cell = |k: &Keyed| code(k).checked_shr(shift).unwrap_or(0);
    // Cut in parallel blocks (a block start is also a cut: one extra per 64k triangles).
    let parts: Vec<(Vec<Chunk>, usize)> = tris
        .par_chunks(BLOCK)
        .zip(keys.par_chunks(BLOCK))
        .enumerate()
        .map(|(k, (block, keys))| {
            let base = k * BLOCK;
            let mut chunks = Vec::with_capacity(block.len() / CHUNK + 16);
            let mut usable = 0;
            let mut start = 0;
            while let (Some(first), Some(t)) = (keys.get(start), block.get(start)) {
                let c = cell(first);
                let mut b = tri_bounds(t);
                usable += usize::from(t.id != Tri::NONE.id);
                let mut end = start + 1;
                while end - start < 2 * CHUNK
                    && keys.get(end).is_some_and(|k| cell(k) == c)
                    && let Some(t) = block.get(end)
                {
                    b.grow(&tri_bounds(t));
                    usable += usize::from(t.id != Tri::NONE.id);
                    end += 1;
                }
                chunks.push(Chunk {
                    min: b.min,
                    start: (base + start) as u32,
                    max: b.max,
                    count: (end - start) as u32,
                });
                start = end;
            }
            (chunks, usable)
        })
        .collect();
    let total = parts.iter().map(|p| p.0.len()).sum::<usize>();
    let mut chunks = Vec::with_capacity(total);
    let mut usable = 0;
    for (c, u) in parts {
        chunks.extend_from_slice(&c);
        usable += u;
    }
    (chunks, usable)
}

/// Words per [`Node`].
const NODE_WORDS: usize = std::mem::size_of::<Node>() / 4;

/// Node slots a subtree is built into, depth first (child links relative to the node, so
/// the slots can sit anywhere in the final array).
struct Out<'a> {
    nodes: &'a mut [Node],
    len: usize,
}

impl Out<'_> {
    /// Appends a node (leaf: `first` triangle and `count`) and returns its index. The slots
    /// hold the largest possible subtree, so they never run out; if they did, the node would
    /// be dropped, not written out of bounds.
    fn push(&mut self, nb: &Bounds, first: usize, count: usize) -> usize {
        if let Some(slot) = self.nodes.get_mut(self.len) {
            *slot = Node {
                min: nb.min,
                a: first as u32,
                max: nb.max,
                b: count as u32,
            };
        }
        self.len += 1;
        self.len - 1
    }

    /// Makes node `me` an inner node (`left_done == false`, before its left subtree) or links
    /// its right child to the next node to be pushed (`left_done == true`).
    fn link(&mut self, me: usize, left_done: bool) {
        let off = (self.len - me) as u32;
        if let Some(n) = self.nodes.get_mut(me) {
            if left_done {
                n.a = off;
            } else {
                n.b = 0;
            }
        }
    }
}

/// Builds the subtree over triangles `offset..offset + bounds.len()` (at most [`SWEEP_MAX`];
/// `bounds`: theirs; `nb`: the union) into `out`, depth first, splitting by the exact SAH along
/// the curve.
fn build_prims(bounds: &[Bounds], offset: usize, nb: Bounds, depth: u32, out: &mut Out<'_>) {
    let n = bounds.len();
    let me = out.push(&nb, offset, n);
    let split = if n <= 2 || depth >= MAX_DEPTH {
        None
    } else {
        sweep(n, |i| bounds.get(i).copied().unwrap_or(Bounds::EMPTY), &nb)
    };
    if let Some((mid, left, right)) = split {
        let (l, r) = bounds.split_at(mid);
        out.link(me, false);
        build_prims(l, offset, left, depth + 1, out);
        out.link(me, true);
        build_prims(r, offset + mid, right, depth + 1, out);
    }
}

/// Builds the subtree over the chunks `items` (extent `e`) into `out`, depth first: SAH splits
/// between chunks down to single chunks, then [`build_prims`] over each chunk's triangles
/// (`tris`, which leaves index). A leaf never spans two chunks, so the triangles never move.
fn build_chunks(tris: &[Tri], items: &mut [Chunk], e: Extent, depth: u32, out: &mut Out<'_>) {
    if let [ch] = items {
        let (s, n) = (ch.start as usize, ch.count as usize);
        // A chunk has at most 2 * CHUNK <= SWEEP_MAX triangles.
        let mut bounds = [Bounds::EMPTY; SWEEP_MAX];
        let ts = tris.get(s..s + n).unwrap_or(&[]);
        for (b, t) in bounds.iter_mut().zip(ts) {
            *b = tri_bounds(t);
        }
        build_prims(&bounds[..ts.len().min(SWEEP_MAX)], s, e.b, depth, out);
        return;
    }
    if items.is_empty() {
        return;
    }
    let me = out.push(&e.b, 0, 0);
    out.link(me, false);
    let (mid, left, right) = split_chunks(items, &e, depth);
    let (l, r) = items.split_at_mut(mid);
    build_chunks(tris, l, left, depth + 1, out);
    out.link(me, true);
    build_chunks(tris, r, right, depth + 1, out);
}

/// A subtree left to [`build_chunks`]: its chunks (a range of the plan's chunk list, after the
/// plan's partitions), extent and depth.
#[derive(Clone, Copy, Debug)]
struct Job {
    chunks: usize,
    extent: Extent,
    depth: u32,
}

/// The top of the tree, above the sequential subtrees.
enum Plan {
    /// An inner node with its bounds and children.
    Inner(Bounds, Box<Plan>, Box<Plan>),
    /// A subtree built by one task.
    Job(Job),
}

/// Plans the levels with at least [`PAR_MIN`] triangles over `items` (extent `e`),
/// partitioning the chunks in place, in parallel.
fn plan(items: &mut [Chunk], e: Extent, depth: u32) -> Plan {
    let n = items.len();
    if e.n < PAR_MIN || n < 2 {
        return Plan::Job(Job {
            chunks: n,
            extent: e,
            depth,
        });
    }
    let (mid, left, right) = split_chunks(items, &e, depth);
    let (l, r) = items.split_at_mut(mid);
    let (pl, pr) = crate::par::join(|| plan(l, left, depth + 1), || plan(r, right, depth + 1));
    Plan::Inner(e.b, Box::new(pl), Box::new(pr))
}

impl Plan {
    /// Node slots of the subtree: one per planned node, `2 m - 1` per job of `m` triangles.
    fn room(&self) -> usize {
        match self {
            Plan::Inner(_, l, r) => 1 + l.room() + r.room(),
            Plan::Job(j) => (2 * j.extent.n).max(2) - 1,
        }
    }

    /// Planned (inner) nodes.
    fn inner_count(&self) -> usize {
        match self {
            Plan::Inner(_, l, r) => 1 + l.inner_count() + r.inner_count(),
            Plan::Job(_) => 0,
        }
    }

    /// Writes the planned nodes into the front of `slots` (depth first, each job's room right
    /// after its parent's left link) and hands each job its room and its chunks (the front of
    /// `items`, in depth-first order).
    fn place<'a, 'b>(
        &self,
        slots: &'a mut [Node],
        items: &'b mut [Chunk],
        tasks: &mut Vec<(Job, &'a mut [Node], &'b mut [Chunk])>,
    ) -> &'b mut [Chunk] {
        match self {
            Plan::Inner(b, l, r) => {
                let left_room = l.room();
                let Some((me, rest)) = slots.split_first_mut() else {
                    return items;
                };
                *me = Node {
                    min: b.min,
                    a: (1 + left_room) as u32,
                    max: b.max,
                    b: 0,
                };
                let (ls, rs) = rest.split_at_mut(left_room.min(rest.len()));
                let items = l.place(ls, items, tasks);
                r.place(rs, items, tasks)
            }
            Plan::Job(j) => {
                let (mine, rest) = items.split_at_mut(j.chunks.min(items.len()));
                tasks.push((*j, slots, mine));
                rest
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;

    /// A xorshift generator of floats in `[-1, 1)`.
    struct Rng(u32);

    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            (self.0 >> 8) as f32 / (1u32 << 23) as f32 - 1.0
        }
        fn v(&mut self) -> Vec3 {
            Vec3::new(self.f(), self.f(), self.f())
        }
        fn below(&mut self, n: usize) -> usize {
            ((self.f() * 0.5 + 0.5) * n as f32) as usize % n.max(1)
        }
    }

    /// Every hit of the ray as `(triangle, t bits, against)`, sorted.
    type HitSet = Vec<(u32, u32, bool)>;

    /// The hits of a test of every triangle of `mesh` (the reference).
    fn brute(mesh: &Mesh, o: Vec3, d: Vec3, t0: f32, t1: f32, skip: &[u32]) -> HitSet {
        let mut out: HitSet = mesh
            .indices
            .iter()
            .enumerate()
            .filter_map(|(t, tri)| triangle(mesh, tri, t))
            .filter(|tri| !skip.contains(&tri.id))
            .filter_map(|tri| intersect(&tri, o, d, d.length()))
            .filter(|h| h.t > t0 && h.t < t1)
            .map(|h| (h.triangle, h.t.to_bits(), h.against))
            .collect();
        out.sort_unstable();
        out
    }

    fn bvh_hits(bvh: &Bvh, o: Vec3, d: Vec3, t0: f32, t1: f32, skip: &[u32]) -> HitSet {
        let mut out = Vec::new();
        bvh.for_each_hit(o, d, t0, t1, skip, |h| {
            out.push((h.triangle, h.t.to_bits(), h.against));
            true
        });
        out.sort_unstable();
        out
    }

    /// [`Bvh::count_layers`] done on a hit list.
    fn layers_of(hits: &HitSet, merge_t: f32) -> Layers {
        let mut hs: Vec<(f32, bool)> = hits.iter().map(|h| (f32::from_bits(h.1), h.2)).collect();
        hs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut l = Layers::default();
        let mut last = [f32::NEG_INFINITY; 2];
        for (t, against) in hs {
            let k = usize::from(against);
            if t - last[k] > merge_t {
                if against {
                    l.back += 1;
                } else {
                    l.front += 1;
                }
            }
            last[k] = t;
        }
        l
    }

    /// Random triangles of very different sizes and shapes, duplicates, degenerate ones and
    /// indices out of range.
    fn soup(n: usize, rng: &mut Rng) -> Mesh {
        let mut m = Mesh::default();
        for i in 0..n {
            let c = rng.v() * 2.0;
            let size = [0.001, 0.05, 0.3, 1.5][i % 4];
            let base = m.positions.len() as u32;
            m.positions.push(c + rng.v() * size);
            m.positions.push(c + rng.v() * size);
            m.positions.push(c + rng.v() * size);
            m.indices.push([base, base + 1, base + 2]);
            match i % 50 {
                0 => m.indices.push([base, base + 1, base + 2]),
                1 => m.indices.push([base, base, base + 1]),
                2 => m.indices.push([base, base + 1, u32::MAX]),
                _ => {}
            }
        }
        m
    }

    /// Checks the hierarchy's structure: every node's box holds its children's boxes and its
    /// triangles' (padded) bounds, links stay in range, the depth stays within the traversal
    /// stack, and every usable triangle is in exactly one leaf. Returns the deepest level.
    fn check_tree(bvh: &Bvh) -> u32 {
        let nodes = bvh.nodes();
        let contains = |outer: &Node, b: &Bounds| {
            outer.min.cmple(b.min).all() && outer.max.cmpge(b.max).all() || b.min.x > b.max.x
        };
        let mut seen = vec![0u32; bvh.tris.len()];
        let (mut reached, mut deepest) = (0usize, 0u32);
        let mut stack = vec![(0usize, 0u32)];
        while let Some((i, depth)) = stack.pop() {
            let n = nodes[i];
            reached += 1;
            deepest = deepest.max(depth);
            if n.b > 0 {
                let range = n.a as usize..(n.a + n.b) as usize;
                for (k, t) in range.clone().zip(&bvh.tris[range]) {
                    seen[k] += 1;
                    assert!(contains(&n, &tri_bounds(t)), "leaf {i} misses {k}");
                }
            } else {
                for c in [i + 1, i + n.a as usize] {
                    assert!(c > i && c < nodes.len(), "node {i} links to {c}");
                    let b = Bounds {
                        min: nodes[c].min,
                        max: nodes[c].max,
                    };
                    assert!(contains(&n, &b), "node {i} does not hold child {c}");
                    stack.push((c, depth + 1));
                }
            }
        }
        assert!(
            seen.iter().all(|&k| k == 1),
            "a triangle is in no leaf or in two"
        );
        assert_eq!(reached, bvh.node_count());
        assert_eq!(
            bvh.triangle_count(),
            bvh.tris.iter().filter(|t| t.id != Tri::NONE.id).count()
        );
        assert!(deepest <= MAX_DEPTH && (deepest as usize) < STACK);
        deepest
    }

    /// Compares every query with the brute-force reference on `rays` random rays through the
    /// mesh's box and `rays` rays from points on its triangles (skipping them, as visibility
    /// does); returns the number of hits seen.
    fn compare(mesh: &Mesh, rays: usize, seed: u32) -> usize {
        let bvh = Bvh::build(mesh);
        check_tree(&bvh);
        let mut rng = Rng(seed);
        let (lo, hi) = mesh.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(a, b), &p| (a.min(p), b.max(p)),
        );
        let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let mut total = 0;
        for r in 0..2 * rays {
            let (o, d, t0, t1, skip) = if r < rays {
                let o = centre + rng.v() * half * 1.5;
                let (t0, t1) = match r % 3 {
                    0 => (0.0, f32::INFINITY),
                    1 => (1e-4, 2.0),
                    _ => (0.3, 0.6),
                };
                (o, rng.v(), t0, t1, Vec::new())
            } else {
                let t = rng.below(mesh.indices.len());
                let [a, b, c] = mesh.indices[t].map(|i| {
                    mesh.positions
                        .get(i as usize)
                        .copied()
                        .unwrap_or(Vec3::ZERO)
                });
                let (u, v) = (rng.f().abs(), rng.f().abs());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let o = a + (b - a) * u + (c - a) * v;
                (o, rng.v(), 1e-5, f32::INFINITY, vec![t as u32])
            };
            let want = brute(mesh, o, d, t0, t1, &skip);
            let got = bvh_hits(&bvh, o, d, t0, t1, &skip);
            assert_eq!(got, want, "ray {r}: {o} + t {d}, t in ({t0}, {t1})");
            let closest = |h: &HitSet| h.iter().map(|h| f32::from_bits(h.1)).reduce(f32::min);
            assert_eq!(closest(&got), closest(&want));
            assert_eq!(bvh.any_hit(o, d, t0, t1, &skip), !want.is_empty());
            assert_eq!(
                bvh.count_layers(o, d, t0, t1, &skip, 1e-4),
                layers_of(&want, 1e-4)
            );
            let mut calls = 0;
            let stopped = bvh.for_each_hit(o, d, t0, t1, &skip, |_| {
                calls += 1;
                false
            });
            assert_eq!(
                (stopped, calls),
                (!want.is_empty(), usize::from(!want.is_empty()))
            );
            total += want.len();
        }
        total
    }

    #[test]
    fn hits_match_brute_force_on_procedural_meshes() {
        let mut rng = Rng(0x9e37_79b9);
        let meshes = [
            ("torus", procedural::torus(1.0, 0.35, 40, 20)),
            ("sphere", procedural::uv_sphere(24, 48)),
            ("cube", procedural::cube()),
            ("knot", procedural::torus_knot(2, 3, 128, 12)),
            ("blob", procedural::blob(40)),
            ("soup", soup(3000, &mut rng)),
        ];
        for (k, (name, mesh)) in meshes.iter().enumerate() {
            let hits = compare(mesh, 600, 1234 + k as u32);
            assert!(
                hits > 300,
                "{name}: only {hits} hits, the test is not meaningful"
            );
        }
    }

    #[test]
    fn hits_match_brute_force_on_a_big_mesh() {
        // 4 * 260^2 = 270k triangles: enough chunks for the parallel binning and many
        // planned levels and tasks.
        let mesh = procedural::blob(260);
        assert!(mesh.indices.len() / CHUNK > PAR_SCAN);
        let hits = compare(&mesh, 60, 77);
        assert!(hits > 30, "only {hits} hits");
    }

    #[test]
    fn trees_are_well_formed() {
        let mut rng = Rng(5);
        for (mesh, tight) in [
            (procedural::blob(200), true),
            (procedural::uv_sphere(64, 128), true),
            (soup(20_000, &mut rng), false),
            (procedural::uv_sphere(3, 4), false),
        ] {
            let bvh = Bvh::build(&mesh);
            let depth = check_tree(&bvh);
            assert!(depth < 64, "depth {depth}");
            // A good tree on a surface: about 40 box or triangle tests per random ray through
            // the root box (measured 44 for the blob, 36 for the sphere; testing every
            // triangle would cost 16k-160k). The soup of big overlapping triangles has no
            // cheap tree.
            assert!(!tight || bvh.sah_cost() < 90.0, "SAH {}", bvh.sah_cost());
        }
    }

    #[test]
    fn all_triangles_in_one_point_or_plane() {
        // Coincident centroids: no plane separates them; the depth must stay bounded.
        let mut m = Mesh::default();
        for i in 0..5000 {
            let a = i as f32 * 0.001;
            let base = m.positions.len() as u32;
            m.positions.extend([
                Vec3::new(a.cos(), a.sin(), 0.0),
                Vec3::ZERO,
                -Vec3::new(a.cos(), a.sin(), 0.0),
            ]);
            m.positions.push(Vec3::Z);
            m.indices.push([base, base + 3, base + 2]);
        }
        let bvh = Bvh::build(&m);
        assert_eq!(bvh.triangle_count(), 5000);
        check_tree(&bvh);
        // A ray down the z axis at x = 0.001 crosses every fan blade near the centre.
        assert_eq!(
            bvh_hits(&bvh, Vec3::new(1e-3, 2e-3, -1.0), Vec3::Z, 0.0, 10.0, &[]),
            brute(&m, Vec3::new(1e-3, 2e-3, -1.0), Vec3::Z, 0.0, 10.0, &[])
        );
    }

    #[test]
    fn closed_sphere_has_one_layer_each_side() {
        let mesh = procedural::uv_sphere(32, 64);
        let bvh = Bvh::build(&mesh);
        // Through the centre, also exactly through vertices and edges (poles, equator ring).
        for d in [
            Vec3::Z,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.3, 0.2, 0.9),
        ] {
            let l = bvh.count_layers(-d * 5.0, d, 0.0, 100.0, &[], 1e-4);
            assert_eq!(l, Layers { front: 1, back: 1 }, "direction {d}");
            assert_eq!(l.qi(), 1);
        }
    }

    #[test]
    fn empty_degenerate_and_non_finite() {
        let bvh = Bvh::build(&Mesh::default());
        assert!(!bvh.any_hit(Vec3::ZERO, Vec3::Z, 0.0, 1.0, &[]));
        assert_eq!((bvh.node_count(), bvh.sah_cost()), (0, 0.0));
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            indices: vec![[0, 1, 2], [0, 1, 7], [7, 0, 1]],
            ..Mesh::default()
        };
        assert_eq!(Bvh::build(&mesh).triangle_count(), 0);
        // Non-finite and huge corners next to one usable triangle.
        let mesh = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::NAN,
                Vec3::INFINITY,
                Vec3::splat(3e38),
                Vec3::splat(-3e38),
            ],
            indices: vec![
                [0, 1, 2],
                [3, 0, 1],
                [0, 4, 1],
                [5, 6, 0],
                [5, 0, 6],
                [1, 2, 3],
            ],
            ..Mesh::default()
        };
        let bvh = Bvh::build(&mesh);
        check_tree(&bvh);
        let ray = (Vec3::new(0.2, 0.2, -1.0), Vec3::Z);
        assert_eq!(
            bvh_hits(&bvh, ray.0, ray.1, 0.0, 5.0, &[]),
            brute(&mesh, ray.0, ray.1, 0.0, 5.0, &[])
        );
        assert!(bvh.any_hit(ray.0, ray.1, 0.0, 5.0, &[]));
        // Bad rays hit nothing.
        assert!(!bvh.any_hit(Vec3::NAN, Vec3::Z, 0.0, 5.0, &[]));
        assert!(!bvh.any_hit(ray.0, Vec3::ZERO, 0.0, 5.0, &[]));
        assert!(!bvh.any_hit(ray.0, ray.1, f32::NAN, 5.0, &[]));
    }
}
