//! The window's surface and the device that presents to it; what it shows is composed by
//! [`Compositor`].
//!
//! Two ways to present: the wgpu surface (on a GPU), or, on a software rasterizer, softbuffer
//! (the picture composed on the CPU and sent to the X server through MIT-SHM, see
//! `cpu_compose.rs`), chosen by [`Present`].

use std::num::NonZeroU32;
use std::sync::Arc;

use inkshade_gpu::BackendChoice;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::Present;
use crate::compose::{Compositor, clear_color, fast_path_possible};
use crate::error::ViewerError;

/// Where the window's frames go.
enum Target {
    /// The wgpu surface.
    Surface {
        surface: wgpu::Surface<'static>,
        config: wgpu::SurfaceConfiguration,
    },
    /// softbuffer's buffer, composed by [`Compositor::compose_cpu`].
    Soft {
        surface: softbuffer::Surface<Arc<Window>, Arc<Window>>,
        /// The buffer's size (the window's inner size).
        size: [u32; 2],
        /// The last present failed (reported once, until one succeeds).
        failing: bool,
    },
}

/// Surface, device and egui renderer of the window.
pub(crate) struct Gfx {
    /// The window (shared with the surface).
    pub window: Arc<Window>,
    target: Target,
    /// What the window shows.
    pub comp: Compositor,
    /// One line about the window's adapter.
    pub adapter: String,
}

/// How the raster tuning of `info` presents ([`inkshade_gpu::RasterTuning::for_adapter`]).
fn present_of(info: &wgpu::AdapterInfo) -> Result<inkshade_gpu::Present, String> {
    let tuning = inkshade_gpu::RasterTuning::for_adapter(info).map_err(|e| e.to_string())?;
    Ok(tuning.present)
}

/// The adapters of `backend`, best first ([`inkshade_gpu::adapter_rank`]).
fn ranked_adapters(instance: &wgpu::Instance, backend: BackendChoice) -> Vec<wgpu::Adapter> {
    let mut adapters =
        pollster::block_on(instance.enumerate_adapters(inkshade_gpu::backends(backend)));
    adapters.sort_by_key(|a| inkshade_gpu::adapter_rank(&a.get_info()));
    adapters
}

/// Opens the window's device on `adapter`; the error names the adapter.
fn open_device(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue), String> {
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("inkshade viewer window"),
        ..Default::default()
    }))
    .map_err(|e| {
        let info = adapter.get_info();
        format!("{} ({:?}): {e}", info.name, info.backend)
    })
}

/// A non-zero side for softbuffer.
fn side(v: u32) -> NonZeroU32 {
    NonZeroU32::new(v).unwrap_or(NonZeroU32::MIN)
}

/// The software present path for `window`: `Ok(None)` where `forced` is false and the best
/// adapter is not a software rasterizer (a GPU presents better through its surface).
fn soft_gfx(
    instance: &wgpu::Instance,
    window: &Arc<Window>,
    backend: BackendChoice,
    forced: bool,
) -> Result<Option<Gfx>, String> {
    let adapters = ranked_adapters(instance, backend);
    match adapters.first() {
        None => return Err("no wgpu adapter to draw the UI with".to_owned()),
        Some(a) if !forced && present_of(&a.get_info())? == inkshade_gpu::Present::Surface => {
            return Ok(None);
        }
        Some(_) => {}
    }
    let context = softbuffer::Context::new(window.clone())
        .map_err(|e| format!("softbuffer cannot use the display: {e}"))?;
    let mut surface = softbuffer::Surface::new(&context, window.clone())
        .map_err(|e| format!("softbuffer cannot use the window: {e}"))?;
    let inner = window.inner_size();
    let size = [inner.width.max(1), inner.height.max(1)];
    surface
        .resize(side(size[0]), side(size[1]))
        .map_err(|e| format!("softbuffer cannot size the window's buffer: {e}"))?;
    let mut tried = Vec::new();
    for adapter in adapters {
        let info = adapter.get_info();
        match open_device(&adapter) {
            Ok((device, queue)) => {
                return Ok(Some(Gfx {
                    window: window.clone(),
                    target: Target::Soft {
                        surface,
                        size,
                        failing: false,
                    },
                    comp: Compositor::new_cpu(device, queue),
                    adapter: format!(
                        "{} ({:?}; UI layers cached, composed on the CPU, presented by softbuffer)",
                        info.name, info.backend
                    ),
                }));
            }
            Err(e) => tried.push(e),
        }
    }
    Err(format!(
        "no adapter could open a device: {}",
        tried.join("; ")
    ))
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
        present: Present,
    ) -> Result<Gfx, ViewerError> {
        let surface_err = |m: String| ViewerError::Surface(m);
        // GL on X11 needs the display connection at instance creation (Vulkan ignores it).
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        ));
        desc.backends = inkshade_gpu::backends(backend);
        let instance = wgpu::Instance::new(desc);
        let mut fallback = String::new();
        if present != Present::Surface {
            match soft_gfx(&instance, &window, backend, present == Present::Software) {
                Ok(Some(gfx)) => return Ok(gfx),
                Ok(None) => {}
                Err(e) if present == Present::Software => {
                    return Err(surface_err(format!("--present software: {e}")));
                }
                Err(e) => fallback = format!("; software present unavailable: {e}"),
            }
        }
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| surface_err(e.to_string()))?;
        let mut adapters = ranked_adapters(&instance, backend);
        adapters.retain(|a| a.is_surface_supported(&surface));
        let mut tried = Vec::new();
        for adapter in adapters {
            let info = adapter.get_info();
            let (device, queue) = match open_device(&adapter) {
                Ok(dq) => dq,
                Err(e) => {
                    tried.push(e);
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
                "{} ({:?}, {:?}, {:?}{}{fallback})",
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
                target: Target::Surface { surface, config },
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
        match &mut self.target {
            Target::Surface { surface, config } => {
                config.width = width;
                config.height = height;
                surface.configure(self.comp.device(), config);
            }
            Target::Soft {
                surface,
                size,
                failing,
            } => {
                // On failure the old size stays, and paint composes for that.
                match surface.resize(side(width), side(height)) {
                    Ok(()) => *size = [width, height],
                    Err(e) if !*failing => {
                        *failing = true;
                        eprintln!("inkshade view: cannot resize the window's buffer: {e}");
                    }
                    Err(_) => {}
                }
            }
        }
    }

    /// Draws egui's output and presents it.
    ///
    /// # Errors
    /// When the software present path fails (said once, until a frame is presented again).
    /// On the wgpu surface, a frame that cannot be had (the surface is reconfigured and
    /// retried once) is skipped.
    pub fn paint(
        &mut self,
        ctx: &egui::Context,
        shapes: Vec<egui::epaint::ClippedShape>,
        mut textures: egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), String> {
        let jobs = ctx.tessellate(shapes, ppp);
        let textures_changed = self.comp.update_textures(&mut textures);
        let panel_fill = ctx.global_style().visuals.panel_fill;
        let result = match &mut self.target {
            Target::Surface { surface, config } => {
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
                        .draw(&frame.texture, &jobs, ppp, fill, textures_changed);
                    self.window.pre_present_notify();
                    self.comp.queue().present(frame);
                }
                Ok(())
            }
            Target::Soft {
                surface,
                size,
                failing,
            } => {
                let fill = clear_color(panel_fill, false);
                let composed =
                    self.comp
                        .compose_cpu(&jobs, ppp, fill, textures_changed, *size, || {
                            let buffer = surface
                                .buffer_mut()
                                .map_err(|e| format!("the window's buffer: {e}"))?;
                            let kept = buffer.age() == 1;
                            Ok((buffer, kept))
                        });
                let presented = composed.and_then(|(buffer, damage)| {
                    let rects: Vec<softbuffer::Rect> = damage
                        .iter()
                        .filter_map(|&[x, y, w, h]| {
                            Some(softbuffer::Rect {
                                x,
                                y,
                                width: NonZeroU32::new(w)?,
                                height: NonZeroU32::new(h)?,
                            })
                        })
                        .collect();
                    self.window.pre_present_notify();
                    buffer
                        .present_with_damage(&rects)
                        .map_err(|e| format!("presenting the window: {e}"))
                });
                match presented {
                    Ok(()) => {
                        *failing = false;
                        Ok(())
                    }
                    Err(e) => {
                        self.comp.forget_shown();
                        if std::mem::replace(failing, true) {
                            Ok(())
                        } else {
                            Err(e)
                        }
                    }
                }
            }
        };
        self.comp.free_textures(&mut textures);
        result
    }
}
