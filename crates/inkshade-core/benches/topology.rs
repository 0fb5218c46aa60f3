//! `prepare` and `Topology::build` benchmarks: a subdivided icosphere built in code (welded, and
//! unwelded like an STL export), plus the shared models when present (missing ones print SKIP).
//! Each stage of `prepare` (clean, weld, adjacency, duplicates, orient, normals) is a benchmark
//! of its own, timed inside `prepare_timed`, so a regression shows in the stage that has it.
//!
//! `cargo bench -p inkshade-core --bench topology`

use std::collections::HashMap;
use std::time::Duration;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use glam::Vec3;
use inkshade_core::topology::{PrepareTimings, prepare_timed};
use inkshade_core::{Material, Mesh, PrepareOptions, Topology, prepare};

/// Reads one stage's time from the timings.
type StageTime = fn(&PrepareTimings) -> Duration;

/// An icosahedron subdivided `level` times on the unit sphere: `20 * 4^level` triangles.
fn icosphere(level: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| Vec3::from(p).normalize())
    .collect();
    let mut indices: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len() * 2);
        let mut next = Vec::with_capacity(indices.len() * 4);
        for [a, b, c] in indices {
            let mut m = |x: u32, y: u32| {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    let p = (positions[x as usize] + positions[y as usize]) * 0.5;
                    positions.push(p.normalize());
                    (positions.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        indices = next;
    }
    Mesh {
        material_ids: vec![0; indices.len()],
        positions,
        indices,
        materials: vec![Material::default()],
        ..Mesh::default()
    }
}

/// Every triangle with its own three vertices, as STL files store them.
fn unweld(m: &Mesh) -> Mesh {
    let positions = m
        .indices
        .iter()
        .flatten()
        .map(|&i| m.positions[i as usize])
        .collect();
    let indices = (0..m.indices.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Mesh {
        positions,
        indices,
        ..m.clone()
    }
}

fn bench_mesh(c: &mut Criterion, name: &str, mesh: &Mesh) {
    let opts = PrepareOptions::default();
    let mut group = c.benchmark_group(format!("topology/{name}"));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("prepare", |b| {
        b.iter_batched(
            || mesh.clone(),
            |m| std::hint::black_box(prepare(m, &opts).map(|p| p.report.edges).ok()),
            BatchSize::LargeInput,
        )
    });
    group.bench_function("build", |b| {
        b.iter(|| std::hint::black_box(Topology::build(mesh, 1e-6).edges.len()))
    });
    let stages: [(&str, StageTime); 6] = [
        ("stage/clean", |t| t.clean),
        ("stage/weld", |t| t.weld),
        ("stage/adjacency", |t| t.adjacency),
        ("stage/duplicates", |t| t.duplicates),
        ("stage/orient", |t| t.orient),
        ("stage/normals", |t| t.normals),
    ];
    for (stage, pick) in stages {
        group.bench_function(stage, |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| {
                        let (p, t) = prepare_timed(mesh.clone(), &opts).expect("prepares");
                        std::hint::black_box(p.report.edges);
                        pick(&t)
                    })
                    .sum()
            })
        });
    }
    group.finish();
}

fn bench_topology(c: &mut Criterion) {
    let sphere = icosphere(8);
    eprintln!("icosphere(8): {} triangles", sphere.indices.len());
    bench_mesh(c, "icosphere8", &sphere);
    let soup = unweld(&icosphere(7));
    eprintln!("icosphere(7) unwelded: {} vertices", soup.positions.len());
    bench_mesh(c, "icosphere7-unwelded", &soup);
    for name in ["Armadillo.ply", "armadillo-loop1.ply"] {
        let Some(path) = inkshade_testkit::model(name) else {
            continue;
        };
        match inkshade_core::load(&path) {
            Ok(loaded) => bench_mesh(c, name, &loaded.mesh),
            Err(err) => eprintln!("SKIP: {err}"),
        }
    }
}

criterion_group!(benches, bench_topology);
criterion_main!(benches);
