//! After warm-up, a frame of line extraction performs no heap allocation at all (counted by a
//! global allocator; this file holds a single test so nothing else allocates meanwhile).

mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use inkshade_core::lines::{LineExtractor, LineOptions, LineTypes, Viewpoint};
use inkshade_core::procedural::blob;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn extraction_allocates_nothing_after_warm_up() {
    let mesh = blob(160);
    let topo = support::build_topology(&mesh);
    let opts = {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::default();
            o.crease = true;
            o
        };
        o.crease_angle_deg = 15.0;
        o
    };
    let views: Vec<Viewpoint> = (0..6)
        .map(|k| {
            let a = k as f32;
            Viewpoint::Perspective {
                eye: Vec3::new(a.cos(), 0.3, a.sin()) * 4.0,
            }
        })
        .collect();
    // Run inside one pool task so that the frames themselves inject no jobs from outside
    // (rayon's injector queue allocates blocks as jobs arrive from non-worker threads).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (count, sizes) = pool.install(|| {
        let mut ex = LineExtractor::new();
        // Warm-up: every view once through the clusters (the very first frame on a mesh is
        // extracted without them, so it warms nothing).
        for v in views.iter().chain(&views[..1]) {
            ex.extract(&mesh, &topo, v, &opts).unwrap();
        }
        let mut sizes = Vec::with_capacity(3 * views.len());
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for _ in 0..3 {
            for v in &views {
                let n = ex.extract(&mesh, &topo, v, &opts).unwrap().len();
                sizes.push(n);
            }
        }
        (ALLOCATIONS.load(Ordering::SeqCst) - before, sizes)
    });
    assert!(sizes.iter().all(|&n| n > 0));
    assert_eq!(
        count,
        0,
        "{count} allocations in {} warm frames",
        sizes.len()
    );
}
