//! Exact hidden-line removal, band polygons and SVG output, checked against analytic answers.

use glam::{Vec2, Vec3, Vec4};
use inkshade_core::bands::{
    BandError, BandField, BandOptions, BandSpec, band_polygons, signed_area,
};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{SpecularModel, specular_dot};
use inkshade_core::lines::{
    Chainer, LineExtractor, LineKinds, LineOptions, StrokeRange, StrokeSet, Viewpoint,
};
use inkshade_core::mesh::{Material, Mesh};
use inkshade_core::procedural;
use inkshade_core::svg::{
    BandLayer, HiddenLines, LineMode, Polyline, SvgOptions, pen_up_travel, plot_order, render_svg,
};
use inkshade_core::topology::Topology;
use inkshade_core::visibility::{Pieces, Visibility, VisibilityOptions};
use inkshade_core::{PrepareOptions, prepare};

/// Pixels per model unit of [`ortho_z`].
const SCALE: f32 = 100.0;
const W: f32 = 1024.0;

/// Orthographic view down -Z (eye toward +Z): x right, y down, 100 px per unit, origin centred.
fn ortho_z(p: Vec3) -> Option<Vec3> {
    Some(Vec3::new(
        W / 2.0 + SCALE * p.x,
        W / 2.0 - SCALE * p.y,
        -p.z,
    ))
}

const VIEW_Z: Viewpoint = Viewpoint::Orthographic {
    dir_to_eye: Vec3::Z,
};

fn translate(mut m: Mesh, by: Vec3, scale: f32) -> Mesh {
    for p in &mut m.positions {
        *p = *p * scale + by;
    }
    m
}

fn combine(parts: &[Mesh]) -> Mesh {
    let mut out = Mesh::default();
    for m in parts {
        let base = out.positions.len() as u32;
        out.positions.extend_from_slice(&m.positions);
        out.indices
            .extend(m.indices.iter().map(|t| t.map(|i| i + base)));
    }
    out.material_ids = vec![0; out.indices.len()];
    out.materials = vec![Material::default()];
    out
}

/// A thin strip in the plane `z` facing +Z, from x = -3 to 3, whose top edge is at `y = top`.
/// Its top edge runs from vertex 3 to vertex 2.
fn strip(top: f32, z: f32) -> Mesh {
    Mesh {
        positions: vec![
            Vec3::new(-3.0, top - 0.1, z),
            Vec3::new(3.0, top - 0.1, z),
            Vec3::new(3.0, top, z),
            Vec3::new(-3.0, top, z),
        ],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Mesh::default()
    }
}

/// A one-segment stroke along the topology edge between mesh vertices `a` and `b`.
fn segment_stroke(topo: &Topology, a: u32, b: u32) -> StrokeSet {
    let (wa, wb) = (topo.weld[a as usize], topo.weld[b as usize]);
    let key = [wa.min(wb), wa.max(wb)];
    let e = topo
        .edges
        .iter()
        .position(|&e| e == key)
        .expect("the strip edge is in the topology") as u32;
    StrokeSet {
        vertices: vec![wa, wb],
        edges: vec![e],
        strokes: vec![StrokeRange {
            start: 0,
            len: 2,
            edge_start: 0,
            closed: false,
            kind: LineKinds::BOUNDARY,
        }],
        ..StrokeSet::default()
    }
}

fn split(mesh: &Mesh, set: &StrokeSet, opts: &VisibilityOptions) -> Pieces {
    let topo = Topology::build(mesh, 1e-6);
    split_with(mesh, &topo, set, ortho_z, &VIEW_Z, opts)
}

fn split_with(
    mesh: &Mesh,
    topo: &Topology,
    set: &StrokeSet,
    project: impl Fn(Vec3) -> Option<Vec3> + Sync,
    view: &Viewpoint,
    opts: &VisibilityOptions,
) -> Pieces {
    let bvh = Bvh::build(mesh);
    let mut out = Pieces::default();
    Visibility::new()
        .split(&bvh, topo, set, &[], project, view, opts, &mut out)
        .expect("visibility");
    out
}

/// `(qi, first x px, last x px)` of each piece.
fn summary(p: &Pieces) -> Vec<(u32, f32, f32)> {
    (0..p.pieces.len())
        .map(|i| {
            let pts = p.piece_points(i);
            let x = |q: Vec3| ortho_z(q).map_or(f32::NAN, |s| s.x);
            (p.pieces[i].qi, x(pts[0]), x(pts[pts.len() - 1]))
        })
        .collect()
}

fn assert_pieces(got: &[(u32, f32, f32)], want: &[(u32, f32, f32)], tol: f32) {
    assert_eq!(got.len(), want.len(), "pieces {got:?}, expected {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g.0, w.0, "qi of {g:?}, expected {w:?}");
        assert!(
            (g.1 - w.1).abs() < tol && (g.2 - w.2).abs() < tol,
            "piece {g:?}, expected {w:?} within {tol} px"
        );
    }
}

#[test]
fn segment_behind_sphere_splits_at_the_outline() {
    // Sphere of radius 1 at the origin; the segment y = 0.3, z = -2 is hidden where
    // |x| < sqrt(1 - 0.3²).
    let mesh = combine(&[procedural::uv_sphere(64, 128), strip(0.3, -2.0)]);
    let base = procedural::uv_sphere(64, 128).positions.len() as u32;
    let topo = Topology::build(&mesh, 1e-6);
    let set = segment_stroke(&topo, base + 3, base + 2);
    let pieces = split(&mesh, &set, &VisibilityOptions::default());
    let x0 = (1.0f32 - 0.09).sqrt();
    let px = |x: f32| W / 2.0 + SCALE * x;
    assert_pieces(
        &summary(&pieces),
        &[
            (0, px(-3.0), px(-x0)),
            (1, px(-x0), px(x0)),
            (0, px(x0), px(3.0)),
        ],
        0.5,
    );
    // Split points are shared between neighbouring pieces.
    assert_eq!(
        pieces.piece_points(0).last(),
        pieces.piece_points(1).first()
    );
}

#[test]
fn sphere_in_front_of_a_cube_edge_splits_it_at_the_outline() {
    // The scene, with the real line extractor: a sphere (r = 1, at the origin) in front
    // of a cube whose front face is the plane z = -2 and whose top front edge runs along
    // y = 0.3 from x = -3 to 3. Seen along -Z, the cube's side faces are exactly edge-on, so
    // the front face's outline is a silhouette, and the ray from the top edge toward the eye
    // grazes the top face: the self-occlusion case the ray epsilon must not misjudge. The edge
    // is hidden exactly where |x| < sqrt(1 - 0.3²).
    let cube = translate(
        procedural::cube(),
        Vec3::new(0.0, 0.3 - 3.0, -2.0 - 3.0),
        3.0,
    );
    let mesh = combine(&[procedural::uv_sphere(64, 128), cube]);
    let topo = Topology::build(&mesh, 1e-6);
    let set = strokes_for(&mesh, &topo, &VIEW_Z, &LineOptions::default());
    let pieces = split_with(
        &mesh,
        &topo,
        &set,
        ortho_z,
        &VIEW_Z,
        &VisibilityOptions::default(),
    );
    let on_edge = |p: Vec3| (p.y - 0.3).abs() < 1e-4 && (p.z + 2.0).abs() < 1e-4;
    let px = |x: f32| W / 2.0 + SCALE * x;
    // Split points: piece ends on the edge, away from the cube's corners.
    let mut splits = Vec::new();
    // The qi of the piece that runs over each probe x along the edge.
    let probes = [-2.5f32, -1.2, -0.5, 0.0, 0.5, 1.2, 2.5];
    let mut qi_at = vec![None; probes.len()];
    for i in 0..pieces.pieces.len() {
        let pts = pieces.piece_points(i);
        for end in [pts[0], pts[pts.len() - 1]] {
            if on_edge(end) && end.x.abs() < 2.9 {
                splits.push(px(end.x));
            }
        }
        for w in pts.windows(2) {
            if !(on_edge(w[0]) && on_edge(w[1])) {
                continue;
            }
            let (lo, hi) = (w[0].x.min(w[1].x), w[0].x.max(w[1].x));
            for (k, &x) in probes.iter().enumerate() {
                if lo <= x && x <= hi {
                    qi_at[k] = Some(pieces.pieces[i].qi);
                }
            }
        }
    }
    splits.sort_by(f32::total_cmp);
    splits.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
    let x0 = (1.0f32 - 0.09).sqrt();
    eprintln!(
        "cube edge behind the sphere: split at {splits:?} px, expected {:?} px",
        [px(-x0), px(x0)]
    );
    assert_eq!(splits.len(), 2, "split points {splits:?}");
    for (got, want) in splits.iter().zip([px(-x0), px(x0)]) {
        assert!(
            (got - want).abs() < 0.5,
            "split at {got} px, expected {want} px within 0.5 px"
        );
    }
    let want = [0, 0, 1, 1, 1, 0, 0].map(Some);
    assert_eq!(qi_at, want, "qi along the edge at x = {probes:?}");
}

#[test]
fn qi_counts_two_spheres() {
    // Sphere A (r = 1) at z = 0 and sphere B (r = 1.5) at z = 3, both in front of the segment:
    // qi 2 where both cover it, 1 where only B does.
    let mesh = combine(&[
        procedural::uv_sphere(64, 128),
        translate(
            procedural::uv_sphere(64, 128),
            Vec3::new(0.0, 0.0, 3.0),
            1.5,
        ),
        strip(0.3, -2.0),
    ]);
    let base = 2 * procedural::uv_sphere(64, 128).positions.len() as u32;
    let topo = Topology::build(&mesh, 1e-6);
    let set = segment_stroke(&topo, base + 3, base + 2);
    let pieces = split(&mesh, &set, &VisibilityOptions::default());
    let (a, b) = ((1.0f32 - 0.09).sqrt(), (2.25f32 - 0.09).sqrt());
    let px = |x: f32| W / 2.0 + SCALE * x;
    assert_pieces(
        &summary(&pieces),
        &[
            (0, px(-3.0), px(-b)),
            (1, px(-b), px(-a)),
            (2, px(-a), px(a)),
            (1, px(a), px(b)),
            (0, px(b), px(3.0)),
        ],
        0.5,
    );
    // Without exact counting, hidden pieces report "at least one".
    let fast = split(&mesh, &set, &{
        let mut o = VisibilityOptions::default();
        o.exact_qi = false;
        o
    });
    let qis: Vec<u32> = fast.pieces.iter().map(|p| p.qi).collect();
    assert_eq!(qis, [0, 1, 0]);
}

#[test]
fn ray_epsilon_is_relative_to_scene_size() {
    // A segment a distance d behind a plane: hidden when d is well above
    // ray_epsilon * diagonal, visible (not self-occluded) well below it, at any scale.
    let opts = VisibilityOptions::default();
    for scale in [1e-3f32, 1.0, 1e3] {
        for (factor, hidden) in [(20.0f32, true), (0.2, false)] {
            let plane = Mesh {
                positions: vec![
                    Vec3::new(-4.0, -4.0, 0.0),
                    Vec3::new(4.0, -4.0, 0.0),
                    Vec3::new(4.0, 4.0, 0.0),
                    Vec3::new(-4.0, 4.0, 0.0),
                ],
                indices: vec![[0, 1, 2], [0, 2, 3]],
                ..Mesh::default()
            };
            let probe = strip(0.3, 0.0);
            let mesh0 = combine(&[plane, probe]);
            let diag = {
                let b = mesh0.bounds().unwrap();
                b.diagonal()
            };
            let d = factor * opts.ray_epsilon * diag;
            let mut mesh = mesh0.clone();
            for p in &mut mesh.positions[4..] {
                p.z = -d;
            }
            let mesh = translate(mesh, Vec3::ZERO, scale);
            let topo = Topology::build(&mesh, 0.0);
            let set = segment_stroke(&topo, 4 + 3, 4 + 2);
            let project = |p: Vec3| ortho_z(p / scale);
            let pieces = split_with(&mesh, &topo, &set, project, &VIEW_Z, &opts);
            let qis: Vec<u32> = pieces.pieces.iter().map(|p| p.qi).collect();
            assert_eq!(
                qis,
                [u32::from(hidden)],
                "scale {scale}, distance {factor} x epsilon"
            );
        }
    }
}

fn camera_for(mesh: &Mesh, yaw: f32, pitch: f32, ortho: bool) -> Camera {
    let params = {
        let mut o = CameraParams::default();
        o.yaw_deg = yaw;
        o.pitch_deg = pitch;
        o.ortho = ortho;
        o
    };
    Camera::frame(mesh.bounds().unwrap(), &params, 800, 600)
}

fn viewpoint(cam: &Camera) -> Viewpoint {
    if cam.ortho {
        Viewpoint::Orthographic {
            dir_to_eye: cam.forward_to_eye(),
        }
    } else {
        Viewpoint::Perspective { eye: cam.eye }
    }
}

fn cam_project(cam: &Camera) -> impl Fn(Vec3) -> Option<Vec3> + Sync + '_ {
    |p| {
        let q = cam.project(p);
        (q.is_finite() && (0.0..=1.0).contains(&q.z)).then_some(q)
    }
}

fn strokes_for(mesh: &Mesh, topo: &Topology, view: &Viewpoint, opts: &LineOptions) -> StrokeSet {
    let mut ex = LineExtractor::new();
    let lines = ex.extract(mesh, topo, view, opts).expect("lines").to_vec();
    let mut set = StrokeSet::default();
    Chainer::new().chain(&lines, topo, &mut set).expect("chain");
    set
}

#[test]
fn sphere_silhouette_is_fully_visible_from_any_direction() {
    let mesh = procedural::uv_sphere(24, 48);
    let topo = Topology::build(&mesh, 1e-6);
    let mut checked = 0;
    for (yaw, pitch) in [
        (0.0, 0.0),
        (30.0, 20.0),
        (75.0, -40.0),
        (123.0, 60.0),
        (200.0, 7.5),
    ] {
        for ortho in [true, false] {
            let cam = camera_for(&mesh, yaw, pitch, ortho);
            let view = viewpoint(&cam);
            let set = strokes_for(&mesh, &topo, &view, &LineOptions::default());
            assert!(!set.strokes.is_empty());
            let pieces = split_with(
                &mesh,
                &topo,
                &set,
                cam_project(&cam),
                &view,
                &VisibilityOptions::default(),
            );
            let hidden: Vec<_> = pieces.pieces.iter().filter(|p| p.qi > 0).collect();
            assert!(
                hidden.is_empty(),
                "yaw {yaw} pitch {pitch} ortho {ortho}: hidden pieces {hidden:?}"
            );
            assert_eq!(
                pieces.pieces.len(),
                set.strokes.len(),
                "yaw {yaw} pitch {pitch} ortho {ortho}: strokes were split"
            );
            checked += set.strokes.len();
        }
    }
    assert!(checked >= 10);
}

#[test]
fn torus_hides_part_of_its_far_silhouette() {
    // Seen from above at a slant, a torus's inner silhouette is partly hidden by its near rim:
    // some pieces are hidden, the rest visible, and every hidden piece is really occluded
    // (a ray from its middle toward the eye hits the mesh).
    let mesh = procedural::torus(1.0, 0.35, 96, 48);
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera_for(&mesh, 10.0, 25.0, false);
    let view = viewpoint(&cam);
    let set = strokes_for(&mesh, &topo, &view, &LineOptions::default());
    let pieces = split_with(
        &mesh,
        &topo,
        &set,
        cam_project(&cam),
        &view,
        &VisibilityOptions::default(),
    );
    let bvh = Bvh::build(&mesh);
    let (mut hidden, mut visible) = (0, 0);
    for (i, p) in pieces.pieces.iter().enumerate() {
        let pts = pieces.piece_points(i);
        let mid = pts[pts.len() / 2];
        let d = cam.eye - mid;
        let blocked = bvh.any_hit(mid, d.normalize(), 1e-3, d.length(), &[]);
        if p.qi > 0 {
            hidden += 1;
            assert!(blocked, "hidden piece {i} is not occluded");
        } else {
            visible += 1;
        }
    }
    assert!(
        hidden > 0 && visible > 0,
        "hidden {hidden} visible {visible}"
    );
}

/// Checks that `svg` is well-formed XML with an SVG root and returns the `d` of every path.
fn parse_svg(svg: &str) -> Vec<(String, bool)> {
    use quick_xml::Reader;
    use quick_xml::events::Event;
    let mut r = Reader::from_str(svg);
    r.config_mut().check_end_names = true;
    let mut paths = Vec::new();
    let mut saw_root = false;
    loop {
        match r.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.expect("attribute"))
                        .find(|a| a.key.as_ref() == k.as_bytes())
                        .map(|a| String::from_utf8(a.value.to_vec()).unwrap())
                };
                if name == "svg" {
                    saw_root = true;
                    assert_eq!(attr("xmlns").as_deref(), Some("http://www.w3.org/2000/svg"));
                    assert!(attr("viewBox").unwrap().starts_with("0 0 "));
                }
                if name == "path" {
                    let filled = attr("fill").is_some_and(|f| f != "none");
                    paths.push((attr("d").expect("path has d"), filled));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(saw_root);
    paths
}

/// Parses a path's `d`: `M` first, only M/L/Z commands, finite numbers, and (for fills) every
/// subpath closed with Z. Returns the number of subpaths.
fn check_d(d: &str, filled: bool) -> usize {
    assert!(d.starts_with('M'), "d does not start with M: {d:.60}");
    assert!(
        !d.contains("NaN") && !d.contains("inf"),
        "non-finite number in {d:.60}"
    );
    let mut subpaths = 0;
    for sub in d.split('M').skip(1) {
        subpaths += 1;
        let body = sub.trim();
        if filled {
            assert!(body.ends_with('Z'), "filled subpath not closed: {body:.60}");
        }
        let nums: Vec<f32> = body
            .replace(['L', 'Z'], " ")
            .split_whitespace()
            .map(|t| t.parse::<f32>().expect("a number"))
            .collect();
        assert!(
            nums.len() >= 4 && nums.len().is_multiple_of(2),
            "bad subpath {body:.60}"
        );
        assert!(nums.iter().all(|v| v.is_finite()));
    }
    subpaths
}

#[test]
fn svg_output_is_well_formed() {
    let models = [
        ("sphere", procedural::uv_sphere(32, 64)),
        ("cube", procedural::cube()),
        ("torus", procedural::torus(1.0, 0.35, 64, 32)),
    ];
    for (name, mesh) in models {
        let prepared = prepare(mesh, &PrepareOptions::default()).expect("prepare");
        let (mesh, topo) = (prepared.mesh, prepared.topology);
        let cam = camera_for(&mesh, 35.0, 25.0, false);
        let view = viewpoint(&cam);
        let lopts = {
            let mut o = LineOptions::default();
            o.types.crease = true;
            o
        };
        let set = strokes_for(&mesh, &topo, &view, &lopts);
        let light = Vec3::new(0.3, 0.8, 0.5).normalize();
        let normals = mesh.normals.clone().expect("prepared normals");
        let diffuse: Vec<f32> = normals.iter().map(|n| n.dot(light)).collect();
        let colors = [Vec4::new(0.2, 0.2, 0.3, 1.0), Vec4::new(0.9, 0.8, 0.7, 0.5)];
        let title = format!("{name} <test> & \"quotes\"");
        let bvh = Bvh::build(&mesh);
        for mode in [LineMode::Strokes, LineMode::Plotter] {
            let opts = {
                let mut o = SvgOptions::default();
                o.width = 800;
                o.height = 600;
                o.mode = mode;
                o.hidden = HiddenLines::Dashed;
                o.background = Some(Vec4::ONE);
                o.raster_png = Some(&[0x89, b'P', b'N', b'G']);
                o.title = Some(&title);
                o.bands = Some(BandLayer {
                    spec: BandSpec {
                        field: BandField::Vertex {
                            diffuse: &diffuse,
                            highlight: None,
                        },
                        thresholds: &[0.4],
                    },
                    colors: &colors,
                    options: BandOptions::default(),
                });
                o
            };
            let out = render_svg(&mesh, &topo, &bvh, &set, &cam, &opts, &[]).expect("render");
            assert!(out.svg.starts_with("<?xml"));
            assert!(out.svg.contains("data:image/png;base64,iVBORw"));
            let paths = parse_svg(&out.svg);
            assert!(out.visible_pieces > 0, "{name}: no visible lines");
            assert!(out.band_rings > 0, "{name}: no bands");
            let mut rings = 0;
            for (d, filled) in &paths {
                let n = check_d(d, *filled);
                if *filled && !d.is_empty() {
                    rings += n;
                }
            }
            assert!(rings >= out.band_rings, "{name}: band rings missing");
            if name == "torus" {
                assert!(out.hidden_pieces > 0, "torus shows no hidden lines");
                assert!(out.svg.contains("stroke-dasharray"));
            }
            if mode == LineMode::Plotter {
                let st = out.plotter.expect("plotter stats");
                assert!(st.travel_after_px <= st.travel_before_px + 1e-3, "{st:?}");
                assert!(paths.iter().filter(|p| !p.1).count() >= st.paths_out);
            }
        }
    }
}

#[test]
fn plotter_order_cuts_travel_and_merges_chains() {
    // Many short segments in a shuffled order.
    let mut seed = 0x9e37_79b9u32;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    let mut paths = Vec::new();
    for _ in 0..3000 {
        let a = Vec2::new(rnd(), rnd()) * 1000.0;
        let b = a + Vec2::new(rnd() - 0.5, rnd() - 0.5) * 10.0;
        paths.push(Polyline {
            points: vec![a, b],
            closed: false,
        });
    }
    let before = pen_up_travel(&paths);
    let (out, stats) = plot_order(paths, 0.05);
    assert_eq!(stats.travel_before_px, before);
    assert_eq!(stats.travel_after_px, pen_up_travel(&out));
    assert!(
        stats.travel_after_px < 0.1 * stats.travel_before_px,
        "{stats:?}"
    );
    assert_eq!(out.len(), 3000);

    // A polyline cut into pieces, shuffled and some reversed, merges back into one.
    let line: Vec<Vec2> = (0..101)
        .map(|i| Vec2::new(i as f32 * 5.0, (i as f32).sin() * 20.0))
        .collect();
    let mut pieces: Vec<Polyline> = line
        .windows(2)
        .enumerate()
        .map(|(i, w)| Polyline {
            points: if i % 3 == 0 {
                vec![w[1], w[0]]
            } else {
                w.to_vec()
            },
            closed: false,
        })
        .collect();
    pieces.reverse();
    pieces.swap(3, 70);
    let (merged, stats) = plot_order(pieces, 0.05);
    assert_eq!(merged.len(), 1, "{stats:?}");
    assert_eq!(merged[0].points.len(), 101);
    assert_eq!(stats.travel_after_px, 0.0);
    assert!(stats.travel_before_px > 100.0);
}

#[test]
fn lit_band_area_matches_the_projected_cap() {
    // Unit sphere, orthographic view and light both along +Z: the lit region L·n >= t is a cap
    // whose projection is a disc of radius sqrt(1 - t²); so is the Blinn highlight n·H >= h
    // (H = Z). Per-vertex scalars (interpolated linearly) and the exact per-pixel field must
    // both find it, the latter closer.
    let mesh = procedural::uv_sphere(128, 256);
    let normals = mesh.normals.clone().unwrap();
    let diffuse: Vec<f32> = normals.iter().map(|n| n.z).collect();
    let highlight: Vec<f32> = normals.iter().map(|n| n.z).collect();
    let bvh = Bvh::build(&mesh);
    for pixel in [false, true] {
        for t in [0.2f32, 0.5, 0.8] {
            let field = if pixel {
                BandField::Pixel {
                    normals: &normals,
                    light: Vec3::Z,
                    highlight: Some((SpecularModel::Blinn, 0.95)),
                }
            } else {
                BandField::Vertex {
                    diffuse: &diffuse,
                    highlight: Some((&highlight, 0.95)),
                }
            };
            let spec = BandSpec {
                field,
                thresholds: &[t],
            };
            let groups = band_polygons(
                &mesh,
                &bvh,
                &spec,
                ortho_z,
                &VIEW_Z,
                &BandOptions::default(),
            )
            .expect("bands");
            let area = |band: u32| -> f64 {
                groups
                    .iter()
                    .filter(|g| g.band == band)
                    .map(|g| g.area().abs())
                    .sum::<f64>()
                    / f64::from(SCALE * SCALE)
            };
            let pi = std::f64::consts::PI;
            // Per pixel, the only error left is the polygonal outline of the sphere and of
            // the iso-lines (sub-pixel chords).
            let tol = if pixel { 0.005 } else { 0.02 };
            let lit = area(1) + area(2);
            let expect_lit = pi * (1.0 - f64::from(t * t));
            assert!(
                (lit - expect_lit).abs() < tol * expect_lit,
                "pixel {pixel} t {t}: lit area {lit}, expected {expect_lit}"
            );
            let hl = area(2);
            let expect_hl = pi * (1.0 - 0.95f64 * 0.95);
            assert!(
                (hl - expect_hl).abs() < 1.5 * tol * expect_hl,
                "pixel {pixel}: highlight area {hl}, expected {expect_hl}"
            );
            let total = area(0) + lit;
            assert!((total - pi).abs() < 0.01 * pi, "total {total}");
            // Every ring is closed and at least a triangle; shared edges were merged (far fewer
            // rings than triangles).
            let rings: usize = groups.iter().map(|g| g.rings.len()).sum();
            assert!(rings < 200, "{rings} rings: shared edges did not cancel");
            for g in &groups {
                for r in &g.rings {
                    assert!(r.len() >= 3 && signed_area(r).is_finite());
                }
            }
        }
    }
}

#[test]
fn per_pixel_highlight_is_gated_by_the_light() {
    // Light straight behind the sphere (L = -Z), view along +Z: the Phong dot
    // R·v = 1 - 2 n.z² passes 0.9 in a rim near the silhouette, but there L·n < 0, so the
    // shader (and the per-pixel polygons) show no highlight; the ungated per-vertex field does.
    let mesh = procedural::uv_sphere(64, 128);
    let normals = mesh.normals.clone().unwrap();
    let bvh = Bvh::build(&mesh);
    let light = -Vec3::Z;
    let spec: Vec<f32> = normals
        .iter()
        .map(|n| specular_dot(SpecularModel::Phong, *n, light, Vec3::Z))
        .collect();
    let diffuse: Vec<f32> = normals.iter().map(|n| n.dot(light)).collect();
    let highlight_area = |field| {
        let spec = BandSpec {
            field,
            thresholds: &[0.5],
        };
        band_polygons(
            &mesh,
            &bvh,
            &spec,
            ortho_z,
            &VIEW_Z,
            &BandOptions::default(),
        )
        .expect("bands")
        .iter()
        .filter(|g| g.band == 2)
        .map(|g| g.area().abs())
        .sum::<f64>()
    };
    let gated = highlight_area(BandField::Pixel {
        normals: &normals,
        light,
        highlight: Some((SpecularModel::Phong, 0.9)),
    });
    let ungated = highlight_area(BandField::Vertex {
        diffuse: &diffuse,
        highlight: Some((&spec, 0.9)),
    });
    // Only slivers where rounding puts L·n a hair above 0 on the silhouette (n.z ≈ -4e-8).
    assert!(gated < 0.01, "gated highlight {gated} px²");
    assert!(ungated > 100.0, "ungated rim {ungated} px²");
}

#[test]
fn band_inputs_are_checked() {
    let mesh = procedural::uv_sphere(8, 16);
    let bvh = Bvh::build(&mesh);
    let normals = mesh.normals.clone().unwrap();
    let run = |field| {
        band_polygons(
            &mesh,
            &bvh,
            &BandSpec {
                field,
                thresholds: &[0.5],
            },
            ortho_z,
            &VIEW_Z,
            &BandOptions::default(),
        )
    };
    let short = run(BandField::Pixel {
        normals: &normals[1..],
        light: Vec3::Z,
        highlight: None,
    });
    assert!(
        matches!(
            short,
            Err(BandError::ScalarCount {
                name: "normals",
                ..
            })
        ),
        "{short:?}"
    );
    for light in [Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 1.0)] {
        let bad = run(BandField::Pixel {
            normals: &normals,
            light,
            highlight: None,
        });
        assert!(matches!(bad, Err(BandError::Light(_))), "{bad:?}");
    }
    // Any light length: it is normalized.
    let long = run(BandField::Pixel {
        normals: &normals,
        light: Vec3::Z * 4.0,
        highlight: Some((SpecularModel::Blinn, 0.9)),
    });
    let unit = run(BandField::Pixel {
        normals: &normals,
        light: Vec3::Z,
        highlight: Some((SpecularModel::Blinn, 0.9)),
    });
    assert_eq!(long, unit);
}

#[test]
fn occluded_bands_are_dropped() {
    // A small sphere behind a big one is hidden entirely; beside it, it shows fully.
    let big = procedural::uv_sphere(48, 96);
    for (offset, visible) in [
        (Vec3::new(0.0, 0.0, -3.0), false),
        (Vec3::new(3.0, 0.0, -3.0), true),
    ] {
        let small = translate(procedural::uv_sphere(48, 96), offset, 0.5);
        let mesh = combine(&[big.clone(), small]);
        let n_big = big.positions.len();
        // Scalar 1 on the small sphere, 0 on the big: band 1 is the small sphere's visible area.
        let s: Vec<f32> = (0..mesh.positions.len())
            .map(|i| if i >= n_big { 1.0 } else { 0.0 })
            .collect();
        let bvh = Bvh::build(&mesh);
        let spec = BandSpec {
            field: BandField::Vertex {
                diffuse: &s,
                highlight: None,
            },
            thresholds: &[0.5],
        };
        let groups = band_polygons(
            &mesh,
            &bvh,
            &spec,
            ortho_z,
            &VIEW_Z,
            &BandOptions::default(),
        )
        .unwrap();
        let area: f64 = groups
            .iter()
            .filter(|g| g.band == 1)
            .map(|g| g.area())
            .sum::<f64>()
            / f64::from(SCALE * SCALE);
        let disc = std::f64::consts::PI * 0.25;
        if visible {
            assert!((area - disc).abs() < 0.02 * disc, "area {area}");
        } else {
            assert!(area < 1e-3, "hidden sphere shows area {area}");
        }
    }
}

#[test]
fn models_from_disk() {
    let Some(path) = inkshade_testkit::model("stanford-bunny.obj") else {
        return;
    };
    let loaded = inkshade_core::load(&path).expect("load bunny");
    let prepared = prepare(loaded.mesh, &PrepareOptions::default()).expect("prepare");
    let (mesh, topo) = (prepared.mesh, prepared.topology);
    let cam = camera_for(&mesh, 20.0, 10.0, false);
    let view = viewpoint(&cam);
    let set = strokes_for(&mesh, &topo, &view, &LineOptions::default());
    let opts = {
        let mut o = SvgOptions::default();
        o.width = 800;
        o.height = 600;
        o.hidden = HiddenLines::Dashed;
        o
    };
    let bvh = Bvh::build(&mesh);
    let out = render_svg(&mesh, &topo, &bvh, &set, &cam, &opts, &[]).unwrap();
    let paths = parse_svg(&out.svg);
    for (d, filled) in &paths {
        check_d(d, *filled);
    }
    assert!(
        out.visible_pieces > 10 && out.hidden_pieces > 0,
        "visible {} hidden {}",
        out.visible_pieces,
        out.hidden_pieces
    );
}
