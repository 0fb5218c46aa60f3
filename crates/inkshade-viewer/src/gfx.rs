//! The window's device: which adapter draws and presents the window, and which way it
//! presents ([`Presenter`], chosen by [`Present`]).
//!
//! Two ways to present: the wgpu surface (on a GPU), or, on a software rasterizer, softbuffer
//! (the picture composed on the CPU and sent to the X server through MIT-SHM); see
//! `present/mod.rs`.

use std::sync::Arc;

use inkshade_gpu::BackendChoice;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::error::ViewerError;
use crate::options::Present;
use crate::present::{
    Presenter, SoftwarePresenter, SoftwareSurface, SurfacePresenter, surface_config,
};

/// The window, its device and the way it presents.
pub(crate) struct Gfx {
    /// The window (shared with the surface).
    pub window: Arc<Window>,
    /// What the window shows, and how it gets on screen.
    pub presenter: Presenter,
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
    let target = SoftwareSurface::new(window)?;
    let mut tried = Vec::new();
    for adapter in adapters {
        let info = adapter.get_info();
        match open_device(&adapter) {
            Ok((device, queue)) => {
                return Ok(Some(Gfx {
                    window: window.clone(),
                    presenter: Presenter::Software(SoftwarePresenter::new(target, device, queue)),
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
            let Some(config) = surface_config(&surface, &adapter, window.inner_size()) else {
                tried.push(format!("{}: no surface formats", info.name));
                continue;
            };
            let presenter = SurfacePresenter::new(surface, config, device, queue);
            let adapter = format!(
                "{} ({:?}, {}{fallback})",
                info.name,
                info.backend,
                presenter.describe()
            );
            return Ok(Gfx {
                window,
                presenter: Presenter::Surface(presenter),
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
        self.presenter.max_texture_side()
    }

    /// Follows a window resize.
    pub fn resize(&mut self, width: u32, height: u32) {
        self.presenter.resize(width, height);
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
        textures: egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), String> {
        self.presenter
            .paint(&self.window, ctx, shapes, textures, ppp)
    }
}
