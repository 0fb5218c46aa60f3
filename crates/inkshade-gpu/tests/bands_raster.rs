//! The vector toon bands (`--svg-fill bands`, `inkshade_core::bands::band_polygons`) against the
//! raster toon shading: the same view rendered by the GPU (toon, no anti-aliasing, no lines)
//! and cut into band polygons on the CPU must cover the same area per band, pixel for pixel
//! counted, on the built-in sphere and on the Stanford bunny.
//!
//! The polygons evaluate the band field as the raster does (`BandField::Pixel`: interpolated,
//! renormalized normal and view vector, refined near band edges to about 1 px), so the two
//! differ only by pixel sampling along every band edge and, for the polygons, occlusion
//! resolved to `subdiv_px` (2 px) by ray casts. The per-vertex mode (`BandField::Vertex`,
//! linear interpolation of per-vertex values, what `--evaluate vertex` shows) is checked to
//! converge to the same areas as the mesh is refined.

mod common;

use common::{pixels, renderer, srgb8};
use glam::Vec3;
use inkshade_core::bands::{BandField, BandGroup, BandOptions, BandSpec, band_polygons};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{AaMode, Evaluate, ShadingModel, ShadingParams, specular_dot};
use inkshade_core::linework::viewpoint;
use inkshade_core::mesh::Mesh;
use inkshade_core::{Builtin, PrepareOptions, prepare};
use inkshade_gpu::{FrameOptions, Renderer};

const SIZE: u32 = 1024;
/// A material colour whose shadow, lit and highlight tones are three distinct colours (a white
/// material would make lit and highlight both white).
const BASE: Vec3 = Vec3::new(0.8, 0.3, 0.2);

/// `mesh` prepared as the CLI prepares it for shading (welded, oriented, with normals), in one
/// flat colour.
fn shaded(mesh: Mesh) -> Mesh {
    let mut mesh = prepare(mesh, &PrepareOptions::default())
        .expect("prepare the mesh")
        .mesh;
    mesh.colors = None;
    for m in &mut mesh.materials {
        m.base_color = BASE.extend(1.0);
        m.texture = None;
    }
    mesh
}

/// The CLI's camera for `mesh` (`inkshade render`: framing the bounding sphere).
fn camera(mesh: &Mesh, params: &CameraParams) -> Camera {
    let (c, r) = mesh.bounding_sphere().expect("the mesh has triangles");
    Camera::frame_sphere(c, r, params, SIZE, SIZE)
}

/// Toon shading, hard band edges (no anti-aliasing), optionally with the highlight.
fn toon(specular: bool) -> ShadingParams {
    let mut o = ShadingParams::default();
    o.shading = ShadingModel::Toon;
    o.aa = AaMode::None;
    o.specular_enabled = specular;
    o
}

/// Pixels per band (shadow, lit, highlight when enabled) of the GPU rendering: each opaque
/// pixel goes to the band whose tone (as 8-bit sRGB) is nearest; also returns how many
/// opaque pixels matched no tone exactly.
fn raster_counts(
    r: &mut Renderer,
    mesh: &Mesh,
    cam: &Camera,
    p: &ShadingParams,
) -> (Vec<f64>, usize) {
    let gpu = r.upload(mesh).expect("upload");
    let opts = {
        let mut o = FrameOptions::default();
        o.width = SIZE;
        o.height = SIZE;
        o.background = [0.0; 4];
        o
    };
    let img = r.render(&gpu, cam, p, &opts).expect("render").image;
    // The tones of the toon model (Eq. 3 and 5): ambient, ambient + diffuse, and the highlight
    // added on top (clamped, as the 8-bit target stores it).
    let ambient = p.ambient_light * BASE;
    let lit = ambient + p.diffuse_light * BASE;
    let mut tones = vec![srgb8(ambient), srgb8(lit)];
    if p.specular_enabled {
        let s = p.specular_light * p.specular_material;
        tones.push(srgb8((lit + s).min(Vec3::ONE)));
    }
    let mut counts = vec![0.0; tones.len()];
    let mut inexact = 0;
    for (i, (_, _, rgb)) in pixels(&img).enumerate() {
        if img.rgba8[4 * i + 3] != 255 {
            continue;
        }
        let dist = |t: &[u8; 3]| -> i32 {
            t.iter()
                .zip(rgb)
                .map(|(&a, b)| (i32::from(a) - i32::from(b)).abs())
                .sum()
        };
        let (best, d) = tones
            .iter()
            .enumerate()
            .map(|(k, t)| (k, dist(t)))
            .min_by_key(|&(_, d)| d)
            .expect("at least two tones");
        counts[best] += 1.0;
        inexact += usize::from(d != 0);
    }
    (counts, inexact)
}

/// Area in square pixels per band of the band polygons for the same view, with the band field
/// the CLI uses (`--svg-fill bands`) for `evaluate`: per pixel from the vertex normals, or the
/// per-vertex `L·n` and highlight dot interpolated linearly.
fn vector_areas(mesh: &Mesh, cam: &Camera, p: &ShadingParams, evaluate: Evaluate) -> Vec<f64> {
    let normals = mesh.normals.as_ref().expect("prepared meshes have normals");
    let l = cam.light_world(p);
    let diffuse: Vec<f32> = normals.iter().map(|n| l.dot(*n)).collect();
    let spec: Vec<f32> = mesh
        .positions
        .iter()
        .zip(normals)
        .map(|(q, n)| specular_dot(p.specular, *n, l, cam.view_dir_at(*q)))
        .collect();
    let thresholds: Vec<f32> = p.effective_bands().iter().map(|b| b.threshold).collect();
    let field = match evaluate {
        Evaluate::Pixel => BandField::Pixel {
            normals,
            light: l,
            highlight: p
                .specular_enabled
                .then_some((p.specular, p.specular_threshold)),
        },
        Evaluate::Vertex => BandField::Vertex {
            diffuse: &diffuse,
            highlight: p
                .specular_enabled
                .then_some((spec.as_slice(), p.specular_threshold)),
        },
    };
    let spec = BandSpec {
        field,
        thresholds: &thresholds,
    };
    let project = |q: Vec3| {
        let s = cam.project(q);
        (s.z >= 0.0 && s.z <= 1.0 && s.is_finite()).then_some(s)
    };
    let bvh = Bvh::build(mesh);
    let groups: Vec<BandGroup> = band_polygons(
        mesh,
        &bvh,
        &spec,
        project,
        &viewpoint(cam),
        &BandOptions::default(),
    )
    .expect("band polygons");
    let mut areas = vec![0.0; spec.band_count()];
    for g in &groups {
        if let Some(a) = areas.get_mut(g.band as usize) {
            *a += g.area().abs();
        }
        for ring in &g.rings {
            assert!(ring.len() >= 3, "a ring of {} points", ring.len());
        }
    }
    areas
}

/// Relative difference of an area from the raster's pixel count.
fn rel(area: f64, px: f64) -> f64 {
    (area - px).abs() / px.max(1.0)
}

/// Compares the band areas of `mesh` in the views `cams`, without and with the highlight,
/// printing every band; returns the largest relative errors of the shadow band, of the lit
/// region (lit plus highlight: where `L·n` passes the threshold) and of the highlight.
fn compare(name: &str, r: &mut Renderer, mesh: &Mesh, cams: &[CameraParams]) -> [f64; 3] {
    let mut worst = [0.0f64; 3];
    for cp in cams {
        let cam = camera(mesh, cp);
        for specular in [false, true] {
            let p = toon(specular);
            let (raster, inexact) = raster_counts(r, mesh, &cam, &p);
            let vector = vector_areas(mesh, &cam, &p, Evaluate::Pixel);
            assert_eq!(raster.len(), vector.len());
            let total: f64 = raster.iter().sum();
            // Without anti-aliasing every pixel is one of the tones (up to sRGB rounding).
            assert!(
                (inexact as f64) < 1e-3 * total,
                "{name}: {inexact} of {total} pixels match no tone"
            );
            for (k, (&px, &area)) in raster.iter().zip(&vector).enumerate() {
                assert!(px > 2000.0, "{name}: band {k} has only {px} pixels");
                eprintln!(
                    "{name} yaw {} pitch {} highlight {specular}: band {k}: raster {px} px, \
                     polygons {area:.0} px², {:.2}% off",
                    cp.yaw_deg,
                    cp.pitch_deg,
                    100.0 * rel(area, px)
                );
            }
            worst[0] = worst[0].max(rel(vector[0], raster[0]));
            let lit = |v: &[f64]| v[1..].iter().sum::<f64>();
            worst[1] = worst[1].max(rel(lit(&vector), lit(&raster)));
            if specular {
                worst[2] = worst[2].max(rel(vector[2], raster[2]));
            }
        }
    }
    eprintln!(
        "{name}: largest differences: shadow {:.2}%, lit region {:.2}%, highlight {:.2}%",
        100.0 * worst[0],
        100.0 * worst[1],
        100.0 * worst[2]
    );
    worst
}

/// Bound on the relative area difference of the shadow band and of the lit region. Measured
/// on lavapipe with the per-pixel field: at most 0.01% (shadow) and 0.00% (lit) on the sphere,
/// 0.25% and 0.02% on the bunny (with the per-vertex field before: 0.04% and 0.02%, 0.59% and
/// 0.24%). What is left is pixel sampling along the band edges and the polygons' 2 px
/// occlusion resolution along the bunny's occlusion boundaries. 1% leaves room for other
/// adapters' rasterizers and stays far below a real error (a missed occluder or a shifted
/// threshold moves a band by several percent).
const DIFFUSE_BOUND: f64 = 0.01;

/// Bound on the relative area difference of the highlight band. Measured on lavapipe with the
/// per-pixel field: at most 0.04% on the sphere (at 32 to 256 stacks) and 0.24% on the bunny;
/// with per-vertex values it was 2.2-4.2% and 14-22%. The highlight is small (2-3% of the
/// object), so its edge pixels weigh more than the other bands'.
const HIGHLIGHT_BOUND: f64 = 0.01;

fn views() -> Vec<CameraParams> {
    [(0.0, 0.0), (40.0, 20.0), (-120.0, -10.0)]
        .map(|(yaw_deg, pitch_deg)| {
            let mut o = CameraParams::default();
            o.yaw_deg = yaw_deg;
            o.pitch_deg = pitch_deg;
            o
        })
        .to_vec()
}

#[test]
fn sphere_band_areas_match_the_raster() {
    let Some(mut r) = renderer() else { return };
    let mesh = shaded(Builtin::Sphere.build(None));
    let [shadow, lit, highlight] = compare("sphere", &mut r, &mesh, &views());
    assert!(
        shadow < DIFFUSE_BOUND && lit < DIFFUSE_BOUND,
        "{shadow} {lit}"
    );
    assert!(highlight < HIGHLIGHT_BOUND, "highlight {highlight}");
}

#[test]
fn vertex_highlight_difference_is_the_interpolation_error() {
    // With per-vertex values (`--evaluate vertex`) the highlight's area difference is the error
    // of interpolating R·v linearly between vertices: it falls about fourfold each time the
    // sphere's resolution doubles (measured 9.3%, 2.2%, 0.5%, 0.09% at 32, 64, 128, 256
    // stacks). The per-pixel polygons match at every resolution.
    let Some(mut r) = renderer() else { return };
    let mut last = f64::INFINITY;
    for res in [32u32, 64, 128, 256] {
        let mesh = shaded(Builtin::Sphere.build(Some(res)));
        let cam = camera(&mesh, &CameraParams::default());
        let p = toon(true);
        let (raster, _) = raster_counts(&mut r, &mesh, &cam, &p);
        let vector = vector_areas(&mesh, &cam, &p, Evaluate::Vertex);
        let err = rel(vector[2], raster[2]);
        let pixel = vector_areas(&mesh, &cam, &p, Evaluate::Pixel);
        let pixel_err = rel(pixel[2], raster[2]);
        eprintln!(
            "sphere {res}: highlight raster {} px, per-vertex polygons {:.0} px², {:.2}% off, \
             per-pixel polygons {:.0} px², {:.2}% off",
            raster[2],
            vector[2],
            100.0 * err,
            pixel[2],
            100.0 * pixel_err
        );
        assert!(pixel_err < HIGHLIGHT_BOUND, "resolution {res}: {pixel_err}");
        assert!(err < last / 2.5, "resolution {res}: {err} after {last}");
        last = err;
    }
    assert!(last < 0.005, "{last}");
}

#[test]
fn bunny_band_areas_match_the_raster() {
    let Some(path) = inkshade_testkit::model("stanford-bunny.obj") else {
        return;
    };
    let Some(mut r) = renderer() else { return };
    let mesh = shaded(inkshade_core::load(&path).expect("load the bunny").mesh);
    let [shadow, lit, highlight] = compare("bunny", &mut r, &mesh, &views());
    assert!(
        shadow < DIFFUSE_BOUND && lit < DIFFUSE_BOUND,
        "{shadow} {lit}"
    );
    // On the scanned bunny the vertex normals vary fast, so the highlight is mostly small
    // speckles whose peaks lie inside triangles: per-vertex values interpolated linearly
    // missed 14-22% of it (measured); the per-pixel field refined near its edges keeps it.
    assert!(highlight < HIGHLIGHT_BOUND, "highlight {highlight}");
}
