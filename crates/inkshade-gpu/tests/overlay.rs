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
    let opts = FrameOptions {
        width: 64,
        height: 64,
        ..Default::default()
    };
    for (aa, samples) in [(AaMode::None, 1), (AaMode::All, 4)] {
        let params = ShadingParams {
            aa,
            ..ShadingParams::default()
        };
        let mut overlay = ClearToRed {
            calls: 0,
            samples: 0,
        };
        let img = r
            .render_with(&mesh, &cam, &params, &opts, Some(&mut overlay))
            .expect("render with overlay");
        assert_eq!(overlay.calls, 1);
        // lavapipe and llvmpipe both support 4x; a GPU without it renders single-sampled.
        assert!(overlay.samples == samples || overlay.samples == 1);
        assert!(img.rgba8.chunks_exact(4).all(|p| p == [255, 0, 0, 255]));
    }
}

#[test]
fn surface_off_draws_only_the_background() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.upload(&procedural::uv_sphere(16, 32)).expect("upload");
    let cam = Camera::frame(unit_bounds(), &CameraParams::default(), 64, 64);
    let mut opts = FrameOptions {
        width: 64,
        height: 64,
        background: [0.0, 0.0, 1.0, 1.0],
        ..Default::default()
    };
    let params = ShadingParams::default();
    let shaded = r.render(&mesh, &cam, &params, &opts).expect("render");
    assert!(shaded.rgba8.chunks_exact(4).any(|p| p != [0, 0, 255, 255]));
    opts.surface = false;
    let img = r.render(&mesh, &cam, &params, &opts).expect("render");
    assert!(img.rgba8.chunks_exact(4).all(|p| p == [0, 0, 255, 255]));
}
