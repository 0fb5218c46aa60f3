//! The window's surface and the device that presents to it; what it shows is composed by
//! [`Compositor`].

use std::sync::Arc;

use inkshade_gpu::BackendChoice;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::compose::{Compositor, clear_color, fast_path_possible};
use crate::error::ViewerError;

/// Surface, device and egui renderer of the window.
pub(crate) struct Gfx {
    /// The window (shared with the surface).
    pub window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// What the window shows.
    pub comp: Compositor,
    /// One line about the window's adapter.
    pub adapter: String,
}

impl Gfx {
    /// Creates the surface for `window` and a device that can present to it.
    ///
    /// # Errors
    /// [`ViewerError::Surface`] when no adapter can present to the window.
    pub fn new(
        event_loop: &ActiveEventLoop,
        window: Arc<Window>,
        backend: BackendChoice,
    ) -> Result<Gfx, ViewerError> {
        let surface_err = |m: String| ViewerError::Surface(m);
        // GL on X11 needs the display connection at instance creation (Vulkan ignores it).
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        ));
        desc.backends = inkshade_gpu::backends(backend);
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| surface_err(e.to_string()))?;
        let mut adapters =
            pollster::block_on(instance.enumerate_adapters(inkshade_gpu::backends(backend)));
        adapters.retain(|a| a.is_surface_supported(&surface));
        adapters.sort_by_key(|a| inkshade_gpu::adapter_rank(&a.get_info()));
        let mut tried = Vec::new();
        for adapter in adapters {
            let info = adapter.get_info();
            let device = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("inkshade viewer window"),
                ..Default::default()
            }));
            let (device, queue) = match device {
                Ok(dq) => dq,
                Err(e) => {
                    tried.push(format!("{} ({:?}): {e}", info.name, info.backend));
                    continue;
                }
            };
            let caps = surface.get_capabilities(&adapter);
            // egui wants a gamma-space target; take a non-sRGB format when there is one.
            let Some(format) = caps
                .formats
                .iter()
                .copied()
                .find(|f| !f.is_srgb())
                .or_else(|| caps.formats.first().copied())
            else {
                tried.push(format!("{}: no surface formats", info.name));
                continue;
            };
            let size = window.inner_size();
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
            let config = wgpu::SurfaceConfiguration {
                usage,
                format,
                width: size.width.max(1),
                height: size.height.max(1),
                present_mode,
                desired_maximum_frame_latency: 2,
                alpha_mode,
                view_formats: Vec::new(),
                color_space: wgpu::SurfaceColorSpace::Auto,
            };
            surface.configure(&device, &config);
            let comp = Compositor::new(device, queue, format, fast);
            let adapter = format!(
                "{} ({:?}, {:?}, {:?}{})",
                info.name,
                info.backend,
                format,
                present_mode,
                if comp.fast() {
                    ", cached UI layers"
                } else {
                    ""
                }
            );
            return Ok(Gfx {
                window,
                surface,
                config,
                comp,
                adapter,
            });
        }
        Err(surface_err(if tried.is_empty() {
            "no adapter can present to this window (install mesa-vulkan-drivers for lavapipe, \
             or libegl-mesa0 libgl1-mesa-dri for llvmpipe)"
                .to_owned()
        } else {
            format!("no adapter could open a device: {}", tried.join("; "))
        }))
    }

    /// The largest texture side of the window's device.
    pub fn max_texture_side(&self) -> usize {
        self.comp.device().limits().max_texture_dimension_2d as usize
    }

    /// Follows a window resize.
    pub fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(self.comp.device(), &self.config);
    }

    /// Draws egui's output and presents it.
    ///
    /// # Errors
    /// None at present: a frame that cannot be had (the surface is reconfigured and retried
    /// once) is skipped.
    pub fn paint(
        &mut self,
        ctx: &egui::Context,
        shapes: Vec<egui::epaint::ClippedShape>,
        mut textures: egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), String> {
        let jobs = ctx.tessellate(shapes, ppp);
        let textures_changed = self.comp.update_textures(&mut textures);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(self.comp.device(), &self.config);
                match self.surface.get_current_texture() {
                    wgpu::CurrentSurfaceTexture::Success(f)
                    | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some(frame) = frame {
            let fill = clear_color(
                ctx.global_style().visuals.panel_fill,
                self.config.format.is_srgb(),
            );
            self.comp
                .draw(&frame.texture, &jobs, ppp, fill, textures_changed);
            self.window.pre_present_notify();
            self.comp.queue().present(frame);
        }
        self.comp.free_textures(&mut textures);
        Ok(())
    }
}
