//! Stylized lines through the whole pipeline (topology, extraction, chaining, widths,
//! tessellation, the stroke layer), measured in the image.

mod common;

use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::ShadingParams;
use inkshade_core::linework::Linework;
use inkshade_core::procedural::uv_sphere;
use inkshade_core::style::LineStyle;
use inkshade_core::topology::{PrepareOptions, prepare};
use inkshade_gpu::{FrameOptions, Image, StrokeDepth};

const SIZE: u32 = 256;

/// Lengths of the runs of dark pixels on row `y`, left to right.
fn dark_runs(img: &Image, y: u32) -> Vec<u32> {
    let mut runs = Vec::new();
    let mut run = 0;
    for x in 0..img.width {
        let p = img.pixel(x, y).unwrap_or([255; 4]);
        if p[0] < 128 {
            run += 1;
        } else if run > 0 {
            runs.push(run);
            run = 0;
        }
    }
    if run > 0 {
        runs.push(run);
    }
    runs
}

fn render(shading: &ShadingParams, lines: &LineStyle, surface: bool) -> Option<Image> {
    let mut renderer = common::renderer()?;
    let prepared = prepare(uv_sphere(48, 96), &PrepareOptions::default()).expect("sphere");
    let camera = Camera::frame(
        common::unit_bounds(),
        &{
            let mut o = CameraParams::default();
            o.ortho = true;
            o
        },
        SIZE,
        SIZE,
    );
    let mut linework = Linework::new();
    let strokes = linework
        .frame(&prepared.mesh, &prepared.topology, &camera, shading, lines)
        .expect("lines");
    let gpu = renderer.upload(&prepared.mesh).expect("upload");
    let opts = {
        let mut o = FrameOptions::default();
        o.width = SIZE;
        o.height = SIZE;
        o.background = [1.0; 4];
        o.surface = surface;
        o
    };
    match renderer.render_lines(
        &gpu,
        &camera,
        shading,
        &opts,
        Some(strokes),
        StrokeDepth::default(),
    ) {
        Ok(frame) => Some(frame.image),
        Err(e) => {
            eprintln!("SKIP: this adapter cannot draw strokes ({e})");
            None
        }
    }
}

#[test]
fn strokes_are_thicker_on_the_dark_side() {
    // Light from the right of the image: the left silhouette is in the shadow tone.
    let shading = {
        let mut o = ShadingParams::default();
        o.light = glam::Vec3::X;
        o.diffuse_threshold = 0.0;
        o
    };
    let lines = {
        let mut o = LineStyle::default();
        o.enabled = true;
        o.width_min = 1.5;
        o.width_max = 7.0;
        o.taper_px = 0.0;
        o
    };
    let Some(img) = render(&shading, &lines, false) else {
        return;
    };
    // Lines only on white: the centre row crosses the outline twice.
    let runs = dark_runs(&img, SIZE / 2);
    assert_eq!(runs.len(), 2, "centre row runs {runs:?}");
    let (left, right) = (runs[0], runs[1]);
    assert!(
        left >= right + 3,
        "dark-side stroke {left} px should be thicker than lit-side {right} px"
    );
    // And the widths are about what was asked (anti-aliasing adds up to a pixel).
    assert!((5..=9).contains(&left), "dark side {left} px for width 7");
    assert!(
        (1..=3).contains(&right),
        "lit side {right} px for width 1.5"
    );

    // Constant width: both sides the same.
    let flat = {
        let mut o = lines;
        o.stylized = false;
        o.width_min = 4.0;
        o
    };
    let Some(img) = render(&shading, &flat, false) else {
        return;
    };
    let runs = dark_runs(&img, SIZE / 2);
    assert_eq!(runs.len(), 2, "{runs:?}");
    assert!(
        runs[0].abs_diff(runs[1]) <= 1,
        "constant width differs: {runs:?}"
    );
}

#[test]
fn silhouette_hugs_the_shaded_disk() {
    // Toon shading plus lines: the outline is centred on the sphere's edge, so the shaded
    // disk meets the stroke with no background gap between them, on every row.
    let shading = ShadingParams::default();
    let lines = {
        let mut o = LineStyle::default();
        o.enabled = true;
        o.width_min = 3.0;
        o.width_max = 3.0;
        o
    };
    let Some(img) = render(&shading, &lines, true) else {
        return;
    };
    for y in (SIZE / 4..3 * SIZE / 4).step_by(8) {
        let row: Vec<[u8; 4]> = (0..SIZE).map(|x| img.pixel(x, y).unwrap()).collect();
        let first_dark = row
            .iter()
            .position(|p| p[0] < 100)
            .expect("outline on the row");
        // After the stroke comes the surface, not white background.
        let after = row[first_dark..]
            .iter()
            .position(|p| p[0] >= 100)
            .map(|i| row[first_dark + i])
            .expect("surface after the stroke");
        assert!(
            after[0] < 255 || after[1] < 255,
            "row {y}: background inside the outline"
        );
    }
}
