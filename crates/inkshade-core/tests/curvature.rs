//! Curvature estimation against closed forms: sphere, cylinder, torus (meshes of at least 20k
//! triangles), and degenerate input.

use glam::Vec3;
use inkshade_core::curvature::Curvature;
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural::torus;
use inkshade_core::topology::Topology;

mod shapes;
use shapes::{cylinder, icosphere};

fn curvature(mesh: &Mesh) -> (Topology, Curvature) {
    let topo = Topology::build(mesh, 1e-6);
    let c = Curvature::compute(mesh, &topo);
    (topo, c)
}

#[test]
fn sphere_curvatures_are_one_over_radius() {
    let r = 2.5;
    let mesh = icosphere(5, r);
    assert!(mesh.indices.len() >= 20_000);
    let (_, c) = curvature(&mesh);
    let mut worst = 0.0f32;
    for v in 0..c.len() {
        assert!(c.valid[v], "vertex {v} invalid on a closed sphere");
        for k in [c.k1[v], c.k2[v]] {
            worst = worst.max((k * r - 1.0).abs());
        }
        assert!(c.k1[v] >= c.k2[v]);
    }
    assert!(worst < 0.02, "worst relative error {worst}");
    let (lo, hi) = c.range().expect("range");
    assert!(lo > 0.98 / r && hi < 1.02 / r);
}

#[test]
fn cylinder_curvatures_and_axis_direction() {
    let r = 0.5;
    // 256 around, 48 along a height of 3: 24,576 triangles, near-square cells.
    let mesh = cylinder(r, 3.0, 256, 48);
    assert!(mesh.indices.len() >= 20_000);
    let (topo, c) = curvature(&mesh);
    let mut checked = 0;
    for v in 0..c.len() {
        let p = topo.welded_positions[v];
        // Skip the two boundary rings and their neighbours (one-sided fits).
        if p.z.abs() > 1.5 - 3.0 * 3.0 / 48.0 {
            continue;
        }
        assert!(c.valid[v]);
        assert!((c.k1[v] * r - 1.0).abs() < 0.02, "k1 {} at {p}", c.k1[v]);
        assert!(c.k2[v].abs() * r < 0.02, "k2 {} at {p}", c.k2[v]);
        let cos = c.dir2[v].dot(Vec3::Z).abs().min(1.0);
        assert!(cos.acos().to_degrees() < 3.0, "dir2 {} at {p}", c.dir2[v]);
        checked += 1;
    }
    assert!(checked > 5000);
}

#[test]
fn torus_curvatures_match_the_closed_form() {
    let (big, small) = (1.0f32, 0.35f32);
    // 256 segments around Z, 80 around the tube: 40,960 triangles.
    let mesh = torus(big, small, 256, 80);
    assert!(mesh.indices.len() >= 20_000);
    let (topo, c) = curvature(&mesh);
    // 100 sample vertices spread over the surface (a fixed stride through the welded ids).
    let n = c.len();
    let mut samples = 0;
    for k in 0..100 {
        let v = (k * 7919) % n;
        let p = topo.welded_positions[v];
        assert!(c.valid[v]);
        // Tube angle theta: the distance from the Z axis is R + r cos(theta).
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let cos_t = (rho - big) / small;
        let along_tube = 1.0 / small;
        let around_axis = cos_t / (big + small * cos_t);
        let (k1, k2) = (along_tube.max(around_axis), along_tube.min(around_axis));
        // Within 2% of the largest curvature.
        let tol = 0.02 * along_tube;
        assert!(
            (c.k1[v] - k1).abs() < tol && (c.k2[v] - k2).abs() < tol,
            "vertex {v} at {p}: ({}, {}) vs ({k1}, {k2})",
            c.k1[v],
            c.k2[v]
        );
        samples += 1;
    }
    assert_eq!(samples, 100);
}

#[test]
fn degenerate_regions_give_no_nan() {
    // A fan of zero-area faces, an isolated vertex, and three faces on one edge.
    let mut mesh = Mesh {
        positions: vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::new(5.0, 5.0, 5.0),
            Vec3::new(f32::NAN, 0.0, 0.0),
        ],
        indices: vec![
            [0, 1, 3], // collinear: zero area
            [0, 1, 2],
            [1, 0, 4],
            [0, 1, 5],
            [0, 1, 0], // repeated corner
            [7, 1, 2], // non-finite corner
        ],
        ..Mesh::default()
    };
    mesh.material_ids = vec![0; mesh.indices.len()];
    let (_, c) = curvature(&mesh);
    for v in 0..c.len() {
        assert!(c.k1[v].is_finite() && c.k2[v].is_finite());
        assert!(c.dir1[v].is_finite() && c.dir2[v].is_finite());
        assert!(c.dcurv[v].iter().all(|x| x.is_finite()));
    }
    // The vertices of the non-manifold edge 0-1 and the isolated vertex are not valid.
    assert!(!c.valid[0] && !c.valid[1]);
    assert!(!c.valid[6]);
    // An empty mesh is fine too.
    let (_, c) = curvature(&Mesh::default());
    assert!(c.is_empty() && c.range().is_none());
}
