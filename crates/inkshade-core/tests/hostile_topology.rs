//! Hostile topology: fans that put tens of thousands of faces on one edge or one vertex, and
//! exact copies of one triangle. Preparation and line extraction must stay near-linear on
//! them (these tests would take minutes with a pair loop over an edge's faces) and give the
//! same answers as the plain rules. No test here measures time: they check counts, and
//! equality with the brute-force references.

use std::collections::HashSet;

use glam::Vec3;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::ShadingParams;
use inkshade_core::lines::{
    Chainer, LineEdge, LineExtractor, LineKinds, LineOptions, LineTypes, StrokeSet, Viewpoint,
    brute_force_silhouettes, brute_force_static_kinds,
};
use inkshade_core::linework::Linework;
use inkshade_core::mesh::{Material, Mesh};
use inkshade_core::style::LineStyle;
use inkshade_core::topology::{PrepareOptions, Topology, prepare};
use proptest::prelude::*;

/// The four vertices of the issue's OBJ (`v 0 0 0`, `v 1 0 0`, `v 0 1 0`, `v 0 0 1`) and one
/// face repeating `1 2 3 4` `reps` times, fanned as the OBJ loader fans a polygon: triangles
/// `(c0, ci, ci+1)`.
fn repeated_fan(reps: usize) -> Mesh {
    let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
    let corners: Vec<u32> = (0..4 * reps).map(|i| (i % 4) as u32).collect();
    let indices: Vec<[u32; 3]> = (1..corners.len() - 1)
        .map(|i| [corners[0], corners[i], corners[i + 1]])
        .collect();
    mesh(positions, indices)
}

fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        material_ids: vec![0; indices.len()],
        positions,
        indices,
        materials: vec![Material::default()],
        ..Mesh::default()
    }
}

/// `copies` copies of one triangle, each with vertices of its own (as a binary STL has them).
fn stl_copies(copies: usize) -> Mesh {
    let tri = [Vec3::ZERO, Vec3::X, Vec3::new(0.3, 1.0, 0.2)];
    let positions: Vec<Vec3> = (0..copies).flat_map(|_| tri).collect();
    let indices = (0..copies as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    mesh(positions, indices)
}

/// Every static type and silhouettes.
fn all_types(crease_angle_deg: f32) -> LineOptions {
    let mut o = LineOptions::default();
    o.types = {
        let mut o = LineTypes::none();
        o.silhouette = true;
        o.boundary = true;
        o.crease = true;
        o.material = true;
        o
    };
    o.crease_angle_deg = crease_angle_deg;
    o
}

/// Static types only (what [`brute_force_static_kinds`] returns, unmasked).
fn static_types(crease_angle_deg: f32) -> LineOptions {
    let mut o = all_types(crease_angle_deg);
    o.types = {
        let mut o = all_types(crease_angle_deg).types;
        o.silhouette = false;
        o
    };
    o
}

/// The lines of `view`, checked edge by edge against the plain rules: silhouettes against
/// [`brute_force_silhouettes`], the other kinds against `expect(e)` (the pair loop where it is
/// affordable, known kinds where it is not). Extracted twice, so that both the first-frame
/// pass and the clustered one are checked.
fn check_lines(
    mesh: &Mesh,
    topo: &Topology,
    view: Viewpoint,
    opts: &LineOptions,
    expect: impl Fn(usize) -> LineKinds,
) -> Vec<LineEdge> {
    let sil: HashSet<u32> = brute_force_silhouettes(mesh, topo, &view)
        .expect("topology")
        .into_iter()
        .collect();
    let mut ex = LineExtractor::new();
    let first = ex.extract(mesh, topo, &view, opts).expect("lines").to_vec();
    let second = ex.extract(mesh, topo, &view, opts).expect("lines").to_vec();
    assert_eq!(
        first, second,
        "the clustered frame differs from the first one"
    );
    let mask = opts.types.mask();
    let got: std::collections::HashMap<u32, LineKinds> =
        first.iter().map(|l| (l.edge, l.kinds)).collect();
    for e in 0..topo.edges.len() {
        let mut want = expect(e);
        if sil.contains(&(e as u32)) {
            want |= LineKinds::SILHOUETTE;
        }
        let want = LineKinds::from_bits_truncate(want.bits() & mask.bits());
        let have = got.get(&(e as u32)).copied().unwrap_or_default();
        assert_eq!(have, want, "edge {e} {:?}", topo.edges[e]);
    }
    first
}

/// Every line edge is in exactly one stroke, joined to its neighbours by its recorded edge.
fn check_chains(lines: &[LineEdge], topo: &Topology, set: &StrokeSet) {
    let mut seen = Vec::new();
    for s in 0..set.strokes.len() {
        let pts = set.points(s);
        let edges = set.segment_edges(s);
        assert!(pts.len() >= 2);
        for (k, &e) in edges.iter().enumerate() {
            let [a, b] = topo.edges[e as usize];
            let (p, q) = (pts[k], pts[(k + 1) % pts.len()]);
            assert!(
                (p, q) == (a, b) || (p, q) == (b, a),
                "stroke {s} segment {k}"
            );
            seen.push(e);
        }
    }
    seen.sort_unstable();
    let mut want: Vec<u32> = lines.iter().map(|l| l.edge).collect();
    want.sort_unstable();
    want.dedup();
    assert_eq!(seen, want, "every line edge in exactly one stroke");
}

fn frame_lines(mesh: &Mesh, topo: &Topology, style: &LineStyle) -> (usize, usize) {
    let bounds = mesh.bounds().expect("bounds");
    let camera = Camera::frame(bounds, &CameraParams::default(), 320, 240);
    let mut lw = Linework::new();
    lw.frame(mesh, topo, &camera, &ShadingParams::default(), style)
        .expect("frame");
    let stats = lw.stats();
    assert!(stats.triangles > 0, "the lines make stroke geometry");
    (stats.edges, stats.strokes)
}

#[test]
fn the_issue_fan_prepares_to_two_triangles_and_draws() {
    // 160,000 corners, 159,998 triangles: 79,998 repeat the centre (degenerate), the rest are
    // 40,000 copies each of (0, 1, 2) and (0, 2, 3).
    let fan = repeated_fan(40_000);
    let n = fan.indices.len();
    let p = prepare(fan, &PrepareOptions::default()).expect("prepare");
    let r = &p.report;
    assert_eq!(r.input_triangles, n);
    assert_eq!(r.dropped_invalid, 0);
    assert_eq!(r.dropped_degenerate, 79_998);
    assert_eq!(r.dropped_duplicate, 79_998);
    assert_eq!(p.mesh.indices.len(), 2);
    assert_eq!(
        r.dropped_invalid + r.dropped_degenerate + r.dropped_duplicate + 2,
        n
    );
    assert_eq!((r.edges, r.boundary_edges, r.non_manifold_edges), (5, 4, 0));
    assert_eq!(r.welded_vertices, 4);
    assert!(r.to_string().contains("79998 duplicate dropped"), "{r}");
    // Two faces at 90 degrees along the edge (0, 2): a crease; the rest is a boundary.
    let lines = check_lines(
        &p.mesh,
        &p.topology,
        Viewpoint::Perspective {
            eye: Vec3::new(3.0, 2.0, 5.0),
        },
        &all_types(60.0),
        |e| brute_force_static_kinds(&p.mesh, &p.topology, e, &all_types(60.0)),
    );
    assert_eq!(lines.len(), 5);
    let style = {
        let mut o = LineStyle::default();
        o.enabled = true;
        o.crease = true;
        o
    };
    frame_lines(&p.mesh, &p.topology, &style);
}

#[test]
fn the_issue_fan_as_built_extracts_exact_lines() {
    // Without `prepare`: edges of 40,000 and 80,000 faces (and degenerate ones listing a face
    // twice). Too many for the pair loop in a test, but their kinds are known: every edge but
    // the self-loops has more than two faces (a boundary), only (0, 2) joins the two planes
    // (a crease at 90 degrees), and the materials are all equal.
    let fan = repeated_fan(40_000);
    let topo = Topology::build(&fan, 0.0);
    let spine = topo
        .edges
        .iter()
        .position(|&e| e == [0, 2])
        .expect("edge (0, 2)");
    assert!(topo.faces_of(spine).len() >= 80_000);
    let expect = |e: usize| {
        let mut k = LineKinds::NONE;
        let n = topo.faces_of(e).len();
        if n == 1 || n > 2 {
            k |= LineKinds::BOUNDARY;
        }
        if e == spine {
            k |= LineKinds::CREASE;
        }
        k
    };
    for eye in [Vec3::new(3.0, 2.0, 5.0), Vec3::new(-2.0, 4.0, -3.0)] {
        let view = Viewpoint::Perspective { eye };
        let lines = check_lines(&fan, &topo, view, &all_types(60.0), expect);
        let mut set = StrokeSet::default();
        Chainer::new()
            .chain(&lines, &topo, &mut set)
            .expect("chain");
        check_chains(&lines, &topo, &set);
    }
    // A crease angle above 90 degrees: no crease anywhere.
    check_lines(
        &fan,
        &topo,
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::ONE,
        },
        &all_types(95.0),
        |e| LineKinds::from_bits_truncate(expect(e).bits() & !LineKinds::CREASE.bits()),
    );
    let style = {
        let mut o = LineStyle::default();
        o.enabled = true;
        o.crease = true;
        o.material = true;
        o
    };
    frame_lines(&fan, &topo, &style);
}

#[test]
fn copies_of_one_triangle_are_dropped_but_one() {
    let copies = stl_copies(100_000);
    let p = prepare(copies.clone(), &PrepareOptions::default()).expect("prepare");
    let r = &p.report;
    assert_eq!(r.dropped_duplicate, 99_999, "{r}");
    assert_eq!((r.dropped_invalid, r.dropped_degenerate), (0, 0));
    assert_eq!(p.mesh.indices.len(), 1);
    assert_eq!(r.welded_vertices, 3);
    assert_eq!(r.unreferenced_vertices, 299_997);
    assert_eq!((r.edges, r.boundary_edges, r.non_manifold_edges), (3, 3, 0));
    assert_eq!(r.components, 1);
    assert!(p.mesh.validate().is_ok());
    assert!(!r.is_closed());
    // The first copy is the one kept.
    assert_eq!(p.mesh.indices[0], [0, 1, 2]);
    let style = {
        let mut o = LineStyle::default();
        o.enabled = true;
        o
    };
    let (edges, strokes) = frame_lines(&p.mesh, &p.topology, &style);
    assert_eq!((edges, strokes), (3, 1), "one closed boundary loop");

    // As built: three edges of 100,000 faces, boundaries, no crease (one normal), no silhouette.
    let topo = Topology::build(&copies, 0.0);
    assert_eq!(topo.edges.len(), 3);
    let lines = check_lines(
        &copies,
        &topo,
        Viewpoint::Perspective {
            eye: Vec3::new(0.2, 0.3, 4.0),
        },
        &all_types(60.0),
        |_| LineKinds::BOUNDARY,
    );
    assert_eq!(lines.len(), 3);
    let mut set = StrokeSet::default();
    Chainer::new()
        .chain(&lines, &topo, &mut set)
        .expect("chain");
    check_chains(&lines, &topo, &set);
    assert_eq!(set.strokes.len(), 1);
}

#[test]
fn only_the_same_winding_is_a_duplicate() {
    // (0, 1, 2), its rotations (1, 2, 0) and (2, 0, 1) on vertices of their own, and its back
    // face (0, 2, 1): the rotations are copies, the back face is the other side of a sheet.
    let p0 = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let positions: Vec<Vec3> = p0
        .iter()
        .chain(&p0)
        .chain(&p0)
        .chain(&p0)
        .copied()
        .collect();
    let mut m = mesh(
        positions,
        vec![[0, 1, 2], [4, 5, 3], [8, 6, 7], [9, 11, 10]],
    );
    m.material_ids = vec![0, 1, 1, 1];
    m.materials.push(Material::default());
    let p = prepare(m, &PrepareOptions::default()).expect("prepare");
    assert_eq!(p.report.dropped_duplicate, 2, "{}", p.report);
    assert_eq!(p.mesh.indices.len(), 2);
    // The first copy keeps its material; the back face keeps its own.
    assert_eq!(p.mesh.material_ids, vec![0, 1]);
    let w = |t: [u32; 3]| t.map(|i| p.topology.weld[i as usize]);
    let (a, b) = (w(p.mesh.indices[0]), w(p.mesh.indices[1]));
    let rotations = [b, [b[1], b[2], b[0]], [b[2], b[0], b[1]]];
    let reversed = [a[0], a[2], a[1]];
    assert!(rotations.contains(&reversed), "{a:?} and {b:?}");
}

#[test]
fn duplicates_on_a_closed_surface_keep_it_closed() {
    // A closed cube with every face written twice and once more reversed inside out would be
    // garbage; twice is a common export bug: dropping the copies gives back the closed cube.
    let cube = inkshade_core::procedural::cube();
    let mut doubled = cube.clone();
    doubled.indices.extend(cube.indices.iter().copied());
    doubled
        .material_ids
        .extend(cube.material_ids.iter().copied());
    let p = prepare(doubled, &PrepareOptions::default()).expect("prepare");
    let q = prepare(cube.clone(), &PrepareOptions::default()).expect("prepare");
    assert_eq!(p.report.dropped_duplicate, cube.indices.len());
    assert_eq!(p.mesh.indices, q.mesh.indices);
    assert!(p.report.is_closed(), "{}", p.report);
    assert_eq!(p.report.non_manifold_edges, 0);
}

#[test]
fn a_book_of_pages_matches_the_pair_loop() {
    // 2,000 distinct pages hinged on one edge (no copies: nothing for `prepare` to drop),
    // spread over wedges narrower and wider than the crease angle, and at a few threshold
    // angles exactly. The pair loop is affordable at this size; the extractor must agree.
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut unit = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32
    };
    for (wedge_deg, crease) in [
        (30.0f32, 60.0f32),
        (59.0, 60.0),
        (61.0, 60.0),
        (360.0, 60.0),
        (90.0, 90.0),
        (180.0, 179.0),
    ] {
        let pages = 2_000;
        let mut positions = vec![Vec3::ZERO, Vec3::X];
        let mut indices = Vec::new();
        for i in 0..pages {
            // Two pages at the wedge's ends, the rest inside it.
            let t = match i {
                0 => 0.0,
                1 => 1.0,
                _ => unit(),
            };
            let a = (t * wedge_deg).to_radians();
            positions.push(Vec3::new(0.3 + 0.4 * unit(), a.cos(), a.sin()));
            indices.push([0, 1, positions.len() as u32 - 1]);
        }
        let mut m = mesh(positions, indices);
        m.material_ids = (0..pages).map(|i| u32::from(i % 997 == 5)).collect();
        m.materials.push(Material::default());
        let topo = Topology::build(&m, 0.0);
        let opts = all_types(crease);
        let hinge = topo.edges.iter().position(|&e| e == [0, 1]).expect("hinge");
        assert_eq!(topo.faces_of(hinge).len(), pages);
        let lines = check_lines(
            &m,
            &topo,
            Viewpoint::Orthographic {
                dir_to_eye: Vec3::new(0.1, 0.7, 0.3),
            },
            &opts,
            |e| brute_force_static_kinds(&m, &topo, e, &opts),
        );
        let mut set = StrokeSet::default();
        Chainer::new()
            .chain(&lines, &topo, &mut set)
            .expect("chain");
        check_chains(&lines, &topo, &set);
    }
}

#[test]
fn a_star_of_boundary_edges_chains_through_its_centre() {
    // 10,000 separate triangles sharing only their first corner: 20,000 boundary edges meet
    // there. Each triangle's loop is one open stroke from the centre back to it.
    let n = 10_000u32;
    let mut positions = vec![Vec3::ZERO];
    let mut indices = Vec::new();
    for i in 0..n {
        let a = i as f32 * std::f32::consts::TAU / n as f32;
        let (s, c) = a.sin_cos();
        positions.push(Vec3::new(c, s, 0.0));
        positions.push(Vec3::new(c, s, 0.0) * 1.1 + Vec3::new(-s, c, 0.0) * 1e-3);
        indices.push([0, 2 * i + 1, 2 * i + 2]);
    }
    let m = mesh(positions, indices);
    let p = prepare(m, &PrepareOptions::default()).expect("prepare");
    assert_eq!(p.report.boundary_edges, 3 * n as usize);
    let opts = {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::default();
            o.silhouette = false;
            o
        };
        o
    };
    let mut ex = LineExtractor::new();
    let lines = ex
        .extract(
            &p.mesh,
            &p.topology,
            &Viewpoint::Orthographic {
                dir_to_eye: Vec3::Z,
            },
            &opts,
        )
        .expect("lines")
        .to_vec();
    assert_eq!(lines.len(), 3 * n as usize);
    let mut set = StrokeSet::default();
    Chainer::new()
        .chain(&lines, &p.topology, &mut set)
        .expect("chain");
    check_chains(&lines, &p.topology, &set);
    assert_eq!(set.strokes.len(), n as usize);
    assert!(set.strokes.iter().all(|s| s.segment_count() == 3));
}

/// A unit vector from three numbers in `[-1, 1]` (`+Z` for a zero one).
fn unit(v: [f32; 3]) -> Vec3 {
    Vec3::from(v).try_normalize().unwrap_or(Vec3::Z)
}

/// A normal for the property test: a random unit vector; one at an angle of `crease + delta`
/// from `base` in a plane through it (right at the threshold when `delta` is 0); a copy of an
/// earlier one; `base` itself; zero; NaN; or one on the great circle perpendicular to `axis`.
#[derive(Clone, Debug)]
enum NormalKind {
    Random([f32; 3]),
    Base,
    AtThreshold([f32; 3], f32),
    Copy(usize),
    Zero,
    Nan,
    Circle(f32),
}

fn normal_kind() -> impl Strategy<Value = NormalKind> {
    let v = || prop::array::uniform3(-1.0f32..1.0);
    prop_oneof![
        3 => v().prop_map(NormalKind::Random),
        2 => Just(NormalKind::Base),
        3 => (v(), prop_oneof![Just(0.0f32), -1e-5f32..1e-5, -2.0f32..2.0])
            .prop_map(|(w, d)| NormalKind::AtThreshold(w, d)),
        2 => (0usize..64).prop_map(NormalKind::Copy),
        1 => Just(NormalKind::Zero),
        1 => Just(NormalKind::Nan),
        4 => (0.0f32..std::f32::consts::TAU).prop_map(NormalKind::Circle),
    ]
}

/// A topology of one non-manifold edge per entry of `edges` (each a list of face ids, repeats
/// allowed) over `normals.len()` faces, with the given normals and materials; the positions do
/// not matter to the static kinds.
fn hand_made(
    normals: Vec<Vec3>,
    materials: Vec<u32>,
    edges: &[Vec<u32>],
    short_materials: bool,
) -> (Mesh, Topology) {
    let nf = normals.len();
    let mut m = mesh(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]; nf]);
    m.material_ids = materials;
    if short_materials {
        // A missing id differs from every present one (the rule's `Option` comparison).
        m.material_ids.truncate(nf / 2);
    }
    let mut topo = Topology {
        face_normals: normals,
        face_edges: vec![[0, 0, 0]; nf],
        face_component: vec![0; nf],
        component_count: 1,
        weld: vec![0, 1, 2],
        welded_positions: vec![Vec3::ZERO; edges.len() + 3],
        ..Topology::default()
    };
    topo.edge_face_start.push(0);
    for (i, faces) in edges.iter().enumerate() {
        topo.edges.push([i as u32, i as u32 + 1]);
        topo.edge_faces.extend(faces.iter().map(|&f| f % nf as u32));
        topo.edge_face_start.push(topo.edge_faces.len() as u32);
    }
    (m, topo)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The extractor's crease and material kinds equal the pair loop's on edges of 1 to 120
    /// faces (the fast path starts above 16), for random, duplicated, zero, NaN, great-circle
    /// and threshold-straddling normals, at crease angles that include 0, 90 and 180 degrees.
    #[test]
    fn static_kinds_match_the_pair_loop(
        kinds in prop::collection::vec(normal_kind(), 1..120),
        base in prop::array::uniform3(-1.0f32..1.0),
        axis in prop::array::uniform3(-1.0f32..1.0),
        crease in prop_oneof![
            prop::sample::select(vec![0.0f32, 1e-3, 30.0, 60.0, 90.0, 120.0, 179.99, 180.0]),
            0.0f32..180.0,
        ],
        materials in prop::collection::vec(prop_oneof![8 => Just(0u32), 1 => 1u32..3], 120),
        splits in prop::collection::vec(0usize..120, 0..4),
        short_materials in any::<bool>(),
    ) {
        let c = crease.to_radians();
        let base = unit(base);
        let axis = unit(axis);
        let (e1, e2) = (axis.any_orthonormal_vector(), axis.cross(axis.any_orthonormal_vector()));
        let mut normals: Vec<Vec3> = Vec::with_capacity(kinds.len());
        for k in &kinds {
            let n = match *k {
                NormalKind::Random(v) => unit(v),
                NormalKind::Base => base,
                NormalKind::AtThreshold(w, d) => {
                    let w = unit(w).reject_from(base).try_normalize().unwrap_or(base.any_orthonormal_vector());
                    let a = c + d;
                    (base * a.cos() + w * a.sin()).normalize_or_zero()
                }
                NormalKind::Copy(i) if !normals.is_empty() => normals[i % normals.len()],
                NormalKind::Copy(_) | NormalKind::Zero => Vec3::ZERO,
                NormalKind::Nan => Vec3::new(f32::NAN, 0.0, 1.0),
                NormalKind::Circle(a) => e1 * a.cos() + e2 * a.sin(),
            };
            normals.push(n);
        }
        let nf = normals.len();
        // One edge with every face, and edges over sub-ranges (sizes around the switch).
        let all: Vec<u32> = (0..nf as u32).collect();
        let mut edges = vec![all.clone()];
        for &s in &splits {
            let s = s % nf;
            edges.push(all[s..].to_vec());
            edges.push(all[..s].iter().chain(&all[..s]).copied().collect());
        }
        edges.retain(|f| !f.is_empty());
        let (m, topo) = hand_made(normals, materials[..nf].to_vec(), &edges, short_materials);
        let opts = static_types(crease);
        let mut ex = LineExtractor::new();
        let lines = ex
            .extract(&m, &topo, &Viewpoint::Orthographic { dir_to_eye: Vec3::Z }, &opts)
            .expect("lines")
            .to_vec();
        for e in 0..topo.edges.len() {
            let want = brute_force_static_kinds(&m, &topo, e, &opts);
            let have = lines.iter().find(|l| l.edge as usize == e).map_or(LineKinds::NONE, |l| l.kinds);
            prop_assert_eq!(have, want, "edge {} of {} faces", e, topo.faces_of(e).len());
        }
    }
}

/// `copies` copies of one triangle whose corners are each moved by a different tiny amount
/// (far below the weld tolerance): every corner a distinct position, all in one or two grid
/// cells of the weld.
fn jittered_copies(copies: usize) -> Mesh {
    let tri = [Vec3::ZERO, Vec3::X, Vec3::new(0.3, 1.0, 0.2)];
    let positions: Vec<Vec3> = (0..copies)
        .flat_map(|i| {
            let j = ((i * 7919) % 4099) as f32 * 1e-11;
            tri.map(|p| p + Vec3::new(j, 0.5 * j, -j))
        })
        .collect();
    let indices = (0..copies as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    mesh(positions, indices)
}

#[test]
fn jittered_copies_weld_into_one_triangle() {
    // Every corner of 100,000 copies lies within a tiny fraction of the tolerance of the others:
    // the weld's dense cells collapse them (a pairwise sweep would compare 10^10 pairs).
    let p = prepare(jittered_copies(100_000), &PrepareOptions::default()).expect("prepare");
    let r = &p.report;
    assert_eq!(r.welded_vertices, 3, "{r}");
    assert_eq!(r.dropped_duplicate, 99_999, "{r}");
    assert_eq!(p.mesh.indices.len(), 1);
    assert_eq!((r.edges, r.boundary_edges), (3, 3), "{r}");
    // A few copies (no dense cell) weld the same way through the ordinary pair search.
    let p = prepare(jittered_copies(20), &PrepareOptions::default()).expect("prepare");
    assert_eq!(p.report.welded_vertices, 3, "{}", p.report);
    assert_eq!(p.report.dropped_duplicate, 19);
}
