//! Spatial ordering shared by the BVH build ([`crate::bvh`]) and the GPU crate's vertex-cache
//! order of the index buffer: Morton (Z-order) codes of grid cells, the codes of triangle
//! centroids, and a stable least-significant-digit radix sort by a range of key bits.
//!
//! Not meant for users of the crate; public so that `inkshade-gpu` uses the same code.

use std::ops::Range;

use crate::par::prelude::*;
use glam::Vec3;

use crate::mesh::Mesh;

/// Spreads the low 21 bits of `v` to every third bit (bit `i` to bit `3 i`).
#[inline]
pub fn spread3(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Morton code of grid cell `(x, y, z)` (the low 21 bits of each), `x` in the highest bit of
/// each triple: bit `i` of `x`, `y`, `z` goes to bit `3 i + 2`, `3 i + 1`, `3 i`.
#[inline]
pub fn morton3(x: u32, y: u32, z: u32) -> u64 {
    spread3(x) << 2 | spread3(y) << 1 | spread3(z)
}

/// A 30-bit Morton code of each triangle's centroid on a 1024³ grid over the box of the
/// mesh's finite positions (`z` in the highest bit of each triple), `u32::MAX` for a triangle
/// with a missing or non-finite corner (and for every triangle when no position is finite).
pub fn centroid_morton_keys(mesh: &Mesh) -> Vec<u32> {
    // The box of all finite positions (referenced or not: this only scales the codes).
    let (lo, hi) = mesh
        .positions
        .par_iter()
        .filter(|p| p.is_finite())
        .fold(
            || (Vec3::INFINITY, Vec3::NEG_INFINITY),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
        .reduce(
            || (Vec3::INFINITY, Vec3::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
    if !(lo.is_finite() && hi.is_finite()) {
        return vec![u32::MAX; mesh.indices.len()];
    }
    let extent = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
    let scale = Vec3::splat(1023.0) / extent;
    mesh.indices
        .par_iter()
        .map(|tri| {
            let mut c = Vec3::ZERO;
            for &i in tri {
                match mesh.positions.get(i as usize) {
                    Some(p) if p.is_finite() => c += *p,
                    _ => return u32::MAX,
                }
            }
            let q = ((c / 3.0 - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(1023.0));
            if !q.is_finite() {
                return u32::MAX;
            }
            let q = q.as_uvec3();
            // 10 bits per axis: the code fits in 30 bits.
            morton3(q.z, q.y, q.x) as u32
        })
        .collect()
}

/// Sorts `items` by the bits `bits` of `key` (least-significant-digit radix sort with 11-bit
/// digits; stable, so keys equal in those bits keep their order), with `scratch` as the second
/// buffer (its contents are replaced). Each pass counts digits per chunk in parallel, then
/// scatters each chunk into its own disjoint runs of the output in parallel. Digits all keys
/// share are skipped.
pub fn radix_sort<T: Copy + Default + Send + Sync>(
    items: &mut Vec<T>,
    scratch: &mut Vec<T>,
    key: impl Fn(&T) -> u64 + Sync,
    bits: Range<u32>,
) {
    const DIGIT: u32 = 11;
    const RADIX: usize = 1 << DIGIT;
    let n = items.len();
    let chunk = n
        .div_ceil(4 * crate::par::current_num_threads().max(1))
        .max(1 << 14);
    scratch.clear();
    scratch.resize(n, T::default());
    let mut shift = bits.start;
    while shift < bits.end && shift < u64::BITS {
        let s = shift;
        shift += DIGIT;
        let digit = |k: &T| ((key(k) >> s) as usize) & (RADIX - 1);
        let counts: Vec<Vec<usize>> = items
            .par_chunks(chunk)
            .map(|c| {
                let mut h = vec![0usize; RADIX];
                for k in c {
                    h[digit(k)] += 1;
                }
                h
            })
            .collect();
        let all_one = (0..RADIX).any(|d| counts.iter().map(|h| h[d]).sum::<usize>() == n);
        if all_one {
            continue;
        }
        // Output runs, digit-major then chunk: run (d, c) receives chunk c's items of digit d.
        let mut runs: Vec<Vec<std::slice::IterMut<'_, T>>> = (0..counts.len())
            .map(|_| Vec::with_capacity(RADIX))
            .collect();
        let mut rest: &mut [T] = scratch;
        for d in 0..RADIX {
            for (c, h) in counts.iter().enumerate() {
                let (run, tail) = std::mem::take(&mut rest).split_at_mut(h[d]);
                runs[c].push(run.iter_mut());
                rest = tail;
            }
        }
        items
            .par_chunks(chunk)
            .zip(runs.par_iter_mut())
            .for_each(|(c, runs)| {
                for k in c {
                    if let Some(slot) = runs.get_mut(digit(k)).and_then(Iterator::next) {
                        *slot = *k;
                    }
                }
            });
        std::mem::swap(items, scratch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A xorshift generator.
    struct Rng(u32);

    impl Rng {
        fn below(&mut self, n: u32) -> u32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            self.0 % n.max(1)
        }
    }

    #[test]
    fn morton_interleaves_the_bits() {
        let mut rng = Rng(7);
        for _ in 0..1000 {
            let (x, y, z) = (rng.below(1 << 21), rng.below(1 << 21), rng.below(1 << 21));
            let mut want = 0u64;
            for i in 0..21 {
                want |= u64::from(x >> i & 1) << (3 * i + 2)
                    | u64::from(y >> i & 1) << (3 * i + 1)
                    | u64::from(z >> i & 1) << (3 * i);
            }
            assert_eq!(morton3(x, y, z), want);
        }
        // Bits above the 21st are ignored; 10-bit inputs stay within 30 bits.
        assert_eq!(morton3(1 << 21, 0, 0), 0);
        assert!(morton3(1023, 1023, 1023) < 1 << 30);
    }

    #[test]
    fn centroid_keys_follow_the_grid() {
        let mesh = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::ONE,
                Vec3::splat(f32::NAN),
            ],
            indices: vec![[0, 0, 0], [3, 3, 3], [0, 1, 4], [0, 1, 9]],
            ..Mesh::default()
        };
        let keys = centroid_morton_keys(&mesh);
        assert_eq!(keys, [0, (1 << 30) - 1, u32::MAX, u32::MAX]);
    }

    #[test]
    fn radix_sort_orders_by_the_bits_and_is_stable() {
        let mut rng = Rng(99);
        let mut scratch = Vec::new();
        for n in [0usize, 1, 2, 1000, 70_000] {
            let keys: Vec<u64> = (0..n)
                .map(|i| {
                    let hi =
                        u64::from(rng.below(1 << 20)) << 23 | u64::from(rng.below(1 << 10)) << 13;
                    hi | i as u64
                })
                .collect();
            let mut got = keys.clone();
            radix_sort(&mut got, &mut scratch, |&k| k, 13..43);
            let mut want = keys;
            want.sort_by_key(|k| k >> 13);
            assert_eq!(got, want, "n = {n}");
        }
    }

    #[test]
    fn radix_sort_orders_by_the_high_word_and_keeps_ties() {
        let mut v: Vec<u64> = (0..5000u64)
            .map(|i| ((i * 7919) % 613) << 32 | (u64::MAX >> 40) ^ i)
            .chain([u64::MAX, 0, u64::from(u32::MAX) << 32])
            .collect();
        let mut want = v.clone();
        want.sort_by_key(|x| x >> 32); // stable
        let mut scratch = Vec::new();
        radix_sort(&mut v, &mut scratch, |&x| x, 32..64);
        assert_eq!(v, want);
    }
}
