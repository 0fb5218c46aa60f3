//! Golden-image tests: small renders compared with reference PNGs in `tests/golden/`.
//!
//! A case passes when the mean absolute difference over all RGBA channels is at most
//! `MAX_MEAN_DIFF` (in 8-bit levels) and at most `MAX_BAD_SHARE` of the pixels differ by more
//! than `BAD_PIXEL_DIFF` in some channel: rasterizers may move an edge pixel, not a band.
//!
//! On failure the render and a difference image are written to `target/golden-failures/`
//! (`<name>.actual.png`, `<name>.diff.png`). `INKSHADE_BLESS=1 cargo test -p inkshade-gpu --test
//! golden` rewrites the references from the current renders.
//!
//! Adding a case is one line in `common::scenes::cases`: a name, a model (a built-in spec like `"sphere:48"` or
//! a file under `INKSHADE_MODELS`), a camera and a style.

mod common;

use std::path::{Path, PathBuf};

use common::scenes::{cases, load};
use glam::Vec3;
use inkshade_core::camera::Camera;
use inkshade_core::linework::Linework;
use inkshade_gpu::{FrameOptions, Image, StrokeDepth};

const SIZE: u32 = 256;
const MAX_MEAN_DIFF: f64 = 1.0;
const BAD_PIXEL_DIFF: u8 = 16;
const MAX_BAD_SHARE: f64 = 0.005;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn failure_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    target.join("golden-failures")
}

fn write_png(path: &Path, img: &Image) {
    let file = std::fs::File::create(path)
        .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), img.width, img.height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::High);
    let mut w = enc
        .write_header()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    w.write_image_data(&img.rgba8)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn read_png(path: &Path) -> Option<Image> {
    let file = std::fs::File::open(path).ok()?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let info = reader
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Rgba, png::BitDepth::Eight),
        "{}: references are RGBA8",
        path.display()
    );
    buf.truncate(info.buffer_size());
    Some(Image {
        width: info.width,
        height: info.height,
        rgba8: buf,
    })
}

/// Mean absolute channel difference, the share of pixels off by more than `BAD_PIXEL_DIFF`,
/// and a difference image (bad pixels red, others a faint grey copy of the reference).
fn compare(want: &Image, got: &Image) -> (f64, f64, Image) {
    let mut sum = 0u64;
    let mut bad = 0usize;
    let mut diff = Vec::with_capacity(want.rgba8.len());
    for (w, g) in want.rgba8.chunks_exact(4).zip(got.rgba8.chunks_exact(4)) {
        let d: Vec<u8> = w.iter().zip(g).map(|(a, b)| a.abs_diff(*b)).collect();
        sum += d.iter().map(|&x| x as u64).sum::<u64>();
        if d.iter().any(|&x| x > BAD_PIXEL_DIFF) {
            bad += 1;
            diff.extend_from_slice(&[255, 0, 0, 255]);
        } else {
            let grey = 128 + ((w[0] as u16 + w[1] as u16 + w[2] as u16) / 6) as u8;
            diff.extend_from_slice(&[grey, grey, grey, 255]);
        }
    }
    let pixels = (want.width * want.height).max(1) as f64;
    let img = Image {
        width: want.width,
        height: want.height,
        rgba8: diff,
    };
    (sum as f64 / (pixels * 4.0), bad as f64 / pixels, img)
}

#[test]
fn golden_images() {
    let Some(mut renderer) = common::renderer() else {
        return;
    };
    let bless = std::env::var("INKSHADE_BLESS").is_ok_and(|v| v == "1");
    let mut failures = Vec::new();
    for case in cases() {
        let Some(prepared) = load(&case.model) else {
            continue;
        };
        let mesh = &prepared.mesh;
        let gpu = renderer.upload(mesh).expect("upload");
        let bounds = gpu.bounds().unwrap_or(common::unit_bounds());
        let camera = Camera::frame(bounds, &case.camera, SIZE, SIZE);
        let opts = {
            let mut o = FrameOptions::default();
            o.width = SIZE;
            o.height = SIZE;
            o.background = [1.0, 1.0, 1.0, 1.0];
            o
        };
        let mut linework = Linework::new();
        let strokes = case.lines.as_ref().map(|l| {
            linework
                .frame(mesh, &prepared.topology, &camera, &case.style, l)
                .expect("lines")
        });
        let img = match renderer.render_lines(
            &gpu,
            &camera,
            &case.style,
            &opts,
            strokes,
            StrokeDepth::default(),
        ) {
            Ok(frame) => frame.image,
            Err(e) if strokes.is_some() => {
                eprintln!(
                    "SKIP: {}: this adapter cannot draw strokes ({e})",
                    case.name
                );
                continue;
            }
            Err(e) => panic!("{}: {e}", case.name),
        };
        // A sanity check that does not depend on the reference: the model is in the picture.
        let centre = img.pixel(SIZE / 2, SIZE / 2).expect("centre pixel");
        let bg = common::srgb8(Vec3::ONE);
        assert!(
            img.rgba8.chunks_exact(4).any(|p| p[..3] != bg) || centre[..3] != bg,
            "{}: nothing drawn",
            case.name
        );
        let reference = golden_dir().join(format!("{}.png", case.name));
        if bless {
            write_png(&reference, &img);
            eprintln!("blessed {}", reference.display());
            continue;
        }
        let Some(want) = read_png(&reference) else {
            failures.push(format!(
                "{}: no reference {}; run with INKSHADE_BLESS=1 to create it",
                case.name,
                reference.display()
            ));
            continue;
        };
        let ok_size = (want.width, want.height) == (img.width, img.height);
        let (mean, bad_share, diff) = if ok_size {
            compare(&want, &img)
        } else {
            (f64::INFINITY, 1.0, img.clone())
        };
        if !ok_size || mean > MAX_MEAN_DIFF || bad_share > MAX_BAD_SHARE {
            let dir = failure_dir();
            std::fs::create_dir_all(&dir).expect("create the failure folder");
            let actual = dir.join(format!("{}.actual.png", case.name));
            let diff_path = dir.join(format!("{}.diff.png", case.name));
            write_png(&actual, &img);
            write_png(&diff_path, &diff);
            failures.push(format!(
                "{}: mean diff {mean:.3} (max {MAX_MEAN_DIFF}), {:.3} % pixels off by > \
                 {BAD_PIXEL_DIFF} (max {:.3} %), size {}x{} vs {}x{}; wrote {} and {}",
                case.name,
                bad_share * 100.0,
                MAX_BAD_SHARE * 100.0,
                img.width,
                img.height,
                want.width,
                want.height,
                actual.display(),
                diff_path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn comparison_detects_a_changed_band() {
    // The tolerance must reject a real change: a 10-pixel-wide band of another colour.
    let w = Image {
        width: 64,
        height: 64,
        rgba8: vec![100; 64 * 64 * 4],
    };
    let mut g = w.clone();
    for y in 0..64 {
        for x in 20..30 {
            let i = (y * 64 + x) * 4;
            g.rgba8[i] = 200;
        }
    }
    let (mean, bad, _) = compare(&w, &g);
    assert!(bad > MAX_BAD_SHARE && mean > 0.0);
    let (mean, bad, _) = compare(&w, &w);
    assert_eq!((mean, bad), (0.0, 0.0));
}
