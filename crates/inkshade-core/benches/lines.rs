//! Line benchmarks: silhouette extraction (clustered, against the plain brute-force reference),
//! its once-per-mesh preparation, chaining, and widths + projection + tessellation, on a
//! generated ~1.38M-triangle noisy torus and on the shared models (missing or unloadable models
//! are skipped with a SKIP line).
//!
//! `cargo bench -p inkshade-core --bench lines -- --quick`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Mat4, Vec3};
use inkshade_core::lines::{
    Chainer, LineExtractor, LineOptions, StrokeSet, Viewpoint, brute_force_silhouettes,
    welded_vertex_normals,
};
use inkshade_core::mesh::Mesh;
use inkshade_core::stroke::{
    ScreenStrokes, StrokeMesh, StrokeStyle, StrokeTessellator, project_strokes, stroke_widths,
};
use inkshade_core::topology::Topology;
use inkshade_core::{PrepareOptions, prepare};

/// A torus of 1200 x 576 quads (1,382,400 triangles) with two octaves of bumps along the normal.
fn noisy_torus() -> Mesh {
    let mut mesh = inkshade_core::procedural::torus(1.0, 0.4, 1200, 576);
    if let Some(normals) = mesh.normals.take() {
        for (p, n) in mesh.positions.iter_mut().zip(normals) {
            let bump = 0.02 * (9.0 * p.x).sin() * (7.0 * p.y).cos() * (11.0 * p.z).sin()
                + 0.004 * (41.0 * p.x + 3.0).sin() * (37.0 * p.y).sin();
            *p += n * bump;
        }
    }
    mesh
}

struct Case {
    name: String,
    mesh: Mesh,
    topo: Topology,
    center: Vec3,
    radius: f32,
}

fn cases() -> Vec<Case> {
    let mut meshes = vec![("noisy-torus-1.38M".to_owned(), noisy_torus())];
    for name in ["stanford-bunny.obj", "Armadillo.ply", "armadillo-loop1.ply"] {
        let Some(path) = inkshade_testkit::model(name) else {
            continue;
        };
        match inkshade_core::io::load(&path) {
            Ok(l) => meshes.push((name.to_owned(), l.mesh)),
            Err(e) => eprintln!("SKIP: {name}: {e}"),
        }
    }
    meshes
        .into_iter()
        .filter_map(
            |(name, mesh)| match prepare(mesh, &PrepareOptions::default()) {
                Ok(p) => {
                    let b = p.mesh.bounds()?;
                    Some(Case {
                        name,
                        center: b.center(),
                        radius: b.diagonal() * 0.5,
                        mesh: p.mesh,
                        topo: p.topology,
                    })
                }
                Err(e) => {
                    eprintln!("SKIP: {name}: {e}");
                    None
                }
            },
        )
        .collect()
}

/// CPU time (user + system, all threads) this process has used, in milliseconds, from
/// `/proc/self/stat` (Linux; `None` elsewhere). On a shared, overloaded machine wall-clock times
/// are noisy; CPU time per frame shows the work itself.
fn cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks * 10.0) // USER_HZ is 100 on Linux.
}

/// Eye positions on a circle around the model, 3 radii away.
fn eye(case: &Case, k: usize) -> Vec3 {
    let a = k as f32 * 0.7;
    case.center + Vec3::new(a.cos(), 0.45, a.sin()).normalize() * case.radius * 3.0
}

fn bench_lines(c: &mut Criterion) {
    let opts = LineOptions::default();
    for case in cases() {
        let edges = case.topo.edges.len();
        eprintln!(
            "{}: {} triangles, {} edges",
            case.name,
            case.mesh.indices.len(),
            edges
        );
        let mut group = c.benchmark_group(format!("lines/{}", case.name));
        group.sample_size(20);
        let mut ex = LineExtractor::new();
        let t = std::time::Instant::now();
        ex.prepare_static(&case.mesh, &case.topo, &opts).unwrap();
        eprintln!(
            "{}: prepare_static (clusters + view-independent lines) {:.1} ms",
            case.name,
            t.elapsed().as_secs_f64() * 1e3
        );

        if let Some(t0) = cpu_ms() {
            let frames = 200;
            let wall = std::time::Instant::now();
            for k in 0..frames {
                let view = Viewpoint::Perspective {
                    eye: eye(&case, k % 16),
                };
                std::hint::black_box(ex.extract(&case.mesh, &case.topo, &view, &opts).unwrap());
            }
            let wall = wall.elapsed().as_secs_f64() * 1e3 / frames as f64;
            if let Some(t1) = cpu_ms() {
                let cpu = (t1 - t0) / frames as f64;
                eprintln!(
                    "{}: extract uses {cpu:.2} CPU-ms per frame over {} threads ({:.0} M edges per \
                     CPU-second); wall {wall:.2} ms",
                    case.name,
                    rayon::current_num_threads(),
                    edges as f64 / cpu / 1e3,
                );
            }
        }
        let close = Viewpoint::Perspective {
            eye: case.center + Vec3::new(0.3, 0.2, 0.9).normalize() * case.radius * 0.8,
        };
        for (what, view) in [
            ("orbit", Viewpoint::Perspective { eye: eye(&case, 5) }),
            ("close-up", close),
        ] {
            ex.extract(&case.mesh, &case.topo, &view, &opts).unwrap();
            let s = ex.stats();
            eprintln!(
                "{}: {what} view: {} of {} clusters mixed ({} front, {} back), {} faces and \
                 {} edges tested, {} faces exactly",
                case.name,
                s.mixed_clusters,
                s.clusters,
                s.front_clusters,
                s.back_clusters,
                s.faces_tested,
                s.edges_tested,
                s.faces_exact
            );
        }
        group.throughput(Throughput::Elements(edges as u64));
        group.bench_function("prepare_static", |b| {
            let mut fresh = LineExtractor::new();
            b.iter(|| fresh.prepare_static(&case.mesh, &case.topo, &opts).unwrap())
        });
        let mut k = 0;
        group.bench_function("brute_force_silhouettes (serial reference)", |b| {
            b.iter(|| {
                k += 1;
                let view = Viewpoint::Perspective {
                    eye: eye(&case, k % 16),
                };
                brute_force_silhouettes(&case.mesh, &case.topo, &view)
                    .unwrap()
                    .len()
            })
        });
        group.bench_function("extract close-up", |b| {
            b.iter(|| {
                ex.extract(&case.mesh, &case.topo, &close, &opts)
                    .unwrap()
                    .len()
            })
        });
        group.bench_function("extract", |b| {
            b.iter(|| {
                k += 1;
                let view = Viewpoint::Perspective {
                    eye: eye(&case, k % 16),
                };
                ex.extract(&case.mesh, &case.topo, &view, &opts)
                    .unwrap()
                    .len()
            })
        });

        let eye0 = eye(&case, 3);
        let lines = ex
            .extract(
                &case.mesh,
                &case.topo,
                &Viewpoint::Perspective { eye: eye0 },
                &opts,
            )
            .unwrap()
            .to_vec();
        eprintln!(
            "{}: {} line edges in the chained view",
            case.name,
            lines.len()
        );
        group.throughput(Throughput::Elements(lines.len() as u64));
        let mut chainer = Chainer::new();
        let mut set = StrokeSet::default();
        group.bench_function("chain", |b| {
            b.iter(|| {
                chainer.chain(&lines, &case.topo, &mut set).unwrap();
                set.strokes.len()
            })
        });
        eprintln!("{}: {} strokes", case.name, set.strokes.len());

        let mut normals = Vec::new();
        welded_vertex_normals(&case.mesh, &case.topo, &mut normals);
        let light = Vec3::new(0.4, 0.8, 0.45).normalize();
        let (w, h) = (1920.0, 1080.0);
        let view_proj = Mat4::perspective_rh(0.6, w / h, case.radius * 0.1, case.radius * 10.0)
            * Mat4::look_at_rh(eye0, case.center, Vec3::Y);
        let project = |p: Vec3| {
            let c = view_proj * p.extend(1.0);
            (c.w > 0.0).then(|| {
                let n = c.truncate() / c.w;
                Vec3::new((n.x * 0.5 + 0.5) * w, (0.5 - n.y * 0.5) * h, n.z)
            })
        };
        let style = StrokeStyle::default();
        let mut widths = Vec::new();
        let mut screen = ScreenStrokes::default();
        let mut tess = StrokeTessellator::new();
        let mut out = StrokeMesh::default();
        group.throughput(Throughput::Elements(set.vertices.len() as u64));
        group.bench_function("widths+project+tessellate", |b| {
            b.iter(|| {
                stroke_widths(
                    &set,
                    &normals,
                    |n| 1.0 - light.dot(n).max(0.0),
                    &style,
                    &mut widths,
                );
                project_strokes(
                    &set,
                    &case.topo.welded_positions,
                    &widths,
                    project,
                    &mut screen,
                );
                out.clear();
                tess.tessellate_all(&screen, &style, &mut out);
                out.indices.len()
            })
        });
        eprintln!(
            "{}: {} stroke triangles, {} vertices",
            case.name,
            out.indices.len() / 3,
            out.vertices.len()
        );
        group.finish();
    }
}

criterion_group!(benches, bench_lines);
criterion_main!(benches);
