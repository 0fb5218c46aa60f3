//! Analytic tests of line extraction, chaining and stroke geometry.

mod support;

use std::collections::{BTreeSet, HashSet};

use glam::{Vec2, Vec3};
use inkshade_core::lines::{
    Chainer, LineEdge, LineExtractor, LineKinds, LineOptions, LineTypes, LinesError, StrokeSet,
    Viewpoint, welded_vertex_normals,
};
use inkshade_core::mesh::{Material, Mesh};
use inkshade_core::procedural::{blob, cube, cube_unwelded, uv_sphere};
use inkshade_core::stroke::{
    ScreenPoint, ScreenStrokes, StrokeMesh, StrokeStyle, StrokeTessellator, StrokeVertex,
    project_strokes, stroke_outline, stroke_widths,
};
use inkshade_core::topology::Topology;
use proptest::prelude::*;
use support::{build_topology, grid, max_edge_length, mesh_from};

fn extract(mesh: &Mesh, topo: &Topology, view: Viewpoint, opts: &LineOptions) -> Vec<LineEdge> {
    let mut ex = LineExtractor::new();
    ex.extract(mesh, topo, &view, opts).unwrap().to_vec()
}

fn chain(lines: &[LineEdge], topo: &Topology) -> StrokeSet {
    let mut set = StrokeSet::default();
    Chainer::new().chain(lines, topo, &mut set).unwrap();
    set
}

fn sil_only() -> LineOptions {
    let mut o = LineOptions::default();
    o.types = {
        let mut o = LineTypes::none();
        o.silhouette = true;
        o
    };
    o
}

/// The welded endpoint positions of an edge.
fn ends(topo: &Topology, e: u32) -> [Vec3; 2] {
    topo.edges[e as usize].map(|v| topo.welded_positions[v as usize])
}

/// Checks the chaining invariants: every line edge is in exactly one stroke, and each stroke's
/// consecutive points are joined by the recorded edge.
fn check_chains(lines: &[LineEdge], topo: &Topology, set: &StrokeSet) {
    let mut seen = Vec::new();
    for s in 0..set.strokes.len() {
        let pts = set.points(s);
        let edges = set.segment_edges(s);
        let r = set.strokes[s];
        assert!(pts.len() >= 2, "stroke {s} has {} points", pts.len());
        assert_eq!(edges.len(), r.segment_count());
        for (k, &e) in edges.iter().enumerate() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            let [x, y] = topo.edges[e as usize];
            assert!(
                (a, b) == (x, y) || (a, b) == (y, x),
                "stroke {s} segment {k} is not edge {e}"
            );
            seen.push(e);
        }
    }
    seen.sort_unstable();
    let mut expected: Vec<u32> = lines.iter().map(|l| l.edge).collect();
    expected.sort_unstable();
    expected.dedup();
    assert_eq!(
        seen, expected,
        "each line edge must be in exactly one stroke"
    );
}

#[test]
fn sphere_ortho_silhouette_is_the_equator_in_one_loop() {
    let (stacks, slices) = (32, 48);
    let mesh = uv_sphere(stacks, slices);
    let topo = build_topology(&mesh);
    let tri = max_edge_length(&mesh);
    let lines = extract(
        &mesh,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z,
        },
        &LineOptions::default(),
    );
    assert!(!lines.is_empty());
    for l in &lines {
        assert_eq!(
            l.kinds,
            LineKinds::SILHOUETTE,
            "a closed sphere has only silhouettes"
        );
        for p in ends(&topo, l.edge) {
            assert!(p.z.abs() < tri, "silhouette point {p} is off the equator");
            assert!(
                (p.x * p.x + p.y * p.y - 1.0).abs() < tri,
                "point {p} is off the circle"
            );
        }
    }
    assert_eq!(
        lines.len(),
        slices as usize,
        "one edge per slice along the equator"
    );
    let set = chain(&lines, &topo);
    check_chains(&lines, &topo, &set);
    assert_eq!(set.strokes.len(), 1, "the silhouette is one loop");
    assert!(set.strokes[0].closed);
    assert_eq!(set.strokes[0].len, slices);
}

#[test]
fn sphere_perspective_silhouette_is_the_small_circle() {
    let mesh = uv_sphere(40, 80);
    let topo = build_topology(&mesh);
    let tri = max_edge_length(&mesh);
    for eye in [
        Vec3::new(0.0, 0.0, 4.0),
        Vec3::new(3.0, -2.0, 1.5),
        Vec3::new(-1.2, 0.7, -2.5),
    ] {
        let lines = extract(&mesh, &topo, Viewpoint::Perspective { eye }, &sil_only());
        assert!(!lines.is_empty());
        // On the unit sphere, n = p, and n·(eye - p) = 0 is the circle p·ê = 1/|eye|.
        let (dist, dir) = (eye.length(), eye.normalize());
        for l in &lines {
            for p in ends(&topo, l.edge) {
                let off = p.dot(dir) - 1.0 / dist;
                assert!(
                    off.abs() < tri,
                    "eye {eye}: point {p} is {off} off the contour plane"
                );
            }
        }
        let set = chain(&lines, &topo);
        check_chains(&lines, &topo, &set);
        assert_eq!(set.strokes.len(), 1, "eye {eye}: one loop");
        assert!(set.strokes[0].closed);
    }
}

/// Whether an edge of the cube is one of its 12 edges (endpoints differ in one coordinate).
fn is_cube_edge([a, b]: [Vec3; 2]) -> bool {
    (a - b).to_array().iter().filter(|c| c.abs() > 1e-6).count() == 1
}

fn edge_key([a, b]: [Vec3; 2]) -> [i32; 6] {
    let (a, b) = if a.to_array() < b.to_array() {
        (a, b)
    } else {
        (b, a)
    };
    let r = |v: Vec3| v.to_array().map(|c| (c * 1000.0).round() as i32);
    let (a, b) = (r(a), r(b));
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

#[test]
fn cube_along_its_diagonal_has_a_hexagon_silhouette() {
    let corner = Vec3::ONE;
    for (name, mesh) in [("welded", cube()), ("unwelded", cube_unwelded())] {
        let topo = build_topology(&mesh);
        let mut keys = Vec::new();
        for view in [
            Viewpoint::Perspective { eye: corner * 5.0 },
            Viewpoint::Orthographic { dir_to_eye: corner },
        ] {
            let lines = extract(&mesh, &topo, view, &sil_only());
            assert_eq!(lines.len(), 6, "{name} {view:?}: {lines:?}");
            let mut key = BTreeSet::new();
            for l in &lines {
                let e = ends(&topo, l.edge);
                assert!(
                    is_cube_edge(e),
                    "{name}: a quad diagonal {e:?} is a silhouette"
                );
                assert!(
                    e.iter()
                        .all(|p| (*p - corner).length() > 1e-3 && (*p + corner).length() > 1e-3),
                    "{name}: edge {e:?} touches a diagonal corner"
                );
                key.insert(edge_key(e));
            }
            let set = chain(&lines, &topo);
            check_chains(&lines, &topo, &set);
            assert_eq!(set.strokes.len(), 1, "{name}: one hexagon");
            assert!(set.strokes[0].closed);
            assert_eq!(set.strokes[0].len, 6);
            keys.push(key);
        }
        assert_eq!(keys[0], keys[1], "{name}: ortho and perspective agree");
    }
    // The welded and unwelded cubes have the same silhouette edges.
    let k = |mesh: Mesh| {
        let topo = build_topology(&mesh);
        extract(
            &mesh,
            &topo,
            Viewpoint::Perspective {
                eye: Vec3::new(4.0, 2.5, 3.0),
            },
            &sil_only(),
        )
        .iter()
        .map(|l| edge_key(ends(&topo, l.edge)))
        .collect::<BTreeSet<_>>()
    };
    let welded = k(cube());
    assert!(!welded.is_empty());
    assert_eq!(welded, k(cube_unwelded()));
}

#[test]
fn grazing_faces_count_as_back_so_one_contour_remains() {
    // Seen along +Z, the cube's four side faces are exactly edge-on (d = 0). Taken literally,
    // Eq. 6 would mark every side-face edge; the front/back rule gives exactly the top square.
    let mesh = cube();
    let topo = build_topology(&mesh);
    for view in [
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z,
        },
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z * 7.0,
        },
    ] {
        let lines = extract(&mesh, &topo, view, &sil_only());
        assert_eq!(lines.len(), 4, "{lines:?}");
        for l in &lines {
            let e = ends(&topo, l.edge);
            assert!(is_cube_edge(e));
            assert!(e.iter().all(|p| p.z == 1.0), "{e:?} is not a top edge");
        }
        let set = chain(&lines, &topo);
        assert_eq!(set.strokes.len(), 1);
        assert!(set.strokes[0].closed);
    }
}

#[test]
fn open_grid_boundary_is_one_closed_loop() {
    let n = 5;
    let mesh = grid(n);
    let topo = build_topology(&mesh);
    let lines = extract(
        &mesh,
        &topo,
        Viewpoint::Perspective {
            eye: Vec3::new(2.0, 2.0, 10.0),
        },
        &LineOptions::default(),
    );
    assert_eq!(lines.len(), 4 * n as usize);
    for l in &lines {
        assert_eq!(
            l.kinds,
            LineKinds::BOUNDARY,
            "a flat grid seen from above: {l:?}"
        );
        let [a, b] = ends(&topo, l.edge);
        let on_border = |p: Vec3| p.x == 0.0 || p.y == 0.0 || p.x == n as f32 || p.y == n as f32;
        assert!(on_border(a) && on_border(b));
    }
    let set = chain(&lines, &topo);
    check_chains(&lines, &topo, &set);
    assert_eq!(set.strokes.len(), 1);
    assert!(set.strokes[0].closed);
    assert_eq!(set.strokes[0].len, 4 * n);
    assert_eq!(set.strokes[0].kind, LineKinds::BOUNDARY);
}

#[test]
fn non_manifold_fin_is_classified() {
    // Two triangles of a flat sheet facing +Z plus a fin standing on their shared edge.
    let positions = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.5, 1.0, 0.0),
        Vec3::new(0.5, -1.0, 0.0),
        Vec3::new(0.5, 0.0, 1.0),
    ];
    let mesh = mesh_from(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let topo = build_topology(&mesh);
    let shared = topo.edges.iter().position(|&e| e == [0, 1]).unwrap() as u32;
    assert_eq!(topo.faces_of(shared as usize).len(), 3);
    let lines = extract(
        &mesh,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z,
        },
        &LineOptions::default(),
    );
    let fin = lines.iter().find(|l| l.edge == shared).unwrap();
    // The sheet faces the viewer, the fin is edge-on (back): a silhouette, and non-manifold.
    assert_eq!(fin.kinds, LineKinds::SILHOUETTE | LineKinds::BOUNDARY);
    // From below everything is back-facing: only the boundary type remains.
    let below = extract(
        &mesh,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: -Vec3::Z,
        },
        &LineOptions::default(),
    );
    let fin = below.iter().find(|l| l.edge == shared).unwrap();
    assert_eq!(fin.kinds, LineKinds::BOUNDARY);
    let set = chain(&lines, &topo);
    check_chains(&lines, &topo, &set);
}

#[test]
fn cube_creases_are_its_twelve_edges() {
    let opts = |angle| {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::none();
            o.crease = true;
            o
        };
        o.crease_angle_deg = angle;
        o
    };
    let view = Viewpoint::Perspective {
        eye: Vec3::new(3.0, 4.0, 5.0),
    };
    for mesh in [cube(), cube_unwelded()] {
        let topo = build_topology(&mesh);
        let lines = extract(&mesh, &topo, view, &opts(60.0));
        assert_eq!(lines.len(), 12);
        for l in &lines {
            assert_eq!(l.kinds, LineKinds::CREASE);
            assert!(is_cube_edge(ends(&topo, l.edge)), "a diagonal is a crease");
        }
        let set = chain(&lines, &topo);
        check_chains(&lines, &topo, &set);
        // Three creases meet at every corner, so every edge is its own stroke.
        assert_eq!(set.strokes.len(), 12);
        // 90° dihedral angles are not above 100°.
        assert!(extract(&mesh, &topo, view, &opts(100.0)).is_empty());
    }
    // With silhouettes on too, the silhouette edges carry both types.
    let mesh = cube();
    let topo = build_topology(&mesh);
    let mut o = opts(60.0);
    o.types.silhouette = true;
    let lines = extract(&mesh, &topo, view, &o);
    assert_eq!(lines.len(), 12);
    let both = lines
        .iter()
        .filter(|l| l.kinds == LineKinds::SILHOUETTE | LineKinds::CREASE)
        .count();
    assert_eq!(
        both, 6,
        "the generic-view cube silhouette is a hexagon of creases"
    );
}

#[test]
fn material_borders_between_two_materials() {
    let n = 4;
    let mut mesh = grid(n);
    // Left half (x < 2) material 0, right half material 1.
    mesh.materials.push(Material::default());
    for (t, tri) in mesh.indices.iter().enumerate() {
        let cx: f32 = tri
            .iter()
            .map(|&i| mesh.positions[i as usize].x)
            .sum::<f32>()
            / 3.0;
        mesh.material_ids[t] = u32::from(cx > 2.0);
    }
    let topo = build_topology(&mesh);
    let opts = {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::none();
            o.crease = true;
            o.material = true;
            o
        };
        o
    };
    let lines = extract(
        &mesh,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z,
        },
        &opts,
    );
    assert_eq!(lines.len(), n as usize);
    for l in &lines {
        assert_eq!(l.kinds, LineKinds::MATERIAL);
        let [a, b] = ends(&topo, l.edge);
        assert!(
            a.x == 2.0 && b.x == 2.0,
            "{a} {b} is not on the border x = 2"
        );
    }
    let set = chain(&lines, &topo);
    check_chains(&lines, &topo, &set);
    assert_eq!(set.strokes.len(), 1);
    assert!(!set.strokes[0].closed);
    assert_eq!(set.strokes[0].len, n + 1);
}

/// The documented rule, computed naively: front iff `d > 0`, back iff `d <= 0`, silhouette iff
/// the faces include both.
fn reference_silhouettes(mesh: &Mesh, topo: &Topology, view: &Viewpoint) -> Vec<u32> {
    let facing = |f: u32| {
        let n = topo.face_normals[f as usize];
        let p = mesh.positions[mesh.indices[f as usize][0] as usize];
        let d = match *view {
            Viewpoint::Perspective { eye } => n.dot(eye) - n.dot(p),
            Viewpoint::Orthographic { dir_to_eye } => n.dot(dir_to_eye),
        };
        d > 0.0
    };
    (0..topo.edges.len() as u32)
        .filter(|&e| {
            let f = topo.faces_of(e as usize);
            f.len() >= 2 && f.iter().any(|&f| facing(f)) && f.iter().any(|&f| !facing(f))
        })
        .collect()
}

#[test]
fn parallel_extraction_matches_the_naive_rule() {
    // Enough edges for several parallel chunks.
    let mesh = blob(160);
    let topo = build_topology(&mesh);
    assert!(topo.edges.len() > 3 * 32768);
    let mut ex = LineExtractor::new();
    let mut chainer = Chainer::new();
    let mut set = StrokeSet::default();
    for view in [
        Viewpoint::Perspective {
            eye: Vec3::new(2.5, 1.0, 1.8),
        },
        Viewpoint::Perspective {
            eye: Vec3::new(-0.3, -4.0, 0.2),
        },
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::new(0.2, 0.5, -1.0),
        },
    ] {
        let lines = ex
            .extract(&mesh, &topo, &view, &sil_only())
            .unwrap()
            .to_vec();
        let got: Vec<u32> = lines.iter().map(|l| l.edge).collect();
        assert_eq!(got, reference_silhouettes(&mesh, &topo, &view), "{view:?}");
        assert!(got.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
        chainer.chain(&lines, &topo, &mut set).unwrap();
        check_chains(&lines, &topo, &set);
        // Deterministic, and independent of the input order.
        let first = set.clone();
        chainer.chain(&lines, &topo, &mut set).unwrap();
        assert_eq!(set, first);
        let mut shuffled = lines.clone();
        shuffled.reverse();
        shuffled.rotate_left(lines.len() / 3);
        chainer.chain(&shuffled, &topo, &mut set).unwrap();
        assert_eq!(set, first, "chaining depends on the input order");
    }
}

#[test]
fn extractor_reuses_its_buffers_after_warm_up() {
    let mesh = blob(96);
    let topo = build_topology(&mesh);
    let mut ex = LineExtractor::new();
    let opts = {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::none();
            o.silhouette = true;
            o.boundary = true;
            o.crease = true;
            o
        };
        o.crease_angle_deg = 20.0;
        o
    };
    let views = [
        Viewpoint::Perspective {
            eye: Vec3::new(2.0, 2.0, 2.0),
        },
        Viewpoint::Perspective {
            eye: Vec3::new(-3.0, 0.5, 1.0),
        },
    ];
    // Warm up on both views (the output grows to the larger frame).
    for v in &views {
        ex.extract(&mesh, &topo, v, &opts).unwrap();
    }
    let mut reference = Vec::new();
    for v in &views {
        reference.push(ex.extract(&mesh, &topo, v, &opts).unwrap().to_vec());
    }
    let out = ex.extract(&mesh, &topo, &views[0], &opts).unwrap();
    let (ptr, len) = (out.as_ptr(), out.len());
    for i in 0..10 {
        let v = &views[i % 2];
        let out = ex.extract(&mesh, &topo, v, &opts).unwrap();
        assert_eq!(out, reference[i % 2].as_slice());
        assert_eq!(
            out.as_ptr(),
            ptr,
            "frame {i}: the output vector was reallocated"
        );
    }
    assert_eq!(
        ex.extract(&mesh, &topo, &views[0], &opts).unwrap().len(),
        len
    );
    assert!(!reference[0].is_empty() && reference[0] != reference[1]);
}

#[test]
fn mismatched_topology_is_an_error_not_a_panic() {
    let mesh = cube();
    let other = build_topology(&uv_sphere(8, 8));
    let mut ex = LineExtractor::new();
    let view = Viewpoint::Orthographic {
        dir_to_eye: Vec3::Z,
    };
    let err = ex
        .extract(&mesh, &other, &view, &LineOptions::default())
        .unwrap_err();
    assert!(matches!(err, LinesError::TopologyMismatch(_)), "{err}");
    assert!(err.to_string().contains("Topology::build"));
    let mut broken = build_topology(&mesh);
    broken.edge_faces[0] = 999;
    assert!(
        ex.extract(&mesh, &broken, &view, &LineOptions::default())
            .is_err()
    );
    // Chaining an edge id the topology does not have.
    let topo = build_topology(&mesh);
    let mut set = StrokeSet::default();
    let bad = [LineEdge {
        edge: 10_000,
        kinds: LineKinds::SILHOUETTE,
    }];
    assert!(matches!(
        Chainer::new().chain(&bad, &topo, &mut set),
        Err(LinesError::EdgeOutOfRange { edge: 10_000, .. })
    ));
    // An empty mesh extracts nothing.
    let empty = Mesh::default();
    let t = build_topology(&empty);
    assert!(
        ex.extract(&empty, &t, &view, &LineOptions::default())
            .unwrap()
            .is_empty()
    );
}

#[test]
fn widths_grow_with_darkness() {
    let style = StrokeStyle::default();
    let mut prev = f32::NEG_INFINITY;
    for i in 0..=100 {
        let w = style.width(i as f32 / 100.0);
        assert!(w >= prev, "width must not decrease with darkness");
        prev = w;
    }
    assert_eq!(style.width(0.0), style.width_min);
    assert_eq!(style.width(1.0), style.width_max);
    assert_eq!(style.width(f32::NAN), style.width_min);
    let constant = {
        let mut o = style;
        o.constant = true;
        o
    };
    assert_eq!(constant.width(0.0), constant.width(1.0));

    // Through the pipeline: sphere silhouette from +Z, light from +X, smooth darkness.
    let mesh = uv_sphere(24, 48);
    let topo = build_topology(&mesh);
    let lines = extract(
        &mesh,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::Z,
        },
        &LineOptions::default(),
    );
    let set = chain(&lines, &topo);
    let mut normals = Vec::new();
    welded_vertex_normals(&mesh, &topo, &mut normals);
    let light = Vec3::X;
    let mut widths = Vec::new();
    stroke_widths(
        &set,
        &normals,
        |n| 1.0 - light.dot(n).max(0.0),
        &style,
        &mut widths,
    );
    assert_eq!(widths.len(), set.vertices.len());
    // Sorting points by how lit they are must sort their widths the other way.
    let mut pairs: Vec<(f32, f32)> = set
        .vertices
        .iter()
        .zip(&widths)
        .map(|(&v, &w)| (light.dot(normals[v as usize]), w))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(pairs.windows(2).all(|p| p[1].1 <= p[0].1 + 1e-6));
    assert!(pairs.first().unwrap().1 > pairs.last().unwrap().1 + 1.0);
}

fn sp(x: f32, y: f32, width: f32) -> ScreenPoint {
    ScreenPoint {
        pos: Vec2::new(x, y),
        depth: 0.5,
        width,
        source: 0,
    }
}

/// Asserts the tessellation is finite, indexed in range and has no zero-area triangle.
fn check_mesh(m: &StrokeMesh) {
    assert_eq!(m.indices.len() % 3, 0);
    for v in &m.vertices {
        assert!(v.pos.is_finite() && v.depth.is_finite() && v.dist.is_finite());
        assert!(v.half_width > 0.0 && v.half_width.is_finite());
        assert!(v.dist.abs() <= v.half_width + 1.0 + 1e-3);
    }
    for t in m.indices.chunks_exact(3) {
        assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize].pos);
        let area = 0.5 * (b - a).perp_dot(c - a).abs();
        assert!(area > 1e-7, "degenerate triangle {a} {b} {c}");
    }
}

#[test]
fn tessellation_survives_awkward_polylines() {
    let style = StrokeStyle::default();
    let mut tess = StrokeTessellator::new();
    let cases: Vec<(Vec<ScreenPoint>, bool)> = vec![
        (vec![sp(5.0, 5.0, 2.0)], false),
        (
            vec![sp(5.0, 5.0, 2.0), sp(5.0, 5.0, 2.0), sp(5.0, 5.0, 2.0)],
            true,
        ),
        (
            vec![sp(0.0, 0.0, 2.0), sp(10.0, 0.0, 2.0), sp(0.0, 0.0, 2.0)],
            false,
        ),
        (
            vec![sp(0.0, 0.0, 0.0), sp(10.0, 0.0, 0.0), sp(10.0, 10.0, 0.0)],
            false,
        ),
        (
            vec![sp(0.0, 0.0, 2.0), sp(0.0, 0.0, 2.0), sp(3.0, 4.0, 2.0)],
            false,
        ),
        (
            vec![sp(0.0, 0.0, 3.0), sp(10.0, 0.0, 1.0), sp(10.0, 10.0, 2.0)],
            true,
        ),
        (vec![sp(0.0, 0.0, 2.0), sp(1e-5, 0.0, 2.0)], false),
        (
            vec![
                sp(f32::NAN, 0.0, 2.0),
                sp(1.0, 1.0, f32::INFINITY),
                sp(4.0, 1.0, -3.0),
            ],
            false,
        ),
        (vec![], false),
    ];
    for (points, closed) in cases {
        let mut m = StrokeMesh::default();
        tess.tessellate(&points, closed, 7, &style, &mut m);
        check_mesh(&m);
        assert!(m.vertices.iter().all(|v| v.stroke_id == 7));
        if points.iter().any(|p| p.pos.is_finite()) {
            assert!(!m.indices.is_empty(), "{points:?} drew nothing");
        }
    }
}

/// The coverage the GPU computes at `p`: over the triangles that contain it, the coverage of
/// the vertex attributes interpolated there, combined with max blending (0 outside them all).
fn coverage_at(m: &StrokeMesh, p: Vec2) -> f32 {
    let mut best = 0.0f32;
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
        let d = (b.pos - a.pos).perp_dot(c.pos - a.pos);
        let la = (b.pos - p).perp_dot(c.pos - p) / d;
        let lb = (c.pos - p).perp_dot(a.pos - p) / d;
        let lc = 1.0 - la - lb;
        if la < -1e-6 || lb < -1e-6 || lc < -1e-6 {
            continue;
        }
        let mix = |f: fn(&StrokeVertex) -> f32| la * f(&a) + lb * f(&b) + lc * f(&c);
        let v = StrokeVertex {
            dist: mix(|v| v.dist),
            along: mix(|v| v.along),
            len: mix(|v| v.len),
            half_width: mix(|v| v.half_width),
            ..a
        };
        best = best.max(v.coverage());
    }
    best
}

/// Distance from `p` to the segment `a`-`b`.
fn to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let d = b - a;
    let t = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + d * t)
}

#[test]
fn tessellated_strokes_cover_their_capsules() {
    let style = StrokeStyle::default();
    // A straight stroke of width 4, a bent one, a closed triangle and a dot: the coverage at
    // every point of a fine grid is that of the union of capsules of half width 2 around the
    // polyline, with the one-pixel ramp: clamp(2 + 0.5 - distance, 0, 1). Joins and caps
    // included.
    let cases: Vec<(Vec<Vec2>, bool)> = vec![
        (vec![Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)], false),
        (
            vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(10.0, 0.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(3.0, 4.0),
            ],
            false,
        ),
        (
            vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(12.0, 0.0),
                Vec2::new(6.0, 9.0),
            ],
            true,
        ),
        (vec![Vec2::new(5.0, 5.0)], false),
    ];
    for (pts, closed) in cases {
        let points: Vec<ScreenPoint> = pts.iter().map(|p| sp(p.x, p.y, 4.0)).collect();
        let mut m = StrokeMesh::default();
        StrokeTessellator::new().tessellate(&points, closed, 0, &style, &mut m);
        check_mesh(&m);
        let n = pts.len();
        let segs: Vec<(Vec2, Vec2)> = match n {
            1 => vec![(pts[0], pts[0])],
            _ => (0..if closed { n } else { n - 1 })
                .map(|i| (pts[i], pts[(i + 1) % n]))
                .collect(),
        };
        // Two triangles per segment, nothing else.
        assert_eq!(m.indices.len(), 6 * segs.len(), "{pts:?}");
        let mut worst = 0.0f32;
        for yi in -24..=56 {
            for xi in -24..=104 {
                let p = Vec2::new(xi as f32 * 0.25 + 0.013, yi as f32 * 0.25 + 0.007);
                let d = segs
                    .iter()
                    .map(|&(a, b)| to_segment(p, a, b))
                    .fold(f32::INFINITY, f32::min);
                let want = (2.0 + 0.5 - d).clamp(0.0, 1.0);
                worst = worst.max((coverage_at(&m, p) - want).abs());
            }
        }
        assert!(worst < 1e-4, "{pts:?}: coverage off by {worst}");
    }
    // The geometry reaches exactly the half width plus the half-pixel fringe around the ends,
    // where the coverage ramp ends (the grid above checks that nothing covered is left out).
    let mut m = StrokeMesh::default();
    StrokeTessellator::new().tessellate(
        &[sp(0.0, 0.0, 4.0), sp(20.0, 0.0, 4.0)],
        false,
        0,
        &style,
        &mut m,
    );
    let (lo, hi) = m
        .vertices
        .iter()
        .fold((Vec2::MAX, Vec2::MIN), |(lo, hi), v| {
            (lo.min(v.pos), hi.max(v.pos))
        });
    assert_eq!((lo, hi), (Vec2::new(-2.5, -2.5), Vec2::new(22.5, 2.5)));
    // A taper thins the ends to the floor.
    let tapered = {
        let mut o = style;
        o.taper_px = 10.0;
        o
    };
    let mut t = StrokeMesh::default();
    StrokeTessellator::new().tessellate(
        &[sp(0.0, 0.0, 4.0), sp(10.0, 0.0, 4.0), sp(20.0, 0.0, 4.0)],
        false,
        0,
        &tapered,
        &mut t,
    );
    check_mesh(&t);
    let hw = |x: f32| {
        t.vertices
            .iter()
            .filter(|v| (v.center.x - x).abs() < 1e-3)
            .map(|v| v.half_width)
            .fold(0.0, f32::max)
    };
    assert_eq!(hw(0.0), tapered.min_width_px / 2.0);
    assert_eq!(hw(10.0), 2.0);
    assert_eq!(hw(20.0), tapered.min_width_px / 2.0);
}

#[test]
fn outline_matches_the_stroke_shape() {
    let style = StrokeStyle::default();
    let mut rings = Vec::new();
    stroke_outline(
        &[Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)],
        &[4.0, 4.0],
        false,
        &style,
        &mut rings,
    );
    assert_eq!(rings.len(), 1);
    let (lo, hi) = rings[0].iter().fold((Vec2::MAX, Vec2::MIN), |(lo, hi), p| {
        (lo.min(*p), hi.max(*p))
    });
    assert!(
        (lo - Vec2::new(-2.0, -2.0)).abs().max_element() < 0.1 + 1e-3,
        "{lo}"
    );
    assert!(
        (hi - Vec2::new(22.0, 2.0)).abs().max_element() < 0.1 + 1e-3,
        "{hi}"
    );
    assert!(lo.y == -2.0 && hi.y == 2.0, "{lo} {hi}");
    // Every outline point lies at the half width from the centre segment.
    for p in &rings[0] {
        let x = p.x.clamp(0.0, 20.0);
        assert!(
            ((*p - Vec2::new(x, 0.0)).length() - 2.0).abs() < 1e-3,
            "{p}"
        );
    }
    // Filled with the nonzero rule, the outline is the set of points within the half width of
    // the polyline (up to the 0.1 px arc tolerance), for a closed loop and for sharp zigzags.
    let sq = [
        Vec2::new(0.0, 0.0),
        Vec2::new(10.0, 0.0),
        Vec2::new(10.0, 10.0),
        Vec2::new(0.0, 10.0),
    ];
    stroke_outline(&sq, &[2.0; 4], true, &style, &mut rings);
    assert_eq!(rings.len(), 2);
    check_outline_region(&sq, true, 1.0, &rings);
    let zigzag = [
        Vec2::new(0.0, 0.0),
        Vec2::new(10.0, 1.0),
        Vec2::new(0.0, 2.5),
        Vec2::new(10.0, 4.0),
        Vec2::new(12.0, -3.0),
        Vec2::new(11.0, 6.0),
    ];
    stroke_outline(&zigzag, &[3.0; 6], false, &style, &mut rings);
    assert_eq!(rings.len(), 1);
    check_outline_region(&zigzag, false, 1.5, &rings);
    // A dot is a circle.
    stroke_outline(&[Vec2::new(3.0, 3.0)], &[2.0], false, &style, &mut rings);
    assert_eq!(rings.len(), 1);
    assert!(
        rings[0]
            .iter()
            .all(|p| ((*p - Vec2::splat(3.0)).length() - 1.0).abs() < 1e-4)
    );
}

#[test]
fn projection_splits_strokes_behind_the_camera() {
    // A square loop and an open 5-point line, over welded vertices 0..9.
    let positions: Vec<Vec3> = (0..9).map(|i| Vec3::new(i as f32, 0.0, 1.0)).collect();
    let set = StrokeSet {
        vertices: vec![0, 1, 2, 3, 4, 5, 6, 7, 8],
        edges: vec![0; 7],
        strokes: vec![
            inkshade_core::lines::StrokeRange {
                start: 0,
                len: 4,
                edge_start: 0,
                closed: true,
                kind: LineKinds::SILHOUETTE,
            },
            inkshade_core::lines::StrokeRange {
                start: 4,
                len: 5,
                edge_start: 4,
                closed: false,
                kind: LineKinds::SILHOUETTE,
            },
        ],
        ..StrokeSet::default()
    };
    let widths = vec![2.0; 9];
    let mut out = ScreenStrokes::default();
    // Everything visible: the loop stays closed.
    project_strokes(&set, &positions, &widths, |p| Some(p * 10.0), &mut out);
    assert_eq!(out.strokes.len(), 2);
    assert!(out.strokes[0].closed && !out.strokes[1].closed);
    // Vertices 1 and 6 behind the camera.
    let hide = |p: Vec3| (p.x != 1.0 && p.x != 6.0).then_some(p);
    project_strokes(&set, &positions, &widths, hide, &mut out);
    let sources: Vec<Vec<u32>> = (0..out.strokes.len())
        .map(|s| out.stroke_points(s).iter().map(|p| p.source).collect())
        .collect();
    // The loop opens after the gap: 2, 3, 0. The line splits into 4,5 and 7,8.
    assert_eq!(sources, vec![vec![2, 3, 0], vec![4, 5], vec![7, 8]]);
    assert!(out.strokes.iter().all(|s| !s.closed));
    assert_eq!(out.strokes[0].stroke, 0);
    assert_eq!(out.strokes[2].stroke, 1);
    // Non-finite projections count as rejected.
    project_strokes(&set, &positions, &widths, |_| Some(Vec3::NAN), &mut out);
    assert!(out.strokes.is_empty() && out.points.is_empty());
    // The full pipeline tessellates every stroke.
    project_strokes(&set, &positions, &widths, hide, &mut out);
    let mut m = StrokeMesh::default();
    StrokeTessellator::new().tessellate_all(&out, &StrokeStyle::default(), &mut m);
    check_mesh(&m);
    let ids: HashSet<u32> = m.vertices.iter().map(|v| v.stroke_id).collect();
    assert_eq!(ids, HashSet::from([0, 1, 2]));
}

proptest! {
    #[test]
    fn tessellator_and_outline_never_fail(
        pts in prop::collection::vec(
            (-1e4f32..1e4, -1e4f32..1e4, -1.0f32..50.0, 0u8..4), 0..40),
        closed in any::<bool>(),
        taper in 0.0f32..30.0,
    ) {
        // Snap some coordinates to a coarse grid so coincident points and reversals are common.
        let points: Vec<ScreenPoint> = pts
            .iter()
            .map(|&(x, y, w, snap)| {
                let (x, y) = if snap == 0 { ((x / 5e3).round(), (y / 5e3).round()) } else { (x, y) };
                sp(x, y, w)
            })
            .collect();
        let style = {
            let mut o = StrokeStyle::default();
            o.taper_px = taper;
            o
        };
        let mut m = StrokeMesh::default();
        StrokeTessellator::new().tessellate(&points, closed, 0, &style, &mut m);
        check_mesh(&m);
        prop_assert_eq!(m.indices.is_empty(), points.is_empty());
        let mut rings = Vec::new();
        let pos: Vec<Vec2> = points.iter().map(|p| p.pos).collect();
        let widths: Vec<f32> = points.iter().map(|p| p.width).collect();
        stroke_outline(&pos, &widths, closed, &style, &mut rings);
        prop_assert!(rings.iter().flatten().all(|p| p.is_finite()));
        prop_assert_eq!(rings.is_empty(), points.is_empty());
    }
}

/// Nonzero winding number of `p` with respect to closed `rings`.
fn winding(rings: &[Vec<Vec2>], p: Vec2) -> i32 {
    let mut w = 0;
    for r in rings {
        for i in 0..r.len() {
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            let side = (b - a).perp_dot(p - a);
            if a.y <= p.y && b.y > p.y && side > 0.0 {
                w += 1;
            } else if a.y > p.y && b.y <= p.y && side < 0.0 {
                w -= 1;
            }
        }
    }
    w
}

/// Samples a grid and checks that the nonzero fill of `rings` is the `half`-neighbourhood of
/// the polyline, away from a 0.15 px band around its edge.
fn check_outline_region(pts: &[Vec2], closed: bool, half: f32, rings: &[Vec<Vec2>]) {
    let segs = if closed { pts.len() } else { pts.len() - 1 };
    let dist = |p: Vec2| {
        (0..segs)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                p.distance(a + (b - a) * t)
            })
            .fold(f32::INFINITY, f32::min)
    };
    let mut inside = 0;
    for i in -40..=280 {
        for j in -80..=280 {
            let p = Vec2::new(i as f32 * 0.05, j as f32 * 0.05);
            let d = dist(p);
            if (d - half).abs() < 0.15 {
                continue;
            }
            let filled = winding(rings, p) != 0;
            assert_eq!(filled, d < half, "point {p} at distance {d}");
            inside += usize::from(filled);
        }
    }
    assert!(inside > 100);
}

#[test]
fn same_lines_with_the_real_topology_builder() {
    // The test-only builder and `Topology::build` must agree on what the lines are.
    let view = Viewpoint::Perspective {
        eye: Vec3::new(2.0, -3.0, 1.5),
    };
    for mesh in [
        uv_sphere(24, 48),
        cube(),
        cube_unwelded(),
        blob(32),
        grid(6),
    ] {
        let ours = build_topology(&mesh);
        let real = Topology::build(&mesh, 1e-6);
        let key = |topo: &Topology, lines: &[LineEdge]| {
            lines
                .iter()
                .map(|l| (edge_key(ends(topo, l.edge)), l.kinds))
                .collect::<BTreeSet<_>>()
        };
        let opts = {
            let mut o = LineOptions::default();
            o.types = {
                let mut o = LineTypes::none();
                o.silhouette = true;
                o.boundary = true;
                o.crease = true;
                o
            };
            o
        };
        let a = extract(&mesh, &ours, view, &opts);
        let b = extract(&mesh, &real, view, &opts);
        assert!(!a.is_empty());
        assert_eq!(key(&ours, &a), key(&real, &b));
        let set = chain(&b, &real);
        check_chains(&b, &real, &set);
        assert_eq!(set.strokes.len(), chain(&a, &ours).strokes.len());
    }
}
