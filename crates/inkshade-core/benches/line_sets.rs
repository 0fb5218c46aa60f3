//! Line sets against the single style: one frame of `Linework::frame` (today's lines), of
//! `LineSetPass::frame` with the implicit set (must cost the same), and with the `technical`
//! preset's three sets (hidden, creases, outline), on the shared models (missing models are
//! skipped with a SKIP line).
//!
//! `cargo bench -p inkshade-core --bench line_sets -- --quick`

use criterion::{Criterion, criterion_group, criterion_main};
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::line_sets::LineSetPass;
use inkshade_core::linework::Linework;
use inkshade_core::style::Style;
use inkshade_core::{PrepareOptions, prepare};

fn bench_line_sets(c: &mut Criterion) {
    let technical = Style::load("technical").expect("the technical preset");
    let mut plain = Style::default();
    plain.lines.enabled = true;
    for name in ["stanford-bunny.obj", "Armadillo.ply"] {
        let Some(path) = inkshade_testkit::model(name) else {
            eprintln!("SKIP: {name}: not in INKSHADE_MODELS");
            continue;
        };
        let prepared = match inkshade_core::io::load(&path)
            .map_err(|e| e.to_string())
            .and_then(|l| prepare(l.mesh, &PrepareOptions::default()).map_err(|e| e.to_string()))
        {
            Ok(p) => p,
            Err(e) => {
                eprintln!("SKIP: {name}: {e}");
                continue;
            }
        };
        let (mesh, topo) = (&prepared.mesh, &prepared.topology);
        let Some(bounds) = mesh.bounds() else {
            continue;
        };
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = 30.0;
            o.pitch_deg = 10.0;
            o
        };
        let camera = Camera::frame(bounds, &params, 960, 720);
        let mut group = c.benchmark_group(format!("line_sets/{name}"));
        group.sample_size(20);
        let mut lw = Linework::new();
        group.bench_function("linework (single style)", |b| {
            b.iter(|| {
                lw.frame(mesh, topo, &camera, &plain.shading, &plain.lines)
                    .map(|m| m.indices.len())
                    .unwrap_or(0)
            });
        });
        for (what, style) in [("implicit set", &plain), ("technical (3 sets)", &technical)] {
            let mut pass = LineSetPass::new();
            group.bench_function(what, |b| {
                b.iter(|| {
                    pass.frame(mesh, topo, &camera, &style.shading, &style.lines)
                        .map(|s| s.iter().map(|s| s.geometry.indices.len()).sum::<usize>())
                        .unwrap_or(0)
                });
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_line_sets);
criterion_main!(benches);
