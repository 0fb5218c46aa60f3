//! Property tests: `prepare` and `Topology::build` never panic on random small meshes (duplicate
//! positions, NaN, indices out of range, bad normals), and what `prepare` returns is consistent.

use glam::Vec3;
use inkshade_core::topology::HoleCaps;
use inkshade_core::{Camera, CameraParams, Material, Mesh, PrepareOptions, Topology, prepare};
use proptest::prelude::*;

fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => prop::sample::select(vec![-1.0f32, 0.0, 0.5, 1.0, 1.0 + 1e-7]),
        3 => -2.0f32..2.0,
        1 => prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30]),
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn mesh() -> impl Strategy<Value = Mesh> {
    (0usize..14)
        .prop_flat_map(|n| {
            let tri = prop::array::uniform3(0u32..(n as u32 + 2));
            (
                prop::collection::vec(vec3(), n),
                prop::collection::vec((tri, 0u32..2), 0..24),
                prop::option::of(prop::collection::vec(vec3(), n)),
            )
        })
        .prop_map(|(positions, tris, normals)| Mesh {
            positions,
            normals,
            indices: tris.iter().map(|t| t.0).collect(),
            material_ids: tris.iter().map(|t| t.1).collect(),
            materials: vec![Material::default(), Material::default()],
            ..Mesh::default()
        })
}

fn options() -> impl Strategy<Value = PrepareOptions> {
    (
        prop::sample::select(vec![0.0f32, 1e-6, 1e-3, 0.5, -1.0, f32::NAN]),
        prop::sample::select(vec![0.0f32, 30.0, 60.0, 180.0, -5.0, f32::NAN]),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(w, c, f, g)| {
            let mut o = PrepareOptions::default();
            o.weld_tolerance = w;
            o.crease_angle_deg = c;
            o.fix_orientation = f;
            o.generate_normals = g;
            o
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn build_never_panics(m in mesh(), tol in prop::sample::select(vec![0.0f32, 1e-6, 0.5])) {
        let t = Topology::build(&m, tol);
        prop_assert_eq!(t.face_edges.len(), m.indices.len());
        prop_assert_eq!(t.weld.len(), m.positions.len());
        for &[a, b] in &t.edges {
            prop_assert!(a <= b && (b as usize) < t.welded_positions.len());
        }
    }

    #[test]
    fn hole_patches_never_panic_and_stay_in_the_image(
        m in mesh(),
        opts in options(),
        yaw in -400.0f32..400.0,
        pitch in -100.0f32..100.0,
        ortho in any::<bool>(),
    ) {
        let Ok(p) = prepare(m, &opts) else { return Ok(()); };
        let Ok(caps) = HoleCaps::build(&p) else { return Ok(()); };
        prop_assert!(caps.hole_count() > 0 && caps.triangle_count() >= caps.hole_count());
        let Some(b) = p.mesh.bounds() else { return Ok(()); };
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = yaw;
            o.pitch_deg = pitch;
            o.ortho = ortho;
            o
        };
        let cam = Camera::frame(b, &params, 64, 48);
        for r in caps.facing_rects(&cam) {
            prop_assert!(r[0] < r[2] && r[1] < r[3] && r[2] <= 64 && r[3] <= 48, "{:?}", r);
        }
    }

    #[test]
    fn holed_spheres_are_patched_from_any_side(
        cut in -0.9f32..0.95,
        yaw in -400.0f32..400.0,
        pitch in -100.0f32..100.0,
        distance in prop::option::of(0.01f32..10.0),
        ortho in any::<bool>(),
    ) {
        // A UV sphere (poles on ±Z) without the triangles above z = cut: one flat hole.
        let mut m = inkshade_core::procedural::uv_sphere(12, 24);
        let keep: Vec<bool> = m
            .indices
            .iter()
            .map(|t| t.iter().map(|&i| m.positions[i as usize].z).sum::<f32>() / 3.0 <= cut)
            .collect();
        let mut k = keep.iter();
        m.indices.retain(|_| *k.next().unwrap());
        let mut k = keep.iter();
        if m.material_ids.len() == keep.len() {
            m.material_ids.retain(|_| *k.next().unwrap());
        }
        let p = prepare(m, &PrepareOptions::default()).expect("prepare");
        let caps = HoleCaps::build(&p).expect("one flat hole is patched");
        prop_assert_eq!(caps.hole_count(), 1);
        let b = p.mesh.bounds().expect("bounds");
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = yaw;
            o.pitch_deg = pitch;
            o.ortho = ortho;
            o.distance = distance;
            o
        };
        let cam = Camera::frame(b, &params, 64, 48);
        for r in caps.facing_rects(&cam) {
            prop_assert!(r[0] < r[2] && r[1] < r[3] && r[2] <= 64 && r[3] <= 48, "{:?}", r);
        }
    }

    #[test]
    fn prepare_never_panics_and_is_consistent(m in mesh(), opts in options()) {
        let input = m.indices.len();
        let had_normals = m.normals.is_some();
        let Ok(p) = prepare(m, &opts) else { return Ok(()); };
        let (mesh, t, r) = (&p.mesh, &p.topology, &p.report);
        prop_assert!(mesh.validate().is_ok(), "{:?}", mesh.validate());
        prop_assert!(!mesh.indices.is_empty());
        prop_assert_eq!(r.input_triangles, input);
        prop_assert_eq!(r.dropped_invalid + r.dropped_degenerate + r.dropped_duplicate + mesh.indices.len(), input);

        // CSR shape.
        prop_assert_eq!(t.weld.len(), mesh.positions.len());
        prop_assert_eq!(t.edge_face_start.len(), t.edges.len() + 1);
        prop_assert_eq!(t.edge_face_start[0], 0);
        prop_assert_eq!(t.edge_face_start[t.edges.len()] as usize, t.edge_faces.len());
        prop_assert!(t.edge_face_start.windows(2).all(|w| w[0] < w[1]));
        prop_assert_eq!(t.edge_faces.len(), 3 * mesh.indices.len());
        prop_assert!(t.edges.windows(2).all(|w| w[0] < w[1]));
        prop_assert_eq!(t.face_component.len(), mesh.indices.len());

        // Each edge's faces contain both its vertices.
        for (e, &[a, b]) in t.edges.iter().enumerate() {
            prop_assert!(a < b && (b as usize) < t.welded_positions.len());
            for &f in t.faces_of(e) {
                let wt = mesh.indices[f as usize].map(|i| t.weld[i as usize]);
                prop_assert!(wt.contains(&a) && wt.contains(&b));
            }
        }
        // Every face's edges exist and list the face.
        for (f, tri) in mesh.indices.iter().enumerate() {
            let wt = tri.map(|i| t.weld[i as usize]);
            prop_assert!(wt[0] != wt[1] && wt[1] != wt[2] && wt[2] != wt[0]);
            prop_assert!((wt.iter().max().copied().unwrap_or(0) as usize) < r.welded_vertices);
            for k in 0..3 {
                let (a, b) = (wt[k], wt[(k + 1) % 3]);
                let e = t.face_edges[f][k] as usize;
                prop_assert_eq!(t.edges[e], [a.min(b), a.max(b)]);
                prop_assert!(t.faces_of(e).contains(&(f as u32)));
            }
            prop_assert!((t.face_normals[f].length() - 1.0).abs() < 1e-4);
            prop_assert!((t.face_component[f] as usize) < t.component_count);
        }
        prop_assert_eq!(r.edges, t.edges.len());
        prop_assert_eq!(r.boundary_edges, t.boundary_edge_count());
        prop_assert_eq!(r.non_manifold_edges, t.non_manifold_edge_count());

        // Consistent winding: the two faces of a manifold edge traverse it in opposite directions.
        if opts.fix_orientation && r.non_orientable_components == 0 {
            for (e, &[a, b]) in t.edges.iter().enumerate() {
                let faces = t.faces_of(e);
                if faces.len() != 2 {
                    continue;
                }
                let dir = |f: u32| {
                    let wt = mesh.indices[f as usize].map(|i| t.weld[i as usize]);
                    (0..3).any(|k| wt[k] == a && wt[(k + 1) % 3] == b)
                };
                prop_assert!(dir(faces[0]) != dir(faces[1]), "edge {e} wound the same way twice");
            }
        }

        if let Some(normals) = &mesh.normals {
            prop_assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
        } else {
            prop_assert!(!had_normals && !opts.generate_normals);
        }
    }
}

/// `PrepareReport::is_closed` holds for watertight built-ins (also when their faces arrive
/// unwelded), and not for an open mesh, a non-manifold one, or without the orientation pass.
#[test]
fn closed_meshes_are_reported_closed() {
    use inkshade_core::procedural;
    let opts = PrepareOptions::default();
    for mesh in [
        procedural::uv_sphere(8, 16),
        procedural::torus(1.0, 0.3, 12, 8),
        procedural::cube_unwelded(),
        procedural::torus_knot(2, 3, 48, 6),
    ] {
        let p = prepare(mesh, &opts).expect("prepare");
        assert!(p.report.is_closed(), "{}", p.report);
    }
    // A cube with one face removed is open.
    let mut open = procedural::cube();
    open.indices.truncate(open.indices.len() - 2);
    open.material_ids.truncate(open.indices.len());
    let p = prepare(open, &opts).expect("prepare");
    assert!(p.report.boundary_edges > 0 && !p.report.is_closed());
    // Without the orientation pass, nothing says the faces point outward.
    let unoriented = {
        let mut o = PrepareOptions::default();
        o.fix_orientation = false;
        o
    };
    let p = prepare(procedural::uv_sphere(8, 16), &unoriented).expect("prepare");
    assert!(!p.report.is_closed());
    // A fin: a third triangle on one edge of a closed cube makes it non-manifold.
    let mut fin = procedural::cube();
    let [a, b, _] = fin.indices[0];
    let tip = fin.positions.len() as u32;
    fin.positions.push(Vec3::new(3.0, 3.0, 3.0));
    fin.indices.push([a, b, tip]);
    fin.material_ids.push(0);
    let p = prepare(fin, &opts).expect("prepare");
    assert!(p.report.non_manifold_edges > 0 && !p.report.is_closed());
}
