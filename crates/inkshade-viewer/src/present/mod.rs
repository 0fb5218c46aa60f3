//! Presenting the window: egui's output and the latest 3D frame, put on screen one of two ways
//! ([`Presenter`]), chosen in `gfx.rs` from `Present` and the adapter.
//!
//! - [`Presenter::Surface`], the wgpu surface: the window's device composes each frame into the
//!   swapchain (`gpu_compose.rs`: the view copied in and egui's output cached in layers where
//!   the surface allows it, `layers.rs`; else the view drawn by a paint callback inside egui's
//!   pass, `view_blit.rs`) and presents it (`surface.rs`).
//! - [`Presenter::Software`], softbuffer: egui's layers are drawn on the window's device and
//!   read back when they change, and each frame is composed on the CPU (`cpu_compose.rs`, with
//!   the pixel loops in `pixels.rs`), straight into a buffer the X server reads through
//!   MIT-SHM, presenting only the rectangles that changed (`software.rs`).
//!
//! Every rectangle of window pixels is a `PixelRect` (`rect.rs`). The two paths share egui's
//! renderer (`ui.rs`) and the texture helpers of `textures.rs`.

mod cpu_compose;
mod gpu_compose;
mod layers;
mod pixels;
mod rect;
mod software;
mod surface;
mod textures;
mod ui;
mod view_blit;

#[cfg(test)]
mod tests;

use inkshade_gpu::Image;
use winit::window::Window;

pub(crate) use software::{SoftwarePresenter, SoftwareSurface};
pub(crate) use surface::{SurfacePresenter, surface_config};
pub(crate) use view_blit::ViewCallback;

use ui::UiRenderer;

/// How the window's frames get on screen.
pub(crate) enum Presenter {
    /// Through the wgpu surface.
    Surface(SurfacePresenter),
    /// Composed on the CPU and presented by softbuffer.
    Software(SoftwarePresenter),
}

impl Presenter {
    /// egui's renderer, whichever the path.
    fn ui_mut(&mut self) -> &mut UiRenderer {
        match self {
            Presenter::Surface(s) => s.comp.as_mut(),
            Presenter::Software(s) => s.comp.as_mut(),
        }
    }

    /// The largest texture side of the window's device.
    pub fn max_texture_side(&self) -> usize {
        let device = match self {
            Presenter::Surface(s) => s.comp.device(),
            Presenter::Software(s) => s.comp.device(),
        };
        device.limits().max_texture_dimension_2d as usize
    }

    /// Whether a 3D frame has been taken ([`ViewCallback`] shows the latest).
    pub fn has_view(&self) -> bool {
        match self {
            Presenter::Surface(s) => s.comp.has_view(),
            Presenter::Software(s) => s.comp.has_view(),
        }
    }

    /// Takes a 3D frame for the frames that follow. A malformed image is ignored (the previous
    /// frame stays on show).
    pub fn upload_view(&mut self, image: Image) {
        match self {
            Presenter::Surface(s) => s.comp.upload_view(image),
            Presenter::Software(s) => s.comp.upload_view(image),
        }
    }

    /// Follows a window resize; a zero size (a minimized window) is ignored.
    pub fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        match self {
            Presenter::Surface(s) => s.resize(width, height),
            Presenter::Software(s) => s.resize(width, height),
        }
    }

    /// Draws egui's output (`shapes`, after applying `textures`) with the latest 3D frame and
    /// presents it in `window`.
    ///
    /// # Errors
    /// When the software present path fails (said once, until a frame is presented again).
    /// On the wgpu surface, a frame that cannot be had (the surface is reconfigured and
    /// retried once) is skipped.
    pub fn paint(
        &mut self,
        window: &Window,
        ctx: &egui::Context,
        shapes: Vec<egui::epaint::ClippedShape>,
        mut textures: egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), String> {
        let jobs = ctx.tessellate(shapes, ppp);
        let textures_changed = self.ui_mut().update_textures(&mut textures);
        let panel_fill = ctx.global_style().visuals.panel_fill;
        let result = match self {
            Presenter::Surface(s) => {
                s.paint(window, &jobs, ppp, panel_fill, textures_changed);
                Ok(())
            }
            Presenter::Software(s) => s.paint(window, &jobs, ppp, panel_fill, textures_changed),
        };
        self.ui_mut().free_textures(&mut textures);
        result
    }
}
