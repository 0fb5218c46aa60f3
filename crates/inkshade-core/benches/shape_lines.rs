//! Face-crossing line benchmarks: the per-vertex curvature (once per mesh), one frame of
//! contours + suggestive contours + ridges with chaining, and the intersection precompute of
//! Armadillo against a sphere that cuts it. Missing models are skipped with a SKIP line.
//!
//! `cargo bench -p inkshade-core --bench shape_lines -- --quick`

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use inkshade_core::bvh::Bvh;
use inkshade_core::curvature::Curvature;
use inkshade_core::lines::{CurveExtractor, LineOptions, LineTypes, StrokeSet, Viewpoint};
use inkshade_core::mesh::Mesh;
use inkshade_core::topology::Topology;
use inkshade_core::{PrepareOptions, prepare};

fn load(name: &str) -> Option<(Mesh, Topology)> {
    let path = inkshade_testkit::model(name)?;
    let loaded = match inkshade_core::io::load(&path) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("SKIP: {name}: {e}");
            return None;
        }
    };
    let p = prepare(loaded.mesh, &PrepareOptions::default()).ok()?;
    Some((p.mesh, p.topology))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("shape_lines");
    g.sample_size(10);
    for name in ["stanford-bunny.obj", "Armadillo.ply", "armadillo-loop1.ply"] {
        let Some((mesh, topo)) = load(name) else {
            eprintln!("SKIP: {name} not found");
            continue;
        };
        let (center, radius) = mesh.bounding_sphere().unwrap_or((Vec3::ZERO, 1.0));
        if name != "armadillo-loop1.ply" {
            g.bench_function(format!("curvature/{name}"), |b| {
                b.iter(|| Curvature::compute(&mesh, &topo))
            });
        }
        let mut opts = LineOptions::default();
        opts.types = LineTypes::none();
        opts.types.contour = true;
        opts.types.suggestive = true;
        opts.types.ridge = true;
        let mut ex = CurveExtractor::new();
        let mut set = StrokeSet::default();
        let mut k = 0u32;
        g.bench_function(format!("contour+suggestive+ridge/{name}"), |b| {
            b.iter(|| {
                // A turning eye, as in a turntable.
                let a = k as f32 * 0.05;
                k += 1;
                let eye = center + Vec3::new(a.sin(), 0.3, a.cos()) * (3.0 * radius);
                set.clear();
                ex.extract(
                    &mesh,
                    &topo,
                    None,
                    &Viewpoint::Perspective { eye },
                    &opts,
                    &mut set,
                )
                .expect("lines");
                set.strokes.len()
            })
        });
        if name == "Armadillo.ply" {
            // A sphere through the model's centre, half its radius.
            let mut both = mesh.clone();
            let ball = inkshade_core::procedural::uv_sphere(64, 128);
            let base = both.positions.len() as u32;
            both.positions
                .extend(ball.positions.iter().map(|p| *p * (0.5 * radius) + center));
            both.normals = None;
            both.uvs = None;
            both.colors = None;
            both.indices
                .extend(ball.indices.iter().map(|t| t.map(|i| i + base)));
            both.material_ids.extend(ball.material_ids.iter().copied());
            let Ok(p) = prepare(both, &PrepareOptions::default()) else {
                continue;
            };
            let bvh = Bvh::build(&p.mesh);
            let mut opts = LineOptions::default();
            opts.types = LineTypes::none();
            opts.types.intersection = true;
            g.bench_function("intersection/Armadillo+sphere", |b| {
                b.iter(|| {
                    // A fresh extractor: the precompute, not the cached result.
                    let mut ex = CurveExtractor::new();
                    let mut set = StrokeSet::default();
                    let view = Viewpoint::Perspective {
                        eye: center + Vec3::Z * 3.0 * radius,
                    };
                    ex.extract(&p.mesh, &p.topology, Some(&bvh), &view, &opts, &mut set)
                        .expect("lines");
                    set.strokes.len()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
