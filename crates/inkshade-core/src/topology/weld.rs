//! Welding by position: vertices closer than a tolerance share one welded id.
//!
//! Points are hashed to a grid whose cell is the tolerance and sorted by cell, so every pair
//! closer than the tolerance lies in the same or a neighbouring cell; a sweep with one monotone
//! pointer per neighbouring cell row finds those pairs in linear time. Pairs are joined
//! transitively (union-find), so the result does not depend on the vertex order, and ids are then
//! numbered in the order each group's first vertex appears.
//!
//! The sweep compares the sites of neighbouring cells pairwise, which is linear only while cells
//! hold few sites. A cell with more than [`DENSE_CELL`] distinct positions (never seen in a real
//! mesh: that many vertices within one tolerance cube; but a hostile file of jittered copies of
//! one triangle has it) is treated as one cluster: all its sites are welded together (they lie
//! within `√3` tolerances of each other, indistinguishable at the weld scale), and only its first
//! site takes part in the sweep. The sweep's work is then at most `DENSE_CELL²` per pair of
//! cells, so welding stays linear whatever the input.

use crate::par::prelude::*;
use glam::Vec3;

/// Relative tolerances below this are raised to it: f32 positions cannot be told apart more
/// finely, and grid cell coordinates then always fit 32 bits.
pub(crate) const MIN_RELATIVE_TOLERANCE: f32 = 1e-9;
/// Relative tolerances above this are lowered to it: a coarser grid would put many points in one
/// cell and make the pair search quadratic, and would weld visible detail anyway.
pub(crate) const MAX_RELATIVE_TOLERANCE: f32 = 1e-3;

/// Most distinct positions in one grid cell that are compared pairwise; a denser cell is welded
/// into one vertex (see the module docs).
pub(crate) const DENSE_CELL: usize = 32;

/// Sites (distinct positions) per parallel block of the pair search.
const PAIR_BLOCK: usize = 1 << 13;

/// The result of welding.
pub(crate) struct Welded {
    /// Welded id of each vertex.
    pub weld: Vec<u32>,
    /// Position of each welded vertex (its first vertex's position).
    pub positions: Vec<Vec3>,
}

#[derive(Clone, Copy)]
struct Rec {
    key: u128,
    bits: [u32; 3],
    v: u32,
}

/// Bit patterns of a position, with -0.0 folded into +0.0 so that they compare like the values.
fn bits(p: Vec3) -> [u32; 3] {
    [
        (p.x + 0.0).to_bits(),
        (p.y + 0.0).to_bits(),
        (p.z + 0.0).to_bits(),
    ]
}

fn pack(x: u32, y: u32, z: u32) -> u128 {
    ((x as u128) << 64) | ((y as u128) << 32) | z as u128
}

fn unpack(k: u128) -> (u32, u32, u32) {
    ((k >> 64) as u32, (k >> 32) as u32, k as u32)
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let gp = parent[parent[x as usize] as usize];
        parent[x as usize] = gp;
        x = gp;
    }
    x
}

/// Welds the vertices marked in `candidate` (which must have finite positions) with a
/// tolerance of `relative_tolerance` times the diagonal of their bounding box. A tolerance that
/// is zero, negative or NaN welds only identical positions; positive ones are clamped to
/// [`MIN_RELATIVE_TOLERANCE`, `MAX_RELATIVE_TOLERANCE`].
///
/// The tolerance is also capped at half the shortest edge of positive length among `triangles`
/// whose corners are all candidates: welding must not collapse an edge the model itself has (a
/// scanned model's tiniest triangles can be below the tolerance, and collapsing one would tear a
/// hole into a closed surface).
///
/// Candidates get ids `0..k` in first-seen order; every other vertex gets its own id after them.
pub(crate) fn weld(
    positions: &[Vec3],
    candidate: &[bool],
    relative_tolerance: f32,
    triangles: &[[u32; 3]],
) -> Welded {
    weld_with(positions, candidate, relative_tolerance, triangles, true)
}

/// [`weld`], with the radix sort of packed cells allowed or not (the tests compare both).
fn weld_with(
    positions: &[Vec3],
    candidate: &[bool],
    relative_tolerance: f32,
    triangles: &[[u32; 3]],
    radix: bool,
) -> Welded {
    let n = positions.len();
    let bbox = positions
        .par_iter()
        .zip(candidate.par_iter())
        .filter(|(_, c)| **c)
        .map(|(p, _)| (*p, *p))
        .reduce_with(|a, b| (a.0.min(b.0), a.1.max(b.1)));

    let mut recs: Vec<Rec> = Vec::new();
    let mut tol = 0.0f64;
    if let Some((min, max)) = bbox {
        let diag = (max.as_dvec3() - min.as_dvec3()).length();
        if relative_tolerance > 0.0 && diag > 0.0 && diag.is_finite() {
            let rel = relative_tolerance.clamp(MIN_RELATIVE_TOLERANCE, MAX_RELATIVE_TOLERANCE);
            tol = (rel as f64 * diag).min(0.5 * shortest_edge(positions, candidate, triangles));
        }
        let exact = tol <= 0.0;
        let inv = if exact { 0.0 } else { 1.0 / tol };
        let min = min.as_dvec3();
        // `as u32` saturates; +1 keeps `cell - 1` representable for the neighbour search.
        let cell = |x: f32, m: f64| (((x as f64 - m) * inv).floor() as u32).saturating_add(1);
        // Cell coordinates of the box's far corner: the widths of a packed 64-bit key.
        let far = [cell(max.x, min.x), cell(max.y, min.y), cell(max.z, min.z)];
        let widths = far.map(|c| u32::BITS - c.leading_zeros());
        if radix && !exact && widths.iter().sum::<u32>() <= u64::BITS {
            recs = sorted_by_cell(positions, candidate, widths, |p| {
                [cell(p.x, min.x), cell(p.y, min.y), cell(p.z, min.z)]
            });
        } else {
            recs = positions
                .par_iter()
                .zip(candidate.par_iter())
                .enumerate()
                .filter(|(_, (_, c))| **c)
                .map(|(v, (p, _))| {
                    let b = bits(*p);
                    let key = if exact {
                        pack(b[0], b[1], b[2])
                    } else {
                        pack(cell(p.x, min.x), cell(p.y, min.y), cell(p.z, min.z))
                    };
                    Rec {
                        key,
                        bits: b,
                        v: v as u32,
                    }
                })
                .collect();
            recs.par_sort_unstable_by_key(|r| (r.key, r.bits, r.v));
        }
    }

    // Sites: runs of identical positions.
    let mut site_of_vertex = vec![u32::MAX; n];
    let mut site_first: Vec<u32> = Vec::new();
    let mut keys: Vec<u128> = Vec::new();
    for (i, r) in recs.iter().enumerate() {
        let new_site = i == 0 || {
            let q = &recs[i - 1];
            q.key != r.key || q.bits != r.bits
        };
        if new_site {
            site_first.push(r.v);
            keys.push(r.key);
        }
        site_of_vertex[r.v as usize] = (site_first.len() - 1) as u32;
    }
    let ns = site_first.len();

    let mut parent: Vec<u32> = (0..ns as u32).collect();
    if tol > 0.0 && ns > 1 {
        let pos: Vec<Vec3> = site_first.iter().map(|&v| positions[v as usize]).collect();
        // Keys are sorted, so a cell holds more than DENSE_CELL sites exactly when some key
        // equals the one DENSE_CELL places after it: one linear scan, and real meshes stop
        // there.
        let dense = keys.windows(DENSE_CELL + 1).any(|w| w[0] == w[DENSE_CELL]);
        let pairs: Vec<(u32, u32)> = if dense {
            // Weld each dense cell into its first site, which alone enters the sweep.
            let mut swept: Vec<u32> = Vec::with_capacity(ns);
            let mut start = 0usize;
            while start < ns {
                let mut end = start + 1;
                while end < ns && keys[end] == keys[start] {
                    end += 1;
                }
                if end - start > DENSE_CELL {
                    parent[start + 1..end].fill(start as u32);
                    swept.push(start as u32);
                } else {
                    swept.extend(start as u32..end as u32);
                }
                start = end;
            }
            let sweep_keys: Vec<u128> = swept.iter().map(|&s| keys[s as usize]).collect();
            let sweep_pos: Vec<Vec3> = swept.iter().map(|&s| pos[s as usize]).collect();
            close_pairs(&sweep_keys, &sweep_pos, tol * tol)
                .into_iter()
                .map(|(a, b)| (swept[a as usize], swept[b as usize]))
                .collect()
        } else {
            close_pairs(&keys, &pos, tol * tol)
        };
        for (a, b) in pairs {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                // Root at the smaller site: keeps the forest shallow enough with path halving.
                let (lo, hi) = (ra.min(rb), ra.max(rb));
                parent[hi as usize] = lo;
            }
        }
    }

    let mut site_id = vec![u32::MAX; ns];
    let mut weld = vec![0u32; n];
    let mut out = Vec::with_capacity(ns + (n - recs.len()));
    for v in 0..n {
        let s = site_of_vertex[v];
        if s == u32::MAX {
            continue;
        }
        let root = find(&mut parent, s) as usize;
        if site_id[root] == u32::MAX {
            site_id[root] = out.len() as u32;
            out.push(positions[v]);
        }
        weld[v] = site_id[root];
    }
    for v in 0..n {
        if site_of_vertex[v] == u32::MAX {
            weld[v] = out.len() as u32;
            out.push(positions[v]);
        }
    }
    Welded {
        weld,
        positions: out,
    }
}

/// The candidates' records sorted by `(cell, bits, vertex)`, like the comparison sort of
/// [`weld`], when the cells' coordinates fit `widths` bits (their sum at most 64): a stable
/// radix sort of `(packed cell, vertex)` pairs, which are in vertex order to begin with, then
/// each run of one cell (a few vertices, usually one) sorted by bits. Linear, where the
/// comparison sort of 32-byte records was the largest cost of welding.
fn sorted_by_cell(
    positions: &[Vec3],
    candidate: &[bool],
    widths: [u32; 3],
    cell: impl Fn(Vec3) -> [u32; 3] + Sync,
) -> Vec<Rec> {
    let [_, wy, wz] = widths;
    let compact =
        |c: [u32; 3]| (u64::from(c[0]) << (wy + wz)) | (u64::from(c[1]) << wz) | u64::from(c[2]);
    let mut pairs: Vec<(u64, u32)> = positions
        .par_iter()
        .zip(candidate.par_iter())
        .enumerate()
        .filter(|(_, (_, c))| **c)
        .map(|(v, (p, _))| (compact(cell(*p)), v as u32))
        .collect();
    let mut scratch = Vec::new();
    crate::spatial_sort::radix_sort(
        &mut pairs,
        &mut scratch,
        |&(k, _)| k,
        0..widths.iter().sum(),
    );
    drop(scratch);
    let mut recs: Vec<Rec> = pairs
        .par_iter()
        .map(|&(_, v)| {
            let p = positions[v as usize];
            let [x, y, z] = cell(p);
            Rec {
                key: pack(x, y, z),
                bits: bits(p),
                v,
            }
        })
        .collect();
    drop(pairs);
    // Runs of one cell: already in vertex order, so sorting by bits (stable) gives
    // `(bits, vertex)` order within the cell.
    let mut start = 0;
    while start < recs.len() {
        let mut end = start + 1;
        while end < recs.len() && recs[end].key == recs[start].key {
            end += 1;
        }
        if end - start > 1 {
            recs[start..end].sort_by_key(|r| r.bits);
        }
        start = end;
    }
    recs
}

/// Length of the shortest edge of positive length among the triangles whose corners are all
/// candidates (infinity if there is none).
fn shortest_edge(positions: &[Vec3], candidate: &[bool], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .par_iter()
        .filter(|t| t.iter().all(|&i| candidate.get(i as usize) == Some(&true)))
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
            [
                a.distance_squared(b),
                b.distance_squared(c),
                c.distance_squared(a),
            ]
            .into_iter()
            .filter(|&d| d > 0.0)
            .fold(f64::INFINITY, f64::min)
        })
        .reduce(|| f64::INFINITY, f64::min)
        .sqrt()
}

/// All pairs of sites `(s, t)`, `s < t` in key order, closer than `sqrt(tol2)`.
///
/// `keys` are sorted packed cells `(x, y, z)`; a close pair lies in cells that differ by at most
/// one in each coordinate. Looking only "forward" (cells after this one in key order), the
/// candidates lie in five runs of consecutive keys: this cell and `z + 1` in the same `(x, y)`
/// row, and `z - 1 ..= z + 1` in rows `(x, y + 1)`, `(x + 1, y - 1)`, `(x + 1, y)`,
/// `(x + 1, y + 1)`. The start of each run only moves forward as the sweep does.
fn close_pairs(keys: &[u128], pos: &[Vec3], tol2: f64) -> Vec<(u32, u32)> {
    const ROWS: [(i32, i32); 4] = [(0, 1), (1, -1), (1, 0), (1, 1)];
    let shift = |c: u32, d: i32| {
        if d < 0 {
            c.saturating_sub(1)
        } else {
            c.saturating_add(d as u32)
        }
    };
    let close =
        |a: usize, b: usize| (pos[a].as_dvec3() - pos[b].as_dvec3()).length_squared() <= tol2;
    let lower = |k: u128, (dx, dy): (i32, i32)| {
        let (x, y, z) = unpack(k);
        pack(shift(x, dx), shift(y, dy), z.saturating_sub(1))
    };
    let blocks: Vec<Vec<(u32, u32)>> = keys
        .par_chunks(PAIR_BLOCK)
        .enumerate()
        .map(|(bi, chunk)| {
            let base = bi * PAIR_BLOCK;
            let mut out = Vec::new();
            let first = chunk[0];
            let mut ptr = ROWS.map(|row| {
                let lo = lower(first, row);
                keys.partition_point(|&k| k < lo)
            });
            for (i, &k) in chunk.iter().enumerate() {
                let s = base + i;
                let (x, y, z) = unpack(k);
                let same_row_end = pack(x, y, z.saturating_add(1));
                let mut t = s + 1;
                while t < keys.len() && keys[t] <= same_row_end {
                    if close(s, t) {
                        out.push((s as u32, t as u32));
                    }
                    t += 1;
                }
                for (j, &row) in ROWS.iter().enumerate() {
                    let lo = lower(k, row);
                    let hi = pack(shift(x, row.0), shift(y, row.1), z.saturating_add(1));
                    while ptr[j] < keys.len() && keys[ptr[j]] < lo {
                        ptr[j] += 1;
                    }
                    let mut t = ptr[j];
                    while t < keys.len() && keys[t] <= hi {
                        // Saturated coordinates can make a row coincide with this cell's own
                        // row; pairs are only taken forward so none is reported twice.
                        if t > s && keys[t] > same_row_end && close(s, t) {
                            out.push((s as u32, t as u32));
                        }
                        t += 1;
                    }
                }
            }
            out
        })
        .collect();
    blocks.concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A xorshift generator.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Random points with exact copies, copies jittered below and above the tolerance, and
    /// one crowded cell (more than `DENSE_CELL` distinct positions).
    fn points(rng: &mut Rng, n: usize, tol: f32) -> Vec<Vec3> {
        let mut p: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng.unit(), rng.unit(), rng.unit()))
            .collect();
        for i in 0..n / 2 {
            let src = p[(rng.next() as usize) % p.len()];
            let jitter = match i % 4 {
                0 => Vec3::ZERO,
                1 => Vec3::splat(0.3 * tol),
                2 => Vec3::new(0.9 * tol, 0.0, 0.0),
                _ => Vec3::new(0.0, 2.5 * tol, 0.0),
            };
            p.push(src + jitter);
        }
        let crowd = Vec3::splat(0.5);
        for k in 0..(2 * DENSE_CELL) {
            p.push(crowd + Vec3::new(k as f32 * 1e-3 * tol, 0.0, 0.0));
        }
        p
    }

    #[test]
    fn the_radix_path_welds_like_the_comparison_sort() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for (n, rel) in [(10usize, 1e-6f32), (500, 1e-4), (5000, 1e-3), (3000, 1e-9)] {
            // The box's diagonal is about sqrt(3); the tolerance is relative to it.
            let p = points(&mut rng, n, rel * 1.8);
            let mut candidate = vec![true; p.len()];
            // Some vertices are not candidates.
            for c in candidate.iter_mut().step_by(7) {
                *c = false;
            }
            let fast = weld_with(&p, &candidate, rel, &[], true);
            let slow = weld_with(&p, &candidate, rel, &[], false);
            assert_eq!(fast.weld, slow.weld, "n {n}, tolerance {rel}");
            assert_eq!(fast.positions, slow.positions, "n {n}, tolerance {rel}");
            // Something was welded, and not everything.
            let k = fast.positions.len();
            assert!(k < p.len() && k > n / 2, "{k} welded of {}", p.len());
        }
    }
}
