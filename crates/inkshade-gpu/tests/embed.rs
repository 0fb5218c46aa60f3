//! Embedding: a renderer on the caller's device ([`Renderer::from_device`]) drawing into the
//! caller's texture ([`Renderer::render_to_view`], [`Renderer::render_lines_to_view`]) gives
//! the image the readback path gives, with and without ink lines.

mod common;

use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{AaMode, ShadingParams};
use inkshade_core::linework::Linework;
use inkshade_core::procedural;
use inkshade_core::style::LineStyle;
use inkshade_core::{PrepareOptions, prepare};
use inkshade_gpu::{FrameOptions, GpuOptions, Renderer, StrokeDepth, ViewTarget};

const SIZE: u32 = 64;

/// The RGBA8 bytes of `texture` (4 bytes per texel, `SIZE` x `SIZE`), rows from the top.
fn read_texture(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
    let row = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT.max(SIZE * 4);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: u64::from(row * SIZE),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(SIZE),
            },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    buffer.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let data = buffer.get_mapped_range(..).expect("mapped");
    data.chunks(row as usize)
        .flat_map(|r| r[..(SIZE * 4) as usize].to_vec())
        .collect()
}

#[test]
fn a_view_of_the_callers_device_gets_the_read_back_image() {
    let Some(mut own) = common::renderer() else {
        return;
    };
    let (device, queue) = (own.device().clone(), own.queue().clone());
    let mut host = Renderer::from_device(device.clone(), queue.clone(), &GpuOptions::default())
        .expect("a renderer on the caller's device");
    assert_eq!(host.raster_tuning(), own.raster_tuning());
    assert_eq!(host.adapter_info(), own.adapter_info());
    let prepared =
        prepare(procedural::uv_sphere(16, 32), &PrepareOptions::default()).expect("sphere");
    let mesh = &prepared.mesh;
    let (a, b) = (
        own.upload(mesh).expect("upload"),
        host.upload(mesh).expect("upload"),
    );
    let cam = Camera::frame(common::unit_bounds(), &CameraParams::default(), SIZE, SIZE);
    // Ink lines too: the stroke layer is composited into the caller's format.
    let mut linework = Linework::new();
    let mut lines = LineStyle::default();
    lines.enabled = true;
    let strokes = linework
        .frame(
            mesh,
            &prepared.topology,
            &cam,
            &ShadingParams::default(),
            &lines,
        )
        .expect("lines")
        .clone();
    assert!(!strokes.indices.is_empty());
    let opts = {
        let mut o = FrameOptions::default();
        o.width = SIZE;
        o.height = SIZE;
        o
    };
    for format in [
        wgpu::TextureFormat::Rgba8UnormSrgb,
        wgpu::TextureFormat::Bgra8UnormSrgb,
    ] {
        for (aa, strokes) in [
            (AaMode::None, None),
            (AaMode::All, None),
            (AaMode::None, Some(&strokes)),
            (AaMode::All, Some(&strokes)),
        ] {
            let p = {
                let mut o = ShadingParams::default();
                o.aa = aa;
                o
            };
            let want = own
                .render_lines(&a, &cam, &p, &opts, strokes, StrokeDepth::default())
                .expect("render");
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("host texture"),
                size: wgpu::Extent3d {
                    width: SIZE,
                    height: SIZE,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let report = host
                .render_lines_to_view(
                    ViewTarget {
                        view: &view,
                        format,
                    },
                    &b,
                    &cam,
                    &p,
                    &opts,
                    strokes,
                    StrokeDepth::default(),
                )
                .expect("render to view");
            let lines = strokes.is_some();
            assert_eq!(
                report.samples, want.report.samples,
                "{format:?} {aa:?} lines {lines}"
            );
            assert_eq!(report.timings.readback, std::time::Duration::ZERO);
            let mut got = read_texture(&device, &queue, &texture);
            if format == wgpu::TextureFormat::Bgra8UnormSrgb {
                for px in got.chunks_exact_mut(4) {
                    px.swap(0, 2);
                }
            }
            assert!(
                got == want.image.rgba8,
                "{format:?} {aa:?} lines {lines}: the view differs from the read-back image"
            );
        }
    }
}
