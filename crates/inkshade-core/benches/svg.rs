//! Full SVG with exact hidden-line removal: BVH build + visibility + outlines + writing, for
//! generated meshes of about 70k (bunny-sized) and 1.4M triangles, and the bunny/armadillo
//! when `INKSHADE_MODELS` has them. Lines are extracted and chained once outside the timing
//! (that is the `lines` bench); the BVH is built inside `full`. `bvh` times the build alone,
//! `cast` and `cast-qi` the ray casts of hidden-line removal alone (any-hit tests, as plain SVG
//! output makes, and exact layer counts, as `--hidden-lines dashed` makes) on a built BVH.
//! `bands-vertex` and `bands-pixel` time the toon band polygons of `--svg-fill bands` alone
//! (`band_polygons` on a built BVH, default toon thresholds and Phong highlight) with the
//! per-vertex and the per-pixel field.
//!
//! Run: `cargo bench -p inkshade-core --bench svg` (`-- bands` for the band polygons only).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use inkshade_core::bands::{BandField, BandOptions, BandSpec, band_polygons};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{ShadingParams, specular_dot};
use inkshade_core::lines::{Chainer, LineExtractor, LineOptions, StrokeSet, Viewpoint};
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural;
use inkshade_core::svg::{SvgOptions, render_svg};
use inkshade_core::topology::Topology;
use inkshade_core::visibility::{Pieces, Visibility, VisibilityOptions};
use inkshade_core::{PrepareOptions, prepare};

struct Scene {
    name: String,
    mesh: Mesh,
    topo: Topology,
    cam: Camera,
    view: Viewpoint,
    strokes: StrokeSet,
}

fn scene(name: &str, mesh: Mesh) -> Option<Scene> {
    let prepared = prepare(mesh, &PrepareOptions::default()).ok()?;
    let (mesh, topo) = (prepared.mesh, prepared.topology);
    let params = {
        let mut o = CameraParams::default();
        o.yaw_deg = 25.0;
        o.pitch_deg = 15.0;
        o
    };
    let cam = Camera::frame(mesh.bounds()?, &params, 1024, 1024);
    let view = Viewpoint::Perspective { eye: cam.eye };
    let lines = LineExtractor::new()
        .extract(&mesh, &topo, &view, &LineOptions::default())
        .ok()?
        .to_vec();
    let mut strokes = StrokeSet::default();
    Chainer::new().chain(&lines, &topo, &mut strokes).ok()?;
    eprintln!(
        "{name}: {} triangles, {} strokes, {} stroke points",
        mesh.indices.len(),
        strokes.strokes.len(),
        strokes.vertices.len()
    );
    Some(Scene {
        name: name.to_owned(),
        mesh,
        topo,
        cam,
        view,
        strokes,
    })
}

fn cast(s: &Scene, bvh: &Bvh, exact_qi: bool) -> usize {
    let cam = s.cam;
    let project = move |p: Vec3| {
        let q = cam.project(p);
        (q.is_finite() && (0.0..=1.0).contains(&q.z)).then_some(q)
    };
    let opts = {
        let mut o = VisibilityOptions::default();
        o.exact_qi = exact_qi;
        o
    };
    let mut pieces = Pieces::default();
    Visibility::new()
        .split(
            bvh,
            &s.topo,
            &s.strokes,
            &[],
            project,
            &s.view,
            &opts,
            &mut pieces,
        )
        .map(|()| pieces.pieces.len())
        .unwrap_or(0)
}

/// The whole SVG of one view, the BVH build included (as a single still pays it).
fn render(s: &Scene) -> usize {
    let bvh = Bvh::build(&s.mesh);
    let opts = SvgOptions::default();
    render_svg(&s.mesh, &s.topo, &bvh, &s.strokes, &s.cam, &opts, &[])
        .map(|r| r.svg.len())
        .unwrap_or(0)
}

/// The band polygons of the default toon shading, per pixel or per vertex; returns the
/// number of ring points.
fn bands(s: &Scene, bvh: &Bvh, pixel: bool) -> usize {
    let cam = s.cam;
    let project = move |p: Vec3| {
        let q = cam.project(p);
        (q.is_finite() && (0.0..=1.0).contains(&q.z)).then_some(q)
    };
    let sh = ShadingParams::default();
    let l = cam.light_world(&sh);
    let Some(normals) = s.mesh.normals.as_deref() else {
        return 0;
    };
    let thresholds = [sh.diffuse_threshold];
    let highlight = (sh.specular, sh.specular_threshold);
    let (diffuse, spec): (Vec<f32>, Vec<f32>) = if pixel {
        (Vec::new(), Vec::new())
    } else {
        (
            normals.iter().map(|n| l.dot(*n)).collect(),
            s.mesh
                .positions
                .iter()
                .zip(normals)
                .map(|(p, n)| specular_dot(sh.specular, *n, l, cam.view_dir_at(*p)))
                .collect(),
        )
    };
    let field = if pixel {
        BandField::Pixel {
            normals,
            light: l,
            highlight: Some(highlight),
        }
    } else {
        BandField::Vertex {
            diffuse: &diffuse,
            highlight: Some((&spec, highlight.1)),
        }
    };
    let spec = BandSpec {
        field,
        thresholds: &thresholds,
    };
    band_polygons(
        &s.mesh,
        bvh,
        &spec,
        project,
        &s.view,
        &BandOptions::default(),
    )
    .map(|g| g.iter().flat_map(|g| &g.rings).map(Vec::len).sum())
    .unwrap_or(0)
}

fn bench(c: &mut Criterion) {
    let mut scenes = Vec::new();
    // blob(r) is a lumpy UV sphere with 4 r² triangles.
    scenes.extend(scene("blob-70k", procedural::blob(132)));
    scenes.extend(scene("blob-1.4M", procedural::blob(592)));
    for file in ["stanford-bunny.obj", "Armadillo.ply", "armadillo-loop1.ply"] {
        let Some(path) = inkshade_testkit::model(file) else {
            continue;
        };
        match inkshade_core::load(&path) {
            Ok(l) => scenes.extend(scene(file, l.mesh)),
            Err(e) => eprintln!("SKIP: {file}: {e}"),
        }
    }
    let mut g = c.benchmark_group("svg");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for s in &scenes {
        g.bench_function(format!("{}/bvh", s.name), |b| {
            b.iter(|| black_box(Bvh::build(&s.mesh).node_count()))
        });
        let bvh = Bvh::build(&s.mesh);
        eprintln!(
            "{}: {} nodes, SAH cost {:.1}",
            s.name,
            bvh.node_count(),
            bvh.sah_cost()
        );
        g.bench_function(format!("{}/cast", s.name), |b| {
            b.iter(|| black_box(cast(s, &bvh, false)))
        });
        g.bench_function(format!("{}/cast-qi", s.name), |b| {
            b.iter(|| black_box(cast(s, &bvh, true)))
        });
        eprintln!(
            "{}: band ring points: per vertex {}, per pixel {}",
            s.name,
            bands(s, &bvh, false),
            bands(s, &bvh, true)
        );
        g.bench_function(format!("{}/bands-vertex", s.name), |b| {
            b.iter(|| black_box(bands(s, &bvh, false)))
        });
        g.bench_function(format!("{}/bands-pixel", s.name), |b| {
            b.iter(|| black_box(bands(s, &bvh, true)))
        });
        g.bench_function(format!("{}/full", s.name), |b| {
            b.iter(|| black_box(render(s)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
