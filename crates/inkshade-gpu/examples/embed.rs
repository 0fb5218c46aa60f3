//! Embedding inkshade in a host application: the host owns the wgpu device, the queue and the
//! texture; inkshade draws toon shading and ink lines into that texture, with no readback.
//!
//! ```sh
//! cargo run -p inkshade-gpu --example embed
//! ```
//!
//! A game engine or an editor would present the texture or sample it in its own passes; here
//! the example renders a few frames of a turning knot with its ink lines and prints what each
//! frame did.

use std::process::ExitCode;

use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::ShadingParams;
use inkshade_core::linework::Linework;
use inkshade_core::procedural::Builtin;
use inkshade_core::style::LineStyle;
use inkshade_core::{PrepareOptions, prepare};
use inkshade_gpu::{FrameOptions, GpuOptions, Renderer, StrokeDepth, ViewTarget};

const SIZE: u32 = 512;
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Bgra8UnormSrgb;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The host's device: any adapter, as an engine would open it.
fn host_device() -> Result<(wgpu::Device, wgpu::Queue), Box<dyn std::error::Error>> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))?;
    println!("host adapter: {}", adapter.get_info().name);
    Ok(pollster::block_on(
        adapter.request_device(&wgpu::DeviceDescriptor::default()),
    )?)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let (device, queue) = host_device()?;
    // The host's render target: a texture it presents or samples itself.
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host colour target"),
        size: wgpu::Extent3d {
            width: SIZE,
            height: SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());

    // inkshade on the host's device; the raster tuning follows the device's adapter.
    let mut renderer = Renderer::from_device(device.clone(), queue, &GpuOptions::default())?;
    println!("inkshade: {}", renderer.adapter_summary());
    let prepared = prepare(Builtin::Knot.build(None), &PrepareOptions::default())?;
    let mut mesh = renderer.upload(&prepared.mesh)?;
    // A closed, outward mesh may have its back faces culled: that changes no pixel.
    mesh.set_closed(prepared.report.is_closed());
    let bounds = prepared.mesh.bounds().ok_or("the knot has no vertices")?;

    let opts = {
        let mut o = FrameOptions::default();
        o.width = SIZE;
        o.height = SIZE;
        o
    };
    let shading = ShadingParams::default();
    let mut lines = LineStyle::default();
    lines.enabled = true;
    // The lines are recomputed per view (silhouettes by Eq. 6), on the CPU.
    let mut linework = Linework::new();
    for frame in 0..4 {
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = 30.0 * frame as f32;
            o
        };
        let camera = Camera::frame(bounds, &params, SIZE, SIZE);
        let target = ViewTarget {
            view: &view,
            format: FORMAT,
        };
        let strokes = linework.frame(
            &prepared.mesh,
            &prepared.topology,
            &camera,
            &shading,
            &lines,
        )?;
        let report = renderer.render_lines_to_view(
            target,
            &mesh,
            &camera,
            &shading,
            &opts,
            Some(strokes),
            StrokeDepth::default(),
        )?;
        println!(
            "frame {frame}: {} strokes, {} sample(s) per pixel, {} triangles sent, encoded in \
             {:.1} ms",
            linework.stats().strokes,
            report.samples,
            report.drawn_triangles.iter().sum::<usize>(),
            report.timings.total().as_secs_f64() * 1e3
        );
    }
    // The host would present `texture` now; wait for the GPU so the example ends cleanly.
    device.poll(wgpu::PollType::wait_indefinitely())?;
    Ok(())
}
