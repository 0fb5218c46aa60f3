//! Raster and vector lines agree, and every shared model gives a well-formed SVG.
//!
//! The SVG (exact ray-cast visibility) is rasterized with resvg and compared with the wgpu
//! render of the same lines (depth-buffer visibility), as masks of line pixels.

mod common;

use common::{bin, tmp};
use std::path::{Path, PathBuf};

/// The linear value of an sRGB-encoded byte.
fn srgb_to_linear(v: u8) -> f32 {
    let c = f32::from(v) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Line pixels (line coverage over 50%) of an RGBA8 image of black lines over white.
///
/// The renderer blends coverage in linear light and encodes sRGB, so 50% coverage is a linear
/// 0.5 (sRGB byte 188), not the byte 128 that resvg's sRGB-space blending gives it.
fn mask_png(path: &Path) -> (u32, u32, Vec<bool>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let m = buf[..info.buffer_size()]
        .chunks_exact(4)
        .map(|p| srgb_to_linear(p[0]) < 0.5)
        .collect();
    (info.width, info.height, m)
}

/// Line pixels (line coverage over 50%) of an SVG rasterized by resvg over white (resvg blends
/// in sRGB space, so 50% coverage is the byte 128).
fn mask_svg(path: &Path, w: u32, h: u32) -> Vec<bool> {
    let text = std::fs::read_to_string(path).unwrap();
    let tree = resvg::usvg::Tree::from_str(&text, &resvg::usvg::Options::default())
        .unwrap_or_else(|e| panic!("{}: not a valid SVG: {e}", path.display()));
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h).unwrap();
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    pixmap.data().chunks_exact(4).map(|p| p[0] < 128).collect()
}

/// Intersection over union of two masks, after dilating each by one pixel for the comparison
/// with the other (a one-pixel shift of an anti-aliased edge is not a disagreement).
fn iou(a: &[bool], b: &[bool], w: u32, h: u32) -> f64 {
    let dilate = |m: &[bool]| -> Vec<bool> {
        let (w, h) = (w as i64, h as i64);
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        let (u, v) = (x + dx, y + dy);
                        u >= 0 && v >= 0 && u < w && v < h && m[(v * w + u) as usize]
                    })
                })
            })
            .collect()
    };
    let (da, db) = (dilate(a), dilate(b));
    let inter = a.iter().zip(&db).filter(|(x, y)| **x && **y).count()
        + b.iter().zip(&da).filter(|(x, y)| **x && **y).count();
    let total = a.iter().filter(|x| **x).count() + b.iter().filter(|x| **x).count();
    if total == 0 {
        return 1.0;
    }
    // Each mask's pixels that the other (dilated) covers, over all pixels of both.
    inter as f64 / total as f64
}

/// Writes the two masks as one picture: black where both have a line pixel, red where only
/// the raster has one, blue where only the vector has one.
fn write_mask_diff(path: &Path, raster: &[bool], vector: &[bool], w: u32, h: u32) {
    let rgba: Vec<u8> = raster
        .iter()
        .zip(vector)
        .flat_map(|(&r, &v)| match (r, v) {
            (true, true) => [0, 0, 0, 255],
            (true, false) => [230, 30, 30, 255],
            (false, true) => [30, 60, 230, 255],
            (false, false) => [255, 255, 255, 255],
        })
        .collect();
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&rgba).unwrap();
}

#[test]
fn raster_and_vector_lines_agree() {
    for file in ["stanford-bunny.obj", "fandisk.obj"] {
        let Some(model) = inkshade_testkit::model(file) else {
            continue;
        };
        let m = model.to_str().unwrap();
        let (png, svg) = (tmp(&format!("{file}.png")), tmp(&format!("{file}.svg")));
        let common = [
            "--size",
            "400x400",
            "--line-types",
            "silhouette,boundary,crease",
            "--taper",
            "0",
            "-q",
        ];
        let o = bin()
            .args([
                "render",
                m,
                "--shading",
                "none",
                "--lines",
                "-o",
                png.to_str().unwrap(),
            ])
            .args(common)
            .output()
            .unwrap();
        if !o.status.success() {
            eprintln!(
                "SKIP: no wgpu adapter: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return;
        }
        let o = bin()
            .args(["render", m, "-o", svg.to_str().unwrap()])
            .args(common)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (w, h, raster) = mask_png(&png);
        let vector = mask_svg(&svg, w, h);
        let score = iou(&raster, &vector, w, h);
        let both = raster
            .iter()
            .zip(&vector)
            .filter(|(a, b)| **a && **b)
            .count();
        let either = raster
            .iter()
            .zip(&vector)
            .filter(|(a, b)| **a || **b)
            .count();
        let strict = both as f64 / either.max(1) as f64;
        eprintln!(
            "{file}: line-pixel agreement within 1 px {score:.3}, strict IoU {strict:.3} \
             ({} raster, {} vector pixels)",
            raster.iter().filter(|x| **x).count(),
            vector.iter().filter(|x| **x).count()
        );
        let diff = tmp(&format!("{file}-lines-diff.png"));
        write_mask_diff(&diff, &raster, &vector, w, h);
        eprintln!("{file}: mask comparison in {}", diff.display());
        assert!(
            score > 0.8,
            "{file}: raster and vector lines agree only {score:.3} (see {})",
            diff.display()
        );
        assert!(
            strict > 0.85,
            "{file}: strict IoU of raster and vector line pixels only {strict:.3} (see {})",
            diff.display()
        );
    }
}

#[test]
fn every_shared_model_gives_a_valid_svg() {
    let dir = inkshade_testkit::models_dir();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("SKIP: no models at {}", dir.display());
        return;
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .chain(
            ["spot/spot_triangulated.obj", "suzanne-gltf/Suzanne.gltf"]
                .iter()
                .map(|f| dir.join(f)),
        )
        .filter(|p| {
            p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                ["obj", "ply", "stl", "gltf", "glb"].contains(&e.to_ascii_lowercase().as_str())
            })
        })
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for f in files {
        let out = tmp("model.svg");
        let o = bin()
            .args(["render", f.to_str().unwrap(), "--size", "256x256", "-q"])
            .args(["--svg-fill", "bands", "--hidden-lines", "dashed"])
            .args(["-o", out.to_str().unwrap()])
            .output()
            .unwrap();
        if !o.status.success() {
            let e = String::from_utf8_lossy(&o.stderr);
            if e.contains("adapter") {
                eprintln!("SKIP: no wgpu adapter: {e}");
                return;
            }
            panic!("{}: {e}", f.display());
        }
        let _ = mask_svg(&out, 256, 256);
    }
}
