//! The clustered silhouette extraction against the brute-force rule: identical edge sets (and
//! order) on procedural, open, non-manifold, degenerate and real meshes, for many cameras —
//! far, close, inside, on the surface, grazing, orthographic, extreme and non-finite.

mod support;

use glam::Vec3;
use inkshade_core::lines::{
    LineEdge, LineExtractor, LineKinds, LineOptions, LineTypes, Viewpoint, brute_force_silhouettes,
    brute_force_silhouettes_with_history,
};
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural::{blob, torus, torus_knot, uv_sphere};
use inkshade_core::topology::Topology;
use inkshade_core::{PrepareOptions, prepare};
use support::{build_topology, grid, mesh_from};

/// xorshift64*: a small deterministic generator (no extra dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in `[a, b)`.
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn index(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if let Some(u) = v.try_normalize()
                && v.length() <= 1.0
            {
                return u;
            }
        }
    }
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

fn bounds(mesh: &Mesh) -> (Vec3, f32) {
    mesh.bounds()
        .map_or((Vec3::ZERO, 1.0), |b| (b.center(), b.diagonal() * 0.5))
}

/// A face's first corner and unit normal (skipping degenerate faces).
fn face_frame(mesh: &Mesh, topo: &Topology, f: usize) -> Option<(Vec3, Vec3)> {
    let n = topo.face_normals.get(f)?.try_normalize()?;
    let p = mesh.positions[mesh.indices[f][0] as usize];
    Some((p, n))
}

/// Many views of `mesh`: far, close, inside, on the surface, on a face's plane, orthographic
/// (random, grazing, axis-aligned, tiny and huge), and non-finite.
fn views(mesh: &Mesh, topo: &Topology, seed: u64, random: usize) -> Vec<Viewpoint> {
    let (c, r) = bounds(mesh);
    let mut rng = Rng(seed | 1);
    let mut out = Vec::new();
    let nf = mesh.indices.len();
    for k in 0..random {
        let persp = |eye| Viewpoint::Perspective { eye };
        match k % 7 {
            0 => out.push(persp(c + rng.unit() * r * rng.range(1.5, 12.0))),
            1 => out.push(persp(c + rng.unit() * r * rng.range(0.0, 1.2))),
            2 | 3 => {
                // Very close to the surface, in front of or behind a face.
                if let Some((p, n)) = face_frame(mesh, topo, rng.index(nf)) {
                    let h = r * 10f32.powf(rng.range(-6.0, -1.0));
                    let side = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                    out.push(persp(p + n * h * side));
                }
            }
            4 => {
                // On a face's plane: that face (and its near-coplanar neighbours) is grazing.
                if let Some((p, n)) = face_frame(mesh, topo, rng.index(nf)) {
                    let t = n.cross(rng.unit()).normalize_or_zero();
                    out.push(persp(p + t * r * rng.range(0.01, 3.0)));
                }
            }
            5 => out.push(Viewpoint::Orthographic {
                dir_to_eye: rng.unit() * 10f32.powf(rng.range(-3.0, 3.0)),
            }),
            _ => {
                // Orthographic, exactly perpendicular to a face normal (up to rounding).
                if let Some((_, n)) = face_frame(mesh, topo, rng.index(nf)) {
                    let d = n.cross(rng.unit()).normalize_or_zero();
                    out.push(Viewpoint::Orthographic { dir_to_eye: d });
                }
            }
        }
    }
    for d in [Vec3::X, Vec3::Y, Vec3::Z] {
        for s in [1.0, -1.0, 1e-30, 1e30] {
            out.push(Viewpoint::Orthographic { dir_to_eye: d * s });
        }
    }
    for eye in [
        Vec3::ZERO,
        c,
        c + Vec3::new(0.3, -0.2, 0.9).normalize() * r * 1e6,
        Vec3::splat(1e30),
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::new(f32::INFINITY, 1.0, 0.0),
    ] {
        out.push(Viewpoint::Perspective { eye });
    }
    out.push(Viewpoint::Orthographic {
        dir_to_eye: Vec3::ZERO,
    });
    out.push(Viewpoint::Orthographic {
        dir_to_eye: Vec3::new(0.0, f32::NAN, 1.0),
    });
    out
}

/// The expected output of `extract` with `opts`: the brute-force silhouettes merged with the
/// view-independent lines.
fn expected(static_lines: &[LineEdge], sil: &[u32]) -> Vec<LineEdge> {
    let mut out: Vec<LineEdge> = static_lines.to_vec();
    for &e in sil {
        match out.iter_mut().find(|l| l.edge == e) {
            Some(l) => l.kinds |= LineKinds::SILHOUETTE,
            None => out.push(LineEdge {
                edge: e,
                kinds: LineKinds::SILHOUETTE,
            }),
        }
    }
    out.sort_unstable_by_key(|l| l.edge);
    out
}

/// Extracts every view with one reused extractor and checks it against the brute force;
/// returns how many views had silhouettes, and the total (mixed, all) clusters seen.
fn check(name: &str, mesh: &Mesh, topo: &Topology, views: &[Viewpoint]) -> usize {
    let mut ex = LineExtractor::new();
    let mut with_lines = 0;
    for (i, view) in views.iter().enumerate() {
        let want = brute_force_silhouettes(mesh, topo, view).unwrap();
        let got: Vec<u32> = ex
            .extract(mesh, topo, view, &sil_only())
            .unwrap()
            .iter()
            .map(|l| {
                assert_eq!(l.kinds, LineKinds::SILHOUETTE);
                l.edge
            })
            .collect();
        if got != want {
            let only_got: Vec<_> = got.iter().filter(|e| !want.contains(e)).take(5).collect();
            let only_want: Vec<_> = want.iter().filter(|e| !got.contains(e)).take(5).collect();
            panic!(
                "{name}: view {i} {view:?}: {} edges, brute force {}; only ours {only_got:?}, \
                 only brute force {only_want:?}",
                got.len(),
                want.len()
            );
        }
        let stats = ex.stats();
        assert_eq!(
            stats.front_clusters + stats.back_clusters + stats.mixed_clusters,
            stats.clusters
        );
        assert!(stats.faces_tested <= mesh.indices.len());
        with_lines += usize::from(!want.is_empty());
    }
    // With the view-independent lines on, the same silhouettes merged in edge order.
    let all = {
        let mut o = LineOptions::default();
        o.types = {
            let mut o = LineTypes::none();
            o.silhouette = true;
            o.boundary = true;
            o.crease = true;
            o.material = true;
            o
        };
        o.crease_angle_deg = 30.0;
        o
    };
    let no_sil = {
        let mut o = all;
        o.types = {
            let mut o = all.types;
            o.silhouette = false;
            o
        };
        o
    };
    let static_lines = LineExtractor::new()
        .extract(mesh, topo, &views[0], &no_sil)
        .unwrap()
        .to_vec();
    for view in views.iter().step_by(5) {
        let sil = brute_force_silhouettes(mesh, topo, view).unwrap();
        let got = ex.extract(mesh, topo, view, &all).unwrap();
        assert_eq!(
            got,
            expected(&static_lines, &sil).as_slice(),
            "{name}: {view:?}"
        );
    }
    with_lines
}

fn real_topology(mesh: &Mesh) -> Topology {
    Topology::build(mesh, 1e-6)
}

#[test]
fn procedural_meshes_match_the_brute_force() {
    for (name, mesh) in [
        ("sphere", uv_sphere(90, 180)),
        ("torus", torus(1.0, 0.3, 160, 64)),
        ("knot", torus_knot(2, 3, 400, 24)),
        ("blob", blob(120)),
    ] {
        let topo = real_topology(&mesh);
        let views = views(&mesh, &topo, name.len() as u64 * 7919, 140);
        let lit = check(name, &mesh, &topo, &views);
        assert!(lit > views.len() / 2, "{name}: only {lit} views with lines");
    }
}

#[test]
fn open_mesh_matches_the_brute_force() {
    // A bumpy open sheet (a heightfield grid) and a sphere with its top cap removed.
    let mut sheet = grid(120);
    for p in &mut sheet.positions {
        p.z = 3.0 * (0.11 * p.x).sin() * (0.07 * p.y).cos();
    }
    let topo = build_topology(&sheet);
    check("sheet", &sheet, &topo, &views(&sheet, &topo, 11, 120));

    let mut cup = uv_sphere(60, 120);
    let keep: Vec<[u32; 3]> = cup
        .indices
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&i| cup.positions[i as usize].z < 0.6))
        .collect();
    cup.material_ids.truncate(keep.len());
    cup.indices = keep;
    let topo = real_topology(&cup);
    assert!(topo.boundary_edge_count() > 0);
    check("cup", &cup, &topo, &views(&cup, &topo, 12, 120));
}

#[test]
fn non_manifold_fins_match_the_brute_force() {
    // A bumpy grid with fins standing on many of its interior edges (3 faces per such edge),
    // spread over several clusters.
    let n = 60;
    let mut mesh = grid(n);
    for p in &mut mesh.positions {
        p.z = 0.5 * (0.3 * p.x).sin() * (0.2 * p.y).cos();
    }
    let w = n + 1;
    for i in (1..n).step_by(3) {
        for j in (0..n).step_by(4) {
            let (a, b) = (i * w + j, i * w + j + 1);
            let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            let top = mesh.positions.len() as u32;
            mesh.positions
                .push((pa + pb) * 0.5 + Vec3::new(0.0, 0.3 * (j % 3) as f32 - 0.3, 1.0));
            mesh.indices.push([a, b, top]);
            mesh.material_ids.push(0);
        }
    }
    let topo = build_topology(&mesh);
    assert!(topo.non_manifold_edge_count() > 100);
    let views = views(&mesh, &topo, 13, 140);
    let lit = check("fins", &mesh, &topo, &views);
    assert!(lit > views.len() / 2);
}

#[test]
fn degenerate_faces_and_odd_normals_match_the_brute_force() {
    // Collapsed and NaN faces scattered over a blob, and face normals of assorted lengths (the
    // topology's fields are public; the facing rule uses them as given).
    let mut mesh = blob(80);
    let nan = mesh.positions.len() as u32;
    mesh.positions.push(Vec3::NAN);
    for (k, t) in mesh.indices.iter_mut().enumerate() {
        match k % 997 {
            0 => t[1] = t[0],
            1 => t[2] = nan,
            _ => {}
        }
    }
    let mut topo = build_topology(&mesh);
    check("degenerate", &mesh, &topo, &views(&mesh, &topo, 14, 70));
    for (k, n) in topo.face_normals.iter_mut().enumerate() {
        *n *= [1.0, 3.5, 1e-3, 0.7, 1e3][k % 5];
    }
    check("scaled normals", &mesh, &topo, &views(&mesh, &topo, 15, 70));
}

#[test]
fn eyes_next_to_a_tilted_plane_match_the_brute_force() {
    // A flat, tilted, far-from-origin sheet (its f32 corners are off the exact plane by their
    // rounding) seen from eyes at 1e-7 .. 1e-2 of its size from its plane, on both sides, and
    // along it: facing values are at the level of the f32 rounding, where only the margins
    // keep the cluster tests exact.
    let n = 80;
    let mut sheet = grid(n);
    let (u, v) = (
        Vec3::new(2.0, -1.0, 0.0).normalize(),
        Vec3::new(1.0, 2.0, -5.0).normalize(),
    );
    let origin = Vec3::new(310.7, -127.3, 911.1);
    for p in &mut sheet.positions {
        *p = origin + u * (p.x * 1.37) + v * (p.y * 1.37);
    }
    let topo = build_topology(&sheet);
    let normal = u.cross(v).normalize();
    let mut rng = Rng(29);
    let mut views = Vec::new();
    for k in 0..200 {
        let at = origin + u * rng.range(-20.0, 130.0) + v * rng.range(-20.0, 130.0);
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let h = 110.0 * 10f32.powf(rng.range(-7.0, -2.0)) * side;
        views.push(Viewpoint::Perspective {
            eye: at + normal * h,
        });
        views.push(Viewpoint::Orthographic {
            dir_to_eye: (normal * h * 1e-3 + u * rng.range(-1.0, 1.0)).normalize(),
        });
    }
    check("tilted sheet", &sheet, &topo, &views);
}

#[test]
fn malformed_topologies_match_the_brute_force() {
    // The topology's fields are public: edges repeated many times over one face pair (more
    // than a cluster's edge groups and runs hold), an edge naming one face twice, edges
    // without faces and with four.
    let mesh = blob(40);
    let mut topo = build_topology(&mesh);
    let nf = mesh.indices.len() as u32;
    let add = |topo: &mut Topology, faces: &[u32]| {
        topo.edges.push([0, 1]);
        topo.edge_faces.extend_from_slice(faces);
        topo.edge_face_start.push(topo.edge_faces.len() as u32);
    };
    for _ in 0..1500 {
        add(&mut topo, &[0, 1]);
        add(&mut topo, &[3, nf - 2]);
    }
    for faces in [
        &[5, 5][..],
        &[],
        &[7, 8, nf / 2, nf - 1],
        &[nf / 3, 2 * nf / 3],
    ] {
        add(&mut topo, faces);
    }
    let views = views(&mesh, &topo, 23, 60);
    let lit = check("malformed", &mesh, &topo, &views);
    assert!(lit > views.len() / 2);
}

#[test]
fn clusters_skip_most_faces_of_a_smooth_mesh() {
    // The point of the clusters: seen from outside, a smooth mesh's faces are mostly decided a
    // cluster at a time. (Bounds: the silhouette band of a sphere is thin.)
    let mesh = uv_sphere(300, 600);
    let topo = real_topology(&mesh);
    let mut ex = LineExtractor::new();
    // Clusters now (a first frame would be extracted without them).
    ex.prepare_static(&mesh, &topo, &sil_only()).unwrap();
    for view in [
        Viewpoint::Orthographic {
            dir_to_eye: Vec3::new(0.3, 0.5, 0.8),
        },
        Viewpoint::Perspective {
            eye: Vec3::new(2.0, -3.0, 1.0),
        },
    ] {
        let lines = ex.extract(&mesh, &topo, &view, &sil_only()).unwrap().len();
        let s = ex.stats();
        assert!(lines > 0);
        // From 3.7 radii a third of the sphere faces the eye; orthographic, a half.
        assert!(s.front_clusters > s.clusters / 4, "{view:?}: {s:?}");
        assert!(s.back_clusters > s.clusters / 4, "{view:?}: {s:?}");
        assert!(s.mixed_clusters * 10 < s.clusters, "{view:?}: {s:?}");
        assert!(
            s.faces_tested * 5 < mesh.indices.len(),
            "{view:?}: {s:?} of {} faces",
            mesh.indices.len()
        );
    }
}

#[test]
fn rebuilds_when_the_mesh_changes() {
    // Two meshes through one extractor, back and forth: the clusters follow the buffers.
    let (a, b) = (blob(40), torus(1.0, 0.4, 80, 40));
    let (ta, tb) = (real_topology(&a), real_topology(&b));
    let mut ex = LineExtractor::new();
    let view = Viewpoint::Perspective {
        eye: Vec3::new(2.0, 1.0, 3.0),
    };
    for _ in 0..2 {
        for (m, t) in [(&a, &ta), (&b, &tb)] {
            let got: Vec<u32> = ex
                .extract(m, t, &view, &sil_only())
                .unwrap()
                .iter()
                .map(|l| l.edge)
                .collect();
            assert_eq!(got, brute_force_silhouettes(m, t, &view).unwrap());
        }
    }
}

#[test]
fn real_models_match_the_brute_force() {
    for name in [
        "stanford-bunny.obj",
        "Armadillo.ply",
        "armadillo-loop1.ply",
        "fandisk.obj",
    ] {
        let Some(path) = inkshade_testkit::model(name) else {
            continue;
        };
        let loaded = inkshade_core::io::load(&path).unwrap();
        let prepared = prepare(loaded.mesh, &PrepareOptions::default()).unwrap();
        let random = if prepared.mesh.indices.len() > 1_000_000 {
            28
        } else {
            56
        };
        let views = views(&prepared.mesh, &prepared.topology, 17, random);
        let lit = check(name, &prepared.mesh, &prepared.topology, &views);
        assert!(lit > views.len() / 2, "{name}: only {lit} views with lines");
    }
}

#[test]
fn tiny_meshes_match_the_brute_force() {
    // Fewer faces than one cluster, one face, and none.
    let tri = mesh_from(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2], [0, 2, 1]],
    );
    let small = uv_sphere(4, 6);
    for (name, mesh) in [("two-sided triangle", tri), ("small sphere", small)] {
        let topo = build_topology(&mesh);
        check(name, &mesh, &topo, &views(&mesh, &topo, 19, 40));
    }
    let empty = Mesh::default();
    let topo = build_topology(&empty);
    let mut ex = LineExtractor::new();
    let view = Viewpoint::Orthographic {
        dir_to_eye: Vec3::Z,
    };
    assert!(
        ex.extract(&empty, &topo, &view, &sil_only())
            .unwrap()
            .is_empty()
    );
    assert_eq!(ex.stats().clusters, 0);
}

/// A slow orbit (`steps` views, `step_deg` apart) around `mesh`, perspective or parallel, with
/// a slight wobble in height so faces cross the grazing band in both directions.
fn orbit(mesh: &Mesh, steps: usize, step_deg: f32, ortho: bool) -> Vec<Viewpoint> {
    let (c, r) = bounds(mesh);
    (0..steps)
        .map(|k| {
            let a = (k as f32 * step_deg).to_radians();
            let y = 0.3 * (k as f32 * 0.37).sin();
            let dir = Vec3::new(a.sin(), y, a.cos()).normalize();
            if ortho {
                Viewpoint::Orthographic { dir_to_eye: dir }
            } else {
                Viewpoint::Perspective {
                    eye: c + dir * r * 2.5,
                }
            }
        })
        .collect()
}

/// Edges in exactly one of two sorted sets.
fn changed(a: &[u32], b: &[u32]) -> usize {
    a.iter().filter(|e| b.binary_search(e).is_err()).count()
        + b.iter().filter(|e| a.binary_search(e).is_err()).count()
}

/// Runs `views` in order through one extractor with hysteresis `deg` and checks every frame
/// against the reference; returns the silhouette edges that changed between consecutive
/// frames, summed, with and without hysteresis, and how many frames differed from plain Eq. 6.
fn check_history(
    name: &str,
    mesh: &Mesh,
    topo: &Topology,
    views: &[Viewpoint],
    deg: f32,
) -> (usize, usize, usize) {
    let opts = {
        let mut o = sil_only();
        o.facing_hysteresis_deg = deg;
        o
    };
    let sin_h = opts.hysteresis_sin();
    let mut ex = LineExtractor::new();
    let mut history = Vec::new();
    let (mut prev, mut prev_plain): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    let (mut flips, mut flips_plain, mut differs) = (0, 0, 0);
    for (i, view) in views.iter().enumerate() {
        let want =
            brute_force_silhouettes_with_history(mesh, topo, view, sin_h, &mut history).unwrap();
        let got: Vec<u32> = ex
            .extract(mesh, topo, view, &opts)
            .unwrap()
            .iter()
            .map(|l| l.edge)
            .collect();
        assert!(
            got == want,
            "{name} ({deg} deg): frame {i} {view:?}: {} edges, reference {}, {} differ",
            got.len(),
            want.len(),
            changed(&got, &want)
        );
        let plain = brute_force_silhouettes(mesh, topo, view).unwrap();
        if i == 0 {
            assert_eq!(got, plain, "{name}: the first frame is plain Eq. 6");
        } else {
            flips += changed(&prev, &got);
            flips_plain += changed(&prev_plain, &plain);
        }
        differs += usize::from(got != plain);
        prev = got;
        prev_plain = plain;
    }
    (flips, flips_plain, differs)
}

#[test]
fn hysteresis_matches_its_reference_and_steadies_the_silhouette() {
    for (name, mesh) in [
        ("sphere", uv_sphere(60, 120)),
        ("knot", torus_knot(2, 3, 400, 24)),
        ("blob", blob(120)),
    ] {
        let topo = real_topology(&mesh);
        for ortho in [false, true] {
            let views = orbit(&mesh, 48, 0.5, ortho);
            let (flips_off, plain, differs_off) = check_history(name, &mesh, &topo, &views, 0.0);
            assert_eq!(flips_off, plain, "{name}: off is plain Eq. 6");
            assert_eq!(differs_off, 0);
            for deg in [2.0, 8.0] {
                let (flips, plain, differs) = check_history(name, &mesh, &topo, &views, deg);
                eprintln!(
                    "{name} ortho={ortho} {deg} deg: {flips} silhouette edge changes over {} \
                     frames ({plain} without hysteresis), {differs} frames differ from Eq. 6",
                    views.len()
                );
                assert!(
                    differs > 0,
                    "{name}: hysteresis {deg} never changed anything"
                );
                assert!(
                    flips < plain,
                    "{name}: hysteresis {deg} did not steady the silhouette ({flips} >= {plain})"
                );
            }
        }
        // Random jumps (close, inside, grazing, non-finite) against the reference too.
        let jumps = views(&mesh, &topo, 4242, 60);
        check_history(name, &mesh, &topo, &jumps, 5.0);
    }
}

#[test]
fn hysteresis_on_real_models_matches_its_reference() {
    for name in ["stanford-bunny.obj", "fandisk.obj"] {
        let Some(path) = inkshade_testkit::model(name) else {
            continue;
        };
        let loaded = inkshade_core::io::load(&path).unwrap();
        let prepared = prepare(loaded.mesh, &PrepareOptions::default()).unwrap();
        let views = orbit(&prepared.mesh, 24, 1.0, false);
        let (flips, plain, _) =
            check_history(name, &prepared.mesh, &prepared.topology, &views, 3.0);
        eprintln!("{name}: 3 deg: {flips} silhouette edge changes ({plain} without)");
        assert!(flips < plain, "{name}: {flips} >= {plain}");
    }
}

#[test]
fn reset_history_makes_the_next_frame_plain() {
    let mesh = blob(120);
    let topo = real_topology(&mesh);
    let opts = {
        let mut o = sil_only();
        o.facing_hysteresis_deg = 10.0;
        o
    };
    let views = orbit(&mesh, 12, 2.0, false);
    let mut ex = LineExtractor::new();
    let mut sticky = false;
    for view in &views {
        let got = ex.extract(&mesh, &topo, view, &opts).unwrap().to_vec();
        let plain: Vec<LineEdge> = brute_force_silhouettes(&mesh, &topo, view)
            .unwrap()
            .into_iter()
            .map(|edge| LineEdge {
                edge,
                kinds: LineKinds::SILHOUETTE,
            })
            .collect();
        sticky |= got != plain;
        ex.reset_history();
        let fresh = ex.extract(&mesh, &topo, view, &opts).unwrap();
        assert_eq!(fresh, plain.as_slice());
    }
    assert!(sticky, "10 deg of hysteresis never kept a facing");
}
