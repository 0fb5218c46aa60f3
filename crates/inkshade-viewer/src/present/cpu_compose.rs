//! What the window shows on the software present path ([`CpuCompositor`]): egui's layers are
//! drawn on the window's device and read back when they change, the 3D view stays on the CPU,
//! and each frame composes only the rectangles that changed (`pixels.rs`) into the window's
//! buffer, and says which rectangles to present.

use inkshade_gpu::Image;

use super::layers::{Layers, callback_in_pixels, refresh, touched_rects, view_split};
use super::pixels::{Sources, ViewPlace, compose, well_formed};
use super::rect::PixelRect;
use super::textures::read_layer;
use super::ui::UiRenderer;

/// egui's renderer and cached layers on the window's device, and their CPU copies, the latest
/// 3D frame and what the window's buffer holds.
pub(crate) struct CpuCompositor {
    ui: UiRenderer,
    layers: Layers,
    /// The latest 3D frame.
    view: Option<Image>,
    /// Bumped whenever `view` changes.
    view_serial: u64,
    /// The `under` layer's pixels, read back when it changes (`0xAARRGGBB`).
    under: Vec<u32>,
    /// Bumped whenever `under` is read back.
    under_serial: u64,
    /// The `above` layer's pixels (premultiplied `0xAARRGGBB`).
    above: Vec<u32>,
    /// Bumped whenever `above` is read back.
    above_serial: u64,
    /// What the window's buffer holds, `None` when unknown.
    shown: Option<Shown>,
}

/// What was composed into the window's buffer last time.
#[derive(Clone, Debug, PartialEq)]
struct Shown {
    size: [u32; 2],
    view_serial: u64,
    place: Option<ViewPlace>,
    above: Vec<PixelRect>,
    under_serial: u64,
    above_serial: u64,
}

impl CpuCompositor {
    /// A compositor whose egui layers are drawn on `device` into `Bgra8Unorm` textures and
    /// read back when they change; the view and the window's picture stay on the CPU.
    pub fn new(device: wgpu::Device, queue: wgpu::Queue) -> CpuCompositor {
        let format = wgpu::TextureFormat::Bgra8Unorm;
        let ui = UiRenderer::new(device, queue, format);
        let layers = Layers::new(&ui.device, format);
        CpuCompositor {
            ui,
            layers,
            view: None,
            view_serial: 0,
            under: Vec::new(),
            under_serial: 0,
            above: Vec::new(),
            above_serial: 0,
            shown: None,
        }
    }

    /// The device it draws egui's layers with.
    pub fn device(&self) -> &wgpu::Device {
        &self.ui.device
    }

    /// Whether a 3D frame has been taken.
    pub fn has_view(&self) -> bool {
        self.view.is_some()
    }

    /// Keeps a 3D frame for the next [`CpuCompositor::compose`]. A malformed image is ignored
    /// (the previous frame stays on show).
    pub fn upload_view(&mut self, image: Image) {
        if !well_formed(&image) {
            return;
        }
        self.view = Some(image);
        self.view_serial += 1;
    }

    /// The software present path: refreshes egui's layers (and their CPU copies) for a window
    /// of `size`, takes the window's buffer from `buffer` (the buffer, `size[0] * size[1]`
    /// pixels, and whether it still holds what was composed last time) and composes the
    /// rectangles that changed into it. Returns the buffer and the rectangles to present (the
    /// whole window when nothing changed: the redraw may be an exposure).
    ///
    /// # Errors
    /// When a layer cannot be read back, or what `buffer` returns.
    #[allow(clippy::too_many_arguments)]
    pub fn compose<B, F>(
        &mut self,
        jobs: &[egui::ClippedPrimitive],
        ppp: f32,
        fill: wgpu::Color,
        textures_changed: bool,
        size: [u32; 2],
        buffer: F,
    ) -> Result<(B, Vec<PixelRect>), String>
    where
        B: std::ops::DerefMut<Target = [u32]>,
        F: FnOnce() -> Result<(B, bool), String>,
    {
        let (ui, layers) = (&mut self.ui, &mut self.layers);
        let pixels = size[0] as usize * size[1] as usize;
        let (under_jobs, callback, above_jobs) = match view_split(jobs) {
            Some(k) => (&jobs[..k], jobs.get(k), jobs.get(k + 1..).unwrap_or(&[])),
            None => (jobs, None, &[][..]),
        };
        let (under, _) = layers
            .under
            .texture(&ui.device, ui.format, &layers.over_layout, size);
        let drawn = refresh(
            &mut layers.under,
            ui,
            &under,
            under_jobs,
            ppp,
            fill,
            textures_changed,
        );
        if drawn || self.under.len() != pixels {
            self.under = read_layer(&ui.device, &ui.queue, &under).inspect_err(|_| {
                layers.under.forget();
            })?;
            self.under_serial += 1;
        }
        let rects = touched_rects(above_jobs, ppp, size);
        if !rects.is_empty() {
            let (above, _) = layers
                .above
                .texture(&ui.device, ui.format, &layers.over_layout, size);
            let drawn = refresh(
                &mut layers.above,
                ui,
                &above,
                above_jobs,
                ppp,
                wgpu::Color::TRANSPARENT,
                textures_changed,
            );
            if drawn || self.above.len() != pixels {
                self.above = read_layer(&ui.device, &ui.queue, &above).inspect_err(|_| {
                    layers.above.forget();
                })?;
                self.above_serial += 1;
            }
        }
        let place = match callback.map(|c| (&c.primitive, c.clip_rect)) {
            Some((egui::epaint::Primitive::Callback(cb), clip)) if self.view.is_some() => {
                Some(view_place(cb.rect, clip, ppp, size))
            }
            _ => None,
        };
        let now = Shown {
            size,
            view_serial: self.view_serial,
            place,
            above: rects.clone(),
            under_serial: self.under_serial,
            above_serial: self.above_serial,
        };
        let unchanged = self.shown.as_ref() == Some(&now);
        let shown = self.shown.take();
        let (mut out, kept) = buffer()?;
        let window = PixelRect::of_size(size);
        if unchanged && kept {
            // Nothing to compose; present it all again all the same (the X server may have
            // lost the window's pixels: a redraw here can come from an exposure).
            self.shown = shown;
            return Ok((out, vec![window]));
        }
        let dirty = match shown {
            Some(s)
                if kept
                    && s.size == size
                    && s.under_serial == now.under_serial
                    && s.place == place =>
            {
                // The view where it changed, and where the layer above was (to erase it).
                let mut d: Vec<PixelRect> = Vec::new();
                if s.view_serial != now.view_serial {
                    d.extend(place.and_then(|p| p.visible()));
                }
                d.extend(s.above);
                d
            }
            _ => vec![window],
        };
        let src = Sources {
            size,
            under: &self.under,
            view: self.view.as_ref().zip(place),
            above: (!rects.is_empty()).then_some((&self.above[..], &rects[..])),
        };
        compose(&mut out, &src, &dirty);
        let mut damage: Vec<PixelRect> = dirty
            .iter()
            .chain(&rects)
            .filter_map(|&r| r.intersect(window))
            .collect();
        // Rectangles inside others (the overlay inside the view) need no present of their own.
        let inside = |a: PixelRect, b: PixelRect| b.contains(a);
        let mut k = 0;
        while k < damage.len() {
            let r = damage[k];
            let covered = damage
                .iter()
                .enumerate()
                .any(|(j, &o)| j != k && inside(r, o) && (r != o || j < k));
            if covered {
                damage.remove(k);
            } else {
                k += 1;
            }
        }
        self.shown = Some(now);
        Ok((out, damage))
    }

    /// Forgets what the window's buffer holds (after a failed present): the next
    /// [`CpuCompositor::compose`] redraws it all.
    pub fn forget_shown(&mut self) {
        self.shown = None;
    }
}

/// Where egui's callback at `rect`, clipped to `clip`, puts the view in a `size` window.
fn view_place(rect: egui::Rect, clip: egui::Rect, ppp: f32, size: [u32; 2]) -> ViewPlace {
    let (v, c) = callback_in_pixels(rect, clip, ppp, size);
    let [x, y, w, h] = [c.left_px, c.top_px, c.width_px, c.height_px].map(i64::from);
    ViewPlace {
        viewport: [v.left_px, v.top_px, v.width_px, v.height_px],
        clip: PixelRect::of_size(size).clamp([x, y, x + w, y + h]),
    }
}

impl AsMut<UiRenderer> for CpuCompositor {
    fn as_mut(&mut self) -> &mut UiRenderer {
        &mut self.ui
    }
}
