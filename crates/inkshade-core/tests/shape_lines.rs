//! The face-crossing line families against analytic shapes: smooth contours, suggestive
//! contours, ridges and valleys, intersections.

use glam::{Vec2, Vec3};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::lines::{LineKinds, StrokeSet};
use inkshade_core::linework::{Linework, viewpoint};
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural::Builtin;
use inkshade_core::style::LineStyle;
use inkshade_core::topology::Topology;
use inkshade_core::visibility::{Pieces, Visibility, VisibilityOptions};

mod shapes;

fn camera(mesh: &Mesh, yaw: f32, pitch: f32, size: u32) -> Camera {
    let mut p = CameraParams::default();
    p.yaw_deg = yaw;
    p.pitch_deg = pitch;
    Camera::frame(mesh.bounds().expect("bounds"), &p, size, size)
}

/// The style that draws only `kinds`.
fn only(kinds: &[LineKinds]) -> LineStyle {
    let mut s = LineStyle::default();
    s.enabled = true;
    let on = |k| kinds.contains(&k);
    s.silhouette = on(LineKinds::SILHOUETTE);
    s.boundary = on(LineKinds::BOUNDARY);
    s.contour = on(LineKinds::CONTOUR);
    s.suggestive = on(LineKinds::SUGGESTIVE);
    s.ridge = on(LineKinds::RIDGE);
    s.valley = on(LineKinds::VALLEY);
    s.intersection = on(LineKinds::INTERSECTION);
    s
}

fn strokes(mesh: &Mesh, topo: &Topology, cam: &Camera, style: &LineStyle) -> StrokeSet {
    let mut lw = Linework::new();
    lw.extract_and_chain(mesh, topo, cam, style)
        .expect("lines")
        .clone()
}

/// All 3D points of all strokes.
fn points(set: &StrokeSet, topo: &Topology) -> Vec<Vec3> {
    set.vertices
        .iter()
        .map(|&v| set.position(v, &topo.welded_positions).expect("point"))
        .collect()
}

fn pieces(mesh: &Mesh, topo: &Topology, set: &StrokeSet, cam: &Camera) -> Pieces {
    let bvh = Bvh::build(mesh);
    let mut out = Pieces::default();
    Visibility::new()
        .split(
            &bvh,
            topo,
            set,
            &[],
            |p| cam.project_visible(p),
            &viewpoint(cam),
            &VisibilityOptions::default(),
            &mut out,
        )
        .expect("visibility");
    out
}

/// Distance from `p` to the polyline loop `poly`.
fn distance_to_loop(p: Vec2, poly: &[Vec2]) -> f32 {
    let mut best = f32::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
        best = best.min(p.distance(a + ab * t));
    }
    best
}

#[test]
fn sphere_contour_is_one_loop_on_the_analytic_outline() {
    for (n, yaw, pitch) in [
        (16u32, 37.0f32, 23.0f32),
        (32, -61.0, -12.0),
        (48, 101.0, 47.0),
    ] {
        let mesh = Builtin::Sphere.build(Some(n));
        let topo = Topology::build(&mesh, 1e-6);
        let cam = camera(&mesh, yaw, pitch, 512);
        let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::CONTOUR]));
        assert_eq!(set.strokes.len(), 1, "sphere:{n}: one stroke");
        assert!(set.strokes[0].closed, "sphere:{n}: closed");
        assert_eq!(set.strokes[0].kind, LineKinds::CONTOUR);
        // The analytic contour of the unit sphere seen from e: the circle p·e = 1.
        let e = cam.eye;
        let (c, rho) = (
            e / e.length_squared(),
            (1.0 - 1.0 / e.length_squared()).sqrt(),
        );
        let (u, w) = e.normalize().any_orthonormal_pair();
        let outline: Vec<Vec2> = (0..3600)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / 3600.0;
                cam.project(c + (u * a.cos() + w * a.sin()) * rho)
                    .truncate()
            })
            .collect();
        // Pixels per unit at the circle's depth.
        let scale = cam.pixels_per_unit() * e.length() / (e.length() - 1.0 / e.length());
        let sagitta = 1.0 - (std::f32::consts::PI / n as f32).cos();
        let tol = sagitta * scale + 0.5;
        let worst = points(&set, &topo)
            .iter()
            .map(|&p| distance_to_loop(cam.project(p).truncate(), &outline))
            .fold(0.0f32, f32::max);
        assert!(
            worst <= tol,
            "sphere:{n}: {worst} px off the outline (tolerance {tol})"
        );
    }
}

#[test]
fn sphere_contour_is_fully_visible_from_24_directions() {
    let mesh = Builtin::Sphere.build(Some(24));
    let topo = Topology::build(&mesh, 1e-6);
    for k in 0..24 {
        let (yaw, pitch) = (k as f32 * 15.0 + 7.0, ((k * 37) % 160) as f32 - 80.0);
        let cam = camera(&mesh, yaw, pitch, 512);
        let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::CONTOUR]));
        assert!(!set.strokes.is_empty());
        let p = pieces(&mesh, &topo, &set, &cam);
        assert!(!p.pieces.is_empty());
        let hidden = p.pieces.iter().filter(|q| q.qi > 0).count();
        assert_eq!(hidden, 0, "yaw {yaw} pitch {pitch}: {hidden} hidden pieces");
    }
}

#[test]
fn torus_inner_contour_is_split_by_the_front_of_the_tube() {
    let mesh = Builtin::Torus.build(Some(48));
    let topo = Topology::build(&mesh, 1e-6);
    // The torus lies in the XY plane; look from 30 degrees above it.
    let mut flat = mesh.clone();
    for p in &mut flat.positions {
        *p = Vec3::new(p.x, p.z, -p.y);
    }
    let topo_flat = Topology::build(&flat, 1e-6);
    let _ = topo;
    let cam = camera(&flat, 15.0, 30.0, 512);
    let set = strokes(&flat, &topo_flat, &cam, &only(&[LineKinds::CONTOUR]));
    let p = pieces(&flat, &topo_flat, &set, &cam);
    // Distance from the torus axis (now +Y) of a piece's middle point.
    let rho = |i: usize| {
        let pts = p.piece_points(i);
        let m = pts[pts.len() / 2];
        (m.x * m.x + m.z * m.z).sqrt()
    };
    let inner_hidden = (0..p.pieces.len())
        .filter(|&i| p.pieces[i].qi > 0 && rho(i) < 1.0)
        .count();
    let inner_visible = (0..p.pieces.len())
        .filter(|&i| p.pieces[i].qi == 0 && rho(i) < 1.0)
        .count();
    assert!(inner_hidden >= 1, "some of the inner contour is hidden");
    assert!(inner_visible >= 1, "some of the inner contour is visible");
    // The outer contour is visible all round.
    let outer_hidden = (0..p.pieces.len())
        .filter(|&i| p.pieces[i].qi > 0 && rho(i) > 1.2)
        .count();
    assert_eq!(outer_hidden, 0);
}
