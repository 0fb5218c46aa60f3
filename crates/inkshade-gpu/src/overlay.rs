//! Passes drawn over the shaded mesh: the [`Overlay`] hook and the stroke layer behind it.

use inkshade_core::camera::Camera;
use inkshade_core::stroke::StrokeMesh;

use crate::error::GpuError;
use crate::strokes::{StrokeDepth, StrokeLayer};

/// What an [`Overlay`] gets to record its passes after the mesh pass.
pub struct OverlayContext<'a> {
    /// The renderer's device.
    pub device: &'a wgpu::Device,
    /// The renderer's queue.
    pub queue: &'a wgpu::Queue,
    /// Format of `color_view`: [`COLOR_FORMAT`](crate::COLOR_FORMAT) for frames that are read
    /// back, the view's format for [`Renderer::render_to_view`](crate::Renderer::render_to_view).
    pub color_format: wgpu::TextureFormat,
    /// Format of `depth_view` ([`DEPTH_FORMAT`](crate::DEPTH_FORMAT)).
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel of the mesh pass, and so of `depth_view` (1 or 4).
    pub sample_count: u32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The frame's camera.
    pub camera: &'a Camera,
    /// The single-sample colour image (MSAA already resolved), holding the shaded mesh; load it
    /// (`LoadOp::Load`) to draw over it. It is what gets read back (or the caller's view).
    pub color_view: &'a wgpu::TextureView,
    /// The scene depth the mesh wrote (depth 0 near, 1 far), `sample_count` samples, bindable
    /// as `texture_depth_2d` (or `texture_depth_multisampled_2d` when `sample_count > 1`). On
    /// the GL backend, frames with an overlay are single-sampled so that this stays bindable.
    pub depth_view: &'a wgpu::TextureView,
    /// Layout of the frame uniform bind group (group 0 of mesh.wgsl).
    pub frame_layout: &'a wgpu::BindGroupLayout,
    /// The frame uniform bind group (view-projection, view, light), usable as group 0.
    pub frame_bind_group: &'a wgpu::BindGroup,
}

/// Extra passes after the mesh pass, in the same command encoder and before the readback: the
/// hook for the stroke layer.
pub trait Overlay {
    /// Records this overlay's passes into `encoder`; they run after the mesh pass and before
    /// the image is copied out.
    ///
    /// # Errors
    /// Whatever the overlay cannot prepare; the frame is abandoned with that error.
    fn encode(
        &mut self,
        ctx: &OverlayContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError>;
}

/// The stroke layers as an [`Overlay`]: each set's stroke and composite passes after the mesh
/// pass, in order (layer `i` draws set `i`; there are at least as many layers as sets).
pub(crate) struct StrokeOverlay<'a> {
    pub layers: Vec<StrokeLayer>,
    pub sets: &'a [(&'a StrokeMesh, StrokeDepth)],
}

impl Overlay for StrokeOverlay<'_> {
    fn encode(
        &mut self,
        ctx: &OverlayContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError> {
        for (layer, &(strokes, depth)) in self.layers.iter_mut().zip(self.sets) {
            layer.encode(
                ctx.device,
                ctx.queue,
                encoder,
                strokes,
                depth,
                ctx.depth_view,
                ctx.sample_count,
                (ctx.color_view, ctx.color_format),
                (ctx.width, ctx.height),
            );
        }
        Ok(())
    }
}
