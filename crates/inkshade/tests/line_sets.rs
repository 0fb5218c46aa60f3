//! Line sets and width units end to end: sets drawn in order in the raster, one SVG layer per
//! set, reference units measured on the image, and the errors of the set flags.

mod common;

use common::{gpu_available, read_png, run, stderr, tmp};

/// The pixel at (x, y) as RGB.
fn px(img: &(u32, u32, Vec<u8>), x: u32, y: u32) -> [u8; 3] {
    let i = ((y * img.0 + x) * 4) as usize;
    [img.2[i], img.2[i + 1], img.2[i + 2]]
}

/// Renders the cube seen square-on (orthographic, yaw 0, pitch 0: its outline is a square)
/// with lines only, at `size`, with the extra arguments.
fn cube_lines(name: &str, size: u32, extra: &[&str]) -> (u32, u32, Vec<u8>) {
    let out = tmp(name);
    let size = format!("{size}x{size}");
    let mut args = vec![
        "render",
        "cube",
        "--ortho",
        "--shading",
        "none",
        "--lines",
        "--aa",
        "none",
        "--size",
        &size,
        "-q",
        "-o",
    ];
    let out_s = out.to_str().unwrap().to_owned();
    args.push(&out_s);
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    read_png(&out)
}

/// The thickness in pixels of the outline's left edge on the middle row: the ink summed over
/// the row's left half (`1 - linear grey` per pixel: strokes are blended in linear light, so
/// anti-aliased edge pixels count by their coverage).
fn left_edge_thickness(img: &(u32, u32, Vec<u8>)) -> f32 {
    let linear = |c: u8| {
        let v = f32::from(c) / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    let y = img.1 / 2;
    (0..img.0 / 2)
        .map(|x| {
            let [r, g, b] = px(img, x, y);
            1.0 - (linear(r) + linear(g) + linear(b)) / 3.0
        })
        .sum()
}

#[test]
fn reference_units_double_the_stroke_at_twice_the_height() {
    if !gpu_available() {
        eprintln!("skipped: no GPU adapter");
        return;
    }
    let flags = [
        "--line-width",
        "4",
        "--no-line-style",
        "--taper",
        "0",
        "--view",
        "front",
    ];
    let a = left_edge_thickness(&cube_lines("w1024.png", 1024, &flags));
    let b = left_edge_thickness(&cube_lines("w2048.png", 2048, &flags));
    assert!((3.0..=5.0).contains(&a), "1024: {a} px");
    let ratio = b / a;
    assert!((1.85..=2.15).contains(&ratio), "1024: {a} px, 2048: {b} px");
    let mut px_flags = flags.to_vec();
    px_flags.extend_from_slice(&["--line-units", "px"]);
    let c = left_edge_thickness(&cube_lines("w2048px.png", 2048, &px_flags));
    assert!(
        (c - a).abs() <= 0.3,
        "absolute pixels: {c} px at 2048, {a} px at 1024"
    );
}

fn sets_style(name: &str, red_order: i32, blue_order: i32) -> std::path::PathBuf {
    let text = format!(
        "[lines]\nenabled = true\nunits = \"px\"\n\n\
         [[lines.set]]\nname = \"red\"\ntypes = [\"silhouette\"]\ncolor = [1.0, 0.0, 0.0, 1.0]\n\
         width = 9.0\nwidth_from = \"constant\"\ntaper = 0.0\norder = {red_order}\n\n\
         [[lines.set]]\nname = \"blue\"\ntypes = [\"silhouette\"]\ncolor = [0.0, 0.0, 1.0, 1.0]\n\
         width = 3.0\nwidth_from = \"constant\"\ntaper = 0.0\norder = {blue_order}\n"
    );
    let path = tmp(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The x of the centre of the left outline edge on the middle row (the middle of the longest
/// run of non-white pixels in the left half).
fn left_edge_centre(img: &(u32, u32, Vec<u8>)) -> u32 {
    let y = img.1 / 2;
    let (mut best, mut best_end, mut run) = (0u32, 0u32, 0u32);
    for x in 0..img.0 / 2 {
        if px(img, x, y) != [255, 255, 255] {
            run += 1;
            if run > best {
                best = run;
                best_end = x;
            }
        } else {
            run = 0;
        }
    }
    best_end + 1 - best.div_ceil(2)
}

#[test]
fn two_sets_over_the_same_lines_draw_both_in_order() {
    if !gpu_available() {
        eprintln!("skipped: no GPU adapter");
        return;
    }
    // Blue (narrow) over red (wide): blue in the middle, red on both sides.
    let style = sets_style("red-blue.toml", 0, 1);
    let img = cube_lines("red-blue.png", 256, &["--style", style.to_str().unwrap()]);
    let x = left_edge_centre(&img);
    let y = img.1 / 2;
    let is_blue = |c: [u8; 3]| c[2] > 200 && c[0] < 60 && c[1] < 60;
    let is_red = |c: [u8; 3]| c[0] > 200 && c[2] < 60 && c[1] < 60;
    assert!(is_blue(px(&img, x, y)), "centre {:?}", px(&img, x, y));
    assert!(is_red(px(&img, x - 3, y)), "left {:?}", px(&img, x - 3, y));
    assert!(is_red(px(&img, x + 3, y)), "right {:?}", px(&img, x + 3, y));
    // Red over blue: the wide red line covers the blue one everywhere.
    let style = sets_style("blue-red.toml", 1, 0);
    let img = cube_lines("blue-red.png", 256, &["--style", style.to_str().unwrap()]);
    let blue_pixels = img
        .2
        .chunks(4)
        .filter(|p| is_blue([p[0], p[1], p[2]]))
        .count();
    assert_eq!(blue_pixels, 0, "blue shows through red");
    assert!(is_red(px(&img, left_edge_centre(&img), y)));
}

#[test]
fn svg_with_sets_has_one_layer_per_set() {
    if !gpu_available() {
        eprintln!("skipped: no GPU adapter");
        return;
    }
    let out = tmp("technical.svg");
    let o = run(&[
        "render",
        "cube",
        "--yaw",
        "30",
        "--pitch",
        "25",
        "--style",
        "technical",
        "--size",
        "300x300",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&out).unwrap();
    let at = |label: &str| {
        svg.find(&format!("inkscape:label=\"{label}\""))
            .unwrap_or_else(|| panic!("no layer {label}"))
    };
    assert!(at("hidden") < at("creases") && at("creases") < at("outline"));
    assert!(svg.contains("stroke-dasharray"), "hidden lines are dashed");
    // `--hidden-lines` is the implicit set's switch: with sets it is refused.
    let o = run(&[
        "render",
        "cube",
        "--style",
        "technical",
        "--hidden-lines",
        "dashed",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("visibility"), "{}", stderr(&o));
}

#[test]
fn set_flags_and_bad_set_keys_are_errors_that_say_what_to_do() {
    let out = tmp("never.png");
    let o = run(&[
        "render",
        "cube",
        "--style",
        "technical",
        "--line-width",
        "3",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--line-width") && e.contains("[[lines.set]]"),
        "{e}"
    );
    let style = tmp("bad-set.toml");
    std::fs::write(
        &style,
        "[lines]\nenabled = true\n[[lines.set]]\nvisibilty = \"all\"\n",
    )
    .unwrap();
    let o = run(&[
        "render",
        "cube",
        "--style",
        style.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("visibilty") && e.contains("line 4") && e.contains("visibility"),
        "{e}"
    );
    let o = run(&[
        "render",
        "cube",
        "--lines",
        "--line-types",
        "silhouette,contuor",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("contuor") && e.contains("crease"), "{e}");
}

#[test]
fn styles_show_prints_the_set_presets() {
    for name in ["technical", "sketch"] {
        let o = run(&["styles", "show", name]);
        assert!(o.status.success(), "{name}");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.matches("[[lines.set]]").count() >= 2, "{name}: {text}");
    }
}
