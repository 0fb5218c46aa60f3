//! The software present path ([`SoftwarePresenter`]): each frame is composed on the CPU
//! ([`CpuCompositor`]) straight into softbuffer's buffer, which the X server reads through
//! MIT-SHM (or a Wayland shared-memory buffer), and only the rectangles that changed are
//! presented. This skips two full-window copies and lavapipe's upload over the X socket: on the
//! 2-core test machine the bunny at 1280x720 went from a median of 28.3 to 32.9 fps.

use std::num::NonZeroU32;
use std::sync::Arc;

use winit::window::Window;

use super::cpu_compose::CpuCompositor;
use super::rect::PixelRect;
use super::ui::clear_color;

/// A non-zero side for softbuffer.
fn side(v: u32) -> NonZeroU32 {
    NonZeroU32::new(v).unwrap_or(NonZeroU32::MIN)
}

/// A damage rectangle as softbuffer takes it; `None` for an empty one.
fn damage_rect(r: PixelRect) -> Option<softbuffer::Rect> {
    Some(softbuffer::Rect {
        x: r.x0(),
        y: r.y0(),
        width: NonZeroU32::new(r.width())?,
        height: NonZeroU32::new(r.height())?,
    })
}

/// softbuffer's surface for a window, sized to it, before a device draws for it.
pub(crate) struct SoftwareSurface {
    surface: softbuffer::Surface<Arc<Window>, Arc<Window>>,
    size: [u32; 2],
}

impl SoftwareSurface {
    /// softbuffer's surface for `window`, at the window's inner size.
    ///
    /// # Errors
    /// When softbuffer cannot use the display or the window, or cannot size the buffer.
    pub fn new(window: &Arc<Window>) -> Result<SoftwareSurface, String> {
        let context = softbuffer::Context::new(window.clone())
            .map_err(|e| format!("softbuffer cannot use the display: {e}"))?;
        let mut surface = softbuffer::Surface::new(&context, window.clone())
            .map_err(|e| format!("softbuffer cannot use the window: {e}"))?;
        let inner = window.inner_size();
        let size = [inner.width.max(1), inner.height.max(1)];
        surface
            .resize(side(size[0]), side(size[1]))
            .map_err(|e| format!("softbuffer cannot size the window's buffer: {e}"))?;
        Ok(SoftwareSurface { surface, size })
    }
}

/// softbuffer's buffer, composed by [`CpuCompositor::compose`].
pub(crate) struct SoftwarePresenter {
    surface: softbuffer::Surface<Arc<Window>, Arc<Window>>,
    /// The buffer's size (the window's inner size).
    size: [u32; 2],
    /// The last present failed (reported once, until one succeeds).
    failing: bool,
    /// What the window shows.
    pub comp: CpuCompositor,
}

impl SoftwarePresenter {
    /// Presents through `target`, with egui's layers drawn on `device`.
    pub fn new(
        target: SoftwareSurface,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> SoftwarePresenter {
        SoftwarePresenter {
            surface: target.surface,
            size: target.size,
            failing: false,
            comp: CpuCompositor::new(device, queue),
        }
    }

    /// Follows a window resize (to a size that is not zero).
    pub fn resize(&mut self, width: u32, height: u32) {
        // On failure the old size stays, and paint composes for that.
        match self.surface.resize(side(width), side(height)) {
            Ok(()) => self.size = [width, height],
            Err(e) if !self.failing => {
                self.failing = true;
                eprintln!("inkshade view: cannot resize the window's buffer: {e}");
            }
            Err(_) => {}
        }
    }

    /// Composes `jobs` over the panel's `panel_fill` into the window's buffer and presents
    /// what changed.
    ///
    /// # Errors
    /// When composing or presenting fails (said once, until a frame is presented again).
    pub fn paint(
        &mut self,
        window: &Window,
        jobs: &[egui::ClippedPrimitive],
        ppp: f32,
        panel_fill: egui::Color32,
        textures_changed: bool,
    ) -> Result<(), String> {
        let fill = clear_color(panel_fill, false);
        let surface = &mut self.surface;
        let composed = self
            .comp
            .compose(jobs, ppp, fill, textures_changed, self.size, || {
                let buffer = surface
                    .buffer_mut()
                    .map_err(|e| format!("the window's buffer: {e}"))?;
                let kept = buffer.age() == 1;
                Ok((buffer, kept))
            });
        let presented = composed.and_then(|(buffer, damage)| {
            let rects: Vec<softbuffer::Rect> =
                damage.iter().copied().filter_map(damage_rect).collect();
            window.pre_present_notify();
            buffer
                .present_with_damage(&rects)
                .map_err(|e| format!("presenting the window: {e}"))
        });
        match presented {
            Ok(()) => {
                self.failing = false;
                Ok(())
            }
            Err(e) => {
                self.comp.forget_shown();
                if std::mem::replace(&mut self.failing, true) {
                    Ok(())
                } else {
                    Err(e)
                }
            }
        }
    }
}
