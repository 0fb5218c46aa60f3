//! The wgpu surface path ([`SurfacePresenter`]): the window's device composes each frame into
//! the swapchain ([`GpuCompositor`]) and presents it.

use winit::dpi::PhysicalSize;
use winit::window::Window;

use super::gpu_compose::{GpuCompositor, fast_path_possible};
use super::ui::clear_color;

/// The window's wgpu surface, as configured, and what composes its frames.
pub(crate) struct SurfacePresenter {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// What the window shows.
    pub comp: GpuCompositor,
}

/// How to present to `surface` from `adapter` in a window of `size`: a gamma-space format, the
/// least throttled present mode there is, and COPY_DST where the compositor's fast path can
/// use it. `None` when the surface has no formats for the adapter.
pub(crate) fn surface_config(
    surface: &wgpu::Surface<'static>,
    adapter: &wgpu::Adapter,
    size: PhysicalSize<u32>,
) -> Option<wgpu::SurfaceConfiguration> {
    let caps = surface.get_capabilities(adapter);
    // egui wants a gamma-space target; take a non-sRGB format when there is one.
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| !f.is_srgb())
        .or_else(|| caps.formats.first().copied())?;
    // Fifo exists everywhere; Mailbox/Immediate let the UI run unthrottled where they
    // exist, which keeps input latency low while the render thread is busy.
    let present_mode = [wgpu::PresentMode::Mailbox, wgpu::PresentMode::Immediate]
        .into_iter()
        .find(|m| caps.present_modes.contains(m))
        .unwrap_or(wgpu::PresentMode::Fifo);
    let alpha_mode = caps
        .alpha_modes
        .first()
        .copied()
        .unwrap_or(wgpu::CompositeAlphaMode::Auto);
    // The compositor's fast path copies into the frame; without COPY_DST, or with
    // another format, every frame draws the whole UI.
    let fast = fast_path_possible(format, caps.usages);
    let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
    if fast {
        usage |= wgpu::TextureUsages::COPY_DST;
    }
    Some(wgpu::SurfaceConfiguration {
        usage,
        format,
        width: size.width.max(1),
        height: size.height.max(1),
        present_mode,
        desired_maximum_frame_latency: 2,
        alpha_mode,
        view_formats: Vec::new(),
        color_space: wgpu::SurfaceColorSpace::Auto,
    })
}

impl SurfacePresenter {
    /// Configures `surface` with `config` (from [`surface_config`]) on `device`, with a
    /// compositor that takes the fast path where `config` allows it.
    pub fn new(
        surface: wgpu::Surface<'static>,
        config: wgpu::SurfaceConfiguration,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> SurfacePresenter {
        surface.configure(&device, &config);
        let fast = fast_path_possible(config.format, config.usage);
        let comp = GpuCompositor::new(device, queue, config.format, fast);
        SurfacePresenter {
            surface,
            config,
            comp,
        }
    }

    /// The format, the present mode, and whether the UI layers are cached, for the adapter
    /// line.
    pub fn describe(&self) -> String {
        format!(
            "{:?}, {:?}{}",
            self.config.format,
            self.config.present_mode,
            if self.comp.fast() {
                ", cached UI layers"
            } else {
                ""
            }
        )
    }

    /// Follows a window resize (to a size that is not zero).
    pub fn resize(&mut self, width: u32, height: u32) {
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(self.comp.device(), &self.config);
    }

    /// Draws `jobs` into the next frame over the panel's `panel_fill` and presents it; a frame
    /// that cannot be had (the surface is reconfigured and retried once) is skipped.
    pub fn paint(
        &mut self,
        window: &Window,
        jobs: &[egui::ClippedPrimitive],
        ppp: f32,
        panel_fill: egui::Color32,
        textures_changed: bool,
    ) {
        let (surface, config) = (&self.surface, &self.config);
        let frame = match surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                surface.configure(self.comp.device(), config);
                match surface.get_current_texture() {
                    wgpu::CurrentSurfaceTexture::Success(f)
                    | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some(frame) = frame {
            let fill = clear_color(panel_fill, config.format.is_srgb());
            self.comp
                .draw(&frame.texture, jobs, ppp, fill, textures_changed);
            window.pre_present_notify();
            self.comp.queue().present(frame);
        }
    }
}
