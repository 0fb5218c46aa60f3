//! The overlay hook (where the stroke layer plugs in) and the depth-only surface mode.

mod common;

use common::{renderer, unit_bounds};
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{AaMode, ShadingParams};
use inkshade_core::procedural;
use inkshade_gpu::{FrameOptions, GpuError, Overlay, OverlayContext};

/// Clears the image to red after binding the scene depth the way the stroke layer does (which
/// needs the depth target to be sampleable).
struct ClearToRed {
    calls: usize,
    samples: u32,
}

impl Overlay for ClearToRed {
    fn encode(
        &mut self,
        ctx: &OverlayContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError> {
        self.calls += 1;
        self.samples = ctx.sample_count;
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("test depth layout"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: ctx.sample_count > 1,
                    },
                    count: None,
                }],
            });
        let _depth = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("test depth bind group"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(ctx.depth_view),
            }],
        });
        // Clearing the colour image proves the pass runs after the mesh and before readback.
        let _pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("test overlay"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: ctx.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::RED),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        Ok(())
    }
}

#[test]
fn overlay_runs_after_the_mesh_pass() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.upload(&procedural::uv_sphere(16, 32)).expect("upload");
    let cam = Camera::frame(unit_bounds(), &CameraParams::default(), 64, 64);
    let opts = {
        let mut o = FrameOptions::default();
        o.width = 64;
        o.height = 64;
        o
    };
    for (aa, samples) in [(AaMode::None, 1), (AaMode::All, 4)] {
        let params = {
            let mut o = ShadingParams::default();
            o.aa = aa;
            o
        };
        let mut overlay = ClearToRed {
            calls: 0,
            samples: 0,
        };
        let frame = r
            .render_with(&mesh, &cam, &params, &opts, Some(&mut overlay))
            .expect("render with overlay");
        let img = frame.image;
        assert_eq!(overlay.calls, 1);
        // lavapipe and llvmpipe both support 4x; a GPU without it renders single-sampled.
        assert!(overlay.samples == samples || overlay.samples == 1);
        assert!(img.rgba8.chunks_exact(4).all(|p| p == [255, 0, 0, 255]));
        // What the renderer reports and predicts is what the overlay was given.
        assert_eq!(frame.report.samples, overlay.samples, "{aa:?}");
        assert_eq!(r.sample_count_for(aa, true), overlay.samples, "{aa:?}");
        // On GL only frames with an overlay give up MSAA.
        if aa.msaa() && r.is_gl() {
            assert_eq!(overlay.samples, 1);
        }
        // Without an overlay the same request gets what the adapter can do.
        let report = r
            .render(&mesh, &cam, &params, &opts)
            .expect("render")
            .report;
        assert_eq!(report.samples, r.sample_count_for(aa, false), "{aa:?}");
        if aa == AaMode::None {
            assert_eq!(report.samples, 1);
        }
    }
}

#[test]
fn surface_off_draws_only_the_background() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.upload(&procedural::uv_sphere(16, 32)).expect("upload");
    let cam = Camera::frame(unit_bounds(), &CameraParams::default(), 64, 64);
    let mut opts = {
        let mut o = FrameOptions::default();
        o.width = 64;
        o.height = 64;
        o.background = [0.0, 0.0, 1.0, 1.0];
        o
    };
    let params = ShadingParams::default();
    let shaded = r.render(&mesh, &cam, &params, &opts).expect("render").image;
    assert!(shaded.rgba8.chunks_exact(4).any(|p| p != [0, 0, 255, 255]));
    opts.surface = false;
    let img = r.render(&mesh, &cam, &params, &opts).expect("render").image;
    assert!(img.rgba8.chunks_exact(4).all(|p| p == [0, 0, 255, 255]));
}

/// A horizontal black stroke 6 px wide across the whole image at row `y`, at NDC depth `depth`.
fn line_across(width: u32, y: f32, depth: f32) -> inkshade_core::stroke::StrokeMesh {
    line_across_with_alpha(width, y, depth, 1.0)
}

/// [`line_across`] in black at opacity `alpha`.
fn line_across_with_alpha(
    width: u32,
    y: f32,
    depth: f32,
    alpha: f32,
) -> inkshade_core::stroke::StrokeMesh {
    use inkshade_core::stroke::{StrokeMesh, StrokeVertex};
    let w = width as f32;
    let v = |x: f32, dy: f32| StrokeVertex {
        pos: glam::Vec2::new(x, y + dy),
        depth,
        dist: dy,
        half_width: 3.0,
        color: [0.0, 0.0, 0.0, alpha],
        stroke_id: 0,
        center: glam::Vec2::new(x, y),
        // One segment from x = 0 to x = w: no point lies past its ends.
        along: x,
        len: w,
    };
    StrokeMesh {
        vertices: vec![v(0.0, -3.0), v(w, -3.0), v(w, 3.0), v(0.0, 3.0)],
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// A unit sphere uploaded to `r`, and the default camera framing it in a `size` square.
fn sphere_scene(r: &mut inkshade_gpu::Renderer, size: u32) -> (inkshade_gpu::GpuMesh, Camera) {
    let mesh = r.upload(&procedural::uv_sphere(32, 64)).expect("upload");
    let cam = Camera::frame(unit_bounds(), &CameraParams::default(), size, size);
    (mesh, cam)
}

#[test]
fn opaque_backgrounds_give_opaque_images() {
    // The renderer skips un-premultiplying when the background is opaque; that is exact only
    // if every pixel then is opaque, with translucent strokes, MSAA and no surface too.
    use inkshade_gpu::StrokeDepth;
    let Some(mut r) = renderer() else { return };
    let size = 96;
    let (mesh, cam) = sphere_scene(&mut r, size);
    let strokes = line_across_with_alpha(size, size as f32 / 2.0, 0.0, 0.4);
    for aa in [AaMode::None, AaMode::Msaa, AaMode::All] {
        for surface in [true, false] {
            for background in [[1.0, 1.0, 1.0, 1.0], [0.2, 0.5, 0.9, 1.0]] {
                let opts = {
                    let mut o = FrameOptions::default();
                    o.width = size;
                    o.height = size;
                    o.surface = surface;
                    o.background = background;
                    o
                };
                let params = {
                    let mut o = ShadingParams::default();
                    o.aa = aa;
                    o
                };
                let img = r
                    .render_lines(
                        &mesh,
                        &cam,
                        &params,
                        &opts,
                        Some(&strokes),
                        StrokeDepth::default(),
                    )
                    .expect("render")
                    .image;
                assert!(
                    img.rgba8.chunks_exact(4).all(|p| p[3] == 255),
                    "{aa:?} surface {surface} background {background:?}"
                );
                // The translucent stroke shows: it darkens the row it crosses.
                let row = size / 2;
                let dark = img.pixel(2, row).expect("pixel");
                let light = img.pixel(2, 4).expect("pixel");
                assert!(
                    dark[1] < light[1],
                    "{aa:?} {surface}: {dark:?} vs {light:?}"
                );
            }
        }
    }
}

#[test]
fn strokes_are_hidden_by_the_surface() {
    use inkshade_gpu::StrokeDepth;
    let Some(mut r) = renderer() else { return };
    let size = 128;
    let (mesh, cam) = sphere_scene(&mut r, size);
    let y = size as f32 / 2.0;
    for aa in [AaMode::None, AaMode::All] {
        let params = {
            let mut o = ShadingParams::default();
            o.aa = aa;
            o
        };
        for surface in [true, false] {
            let opts = {
                let mut o = FrameOptions::default();
                o.width = size;
                o.height = size;
                o.surface = surface;
                o
            };
            let dark = |img: &inkshade_gpu::Image, x: u32| {
                img.pixel(x, y as u32)
                    .is_some_and(|p| p[0] < 40 && p[3] == 255)
            };
            // In front of the sphere: drawn across it.
            let near = line_across(size, y, 0.0);
            let img = match r.render_lines(
                &mesh,
                &cam,
                &params,
                &opts,
                Some(&near),
                StrokeDepth::default(),
            ) {
                Ok(frame) => frame.image,
                // stroke.wgsl loads from a depth texture, which naga cannot write as GLSL.
                Err(e) if r.adapter_summary().contains("Gl,") => {
                    eprintln!("SKIP: the stroke layer does not run on the GL backend: {e}");
                    return;
                }
                Err(e) => panic!("render near stroke: {e}"),
            };
            assert!(
                dark(&img, 2) && dark(&img, size / 2),
                "{aa:?} surface {surface}"
            );
            // Behind it: visible beside the sphere, hidden where the sphere is.
            let far = line_across(size, y, 0.9999);
            let img = r
                .render_lines(
                    &mesh,
                    &cam,
                    &params,
                    &opts,
                    Some(&far),
                    StrokeDepth::default(),
                )
                .expect("render far stroke")
                .image;
            assert!(
                dark(&img, 2),
                "{aa:?} surface {surface}: stroke beside the sphere"
            );
            assert!(
                !dark(&img, size / 2),
                "{aa:?} surface {surface}: hidden stroke drawn"
            );
        }
    }
}

/// The stroke layer is cleared only where the previous frame drew: a frame after others, of
/// other strokes and sizes, equals the same frame from a fresh renderer, pixel for pixel.
#[test]
fn the_stroke_layer_keeps_nothing_of_earlier_frames() {
    use inkshade_gpu::StrokeDepth;
    let (Some(mut r), Some(mut fresh)) = (renderer(), renderer()) else {
        return;
    };
    let size = 96;
    let (mesh, cam) = sphere_scene(&mut r, size);
    let (fresh_mesh, _) = sphere_scene(&mut fresh, size);
    let opts = {
        let mut o = FrameOptions::default();
        o.width = size;
        o.height = size;
        o
    };
    let params = ShadingParams::default();
    let draw = |r: &mut inkshade_gpu::Renderer,
                mesh: &inkshade_gpu::GpuMesh,
                opts: &FrameOptions,
                cam: &Camera,
                strokes: &inkshade_core::stroke::StrokeMesh| {
        r.render_lines(
            mesh,
            cam,
            &params,
            opts,
            Some(strokes),
            StrokeDepth::default(),
        )
        .map(|f| f.image)
    };
    // In the 16-pixel tile row (48..64) of an earlier stroke at row 50: the composite reads
    // that tile again, so a stroke left there would show.
    let last = line_across(size, 58.0, 0.0);
    let want = match draw(&mut fresh, &fresh_mesh, &opts, &cam, &last) {
        Ok(img) => img,
        Err(e) if fresh.adapter_summary().contains("Gl,") => {
            eprintln!("SKIP: the stroke layer does not run on the GL backend: {e}");
            return;
        }
        Err(e) => panic!("render: {e}"),
    };
    // Other strokes, no strokes, and another size first.
    let small = {
        let mut o = opts;
        o.width = 64;
        o.height = 48;
        o
    };
    let small_cam = Camera::frame(unit_bounds(), &CameraParams::default(), 64, 48);
    let empty = inkshade_core::stroke::StrokeMesh::default();
    for (o, c, s) in [
        (&opts, &cam, line_across(size, 20.0, 0.0)),
        (&opts, &cam, empty.clone()),
        (&opts, &cam, line_across(size, 40.0, 0.0)),
        (&small, &small_cam, line_across(64, 10.0, 0.0)),
        (&opts, &cam, line_across(size, 50.0, 0.0)),
    ] {
        draw(&mut r, &mesh, o, c, &s).expect("an earlier frame");
    }
    let got = draw(&mut r, &mesh, &opts, &cam, &last).expect("the last frame");
    let differ = want
        .rgba8
        .chunks_exact(4)
        .zip(got.rgba8.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels keep earlier strokes");
    // The test can fail: the earlier strokes would show at row 50.
    let at = |img: &inkshade_gpu::Image, y: u32| img.pixel(2, y).expect("pixel");
    assert!(at(&got, 58)[0] < 40, "the last stroke is drawn");
    assert!(
        at(&got, 50)[0] > 200,
        "no stroke at row 50: {:?}",
        at(&got, 50)
    );
}
