//! The per-pixel band polygons (`BandField::Pixel`) against a CPU per-pixel reference of the
//! raster's toon shading: for every pixel centre a ray from the eye finds the nearest surface;
//! if it is a front face, the vertex normals are interpolated at the hit (barycentrically,
//! i.e. perspective-correct), normalized, and the band is decided as the shader's `fs_pixel`
//! does (`L·n` against the thresholds; the highlight where the specular dot reaches its
//! threshold and `L·n > 0`). Each band's pixel count must match the polygons' area.
//!
//! Pixel counting quantizes every band edge: a pixel is counted whole by its centre, so a band's
//! count differs from its exact area by a sum of sub-pixel terms along its boundary, at most
//! about `perimeter / 2` square pixels and typically far less (the terms cancel along smooth
//! curves). The bound is 0.2% of the count plus 0.015 px² per pixel of the band's perimeter;
//! measured at 512×512: at most 0.13% (sphere) and 0.32% (bunny) off, 0.33 and 0.40 of the
//! bound. The linear mode (per-vertex scalars, what `--svg-fill bands` clipped before) is off
//! by up to 34% (sphere highlight) and 19% (bunny highlight), 137 and 23 times the bound; the
//! test asserts that it fails, so the bound can tell the two apart.

use glam::{Vec3, Vec4Swizzles};
use inkshade_core::bands::{BandField, BandGroup, BandOptions, BandSpec, band_polygons};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{ShadingParams, SpecularModel, specular_dot};
use inkshade_core::linework::viewpoint;
use inkshade_core::mesh::Mesh;
use inkshade_core::{PrepareOptions, prepare, procedural};
use rayon::prelude::*;

/// Image size in pixels (square).
const SIZE: u32 = 512;
/// Diffuse thresholds: three diffuse bands.
const THRESHOLDS: [f32; 2] = [0.1, 0.55];

/// A shading setup: highlight model and threshold (the light is the CLI's default, fixed to
/// the camera).
#[derive(Clone, Copy, Debug)]
struct Shade {
    highlight: (SpecularModel, f32),
}

/// The band of a point with unit normal `n` and unit view vector `v`, as the shader decides.
fn band_of(s: &Shade, light: Vec3, n: Vec3, v: Vec3) -> usize {
    let d = light.dot(n);
    let (model, t) = s.highlight;
    let h = specular_dot(model, n, light, v);
    if h >= t && (model == SpecularModel::Paper || d > 0.0) {
        return THRESHOLDS.len() + 1;
    }
    THRESHOLDS.iter().filter(|&&t| d >= t).count()
}

/// Pixels per band of the per-pixel reference.
fn reference_counts(mesh: &Mesh, bvh: &Bvh, cam: &Camera, s: &Shade) -> Vec<f64> {
    let normals = mesh.normals.as_ref().expect("prepared meshes have normals");
    let light = cam.light_world(&ShadingParams::default());
    let inv = cam.view_proj().inverse();
    let (w, h) = (cam.viewport.x, cam.viewport.y);
    let bands = THRESHOLDS.len() + 2;
    (0..w * h)
        .into_par_iter()
        .fold(
            || vec![0.0f64; bands],
            |mut acc, k| {
                let (x, y) = ((k % w) as f32 + 0.5, (k / w) as f32 + 0.5);
                let ndc_x = 2.0 * x / w as f32 - 1.0;
                let ndc_y = 1.0 - 2.0 * y / h as f32;
                let unproject = |z: f32| {
                    let q = inv * glam::Vec4::new(ndc_x, ndc_y, z, 1.0);
                    q.xyz() / q.w
                };
                let (near, far) = (unproject(0.0), unproject(1.0));
                let dir = far - near;
                let mut best: Option<(f32, u32, bool)> = None;
                bvh.for_each_hit(near, dir, 0.0, 1.0, &[], |hit| {
                    if best.is_none_or(|b| hit.t < b.0) {
                        best = Some((hit.t, hit.triangle, hit.against));
                    }
                    true
                });
                // A ray from the eye meets a front face against its normal.
                let Some((t, tri, true)) = best else {
                    return acc;
                };
                let Some(&[i, j, l]) = mesh.indices.get(tri as usize) else {
                    return acc;
                };
                let (a, b, c) = (
                    mesh.positions[i as usize],
                    mesh.positions[j as usize],
                    mesh.positions[l as usize],
                );
                let p = near + dir * t;
                // Barycentric coordinates of the hit (3D, so perspective-correct).
                let nrm = (b - a).cross(c - a);
                let area2 = nrm.length_squared();
                let wa = (b - p).cross(c - p).dot(nrm) / area2;
                let wb = (c - p).cross(a - p).dot(nrm) / area2;
                let wc = 1.0 - wa - wb;
                let n = (normals[i as usize] * wa
                    + normals[j as usize] * wb
                    + normals[l as usize] * wc)
                    .normalize_or(Vec3::Z);
                let v = cam.view_dir_at(p);
                acc[band_of(s, light, n, v)] += 1.0;
                acc
            },
        )
        .reduce(
            || vec![0.0f64; bands],
            |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect(),
        )
}

/// Area and perimeter (pixels) per band of the polygons with `field`.
fn polygon_areas(
    mesh: &Mesh,
    bvh: &Bvh,
    cam: &Camera,
    field: BandField<'_>,
) -> (Vec<f64>, Vec<f64>) {
    let spec = BandSpec {
        field,
        thresholds: &THRESHOLDS,
    };
    let project = |q: Vec3| {
        let s = cam.project(q);
        (s.z >= 0.0 && s.z <= 1.0 && s.is_finite()).then_some(s)
    };
    let groups: Vec<BandGroup> = band_polygons(
        mesh,
        bvh,
        &spec,
        project,
        &viewpoint(cam),
        &BandOptions::default(),
    )
    .expect("band polygons");
    let mut area = vec![0.0; spec.band_count()];
    let mut perimeter = vec![0.0; spec.band_count()];
    for g in &groups {
        let k = g.band as usize;
        area[k] += g.area().abs();
        for r in &g.rings {
            assert!(r.len() >= 3, "a ring of {} points", r.len());
            let n = r.len();
            perimeter[k] += (0..n)
                .map(|i| f64::from(r[i].distance(r[(i + 1) % n])))
                .sum::<f64>();
        }
    }
    (area, perimeter)
}

/// The per-vertex scalars the linear mode clips (as `--evaluate vertex` lights the vertices).
fn vertex_scalars(mesh: &Mesh, cam: &Camera, s: &Shade) -> (Vec<f32>, Vec<f32>) {
    let normals = mesh.normals.as_ref().expect("normals");
    let light = cam.light_world(&ShadingParams::default());
    let d = normals.iter().map(|n| light.dot(*n)).collect();
    let h = mesh
        .positions
        .iter()
        .zip(normals)
        .map(|(p, n)| specular_dot(s.highlight.0, *n, light, cam.view_dir_at(*p)))
        .collect();
    (d, h)
}

/// Compares every band of `mesh` in each view and shading with the reference; asserts the
/// per-pixel polygons within `rel` of the count plus `per` times the band's perimeter, and
/// that the same bound rejects the linear mode (per-vertex scalars) somewhere, so the
/// comparison can tell the two apart.
fn compare(name: &str, mesh: &Mesh, views: &[CameraParams], shades: &[Shade], rel: f64, per: f64) {
    let bvh = Bvh::build(mesh);
    let normals = mesh.normals.as_ref().expect("normals");
    let (c, r) = mesh.bounding_sphere().expect("triangles");
    let (mut worst, mut worst_bound, mut linear_worst) = (0.0f64, 0.0f64, 0.0f64);
    for cp in views {
        let cam = Camera::frame_sphere(c, r, cp, SIZE, SIZE);
        for s in shades {
            let reference = reference_counts(mesh, &bvh, &cam, s);
            let (exact, perim) = polygon_areas(
                mesh,
                &bvh,
                &cam,
                BandField::Pixel {
                    normals,
                    light: cam.light_world(&ShadingParams::default()),
                    highlight: Some(s.highlight),
                },
            );
            let (d, h) = vertex_scalars(mesh, &cam, s);
            let (linear, _) = polygon_areas(
                mesh,
                &bvh,
                &cam,
                BandField::Vertex {
                    diffuse: &d,
                    highlight: Some((&h, s.highlight.1)),
                },
            );
            for k in 0..reference.len() {
                let px = reference[k];
                let off = |a: f64| 100.0 * (a - px) / px.max(1.0);
                eprintln!(
                    "{name} yaw {} pitch {} {:?}: band {k}: reference {px} px, per-pixel \
                     {:.0} px² ({:+.2}%), linear {:.0} px² ({:+.2}%), perimeter {:.0} px",
                    cp.yaw_deg,
                    cp.pitch_deg,
                    s.highlight.0,
                    exact[k],
                    off(exact[k]),
                    linear[k],
                    off(linear[k]),
                    perim[k]
                );
                assert!(px > 300.0, "{name}: band {k} has only {px} pixels");
                let bound = rel * px + per * perim[k];
                assert!(
                    (exact[k] - px).abs() <= bound,
                    "{name} yaw {} {:?}: band {k}: per-pixel polygons {:.1} px², reference \
                     {px} px (bound {bound:.1})",
                    cp.yaw_deg,
                    s.highlight.0,
                    exact[k]
                );
                worst = worst.max((exact[k] - px).abs() / px);
                worst_bound = worst_bound.max((exact[k] - px).abs() / bound);
                linear_worst = linear_worst.max((linear[k] - px).abs() / bound);
            }
        }
    }
    eprintln!(
        "{name}: largest per-pixel difference {:.2}% ({worst_bound:.2} of the bound); linear \
         mode: up to {linear_worst:.1} times the bound",
        100.0 * worst
    );
    assert!(
        linear_worst > 1.0,
        "{name}: the linear mode passes the bound too ({linear_worst:.2}): the test cannot tell"
    );
}

const SHADES: [Shade; 2] = [
    Shade {
        highlight: (SpecularModel::Phong, 0.9),
    },
    Shade {
        highlight: (SpecularModel::Blinn, 0.97),
    },
];

fn views() -> [CameraParams; 2] {
    [
        {
            let mut o = CameraParams::default();
            o.yaw_deg = 25.0;
            o.pitch_deg = 15.0;
            o
        },
        {
            let mut o = CameraParams::default();
            o.yaw_deg = -110.0;
            o.pitch_deg = -20.0;
            o
        },
    ]
}

#[test]
fn per_pixel_bands_match_the_reference_on_a_coarse_sphere() {
    // Coarse on purpose: the per-vertex interpolation is visibly off on it.
    let mesh = prepare(procedural::uv_sphere(16, 32), &PrepareOptions::default())
        .expect("prepare")
        .mesh;
    compare("sphere", &mesh, &views(), &SHADES, 0.002, 0.015);
}

#[test]
fn per_pixel_bands_match_the_reference_on_the_bunny() {
    let Some(path) = inkshade_testkit::model("stanford-bunny.obj") else {
        return;
    };
    let mesh = inkshade_core::load(&path).expect("load the bunny").mesh;
    let mesh = prepare(mesh, &PrepareOptions::default())
        .expect("prepare")
        .mesh;
    compare("bunny", &mesh, &views(), &SHADES, 0.002, 0.015);
}
