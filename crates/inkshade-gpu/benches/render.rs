//! Frame timings on the current adapter: `cargo bench -p inkshade-gpu --bench render`.
//!
//! Prints adapter and device creation time, then for a ~70k and a ~1.3M triangle UV sphere at
//! 1024x1024: upload, first frame, and the median steady frame split into upload (uniforms),
//! render and readback, for `aa none` and the default `aa all`.

use std::time::{Duration, Instant};

use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{AaMode, ShadingParams};
use inkshade_core::procedural;
use inkshade_gpu::{FrameOptions, FrameTimings, GpuOptions, Renderer};

const FRAMES: usize = 10;

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn main() {
    let t = Instant::now();
    let mut r = match Renderer::new(&GpuOptions::default()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("SKIP: no wgpu adapter ({e})");
            return;
        }
    };
    println!("adapter: {}", r.adapter_summary());
    println!("instance + adapter + device: {:.1} ms", ms(t.elapsed()));
    let (w, h) = (1024, 1024);
    for (stacks, slices) in [(128u32, 272u32), (570, 1140)] {
        let mesh = procedural::uv_sphere(stacks, slices);
        let gpu = match r.upload(&mesh) {
            Ok(g) => g,
            Err(e) => {
                eprintln!("upload failed: {e}");
                return;
            }
        };
        let Some(bounds) = gpu.bounds() else { return };
        let camera = Camera::frame(bounds, &CameraParams::default(), w, h);
        println!(
            "\nuv_sphere({stacks}, {slices}): {} triangles, upload {:.1} ms",
            gpu.triangle_count(),
            ms(gpu.upload_time())
        );
        for aa in [AaMode::None, AaMode::All] {
            let params = {
                let mut o = ShadingParams::default();
                o.aa = aa;
                o
            };
            let opts = {
                let mut o = FrameOptions::default();
                o.width = w;
                o.height = h;
                o
            };
            let t = Instant::now();
            if let Err(e) = r.render(&gpu, &camera, &params, &opts) {
                eprintln!("render failed: {e}");
                return;
            }
            let first = t.elapsed();
            let mut all: Vec<(FrameTimings, Duration)> = Vec::new();
            for _ in 0..FRAMES {
                let t = Instant::now();
                let Ok(frame) = r.render(&gpu, &camera, &params, &opts) else {
                    return;
                };
                all.push((frame.report.timings, t.elapsed()));
            }
            let pick = |f: fn(&(FrameTimings, Duration)) -> Duration| {
                median(all.iter().map(|x| ms(f(x))).collect())
            };
            println!(
                "  aa {aa:?}: first {:.1} ms; steady frame {:.1} ms (upload {:.2}, render {:.1}, \
                 readback {:.1}), median of {FRAMES}",
                ms(first),
                pick(|x| x.1),
                pick(|x| x.0.upload),
                pick(|x| x.0.render),
                pick(|x| x.0.readback),
            );
        }
    }
}
