//! Unit tests on small hand-built meshes with known answers.

use std::collections::BTreeMap;

use glam::Vec3;

use super::*;
use crate::mesh::{Material, Mesh};

fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        material_ids: vec![0; indices.len()],
        positions,
        indices,
        materials: vec![Material::default()],
        ..Mesh::default()
    }
}

/// A cube [-1, 1]^3 as 6 separate quads (24 vertices, 12 triangles), wound outward.
fn cube_quads() -> Mesh {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::AXES[axis] * sign;
            let (mut u, mut v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
            if sign < 0.0 {
                std::mem::swap(&mut u, &mut v);
            }
            let base = positions.len() as u32;
            for (i, j) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(n + u * i + v * j);
            }
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
        }
    }
    mesh(positions, indices)
}

/// Merges identical positions by linear search (an independent reference for welding).
fn merge_exact(m: &Mesh) -> Mesh {
    let mut positions: Vec<Vec3> = Vec::new();
    let map: Vec<u32> = m
        .positions
        .iter()
        .map(|p| match positions.iter().position(|q| q == p) {
            Some(i) => i as u32,
            None => {
                positions.push(*p);
                (positions.len() - 1) as u32
            }
        })
        .collect();
    let indices = m
        .indices
        .iter()
        .map(|t| t.map(|i| map[i as usize]))
        .collect();
    mesh(positions, indices)
}

/// A regular octahedron with unit vertices, wound outward.
fn octahedron() -> Mesh {
    let positions = vec![
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ];
    let mut indices = Vec::new();
    for (a, b) in [(0, 2), (2, 1), (1, 3), (3, 0)] {
        indices.push([a, b, 4]);
        indices.push([b, a, 5]);
    }
    mesh(positions, indices)
}

/// An icosahedron subdivided `level` times and projected on the unit sphere (shared vertices).
fn icosphere(level: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| Vec3::from(p).normalize())
    .collect();
    let mut indices: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut next = Vec::with_capacity(indices.len() * 4);
        for [a, b, c] in indices {
            let mut m = |x: u32, y: u32| {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    positions
                        .push(((positions[x as usize] + positions[y as usize]) * 0.5).normalize());
                    (positions.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        indices = next;
    }
    mesh(positions, indices)
}

/// Every triangle gets its own three vertices (like an STL file).
fn unweld(m: &Mesh) -> Mesh {
    let positions = m
        .indices
        .iter()
        .flatten()
        .map(|&i| m.positions[i as usize])
        .collect();
    let indices = (0..m.indices.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    mesh(positions, indices)
}

fn centroid(m: &Mesh, t: usize) -> Vec3 {
    m.indices[t]
        .iter()
        .map(|&i| m.positions[i as usize])
        .sum::<Vec3>()
        / 3.0
}

/// Adjacency as a map from an edge's two positions to its faces, independent of welded ids.
fn adjacency_by_position(m: &Mesh, topo: &Topology) -> BTreeMap<[[u32; 3]; 2], Vec<u32>> {
    let key = |w: u32| {
        topo.welded_positions[w as usize]
            .to_array()
            .map(f32::to_bits)
    };
    (0..topo.edges.len())
        .map(|e| {
            let [a, b] = topo.edges[e];
            let (ka, kb) = (key(a), key(b));
            let _ = m;
            ([ka.min(kb), ka.max(kb)], topo.faces_of(e).to_vec())
        })
        .collect()
}

/// Structural invariants every topology must satisfy.
fn check_topology(m: &Mesh, topo: &Topology) {
    assert_eq!(topo.weld.len(), m.positions.len());
    assert_eq!(topo.edge_face_start.len(), topo.edges.len() + 1);
    assert_eq!(topo.edge_face_start[0], 0);
    assert_eq!(
        *topo.edge_face_start.last().unwrap() as usize,
        topo.edge_faces.len()
    );
    assert_eq!(topo.edge_faces.len(), 3 * m.indices.len());
    assert_eq!(topo.face_edges.len(), m.indices.len());
    assert_eq!(topo.face_normals.len(), m.indices.len());
    assert_eq!(topo.face_component.len(), m.indices.len());
    for w in topo.edges.windows(2) {
        assert!(w[0] < w[1], "edges sorted and unique");
    }
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        assert!(a <= b);
        for &f in topo.faces_of(e) {
            let wt = m.indices[f as usize].map(|i| topo.weld[i as usize]);
            assert!(
                wt.contains(&a) && wt.contains(&b),
                "face {f} lacks edge {e}"
            );
        }
    }
    for (f, t) in m.indices.iter().enumerate() {
        let wt = t.map(|i| topo.weld[i as usize]);
        for k in 0..3 {
            let (a, b) = (wt[k], wt[(k + 1) % 3]);
            let e = topo.face_edges[f][k] as usize;
            assert_eq!(topo.edges[e], [a.min(b), a.max(b)]);
            assert!(topo.faces_of(e).contains(&(f as u32)));
        }
        assert!((topo.face_component[f] as usize) < topo.component_count);
    }
}

#[test]
fn cube_of_quads_welds_to_eight_vertices_and_matches_welded_cube() {
    let quads = cube_quads();
    assert_eq!(quads.positions.len(), 24);
    let p = prepare(quads.clone(), &PrepareOptions::default()).unwrap();
    let r = &p.report;
    assert_eq!(r.welded_vertices, 8);
    assert_eq!(r.edges, 18);
    assert_eq!(r.boundary_edges, 0);
    assert_eq!(r.non_manifold_edges, 0);
    assert_eq!(r.components, 1);
    assert_eq!(r.flipped_faces, 0);
    check_topology(&p.mesh, &p.topology);

    let welded = merge_exact(&quads);
    assert_eq!(welded.positions.len(), 8);
    let t_quads = Topology::build(&quads, 1e-6);
    let t_welded = Topology::build(&welded, 1e-6);
    check_topology(&quads, &t_quads);
    check_topology(&welded, &t_welded);
    assert_eq!(t_quads.edges.len(), 18);
    assert!(t_quads.edges.iter().flatten().all(|&w| w < 8));
    assert_eq!(
        adjacency_by_position(&quads, &t_quads),
        adjacency_by_position(&welded, &t_welded)
    );
    // Every edge of a closed cube has exactly two faces.
    assert!((0..18).all(|e| t_quads.faces_of(e).len() == 2));
}

#[test]
fn weld_ids_are_first_seen_and_unreferenced_vertices_come_last() {
    let mut m = cube_quads();
    m.positions.insert(0, Vec3::splat(5.0)); // unreferenced
    for t in &mut m.indices {
        *t = t.map(|i| i + 1);
    }
    let topo = Topology::build(&m, 1e-6);
    assert_eq!(
        topo.weld[0], 8,
        "the unreferenced vertex follows the 8 referenced ids"
    );
    let mut next = 0;
    for &w in &topo.weld[1..] {
        assert!(w <= next, "ids appear in first-seen order");
        if w == next {
            next += 1;
        }
    }
    assert_eq!(next, 8);
}

#[test]
fn weld_joins_points_within_tolerance_across_cell_borders_only() {
    // A unit-ish triangle pair; vertex 3 duplicates vertex 1 up to an offset.
    let tol_rel = 1e-4;
    for k in 0..50 {
        let base = Vec3::new(0.3 + k as f32 * 0.01237, 0.7, 0.1);
        let far = Vec3::new(2.0, 2.0, 2.0);
        let diag = (far - Vec3::ZERO).length();
        for (offset, welded) in [(0.3, true), (0.9, true), (1.5, false), (3.0, false)] {
            let d = Vec3::new(1.0, -0.5, 0.25).normalize() * offset * tol_rel * diag;
            let positions = vec![Vec3::ZERO, base, far, base + d, Vec3::new(0.0, 2.0, 0.0)];
            let m = mesh(positions, vec![[0, 1, 2], [3, 4, 2]]);
            let topo = Topology::build(&m, tol_rel);
            assert_eq!(
                topo.weld[1] == topo.weld[3],
                welded,
                "k {k} offset {offset}"
            );
        }
    }
}

#[test]
fn zero_tolerance_welds_identical_positions_only() {
    let m = cube_quads();
    let topo = Topology::build(&m, 0.0);
    assert_eq!(topo.welded_positions.len(), 8);
    let mut moved = m.clone();
    moved.positions[0].x += 1e-6;
    let topo = Topology::build(&moved, 0.0);
    assert_eq!(topo.welded_positions.len(), 9);
}

#[test]
fn one_flipped_face_of_a_closed_mesh_is_flipped_back() {
    for base in [octahedron(), merge_exact(&cube_quads()), icosphere(2)] {
        let mut m = base.clone();
        m.indices[3].swap(0, 1);
        let p = prepare(m, &PrepareOptions::default()).unwrap();
        assert_eq!(p.report.flipped_faces, 1);
        for (t, n) in p.topology.face_normals.iter().enumerate() {
            assert!(n.dot(centroid(&p.mesh, t)) > 0.0, "face {t} points inward");
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
        check_topology(&p.mesh, &p.topology);
    }
}

#[test]
fn inside_out_closed_mesh_is_turned_outward() {
    for base in [octahedron(), cube_quads(), icosphere(3)] {
        let mut m = base.clone();
        for t in &mut m.indices {
            t.swap(1, 2);
        }
        let nt = m.indices.len();
        let p = prepare(m, &PrepareOptions::default()).unwrap();
        assert_eq!(p.report.flipped_faces, nt);
        for (t, n) in p.topology.face_normals.iter().enumerate() {
            assert!(n.dot(centroid(&p.mesh, t)) > 0.0);
        }
        let again = prepare(p.mesh.clone(), &PrepareOptions::default()).unwrap();
        assert_eq!(
            again.report.flipped_faces, 0,
            "a fixed mesh needs no more flips"
        );
    }
}

#[test]
fn open_mesh_keeps_the_majority_orientation() {
    // A cube without its +z quad: open, so the majority (9 of 10 after one flip) decides.
    let mut m = cube_quads();
    m.indices
        .retain(|t| m.positions[t[0] as usize].z < 1.0 || m.positions[t[1] as usize].z < 1.0);
    m.material_ids.truncate(m.indices.len());
    assert_eq!(m.indices.len(), 10);
    m.indices[0].swap(1, 2);
    let p = prepare(m.clone(), &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.flipped_faces, 1);
    assert_eq!(p.report.boundary_edges, 4);
    // Now flip all but one: the majority is inward, and is kept.
    for t in &mut m.indices {
        t.swap(1, 2);
    }
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.flipped_faces, 1);
    for (t, n) in p.topology.face_normals.iter().enumerate() {
        assert!(n.dot(centroid(&p.mesh, t)) < 0.0);
    }
}

#[test]
fn fix_orientation_off_flips_nothing() {
    let mut m = octahedron();
    m.indices[0].swap(1, 2);
    let opts = PrepareOptions {
        fix_orientation: false,
        generate_normals: false,
        ..PrepareOptions::default()
    };
    let p = prepare(m.clone(), &opts).unwrap();
    assert_eq!(p.report.flipped_faces, 0);
    assert_eq!(p.mesh.indices, m.indices);
}

#[test]
fn non_manifold_fin_has_one_edge_with_three_faces() {
    let positions = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(0.5, 1.0, 0.0),
        Vec3::new(0.5, -1.0, 0.0),
        Vec3::new(0.5, 0.0, 1.0),
    ];
    let m = mesh(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.non_manifold_edges, 1);
    assert_eq!(p.report.boundary_edges, 6);
    assert_eq!(p.report.edges, 7);
    // The fin edge separates the three faces into their own components.
    assert_eq!(p.report.components, 3);
    let topo = &p.topology;
    let e = topo.edges.iter().position(|&e| e == [0, 1]).unwrap();
    assert_eq!(topo.faces_of(e), &[0, 1, 2]);
    check_topology(&p.mesh, topo);
}

/// A Möbius strip of `n` quads, split into triangles.
fn moebius(n: u32) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        let c = Vec3::new(a.cos(), a.sin(), 0.0) * 2.0;
        let d = Vec3::new(a.cos(), a.sin(), 0.0) * (a / 2.0).cos() + Vec3::Z * (a / 2.0).sin();
        positions.push(c + d * 0.5);
        positions.push(c - d * 0.5);
    }
    let mut indices = Vec::new();
    for i in 0..n {
        let (t0, b0) = (2 * i, 2 * i + 1);
        // The last quad joins the first with top and bottom swapped: the half twist.
        let (t1, b1) = if i + 1 == n {
            (1, 0)
        } else {
            (2 * i + 2, 2 * i + 3)
        };
        indices.push([t0, b0, b1]);
        indices.push([t0, b1, t1]);
    }
    mesh(positions, indices)
}

#[test]
fn moebius_strip_is_non_orientable_and_does_not_hang() {
    let m = moebius(24);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.non_orientable_components, 1);
    assert_eq!(p.report.components, 1);
    assert_eq!(p.report.boundary_edges, 48, "one boundary loop of 2n edges");
    assert_eq!(p.report.non_manifold_edges, 0);
    check_topology(&p.mesh, &p.topology);
    assert!(p.mesh.validate().is_ok());
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let mut m = octahedron();
    let n = m.positions.len() as u32;
    m.positions.push(Vec3::new(0.5, 0.0, 0.0)); // on the segment from vertex 0 (X) to origin
    m.positions.push(Vec3::ZERO);
    m.indices.push([0, 0, 2]); // repeated index
    m.indices.push([0, n, n + 1]); // collinear: zero area
    m.material_ids.extend([0, 0]);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_degenerate, 2);
    assert_eq!(p.mesh.indices.len(), 8);
    assert_eq!(
        p.report.welded_vertices, 6,
        "vertices of dropped triangles are not counted"
    );
    assert_eq!(p.report.unreferenced_vertices, 2);
    assert_eq!(p.report.boundary_edges, 0);
    check_topology(&p.mesh, &p.topology);
}

#[test]
fn welded_corners_make_a_triangle_degenerate_and_material_ids_stay_in_sync() {
    let mut m = octahedron();
    m.materials.push(Material {
        name: "second".into(),
        ..Material::default()
    });
    m.material_ids = (0..8).map(|t| t % 2).collect();
    let n = m.positions.len() as u32;
    m.positions.push(Vec3::X * (1.0 + 1e-8)); // welds with vertex 0
    m.indices.insert(2, [0, n, 4]);
    m.material_ids.insert(2, 1);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_degenerate, 1);
    assert_eq!(
        p.mesh.material_ids,
        (0..8).map(|t| t % 2).collect::<Vec<_>>()
    );
}

#[test]
fn duplicate_triangles_are_dropped_keeping_the_first() {
    // The octahedron with face 3 written again (rotated, one corner on a vertex of its own
    // that welds to the original), face 5 twice more, and face 6 reversed (a back face, kept).
    // Their edges get three or four faces: the copies are found on non-manifold edges.
    let mut m = octahedron();
    m.materials.push(Material {
        name: "second".into(),
        ..Material::default()
    });
    let n = m.positions.len() as u32;
    let t3 = m.indices[3];
    let t5 = m.indices[5];
    let t6 = m.indices[6];
    m.positions.push(m.positions[t3[0] as usize]);
    m.indices.push([t3[1], t3[2], n]);
    m.indices.push(t5);
    m.indices.push([t5[2], t5[0], t5[1]]);
    m.indices.push([t6[0], t6[2], t6[1]]);
    m.material_ids.extend([1, 1, 1, 1]);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_duplicate, 3, "{}", p.report);
    assert_eq!(p.report.dropped_degenerate, 0);
    assert_eq!(p.mesh.indices.len(), 9);
    assert_eq!(p.mesh.material_ids, vec![0, 0, 0, 0, 0, 0, 0, 0, 1]);
    assert_eq!(p.report.unreferenced_vertices, 1, "the copy's own vertex");
    assert_eq!(p.report.welded_vertices, 6);
    // The back face of face 6 makes its three edges non-manifold.
    assert_eq!(p.report.non_manifold_edges, 3);
    check_topology(&p.mesh, &p.topology);
    assert!(p.report.to_string().contains("3 duplicate dropped"));
}

#[test]
fn doubled_triangles_lose_their_copies_through_manifold_edges() {
    // Two separate triangles, each written twice (one copy rotated): every edge has exactly
    // two faces running it the same way, so the copies are found through the manifold pairs.
    let positions = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::Y,
        Vec3::new(3.0, 0.0, 0.0),
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(3.0, 1.0, 0.0),
    ];
    let m = mesh(positions, vec![[0, 1, 2], [3, 4, 5], [2, 0, 1], [3, 4, 5]]);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_duplicate, 2, "{}", p.report);
    assert_eq!(p.mesh.indices, vec![[0, 1, 2], [3, 4, 5]]);
    assert_eq!(p.report.boundary_edges, 6);
    assert_eq!(p.report.non_manifold_edges, 0);
    check_topology(&p.mesh, &p.topology);
}

#[test]
fn all_degenerate_mesh_is_an_error() {
    let m = mesh(
        vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        vec![[0, 1, 2], [0, 0, 1], [2, 1, 0]],
    );
    let err = prepare(m, &PrepareOptions::default()).unwrap_err();
    assert_eq!(err, MeshError::AllDegenerate { triangles: 3 });
    assert!(err.to_string().contains("degenerate"));
}

#[test]
fn empty_mesh_is_an_error() {
    let err = prepare(Mesh::default(), &PrepareOptions::default()).unwrap_err();
    assert_eq!(err, MeshError::Empty);
    let m = mesh(vec![Vec3::ZERO; 3], vec![]);
    assert_eq!(
        prepare(m, &PrepareOptions::default()).unwrap_err(),
        MeshError::Empty
    );
}

#[test]
fn non_finite_and_out_of_range_triangles_are_dropped() {
    let mut m = octahedron();
    let n = m.positions.len() as u32;
    m.positions.push(Vec3::new(f32::NAN, 0.0, 0.0));
    m.positions.push(Vec3::new(0.0, f32::INFINITY, 0.0));
    m.indices.push([0, 2, n]);
    m.indices.push([n + 1, 0, 2]);
    m.indices.push([0, 2, n + 7]);
    m.material_ids.extend([0, 0, 0]);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_invalid, 3);
    assert_eq!(p.report.input_triangles, 11);
    assert_eq!(p.mesh.indices.len(), 8);
    assert!(p.mesh.validate().is_ok(), "{:?}", p.mesh.validate());
    check_topology(&p.mesh, &p.topology);
}

#[test]
fn all_invalid_triangles_are_an_error_naming_the_cause() {
    let m = mesh(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, f32::NAN, 0.0)],
        vec![[0, 1, 2], [0, 1, 9]],
    );
    let err = prepare(m, &PrepareOptions::default()).unwrap_err();
    assert_eq!(
        err,
        MeshError::NonFinite {
            triangles: 2,
            triangle: 0,
            vertex: 2
        }
    );
    let m = mesh(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 3]]);
    let err = prepare(m, &PrepareOptions::default()).unwrap_err();
    assert_eq!(
        err,
        MeshError::IndexOutOfRange {
            triangles: 1,
            triangle: 0,
            index: 3,
            vertices: 3
        }
    );
    assert!(err.to_string().contains("vertex 3"));
}

#[test]
fn broken_attributes_and_materials_are_reported() {
    let mut m = octahedron();
    m.normals = Some(vec![Vec3::Z; 2]);
    assert!(matches!(
        prepare(m, &PrepareOptions::default()),
        Err(MeshError::AttributeCount {
            attribute: "normals",
            len: 2,
            vertices: 6
        })
    ));
    let mut m = octahedron();
    m.material_ids[5] = 3;
    assert!(matches!(
        prepare(m, &PrepareOptions::default()),
        Err(MeshError::MaterialOutOfRange {
            triangle: 5,
            id: 3,
            ..
        })
    ));
    let mut m = octahedron();
    m.material_ids.clear();
    m.materials.clear();
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert!(p.mesh.validate().is_ok());
}

/// Checks that generated normals of `p` are unit and that every corner's normal is its face's
/// normal (for flat, creased models).
fn assert_flat_normals(p: &Prepared) {
    let normals = p.mesh.normals.as_ref().unwrap();
    for (t, tri) in p.mesh.indices.iter().enumerate() {
        for &i in tri {
            let n = normals[i as usize];
            assert!((n.length() - 1.0).abs() < 1e-5);
            assert!(
                n.dot(p.topology.face_normals[t]) > 0.9999,
                "triangle {t} vertex {i}"
            );
        }
    }
}

#[test]
fn welded_cube_gets_three_normals_per_corner() {
    let m = merge_exact(&cube_quads());
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert!(p.report.normals_generated);
    assert_eq!(p.mesh.positions.len(), 24);
    assert_eq!(p.report.split_vertices, 16);
    assert_eq!(p.topology.weld.len(), 24);
    assert!(p.mesh.validate().is_ok());
    assert_flat_normals(&p);
    // Each corner position carries the three axis normals of its faces.
    for corner in 0..8u32 {
        let mut ns: Vec<Vec3> = (0..24)
            .filter(|&v| p.topology.weld[v] == corner)
            .map(|v| p.mesh.normals.as_ref().unwrap()[v])
            .collect();
        assert_eq!(ns.len(), 3);
        ns.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        assert!(ns[0].dot(ns[1]).abs() < 1e-5 && ns[1].dot(ns[2]).abs() < 1e-5);
    }
    check_topology(&p.mesh, &p.topology);
}

#[test]
fn cube_of_quads_gets_flat_normals_without_splits() {
    let p = prepare(cube_quads(), &PrepareOptions::default()).unwrap();
    assert_eq!(p.mesh.positions.len(), 24);
    assert_eq!(p.report.split_vertices, 0);
    assert_flat_normals(&p);
}

#[test]
fn crease_of_180_degrees_shades_a_cube_smooth() {
    let opts = PrepareOptions {
        crease_angle_deg: 180.0,
        ..PrepareOptions::default()
    };
    let p = prepare(cube_quads(), &opts).unwrap();
    assert_eq!(p.mesh.positions.len(), 24);
    for (v, n) in p.mesh.normals.as_ref().unwrap().iter().enumerate() {
        // Angle weights: each corner has 270 degrees of faces, split 90/90/90 between the three
        // sides, so the smooth normal is the diagonal.
        let diag = p.mesh.positions[v].normalize();
        assert!(n.dot(diag) > 0.9999, "vertex {v}: {n} vs {diag}");
    }
}

#[test]
fn fine_sphere_gets_smooth_radial_normals_welded_or_not() {
    let sphere = icosphere(4);
    for m in [sphere.clone(), unweld(&sphere)] {
        let p = prepare(m, &PrepareOptions::default()).unwrap();
        assert_eq!(p.report.split_vertices, 0);
        assert_eq!(p.report.welded_vertices, sphere.positions.len());
        assert_eq!(p.report.boundary_edges, 0);
        let normals = p.mesh.normals.as_ref().unwrap();
        let max_angle = p
            .mesh
            .positions
            .iter()
            .zip(normals)
            .map(|(q, n)| q.normalize().dot(*n).clamp(-1.0, 1.0).acos().to_degrees())
            .fold(0.0f32, f32::max);
        assert!(max_angle < 1.0, "max angle to radial {max_angle} degrees");
    }
}

#[test]
fn file_normals_are_kept_even_when_faces_flip() {
    let mut m = octahedron();
    m.indices[0].swap(1, 2);
    let file: Vec<Vec3> = m.positions.iter().map(|p| -*p).collect();
    m.normals = Some(file.clone());
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.flipped_faces, 1);
    assert!(!p.report.normals_generated);
    assert_eq!(p.mesh.normals.as_ref(), Some(&file));
}

#[test]
fn bad_file_normals_are_replaced_by_face_normals() {
    let mut m = octahedron();
    let mut file: Vec<Vec3> = m.positions.clone();
    file[4] = Vec3::new(f32::NAN, 0.0, 0.0);
    file[5] = Vec3::ZERO;
    m.normals = Some(file);
    let p = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.repaired_normals, 2);
    let normals = p.mesh.normals.unwrap();
    assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    assert!(normals[4].z > 0.5 && normals[5].z < -0.5);
}

#[test]
fn generate_normals_off_leaves_none() {
    let opts = PrepareOptions {
        generate_normals: false,
        ..PrepareOptions::default()
    };
    let p = prepare(octahedron(), &opts).unwrap();
    assert!(p.mesh.normals.is_none());
    assert!(!p.report.normals_generated);
}

#[test]
fn build_survives_invalid_meshes() {
    let m = Mesh {
        positions: vec![Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 0.0), Vec3::Y],
        indices: vec![[0, 1, 7], [0, 0, 2], [2, 1, 0]],
        ..Mesh::default()
    };
    let topo = Topology::build(&m, 1e-6);
    assert_eq!(topo.face_edges.len(), 3);
    for &[a, b] in &topo.edges {
        assert!(
            (a as usize) < topo.welded_positions.len()
                && (b as usize) < topo.welded_positions.len()
        );
    }
    assert_eq!(topo.face_normals[0], Vec3::ZERO);
}

#[test]
fn prepare_is_deterministic() {
    let mut m = unweld(&icosphere(3));
    for t in m.indices.iter_mut().step_by(7) {
        t.swap(0, 2);
    }
    let a = prepare(m.clone(), &PrepareOptions::default()).unwrap();
    let b = prepare(m, &PrepareOptions::default()).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.report, b.report);
    assert_eq!(a.topology.edges, b.topology.edges);
    assert_eq!(a.topology.weld, b.topology.weld);
    assert_eq!(a.topology.edge_faces, b.topology.edge_faces);
    assert_eq!(a.report.flipped_faces, a.mesh.indices.len().div_ceil(7));
}

#[test]
fn extreme_scales_give_the_same_topology_and_unit_normals() {
    for scale in [1e-25f32, 1e-12, 1e12, 1e25] {
        let mut m = merge_exact(&cube_quads());
        for p in &mut m.positions {
            *p = *p * scale + Vec3::splat(3.0 * scale);
        }
        m.indices[2].swap(0, 1);
        let p = prepare(m, &PrepareOptions::default()).unwrap();
        assert_eq!(p.report.welded_vertices, 8, "scale {scale}");
        assert_eq!(p.report.edges, 18);
        assert_eq!(p.report.flipped_faces, 1);
        assert_eq!(p.mesh.positions.len(), 24);
        assert_flat_normals(&p);
    }
}

#[test]
fn tiny_real_triangles_below_the_tolerance_are_not_collapsed() {
    // An octahedron with one face split around a tiny inner triangle whose edges are 3e-7
    // diagonals: below the default weld tolerance, but real geometry (as in scanned models).
    let mut m = octahedron();
    let [a, b, c] = m.indices[0];
    let centre = centroid(&m, 0);
    let diag = 2.0 * 3f32.sqrt();
    let e = 3e-7 * diag;
    let base = m.positions.len() as u32;
    let (pa, pb) = (m.positions[a as usize], m.positions[b as usize]);
    let (u, v) = (
        (pb - pa).normalize(),
        (pb - pa).normalize().cross(m.face_normal(0)),
    );
    // Offsets in directions that keep every new triangle well away from collinear.
    m.positions
        .extend([centre, centre + u * e, centre + (u * 0.3 + v * 0.9) * e]);
    let (x, y, z) = (base, base + 1, base + 2);
    m.indices[0] = [x, y, z];
    m.indices.extend([
        [a, b, y],
        [a, y, x],
        [b, c, z],
        [b, z, y],
        [c, a, x],
        [c, x, z],
    ]);
    m.material_ids = vec![0; m.indices.len()];
    let p = prepare(m.clone(), &PrepareOptions::default()).unwrap();
    assert_eq!(p.report.dropped_degenerate, 0);
    assert_eq!(p.report.welded_vertices, 9);
    assert_eq!(p.report.boundary_edges, 0, "no hole torn");
    // An explicit tolerance is capped the same way.
    let coarse = PrepareOptions {
        weld_tolerance: 1e-3,
        ..PrepareOptions::default()
    };
    assert_eq!(prepare(m, &coarse).unwrap().report.welded_vertices, 9);
}

/// A heightfield of `n` x `n` cells with random heights: creases of every angle, and unwelded
/// copies of some of its cells' vertices.
fn rough_grid(n: u32, seed: u64) -> Mesh {
    let mut state = seed;
    let mut unit = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            positions.push(Vec3::new(x as f32, y as f32, 2.0 * unit()));
        }
    }
    let mut indices = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let i = y * (n + 1) + x;
            let mut quad = [i, i + 1, i + n + 2, i + n + 1];
            // Every third cell has vertices of its own at the same positions.
            if (x + y) % 3 == 0 {
                for v in &mut quad {
                    positions.push(positions[*v as usize]);
                    *v = positions.len() as u32 - 1;
                }
            }
            indices.push([quad[0], quad[1], quad[2]]);
            indices.push([quad[0], quad[2], quad[3]]);
        }
    }
    mesh(positions, indices)
}

#[test]
fn generated_normals_match_the_per_corner_definition() {
    // The definition, corner by corner: the angle-weighted average of the faces around the
    // corner's welded vertex whose normals are within the crease angle of its own face.
    for (seed, crease) in [(1u64, 60.0f32), (2, 30.0), (3, 5.0), (4, 180.0)] {
        let m = rough_grid(12, seed);
        let opts = PrepareOptions {
            crease_angle_deg: crease,
            ..PrepareOptions::default()
        };
        let p = prepare(m, &opts).expect("prepares");
        let (mesh, topo) = (&p.mesh, &p.topology);
        let normals = mesh.normals.as_ref().expect("generated");
        let welded: Vec<[u32; 3]> = mesh
            .indices
            .iter()
            .map(|t| t.map(|i| topo.weld[i as usize]))
            .collect();
        let angle = |f: usize, w: u32| {
            let t = mesh.indices[f].map(|i| mesh.positions[i as usize]);
            let k = welded[f].iter().position(|&x| x == w).expect("a corner");
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            (b - a).angle_between(c - a)
        };
        let cos_crease = crease.to_radians().cos();
        for (f, t) in mesh.indices.iter().enumerate() {
            let own = topo.face_normals[f];
            for (k, &v) in t.iter().enumerate() {
                let w = welded[f][k];
                let mut sum = Vec3::ZERO;
                for (g, wg) in welded.iter().enumerate() {
                    let ng = topo.face_normals[g];
                    if wg.contains(&w) && (g == f || ng.dot(own) >= cos_crease) {
                        sum += ng * angle(g, w);
                    }
                }
                let want = sum.normalize();
                // Corners whose normals differ by less than about a degree share a vertex.
                assert!(
                    normals[v as usize].dot(want) > 0.9997,
                    "seed {seed}, crease {crease}: face {f} corner {k}: {} vs {want}",
                    normals[v as usize]
                );
            }
        }
        // Each render vertex's copies are at its position and differ in normal.
        assert_eq!(mesh.positions.len(), normals.len());
    }
}
