//! Line sets: parsing (every error names the key, the line and the valid values), presets,
//! selection, width units, and the SVG groups.

use glam::Vec4;
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::ShadingParams;
use inkshade_core::line_sets::LineSetPass;
use inkshade_core::lines::LineKinds;
use inkshade_core::linework::Linework;
use inkshade_core::mesh::{Material, Mesh};
use inkshade_core::procedural::cube;
use inkshade_core::style::{
    LineSet, LineStyle, PRESETS, SetVisibility, SetWidth, Style, WidthFrom, WidthUnits,
};
use inkshade_core::svg::{HiddenLines, SvgOptions, render_svg, render_svg_sets};
use inkshade_core::topology::Topology;

fn camera(mesh: &Mesh, w: u32, h: u32) -> Camera {
    let params = {
        let mut o = CameraParams::default();
        o.yaw_deg = 30.0;
        o.pitch_deg = 20.0;
        o
    };
    Camera::frame(mesh.bounds().expect("bounds"), &params, w, h)
}

/// `text` must fail to parse with a message holding every one of `needles`.
fn refused(text: &str, needles: &[&str]) {
    let err = Style::from_toml(text, "sets.toml")
        .expect_err(text)
        .to_string();
    for n in needles {
        assert!(
            err.contains(n),
            "`{n}` missing from: {err}\n--- for:\n{text}"
        );
    }
}

#[test]
fn every_bad_set_field_names_the_key_the_line_and_the_valid_values() {
    let head = "[lines]\nenabled = true\n\n[[lines.set]]\nname = \"a\"\n";
    // Line 6 is the first line after `head`.
    refused(
        &format!("{head}widht = 2\n"),
        &["widht", "line 6", "width", "visibility", "dash"],
    );
    refused(
        &format!("{head}types = [\"silhouette\", \"contuor\"]\n"),
        &[
            "types",
            "contuor",
            "line 6",
            "silhouette, boundary, crease, material",
        ],
    );
    refused(
        &format!("{head}types = []\n"),
        &["types", "line 6", "silhouette"],
    );
    refused(
        &format!("{head}visibility = \"hiden\"\n"),
        &["visibility", "hiden", "line 6", "visible", "hidden", "all"],
    );
    refused(
        &format!("{head}width_from = \"dark\"\n"),
        &["width_from", "line 6", "darkness", "constant", "depth"],
    );
    refused(
        &format!("{head}width = [4.0, 1.0]\n"),
        &["width", "line 6", "min", "max"],
    );
    refused(
        &format!("{head}width = -1\n"),
        &["width", "line 6", "(0, 256]"],
    );
    refused(
        &format!("{head}width = \"thick\"\n"),
        &["width", "line 6", "[min, max]"],
    );
    refused(
        &format!("{head}dash = [4.0, 0.0]\n"),
        &["dash", "line 6", "[on, off]"],
    );
    refused(
        &format!("{head}opacity = 1.5\n"),
        &["opacity", "line 6", "[0, 1]"],
    );
    refused(
        &format!("{head}taper = -2\n"),
        &["taper", "line 6", "[0, 4096]"],
    );
    refused(
        &format!("{head}color = [1.0, 0.0, 0.0, 2.0]\n"),
        &["color", "line 6", "alpha"],
    );
    refused(
        "[lines]\nunits = \"inches\"\n",
        &["units", "line 2", "reference", "px"],
    );
}

#[test]
fn presets_with_sets_round_trip_through_the_parser() {
    for name in ["technical", "sketch"] {
        let text = PRESETS
            .iter()
            .find(|p| p.0 == name)
            .map(|p| p.2)
            .expect("preset");
        let style = Style::from_toml(text, name).expect("preset parses");
        assert!(style.lines.sets.len() >= 2, "{name} has sets");
        let back = Style::from_toml(&style.to_toml(), name).expect("printed style parses");
        assert_eq!(style, back, "{name}");
    }
    let t = Style::load("technical").expect("technical");
    let sets = t.lines.effective_sets();
    let hidden = sets
        .iter()
        .find(|(_, s)| s.visibility == SetVisibility::Hidden)
        .expect("a hidden set");
    assert!(hidden.1.dash.is_some(), "hidden lines are dashed");
    let outline = sets
        .iter()
        .find(|(_, s)| {
            s.types.contains(LineKinds::SILHOUETTE) && s.visibility == SetVisibility::Visible
        })
        .expect("an outline set");
    let crease = sets
        .iter()
        .find(|(_, s)| {
            s.types.contains(LineKinds::CREASE) && s.visibility == SetVisibility::Visible
        })
        .expect("a crease set");
    assert!(
        outline.1.width.min_max().0 > crease.1.width.min_max().1,
        "outlines are bolder"
    );
    assert_eq!(crease.1.width_from, WidthFrom::Constant);
}

#[test]
fn sets_draw_in_order_and_ties_keep_file_order() {
    let mut l = LineStyle::default();
    for (name, order) in [("c", 2), ("a", 0), ("b", 0)] {
        l.sets.push({
            let mut s = LineSet::default();
            s.name = name.to_owned();
            s.order = order;
            s
        });
    }
    let names: Vec<String> = l
        .effective_sets()
        .into_iter()
        .map(|(_, s)| s.name)
        .collect();
    assert_eq!(names, ["a", "b", "c"]);
}

fn two_material_cube() -> Mesh {
    let mut m = cube();
    m.materials = vec![
        Material {
            name: "paint".to_owned(),
            ..Material::default()
        },
        Material {
            name: "metal_dark".to_owned(),
            ..Material::default()
        },
    ];
    // Faces 0..6 (the first three sides) metal, the rest paint.
    m.material_ids = (0..m.indices.len() as u32)
        .map(|f| u32::from(f < 6))
        .collect();
    m.objects = vec!["crate".to_owned()];
    m
}

#[test]
fn the_implicit_set_is_exactly_the_single_style_output() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 640, 1024);
    let shading = ShadingParams::default();
    let mut style = LineStyle::default();
    style.crease = true;
    style.material = true;
    let mut lw = Linework::new();
    let want = lw
        .frame(&mesh, &topo, &cam, &shading, &style)
        .expect("linework")
        .clone();
    let mut pass = LineSetPass::new();
    let sets = pass
        .frame(&mesh, &topo, &cam, &shading, &style)
        .expect("sets");
    assert_eq!(sets.len(), 1);
    assert_eq!(sets[0].geometry, want);
    assert_eq!(&sets[0].strokes, lw.strokes());
    assert!(!want.indices.is_empty());
}

#[test]
fn selection_by_type_material_and_object() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 512, 512);
    let shading = ShadingParams::default();
    let mut style = LineStyle::default();
    let set = |types: LineKinds, materials: &[&str], objects: &[&str]| {
        let mut s = LineSet::default();
        s.types = types;
        s.materials = materials.iter().map(|m| (*m).to_owned()).collect();
        s.objects = objects.iter().map(|m| (*m).to_owned()).collect();
        s
    };
    style.sets = vec![
        set(LineKinds::EDGE_TYPES, &[], &[]),
        set(LineKinds::CREASE, &[], &[]),
        set(LineKinds::EDGE_TYPES, &["metal*"], &[]),
        set(LineKinds::EDGE_TYPES, &[], &["cr?te"]),
        set(LineKinds::EDGE_TYPES, &[], &["other"]),
    ];
    let mut pass = LineSetPass::new();
    let sets = pass
        .strokes(&mesh, &topo, &cam, &shading, &style)
        .expect("sets");
    let edges: Vec<usize> = sets.iter().map(|s| s.edges).collect();
    // Every cube edge is a crease (90°); the silhouette edges are creases too.
    assert_eq!(edges[1], 12, "{edges:?}");
    assert_eq!(edges[0], 12, "{edges:?}");
    // The metal faces touch fewer edges than all of them, but some.
    assert!(edges[2] > 0 && edges[2] < 12, "{edges:?}");
    assert_eq!(edges[3], 12, "the object glob matches: {edges:?}");
    assert_eq!(edges[4], 0, "no object matches: {edges:?}");
    // Each material edge has a metal face.
    let metal_edges = (0..topo.edges.len())
        .filter(|&e| {
            let (s, t) = (
                topo.edge_face_start[e] as usize,
                topo.edge_face_start[e + 1] as usize,
            );
            topo.edge_faces[s..t]
                .iter()
                .any(|&f| mesh.material_ids[f as usize] == 1)
        })
        .count();
    assert!(edges[2] <= metal_edges);
}

#[test]
fn a_set_that_selects_nothing_warns_once_by_name() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let shading = ShadingParams::default();
    let mut style = LineStyle::default();
    style.sets = vec![LineSet::default(), {
        let mut s = LineSet::default();
        s.name = "brass trim".to_owned();
        s.materials = vec!["brass*".to_owned()];
        s
    }];
    let mut pass = LineSetPass::new();
    let mut warnings = Vec::new();
    for yaw in [0.0, 40.0, 80.0] {
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = yaw;
            o
        };
        let cam = Camera::frame(mesh.bounds().expect("bounds"), &params, 256, 256);
        pass.frame(&mesh, &topo, &cam, &shading, &style)
            .expect("sets");
        warnings.extend(pass.take_warnings());
    }
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("brass trim") && warnings[0].contains("brass*"),
        "{warnings:?}"
    );
}

#[test]
fn reference_units_scale_widths_with_the_image_height() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let shading = ShadingParams::default();
    let mut style = LineStyle::default();
    style.sets = vec![{
        let mut s = LineSet::default();
        s.width = SetWidth::Range { min: 1.0, max: 3.0 };
        s.taper = 0.0;
        s
    }];
    let widths = |style: &LineStyle, size: u32| {
        let mut pass = LineSetPass::new();
        let cam = camera(&mesh, size, size);
        pass.strokes(&mesh, &topo, &cam, &shading, style)
            .expect("sets")[0]
            .widths
            .clone()
    };
    let (a, b) = (widths(&style, 1024), widths(&style, 2048));
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for (x, y) in a.iter().zip(&b) {
        assert!((y - 2.0 * x).abs() < 1e-5, "{x} {y}");
    }
    style.units = WidthUnits::Px;
    assert_eq!(widths(&style, 1024), widths(&style, 2048));
}

#[test]
fn depth_widths_are_widest_in_front() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let cam = camera(&mesh, 512, 512);
    let mut style = LineStyle::default();
    style.units = WidthUnits::Px;
    style.sets = vec![{
        let mut s = LineSet::default();
        s.types = LineKinds::CREASE;
        s.visibility = SetVisibility::All;
        s.width = SetWidth::Range { min: 1.0, max: 5.0 };
        s.width_from = WidthFrom::Depth;
        s
    }];
    let mut pass = LineSetPass::new();
    let set = &pass
        .strokes(&mesh, &topo, &cam, &ShadingParams::default(), &style)
        .expect("sets")[0];
    let mut by_dist: Vec<(f32, f32)> = set
        .strokes
        .vertices
        .iter()
        .zip(&set.widths)
        .map(|(&v, &w)| ((topo.welded_positions[v as usize] - cam.eye).length(), w))
        .collect();
    by_dist.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (near, far) = (by_dist[0], by_dist[by_dist.len() - 1]);
    assert!(near.1 > far.1, "{near:?} {far:?}");
    assert!(set.widths.iter().all(|w| (1.0..=5.0).contains(w)));
}

/// The `d` attributes of the paths inside the group with `id`, and the group's position in
/// the text.
fn group_paths(svg: &str, id: &str) -> (usize, Vec<String>) {
    let open = format!("<g id=\"{id}\"");
    let at = svg
        .find(&open)
        .unwrap_or_else(|| panic!("no group {id}:\n{svg}"));
    let body = &svg[at..];
    let end = body.find("</g>").expect("closed group");
    let paths = body[..end]
        .split("<path")
        .skip(1)
        .map(|p| p.to_owned())
        .collect();
    (at, paths)
}

#[test]
fn svg_writes_one_labelled_group_per_set_in_order() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let bvh = Bvh::build(&mesh);
    let cam = camera(&mesh, 512, 512);
    let mut style = LineStyle::default();
    let coloured = |name: &str, c: Vec4, order: i32| {
        let mut s = LineSet::default();
        s.name = name.to_owned();
        s.color = c;
        s.order = order;
        s
    };
    style.sets = vec![
        coloured("blue top", Vec4::new(0.0, 0.0, 1.0, 1.0), 1),
        coloured("red", Vec4::new(1.0, 0.0, 0.0, 1.0), 0),
    ];
    let mut pass = LineSetPass::new();
    let sets = pass
        .strokes(&mesh, &topo, &cam, &ShadingParams::default(), &style)
        .expect("sets");
    let mut opts = SvgOptions::default();
    opts.width = 512;
    opts.height = 512;
    let r = render_svg_sets(&mesh, &topo, &bvh, sets, &cam, &opts).expect("svg");
    let svg = &r.svg;
    assert!(svg.contains("xmlns:inkscape="), "{svg}");
    let (red_at, red) = group_paths(svg, "red");
    let (blue_at, blue) = group_paths(svg, "blue_top");
    assert!(red_at < blue_at, "red (order 0) is drawn first");
    assert!(svg.contains("inkscape:label=\"blue top\""));
    assert!(
        !red.is_empty() && red.len() == blue.len(),
        "the same lines in both"
    );
    assert!(red.iter().all(|p| p.contains("#ff0000")));
    assert!(blue.iter().all(|p| p.contains("#0000ff")));
    // The same geometry in both groups.
    let d = |p: &String| {
        p.split("d=\"")
            .nth(1)
            .map(|s| s.split('"').next().unwrap_or("").to_owned())
    };
    assert_eq!(
        red.iter().map(d).collect::<Vec<_>>(),
        blue.iter().map(d).collect::<Vec<_>>()
    );
}

#[test]
fn a_hidden_set_writes_exactly_the_hidden_line_output() {
    let mesh = two_material_cube();
    let topo = Topology::build(&mesh, 1e-6);
    let bvh = Bvh::build(&mesh);
    let cam = camera(&mesh, 1024, 1024);
    let shading = ShadingParams::default();
    // Today's output: --hidden-lines dashed with the default style.
    let mut style = LineStyle::default();
    style.crease = true;
    let mut lw = Linework::new();
    lw.frame(&mesh, &topo, &cam, &shading, &style)
        .expect("lines");
    let mut opts = SvgOptions::default();
    opts.width = 1024;
    opts.height = 1024;
    opts.hidden = HiddenLines::Dashed;
    let old = render_svg(&mesh, &topo, &bvh, lw.strokes(), &cam, &opts, lw.widths()).expect("svg");
    assert!(old.hidden_pieces > 0, "the cube has hidden edges");
    // The same as a hidden set in the hidden-line style.
    let mut sets = style.clone();
    sets.sets = vec![{
        let mut s = LineSet::default();
        s.name = "hidden".to_owned();
        s.types = style.kinds();
        s.visibility = SetVisibility::Hidden;
        s.color = Vec4::new(0.6, 0.6, 0.6, 1.0);
        s.width = SetWidth::Constant(0.75);
        s.width_from = WidthFrom::Constant;
        s.dash = Some([4.0, 3.0]);
        s
    }];
    let mut pass = LineSetPass::new();
    let strokes = pass
        .strokes(&mesh, &topo, &cam, &shading, &sets)
        .expect("sets");
    let new = render_svg_sets(&mesh, &topo, &bvh, strokes, &cam, &opts).expect("svg");
    assert_eq!(new.hidden_pieces, old.hidden_pieces);
    assert_eq!(new.visible_pieces, 0);
    let hidden_paths = |svg: &str| -> Vec<String> {
        svg.lines()
            .filter(|l| l.contains("class=\"hidden\""))
            .map(str::to_owned)
            .collect()
    };
    let (a, b) = (hidden_paths(&old.svg), hidden_paths(&new.svg));
    assert!(!a.is_empty());
    assert_eq!(a, b);
}
