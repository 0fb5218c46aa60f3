//! The per-frame line pipeline (`Linework`): options that act on whole strokes.

use glam::Vec3;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::linework::Linework;
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural::uv_sphere;
use inkshade_core::style::LineStyle;
use inkshade_core::topology::Topology;

/// A unit sphere at the origin and a sphere of radius `small` at (3, 0, 0).
fn two_spheres(small: f32) -> Mesh {
    let mut mesh = uv_sphere(24, 48);
    let other = uv_sphere(24, 48);
    let base = mesh.positions.len() as u32;
    mesh.positions.extend(
        other
            .positions
            .iter()
            .map(|p| *p * small + Vec3::new(3.0, 0.0, 0.0)),
    );
    if let (Some(n), Some(m)) = (mesh.normals.as_mut(), other.normals.as_ref()) {
        n.extend(m.iter().copied());
    }
    mesh.indices
        .extend(other.indices.iter().map(|t| t.map(|i| i + base)));
    mesh.material_ids.extend(other.material_ids.iter().copied());
    mesh
}

#[test]
fn min_length_drops_only_short_strokes() {
    let small = 0.02;
    let mesh = two_spheres(small);
    let topo = Topology::build(&mesh, 1e-6);
    let bounds = mesh.bounds().expect("bounds");
    let params = {
        let mut o = CameraParams::default();
        o.ortho = true;
        o
    };
    let camera = Camera::frame(bounds, &params, 512, 512);
    // Orthographic from +Z: each sphere's silhouette is its equator, a closed loop of
    // circumference 2 pi r in pixels.
    let px_per_unit = camera.project(Vec3::X).x - camera.project(Vec3::ZERO).x;
    let small_loop = std::f32::consts::TAU * small * px_per_unit;
    let big_loop = std::f32::consts::TAU * px_per_unit;
    assert!(small_loop > 1.0 && small_loop * 4.0 < big_loop);

    let mut lw = Linework::new();
    let mut style = LineStyle::default();
    let all = lw
        .extract_and_chain(&mesh, &topo, &camera, &style)
        .expect("lines")
        .strokes
        .len();
    assert_eq!(all, 2, "one loop per sphere");

    // Between the two lengths: only the big loop stays, and its points are all on the unit
    // sphere.
    style.min_length_px = 0.5 * (small_loop + big_loop) * 0.5;
    let set = lw
        .extract_and_chain(&mesh, &topo, &camera, &style)
        .expect("lines");
    assert_eq!(set.strokes.len(), 1);
    for s in 0..set.strokes.len() {
        for &v in set.points(s) {
            let p = topo.welded_positions[v as usize];
            assert!(
                (p.length() - 1.0).abs() < 1e-3,
                "kept a point of the small sphere"
            );
        }
    }
    // Longer than both: nothing is left.
    style.min_length_px = big_loop * 1.1;
    let set = lw
        .extract_and_chain(&mesh, &topo, &camera, &style)
        .expect("lines");
    assert!(set.strokes.is_empty());
    // Just under the small loop's length keeps both (the length is measured, not guessed).
    style.min_length_px = small_loop * 0.9;
    let set = lw
        .extract_and_chain(&mesh, &topo, &camera, &style)
        .expect("lines");
    assert_eq!(set.strokes.len(), 2);
    // Bad values are refused by validation.
    style.min_length_px = -1.0;
    assert!(style.validate().is_err());
    style.min_length_px = f32::NAN;
    assert!(style.validate().is_err());
}
