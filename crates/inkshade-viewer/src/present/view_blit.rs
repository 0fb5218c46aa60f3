//! The 3D view drawn inside egui's render pass by a paint callback ([`ViewCallback`]), with its
//! own branch-free pipeline (`shaders/view_blit.wgsl`), not as an egui image: egui's shader
//! costs a software rasterizer several times more per pixel (see the shader's header).

use super::textures::{texture_layout, texture_pipeline};

/// The blit pipeline and the bind group of the current view texture, kept in egui's
/// callback resources so that [`ViewCallback`] can draw with them.
pub(crate) struct ViewBlit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: Option<wgpu::BindGroup>,
}

impl ViewBlit {
    /// The pipeline for targets of `format`; nothing to draw until [`ViewBlit::show`].
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> ViewBlit {
        let layout = texture_layout(device, "inkshade view blit");
        let constants = [("DECODE_SRGB", if format.is_srgb() { 1.0 } else { 0.0 })];
        let pipeline = texture_pipeline(
            device,
            "inkshade view blit",
            include_str!("../shaders/view_blit.wgsl"),
            &layout,
            format,
            &constants,
            None,
        );
        ViewBlit {
            pipeline,
            layout,
            bind_group: None,
        }
    }

    /// Draws `view` (the texture holding the 3D view) from now on.
    pub fn show(&mut self, device: &wgpu::Device, view: &wgpu::TextureView) {
        self.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade 3D view"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        }));
    }
}

/// Draws the latest 3D frame over the callback's rectangle (egui sets the viewport to it).
pub(crate) struct ViewCallback;

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(blit) = resources.get::<ViewBlit>() else {
            return;
        };
        let Some(bind_group) = &blit.bind_group else {
            return;
        };
        pass.set_pipeline(&blit.pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}
