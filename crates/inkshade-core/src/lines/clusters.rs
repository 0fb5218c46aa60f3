//! Face clusters with conservative facing bounds: the per-frame silhouette pass decides whole
//! clusters first, tests faces one by one only where a cluster may be mixed, and compares only
//! the edges whose faces may disagree.
//!
//! # Layout
//!
//! Faces are bucketed into a coarse grid, then split recursively inside each cell (kd-style,
//! along the widest of the centroid axes and the weighted normal axes) into clusters of at most
//! [`CLUSTER`] faces, and each cluster likewise into four *words* of 32 faces. Cluster `c` owns
//! the face slots `c * CLUSTER ..`; its facing codes are four `u64` words of one array (bit `j`:
//! slot `j` of the word is front, bit `32 + j`: back), so parallel tasks never share a word.
//!
//! Every edge with exactly two faces is either *interior* (both faces in one cluster, grouped by
//! the pair of words its faces are in) or *cross* (grouped by cluster pair, then in runs by word
//! pair); both store their faces as `u8` offsets within the clusters. Edges with one face can
//! never be silhouettes (the missing face is "neither"); non-manifold edges are kept apart.
//!
//! # Per frame
//!
//! 1. Each cluster is classified from its bounds: all front, all back, or mixed.
//! 2. A mixed cluster's faces are tested from a 16-bit quantized copy of their planes (8 bytes
//!    a face instead of 16, which matters since the pass is memory bound); a face whose
//!    approximate `d` is within the quantization error bound of 0 is tested exactly from its
//!    `f32` plane. The 2-bit *class* of each word says whether it holds a front face and whether
//!    it holds a back face.
//! 3. A group of edges (interior or cross) is compared face by face only when the classes of its
//!    two words include both a front and a back face; otherwise none of its edges can be a
//!    silhouette.
//! 4. Silhouettes are marked in a bitmap over edge ids, which is read back in edge order.
//!
//! # Why the shortcuts are exact
//!
//! The per-face test is `d = (P.x v.x + P.z v.z) + (P.y v.y + P.w s)` in `f32`
//! ([`super::plane_distance`]) with the stored plane `P = (N, w)` and `(v, s) = (eye, 1)` or
//! `(dir, 0)`. It differs from the exact `d* = N·v + w s` by at most
//! `R = γ₄ Σ|terms| ≤ 2⁻²² (|N|max |v|₁ + |w|max s)`.
//!
//! *Cluster test.* With a cluster centre `c` and axis `a` (unit up to `f32` rounding), exactly
//! `d* = (N·a) t + N·u⊥ + s (N·c + w)` where `u = v - s c`, `t = a·u`, `u⊥ = u - t a`, so `d*`
//! lies in `[min(A t) - B|u⊥|, max(A t) + B|u⊥|] + s [H0, H1]` for the stored ranges `A ∋ N·a`,
//! `B ≥ |N - (N·a)a|`, `[H0, H1] ∋ N·c + w` (computed in f64, rounded outward). The non-unit
//! axis adds at most `2⁻²³ |N|max |u|`. The test demands a margin of `2⁻¹⁹` times those
//! magnitudes (over 4× `R`), so "all front" means every face's float `d > 0` and "all back"
//! every face's `d <= 0`, exactly as the per-face test would find.
//!
//! *Quantized face test.* Each normal component is stored as `round(32767 N_i / |N|max)` and
//! the height `N·c + w` as `round(32767 (h - Hmid) / Hhalf)`, so the quantized plane is within
//! `|N|max / 65534` (per component) and `Hhalf / 65534` of the real one. The approximate `d`
//! then differs from `d*` by at most `(|N|max |u|₁ + Hhalf s) / 65534` plus its own `f32`
//! rounding; the test accepts its sign only beyond that bound plus `R` (with slack), and
//! otherwise computes the exact float `d`.
//!
//! Clusters with a degenerate or non-finite plane, views whose terms could overflow `f32`, and
//! NaN views are always "mixed" and tested exactly face by face.

use crate::par::prelude::*;
use glam::{DVec3, Vec3, Vec4};

use super::{
    Viewpoint, face_centroid, face_plane, faces_of, facing_code, grazing_threshold, plane_distance,
};
use crate::mesh::Mesh;
use crate::topology::Topology;

/// Faces per cluster: a multiple of 32 (whole facing words) and at most 256 (slot offsets are
/// `u8`).
pub(super) const CLUSTER: usize = 128;
/// Clusters per parallel task.
const BLOCK: usize = 64;
/// Faces per word.
const WORD: usize = 32;
/// Facing words per cluster.
const WORDS: usize = CLUSTER / WORD;
/// Word pairs `(i, j)`, `i <= j`, of a cluster: the interior edge groups.
const PAIRS: usize = WORDS * (WORDS + 1) / 2;
/// A facing word whose 32 slots are all front / all back.
const ALL_FRONT: u64 = 0xffff_ffff;
const ALL_BACK: u64 = 0xffff_ffff << 32;
/// Facing codes and class bits of a word or cluster: holds a front face / holds a back face.
const HAS_FRONT: u8 = 1;
const HAS_BACK: u8 = 2;
/// Per-cluster class: 2 bits per word ([`HAS_FRONT`], [`HAS_BACK`]) and, from bit
/// [`SUMMARY`], their OR.
type Class = u16;
const SUMMARY: u32 = 14;
/// The class of an all-front / all-back cluster.
const CLASS_FRONT: Class = 0x5555 >> (16 - 2 * WORDS) | 1 << SUMMARY;
const CLASS_BACK: Class = 0xaaaa >> (16 - 2 * WORDS) | 2 << SUMMARY;
/// Bits of a cross-edge run header: word in `a` (3), word in `b` (3), length.
const RUN_LEN_BITS: u32 = 10;
const RUN_MAX: u16 = (1 << RUN_LEN_BITS) - 1;
// The summary bits sit above the word classes.
const _: () =
    assert!(2 * WORDS <= SUMMARY as usize && CLUSTER.is_multiple_of(WORD) && CLUSTER <= 256);
/// Relative margin of the cluster test (see the module docs).
const MARGIN: f64 = 1.0 / (1u64 << 19) as f64;
/// Absolute margin (subnormal rounding of the `f32` products; far above it).
const TINY: f64 = 1e-30;
/// Above this, an `f32` term of the per-face test could overflow: no cluster is classified.
const SCALE_LIMIT: f64 = 1e36;
/// Quantization steps of the 16-bit planes.
const Q: f64 = 32767.0;
/// Below this many faces a split is done on the current thread.
const PAR_SPLIT: usize = 1 << 13;
/// How much a node's normal spread counts against its extent when choosing a split axis
/// (normal components, in `[-1, 1]`, are scaled by the node's diagonal times this). Splitting
/// by normal where they spread most narrows the clusters' normal cones, so more clusters are
/// decided whole.
const NORMAL_WEIGHT: f32 = 8.0;
/// Target faces per grid cell, assuming a surface covers about `3 G²` of the `G³` cells.
const CELL_FACES: f64 = 30000.0;
/// At most this many grid cells per axis.
const MAX_GRID: usize = 64;

/// The 16-bit quantized planes of one word (see the module docs), by slot; padding is 0.
#[derive(Clone, Copy, Debug, Default)]
struct Quantized {
    x: [i16; WORD],
    y: [i16; WORD],
    z: [i16; WORD],
    h: [i16; WORD],
}

/// Conservative facing bounds of one cluster's planes (see the module docs).
#[derive(Clone, Copy, Debug, Default)]
struct Bounds {
    /// Centre `c` (the height term is relative to it).
    center: Vec3,
    /// Axis `a` (unit up to `f32` rounding; used as stored).
    axis: Vec3,
    /// Range of `N·a`.
    along: [f32; 2],
    /// Bound on `|N - (N·a)a|`.
    across: f32,
    /// Range of `N·c + w`.
    height: [f32; 2],
    /// Largest `|N|` (also the normals' quantization scale).
    nmax: f32,
    /// Largest `|w|`.
    wmax: f32,
    /// Largest distance of a face centroid from `center` (for the hysteresis margin).
    radius: f32,
    /// Faces in the cluster (`1..=CLUSTER`).
    count: u16,
    /// Whether every plane is finite and non-degenerate (otherwise always mixed and tested
    /// exactly).
    usable: bool,
    /// Whether the interior edges are grouped by word pair (always, unless a group would
    /// exceed 255 edges, which only a malformed topology can cause; then all are tested).
    grouped: bool,
}

/// The data of cluster `c` that only a mixed frame reads: its words' bounds and quantized
/// planes, and where its interior edges are (from `start`, in [`PAIRS`] groups of `counts[p]`
/// edges for the word pairs `(0,0), (0,1), .., (1,1), ..`, up to `end`).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
struct Mixed {
    words: [Bounds; WORDS],
    start: u32,
    end: u32,
    counts: [u8; PAIRS],
    quantized: [Quantized; WORDS],
}

/// Work done by the last frame (see [`super::ExtractStats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Work {
    pub mixed: usize,
    pub front: usize,
    pub back: usize,
    pub faces: usize,
    pub exact: usize,
    pub edges: usize,
}

impl std::ops::Add for Work {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            mixed: self.mixed + o.mixed,
            front: self.front + o.front,
            back: self.back + o.back,
            faces: self.faces + o.faces,
            exact: self.exact + o.exact,
            edges: self.edges + o.edges,
        }
    }
}

/// The clustered silhouette data of one mesh and its per-frame buffers.
#[derive(Debug, Default)]
pub(super) struct Clusters {
    bounds: Vec<Bounds>,
    /// What a mixed cluster needs, in one record per cluster (so that its memory is one
    /// contiguous run).
    mixed: Vec<Mixed>,
    /// Exact face planes by slot (padding NaN), for the faces the quantized test leaves open.
    planes: Vec<Vec4>,
    /// By slot: the face centroid and `|N|` (padding NaN), for the grazing test of hysteresis
    /// ([`super::grazing_threshold`]).
    graze: Vec<Vec4>,
    /// Interior edges as [`edge_record`]s (slot offsets within the cluster).
    int_edges: Vec<u64>,
    /// Cross-edge groups of cluster `a` (the lower one): `group_start[a]..group_start[a + 1]`,
    /// each the other cluster (`group_b`, all read every frame) and its first run and first
    /// edge (`group_at`, read for the groups that may hold a silhouette; the next group's end
    /// them, and there is a sentinel at the end).
    group_start: Vec<u32>,
    group_b: Vec<u32>,
    group_at: Vec<[u32; 2]>,
    /// Runs of a group: `(word in a) << 13 | (word in b) << 10 | length`, each over the next
    /// `length` edges of `cross_edges`.
    runs: Vec<u16>,
    /// Cross edges as [`edge_record`]s (slot offsets in cluster `a`, in cluster `b`).
    cross_edges: Vec<u64>,
    /// Non-manifold edges and the slots of their faces (`nm_slots[nm_start[i]..nm_start[i+1]]`).
    nm_edges: Vec<u32>,
    nm_start: Vec<u32>,
    nm_slots: Vec<u32>,
    /// Per frame: word classes by cluster (2 bits per word), facing words by slot, silhouette
    /// bit per edge.
    class: Vec<Class>,
    facing: Vec<u64>,
    bits: Vec<u64>,
    /// The previous frame's facing words (swapped with `facing` after each frame), and whether
    /// there was a previous frame on these clusters.
    prev: Vec<u64>,
    prev_valid: bool,
    /// Per frame: the silhouettes found by each block of [`BLOCK`] clusters (kept, like their
    /// capacity, between frames).
    hits: Vec<Vec<u32>>,
    work: Work,
}

/// One face's sort record while clusters are built: its centroid and normal (zero when not
/// finite) as split keys, each as [`sortable`] bits (so comparing keys is an integer compare).
#[derive(Clone, Copy, Debug)]
struct Item {
    keys: [u32; 6],
    face: u32,
}

/// Order-preserving bits of an `f32` (the order of `f32::total_cmp`).
#[inline]
fn sortable(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 { !b } else { b | 1 << 31 }
}

/// The inverse of [`sortable`].
#[inline]
fn unsortable(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & !(1 << 31) } else { !k })
}

/// The per-frame view in f64: `(v, s)`, the 1-norm and length of `v`, and in f32 for the
/// exact test; and the sine of the facing hysteresis angle (0: off) in both.
#[derive(Clone, Copy)]
struct View {
    v: DVec3,
    s: f64,
    v1: f64,
    vlen: f64,
    q: Vec4,
    h: f64,
    hf: f32,
}

/// The index of word pair `(i, j)`, `i <= j < WORDS`, in the interior groups.
const fn pair_index(i: usize, j: usize) -> usize {
    // Pairs (0,0..3), (1,1..3), (2,2..3), (3,3).
    i * WORDS - i * (i + 1) / 2 + j
}

/// Whether two facing lookups (a word shifted right to a slot) make a silhouette: one holds a
/// front face (bit 0) and one a back face (bit 32).
#[inline]
fn differ(a: u64, b: u64) -> bool {
    let x = a | b;
    x & (x >> 32) & 1 != 0
}

/// The class of word `i` of a cluster.
#[inline]
fn word_class(c: Class, i: usize) -> Class {
    (c >> (2 * i)) & 3
}

/// Packs bit 0 of each of the 8 bytes of `x` into the 8 low bits (byte `k` to bit `k`).
#[inline]
fn pack8(x: u64) -> u64 {
    ((x & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080)) >> 56
}

/// One cluster's edges, while clusters are built: its interior edges by word pair, and its
/// cross edges in groups by other cluster and runs by word pair (offsets local).
#[derive(Debug, Default)]
struct ClusterEdges {
    interior: Vec<u64>,
    counts: [u32; PAIRS],
    group_b: Vec<u32>,
    group_at: Vec<[u32; 2]>,
    runs: Vec<u16>,
    cross: Vec<u64>,
}

/// Sorts the edges of cluster `c` (each an edge id and its two slots, the one in `c` first).
fn cluster_edges(c: usize, edges: &[(u32, [u32; 2])]) -> ClusterEdges {
    let word = |s: u32| (s as usize / WORD) % WORDS;
    let local = |s: u32| (s as usize % CLUSTER) as u8;
    let cluster = |s: u32| s as usize / CLUSTER;
    let mut out = ClusterEdges::default();
    // Interior: by word pair, then edge id. Cross: by (other cluster, word in c, word in the
    // other), then edge id.
    // Sort keys: the group key above the edge id (edges are unique, so are the keys).
    let mut interior: Vec<(u64, u64)> = Vec::with_capacity(edges.len());
    let mut cross: Vec<(u64, u64)> = Vec::with_capacity(edges.len());
    for &(e, [s, t]) in edges {
        if cluster(t) == c {
            let p = pair_index(word(s).min(word(t)), word(s).max(word(t)));
            let (a, b) = if word(s) <= word(t) { (s, t) } else { (t, s) };
            interior.push((
                (p as u64) << 32 | u64::from(e),
                edge_record(e, local(a), local(b)),
            ));
        } else {
            let k = (cluster(t) as u64) << 6 | (word(s) as u64) << 3 | word(t) as u64;
            cross.push((k << 32 | u64::from(e), edge_record(e, local(s), local(t))));
        }
    }
    interior.sort_unstable_by_key(|x| x.0);
    out.interior.reserve(interior.len());
    for &(key, r) in &interior {
        if let Some(n) = out.counts.get_mut((key >> 32) as usize) {
            *n += 1;
        }
        out.interior.push(r);
    }
    cross.sort_unstable_by_key(|x| x.0);
    out.cross.reserve(cross.len());
    let mut last = u64::MAX;
    for (i, &(key, r)) in cross.iter().enumerate() {
        let k = key >> 32;
        out.cross.push(r);
        if last == u64::MAX || last >> 6 != k >> 6 {
            out.group_b.push((k >> 6) as u32);
            out.group_at.push([out.runs.len() as u32, i as u32]);
            last = u64::MAX;
        }
        match out.runs.last_mut() {
            Some(run) if last == k && *run & RUN_MAX < RUN_MAX => *run += 1,
            _ => {
                out.runs.push((((k & 63) as u16) << RUN_LEN_BITS) | 1);
                last = k;
            }
        }
    }
    out
}

impl Clusters {
    /// Builds the clusters of `mesh` (whose topology `check_topology` accepted).
    pub(super) fn build(&mut self, mesh: &Mesh, topo: &Topology) {
        let nf = mesh.indices.len();
        let (mut order, mut cents, cells) = bucket(mesh);

        // Split every cell into clusters, and every cluster into words; keep the centroids in
        // the same order.
        let mut slices: Vec<(&mut [u32], &mut [Vec3])> = Vec::with_capacity(cells.len());
        let (mut rest, mut rest_c): (&mut [u32], &mut [Vec3]) = (&mut order, &mut cents);
        for &n in &cells {
            let (cell, tail) = rest.split_at_mut(n.min(rest.len()));
            let (cell_c, tail_c) = rest_c.split_at_mut(n.min(rest_c.len()));
            slices.push((cell, cell_c));
            rest = tail;
            rest_c = tail_c;
        }
        slices.par_iter_mut().for_each(|(cell, cell_c)| {
            let mut items: Vec<Item> = cell
                .iter()
                .zip(cell_c.iter())
                .map(|(&f, &c)| {
                    let n = topo
                        .face_normals
                        .get(f as usize)
                        .copied()
                        .filter(|n| n.is_finite())
                        .unwrap_or(Vec3::ZERO);
                    Item {
                        keys: [c.x, c.y, c.z, n.x, n.y, n.z].map(sortable),
                        face: f,
                    }
                })
                .collect();
            split(&mut items, CLUSTER);
            for cluster in items.chunks_mut(CLUSTER) {
                split(cluster, WORD);
            }
            for ((o, oc), it) in cell.iter_mut().zip(cell_c.iter_mut()).zip(&items) {
                let [x, y, z, ..] = it.keys.map(unsortable);
                *o = it.face;
                *oc = Vec3::new(x, y, z);
            }
        });
        drop(slices);

        // Clusters: (first index into `order`, count), cells in order.
        let mut list: Vec<(usize, usize)> = Vec::new();
        let mut at = 0;
        for &n in &cells {
            for k in (0..n).step_by(CLUSTER) {
                list.push((at + k, CLUSTER.min(n - k)));
            }
            at += n;
        }
        let nc = list.len();
        let faces = |&(s, n): &(usize, usize)| order.get(s..s + n).unwrap_or(&[]);
        let centroids = |&(s, n): &(usize, usize)| cents.get(s..s + n).unwrap_or(&[]);

        self.planes.clear();
        self.planes
            .resize(nc * CLUSTER, Vec4::new(0.0, 0.0, 0.0, f32::NAN));
        self.mixed.clear();
        self.mixed.resize(nc, Mixed::default());
        self.planes
            .par_chunks_mut(CLUSTER)
            .zip(self.mixed.par_iter_mut())
            .zip(list.par_iter())
            .map(|((planes, mixed), c)| {
                let (faces, cents) = (faces(c), centroids(c));
                for (p, &f) in planes.iter_mut().zip(faces) {
                    *p = face_plane(mesh, topo, f as usize);
                }
                let planes = planes.get(..faces.len()).unwrap_or(planes);
                for (((wb, qz), cents), planes) in mixed
                    .words
                    .iter_mut()
                    .zip(&mut mixed.quantized)
                    .zip(cents.chunks(WORD))
                    .zip(planes.chunks(WORD))
                {
                    *wb = cluster_bounds(cents, planes);
                    if wb.usable {
                        quantize(wb, planes, qz);
                    }
                }
                cluster_bounds(cents, planes)
            })
            .collect_into_vec(&mut self.bounds);
        self.graze.clear();
        self.graze.resize(nc * CLUSTER, Vec4::NAN);
        self.graze
            .par_chunks_mut(CLUSTER)
            .zip(self.planes.par_chunks(CLUSTER))
            .zip(list.par_iter())
            .for_each(|((graze, planes), c)| {
                for ((g, p), &cent) in graze.iter_mut().zip(planes).zip(centroids(c)) {
                    *g = cent.extend(p.truncate().length());
                }
            });
        let mut slot_of = vec![u32::MAX; nf];
        for (c, l) in list.iter().enumerate() {
            for (i, &f) in faces(l).iter().enumerate() {
                if let Some(o) = slot_of.get_mut(f as usize) {
                    *o = (c * CLUSTER + i) as u32;
                }
            }
        }
        drop(order);
        self.build_edges(topo, &slot_of, nc);

        self.class.clear();
        self.class.resize(nc, 0);
        self.facing.clear();
        self.facing.resize(nc * WORDS, 0);
        self.prev.clear();
        self.prev.resize(nc * WORDS, 0);
        self.prev_valid = false;
        self.bits.clear();
        self.bits.resize(topo.edges.len().div_ceil(64), 0);
        self.hits.resize_with(nc.div_ceil(BLOCK), Vec::new);
        self.work = Work::default();
    }

    /// Sorts the edges into interior, cross and non-manifold lists.
    fn build_edges(&mut self, topo: &Topology, slot_of: &[u32], nc: usize) {
        let ne = topo.edges.len();
        let slot = |f: u32| slot_of.get(f as usize).copied().unwrap_or(u32::MAX);
        // Per edge: the two slots of a manifold edge (`u32::MAX` otherwise), the lower first;
        // the edge belongs to the lower slot's cluster.
        let pairs: Vec<[u32; 2]> = (0..ne)
            .into_par_iter()
            .map(|e| match faces_of(topo, e) {
                &[f, g] if slot(f) != u32::MAX && slot(g) != u32::MAX => {
                    [slot(f).min(slot(g)), slot(f).max(slot(g))]
                }
                _ => [u32::MAX; 2],
            })
            .collect();
        // Per slab of clusters (a few per thread, each scanning all edges for its own): the
        // edges of each cluster in edge order, then sorted into groups and runs.
        let slabs = crate::par::current_num_threads().clamp(1, 64);
        let per_slab = nc.div_ceil(slabs).max(1);
        let per: Vec<ClusterEdges> = (0..slabs)
            .into_par_iter()
            .flat_map_iter(|k| {
                let (c0, c1) = (k * per_slab, ((k + 1) * per_slab).min(nc));
                let owner = |p: &[u32; 2]| {
                    let c = p[0] as usize / CLUSTER;
                    (c0..c1).contains(&c).then(|| c - c0)
                };
                // Counting sort of this slab's edges by cluster (edge order within).
                let mut start = vec![0u32; c1.saturating_sub(c0) + 1];
                for p in &pairs {
                    if let Some(n) = owner(p).and_then(|c| start.get_mut(c + 1)) {
                        *n += 1;
                    }
                }
                for c in 1..start.len() {
                    start[c] += start[c - 1];
                }
                let mut mine = vec![(0u32, [0u32; 2]); start.last().copied().unwrap_or(0) as usize];
                let mut cursor = start.clone();
                for (e, p) in pairs.iter().enumerate() {
                    if let Some(at) = owner(p).and_then(|c| cursor.get_mut(c)) {
                        if let Some(o) = mine.get_mut(*at as usize) {
                            *o = (e as u32, *p);
                        }
                        *at += 1;
                    }
                }
                (c0..c1)
                    .map(|c| {
                        let (s, t) = (start[c - c0] as usize, start[c - c0 + 1] as usize);
                        cluster_edges(c, mine.get(s..t).unwrap_or(&[]))
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        drop(pairs);

        // Flatten (offsets first, then the copies in parallel).
        let mut offsets = Vec::with_capacity(per.len());
        let (mut ni, mut nr, mut nx) = (0u32, 0u32, 0u32);
        for ((ce, m), b) in per.iter().zip(&mut self.mixed).zip(&mut self.bounds) {
            offsets.push((nr, nx));
            m.start = ni;
            ni += ce.interior.len() as u32;
            m.end = ni;
            nr += ce.runs.len() as u32;
            nx += ce.cross.len() as u32;
            for (n, &count) in m.counts.iter_mut().zip(&ce.counts) {
                *n = u8::try_from(count).unwrap_or(u8::MAX);
                b.grouped &= count <= u32::from(u8::MAX);
            }
        }
        self.int_edges.clear();
        self.int_edges.par_extend(
            per.par_iter()
                .flat_map_iter(|ce| ce.interior.iter().copied()),
        );
        self.cross_edges.clear();
        self.cross_edges
            .par_extend(per.par_iter().flat_map_iter(|ce| ce.cross.iter().copied()));
        self.runs.clear();
        self.runs
            .par_extend(per.par_iter().flat_map_iter(|ce| ce.runs.iter().copied()));
        self.group_b.clear();
        self.group_b.par_extend(
            per.par_iter()
                .flat_map_iter(|ce| ce.group_b.iter().copied()),
        );
        self.group_at.clear();
        self.group_at
            .par_extend(per.par_iter().zip(&offsets).flat_map_iter(|(ce, &(r, e))| {
                ce.group_at.iter().map(move |&[r0, e0]| [r + r0, e + e0])
            }));
        self.group_at.push([nr, nx]);
        self.group_start.clear();
        let mut g = 0u32;
        for ce in &per {
            self.group_start.push(g);
            g += ce.group_b.len() as u32;
        }
        self.group_start.push(g);
        drop(per);

        // Non-manifold edges and their faces' slots.
        self.nm_edges.clear();
        self.nm_start.clear();
        self.nm_slots.clear();
        self.nm_start.push(0);
        self.nm_edges.par_extend(
            (0..ne as u32)
                .into_par_iter()
                .filter(|&e| faces_of(topo, e as usize).len() > 2),
        );
        for &e in &self.nm_edges {
            self.nm_slots
                .extend(faces_of(topo, e as usize).iter().map(|&f| slot(f)));
            self.nm_start.push(self.nm_slots.len() as u32);
        }
    }

    /// The last frame's work.
    pub(super) fn work(&self) -> Work {
        self.work
    }

    /// Finds this frame's silhouette edges: `chunk_out[i]` receives, sorted, those with ids in
    /// `i * edge_chunk ..` (`chunk_out` has `edges.div_ceil(edge_chunk)` entries; `edge_chunk`
    /// is a multiple of 64).
    ///
    /// With `sin_h > 0` (the sine of the hysteresis angle), a face whose facing value is within
    /// [`super::grazing_threshold`] of 0 keeps its facing from the previous call (when it had
    /// one); clusters are decided whole only when that cannot happen to any of their faces.
    pub(super) fn silhouettes(&mut self, view: &Viewpoint, sin_h: f32, out: &mut Vec<u32>) {
        let (v, s) = match *view {
            Viewpoint::Perspective { eye } => (eye, 1.0),
            Viewpoint::Orthographic { dir_to_eye } => (dir_to_eye, 0.0),
        };
        let v64 = v.as_dvec3();
        let hf = if sin_h.is_finite() {
            sin_h.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let view = View {
            v: v64,
            s: f64::from(s),
            v1: v64.abs().element_sum(),
            vlen: v64.length(),
            q: v.extend(s),
            h: f64::from(hf),
            hf,
        };
        // Pass 1: classify clusters; facing words of every slot; interior edges of mixed ones.
        let Self {
            facing,
            class,
            bounds,
            hits,
            ..
        } = self;
        let frame = Frame {
            mixed: &self.mixed,
            planes: &self.planes,
            graze: &self.graze,
            prev: (hf > 0.0 && self.prev_valid).then_some(self.prev.as_slice()),
            int_edges: &self.int_edges,
            view,
        };
        let mut work = facing
            .par_chunks_mut(WORDS * BLOCK)
            .zip(class.par_chunks_mut(BLOCK))
            .zip(bounds.par_chunks(BLOCK))
            .zip(hits.par_iter_mut())
            .enumerate()
            .map(|(block, (((words, class), bounds), hits))| {
                hits.clear();
                let mut work = Work::default();
                frame.block(block * BLOCK, words, class, bounds, hits, &mut work);
                work
            })
            .reduce(Work::default, |a, b| a + b);

        // Pass 2: cross edges between clusters, and words, that may disagree.
        let cross = Cross {
            class: &self.class,
            facing: &self.facing,
            group_start: &self.group_start,
            group_b: &self.group_b,
            group_at: &self.group_at,
            runs: &self.runs,
            cross_edges: &self.cross_edges,
        };
        work.edges += self
            .class
            .par_chunks(BLOCK)
            .zip(self.hits.par_iter_mut())
            .enumerate()
            .map(|(block, (class, hits))| {
                class
                    .iter()
                    .enumerate()
                    .map(|(i, &ca)| cross.cluster(block * BLOCK + i, ca, hits))
                    .sum::<usize>()
            })
            .sum::<usize>();
        // The hits, into the bitmap (one thread: plain writes, no atomics).
        for &e in self.hits.iter().flatten() {
            set_bit(&mut self.bits, e);
        }
        // Non-manifold edges: silhouettes when any two faces disagree.
        for (i, &e) in self.nm_edges.iter().enumerate() {
            let s = self.nm_start.get(i).copied().unwrap_or(0) as usize;
            let t = self.nm_start.get(i + 1).copied().unwrap_or(0) as usize;
            let m = self
                .nm_slots
                .get(s..t)
                .unwrap_or(&[])
                .iter()
                .fold(0, |m, &s| m | cross.look(s as usize));
            if differ(m, 0) {
                set_bit(&mut self.bits, e);
            }
        }
        work.edges += self.nm_edges.len();
        self.work = work;

        // The set bits, in edge order, clearing them for the next frame (one thread: a few
        // tens of microseconds, less than waking the pool again).
        out.clear();
        for (i, w) in self.bits.iter_mut().enumerate() {
            let mut x = *w;
            if x != 0 {
                *w = 0;
                while x != 0 {
                    out.push(i as u32 * 64 + x.trailing_zeros());
                    x &= x - 1;
                }
            }
        }
        // This frame's facing becomes the history; every word of `facing` is written again
        // next frame.
        std::mem::swap(&mut self.facing, &mut self.prev);
        self.prev_valid = true;
    }

    /// Forgets the previous frame's facing (hysteresis starts afresh).
    pub(super) fn reset_history(&mut self) {
        self.prev_valid = false;
    }
}

/// An edge and the slot offsets of its two faces, packed: `e | a << 32 | b << 40`.
const fn edge_record(e: u32, a: u8, b: u8) -> u64 {
    e as u64 | (a as u64) << 32 | (b as u64) << 40
}

/// The fields of an [`edge_record`].
#[inline]
const fn edge_fields(r: u64) -> (u32, u8, u8) {
    (r as u32, (r >> 32) as u8, (r >> 40) as u8)
}

/// Marks edge `e` as a silhouette.
#[inline]
fn set_bit(bits: &mut [u64], e: u32) {
    if let Some(w) = bits.get_mut((e >> 6) as usize) {
        *w |= 1 << (e & 63);
    }
}

/// What pass 1 reads.
struct Frame<'a> {
    mixed: &'a [Mixed],
    planes: &'a [Vec4],
    graze: &'a [Vec4],
    /// The previous frame's facing words, when hysteresis is on and there was one.
    prev: Option<&'a [u64]>,
    int_edges: &'a [u64],
    view: View,
}

impl Frame<'_> {
    /// Pass 1 for the clusters `first..` of one block: their classes and facing words, and
    /// their interior silhouettes (into `hits`), counting the work done into `work`.
    ///
    /// The clusters are classified first; then each mixed one is processed while the records
    /// of the next are already being loaded (plain reads whose values are not waited for, so
    /// that the memory latency overlaps the work).
    fn block(
        &self,
        first: usize,
        words: &mut [u64],
        class: &mut [Class],
        bounds: &[Bounds],
        hits: &mut Vec<u32>,
        work: &mut Work,
    ) {
        let mut mixed = [0u8; BLOCK];
        let mut count = 0;
        for (i, ((words, class), b)) in words
            .chunks_exact_mut(WORDS)
            .zip(class.iter_mut())
            .zip(bounds)
            .enumerate()
        {
            match classify(b, &self.view) {
                HAS_FRONT => {
                    words.fill(ALL_FRONT);
                    *class = CLASS_FRONT;
                    work.front += 1;
                }
                HAS_BACK => {
                    words.fill(ALL_BACK);
                    *class = CLASS_BACK;
                    work.back += 1;
                }
                _ => {
                    if let Some(m) = mixed.get_mut(count) {
                        *m = i as u8;
                        count += 1;
                    }
                }
            }
        }
        let mixed = mixed.get(..count).unwrap_or(&[]);
        let mut sink = mixed.first().map_or(0, |&i| self.touch(first + i as usize));
        for (k, &i) in mixed.iter().enumerate() {
            if let Some(&next) = mixed.get(k + 1) {
                sink ^= self.touch(first + next as usize);
            }
            let i = i as usize;
            if let (Some(w), Some(cl), Some(b)) = (
                words.get_mut(i * WORDS..(i + 1) * WORDS),
                class.get_mut(i),
                bounds.get(i),
            ) {
                self.cluster(first + i, b, w, cl, hits, work);
            }
        }
        std::hint::black_box(sink);
    }

    /// Reads one value from each cache line of the records a mixed cluster `c` will need.
    fn touch(&self, c: usize) -> u64 {
        let Some(m) = self.mixed.get(c) else {
            return 0;
        };
        let mut x = 0u64;
        for (w, q) in m.words.iter().zip(&m.quantized) {
            x ^= u64::from(w.count) ^ (q.x[0] ^ q.y[0] ^ q.z[0] ^ q.h[0]) as u64;
        }
        let edges = self
            .int_edges
            .get(m.start as usize..m.end as usize)
            .unwrap_or(&[]);
        for r in edges.iter().step_by(8) {
            x ^= r;
        }
        x
    }

    /// Pass 1 for mixed cluster `c`: its class and facing words, and its interior silhouettes
    /// (into `hits`), counting the work done into `work`.
    fn cluster(
        &self,
        c: usize,
        b: &Bounds,
        words: &mut [u64],
        class: &mut Class,
        hits: &mut Vec<u32>,
        work: &mut Work,
    ) {
        let view = &self.view;
        // Each word: decided whole by its own bounds, or face by face.
        let n = b.count as usize;
        let planes = self.planes.get(c * CLUSTER..c * CLUSTER + n).unwrap_or(&[]);
        let Some(mixed) = self.mixed.get(c) else {
            return;
        };
        let mut codes = [0u8; CLUSTER];
        for (i, (codes, planes)) in codes
            .chunks_exact_mut(WORD)
            .zip(planes.chunks(WORD))
            .enumerate()
        {
            let Ok(codes): Result<&mut [u8; WORD], _> = codes.try_into() else {
                continue;
            };
            let wb = &mixed.words[i % WORDS];
            match classify(wb, view) {
                HAS_FRONT => codes
                    .iter_mut()
                    .take(planes.len())
                    .for_each(|c| *c = HAS_FRONT),
                HAS_BACK => codes
                    .iter_mut()
                    .take(planes.len())
                    .for_each(|c| *c = HAS_BACK),
                _ if view.h > 0.0 => {
                    // Hysteresis: every face exactly, with its grazing test.
                    work.faces += planes.len();
                    work.exact += planes.len();
                    let base = c * CLUSTER + i * WORD;
                    for (j, (code, &p)) in codes.iter_mut().zip(planes).enumerate() {
                        *code = self.sticky_code(base + j, p);
                    }
                }
                _ => {
                    work.faces += planes.len();
                    work.exact += match mixed.quantized.get(i) {
                        Some(qz) if wb.usable => face_codes(wb, qz, planes, view, codes),
                        _ => {
                            for (code, &p) in codes.iter_mut().zip(planes) {
                                *code = facing_code(p, view.q) as u8;
                            }
                            planes.len()
                        }
                    };
                }
            }
        }
        let cls = pack_words(&codes, words);
        *class = cls;
        work.edges += self.interior(mixed, b, cls, &codes, hits);
        work.mixed += 1;
    }

    /// The facing code of slot `slot` (plane `p`) under hysteresis: its previous code when the
    /// face is grazing ([`super::grazing_threshold`]) and had a facing last frame, else the
    /// plain code.
    fn sticky_code(&self, slot: usize, p: Vec4) -> u8 {
        let fresh = facing_code(p, self.view.q) as u8;
        let Some(prev) = self.prev else {
            return fresh;
        };
        let d = plane_distance(p, self.view.q);
        let g = self.graze.get(slot).copied().unwrap_or(Vec4::NAN);
        if d.abs() < grazing_threshold(self.view.hf, g.w, g.truncate(), self.view.q) {
            let w = prev.get(slot / WORD).map_or(0, |w| w >> (slot % WORD));
            let old = ((w & 1) as u8 * HAS_FRONT) | (((w >> 32) & 1) as u8 * HAS_BACK);
            if old != 0 {
                return old;
            }
        }
        fresh
    }

    /// Marks the silhouettes among the interior edges of a mixed cluster whose word pair may
    /// disagree; returns how many edges were compared.
    fn interior(
        &self,
        mixed: &Mixed,
        b: &Bounds,
        cls: Class,
        codes: &[u8; CLUSTER],
        hits: &mut Vec<u32>,
    ) -> usize {
        let look = |s: u8| codes[s as usize % CLUSTER];
        let mut test = |edges: &[u64]| {
            for &r in edges {
                let (e, a, b) = edge_fields(r);
                if look(a) | look(b) == HAS_FRONT | HAS_BACK {
                    hits.push(e);
                }
            }
            edges.len()
        };
        let mut at = mixed.start as usize;
        if !b.grouped {
            return test(self.int_edges.get(at..mixed.end as usize).unwrap_or(&[]));
        }
        let counts = mixed.counts;
        let mut tested = 0;
        for i in 0..WORDS {
            for j in i..WORDS {
                let len = counts[pair_index(i, j)] as usize;
                if word_class(cls, i) | word_class(cls, j) == 3 {
                    tested += test(self.int_edges.get(at..at + len).unwrap_or(&[]));
                }
                at += len;
            }
        }
        tested
    }
}

/// Packs a cluster's facing codes into its facing words; returns its class byte.
fn pack_words(codes: &[u8; CLUSTER], words: &mut [u64]) -> Class {
    let mut cls: Class = 0;
    for (i, (w, codes)) in words.iter_mut().zip(codes.chunks_exact(WORD)).enumerate() {
        let (mut front, mut back) = (0u64, 0u64);
        for (k, eight) in codes.chunks_exact(8).enumerate() {
            let mut bytes = [0u8; 8];
            bytes.copy_from_slice(eight);
            let x = u64::from_le_bytes(bytes);
            front |= pack8(x) << (8 * k);
            back |= pack8(x >> 1) << (8 * k);
        }
        *w = front | (back << 32);
        cls |= (Class::from(front != 0) | Class::from(back != 0) << 1) << (2 * i);
    }
    let any = (0..WORDS).fold(0, |m, i| m | word_class(cls, i));
    cls | any << SUMMARY
}

/// What pass 2 reads.
struct Cross<'a> {
    class: &'a [Class],
    facing: &'a [u64],
    group_start: &'a [u32],
    group_b: &'a [u32],
    group_at: &'a [[u32; 2]],
    runs: &'a [u16],
    cross_edges: &'a [u64],
}

impl Cross<'_> {
    /// The facing word of slot `s`, shifted to it (bit 0: front, bit 32: back).
    #[inline]
    fn look(&self, s: usize) -> u64 {
        self.facing.get(s / WORD).map_or(0, |w| w >> (s % WORD))
    }

    /// Pass 2 for the cross edges of cluster `a` (class byte `ca`) with later clusters;
    /// returns how many edges were compared.
    fn cluster(&self, a: usize, ca: Class, hits: &mut Vec<u32>) -> usize {
        let g0 = self.group_start.get(a).copied().unwrap_or(0) as usize;
        let g1 = self.group_start.get(a + 1).copied().unwrap_or(0) as usize;
        let (sa, base_a) = (ca >> SUMMARY, a * CLUSTER);
        let mut tested = 0;
        for (g, &b) in (g0..).zip(self.group_b.get(g0..g1).unwrap_or(&[])) {
            let cb = self.class.get(b as usize).copied().unwrap_or(0);
            if sa | cb >> SUMMARY != 3 {
                continue;
            }
            let [r0, e0] = self.group_at.get(g).copied().unwrap_or([0; 2]);
            let r1 = self.group_at.get(g + 1).map_or(0, |g| g[0]);
            let base_b = b as usize * CLUSTER;
            let mut at = e0 as usize;
            for &r in self.runs.get(r0 as usize..r1 as usize).unwrap_or(&[]) {
                let (wa, wb) = (r >> (RUN_LEN_BITS + 3), (r >> RUN_LEN_BITS) & 7);
                let len = (r & RUN_MAX) as usize;
                if word_class(ca, wa as usize) | word_class(cb, wb as usize) == 3 {
                    for &r in self.cross_edges.get(at..at + len).unwrap_or(&[]) {
                        let (e, s, t) = edge_fields(r);
                        if differ(
                            self.look(base_a + s as usize),
                            self.look(base_b + t as usize),
                        ) {
                            hits.push(e);
                        }
                    }
                    tested += len;
                }
                at += len;
            }
        }
        tested
    }
}

/// The magnitude bounds of the per-face terms of a cluster for `view`: the rounding bound `R`
/// of the exact per-face test (module docs), or `None` when an `f32` term could overflow.
#[inline]
fn rounding(b: &Bounds, view: &View) -> Option<f64> {
    let scale = f64::from(b.nmax) * view.v1 + f64::from(b.wmax) * view.s;
    (scale < SCALE_LIMIT).then_some(scale * MARGIN)
}

/// The view relative to the cluster centre: `u = v - s c`.
#[inline]
fn relative(b: &Bounds, view: &View) -> DVec3 {
    if view.s > 0.0 {
        view.v - b.center.as_dvec3()
    } else {
        view.v
    }
}

/// Whether every face of the cluster is provably front ([`HAS_FRONT`]), provably back
/// ([`HAS_BACK`]), or neither is proven (0).
fn classify(b: &Bounds, view: &View) -> u8 {
    if !b.usable {
        return 0;
    }
    let Some(r) = rounding(b, view) else {
        return 0;
    };
    let a = b.axis.as_dvec3();
    let u = relative(b, view);
    let t = a.dot(u);
    let perp = (u - a * t).length();
    let (x, y) = (f64::from(b.along[0]) * t, f64::from(b.along[1]) * t);
    let across = f64::from(b.across) * perp;
    let lo = x.min(y) - across + view.s * f64::from(b.height[0]);
    let hi = x.max(y) + across + view.s * f64::from(b.height[1]);
    let hmax = f64::from(b.height[0].abs().max(b.height[1].abs()));
    // Hysteresis: no face may be grazing, i.e. |d| >= sin_h |N| |eye - centroid| for all,
    // where |eye - centroid| <= |u| + radius (|v| for a parallel view); the factor covers
    // the f32 rounding of the per-face threshold.
    let graze = if view.h > 0.0 {
        let dist = if view.s > 0.0 {
            u.length() + f64::from(b.radius)
        } else {
            view.vlen
        };
        view.h * f64::from(b.nmax) * dist * (1.0 + 1e-5)
    } else {
        0.0
    };
    let margin =
        r + MARGIN * (f64::from(b.nmax) * u.abs().element_sum() + view.s * hmax) + TINY + graze;
    if lo > margin {
        HAS_FRONT
    } else if hi < -margin {
        HAS_BACK
    } else {
        0
    }
}

/// Facing codes of a usable mixed cluster's faces: from the quantized planes where their sign
/// is certain, exactly from `planes` otherwise. Returns how many faces were tested exactly.
fn face_codes(
    b: &Bounds,
    qz: &Quantized,
    planes: &[Vec4],
    view: &View,
    codes: &mut [u8; WORD],
) -> usize {
    let n = planes.len();
    let exact_all = |codes: &mut [u8; WORD]| {
        for (code, &p) in codes.iter_mut().zip(planes) {
            *code = facing_code(p, view.q) as u8;
        }
        n
    };
    let Some(r) = rounding(b, view) else {
        return exact_all(codes);
    };
    let u = relative(b, view);
    let (h0, h1) = (f64::from(b.height[0]), f64::from(b.height[1]));
    let (hmid, hhalf) = ((h0 + h1) * 0.5 * view.s, (h1 - h0) * 0.5 * view.s);
    let sn = f64::from(b.nmax);
    // d ≈ x·U + h·Hs + Hm, with U = u |N|max / Q, Hs = Hhalf / Q, Hm = Hmid (all f32).
    let uq = (u * (sn / Q)).as_vec3();
    let (hs, hm) = ((hhalf / Q) as f32, hmid as f32);
    // Quantization error, the f32 evaluation of the approximation (5 terms, each at most
    // |N|max |u|₁, Hhalf or |Hmid|, plus the rounding of U, Hs, Hm), and the exact test's own
    // rounding r; with slack.
    let big = sn * u.abs().element_sum() + hhalf;
    let bound =
        (big * (0.5 / Q + 1.0 / (1u64 << 18) as f64) + hmid.abs() / (1u64 << 18) as f64 + r + TINY)
            * 1.01;
    if !(bound.is_finite() && big < SCALE_LIMIT) {
        return exact_all(codes);
    }
    let e = bound as f32 * (1.0 + f32::EPSILON * 4.0);
    for (i, code) in codes.iter_mut().enumerate() {
        let d = f32::from(qz.x[i]) * uq.x
            + f32::from(qz.y[i]) * uq.y
            + f32::from(qz.z[i]) * uq.z
            + (f32::from(qz.h[i]) * hs + hm);
        *code = (u8::from(d > e) * HAS_FRONT) | (u8::from(d < -e) * HAS_BACK);
    }
    if let Some(tail) = codes.get_mut(n..) {
        tail.fill(0);
    }
    // The faces left open (code 0 among the first n), eight at a time.
    let mut exact = 0;
    for k in 0..WORD / 8 {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(&codes[8 * k..8 * k + 8]);
        let x = u64::from_le_bytes(bytes);
        let valid = match n.saturating_sub(8 * k) {
            0 => 0,
            m if m >= 8 => u64::MAX,
            m => (1u64 << (8 * m)) - 1,
        };
        let mut open = !(x | x >> 1) & 0x0101_0101_0101_0101 & valid;
        while open != 0 {
            let i = 8 * k + open.trailing_zeros() as usize / 8;
            open &= open - 1;
            exact += 1;
            if let (Some(code), Some(&p)) = (codes.get_mut(i), planes.get(i)) {
                *code = facing_code(p, view.q) as u8;
            }
        }
    }
    exact
}

/// Stores the quantized planes of a usable cluster (see the module docs).
fn quantize(b: &Bounds, planes: &[Vec4], out: &mut Quantized) {
    let c = b.center.as_dvec3();
    let (h0, h1) = (f64::from(b.height[0]), f64::from(b.height[1]));
    let (hmid, hhalf) = ((h0 + h1) * 0.5, (h1 - h0) * 0.5);
    let sn = f64::from(b.nmax);
    // Steps per unit (0 for an empty range: every value is then the midpoint). The f64
    // rounding of x * step is far inside the slack of the error bound.
    let step = |scale: f64| if scale > 0.0 { Q / scale } else { 0.0 };
    let (sn, sh) = (step(sn), step(hhalf));
    let q = |x: f64, step: f64| (x * step).round().clamp(-Q, Q) as i16;
    for (i, p) in planes.iter().enumerate().take(WORD) {
        let n = p.truncate().as_dvec3();
        out.x[i] = q(n.x, sn);
        out.y[i] = q(n.y, sn);
        out.z[i] = q(n.z, sn);
        out.h[i] = q(n.dot(c) + f64::from(p.w) - hmid, sh);
    }
}

/// The largest `f32` not above `x`.
fn down(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) > x { y.next_down() } else { y }
}

/// The smallest `f32` not below `x`.
fn up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// The bounds of the faces with centroids `centroids` and planes `planes` (any centre would
/// do; the middle of the centroids keeps the height range small).
fn cluster_bounds(centroids: &[Vec3], planes: &[Vec4]) -> Bounds {
    let usable = !planes.is_empty() && planes.iter().all(|p| p.is_finite());
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for &p in centroids {
        if p.is_finite() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let center = if lo.cmple(hi).all() {
        (lo + hi) * 0.5
    } else {
        Vec3::ZERO
    };
    let radius = centroids
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| (p.as_dvec3() - center.as_dvec3()).length())
        .fold(0.0f64, f64::max);
    let sum: DVec3 = planes.iter().map(|p| p.truncate().as_dvec3()).sum();
    let axis = match sum.try_normalize() {
        Some(a) => a.as_vec3(),
        None => Vec3::Z,
    };
    // The axis exactly as the frame test will use it (unit only up to rounding).
    let a = axis.as_dvec3();
    let c = center.as_dvec3();
    let (mut al, mut ah, mut across) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let (mut hl, mut hh, mut nmax, mut wmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for p in planes {
        let n = p.truncate().as_dvec3();
        let w = f64::from(p.w);
        let along = n.dot(a);
        al = al.min(along);
        ah = ah.max(along);
        across = across.max((n - a * along).length_squared());
        let h = n.dot(c) + w;
        hl = hl.min(h);
        hh = hh.max(h);
        nmax = nmax.max(n.length_squared());
        wmax = wmax.max(w.abs());
    }
    // (Maxima of squared lengths above; the square root is monotonic.)
    let (across, nmax) = (across.sqrt(), nmax.sqrt());
    // The f64 sums above are exact to ~1e-16 relative; widen by far more before rounding out.
    let pad = |x: f64, m: f64| (x.abs() + m) * 1e-12;
    let mag = nmax * c.abs().element_sum() + wmax;
    Bounds {
        center,
        axis,
        along: [down(al - pad(al, nmax)), up(ah + pad(ah, nmax))],
        across: up(across + pad(across, nmax)),
        height: [down(hl - pad(hl, mag)), up(hh + pad(hh, mag))],
        nmax: up(nmax),
        wmax: up(wmax),
        radius: up(radius + pad(radius, 0.0)),
        count: planes.len() as u16,
        usable: usable
            && nmax > 0.0
            && al.is_finite()
            && hl.is_finite()
            && mag.is_finite()
            && (a.length() - 1.0).abs() < 1e-6,
        grouped: true,
    }
}

/// Buckets the faces by a coarse grid over their centroids (non-finite ones last), returning
/// the face ids and their centroids in cell order, and the size of each non-empty cell.
fn bucket(mesh: &Mesh) -> (Vec<u32>, Vec<Vec3>, Vec<usize>) {
    let nf = mesh.indices.len();
    let (lo, hi) = mesh
        .positions
        .par_iter()
        .filter(|c| c.is_finite())
        .fold(
            || (Vec3::INFINITY, Vec3::NEG_INFINITY),
            |(lo, hi), &c| (lo.min(c), hi.max(c)),
        )
        .reduce(
            || (Vec3::INFINITY, Vec3::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
    let g = ((nf as f64 / CELL_FACES).sqrt().ceil() as usize).clamp(1, MAX_GRID);
    let ext = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
    let scale = Vec3::splat(g as f32) / ext;
    let cells = g * g * g;
    let cents: Vec<Vec3> = (0..nf)
        .into_par_iter()
        .map(|f| face_centroid(mesh, f))
        .collect();
    let ids: Vec<u32> = cents
        .par_iter()
        .map(|&c| {
            if !c.is_finite() || !scale.is_finite() {
                return cells as u32;
            }
            let i = ((c - lo) * scale)
                .as_uvec3()
                .min(glam::UVec3::splat(g as u32 - 1));
            (i.x as usize + g * (i.y as usize + g * i.z as usize)) as u32
        })
        .collect();
    let mut start = vec![0usize; cells + 2];
    for &c in &ids {
        if let Some(n) = start.get_mut(c as usize + 1) {
            *n += 1;
        }
    }
    let sizes: Vec<usize> = start.iter().copied().filter(|&n| n > 0).collect();
    for k in 0..=cells {
        start[k + 1] += start[k];
    }
    let mut order = vec![0u32; nf];
    let mut sorted = vec![Vec3::ZERO; nf];
    for (f, (&c, &p)) in ids.iter().zip(&cents).enumerate() {
        if let Some(at) = start.get_mut(c as usize) {
            if let (Some(o), Some(q)) = (order.get_mut(*at), sorted.get_mut(*at)) {
                *o = f as u32;
                *q = p;
            }
            *at += 1;
        }
    }
    (order, sorted, sizes)
}

/// Orders `items` into runs of `k` consecutive items (the last may be shorter): kd-style splits
/// at a multiple of `k`, along the widest of the centroid axes and the weighted normal axes.
fn split(items: &mut [Item], k: usize) {
    let n = items.len();
    let m = n.div_ceil(k);
    if m <= 1 {
        return;
    }
    // Extents of the keys (NaN sorts outside every finite key: an extent with a NaN end is
    // NaN and never chosen).
    // (From at most about 256 evenly spaced items: the split axis only steers quality.)
    let (mut lo, mut hi) = ([u32::MAX; 6], [0u32; 6]);
    for it in items.iter().step_by((n / 256).max(1)) {
        for ((l, h), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(&it.keys) {
            *l = (*l).min(x);
            *h = (*h).max(x);
        }
    }
    let ext: [f32; 6] = std::array::from_fn(|i| unsortable(hi[i]) - unsortable(lo[i]));
    let diag = Vec3::new(ext[0], ext[1], ext[2]).length();
    let mut axis = 0;
    let mut best = f32::NEG_INFINITY;
    for (i, &e) in ext.iter().enumerate() {
        let e = if i < 3 { e } else { e * diag * NORMAL_WEIGHT };
        if e > best {
            best = e;
            axis = i;
        }
    }
    let axis = axis.min(5);
    let left = (m / 2) * k;
    items.select_nth_unstable_by_key(left, |it| it.keys[axis]);
    let (l, r) = items.split_at_mut(left);
    if n > PAR_SPLIT {
        crate::par::join(|| split(l, k), || split(r, k));
    } else {
        split(l, k);
        split(r, k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack8_gathers_bit_zero_of_each_byte() {
        for x in [
            0u64,
            1,
            0x0100,
            0x0101_0101_0101_0101,
            0x0302_0100_0302_0100,
        ] {
            let want = (0..8).fold(0, |m, k| m | (((x >> (8 * k)) & 1) << k));
            assert_eq!(pack8(x), want, "{x:#x}");
        }
    }

    #[test]
    fn oversized_groups_and_runs_are_handled() {
        // One face pair repeated on many edges (a malformed but accepted topology): an
        // interior group too large for its count, or a cross run split at its length limit.
        let mesh = crate::procedural::blob(40);
        let mut topo = Topology::build(&mesh, 1e-6);
        let nf = mesh.indices.len() as u32;
        let pair = |f: u32, g: u32, topo: &mut Topology| {
            for _ in 0..1500 {
                topo.edges.push([0, 1]);
                topo.edge_faces.extend_from_slice(&[f, g]);
                topo.edge_face_start.push(topo.edge_faces.len() as u32);
            }
        };
        pair(0, 1, &mut topo);
        pair(3, nf - 2, &mut topo);
        let mut cl = Clusters::default();
        cl.build(&mesh, &topo);
        let ungrouped = cl.bounds.iter().filter(|b| !b.grouped).count();
        let full_runs = cl.runs.iter().filter(|&&r| r & RUN_MAX == RUN_MAX).count();
        assert!(
            ungrouped + full_runs >= 2,
            "{ungrouped} ungrouped, {full_runs} full runs"
        );
        // Every repeated edge is still somewhere: in an interior list or a cross run.
        let listed = cl.int_edges.len() + cl.cross_edges.len();
        let manifold = (0..topo.edges.len())
            .filter(|&e| topo.faces_of(e).len() == 2)
            .count();
        assert_eq!(listed, manifold);
    }

    #[test]
    fn pair_indices_cover_the_upper_triangle_once() {
        let mut seen = [false; PAIRS];
        for i in 0..WORDS {
            for j in i..WORDS {
                let p = pair_index(i, j);
                assert!(!seen[p]);
                seen[p] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
    }
}
