//! A bounding-volume hierarchy over a mesh's triangles, for exact ray-cast visibility
//! ([`crate::visibility`], [`crate::bands`]).
//!
//! # Build
//!
//! Binned surface-area-heuristic (SAH) splits along the longest axis of the centroid bounds
//! ([`BINS`] bins); a node becomes a leaf when it has at most 2 triangles, or at most
//! [`MAX_LEAF`] and the SAH finds no cheaper split. Subtrees above [`PAR_MIN`]
//! triangles are built in parallel with `rayon::join` into their own node vectors and then
//! concatenated: child links are stored *relative* to the parent's index, so concatenation needs
//! no fix-up. The result is a flat node array (32-byte nodes, depth-first order: the left child
//! directly follows its parent).
//!
//! Degenerate triangles (zero area), triangles with a non-finite corner and triangles whose
//! indices are out of range are left out: they cannot hide anything.
//!
//! # Ray test
//!
//! Möller–Trumbore with a relative tolerance: barycentric coordinates are accepted down to
//! `-BARY_EPS` (a scale-free relative tolerance), so a ray through a shared edge hits at least
//! one (usually both) of the triangles and no ray leaks through a closed mesh; rays closer to
//! parallel than `PARALLEL_EPS` (relative to the triangle's area and the direction's length)
//! miss. [`Bvh::count_layers`] merges hits of the same facing at nearly equal distances, so a
//! ray through an edge counts one surface, not two.

use glam::Vec3;
use rayon::prelude::*;

use crate::mesh::Mesh;

/// Number of SAH bins per split.
pub const BINS: usize = 16;
/// A node with at most this many triangles becomes a leaf when splitting does not pay (SAH).
pub const MAX_LEAF: usize = 4;
/// Subtrees with at least this many triangles are built in parallel.
pub const PAR_MIN: usize = 16 * 1024;
/// Barycentric tolerance of the triangle test (relative: barycentrics are scale-free).
const BARY_EPS: f32 = 1e-5;
/// A ray whose direction is closer to the triangle's plane than this (sine of the angle) misses.
const PARALLEL_EPS: f32 = 1e-7;
/// Traversal stack depth; the build never exceeds it (depth is capped at `MAX_DEPTH`).
const STACK: usize = 96;
/// Deepest node level the build creates (a subtree this deep becomes a leaf).
const MAX_DEPTH: u32 = 80;

/// One node of the flat hierarchy (32 bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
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
    nodes: Vec<Node>,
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

/// A triangle's bounds during the build; the build partitions these in place, so every level
/// reads contiguous memory.
#[derive(Clone, Copy, Debug)]
struct Prim {
    min: Vec3,
    max: Vec3,
    /// Index into the unordered triangle list.
    idx: u32,
}

impl Prim {
    /// Twice the bounds' centre along `axis` (the factor 2 cancels in binning).
    #[inline]
    fn c2(&self, axis: usize) -> f32 {
        self.min[axis] + self.max[axis]
    }
}

/// Above this many triangles, a node's bounds and bins are computed in parallel.
const PAR_SCAN: usize = 1 << 17;

impl Bvh {
    /// Builds the hierarchy over `mesh`'s triangles (in parallel; see the module docs).
    ///
    /// Never panics: triangles that cannot occlude (degenerate, non-finite, out-of-range
    /// indices) are skipped, and an empty mesh gives an empty hierarchy that nothing hits.
    pub fn build(mesh: &Mesh) -> Bvh {
        let tris: Vec<Tri> = mesh
            .indices
            .par_iter()
            .enumerate()
            .filter_map(|(t, tri)| {
                let p = tri.map(|i| mesh.positions.get(i as usize).copied());
                let (Some(a), Some(b), Some(c)) = (p[0], p[1], p[2]) else {
                    return None;
                };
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
            })
            .collect();
        Self::from_tris(tris)
    }

    fn from_tris(tris: Vec<Tri>) -> Bvh {
        if tris.is_empty() {
            return Bvh::default();
        }
        let mut prims: Vec<Prim> = tris
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                let mut b = Bounds::EMPTY;
                b.grow_point(t.v0);
                b.grow_point(t.v0 + t.e1);
                b.grow_point(t.v0 + t.e2);
                Prim {
                    min: b.min,
                    max: b.max,
                    idx: i as u32,
                }
            })
            .collect();
        let mut nodes = Vec::with_capacity(tris.len() / 2 + 1);
        build_node(&mut prims, 0, 0, &mut nodes);
        let tris = prims.par_iter().map(|p| tris[p.idx as usize]).collect();
        Bvh { nodes, tris }
    }

    /// Number of triangles in the hierarchy (degenerate ones are not).
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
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
        if self.nodes.is_empty()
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
            let Some(node) = self.nodes.get(i) else {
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
        // Hits go to a small fixed buffer for merging; beyond it they are counted unmerged.
        const CAP: usize = 48;
        let mut buf = [(0.0f32, false); CAP];
        let mut n = 0usize;
        let mut extra = Layers::default();
        self.for_each_hit(origin, dir, t_min, t_max, skip, |h| {
            if n < CAP {
                buf[n] = (h.t, h.against);
                n += 1;
            } else if h.against {
                extra.back += 1;
            } else {
                extra.front += 1;
            }
            true
        });
        let hits = &mut buf[..n];
        hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut layers = extra;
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

/// Node bounds and centroid bounds (doubled centroids) of `prims`.
fn prim_bounds(prims: &[Prim]) -> (Bounds, Bounds) {
    let scan = |ps: &[Prim]| {
        let (mut nb, mut cb) = (Bounds::EMPTY, Bounds::EMPTY);
        for p in ps {
            nb.min = nb.min.min(p.min);
            nb.max = nb.max.max(p.max);
            cb.grow_point(p.min + p.max);
        }
        (nb, cb)
    };
    if prims.len() < PAR_SCAN {
        return scan(prims);
    }
    prims.par_chunks(PAR_SCAN / 4).map(scan).reduce(
        || (Bounds::EMPTY, Bounds::EMPTY),
        |(mut a, mut b), (c, d)| {
            a.grow(&c);
            b.grow(&d);
            (a, b)
        },
    )
}

/// Builds the subtree over `prims` (global offset `offset`) and appends it to `out` in
/// depth-first order.
fn build_node(prims: &mut [Prim], offset: usize, depth: u32, out: &mut Vec<Node>) {
    let (nb, cb) = prim_bounds(prims);
    let me = out.len();
    out.push(Node {
        min: nb.min,
        a: offset as u32,
        max: nb.max,
        b: prims.len() as u32,
    });
    let n = prims.len();
    if n <= 2 || depth >= MAX_DEPTH {
        return;
    }
    let Some(mid) = split(prims, &nb, &cb) else {
        return;
    };
    let (left, right) = prims.split_at_mut(mid);
    out[me].b = 0;
    if n >= PAR_MIN {
        let (l, r) = rayon::join(
            || {
                let mut v = Vec::with_capacity(left.len());
                build_node(left, offset, depth + 1, &mut v);
                v
            },
            || {
                let mut v = Vec::with_capacity(right.len());
                build_node(right, offset + mid, depth + 1, &mut v);
                v
            },
        );
        out[me].a = (1 + l.len()) as u32;
        out.extend_from_slice(&l);
        out.extend_from_slice(&r);
    } else {
        build_node(left, offset, depth + 1, out);
        out[me].a = (out.len() - me) as u32;
        build_node(right, offset + mid, depth + 1, out);
    }
}

/// Per-bin triangle counts and bounds.
type Bins = ([u32; BINS], [Bounds; BINS]);

/// Chooses a split and partitions `prims`; returns the size of the left part, or `None` to make
/// a leaf. `cb` bounds the doubled centroids.
fn split(prims: &mut [Prim], nb: &Bounds, cb: &Bounds) -> Option<usize> {
    let n = prims.len();
    let ext = cb.max - cb.min;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let (lo, e) = (cb.min[axis], ext[axis]);
    if !e.is_finite() || e <= 0.0 {
        // All centroids coincide: no plane separates them; split by count if too many.
        return (n > MAX_LEAF).then_some(n / 2);
    }
    let scale = BINS as f32 / e;
    let bin_of = |p: &Prim| (((p.c2(axis) - lo) * scale) as usize).min(BINS - 1);
    let bin = |ps: &[Prim]| -> Bins {
        let mut counts = [0u32; BINS];
        let mut bins = [Bounds::EMPTY; BINS];
        for p in ps {
            let b = bin_of(p);
            counts[b] += 1;
            bins[b].min = bins[b].min.min(p.min);
            bins[b].max = bins[b].max.max(p.max);
        }
        (counts, bins)
    };
    let (counts, bins) = if n < PAR_SCAN {
        bin(prims)
    } else {
        prims.par_chunks(PAR_SCAN / 4).map(bin).reduce(
            || ([0; BINS], [Bounds::EMPTY; BINS]),
            |(mut c, mut b), (c2, b2)| {
                for i in 0..BINS {
                    c[i] += c2[i];
                    b[i].grow(&b2[i]);
                }
                (c, b)
            },
        )
    };
    // Sweep from the right for suffix areas, then from the left for the cost.
    let mut right_area = [0.0f32; BINS];
    let mut acc = Bounds::EMPTY;
    let mut cnt = [0u32; BINS];
    let mut c = 0;
    for i in (1..BINS).rev() {
        acc.grow(&bins[i]);
        c += counts[i];
        right_area[i] = acc.half_area();
        cnt[i] = c;
    }
    let mut best = (f32::INFINITY, 0usize);
    let mut acc = Bounds::EMPTY;
    let mut lc = 0u32;
    for i in 0..BINS - 1 {
        acc.grow(&bins[i]);
        lc += counts[i];
        let rc = cnt[i + 1];
        if lc == 0 || rc == 0 {
            continue;
        }
        let cost = acc.half_area() * lc as f32 + right_area[i + 1] * rc as f32;
        if cost < best.0 {
            best = (cost, i + 1);
        }
    }
    if best.1 == 0 {
        // No bin boundary separates the centroids: split by count.
        return (n > MAX_LEAF).then_some(n / 2);
    }
    let leaf_cost = nb.half_area() * n as f32;
    // Traversal cost of an inner node ~ one triangle test per unit area.
    let split_cost = nb.half_area() + best.0;
    if split_cost >= leaf_cost && n <= MAX_LEAF {
        return None;
    }
    let split_bin = best.1;
    // In-place partition: bins below `split_bin` go left.
    let mut i = 0;
    let mut j = n;
    while i < j {
        if bin_of(&prims[i]) < split_bin {
            i += 1;
        } else {
            j -= 1;
            prims.swap(i, j);
        }
    }
    (i > 0 && i < n).then_some(i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;

    /// Brute-force reference for `any_hit`.
    fn brute(bvh: &Bvh, o: Vec3, d: Vec3, tmax: f32) -> bool {
        bvh.tris
            .iter()
            .any(|t| intersect(t, o, d, d.length()).is_some_and(|h| h.t > 1e-4 && h.t < tmax))
    }

    #[test]
    fn matches_brute_force() {
        let mesh = procedural::torus(1.0, 0.35, 40, 20);
        let bvh = Bvh::build(&mesh);
        assert_eq!(bvh.triangle_count(), mesh.indices.len());
        let mut seed = 12345u32;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Vec3::new(rnd(), rnd(), rnd()) * 2.0;
            let d = Vec3::new(rnd(), rnd(), rnd());
            let a = bvh.any_hit(o, d, 1e-4, 10.0, &[]);
            assert_eq!(a, brute(&bvh, o, d, 10.0), "ray {o} {d}");
            hits += usize::from(a);
        }
        assert!(hits > 200, "too few hits to be a meaningful test: {hits}");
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
    fn empty_and_degenerate() {
        let bvh = Bvh::build(&Mesh::default());
        assert!(!bvh.any_hit(Vec3::ZERO, Vec3::Z, 0.0, 1.0, &[]));
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            indices: vec![[0, 1, 2], [0, 1, 7]],
            ..Mesh::default()
        };
        assert_eq!(Bvh::build(&mesh).triangle_count(), 0);
    }
}
