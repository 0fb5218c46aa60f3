//! CSR bucket helpers: counting sort into buckets, and parallel work on each bucket's slice.

use crate::par::prelude::*;

/// Entries per parallel block: large enough to amortise scheduling, small enough to balance.
const BLOCK_ENTRIES: u32 = 1 << 14;

/// Exclusive prefix sums of `counts`, with the total appended (`counts.len() + 1` entries).
pub(crate) fn prefix(counts: &[u32]) -> Vec<u32> {
    let mut start = Vec::with_capacity(counts.len() + 1);
    let mut acc = 0u32;
    for &c in counts {
        start.push(acc);
        acc += c;
    }
    start.push(acc);
    start
}

/// Calls `f(bucket, slice)` for every bucket of the CSR `start` (bucket `b` owns
/// `data[start[b]..start[b + 1]]`), in parallel over blocks of consecutive buckets.
///
/// `start` must be non-decreasing, begin at 0 and end at `data.len()`.
pub(crate) fn par_buckets<T, F>(start: &[u32], data: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync,
{
    let nb = start.len().saturating_sub(1);
    let mut blocks: Vec<(usize, usize, &mut [T])> = Vec::new();
    let mut rest = data;
    let mut b0 = 0;
    while b0 < nb {
        let mut b1 = b0 + 1;
        while b1 < nb && start[b1] - start[b0] < BLOCK_ENTRIES {
            b1 += 1;
        }
        let len = (start[b1] - start[b0]) as usize;
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
        blocks.push((b0, b1, head));
        rest = tail;
        b0 = b1;
    }
    blocks.into_par_iter().for_each(|(b0, b1, slice)| {
        let base = start[b0];
        for b in b0..b1 {
            let s = (start[b] - base) as usize;
            let e = (start[b + 1] - base) as usize;
            f(b, &mut slice[s..e]);
        }
    });
}
