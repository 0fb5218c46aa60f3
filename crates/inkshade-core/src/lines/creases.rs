//! Creases and material borders on edges with many faces: the view-independent kinds of
//! [`LineExtractor`](super::LineExtractor) in `O(k log k)` for an edge of `k` faces.
//!
//! The rule compares every pair of an edge's faces
//! ([`brute_force_static_kinds`](super::brute_force_static_kinds)): `k(k-1)/2` pairs, 800
//! million for the 40,000 faces that a fanned polygon repeating its corners puts on one edge.
//! [`LineExtractor`](super::LineExtractor) finds exactly the same kinds in `O(k log k)`:
//!
//! - *material*: two ids differ iff one differs from the first (equality is transitive);
//! - *crease*, `k <= 16`: the pair loop itself;
//! - *crease*, `k > 16`: a search for a pair of non-zero normals with `f32` dot product
//!   (glam's `Vec3::dot`) below `c = cos(crease angle)`, as follows.
//!
//! Normals with a NaN component are dropped (their dot products are NaN, never below `c`), and
//! so are zero ones (the rule skips them). The rest are sorted by their bits: two equal normals
//! form a pair whose dot product is the normal's own square, checked once per run, and every
//! other pair's result depends only on the two values, so one normal of each run is kept. Over
//! the distinct normals, a k-d tree (median splits along the widest axis, leaves of at most 8)
//! with `f64` bounding boxes; the search takes pairs of nodes `(A, B)`, starting from
//! `(root, root)`, and covers every pair of distinct normals exactly once (`(A, A)` covers the
//! pairs inside `A`: its children's with themselves and with each other).
//!
//! *Proof that the search answers as the loop does.* For `x` in `A`'s box and `y` in `B`'s,
//! `x·y = Σ x_i y_i` is a sum of per-axis bilinear terms, each extreme at a corner of its two
//! intervals, so `x·y ∈ [lo, hi]` with `lo` (`hi`) the sum of the per-axis smallest (largest)
//! corner products, and `Σ |x_i y_i| <= M`, the sum of the per-axis largest corner magnitudes.
//! The `f32` dot product of three terms differs from `x·y` by at most `γ₃ Σ |x_i y_i|` plus
//! `3 * 2⁻¹⁵⁰` for products that underflow (Higham's bound, `γ₃ = 3u/(1 - 3u) < 2e-7`,
//! `u = 2⁻²⁴`, whatever the order of the sums). In `f64` the corner products of `f32` bounds
//! are exact and each sum of three is within `2⁻⁵² M`. With `err = (2e-7 + 1e-15) M + 1e-44`:
//! - if `lo - err >= c`, every pair of the block has an `f32` dot product `>= c`: none is a
//!   crease, and the block is skipped;
//! - if `hi + err < c` (and the block holds a pair), every pair's `f32` dot product is below
//!   `c`: the edge is a crease;
//! - otherwise the larger node is split, and two leaves compare their pairs in `f32`, as the
//!   loop does.
//!
//! So every pair is either computed as the loop computes it or decided by a bound that the
//! loop's own `f32` result provably satisfies: the answer is the loop's, bit for bit (the
//! tests check it against [`brute_force_static_kinds`](super::brute_force_static_kinds)). The bound
//! needs components of at most `2³²` (products then cannot overflow); an edge with a larger or
//! infinite component, which no topology of this crate has (its normals are unit or zero), takes
//! the pair loop.
//!
//! *Cost.* Sorting and the tree take `O(k log k)`. The search splits only node pairs whose dot
//! range straddles `c ± err`. Every face of an edge contains the edge, so its normal lies on
//! the great circle perpendicular to it (up to welding): for points along a curve, a node has
//! a bounded number of straddling partners of its size at each depth, and the search visits
//! `O(k)` node pairs. Only distinct normals whose pairs are within rounding (`4e-7`) of the
//! threshold must all be compared, which takes a crafted topology.

use glam::Vec3;

use super::reference::{face_lookups, pair_kinds};
use super::{LineKinds, faces_of};
use crate::mesh::Mesh;
use crate::topology::Topology;

/// The view-independent kinds of edge `e` (before masking):
/// [`brute_force_static_kinds`](super::brute_force_static_kinds)'s answer, found in `O(k log k)`
/// for an edge of `k` faces (see the module docs).
pub(super) fn static_kinds(mesh: &Mesh, topo: &Topology, e: usize, cos_crease: f32) -> LineKinds {
    let f = faces_of(topo, e);
    let (normal, material) = face_lookups(mesh, topo);
    if f.len() <= PAIR_LOOP_MAX {
        return pair_kinds(f, normal, material, cos_crease);
    }
    let mut k = LineKinds::BOUNDARY;
    // Two of the materials differ iff one differs from the first.
    if f.iter().any(|&b| material(b) != material(f[0])) {
        k |= LineKinds::MATERIAL;
    }
    if crease_among(f.iter().map(|&a| normal(a)).collect(), cos_crease) {
        k |= LineKinds::CREASE;
    }
    k
}

/// Edges with at most this many faces are classified by the pair loop (at most 120 pairs);
/// larger ones by [`crease_among`].
const PAIR_LOOP_MAX: usize = 16;

/// Members of a leaf of [`crease_among`]'s tree.
const CREASE_LEAF: usize = 8;

/// Components beyond this magnitude (and infinite ones) keep the rounding bound of the module
/// docs from holding; normals with one are compared by the pair loop.
const CREASE_RANGE: f32 = 4_294_967_296.0; // 2^32

/// Bound on the relative rounding of an `f32` dot product of three terms: `γ₃ = 3u / (1 - 3u)`
/// with `u = 2⁻²⁴` is `1.79e-7`.
const DOT_REL: f64 = 2e-7;

/// Bound on the rounding of the `f64` interval sums (relative to the same magnitude), and on
/// the absolute error of three `f32` products that underflow (`3 * 2⁻¹⁵⁰`, with room).
const SUM_REL: f64 = 1e-15;
const DOT_ABS: f64 = 1e-44;

/// Whether two of `normals` (zero ones ignored, a pair being two positions of the list) have an
/// `f32` dot product below `c`: the pair loop's crease rule, decided by a search over a k-d
/// tree of the distinct normals that prunes, with a certified rounding bound, the blocks of
/// pairs whose dot products all lie on one side of `c` (see the module docs for the proof).
fn crease_among(mut n: Vec<Vec3>, c: f32) -> bool {
    if c.is_nan() {
        return false;
    }
    // A NaN component makes every dot product NaN, which is never below `c`.
    n.retain(|v| *v != Vec3::ZERO && !v.is_nan());
    let key = |v: &Vec3| [v.x, v.y, v.z].map(f32::to_bits);
    n.sort_unstable_by_key(key);
    // Two faces with the same normal: the pair's dot product is that normal's square.
    if n.windows(2)
        .any(|w| key(&w[0]) == key(&w[1]) && w[0].dot(w[0]) < c)
    {
        return true;
    }
    n.dedup_by_key(|v| key(v));
    if n.len() <= PAIR_LOOP_MAX
        || n.iter()
            .any(|v| !v.is_finite() || v.abs().max_element() > CREASE_RANGE)
    {
        return pairs_below(&n, &n, c, true);
    }
    let mut nodes = Vec::with_capacity(2 * n.len().div_ceil(CREASE_LEAF));
    kd_build(&mut n, 0, &mut nodes);
    let c64 = f64::from(c);
    let mut stack = vec![(0u32, 0u32)];
    while let Some((a, b)) = stack.pop() {
        let (na, nb) = (&nodes[a as usize], &nodes[b as usize]);
        let (lo, hi, mag) = dot_range(na, nb);
        let err = (DOT_REL + SUM_REL) * mag + DOT_ABS;
        if lo - err >= c64 {
            continue;
        }
        if hi + err < c64 && (a != b || na.len() > 1) {
            return true;
        }
        if a == b {
            match na.children {
                Some([l, r]) => stack.extend([(l, l), (r, r), (l, r)]),
                None if pairs_below(na.members(&n), na.members(&n), c, true) => return true,
                None => {}
            }
            continue;
        }
        let split_a = match (na.children, nb.children) {
            (None, None) => {
                if pairs_below(na.members(&n), nb.members(&n), c, false) {
                    return true;
                }
                continue;
            }
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (Some(_), Some(_)) => na.len() >= nb.len(),
        };
        match (split_a, na.children, nb.children) {
            (true, Some([l, r]), _) => stack.extend([(l, b), (r, b)]),
            (false, _, Some([l, r])) => stack.extend([(a, l), (a, r)]),
            _ => {}
        }
    }
    false
}

/// Whether a pair of `a` × `b` (`i < j` within one list when `same`) has a dot product below
/// `c`.
fn pairs_below(a: &[Vec3], b: &[Vec3], c: f32, same: bool) -> bool {
    a.iter().enumerate().any(|(i, x)| {
        let b = if same { &b[i + 1..] } else { b };
        b.iter().any(|y| x.dot(*y) < c)
    })
}

/// A node of [`crease_among`]'s k-d tree: the bounding box of its members (a range of the
/// reordered normals) and its children.
struct KdNode {
    lo: [f64; 3],
    hi: [f64; 3],
    start: u32,
    end: u32,
    children: Option<[u32; 2]>,
}

impl KdNode {
    fn len(&self) -> usize {
        (self.end - self.start) as usize
    }
    fn members<'a>(&self, n: &'a [Vec3]) -> &'a [Vec3] {
        &n[self.start as usize..self.end as usize]
    }
}

/// Builds the subtree over `pts` (which start at `offset` in the whole list), reordering them:
/// median splits along the widest axis, leaves of at most [`CREASE_LEAF`]. Returns its root.
fn kd_build(pts: &mut [Vec3], offset: usize, nodes: &mut Vec<KdNode>) -> u32 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pts.iter() {
        for (i, x) in p.to_array().into_iter().enumerate() {
            lo[i] = lo[i].min(f64::from(x));
            hi[i] = hi[i].max(f64::from(x));
        }
    }
    let me = nodes.len() as u32;
    nodes.push(KdNode {
        lo,
        hi,
        start: offset as u32,
        end: (offset + pts.len()) as u32,
        children: None,
    });
    if pts.len() > CREASE_LEAF {
        let axis = (0..3)
            .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
            .unwrap_or(0);
        let mid = pts.len() / 2;
        pts.select_nth_unstable_by(mid, |p, q| p[axis].total_cmp(&q[axis]));
        let (l, r) = pts.split_at_mut(mid);
        let left = kd_build(l, offset, nodes);
        let right = kd_build(r, offset + mid, nodes);
        nodes[me as usize].children = Some([left, right]);
    }
    me
}

/// The range `[lo, hi]` of the exact dot products `x·y`, `x` in `a`'s box and `y` in `b`'s
/// (computed in `f64`: each product of `f32` bounds is exact, each sum of three is within
/// [`SUM_REL`] of the magnitude), and that magnitude `Σ max |x_i y_i|`.
fn dot_range(a: &KdNode, b: &KdNode) -> (f64, f64, f64) {
    let (mut lo, mut hi, mut mag) = (0.0, 0.0, 0.0);
    for i in 0..3 {
        let p = [
            a.lo[i] * b.lo[i],
            a.lo[i] * b.hi[i],
            a.hi[i] * b.lo[i],
            a.hi[i] * b.hi[i],
        ];
        lo += p.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        hi += p.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        mag += p.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    }
    (lo, hi, mag)
}
