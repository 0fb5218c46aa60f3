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

/// Every curve point of the strokes of kind `kind`.
fn points_of(set: &StrokeSet, topo: &Topology, kind: LineKinds) -> Vec<Vec3> {
    let mut out = Vec::new();
    for (s, r) in set.strokes.iter().enumerate() {
        if r.kind == kind {
            out.extend(
                set.points(s)
                    .iter()
                    .map(|&v| set.position(v, &topo.welded_positions).expect("point")),
            );
        }
    }
    out
}

#[test]
fn rounded_box_has_ridges_on_its_fillets_only() {
    let (h, r) = (1.0f32, 0.25f32);
    let mesh = shapes::rounded_box(h, r, 40);
    assert!(mesh.indices.len() >= 19_000);
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 30.0, 20.0, 512);
    let set = strokes(
        &mesh,
        &topo,
        &cam,
        &only(&[LineKinds::RIDGE, LineKinds::VALLEY]),
    );
    let ridge = points_of(&set, &topo, LineKinds::RIDGE);
    assert!(!ridge.is_empty());
    assert!(
        points_of(&set, &topo, LineKinds::VALLEY).is_empty(),
        "a convex box has no valleys"
    );
    let inner = h - r;
    // Cell size on the flat part, as a margin.
    let cell = inner / (0.6 * 20.0);
    for p in &ridge {
        let out = p
            .to_array()
            .iter()
            .filter(|c| c.abs() > inner - cell)
            .count();
        assert!(out >= 2, "ridge point {p} on a flat face");
    }
    // Each of the 12 fillets carries ridge points all along its length (10 bins).
    for axis in 0..3 {
        for (sa, sb) in [(1.0f32, 1.0f32), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut bins = [false; 10];
            for p in &ridge {
                let c = p.to_array();
                if c[a] * sa > inner - cell && c[b] * sb > inner - cell && c[axis].abs() < inner {
                    let k = (((c[axis] + inner) / (2.0 * inner)) * 10.0) as usize;
                    bins[k.min(9)] = true;
                }
            }
            assert!(
                bins.iter().all(|&b| b),
                "fillet along axis {axis} ({sa}, {sb}): bins {bins:?}"
            );
        }
    }
}

#[test]
fn convex_shapes_have_no_suggestive_contours() {
    let sphere = Builtin::Sphere.build(Some(32));
    let ellipsoid = shapes::star_shaped(4, |d| Vec3::new(d.x * 1.0, d.y * 0.7, d.z * 0.5));
    for mesh in [sphere, ellipsoid] {
        let topo = Topology::build(&mesh, 1e-6);
        for k in 0..24 {
            let (yaw, pitch) = (k as f32 * 15.0 + 7.0, ((k * 37) % 160) as f32 - 80.0);
            let cam = camera(&mesh, yaw, pitch, 256);
            let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::SUGGESTIVE]));
            assert!(
                set.strokes.is_empty(),
                "yaw {yaw} pitch {pitch}: {} strokes",
                set.strokes.len()
            );
        }
    }
}

#[test]
fn height_field_valley_has_suggestive_contours_where_kr_vanishes() {
    // z = -A exp(-x² / 2σ²): a trough along y whose cross-section inflects at x = ±σ, where
    // the curvature across it, and so the radial curvature (the other principal curvature is
    // 0), changes sign. Turned so that the height is +Y.
    let (a, sigma) = (0.3f32, 0.25f32);
    let h = |x: f32| -a * (-x * x / (2.0 * sigma * sigma)).exp();
    let mut mesh = shapes::height_field(1.0, 200, |x, _| h(x));
    for p in &mut mesh.positions {
        *p = Vec3::new(p.x, p.z, -p.y);
    }
    let topo = Topology::build(&mesh, 1e-6);
    let mut checked = 0;
    for (yaw, pitch) in [(70.0f32, 35.0f32), (-65.0, 40.0), (80.0, 60.0)] {
        let cam = camera(&mesh, yaw, pitch, 384);
        let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::SUGGESTIVE]));
        let pts = points_of(&set, &topo, LineKinds::SUGGESTIVE);
        let mut here = 0;
        for p in pts {
            if p.x.abs() > 0.8 || p.z.abs() > 0.8 {
                continue; // one-sided estimates near the border
            }
            let q = Vec3::new(sigma * p.x.signum(), h(sigma), p.z);
            let d = cam
                .project(p)
                .truncate()
                .distance(cam.project(q).truncate());
            assert!(
                d <= 1.0,
                "yaw {yaw}: suggestive point {p} is {d} px from κr = 0"
            );
            here += 1;
        }
        assert!(here > 20, "yaw {yaw}: only {here} suggestive points");
        checked += here;
    }
    assert!(checked > 0);
}

#[test]
fn overlapping_spheres_meet_in_one_circle() {
    // Unit spheres at the origin and at `d`, the second turned so that the two tessellations
    // are not mirror images across the plane where they meet (a generic position).
    let d = Vec3::new(1.2, 0.013, 0.007);
    let turn = glam::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.3);
    let mut mesh = shapes::icosphere(4, 1.0);
    let other = shapes::icosphere(4, 1.0);
    let base = mesh.positions.len() as u32;
    mesh.positions
        .extend(other.positions.iter().map(|p| turn * *p + d));
    mesh.indices
        .extend(other.indices.iter().map(|t| t.map(|i| i + base)));
    mesh.material_ids.extend(other.material_ids);
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 20.0, 10.0, 256);
    let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::INTERSECTION]));
    assert_eq!(set.strokes.len(), 1, "one loop");
    assert!(set.strokes[0].closed);
    // The analytic circle: in the plane n·p = |d| / 2 (n = d / |d|), of radius
    // sqrt(1 - |d|² / 4), about 0.8.
    let (n, half) = (d.normalize(), d.length() / 2.0);
    let radius = (1.0 - half * half).sqrt();
    let pts = points_of(&set, &topo, LineKinds::INTERSECTION);
    assert!(pts.len() > 50);
    for p in pts {
        let along = p.dot(n);
        assert!((along - half).abs() < 0.005, "{p} off the plane");
        let rho = (p - n * along).length();
        assert!(
            (rho / radius - 1.0).abs() < 0.005,
            "{p}: radius {rho} vs {radius}"
        );
    }
}

#[test]
fn stacked_touching_boxes_give_no_intersections() {
    // Boxes standing on each other and side by side, offset so that no corners coincide:
    // every contact is coplanar, nothing crosses.
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..4 {
        for j in 0..3 {
            let lo = Vec3::new(0.3 * i as f32 + 0.17 * j as f32, j as f32, i as f32);
            let one = shapes::rounded_box(0.5, 0.0, 4);
            let base = positions.len() as u32;
            positions.extend(one.positions.iter().map(|p| *p + lo + Vec3::splat(0.5)));
            indices.extend(one.indices.iter().map(|t| t.map(|k| k + base)));
        }
    }
    let n = indices.len();
    let mesh = shapes::finish(positions, indices);
    assert!(n > 1000);
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 20.0, 10.0, 256);
    let mut lw = Linework::new();
    lw.extract_and_chain(&mesh, &topo, &cam, &only(&[LineKinds::INTERSECTION]))
        .expect("lines");
    assert_eq!(lw.stats().curve_segments, 0);
    assert!(lw.strokes().strokes.is_empty());
}

#[test]
fn degenerate_regions_give_no_lines() {
    // Zero-area faces, an isolated vertex and a non-manifold fan.
    let mut mesh = shapes::finish(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::new(5.0, 5.0, 5.0),
        ],
        vec![[0, 1, 3], [0, 1, 2], [1, 0, 4], [0, 1, 5], [0, 1, 0]],
    );
    mesh.material_ids = vec![0; mesh.indices.len()];
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 30.0, 20.0, 128);
    let set = strokes(
        &mesh,
        &topo,
        &cam,
        &only(&[
            LineKinds::SUGGESTIVE,
            LineKinds::RIDGE,
            LineKinds::VALLEY,
            LineKinds::INTERSECTION,
        ]),
    );
    assert!(set.strokes.is_empty());
    let set = strokes(&mesh, &topo, &cam, &only(&[LineKinds::CONTOUR]));
    for c in &set.curve_points {
        assert!(c.position.is_finite() && c.normal.is_finite() && c.lift.is_finite());
    }
}
